"""Where the growth of the modes of steady sliding comes from: ``singingbowl.linear.power_split`` (issue 34).

Every part is its own force times its own velocity over twice the bowl's modal energy (docs/physics.md,
section 8c), so the parts summing to the eigenvalue's real part is a check of the derivation, not a
definition."""

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.linear import power_split

BOWLS = ("inacio-bowl2", "inacio-bowl3")
PUJAS = ("soft", "rigid")
SIDES = ("external", "internal")
CASES = [(b, p, s) for b in BOWLS for p in PUJAS for s in SIDES]


@pytest.fixture(scope="module")
def split():
    """``(bowl, puja, side) -> (power_split, steady_sliding_stability)`` at 3 N, 0.3 m/s."""
    out = {}
    for bowl, puja, side in CASES:
        b, p = sb.load_bowl(bowl), sb.load_puja(puja)
        out[bowl, puja, side] = (power_split(b, p, side, 3.0, 0.3), sb.steady_sliding_stability(b, p, side, 3.0, 0.3))
    return out


@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_the_parts_sum_to_the_growth_rate(split, case):
    for m in split[case][0]:
        assert m.friction + m.contact + m.modal_damping == pytest.approx(m.growth_rate, rel=1e-6)
        assert m.friction == pytest.approx(m.friction_normal + m.friction_slope, rel=1e-12, abs=1e-12)
        assert m.contact == pytest.approx(m.moving_load + m.puja - m.contact_damping_loss, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_the_growth_rate_is_the_stability_checks_eigenvalue(split, case):
    modes, lin = split[case]
    for m in modes:
        lam = m.growth_rate + 2j * np.pi * m.frequency_hz
        nearest = lin.eigenvalues[np.argmin(np.abs(lin.eigenvalues - lam))]
        assert nearest.real == pytest.approx(m.growth_rate, rel=1e-6, abs=1e-6)
        assert nearest.imag / (2 * np.pi) == pytest.approx(m.frequency_hz, rel=1e-9)
    assert modes[0].growth_rate == pytest.approx(lin.growth_rate, rel=1e-6)  # the least stable is of order 2..4


@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_each_order_and_motion_is_there_once_fastest_first(split, case):
    modes = split[case][0]
    assert sorted((m.order, m.motion) for m in modes) == [(n, motion) for n in (2, 3, 4)
                                                          for motion in ("radial", "tangential")]
    rates = [m.growth_rate for m in modes]
    assert rates == sorted(rates, reverse=True)
    assert all(m.frequency_hz > 0 for m in modes)


@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_losses_take_and_the_puja_stores(split, case):
    """Modal and contact dampers only take; the puja and the contact spring take their share of a growing
    mode's energy (``-sigma (E_puja + E_spring)/E``) and give it back from a decaying one."""
    for m in split[case][0]:
        assert m.modal_damping < 0 and m.contact_damping_loss > 0
        assert np.sign(m.puja) == -np.sign(m.growth_rate)


@pytest.mark.parametrize("bowl", BOWLS)
@pytest.mark.parametrize("puja", PUJAS)
def test_outside_the_2_0_sings_by_friction_and_inside_the_normal_force_part_turns(split, bowl, puja):
    """The paper's verdict (tests/test_linear.py, tools/reproduce_paper.py): outside sings, inside does not.
    The slope of the friction curve feeds the tangential (2,0) mode alike on both sides; the part through the
    normal force's oscillation is +mu Omega outside and -mu Omega inside (docs/physics.md, section 8c)."""
    def tangential_2(side):
        return next(m for m in split[bowl, puja, side][0] if (m.order, m.motion) == (2, "tangential"))

    out, inside = tangential_2("external"), tangential_2("internal")
    assert out.growth_rate > 0 > inside.growth_rate
    assert split[bowl, puja, "internal"][1].growth_rate < 0  # no other mode sings inside either
    assert out.friction_slope == pytest.approx(inside.friction_slope, rel=1e-3) and out.friction_slope > 0
    p = sb.load_puja(puja)
    mu_omega = (p.mu_d + (p.mu_s - p.mu_d) * np.exp(-0.3 / p.v0_m_per_s)) * 0.3 / sb.load_bowl(bowl).radius_m
    assert out.friction_normal == pytest.approx(mu_omega, rel=0.02)
    assert inside.friction_normal == pytest.approx(-mu_omega, rel=0.02)


def test_without_the_convective_terms_the_parts_still_sum(bowl2, rigid):
    for side in SIDES:
        for m in power_split(bowl2, rigid, side, 5.0, 0.4, convective=False):
            assert m.friction + m.contact + m.modal_damping == pytest.approx(m.growth_rate, rel=1e-6)


def test_steady_sliding_needs_a_push(bowl2, soft):
    with pytest.raises(ValueError, match="force_n"):
        power_split(bowl2, soft, "external", 0.0)


# --- the time domain: a rub started at the singing mode's shape (issue 34) ---------------------------------


def _window_means(x, width):
    """Means of ``x`` over consecutive windows of ``width`` samples (a whole number of them)."""
    k = len(x) // width
    return x[:k * width].reshape(k, width).mean(axis=1)


@pytest.mark.parametrize("side", SIDES)
def test_a_rub_started_at_the_singing_mode_does_the_work_the_split_says(bowl2, soft, side):
    """The tangential (2,0) mode of Bowl 2 (soft puja, 3 N, 0.3 m/s), started in the kernel at steady sliding
    plus a small multiple of its shape (``sliding_state``, perturbation energy 1e-8 J, the rim's tangential
    velocity about 1e-4 m/s), over 1 s of its linear phase: the cycle-averaged ``power_friction`` over twice
    the bowl's modal energy is the split's ``friction`` part in every window of 30 cycles (within 2 %;
    measured: 0.03 % outside, 0.01 % inside at the worst window), the modal and contact dampers' losses are
    its ``modal_damping`` and ``contact_damping_loss`` (0.1 % at worst), and the energy grows at 2 sigma
    (0.04 % outside, 0.07 % inside).

    Why three runs. Steady sliding has powers of its own: the friction force mu F_N works on the rim's
    static deflection as it travels with the puja (about 5.5e-5 W, passed on to the moving load), and
    the kernel's steady state differs from the continuous one by its discretisation (a perturbation of
    about 1e-11 J, which grows outside). And the powers have parts linear in the perturbation (mu F_N
    delta v_T and the like): they average to nearly zero over a cycle, but at this amplitude they are
    still about 20 times the perturbation's own power over a window (0.1 s): a single run minus steady
    sliding gives ratios of -45 to +22 for a friction part of 2.3. The runs with the perturbation +eps
    and -eps and the run without it, (P(+) + P(-))/2 - P(0), leave the part quadratic in eps: the
    linear and cubic parts cancel, and so do the kernel's own departure and its cross terms. The same
    for the energy."""
    from singingbowl.linear import sliding_state

    bowl = bowl2.symmetric()  # the bowl of the linear analysis: steady sliding is an equilibrium of it
    mode = next(m for m in power_split(bowl, soft, side, 3.0, 0.3) if (m.order, m.motion) == (2, "tangential"))
    runs = {sign: sb.simulate(bowl, soft, side=side, force=3.0, speed=0.3, duration=1.0,
                              state=sliding_state(bowl, soft, side, 3.0, 0.3, mode=mode, amplitude=sign * 1e-4))
            for sign in (1, -1, 0)}
    width = int(round(30 * runs[0].sample_rate / mode.frequency_hz))  # 30 cycles in the turning frame

    def perturbation(name):
        return 0.5 * (runs[1][name] + runs[-1][name]) - runs[0][name]

    assert perturbation("energy_modal")[:width // 30].mean() == pytest.approx(1e-8, rel=0.02)  # amplitude^2 J
    energy = _window_means(perturbation("energy_modal"), width)
    for name, part, sign in (("power_friction", mode.friction, 1), ("power_modal_damping", mode.modal_damping, -1),
                             ("power_contact_damping", mode.contact_damping_loss, 1)):
        rate = sign * _window_means(perturbation(name), width) / (2 * energy)
        assert rate == pytest.approx(np.full_like(rate, part), rel=0.02), name
    t = (np.arange(len(energy)) + 0.5) * width / runs[0].sample_rate
    assert np.polyfit(t, np.log(energy), 1)[0] == pytest.approx(2 * mode.growth_rate, rel=0.01)


# --- the page that shows it: docs/why-internal.md (tools/why_internal.py) --------------------------------


def test_the_why_internal_page_is_its_tools_and_says_what_the_split_says(tmp_path):
    """``tools/why_internal.py --quick`` writes its page and figures (its run checks every claim the page's words
    make, and stops on one that fails); the documented page shows every figure it makes and, at the paper's
    point, today's split: the normal-force part of the singing mode positive outside and negative inside."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    sys.path.insert(0, str(root / "tools"))
    try:
        import why_internal
    finally:
        sys.path.pop(0)
    res = why_internal.main(["--quick", "--out", str(tmp_path / "why-internal.md")])
    made = sorted(p.name for p in (tmp_path / "why-internal").glob("*.png"))
    assert len(made) == 6 and all((tmp_path / "why-internal" / name).stat().st_size > 10000 for name in made)
    paper = res["paper"]["inacio-bowl2", "soft"]
    outside, inside = paper["external"]["singing"], paper["internal"]["singing"]
    assert outside.friction_normal > 0 > inside.friction_normal
    assert outside.growth_rate > 0 > inside.growth_rate
    page = (root / "docs" / "why-internal.md").read_text()
    for name in made:
        assert f"](why-internal/{name})" in page and (root / "docs" / "why-internal" / name).exists(), name
    assert why_internal.split_row("outside", outside) in page and why_internal.split_row("inside", inside) in page

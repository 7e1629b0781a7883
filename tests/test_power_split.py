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

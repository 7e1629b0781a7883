"""Growth rates from the time domain agree with the linearised eigenvalues."""

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.analysis import fit_rate, growth_window, rms_envelope


@pytest.mark.parametrize("side", ["external", "internal"])
def test_time_domain_growth_equals_least_stable_eigenvalue(bowl2, soft, side):
    bowl = bowl2.symmetric()
    lin = sb.steady_sliding_stability(bowl, soft, side, force_n=3.0, speed_m_per_s=0.3)
    r = sb.simulate(bowl, soft, side=side, duration=2.6 if side == "external" else 5.0, substeps=4)
    x = r["tangential_velocity_contact"]
    t0, t1 = growth_window(x, r.sample_rate) if side == "external" else (1.5, 5.0)
    g = fit_rate(*rms_envelope(x, r.sample_rate), t0, t1)
    assert g == pytest.approx(lin.growth_rate, rel=0.01)
    assert lin.order == 2


def test_eigen_analysis_gives_the_papers_verdicts(bowl2, soft, rigid):
    for puja in (soft, rigid):
        assert sb.steady_sliding_stability(bowl2, puja, "external").growth_rate > 0
        assert sb.steady_sliding_stability(bowl2, puja, "internal").growth_rate < 0


def test_turning_frame_frequency_is_near_the_mode(bowl2, soft):
    lin = sb.steady_sliding_stability(bowl2, soft, "external")
    f2 = 0.5 * (bowl2.frequency_a_hz[0] + bowl2.frequency_b_hz[0])
    assert lin.frequency_hz == pytest.approx(f2, rel=0.03)


def test_verdicts_depend_on_contact_damping_and_modal_mass_as_documented(bowl2, soft, rigid):
    """docs/reports/sensitivity.md: internal rubbing is stable only with enough contact
    damping and modal masses near the shell estimate."""
    from dataclasses import replace

    def g(bowl, puja, side="internal"):
        return sb.steady_sliding_stability(bowl, puja, side).growth_rate

    undamped = replace(rigid, contact_damping_n_s_per_m=0.0)
    assert g(bowl2, undamped) > 0, "without contact damping the rigid puja sings inside too"
    assert g(bowl2, replace(soft, contact_damping_n_s_per_m=0.0)) > 0
    light = replace(bowl2, mass_a_kg=bowl2.mass_a_kg / 4, mass_b_kg=bowl2.mass_b_kg / 4)
    assert g(light, soft) > 0, "a bowl four times lighter sings inside"
    heavy = replace(bowl2, mass_a_kg=bowl2.mass_a_kg * 2, mass_b_kg=bowl2.mass_b_kg * 2)
    assert g(heavy, replace(rigid, contact_damping_n_s_per_m=25.0)) > 0
    assert g(heavy, rigid, "external") > 0 and g(light, rigid, "external") > 0


def test_the_linear_check_lists_every_unstable_mode(bowl2, soft):
    """Outside, several orders grow at once, (2,0) fastest; inside, none does."""
    out = sb.steady_sliding_stability(bowl2, soft, "external", 5.0, 0.4)
    orders = [u.order for u in out.unstable]
    assert orders[0] == 2 and {2, 3, 4} <= set(orders)
    rates = [u.growth_rate for u in out.unstable]
    assert rates == sorted(rates, reverse=True) and rates[0] == pytest.approx(out.growth_rate)
    assert all(u.frequency_hz > 0 for u in out.unstable)
    assert sb.steady_sliding_stability(bowl2, soft, "internal", 5.0, 0.4).unstable == []


def test_each_unstable_mode_is_listed_once(bowl2, soft, rigid):
    """One entry per conjugate pair, whichever member the sort puts first (issue 34: the rigid puja's
    (2,0) and (5,0) were listed twice)."""
    for puja, orders in ((rigid, [2, 3, 4, 5]), (soft, [2, 3, 4, 5, 6])):
        lin = sb.steady_sliding_stability(bowl2, puja, "external", 3.0, 0.3)
        assert [u.order for u in lin.unstable] == orders
        growing = lin.eigenvalues[lin.eigenvalues.real > 0]
        assert len(lin.unstable) == np.count_nonzero(growing.imag >= 0)
        assert len({(u.frequency_hz, u.growth_rate) for u in lin.unstable}) == len(lin.unstable)

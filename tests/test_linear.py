"""Growth rates from the time domain agree with the linearised eigenvalues."""

import pytest

import singingbowl as sb
from singingbowl.analysis import fit_rate, growth_window, rms_envelope


@pytest.mark.parametrize("side", ["external", "internal"])
def test_time_domain_growth_equals_least_stable_eigenvalue(bowl2, soft, side):
    bowl = bowl2.symmetric()
    lin = sb.steady_sliding_stability(bowl, soft, side, force_n=3.0, speed_m_per_s=0.3)
    r = sb.simulate(bowl, soft, side=side, duration=2.6 if side == "external" else 5.0, substeps=4)
    x = r["radial_velocity_contact"]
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

"""The seed paper's result: rubbed outside the bowl sings, inside it does not.

The paper's case: Bowl 2, 7 mode pairs, 20 g puja, F_N = 3 N, v_T = 0.3 m/s.
These tests run the live setting (implicit, one sub-step a sample at 48 kHz: DEFAULT_SUBSTEPS); the
comparison with the paper's reference step (explicit, dt = 1e-6 s) shows that
it is the same behaviour, not just the same verdict.
"""

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.analysis import fit_rate, growth_window, rms_envelope


def envelope(r):
    return rms_envelope(r["radial_velocity_contact"], r.sample_rate, 0.05)


@pytest.mark.parametrize("puja,seconds", [("soft", 5.0), ("rigid", 8.0)])
def test_external_rubbing_sings(bowl2, puja, seconds):
    r = sb.simulate(bowl2, puja, side="external", duration=seconds)
    t, env = envelope(r)
    floor = env[(t > 0.3) & (t < 2.0)].min()
    assert env[-1] > 30 * floor, "the motion grows by orders of magnitude"
    assert env[-10:].std() < 0.2 * env[-10:].mean(), "and saturates in a steady regime"
    assert r["contact_fraction"][-4800:].mean() > 0.5
    assert not r.unstable


@pytest.mark.parametrize("puja", ["soft", "rigid"])
def test_internal_rubbing_does_not_sing(bowl2, puja):
    r = sb.simulate(bowl2, puja, side="internal", duration=6.0)
    t, env = envelope(r)
    assert env[-1] < 0.5 * env[(t > 0.5) & (t < 1.5)].mean(), "whatever the puja gives, the bowl absorbs"
    assert fit_rate(t, env, 2.0, 6.0) < 0, "the motion decays"
    assert not r.unstable


@pytest.mark.parametrize("side,window", [("external", None), ("internal", (1.5, 4.0))])
def test_live_setting_matches_the_paper_reference_step(bowl2, side, window):
    kw = dict(side=side, duration=4.0 if side == "internal" else 2.6)
    ref = sb.simulate(bowl2, "soft", sample_rate=50000.0, dt=1e-6, scheme="explicit", **kw)
    live = sb.simulate(bowl2, "soft", **kw)
    x_ref = ref["tangential_velocity_contact"]
    t0, t1 = window or growth_window(x_ref, ref.sample_rate)
    g_ref = fit_rate(*rms_envelope(x_ref, ref.sample_rate), t0, t1)
    g_live = fit_rate(*rms_envelope(live["tangential_velocity_contact"], live.sample_rate), t0, t1)
    assert np.sign(g_ref) == (1 if side == "external" else -1)
    assert g_live == pytest.approx(g_ref, rel=0.02)

"""Mirror symmetry, block-size invariance and determinism."""

import numpy as np
import pytest

import singingbowl as sb
from helpers import modal_block


def test_reversing_the_travel_mirrors_the_motion(bowl2):
    """theta -> -theta maps family A to itself and B to -B (cos even, sin odd)."""
    # mirror about theta = 0: the puja starts there
    fwd = sb.simulate(bowl2, "soft", speed=0.3, duration=1.0, listener=[30.0, -30.0], contact_angle=0.0)
    rev = sb.simulate(bowl2, "soft", speed=-0.3, duration=1.0, listener=[30.0, -30.0], contact_angle=0.0)
    n = bowl2.n_modes
    family_a = {k: modal_block(fwd.state, k, n) for k in ("qa", "va")}
    scale = max(np.abs(modal_block(fwd.state, k, n)).max() for k in ("qa", "va", "qb", "vb"))
    for k in ("qa", "va"):
        np.testing.assert_allclose(modal_block(rev.state, k, n), family_a[k], atol=1e-9 * scale, rtol=0)
    for k in ("qb", "vb"):
        np.testing.assert_allclose(modal_block(rev.state, k, n), -modal_block(fwd.state, k, n), atol=1e-9 * scale,
                                   rtol=0)
    np.testing.assert_allclose(rev.listener[0], fwd.listener[1], atol=1e-9 * np.abs(fwd.listener).max())
    np.testing.assert_allclose(rev["friction_force"], -fwd["friction_force"], atol=1e-9 * 3)
    np.testing.assert_allclose(rev["radial_force"], fwd["radial_force"], atol=1e-9 * 3)


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
def test_block_size_does_not_change_a_single_sample(bowl2, scheme):
    kw = dict(duration=15.0, diagnostics=False, scheme=scheme)
    whole = sb.simulate(bowl2, "soft", **kw)
    for block in (64, 128, 1000):
        part = sb.simulate(bowl2, "soft", block_size=block, **kw)
        assert np.array_equal(whole.listener, part.listener), f"block {block}"
        assert np.array_equal(whole.state, part.state)


def test_diagnostics_do_not_change_the_sound(bowl2):
    a = sb.simulate(bowl2, "rigid", duration=1.0, diagnostics=True, block_size=333)
    b = sb.simulate(bowl2, "rigid", duration=1.0, diagnostics=False)
    assert np.array_equal(a.listener, b.listener)


def test_resuming_from_a_saved_state_continues_exactly(bowl2):
    whole = sb.simulate(bowl2, "soft", duration=1.0, diagnostics=False)
    first = sb.simulate(bowl2, "soft", duration=0.4, diagnostics=False)
    rest = sb.simulate(bowl2, "soft", duration=0.6, diagnostics=False, state=first.state)
    assert np.array_equal(np.concatenate([first.listener, rest.listener], axis=1), whole.listener)


def test_runs_are_deterministic(bowl2):
    a = sb.simulate(bowl2, "soft", duration=0.5)
    b = sb.simulate(bowl2, "soft", duration=0.5)
    assert np.array_equal(a.listener, b.listener)
    for k in a.diagnostics:
        assert np.array_equal(a[k], b[k]), k

"""Stiff contacts at audio-rate steps, and unstable voices muted and reset."""

import numpy as np
import pytest

import singingbowl as sb

from helpers import damped, run_engine

from singingbowl.layout import D_CONTACT, D_DELTA, state_layout

HARD = sb.Puja("very-hard", 0.02, 1e9, 50.0, 0.4, 0.2, 0.1)


def test_implicit_step_holds_a_very_stiff_puja_at_one_substep(bowl2):
    """sqrt(K_c/m) h = 4.6 at 48 kHz: far beyond an explicit step's limit of 2."""
    _, _, diag = run_engine(damped(bowl2), HARD, 0.3, speed=0.0, substeps=1, scheme="implicit")
    assert diag[D_DELTA, -1] == pytest.approx(3.0 / 1e9, rel=1e-3)  # the penetration that holds 3 N
    assert np.all(diag[D_CONTACT, -4800:] == 1.0)


def test_explicit_step_chatters_on_the_same_puja(bowl2):
    _, _, diag = run_engine(damped(bowl2), HARD, 0.3, speed=0.0, substeps=1, scheme="explicit")
    delta, contact = diag[D_DELTA, -4800:], diag[D_CONTACT, -4800:]
    assert np.all(np.isfinite(delta)) and np.all(np.isfinite(contact)), "it chatters; nothing is NaN"
    lost = np.mean(contact < 1.0)
    off = abs(delta[-1] / (3.0 / 1e9) - 1)
    assert lost > 0.01 or off > 1e-2, f"the explicit step settled (contact lost {lost:.0%}, penetration off {off:.1%})"


def test_non_finite_state_is_detected_muted_and_reset(bowl2):
    engine = sb.BowlEngine(bowl2, sb.load_puja("soft"), 48000.0)
    engine.run(np.full(480, 3.0), np.full(480, 0.3))
    engine.state[state_layout(bowl2.n_modes).qb] = np.nan  # q_B of the (2,0) pair
    out, diag = engine.run(np.full(480, 3.0), np.full(480, 0.3))
    assert engine.status != 0
    assert np.all(np.isfinite(out)) and np.all(out == 0)
    assert np.all(np.isfinite(engine.state))
    assert np.all(np.isfinite(diag))


def test_energy_limit_mutes_then_the_voice_plays_again(bowl2):
    engine = sb.BowlEngine(bowl2, sb.load_puja("soft"), 48000.0, max_energy=1e-9)
    out, _ = engine.run(np.full(480, 3.0), np.full(480, 0.3))
    assert engine.status != 0 and np.all(out[:, -10:] == 0)
    engine.set_max_energy(50.0)
    engine.reset()
    out, _ = engine.run(np.full(480, 3.0), np.full(480, 0.3))
    assert engine.status == 0 and np.abs(out).max() > 0


def test_simulate_reports_instability(bowl2):
    r = sb.simulate(bowl2, "soft", duration=0.05, state=np.full(6 * bowl2.n_modes + 4, np.nan))
    assert r.unstable and np.all(r.listener == 0)


def test_a_ring_that_decays_to_nothing_comes_exactly_to_rest(bowl2):
    """A strike left to ring: below layout.E_REST_J the bowl is set exactly at rest,
    so the decay never reaches subnormal numbers (which make every step about 15
    times as slow); until then it decays as it did."""
    from singingbowl.layout import E_REST_J, state_layout

    engine = sb.BowlEngine(bowl2, sb.load_puja("soft"), 48000.0)
    engine.launch(1.0)
    quiet = np.zeros(4800)
    engine.run(quiet, quiet)  # the strike is over: the bowl rings free
    L = state_layout(bowl2.n_modes)
    state = engine.get_state()
    state[:L.z] *= np.sqrt(30 * E_REST_J / engine.energy())  # 30 times the floor: about 15 dB to go
    engine.set_state(state)
    before, _ = engine.run(quiet, quiet)
    assert engine.energy() > E_REST_J and np.all(np.abs(before[:, -100:]).max(axis=1) > 0)
    modes = [engine.get_state()[:L.z]]
    for _ in range(200):  # 20 s
        out, _ = engine.run(quiet, quiet)
        modes.append(engine.get_state()[:L.z])
        if not np.any(modes[-1]):
            break
    assert not np.any(modes[-1]), "at rest within 20 s"
    assert np.all(out[:, -10:] == 0.0)
    tiny = np.finfo(np.float64).tiny
    allvals = np.concatenate(modes)
    assert np.all((allvals == 0.0) | (np.abs(allvals) >= tiny)), "no subnormal on the way"

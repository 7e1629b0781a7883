"""Strikes: the puja hits, leaves, and the bowl rings down at its own damping."""

import numpy as np
import pytest

import singingbowl as sb

from helpers import modal_energies


@pytest.mark.parametrize("puja", ["soft", "rigid"])
def test_strike_rings_and_decays_at_the_preset_damping(puja):
    bowl = sb.load_bowl("inacio-bowl1")  # damping rises with mode order
    engine = sb.BowlEngine(bowl, sb.load_puja(puja), 48000.0)
    engine.launch(1.0)
    zero = np.zeros(4800)
    engine.run(zero, zero)  # 0.1 s: impact and rebound
    e1 = modal_energies(engine)
    t_gap = 1.0
    n = int(t_gap * 48000)
    engine.run(np.zeros(n), np.zeros(n))
    e2 = modal_energies(engine)
    assert np.all(e1 > 0)
    # mean of A and B rates; the pair's energy decays as exp(-2 zeta omega t)
    omega = np.pi * (bowl.frequency_a_hz + bowl.frequency_b_hz)
    rate = -np.log(e2 / e1) / t_gap
    np.testing.assert_allclose(rate, 2 * bowl.damping_a * omega, rtol=0.02)


def test_harder_puja_rings_brighter(bowl2):
    """A stiffer contact gives a shorter impact and more high-mode energy."""
    shares = {}
    for puja in ("soft", "rigid"):
        engine = sb.BowlEngine(bowl2, sb.load_puja(puja), 48000.0)
        engine.launch(1.0)
        engine.run(np.zeros(4800), np.zeros(4800))
        e = modal_energies(engine)
        shares[puja] = e[3:].sum() / e.sum()
    assert shares["rigid"] > 2 * shares["soft"]


def test_strike_then_rub_sings(bowl2):
    r = sb.simulate(bowl2, "soft", force=3.0, speed=0.3, duration=4.0, strike=0.5)
    assert np.abs(r.listener[:, :4800]).max() > 0.01, "the strike is heard at once"
    assert r["energy_modal"][-1] > 1e-3, "and the rub takes over"

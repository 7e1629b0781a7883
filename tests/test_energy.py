"""Energy balance: bowl + puja + contact spring, sample by sample.

dE = W_friction + W_push + W_moving_load - W_modal_damping - W_contact_damping
"""

import numpy as np
import pytest

import singingbowl as sb


@pytest.mark.parametrize("puja", ["soft", "rigid"])
@pytest.mark.parametrize("side", ["external", "internal"])
def test_balance_closes_for_the_live_scheme(bowl2, puja, side):
    r = sb.simulate(bowl2, puja, side=side, duration=2.0)
    res = r.energy_residual()
    work = np.sum(np.abs(r["power_friction"]) + np.abs(r["power_push"])) / r.sample_rate
    assert np.all(np.isfinite(res))
    assert abs(res.sum()) < 1e-8 * work
    assert np.max(np.abs(res)) < 1e-9 * work


def test_explicit_reference_balance_closes_to_its_order(bowl2):
    """Forces held from the start of the step: the contact spring gains about
    K_c dt/2 of negative damping, which shows as a small residual."""
    r = sb.simulate(bowl2, "soft", duration=1.0, sample_rate=50000.0, dt=1e-6, scheme="explicit")
    res = r.energy_residual()
    work = np.sum(np.abs(r["power_friction"]) + np.abs(r["power_push"])) / r.sample_rate
    assert abs(res.sum()) < 1e-4 * work


def test_balance_closes_through_a_strike(bowl2, rigid):
    r = sb.simulate(bowl2, rigid, force=0.0, speed=0.0, duration=0.3, strike=1.0)
    e0 = 0.5 * rigid.mass_kg * 1.0**2
    assert r.parameters["initial_energy_j"] == pytest.approx(e0)
    assert abs(r.energy_residual().sum()) < 1e-5 * e0
    total = r["energy_modal"][-1] + r["energy_puja"][-1]
    lost = np.sum(r["power_contact_damping"] + r["power_modal_damping"]) / r.sample_rate
    assert total + lost == pytest.approx(e0, rel=1e-5)


def test_damping_powers_are_losses(bowl2):
    r = sb.simulate(bowl2, "soft", duration=1.0)
    assert np.all(r["power_modal_damping"] >= 0)
    assert np.all(r["power_contact_damping"] >= -1e-12)

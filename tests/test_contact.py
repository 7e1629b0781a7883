"""Penalty contact: unilateral, static penetration F_N/K_c, lost and regained."""

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.layout import DIAG_NAMES

from helpers import damped, run_engine

ROW = {name: i for i, name in enumerate(DIAG_NAMES)}


@pytest.mark.parametrize("side", ["external", "internal"])
@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
def test_pressed_without_travel_settles_at_static_penetration(bowl2, soft, side, scheme):
    engine, _, diag = run_engine(damped(bowl2), soft, 0.5, force=3.0, speed=0.0, side=side, scheme=scheme,
                                 substeps=8)
    delta = diag[ROW["penetration"], -1]
    assert delta == pytest.approx(3.0 / soft.contact_stiffness_n_per_m, rel=1e-6)
    # the contact pushes the bowl away from the puja with the player's force
    sign = 1.0 if side == "external" else -1.0
    assert diag[ROW["radial_force"], -1] == pytest.approx(-sign * 3.0, rel=1e-6)
    # no travel at theta = 0: no tangential motion at the contact, no friction work
    assert np.all(diag[ROW["power_friction"]] == 0.0)
    assert np.all(diag[ROW["friction_force"]] == 0.0)


@pytest.mark.parametrize("side", ["external", "internal"])
def test_contact_never_pulls(bowl2, rigid, side):
    sign = 1.0 if side == "external" else -1.0
    for strike, force in ((1.0, 0.0), (1.0, 2.0), (None, 3.0)):
        r = sb.simulate(bowl2, rigid, side=side, force=force, speed=0.3, duration=0.3, strike=strike)
        assert np.all(sign * r["radial_force"] <= 0.0)


def test_strike_loses_contact_and_a_push_regains_it(bowl2, soft):
    r = sb.simulate(bowl2, soft, force=1.0, speed=0.0, duration=0.5, strike=1.0)
    c = r["contact_fraction"]
    first_loss = np.argmax(c == 0.0)
    assert c[0] > 0 and first_loss > 0, "the puja must hit and then leave the rim"
    assert np.any(c[first_loss:] == 1.0), "the push must bring the puja back to the rim"
    assert r["penetration"][-1] == pytest.approx(1.0 / soft.contact_stiffness_n_per_m, rel=0.2)


def test_a_pure_strike_rebounds_and_flies_off(bowl2, rigid):
    r = sb.simulate(bowl2, rigid, force=0.0, speed=0.0, duration=0.2, strike=1.0)
    c = r["contact_fraction"]
    assert c[:2].max() > 0
    in_contact = np.flatnonzero(c > 0)
    assert in_contact[-1] < 48 * 2, "impact lasts well under 2 ms"
    assert r["penetration"][-1] < -1e-3, "the puja is gone"
    assert r["energy_modal"][-1] > 0

"""Modal projection of the point force (Eqs. 6-8, 16)."""

import numpy as np
import pytest

from helpers import damped, modal_block, run_engine
from singingbowl.layout import C_STIFF


@pytest.mark.parametrize("theta", [0.0, 0.4, 2.0, -1.2])
def test_static_deflection_is_the_projected_point_force(bowl2, soft, theta):
    """Pressed with F_N at theta and no travel, each mode settles at
    q_A = -F_N cos(n theta)/k_A and q_B = -F_N sin(n theta)/k_B (external)."""
    bowl = damped(bowl2, 0.05)
    engine, _, _ = run_engine(bowl, soft, 0.4, force=3.0, speed=0.0, theta=theta, substeps=4)
    orders = np.asarray(bowl.orders)
    ka = engine.coef[0, C_STIFF]
    kb = engine.coef[1, C_STIFF]
    np.testing.assert_allclose(modal_block(engine, "qa"), -3.0 * np.cos(orders * theta) / ka, rtol=1e-6, atol=1e-15)
    np.testing.assert_allclose(modal_block(engine, "qb"), -3.0 * np.sin(orders * theta) / kb, rtol=1e-6, atol=1e-15)
    assert engine.contact_angle == pytest.approx(theta, abs=1e-12)


def test_rim_displacement_is_the_modal_sum(bowl2, soft):
    engine, _, _ = run_engine(bowl2, soft, 0.05, speed=0.3)
    th = engine.contact_angle
    orders = np.asarray(bowl2.orders)
    yr = modal_block(engine, "qa") @ np.cos(orders * th) + modal_block(engine, "qb") @ np.sin(orders * th)
    assert engine.rim_displacement_at_contact() == pytest.approx(yr, rel=1e-12)

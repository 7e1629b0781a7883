"""The regularised friction law and the implicit contact/friction solve."""

import numpy as np
import pytest

from singingbowl.friction import friction_force, mu_dynamic, solve_contact_friction

MU_S, MU_D, V0, EPS = 0.8, 0.4, 0.1, 1e-4
MU_A = mu_dynamic(EPS, MU_S, MU_D, V0)


def force(w, normal=3.0):
    return friction_force(w, normal, MU_A, MU_S, MU_D, 1 / V0, EPS)


def test_law_is_continuous_at_eps():
    for sign in (1, -1):
        inside = force(sign * EPS * (1 - 1e-12))
        outside = force(sign * EPS * (1 + 1e-12))
        assert abs(inside - outside) < 1e-9 * abs(outside)


def test_force_on_the_bowl_has_the_sign_of_the_slip_and_is_odd():
    for w in (1e-6, 5e-5, 1e-3, 0.3, 2.0):
        assert force(w) > 0
        assert force(-w) == -force(w)


def test_velocity_weakening_follows_eq13():
    w = np.array([0.01, 0.1, 0.3, 1.0])
    expected = (MU_D + (MU_S - MU_D) * np.exp(-w / V0)) * 3.0
    np.testing.assert_allclose([force(x) for x in w], expected, rtol=1e-14)
    assert force(10.0) == pytest.approx(MU_D * 3.0, rel=1e-12)


def test_zero_normal_force_gives_zero_friction():
    assert force(0.3, 0.0) == 0.0


@pytest.mark.parametrize("a_w", [0.3, -0.3, 5e-5, -2e-5, 2e-4, 1e-3])
@pytest.mark.parametrize("beta", [0.0, 1e-4, -3e-4])
def test_implicit_solve_satisfies_its_equations(a_w, beta):
    b_w, alpha = 3e-2, 3.0
    w, ft, fc = solve_contact_friction(a_w, b_w, alpha, beta, MU_A, MU_S, MU_D, 1 / V0, EPS)
    assert fc == pytest.approx(alpha + beta * ft, rel=1e-13)
    assert w == pytest.approx(a_w - b_w * ft, rel=1e-9, abs=1e-15)
    assert ft == pytest.approx(force(w, fc), rel=1e-9, abs=1e-15)


def test_implicit_solve_without_contact_is_free():
    assert solve_contact_friction(0.3, 1e-2, -1.0, 0.0, MU_A, MU_S, MU_D, 1 / V0, EPS) == (0.3, 0.0, 0.0)

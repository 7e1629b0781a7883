"""The exact modal step: no truncation error on the linear part, at any step."""

import numpy as np
import pytest
from scipy.linalg import expm

from singingbowl.integrator import free_response, step_coefficients


@pytest.mark.parametrize("h", [1e-6, 2e-5, 1e-3])
@pytest.mark.parametrize("zeta", [0.0, 5e-5, 0.05])
def test_free_decay_matches_the_analytic_solution(h, zeta):
    omega, mass = 2 * np.pi * 310.0, 0.1
    a, b, ap, bp, g, gv = step_coefficients([omega], [zeta], [mass], h)
    q, v = 1e-4, -0.02
    n = 500
    traj = np.empty((n, 2))
    for i in range(n):
        q, v = a[0] * q + b[0] * v, ap[0] * q + bp[0] * v
        traj[i] = q, v
    t = h * np.arange(1, n + 1)
    q_ref, v_ref = free_response(1e-4, -0.02, omega, zeta, t)
    np.testing.assert_allclose(traj[:, 0], q_ref, rtol=0, atol=1e-12 * 1e-4 * n)
    np.testing.assert_allclose(traj[:, 1], v_ref, rtol=0, atol=1e-12 * 0.2 * n)


@pytest.mark.parametrize("h", [1e-6, 1e-4])
def test_step_response_is_exact_for_a_held_force(h):
    """A constant force from rest: q(t) = F/k (1 - free decay from 1)."""
    omega, zeta, mass, force = 2 * np.pi * 828.0, 1e-3, 0.06, 2.5
    k = mass * omega**2
    a, b, ap, bp, g, gv = (c[0] for c in step_coefficients([omega], [zeta], [mass], h))
    q = v = 0.0
    qs = []
    for _ in range(300):
        q, v = a * q + b * v + g * force, ap * q + bp * v + gv * force
        qs.append((q, v))
    t = h * np.arange(1, 301)
    dq, dv = free_response(-force / k, 0.0, omega, zeta, t)
    np.testing.assert_allclose(np.array(qs)[:, 0], force / k + dq, atol=1e-13 * force / k * 300)
    np.testing.assert_allclose(np.array(qs)[:, 1], dv, atol=1e-12 * force / k * omega * 300)


def test_coefficients_equal_the_matrix_exponential():
    """Van Loan: the augmented matrix exponential gives the same ZOH step."""
    omega, zeta, mass, h = 2 * np.pi * 1503.0, 2e-4, 0.04, 3e-5
    k, c = mass * omega**2, 2 * mass * omega * zeta
    aug = np.zeros((3, 3))
    aug[:2, :2] = [[0, 1], [-k / mass, -c / mass]]
    aug[1, 2] = 1 / mass
    e = expm(aug * h)
    a, b, ap, bp, g, gv = (x[0] for x in step_coefficients([omega], [zeta], [mass], h))
    np.testing.assert_allclose([a, b, ap, bp, g, gv],
                               [e[0, 0], e[0, 1], e[1, 0], e[1, 1], e[0, 2], e[1, 2]], rtol=1e-9)


def test_invalid_oscillators_are_refused():
    with pytest.raises(ValueError, match="zeta"):
        step_coefficients([1.0], [1.0], [1.0], 1e-3)
    with pytest.raises(ValueError, match="step h"):
        step_coefficients([1.0], [0.0], [1.0], 0.0)

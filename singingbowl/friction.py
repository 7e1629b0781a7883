"""Regularised velocity-weakening friction (seed paper Eqs. 12-13).

Sign convention (differs from the paper, see ``docs/physics.md``): the functions
here return the tangential force **on the bowl**. The puja drags the rim along
the direction in which it slides relative to the rim, so the force on the bowl
has the sign of the relative velocity ``w = v_T - dY^T/dt``. The paper's Eq. 12
carries a leading minus: that is the force on the puja (Newton's third law).

Pseudo-adherence (``|w| < eps``) uses the coefficient ``mu_a = mu_d(eps)`` rather
than the paper's ``mu_S`` so that the law is continuous at ``|w| = eps``; the two
differ by ``(mu_S - mu_D)(1 - exp(-eps/v0))``, 4e-4 for the paper's soft puja.
"""

from __future__ import annotations

import math

from numba import njit

from .numba_flags import FASTMATH


@njit(cache=True, fastmath=FASTMATH, inline="always")
def mu_dynamic(speed, mu_s, mu_d, v0):
    """Sliding friction coefficient ``mu_D + (mu_S - mu_D) exp(-|w|/v0)`` (Eq. 13).

    Parameters
    ----------
    speed : float
        Relative sliding speed ``|w|``, m/s.
    mu_s, mu_d : float
        Static and asymptotic dynamic coefficients, dimensionless.
    v0 : float
        Decay speed, m/s.
    """
    return mu_d + (mu_s - mu_d) * math.exp(-speed / v0)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def friction_force(w, normal, mu_s, mu_d, v0, eps):
    """Tangential friction force on the bowl, N.

    Parameters
    ----------
    w : float
        Relative velocity of the puja with respect to the rim, m/s.
    normal : float
        Contact force magnitude ``|f^R| >= 0``, N.
    mu_s, mu_d, v0, eps : float
        Friction law: coefficients (1), decay speed (m/s), regularisation (m/s).
    """
    aw = abs(w)
    if aw < eps:
        return mu_dynamic(eps, mu_s, mu_d, v0) * normal * w / eps
    mu = mu_dynamic(aw, mu_s, mu_d, v0)
    return mu * normal if w > 0.0 else -mu * normal


@njit(cache=True, fastmath=FASTMATH, inline="always")
def solve_implicit_friction(a, b, normal, mu_s, mu_d, v0, eps):
    """Solve ``w + b F(w) = a`` for the slip ``w`` and return ``(w, F(w))``.

    This is the friction half of the implicit step: the end-of-step slip
    ``w`` depends linearly on the friction force through the bowl's
    tangential compliance ``b`` (s/kg, > 0). ``w + b F(w)`` is increasing as
    long as ``b * normal * (mu_S - mu_D) / v0 < 1`` (true by orders of
    magnitude for bowls: about 1e-4), so the root is unique.

    Parameters
    ----------
    a : float
        Slip the rim would see with no friction force this step, m/s.
    b : float
        Compliance of the slip to the friction force, (m/s)/N.
    normal : float
        Contact force magnitude, N.
    """
    if normal <= 0.0:
        return a, 0.0
    mu_a = mu_dynamic(eps, mu_s, mu_d, v0)
    w_lin = a / (1.0 + b * mu_a * normal / eps)
    if abs(w_lin) < eps:
        return w_lin, mu_a * normal * w_lin / eps
    target = abs(a)
    u = target
    dmu = (mu_s - mu_d) / v0
    for _ in range(30):
        ex = math.exp(-u / v0)
        mu = mu_d + (mu_s - mu_d) * ex
        g = u + b * normal * mu - target
        dg = 1.0 - b * normal * dmu * ex
        if dg < 0.5:
            dg = 0.5
        du = g / dg
        u -= du
        if u < eps:
            u = eps
        if abs(du) <= 1e-14 * u:
            # first-order update of mu to the new u saves one exp()
            mu += dmu * ex * du
            break
    if a > 0.0:
        return u, mu * normal
    return -u, -mu * normal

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


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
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


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def friction_coefficient(w, mu_a, mu_s, mu_d, inv_v0, eps):
    """Signed friction coefficient ``f^T / |f^R|`` at slip ``w`` (m/s).

    ``mu_a w / eps`` in pseudo-adherence, ``sign(w) mu_d(|w|)`` in sliding;
    ``mu_a = mu_d(eps)`` makes the two meet at ``|w| = eps``; ``inv_v0 = 1/v0`` (s/m).
    """
    aw = abs(w)
    if aw < eps:
        return mu_a * w / eps
    mu = mu_d + (mu_s - mu_d) * math.exp(-aw * inv_v0)
    return mu if w > 0.0 else -mu


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def friction_force(w, normal, mu_a, mu_s, mu_d, inv_v0, eps):
    """Tangential friction force on the bowl, N, for slip ``w`` (m/s) and ``|f^R| = normal`` (N).

    ``inv_v0`` is ``1 / v0`` (s/m); ``mu_a = mu_d(eps)``.
    """
    return friction_coefficient(w, mu_a, mu_s, mu_d, inv_v0, eps) * normal


#: :func:`exp_near` is exact to rounding for ``|x|`` below this
EXP_NEAR = 0.05


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def exp_near(x):
    """``exp(x)`` for ``|x| < EXP_NEAR`` by its Taylor series to ``x^10/10!``
    (truncation below 2e-22 relative): no call and no branch, so that a loop of
    them vectorises (:mod:`singingbowl.lanes`)."""
    return 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (1.0 / 120.0 + x * (
        1.0 / 720.0 + x * (1.0 / 5040.0 + x * (1.0 / 40320.0 + x * (1.0 / 362880.0 + x * (1.0 / 3628800.0))))))))))


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def sliding_newton(u, target, ex, b_alpha, beta_s, mu_s, mu_d, dmu, inv_v0, eps):
    """One Newton step of the sliding branch of :func:`solve_contact_friction`.

    Solves ``(u - target)(1 - m beta_s) + b_alpha m = 0`` for the slip speed ``u = |w|``
    (m/s), ``m = mu_D + (mu_S - mu_D) ex`` with ``ex = exp(-u / v0)`` given.

    Returns
    -------
    (u_1, du, m, dm, settled)
        The next ``u`` (at least ``eps``), the step taken, the coefficient and its slope
        at ``u`` (``dmu = (mu_S - mu_D) / v0``), and whether the step settles it: Newton's
        next correction, about ``f'' du^2 / 2 f'``, is below 1e-14 of ``u`` and ``du``
        below 1e-6 of it (then ``m - dm du`` is the coefficient to first order).
    """
    m = mu_d + (mu_s - mu_d) * ex
    dm = -dmu * ex
    x = u - target
    f = x * (1.0 - m * beta_s) + b_alpha * m
    df = (1.0 - m * beta_s) - x * dm * beta_s + b_alpha * dm
    df = 0.5 if df < 0.5 else df
    du = f / df
    u1 = u - du
    u1 = eps if u1 < eps else u1
    settled = (0.5 * b_alpha * dmu * inv_v0 * ex * du * du <= 1e-14 * u1 * df) & (abs(du) <= 1e-6 * u1)
    return u1, du, m, dm, settled


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def sliding_exp(u, target, e_t, inv_v0):
    """``exp(-u / v0)`` near the no-friction slip ``target`` (``e_t = exp(-target / v0)``) by
    :func:`exp_near`, and whether the series holds there (else the
    caller takes ``math.exp``)."""
    x = (target - u) * inv_v0
    return e_t * exp_near(x), abs(x) < EXP_NEAR


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def slides(a_w, b_w, alpha, beta, mu_a, eps):
    """Whether the solve's root is in the sliding branch (``|w| > eps``), decided from
    ``r(+-eps)``: ``(slides, sign of w, beta sign(w))``."""
    sgn = 1.0 if a_w > 0.0 else -1.0
    beta_s = beta * sgn
    return (sgn * a_w - eps) * (1.0 - mu_a * beta_s) > b_w * mu_a * alpha, sgn, beta_s


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def forces_from_coefficient(m, alpha, beta):
    """``(f^T, f_c)`` from the signed friction coefficient ``m``: ``f^T = m alpha / (1 - m beta)``,
    ``f_c = alpha + beta f^T`` (N)."""
    ft = m * alpha / (1.0 - m * beta)
    return ft, alpha + beta * ft


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def solve_contact_friction(a_w, b_w, alpha, beta, mu_a, mu_s, mu_d, inv_v0, eps):
    """Solve the implicit step's contact and friction forces together.

    The end-of-step slip and the contact force are affine in the friction
    force ``f^T`` (because the modal step is exact with the forces held)::

        w   = a_w - b_w f^T                (b_w > 0, (m/s)/N)
        f_c = alpha + beta f^T             (contact force magnitude, N)
        f^T = m(w) f_c                     (m: signed friction coefficient)

    so ``f^T = m alpha / (1 - m beta)`` and one scalar equation in ``w`` is
    left, ``r(w) = w + b_w m(w) alpha / (1 - m(w) beta) - a_w = 0``, with ``r``
    increasing (by orders of magnitude of margin for bowls), so its root is
    unique. The branch is decided first from ``r(+-eps)``; pseudo-adherence
    is then (nearly) linear; sliding is solved by Newton on
    ``(u - |a_w|)(1 - m beta') + b_w alpha m = 0`` (no division inside ``r``),
    from the no-friction slip: two iterations and one ``exp`` in practice (the
    second step's ``exp`` is the first one's times a series, :func:`exp_near`).

    Parameters
    ----------
    a_w, b_w : float
        Slip with no friction force (m/s) and its compliance ((m/s)/N).
    alpha, beta : float
        Contact force with no friction force (N) and its slope (1).
    mu_a, mu_s, mu_d : float
        Adherence coefficient ``mu_d(eps)``, static and dynamic coefficients.
    inv_v0 : float
        1 / v0, s/m.
    eps : float
        Regularisation speed, m/s.

    Returns
    -------
    (float, float, float)
        Slip ``w`` (m/s), friction force ``f^T`` (N) and contact force
        ``f_c`` (N, >= 0) on the bowl.
    """
    if alpha <= 0.0:
        return a_w, 0.0, 0.0
    slide, sgn, beta_s = slides(a_w, b_w, alpha, beta, mu_a, eps)
    if slide:
        # sliding, u = |w| > eps. One exp() at the no-friction slip; the
        # Newton corrections d = target - u are small (b_w alpha mu, about
        # 1e-3 of u), so exp(-u/v0) = e_t exp(d/v0) with the series of
        # exp_near; a full exp() when d/v0 is not small.
        target = sgn * a_w
        u = target
        dmu = (mu_s - mu_d) * inv_v0
        b_alpha = b_w * alpha
        e_t = math.exp(-target * inv_v0)
        m = mu_d
        for _ in range(30):
            ex, near = sliding_exp(u, target, e_t, inv_v0)
            if not near:
                ex = math.exp(-u * inv_v0)
            u, du, m, dm, settled = sliding_newton(u, target, ex, b_alpha, beta_s, mu_s, mu_d, dmu, inv_v0, eps)
            if settled:
                # the next correction would be below 1e-14 of u (usually after the first
                # iteration): m to first order instead of iterating again
                m -= dm * du
                break
        w = sgn * u
        m = sgn * m
    else:
        # pseudo-adherence, m = k_a w: r(w) = w + b_w k_a w alpha / (1 - k_a w beta)
        k_a = mu_a / eps
        w = a_w / (1.0 + b_w * k_a * alpha)
        if beta != 0.0:
            for _ in range(8):
                den = 1.0 - k_a * w * beta
                dw = (w + b_w * k_a * w * alpha / den - a_w) / (1.0 + b_w * k_a * alpha / (den * den))
                w -= dw
                if abs(dw) <= 1e-12 * (abs(w) + eps):
                    break
        m = k_a * w
    ft, fc = forces_from_coefficient(m, alpha, beta)
    if fc <= 0.0:
        return a_w, 0.0, 0.0
    return w, ft, fc

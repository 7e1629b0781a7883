"""Exact discrete step of a damped linear modal oscillator.

Each modal coordinate obeys ``m q'' + c q' + k q = F`` (Eq. 4 of the seed paper).
With the force ``F`` held constant over a step of length ``h`` (zero-order hold)
the state after the step is known in closed form; no truncation error is made on
the linear part, whatever the step. Only the way the nonlinear contact and
friction forces are held over the step limits the step size
(see :mod:`singingbowl.kernel`).

The coefficients follow ``shared/reference/bowl-data.md`` section 5::

    q[i+1]  = a  q[i] + b  v[i] + g  F[i]       g  = (1 - a) / k
    v[i+1]  = ap q[i] + bp v[i] + gv F[i]       gv = -ap / k
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def exact_step(coef, i, omega, zeta, mass, h):
    """Write the zero-order-hold step coefficients of one mode into ``coef[0:6, i]``
    (rows ``a, b, ap, bp, g, gv``, as :func:`step_coefficients`); returns its stiffness
    ``k = m omega^2`` (N/m).

    The one place they are computed: :func:`step_coefficients` (a bowl's rows),
    the audio block's pitch bend and the plugin's rows at the host's sample rate all
    call it, so that they agree to the bit. Units: ``omega`` rad/s, ``mass`` kg, ``h`` s."""
    k = mass * (omega * omega)
    root = math.sqrt(1.0 - zeta * zeta)
    omega_d = omega * root
    e = math.exp(-zeta * omega * h)
    s = math.sin(omega_d * h)
    co = math.cos(omega_d * h)
    r = zeta / root
    a = e * (r * s + co)
    ap = -e * omega * s / root
    coef[0, i] = a
    coef[1, i] = e * s / omega_d
    coef[2, i] = ap
    coef[3, i] = e * (co - r * s)
    coef[4, i] = (1.0 - a) / k
    coef[5, i] = -ap / k
    return k


@njit(cache=True, error_model="numpy")
def _step_all(omega, zeta, mass, h, out):
    for i in range(omega.shape[0]):
        exact_step(out, i, omega[i], zeta[i], mass[i], h)


def step_coefficients(omega, zeta, mass, h):
    """Zero-order-hold step coefficients for a set of modal oscillators.

    Parameters
    ----------
    omega : array_like
        Undamped angular frequencies, rad/s (> 0).
    zeta : array_like
        Damping ratios, dimensionless, ``0 <= zeta < 1``.
    mass : array_like
        Modal masses, kg (> 0).
    h : float
        Step, s (> 0).

    Returns
    -------
    np.ndarray [shape=(6, N)]
        Rows ``a, b, ap, bp, g, gv`` as in the module docstring; units
        ``1, s, 1/s, 1, m/N, m/(N s)`` (computed by :func:`exact_step`).
    """
    omega = np.ascontiguousarray(omega, dtype=np.float64).ravel()
    zeta = np.ascontiguousarray(zeta, dtype=np.float64).ravel()
    mass = np.ascontiguousarray(mass, dtype=np.float64).ravel()
    if np.any(omega <= 0) or np.any(zeta < 0) or np.any(zeta >= 1) or np.any(mass <= 0):
        raise ValueError("step_coefficients needs omega > 0, 0 <= zeta < 1, mass > 0")
    if not h > 0:
        raise ValueError(f"step h must be > 0 s, got {h!r}")
    out = np.empty((6, omega.shape[0]))
    _step_all(omega, zeta, mass, float(h), out)
    return out


def free_response(q0, v0, omega, zeta, t):
    """Analytic free decay of ``q'' + 2 zeta omega q' + omega^2 q = 0``.

    Parameters
    ----------
    q0, v0 : float
        Initial displacement (m) and velocity (m/s).
    omega, zeta : float
        Undamped angular frequency (rad/s) and damping ratio (< 1).
    t : np.ndarray
        Times, s.

    Returns
    -------
    (np.ndarray, np.ndarray)
        Displacement (m) and velocity (m/s) at ``t``.
    """
    wd = omega * np.sqrt(1 - zeta**2)
    sig = zeta * omega
    e = np.exp(-sig * t)
    c1 = q0
    c2 = (v0 + sig * q0) / wd
    q = e * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    v = e * ((-sig * c1 + wd * c2) * np.cos(wd * t) + (-sig * c2 - wd * c1) * np.sin(wd * t))
    return q, v

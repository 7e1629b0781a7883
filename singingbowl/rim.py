"""Operations on one bowl's state vector, compiled: the one copy of each.

The kernel, the instrument's block and :class:`singingbowl.engine.BowlEngine`
all use these (the engine calls them from Python), so that the rim
displacement, the modal energy and the reset are written once, with the
offsets of :class:`singingbowl.layout.StateLayout`.
"""

from __future__ import annotations

import math

from numba import njit

from .cache_guard import ensure_fresh_cache

ensure_fresh_cache()

from .layout import C_MASS, C_STIFF, state_layout_jit  # noqa: E402
from .numba_flags import FASTMATH  # noqa: E402


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def unit_phasor(c, s):
    """The contact phasor ``(c, s)`` scaled to unit length (each sample's end)."""
    norm = 1.0 / math.sqrt(c * c + s * s)
    return c * norm, s * norm


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def nearer_unit_phasor(c, s):
    """A per-order phasor ``(c, s)`` one Newton step towards unit length
    (``|z|^2 = 1 + e -> 1 + O(e^2)``; each sample's end)."""
    fix = 1.5 - 0.5 * (c * c + s * s)
    return c * fix, s * fix


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _at_contact(state, n, first_a, first_b):
    """Sum over the modes of a family-A block times cos n theta_c plus the
    family-B block times sin n theta_c (the radial shapes at the contact)."""
    L = state_layout_jit(n)
    y = 0.0
    for i in range(n):
        y += state[first_a + i] * state[L.cos_n + i] + state[first_b + i] * state[L.sin_n + i]
    return y


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def rim_displacement(state, n):
    """Radial rim displacement Y^R at the contact angle, m.

    Parameters
    ----------
    state : np.ndarray [shape=(6N+4,)]
        A bowl's state vector.
    n : int
        Mode pairs N.
    """
    L = state_layout_jit(n)
    return _at_contact(state, n, L.qa, L.qb)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def rim_velocity(state, n):
    """Radial rim velocity at the contact angle (fixed-frame partial derivative), m/s."""
    L = state_layout_jit(n)
    return _at_contact(state, n, L.va, L.vb)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def modal_energy(state, coef, n):
    """Kinetic plus strain energy of the bowl's modes, J.

    ``coef`` is the kernel's coefficient array ``(2, N_COEF_ROWS, N)`` (rows
    ``C_MASS`` in kg and ``C_STIFF`` in N/m).
    """
    L = state_layout_jit(n)
    e = 0.0
    for i in range(n):
        qa = state[L.qa + i]
        va = state[L.va + i]
        qb = state[L.qb + i]
        vb = state[L.vb + i]
        e += (coef[0, C_MASS, i] * va * va + coef[0, C_STIFF, i] * qa * qa
              + coef[1, C_MASS, i] * vb * vb + coef[1, C_STIFF, i] * qb * qb)
    return 0.5 * e


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def reset_state(state, n):
    """Bowl and puja at rest, puja at Z = 0, contact angle 0."""
    L = state_layout_jit(n)
    for i in range(L.size):
        state[i] = 0.0
    state[L.cos_c] = 1.0
    for i in range(n):
        state[L.cos_n + i] = 1.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def place_puja(state, n, offset_m, speed_m_per_s):
    """Puja ``offset_m`` off the rim's surface at the contact (m, signed: + outward)
    moving at ``speed_m_per_s`` (m/s, + outward)."""
    L = state_layout_jit(n)
    state[L.z] = rim_displacement(state, n) + offset_m
    state[L.zdot] = speed_m_per_s


@njit(cache=True, error_model="numpy")
def set_contact_angle(state, n, orders, theta):
    """Contact angle theta_c (rad) and its per-order phasors."""
    L = state_layout_jit(n)
    state[L.cos_c] = math.cos(theta)
    state[L.sin_c] = math.sin(theta)
    for i in range(n):
        state[L.cos_n + i] = math.cos(orders[i] * theta)
        state[L.sin_n + i] = math.sin(orders[i] * theta)

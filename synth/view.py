"""What a window shows of the sounding bowls, read from the block's arrays by compiled code.

:func:`view_snapshot` writes one float64 array that a window draws from: per voice, whether it
sounds, where its stick is and on which side, and the orientation of the mode pattern it sings
(the (n,0) pair with the most energy: its antinodes); and how many voices sound. The plugin's DSP
calls it (``sb_view``, :mod:`singingbowl.synth.plugin.dsp`) only while a window is open, and hands the
copy to the window through a lock-free channel; it reads the arrays and writes only ``out``.

Layout of ``out`` (:func:`view_length`): :data:`N_VIEW_GLOBAL` global values (``VG_*``), then
:data:`N_VIEW_FIELDS` values per voice (``VF_*``) for each voice in order.

The pattern's orientation: a mode pair (q_A, q_B) of order n puts the radial rim displacement
q_A cos(n theta) + q_B sin(n theta). Over a period the pair traces an ellipse in the (q_A, q_B)
plane (q and v/omega as its two phases); its principal axis at angle alpha is the standing wave
with the most amplitude, whose antinodes are at theta = alpha / n + k pi / n (k = 0 .. 2n - 1).
Angles are the bowl's frame (the modal coordinates' and the contact angle's), rad.
"""

from __future__ import annotations

import math

from numba import njit

from singingbowl.layout import C_MASS, C_STIFF, P_RADIUS, P_SIDE, state_layout_jit

from .commands import K_FORCE, K_ON_RIM, K_PRESSED, K_SPEED

#: global values: how many voices sound
(VG_SOUNDING,) = range(1)
N_VIEW_GLOBAL = 1
#: per-voice values, in order
VIEW_FIELDS = (
    ("active", "1: the voice sounds (its stick is pressed or its modes hold more than SILENT_J)"),
    ("pressed", "1: the player holds the stick to the rim"),
    ("on_rim", "1: the stick is on the rim (pushing), 0: lifted"),
    ("side", "+1: the stick rubs outside, -1: inside"),
    ("contact_rad", "the contact angle theta_c, rad"),
    ("order", "n of the mode pair with the most energy"),
    ("pattern_rad", "the orientation of that pair's standing wave: an antinode's angle, rad"),
    ("level_db", "the modal energy, dB re 1 J"),
    ("radius_m", "the bowl's rim radius R, m"),
    ("force_n", "the stick's normal force, N"),
    ("speed_m_s", "the stick's speed round the rim, m/s"),
)
(VF_ACTIVE, VF_PRESSED, VF_ON_RIM, VF_SIDE, VF_CONTACT, VF_ORDER, VF_PATTERN, VF_LEVEL_DB, VF_RADIUS, VF_FORCE,
 VF_SPEED) = range(len(VIEW_FIELDS))
N_VIEW_FIELDS = len(VIEW_FIELDS)
#: modal energy below which a voice without a pressed stick is silent, J (about -100 dB re 1 J)
SILENT_J = 1e-10


@njit(cache=True)
def view_length(voices):
    """Length of the view array of ``voices`` voices (compiled: the plugin's entry sizes its array with it)."""
    return N_VIEW_GLOBAL + voices * N_VIEW_FIELDS


@njit(cache=True, error_model="numpy")
def pattern_of(state, coef, orders, n):
    """``(i, alpha / n_i, energy)``: the mode pair with the most energy (its index), the orientation of its
    standing wave (an antinode, rad) and the modes' whole energy (J)."""
    L = state_layout_jit(n)
    best = -1.0
    k = 0
    total = 0.0
    for i in range(n):
        qa = state[L.qa + i]
        va = state[L.va + i]
        qb = state[L.qb + i]
        vb = state[L.vb + i]
        e = 0.5 * (coef[0, C_MASS, i] * va * va + coef[0, C_STIFF, i] * qa * qa
                   + coef[1, C_MASS, i] * vb * vb + coef[1, C_STIFF, i] * qb * qb)
        total += e
        if e > best and orders[i] > 0:
            best = e
            k = i
    m = 0.5 * (coef[0, C_MASS, k] + coef[1, C_MASS, k])
    stiff = 0.5 * (coef[0, C_STIFF, k] + coef[1, C_STIFF, k])
    w = math.sqrt(stiff / m) if m > 0.0 and stiff > 0.0 else 1.0
    qa = state[L.qa + k]
    va = state[L.va + k] / w
    qb = state[L.qb + k]
    vb = state[L.vb + k] / w
    m00 = qa * qa + va * va
    m11 = qb * qb + vb * vb
    m01 = qa * qb + va * vb
    alpha = 0.5 * math.atan2(2.0 * m01, m00 - m11)
    order = orders[k] if orders[k] > 0 else 1
    return k, alpha / order, total


@njit(cache=True, error_model="numpy")
def view_snapshot(a, out):
    """The view of the voices in ``a`` (:class:`singingbowl.synth.arrays.BlockArrays`) into ``out``
    (:func:`view_length` of the voices, or more). Reads the arrays, writes only ``out``."""
    voices = a.states.shape[0]
    n = a.orders.shape[1]
    L = state_layout_jit(n)
    sounding = 0
    for v in range(voices):
        st = a.states[v]
        k, pattern, energy = pattern_of(st, a.coefs[v], a.orders[v], n)
        pressed = a.ctrl[v, K_PRESSED] > 0.5
        active = pressed or energy > SILENT_J
        if active:
            sounding += 1
        o = N_VIEW_GLOBAL + v * N_VIEW_FIELDS
        out[o + VF_ACTIVE] = 1.0 if active else 0.0
        out[o + VF_PRESSED] = 1.0 if pressed else 0.0
        out[o + VF_ON_RIM] = 1.0 if a.ctrl[v, K_ON_RIM] > 0.5 else 0.0
        out[o + VF_SIDE] = 1.0 if a.params[v, P_SIDE] >= 0.0 else -1.0
        out[o + VF_CONTACT] = math.atan2(st[L.sin_c], st[L.cos_c])
        out[o + VF_ORDER] = float(a.orders[v, k])
        out[o + VF_PATTERN] = pattern
        out[o + VF_LEVEL_DB] = 10.0 * math.log10(energy) if energy > 1e-30 else -300.0
        out[o + VF_RADIUS] = a.params[v, P_RADIUS]
        out[o + VF_FORCE] = a.ctrl[v, K_FORCE]
        out[o + VF_SPEED] = a.ctrl[v, K_SPEED]
    out[VG_SOUNDING] = float(sounding)

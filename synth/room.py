"""The room: early reflections and a feedback-delay-network tail, added to the instrument's output.

Off by default: a sound designer usually adds the room of the mix. ``small`` (a treated room, RT60
0.6 s) and ``hall`` (RT60 2.2 s) add, to the dry signal:

- early reflections: 6 taps per channel, 7-37 ms, from the walls and floor of a shoebox room,
  with levels falling as 1/distance;
- a tail: an 8-line feedback delay network (Jot), delays of 1009-3203 samples at 48 kHz
  (scaled with the rate; mutually prime), a Householder feedback matrix (lossless, every line
  feeds every other), and per line a gain for the room's RT60 at low frequencies with a one-pole
  low-pass that makes the highs decay faster (air and walls absorb them), fed from both
  channels and read out with two orthogonal sign patterns, so that the tail is decorrelated
  between the channels and sums to mono without a comb.

The room's level (``wet``, relative to the dry signal) is the room's own (:data:`ROOMS`) times
``10 ** (level_db / 20)``. Everything here is compiled and allocation-free, on arrays sized for the
highest rate served (:func:`room_sizes`), so that ``render --room`` (:class:`singingbowl.synth.offline.
room.Room`) and the plugin (its Room parameters, computed for the host's rate at activation) run the
same code: one source of truth. The state streams: a render in blocks equals one in one piece.

Arrays (float64): ``lines`` (8, line capacity), ``history`` (2, history capacity) and ``state``
(:data:`N_STATE`, the offsets ``R_*`` below).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: the kinds, in the order of the plugin's Room list (0: none)
ROOM_KINDS = ("none", "small", "hall")
#: RT60 at low frequencies (s), RT60 at high frequencies (s), wet level, early-reflection scale
ROOMS = {
    "small": (0.6, 0.3, 0.25, 0.6),
    "hall": (2.2, 1.2, 0.35, 1.6),
}
_ROOM_TABLE = np.array([[0.0, 0.0, 0.0, 0.0]] + [list(ROOMS[k]) for k in ROOM_KINDS[1:]])
_DELAYS_48K = np.array([1009, 1279, 1543, 1777, 2113, 2423, 2767, 3203], dtype=np.float64)
_EARLY_MS = np.array([[7.1, 11.3, 16.9, 21.7, 29.3, 36.1], [8.3, 12.7, 15.1, 23.9, 27.7, 34.3]])
#: how long a change of the room's level glides (a one-pole, s); a change of kind fades the room out
#: over about five of these, clears it and fades the new one in
LEVEL_GLIDE_S = 0.010
#: below this the fading room counts as out (its lines are cleared, the new kind set up)
_OUT = 1e-4

# offsets into ``state``
R_DELAY = 0  # 8 line lengths, samples
R_POS = 8  # 8 write positions
R_GAIN = 16  # 8 gains for RT60 at low frequencies
R_POLE = 24  # 8 low-pass poles
R_LP = 32  # 8 low-pass states
R_OUT = 40  # 8 line outputs (scratch)
R_EARLY_DELAY = 48  # 2 x 6 early-reflection delays, samples
R_EARLY_GAIN = 60  # 2 x 6 early-reflection gains
R_HPOS = 72  # history write position
R_KIND = 73  # the kind set up (index of ROOM_KINDS)
R_WANT = 74  # the kind asked for (a change fades the room out first)
R_WET = 75  # the wet level now
R_WET_T = 76  # the wet level asked for (the kind's own times the level)
R_LEVEL = 77  # the level, linear (10 ** (level_db / 20))
R_GLIDE = 78  # one-pole coefficient of the wet level's glide, a sample
R_RATE = 79  # the rate set up, Hz
R_LEVEL_DB = 80  # the level asked for, dB re the kind's own
R_FED = 81  # 1: the room has taken samples since it was set up (0: a change applies at once)
N_STATE = 82


def room_sizes(rate_max: float) -> tuple:
    """``(line capacity, history capacity)`` in samples for rates up to ``rate_max`` (Hz)."""
    lines = int(round(_DELAYS_48K.max() * rate_max / 48000.0)) + 1
    hist = int(round(_EARLY_MS.max() * max(r[3] for r in ROOMS.values()) * rate_max / 1000.0)) + 2
    return lines, hist


def new_room(rate_max: float) -> tuple:
    """Zeroed ``(lines, history, state)`` for rates up to ``rate_max`` (Hz)."""
    lines, hist = room_sizes(rate_max)
    return np.zeros((8, lines)), np.zeros((2, hist)), np.zeros(N_STATE)


@njit(cache=True, error_model="numpy")
def _set_up(lines, history, state, kind, rate):
    """The room of ``kind`` at ``rate`` (Hz): coefficients, and its lines and history cleared."""
    rt_low, rt_high, wet, early_scale = (_ROOM_TABLE[kind, 0], _ROOM_TABLE[kind, 1], _ROOM_TABLE[kind, 2],
                                         _ROOM_TABLE[kind, 3])
    state[R_KIND] = kind
    state[R_RATE] = rate
    for i in range(8):
        d = max(1.0, float(round(_DELAYS_48K[i] * rate / 48000.0)))
        state[R_DELAY + i] = d
        state[R_POS + i] = 0.0
        state[R_LP + i] = 0.0
        if kind > 0:
            # the gain that makes the line decay by 60 dB in rt_low, and a one-pole low-pass whose
            # high-frequency gain gives rt_high (g_high = g_low * (1 - a) / (1 + a) at Nyquist)
            seconds = d / rate
            g_low = 10.0 ** (-3.0 * seconds / rt_low)
            g_high = 10.0 ** (-3.0 * seconds / rt_high)
            ratio = g_high / g_low
            state[R_GAIN + i] = g_low
            state[R_POLE + i] = (1.0 - ratio) / (1.0 + ratio)
        else:
            state[R_GAIN + i] = 0.0
            state[R_POLE + i] = 0.0
    for c in range(2):
        for k in range(6):
            ms = _EARLY_MS[c, k]
            state[R_EARLY_DELAY + 6 * c + k] = float(round(ms * early_scale * rate / 1000.0))
            state[R_EARLY_GAIN + 6 * c + k] = 0.6 * 7.0 / (ms * early_scale + 1.0)
    state[R_HPOS] = 0.0
    state[R_FED] = 0.0
    for i in range(lines.shape[0]):  # element by element: no temporary array (the plugin allocates nothing)
        for k in range(lines.shape[1]):
            lines[i, k] = 0.0
    for i in range(history.shape[0]):
        for k in range(history.shape[1]):
            history[i, k] = 0.0
    state[R_WET_T] = wet * state[R_LEVEL]


@njit(cache=True, error_model="numpy")
def room_set(lines, history, state, kind, level_db, rate):
    """Ask for the room ``kind`` (index of :data:`ROOM_KINDS`) at ``level_db`` (dB re the kind's own
    level) at ``rate`` (Hz). At a new rate, when the room is silent (its wet level 0) or before it has
    taken a sample, it is set up at once (its lines cleared); a new kind while one sounds fades the old
    out first (:func:`room_block`), a new level glides. Returns 0, or -1 for a kind or level out of range
    (nothing changed)."""
    if not (kind >= 0 and kind < len(ROOM_KINDS)) or not (level_db >= -120.0 and level_db <= 40.0):
        return -1
    state[R_LEVEL_DB] = level_db
    state[R_LEVEL] = 10.0 ** (level_db / 20.0)
    state[R_GLIDE] = 1.0 - math.exp(-1.0 / (LEVEL_GLIDE_S * rate))
    state[R_WANT] = kind
    if rate != state[R_RATE] or state[R_WET] == 0.0 or state[R_FED] == 0.0:
        _set_up(lines, history, state, kind, rate)
        state[R_WET] = state[R_WET_T]
    elif kind != state[R_KIND]:
        state[R_WET_T] = 0.0  # fade out, then set up the new kind (room_block)
    else:
        state[R_WET_T] = _ROOM_TABLE[kind, 2] * state[R_LEVEL]
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def _room_sample(left, right, lines, history, state, size):
    """One frame through the room: ``(left, right)`` with it added."""
    h = int(state[R_HPOS])
    history[0, h] = left
    history[1, h] = right
    # early reflections: each channel hears the other's side too, weaker
    e0 = 0.0
    e1 = 0.0
    for k in range(6):
        d0 = int(state[R_EARLY_DELAY + k])
        d1 = int(state[R_EARLY_DELAY + 6 + k])
        e0 += state[R_EARLY_GAIN + k] * (history[0, (h - d0) % size] + 0.5 * history[1, (h - d0) % size])
        e1 += state[R_EARLY_GAIN + 6 + k] * (history[1, (h - d1) % size] + 0.5 * history[0, (h - d1) % size])
    state[R_HPOS] = (h + 1) % size
    # the tail: read every line, damp it, mix by the Householder matrix (I - 2/8 J), feed back
    total = 0.0
    for i in range(8):
        y = lines[i, int(state[R_POS + i])]
        pole = state[R_POLE + i]
        state[R_LP + i] = (1.0 - pole) * y + pole * state[R_LP + i]
        state[R_OUT + i] = state[R_GAIN + i] * state[R_LP + i]
        total += state[R_OUT + i]
    t0 = 0.0
    t1 = 0.0
    feed = 0.5 * (e0 + e1) * 0.5
    for i in range(8):
        out = state[R_OUT + i]
        t0 += out
        # the right channel's read-out signs (+ - + - + + - -): orthogonal to the left's (all +)
        t1 += (-out) if (i == 1 or i == 3 or i == 6 or i == 7) else out
        p = int(state[R_POS + i])
        lines[i, p] = out - 0.25 * total + feed
        state[R_POS + i] = float((p + 1) % int(state[R_DELAY + i]))
    wet = state[R_WET]
    return left + wet * (e0 * 0.5 + 0.35 * t0), right + wet * (e1 * 0.5 + 0.35 * t1)


@njit(cache=True, error_model="numpy", inline="always")
def _glide(lines, history, state):
    """The wet level one sample along its glide; a room faded out for a new kind is set up."""
    wet, target = state[R_WET], state[R_WET_T]
    if wet != target:
        wet += state[R_GLIDE] * (target - wet)
        if abs(target - wet) < 1e-12:
            wet = target
        state[R_WET] = wet
    if state[R_WANT] != state[R_KIND] and wet < _OUT * max(1e-30, _ROOM_TABLE[int(state[R_KIND]), 2]):
        _set_up(lines, history, state, int(state[R_WANT]), state[R_RATE])
        state[R_WET] = 0.0  # the new kind fades in from silence


@njit(cache=True, error_model="numpy")
def room_block(x, channels, lines, history, state):
    """``x`` (channels x samples, float64) with the room added, in place (``channels`` 1 or 2: a mono
    signal feeds both sides and hears the left). Nothing is done while the room is none and silent."""
    if state[R_KIND] == 0.0 and state[R_WANT] == 0.0 and state[R_WET] == 0.0:
        return
    size = history.shape[1]
    if x.shape[1] > 0:
        state[R_FED] = 1.0
    for j in range(x.shape[1]):
        _glide(lines, history, state)
        left = x[0, j]
        right = x[1, j] if channels > 1 else left
        a, b = _room_sample(left, right, lines, history, state, size)
        x[0, j] = a
        if channels > 1:
            x[1, j] = b


@njit(cache=True, error_model="numpy")
def room_frames(out, frames, lines, history, state):
    """``out`` (>= frames x channels, float32, interleaved: the plugin's buffer) with the room added, in
    place, as :func:`room_block` adds it to the same samples in float64."""
    if state[R_KIND] == 0.0 and state[R_WANT] == 0.0 and state[R_WET] == 0.0:
        return
    channels = out.shape[1]
    size = history.shape[1]
    if frames > 0:
        state[R_FED] = 1.0
    for j in range(frames):
        _glide(lines, history, state)
        left = np.float64(out[j, 0])
        right = np.float64(out[j, 1]) if channels > 1 else left
        a, b = _room_sample(left, right, lines, history, state, size)
        out[j, 0] = np.float32(a)
        if channels > 1:
            out[j, 1] = np.float32(b)

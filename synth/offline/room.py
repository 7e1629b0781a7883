"""An optional room for offline renders: early reflections and a feedback-delay-network tail.

Off by default (``--room none``): a sound designer usually adds the room of the mix. ``--room
small`` (a treated room, RT60 0.6 s) and ``--room hall`` (RT60 2.2 s) add, to the dry signal:

- early reflections: 6 taps per channel, 7-37 ms, from the walls and floor of a shoebox room,
  with levels falling as 1/distance;
- a tail: an 8-line feedback delay network (Jot), delays of 1009-3203 samples at 48 kHz
  (scaled with the rate; mutually prime), a Householder feedback matrix (lossless, every line
  feeds every other), and per line a gain for the room's RT60 at low frequencies with a one-pole
  low-pass that makes the highs decay faster (air and walls absorb them), fed from both
  channels and read out with two orthogonal sign patterns, so that the tail is decorrelated
  between the channels and sums to mono without a comb.

``wet`` is the level of the room (reflections and tail) relative to the dry signal. Streaming:
:class:`Room` keeps its lines between blocks, so a render in blocks equals one in one piece.
"""

from __future__ import annotations


import numpy as np
from numba import njit

ROOMS = {  # RT60 at low frequencies (s), RT60 at high frequencies (s), wet level, early-reflection scale
    "small": (0.6, 0.3, 0.25, 0.6),
    "hall": (2.2, 1.2, 0.35, 1.6),
}
_DELAYS_48K = (1009, 1279, 1543, 1777, 2113, 2423, 2767, 3203)
_EARLY_MS = ((7.1, 11.3, 16.9, 21.7, 29.3, 36.1), (8.3, 12.7, 15.1, 23.9, 27.7, 34.3))


class Room:
    """A room of the kind ``name`` (:data:`ROOMS`) at ``sample_rate`` for ``channels`` (1 or 2) channels."""

    def __init__(self, name: str, sample_rate: float, channels: int):
        if name not in ROOMS:
            raise ValueError(f"room: must be none or one of {', '.join(ROOMS)}, got {name!r}")
        rt_low, rt_high, wet, early_scale = ROOMS[name]
        fs = float(sample_rate)
        self.channels = int(channels)
        self.delays = np.array([max(1, round(d * fs / 48000.0)) for d in _DELAYS_48K], dtype=np.int64)
        # per line: the gain that makes the line decay by 60 dB in rt_low, and a one-pole low-pass whose
        # high-frequency gain gives rt_high (g_high = g_low * (1 - a) / (1 + a) at Nyquist)
        seconds = self.delays / fs
        g_low = 10.0 ** (-3.0 * seconds / rt_low)
        g_high = 10.0 ** (-3.0 * seconds / rt_high)
        ratio = g_high / g_low
        self.gain = g_low
        self.pole = (1.0 - ratio) / (1.0 + ratio)
        self.lines = np.zeros((8, int(self.delays.max())))
        self.pos = np.zeros(8, dtype=np.int64)
        self.lp = np.zeros(8)
        taps = [[round(ms * early_scale * fs / 1000.0) for ms in side] for side in _EARLY_MS]
        self.early_delay = np.array(taps, dtype=np.int64)
        self.early_gain = np.array([[0.6 * 7.0 / (ms * early_scale + 1.0) for ms in side] for side in _EARLY_MS])
        self.history = np.zeros((2, int(self.early_delay.max()) + 1))
        self.hpos = np.zeros(1, dtype=np.int64)
        self.wet = wet

    def process(self, block: np.ndarray) -> np.ndarray:
        """``block`` (channels x samples) with the room added, in place; returned."""
        x = np.ascontiguousarray(block, dtype=np.float64)
        _room_block(x, self.channels, self.lines, self.delays, self.pos, self.gain, self.pole, self.lp,
                    self.history, self.hpos, self.early_delay, self.early_gain, self.wet)
        block[...] = x
        return block


@njit(cache=True, error_model="numpy")
def _room_block(x, channels, lines, delays, pos, gain, pole, lp, history, hpos, early_delay, early_gain, wet):
    n = x.shape[1]
    size = history.shape[1]
    signs = (1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0, -1.0)  # the right channel's read-out (orthogonal to all +)
    out = np.empty(8)
    for j in range(n):
        left = x[0, j]
        right = x[1, j] if channels > 1 else left
        h = hpos[0]
        history[0, h] = left
        history[1, h] = right
        # early reflections: each channel hears the other's side too, weaker
        e0 = 0.0
        e1 = 0.0
        for k in range(early_delay.shape[1]):
            e0 += early_gain[0, k] * (history[0, (h - early_delay[0, k]) % size]
                                      + 0.5 * history[1, (h - early_delay[0, k]) % size])
            e1 += early_gain[1, k] * (history[1, (h - early_delay[1, k]) % size]
                                      + 0.5 * history[0, (h - early_delay[1, k]) % size])
        hpos[0] = (h + 1) % size
        # the tail: read every line, damp it, mix by the Householder matrix (I - 2/8 J), feed back
        total = 0.0
        for i in range(8):
            y = lines[i, pos[i]]
            lp[i] = (1.0 - pole[i]) * y + pole[i] * lp[i]
            out[i] = gain[i] * lp[i]
            total += out[i]
        t0 = 0.0
        t1 = 0.0
        feed = 0.5 * (e0 + e1) * 0.5
        for i in range(8):
            t0 += out[i]
            t1 += signs[i] * out[i]
            lines[i, pos[i]] = out[i] - 0.25 * total + feed
            pos[i] = (pos[i] + 1) % delays[i]
        x[0, j] = left + wet * (e0 * 0.5 + 0.35 * t0)
        if channels > 1:
            x[1, j] = right + wet * (e1 * 0.5 + 0.35 * t1)
    return 0

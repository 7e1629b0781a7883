"""How a render ends: the stick lifts, the bowl rings out, a short fade to exact zero.

A render that stops where the playing stops ends on a click (a rub at full level, a
ring cut mid-swing). :func:`natural_end` joins the performance (blocks up to the
lift) and the ring after it (blocks with the puja off the rim), and decides where
the file ends:

- ``tail_s=None`` (the default of the command line, "auto"): the ring goes on until
  a block's peak is :data:`FLOOR_DB` below the peak of the whole render, or
  :data:`TAIL_CAP_S` after the lift, whichever comes first (a large bowl rubbed loud
  rings about a minute to -60 dB); a ring cut by the cap fades over its last
  :data:`CAP_FADE_S`;
- ``tail_s=S``: exactly ``S`` seconds after the end of the playing (0: today's
  exact length);

and in every case the last :data:`FADE_S` of the file are faded out (half a
raised cosine) to exact zero.
"""

from __future__ import annotations

import math

import numpy as np

FLOOR_DB = -60.0  # an automatic tail ends this far below the render's peak
TAIL_CAP_S = 60.0  # an automatic tail lasts at most this long after the lift, s
FADE_S = 0.010  # the fade at the very end, s
CAP_FADE_S = 1.0  # an automatic tail that reaches its cap fades over its last second instead


def fade_window(n: int) -> np.ndarray:
    """``n`` gains from 1 towards 0 (half a raised cosine); the sample after the last would be 0."""
    return 0.5 * (1.0 + np.cos(np.pi * (np.arange(n) + 1.0) / n)) if n > 0 else np.zeros(0)


def natural_end(play, ring, sample_rate, play_frames, tail_s=None, cap_s=TAIL_CAP_S, floor_db=FLOOR_DB,
                fade_s=FADE_S):
    """The blocks of a render with its ending (see the module's text).

    Parameters
    ----------
    play : iterable of np.ndarray [shape=(channels, m)]
        The performance, ``play_frames`` samples in all (blocks may be reused arrays).
    ring : callable
        ``ring()`` gives the blocks after the lift, as many as asked for.
    sample_rate : float
        Hz.
    play_frames : int
        Samples of the performance.
    tail_s : float or None
        Seconds after the performance (None: until ``floor_db`` below the peak, at most ``cap_s``).

    Yields
    ------
    np.ndarray [shape=(channels, m)]
        Blocks in m/s, the last ones faded (a block is scaled in place).
    """
    fade = max(1, int(round(fade_s * sample_rate)))
    cap_fade = min(max(1, int(round(CAP_FADE_S * sample_rate))), max(1, int(round(cap_s * sample_rate))))
    fixed = None if tail_s is None else play_frames + int(round(tail_s * sample_rate))
    cap = play_frames + int(round(cap_s * sample_rate))
    peak = 0.0
    pos = 0

    def faded(block, start, end, length=fade):
        """``block`` (starting at sample ``start``) with a fade of ``length`` samples ending at ``end``."""
        lo = max(start, end - length)
        if lo < start + block.shape[1] and lo < end:
            k = np.arange(lo, min(end, start + block.shape[1]))
            block[:, k - start] *= fade_window(length)[k - (end - length)]
        return block

    for block in play:
        m = block.shape[1]
        if fixed is not None and pos + m > fixed:
            block = block[:, :fixed - pos]
            m = block.shape[1]
        if m:
            peak = max(peak, float(np.max(np.abs(block))))
        end = fixed if fixed is not None else None
        if end is not None:
            block = faded(block, pos, end)
        yield block
        pos += m
        if fixed is not None and pos >= fixed:
            return
    floor = peak * 10 ** (floor_db / 20)
    for block in ring():
        m = block.shape[1]
        stop = fixed if fixed is not None else cap
        if pos + m > stop:
            block = block[:, :stop - pos]
            m = block.shape[1]
        level = float(np.max(np.abs(block))) if m else 0.0
        peak = max(peak, level)
        floor = peak * 10 ** (floor_db / 20)
        last = pos + m >= stop or (fixed is None and level <= floor)
        if fixed is not None:
            block = faded(block, pos, fixed)
        else:
            block = faded(block, pos, cap, cap_fade)  # the ring's last second before the cap
            if last:
                block = faded(block, pos, pos + m, min(fade, m))
        yield block
        pos += m
        if last:
            return


def tail_text(tail_s) -> str:
    """How a tail is described on the command line's closing line."""
    if tail_s is None:
        return f"rings to {FLOOR_DB:.0f} dB re peak, at most {TAIL_CAP_S:g} s"
    return f"rings {tail_s:g} s" if tail_s > 0 else "no ring"


def parse_tail(text: str):
    """``--tail``: ``auto`` (None) or seconds >= 0."""
    if text == "auto":
        return None
    value = float(text)
    if not (math.isfinite(value) and 0 <= value <= 600):
        raise ValueError(text)
    return value

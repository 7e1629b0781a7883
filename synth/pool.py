"""A pool of bowls in stacked arrays, and the thread-safe way to control them.

:class:`VoicePool` holds every array that :func:`synth.block.render_block`
needs. Bowls with fewer modes than the pool's width are padded with inert
modes (zero coefficients: they stay at rest). Control threads call
:meth:`VoicePool.post`; only producers take the lock, the audio block never
does.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from singingbowl import BowlEngine, Listener, load_bowl, load_puja
from singingbowl.engine import DEFAULT_SUBSTEPS, side_sign
from singingbowl.layout import N_DIAG, N_PARAMS, N_WORK_ROWS, P_SIDE, W_INV_N, W_N, state_size
from singingbowl.model import Bowl, Puja

from . import commands as C
from .block import render_block

#: one-pole smoothing times, s
SMOOTHING_S = {"force": 0.010, "speed": 0.030, "gain": 0.010}
LIFT_S = 0.050  # a lift eases the force off over this time before the puja leaves the rim
FADE_S = 0.020  # a voice fades out over this time before a preset load or a panic reset
GAP_M = 0.002  # a lifted puja is held this far off the rim


class VoicePool:
    """Bowls and pujas for ``voices`` voices, stacked for one kernel call per block.

    Parameters
    ----------
    sample_rate : float
        Hz.
    voices : int
        Number of voices (bowls that can sound at once), >= 1.
    max_block : int
        Largest block that :meth:`render` or the audio callback may ask for.
    max_modes : int
        Width of the mode arrays; every preset loaded must have at most this
        many mode pairs.
    listener : Listener, optional
        Listener azimuths (default stereo); the number of output channels.
    substeps : int, optional
        Sub-steps per sample (default: the physics' live setting).
    """

    def __init__(self, sample_rate=48000.0, voices=8, max_block=4096, max_modes=10, listener=None,
                 substeps=None, bowl="inacio-bowl2", puja="soft", side="external"):
        if voices < 1:
            raise ValueError(f"voices: must be >= 1, got {voices!r}")
        if max_block < 1:
            raise ValueError(f"max_block: must be >= 1, got {max_block!r}")
        self.sample_rate = float(sample_rate)
        self.n_voices = int(voices)
        self.max_block = int(max_block)
        self.n_modes = int(max_modes)
        self.substeps = DEFAULT_SUBSTEPS if substeps is None else int(substeps)
        self.listener = listener or Listener()
        self.n_channels = len(self.listener.azimuths_deg)
        nv, n, ch = self.n_voices, self.n_modes, self.n_channels
        self.live = self._empty()
        self.staged = self._empty()
        self.ctrl = np.zeros((nv, C.N_CTRL))
        self.glob = np.zeros(C.N_GLOB)
        self.cmds = np.zeros((C.RING_SIZE, 3))
        self.ring = np.zeros(2, dtype=np.int64)
        self.stats = np.zeros(C.N_STATS, dtype=np.int64)
        self.fbuf = np.zeros((nv, self.max_block))
        self.sbuf = np.zeros((nv, self.max_block))
        self.gbuf = np.zeros((nv, self.max_block))
        self.vout = np.zeros((ch, self.max_block))
        self.mix = np.zeros((ch, self.max_block))
        self.no_diag = np.zeros((N_DIAG, 0))
        self._lock = threading.Lock()
        self.presets = [None] * nv  # (bowl, puja) per voice, as loaded or staged
        fs = self.sample_rate
        g = self.glob
        g[C.G_GAIN_T] = g[C.G_GAIN] = 1.0
        g[C.G_A_FORCE] = 1 - math.exp(-1 / (SMOOTHING_S["force"] * fs))
        g[C.G_A_SPEED] = 1 - math.exp(-1 / (SMOOTHING_S["speed"] * fs))
        g[C.G_A_GAIN] = 1 - math.exp(-1 / (SMOOTHING_S["gain"] * fs))
        g[C.G_LIFT_SAMPLES] = round(LIFT_S * fs)
        g[C.G_FADE_SAMPLES] = round(FADE_S * fs)
        g[C.G_GAP_M] = GAP_M
        g[C.G_CLIP] = 1.0
        bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
        puja = puja if isinstance(puja, Puja) else load_puja(puja)
        for v in range(nv):
            self._fill(self.live, v, bowl, puja, side)
            self._fill(self.staged, v, bowl, puja, side)
            self.presets[v] = (bowl, puja)
            self.ctrl[v, C.K_VGAIN] = self.ctrl[v, C.K_VGAIN_T] = 1.0
            self.ctrl[v, C.K_SIDE_T] = side_sign(side)
            self.ctrl[v, C.K_SPEED_T] = self.ctrl[v, C.K_SPEED] = 0.3
            self.ctrl[v, C.K_FORCE_T] = 3.0
            # puja held just off the rim until the first press
            iz = 4 * n
            self.live["states"][v, iz] = side_sign(side) * GAP_M

    # -- arrays -------------------------------------------------------------
    def _empty(self):
        nv, n, ch = self.n_voices, self.n_modes, self.n_channels
        return {
            "states": np.zeros((nv, state_size(n))),
            "coefs": np.zeros((nv, 2, 15, n)),
            "orders": np.zeros((nv, n), dtype=np.int64),
            "params": np.zeros((nv, N_PARAMS)),
            "works": np.zeros((nv, N_WORK_ROWS, n)),
            "lis_c": np.zeros((nv, ch, n)),
            "lis_s": np.zeros((nv, ch, n)),
        }

    def _fill(self, arrays, v, bowl, puja, side):
        """Write voice ``v``'s preset into ``arrays`` (live or staged), padded."""
        if bowl.n_modes > self.n_modes:
            raise ValueError(f"bowl {bowl.name!r} has {bowl.n_modes} mode pairs; this instrument was prepared "
                             f"for at most {self.n_modes} (max_modes)")
        engine = BowlEngine(bowl, puja, self.sample_rate, substeps=self.substeps, side=side,
                            listener=self.listener)
        m = bowl.n_modes
        a = arrays
        a["coefs"][v] = 0.0
        a["coefs"][v, :, :engine.coef.shape[1], :m] = engine.coef
        last = int(engine.orders[-1])
        a["orders"][v, :m] = engine.orders
        a["orders"][v, m:] = last + 1 + np.arange(self.n_modes - m)
        a["params"][v] = engine.params
        a["works"][v] = 0.0
        a["works"][v, W_N] = a["orders"][v]
        a["works"][v, W_INV_N] = 1.0 / a["orders"][v]
        a["lis_c"][v] = 0.0
        a["lis_s"][v] = 0.0
        a["lis_c"][v, :, :m] = engine.lis_c
        a["lis_s"][v, :, :m] = engine.lis_s
        if arrays is self.live:
            st = a["states"][v]
            st[:] = 0.0
            st[4 * self.n_modes + 2] = 1.0
            st[4 * self.n_modes + 4:5 * self.n_modes + 4] = 1.0

    def args(self):
        """The arrays of :func:`synth.block.render_block`, in order, without out and frames."""
        L, S = self.live, self.staged
        return (L["states"], L["coefs"], L["orders"], L["params"], L["works"], L["lis_c"], L["lis_s"],
                S["coefs"], S["orders"], S["params"], S["works"], S["lis_c"], S["lis_s"],
                self.ctrl, self.glob, self.cmds, self.ring, self.stats, self.fbuf, self.sbuf, self.gbuf,
                self.vout, self.mix)

    # -- control ------------------------------------------------------------
    def post(self, code, voice=-1, value=0.0) -> bool:
        """Queue a command for the next block. Thread-safe for any number of
        producers; never blocks the audio block. Returns False (and counts it)
        when the ring is full."""
        with self._lock:
            written = int(self.ring[0])
            if written - int(self.ring[1]) >= C.RING_SIZE:
                self.stats[C.S_DROPPED] += 1
                return False
            k = written % C.RING_SIZE
            self.cmds[k, 0] = code
            self.cmds[k, 1] = voice
            self.cmds[k, 2] = value
            self.ring[0] = written + 1  # publish after the payload
        return True

    def load_preset(self, voice, bowl, puja, side=None) -> None:
        """Stage a bowl and puja for ``voice`` and ask the block to load them
        (the voice fades out, loads, and is reset)."""
        bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
        puja = puja if isinstance(puja, Puja) else load_puja(puja)
        side = side or ("external" if self.live["params"][voice, P_SIDE] > 0 else "internal")
        with self._lock:
            self._fill(self.staged, voice, bowl, puja, side)
            self.presets[voice] = (bowl, puja)
        self.post(C.CMD_LOAD, voice)

    def set_listener(self, listener: Listener) -> None:
        """New listener azimuths (same channel count) for every voice."""
        if len(listener.azimuths_deg) != self.n_channels:
            raise ValueError(f"listener: the stream has {self.n_channels} channels, "
                             f"got {len(listener.azimuths_deg)} azimuths")
        with self._lock:
            self.listener = listener
            for v, (bowl, _) in enumerate(self.presets):
                c, s = listener.weights(bowl, self.sample_rate)
                self.staged["lis_c"][v] = 0.0
                self.staged["lis_s"][v] = 0.0
                self.staged["lis_c"][v, :, :bowl.n_modes] = c
                self.staged["lis_s"][v, :, :bowl.n_modes] = s
        self.post(C.CMD_LISTENER)

    # -- rendering ----------------------------------------------------------
    def render(self, frames, out=None):
        """Render ``frames`` samples (<= max_block) into ``out`` (frames x channels, float32)."""
        if frames > self.max_block:
            raise ValueError(f"frames: at most max_block = {self.max_block}, got {frames}")
        if out is None:
            out = np.zeros((frames, self.n_channels), dtype=np.float32)
        render_block(*self.args(), out, frames, self.no_diag)
        return out

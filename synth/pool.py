"""A pool of bowls in stacked arrays, and the thread-safe way to control them.

:class:`VoicePool` holds every array that :func:`singingbowl.synth.block.render_block`
needs, and renders through the compiled callback (:mod:`singingbowl.synth.callback`), the same entry as
the real-time stream's. Bowls with fewer modes than the pool's width are padded with inert
modes (zero coefficients: they stay at rest). Control threads call
:meth:`VoicePool.post`; only producers take the lock, the audio block never
does.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
from numba import njit

from singingbowl import BowlEngine, Listener, load_bowl, load_puja
from singingbowl.cache_guard import _PACKAGE, ensure_fresh_cache
from singingbowl.contracts import check_array
from singingbowl.engine import DEFAULT_SUBSTEPS, GAP_M, LIFT_S, side_sign
from singingbowl.layout import N_COEF_ROWS, P_SIDE, W_INV_N, W_N
from singingbowl.model import Bowl, Puja
from singingbowl.rim import place_puja, reset_state, set_contact_angle
from singingbowl.params import BY_ID, one_pole_coefficient

from . import commands as C
from .arrays import allocate, check_block_arrays, dimensions
from .block import hear_at_once
from .callback import OFFLINE, compiled_callback
from .sync import claim_slot, publish_command

# set_rate_controls (compiled, cached) calls params.one_pole_coefficient: Numba's cache follows only this file
_HERE = Path(__file__).resolve().parent
ensure_fresh_cache(_HERE, ("pool",), (_HERE / "pool.py", _HERE / "commands.py", _PACKAGE / "params.py",
                                      _PACKAGE / "engine.py"), "synth-pool")

FADE_S = 0.020  # a voice fades out over this time before a preset load or a panic reset
HAND_GAP_M = 0.005  # a bouncing puja is held within this gap of the rim (the player's hand)
SLOT_WAIT_S = 1.0  # longest a producer waits for a free preset slot


_SMOOTHING_S = (BY_ID["force"].smoothing_s, BY_ID["speed"].smoothing_s, BY_ID["gain"].smoothing_s)


@njit(cache=True, error_model="numpy")
def set_rate_controls(glob, fs):
    """The global controls that depend on the sample rate ``fs`` (Hz): the smoothers' one-pole
    coefficients (force, speed, gain; the ease-on of a press on a ringing bowl) and the lengths
    of a lift and of a fade (samples). The pool's and the plugin's (at the host's rate)."""
    glob[C.G_A_FORCE] = one_pole_coefficient(_SMOOTHING_S[0], fs)
    glob[C.G_A_SPEED] = one_pole_coefficient(_SMOOTHING_S[1], fs)
    glob[C.G_A_GAIN] = one_pole_coefficient(_SMOOTHING_S[2], fs)
    glob[C.G_A_EASE] = one_pole_coefficient(LIFT_S, fs)  # a press on a ringing bowl eases on
    glob[C.G_LIFT_SAMPLES] = round(LIFT_S * fs)
    glob[C.G_FADE_SAMPLES] = round(FADE_S * fs)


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
        self.dims = dimensions(self.n_voices, self.n_modes, self.n_channels, self.max_block)
        self.arrays = allocate(self.dims)
        self._table = None  # the arrays' addresses for the compiled callback: made at the first render
        self._render = None
        a = self.arrays
        self.lock = threading.Lock()  # producers only; the audio block never takes it
        self.drain_when_full = False  # True where the thread that posts also renders (offline)
        self.presets = [None] * self.n_voices  # (bowl, puja) per voice, as loaded or posted
        g = a.glob
        g[C.G_GAIN_T] = g[C.G_GAIN] = 1.0
        set_rate_controls(g, self.sample_rate)
        g[C.G_GAP_M] = GAP_M
        g[C.G_CLIP] = 1.0
        a.azimuths[:] = np.deg2rad(self.listener.azimuths_deg)
        a.pending[:] = -1
        bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
        puja = puja if isinstance(puja, Puja) else load_puja(puja)
        for v in range(self.n_voices):
            self.fill_voice(v, bowl, puja, side)
            self.presets[v] = (bowl, puja)
            a.ctrl[v, C.K_VGAIN] = a.ctrl[v, C.K_VGAIN_T] = 1.0
            a.ctrl[v, C.K_BEND] = 1.0  # unbent
            a.ctrl[v, C.K_SIDE_T] = side_sign(side)
            # a voice rubs its bowl with the bowl's playing defaults until told otherwise
            a.ctrl[v, C.K_SPEED_T] = bowl.play_speed_m_per_s  # the smoothed speed starts at rest
            a.ctrl[v, C.K_FORCE_T] = bowl.play_force_n
        check_block_arrays(self.arrays, self.dims)

    # -- arrays -------------------------------------------------------------
    @property
    def stats(self) -> np.ndarray:
        return self.arrays.stats

    @property
    def ctrl(self) -> np.ndarray:
        return self.arrays.ctrl

    @property
    def glob(self) -> np.ndarray:
        return self.arrays.glob

    def engine_rows(self, bowl, puja, side):
        """A preset as the pool's padded rows: coefs, orders, params, works, weights."""
        if bowl.n_modes > self.n_modes:
            raise ValueError(f"bowl {bowl.name!r} has {bowl.n_modes} mode pairs; this instrument was prepared "
                             f"for at most {self.n_modes} (max_modes)")
        engine = BowlEngine(bowl, puja, self.sample_rate, substeps=self.substeps, side=side,
                            listener=self.listener)
        engine.set_hand_gap(HAND_GAP_M)
        n, m = self.n_modes, bowl.n_modes
        coefs = np.zeros((2, N_COEF_ROWS, n))
        coefs[:, :, :m] = engine.coef
        orders = np.empty(n, dtype=np.int64)
        orders[:m] = engine.orders
        orders[m:] = int(engine.orders[-1]) + 1 + np.arange(n - m)  # inert padding modes
        works = np.zeros_like(self.arrays.works[0])
        works[W_N] = orders
        works[W_INV_N] = 1.0 / orders
        weights = np.zeros(n)
        weights[:m] = self.listener.mode_weights(bowl, self.sample_rate)
        return coefs, orders, engine.params, works, weights

    def fill_voice(self, v, bowl, puja, side):
        """Write voice ``v``'s preset straight into the live arrays (before any
        block runs), the puja held just off the rim until the first press."""
        a = self.arrays
        a.coefs[v], a.orders[v], a.params[v], a.works[v], a.weights[v] = self.engine_rows(bowl, puja, side)
        hear_at_once(a, v)
        reset_state(a.states[v], self.n_modes)
        angle = np.deg2rad(BY_ID["contact_angle"].default)
        a.ctrl[v, C.K_ANGLE] = angle
        set_contact_angle(a.states[v], self.n_modes, a.orders[v], angle)
        place_puja(a.states[v], self.n_modes, side_sign(side) * GAP_M, 0.0)

    # -- control ------------------------------------------------------------
    def post(self, code, voice=-1, value=0.0) -> bool:
        """Queue a command for the next block. Thread-safe for any number of
        producers; never blocks the audio block. Returns False (and counts it)
        when the ring is full."""
        with self.lock:
            ok = publish_command(self.arrays.cmds, self.arrays.ring, float(code), float(voice), float(value))
            if not ok:
                self.arrays.stats[C.S_DROPPED] += 1
        return ok

    def claim_slot(self) -> int:
        """A free preset slot, marked busy (a producer's; the block's once its load is posted). Offline
        the posted loads are applied to free one; live it waits for the block, at most SLOT_WAIT_S."""
        deadline = time.monotonic() + SLOT_WAIT_S
        while True:
            slot = claim_slot(self.arrays.slot_busy)
            if slot >= 0:
                return slot
            if self.drain_when_full:
                self.render(0, self._no_out)  # apply the posted loads: frees replaced slots
            elif time.monotonic() > deadline:
                raise RuntimeError("every preset slot is waiting for the audio thread (is the stream running?)")
            else:
                time.sleep(0.001)

    def load_preset(self, voice, bowl, puja, side=None) -> None:
        """Fill a free preset slot with a bowl and puja for ``voice`` and ask the
        block to load it (the voice fades out, loads, and is reset). The slot is
        the block's from the moment the command is posted until it has loaded
        it, so that a load never reads a half-written preset."""
        if not 0 <= voice < self.n_voices:
            raise ValueError(f"voice: must be 0 to {self.n_voices - 1}, got {voice!r}")
        bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
        puja = puja if isinstance(puja, Puja) else load_puja(puja)
        a = self.arrays
        side = side or ("external" if a.params[voice, P_SIDE] > 0 else "internal")
        rows = self.engine_rows(bowl, puja, side)
        with self.lock:
            slot = self.claim_slot()
            a.slot_coefs[slot], a.slot_orders[slot], a.slot_params[slot], a.slot_works[slot], \
                a.slot_weights[slot] = rows
            self.presets[voice] = (bowl, puja)
            if not publish_command(a.cmds, a.ring, float(C.CMD_LOAD), float(voice), float(slot)):
                a.slot_busy[slot] = 0
                a.stats[C.S_DROPPED] += 1

    def set_listener(self, listener: Listener) -> None:
        """New listener azimuths (same channel count) for every voice."""
        if len(listener.azimuths_deg) != self.n_channels:
            raise ValueError(f"listener: the stream has {self.n_channels} channels, "
                             f"got {len(listener.azimuths_deg)} azimuths")
        self.listener = listener
        for c, az in enumerate(np.deg2rad(listener.azimuths_deg)):
            self.post(C.CMD_LISTENER, c, float(az))

    # -- rendering ----------------------------------------------------------
    @property
    def _no_out(self):
        return np.zeros((0, self.n_channels), dtype=np.float32)

    def render(self, frames, out=None):
        """Render ``frames`` samples (<= max_block) into ``out`` (frames x channels, float32)."""
        if not 0 <= frames <= self.max_block:
            raise ValueError(f"frames: 0 to max_block = {self.max_block}, got {frames}")
        if out is None:
            out = np.zeros((frames, self.n_channels), dtype=np.float32)
        check_array("out", out, (None, self.n_channels), np.float32, writable=True)
        if out.shape[0] < frames:
            raise ValueError(f"out: needs at least {frames} rows, got {out.shape[0]}")
        if self._table is None:
            from .table import address_table

            self._table = address_table(self)  # checked: the compiled code's view of every array is the pool's
            self._render = compiled_callback().ctypes
        rows = out if out.flags.c_contiguous else np.empty((frames, self.n_channels), dtype=np.float32)
        self._render(None, rows.ctypes.data, frames, None, OFFLINE, self._table.ctypes.data)
        if rows is not out:
            out[:frames] = rows[:frames]
        return out

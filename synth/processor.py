"""A plugin-style processor: prepare, process any block, reset, save and restore.

:class:`Processor` follows the contract of JUCE's AudioProcessor:
``prepare(sample_rate, max_block)`` allocates and compiles, ``process(out)``
accepts any block length (zero included) and applies events at their sample
offsets inside the block, ``reset()`` silences every voice, and
``get_state()`` / ``set_state()`` save and restore the whole instrument
(presets and parameters, as a plain dict that TOML or JSON can hold).
Because events are applied at their sample positions and every smoothing and
sequence runs per sample, an offline render does not depend on the block size.
"""

from __future__ import annotations

import threading

import numpy as np

from singingbowl import Listener

from . import commands as C
from .control import Command, ControlError, LoadPreset, SetListener, apply, parse
from singingbowl.params import BY_ID, PARAMETERS
from .pool import VoicePool

STATE_VERSION = 2

# the per-voice parameter a command sets, and how its value is kept
_COMMAND_PARAMETER = {C.CMD_FORCE: "force", C.CMD_SPEED: "speed", C.CMD_SIDE: "side", C.CMD_STRIKE: "strike"}


class Processor:
    """The polyphonic singing-bowl instrument.

    Parameters
    ----------
    voices : int
        Number of bowls that can sound at once.
    bowl, puja : str
        Preset of every voice at start.
    listener : sequence of float, optional
        Listener azimuths, degrees (the output channels; default stereo).
    substeps : int, optional
        Physics sub-steps per sample.
    max_modes : int
        Most mode pairs a preset may have.
    """

    parameters = PARAMETERS

    def __init__(self, voices=8, bowl="inacio-bowl2", puja="soft", listener=None, substeps=None, max_modes=10):
        self.n_voices = int(voices)
        self.bowl, self.puja = bowl, puja
        self.listener = Listener(azimuths_deg=tuple(listener)) if listener is not None else Listener()
        self.substeps = substeps
        self.max_modes = max_modes
        self.pool = None
        self.sample_rate = None
        self.max_block = None
        self._values = {}
        self._lock = threading.RLock()  # control threads (OSC, MIDI) and the host may send at once
        self.live = False

    # -- lifecycle ---------------------------------------------------------
    def prepare(self, sample_rate: float, max_block: int, live: bool = False) -> None:
        """Allocate the voices for ``sample_rate`` (Hz) and blocks up to
        ``max_block`` samples, and compile and warm the block (once per process;
        later calls load it from the cache). ``live``: the audio thread of a
        :class:`singingbowl.synth.stream.RealtimeStream` renders, not the caller."""
        self.sample_rate, self.max_block = float(sample_rate), int(max_block)
        self.pool = VoicePool(self.sample_rate, self.n_voices, self.max_block, self.max_modes, self.listener,
                              self.substeps, self.bowl, self.puja)
        self.pool.drain_when_full = not live
        self.live = live
        self._values = {(p.id, v): p.default for p in PARAMETERS if p.per_voice for v in range(self.n_voices)}
        self._values.update({(p.id, None): p.default for p in PARAMETERS if not p.per_voice})
        for v in range(self.n_voices):
            self._values[("bowl", v)] = self.bowl if isinstance(self.bowl, str) else self.pool.presets[v][0].name
            self._values[("puja", v)] = self.puja if isinstance(self.puja, str) else self.pool.presets[v][1].name
            self._values[("strike", v)] = None  # never struck
            self._values[("force", v)] = float(self.pool.ctrl[v, C.K_FORCE_T])
            self._values[("speed", v)] = float(self.pool.ctrl[v, C.K_SPEED_T])
        self.pool.post(C.CMD_GAIN, -1, 10 ** (BY_ID["gain"].default / 20))
        self.pool.glob[C.G_GAIN] = 10 ** (BY_ID["gain"].default / 20)
        self.pool.render(0)  # compile / load and apply the gain

    def reset(self) -> None:
        """Every voice at rest with the puja lifted; presets and parameters kept."""
        self._require()
        state = self.get_state(vibration=False)
        self.prepare(self.sample_rate, self.max_block, self.live)
        self.set_state(state, apply_now=True)
        for v in range(self.n_voices):
            self.pool.ctrl[v, C.K_PRESSED] = 0.0
            self._values[("contact", v)] = 0.0

    @property
    def n_channels(self) -> int:
        return self.pool.n_channels if self.pool else len(self.listener.azimuths_deg)

    def _require(self):
        if self.pool is None:
            raise RuntimeError("call prepare(sample_rate, max_block) first")

    # -- processing --------------------------------------------------------
    def process(self, out: np.ndarray, events=()) -> np.ndarray:
        """Fill ``out`` (frames x channels, float32) with the next ``len(out)`` samples.

        Parameters
        ----------
        out : np.ndarray [shape=(frames, channels), dtype=float32]
            Any number of frames, 0 included (longer than ``max_block`` is split).
        events : iterable of (int, str or callable, tuple)
            ``(offset, address, args)``: control messages (see
            :mod:`singingbowl.synth.control`) applied at sample ``offset`` of this block
            (0 <= offset <= frames); an ``address`` that is callable is called with
            ``args`` there (:meth:`singingbowl.synth.midi.MidiMapper.feed`).
        """
        self._require()
        frames = out.shape[0]
        if out.ndim != 2 or out.shape[1] != self.n_channels or out.dtype != np.float32:
            raise ValueError(f"out: expected float32 array of shape (frames, {self.n_channels})")
        pos = 0
        for offset, address, args in sorted(events, key=lambda e: e[0]):
            if not 0 <= offset <= frames:
                raise ValueError(f"event offset {offset} outside the block (0 to {frames})")
            self._render(out, pos, offset)
            pos = offset
            if callable(address):
                address(*args)  # a typed event (the compiled MIDI map's bytes), applied here
            else:
                self.send(address, *args)
        self._render(out, pos, frames)
        return out

    def render_messages(self, messages, total: int, progress=None) -> np.ndarray:
        """Render ``total`` samples offline, applying timed control messages.

        Parameters
        ----------
        messages : list of (int, str, tuple)
            ``(sample, address, args)`` sorted by sample; messages at or after
            ``total`` are dropped.
        total : int
            Samples to render.
        progress : callable, optional
            ``progress(done, total)`` after each block.

        Returns
        -------
        np.ndarray [shape=(channels, total), dtype=float32]
        """
        out = np.zeros((self.n_channels, total), dtype=np.float32)
        for start, block in self.iter_messages(messages, total, progress):
            out[:, start:start + block.shape[0]] = block.T
        return out

    def iter_messages(self, messages, total: int, progress=None):
        """:meth:`render_messages` block by block: yields ``(start, block)`` with ``block``
        (frames x channels, float32, reused), so that a long render streams in constant memory."""
        self._require()
        buf = np.zeros((self.max_block, self.n_channels), dtype=np.float32)
        i = 0
        for start in range(0, total, self.max_block):
            stop = min(total, start + self.max_block)
            events = []
            while i < len(messages) and messages[i][0] < stop:
                if messages[i][0] >= start:
                    events.append((messages[i][0] - start, messages[i][1], messages[i][2]))
                i += 1
            block = buf[:stop - start]
            self.process(block, events)
            if progress is not None:
                progress(stop, total)
            yield start, block

    def ring_blocks(self, frames=4800):
        """Every puja lifts; then blocks (frames x channels, float32, reused) of the instrument
        ringing on, for as long as they are asked for (an ending: :mod:`singingbowl.synth.endings`)."""
        self._require()
        self.send("/bowl/*/lift")
        buf = np.zeros((min(frames, self.max_block), self.n_channels), dtype=np.float32)
        while True:
            self.process(buf)
            yield buf

    def _render(self, out, start, stop):
        while start < stop:
            n = min(self.max_block, stop - start)
            self.pool.render(n, out[start:start + n])
            start += n

    # -- control -----------------------------------------------------------
    def send(self, address: str, *args) -> None:
        """Apply a control message now (at the next sample to be rendered).
        Raises :class:`singingbowl.synth.control.ControlError` for a bad message.
        Thread-safe: OSC, MIDI and the host may send at once."""
        self._require()
        actions = parse(address, args, self.n_voices)
        with self._lock:
            self._remember(apply(self.pool, actions))

    def _remember(self, actions):
        """Keep the parameter values that the applied actions set (for get_state)."""
        for action in actions:
            if isinstance(action, Command):
                key = _COMMAND_PARAMETER.get(action.code)
                if action.code == C.CMD_GAIN:
                    self._values[("gain", None)] = round(20 * np.log10(max(action.value, 1e-300)), 9)
                elif action.code in (C.CMD_PRESS, C.CMD_LIFT):
                    self._values[("contact", action.voice)] = 1.0 if action.code == C.CMD_PRESS else 0.0
                elif action.code == C.CMD_ANGLE:
                    self._values[("contact_angle", action.voice)] = round(float(np.degrees(action.value)), 9)
                elif key is not None:
                    self._values[(key, action.voice)] = action.value
            elif isinstance(action, LoadPreset):
                if action.bowl is not None:
                    self._values[("bowl", action.voice)] = action.bowl
                    self._values[("transpose", action.voice)] = action.transpose
                self._values[("puja", action.voice)] = self.pool.presets[action.voice][1].name \
                    if action.puja is None else action.puja
            elif isinstance(action, SetListener):
                self._values[("listener_left", None)], self._values[("listener_right", None)] = action.azimuths_deg

    def set_parameter(self, pid: str, value, voice: int | None = None) -> None:
        """Set a declared parameter (see :data:`singingbowl.params.PARAMETERS`).

        Numbers outside the range raise :class:`ControlError` naming the range.
        ``voice=None`` sets a per-voice parameter on every voice.
        """
        if pid not in BY_ID:
            raise ControlError(f"unknown parameter {pid!r} (known: {', '.join(BY_ID)})")
        target = "*" if voice is None else str(voice)
        if pid == "gain":
            self.send("/gain", value)
        elif pid in ("listener_left", "listener_right"):
            left = value if pid == "listener_left" else self._values[("listener_left", None)]
            right = value if pid == "listener_right" else self._values[("listener_right", None)]
            self.send("/listener", left, right)
        elif pid == "contact":
            self.send(f"/bowl/{target}/{'press' if value else 'lift'}")
        elif pid == "side":
            self.send(f"/bowl/{target}/side", value if isinstance(value, str) else float(value))
        elif pid in ("bowl", "puja"):
            self.send(f"/bowl/{target}/{'preset' if pid == 'bowl' else 'puja'}", value)
        elif pid == "contact_angle":
            self.send(f"/bowl/{target}/angle", float(value))
        elif pid == "transpose":
            for v in range(self.n_voices) if voice is None else [voice]:
                self.send(f"/bowl/{v}/preset", self._values[("bowl", v)], self._values[("puja", v)], float(value))
        else:
            self.send(f"/bowl/{target}/{pid}", float(value))

    def get_parameter(self, pid: str, voice: int | None = None):
        info = BY_ID[pid]
        return self._values[(pid, voice if info.per_voice else None)]

    # -- state -------------------------------------------------------------
    def get_state(self, vibration: bool = True) -> dict:
        """The whole instrument as a plain dict (JSON or TOML can hold it): presets with their
        transposition, parameter values, and with ``vibration`` the motion of every bowl and
        puja and the state of every smoother and puja sequence (``"engine"``), so that a
        restore into a fresh instance continues bit for bit."""
        self._require()
        with self._lock:
            voices = []
            for v in range(self.n_voices):
                vs = {p.id: self._values[(p.id, v)] for p in PARAMETERS if p.per_voice}
                vs["side"] = "external" if vs["side"] > 0 else "internal"
                if vs["strike"] is None:
                    del vs["strike"]
                voices.append(vs)
            glob = {p.id: self._values[(p.id, None)] for p in PARAMETERS if not p.per_voice}
            state = {"state_version": STATE_VERSION, "voices": voices, **glob}
            if vibration:
                a = self.pool.arrays
                state["engine"] = {"sample_rate_hz": self.sample_rate, "max_modes": self.max_modes,
                                   "states": a.states.tolist(), "ctrl": a.ctrl.tolist(), "glob": a.glob.tolist()}
        return state

    def set_state(self, state: dict, apply_now: bool = False) -> None:
        """Restore :meth:`get_state`'s dict. Without its ``"engine"`` part, presets load with a
        short fade and the bowls start at rest; with it, the instrument continues bit for bit
        where the saved one was (same sample rate and ``max_modes``)."""
        self._require()
        if state.get("state_version") != STATE_VERSION:
            raise ValueError(f"state_version: expected {STATE_VERSION}, got {state.get('state_version')!r}")
        voices = state.get("voices", [])
        if len(voices) != self.n_voices:
            raise ValueError(f"voices: the state has {len(voices)}, this processor {self.n_voices}")
        self.send("/gain", float(state["gain"]))
        self.send("/listener", float(state["listener_left"]), float(state["listener_right"]))
        for v, vs in enumerate(voices):
            shift = float(vs.get("transpose", 0.0))
            current = (self._values[("bowl", v)], self._values[("puja", v)], self._values[("transpose", v)])
            if (vs["bowl"], vs["puja"], shift) != current:
                self.send(f"/bowl/{v}/preset", vs["bowl"], vs["puja"], shift)
            self.send(f"/bowl/{v}/force", float(vs["force"]))
            self.send(f"/bowl/{v}/speed", float(vs["speed"]))
            self.send(f"/bowl/{v}/side", vs["side"])
            self.send(f"/bowl/{v}/angle", float(vs.get("contact_angle", BY_ID["contact_angle"].default)))
            self.send(f"/bowl/{v}/{'press' if vs['contact'] else 'lift'}")
            self._values[("strike", v)] = float(vs["strike"]) if "strike" in vs else None
        engine = state.get("engine")
        if engine is not None:
            self._restore_engine(engine)
        elif apply_now:
            self.pool.render(0)
            # a restored state starts settled: no fades or ramps from the defaults
            p = self.pool
            p.glob[C.G_GAIN] = p.glob[C.G_GAIN_T]
            p.ctrl[:, C.K_SPEED] = p.ctrl[:, C.K_SPEED_T]

    def _restore_engine(self, engine: dict) -> None:
        """Put back the motion and the control state saved by get_state (the presets are loaded)."""
        a = self.pool.arrays
        if engine.get("sample_rate_hz") != self.sample_rate or engine.get("max_modes") != self.max_modes:
            raise ValueError(f"engine: saved at {engine.get('sample_rate_hz')} Hz with max_modes "
                             f"{engine.get('max_modes')}; this processor runs at {self.sample_rate} Hz with "
                             f"{self.max_modes}")
        arrays = {k: np.asarray(engine[k], dtype=np.float64) for k in ("states", "ctrl", "glob")}
        for key, arr in arrays.items():
            if arr.shape != getattr(a, key).shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"engine.{key}: expected {getattr(a, key).shape} finite values, got {arr.shape}")
        # let the block take the preset loads just sent (a silent voice loads at once), then the saved
        # motion and controls replace what the loads and commands set
        self.pool.render(1, np.zeros((1, self.n_channels), dtype=np.float32))
        a.states[:] = arrays["states"]
        a.ctrl[:] = arrays["ctrl"]
        a.glob[:] = arrays["glob"]

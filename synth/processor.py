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
from .control import ControlError, parse, transposed
from .events import PANIC, Event
from singingbowl.params import BY_ID, PARAMETERS
from .block import hear_at_once
from .pool import VoicePool

STATE_VERSION = 2
_SLOT_ROWS = ("coefs", "orders", "params", "works", "weights")  # a preset slot's rows, as saved


def _finite(where, value, shape) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` with finite values, or ValueError saying which element."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: expected numbers of shape {shape}, got {type(value).__name__}") from None
    if arr.shape != tuple(shape):
        raise ValueError(f"{where}: expected shape {tuple(shape)}, got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        index = "".join(f"[{i}]" for i in bad[0])
        raise ValueError(f"{where}{index} is {float(arr[tuple(bad[0])])!r}: expected finite values "
                         f"({len(bad)} not finite)")
    return arr

# the block's command for an event's parameter (the value posted as the event carries it)
_COMMAND = {"force": C.CMD_FORCE, "speed": C.CMD_SPEED, "side": C.CMD_SIDE, "strike": C.CMD_STRIKE}
_LOADS = ("bowl", "puja", "transpose")  # a run of these for one voice is one preset load


class Processor:
    """The polyphonic singing-bowl instrument.

    Parameters
    ----------
    voices : int
        Number of bowls that can sound at once.
    bowl, puja : str
        Preset of every voice at start.
    listener : Listener or sequence of float, optional
        What the channels hear: a :class:`singingbowl.Listener` (default: the microphone pair) or
        rim listener azimuths, degrees, one per channel.
    substeps : int, optional
        Physics sub-steps per sample.
    max_modes : int
        Most mode pairs a preset may have.
    """

    parameters = PARAMETERS

    def __init__(self, voices=8, bowl="inacio-bowl2", puja="soft", listener=None, substeps=None, max_modes=10):
        self.n_voices = int(voices)
        self.bowl, self.puja = bowl, puja
        if listener is None or isinstance(listener, Listener):
            self.listener = listener or Listener()
        else:
            self.listener = Listener(azimuths_deg=tuple(listener))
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
        :class:`singingbowl.synth.live.stream.RealtimeStream` renders, not the caller."""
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
        events : iterable of Event or (int, str or callable, tuple)
            :class:`singingbowl.synth.events.Event` objects, applied at their ``frame``, or
            ``(offset, address, args)``: a control message (:mod:`singingbowl.synth.control`)
            applied at sample ``offset`` of this block (0 <= offset <= frames); an ``address``
            that is callable is called with ``args`` there (the compiled MIDI map's bytes,
            :meth:`singingbowl.synth.midi.MidiMapper.feed`).
        """
        self._require()
        frames = out.shape[0]
        if out.ndim != 2 or out.shape[1] != self.n_channels or out.dtype != np.float32:
            raise ValueError(f"out: expected float32 array of shape (frames, {self.n_channels})")
        pos = 0
        timed = [(e.frame, e, None) if isinstance(e, Event) else e for e in events]
        for offset, address, args in sorted(timed, key=lambda e: e[0]):
            if not 0 <= offset <= frames:
                raise ValueError(f"event offset {offset} outside the block (0 to {frames})")
            self._render(out, pos, offset)
            pos = offset
            if isinstance(address, Event):
                self.apply_events([address])
            elif callable(address):
                address(*args)  # the compiled MIDI map's bytes, applied here
            else:
                self.send(address, *args)
        self._render(out, pos, frames)
        return out

    def render_messages(self, messages, total: int, progress=None) -> np.ndarray:
        """Render ``total`` samples offline, applying timed control messages.

        Parameters
        ----------
        messages : list of (int, str, tuple) or (int, Event)
            ``(sample, address, args)`` or ``(sample, event)`` sorted by sample;
            messages at or after ``total`` are dropped.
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
                    m = messages[i]
                    events.append(m[1].at(m[0] - start) if len(m) == 2 else (m[0] - start, m[1], m[2]))
                i += 1
            block = buf[:stop - start]
            self.process(block, events)
            if progress is not None:
                progress(stop, total)
            yield start, block

    def ring_blocks(self, frames=4800):
        """Every puja lifts; then blocks (frames x channels, float32, reused) of the instrument
        ringing on, for as long as they are asked for (an ending: :mod:`singingbowl.synth.offline.endings`)."""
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
        """Apply a control message now (at the next sample to be rendered): its events
        (:func:`singingbowl.synth.control.parse`). Raises
        :class:`singingbowl.synth.control.ControlError` for a bad message.
        Thread-safe: OSC, MIDI and the host may send at once."""
        self._require()
        self.apply_events(parse(address, args, self.n_voices))

    def apply_events(self, events) -> None:
        """Apply :class:`singingbowl.synth.events.Event` objects now, in order (their ``frame`` is
        :meth:`process`'s business). A run of bowl, puja and transposition events for one voice
        is one preset load (a bowl loaded comes with its own puja unless one is given, and sets
        the voice's force and speed to its playing defaults); the two listener azimuths are one
        change. Preset names are resolved here (a bad name raises
        :class:`singingbowl.PresetError` before anything is applied); the audio block only ever
        sees arrays. Thread-safe."""
        from singingbowl.presets import PresetError, is_known

        self._require()
        events = list(events)
        for e in events:
            if e.voice is not None and e.voice >= self.n_voices:
                raise ControlError(f"{e.pid}: voice must be 0 to {self.n_voices - 1}, got {e.voice}")
            if e.pid in ("bowl", "puja") and not is_known(e.value, e.pid + "s"):
                raise PresetError(f"unknown {e.pid} preset {e.value!r} (see 'singingbowl presets list')")
        with self._lock:
            i = 0
            while i < len(events):
                e = events[i]
                if e.pid in _LOADS:
                    j = i
                    load = {}
                    while j < len(events) and events[j].pid in _LOADS and events[j].voice == e.voice:
                        load[events[j].pid] = events[j].value
                        j += 1
                    self._load(e.voice, load)
                    i = j
                    continue
                if e.pid in ("listener_left", "listener_right"):
                    j = i
                    pair = {"listener_left": self._values[("listener_left", None)],
                            "listener_right": self._values[("listener_right", None)]}
                    while j < len(events) and events[j].pid in pair:
                        pair[events[j].pid] = events[j].value
                        j += 1
                    self.pool.set_listener(Listener(azimuths_deg=(pair["listener_left"], pair["listener_right"])))
                    self._values.update({(k, None): v for k, v in pair.items()})
                    i = j
                    continue
                self._post(e)
                i += 1

    def _post(self, e: Event) -> None:
        """One event that is one command of the block, and its value kept (for get_state)."""
        post = self.pool.post
        if e.pid == PANIC:
            post(C.CMD_PANIC)
            return
        if e.pid == "gain":
            post(C.CMD_GAIN, -1, 10 ** (e.value / 20))
        elif e.pid == "contact":
            post(C.CMD_PRESS if e.value else C.CMD_LIFT, e.voice)
        elif e.pid == "contact_angle":
            post(C.CMD_ANGLE, e.voice, float(np.radians(e.value)))
        else:
            post(_COMMAND[e.pid], e.voice, e.value)
        self._values[(e.pid, e.voice)] = e.value

    def _load(self, v: int, load: dict) -> None:
        """One preset load on voice ``v`` from a run of bowl/puja/transpose events: with a bowl
        (or a transposition alone, of the voice's bowl) the bowl transposed, its own puja unless
        one is given, and its playing force and speed; a puja alone changes the puja only."""
        if "bowl" in load or "transpose" in load:
            name = load.get("bowl", self._values[("bowl", v)])
            shift = load.get("transpose", 0.0)
            bowl = transposed(name, shift)
            default_puja = bowl.play_puja if "bowl" in load else self._values[("puja", v)]
            puja = load.get("puja", default_puja)
            self.pool.load_preset(v, bowl, puja)
            self._values[("bowl", v)] = name
            self._values[("transpose", v)] = shift
            self._values[("puja", v)] = puja if isinstance(puja, str) else self.pool.presets[v][1].name
            for pid, value in (("force", bowl.play_force_n), ("speed", bowl.play_speed_m_per_s)):
                self._post(Event(pid, v, float(value)))
        else:
            bowl = self.pool.presets[v][0]
            self.pool.load_preset(v, bowl, load["puja"])
            self._values[("puja", v)] = load["puja"]

    def set_parameter(self, pid: str, value, voice: int | None = None) -> None:
        """Set a declared parameter (see :data:`singingbowl.params.PARAMETERS`), as one event
        per voice (``voice=None``: every voice for a per-voice parameter).

        Values outside the range raise :class:`ControlError` naming the range.
        """
        if pid not in BY_ID:
            raise ControlError(f"unknown parameter {pid!r} (known: {', '.join(BY_ID)})")
        self._require()
        if not BY_ID[pid].per_voice:
            self.apply_events([Event(pid, None, value)])
            return
        voices = range(self.n_voices) if voice is None else [voice]
        self.apply_events([Event(pid, v, value) for v in voices])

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
                # the per-voice parameters too (a side change under way holds the old side there), and
                # the preset each voice is waiting to load at the end of its fade, with its rows
                pending = {}
                for v in range(self.n_voices):
                    slot = int(a.pending[v])
                    if slot >= 0:
                        pending[str(v)] = {k: getattr(a, f"slot_{k}")[slot].tolist() for k in _SLOT_ROWS}
                state["engine"] = {"sample_rate_hz": self.sample_rate, "max_modes": self.max_modes,
                                   "states": a.states.tolist(), "ctrl": a.ctrl.tolist(), "glob": a.glob.tolist(),
                                   "pending": pending,
                                   # what the voices sound now (a voice fading still sounds its old preset)
                                   **{k: getattr(a, k).tolist() for k in _SLOT_ROWS}}
        return state

    def set_state(self, state: dict, apply_now: bool = False) -> None:
        """Restore :meth:`get_state`'s dict. Without its ``"engine"`` part, presets load with a
        short fade and the bowls start at rest; with it, the instrument continues bit for bit
        where the saved one was (same sample rate and ``max_modes``). All or nothing: every
        value is checked first, and a refused state (:class:`ValueError` naming the key, the
        element and what was wrong) changes nothing."""
        self._require()
        events, voices, engine = self._checked_state(state)
        self.apply_events(events)
        for v, vs in enumerate(voices):
            self._values[("strike", v)] = float(vs["strike"]) if "strike" in vs else None
        if engine is not None:
            self._restore_engine(engine)
        elif apply_now:
            self.pool.render(0)
            # a restored state starts settled: no fades or ramps from the defaults
            p = self.pool
            p.glob[C.G_GAIN] = p.glob[C.G_GAIN_T]
            p.ctrl[:, C.K_SPEED] = p.ctrl[:, C.K_SPEED_T]

    def _checked_state(self, state: dict):
        """Every value of a saved state checked before anything is applied: ``(events, voices,
        engine arrays or None)``, the events of what the state stores (what the events that made
        it carried). Raises ValueError naming what is wrong."""
        from singingbowl.presets import is_known

        if not isinstance(state, dict) or state.get("state_version") != STATE_VERSION:
            got = state.get("state_version") if isinstance(state, dict) else type(state).__name__
            raise ValueError(f"state_version: expected {STATE_VERSION}, got {got!r}")
        voices = state.get("voices", [])
        if not isinstance(voices, list) or len(voices) != self.n_voices:
            raise ValueError(f"voices: the state has {len(voices) if isinstance(voices, list) else voices!r}, "
                             f"this processor {self.n_voices}")
        events = []
        where = "state"
        try:
            for pid in ("gain", "listener_left", "listener_right"):
                where = f"{pid}"
                events.append(Event(pid, None, state[pid]))
            for v, vs in enumerate(voices):
                where = f"voices[{v}]"
                if not isinstance(vs, dict):
                    raise ValueError(f"{where}: expected a table of parameters, got {type(vs).__name__}")
                shift = vs.get("transpose", 0.0)
                current = (self._values[("bowl", v)], self._values[("puja", v)], self._values[("transpose", v)])
                for key, kind in (("bowl", "bowls"), ("puja", "pujas")):
                    if not is_known(vs[key], kind):
                        raise ValueError(f"voices[{v}].{key}: unknown {kind[:-1]} preset {vs[key]!r}")
                if (vs["bowl"], vs["puja"], shift) != current:
                    events += [Event("bowl", v, vs["bowl"]), Event("puja", v, vs["puja"]),
                               Event("transpose", v, shift)]
                for pid in ("force", "speed", "side"):
                    where = f"voices[{v}].{pid}"
                    events.append(Event(pid, v, vs[pid]))
                where = f"voices[{v}].contact_angle"
                events.append(Event("contact_angle", v, vs.get("contact_angle", BY_ID["contact_angle"].default)))
                where = f"voices[{v}].contact"
                events.append(Event("contact", v, vs["contact"]))
        except KeyError as exc:
            raise ValueError(f"state: missing key {exc.args[0]!r}") from None
        except ControlError as exc:
            raise ValueError(f"state: {where}: {exc}") from None
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"state: a value of the wrong type ({exc})") from None
        engine = state.get("engine")
        return events, voices, None if engine is None else self._checked_engine(engine)

    def _checked_engine(self, engine: dict) -> dict:
        a = self.pool.arrays
        if engine.get("sample_rate_hz") != self.sample_rate or engine.get("max_modes") != self.max_modes:
            raise ValueError(f"engine: saved at {engine.get('sample_rate_hz')} Hz with max_modes "
                             f"{engine.get('max_modes')}; this processor runs at {self.sample_rate} Hz with "
                             f"{self.max_modes}")
        checked = {}
        for key in ("states", "ctrl", "glob") + _SLOT_ROWS:
            if key not in engine:
                if key in _SLOT_ROWS:
                    continue  # a state saved before the rows were: the presets' own
                raise ValueError(f"engine.{key}: missing")
            checked[key] = _finite(f"engine.{key}", engine[key], getattr(a, key).shape)
        checked["pending"] = {}
        for v, rows in (engine.get("pending") or {}).items():
            if not (str(v).isdigit() and 0 <= int(v) < self.n_voices):
                raise ValueError(f"engine.pending: voice {v!r} is not 0 to {self.n_voices - 1}")
            checked["pending"][int(v)] = {k: _finite(f"engine.pending.{v}.{k}", rows.get(k),
                                                     getattr(a, f"slot_{k}").shape[1:]) for k in _SLOT_ROWS}
        return checked

    def _restore_engine(self, arrays: dict) -> None:
        """Put back the motion and the control state saved by get_state (the presets are loaded)."""
        a = self.pool.arrays
        # let the block take the preset loads just sent (a silent voice loads at once), then the saved
        # motion, controls, parameters and waiting loads replace what the loads and commands set
        self.pool.render(1, np.zeros((1, self.n_channels), dtype=np.float32))
        a.states[:] = arrays["states"]
        a.ctrl[:] = arrays["ctrl"]
        a.glob[:] = arrays["glob"]
        for k in _SLOT_ROWS:
            if k in arrays:
                getattr(a, k)[:] = arrays[k].astype(getattr(a, k).dtype)
        for v in range(self.n_voices):
            hear_at_once(a, v)  # the saved state resumes heard as it was
        for v, rows in arrays["pending"].items():
            slot = self.pool.claim_slot()
            for k in _SLOT_ROWS:
                getattr(a, f"slot_{k}")[slot] = rows[k].astype(getattr(a, f"slot_{k}").dtype)
            a.pending[v] = slot

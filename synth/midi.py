"""MIDI: a player's mapping onto the control vocabulary, live input and MIDI files.

:class:`MidiMapper` turns MIDI messages into control messages of
:mod:`singingbowl.synth.control` (the OSC address space), so that live input (python-rtmidi,
any backend: ALSA, or JACK MIDI where there is no ALSA sequencer) and MIDI files
rendered offline (mido, tempo changes at sample accuracy) share one mapping.

Default map (``examples/midi-map.toml`` documents every key; a file given with
``--midi-map`` changes any of them):

- note on: a voice plays the bank bowl nearest to the note, retuned to it
  (within ``max_shift_semitones``; notes farther from every bank bowl are
  ignored). ``mode = "split"``: velocity >= ``split_velocity`` strikes (velocity
  sets the strike speed), below it rubs (velocity sets the starting force).
  ``"strike"`` or ``"rub"`` fix the mode. A note played again on a ringing bowl
  reuses its voice: a strike adds to the motion.
- note off lifts a rubbing puja (the bowl rings on), unless the sustain pedal
  (CC 64) is down: then it lifts when the pedal is released.
- CC 1 (mod wheel, 14-bit with CC 33), channel pressure and polyphonic
  aftertouch set the force of the rubbing voices; CC 2 (with 34) sets the speed;
  CC 4 >= 64 rubs inside, < 64 outside.
- clock, active sensing and other real-time bytes are ignored; unknown or
  malformed messages are ignored and counted.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections import Counter
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from singingbowl import load_bowl
from singingbowl.params import BY_ID
from singingbowl.tomlfile import Table, read_toml

from .control import ControlError

log = logging.getLogger("singingbowl.midi")

ALL_SOUND_OFF = 120  # channel mode messages (MIDI 1.0): silence at once
RESET_ALL_CONTROLLERS = 121  # controllers back to their defaults, sustain released
ALL_NOTES_OFF = 123  # every held note released (sustained ones ring on until the pedal is up)
MIDI_QUEUE_LIMIT = 65536  # messages waiting for the MIDI thread; more are dropped and counted


class MidiFileError(ValueError):
    """A MIDI file that cannot be read; the message names it."""


@dataclass(frozen=True)
class MidiMap:
    """The MIDI mapping (units in the field names)."""

    channel: int = 0  # 0: all channels, else 1..16
    mode: str = "split"  # "split", "strike" or "rub"
    split_velocity: int = 64
    bank: tuple = ("scaled-60", "wang-large-67", "inacio-bowl4", "scaled-110", "scaled-145", "terwagne-tibet2",
                   "inacio-bowl1", "terwagne-tibet1", "inacio-bowl2", "terwagne-tibet3", "terwagne-tibet4",
                   "inacio-bowl3", "scaled-600")
    puja: str = ""  # puja for rubbing; "": each bowl's own (its [play] table)
    strike_puja: str = "rigid"
    max_shift_semitones: float = 4.0
    strike_speed_min_m_per_s: float = 0.1
    strike_speed_max_m_per_s: float = 1.5
    force_min_n: float = 0.5
    force_max_n: float = 16.0
    speed_min_m_per_s: float = 0.05
    speed_max_m_per_s: float = 1.0
    rub_force_n: float = 0.0  # force of a rub at note-on; 0: each bowl's own
    rub_speed_m_per_s: float = 0.0  # speed of a rub before the speed controller moves; 0: each bowl's own
    rub_strike_min_m_per_s: float = 0.0  # a rub may start with a light strike (as some players do), at velocity 1
    rub_strike_max_m_per_s: float = 0.0  # ... and at split_velocity - 1; both 0 (default): no strike
    contact_angle_deg: float = 9.0  # where strikes land and rubs start, in the bowl's frame
    angle_cc: int = 3  # controller for the contact angle (-180 to 180 deg over 0 to 127)
    tuning_a4_hz: float = 440.0  # a note sounds its equal-tempered pitch at this A4
    force_cc: int = 1
    speed_cc: int = 2
    side_cc: int = 4
    sustain_cc: int = 64
    aftertouch_force: bool = True

    def validate(self, where="MIDI map"):
        """Check every field (the ranges of force, speed and strike come from
        :data:`singingbowl.params.PARAMETERS`); returns ``self``."""
        table = {f.name: getattr(self, f.name) for f in fields(self)}
        table["bank"] = list(self.bank)
        return _map_from_table(Table(where, table, "midi.", _MAP_KEYS, MidiMapError))


class MidiMapError(ValueError):
    """A MIDI map that cannot be used; the message names the file, the key and the range."""


_MAP_KEYS = {f.name for f in fields(MidiMap)}


def _map_from_table(t: Table) -> MidiMap:
    d = MidiMap()
    force, speed, strike = BY_ID["force"], BY_ID["speed"], BY_ID["strike"]

    def pair(lo_key, hi_key, info, lo_min):
        lo = t.number(lo_key, lo_min, info.maximum, default=getattr(d, lo_key), unit=info.unit)
        hi = t.number(hi_key, lo_min, info.maximum, default=getattr(d, hi_key), unit=info.unit)
        if lo > hi:
            raise t.error(lo_key, lo, f"must be <= {hi_key} = {hi:g}")
        return lo, hi

    f_lo, f_hi = pair("force_min_n", "force_max_n", force, force.minimum)
    s_lo, s_hi = pair("speed_min_m_per_s", "speed_max_m_per_s", speed, 0.0)
    k_lo, k_hi = pair("strike_speed_min_m_per_s", "strike_speed_max_m_per_s", strike, strike.minimum)
    r_lo, r_hi = pair("rub_strike_min_m_per_s", "rub_strike_max_m_per_s", strike, strike.minimum)
    angle = BY_ID["contact_angle"]
    return MidiMap(
        channel=t.integer("channel", 0, 16, default=d.channel, allowed="0 (all) or 1 to 16"),
        mode=t.text("mode", d.mode, choices=("split", "strike", "rub")),
        split_velocity=t.integer("split_velocity", 1, 127, default=d.split_velocity),
        bank=t.texts("bank", d.bank),
        puja=t.text("puja", d.puja),
        strike_puja=t.text("strike_puja", d.strike_puja),
        max_shift_semitones=t.number("max_shift_semitones", 0.0, 12.0, default=d.max_shift_semitones,
                                     unit="semitones"),
        strike_speed_min_m_per_s=k_lo, strike_speed_max_m_per_s=k_hi,
        force_min_n=f_lo, force_max_n=f_hi, speed_min_m_per_s=s_lo, speed_max_m_per_s=s_hi,
        rub_force_n=t.number("rub_force_n", 0.0, force.maximum, default=d.rub_force_n, unit="N (0: the bowl's)"),
        rub_speed_m_per_s=t.number("rub_speed_m_per_s", 0.0, speed.maximum, default=d.rub_speed_m_per_s,
                                   unit="m/s (0: the bowl's)"),
        rub_strike_min_m_per_s=r_lo, rub_strike_max_m_per_s=r_hi,
        contact_angle_deg=t.number("contact_angle_deg", angle.minimum, angle.maximum, default=d.contact_angle_deg,
                                   unit="deg"),
        angle_cc=t.integer("angle_cc", 0, 127, default=d.angle_cc),
        tuning_a4_hz=t.number("tuning_a4_hz", 400.0, 480.0, default=d.tuning_a4_hz, unit="Hz"),
        force_cc=t.integer("force_cc", 0, 127, default=d.force_cc),
        speed_cc=t.integer("speed_cc", 0, 127, default=d.speed_cc),
        side_cc=t.integer("side_cc", 0, 127, default=d.side_cc),
        sustain_cc=t.integer("sustain_cc", 0, 127, default=d.sustain_cc),
        aftertouch_force=t.boolean("aftertouch_force", d.aftertouch_force),
    )


def load_midi_map(path=None) -> MidiMap:
    """The default map, or the default with the keys of a TOML file (table [midi])."""
    if path is None:
        return MidiMap()
    data = read_toml(path, MidiMapError, "MIDI map")
    top = Table(path, data, "", {"midi"}, MidiMapError)
    return _map_from_table(Table(path, top.table.get("midi", {}), "midi.", _MAP_KEYS, MidiMapError))


@dataclass(frozen=True)
class BankBowl:
    """A bowl of the MIDI bank and the (fractional) notes it sounds, struck and rubbed."""

    name: str
    bowl: object
    strike_note: float
    rub_note: float


def strike_pitch(bowl, contact_angle_deg, listener_deg) -> float:
    """The pitch heard of a strike's (2,0) pair, Hz.

    A strike at theta gives the A member a velocity proportional to
    cos(2 theta) and the B member sin(2 theta); a listener at alpha hears them
    with weights cos(2 alpha) and sin(2 alpha). The pitch heard of the beating
    pair is the power-weighted mean of the two frequencies (the time average of
    the instantaneous frequency, weighted by the squared envelope), summed over
    the listeners. (Friction during the impact shifts the balance a little: at
    the default angle and listeners the map uses the pitch measured in the
    bowl's preset, ``play.strike_hz``, and this estimate otherwise.)
    """
    th = math.radians(contact_angle_deg)
    wa = wb = 0.0
    for alpha in map(math.radians, listener_deg):
        wa += (math.cos(2 * th) * math.cos(2 * alpha)) ** 2
        wb += (math.sin(2 * th) * math.sin(2 * alpha)) ** 2
    fa, fb = float(bowl.frequency_a_hz[0]), float(bowl.frequency_b_hz[0])
    if wa + wb == 0:
        return 0.5 * (fa + fb)
    return (wa * fa + wb * fb) / (wa + wb)


def rub_pitch(bowl) -> float:
    """The frequency a bowl sings at when rubbed with its playing defaults, Hz
    (measured, its preset's ``play.sung_hz``; the pair's mean if unknown)."""
    if math.isfinite(bowl.play_sung_hz):
        return float(bowl.play_sung_hz)
    return 0.5 * float(bowl.frequency_a_hz[0] + bowl.frequency_b_hz[0])


class MidiMapper:
    """MIDI messages (mido) to control messages, with voice allocation.

    Parameters
    ----------
    n_voices : int
        Voices of the instrument.
    mapping : MidiMap
    """

    def __init__(self, n_voices: int, mapping: MidiMap | None = None, listener_deg=None):
        self.map = (mapping or MidiMap()).validate()
        self.n_voices = n_voices
        if listener_deg is None:
            listener_deg = (BY_ID["listener_left"].default, BY_ID["listener_right"].default)
        self.bank = []  # BankBowl per bowl of the map's bank
        measured = (self.map.contact_angle_deg == BY_ID["contact_angle"].default
                    and tuple(listener_deg) == (BY_ID["listener_left"].default, BY_ID["listener_right"].default))
        for name in self.map.bank:
            bowl = load_bowl(name)
            struck = bowl.play_strike_hz if measured and math.isfinite(bowl.play_strike_hz) else \
                strike_pitch(bowl, self.map.contact_angle_deg, listener_deg)
            self.bank.append(BankBowl(name, bowl, self._note(struck), self._note(rub_pitch(bowl))))
        self.voice_note = [None] * n_voices  # note held (or ringing) on each voice
        self.voice_preset = [None] * n_voices  # (bowl, puja, shift) loaded
        self.voice_rubbing = [False] * n_voices
        self.voice_age = [0] * n_voices
        self.voice_released = [True] * n_voices  # note off received
        self.sustain = False
        self.clock = 0
        self.msb = {}  # (channel, cc) -> last MSB for 14-bit pairs
        self.force_value = None
        self.speed_value = None
        self.angle_value = None
        self.handled = 0
        self.ignored = 0
        self.ignored_kinds = Counter()  # message type -> messages ignored

    # -- helpers -------------------------------------------------------------
    def _note(self, hz: float) -> float:
        """The (fractional) MIDI note of a frequency at the map's tuning."""
        return 69 + 12 * math.log2(hz / self.map.tuning_a4_hz)

    def tune(self, note: int, strike: bool = True):
        """``(bank bowl, semitones)`` for a note struck or rubbed, or None when out of
        the bank's range. A struck note is tuned by the pitch heard of its (2,0)
        pair (:func:`strike_pitch`), a rubbed one by the frequency it sings at
        (:func:`rub_pitch`)."""
        key = (lambda b: b.strike_note) if strike else (lambda b: b.rub_note)
        b = min(self.bank, key=lambda b: abs(note - key(b)))
        shift = note - key(b)
        if abs(shift) > self.map.max_shift_semitones:
            return None
        if not strike and b.bowl.play_rub_tuning:
            # a transposed bowl does not sing exactly its pitch times the transposition: the
            # measured deviation (the preset's play.rub_cents), interpolated, is taken off
            shifts, cents = b.bowl.play_rub_tuning
            shift -= float(np.interp(shift, shifts, cents)) / 100.0
        return b.name, shift

    def _allocate(self, note: int) -> int:
        for v, held in enumerate(self.voice_note):
            if held == note:
                return v
        free = [v for v in range(self.n_voices) if self.voice_released[v] and not self.voice_rubbing[v]]
        pool = free or list(range(self.n_voices))
        return min(pool, key=lambda v: self.voice_age[v])

    def _scale(self, value, top, lo, hi):
        return lo + (hi - lo) * value / top

    def _accepts(self, msg) -> bool:
        return self.map.channel == 0 or getattr(msg, "channel", 0) == self.map.channel - 1

    # -- mapping -------------------------------------------------------------
    def handle(self, msg) -> list:
        """Control messages ``[(address, args), ...]`` for one mido message."""
        t = msg.type
        if t in ("clock", "active_sensing", "start", "stop", "continue", "songpos", "song_select",
                 "quarter_frame", "tune_request", "reset"):
            return []
        if t in ("sysex",) or not self._accepts(msg):
            return []
        if t == "note_on" and msg.velocity > 0:
            return self._note_on(msg.note, msg.velocity)
        if t == "note_off" or (t == "note_on" and msg.velocity == 0):
            return self._note_off(msg.note)
        if t == "control_change":
            return self._control(msg.channel, msg.control, msg.value)
        if t == "aftertouch" and self.map.aftertouch_force:
            return self._force_all(self._scale(msg.value, 127, self.map.force_min_n, self.map.force_max_n))
        if t == "polytouch" and self.map.aftertouch_force:
            force = self._scale(msg.value, 127, self.map.force_min_n, self.map.force_max_n)
            return [(f"/bowl/{v}/force", (force,)) for v, n in enumerate(self.voice_note)
                    if n == msg.note and self.voice_rubbing[v]]
        # pitch bend and program change do nothing in this map (a note is tuned by the bank, a
        # bowl chosen by the note): counted as ignored, by kind
        self.ignored += 1
        self.ignored_kinds[t] += 1
        return []

    def _note_on(self, note, velocity):
        strike = self.map.mode == "strike" or (self.map.mode == "split" and velocity >= self.map.split_velocity)
        tuned = self.tune(note, strike)
        if tuned is None:
            self.ignored += 1
            log.warning("MIDI note %d is outside the bank's range (+-%g semitones of %s): ignored", note,
                        self.map.max_shift_semitones, ", ".join(b.name for b in self.bank))
            return []
        name, shift = tuned
        bowl = next(b.bowl for b in self.bank if b.name == name)
        v = self._allocate(note)
        self.clock += 1
        self.voice_age[v] = self.clock
        self.voice_note[v] = note
        self.voice_released[v] = False
        puja = self.map.strike_puja if strike else (self.map.puja or bowl.play_puja)
        preset = (name, puja, round(shift, 6))
        out = []
        if self.voice_preset[v] != preset:
            out.append((f"/bowl/{v}/preset", (name, puja, float(shift))))
            self.voice_preset[v] = preset
        angle = float(self.angle_value if self.angle_value is not None else self.map.contact_angle_deg)
        if strike:
            if self.voice_rubbing[v]:
                out.append((f"/bowl/{v}/lift", ()))
                self.voice_rubbing[v] = False
            speed = self._scale(velocity, 127, self.map.strike_speed_min_m_per_s, self.map.strike_speed_max_m_per_s)
            out.append((f"/bowl/{v}/strike", (speed, angle)))
        else:
            force = self.force_value if self.force_value is not None else (self.map.rub_force_n or bowl.play_force_n)
            speed = self.speed_value if self.speed_value is not None else (
                self.map.rub_speed_m_per_s or bowl.play_speed_m_per_s)
            out += [(f"/bowl/{v}/force", (force,)), (f"/bowl/{v}/speed", (speed,)), (f"/bowl/{v}/press", (angle,))]
            top = max(1, self.map.split_velocity - 1) if self.map.mode == "split" else 127
            tap = self._scale(min(velocity, top), top, self.map.rub_strike_min_m_per_s,
                              self.map.rub_strike_max_m_per_s)
            if tap > 0:
                out.append((f"/bowl/{v}/strike", (tap,)))  # a light strike: it speaks at once
            self.voice_rubbing[v] = True
        return out

    def _note_off(self, note):
        out = []
        for v, held in enumerate(self.voice_note):
            if held == note and not self.voice_released[v]:
                self.voice_released[v] = True
                if self.voice_rubbing[v] and not self.sustain:
                    out.append((f"/bowl/{v}/lift", ()))
                    self.voice_rubbing[v] = False
        return out

    def _value14(self, channel, cc, value):
        """Controller value 0..1: 7-bit, or 14-bit when the LSB (cc + 32) follows."""
        if cc < 32:
            self.msb[(channel, cc)] = value
            return value / 127.0
        msb = self.msb.get((channel, cc - 32), 0)
        return (msb * 128 + value) / 16383.0

    def _control(self, channel, cc, value):
        m = self.map
        if cc == ALL_SOUND_OFF:
            for v in range(self.n_voices):
                self.voice_rubbing[v] = False
                self.voice_released[v] = True
            return [("/panic", ())]
        if cc == ALL_NOTES_OFF:
            out = []
            for note in sorted({n for n in self.voice_note if n is not None}):
                out += self._note_off(note)
            return out
        if cc == RESET_ALL_CONTROLLERS:
            self.force_value = self.speed_value = self.angle_value = None
            self.msb.clear()
            return self._control(channel, m.sustain_cc, 0)
        if cc == m.sustain_cc:
            down = value >= 64
            out = []
            if self.sustain and not down:
                for v in range(self.n_voices):
                    if self.voice_released[v] and self.voice_rubbing[v]:
                        out.append((f"/bowl/{v}/lift", ()))
                        self.voice_rubbing[v] = False
            self.sustain = down
            return out
        if cc in (m.force_cc, m.force_cc + 32):
            x = self._value14(channel, cc, value)
            self.force_value = m.force_min_n + x * (m.force_max_n - m.force_min_n)
            return self._force_all(self.force_value)
        if cc in (m.speed_cc, m.speed_cc + 32):
            x = self._value14(channel, cc, value)
            self.speed_value = m.speed_min_m_per_s + x * (m.speed_max_m_per_s - m.speed_min_m_per_s)
            return [(f"/bowl/{v}/speed", (self.speed_value,)) for v in range(self.n_voices) if self.voice_rubbing[v]]
        if cc == m.angle_cc:
            self.angle_value = -180.0 + 360.0 * value / 127.0
            return []  # taken by the next note: a pressing puja is not moved
        if cc == m.side_cc:
            side = "internal" if value >= 64 else "external"
            return [(f"/bowl/{v}/side", (side,)) for v in range(self.n_voices) if self.voice_rubbing[v]]
        if cc < 32:
            self.msb[(channel, cc)] = value
        return []

    def _force_all(self, force):
        return [(f"/bowl/{v}/force", (force,)) for v in range(self.n_voices) if self.voice_rubbing[v]]


def render_midi_file(processor, path, tail_s=4.0, mapping=None, progress=None, total_s=None):
    """Render a MIDI file offline through :class:`MidiMapper`.

    Tempo changes are honoured (mido gives each message's delta in seconds);
    every message acts at its sample ``round(t * sample_rate)``. The render
    lasts to the last message plus ``tail_s`` seconds of ringing, or ``total_s`` seconds
    when given (messages after it are left out).

    Returns
    -------
    np.ndarray [shape=(channels, samples)]
    """
    timed, total = midi_file_messages(processor, path, tail_s, mapping, total_s)
    return processor.render_messages(timed, total, progress)


def midi_file_messages(processor, path, tail_s=4.0, mapping=None, total_s=None):
    """The control messages of a MIDI file through the map, ``([(sample, address, args)], total samples)``
    (see :func:`render_midi_file`)."""
    import mido

    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise MidiFileError(f"{path}: cannot read: {exc.strerror}") from None
    if size == 0:
        raise MidiFileError(f"{path}: the file is empty (expected a standard MIDI file)")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head != b"MThd":
        raise MidiFileError(f"{path}: not a standard MIDI file (it does not start with 'MThd')")
    try:
        midi = mido.MidiFile(path)
    except EOFError:
        raise MidiFileError(f"{path}: the MIDI file is truncated (it ends inside a track)") from None
    except (OSError, ValueError, KeyError, IndexError) as exc:
        raise MidiFileError(f"{path}: not a readable MIDI file: {exc or type(exc).__name__}") from None
    mapper = MidiMapper(processor.n_voices, mapping, processor.listener.azimuths_deg)
    fs = processor.sample_rate
    t = 0.0
    timed = []
    for msg in midi:  # mido yields real-time deltas with tempo changes applied
        t += msg.time
        if msg.is_meta:
            continue
        mapper.handled += 1
        for address, args in mapper.handle(msg):
            timed.append((int(round(t * fs)), address, args))
    total = int(round((t + tail_s) * fs)) if total_s is None else int(round(total_s * fs))
    return timed, total


# -- live input ---------------------------------------------------------------
_APIS = {"jack": "UNIX_JACK", "alsa": "LINUX_ALSA"}


def _rtmidi(api):
    try:
        import rtmidi
    except ImportError:
        raise OSError("python-rtmidi is missing: pip install python-rtmidi") from None
    if api == "auto":
        apis = rtmidi.get_compiled_api()
        for choice in (rtmidi.API_LINUX_ALSA, rtmidi.API_UNIX_JACK, rtmidi.API_MACOSX_CORE, rtmidi.API_WINDOWS_MM):
            if choice in apis:
                try:
                    probe = rtmidi.MidiIn(rtapi=choice)
                    probe.delete()
                    return rtmidi, choice
                except rtmidi.SystemError:
                    continue
        raise OSError("no MIDI backend works here (no ALSA sequencer, no JACK server): try --midi-api jack "
                      "with a running JACK server")
    return rtmidi, getattr(rtmidi, "API_" + _APIS[api])


def input_port_names(api="auto") -> list:
    rtmidi, rtapi = _rtmidi(api)
    midi_in = rtmidi.MidiIn(rtapi=rtapi)
    try:
        return midi_in.get_ports()
    finally:
        midi_in.delete()


class MidiInput:
    """Live MIDI input (python-rtmidi) feeding a :class:`singingbowl.synth.processor.Processor`
    through :class:`MidiMapper`.

    Bytes from the port are parsed with mido; malformed or unknown messages
    are ignored and counted, never raised into the MIDI thread.
    """

    def __init__(self, processor, mapping=None, port=None, virtual=None, api="auto"):
        import mido

        self._mido = mido
        self.processor = processor
        self.mapper = MidiMapper(processor.n_voices, mapping, processor.listener.azimuths_deg)
        self.handled = 0
        self.ignored = 0
        self.malformed = 0
        self.dropped = 0  # messages the queue had no room for
        self._lock = threading.Lock()
        self._queue = queue.SimpleQueue()
        self._thread = None
        rtmidi, rtapi = _rtmidi(api)
        try:
            self.midi_in = rtmidi.MidiIn(rtapi=rtapi, name="singingbowl")
        except rtmidi.SystemError as exc:
            raise OSError(f"MIDI: cannot open the {api} backend: {exc}") from None
        self.midi_in.ignore_types(sysex=True, timing=True, active_sense=True)
        if virtual:
            self.midi_in.open_virtual_port(virtual)
            self.port_name = virtual
        else:
            ports = self.midi_in.get_ports()
            match = [i for i, name in enumerate(ports) if port and port.lower() in name.lower()]
            if not match:
                raise OSError(f"MIDI: no input port matches {port!r} (ports: {', '.join(ports) or 'none'})")
            self.midi_in.open_port(match[0])
            self.port_name = ports[match[0]]

    def _callback(self, event, data=None):
        """rtmidi's callback (on the JACK process thread with the JACK backend):
        it only copies the bytes into the queue; the mapping, preset loads and
        logging happen on the MIDI thread, so that MIDI cannot hold up audio."""
        if self._queue.qsize() >= MIDI_QUEUE_LIMIT:
            self.dropped += 1
            return
        self._queue.put_nowait(bytes(event[0]))

    def _work(self):
        while True:
            raw = self._queue.get()
            if raw is None:
                return
            self._handle(raw)

    def _handle(self, raw: bytes):
        try:
            msg = self._mido.Message.from_bytes(raw)
        except (ValueError, TypeError, IndexError):
            self.malformed += 1
            self.ignored += 1
            log.warning("MIDI: malformed message %s ignored", list(raw))
            return
        try:
            with self._lock:
                before = self.mapper.ignored
                messages = self.mapper.handle(msg)
                for address, args in messages:
                    self.processor.send(address, *args)
                self.handled += 1
                self.ignored += self.mapper.ignored - before
        except (ControlError, ValueError) as exc:
            self.ignored += 1
            log.warning("MIDI %s ignored: %s", msg, exc)
        except Exception:  # never let a message stop the MIDI thread
            self.ignored += 1
            log.exception("MIDI %s ignored after an unexpected error", msg)

    def start(self):
        self._thread = threading.Thread(target=self._work, name="singingbowl-midi", daemon=True)
        self._thread.start()
        self.midi_in.set_callback(self._callback)
        return self

    def stop(self):
        self.midi_in.cancel_callback()
        self.midi_in.close_port()
        self.midi_in.delete()
        self._queue.put(None)
        if self._thread is not None:
            self._thread.join(timeout=2)

"""MIDI: a player's mapping and the bank it plays, through one compiled map.

The mapping itself is compiled (:mod:`singingbowl.synth.midimap`): MIDI bytes
in, the audio block's commands out, the same code for MIDI files rendered
offline (mido, tempo changes at sample accuracy), live input (python-rtmidi,
any backend: ALSA, or JACK MIDI where there is no ALSA sequencer) and the
plugin. This module computes what the map reads (:class:`MidiBank`: which bank
bowl each note plays and its preset rows), binds it to an instrument
(:class:`MidiMapper`). MIDI files are read by :mod:`singingbowl.synth.offline.midifile`, ports by
:mod:`singingbowl.synth.live.midiin`.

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
  CC 4 >= 64 rubs inside, < 64 outside (the rubbing voices and the next notes).
- program change k chooses the bowl of the next notes: 0 the keyboard bank, k the
  bank's k-th bowl on every key (``bowl`` in the map sets it at start).
- clock, active sensing and other real-time bytes are ignored; unknown or
  malformed messages are ignored and counted.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, fields

import numpy as np

from singingbowl import load_bowl
from singingbowl.presets import available
from singingbowl.params import BY_ID
from singingbowl.tomlfile import Table, read_toml

from . import commands as C
from .ratelog import RateLimitedLog

log = logging.getLogger("singingbowl.midi")

ALL_SOUND_OFF = 120  # channel mode messages (MIDI 1.0): silence at once
RESET_ALL_CONTROLLERS = 121  # controllers back to their defaults, sustain released
ALL_NOTES_OFF = 123  # every held note released (sustained ones ring on until the pedal is up)


#: how far a bank bowl chosen for the whole keyboard (``bowl``, program change) is transposed, semitones
SOLO_RANGE_SEMITONES = 24.0

#: the listener azimuths (deg) at which the presets' ``play.strike_hz`` was measured (the default pair's;
#: ``tools/choose_playing.py --pitches`` measures them again after a change of the default)
STRIKE_MEASURED_AT = (BY_ID["listener_left"].default, BY_ID["listener_right"].default)


@dataclass(frozen=True)
class MidiMap:
    """The MIDI mapping (units in the field names)."""

    channel: int = 0  # 0: all channels, else 1..16
    mode: str = "split"  # "split", "strike" or "rub"
    split_velocity: int = 64
    bank: tuple = ("scaled-60", "wang-large-67", "inacio-bowl4", "scaled-110", "scaled-145", "terwagne-tibet2",
                   "inacio-bowl1", "terwagne-tibet1", "inacio-bowl2", "terwagne-tibet3", "terwagne-tibet4",
                   "inacio-bowl3", "scaled-600")
    bowl: str = "bank"  # "bank": each key the bank bowl nearest it (keys); a bank bowl's name: that bowl on
    # every key within SOLO_RANGE_SEMITONES of its pitch, transposed to it (program k chooses the same: 0 the
    # bank, k its k-th bowl)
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
    # every note transposed so that A4 sounds here, Hz (0: at tuning_a4_hz); the keys keep the bowls the
    # tuning gives them (midimap.reference_shift): the plugin's Reference pitch, which moves live
    reference_pitch_hz: float = 0.0
    tuning_scl: str = ""  # a Scala scale (.scl): each key sounds its pitch in it; "": 12-TET at tuning_a4_hz
    keyboard_map: str = ""  # a Scala keyboard mapping (.kbm) for tuning_scl; "": degree 0 on key 60
    keys: str = "tuned"  # "tuned": every key the bank bowl nearest its pitch, transposed to it;
    # "natural": each bank bowl at its own pitch, untransposed, on the key nearest it (other keys silent)
    force_cc: int = 1
    speed_cc: int = 2
    side_cc: int = 4
    sustain_cc: int = 64
    aftertouch_force: bool = True
    mpe: str = "off"  # MPE zones until an MPE Configuration Message: "off", "lower", "upper", "both"
    pressure_floor: float = 0.5  # an MPE note's force at pressure 0, times its bowl's playing force
    pressure_top: float = 1.5  # ... at pressure 127
    slide_cc: int = 74  # the MPE slide controller (per note, on a member channel)
    slide: str = "speed"  # what the slide moves: "speed", "angle" (where the next note lands) or "off"
    slide_low: float = 0.5  # an MPE note's speed at slide 0, times its bowl's playing speed (64: 1)
    slide_high: float = 1.5  # ... at slide 127
    release_velocity: bool = True  # a note-off's velocity sets how quickly the puja lifts (64: 50 ms)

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
    floor = t.number("pressure_floor", 0.0, 4.0, default=d.pressure_floor, unit="x the bowl's force")
    top = t.number("pressure_top", 0.0, 4.0, default=d.pressure_top, unit="x the bowl's force")
    if floor > top:
        raise t.error("pressure_floor", floor, f"must be <= pressure_top = {top:g}")
    return MidiMap(
        channel=t.integer("channel", 0, 16, default=d.channel, allowed="0 (all) or 1 to 16"),
        mode=t.text("mode", d.mode, choices=("split", "strike", "rub")),
        split_velocity=t.integer("split_velocity", 1, 127, default=d.split_velocity),
        bank=t.texts("bank", d.bank),
        bowl=_bowl_choice(t, t.texts("bank", d.bank), d.bowl),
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
        reference_pitch_hz=_reference_pitch(t, d),
        tuning_scl=t.text("tuning_scl", d.tuning_scl),
        keyboard_map=t.text("keyboard_map", d.keyboard_map),
        keys=t.text("keys", d.keys, choices=("tuned", "natural")),
        force_cc=t.integer("force_cc", 0, 127, default=d.force_cc),
        speed_cc=t.integer("speed_cc", 0, 127, default=d.speed_cc),
        side_cc=t.integer("side_cc", 0, 127, default=d.side_cc),
        sustain_cc=t.integer("sustain_cc", 0, 127, default=d.sustain_cc),
        aftertouch_force=t.boolean("aftertouch_force", d.aftertouch_force),
        mpe=t.text("mpe", d.mpe, choices=("off", "lower", "upper", "both")),
        pressure_floor=floor, pressure_top=top,
        slide_cc=t.integer("slide_cc", 0, 127, default=d.slide_cc),
        slide=t.text("slide", d.slide, choices=("speed", "angle", "off")),
        slide_low=t.number("slide_low", 0.0, 1.0, default=d.slide_low, unit="x the bowl's speed"),
        slide_high=t.number("slide_high", 1.0, 4.0, default=d.slide_high, unit="x the bowl's speed"),
        release_velocity=t.boolean("release_velocity", d.release_velocity),
    )


def _reference_pitch(t: Table, d) -> float:
    """``reference_pitch_hz``: 0 (none: A4 at the tuning's) or 400 to 480 Hz."""
    value = t.number("reference_pitch_hz", 0.0, 480.0, default=d.reference_pitch_hz, unit="Hz (0: tuning_a4_hz)")
    if 0.0 < value < 400.0:
        raise t.error("reference_pitch_hz", value, "must be 0 (A4 at tuning_a4_hz) or 400 to 480 Hz")
    return value


def _bowl_choice(t: Table, bank, default) -> str:
    name = t.text("bowl", default)
    if name != "bank" and name not in bank:
        raise t.error("bowl", name, f"must be \"bank\" or one of the bank's bowls ({', '.join(bank)})")
    return name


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


class MidiBank:
    """Which bank bowl, puja and transposition every MIDI note plays, struck and rubbed.

    Computed once when the instrument is prepared (or the plugin built): the
    compiled map (:mod:`singingbowl.synth.midimap`) only reads its tables.

    Parameters
    ----------
    mapping : MidiMap, optional

    A strike is tuned by the pitch heard of it at the reference listeners (:data:`STRIKE_MEASURED_AT`,
    the default microphone pair's), wherever the instrument's microphones are: moving them changes what
    is heard of a note, not which note a key plays (as moving a microphone in front of a real bowl),
    so that ``render --mic ...`` and the plugin's microphone parameters, which a player moves while
    notes sound, play the same notes. Likewise it is tuned at the default contact angle whatever the
    map's ``contact_angle_deg``: the angle is a live control (CC 3, the plugin's Contact angle) that moves
    where the next notes land, not which pitch a key plays (a split pair struck elsewhere sounds its two
    frequencies in other proportions, as a real bowl does).
    """

    def __init__(self, mapping: MidiMap | None = None):
        self.map = (mapping or MidiMap()).validate()
        self.bank = []  # BankBowl per bowl of the map's bank
        # the presets' play.strike_hz was measured (tools/choose_playing.py) at the default contact angle
        # with rim listeners at STRIKE_MEASURED_AT (estimated there for a preset without it)
        angle = BY_ID["contact_angle"].default
        for name in self.map.bank:
            bowl = load_bowl(name)
            struck = bowl.play_strike_hz if math.isfinite(bowl.play_strike_hz) else \
                strike_pitch(bowl, angle, STRIKE_MEASURED_AT)
            self.bank.append(BankBowl(name, bowl, self._note(struck), self._note(rub_pitch(bowl))))
        # the (fractional) note each key asks for, at the map's A4 (NaN: the key is not mapped)
        self.key_notes = np.arange(128, dtype=np.float64)
        if self.map.tuning_scl or self.map.keyboard_map:
            from .tuning import load_tuning

            hz = load_tuning(self.map.tuning_scl, self.map.keyboard_map, self.map.tuning_a4_hz)
            with np.errstate(invalid="ignore"):
                self.key_notes = 69 + 12 * np.log2(hz / self.map.tuning_a4_hz)
        # the bowl choices (0: the keyboard bank, k: the bank's bowl k on every key) and the pujas of rubs
        # (0: each bowl's own; j: the j-th of the presets' pujas; the map's puja chooses one)
        self.choices = ("bank", *self.map.bank)
        self.pujas = ("", *sorted(set(available("pujas")) | ({self.map.puja} - {""})))
        self.presets = []  # (bowl name, puja, semitones) of each preset some note plays
        self.note_table = np.full((len(self.choices) * len(self.pujas) * 2, 128), -1, dtype=np.int64)
        index = {}
        for c in range(len(self.choices)):
            for row, strike in enumerate((True, False)):
                tuned = [self.tune(note, strike, c) for note in range(128)]
                for j, puja_choice in enumerate(self.pujas):
                    for note, hit in enumerate(tuned):
                        if hit is None:
                            continue
                        name, shift = hit
                        if strike:
                            puja = self.map.strike_puja
                        else:
                            puja = puja_choice or self._bowl(name).play_puja
                        key = (name, puja, round(shift, 6))
                        if key not in index:
                            index[key] = len(self.presets)
                            self.presets.append((name, puja, float(shift)))
                        self.note_table[(c * len(self.pujas) + j) * 2 + row, note] = index[key]
        self.choice = self.choices.index(self.map.bowl)
        self.puja_choice = self.pujas.index(self.map.puja) if self.map.puja else 0

    @property
    def note_preset(self) -> np.ndarray:
        """The bank preset of each note struck (row 0) and rubbed (row 1) with the map's bowl choice and
        puja, -1: not played (a view of :attr:`note_table`)."""
        row = (self.choice * len(self.pujas) + self.puja_choice) * 2
        return self.note_table[row:row + 2]

    def _bowl(self, name):
        return next(b.bowl for b in self.bank if b.name == name)

    def _note(self, hz: float) -> float:
        """The (fractional) MIDI note of a frequency at the map's tuning."""
        return 69 + 12 * math.log2(hz / self.map.tuning_a4_hz)

    def tune(self, note: int, strike: bool = True, choice: int = 0):
        """``(bank bowl, semitones)`` for a key struck or rubbed, or None when out of the bank's
        range (or not mapped). The key asks for its pitch in the map's tuning (twelve-tone equal
        temperament at ``tuning_a4_hz``, or a Scala scale). A struck note is tuned by the pitch heard of its (2,0)
        pair (:func:`strike_pitch`), a rubbed one by the frequency it sings at
        (:func:`rub_pitch`). ``choice`` 0: the bank bowl nearest the key (or, with ``keys = "natural"``,
        the bowl on its own key); ``k``: the bank's bowl k on every key within
        :data:`SOLO_RANGE_SEMITONES` of its pitch."""
        key = (lambda b: b.strike_note) if strike else (lambda b: b.rub_note)
        if choice == 0 and self.map.keys == "natural":  # each bowl untransposed, on the key nearest its own pitch
            here = [b for b in self.bank if round(key(b)) == note]
            return (here[0].name, 0.0) if here else None
        target = float(self.key_notes[note])
        if not math.isfinite(target):
            return None  # not mapped by the keyboard map
        if choice == 0:
            b = min(self.bank, key=lambda b: abs(target - key(b)))
            limit = self.map.max_shift_semitones
        else:
            b, limit = self.bank[choice - 1], SOLO_RANGE_SEMITONES
        shift = target - key(b)
        if abs(shift) > limit:
            return None
        if not strike and b.bowl.play_rub_tuning:
            # a transposed bowl does not sing exactly its pitch times the transposition: the
            # measured deviation (the preset's play.rub_cents), interpolated, is taken off
            shifts, cents = b.bowl.play_rub_tuning
            shift -= float(np.interp(shift, shifts, cents)) / 100.0
        return b.name, shift

    def config(self) -> np.ndarray:
        """The map's settings as the compiled map reads them (``midimap.CF_*``)."""
        from . import midimap as M

        m = self.map
        cfg = np.zeros(M.N_CFG)
        cfg[M.CF_CHANNEL] = m.channel
        cfg[M.CF_MODE] = M.MODES[m.mode]
        cfg[M.CF_SPLIT_VELOCITY] = m.split_velocity
        cfg[M.CF_STRIKE_MIN], cfg[M.CF_STRIKE_MAX] = m.strike_speed_min_m_per_s, m.strike_speed_max_m_per_s
        cfg[M.CF_FORCE_MIN], cfg[M.CF_FORCE_MAX] = m.force_min_n, m.force_max_n
        cfg[M.CF_SPEED_MIN], cfg[M.CF_SPEED_MAX] = m.speed_min_m_per_s, m.speed_max_m_per_s
        cfg[M.CF_RUB_FORCE], cfg[M.CF_RUB_SPEED] = m.rub_force_n, m.rub_speed_m_per_s
        cfg[M.CF_TAP_MIN], cfg[M.CF_TAP_MAX] = m.rub_strike_min_m_per_s, m.rub_strike_max_m_per_s
        cfg[M.CF_ANGLE_DEG] = m.contact_angle_deg
        cfg[M.CF_ANGLE_CC], cfg[M.CF_FORCE_CC], cfg[M.CF_SPEED_CC] = m.angle_cc, m.force_cc, m.speed_cc
        cfg[M.CF_SIDE_CC], cfg[M.CF_SUSTAIN_CC] = m.side_cc, m.sustain_cc
        cfg[M.CF_AFTERTOUCH] = 1.0 if m.aftertouch_force else 0.0
        cfg[M.CF_MPE] = M.MPES[m.mpe]
        cfg[M.CF_PRESSURE_FLOOR], cfg[M.CF_PRESSURE_TOP] = m.pressure_floor, m.pressure_top
        cfg[M.CF_SLIDE_CC], cfg[M.CF_SLIDE_TO] = m.slide_cc, M.SLIDES[m.slide]
        cfg[M.CF_SLIDE_LOW], cfg[M.CF_SLIDE_HIGH] = m.slide_low, m.slide_high
        cfg[M.CF_RELEASE] = 1.0 if m.release_velocity else 0.0
        cfg[M.CF_BOWL], cfg[M.CF_PUJA] = self.choice, self.puja_choice
        cfg[M.CF_N_CHOICES], cfg[M.CF_N_PUJAS] = len(self.choices), len(self.pujas)
        cfg[M.CF_A4] = m.tuning_a4_hz
        cfg[M.CF_TRANSPOSE] = M.reference_shift(m.reference_pitch_hz, m.tuning_a4_hz)
        return cfg

    def preset_tables(self, pool):
        """What the compiled map loads every preset from, for ``pool`` (its width, sub-steps and
        listener; the rows themselves are computed at each load for the pool's rate,
        :func:`singingbowl.synth.midimap.fill_preset`): ``(p_desc, p_audible, bank_modal, bank_orders,
        pair_params, play)`` (:mod:`singingbowl.synth.midimap`'s arrays)."""
        from singingbowl import load_puja
        from singingbowl.engine import kernel_params
        from singingbowl.layout import P_HAND_GAP
        from singingbowl.model import semitone_ratio

        from .pool import HAND_GAP_M

        n = pool.n_modes
        names = [b.name for b in self.bank]
        modal = np.zeros((len(self.bank), 2, 3, n))
        orders = np.zeros((len(self.bank), n), dtype=np.int64)
        for k, b in enumerate(self.bank):
            bowl, m = b.bowl, b.bowl.n_modes
            if m > n:
                raise ValueError(f"bowl {bowl.name!r} has {m} mode pairs; this instrument was prepared for at "
                                 f"most {n} (max_modes)")
            modal[k, 0, :, :m] = bowl.frequency_a_hz, bowl.damping_a, bowl.mass_a_kg
            modal[k, 1, :, :m] = bowl.frequency_b_hz, bowl.damping_b, bowl.mass_b_kg
            orders[k, :m] = bowl.orders
            orders[k, m:] = int(bowl.orders[-1]) + 1 + np.arange(n - m)  # inert padding modes
        pairs, pair_rows = {}, []
        desc = np.zeros((len(self.presets), 4))
        audible = np.zeros((len(self.presets), n))
        play = np.zeros((len(self.presets), 3))
        h = 1.0 / (pool.sample_rate * pool.substeps)
        for p, (name, puja, shift) in enumerate(self.presets):
            k = names.index(name)
            if (k, puja) not in pairs:
                params = kernel_params(self.bank[k].bowl, load_puja(puja), h, pool.substeps)
                params[P_HAND_GAP] = HAND_GAP_M
                pairs[(k, puja)] = len(pair_rows)
                pair_rows.append(params)
            bowl = self.bank[k].bowl
            desc[p] = k, pairs[(k, puja)], shift, bowl.radius_m
            # the load multiplies them by the microphones' gains at its pitch (midimap.preset_weights)
            audible[p, :bowl.n_modes] = bowl.radiation_weight
            # (the lowest frequency transposed: min(a, b) * x is min(a * x, b * x) to the bit)
            play[p] = (bowl.play_force_n, bowl.play_speed_m_per_s,
                       min(bowl.frequency_a_hz[0], bowl.frequency_b_hz[0]) * semitone_ratio(shift))
        return desc, audible, modal, orders, np.array(pair_rows), play


def listener_config(cfg, listener) -> None:
    """The map's settings (``midimap.CF_MIC*``) for ``listener``: its microphone pair, whose gains per order a
    load computes (:func:`singingbowl.synth.midimap.preset_weights`), or none (rim listeners)."""
    from . import midimap as M

    mic = listener.mic
    cfg[M.CF_MIC] = 0.0 if mic is None else 1.0
    if mic is not None:
        cfg[M.CF_MIC_SPACING], cfg[M.CF_MIC_DISTANCE] = mic.spacing, mic.distance_m
        cfg[M.CF_MIC_HEIGHT], cfg[M.CF_MIC_AZIMUTH] = mic.height_m, mic.azimuth_deg


class MidiMapper:
    """The compiled MIDI map bound to one instrument: MIDI bytes in, commands posted.

    Parameters
    ----------
    processor : singingbowl.synth.processor.Processor
        A prepared instrument.
    mapping : MidiMap, optional
    live : bool
        False: the caller renders too (offline): a load waits for no one. True: a
        control thread (the audio thread renders): a load that finds no free preset
        slot waits for the block, at most ``pool.SLOT_WAIT_S``.
    """

    def __init__(self, processor, mapping: MidiMap | None = None, live: bool = False):
        from . import midimap as M

        self._M = M
        self.processor = processor
        self.pool = processor.pool
        self.bank = MidiBank(mapping)
        self.map = self.bank.map
        self.cfg = self.bank.config()
        self.cfg[M.CF_RATE], self.cfg[M.CF_H] = self.pool.sample_rate, 1.0 / (self.pool.sample_rate *
                                                                            self.pool.substeps)
        self.cfg[M.CF_FRACTION] = self.pool.listener.max_fraction_of_nyquist
        listener_config(self.cfg, self.pool.listener)
        self.st, self.vs, self.chan = M.new_state(processor.n_voices, M.MPES[self.map.mpe])
        *self.rows, self.play = self.bank.preset_tables(self.pool)
        self.out = np.zeros((M.out_rows(processor.n_voices), 3))
        self.live = live
        self._log = RateLimitedLog(log, "MIDI")

    # -- counts ---------------------------------------------------------------
    @property
    def events(self) -> int:
        """Channel messages read."""
        return int(self.st[self._M.ST_EVENTS])

    @property
    def ignored(self) -> int:
        return int(self.st[self._M.ST_IGNORED])

    @property
    def ignored_kinds(self) -> dict:
        """Ignored messages by kind."""
        M = self._M
        kinds = {"out_of_range": M.ST_OUT_OF_RANGE, "program_change": M.ST_PROGRAM,
                 "other": M.ST_OTHER}
        return {k: int(self.st[i]) for k, i in kinds.items() if self.st[i]}

    def preset(self, index: int):
        """``(bowl, puja, semitones)`` of bank preset ``index`` (a ``CMD_LOAD``'s value)."""
        return self.bank.presets[int(index)]

    # -- mapping ----------------------------------------------------------------
    def map_bytes(self, status: int, d1: int = 0, d2: int = 0) -> int:
        """Map one message into :attr:`out` (nothing posted); returns the commands' count."""
        M = self._M
        before = self.st[M.ST_OUT_OF_RANGE]
        count = M.map_event(self.cfg, self.st, self.vs, self.chan, self.bank.note_table, self.play,
                            int(status), int(d1), int(d2), self.out)
        if self.st[M.ST_OUT_OF_RANGE] != before:
            self._log.warning("note outside the bank", f"note {int(self.st[M.ST_LAST_OUT_OF_RANGE])} is outside "
                              f"the bank's range (+-{self.map.max_shift_semitones:g} semitones of its bowls): "
                              "ignored")
        return count

    def feed(self, status: int, d1: int = 0, d2: int = 0) -> list:
        """Map one message and post its commands. Returns them as ``(code, voice, value)``
        (a load's value: the bank preset, :meth:`preset`)."""
        count = self.map_bytes(status, d1, d2)
        commands = [(int(c), int(v), float(x)) for c, v, x in self.out[:count]]
        if count:
            self._post(count)
        return commands

    def handle(self, msg) -> list:
        """:meth:`feed` for a mido message (sysex and meta messages are ignored)."""
        if msg.type == "sysex" or getattr(msg, "is_meta", False):
            return []
        raw = msg.bytes()
        return self.feed(raw[0], raw[1] if len(raw) > 1 else 0, raw[2] if len(raw) > 2 else 0)

    def _post(self, count):
        import time

        from .pool import SLOT_WAIT_S

        pool, M = self.pool, self._M
        deadline = time.monotonic() + SLOT_WAIT_S
        while True:
            with pool.lock:
                done = M.post_mapped(pool.arrays, self.cfg, *self.rows, self.out, count, not self.live)
            if done >= 0:
                return
            if time.monotonic() > deadline:
                pool.arrays.stats[C.S_DROPPED] += count
                self._log.warning("no preset slot", "every preset slot is waiting for the audio thread: "
                                  f"{count} commands dropped")
                return
            time.sleep(0.001)

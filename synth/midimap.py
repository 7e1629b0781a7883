"""The MIDI map, compiled: raw MIDI bytes to the audio block's commands.

One mapper for every way the instrument hears MIDI: ``render --midi`` (a file,
offline), ``play`` (live input) and the plugin (the host's MIDI, on its audio
thread). :func:`map_event` reads one channel message (status, data 1, data 2)
and writes the commands it means into a small buffer ``out`` (rows of code,
voice, value); :func:`post_mapped` posts them to the block's ring, filling a
preset slot from the MIDI bank for each load. Both are compiled, take only
arrays, allocate nothing and never wait, so the plugin runs them on the host's
audio thread with no Python.

What is computed once, in Python, when the instrument is prepared (or when the
plugin is built): which bank bowl and transposition every note plays, struck
and rubbed (:class:`singingbowl.synth.midi.MidiBank`), and the preset rows of
each (the exact-step coefficients at the sample rate).

The arrays (names of their columns below):

- ``cfg`` (float64, ``N_CFG``): the map's settings (:class:`singingbowl.synth.midi.MidiMap`);
- ``st`` (float64, ``N_ST``): the map's state and counters;
- ``vs`` (float64, voices x ``N_VS``): what each voice holds;
- ``chan`` (float64, 16 x ``N_CHAN``): per channel, the last MSB of each controller (columns
  0-127, for 14-bit pairs and registered parameters) and its wheel, bend range, pressure and slide
  (``CH_*``: what MPE keeps per member channel);
- ``note_preset`` (int64, choices x pujas x 2 rows, 128): the bank preset of each note struck
  (row 0) and rubbed (row 1) for each bowl choice (``CF_BOWL``) and puja (``CF_PUJA``), row
  ``(bowl * pujas + puja) * 2 + rubbed``; -1: outside the bank's range;
- ``preset_play`` (float64, presets x 3): each bank preset's playing force (N) and speed (m/s), and
  its lowest mode frequency (Hz: at or above the Nyquist frequency, the note is not played);
- ``p_desc`` (float64, presets x 4): each preset's bank bowl, its (bowl, puja) parameter row, its
  transposition (semitones) and its bowl's rim radius (m); ``p_audible`` (presets x modes): its radiation
  weights (a load multiplies them by the microphones' gains, ``CF_MIC``, and cuts them at the Nyquist
  frequency); ``bank_modal`` (float64, bowls x 2 x 3 x
  modes): each bank bowl's mode frequencies (Hz), damping ratios and modal masses (kg), per family,
  0 for padding modes; ``bank_orders`` (int64, bowls x modes); ``pair_params`` (float64, bowl x puja
  rows, ``P_*``): from these a load computes the preset's rows at ``CF_RATE`` (:func:`fill_preset`);
- ``out`` (float64, >= :func:`out_rows` x 3): the commands of one event.
"""

from __future__ import annotations

from pathlib import Path

from singingbowl.cache_guard import _PACKAGE, ensure_fresh_cache

from .block import BLOCK_SOURCES

_HERE = Path(__file__).resolve().parent
# the map's compiled functions call the block's and the physics' preparation (exact_step, set_step,
# silence_above, the microphones' gains): Numba's cache follows only this file, the guard all of them
ensure_fresh_cache(_HERE, ("midimap",), BLOCK_SOURCES + (_HERE / "midimap.py",) + tuple(
    _PACKAGE / f for f in ("integrator.py", "engine.py", "model.py", "microphones.py")), "synth-midimap")

import math  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from singingbowl.engine import LIFT_S, set_step  # noqa: E402
from singingbowl.integrator import exact_step  # noqa: E402
from singingbowl.layout import C_DAMP, C_MASS, C_STIFF, W_INV_N, W_N  # noqa: E402
from singingbowl.microphones import mode_gains_into, pair_geometry  # noqa: E402
from singingbowl.model import audible_limit_hz, semitone_ratio, silence_above  # noqa: E402

from . import commands as C  # noqa: E402
from .block import apply_commands, glide_listener  # noqa: E402
from .sync import claim_slot, publish_command  # noqa: E402

# --- settings: cfg[index] -----------------------------------------------------
(
    CF_CHANNEL,  # 0: every channel, else 1..16
    CF_MODE,  # MODE_* below
    CF_SPLIT_VELOCITY,  # velocity from which a note strikes (split mode)
    CF_STRIKE_MIN,  # strike speed at velocity 0 and 127, m/s
    CF_STRIKE_MAX,
    CF_FORCE_MIN,  # force controller range, N
    CF_FORCE_MAX,
    CF_SPEED_MIN,  # speed controller range, m/s
    CF_SPEED_MAX,
    CF_RUB_FORCE,  # force of a rub at note-on, N (0: the bowl's own)
    CF_RUB_SPEED,  # speed of a rub at note-on, m/s (0: the bowl's own)
    CF_TAP_MIN,  # a rub's starting strike at velocity 1 and split_velocity - 1, m/s
    CF_TAP_MAX,
    CF_ANGLE_DEG,  # contact angle of strikes and rubs, deg
    CF_ANGLE_CC,  # controller numbers
    CF_FORCE_CC,
    CF_SPEED_CC,
    CF_SIDE_CC,
    CF_SUSTAIN_CC,
    CF_AFTERTOUCH,  # 1: channel and poly pressure set the force
    CF_MPE,  # MPE zones at start (MPE_* below); an MPE Configuration Message changes them
    CF_SLIDE_CC,  # the MPE slide controller (74)
    CF_SLIDE_TO,  # SLIDE_* below
    CF_PRESSURE_FLOOR,  # an MPE note's force at pressure 0 and 127, as fractions of its bowl's playing force
    CF_PRESSURE_TOP,
    CF_SLIDE_LOW,  # an MPE note's speed at slide 0 and 127, fractions of its bowl's playing speed (64: 1)
    CF_SLIDE_HIGH,
    CF_RELEASE,  # 1: a note-off's release velocity sets how quickly the puja lifts
    CF_BOWL,  # the bowl choice: 0 the keyboard bank, k >= 1 the bank's bowl k played across the keyboard
    CF_PUJA,  # the puja of rubs: 0 each bowl's own, j >= 1 puja j of the map's list (MidiBank.pujas)
    CF_N_CHOICES,  # bowl choices (1 + bank bowls) and pujas (1 + pujas) in the note table
    CF_N_PUJAS,
    CF_RATE,  # the sample rate the presets are loaded for, Hz
    CF_H,  # its sub-step, s
    CF_FRACTION,  # the listener's fraction of the Nyquist frequency heard (modes above it are silent)
    CF_MIC,  # 1: a microphone pair (its gains per order at each load), 0: rim listeners (none)
    CF_MIC_SPACING,  # the pair: spacing of the capsules, m; distance from the bowl's axis, m; height above
    CF_MIC_DISTANCE,  # the rim, m; azimuth, deg (singingbowl.microphones.MicPair)
    CF_MIC_HEIGHT,
    CF_MIC_AZIMUTH,
    CF_A4,  # the map's tuning_a4_hz, Hz (its note table's)
    CF_TRANSPOSE,  # every load transposed by this many semitones (the reference pitch: reference_shift)
) = range(42)
N_CFG = 42
MODE_SPLIT, MODE_STRIKE, MODE_RUB = 0.0, 1.0, 2.0
MPE_OFF, MPE_LOWER, MPE_UPPER, MPE_BOTH = 0.0, 1.0, 2.0, 3.0
MPES = {"off": MPE_OFF, "lower": MPE_LOWER, "upper": MPE_UPPER, "both": MPE_BOTH}
SLIDE_SPEED, SLIDE_ANGLE, SLIDE_OFF = 0.0, 1.0, 2.0
SLIDES = {"speed": SLIDE_SPEED, "angle": SLIDE_ANGLE, "off": SLIDE_OFF}
MPE_MEMBER_BEND = 48.0  # semitones: a member channel's bend range until RPN 0 changes it (MPE 1.0)
MPE_MANAGER_BEND = 2.0  # semitones: a manager channel's
LIFT_FASTEST_S, LIFT_SLOWEST_S = LIFT_S / 4.0, LIFT_S * 4.0  # a lift at release velocity 127 and 1
MODES = {"split": MODE_SPLIT, "strike": MODE_STRIKE, "rub": MODE_RUB}

# --- state and counters: st[index] ---------------------------------------------
(
    ST_SUSTAIN,  # 1: the sustain pedal is down
    ST_CLOCK,  # note-ons so far (voice ages)
    ST_FORCE,  # force set by the controller, N (NaN: none yet)
    ST_SPEED,  # speed set by the controller, m/s (NaN: none yet)
    ST_ANGLE,  # contact angle set by the controller, deg (NaN: none yet)
    ST_EVENTS,  # channel messages read (system messages are not counted)
    ST_IGNORED,  # of those, ignored (the kinds below, and the other channels' messages)
    ST_OUT_OF_RANGE,  # notes outside the bank's range
    ST_PROGRAM,  # program changes (this map does not change programs)
    ST_OTHER,  # pressure with aftertouch off, malformed or unknown messages
    ST_LAST_OUT_OF_RANGE,  # the last note ignored as out of range (for the log)
    ST_BEND,  # the pitch wheel's bend, semitones
    ST_BEND_RANGE,  # the pitch wheel's range, semitones (RPN 0; default 2)
    ST_LOWER,  # member channels of the MPE lower zone (manager channel 1, members 2..): 0, no zone
    ST_UPPER,  # member channels of the MPE upper zone (manager channel 16, members 15 down): 0, no zone
    ST_MCM,  # MPE Configuration Messages heard
) = range(16)
N_ST = 16
RPN_MSB, RPN_LSB, DATA_MSB, DATA_LSB = 101, 100, 6, 38  # controllers of a registered parameter number
RPN_BEND_RANGE, RPN_MPE = 0, 6  # registered parameters: pitch bend sensitivity, MPE configuration
BEND_RANGE_SEMITONES = 2.0  # the pitch wheel's range until RPN 0 changes it (MIDI 1.0's default)

# --- per voice: vs[voice, column] -------------------------------------------
(
    VS_NOTE,  # the note it holds or rang, -1: none
    VS_PRESET,  # its bank preset, -1: not the map's
    VS_RUBBING,  # 1: its puja rubs
    VS_AGE,  # the note-on clock when it was given its note
    VS_RELEASED,  # 1: its note is off
    VS_CHANNEL,  # the channel (0-15) of an MPE zone its note was played on; -1: a conventional channel
    VS_TOUCHED,  # 1: an MPE note's pressure has risen above 0 (from then on pressure sets its force)
    VS_TRANSPOSE,  # the map's transposition (CF_TRANSPOSE, semitones) its preset was loaded with
) = range(8)
N_VS = 8

# --- per channel: chan[channel, column] --------------------------------------
CH_BEND = 128  # the channel's wheel, semitones
CH_RANGE = 129  # its bend range, semitones (MPE: 48 on member channels, 2 on a manager)
CH_PRESSURE = 130  # its last channel pressure, 0..1 (NaN: none yet)
CH_SLIDE = 131  # its last slide (CF_SLIDE_CC), 0..1 (NaN: none yet)
N_CHAN = 132

ALL_SOUND_OFF = 120  # channel mode messages (MIDI 1.0): silence at once
RESET_ALL_CONTROLLERS = 121  # controllers back to their defaults, sustain released
ALL_NOTES_OFF = 123  # every held note released (sustained ones ring on until the pedal is up)


def out_rows(n_voices: int) -> int:
    """Rows of ``out`` that one event may need (a controller that moves every voice)."""
    return 2 * n_voices + 16


def new_state(n_voices: int, mpe: float = MPE_OFF):
    """``(st, vs, chan)`` of a map that has heard nothing, with the MPE zones ``mpe`` (``MPE_*``:
    lower or upper: one zone of 15 member channels; both: two of 7, MPE 1.0's split)."""
    st = np.zeros(N_ST)
    st[ST_FORCE] = st[ST_SPEED] = st[ST_ANGLE] = np.nan
    st[ST_BEND_RANGE] = BEND_RANGE_SEMITONES
    vs = np.zeros((n_voices, N_VS))
    vs[:, VS_NOTE] = -1.0
    vs[:, VS_PRESET] = -1.0
    vs[:, VS_RELEASED] = 1.0
    vs[:, VS_CHANNEL] = -1.0
    chan = np.zeros((16, N_CHAN))
    chan[:, RPN_MSB] = chan[:, RPN_LSB] = 127.0  # no registered parameter selected
    chan[:, CH_RANGE] = BEND_RANGE_SEMITONES
    chan[:, CH_PRESSURE] = chan[:, CH_SLIDE] = np.nan
    if mpe == MPE_LOWER or mpe == MPE_BOTH:
        _configure_zone(st, chan, 0, 15.0 if mpe == MPE_LOWER else 7.0)
    if mpe == MPE_UPPER or mpe == MPE_BOTH:
        _configure_zone(st, chan, 15, 15.0 if mpe == MPE_UPPER else 7.0)
    return st, vs, chan


@njit(cache=True, error_model="numpy", inline="always")
def _emit(out, count, code, voice, value):
    out[count, 0] = code
    out[count, 1] = voice
    out[count, 2] = value
    return count + 1


@njit(cache=True, error_model="numpy", inline="always")
def _scale(value, top, lo, hi):
    return lo + (hi - lo) * value / top


# --- MPE zones --------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _zone(st, channel):
    """The MPE zone of a channel (0-15): 1 lower, 2 upper, 0 none (a conventional channel)."""
    if st[ST_LOWER] > 0.0 and channel <= st[ST_LOWER]:
        return 1
    if st[ST_UPPER] > 0.0 and channel >= 15.0 - st[ST_UPPER]:
        return 2
    return 0


@njit(cache=True, error_model="numpy", inline="always")
def _manager(zone):
    return 0 if zone == 1 else 15


@njit(cache=True, error_model="numpy")
def _configure_zone(st, chan, manager, members):
    """An MPE Configuration Message on ``manager`` (0: the lower zone, 15: the upper) with
    ``members`` member channels (0: no zone). A zone that would overlap the other shrinks the
    other (MPE 1.0, 2.1.1); the zone's bend ranges return to their defaults (48 semitones on
    the member channels, 2 on the manager)."""
    members = min(15.0, max(0.0, members))
    if manager == 0:
        st[ST_LOWER] = members
        if st[ST_UPPER] > 0.0 and members + st[ST_UPPER] > 14.0:
            st[ST_UPPER] = max(0.0, 14.0 - members)
        first, last = 1, int(members)
    else:
        st[ST_UPPER] = members
        if st[ST_LOWER] > 0.0 and members + st[ST_LOWER] > 14.0:
            st[ST_LOWER] = max(0.0, 14.0 - members)
        first, last = 15 - int(members), 14
    chan[manager, CH_RANGE] = MPE_MANAGER_BEND
    for c in range(first, last + 1):
        chan[c, CH_RANGE] = MPE_MEMBER_BEND


@njit(cache=True, error_model="numpy")
def _hears(st, vs, v, channel):
    """Whether voice ``v`` takes a controller sent on ``channel``: every voice on a conventional
    channel; on a zone's manager channel, the voices of its zone; on a member channel, its notes."""
    zone = _zone(st, channel)
    if zone == 0:
        return True
    vc = vs[v, VS_CHANNEL]
    if vc < 0.0:
        return False
    if channel == _manager(zone):
        return _zone(st, int(vc)) == zone
    return vc == channel


@njit(cache=True, error_model="numpy")
def _voice_bend(st, vs, chan, v):
    """The bend (semitones) of voice ``v``: a conventional note, the wheel's; an MPE note, its
    own channel's plus its zone's manager channel's (MPE 1.0: they add)."""
    vc = vs[v, VS_CHANNEL]
    if vc < 0.0:
        return st[ST_BEND]
    c = int(vc)
    zone = _zone(st, c)
    if zone == 0:
        return chan[c, CH_BEND]
    m = _manager(zone)
    return chan[c, CH_BEND] + (chan[m, CH_BEND] if c != m else 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def _pressure_force(cfg, preset_play, p, x):
    """An MPE note's force at pressure ``x`` (0..1), N: from ``CF_PRESSURE_FLOOR`` times its bowl's
    playing force (a light touch still sings) to ``CF_PRESSURE_TOP`` times it."""
    return preset_play[p, 0] * (cfg[CF_PRESSURE_FLOOR] + (cfg[CF_PRESSURE_TOP] - cfg[CF_PRESSURE_FLOOR]) * x)


@njit(cache=True, error_model="numpy", inline="always")
def _slide_speed(cfg, preset_play, p, x):
    """An MPE note's speed at slide ``x`` (0..1; 64/127 the centre), m/s: its bowl's playing speed
    at the centre, ``CF_SLIDE_LOW`` and ``CF_SLIDE_HIGH`` times it at the ends."""
    centre = 64.0 / 127.0
    if x <= centre:
        k = cfg[CF_SLIDE_LOW] + (1.0 - cfg[CF_SLIDE_LOW]) * x / centre
    else:
        k = 1.0 + (cfg[CF_SLIDE_HIGH] - 1.0) * (x - centre) / (1.0 - centre)
    return preset_play[p, 1] * k


@njit(cache=True, error_model="numpy")
def _allocate(vs, note, channel):
    """The voice of a note on ``channel`` (-1: conventional): the one that holds it on that channel
    or rang it, else the oldest free (released, not rubbing), else the oldest."""
    n_voices = vs.shape[0]
    for v in range(n_voices):
        if vs[v, VS_NOTE] == note and (vs[v, VS_CHANNEL] == channel or vs[v, VS_RELEASED] != 0.0):
            return v
    best = -1
    for v in range(n_voices):
        if vs[v, VS_RELEASED] != 0.0 and vs[v, VS_RUBBING] == 0.0:
            if best < 0 or vs[v, VS_AGE] < vs[best, VS_AGE]:
                best = v
    if best >= 0:
        return best
    best = 0
    for v in range(1, n_voices):
        if vs[v, VS_AGE] < vs[best, VS_AGE]:
            best = v
    return best


@njit(cache=True, error_model="numpy")
def _note_on(cfg, st, vs, chan, note_preset, preset_play, channel, note, velocity, out):
    mode = cfg[CF_MODE]
    strike = mode == MODE_STRIKE or (mode == MODE_SPLIT and velocity >= cfg[CF_SPLIT_VELOCITY])
    p = note_preset[int((cfg[CF_BOWL] * cfg[CF_N_PUJAS] + cfg[CF_PUJA]) * 2.0) + (0 if strike else 1), note]
    if p >= 0 and preset_play[p, 2] * semitone_ratio(cfg[CF_TRANSPOSE]) >= 0.5 * cfg[CF_RATE]:
        p = -1  # its (2,0) pair above the Nyquist frequency: it cannot sound at this rate
    if p < 0:
        st[ST_IGNORED] += 1
        st[ST_OUT_OF_RANGE] += 1
        st[ST_LAST_OUT_OF_RANGE] = note
        return 0
    mpe = _zone(st, channel) != 0
    ch = float(channel) if mpe else -1.0
    v = _allocate(vs, note, ch)
    st[ST_CLOCK] += 1
    vs[v, VS_AGE] = st[ST_CLOCK]
    vs[v, VS_NOTE] = note
    vs[v, VS_RELEASED] = 0.0
    vs[v, VS_CHANNEL] = ch
    vs[v, VS_TOUCHED] = 0.0
    n = 0
    if vs[v, VS_PRESET] != p or vs[v, VS_TRANSPOSE] != cfg[CF_TRANSPOSE]:
        # a bowl loaded comes with its playing force and speed (as /bowl/<i>/preset does); a preset
        # loaded at another reference pitch is loaded again
        n = _emit(out, n, C.CMD_LOAD, v, p)
        n = _emit(out, n, C.CMD_FORCE, v, preset_play[p, 0])
        n = _emit(out, n, C.CMD_SPEED, v, preset_play[p, 1])
        vs[v, VS_PRESET] = p
        vs[v, VS_TRANSPOSE] = cfg[CF_TRANSPOSE]
    # the note sounds at the wheel's bend (an MPE note: its channel's and its manager's)
    n = _emit(out, n, C.CMD_BEND, v, 2.0 ** (_voice_bend(st, vs, chan, v) / 12.0))
    angle = st[ST_ANGLE] if st[ST_ANGLE] == st[ST_ANGLE] else cfg[CF_ANGLE_DEG]
    slide = chan[channel, CH_SLIDE]
    if mpe and cfg[CF_SLIDE_TO] == SLIDE_ANGLE and slide == slide:
        angle = -180.0 + 360.0 * slide  # the slide sent before the note places it
    if strike:
        if vs[v, VS_RUBBING] != 0.0:
            n = _emit(out, n, C.CMD_LIFT, v, 0.0)
            vs[v, VS_RUBBING] = 0.0
        speed = _scale(velocity, 127.0, cfg[CF_STRIKE_MIN], cfg[CF_STRIKE_MAX])
        n = _emit(out, n, C.CMD_ANGLE, v, math.radians(angle))
        n = _emit(out, n, C.CMD_STRIKE, v, speed)
    else:
        force = st[ST_FORCE] if st[ST_FORCE] == st[ST_FORCE] else (
            cfg[CF_RUB_FORCE] if cfg[CF_RUB_FORCE] != 0.0 else preset_play[p, 0])
        speed = st[ST_SPEED] if st[ST_SPEED] == st[ST_SPEED] else (
            cfg[CF_RUB_SPEED] if cfg[CF_RUB_SPEED] != 0.0 else preset_play[p, 1])
        if mpe:
            # the first push: the pressure sent before the note if any (MPE sends the note's
            # expression first), else the note-on velocity on the pressure's scale
            pressure = chan[channel, CH_PRESSURE]
            if pressure == pressure and pressure > 0.0:
                force = _pressure_force(cfg, preset_play, p, pressure)
                vs[v, VS_TOUCHED] = 1.0
            else:
                force = _pressure_force(cfg, preset_play, p, velocity / 127.0)
            if cfg[CF_SLIDE_TO] == SLIDE_SPEED and slide == slide:
                speed = _slide_speed(cfg, preset_play, p, slide)
        n = _emit(out, n, C.CMD_FORCE, v, force)
        n = _emit(out, n, C.CMD_SPEED, v, speed)
        n = _emit(out, n, C.CMD_ANGLE, v, math.radians(angle))
        n = _emit(out, n, C.CMD_PRESS, v, 0.0)
        top = max(1.0, cfg[CF_SPLIT_VELOCITY] - 1.0) if mode == MODE_SPLIT else 127.0
        tap = _scale(min(float(velocity), top), top, cfg[CF_TAP_MIN], cfg[CF_TAP_MAX])
        if tap > 0.0:
            n = _emit(out, n, C.CMD_STRIKE, v, tap)  # a light strike: it speaks at once
        vs[v, VS_RUBBING] = 1.0
    return n


@njit(cache=True, error_model="numpy")
def lift_seconds(cfg, release_velocity):
    """How long a note-off's lift takes, s (0: the instrument's own, ``LIFT_S``): release velocity
    64 (MIDI's default) and 0 (what keyboards without release sensing send) lift in ``LIFT_S``;
    127 in ``LIFT_FASTEST_S``, 1 in ``LIFT_SLOWEST_S``, geometrically between."""
    if cfg[CF_RELEASE] == 0.0 or release_velocity == 0 or release_velocity == 64:
        return 0.0
    if release_velocity > 64:
        return LIFT_S * (LIFT_FASTEST_S / LIFT_S) ** ((release_velocity - 64) / 63.0)
    return LIFT_S * (LIFT_SLOWEST_S / LIFT_S) ** ((64 - release_velocity) / 63.0)


@njit(cache=True, error_model="numpy")
def _note_off(st, vs, note, channel, lift_s, out, n):
    """Release ``note`` played on ``channel`` (0-15) by an MPE zone or on a conventional channel (any:
    a conventional note-off is not matched by channel, and a zone changed while a note was held
    leaves no note hanging); ``lift_s``: the lift's length (0: the default)."""
    for v in range(vs.shape[0]):
        vc = vs[v, VS_CHANNEL]
        if vs[v, VS_NOTE] == note and vs[v, VS_RELEASED] == 0.0 and (vc < 0.0 or vc == channel):
            vs[v, VS_RELEASED] = 1.0
            if vs[v, VS_RUBBING] != 0.0 and st[ST_SUSTAIN] == 0.0:
                n = _emit(out, n, C.CMD_LIFT, v, lift_s)
                vs[v, VS_RUBBING] = 0.0
    return n


@njit(cache=True, error_model="numpy")
def _rubbing_voices(st, vs, channel, code, value, out, n):
    """``code`` with ``value`` for every voice that rubs and hears ``channel`` (:func:`_hears`)."""
    for v in range(vs.shape[0]):
        if vs[v, VS_RUBBING] != 0.0 and _hears(st, vs, v, channel):
            n = _emit(out, n, code, v, value)
    return n


@njit(cache=True, error_model="numpy")
def _pressure(cfg, st, vs, chan, preset_play, channel, x, out, n):
    """Channel pressure ``x`` (0..1) on an MPE zone's channel: the force of each rubbing note that
    hears it. The zero a controller sends right after a note-on leaves the first push alone; once
    a note's pressure has risen above 0, it follows (0: the floor, still singing)."""
    chan[channel, CH_PRESSURE] = x
    for v in range(vs.shape[0]):
        if vs[v, VS_RUBBING] == 0.0 or not _hears(st, vs, v, channel):
            continue
        if x > 0.0:
            vs[v, VS_TOUCHED] = 1.0
        if vs[v, VS_TOUCHED] != 0.0 and vs[v, VS_PRESET] >= 0.0:
            n = _emit(out, n, C.CMD_FORCE, v, _pressure_force(cfg, preset_play, int(vs[v, VS_PRESET]), x))
    return n


@njit(cache=True, error_model="numpy")
def _slide(cfg, st, vs, chan, preset_play, channel, x, out, n):
    """The slide ``x`` (0..1) on an MPE zone's channel: the speed of each rubbing note that hears it
    (or, mapped to the angle, where the next note there lands)."""
    chan[channel, CH_SLIDE] = x
    if cfg[CF_SLIDE_TO] != SLIDE_SPEED:
        return n
    for v in range(vs.shape[0]):
        if vs[v, VS_RUBBING] != 0.0 and vs[v, VS_PRESET] >= 0.0 and _hears(st, vs, v, channel):
            n = _emit(out, n, C.CMD_SPEED, v, _slide_speed(cfg, preset_play, int(vs[v, VS_PRESET]), x))
    return n


@njit(cache=True, error_model="numpy")
def _value14(chan, channel, cc, value):
    """Controller value 0..1: 7-bit, or 14-bit when the LSB (cc + 32) follows."""
    if cc < 32:
        chan[channel, cc] = value
        return value / 127.0
    return (chan[channel, cc - 32] * 128.0 + value) / 16383.0


@njit(cache=True, error_model="numpy")
def _sustain(st, vs, value, out, n):
    down = value >= 64
    if st[ST_SUSTAIN] != 0.0 and not down:
        for v in range(vs.shape[0]):
            if vs[v, VS_RELEASED] != 0.0 and vs[v, VS_RUBBING] != 0.0:
                n = _emit(out, n, C.CMD_LIFT, v, 0.0)
                vs[v, VS_RUBBING] = 0.0
    st[ST_SUSTAIN] = 1.0 if down else 0.0
    return n


@njit(cache=True, error_model="numpy")
def _data_entry(st, chan, channel, cc, value, n):
    """Data entry (CC 6, 38) for the registered parameter selected on ``channel``: RPN 0, the bend
    range (semitones, cents); RPN 6 on a zone's manager channel (1 or 16), the MPE Configuration
    Message (elsewhere ignored)."""
    chan[channel, cc] = value
    rpn = chan[channel, RPN_LSB]
    if rpn == RPN_BEND_RANGE:
        semitones = chan[channel, DATA_MSB] + chan[channel, DATA_LSB] / 100.0
        zone = _zone(st, channel)
        if zone == 0:
            st[ST_BEND_RANGE] = semitones
        elif channel == _manager(zone):
            chan[channel, CH_RANGE] = semitones
        else:  # sent to a member channel, it sets every member channel of the zone (MPE 1.0, 2.4)
            for c in range(1, 15):
                if _zone(st, c) == zone:
                    chan[c, CH_RANGE] = semitones
        return n
    if rpn == RPN_MPE and cc == DATA_MSB and (channel == 0 or channel == 15):
        st[ST_MCM] += 1
        _configure_zone(st, chan, channel, value)
    return n


@njit(cache=True, error_model="numpy")
def _control(cfg, st, vs, chan, preset_play, channel, cc, value, out):
    n = 0
    if cc == ALL_SOUND_OFF:
        for v in range(vs.shape[0]):
            vs[v, VS_RUBBING] = 0.0
            vs[v, VS_RELEASED] = 1.0
        return _emit(out, n, C.CMD_PANIC, -1, 0.0)
    if cc == ALL_NOTES_OFF:
        for note in range(128):  # in note order, as the notes held
            for v in range(vs.shape[0]):
                if vs[v, VS_NOTE] == note and vs[v, VS_RELEASED] == 0.0:
                    n = _note_off(st, vs, note, vs[v, VS_CHANNEL], 0.0, out, n)
        return n
    if cc == RESET_ALL_CONTROLLERS:  # RP-015: controllers, the wheel to its centre, no RPN selected
        st[ST_FORCE] = st[ST_SPEED] = st[ST_ANGLE] = np.nan
        for c in range(chan.shape[0]):
            for k in range(128):
                chan[c, k] = 0.0
            chan[c, RPN_MSB] = chan[c, RPN_LSB] = 127.0
            chan[c, CH_BEND] = 0.0
            chan[c, CH_PRESSURE] = chan[c, CH_SLIDE] = np.nan
        n = _sustain(st, vs, 0, out, n)
        return _bend_all(st, vs, chan, 0.0, out, n)
    if cc == RPN_MSB or cc == RPN_LSB:
        chan[channel, cc] = value
        return n
    if (cc == DATA_MSB or cc == DATA_LSB) and chan[channel, RPN_MSB] == 0.0 and (
            chan[channel, RPN_LSB] == RPN_BEND_RANGE or chan[channel, RPN_LSB] == RPN_MPE):
        return _data_entry(st, chan, channel, cc, value, n)
    if cc == cfg[CF_SUSTAIN_CC]:
        return _sustain(st, vs, value, out, n)
    zone = _zone(st, channel)
    member = zone != 0 and channel != _manager(zone)
    if zone != 0 and cc == cfg[CF_SLIDE_CC] and cfg[CF_SLIDE_TO] != SLIDE_OFF:
        return _slide(cfg, st, vs, chan, preset_play, channel, value / 127.0, out, n)
    if cc == cfg[CF_FORCE_CC] or cc == cfg[CF_FORCE_CC] + 32:
        x = _value14(chan, channel, cc, value)
        force = cfg[CF_FORCE_MIN] + x * (cfg[CF_FORCE_MAX] - cfg[CF_FORCE_MIN])
        if not member:
            st[ST_FORCE] = force  # a member channel's controller is its note's alone
        return _rubbing_voices(st, vs, channel, C.CMD_FORCE, force, out, n)
    if cc == cfg[CF_SPEED_CC] or cc == cfg[CF_SPEED_CC] + 32:
        x = _value14(chan, channel, cc, value)
        speed = cfg[CF_SPEED_MIN] + x * (cfg[CF_SPEED_MAX] - cfg[CF_SPEED_MIN])
        if not member:
            st[ST_SPEED] = speed
        return _rubbing_voices(st, vs, channel, C.CMD_SPEED, speed, out, n)
    if cc == cfg[CF_ANGLE_CC]:
        st[ST_ANGLE] = -180.0 + 360.0 * value / 127.0
        return n  # taken by the next note: a pressing puja is not moved
    if cc == cfg[CF_SIDE_CC]:
        # every voice that hears it, rubbing or not: the side holds for the notes played next (as the
        # plugin's Side parameter); a rubbing puja lifts, goes round and presses again
        for v in range(vs.shape[0]):
            if _hears(st, vs, v, channel):
                n = _emit(out, n, C.CMD_SIDE, v, -1.0 if value >= 64 else 1.0)
        return n
    if cc < 32:
        chan[channel, cc] = value
    return n


@njit(cache=True, error_model="numpy")
def map_event(cfg, st, vs, chan, note_preset, preset_play, status, d1, d2, out):
    """The commands of one MIDI message, written into ``out``; returns how many.

    Parameters
    ----------
    status, d1, d2 : int
        The message's bytes (``d2`` is ignored by the two-byte messages). System
        messages (clock, active sensing, sysex...) are ignored and not counted;
        a channel message with data bytes above 127 is ignored and counted.
    out : np.ndarray [shape=(>= out_rows(voices), 3)]
        ``(code, voice, value)`` per command (:mod:`singingbowl.synth.commands`);
        a ``CMD_LOAD``'s value is the bank preset, not yet a slot (:func:`post_mapped`).
    """
    if status < 0x80 or status >= 0xF0:
        return 0
    st[ST_EVENTS] += 1
    kind = status & 0xF0
    channel = status & 0x0F
    if d1 < 0 or d1 > 127 or d2 < 0 or d2 > 127:
        st[ST_IGNORED] += 1
        st[ST_OTHER] += 1
        return 0
    if cfg[CF_CHANNEL] != 0.0 and channel != cfg[CF_CHANNEL] - 1:
        st[ST_IGNORED] += 1
        return 0
    zone = _zone(st, channel)
    if kind == 0x90 and d2 > 0:
        return _note_on(cfg, st, vs, chan, note_preset, preset_play, channel, d1, d2, out)
    if kind == 0x80 or kind == 0x90:
        return _note_off(st, vs, d1, float(channel), lift_seconds(cfg, d2 if kind == 0x80 else 0), out, 0)
    if kind == 0xB0:
        return _control(cfg, st, vs, chan, preset_play, channel, d1, d2, out)
    if kind == 0xD0 and zone != 0:  # MPE: pressure is the note's (a manager's, its zone's)
        return _pressure(cfg, st, vs, chan, preset_play, channel, d1 / 127.0, out, 0)
    if kind == 0xD0 and cfg[CF_AFTERTOUCH] != 0.0:
        force = _scale(d1, 127.0, cfg[CF_FORCE_MIN], cfg[CF_FORCE_MAX])
        return _rubbing_voices(st, vs, channel, C.CMD_FORCE, force, out, 0)
    if kind == 0xA0 and cfg[CF_AFTERTOUCH] != 0.0:
        force = _scale(d2, 127.0, cfg[CF_FORCE_MIN], cfg[CF_FORCE_MAX])
        n = 0
        for v in range(vs.shape[0]):
            if vs[v, VS_NOTE] == d1 and vs[v, VS_RUBBING] != 0.0 and _hears(st, vs, v, channel):
                n = _emit(out, n, C.CMD_FORCE, v, force)
        return n
    if kind == 0xE0:  # the pitch wheel (centre 8192): the conventional wheel bends every sounding voice
        wheel = d2 * 128 + d1 - 8192
        x = wheel / 8191.0 if wheel > 0 else wheel / 8192.0
        if zone == 0:
            return _bend_all(st, vs, chan, st[ST_BEND_RANGE] * x, out, 0)
        chan[channel, CH_BEND] = chan[channel, CH_RANGE] * x  # an MPE channel's: the notes that hear it
        n = 0
        for v in range(vs.shape[0]):
            if vs[v, VS_NOTE] >= 0 and _hears(st, vs, v, channel):
                n = _emit(out, n, C.CMD_BEND, v, 2.0 ** (_voice_bend(st, vs, chan, v) / 12.0))
        return n
    if kind == 0xC0 and d1 < cfg[CF_N_CHOICES]:
        # program k chooses the bowl the next notes play (0: the keyboard bank, k: the bank's bowl k
        # across the keyboard); the sounding notes ring on with theirs
        cfg[CF_BOWL] = float(d1)
        return 0
    st[ST_IGNORED] += 1
    if kind == 0xC0:
        st[ST_PROGRAM] += 1  # beyond the bowl choices
    else:
        st[ST_OTHER] += 1
    return 0


@njit(cache=True, error_model="numpy")
def _bend_all(st, vs, chan, semitones, out, n):
    """The conventional wheel at ``semitones``: every voice that holds or rings a note is bent
    (an MPE note by its own channels' wheels)."""
    st[ST_BEND] = semitones
    for v in range(vs.shape[0]):
        if vs[v, VS_NOTE] >= 0:
            n = _emit(out, n, C.CMD_BEND, v, 2.0 ** (_voice_bend(st, vs, chan, v) / 12.0))
    return n


@njit(cache=True, error_model="numpy")
def slots_needed(out, count) -> int:
    """Preset slots that posting ``out[:count]`` takes."""
    k = 0
    for i in range(count):
        if out[i, 0] == C.CMD_LOAD:
            k += 1
    return k


@njit(cache=True, error_model="numpy")
def free_slots(slot_busy) -> int:
    k = 0
    for s in range(slot_busy.shape[0]):
        if slot_busy[s] == 0:
            k += 1
    return k


@njit(cache=True, error_model="numpy")
def fill_preset(cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, p, coefs, orders, params, works,
                weights):
    """Bank preset ``p``'s rows at the map's rate (``CF_RATE``, sub-step ``CF_H``): its bank bowl's modes
    transposed by its semitones (frequencies times 2^(s/12), masses and damping ratios kept, as
    :func:`singingbowl.synth.control.transposed`), their exact-step coefficients
    (:func:`singingbowl.integrator.exact_step`) and m, c, k (as :meth:`singingbowl.model.Bowl.coefficients`),
    its (bowl, puja) parameters with the step's (:func:`singingbowl.engine.set_step`), and its radiation
    weights as the map's listener hears them (:func:`preset_weights`). What Python's
    :meth:`singingbowl.synth.pool.VoicePool.engine_rows` gives for the same bowl, to the bit
    (``tests/test_midi.py``); computed at each load, in compiled code, for any rate. The map's
    transposition (``CF_TRANSPOSE``, the reference pitch) adds to the preset's."""
    b = int(p_desc[p, 0])
    k = semitone_ratio(p_desc[p, 2] + cfg[CF_TRANSPOSE])
    h = cfg[CF_H]
    for f in range(2):
        for row in range(coefs.shape[1]):
            for i in range(coefs.shape[2]):
                coefs[f, row, i] = 0.0
        for i in range(coefs.shape[2]):
            m = bank_modal[b, f, 2, i]
            if m > 0.0:
                omega = 2.0 * math.pi * (bank_modal[b, f, 0, i] * k)
                zeta = bank_modal[b, f, 1, i]
                coefs[f, C_STIFF, i] = exact_step(coefs[f], i, omega, zeta, m, h)
                coefs[f, C_MASS, i] = m
                coefs[f, C_DAMP, i] = 2.0 * m * omega * zeta
    for i in range(orders.shape[0]):
        orders[i] = bank_orders[b, i]
    for r in range(works.shape[0]):
        for i in range(works.shape[1]):
            works[r, i] = 0.0
    for i in range(orders.shape[0]):
        works[W_N, i] = orders[i]
        works[W_INV_N, i] = 1.0 / orders[i]
    pair = int(p_desc[p, 1])
    for j in range(params.shape[0]):
        params[j] = pair_params[pair, j]
    set_step(params, h)
    preset_weights(cfg, p_desc, p_audible, bank_modal, bank_orders, p, cfg[CF_TRANSPOSE], weights)


@njit(cache=True, error_model="numpy")
def preset_weights(cfg, p_desc, p_audible, bank_modal, bank_orders, p, transpose, weights):
    """Preset ``p``'s radiation weights (per mode) as the map's listener hears them, into ``weights``: its
    bowl's, times the microphone pair's gains for its modes transposed by its semitones and ``transpose``
    (the map's when it was loaded) (``CF_MIC``:
    :func:`singingbowl.microphones.mode_gains_into`, as :meth:`singingbowl.model.Listener.mode_weights`),
    0 above the listener's limit (:func:`singingbowl.model.silence_above`)."""
    b = int(p_desc[p, 0])
    k = semitone_ratio(p_desc[p, 2] + transpose)
    for i in range(weights.shape[0]):
        weights[i] = p_audible[p, i]
    if cfg[CF_MIC] != 0.0:
        _, _, polar, rng = pair_geometry(cfg[CF_MIC_SPACING], cfg[CF_MIC_DISTANCE], cfg[CF_MIC_HEIGHT],
                                         cfg[CF_MIC_AZIMUTH])
        mode_gains_into(weights, bank_orders[b], bank_modal[b, 0, 0], bank_modal[b, 1, 0], k, p_desc[p, 3], polar,
                        rng)
    silence_above(weights, bank_modal[b, 0, 0], bank_modal[b, 1, 0], k, audible_limit_hz(cfg[CF_FRACTION],
                                                                                      cfg[CF_RATE]))


@njit(cache=True, error_model="numpy")
def reference_shift(reference_hz, a4_hz):
    """The transposition (semitones) that makes A4 sound at ``reference_hz`` (Hz) for a map tuned at
    ``a4_hz`` (Hz): ``12 log2(reference / a4)``, 0 for a reference of 0 (none). Every note moves by it; which
    bank bowl a key plays stays as the map's tuning chose it."""
    if not (reference_hz > 0.0) or reference_hz == a4_hz:
        return 0.0
    return 12.0 * math.log2(reference_hz / a4_hz)


@njit(cache=True, error_model="numpy")
def set_microphones(a, cfg, vs, p_desc, p_audible, bank_modal, bank_orders):
    """Every voice heard by the map's microphone pair as it is now set (``CF_MIC_*``), at once: the ring's
    commands applied first (the caller is the audio thread: the plugin), then each voice's weights for the
    preset it holds (a voice still fading out before a load keeps its old weights for the fade; the load
    brings the new ones) and the channels' azimuths. The plugin's microphone parameters."""
    apply_commands(a)
    left, right, _, _ = pair_geometry(cfg[CF_MIC_SPACING], cfg[CF_MIC_DISTANCE], cfg[CF_MIC_HEIGHT],
                                      cfg[CF_MIC_AZIMUTH])
    a.azimuths[0] = math.radians(left)
    if a.azimuths.shape[0] > 1:
        a.azimuths[1] = math.radians(right)
    rest = p_desc.shape[0] - 1
    for v in range(vs.shape[0]):
        p = int(vs[v, VS_PRESET])
        s = a.pending[v]
        shift = vs[v, VS_TRANSPOSE] if p >= 0 else 0.0
        if s >= 0:
            preset_weights(cfg, p_desc, p_audible, bank_modal, bank_orders, p if p >= 0 else rest, shift,
                           a.slot_weights[s])
        else:
            preset_weights(cfg, p_desc, p_audible, bank_modal, bank_orders, p if p >= 0 else rest, shift,
                           a.weights[v])
        glide_listener(a, v)  # a sounding voice glides to the new pair, no click


@njit(cache=True, error_model="numpy")
def post_mapped(a, cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, out, count, drain) -> int:
    """Post ``out[:count]`` (from :func:`map_event`) to the block's ring; a load fills
    a free preset slot with the bank preset's rows first (:func:`fill_preset`; the block gives it the
    voice's side).

    ``drain``: the caller is the audio thread itself (offline, the plugin), which may
    apply the ring's commands to free a slot. Otherwise (a live producer, holding the
    producers' lock) nothing is posted when too few slots are free: returns -1, and
    the caller tries again once the block has run. Returns the commands posted (a
    full ring drops the rest and counts them in ``stats[S_DROPPED]``)."""
    if not drain and free_slots(a.slot_busy) < slots_needed(out, count):
        return -1
    posted = 0
    for i in range(count):
        code, v, value = int(out[i, 0]), int(out[i, 1]), out[i, 2]
        if code == C.CMD_LOAD:
            p = int(value)
            slot = claim_slot(a.slot_busy)
            if slot < 0 and drain:
                apply_commands(a)  # the loads waiting in the ring free their slots
                slot = claim_slot(a.slot_busy)
            if slot < 0:
                a.stats[C.S_DROPPED] += 1
                continue
            fill_preset(cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, p, a.slot_coefs[slot],
                        a.slot_orders[slot], a.slot_params[slot], a.slot_works[slot], a.slot_weights[slot])
            value = float(slot)
        if publish_command(a.cmds, a.ring, float(code), float(v), value):
            posted += 1
        else:
            if code == C.CMD_LOAD:
                a.slot_busy[int(value)] = 0
            a.stats[C.S_DROPPED] += 1
    return posted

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
- ``msb`` (float64, 16 x 128): the last MSB of each controller per channel (14-bit pairs);
- ``note_preset`` (int64, 2 x 128): the bank preset of each note struck (row 0) and
  rubbed (row 1), -1: outside the bank's range;
- ``preset_play`` (float64, presets x 2): each bank preset's playing force (N) and speed (m/s);
- ``out`` (float64, >= :func:`out_rows` x 3): the commands of one event.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import commands as C
from .block import apply_commands, copy_rows
from .sync import claim_slot, publish_command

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
) = range(20)
N_CFG = 20
MODE_SPLIT, MODE_STRIKE, MODE_RUB = 0.0, 1.0, 2.0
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
) = range(13)
N_ST = 13
RPN_MSB, RPN_LSB, DATA_MSB, DATA_LSB = 101, 100, 6, 38  # controllers of a registered parameter number
BEND_RANGE_SEMITONES = 2.0  # the pitch wheel's range until RPN 0 changes it (MIDI 1.0's default)

# --- per voice: vs[voice, column] -------------------------------------------
VS_NOTE, VS_PRESET, VS_RUBBING, VS_AGE, VS_RELEASED = range(5)  # note -1: none; preset -1: not the map's
N_VS = 5

ALL_SOUND_OFF = 120  # channel mode messages (MIDI 1.0): silence at once
RESET_ALL_CONTROLLERS = 121  # controllers back to their defaults, sustain released
ALL_NOTES_OFF = 123  # every held note released (sustained ones ring on until the pedal is up)


def out_rows(n_voices: int) -> int:
    """Rows of ``out`` that one event may need (a controller that moves every voice)."""
    return 2 * n_voices + 16


def new_state(n_voices: int):
    """``(st, vs, msb)`` of a map that has heard nothing."""
    st = np.zeros(N_ST)
    st[ST_FORCE] = st[ST_SPEED] = st[ST_ANGLE] = np.nan
    st[ST_BEND_RANGE] = BEND_RANGE_SEMITONES
    vs = np.zeros((n_voices, N_VS))
    vs[:, VS_NOTE] = -1.0
    vs[:, VS_PRESET] = -1.0
    vs[:, VS_RELEASED] = 1.0
    msb = np.zeros((16, 128))
    msb[:, RPN_MSB] = msb[:, RPN_LSB] = 127.0  # no registered parameter selected
    return st, vs, msb


@njit(cache=True, error_model="numpy", inline="always")
def _emit(out, count, code, voice, value):
    out[count, 0] = code
    out[count, 1] = voice
    out[count, 2] = value
    return count + 1


@njit(cache=True, error_model="numpy", inline="always")
def _scale(value, top, lo, hi):
    return lo + (hi - lo) * value / top


@njit(cache=True, error_model="numpy")
def _allocate(vs, note):
    """The voice of a note: the one that holds (or rang) it, else the oldest free
    (released, not rubbing), else the oldest."""
    n_voices = vs.shape[0]
    for v in range(n_voices):
        if vs[v, VS_NOTE] == note:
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
def _note_on(cfg, st, vs, note_preset, preset_play, note, velocity, out):
    mode = cfg[CF_MODE]
    strike = mode == MODE_STRIKE or (mode == MODE_SPLIT and velocity >= cfg[CF_SPLIT_VELOCITY])
    p = note_preset[0 if strike else 1, note]
    if p < 0:
        st[ST_IGNORED] += 1
        st[ST_OUT_OF_RANGE] += 1
        st[ST_LAST_OUT_OF_RANGE] = note
        return 0
    v = _allocate(vs, note)
    st[ST_CLOCK] += 1
    vs[v, VS_AGE] = st[ST_CLOCK]
    vs[v, VS_NOTE] = note
    vs[v, VS_RELEASED] = 0.0
    n = 0
    if vs[v, VS_PRESET] != p:
        # a bowl loaded comes with its playing force and speed (as /bowl/<i>/preset does)
        n = _emit(out, n, C.CMD_LOAD, v, p)
        n = _emit(out, n, C.CMD_FORCE, v, preset_play[p, 0])
        n = _emit(out, n, C.CMD_SPEED, v, preset_play[p, 1])
        vs[v, VS_PRESET] = p
    n = _emit(out, n, C.CMD_BEND, v, 2.0 ** (st[ST_BEND] / 12.0))  # the note sounds at the wheel's bend
    angle = st[ST_ANGLE] if st[ST_ANGLE] == st[ST_ANGLE] else cfg[CF_ANGLE_DEG]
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
def _note_off(st, vs, note, out, n):
    for v in range(vs.shape[0]):
        if vs[v, VS_NOTE] == note and vs[v, VS_RELEASED] == 0.0:
            vs[v, VS_RELEASED] = 1.0
            if vs[v, VS_RUBBING] != 0.0 and st[ST_SUSTAIN] == 0.0:
                n = _emit(out, n, C.CMD_LIFT, v, 0.0)
                vs[v, VS_RUBBING] = 0.0
    return n


@njit(cache=True, error_model="numpy")
def _rubbing_voices(vs, code, value, out, n):
    """``code`` with ``value`` for every voice that rubs."""
    for v in range(vs.shape[0]):
        if vs[v, VS_RUBBING] != 0.0:
            n = _emit(out, n, code, v, value)
    return n


@njit(cache=True, error_model="numpy")
def _value14(msb, channel, cc, value):
    """Controller value 0..1: 7-bit, or 14-bit when the LSB (cc + 32) follows."""
    if cc < 32:
        msb[channel, cc] = value
        return value / 127.0
    return (msb[channel, cc - 32] * 128.0 + value) / 16383.0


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
def _control(cfg, st, vs, msb, channel, cc, value, out):
    n = 0
    if cc == ALL_SOUND_OFF:
        for v in range(vs.shape[0]):
            vs[v, VS_RUBBING] = 0.0
            vs[v, VS_RELEASED] = 1.0
        return _emit(out, n, C.CMD_PANIC, -1, 0.0)
    if cc == ALL_NOTES_OFF:
        for note in range(128):  # in note order, as the notes held
            for v in range(vs.shape[0]):
                if vs[v, VS_NOTE] == note:
                    n = _note_off(st, vs, note, out, n)
                    break
        return n
    if cc == RESET_ALL_CONTROLLERS:  # RP-015: controllers, the wheel to its centre, no RPN selected
        st[ST_FORCE] = st[ST_SPEED] = st[ST_ANGLE] = np.nan
        for c in range(msb.shape[0]):
            for k in range(msb.shape[1]):
                msb[c, k] = 0.0
            msb[c, RPN_MSB] = msb[c, RPN_LSB] = 127.0
        n = _sustain(st, vs, 0, out, n)
        return _bend_all(st, vs, 0.0, out, n)
    if cc == RPN_MSB or cc == RPN_LSB:
        msb[channel, cc] = value
        return n
    if (cc == DATA_MSB or cc == DATA_LSB) and msb[channel, RPN_MSB] == 0.0 and msb[channel, RPN_LSB] == 0.0:
        msb[channel, cc] = value  # RPN 0: the pitch wheel's range, semitones (MSB) and cents (LSB)
        st[ST_BEND_RANGE] = msb[channel, DATA_MSB] + msb[channel, DATA_LSB] / 100.0
        return n
    if cc == cfg[CF_SUSTAIN_CC]:
        return _sustain(st, vs, value, out, n)
    if cc == cfg[CF_FORCE_CC] or cc == cfg[CF_FORCE_CC] + 32:
        x = _value14(msb, channel, cc, value)
        st[ST_FORCE] = cfg[CF_FORCE_MIN] + x * (cfg[CF_FORCE_MAX] - cfg[CF_FORCE_MIN])
        return _rubbing_voices(vs, C.CMD_FORCE, st[ST_FORCE], out, n)
    if cc == cfg[CF_SPEED_CC] or cc == cfg[CF_SPEED_CC] + 32:
        x = _value14(msb, channel, cc, value)
        st[ST_SPEED] = cfg[CF_SPEED_MIN] + x * (cfg[CF_SPEED_MAX] - cfg[CF_SPEED_MIN])
        return _rubbing_voices(vs, C.CMD_SPEED, st[ST_SPEED], out, n)
    if cc == cfg[CF_ANGLE_CC]:
        st[ST_ANGLE] = -180.0 + 360.0 * value / 127.0
        return n  # taken by the next note: a pressing puja is not moved
    if cc == cfg[CF_SIDE_CC]:
        return _rubbing_voices(vs, C.CMD_SIDE, -1.0 if value >= 64 else 1.0, out, n)
    if cc < 32:
        msb[channel, cc] = value
    return n


@njit(cache=True, error_model="numpy")
def map_event(cfg, st, vs, msb, note_preset, preset_play, status, d1, d2, out):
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
    if kind == 0x90 and d2 > 0:
        return _note_on(cfg, st, vs, note_preset, preset_play, d1, d2, out)
    if kind == 0x80 or kind == 0x90:
        return _note_off(st, vs, d1, out, 0)
    if kind == 0xB0:
        return _control(cfg, st, vs, msb, channel, d1, d2, out)
    if kind == 0xD0 and cfg[CF_AFTERTOUCH] != 0.0:
        force = _scale(d1, 127.0, cfg[CF_FORCE_MIN], cfg[CF_FORCE_MAX])
        return _rubbing_voices(vs, C.CMD_FORCE, force, out, 0)
    if kind == 0xA0 and cfg[CF_AFTERTOUCH] != 0.0:
        force = _scale(d2, 127.0, cfg[CF_FORCE_MIN], cfg[CF_FORCE_MAX])
        n = 0
        for v in range(vs.shape[0]):
            if vs[v, VS_NOTE] == d1 and vs[v, VS_RUBBING] != 0.0:
                n = _emit(out, n, C.CMD_FORCE, v, force)
        return n
    if kind == 0xE0:  # the pitch wheel: every sounding voice bent (centre 8192, +-ST_BEND_RANGE)
        wheel = d2 * 128 + d1 - 8192
        semitones = st[ST_BEND_RANGE] * (wheel / 8191.0 if wheel > 0 else wheel / 8192.0)
        return _bend_all(st, vs, semitones, out, 0)
    # program change does nothing in this map (a bowl is chosen by the note): counted as ignored
    st[ST_IGNORED] += 1
    if kind == 0xC0:
        st[ST_PROGRAM] += 1
    else:
        st[ST_OTHER] += 1
    return 0


@njit(cache=True, error_model="numpy")
def _bend_all(st, vs, semitones, out, n):
    """The wheel at ``semitones``: every voice that holds or rings a note is bent to it."""
    st[ST_BEND] = semitones
    ratio = 2.0 ** (semitones / 12.0)
    for v in range(vs.shape[0]):
        if vs[v, VS_NOTE] >= 0:
            n = _emit(out, n, C.CMD_BEND, v, ratio)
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
def post_mapped(a, p_coefs, p_orders, p_params, p_works, p_weights, out, count, drain) -> int:
    """Post ``out[:count]`` (from :func:`map_event`) to the block's ring; a load fills
    a free preset slot with the bank preset's rows first (the block gives it the voice's side).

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
            copy_rows(p_coefs[p], p_orders[p], p_params[p], p_works[p], p_weights[p], a.slot_coefs[slot],
                      a.slot_orders[slot], a.slot_params[slot], a.slot_works[slot], a.slot_weights[slot])
            value = float(slot)
        if publish_command(a.cmds, a.ring, float(code), float(v), value):
            posted += 1
        else:
            if code == C.CMD_LOAD:
                a.slot_busy[int(value)] = 0
            a.stats[C.S_DROPPED] += 1
    return posted

"""The plugin's DSP: the instrument's compiled block, MIDI map, room and view behind six C entry points.

A plugin host calls native code on its audio thread, with no interpreter.
The six ``cfunc`` below are what the plugin's C++ shell calls; they are the
same compiled Python that ``play`` and ``render --midi`` run
(:func:`singingbowl.synth.block.render_block`,
:func:`singingbowl.synth.midimap.map_event` and
:func:`singingbowl.synth.midimap.post_mapped`), reached through tables of
array addresses that the shell fills (as the real-time callback's,
:mod:`singingbowl.synth.live.stream`). :mod:`singingbowl.synth.plugin.builder` turns their
LLVM IR into one native object.

- ``sb_render(table, out, frames)``: ``frames`` samples into ``out`` (frames x
  channels, float32, interleaved);
- ``sb_midi(table, mtable, status, d1, d2)``: one MIDI message, mapped and posted;
- ``sb_param(table, mtable, index, value)``: a host parameter (:data:`PLUGIN_PARAMETERS`);
- ``sb_room(table, mtable, out, frames)``: the room (the Room parameters, :mod:`singingbowl.synth.room`)
  added to ``frames`` samples of ``out`` as ``sb_render`` wrote them (``render --room`` adds it so);
- ``sb_rate(table, mtable, rate)``: the instrument at rest at the host's sample rate (:func:`at_rate`):
  the arrays are baked once, at :data:`singingbowl.synth.plugin.builder.BAKED_RATE`; a preset's rows are
  computed at each load for the rate (as in ``play`` and ``render``);
- ``sb_view(table, out)``: what the plugin's window draws (:func:`singingbowl.synth.view.view_snapshot`:
  the voices' sticks and mode patterns) into ``out`` (float64); called only while a window is open.

Each returns 0 (``sb_rate``: -1 for a rate it does not serve). They allocate nothing, take no
lock and call no Python: the build checks the object's undefined symbols (libm's, memcpy, memset
only).
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, cfunc, njit, types

from singingbowl.engine import set_step
from singingbowl.layout import P_SUBSTEPS

from .. import commands as C
from .. import midimap as M
from ..block import hear_at_once, render_block
from ..pool import set_rate_controls
from singingbowl.microphones import PAIRS

from .params import (  # noqa: F401  (PLUGIN_PARAMETERS: read from here by older callers)
    MIC_KINDS, PARAM_ANGLE, PARAM_BOWL, PARAM_FORCE, PARAM_GAIN, PARAM_MIC, PARAM_MIC_AZIMUTH, PARAM_MIC_DISTANCE,
    PARAM_MIC_HEIGHT, PARAM_PUJA, PARAM_REFERENCE, PARAM_ROOM, PARAM_ROOM_LEVEL, PARAM_SIDE, PARAM_SPEED,
    PARAM_SPLIT, PLUGIN_PARAMETERS)
from ..view import view_length, view_snapshot
from ..room import R_LEVEL_DB, R_WANT, ROOM_KINDS, room_frames, room_set
from ..table import N_ARRAYS, SLOTS, TABLE_LEN, _f1, _f2, _f4, _i2, unpack_table

#: the MIDI map's arrays in the order of the map table: name, dtype, number of dimensions
#: (:mod:`singingbowl.synth.midimap`). The tables it loads presets from hold, after the bank's, the voices'
#: bowl at rest as a last bowl, (bowl, puja) row and preset (:func:`at_rate` fills the voices from it).
MAP_ARRAYS = (
    ("cfg", np.float64, 1), ("st", np.float64, 1), ("vs", np.float64, 2), ("chan", np.float64, 2),
    ("note_preset", np.int64, 2), ("preset_play", np.float64, 2), ("p_desc", np.float64, 2),
    ("p_audible", np.float64, 2), ("bank_modal", np.float64, 4), ("bank_orders", np.int64, 2),
    ("pair_params", np.float64, 2), ("out", np.float64, 2),
    ("room_lines", np.float64, 2), ("room_history", np.float64, 2), ("room_state", np.float64, 1),
)
MAP_TABLE_LEN = len(MAP_ARRAYS) * SLOTS
#: the spacing of each kind of microphone pair, m, in the order of the Microphones list
MIC_SPACINGS = tuple(float(PAIRS[kind][0]) for kind in MIC_KINDS)
#: the sample rates the plugin serves, Hz (those of ``render --sample-rate``)
RATE_RANGE = (8000.0, 384000.0)


@njit(error_model="numpy")
def param_event(cfg, st, vs, preset_play, index, value, out):
    """The commands of a host parameter change, into ``out``; returns how many.

    The bowl, the puja and the velocity split are the map's settings (``CF_BOWL``, ``CF_PUJA``,
    ``CF_SPLIT_VELOCITY``), taken by the next notes (the sounding ones ring on with theirs, as
    after a program change). Force and speed set the map's rub force and speed (0: each bowl's
    own) and move every rubbing voice to them; a controller (CC 1, CC 2, pressure) still wins
    over them, as it does over the bowls' own. Side moves every voice (a rubbing one lifts, goes
    round and presses again). The contact angle and the reference pitch (Hz: a transposition,
    :func:`singingbowl.synth.midimap.reference_shift`) are taken by the next notes. Gain (dB) acts on the
    whole instrument. The microphones (the pair's kind, distance and height in m, azimuth in deg) set the
    map's pair (``CF_MIC_*``): the caller then hears every voice with it (:func:`set_microphones`).
    """
    n = 0
    if index == PARAM_BOWL:
        cfg[M.CF_BOWL] = min(cfg[M.CF_N_CHOICES] - 1.0, max(0.0, math.floor(value + 0.5)))
    elif index == PARAM_PUJA:
        cfg[M.CF_PUJA] = min(cfg[M.CF_N_PUJAS] - 1.0, max(0.0, math.floor(value + 0.5)))
    elif index == PARAM_SPLIT:
        cfg[M.CF_SPLIT_VELOCITY] = min(127.0, max(1.0, math.floor(value + 0.5)))
    elif index == PARAM_FORCE or index == PARAM_SPEED:
        col = M.CF_RUB_FORCE if index == PARAM_FORCE else M.CF_RUB_SPEED
        ctl = M.ST_FORCE if index == PARAM_FORCE else M.ST_SPEED
        code = C.CMD_FORCE if index == PARAM_FORCE else C.CMD_SPEED
        cfg[col] = max(0.0, value)
        if st[ctl] == st[ctl]:
            return 0  # the controller's value holds
        for v in range(vs.shape[0]):
            if vs[v, M.VS_RUBBING] != 0.0:
                p = int(vs[v, M.VS_PRESET])
                own = preset_play[p, 0 if index == PARAM_FORCE else 1] if p >= 0 else 0.0
                n = M._emit(out, n, code, v, cfg[col] if cfg[col] > 0.0 else own)
    elif index == PARAM_SIDE:
        for v in range(vs.shape[0]):
            n = M._emit(out, n, C.CMD_SIDE, v, -1.0 if value >= 0.5 else 1.0)
    elif index == PARAM_ANGLE:
        cfg[M.CF_ANGLE_DEG] = min(180.0, max(-180.0, value))
    elif index == PARAM_GAIN:
        n = M._emit(out, n, C.CMD_GAIN, -1, math.pow(10.0, min(24.0, max(-80.0, value)) / 20.0))
    elif index == PARAM_MIC:
        cfg[M.CF_MIC_SPACING] = MIC_SPACINGS[min(len(MIC_SPACINGS) - 1, max(0, int(math.floor(value + 0.5))))]
    elif index == PARAM_MIC_DISTANCE:
        cfg[M.CF_MIC_DISTANCE] = min(100.0, max(0.05, value))
    elif index == PARAM_MIC_HEIGHT:
        cfg[M.CF_MIC_HEIGHT] = min(50.0, max(-5.0, value))
    elif index == PARAM_MIC_AZIMUTH:
        cfg[M.CF_MIC_AZIMUTH] = min(180.0, max(-180.0, value))
    elif index == PARAM_REFERENCE:
        cfg[M.CF_TRANSPOSE] = M.reference_shift(min(480.0, max(400.0, value)), cfg[M.CF_A4])
    return n


@njit(error_model="numpy")
def at_rate(a, cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, rate):
    """The instrument at rest at sample ``rate`` (Hz), in place, computed by the code that prepares it
    in Python: the map's rate and sub-step (every preset load computes its rows for them,
    :func:`singingbowl.synth.midimap.fill_preset`); the voices' rows (their bowl at rest: the last
    preset) and listener weights (:func:`singingbowl.synth.block.hear_at_once`); the smoothers and
    lengths in samples (:func:`singingbowl.synth.pool.set_rate_controls`). The plugin calls it on
    activation, on the arrays as baked. Returns 0, or -1 (nothing changed) for a rate outside
    :data:`RATE_RANGE`."""
    if not (rate >= RATE_RANGE[0] and rate <= RATE_RANGE[1]):
        return -1
    cfg[M.CF_RATE] = rate
    cfg[M.CF_H] = 1.0 / (rate * pair_params[0, P_SUBSTEPS])
    for r in range(pair_params.shape[0]):
        set_step(pair_params[r], cfg[M.CF_H])  # as Python prepares them (a load sets them again)
    d = p_desc.shape[0] - 1
    for v in range(a.coefs.shape[0]):
        M.fill_preset(cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, d, a.coefs[v], a.orders[v],
                      a.params[v], a.works[v], a.weights[v])
        hear_at_once(a, v)
    set_rate_controls(a.glob, rate)
    return 0


@njit(inline="always")
def _map_arrays(m):
    # the views of the map table, one per (dtype, ndim) of MAP_ARRAYS
    return (_f1(m, 0), _f1(m, 1), _f2(m, 2), _f2(m, 3), _i2(m, 4), _f2(m, 5), _f2(m, 6), _f2(m, 7), _f4(m, 8),
            _i2(m, 9), _f2(m, 10), _f2(m, 11))


@njit(inline="always")
def _room_arrays(m):
    # the room's views of the map table (singingbowl.synth.room): lines, history, state
    return _f2(m, 12), _f2(m, 13), _f1(m, 14)


@cfunc(types.int32(types.voidptr, types.voidptr, types.int64), error_model="numpy")
def sb_render(table, outp, frames):
    t = carray(table, (TABLE_LEN,), np.int64)
    a = unpack_table(t)
    out = carray(outp, (frames, t[N_ARRAYS * SLOTS]), np.float32)
    render_block(a, out, frames)
    return 0


@cfunc(types.int32(types.voidptr, types.voidptr, types.int64, types.int64, types.int64), error_model="numpy")
def sb_midi(table, mtable, status, d1, d2):
    a = unpack_table(carray(table, (TABLE_LEN,), np.int64))
    cfg, st, vs, chan, note_preset, play, p_desc, p_audible, bank_modal, bank_orders, pair_params, out = \
        _map_arrays(carray(mtable, (MAP_TABLE_LEN,), np.int64))
    count = M.map_event(cfg, st, vs, chan, note_preset, play, status, d1, d2, out)
    if count > 0:
        M.post_mapped(a, cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, out, count, True)
    return 0


@cfunc(types.int32(types.voidptr, types.voidptr, types.int64, types.float64), error_model="numpy")
def sb_param(table, mtable, index, value):
    a = unpack_table(carray(table, (TABLE_LEN,), np.int64))
    cfg, st, vs, chan, note_preset, play, p_desc, p_audible, bank_modal, bank_orders, pair_params, out = \
        _map_arrays(carray(mtable, (MAP_TABLE_LEN,), np.int64))
    if not (value == value):
        return 0  # a NaN from a host is ignored
    count = param_event(cfg, st, vs, play, index, value, out)
    if count > 0:
        M.post_mapped(a, cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, out, count, True)
    if index >= PARAM_MIC and index <= PARAM_MIC_AZIMUTH:
        M.set_microphones(a, cfg, vs, p_desc, p_audible, bank_modal, bank_orders)
    if index == PARAM_ROOM or index == PARAM_ROOM_LEVEL:
        lines, history, state = _room_arrays(carray(mtable, (MAP_TABLE_LEN,), np.int64))
        kind = state[R_WANT]
        level = state[R_LEVEL_DB]
        if index == PARAM_ROOM:
            kind = min(len(ROOM_KINDS) - 1.0, max(0.0, math.floor(value + 0.5)))
        else:
            level = min(12.0, max(-60.0, value))
        room_set(lines, history, state, int(kind), level, cfg[M.CF_RATE])
    return 0


@cfunc(types.int32(types.voidptr, types.voidptr, types.voidptr, types.int64), error_model="numpy")
def sb_room(table, mtable, outp, frames):
    lines, history, state = _room_arrays(carray(mtable, (MAP_TABLE_LEN,), np.int64))
    out = carray(outp, (frames, carray(table, (TABLE_LEN,), np.int64)[N_ARRAYS * SLOTS]), np.float32)
    room_frames(out, frames, lines, history, state)
    return 0


@cfunc(types.int32(types.voidptr, types.voidptr, types.float64), error_model="numpy")
def sb_rate(table, mtable, rate):
    a = unpack_table(carray(table, (TABLE_LEN,), np.int64))
    cfg, st, vs, chan, note_preset, play, p_desc, p_audible, bank_modal, bank_orders, pair_params, out = \
        _map_arrays(carray(mtable, (MAP_TABLE_LEN,), np.int64))
    return at_rate(a, cfg, p_desc, p_audible, bank_modal, bank_orders, pair_params, rate)


@cfunc(types.int32(types.voidptr, types.voidptr), error_model="numpy")
def sb_view(table, outp):
    a = unpack_table(carray(table, (TABLE_LEN,), np.int64))
    out = carray(outp, (view_length(a.states.shape[0]),), np.float64)
    view_snapshot(a, out)
    return 0


ENTRIES = {"sb_render": sb_render, "sb_midi": sb_midi, "sb_param": sb_param, "sb_rate": sb_rate,
           "sb_room": sb_room, "sb_view": sb_view}

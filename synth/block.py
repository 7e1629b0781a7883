"""The instrument's compiled audio block: commands, smoothing, voices, mix.

:func:`render_block` is called once per audio block, from Python (offline
rendering, the :class:`synth.processor.Processor`) or from the compiled
real-time callback (:mod:`synth.stream`). It takes only arrays, allocates
nothing and never waits: control threads post commands into a ring buffer
(:mod:`synth.commands`) that the block drains at its start.

Per voice and per sample it smooths the force, speed and voice gain (one-pole,
so that no change clicks), runs the puja's lift / press / side-switch
sequence at exact sample positions (so an offline render does not depend on
the block size), and calls the physics kernel
:func:`singingbowl.kernel.advance_bowl` for each voice. The mix is scaled by
the master gain, cleaned of non-finite values and limited to ``G_CLIP``.
"""

from __future__ import annotations

from pathlib import Path

from numba import njit

from singingbowl.cache_guard import KERNEL_SOURCES, ensure_fresh_cache

_HERE = Path(__file__).resolve().parent
# this module's cache holds the physics kernel it calls: keep both in step
ensure_fresh_cache(_HERE, ("block",), KERNEL_SOURCES + (_HERE / "block.py", _HERE / "commands.py"), "synth-block")

from singingbowl.kernel import advance_bowl  # noqa: E402
from singingbowl.layout import C_MASS, C_STIFF, P_SIDE, STATUS_OK  # noqa: E402

from .commands import (  # noqa: E402
    CMD_FORCE,
    CMD_GAIN,
    CMD_LIFT,
    CMD_LISTENER,
    CMD_LOAD,
    CMD_PANIC,
    CMD_PRESS,
    CMD_SIDE,
    CMD_SPEED,
    CMD_STRIKE,
    G_A_FORCE,
    G_A_GAIN,
    G_A_SPEED,
    G_CLIP,
    G_FADE_SAMPLES,
    G_GAIN,
    G_GAIN_T,
    G_GAP_M,
    G_LIFT_SAMPLES,
    K_FORCE,
    K_FORCE_T,
    K_ON_RIM,
    K_PHASE,
    K_PEND_STRIKE,
    K_PHASE_LEFT,
    K_PRESSED,
    K_RESETS,
    K_SIDE_T,
    K_SPEED,
    K_SPEED_T,
    K_VGAIN,
    K_VGAIN_T,
    PHASE_FADING,
    PHASE_LIFTING,
    PHASE_PLAY,
    S_BAD_COMMANDS,
    S_BLOCKS,
    S_CLIPPED,
    S_FRAMES,
    S_NONFINITE,
    S_RESETS,
)

PHASE_PANIC = 3.0  # fading out before a reset without a load
SILENT_J = 1e-12  # below this modal energy a voice is inaudible (rim velocity ~ 1e-5 m/s)


@njit(cache=True, error_model="numpy")
def _rim_displacement(state, n):
    """Radial rim displacement at the contact, m, from the state's phasors."""
    ic = 4 * n + 4
    y = 0.0
    for i in range(n):
        y += state[i] * state[ic + i] + state[2 * n + i] * state[ic + n + i]
    return y


@njit(cache=True, error_model="numpy")
def _voice_energy(state, coef, n):
    """Modal energy of a voice's bowl, J."""
    e = 0.0
    for i in range(n):
        e += (coef[0, C_MASS, i] * state[n + i] ** 2 + coef[0, C_STIFF, i] * state[i] ** 2
              + coef[1, C_MASS, i] * state[3 * n + i] ** 2 + coef[1, C_STIFF, i] * state[2 * n + i] ** 2)
    return 0.5 * e


@njit(cache=True, error_model="numpy")
def _reset_voice(state, n):
    """Bowl and puja at rest, contact angle 0."""
    for i in range(state.shape[0]):
        state[i] = 0.0
    state[4 * n + 2] = 1.0
    for i in range(n):
        state[4 * n + 4 + i] = 1.0


@njit(cache=True, error_model="numpy")
def _place_on_rim(state, n):
    """Puja at rest touching the rim (no penetration)."""
    state[4 * n] = _rim_displacement(state, n)
    state[4 * n + 1] = 0.0


@njit(cache=True, error_model="numpy")
def _hold_off_rim(state, n, side, gap):
    """Puja at rest ``gap`` metres off the rim, on its side."""
    state[4 * n] = _rim_displacement(state, n) + side * gap
    state[4 * n + 1] = 0.0


@njit(cache=True, error_model="numpy")
def _apply_command(code, v, value, states, coefs, orders, params, works, lis_c, lis_s,
                   st_lis_c, st_lis_s, ctrl, glob, stats):
    n_voices = states.shape[0]
    n = orders.shape[1]
    if code == CMD_GAIN:
        glob[G_GAIN_T] = max(0.0, value)
        return
    if code == CMD_PANIC:
        for u in range(n_voices):
            ctrl[u, K_PRESSED] = 0.0
            ctrl[u, K_FORCE_T] = 0.0
            ctrl[u, K_VGAIN_T] = 0.0
            ctrl[u, K_PHASE] = PHASE_PANIC
            ctrl[u, K_PHASE_LEFT] = glob[G_FADE_SAMPLES]
        return
    if code == CMD_LISTENER:
        for u in range(n_voices):
            for c in range(lis_c.shape[1]):
                for i in range(n):
                    lis_c[u, c, i] = st_lis_c[u, c, i]
                    lis_s[u, c, i] = st_lis_s[u, c, i]
        return
    if v < 0 or v >= n_voices:
        stats[S_BAD_COMMANDS] += 1
        return
    side = params[v, P_SIDE]
    if code == CMD_FORCE:
        ctrl[v, K_FORCE_T] = max(0.0, value)
    elif code == CMD_SPEED:
        ctrl[v, K_SPEED_T] = value
    elif code == CMD_PRESS:
        ctrl[v, K_PRESSED] = 1.0
        if ctrl[v, K_ON_RIM] == 0.0 and ctrl[v, K_PHASE] == PHASE_PLAY:
            _place_on_rim(states[v], n)
            ctrl[v, K_ON_RIM] = 1.0
    elif code == CMD_LIFT:
        ctrl[v, K_PRESSED] = 0.0
        if ctrl[v, K_ON_RIM] != 0.0 and ctrl[v, K_PHASE] == PHASE_PLAY:
            ctrl[v, K_PHASE] = PHASE_LIFTING
            ctrl[v, K_PHASE_LEFT] = glob[G_LIFT_SAMPLES]
    elif code == CMD_SIDE:
        new_side = 1.0 if value >= 0.0 else -1.0
        ctrl[v, K_SIDE_T] = new_side
        if new_side != side:
            if ctrl[v, K_ON_RIM] != 0.0:
                if ctrl[v, K_PHASE] == PHASE_PLAY:
                    ctrl[v, K_PHASE] = PHASE_LIFTING
                    ctrl[v, K_PHASE_LEFT] = glob[G_LIFT_SAMPLES]
            else:
                params[v, P_SIDE] = new_side
                _hold_off_rim(states[v], n, new_side, glob[G_GAP_M])
    elif code == CMD_STRIKE:
        if value > 0.0:
            if ctrl[v, K_PHASE] == PHASE_FADING:
                ctrl[v, K_PEND_STRIKE] = value  # strike the new bowl, once loaded
            else:
                states[v, 4 * n] = _rim_displacement(states[v], n)
                states[v, 4 * n + 1] = -side * value
    elif code == CMD_LOAD:
        ctrl[v, K_VGAIN_T] = 0.0
        ctrl[v, K_PHASE] = PHASE_FADING
        # a silent voice loads at once (the note starts on its sample); a
        # sounding one fades out first so that the change does not click
        quiet = _voice_energy(states[v], coefs[v], n) < SILENT_J
        ctrl[v, K_PHASE_LEFT] = 0.0 if quiet else glob[G_FADE_SAMPLES]
    else:
        stats[S_BAD_COMMANDS] += 1


@njit(cache=True, error_model="numpy")
def _end_phase(v, states, coefs, orders, params, works, lis_c, lis_s,
               st_coefs, st_orders, st_params, st_works, st_lis_c, st_lis_s, ctrl, glob):
    """What happens when a voice's lift or fade is over."""
    n = orders.shape[1]
    phase = ctrl[v, K_PHASE]
    ctrl[v, K_PHASE] = PHASE_PLAY
    ctrl[v, K_PHASE_LEFT] = 0.0
    if phase == PHASE_LIFTING:
        ctrl[v, K_FORCE] = 0.0
        want = ctrl[v, K_SIDE_T]
        if want != params[v, P_SIDE]:
            # round the rim to the other side, and press again if still held
            params[v, P_SIDE] = want
            if ctrl[v, K_PRESSED] != 0.0:
                _place_on_rim(states[v], n)
                ctrl[v, K_ON_RIM] = 1.0
                return
        _hold_off_rim(states[v], n, params[v, P_SIDE], glob[G_GAP_M])
        ctrl[v, K_ON_RIM] = 0.0
        if ctrl[v, K_PRESSED] != 0.0:  # pressed again while lifting
            _place_on_rim(states[v], n)
            ctrl[v, K_ON_RIM] = 1.0
        return
    # a fade is over: load the staged preset (PHASE_FADING) or just reset (panic)
    if phase == PHASE_FADING:
        coefs[v, :, :, :] = st_coefs[v]
        orders[v, :] = st_orders[v]
        params[v, :] = st_params[v]
        works[v, :, :] = st_works[v]
        lis_c[v, :, :] = st_lis_c[v]
        lis_s[v, :, :] = st_lis_s[v]
    _reset_voice(states[v], n)
    ctrl[v, K_FORCE] = 0.0
    ctrl[v, K_VGAIN_T] = 1.0
    ctrl[v, K_SIDE_T] = params[v, P_SIDE]
    if ctrl[v, K_PRESSED] != 0.0:
        _place_on_rim(states[v], n)
        ctrl[v, K_ON_RIM] = 1.0
    else:
        _hold_off_rim(states[v], n, params[v, P_SIDE], glob[G_GAP_M])
        ctrl[v, K_ON_RIM] = 0.0
    if ctrl[v, K_PEND_STRIKE] > 0.0:
        states[v, 4 * n] = _rim_displacement(states[v], n)
        states[v, 4 * n + 1] = -params[v, P_SIDE] * ctrl[v, K_PEND_STRIKE]
        ctrl[v, K_PEND_STRIKE] = 0.0


@njit(cache=True, error_model="numpy")
def _controls(v, start, stop, ctrl, glob, fbuf, sbuf, gbuf):
    """Per-sample force, speed and voice gain for samples [start, stop)."""
    a_f = glob[G_A_FORCE]
    a_s = glob[G_A_SPEED]
    a_g = glob[G_A_GAIN]
    playing = ctrl[v, K_PHASE] == PHASE_PLAY and ctrl[v, K_ON_RIM] != 0.0 and ctrl[v, K_PRESSED] != 0.0
    f_target = ctrl[v, K_FORCE_T] if playing else 0.0
    f = ctrl[v, K_FORCE]
    sp = ctrl[v, K_SPEED]
    sp_t = ctrl[v, K_SPEED_T]
    g = ctrl[v, K_VGAIN]
    g_t = ctrl[v, K_VGAIN_T]
    for j in range(start, stop):
        f += a_f * (f_target - f)
        sp += a_s * (sp_t - sp)
        g += a_g * (g_t - g)
        fbuf[v, j] = f
        sbuf[v, j] = sp
        gbuf[v, j] = g
    ctrl[v, K_FORCE] = f
    ctrl[v, K_SPEED] = sp
    ctrl[v, K_VGAIN] = g


@njit(cache=True, error_model="numpy")
def render_block(states, coefs, orders, params, works, lis_c, lis_s,
                 st_coefs, st_orders, st_params, st_works, st_lis_c, st_lis_s,
                 ctrl, glob, cmds, ring, stats, fbuf, sbuf, gbuf, vout, mix, out, frames, no_diag):
    """Render ``frames`` samples of every voice into ``out`` (frames x channels, float32).

    Parameters
    ----------
    states, coefs, orders, params, works, lis_c, lis_s : np.ndarray
        Stacked per-voice kernel arrays (first axis: voice); see
        :func:`singingbowl.kernel.advance_bowl`.
    st_* : np.ndarray
        Staged arrays of the same shapes: presets waiting for a ``CMD_LOAD``.
    ctrl, glob : np.ndarray
        Per-voice and global controls (:mod:`synth.commands`).
    cmds, ring : np.ndarray
        Command ring ``(RING_SIZE, 3)`` and its counters ``[written, read]``.
    stats : np.ndarray [dtype=int64]
        Counters (blocks, frames, resets, clipped ...).
    fbuf, sbuf, gbuf : np.ndarray [shape=(voices, max_block)]
        Scratch: force, speed, voice gain per sample.
    vout, mix : np.ndarray [shape=(channels, max_block)]
        Scratch: one voice's output, the mix.
    out : np.ndarray [shape=(>= frames, channels), dtype=float32]
        Output, written for the first ``frames`` rows.
    frames : int
        Samples to render (0 is allowed).
    no_diag : np.ndarray [shape=(N_DIAG, 0)]
        Empty diagnostics array.
    """
    n_voices = states.shape[0]
    n_ch = mix.shape[0]
    size = cmds.shape[0]
    while ring[1] < ring[0]:
        k = ring[1] % size
        _apply_command(int(cmds[k, 0]), int(cmds[k, 1]), cmds[k, 2], states, coefs, orders, params, works,
                       lis_c, lis_s, st_lis_c, st_lis_s, ctrl, glob, stats)
        ring[1] += 1
    stats[S_BLOCKS] += 1
    stats[S_FRAMES] += frames
    if frames <= 0:
        return
    for c in range(n_ch):
        for j in range(frames):
            mix[c, j] = 0.0
    for v in range(n_voices):
        start = 0
        while start < frames:
            stop = frames
            timed = ctrl[v, K_PHASE] != PHASE_PLAY
            if timed and ctrl[v, K_PHASE_LEFT] < frames - start:
                stop = start + int(ctrl[v, K_PHASE_LEFT])
            _controls(v, start, stop, ctrl, glob, fbuf, sbuf, gbuf)
            if stop > start:
                status = advance_bowl(states[v], coefs[v], orders[v], params[v], fbuf[v, start:stop],
                                      sbuf[v, start:stop], lis_c[v], lis_s[v], vout[:, start:stop], no_diag,
                                      works[v])
                if status != STATUS_OK:
                    stats[S_RESETS] += 1
                    ctrl[v, K_RESETS] += 1
                for c in range(n_ch):
                    for j in range(start, stop):
                        mix[c, j] += gbuf[v, j] * vout[c, j]
            if timed:
                ctrl[v, K_PHASE_LEFT] -= stop - start
                if ctrl[v, K_PHASE_LEFT] <= 0.0:
                    _end_phase(v, states, coefs, orders, params, works, lis_c, lis_s,
                               st_coefs, st_orders, st_params, st_works, st_lis_c, st_lis_s, ctrl, glob)
            start = stop
    a_g = glob[G_A_GAIN]
    gain = glob[G_GAIN]
    gain_t = glob[G_GAIN_T]
    clip = glob[G_CLIP]
    for j in range(frames):
        gain += a_g * (gain_t - gain)
        for c in range(n_ch):
            x = mix[c, j] * gain
            if not (x == x) or abs(x) == float("inf"):
                stats[S_NONFINITE] += 1
                x = 0.0
            elif x > clip:
                x = clip
                stats[S_CLIPPED] += 1
            elif x < -clip:
                x = -clip
                stats[S_CLIPPED] += 1
            out[j, c] = x
    glob[G_GAIN] = gain

"""The instrument's compiled audio block: commands, smoothing, voices, mix.

:func:`render_block` is called once per audio block, from Python (offline
rendering, the :class:`singingbowl.synth.processor.Processor`) or from the compiled
real-time callback (:mod:`singingbowl.synth.live.stream`). It takes only arrays, allocates
nothing and never waits: control threads post commands into a ring buffer
(:mod:`singingbowl.synth.commands`) that the block drains at its start.

Per voice and per sample it smooths the force, speed and voice gain (one-pole,
so that no change clicks), runs the puja's lift / press / side-switch
sequence at exact sample positions (so an offline render does not depend on
the block size), and runs the physics: groups of :data:`singingbowl.lanes.LANES`
voices side by side (:func:`singingbowl.lanes.advance_lanes`, 2.3-2.6 times
as fast a voice), a group of fewer than :data:`LANES_MIN` voices one by one
(:func:`singingbowl.kernel.advance_bowl`); a voice whose step would change
nothing is skipped (:func:`_voice_idle`). The mix is scaled by the master
gain, cleaned of non-finite values and limited to ``G_CLIP``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import carray, njit

from singingbowl.cache_guard import KERNEL_SOURCES, ensure_fresh_cache

_HERE = Path(__file__).resolve().parent
#: the files this module's compiled functions are built from (they inline the kernel)
BLOCK_SOURCES = KERNEL_SOURCES + tuple(_HERE / f for f in ("arrays.py", "commands.py", "sync.py", "table.py",
                                                           "block.py"))
ensure_fresh_cache(_HERE, ("block",), BLOCK_SOURCES, "synth-block")

import math  # noqa: E402

from singingbowl.engine import LIFT_S  # noqa: E402
from singingbowl.integrator import exact_step  # noqa: E402
from singingbowl.kernel import advance_bowl  # noqa: E402
from singingbowl.lanes import LANES, advance_lanes, gather_lanes, lanes_supported, scatter_lanes  # noqa: E402
from singingbowl.layout import (  # noqa: E402
    C_DAMP, C_MASS, C_STIFF, P_H, P_HAND_GAP, P_SIDE, P_SUBSTEPS, STATUS_OK,
    state_layout_jit)
from singingbowl.numba_flags import FASTMATH  # noqa: E402
from singingbowl.rim import (  # noqa: E402
    modal_energy, nearer_unit_phasor, place_puja, reset_state, rim_velocity, set_contact_angle, unit_phasor)

from .commands import (  # noqa: E402
    CMD_FORCE,
    CMD_ANGLE,
    CMD_BEND,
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
    G_A_EASE,
    G_A_SPEED,
    G_CLIP,
    G_FADE_SAMPLES,
    G_GAIN,
    G_GAIN_T,
    G_GAP_M,
    G_LIFT_SAMPLES,
    G_MS_0,
    G_MS_1,
    G_PEAK_0,
    G_PEAK_1,
    METER_S,
    K_FORCE,
    K_ANGLE,
    K_BEND,
    K_LIFT_A,
    K_ENERGY,
    K_EASE_LEFT,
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
from .sync import fence  # noqa: E402
from .table import _address_as_pointer  # noqa: E402

PHASE_PANIC = 3.0  # fading out before a reset without a load
SILENT_J = 1e-12  # below this modal energy a voice is inaudible (rim velocity ~ 1e-5 m/s)
QUIET_J = 1e-6  # below this a bowl is quiet enough for a press to push at once (rim velocity ~ 3 mm/s)
#: a smoothed control (force N, speed m/s, gains) this close to its target takes it: a one-pole glide
#: towards zero would otherwise end on a subnormal number (3.6e-321 m/s, some 22 s after a lift), and
#: a subnormal speed or gain makes every sample's arithmetic of its voice about twice as slow
SNAP = 1e-12
#: a group of voices with at least this many runs side by side (singingbowl.lanes); fewer run one by one:
#: a group of 8 lanes costs what 3.1-3.3 voices cost one by one (tools/bench_realtime.py, docs/reports/bench_realtime.md)
LANES_MIN = 4
#: a listener that moves while a voice sounds glides there over a load's fade (G_FADE_SAMPLES), its
#: weights stepped every GLIDE_CHUNK samples (1.7 % of the move a step at 48 kHz): heard at once, a new
#: microphone pair would put a step the size of the signal into the output, a click
GLIDE_CHUNK = 16


@njit(cache=True, error_model="numpy")
def _place_on_rim(state, n):
    """Puja at rest touching the rim (no penetration)."""
    place_puja(state, n, 0.0, 0.0)


@njit(cache=True, error_model="numpy")
def _touch_down(a, v, n):
    """The puja meets the rim and the push begins. It lands moving with the rim
    (no impact on a ringing bowl). On a quiet bowl the push starts at once, as
    a player's hand does (the small kick it gives is what the instability grows
    from: docs/physics.md, section 6); on a ringing bowl it eases on (the force
    smoothing), so that the press does not jump."""
    place_puja(a.states[v], n, 0.0, rim_velocity(a.states[v], n))
    a.ctrl[v, K_ON_RIM] = 1.0
    if modal_energy(a.states[v], a.coefs[v], n) < QUIET_J:
        a.ctrl[v, K_FORCE] = a.ctrl[v, K_FORCE_T]
    else:
        # a stick pressed hard at once on a loud rim scrapes it (a short burst
        # above the singing level): ease the push on with the lift time constant
        a.ctrl[v, K_EASE_LEFT] = 4.0 * a.glob[G_LIFT_SAMPLES]  # four time constants: 98 %


@njit(cache=True, error_model="numpy")
def _hold_off_rim(state, n, side, gap):
    """Puja at rest ``gap`` metres off the rim, on its side."""
    place_puja(state, n, side * gap, 0.0)


@njit(cache=True, error_model="numpy")
def _strike(state, n, side, speed):
    """The puja at the rim's surface, moving into the bowl at ``speed`` (m/s)."""
    place_puja(state, n, 0.0, -side * speed)


@njit(cache=True, error_model="numpy")
def listener_weights(weights, orders, azimuths, lis_c, lis_s):
    """Listener weights ``w_n cos(n alpha)``, ``w_n sin(n alpha)`` of one voice
    (``lis_c``, ``lis_s``: channels x modes) from its radiation weights and the
    azimuths (rad). Also called from Python, so that both agree to the bit."""
    for c in range(azimuths.shape[0]):
        for i in range(orders.shape[0]):
            lis_c[c, i] = weights[i] * math.cos(orders[i] * azimuths[c])
            lis_s[c, i] = weights[i] * math.sin(orders[i] * azimuths[c])


@njit(cache=True, error_model="numpy")
def hear_at_once(a, v):
    """Voice ``v`` heard at once through the listener as it is now (its weights, the azimuths): a
    voice that is loaded, prepared or restored, whose sound starts from nothing."""
    listener_weights(a.weights[v], a.orders[v], a.azimuths, a.lis_c[v], a.lis_s[v])
    for c in range(a.lis_c.shape[1]):
        for i in range(a.lis_c.shape[2]):
            a.lis_c_to[v, c, i] = a.lis_c[v, c, i]
            a.lis_s_to[v, c, i] = a.lis_s[v, c, i]
    a.lis_left[v] = 0.0


@njit(cache=True, error_model="numpy")
def glide_listener(a, v):
    """Voice ``v`` heard through the listener as it is now (its weights, the azimuths), gliding there
    over a fade (``G_FADE_SAMPLES``) if it sounds, at once if its modes are at rest (nothing is heard)."""
    listener_weights(a.weights[v], a.orders[v], a.azimuths, a.lis_c_to[v], a.lis_s_to[v])
    st = a.states[v]
    n = a.orders.shape[1]
    still = True
    for k in range(state_layout_jit(n).z):  # q_A, v_A, q_B, v_B
        still = still and st[k] == 0.0
    if still or not a.glob[G_FADE_SAMPLES] >= 1.0:
        hear_at_once(a, v)
    else:
        a.lis_left[v] = a.glob[G_FADE_SAMPLES]


@njit(cache=True, error_model="numpy", inline="always")
def _glide_step(a, v, ns):
    """Move voice ``v``'s listener weights ``ns`` samples along its glide (linear in time)."""
    left = a.lis_left[v]
    f = 1.0 if ns >= left else ns / left
    for c in range(a.lis_c.shape[1]):
        for i in range(a.lis_c.shape[2]):
            if f == 1.0:
                a.lis_c[v, c, i] = a.lis_c_to[v, c, i]
                a.lis_s[v, c, i] = a.lis_s_to[v, c, i]
            else:
                a.lis_c[v, c, i] += f * (a.lis_c_to[v, c, i] - a.lis_c[v, c, i])
                a.lis_s[v, c, i] += f * (a.lis_s_to[v, c, i] - a.lis_s[v, c, i])
    a.lis_left[v] = 0.0 if f == 1.0 else left - ns


@njit(cache=True, error_model="numpy")
def bend_coefficients(coefs, orders, factor, h):
    """Scale every modal frequency of one voice's rows by ``factor`` (its modal masses and damping
    ratios kept): the stiffness by factor^2, the damping by factor, and the exact-step coefficients
    for sub-step ``h`` (s) again (:func:`singingbowl.integrator.exact_step`)."""
    for f in range(coefs.shape[0]):
        for i in range(orders.shape[0]):
            m = coefs[f, C_MASS, i]
            k = coefs[f, C_STIFF, i]
            if m <= 0.0 or k <= 0.0:
                continue  # an inert padding mode
            omega0 = math.sqrt(k / m)
            zeta = coefs[f, C_DAMP, i] / (2.0 * m * omega0)
            omega = omega0 * factor
            k = exact_step(coefs[f], i, omega, zeta, m, h)
            coefs[f, C_DAMP, i] = 2.0 * m * omega * zeta
            coefs[f, C_STIFF, i] = k


@njit(cache=True, error_model="numpy")
def _bend(a, v, ratio):
    """Voice ``v`` to ``ratio`` of its preset's pitch. Its vibration carries over with each mode's
    velocity and energy kept: the displacements scale by old/new (so that 1/2 k q^2 stays while k
    scales by the factor squared): no jump in what the listener hears (the velocities)."""
    if not (ratio > 0.0) or ratio == a.ctrl[v, K_BEND]:
        return
    factor = ratio / a.ctrl[v, K_BEND]
    n = a.orders.shape[1]
    bend_coefficients(a.coefs[v], a.orders[v], factor, a.params[v, P_H])
    L = state_layout_jit(n)
    st = a.states[v]
    for i in range(n):
        st[L.qa + i] /= factor
        st[L.qb + i] /= factor
    a.ctrl[v, K_BEND] = ratio


@njit(cache=True, error_model="numpy")
def _release_slot(a, slot):
    fence()  # the slot's contents are read before a producer may reuse it
    a.slot_busy[slot] = 0


@njit(cache=True, error_model="numpy", inline="always")
def copy_rows(coefs, orders, params, works, weights, to_coefs, to_orders, to_params, to_works, to_weights):
    """One preset's rows (coefs, orders, params, works, weights) copied element by element."""
    for f in range(coefs.shape[0]):
        for r in range(coefs.shape[1]):
            for i in range(coefs.shape[2]):
                to_coefs[f, r, i] = coefs[f, r, i]
    for i in range(orders.shape[0]):
        to_orders[i] = orders[i]
        to_weights[i] = weights[i]
    for k in range(params.shape[0]):
        to_params[k] = params[k]
    for r in range(works.shape[0]):
        for i in range(works.shape[1]):
            to_works[r, i] = works[r, i]


@njit(cache=True, error_model="numpy")
def _load_slot(a, v):
    """Copy voice ``v``'s pending preset slot into its live arrays and free the slot."""
    s = a.pending[v]
    a.pending[v] = -1
    if s < 0:
        return
    fence()  # the producer's writes to the slot are visible
    # element by element: a slice assignment may copy through a temporary array
    # (an allocation), which the plugin's code must not contain
    copy_rows(a.slot_coefs[s], a.slot_orders[s], a.slot_params[s], a.slot_works[s], a.slot_weights[s],
              a.coefs[v], a.orders[v], a.params[v], a.works[v], a.weights[v])
    # the voice keeps the side it is asked to rub on (a side change posted before the load
    # would otherwise be undone by the side the producer saw when it filled the slot)
    a.params[v, P_SIDE] = a.ctrl[v, K_SIDE_T]
    if a.ctrl[v, K_BEND] != 1.0:  # the new preset sounds at the voice's bend
        bend_coefficients(a.coefs[v], a.orders[v], a.ctrl[v, K_BEND], a.params[v, P_H])
    hear_at_once(a, v)  # the voice faded out for the load
    _release_slot(a, s)


@njit(cache=True, error_model="numpy")
def _apply_command(code, v, value, a):
    states, ctrl, glob, stats = a.states, a.ctrl, a.glob, a.stats
    n_voices = states.shape[0]
    n = a.orders.shape[1]
    if code == CMD_GAIN:
        glob[G_GAIN_T] = max(0.0, value)
        return
    if code == CMD_PANIC:
        for u in range(n_voices):
            ctrl[u, K_PRESSED] = 0.0
            ctrl[u, K_FORCE_T] = 0.0
            ctrl[u, K_VGAIN_T] = 0.0
            # nothing that waits survives a panic: a strike waiting for a
            # preset load would otherwise sound when the fade ends
            ctrl[u, K_PEND_STRIKE] = 0.0
            ctrl[u, K_PHASE] = PHASE_PANIC
            ctrl[u, K_PHASE_LEFT] = glob[G_FADE_SAMPLES]
        return
    if code == CMD_LISTENER:
        if v < 0 or v >= a.azimuths.shape[0] or not math.isfinite(value):
            stats[S_BAD_COMMANDS] += 1
            return
        a.azimuths[v] = value
        for u in range(n_voices):
            glide_listener(a, u)
        return
    if v < 0 or v >= n_voices:
        stats[S_BAD_COMMANDS] += 1
        return
    side = a.params[v, P_SIDE]
    if code == CMD_FORCE:
        ctrl[v, K_FORCE_T] = max(0.0, value)
    elif code == CMD_SPEED:
        ctrl[v, K_SPEED_T] = value
    elif code == CMD_PRESS:
        ctrl[v, K_PRESSED] = 1.0
        if ctrl[v, K_ON_RIM] == 0.0 and ctrl[v, K_PHASE] == PHASE_PLAY:
            _touch_down(a, v, n)
    elif code == CMD_LIFT:
        ctrl[v, K_PRESSED] = 0.0
        if ctrl[v, K_ON_RIM] != 0.0 and ctrl[v, K_PHASE] == PHASE_PLAY:
            ctrl[v, K_PHASE] = PHASE_LIFTING
            samples = glob[G_LIFT_SAMPLES]
            if value > 0.0:  # a lift of its own length (a note-off's release velocity)
                # the sample rate is the default lift's samples over its length (an integer at every rate)
                samples = max(1.0, float(round(value * glob[G_LIFT_SAMPLES] / LIFT_S)))
            ctrl[v, K_PHASE_LEFT] = samples
            # the force ramps to 0 over the lift: none is left to cut when the puja leaves
            ctrl[v, K_LIFT_A] = ctrl[v, K_FORCE] / samples
    elif code == CMD_SIDE:
        new_side = 1.0 if value >= 0.0 else -1.0
        ctrl[v, K_SIDE_T] = new_side
        if new_side != side:
            if ctrl[v, K_ON_RIM] != 0.0:
                if ctrl[v, K_PHASE] == PHASE_PLAY:
                    ctrl[v, K_PHASE] = PHASE_LIFTING
                    ctrl[v, K_PHASE_LEFT] = glob[G_LIFT_SAMPLES]
                    ctrl[v, K_LIFT_A] = ctrl[v, K_FORCE] / glob[G_LIFT_SAMPLES]
            else:
                a.params[v, P_SIDE] = new_side
                _hold_off_rim(states[v], n, new_side, glob[G_GAP_M])
    elif code == CMD_STRIKE:
        if value > 0.0:
            if ctrl[v, K_PHASE] == PHASE_FADING:
                ctrl[v, K_PEND_STRIKE] = value  # strike the new bowl, once loaded
            else:
                _strike(states[v], n, side, value)
    elif code == CMD_ANGLE:
        # the contact point moves only with the puja off the rim (no jump
        # under a pressing puja); the bowl keeps ringing in its own frame
        if ctrl[v, K_ON_RIM] == 0.0 or ctrl[v, K_PHASE] == PHASE_FADING:
            set_contact_angle(states[v], n, a.orders[v], value)
            ctrl[v, K_ANGLE] = value
        else:
            stats[S_BAD_COMMANDS] += 1
    elif code == CMD_BEND:
        _bend(a, v, value)
    elif code == CMD_LOAD:
        slot = int(value)
        if slot < 0 or slot >= a.slot_busy.shape[0]:
            stats[S_BAD_COMMANDS] += 1
            return
        if a.pending[v] >= 0:
            _release_slot(a, a.pending[v])  # a newer load replaces the one still waiting
        a.pending[v] = slot
        ctrl[v, K_VGAIN_T] = 0.0
        # a silent voice loads at once (the note starts on its sample); a
        # sounding one fades out first so that the change does not click. A
        # load that arrives during a fade (or a panic's fade) takes the time
        # that fade has left: a stream of loads faster than the fade would
        # otherwise restart it for ever and the voice would never load
        quiet = modal_energy(states[v], a.coefs[v], n) < SILENT_J
        left = 0.0 if quiet else glob[G_FADE_SAMPLES]
        if ctrl[v, K_PHASE] == PHASE_FADING or ctrl[v, K_PHASE] == PHASE_PANIC:
            left = min(left, ctrl[v, K_PHASE_LEFT])
        ctrl[v, K_PHASE] = PHASE_FADING
        ctrl[v, K_PHASE_LEFT] = left
    else:
        stats[S_BAD_COMMANDS] += 1


@njit(cache=True, error_model="numpy")
def _end_phase(v, a):
    """What happens when a voice's lift or fade is over."""
    states, params, ctrl, glob = a.states, a.params, a.ctrl, a.glob
    n = a.orders.shape[1]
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
                _touch_down(a, v, n)
                return
        _hold_off_rim(states[v], n, params[v, P_SIDE], glob[G_GAP_M])
        ctrl[v, K_ON_RIM] = 0.0
        if ctrl[v, K_PRESSED] != 0.0:  # pressed again while lifting
            _touch_down(a, v, n)
        return
    # a fade is over: load the pending preset, if any (a panic may have cut a
    # load's fade short: the preset still loads), and reset the voice
    _load_slot(a, v)
    reset_state(states[v], n)
    set_contact_angle(states[v], n, a.orders[v], ctrl[v, K_ANGLE])
    ctrl[v, K_FORCE] = 0.0
    ctrl[v, K_VGAIN_T] = 1.0
    ctrl[v, K_SIDE_T] = params[v, P_SIDE]
    if ctrl[v, K_PRESSED] != 0.0:
        _touch_down(a, v, n)
    else:
        _hold_off_rim(states[v], n, params[v, P_SIDE], glob[G_GAP_M])
        ctrl[v, K_ON_RIM] = 0.0
    if ctrl[v, K_PEND_STRIKE] > 0.0:
        _strike(states[v], n, params[v, P_SIDE], ctrl[v, K_PEND_STRIKE])
        ctrl[v, K_PEND_STRIKE] = 0.0


@njit(cache=True, error_model="numpy")
def _controls(v, start, stop, ctrl, glob, fbuf, sbuf, gbuf):
    """Per-sample force, speed and voice gain for samples [start, stop)."""
    a_f = glob[G_A_FORCE]
    a_ease = glob[G_A_EASE]
    ease = ctrl[v, K_EASE_LEFT]
    lifting = ctrl[v, K_PHASE] == PHASE_LIFTING
    # a lift ramps the force down by K_LIFT_A a sample, to 0 at the lift's end
    drop = ctrl[v, K_LIFT_A]
    a_s = glob[G_A_SPEED]
    a_g = glob[G_A_GAIN]
    playing = ctrl[v, K_PHASE] == PHASE_PLAY and ctrl[v, K_ON_RIM] != 0.0 and ctrl[v, K_PRESSED] != 0.0
    f_target = ctrl[v, K_FORCE_T] if playing else 0.0
    f = ctrl[v, K_FORCE]
    sp = ctrl[v, K_SPEED]
    # the puja travels round the rim only while it rubs: a lifted puja (and a
    # strike from it) has no tangential speed, and a press starts from rest
    sp_t = ctrl[v, K_SPEED_T] if ctrl[v, K_PRESSED] != 0.0 else 0.0
    g = ctrl[v, K_VGAIN]
    g_t = ctrl[v, K_VGAIN_T]
    for j in range(start, stop):
        if lifting:
            f = max(0.0, f - drop)
            ease = max(0.0, ease - 1.0)
        elif ease > 0.0:
            f += a_ease * (f_target - f)
            ease -= 1.0
        else:
            f += a_f * (f_target - f)
        sp += a_s * (sp_t - sp)
        g += a_g * (g_t - g)
        # within SNAP of its target a control takes it (no subnormal tail)
        f = f_target if abs(f_target - f) < SNAP else f
        sp = sp_t if abs(sp_t - sp) < SNAP else sp
        g = g_t if abs(g_t - g) < SNAP else g
        fbuf[v, j] = f
        sbuf[v, j] = sp
        gbuf[v, j] = g
    ctrl[v, K_FORCE] = f
    ctrl[v, K_EASE_LEFT] = ease
    ctrl[v, K_SPEED] = sp
    ctrl[v, K_VGAIN] = g


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _voice_idle(a, v, start, stop):
    """True when stepping voice ``v`` over samples [start, stop) would change nothing:
    its modes exactly at rest, its puja still, off the rim and within the hand's gap,
    no push and no speed, and its phasors where their renormalisation leaves them. A
    step would then give back the same state (to the sign of its zeros) and silence,
    so the block skips it: a silent voice costs next to nothing. The phasors are judged
    by the kernels' own renormalisation (rim.py, with their compiler flags), so a skip
    is exactly a step. Inlined: a call that takes the whole record costs its 36
    reference counts (20 us a block for 64 voices)."""
    for j in range(start, stop):
        if a.fbuf[v, j] != 0.0 or a.sbuf[v, j] != 0.0:
            return False
    st = a.states[v]
    n = a.orders.shape[1]
    L = state_layout_jit(n)
    for k in range(L.z):  # q_A, v_A, q_B, v_B
        if st[k] != 0.0:
            return False
    z_out = a.params[v, P_SIDE] * st[L.z]
    gap = a.params[v, P_HAND_GAP]
    if st[L.zdot] != 0.0 or not z_out > 0.0 or (gap > 0.0 and z_out > gap):
        return False
    if unit_phasor(st[L.cos_c], st[L.sin_c]) != (st[L.cos_c], st[L.sin_c]):
        return False
    for i in range(n):
        if nearer_unit_phasor(st[L.cos_n + i], st[L.sin_n + i]) != (st[L.cos_n + i], st[L.sin_n + i]):
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _advance_voice(a, v, start, stop):
    """Voice ``v`` over samples [start, stop) with the scalar kernel, into the mix."""
    n_ch, ns = a.mix.shape[0], stop - start
    # the voice's output as a contiguous channels x samples array at the start of vout: the kernel's
    # one compiled version (render's), not a second one for a strided view (a view by address: a reshape
    # would call Numba's runtime, which a plugin does not have)
    out = carray(_address_as_pointer(a.vout.ctypes.data), (n_ch, ns), np.float64)
    status = advance_bowl(a.states[v], a.coefs[v], a.orders[v], a.params[v], a.fbuf[v, start:stop],
                          a.sbuf[v, start:stop], a.lis_c[v], a.lis_s[v], out, a.no_diag, a.works[v])
    if status != STATUS_OK:
        a.stats[S_RESETS] += 1
        a.ctrl[v, K_RESETS] += 1
    for c in range(n_ch):
        for j in range(ns):
            a.mix[c, start + j] += a.gbuf[v, start + j] * out[c, j]


@njit(cache=True, error_model="numpy", inline="always")
def _advance_group(a, v0, count, start, stop):
    """Voices ``v0 .. v0 + count - 1`` over samples [start, stop) side by side
    (:func:`singingbowl.lanes.advance_lanes`), into the mix in voice order."""
    ns = stop - start
    n_ch = a.mix.shape[0]
    gather_lanes(a.states, a.coefs, a.orders, a.params, a.works, a.lis_c, a.lis_s, v0, count, a.lane_modes,
                 a.lane_consts, a.lane_listen, a.lane_rows)
    force, speed = a.lane_force, a.lane_speed
    for k in range(LANES):
        for j in range(ns):
            force[j * LANES + k] = a.fbuf[v0 + k, start + j] if k < count else 0.0
            speed[j * LANES + k] = a.sbuf[v0 + k, start + j] if k < count else 0.0
    advance_lanes(a.lane_modes, a.lane_consts, a.lane_listen, a.lane_rows,
                  int(a.params[v0, P_SUBSTEPS]), force[:ns * LANES], speed[:ns * LANES],
                  a.lane_out[:ns * n_ch * LANES], a.lane_status)
    scatter_lanes(a.lane_modes, a.lane_rows, a.states, v0, count)
    out = a.lane_out
    for k in range(count):
        v = v0 + k
        if a.lane_status[k] != STATUS_OK:
            a.stats[S_RESETS] += 1
            a.ctrl[v, K_RESETS] += 1
        for c in range(n_ch):
            for j in range(ns):
                a.mix[c, start + j] += a.gbuf[v, start + j] * out[(j * n_ch + c) * LANES + k]


@njit(cache=True, error_model="numpy", inline="always")
def apply_commands(a):
    """Apply every command posted to the ring so far (the block does at its start;
    a producer on the audio thread itself, the compiled MIDI map, does when it
    needs a preset slot that only a posted load can free)."""
    cmds, ring = a.cmds, a.ring
    size = cmds.shape[0]
    written = ring[0]
    fence()  # the payloads of the commands up to `written` are visible
    while ring[1] < written:
        k = ring[1] % size
        _apply_command(int(cmds[k, 0]), int(cmds[k, 1]), cmds[k, 2], a)
        ring[1] += 1


@njit(cache=True, error_model="numpy", nogil=True, inline="always")
def render_block(a, out, frames):
    """Render ``frames`` samples of every voice into ``out`` (frames x channels, float32).

    Parameters
    ----------
    a : BlockArrays
        Every array of the instrument, by name (:data:`singingbowl.synth.arrays.BLOCK_ARRAYS`
        gives their shapes; :func:`singingbowl.synth.arrays.check_block_arrays` checks them).
    out : np.ndarray [shape=(>= frames, channels), dtype=float32]
        Output, written for the first ``frames`` rows.
    frames : int
        Samples to render (0 is allowed: the commands are applied).
    """
    states, ctrl, glob, stats, mix = a.states, a.ctrl, a.glob, a.stats, a.mix
    n_voices = states.shape[0]
    n_ch = mix.shape[0]
    apply_commands(a)
    stats[S_BLOCKS] += 1
    stats[S_FRAMES] += frames
    if frames <= 0:
        return
    for c in range(n_ch):
        for j in range(frames):
            mix[c, j] = 0.0
    # every voice in step: the block is cut where any voice's lift or fade ends
    # (the cuts do not change a voice's samples: its controls and its kernel
    # carry all they need from one part to the next)
    start = 0
    while start < frames:
        stop = frames
        for v in range(n_voices):
            if ctrl[v, K_PHASE] != PHASE_PLAY and ctrl[v, K_PHASE_LEFT] < stop - start:
                stop = start + int(ctrl[v, K_PHASE_LEFT])
            if a.lis_left[v] > 0.0 and GLIDE_CHUNK < stop - start:
                stop = start + GLIDE_CHUNK
        if stop > start:
            for v in range(n_voices):
                if a.lis_left[v] > 0.0:
                    _glide_step(a, v, stop - start)
            for v in range(n_voices):
                _controls(v, start, stop, ctrl, glob, a.fbuf, a.sbuf, a.gbuf)
            for v0 in range(0, n_voices, LANES):
                count = min(LANES, n_voices - v0)
                if count >= LANES_MIN and lanes_supported(a.params, v0, count):
                    busy = False
                    for v in range(v0, v0 + count):
                        busy = busy or not _voice_idle(a, v, start, stop)
                    if busy:
                        _advance_group(a, v0, count, start, stop)
                else:
                    for v in range(v0, v0 + count):
                        if not _voice_idle(a, v, start, stop):
                            _advance_voice(a, v, start, stop)
        for v in range(n_voices):
            if ctrl[v, K_PHASE] != PHASE_PLAY:
                ctrl[v, K_PHASE_LEFT] -= stop - start
                if ctrl[v, K_PHASE_LEFT] <= 0.0:
                    _end_phase(v, a)
        start = stop
    a_g = glob[G_A_GAIN]
    gain = glob[G_GAIN]
    gain_t = glob[G_GAIN_T]
    clip = glob[G_CLIP]
    peak0 = peak1 = sq0 = sq1 = 0.0
    for j in range(frames):
        gain += a_g * (gain_t - gain)
        gain = gain_t if abs(gain_t - gain) < SNAP else gain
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
            if c == 0:
                peak0 = max(peak0, abs(x))
                sq0 += x * x
            elif c == 1:
                peak1 = max(peak1, abs(x))
                sq1 += x * x
    glob[G_GAIN] = gain
    # the meters (read by a panel; nothing here waits for it): the peak falls and the mean square is
    # smoothed with METER_S; the sample rate is the default lift's samples over its length
    decay = math.exp(-frames * LIFT_S / (METER_S * glob[G_LIFT_SAMPLES]))
    glob[G_PEAK_0] = max(peak0, glob[G_PEAK_0] * decay)
    glob[G_PEAK_1] = max(peak1, glob[G_PEAK_1] * decay)
    glob[G_MS_0] = glob[G_MS_0] * decay + (1.0 - decay) * sq0 / frames
    glob[G_MS_1] = glob[G_MS_1] * decay + (1.0 - decay) * sq1 / frames
    n = a.orders.shape[1]
    for v in range(n_voices):
        ctrl[v, K_ENERGY] = modal_energy(states[v], a.coefs[v], n)

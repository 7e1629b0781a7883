"""Numba kernel for a group of bowls side by side in SIMD lanes.

:func:`advance_lanes` advances :data:`LANES` bowls at once over a block of
output samples with the same equations and the same implicit scheme as
:func:`singingbowl.kernel.advance_bowl` (read its docstring first). What
differs is the layout. One bowl's sample is a chain of short loops over its
7-10 mode pairs, too short to vectorise and too dependent on each other to
overlap (about 150 ns a sample). Side by side, the bowls of a group share every
instruction: every per-bowl quantity is stored with the bowl's *lane* as the
fastest index, and every loop over the lanes is innermost, so that each
arithmetic operation of the scalar kernel becomes a few vector instructions for
the whole group.

Layout (flat float64 arrays; ``LANES`` values per field; the fields from the tables
:data:`M`, :data:`K` and :data:`R` below, as the state vector's from
:class:`singingbowl.layout.StateLayout`)::

    modes[((i * N_MODE_FIELDS) + M.<field>) * LANES + lane]  per mode pair i: q_A, v_A, q_B, v_B,
                                                            cos/sin n theta_c, cos/sin n Omega h
    consts[((i * N_MODE_CONSTS) + K.<field>) * LANES + lane] per mode pair: the exact step, m, k, 1/n
    listen[(((i * channels) + ch) * 2 + cs) * LANES + lane]  listener weights w cos(n alpha), w sin(n alpha)
    lane[R.<row> * LANES + lane]                             per bowl: the contact scalars of the scalar
                                                            kernel, Z, dZ/dt, the contact phasor, and
                                                            the sub-step's scalars

Every index comes from those tables: through :func:`_at`, :func:`_mode` and :func:`_const`
outside the sample loop, as unsigned offsets (:data:`RB`, :data:`MB`, :data:`KB`) inside it, and
every equation is a helper of :mod:`singingbowl.substep` or
:mod:`singingbowl.friction` that the scalar kernel calls too: this module holds the
layout and the order of the steps (:func:`advance_lanes` is a loop over them).

The fields of one mode pair lie at fixed distances from each other, so that
the compiler can tell which loads and stores may overlap with a few checks per
loop (rows at distances known only at run time need one check per pair of
rows, which made every loop fall back to scalar code for groups of under 72).
:func:`gather_lanes` and :func:`scatter_lanes` move bowls between this layout
and the voice-major arrays of the instrument (:mod:`singingbowl.layout`).

The same numbers as the scalar kernel, to rounding (the compiler may
reassociate the sums over the modes differently in the two loops): ``tests/test_lanes.py``
holds the two together. What the scalar kernel does rarely is done per lane
by the scalar code itself: a friction solve that one Newton step from the
no-friction slip does not settle (pseudo-adherence, a slip reversing) goes
through :func:`singingbowl.friction.solve_contact_friction`, a turn over
0.01 rad a sub-step through ``cos``/``sin``, and a lane that goes unstable is
muted and held at rest for the rest of the block (``status[lane]``), as the
scalar kernel does. A change of speed (every sample while a speed glides)
renews the per-order rotations for all lanes at once, by the scalar kernel's
recurrence.

Only the implicit scheme without diagnostics, with one sub-step count for the
group (the live setting): :func:`lanes_supported` says whether bowls qualify.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .cache_guard import ensure_fresh_cache

ensure_fresh_cache()

from .friction import (  # noqa: E402
    forces_from_coefficient,
    sliding_exp,
    sliding_newton,
    slides,
    solve_contact_friction,
)
from .kernel import alike_compliances, contact_scalars  # noqa: E402
from .layout import (  # noqa: E402
    C_A,
    C_AP,
    C_B,
    C_BP,
    C_G,
    C_GV,
    C_MASS,
    C_STIFF,
    E_REST_J,
    P_HAND_GAP,
    P_MASS,
    P_MAX_ENERGY,
    P_RADIUS,
    P_SCHEME,
    P_SIDE,
    P_SUBSTEPS,
    STATUS_OK,
    STATUS_RESET,
    W_INV_N,
    ContactScalars,
    state_layout_jit,
)
from .numba_flags import FASTMATH  # noqa: E402
from .rim import nearer_unit_phasor, unit_phasor  # noqa: E402
from .substep import (  # noqa: E402
    SERIES_TURN,
    compliance_rr,
    compliance_rt,
    compliance_tt,
    exact_row,
    free_step,
    hand_hold,
    implicit_contact,
    kinetic2,
    modal_forces,
    puja_energy,
    puja_position,
    puja_velocity,
    rim_radial,
    rim_tangential,
    rotation,
    rotation_series,
    turned,
    with_strain2,
)

#: bowls per group: four AVX2 (two AVX-512) registers of float64
LANES = 8

#: per mode pair, per lane: modes[((i * N_MODE_FIELDS) + M.<field>) * LANES + lane]
ModeFields = namedtuple("ModeFields", (
    "qa", "va", "qb", "vb",  # q_A (m), dq_A/dt (m/s), q_B, dq_B/dt
    "cn", "sn",  # cos/sin n theta_c
    "cd", "sd",  # cos/sin n Omega h: the pair's turn per sub-step at the sample's speed
))
M = ModeFields(*range(len(ModeFields._fields)))
N_MODE_FIELDS = len(M)
MB = ModeFields(*(np.uint64(f * LANES) for f in range(N_MODE_FIELDS)))  # each field's offset in a pair, unsigned

#: per mode pair, per lane: consts[((i * N_MODE_CONSTS) + K.<field>) * LANES + lane]
ModeConsts = namedtuple("ModeConsts", (
    "a_a", "a_b", "a_ap", "a_bp", "a_g", "a_gv",  # family A's exact step (coefficient rows C_A .. C_GV)
    "b_a", "b_b", "b_ap", "b_bp", "b_g", "b_gv",  # family B's
    "mass_a", "mass_b", "stiff_a", "stiff_b",  # modal masses (kg) and stiffnesses (N/m)
    "inv_n",  # 1/n
    "gap",  # n minus the previous pair's n (the first: n): turns by dtheta from one to the next
))
K = ModeConsts(*range(len(ModeConsts._fields)))
N_MODE_CONSTS = len(K)
KB = ModeConsts(*(np.uint64(f * LANES) for f in range(N_MODE_CONSTS)))  # each constant's offset, unsigned
_STEP_ROWS = (C_A, C_B, C_AP, C_BP, C_G, C_GV)  # a family's exact step, in ModeConsts' order

#: per lane: lane[R.<row> * LANES + lane]. The first rows are the contact scalars of the
#: scalar kernel (:class:`singingbowl.layout.ContactScalars`, same names, same order), then
#: the bowl's other parameters, its state (StateLayout's names) and one sample's scratch.
LaneRows = namedtuple("LaneRows", ContactScalars._fields + (
    "mass", "max_energy", "hand_gap", "radius",  # kg, J, m, m
    "z", "zdot", "cos_c", "sin_c",  # the puja's Z (m), dZ/dt (m/s), the contact phasor
    # one sample's and one sub-step's scalars
    "force", "speed", "dtheta", "last_dtheta", "cd", "sd", "cdn", "sdn",
    "yr0", "yt0", "yr0p", "yt0p", "hyr1", "hyt1", "srr", "stt", "srt",
    "alpha", "beta", "a_w", "b_w", "exp", "slow", "fr", "ft", "zhat", "e", "acc", "dead",
))
R = LaneRows(*range(len(LaneRows._fields)))
N_LANE_ROWS = len(R)
#: each row's first index, unsigned (``lane[RB.<row> + np.uint64(k)]``: the row's lane ``k``), for the sample
#: loop: written out rather than through :func:`_at`, whose every inlined call Numba types again (with
#: :data:`MB` and :data:`KB`, 4.6 s of the compile)
RB = LaneRows(*(np.uint64(r * LANES) for r in range(len(LaneRows._fields))))
N_SCALAR_ROWS = len(ContactScalars._fields)


@njit(cache=True, inline="always")
def _at(row, k):
    """Index of lane ``k`` of ``lane``'s row ``row``. Unsigned, so that the compiler adds no
    wraparound for a negative index (which turns a vector's loads into gathers)."""
    return np.uint64(row * LANES + k)


@njit(cache=True, inline="always")
def _pair(i, width, field, k):
    """Index of lane ``k`` of field ``field`` of mode pair ``i`` (``width`` fields a pair),
    unsigned as :func:`_at`'s."""
    return np.uint64((i * width + field) * LANES + k)


@njit(cache=True, inline="always")
def _mode(i, field, k):
    return _pair(i, N_MODE_FIELDS, field, k)


@njit(cache=True, inline="always")
def _const(i, field, k):
    return _pair(i, N_MODE_CONSTS, field, k)


def lane_sizes(n_modes: int, channels: int) -> dict:
    """Lengths of one group's flat arrays for ``n_modes`` pairs and ``channels`` listeners."""
    return {"modes": n_modes * N_MODE_FIELDS * LANES, "consts": n_modes * N_MODE_CONSTS * LANES,
            "listen": n_modes * channels * 2 * LANES, "rows": N_LANE_ROWS * LANES, "status": LANES}


@njit(cache=True, error_model="numpy")
def lanes_supported(params, v0, count):
    """True when voices ``v0 .. v0 + count - 1`` of ``params`` (voices x N_PARAMS)
    can share :func:`advance_lanes`: implicit scheme, one sub-step count."""
    for v in range(v0, v0 + count):
        if params[v, P_SCHEME] == 0.0 or params[v, P_SUBSTEPS] != params[v0, P_SUBSTEPS]:
            return False
    return True


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def gather_lanes(states, coefs, orders, params, works, lis_c, lis_s, v0, count, modes, consts, listen, lane):
    """Voices ``v0 .. v0 + count - 1`` of the instrument's voice-major arrays
    (:data:`singingbowl.synth.arrays.BLOCK_ARRAYS`) into lanes ``0 .. count - 1``
    of a group; the other lanes are inert (no modes, the puja a metre off the rim)."""
    n = orders.shape[1]
    n_ch = lis_c.shape[1]
    L = state_layout_jit(n)
    for k in range(LANES):
        real = k < count
        v = v0 + k if real else v0
        par = params[v]
        st = states[v]
        split, srr_c, stt_c = alike_compliances(coefs[v], works[v], n)
        pk = contact_scalars(par, split, srr_c, stt_c)
        for f in range(N_SCALAR_ROWS):
            lane[_at(f, k)] = pk[f]
        if not real:  # no modes: nothing to split or comply
            lane[_at(R.split, k)] = 0.0
            lane[_at(R.srr_c, k)] = 0.0
            lane[_at(R.stt_c, k)] = 0.0
        lane[_at(R.mass, k)] = par[P_MASS]
        lane[_at(R.max_energy, k)] = par[P_MAX_ENERGY]
        lane[_at(R.hand_gap, k)] = par[P_HAND_GAP]
        lane[_at(R.radius, k)] = par[P_RADIUS]
        for i in range(n):
            for f in range(N_MODE_FIELDS):
                modes[_mode(i, f, k)] = 0.0
            for f in range(N_MODE_CONSTS):
                consts[_const(i, f, k)] = 0.0
            for ch in range(n_ch):
                lb = (i * n_ch + ch) * 2 * LANES + k
                listen[lb] = lis_c[v, ch, i] if real else 0.0
                listen[lb + LANES] = lis_s[v, ch, i] if real else 0.0
            consts[_const(i, K.inv_n, k)] = works[v, W_INV_N, i] if real else 1.0 / (i + 1)
            consts[_const(i, K.gap, k)] = (orders[v, i] - (orders[v, i - 1] if i > 0 else 0)) if real else 1.0
            if real:
                modes[_mode(i, M.qa, k)] = st[L.qa + i]
                modes[_mode(i, M.va, k)] = st[L.va + i]
                modes[_mode(i, M.qb, k)] = st[L.qb + i]
                modes[_mode(i, M.vb, k)] = st[L.vb + i]
                modes[_mode(i, M.cn, k)] = st[L.cos_n + i]
                modes[_mode(i, M.sn, k)] = st[L.sin_n + i]
                for r in range(len(_STEP_ROWS)):
                    consts[_const(i, K.a_a + r, k)] = coefs[v, 0, _STEP_ROWS[r], i]
                    consts[_const(i, K.b_a + r, k)] = coefs[v, 1, _STEP_ROWS[r], i]
                consts[_const(i, K.mass_a, k)] = coefs[v, 0, C_MASS, i]
                consts[_const(i, K.mass_b, k)] = coefs[v, 1, C_MASS, i]
                consts[_const(i, K.stiff_a, k)] = coefs[v, 0, C_STIFF, i]
                consts[_const(i, K.stiff_b, k)] = coefs[v, 1, C_STIFF, i]
            else:
                modes[_mode(i, M.cn, k)] = 1.0
        lane[_at(R.z, k)] = st[L.z] if real else par[P_SIDE] * 1.0
        lane[_at(R.zdot, k)] = st[L.zdot] if real else 0.0
        lane[_at(R.cos_c, k)] = st[L.cos_c] if real else 1.0
        lane[_at(R.sin_c, k)] = st[L.sin_c] if real else 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def scatter_lanes(modes, lane, states, v0, count):
    """Lanes ``0 .. count - 1`` of a group's state back into voices ``v0 ..`` of ``states``."""
    n = modes.shape[0] // (N_MODE_FIELDS * LANES)
    L = state_layout_jit(n)
    for k in range(count):
        st = states[v0 + k]
        for i in range(n):
            st[L.qa + i] = modes[_mode(i, M.qa, k)]
            st[L.va + i] = modes[_mode(i, M.va, k)]
            st[L.qb + i] = modes[_mode(i, M.qb, k)]
            st[L.vb + i] = modes[_mode(i, M.vb, k)]
            st[L.cos_n + i] = modes[_mode(i, M.cn, k)]
            st[L.sin_n + i] = modes[_mode(i, M.sn, k)]
        st[L.z] = lane[_at(R.z, k)]
        st[L.zdot] = lane[_at(R.zdot, k)]
        st[L.cos_c] = lane[_at(R.cos_c, k)]
        st[L.sin_c] = lane[_at(R.sin_c, k)]


def _inline(fn):
    return njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")(fn)


#: the scalar friction solve as a call, for the lanes' rare path (a lane their two Newton steps do not
#: settle): inlined there it was the larger part of compiling the lanes, for code that runs a few times a
#: second (scalars in and out: no arrays, no reference counts)
_solve_one_lane = njit(cache=True, fastmath=FASTMATH, error_model="numpy", _nrt=False)(
    solve_contact_friction.py_func)


@_inline
def _modes_at_rest(modes, n, k):
    """Lane ``k``'s modes exactly at rest (q = v = 0), its phasors as they are."""
    for i in range(n):
        modes[_mode(i, M.qa, k)] = 0.0
        modes[_mode(i, M.va, k)] = 0.0
        modes[_mode(i, M.qb, k)] = 0.0
        modes[_mode(i, M.vb, k)] = 0.0


@_inline
def _reset_lane(modes, lane, n, k):
    """Lane ``k`` at rest, puja at Z = 0, contact angle 0 (rim.reset_state)."""
    _modes_at_rest(modes, n, k)
    for i in range(n):
        modes[_mode(i, M.cn, k)] = 1.0
        modes[_mode(i, M.sn, k)] = 0.0
    lane[_at(R.z, k)] = 0.0
    lane[_at(R.zdot, k)] = 0.0
    lane[_at(R.cos_c, k)] = 1.0
    lane[_at(R.sin_c, k)] = 0.0


# --- the steps of a sample, in their order: each a loop over the lanes (innermost) ----------------------------

@_inline
def _take_sample(lane, force, speed, j, nl):
    """Step 0: the sample's push and speed into the lanes' rows, the turn per sub-step by the
    series. Returns how many lanes turn by more than ``SERIES_TURN`` a sub-step and how many
    changed speed (floats: a sum that vectorises)."""
    fj = j * LANES
    for k in range(nl):
        ku = np.uint64(k)
        dth = speed[fj + k] / lane[RB.radius + ku] * lane[RB.h + ku]
        lane[RB.force + ku] = force[fj + k]
        lane[RB.speed + ku] = speed[fj + k]
        lane[RB.dtheta + ku] = dth
        lane[RB.cd + ku], lane[RB.sd + ku] = rotation_series(dth)
    n_big = 0.0
    n_new = 0.0
    for k in range(nl):
        ku = np.uint64(k)
        d_k = lane[RB.dtheta + ku]
        n_big += 1.0 if abs(d_k) >= SERIES_TURN else 0.0
        n_new += 0.0 if d_k == lane[RB.last_dtheta + ku] else 1.0
        lane[RB.last_dtheta + ku] = d_k
    return n_big, n_new


@_inline
def _big_turns(lane, nl):
    """Step 0, rarely: the turn of a lane over ``SERIES_TURN`` a sub-step through the library."""
    for k in range(nl):
        ku = np.uint64(k)
        d_big = lane[RB.dtheta + ku]
        if abs(d_big) >= SERIES_TURN:
            lane[RB.cd + ku], lane[RB.sd + ku] = rotation(d_big)


@_inline
def _pair_turns(modes, consts, lane, n, nl):
    """Step 0, when a speed changed: each pair's turn per sub-step, by angle addition, the scalar
    kernel's recurrence order by order (from one pair's n to the next one's; lanes whose gap is
    shorter wait): the same values."""
    for k in range(nl):
        ku = np.uint64(k)
        lane[RB.cdn + ku] = 1.0
        lane[RB.sdn + ku] = 0.0
    for i in range(n):
        mb = np.uint64(i * N_MODE_FIELDS * LANES)
        kb = np.uint64(i * N_MODE_CONSTS * LANES)
        gap_max = 0.0
        for k in range(nl):
            ku = np.uint64(k)
            gap_max = max(gap_max, consts[kb + KB.gap + ku])
        for step in range(int(gap_max)):
            for k in range(nl):
                ku = np.uint64(k)
                c_r = lane[RB.cdn + ku]
                s_r = lane[RB.sdn + ku]
                cd_r = lane[RB.cd + ku]
                sd_r = lane[RB.sd + ku]
                turn = step < consts[kb + KB.gap + ku]
                lane[RB.cdn + ku] = turned(c_r, s_r, cd_r, sd_r)[0] if turn else c_r
                lane[RB.sdn + ku] = turned(c_r, s_r, cd_r, sd_r)[1] if turn else s_r
        for k in range(nl):
            ku = np.uint64(k)
            modes[mb + MB.cd + ku] = lane[RB.cdn + ku]
            modes[mb + MB.sd + ku] = lane[RB.sdn + ku]


@_inline
def _rim_sums(modes, consts, lane, n, nl, need_fixed, split):
    """Step 1: the rim at the contact before the step, the free step at the end angle, the start
    state at the end angle (without the convective terms), the compliances (rows ``yr0`` ..
    ``srt``)."""
    for k in range(nl):
        ku = np.uint64(k)
        lane[RB.yr0 + ku] = 0.0
        lane[RB.yt0 + ku] = 0.0
        lane[RB.hyr1 + ku] = 0.0
        lane[RB.hyt1 + ku] = 0.0
        lane[RB.yr0p + ku] = 0.0
        lane[RB.yt0p + ku] = 0.0
        lane[RB.srr + ku] = 0.0
        lane[RB.stt + ku] = 0.0
        lane[RB.srt + ku] = 0.0
    for i in range(n):
        mb = np.uint64(i * N_MODE_FIELDS * LANES)
        kb = np.uint64(i * N_MODE_CONSTS * LANES)
        for k in range(nl):
            ku = np.uint64(k)
            qa = modes[mb + MB.qa + ku]
            va = modes[mb + MB.va + ku]
            qb = modes[mb + MB.qb + ku]
            vb = modes[mb + MB.vb + ku]
            c0 = modes[mb + MB.cn + ku]
            s0 = modes[mb + MB.sn + ku]
            c1, s1 = turned(c0, s0, modes[mb + MB.cd + ku], modes[mb + MB.sd + ku])
            inv = consts[kb + KB.inv_n + ku]
            hqa = free_step(qa, va, consts[kb + KB.a_a + ku], consts[kb + KB.a_b + ku])
            hqb = free_step(qb, vb, consts[kb + KB.b_a + ku], consts[kb + KB.b_b + ku])
            lane[RB.yr0 + ku] += rim_radial(qa, qb, c0, s0)
            lane[RB.yt0 + ku] += rim_tangential(qa, qb, c0, s0, inv)
            lane[RB.hyr1 + ku] += rim_radial(hqa, hqb, c1, s1)
            lane[RB.hyt1 + ku] += rim_tangential(hqa, hqb, c1, s1, inv)
        if need_fixed:
            for k in range(nl):
                ku = np.uint64(k)
                qa_f = modes[mb + MB.qa + ku]
                qb_f = modes[mb + MB.qb + ku]
                c0_f = modes[mb + MB.cn + ku]
                s0_f = modes[mb + MB.sn + ku]
                c1_f, s1_f = turned(c0_f, s0_f, modes[mb + MB.cd + ku], modes[mb + MB.sd + ku])
                lane[RB.yr0p + ku] += rim_radial(qa_f, qb_f, c1_f, s1_f)
                lane[RB.yt0p + ku] += rim_tangential(qa_f, qb_f, c1_f, s1_f, consts[kb + KB.inv_n + ku])
        if split:
            for k in range(nl):
                ku = np.uint64(k)
                c0_s = modes[mb + MB.cn + ku]
                s0_s = modes[mb + MB.sn + ku]
                c1_s, s1_s = turned(c0_s, s0_s, modes[mb + MB.cd + ku], modes[mb + MB.sd + ku])
                inv_s = consts[kb + KB.inv_n + ku]
                ga = consts[kb + KB.a_g + ku]
                gb = consts[kb + KB.b_g + ku]
                lane[RB.srr + ku] += compliance_rr(ga, gb, c1_s, s1_s)
                lane[RB.stt + ku] += compliance_tt(ga, gb, c1_s, s1_s, inv_s)
                lane[RB.srt + ku] += compliance_rt(ga, gb, c1_s, s1_s, inv_s)


@_inline
def _contact(lane, nl):
    """Step 2: the contact reduced to the friction solve's coefficients (every load unconditional:
    a conditional load keeps a loop scalar), the exponential at the no-friction slip."""
    for k in range(nl):
        ku = np.uint64(k)
        zhat1, _delta0, touches, alpha, beta, a_w, b_w, _w_hat = implicit_contact(
            lane[RB.side + ku], lane[RB.inv_h + ku], lane[RB.hh2m + ku], lane[RB.kappa + ku],
            lane[RB.z + ku], lane[RB.h + ku], lane[RB.zdot + ku], lane[RB.force + ku],
            lane[RB.yr0 + ku], lane[RB.conv + ku], lane[RB.yr0p + ku], lane[RB.yt0 + ku],
            lane[RB.yt0p + ku], lane[RB.hyr1 + ku], lane[RB.speed + ku], lane[RB.hyt1 + ku],
            lane[RB.split + ku], lane[RB.srr + ku], lane[RB.stt + ku], lane[RB.srt + ku],
            lane[RB.srr_c + ku], lane[RB.stt_c + ku], lane[RB.kc + ku], lane[RB.cc + ku])
        lane[RB.zhat + ku] = zhat1
        lane[RB.alpha + ku] = alpha if touches else 0.0  # apart: no force
        lane[RB.beta + ku] = beta
        lane[RB.a_w + ku] = a_w
        lane[RB.b_w + ku] = b_w
        lane[RB.exp + ku] = -((1.0 if a_w > 0.0 else -1.0) * a_w) * lane[RB.inv_v0 + ku]
    for k in range(nl):
        ku = np.uint64(k)
        lane[RB.exp + ku] = math.exp(lane[RB.exp + ku])


@_inline
def _friction(lane, nl):
    """Step 3: the friction solve's sliding branch, its first two Newton steps from the
    no-friction slip (what settles it nearly always), every lane at once; a lane they do not
    settle (pseudo-adherence, a slip reversing) through the scalar solve. Rows ``fr``, ``ft``."""
    for k in range(nl):
        ku = np.uint64(k)
        alpha_k = lane[RB.alpha + ku]
        beta_k = lane[RB.beta + ku]
        a_wk = lane[RB.a_w + ku]
        b_wk = lane[RB.b_w + ku]
        mu_a = lane[RB.mu_a + ku]
        mu_s = lane[RB.mu_s + ku]
        mu_d = lane[RB.mu_d + ku]
        eps = lane[RB.eps + ku]
        inv_v0 = lane[RB.inv_v0 + ku]
        e_t = lane[RB.exp + ku]
        sliding, sgn, beta_s = slides(a_wk, b_wk, alpha_k, beta_k, mu_a, eps)
        target = sgn * a_wk
        dmu = (mu_s - mu_d) * inv_v0
        b_alpha = b_wk * alpha_k
        # step 1 from u = target (the series there is e_t itself), step 2 from u_1
        u_1, du_1, mu_1, dm_1, settled_1 = sliding_newton(target, target, e_t, b_alpha, beta_s, mu_s, mu_d,
                                                          dmu, inv_v0, eps)
        ex_2, series = sliding_exp(u_1, target, e_t, inv_v0)
        _u_2, du_2, mu_2, dm_2, settled_2 = sliding_newton(u_1, target, ex_2, b_alpha, beta_s, mu_s, mu_d,
                                                           dmu, inv_v0, eps)
        settled_2 = series & settled_2
        m_k = sgn * (mu_1 - dm_1 * du_1 if settled_1 else mu_2 - dm_2 * du_2)
        ft_k, fc_k = forces_from_coefficient(m_k, alpha_k, beta_k)
        pushes = alpha_k > 0.0
        keep = pushes & (not fc_k <= 0.0)  # a NaN goes on, as in the scalar solve
        lane[RB.fr + ku] = -lane[RB.side + ku] * fc_k if keep else 0.0
        lane[RB.ft + ku] = ft_k if keep else 0.0
        lane[RB.slow + ku] = 1.0 if pushes & (not (sliding & (settled_1 | settled_2))) else 0.0
    for k in range(nl):
        ku = np.uint64(k)
        if lane[RB.slow + ku] != 0.0:
            _w, ft_s, fc_s = _solve_one_lane(
                lane[RB.a_w + ku], lane[RB.b_w + ku], lane[RB.alpha + ku], lane[RB.beta + ku],
                lane[RB.mu_a + ku], lane[RB.mu_s + ku], lane[RB.mu_d + ku], lane[RB.inv_v0 + ku],
                lane[RB.eps + ku])
            lane[RB.fr + ku] = -lane[RB.side + ku] * fc_s
            lane[RB.ft + ku] = ft_s


@_inline
def _step_modes(modes, consts, lane, n, nl):
    """Step 4: one exact modal step with the forces held, projected at the end angle; the
    phasors turn."""
    for i in range(n):
        mb = np.uint64(i * N_MODE_FIELDS * LANES)
        kb = np.uint64(i * N_MODE_CONSTS * LANES)
        for k in range(nl):
            ku = np.uint64(k)
            c1_t, s1_t = turned(modes[mb + MB.cn + ku], modes[mb + MB.sn + ku],
                                modes[mb + MB.cd + ku], modes[mb + MB.sd + ku])
            modes[mb + MB.cn + ku] = c1_t
            modes[mb + MB.sn + ku] = s1_t
            inv_t = consts[kb + KB.inv_n + ku]
            fa, fb = modal_forces(lane[RB.fr + ku], lane[RB.ft + ku], c1_t, s1_t, inv_t)
            qa_t = modes[mb + MB.qa + ku]
            va_t = modes[mb + MB.va + ku]
            qb_t = modes[mb + MB.qb + ku]
            vb_t = modes[mb + MB.vb + ku]
            modes[mb + MB.qa + ku] = exact_row(qa_t, va_t, fa, consts[kb + KB.a_a + ku],
                                                 consts[kb + KB.a_b + ku], consts[kb + KB.a_g + ku])
            modes[mb + MB.qb + ku] = exact_row(qb_t, vb_t, fb, consts[kb + KB.b_a + ku],
                                                 consts[kb + KB.b_b + ku], consts[kb + KB.b_g + ku])
            modes[mb + MB.va + ku] = exact_row(qa_t, va_t, fa, consts[kb + KB.a_ap + ku],
                                                 consts[kb + KB.a_bp + ku], consts[kb + KB.a_gv + ku])
            modes[mb + MB.vb + ku] = exact_row(qb_t, vb_t, fb, consts[kb + KB.b_ap + ku],
                                                 consts[kb + KB.b_bp + ku], consts[kb + KB.b_gv + ku])


@_inline
def _move_puja(lane, nl):
    """Step 5: the puja under the push and the contact force; the contact point turns."""
    for k in range(nl):
        ku = np.uint64(k)
        fr_p = lane[RB.fr + ku]
        zd0 = lane[RB.zdot + ku]
        lane[RB.z + ku] = puja_position(lane[RB.zhat + ku], lane[RB.hh2m + ku], fr_p)
        lane[RB.zdot + ku] = puja_velocity(zd0, lane[RB.h + ku], lane[RB.inv_mp + ku],
                                             lane[RB.side + ku], lane[RB.force + ku], fr_p)
        ct = lane[RB.cos_c + ku]
        st = lane[RB.sin_c + ku]
        lane[RB.cos_c + ku], lane[RB.sin_c + ku] = turned(ct, st, lane[RB.cd + ku], lane[RB.sd + ku])


@_inline
def _sample_end(modes, consts, listen, lane, out, j, n, n_ch, nl):
    """Step 6: the phasors back to unit length, twice the modal energy (row ``e``) and the rim at
    the contact (row ``yr0``), the listeners into sample ``j`` of ``out``."""
    for k in range(nl):
        ku = np.uint64(k)
        lane[RB.cos_c + ku], lane[RB.sin_c + ku] = unit_phasor(lane[RB.cos_c + ku], lane[RB.sin_c + ku])
        lane[RB.e + ku] = 0.0
        lane[RB.yr0 + ku] = 0.0
    for i in range(n):
        mb = np.uint64(i * N_MODE_FIELDS * LANES)
        kb = np.uint64(i * N_MODE_CONSTS * LANES)
        for k in range(nl):
            ku = np.uint64(k)
            c_e, s_e = nearer_unit_phasor(modes[mb + MB.cn + ku], modes[mb + MB.sn + ku])
            modes[mb + MB.cn + ku] = c_e
            modes[mb + MB.sn + ku] = s_e
            qa_e = modes[mb + MB.qa + ku]
            va_e = modes[mb + MB.va + ku]
            qb_e = modes[mb + MB.qb + ku]
            vb_e = modes[mb + MB.vb + ku]
            lane[RB.e + ku] += with_strain2(
                kinetic2(va_e, vb_e, consts[kb + KB.mass_a + ku], consts[kb + KB.mass_b + ku]),
                qa_e, qb_e, consts[kb + KB.stiff_a + ku], consts[kb + KB.stiff_b + ku])
            lane[RB.yr0 + ku] += rim_radial(qa_e, qb_e, c_e, s_e)
    for ch in range(n_ch):
        for k in range(nl):
            ku = np.uint64(k)
            lane[RB.acc + ku] = 0.0
        for i in range(n):
            mb = np.uint64(i * N_MODE_FIELDS * LANES)
            lb = (i * n_ch + ch) * 2 * LANES
            for k in range(nl):
                ku = np.uint64(k)
                lane[RB.acc + ku] += listen[lb + k] * modes[mb + MB.va + ku] \
                    + listen[lb + LANES + k] * modes[mb + MB.vb + ku]
        ob = (j * n_ch + ch) * LANES
        for k in range(nl):
            ku = np.uint64(k)
            out[ob + k] = lane[RB.acc + ku]


@_inline
def _rest_and_limits(modes, lane, status, out, j, n, n_ch, nl, any_dead):
    """Step 7: a ring decayed to nothing set at rest (layout.E_REST_J), the hand holding the puja
    near the rim, the energy of bowl and puja (row ``e``) against the limit: a lane unstable or
    not finite is muted and held at rest for the rest of the block. Returns ``any_dead``."""
    n_rest = 0.0
    for k in range(nl):
        ku = np.uint64(k)
        e_m = 0.5 * lane[RB.e + ku]
        n_rest += 1.0 if (e_m > 0.0) & (e_m < E_REST_J) else 0.0
    if n_rest > 0.0:
        for k in range(nl):
            ku = np.uint64(k)
            e_r = 0.5 * lane[RB.e + ku]
            if 0.0 < e_r < E_REST_J:
                _modes_at_rest(modes, n, k)
                lane[RB.e + ku] = 0.0
    n_bad = 0.0
    for k in range(nl):
        ku = np.uint64(k)
        z, zd, delta = hand_hold(lane[RB.yr0 + ku], lane[RB.z + ku], lane[RB.zdot + ku],
                                 lane[RB.side + ku], lane[RB.hand_gap + ku])
        lane[RB.z + ku] = z
        lane[RB.zdot + ku] = zd
        e = 0.5 * lane[RB.e + ku] + puja_energy(lane[RB.mass + ku], lane[RB.kc + ku], zd, delta)
        lane[RB.e + ku] = e
        n_bad += 0.0 if e < lane[RB.max_energy + ku] else 1.0
    if n_bad > 0.0 or any_dead:
        for k in range(nl):
            ku = np.uint64(k)
            if lane[RB.dead + ku] != 0.0 or not (lane[RB.e + ku] < lane[RB.max_energy + ku]):
                _reset_lane(modes, lane, n, k)
                lane[RB.dead + ku] = 1.0
                status[k] = STATUS_RESET
                any_dead = True
                for ch in range(n_ch):
                    out[(j * n_ch + ch) * LANES + k] = 0.0
    return any_dead


#: without Numba's reference counts: the steps are inlined helpers that take the arrays, and each
#: would count its arrays in and out around its loops, an atomic add a step a sub-step
@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True, _nrt=False)
def advance_lanes(modes, consts, listen, lane, m_sub, force, speed, out, status):
    """Advance a group of :data:`LANES` bowls over ``force.shape[0] // LANES`` samples.

    The sizes are a contract that compiled code does not check
    (:func:`singingbowl.contracts.check_lane_arrays` checks them from Python):
    N mode pairs, C channels, S samples, lengths as :func:`lane_sizes` gives.

    Parameters
    ----------
    modes, consts, listen, lane : np.ndarray [dtype=float64]
        The group's bowls in the layout of the module docstring (from
        :func:`gather_lanes`); ``modes`` and ``lane`` are updated.
    m_sub : int
        Sub-steps per sample, the same for every lane.
    force, speed : np.ndarray [shape=(S * LANES,)]
        F_N (N, >= 0) and v_T (m/s), ``[sample * LANES + lane]``.
    out : np.ndarray [shape=(S * C * LANES,)]
        Listener signals, m/s, ``[(sample * C + ch) * LANES + lane]``; written.
    status : np.ndarray [shape=(LANES,), dtype=int64]
        Written: ``STATUS_OK``, or ``STATUS_RESET`` for a lane that went unstable
        (reset to rest, silent for the rest of the block).
    """
    nl = status.shape[0]  # == LANES; read at run time so that the lane loops stay loops
    n = consts.shape[0] // (N_MODE_CONSTS * LANES)
    n_samples = force.shape[0] // LANES
    n_ch = listen.shape[0] // (n * 2 * LANES)
    split = False
    need_fixed = False
    for k in range(nl):
        ku = np.uint64(k)
        status[k] = STATUS_OK
        lane[RB.dead + ku] = 0.0
        lane[RB.last_dtheta + ku] = math.nan
        split = split or lane[RB.split + ku] != 0.0
        need_fixed = need_fixed or lane[RB.conv + ku] == 0.0
    any_dead = False
    for j in range(n_samples):
        n_big, n_new = _take_sample(lane, force, speed, j, nl)
        if n_big > 0.0:
            _big_turns(lane, nl)
        if n_new > 0.0:
            _pair_turns(modes, consts, lane, n, nl)
        for _ in range(m_sub):
            _rim_sums(modes, consts, lane, n, nl, need_fixed, split)
            _contact(lane, nl)
            _friction(lane, nl)
            _step_modes(modes, consts, lane, n, nl)
            _move_puja(lane, nl)
        _sample_end(modes, consts, listen, lane, out, j, n, n_ch, nl)
        any_dead = _rest_and_limits(modes, lane, status, out, j, n, n_ch, nl, any_dead)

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

Layout (flat float64 arrays; ``LANES`` values per field)::

    modes[((i * N_MODE_FIELDS) + field) * LANES + lane]    per mode pair i: q_A, v_A, q_B, v_B,
                                                            cos/sin n theta_c, cos/sin n Omega h
    consts[((i * N_MODE_CONSTS) + field) * LANES + lane]   per mode pair: the exact step, m, k, 1/n
    listen[(((i * channels) + ch) * 2 + cs) * LANES + lane] listener weights w cos(n alpha), w sin(n alpha)
    lane[row * LANES + lane]                                per bowl: parameters, Z, dZ/dt, the
                                                            contact phasor, and the sub-step's scalars

The fields of one mode pair lie at fixed distances from each other, so that
the compiler can tell which loads and stores may overlap with a few checks per
loop (rows at distances known only at run time need one check per pair of
rows, which made every loop fall back to scalar code for groups of under 72).
:func:`gather_lanes` and :func:`scatter_lanes` move bowls between this layout
and the voice-major arrays of the instrument (:mod:`singingbowl.layout`).

The same numbers as the scalar kernel, to rounding (the compiler may
reassociate the scalar kernel's sums over the modes): ``tests/test_lanes.py``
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

from numba import njit

from .cache_guard import ensure_fresh_cache

ensure_fresh_cache()

from .friction import EXP_NEAR, exp_near, solve_contact_friction  # noqa: E402
from .kernel import _rotation  # noqa: E402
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
    P_CC,
    P_CONVECTIVE,
    P_EPS,
    P_H,
    P_HAND_GAP,
    P_HH2M,
    P_INV_H,
    P_KAPPA,
    P_KC,
    P_MASS,
    P_MAX_ENERGY,
    P_MU_A,
    P_MUD,
    P_MUS,
    P_RADIUS,
    P_SCHEME,
    P_SIDE,
    P_SUBSTEPS,
    P_V0,
    STATUS_OK,
    STATUS_RESET,
    W_INV_N,
    state_layout_jit,
)
from .numba_flags import FASTMATH  # noqa: E402
from .rim import nearer_unit_phasor, unit_phasor  # noqa: E402

#: bowls per group: four AVX2 (two AVX-512) registers of float64
LANES = 8

# per mode pair, per lane: modes[((i * N_MODE_FIELDS) + M_*) * LANES + lane]
M_QA, M_VA, M_QB, M_VB, M_CN, M_SN, M_CD, M_SD = range(8)
N_MODE_FIELDS = 8

# per mode pair, per lane: consts[((i * N_MODE_CONSTS) + K_*) * LANES + lane]
(K_A_A, K_A_B, K_A_AP, K_A_BP, K_A_G, K_A_GV,  # family A's exact step (coef rows C_A .. C_GV)
 K_B_A, K_B_B, K_B_AP, K_B_BP, K_B_G, K_B_GV,  # family B's
 K_MASS_A, K_MASS_B, K_STIFF_A, K_STIFF_B,  # modal masses (kg) and stiffnesses (N/m)
 K_INV_N,  # 1/n
 K_GAP) = range(18)  # n minus the previous pair's n (the first: n): turns by dtheta from one to the next
N_MODE_CONSTS = 18

# per lane: lane[R_* * LANES + lane]
(
    # parameters (from singingbowl.layout's P_* and derived as the scalar kernel derives them)
    R_SIDE, R_H, R_INV_H, R_HH2M, R_KAPPA, R_KC, R_CC, R_MU_A, R_MUS, R_MUD, R_EPS, R_INV_V0, R_MASS,
    R_INV_MP, R_MAX_ENERGY, R_HAND_GAP, R_RADIUS, R_CONV, R_SPLIT, R_SRR_C, R_STT_C,
    # state (StateLayout's z, zdot, cos_c, sin_c)
    R_Z, R_ZD, R_CC_C, R_SC_C,
    # one sample's and one sub-step's scalars
    R_FORCE, R_SPEED, R_DTHETA, R_LAST_DTHETA, R_CD, R_SD, R_CDN, R_SDN,
    R_YR0, R_YT0, R_YR0P, R_YT0P, R_HYR1, R_HYT1, R_SRR, R_STT, R_SRT,
    R_ALPHA, R_BETA, R_AW, R_BW, R_EXP_ARG, R_EXP, R_SLOW, R_FR, R_FT, R_ZHAT, R_E, R_ACC, R_DEAD,
) = range(55)
N_LANE_ROWS = 55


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
        v = v0 + k if k < count else v0
        real = k < count
        par = params[v]
        st = states[v]
        lane[R_SIDE * LANES + k] = par[P_SIDE]
        lane[R_H * LANES + k] = par[P_H]
        lane[R_INV_H * LANES + k] = par[P_INV_H]
        lane[R_HH2M * LANES + k] = par[P_HH2M]
        lane[R_KAPPA * LANES + k] = par[P_KAPPA]
        lane[R_KC * LANES + k] = par[P_KC]
        lane[R_CC * LANES + k] = par[P_CC]
        lane[R_MU_A * LANES + k] = par[P_MU_A]
        lane[R_MUS * LANES + k] = par[P_MUS]
        lane[R_MUD * LANES + k] = par[P_MUD]
        lane[R_EPS * LANES + k] = par[P_EPS]
        lane[R_INV_V0 * LANES + k] = 1.0 / par[P_V0]
        lane[R_MASS * LANES + k] = par[P_MASS]
        lane[R_INV_MP * LANES + k] = 1.0 / par[P_MASS]
        lane[R_MAX_ENERGY * LANES + k] = par[P_MAX_ENERGY]
        lane[R_HAND_GAP * LANES + k] = par[P_HAND_GAP]
        lane[R_RADIUS * LANES + k] = par[P_RADIUS]
        lane[R_CONV * LANES + k] = par[P_CONVECTIVE]
        split = False
        srr_c = 0.0
        stt_c = 0.0
        for i in range(n):
            mb = i * N_MODE_FIELDS * LANES + k
            kb = i * N_MODE_CONSTS * LANES + k
            for f in range(N_MODE_FIELDS):
                modes[mb + f * LANES] = 0.0
            for f in range(N_MODE_CONSTS):
                consts[kb + f * LANES] = 0.0
            for ch in range(n_ch):
                lb = (i * n_ch + ch) * 2 * LANES + k
                listen[lb] = lis_c[v, ch, i] if real else 0.0
                listen[lb + LANES] = lis_s[v, ch, i] if real else 0.0
            inv = works[v, W_INV_N, i] if real else 1.0 / (i + 1)
            consts[kb + K_INV_N * LANES] = inv
            consts[kb + K_GAP * LANES] = (orders[v, i] - (orders[v, i - 1] if i > 0 else 0)) if real else 1.0
            if real:
                modes[mb + M_QA * LANES] = st[L.qa + i]
                modes[mb + M_VA * LANES] = st[L.va + i]
                modes[mb + M_QB * LANES] = st[L.qb + i]
                modes[mb + M_VB * LANES] = st[L.vb + i]
                modes[mb + M_CN * LANES] = st[L.cos_n + i]
                modes[mb + M_SN * LANES] = st[L.sin_n + i]
                for fam in range(2):
                    off = kb + fam * 6 * LANES
                    consts[off + K_A_A * LANES] = coefs[v, fam, C_A, i]
                    consts[off + K_A_B * LANES] = coefs[v, fam, C_B, i]
                    consts[off + K_A_AP * LANES] = coefs[v, fam, C_AP, i]
                    consts[off + K_A_BP * LANES] = coefs[v, fam, C_BP, i]
                    consts[off + K_A_G * LANES] = coefs[v, fam, C_G, i]
                    consts[off + K_A_GV * LANES] = coefs[v, fam, C_GV, i]
                consts[kb + K_MASS_A * LANES] = coefs[v, 0, C_MASS, i]
                consts[kb + K_MASS_B * LANES] = coefs[v, 1, C_MASS, i]
                consts[kb + K_STIFF_A * LANES] = coefs[v, 0, C_STIFF, i]
                consts[kb + K_STIFF_B * LANES] = coefs[v, 1, C_STIFF, i]
                # as the scalar kernel derives them (work row W_INV_N holds 1/n)
                split = split or coefs[v, 0, C_G, i] != coefs[v, 1, C_G, i]
                srr_c += coefs[v, 0, C_G, i]
                stt_c += coefs[v, 0, C_G, i] * inv * inv
            else:
                modes[mb + M_CN * LANES] = 1.0
        lane[R_SPLIT * LANES + k] = 1.0 if split else 0.0
        lane[R_SRR_C * LANES + k] = srr_c
        lane[R_STT_C * LANES + k] = stt_c
        lane[R_Z * LANES + k] = st[L.z] if real else par[P_SIDE] * 1.0
        lane[R_ZD * LANES + k] = st[L.zdot] if real else 0.0
        lane[R_CC_C * LANES + k] = st[L.cos_c] if real else 1.0
        lane[R_SC_C * LANES + k] = st[L.sin_c] if real else 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def scatter_lanes(modes, lane, states, v0, count):
    """Lanes ``0 .. count - 1`` of a group's state back into voices ``v0 ..`` of ``states``."""
    n = modes.shape[0] // (N_MODE_FIELDS * LANES)
    L = state_layout_jit(n)
    for k in range(count):
        st = states[v0 + k]
        for i in range(n):
            mb = i * N_MODE_FIELDS * LANES + k
            st[L.qa + i] = modes[mb + M_QA * LANES]
            st[L.va + i] = modes[mb + M_VA * LANES]
            st[L.qb + i] = modes[mb + M_QB * LANES]
            st[L.vb + i] = modes[mb + M_VB * LANES]
            st[L.cos_n + i] = modes[mb + M_CN * LANES]
            st[L.sin_n + i] = modes[mb + M_SN * LANES]
        st[L.z] = lane[R_Z * LANES + k]
        st[L.zdot] = lane[R_ZD * LANES + k]
        st[L.cos_c] = lane[R_CC_C * LANES + k]
        st[L.sin_c] = lane[R_SC_C * LANES + k]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _turned(c, s, cd, sd):
    """The phasor ``(c, s)`` turned by ``(cd, sd)``: the scalar kernel's complex product, term for term."""
    return c * cd - s * sd, s * cd + c * sd


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _modes_at_rest(modes, n, k):
    """Lane ``k``'s modes exactly at rest (q = v = 0), its phasors as they are."""
    for i in range(n):
        mb = i * N_MODE_FIELDS * LANES + k
        modes[mb + M_QA * LANES] = 0.0
        modes[mb + M_VA * LANES] = 0.0
        modes[mb + M_QB * LANES] = 0.0
        modes[mb + M_VB * LANES] = 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _reset_lane(modes, lane, n, k):
    """Lane ``k`` at rest, puja at Z = 0, contact angle 0 (rim.reset_state)."""
    _modes_at_rest(modes, n, k)
    for i in range(n):
        mb = i * N_MODE_FIELDS * LANES + k
        modes[mb + M_CN * LANES] = 1.0
        modes[mb + M_SN * LANES] = 0.0
    lane[R_Z * LANES + k] = 0.0
    lane[R_ZD * LANES + k] = 0.0
    lane[R_CC_C * LANES + k] = 1.0
    lane[R_SC_C * LANES + k] = 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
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
        status[k] = STATUS_OK
        lane[R_DEAD * LANES + k] = 0.0
        lane[R_LAST_DTHETA * LANES + k] = math.nan
        split = split or lane[R_SPLIT * LANES + k] != 0.0
        need_fixed = need_fixed or lane[R_CONV * LANES + k] == 0.0
    any_dead = False
    for j in range(n_samples):
        fj = j * LANES
        for k in range(nl):
            dth = speed[fj + k] / lane[R_RADIUS * LANES + k] * lane[R_H * LANES + k]
            x2 = dth * dth
            lane[R_FORCE * LANES + k] = force[fj + k]
            lane[R_SPEED * LANES + k] = speed[fj + k]
            lane[R_DTHETA * LANES + k] = dth
            lane[R_CD * LANES + k] = 1.0 - x2 * (0.5 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0)))
            lane[R_SD * LANES + k] = dth * (1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0))))
        n_big = 0.0
        n_new = 0.0
        for k in range(nl):
            d_k = lane[R_DTHETA * LANES + k]
            n_big += 1.0 if abs(d_k) >= 1e-2 else 0.0
            n_new += 0.0 if d_k == lane[R_LAST_DTHETA * LANES + k] else 1.0
            lane[R_LAST_DTHETA * LANES + k] = d_k
        if n_big > 0.0:
            for k in range(nl):
                d_big = lane[R_DTHETA * LANES + k]
                if abs(d_big) >= 1e-2:
                    lane[R_CD * LANES + k], lane[R_SD * LANES + k] = _rotation(d_big)
        if n_new > 0.0:
            # per-mode rotation cos/sin(n dtheta) by angle addition, only when a speed
            # changes: the scalar kernel's recurrence, order by order (from one pair's n
            # to the next one's; lanes whose gap is shorter wait), so the same values
            for k in range(nl):
                lane[R_CDN * LANES + k] = 1.0
                lane[R_SDN * LANES + k] = 0.0
            for i in range(n):
                mb = i * N_MODE_FIELDS * LANES
                kb = i * N_MODE_CONSTS * LANES
                gap_max = 0.0
                for k in range(nl):
                    gap_max = max(gap_max, consts[kb + K_GAP * LANES + k])
                for step in range(int(gap_max)):
                    for k in range(nl):
                        c_r = lane[R_CDN * LANES + k]
                        s_r = lane[R_SDN * LANES + k]
                        cd_r = lane[R_CD * LANES + k]
                        sd_r = lane[R_SD * LANES + k]
                        turn = step < consts[kb + K_GAP * LANES + k]
                        lane[R_CDN * LANES + k] = c_r * cd_r - s_r * sd_r if turn else c_r
                        lane[R_SDN * LANES + k] = s_r * cd_r + c_r * sd_r if turn else s_r
                for k in range(nl):
                    modes[mb + M_CD * LANES + k] = lane[R_CDN * LANES + k]
                    modes[mb + M_SD * LANES + k] = lane[R_SDN * LANES + k]
        for _ in range(m_sub):
            # 1. the rim at the contact before the step, the free step, the compliances
            for k in range(nl):
                lane[R_YR0 * LANES + k] = 0.0
                lane[R_YT0 * LANES + k] = 0.0
                lane[R_HYR1 * LANES + k] = 0.0
                lane[R_HYT1 * LANES + k] = 0.0
                lane[R_YR0P * LANES + k] = 0.0
                lane[R_YT0P * LANES + k] = 0.0
                lane[R_SRR * LANES + k] = 0.0
                lane[R_STT * LANES + k] = 0.0
                lane[R_SRT * LANES + k] = 0.0
            for i in range(n):
                mb = i * N_MODE_FIELDS * LANES
                kb = i * N_MODE_CONSTS * LANES
                for k in range(nl):
                    qa = modes[mb + M_QA * LANES + k]
                    va = modes[mb + M_VA * LANES + k]
                    qb = modes[mb + M_QB * LANES + k]
                    vb = modes[mb + M_VB * LANES + k]
                    c0 = modes[mb + M_CN * LANES + k]
                    s0 = modes[mb + M_SN * LANES + k]
                    c1, s1 = _turned(c0, s0, modes[mb + M_CD * LANES + k], modes[mb + M_SD * LANES + k])
                    inv = consts[kb + K_INV_N * LANES + k]
                    hqa = consts[kb + K_A_A * LANES + k] * qa + consts[kb + K_A_B * LANES + k] * va
                    hqb = consts[kb + K_B_A * LANES + k] * qb + consts[kb + K_B_B * LANES + k] * vb
                    lane[R_YR0 * LANES + k] += qa * c0 + qb * s0
                    lane[R_YT0 * LANES + k] += (qb * c0 - qa * s0) * inv
                    lane[R_HYR1 * LANES + k] += hqa * c1 + hqb * s1
                    lane[R_HYT1 * LANES + k] += (hqb * c1 - hqa * s1) * inv
                if need_fixed:
                    for k in range(nl):
                        qa_f = modes[mb + M_QA * LANES + k]
                        qb_f = modes[mb + M_QB * LANES + k]
                        c0_f = modes[mb + M_CN * LANES + k]
                        s0_f = modes[mb + M_SN * LANES + k]
                        c1_f, s1_f = _turned(c0_f, s0_f, modes[mb + M_CD * LANES + k], modes[mb + M_SD * LANES + k])
                        lane[R_YR0P * LANES + k] += qa_f * c1_f + qb_f * s1_f
                        lane[R_YT0P * LANES + k] += (qb_f * c1_f - qa_f * s1_f) * consts[kb + K_INV_N * LANES + k]
                if split:
                    for k in range(nl):
                        c0_s = modes[mb + M_CN * LANES + k]
                        s0_s = modes[mb + M_SN * LANES + k]
                        c1_s, s1_s = _turned(c0_s, s0_s, modes[mb + M_CD * LANES + k], modes[mb + M_SD * LANES + k])
                        inv_s = consts[kb + K_INV_N * LANES + k]
                        ga = consts[kb + K_A_G * LANES + k]
                        gb = consts[kb + K_B_G * LANES + k]
                        lane[R_SRR * LANES + k] += ga * c1_s * c1_s + gb * s1_s * s1_s
                        lane[R_STT * LANES + k] += (ga * s1_s * s1_s + gb * c1_s * c1_s) * inv_s * inv_s
                        lane[R_SRT * LANES + k] += (gb - ga) * s1_s * c1_s * inv_s
            # 2. the contact and friction forces (singingbowl.kernel._implicit_forces)
            for k in range(nl):
                side = lane[R_SIDE * LANES + k]
                inv_h = lane[R_INV_H * LANES + k]
                hh2m = lane[R_HH2M * LANES + k]
                kappa = lane[R_KAPPA * LANES + k]
                z0 = lane[R_Z * LANES + k]
                zhat1 = z0 + lane[R_H * LANES + k] * lane[R_ZD * LANES + k] - hh2m * side * lane[R_FORCE * LANES + k]
                delta0 = side * (lane[R_YR0 * LANES + k] - z0)
                # every load is unconditional (a conditional load keeps a loop scalar)
                conv_on = lane[R_CONV * LANES + k] != 0.0
                yr0p = lane[R_YR0P * LANES + k]
                yt0 = lane[R_YT0 * LANES + k]
                yt0p = lane[R_YT0P * LANES + k]
                delta0r = delta0 if conv_on else side * (yr0p - z0)
                yt0r = yt0 if conv_on else yt0p
                dhat1 = side * (lane[R_HYR1 * LANES + k] - zhat1)
                w_hat = lane[R_SPEED * LANES + k] - (lane[R_HYT1 * LANES + k] - yt0r) * inv_h
                lane_split = lane[R_SPLIT * LANES + k] != 0.0
                srr_sum = lane[R_SRR * LANES + k]
                stt_sum = lane[R_STT * LANES + k]
                srt_sum = lane[R_SRT * LANES + k]
                srr_c = lane[R_SRR_C * LANES + k]
                stt_c = lane[R_STT_C * LANES + k]
                srr = srr_sum if lane_split else srr_c
                stt = stt_sum if lane_split else stt_c
                srt = srt_sum if lane_split else 0.0
                p0 = 0.5 * lane[R_KC * LANES + k] * (delta0 + dhat1) + lane[R_CC * LANES + k] * (dhat1 - delta0r) * inv_h
                gain = 1.0 / (1.0 + kappa * (srr + hh2m))
                alpha = p0 * gain
                beta = kappa * side * srt * gain
                a_w = w_hat + side * srt * alpha * inv_h
                lane[R_ZHAT * LANES + k] = zhat1
                lane[R_ALPHA * LANES + k] = alpha if delta0 + dhat1 > 0.0 else 0.0  # apart: no force
                lane[R_BETA * LANES + k] = beta
                lane[R_AW * LANES + k] = a_w
                lane[R_BW * LANES + k] = (stt - side * srt * beta) * inv_h
                lane[R_EXP_ARG * LANES + k] = -((1.0 if a_w > 0.0 else -1.0) * a_w) * lane[R_INV_V0 * LANES + k]
            for k in range(nl):
                lane[R_EXP * LANES + k] = math.exp(lane[R_EXP_ARG * LANES + k])
            for k in range(nl):
                # solve_contact_friction's sliding branch, its first two Newton steps from the
                # no-friction slip (what settles it nearly always), the same arithmetic
                alpha_k = lane[R_ALPHA * LANES + k]
                beta_k = lane[R_BETA * LANES + k]
                a_wk = lane[R_AW * LANES + k]
                b_wk = lane[R_BW * LANES + k]
                mu_a = lane[R_MU_A * LANES + k]
                mu_s = lane[R_MUS * LANES + k]
                mu_d = lane[R_MUD * LANES + k]
                eps = lane[R_EPS * LANES + k]
                inv_v0 = lane[R_INV_V0 * LANES + k]
                e_t = lane[R_EXP * LANES + k]
                sgn = 1.0 if a_wk > 0.0 else -1.0
                beta_s = beta_k * sgn
                sliding = (sgn * a_wk - eps) * (1.0 - mu_a * beta_s) > b_wk * mu_a * alpha_k
                target = sgn * a_wk
                dmu = (mu_s - mu_d) * inv_v0
                b_alpha = b_wk * alpha_k
                # step 1, from u = target (x = 0: the series gives e_t itself)
                mu_1 = mu_d + (mu_s - mu_d) * e_t
                dm_1 = -dmu * e_t
                df_1 = 1.0 - mu_1 * beta_s + b_alpha * dm_1
                df_1 = df_1 if df_1 >= 0.5 else 0.5
                du_1 = b_alpha * mu_1 / df_1
                u_1 = target - du_1
                u_1 = u_1 if u_1 >= eps else eps
                settled_1 = (0.5 * b_alpha * dmu * inv_v0 * e_t * du_1 * du_1 <= 1e-14 * u_1 * df_1) & (
                    abs(du_1) <= 1e-6 * u_1)
                # step 2, from u_1 (the series about the no-friction slip where it is exact)
                x_2 = (target - u_1) * inv_v0
                series = abs(x_2) < EXP_NEAR
                ex_2 = e_t * exp_near(x_2)
                mu_2 = mu_d + (mu_s - mu_d) * ex_2
                dm_2 = -dmu * ex_2
                xs_2 = u_1 - target
                df_2 = (1.0 - mu_2 * beta_s) - xs_2 * dm_2 * beta_s + b_alpha * dm_2
                df_2 = df_2 if df_2 >= 0.5 else 0.5
                du_2 = (xs_2 * (1.0 - mu_2 * beta_s) + b_alpha * mu_2) / df_2
                u_2 = u_1 - du_2
                u_2 = u_2 if u_2 >= eps else eps
                settled_2 = series & (0.5 * b_alpha * dmu * inv_v0 * ex_2 * du_2 * du_2 <= 1e-14 * u_2 * df_2) & (
                    abs(du_2) <= 1e-6 * u_2)
                m_k = sgn * (mu_1 - dm_1 * du_1 if settled_1 else mu_2 - dm_2 * du_2)
                ft_k = m_k * alpha_k / (1.0 - m_k * beta_k)
                fc_k = alpha_k + beta_k * ft_k
                pushes = alpha_k > 0.0
                keep = pushes & (not fc_k <= 0.0)  # a NaN goes on, as in the scalar solve
                lane[R_FR * LANES + k] = -lane[R_SIDE * LANES + k] * fc_k if keep else 0.0
                lane[R_FT * LANES + k] = ft_k if keep else 0.0
                lane[R_SLOW * LANES + k] = 1.0 if pushes & (not (sliding & (settled_1 | settled_2))) else 0.0
            for k in range(nl):
                if lane[R_SLOW * LANES + k] != 0.0:
                    _w, ft_s, fc_s = solve_contact_friction(
                        lane[R_AW * LANES + k], lane[R_BW * LANES + k], lane[R_ALPHA * LANES + k],
                        lane[R_BETA * LANES + k], lane[R_MU_A * LANES + k], lane[R_MUS * LANES + k],
                        lane[R_MUD * LANES + k], lane[R_INV_V0 * LANES + k], lane[R_EPS * LANES + k])
                    lane[R_FR * LANES + k] = -lane[R_SIDE * LANES + k] * fc_s
                    lane[R_FT * LANES + k] = ft_s
            # 3. one exact modal step with the forces held, projected at the end angle
            for i in range(n):
                mb = i * N_MODE_FIELDS * LANES
                kb = i * N_MODE_CONSTS * LANES
                for k in range(nl):
                    c0_t = modes[mb + M_CN * LANES + k]
                    s0_t = modes[mb + M_SN * LANES + k]
                    c1_t, s1_t = _turned(c0_t, s0_t, modes[mb + M_CD * LANES + k], modes[mb + M_SD * LANES + k])
                    modes[mb + M_CN * LANES + k] = c1_t
                    modes[mb + M_SN * LANES + k] = s1_t
                    inv_t = consts[kb + K_INV_N * LANES + k]
                    fr_t = lane[R_FR * LANES + k]
                    ft_t = lane[R_FT * LANES + k]
                    fa = fr_t * c1_t - ft_t * s1_t * inv_t
                    fb = fr_t * s1_t + ft_t * c1_t * inv_t
                    qa_t = modes[mb + M_QA * LANES + k]
                    va_t = modes[mb + M_VA * LANES + k]
                    qb_t = modes[mb + M_QB * LANES + k]
                    vb_t = modes[mb + M_VB * LANES + k]
                    modes[mb + M_QA * LANES + k] = consts[kb + K_A_A * LANES + k] * qa_t \
                        + consts[kb + K_A_B * LANES + k] * va_t + consts[kb + K_A_G * LANES + k] * fa
                    modes[mb + M_QB * LANES + k] = consts[kb + K_B_A * LANES + k] * qb_t \
                        + consts[kb + K_B_B * LANES + k] * vb_t + consts[kb + K_B_G * LANES + k] * fb
                    modes[mb + M_VA * LANES + k] = consts[kb + K_A_AP * LANES + k] * qa_t \
                        + consts[kb + K_A_BP * LANES + k] * va_t + consts[kb + K_A_GV * LANES + k] * fa
                    modes[mb + M_VB * LANES + k] = consts[kb + K_B_AP * LANES + k] * qb_t \
                        + consts[kb + K_B_BP * LANES + k] * vb_t + consts[kb + K_B_GV * LANES + k] * fb
            # 4. the puja, and the contact point's turn
            for k in range(nl):
                fr_p = lane[R_FR * LANES + k]
                zd0 = lane[R_ZD * LANES + k]
                lane[R_Z * LANES + k] = lane[R_ZHAT * LANES + k] - lane[R_HH2M * LANES + k] * fr_p
                lane[R_ZD * LANES + k] = zd0 + lane[R_H * LANES + k] * lane[R_INV_MP * LANES + k] * (
                    -lane[R_SIDE * LANES + k] * lane[R_FORCE * LANES + k] - fr_p)
                ct = lane[R_CC_C * LANES + k]
                st = lane[R_SC_C * LANES + k]
                cd = lane[R_CD * LANES + k]
                sd = lane[R_SD * LANES + k]
                lane[R_CC_C * LANES + k] = ct * cd - st * sd
                lane[R_SC_C * LANES + k] = st * cd + ct * sd
        # the sample's end: phasors back to unit length, listeners, energy, the hand
        for k in range(nl):
            ct_n, st_n = unit_phasor(lane[R_CC_C * LANES + k], lane[R_SC_C * LANES + k])
            lane[R_CC_C * LANES + k] = ct_n
            lane[R_SC_C * LANES + k] = st_n
            lane[R_E * LANES + k] = 0.0
            lane[R_YR0 * LANES + k] = 0.0
        for i in range(n):
            mb = i * N_MODE_FIELDS * LANES
            kb = i * N_MODE_CONSTS * LANES
            for k in range(nl):
                c_e, s_e = nearer_unit_phasor(modes[mb + M_CN * LANES + k], modes[mb + M_SN * LANES + k])
                modes[mb + M_CN * LANES + k] = c_e
                modes[mb + M_SN * LANES + k] = s_e
                qa_e = modes[mb + M_QA * LANES + k]
                va_e = modes[mb + M_VA * LANES + k]
                qb_e = modes[mb + M_QB * LANES + k]
                vb_e = modes[mb + M_VB * LANES + k]
                lane[R_E * LANES + k] += consts[kb + K_MASS_A * LANES + k] * va_e * va_e \
                    + consts[kb + K_MASS_B * LANES + k] * vb_e * vb_e \
                    + consts[kb + K_STIFF_A * LANES + k] * qa_e * qa_e + consts[kb + K_STIFF_B * LANES + k] * qb_e * qb_e
                lane[R_YR0 * LANES + k] += qa_e * c_e + qb_e * s_e
        for ch in range(n_ch):
            for k in range(nl):
                lane[R_ACC * LANES + k] = 0.0
            for i in range(n):
                mb = i * N_MODE_FIELDS * LANES
                lb = (i * n_ch + ch) * 2 * LANES
                for k in range(nl):
                    lane[R_ACC * LANES + k] += listen[lb + k] * modes[mb + M_VA * LANES + k] \
                        + listen[lb + LANES + k] * modes[mb + M_VB * LANES + k]
            ob = (j * n_ch + ch) * LANES
            for k in range(nl):
                out[ob + k] = lane[R_ACC * LANES + k]
        n_rest = 0.0
        for k in range(nl):
            e_m = 0.5 * lane[R_E * LANES + k]
            n_rest += 1.0 if (e_m > 0.0) & (e_m < E_REST_J) else 0.0
        if n_rest > 0.0:
            for k in range(nl):
                e_r = 0.5 * lane[R_E * LANES + k]
                if 0.0 < e_r < E_REST_J:
                    _modes_at_rest(modes, n, k)  # a ring decayed to nothing (layout.E_REST_J)
                    lane[R_E * LANES + k] = 0.0
        n_bad = 0.0
        for k in range(nl):
            side_h = lane[R_SIDE * LANES + k]
            gap = lane[R_HAND_GAP * LANES + k]
            yr = lane[R_YR0 * LANES + k]
            z = lane[R_Z * LANES + k]
            zd = lane[R_ZD * LANES + k]
            delta = side_h * (yr - z)
            held = (gap > 0.0) & (delta < -gap)
            z = yr + side_h * gap if held else z
            zd = 0.0 if held else zd
            delta = -gap if held else delta
            lane[R_Z * LANES + k] = z
            lane[R_ZD * LANES + k] = zd
            e_puja = 0.5 * lane[R_MASS * LANES + k] * zd * zd
            e_puja += 0.5 * lane[R_KC * LANES + k] * delta * delta if delta > 0.0 else 0.0
            e = 0.5 * lane[R_E * LANES + k] + e_puja
            lane[R_E * LANES + k] = e
            n_bad += 0.0 if e < lane[R_MAX_ENERGY * LANES + k] else 1.0
        if n_bad > 0.0 or any_dead:
            for k in range(nl):
                if lane[R_DEAD * LANES + k] != 0.0 or not (lane[R_E * LANES + k] < lane[R_MAX_ENERGY * LANES + k]):
                    # unstable or not finite: mute, and hold at rest for the rest of the block
                    _reset_lane(modes, lane, n, k)
                    lane[R_DEAD * LANES + k] = 1.0
                    status[k] = STATUS_RESET
                    any_dead = True
                    for ch in range(n_ch):
                        out[(j * n_ch + ch) * LANES + k] = 0.0

"""Numba block kernel: one bowl, one puja, a block of output samples.

The kernel is pure: it reads and writes plain float64 arrays (layout in
:mod:`singingbowl.layout`), allocates nothing, and holds no Python object, so
it compiles once (cached on disk) and can be called from any thread or from a
compiled audio callback. Rendering a run in one block or in many gives the
same samples bit for bit: everything a block needs is in ``state``.

Physics (Eqs. 1-16 of the seed paper; signs derived in ``docs/physics.md``)::

    m_n q_n'' + c_n q_n' + k_n q_n = f^R phi_R(theta_c) + f^T phi_T(theta_c)
    m Z''  = -s F_N - f^R                                  (s = +1 external)
    delta  = s (Y^R(theta_c) - Z)                           penetration, m
    f^R    = -s max(0, K_c delta + C_c d(delta)/dt)         on the bowl, N
    w      = v_T - dY^T(theta_c)/dt                         slip, m/s
    f^T    = mu(w) |f^R| sign(w)                            on the bowl, N

Two ways of holding the contact and friction forces over a sub-step ``h``:

explicit (``SCHEME_EXPLICIT``, the paper's reference)
    forces from the state at the start of the step. The contact force then
    acts half a step late, a negative damper of about ``K_c h / 2``.
implicit (``SCHEME_IMPLICIT``, the live setting)
    the end-of-step state is linear in the two forces (exact modal step with
    the force held), so the contact force is solved together with the step at
    the step's midpoint, ``K_c (delta_0 + delta_1)/2 + C_c (delta_1 - delta_0)/h``,
    and the friction force from the end-of-step slip. The contact spring is
    then exactly conservative over a step and the scheme is second order.

The modal forces are projected on the mode shapes at the contact angle that
the scheme evaluates the force at (start of the step for explicit, end for
implicit). The convective terms (Eq. 11) enter through the penetration rate and
the slip, which use the change of the rim displacement *at the moving contact*
(on) or at a fixed angle (off).

Code layout: every loop over the modes is written out in :func:`advance_bowl`
itself, and the physics between the loops is in helpers that take scalars
only. A helper that takes an array costs a reference-count increment and
decrement (atomic operations) per array per call even when inlined: about
40 ns per sub-step with three arrays.
"""

from __future__ import annotations

import math

from numba import njit

from .cache_guard import ensure_fresh_cache

ensure_fresh_cache()

from .friction import friction_force, solve_contact_friction  # noqa: E402
from .layout import (  # noqa: E402
    C_A,
    C_AP,
    C_B,
    C_BP,
    C_DAMP,
    C_G,
    C_GV,
    C_MASS,
    C_STIFF,
    D_CONTACT,
    D_DELTA,
    D_EKIN,
    D_EMODAL,
    D_EPUJA,
    D_FR,
    D_FT,
    D_PCD,
    D_PF,
    D_PMD,
    D_PML,
    D_PPUSH,
    D_SLIP,
    D_VR,
    D_VR_CONV,
    D_VT,
    D_VT_CONV,
    D_Z,
    E_REST_J,
    P_CC,
    P_CONVECTIVE,
    P_EPS,
    P_H,
    P_KC,
    P_KAPPA,
    P_INV_H,
    P_HAND_GAP,
    P_HH2M,
    P_MASS,
    P_MAX_ENERGY,
    P_MUD,
    P_MUS,
    P_MU_A,
    P_RADIUS,
    P_SCHEME,
    P_SIDE,
    P_SUBSTEPS,
    P_V0,
    STATUS_OK,
    STATUS_RESET,
    W_CD,
    W_INV_N,
    W_N,
    W_SD,
    ContactScalars,
    state_layout_jit,
)
from .rim import nearer_unit_phasor, reset_state, unit_phasor  # noqa: E402
from .numba_flags import FASTMATH  # noqa: E402


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _rotation(dtheta):
    """``(cos dtheta, sin dtheta)``; a Taylor series (error < 1e-20) for the
    small angles of a sub-step, the library otherwise."""
    if abs(dtheta) < 1e-2:
        x2 = dtheta * dtheta
        c = 1.0 - x2 * (0.5 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0)))
        s = dtheta * (1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0))))
        return c, s
    return math.cos(dtheta), math.sin(dtheta)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _contact_loss(fc, delta_spring, delta0, delta1, kc):
    """Energy lost in the contact over a step, J.

    While the contact pushes (``fc > 0``), the work of its damper part,
    ``(f_c - K_c delta_spring) (delta_1 - delta_0)``, where ``delta_spring`` is
    the penetration the scheme used for the spring force. While it is clamped
    at zero force with penetration left, the stored energy
    ``K_c max(delta, 0)^2 / 2`` that the released spring gives up does no work:
    it is lost too.
    """
    if fc > 0.0:
        return (fc - kc * delta_spring) * (delta1 - delta0)
    if delta0 > 0.0 or delta1 > 0.0:
        v0 = delta0 * delta0 if delta0 > 0.0 else 0.0
        v1 = delta1 * delta1 if delta1 > 0.0 else 0.0
        return 0.5 * kc * (v0 - v1)
    return 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _modal_step(state, coef, L, i, fa, fb):
    """One exact step of mode pair ``i`` with the modal forces ``fa, fb`` (N) held:
    updates ``q_A, v_A, q_B, v_B`` in ``state`` (offsets ``L``, a StateLayout)
    and returns them (m, m/s)."""
    qa = state[L.qa + i]
    va = state[L.va + i]
    qb = state[L.qb + i]
    vb = state[L.vb + i]
    qa1 = coef[0, C_A, i] * qa + coef[0, C_B, i] * va + coef[0, C_G, i] * fa
    qb1 = coef[1, C_A, i] * qb + coef[1, C_B, i] * vb + coef[1, C_G, i] * fb
    va1 = coef[0, C_AP, i] * qa + coef[0, C_BP, i] * va + coef[0, C_GV, i] * fa
    vb1 = coef[1, C_AP, i] * qb + coef[1, C_BP, i] * vb + coef[1, C_GV, i] * fb
    state[L.qa + i] = qa1
    state[L.va + i] = va1
    state[L.qb + i] = qb1
    state[L.vb + i] = vb1
    return qa1, va1, qb1, vb1


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _turn_and_step(state, coef, work, L, i, fr, ft, at_end, want_diag):
    """Mode pair ``i`` over one sub-step: turn its phasor by n Omega h, project the
    contact forces ``fr, ft`` (N) on its shapes at the end angle (``at_end``) or the
    start angle, and step it exactly. Returns the diagnostics' contributions
    ``(Y^R(theta_1), Y^T(theta_1), Y^R(theta_0), Y^T(theta_0), c v^2)`` of the new
    state (zeros without ``want_diag``)."""
    c0 = state[L.cos_n + i]
    s0 = state[L.sin_n + i]
    c1 = c0 * work[W_CD, i] - s0 * work[W_SD, i]
    s1 = s0 * work[W_CD, i] + c0 * work[W_SD, i]
    state[L.cos_n + i] = c1
    state[L.sin_n + i] = s1
    inv = work[W_INV_N, i]
    pc = c1 if at_end else c0
    ps = s1 if at_end else s0
    qa1, va1, qb1, vb1 = _modal_step(state, coef, L, i, fr * pc - ft * ps * inv, fr * ps + ft * pc * inv)
    if want_diag:
        return (qa1 * c1 + qb1 * s1, (qb1 * c1 - qa1 * s1) * inv, qa1 * c0 + qb1 * s0, (qb1 * c0 - qa1 * s0) * inv,
                coef[0, C_DAMP, i] * va1 * va1 + coef[1, C_DAMP, i] * vb1 * vb1)
    return 0.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _come_to_rest(state, n):
    """The bowl's modes exactly at rest (q = v = 0), its phasors and the puja as they are.
    Not inlined: it runs once in a ring's life, and kept out of the sample loop's code."""
    L = state_layout_jit(n)
    for i in range(n):
        state[L.qa + i] = 0.0
        state[L.va + i] = 0.0
        state[L.qb + i] = 0.0
        state[L.vb + i] = 0.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _free_puja_position(z0, zd0, force_n, pk):
    """The puja's position after a step under the player's push alone, m."""
    return z0 + pk.h * zd0 - pk.hh2m * pk.side * force_n


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _explicit_forces(yr0, yt0, yr0v, yt0v, yr0th, yt0th, z0, zd0, omega, v_t, pk):
    """Contact and friction forces from the state at the start of the step.

    Parameters are the rim displacement, velocity and angular slope at the
    contact (radial ``r``, tangential ``t``), the puja's ``Z, dZ/dt``, and the
    :class:`singingbowl.layout.ContactScalars` ``pk`` of :func:`advance_bowl`.

    Returns
    -------
    (f_R, f_T, w, f_c, delta_0)
        Forces on the bowl (N), slip (m/s), contact force magnitude (N),
        penetration (m).
    """
    side = pk.side
    conv = pk.conv
    delta0 = side * (yr0 - z0)
    fc = 0.0
    if delta0 > 0.0:
        fc = pk.kc * delta0 + pk.cc * side * (yr0v + conv * omega * yr0th - zd0)
        if fc < 0.0:
            fc = 0.0
    w = v_t - (yt0v + conv * omega * yt0th)
    ft = friction_force(w, fc, pk.mu_a, pk.mu_s, pk.mu_d, pk.inv_v0, pk.eps)
    return -side * fc, ft, w, fc, delta0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _implicit_forces(yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt, z0, zd0, force_n, v_t, pk):
    """Contact and friction forces solved together with the step.

    ``yr0, yt0``: rim displacement at the contact at the start; ``yr0p, yt0p``:
    the start state seen at the end angle; ``hyr1, hyt1``: the free (zero
    force) step at the end angle; ``srr, stt, srt``: compliances of the end
    rim displacement to the forces (m/N). The end-of-step state is affine in
    the forces, so the midpoint contact force and the end slip reduce to one
    scalar equation (:func:`singingbowl.friction.solve_contact_friction`).

    Returns
    -------
    (f_R, f_T, w, f_c, delta_0, zhat_1)
        Forces on the bowl (N), slip (m/s), contact force magnitude (N),
        start penetration (m) and the puja's free-step position (m).
    """
    side = pk.side
    inv_h = pk.inv_h
    hh2m = pk.hh2m
    kappa = pk.kappa
    zhat1 = _free_puja_position(z0, zd0, force_n, pk)
    delta0 = side * (yr0 - z0)
    if pk.conv != 0.0:
        delta0r = delta0
        yt0r = yt0
    else:
        delta0r = side * (yr0p - z0)
        yt0r = yt0p
    dhat1 = side * (hyr1 - zhat1)
    w_hat = v_t - (hyt1 - yt0r) * inv_h
    fc = 0.0
    ft = 0.0
    w = w_hat
    if delta0 + dhat1 > 0.0:
        # contact force at the midpoint, affine in f_c and f^T:
        #   f_c = p0 - kappa c_r f_c + kappa side srt f^T
        # slip at the end of the step, affine in f_c and f^T:
        #   w = w_hat + side srt f_c / h - stt f^T / h
        p0 = 0.5 * pk.kc * (delta0 + dhat1) + pk.cc * (dhat1 - delta0r) * inv_h
        gain = 1.0 / (1.0 + kappa * (srr + hh2m))
        alpha = p0 * gain
        beta = kappa * side * srt * gain
        a_w = w_hat + side * srt * alpha * inv_h
        b_w = (stt - side * srt * beta) * inv_h
        w, ft, fc = solve_contact_friction(a_w, b_w, alpha, beta, pk.mu_a, pk.mu_s, pk.mu_d, pk.inv_v0, pk.eps)
        if fc == 0.0:
            w = w_hat
    return -side * fc, ft, w, fc, delta0, zhat1


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
def advance_bowl(state, coef, orders, par, force, speed, lis_c, lis_s, out, diag, work):
    """Advance one bowl over ``force.shape[0]`` output samples.

    The shapes below are a contract that compiled code cannot check (Numba
    does not check bounds): callers from Python go through
    :func:`singingbowl.contracts.check_kernel_arrays` first.

    Parameters
    ----------
    state : np.ndarray [shape=(6N+4,)]
        Bowl and puja state (offsets in :class:`singingbowl.layout.StateLayout`); updated.
    coef : np.ndarray [shape=(2, N_COEF_ROWS, N)]
        Per family (A, B) the exact-step coefficients and m, c, k per mode.
    orders : np.ndarray [shape=(N,), dtype=int64]
        Circumferential orders n, ascending.
    par : np.ndarray [shape=(N_PARAMS,)]
        Scalar parameters (units in :mod:`singingbowl.layout`).
    force : np.ndarray [shape=(n_samples,)]
        Player's normal force F_N per output sample, N (>= 0).
    speed : np.ndarray [shape=(n_samples,)]
        Puja tangential speed v_T per output sample, m/s (signed).
    lis_c, lis_s : np.ndarray [shape=(channels, N)]
        Listener weights ``w_n cos(n alpha)`` and ``w_n sin(n alpha)``.
    out : np.ndarray [shape=(channels, n_samples)]
        Listener signals (weighted radial rim velocity), m/s; written.
    diag : np.ndarray [shape=(N_DIAG, n_samples)] or [shape=(N_DIAG, 0)]
        Diagnostics (rows in ``DIAG_NAMES``); written when it has columns.
    work : np.ndarray [shape=(N_WORK_ROWS, N)]
        Scratch space; rows ``W_INV_N`` and ``W_N`` must hold ``1/n`` and ``n``;
        rows ``W_CD``/``W_SD`` cache the per-mode rotation for the last speed.

    Returns
    -------
    int
        ``STATUS_OK``, or ``STATUS_RESET`` when the voice went unstable (an
        energy above ``par[P_MAX_ENERGY]`` or not finite): the state is then
        reset to rest and the rest of the block is silent.
    """
    n = orders.shape[0]
    n_samples = force.shape[0]
    n_ch = out.shape[0]
    want_diag = diag.shape[1] > 0
    L = state_layout_jit(n)
    iz = L.z
    izd = L.zdot
    iqa = L.qa
    ic = L.cos_n  # cos(n theta_c) per order, then sin(n theta_c)
    is_ = L.sin_n
    iva = L.va
    iqb = L.qb
    ivb = L.vb
    m_sub = int(par[P_SUBSTEPS])
    h = par[P_H]
    side = par[P_SIDE]
    kc = par[P_KC]
    mp = par[P_MASS]
    radius = par[P_RADIUS]
    conv = par[P_CONVECTIVE]
    implicit = par[P_SCHEME] != 0.0
    max_energy = par[P_MAX_ENERGY]
    hand_gap = par[P_HAND_GAP]
    inv_mp = 1.0 / mp
    hh2m = par[P_HH2M]
    split = False
    srr_c = 0.0
    stt_c = 0.0
    for i in range(n):
        split = split or coef[0, C_G, i] != coef[1, C_G, i]
        srr_c += coef[0, C_G, i]
        stt_c += coef[0, C_G, i] * work[W_INV_N, i] * work[W_INV_N, i]
    # scalars for the force helpers, by name: a tuple lives in registers, so
    # nothing is re-read from memory that the state stores might alias
    pk = ContactScalars(h=h, side=side, kc=kc, cc=par[P_CC], inv_mp=inv_mp, conv=conv, hh2m=hh2m,
                        inv_h=par[P_INV_H], kappa=par[P_KAPPA], mu_a=par[P_MU_A], mu_s=par[P_MUS],
                        mu_d=par[P_MUD], inv_v0=1.0 / par[P_V0], eps=par[P_EPS], split=split, srr_c=srr_c,
                        stt_c=stt_c)
    need_fixed = conv == 0.0 or want_diag
    status = STATUS_OK
    last_dtheta = math.nan
    for j in range(n_samples):
        if status != STATUS_OK:
            for ch in range(n_ch):
                out[ch, j] = 0.0
            if want_diag:
                for r in range(diag.shape[0]):
                    diag[r, j] = 0.0
            continue
        force_n = force[j]
        v_t = speed[j]
        omega = v_t / radius
        dtheta = omega * h
        cd, sd = _rotation(dtheta)
        ct = state[L.cos_c]
        st = state[L.sin_c]
        if dtheta != last_dtheta:
            # per-mode rotation cos/sin(n Omega h) by angle addition, only when
            # the speed changes (same values either way: blocks stay identical)
            last_dtheta = dtheta
            cdn, sdn = 1.0, 0.0
            idx = 0
            order = 0
            while idx < n:
                order += 1
                cdn, sdn = cdn * cd - sdn * sd, sdn * cd + cdn * sd
                if order == orders[idx]:
                    work[W_CD, idx] = cdn
                    work[W_SD, idx] = sdn
                    idx += 1
        pd0 = 0.0
        if want_diag:
            for i in range(n):
                va = state[iva + i]
                vb = state[ivb + i]
                pd0 += coef[0, C_DAMP, i] * va * va + coef[1, C_DAMP, i] * vb * vb
        sum_fr = 0.0
        sum_ft = 0.0
        sum_w = 0.0
        w_f = 0.0
        w_md = 0.0
        w_cd = 0.0
        w_push = 0.0
        w_ml = 0.0
        n_contact = 0
        for _ in range(m_sub):
            z0 = state[iz]
            zd0 = state[izd]
            yr0 = 0.0  # Y^R(theta_0, q_0)
            yt0 = 0.0
            yr0p = 0.0  # Y^R(theta_1, q_0)
            yt0p = 0.0
            # 1. the contact and friction forces of this sub-step (reads only,
            #    so that the loops can be vectorised)
            if implicit:
                hyr1 = 0.0  # Y^R(theta_1, free step)
                hyt1 = 0.0
                srr = 0.0  # compliances at theta_1, m/N
                stt = 0.0
                srt = 0.0
                for i in range(n):
                    qa = state[iqa + i]
                    va = state[iva + i]
                    qb = state[iqb + i]
                    vb = state[ivb + i]
                    c0 = state[ic + i]
                    s0 = state[is_ + i]
                    c1 = c0 * work[W_CD, i] - s0 * work[W_SD, i]
                    s1 = s0 * work[W_CD, i] + c0 * work[W_SD, i]
                    inv = work[W_INV_N, i]
                    hqa = coef[0, C_A, i] * qa + coef[0, C_B, i] * va
                    hqb = coef[1, C_A, i] * qb + coef[1, C_B, i] * vb
                    yr0 += qa * c0 + qb * s0
                    yt0 += (qb * c0 - qa * s0) * inv
                    hyr1 += hqa * c1 + hqb * s1
                    hyt1 += (hqb * c1 - hqa * s1) * inv
                    if need_fixed:
                        yr0p += qa * c1 + qb * s1
                        yt0p += (qb * c1 - qa * s1) * inv
                    if split:
                        ga = coef[0, C_G, i]
                        gb = coef[1, C_G, i]
                        srr += ga * c1 * c1 + gb * s1 * s1
                        stt += (ga * s1 * s1 + gb * c1 * c1) * inv * inv
                        srt += (gb - ga) * s1 * c1 * inv
                if not split:
                    # A and B alike: the compliances do not depend on the angle
                    srr = srr_c
                    stt = stt_c
                fr, ft, w, fc, delta0, zhat1 = _implicit_forces(
                    yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt, z0, zd0, force_n, v_t, pk)
            else:
                yr0v = 0.0
                yt0v = 0.0
                yr0th = 0.0
                yt0th = 0.0
                for i in range(n):
                    qa = state[iqa + i]
                    va = state[iva + i]
                    qb = state[iqb + i]
                    vb = state[ivb + i]
                    c0 = state[ic + i]
                    s0 = state[is_ + i]
                    inv = work[W_INV_N, i]
                    yr0 += qa * c0 + qb * s0
                    yt0 += (qb * c0 - qa * s0) * inv
                    yr0v += va * c0 + vb * s0
                    yt0v += (vb * c0 - va * s0) * inv
                    yr0th += (qb * c0 - qa * s0) * work[W_N, i]
                    yt0th -= qa * c0 + qb * s0
                fr, ft, w, fc, delta0 = _explicit_forces(yr0, yt0, yr0v, yt0v, yr0th, yt0th, z0, zd0,
                                                         omega, v_t, pk)
                zhat1 = _free_puja_position(z0, zd0, force_n, pk)
            # 2. one exact modal step with the forces held, projected on the mode
            #    shapes where the scheme evaluates them (end angle for implicit,
            #    start angle for explicit); the phasors turn. Two loops that differ
            #    only in the literal `implicit` handed to the inlined helper, so
            #    that the projection is chosen at compile time (a select inside
            #    one loop costs 7 % of the explicit step).
            yr1 = 0.0  # Y^R(theta_1, q_1)
            yt1 = 0.0
            yr1p = 0.0  # Y^R(theta_0, q_1)
            yt1p = 0.0
            pd1 = 0.0
            if implicit:
                for i in range(n):
                    d = _turn_and_step(state, coef, work, L, i, fr, ft, True, want_diag)
                    yr1 += d[0]
                    yt1 += d[1]
                    yr1p += d[2]
                    yt1p += d[3]
                    pd1 += d[4]
            else:
                for i in range(n):
                    d = _turn_and_step(state, coef, work, L, i, fr, ft, False, want_diag)
                    yr1 += d[0]
                    yt1 += d[1]
                    yr1p += d[2]
                    yt1p += d[3]
                    pd1 += d[4]
            # 3. the puja: the player's push and the contact force
            z1 = zhat1 - hh2m * fr
            state[iz] = z1
            state[izd] = zd0 + h * inv_mp * (-side * force_n - fr)
            if want_diag:
                delta1 = side * (yr1 - z1)
                if implicit:
                    w_f += ft * (yt1 - yt0p)
                    w_ml += -fr * (yr0p - yr0)
                    w_cd += _contact_loss(fc, 0.5 * (delta0 + delta1), delta0, delta1, kc)
                else:
                    w_f += ft * (yt1p - yt0)
                    w_ml += -fr * (yr1 - yr1p)
                    w_cd += _contact_loss(fc, delta0, delta0, delta1, kc)
                sum_fr += fr
                sum_ft += ft
                sum_w += w
                w_push += -side * force_n * (z1 - z0)
                w_md += 0.5 * h * (pd0 + pd1)
                pd0 = pd1
                if fr != 0.0:
                    n_contact += 1
            ct, st = ct * cd - st * sd, st * cd + ct * sd
        state[L.cos_c], state[L.sin_c] = unit_phasor(ct, st)
        for i in range(n):
            state[ic + i], state[is_ + i] = nearer_unit_phasor(state[ic + i], state[is_ + i])
        # sample-end quantities, in one pass over the modes: the listeners,
        # then the modal energy (rim.modal_energy), the rim displacement at
        # the contact (rim.rim_displacement) and the diagnostics' velocities
        # together (separate passes cost 3-5 % of the live step)
        for ch in range(n_ch):
            acc = 0.0
            for i in range(n):
                acc += lis_c[ch, i] * state[iva + i] + lis_s[ch, i] * state[ivb + i]
            out[ch, j] = acc
        e_modal = 0.0
        e_kin = 0.0
        yr = 0.0
        vr = 0.0
        vt = 0.0
        vr_th = 0.0
        vt_th = 0.0
        for i in range(n):
            qa = state[iqa + i]
            va = state[iva + i]
            qb = state[iqb + i]
            vb = state[ivb + i]
            kin = coef[0, C_MASS, i] * va * va + coef[1, C_MASS, i] * vb * vb
            e_kin += kin
            e_modal += kin + coef[0, C_STIFF, i] * qa * qa + coef[1, C_STIFF, i] * qb * qb
            c = state[ic + i]
            s = state[is_ + i]
            yr += qa * c + qb * s
            if want_diag:
                inv = work[W_INV_N, i]
                vr += va * c + vb * s
                vt += (vb * c - va * s) * inv
                vr_th += (qb * c - qa * s) * work[W_N, i]
                vt_th -= qa * c + qb * s
        e_modal *= 0.5
        if 0.0 < e_modal < E_REST_J:
            _come_to_rest(state, n)  # a ring decayed to nothing (layout.E_REST_J)
            e_modal = 0.0
            e_kin = 0.0
        z = state[iz]
        zd = state[izd]
        delta = side * (yr - z)
        if hand_gap > 0.0 and delta < -hand_gap:
            # the hand holding the puja stops it this far off the rim: a free puja
            # flung off a loud rim under a light push would drift away for good and
            # come back from afar at speed (energy leaves with it: not in the balance)
            z = yr + side * hand_gap
            zd = 0.0
            state[iz] = z
            state[izd] = zd
            delta = -hand_gap
        e_puja = 0.5 * mp * zd * zd
        if delta > 0.0:
            e_puja += 0.5 * kc * delta * delta
        if not (e_modal + e_puja < max_energy):
            # unstable or not finite: mute, and reset to rest at contact angle 0
            reset_state(state, n)
            status = STATUS_RESET
            for ch in range(n_ch):
                out[ch, j] = 0.0
            if want_diag:
                for r in range(diag.shape[0]):
                    diag[r, j] = 0.0
            continue
        if want_diag:
            inv_t = 1.0 / (m_sub * h)
            diag[D_VR, j] = vr + conv * omega * vr_th
            diag[D_VT, j] = vt + conv * omega * vt_th
            diag[D_VR_CONV, j] = omega * vr_th
            diag[D_VT_CONV, j] = omega * vt_th
            diag[D_FR, j] = sum_fr / m_sub
            diag[D_FT, j] = sum_ft / m_sub
            diag[D_PF, j] = w_f * inv_t
            diag[D_PMD, j] = w_md * inv_t
            diag[D_PCD, j] = w_cd * inv_t
            diag[D_PPUSH, j] = w_push * inv_t
            diag[D_PML, j] = w_ml * inv_t
            diag[D_EMODAL, j] = e_modal
            diag[D_EPUJA, j] = e_puja
            diag[D_Z, j] = z
            diag[D_DELTA, j] = delta
            diag[D_SLIP, j] = sum_w / m_sub
            diag[D_CONTACT, j] = n_contact / m_sub
            diag[D_EKIN, j] = 0.5 * e_kin
    return status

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

Code layout: every equation is a helper of :mod:`singingbowl.substep` (and
:mod:`singingbowl.friction`) that takes and returns scalars, the same helpers
that the lanes (:mod:`singingbowl.lanes`) call, one equation a line; each step
of a sample (the sums over the modes, the force solve, the modal step, the
energy balance, the sample's end) is an inlined helper below, and
:func:`advance_bowl` is the loop over them. It is compiled without Numba's
reference counts (``_nrt=False``: it allocates nothing): each inlined helper
that takes an array would otherwise count it in and out around its loop, an
atomic add a helper a sub-step (7 % of the explicit step, measured).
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
from .substep import (  # noqa: E402
    compliance_rr,
    compliance_rt,
    compliance_tt,
    exact_row,
    explicit_contact,
    free_puja_position,
    free_step,
    hand_hold,
    implicit_contact,
    kinetic2,
    modal_forces,
    puja_energy,
    puja_position,
    puja_velocity,
    rim_radial,
    rim_slope,
    rim_tangential,
    rotation,
    turned,
    with_strain2,
)
from .numba_flags import FASTMATH  # noqa: E402


def _inline(fn):
    return njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")(fn)


@_inline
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


@_inline
def alike_compliances(coef, work, n):
    """``(split, srr_c, stt_c)`` of a bowl: 1.0 when its families A and B differ (the
    compliances then depend on the angle), else 0.0, and the compliances of a bowl whose
    families are alike, m/N (``work`` row ``W_INV_N`` holds 1/n)."""
    split = False
    srr_c = 0.0
    stt_c = 0.0
    for i in range(n):
        split = split or coef[0, C_G, i] != coef[1, C_G, i]
        srr_c += coef[0, C_G, i]
        stt_c += coef[0, C_G, i] * work[W_INV_N, i] * work[W_INV_N, i]
    split_f = 1.0 if split else 0.0
    return split_f, srr_c, stt_c


@_inline
def contact_scalars(par, split, srr_c, stt_c):
    """The :class:`singingbowl.layout.ContactScalars` of a bowl: its parameters ``par``
    (rows ``P_*``) and :func:`alike_compliances`. The lanes' first rows hold the same values
    (:func:`singingbowl.lanes.gather_lanes`)."""
    return ContactScalars(h=par[P_H], side=par[P_SIDE], kc=par[P_KC], cc=par[P_CC], inv_mp=1.0 / par[P_MASS],
                          conv=par[P_CONVECTIVE], hh2m=par[P_HH2M], inv_h=par[P_INV_H], kappa=par[P_KAPPA],
                          mu_a=par[P_MU_A], mu_s=par[P_MUS], mu_d=par[P_MUD], inv_v0=1.0 / par[P_V0],
                          eps=par[P_EPS], split=split, srr_c=srr_c, stt_c=stt_c)


@_inline
def _silence(out, diag, j, want_diag):
    """Column ``j`` of the output (and of the diagnostics) silent."""
    for ch in range(out.shape[0]):
        out[ch, j] = 0.0
    if want_diag:
        for r in range(diag.shape[0]):
            diag[r, j] = 0.0


# --- the steps of a sample, in their order ------------------------------------------------------------------

@_inline
def _mode_turns(work, orders, n, cd, sd):
    """Each pair's turn per sub-step ``cos/sin(n Omega h)`` into ``work`` rows ``W_CD``/``W_SD``, by angle
    addition from the sub-step's turn ``(cd, sd)`` order by order (the same values whenever the
    speed returns: blocks stay identical)."""
    cdn, sdn = 1.0, 0.0
    idx = 0
    order = 0
    while idx < n:
        order += 1
        cdn, sdn = turned(cdn, sdn, cd, sd)
        if order == orders[idx]:
            work[W_CD, idx] = cdn
            work[W_SD, idx] = sdn
            idx += 1


@_inline
def _damping_power2(state, coef, L, n):
    """Twice the power the modes' dampers take, ``sum c v^2`` (W)."""
    pd = 0.0
    for i in range(n):
        va = state[L.va + i]
        vb = state[L.vb + i]
        pd += coef[0, C_DAMP, i] * va * va + coef[1, C_DAMP, i] * vb * vb
    return pd


@_inline
def _implicit_sums(state, coef, work, L, n, need_fixed, split):
    """The implicit step's sums over the modes (read only, so that they vectorise):
    ``(Y^R, Y^T)`` at the start, the start state at the end angle (``need_fixed``: without the
    convective terms or with diagnostics), the free step at the end angle, and the compliances
    at the end angle (``split``: families A and B differ), m and m/N.

    Returns
    -------
    (yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt)
    """
    yr0 = 0.0  # Y^R(theta_0, q_0)
    yt0 = 0.0
    yr0p = 0.0  # Y^R(theta_1, q_0)
    yt0p = 0.0
    hyr1 = 0.0  # Y^R(theta_1, free step)
    hyt1 = 0.0
    srr = 0.0  # compliances at theta_1, m/N
    stt = 0.0
    srt = 0.0
    for i in range(n):
        qa = state[L.qa + i]
        va = state[L.va + i]
        qb = state[L.qb + i]
        vb = state[L.vb + i]
        c0 = state[L.cos_n + i]
        s0 = state[L.sin_n + i]
        c1, s1 = turned(c0, s0, work[W_CD, i], work[W_SD, i])
        inv = work[W_INV_N, i]
        hqa = free_step(qa, va, coef[0, C_A, i], coef[0, C_B, i])
        hqb = free_step(qb, vb, coef[1, C_A, i], coef[1, C_B, i])
        yr0 += rim_radial(qa, qb, c0, s0)
        yt0 += rim_tangential(qa, qb, c0, s0, inv)
        hyr1 += rim_radial(hqa, hqb, c1, s1)
        hyt1 += rim_tangential(hqa, hqb, c1, s1, inv)
        if need_fixed:
            yr0p += rim_radial(qa, qb, c1, s1)
            yt0p += rim_tangential(qa, qb, c1, s1, inv)
        if split:
            ga = coef[0, C_G, i]
            gb = coef[1, C_G, i]
            srr += compliance_rr(ga, gb, c1, s1)
            stt += compliance_tt(ga, gb, c1, s1, inv)
            srt += compliance_rt(ga, gb, c1, s1, inv)
    return yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt


@_inline
def _explicit_sums(state, work, L, n):
    """The explicit step's sums over the modes at the start (read only): the rim's displacement,
    velocity and slope at the contact, radial and tangential (m, m/s, m/rad).

    Returns
    -------
    (yr0, yt0, yr0v, yt0v, yr0th, yt0th)
    """
    yr0 = 0.0
    yt0 = 0.0
    yr0v = 0.0
    yt0v = 0.0
    yr0th = 0.0
    yt0th = 0.0
    for i in range(n):
        qa = state[L.qa + i]
        va = state[L.va + i]
        qb = state[L.qb + i]
        vb = state[L.vb + i]
        c0 = state[L.cos_n + i]
        s0 = state[L.sin_n + i]
        inv = work[W_INV_N, i]
        yr0 += rim_radial(qa, qb, c0, s0)
        yt0 += rim_tangential(qa, qb, c0, s0, inv)
        yr0v += rim_radial(va, vb, c0, s0)
        yt0v += rim_tangential(va, vb, c0, s0, inv)
        yr0th += rim_slope(qa, qb, c0, s0, work[W_N, i])
        yt0th -= rim_radial(qa, qb, c0, s0)  # dY^T/dtheta = -Y^R
    return yr0, yt0, yr0v, yt0v, yr0th, yt0th


@_inline
def _implicit_forces(yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt, z0, zd0, force_n, v_t, pk):
    """Contact and friction forces solved together with the step
    (:func:`singingbowl.substep.implicit_contact`, then the friction law).

    Returns
    -------
    (f_R, f_T, w, f_c, delta_0, zhat_1)
        Forces on the bowl (N), slip (m/s), contact force magnitude (N),
        start penetration (m) and the puja's free-step position (m).
    """
    zhat1, delta0, touches, alpha, beta, a_w, b_w, w_hat = implicit_contact(
        pk.side, pk.inv_h, pk.hh2m, pk.kappa, z0, pk.h, zd0, force_n, yr0, pk.conv, yr0p, yt0, yt0p, hyr1, v_t, hyt1,
        pk.split, srr, stt, srt, pk.srr_c, pk.stt_c, pk.kc, pk.cc)
    fc = 0.0
    ft = 0.0
    w = w_hat
    if touches:
        w, ft, fc = solve_contact_friction(a_w, b_w, alpha, beta, pk.mu_a, pk.mu_s, pk.mu_d, pk.inv_v0, pk.eps)
        if fc == 0.0:
            w = w_hat
    return -pk.side * fc, ft, w, fc, delta0, zhat1


@_inline
def _explicit_forces(yr0, yr0v, yr0th, yt0v, yt0th, z0, zd0, omega, v_t, pk):
    """Contact and friction forces from the state at the start of the step
    (:func:`singingbowl.substep.explicit_contact`, then the friction law).

    Returns
    -------
    (f_R, f_T, w, f_c, delta_0)
        Forces on the bowl (N), slip (m/s), contact force magnitude (N), penetration (m).
    """
    fc, delta0, w = explicit_contact(yr0, yr0v, yr0th, yt0v, yt0th, z0, zd0, omega, v_t, pk.side, pk.kc, pk.cc,
                                     pk.conv)
    ft = friction_force(w, fc, pk.mu_a, pk.mu_s, pk.mu_d, pk.inv_v0, pk.eps)
    return -pk.side * fc, ft, w, fc, delta0


@_inline
def _turn_and_step(state, coef, work, L, i, fr, ft, at_end, want_diag):
    """Mode pair ``i`` over one sub-step: turn its phasor by n Omega h, project the
    contact forces ``fr, ft`` (N) on its shapes at the end angle (``at_end``) or the
    start angle, and step it exactly. Returns the diagnostics' contributions
    ``(Y^R(theta_1), Y^T(theta_1), Y^R(theta_0), Y^T(theta_0), c v^2)`` of the new
    state (zeros without ``want_diag``)."""
    c0 = state[L.cos_n + i]
    s0 = state[L.sin_n + i]
    c1, s1 = turned(c0, s0, work[W_CD, i], work[W_SD, i])
    state[L.cos_n + i] = c1
    state[L.sin_n + i] = s1
    inv = work[W_INV_N, i]
    fa, fb = modal_forces(fr, ft, c1 if at_end else c0, s1 if at_end else s0, inv)
    qa = state[L.qa + i]
    va = state[L.va + i]
    qb = state[L.qb + i]
    vb = state[L.vb + i]
    qa1 = exact_row(qa, va, fa, coef[0, C_A, i], coef[0, C_B, i], coef[0, C_G, i])
    qb1 = exact_row(qb, vb, fb, coef[1, C_A, i], coef[1, C_B, i], coef[1, C_G, i])
    va1 = exact_row(qa, va, fa, coef[0, C_AP, i], coef[0, C_BP, i], coef[0, C_GV, i])
    vb1 = exact_row(qb, vb, fb, coef[1, C_AP, i], coef[1, C_BP, i], coef[1, C_GV, i])
    state[L.qa + i] = qa1
    state[L.va + i] = va1
    state[L.qb + i] = qb1
    state[L.vb + i] = vb1
    if want_diag:
        return (rim_radial(qa1, qb1, c1, s1), rim_tangential(qa1, qb1, c1, s1, inv), rim_radial(qa1, qb1, c0, s0),
                rim_tangential(qa1, qb1, c0, s0, inv), coef[0, C_DAMP, i] * va1 * va1 + coef[1, C_DAMP, i] * vb1 * vb1)
    return 0.0, 0.0, 0.0, 0.0, 0.0


@_inline
def _step_modes(state, coef, work, L, n, fr, ft, at_end, want_diag):
    """Every pair over one exact modal step with the forces ``fr, ft`` (N) held, projected on the
    mode shapes at the end angle (``at_end``, implicit) or the start angle (explicit); the phasors
    turn. ``at_end`` is a literal at each call, so that the projection is chosen at compile time
    (a select inside the loop costs 7 % of the explicit step). Returns the sums of
    :func:`_turn_and_step`'s diagnostics ``(yr1, yt1, yr1p, yt1p, pd1)``."""
    yr1 = 0.0  # Y^R(theta_1, q_1)
    yt1 = 0.0
    yr1p = 0.0  # Y^R(theta_0, q_1)
    yt1p = 0.0
    pd1 = 0.0
    for i in range(n):
        d = _turn_and_step(state, coef, work, L, i, fr, ft, at_end, want_diag)
        yr1 += d[0]
        yt1 += d[1]
        yr1p += d[2]
        yt1p += d[3]
        pd1 += d[4]
    return yr1, yt1, yr1p, yt1p, pd1


#: the energy balance of a sample, summed over its sub-steps: sum f^R, sum f^T, sum w (N, N, m/s), the
#: work of friction, of the modal dampers, of the contact's damper, of the push, of the moving load (J),
#: and the sub-steps in contact
_NO_BALANCE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@_inline
def _balance(bal, implicit, fr, ft, w, fc, delta0, force_n, z0, z1, yr0, yt0, yr0p, yt0p, yr1, yt1, yr1p, yt1p,
             pd0, pd1, side, kc, h):
    """``bal`` (:data:`_NO_BALANCE`'s rows) with one sub-step's terms added: the forces, the slip,
    and the work each force did over the step in the scheme's own terms (implicit: the contact
    spring at the step's midpoint, the forces at the end angle; explicit: at the start)."""
    sum_fr, sum_ft, sum_w, w_f, w_md, w_cd, w_push, w_ml, n_contact = bal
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
    if fr != 0.0:
        n_contact += 1.0
    return sum_fr, sum_ft, sum_w, w_f, w_md, w_cd, w_push, w_ml, n_contact


@_inline
def _renormalise(state, L, n, ct, st):
    """The contact phasor ``(ct, st)`` and every pair's phasor back to unit length."""
    state[L.cos_c], state[L.sin_c] = unit_phasor(ct, st)
    for i in range(n):
        state[L.cos_n + i], state[L.sin_n + i] = nearer_unit_phasor(state[L.cos_n + i], state[L.sin_n + i])


@_inline
def _listen(state, lis_c, lis_s, L, n, out, j):
    """The listeners' signals (m/s) into column ``j`` of ``out``."""
    for ch in range(out.shape[0]):
        acc = 0.0
        for i in range(n):
            acc += lis_c[ch, i] * state[L.va + i] + lis_s[ch, i] * state[L.vb + i]
        out[ch, j] = acc


@_inline
def _sample_end_sums(state, coef, work, L, n, want_diag):
    """The sample's end in one pass over the modes (separate passes cost 3-5 % of the live step):
    twice the modal energy and twice the kinetic part (J), the rim's displacement at the contact
    (m), and with ``want_diag`` its velocities and slopes there (m/s, m/rad).

    Returns
    -------
    (e_modal2, e_kin2, yr, vr, vt, vr_th, vt_th)
    """
    e_modal = 0.0
    e_kin = 0.0
    yr = 0.0
    vr = 0.0
    vt = 0.0
    vr_th = 0.0
    vt_th = 0.0
    for i in range(n):
        qa = state[L.qa + i]
        va = state[L.va + i]
        qb = state[L.qb + i]
        vb = state[L.vb + i]
        kin = kinetic2(va, vb, coef[0, C_MASS, i], coef[1, C_MASS, i])
        e_kin += kin
        e_modal += with_strain2(kin, qa, qb, coef[0, C_STIFF, i], coef[1, C_STIFF, i])
        c = state[L.cos_n + i]
        s = state[L.sin_n + i]
        yr += rim_radial(qa, qb, c, s)
        if want_diag:
            inv = work[W_INV_N, i]
            vr += rim_radial(va, vb, c, s)
            vt += rim_tangential(va, vb, c, s, inv)
            vr_th += rim_slope(qa, qb, c, s, work[W_N, i])
            vt_th -= rim_radial(qa, qb, c, s)
    return e_modal, e_kin, yr, vr, vt, vr_th, vt_th


@_inline
def _write_diag(diag, j, bal, m_sub, h, conv, omega, vr, vt, vr_th, vt_th, e_modal, e_kin2, e_puja, z, delta):
    """Column ``j`` of the diagnostics (rows ``D_*``): the rim's velocities at the contact, the
    sample's mean forces and slip, the powers of its energy balance ``bal`` (W), the energies."""
    sum_fr, sum_ft, sum_w, w_f, w_md, w_cd, w_push, w_ml, n_contact = bal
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
    diag[D_EKIN, j] = 0.5 * e_kin2


#: without Numba's reference counts (its option ``_nrt``, one of its CPU target's options): the
#: steps are inlined helpers that take the arrays (the module's docstring)
@njit(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True, _nrt=False)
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
    want_diag = diag.shape[1] > 0
    L = state_layout_jit(n)
    m_sub = int(par[P_SUBSTEPS])
    # read once: a load inside the loop could alias the stores (and arcp turns v_t / radius
    # into a product only for a value held in a register)
    h = par[P_H]
    side = par[P_SIDE]
    kc = par[P_KC]
    mp = par[P_MASS]
    radius = par[P_RADIUS]
    implicit = par[P_SCHEME] != 0.0
    max_energy = par[P_MAX_ENERGY]
    hand_gap = par[P_HAND_GAP]
    # scalars for the force helpers, by name: a tuple lives in registers, so
    # nothing is re-read from memory that the state stores might alias
    split_f, srr_c, stt_c = alike_compliances(coef, work, n)
    pk = contact_scalars(par, split_f, srr_c, stt_c)
    split = split_f != 0.0
    need_fixed = pk.conv == 0.0 or want_diag
    status = STATUS_OK
    last_dtheta = math.nan
    for j in range(n_samples):
        if status != STATUS_OK:
            _silence(out, diag, j, want_diag)
            continue
        # 0. the sample's push and speed, the turn per sub-step, each pair's when the speed changed
        force_n = force[j]
        v_t = speed[j]
        omega = v_t / radius
        dtheta = omega * h
        cd, sd = rotation(dtheta)
        ct = state[L.cos_c]
        st = state[L.sin_c]
        if dtheta != last_dtheta:
            last_dtheta = dtheta
            _mode_turns(work, orders, n, cd, sd)
        pd0 = _damping_power2(state, coef, L, n) if want_diag else 0.0
        bal = _NO_BALANCE
        for _ in range(m_sub):
            z0 = state[L.z]
            zd0 = state[L.zdot]
            # 1. the contact and friction forces of this sub-step
            if implicit:
                yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt = _implicit_sums(state, coef, work, L, n,
                                                                                 need_fixed, split)
                fr, ft, w, fc, delta0, zhat1 = _implicit_forces(
                    yr0, yt0, yr0p, yt0p, hyr1, hyt1, srr, stt, srt, z0, zd0, force_n, v_t, pk)
            else:
                yr0, yt0, yr0v, yt0v, yr0th, yt0th = _explicit_sums(state, work, L, n)
                yr0p = 0.0
                yt0p = 0.0
                fr, ft, w, fc, delta0 = _explicit_forces(yr0, yr0v, yr0th, yt0v, yt0th, z0, zd0, omega, v_t, pk)
                zhat1 = free_puja_position(z0, zd0, force_n, side, h, pk.hh2m)
            # 2. one exact modal step with the forces held (two calls with a literal: the projection
            #    chosen at compile time)
            if implicit:
                yr1, yt1, yr1p, yt1p, pd1 = _step_modes(state, coef, work, L, n, fr, ft, True, want_diag)
            else:
                yr1, yt1, yr1p, yt1p, pd1 = _step_modes(state, coef, work, L, n, fr, ft, False, want_diag)
            # 3. the puja: the player's push and the contact force
            z1 = puja_position(zhat1, pk.hh2m, fr)
            state[L.z] = z1
            state[L.zdot] = puja_velocity(zd0, h, pk.inv_mp, side, force_n, fr)
            if want_diag:
                bal = _balance(bal, implicit, fr, ft, w, fc, delta0, force_n, z0, z1, yr0, yt0, yr0p, yt0p, yr1, yt1,
                               yr1p, yt1p, pd0, pd1, side, kc, h)
                pd0 = pd1
            # 4. the contact point turns, each component taken on its own (unpacking the pair
            #    carried round the loop rounds the phasor differently from the lanes)
            ct, st = turned(ct, st, cd, sd)[0], turned(ct, st, cd, sd)[1]
        # 5. the sample's end: the phasors back to unit length, the listeners, the energies
        _renormalise(state, L, n, ct, st)
        _listen(state, lis_c, lis_s, L, n, out, j)
        e_modal2, e_kin2, yr, vr, vt, vr_th, vt_th = _sample_end_sums(state, coef, work, L, n, want_diag)
        e_modal = 0.5 * e_modal2
        if 0.0 < e_modal < E_REST_J:
            _come_to_rest(state, n)  # a ring decayed to nothing (layout.E_REST_J)
            e_modal = 0.0
            e_kin2 = 0.0
        # 6. the hand holding the puja stops it this far off the rim: a free puja flung off a
        #    loud rim under a light push would drift away for good and come back from afar at
        #    speed (energy leaves with it: not in the balance)
        z, zd, delta = hand_hold(yr, state[L.z], state[L.zdot], side, hand_gap)
        state[L.z] = z
        state[L.zdot] = zd
        # 7. the energy against the limit: unstable or not finite, mute and reset to rest at
        #    contact angle 0
        e_puja = puja_energy(mp, kc, zd, delta)
        if not (e_modal + e_puja < max_energy):
            reset_state(state, n)
            status = STATUS_RESET
            _silence(out, diag, j, want_diag)
            continue
        if want_diag:
            _write_diag(diag, j, bal, m_sub, h, pk.conv, omega, vr, vt, vr_th, vt_th, e_modal, e_kin2, e_puja, z,
                        delta)
    return status

"""The equations of one sub-step, each written once.

The scalar kernel (:func:`singingbowl.kernel.advance_bowl`, one bowl) and the
lanes (:func:`singingbowl.lanes.advance_lanes`, eight bowls side by side) are two
loops over the same equations: both call these helpers, which take and return
scalars only (no array, so that inlined into the lanes' loops over the bowls they
vectorise, and so that inlined into the scalar kernel they cost no reference
count). Every helper is inlined by Numba, so the arithmetic is the same in both
loops, operation for operation (``tests/test_lanes.py``, and
``tools/fingerprint.py`` for a change to them).

Symbols follow the seed paper (Eqs. 1-16; signs in ``docs/physics.md``): per mode
pair the displacements ``q_A, q_B`` (m) and velocities ``v_A, v_B`` (m/s), the
phasor ``(c, s) = (cos n theta, sin n theta)`` and ``inv = 1/n``; the radial
and tangential rim displacements at the contact ``Y^R, Y^T`` (m); the puja's
``Z, dZ/dt`` (m, m/s); the forces on the bowl ``f^R, f^T`` (N). ``side`` is +1
for a rub outside the rim, -1 inside.

The helpers never branch on a value where a select does (``a if c else b``
with both sides computed), so that a loop of them if-converts; NaN goes where
the scalar kernel has always sent it (a comparison with NaN is false).
"""

from __future__ import annotations

import math

from numba import njit

from .numba_flags import FASTMATH

#: below this turn per sub-step (rad) the rotation comes from its series (error < 1e-20)
SERIES_TURN = 1e-2


def _inline(fn):
    return njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")(fn)


# --- rotations ----------------------------------------------------------------

@_inline
def rotation_series(dtheta):
    """``(cos dtheta, sin dtheta)`` by their Taylor series: exact to 1e-20 below
    :data:`SERIES_TURN` rad, no call and no branch."""
    x2 = dtheta * dtheta
    c = 1.0 - x2 * (0.5 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0)))
    s = dtheta * (1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0))))
    return c, s


@_inline
def rotation(dtheta):
    """``(cos dtheta, sin dtheta)``: the series for a sub-step's small turn, the library otherwise."""
    if abs(dtheta) < SERIES_TURN:
        return rotation_series(dtheta)
    return math.cos(dtheta), math.sin(dtheta)


@_inline
def turned(c, s, cd, sd):
    """The phasor ``(c, s)`` turned by ``(cd, sd)`` (a complex product)."""
    return c * cd - s * sd, s * cd + c * sd


# --- the rim at the contact -----------------------------------------------------

@_inline
def rim_radial(qa, qb, c, s):
    """One pair's share of the radial rim displacement ``Y^R = q_A cos n theta + q_B sin n theta``
    at the angle of ``(c, s)``, m (of the velocities: m/s)."""
    return qa * c + qb * s


@_inline
def rim_tangential(qa, qb, c, s, inv):
    """One pair's share of the tangential rim displacement ``Y^T = (q_B cos - q_A sin) / n`` at
    the angle of ``(c, s)`` (``inv = 1/n``), m (of the velocities: m/s)."""
    return (qb * c - qa * s) * inv


@_inline
def rim_slope(qa, qb, c, s, n):
    """One pair's share of ``dY^R/dtheta`` at the angle of ``(c, s)`` (m/rad). Its
    ``dY^T/dtheta`` is ``-Y^R`` (:func:`rim_radial`): callers subtract that."""
    return (qb * c - qa * s) * n


# The end rim displacement's compliances to the forces (m/N), one pair's share: ``g`` is each
# family's displacement per N of force held over the step (the exact step's ``C_G`` row).

@_inline
def compliance_rr(ga, gb, c, s):
    """``S_RR``: radial displacement per N of radial force."""
    return ga * c * c + gb * s * s


@_inline
def compliance_tt(ga, gb, c, s, inv):
    """``S_TT``: tangential displacement per N of tangential force."""
    return (ga * s * s + gb * c * c) * inv * inv


@_inline
def compliance_rt(ga, gb, c, s, inv):
    """``S_RT``: radial displacement per N of tangential force (and the converse); 0 for a
    bowl whose families are alike."""
    return (gb - ga) * s * c * inv


# --- the modes ------------------------------------------------------------------

@_inline
def free_step(q, v, a, b):
    """A mode's displacement after the exact step with no force, m."""
    return a * q + b * v


@_inline
def exact_row(q, v, f, a, b, g):
    """One row of a mode's exact step with the modal force ``f`` (N) held: ``a q + b v + g f``,
    with ``(a, b, g)`` the rows ``C_A, C_B, C_G`` (the displacement after the step, m) or
    ``C_AP, C_BP, C_GV`` (the velocity, m/s) of :mod:`singingbowl.layout`."""
    return a * q + b * v + g * f


@_inline
def modal_forces(fr, ft, c, s, inv):
    """The contact forces ``f^R, f^T`` (N) projected on pair ``n``'s shapes at the
    angle of ``(c, s)``: the modal forces ``(f_A, f_B)``, N."""
    return fr * c - ft * s * inv, fr * s + ft * c * inv


@_inline
def kinetic2(va, vb, ma, mb):
    """Twice one pair's kinetic energy, J (masses kg)."""
    return ma * va * va + mb * vb * vb


@_inline
def with_strain2(kin2, qa, qb, ka, kb):
    """Twice one pair's energy from twice its kinetic energy ``kin2`` (J) and its
    displacements (stiffnesses N/m)."""
    return kin2 + ka * qa * qa + kb * qb * qb


# --- the puja and the contact ------------------------------------------------------

@_inline
def free_puja_position(z0, zd0, force_n, side, h, hh2m):
    """The puja's position after a step under the player's push ``force_n`` (N) alone, m
    (``hh2m = h^2 / 2m``)."""
    return z0 + h * zd0 - hh2m * side * force_n


@_inline
def puja_position(zhat1, hh2m, fr):
    """The puja's Z after the step (m): its free position and the contact force ``f^R`` on the
    bowl (on the puja: ``-f^R``) held (``hh2m = h^2 / 2m``)."""
    return zhat1 - hh2m * fr


@_inline
def puja_velocity(zd0, h, inv_mp, side, force_n, fr):
    """The puja's dZ/dt after the step (m/s) under the push ``force_n`` and the contact force
    ``f^R`` on the bowl held (``inv_mp = 1 / m``, 1/kg)."""
    return zd0 + h * inv_mp * (-side * force_n - fr)


@_inline
def implicit_contact(side, inv_h, hh2m, kappa, z0, h, zd0, force_n, yr0, conv, yr0p, yt0, yt0p, hyr1, v_t, hyt1,
                     split, srr, stt, srt, srr_c, stt_c, kc, cc):
    """The implicit step's contact reduced to the friction solve's four coefficients.

    The end-of-step state is affine in the two forces (exact modal step with them
    held), so the contact force at the step's midpoint,
    ``K_c (delta_0 + delta_1)/2 + C_c (delta_1 - delta_0)/h``, and the slip at its
    end are affine in the friction force ``f^T``::

        f_c = alpha + beta f^T         w = a_w - b_w f^T

    (:func:`singingbowl.friction.solve_contact_friction` solves them with the
    friction law).

    Parameters
    ----------
    side, inv_h, hh2m, kappa : float
        ±1, 1/h (1/s), h^2/2m (s^2/kg), K_c/2 + C_c/h (N/m).
    z0, h, zd0, force_n : float
        The puja's Z (m) at the start, the sub-step (s), dZ/dt (m/s), the player's push F_N (N).
    yr0 : float
        Rim displacement at the contact at the start, m.
    conv : float
        1.0 with the convective terms (Eq. 11).
    yr0p, yt0, yt0p : float
        The start state seen at the end angle (used without the convective terms), the
        tangential rim displacement at the start, and the same at the end angle, m.
    hyr1, v_t, hyt1 : float
        The free (zero-force) step at the end angle (m), the puja's speed v_T (m/s).
    split, srr, stt, srt : float
        1.0 when families A and B differ, and then the compliances of the end rim
        displacement to the forces summed at the end angle, m/N.
    srr_c, stt_c : float
        The compliances of a bowl whose families are alike (``split`` 0.0), m/N.
    kc, cc : float
        K_c (N/m), C_c (N s/m).

    The order of the parameters is the order the lanes load them in: with
    ``reassoc``, LLVM orders the operands of a sum or product by when their values
    were loaded, and this order keeps the renders bit for bit what they were.

    Returns
    -------
    (zhat_1, delta_0, touches, alpha, beta, a_w, b_w, w_hat)
        The puja's free position (m), the start penetration (m), whether puja and rim
        meet over the step, the four coefficients (N, 1, m/s, (m/s)/N) and the slip
        with no force at all (m/s).
    """
    zhat1 = free_puja_position(z0, zd0, force_n, side, h, hh2m)
    delta0 = side * (yr0 - z0)
    on = conv != 0.0
    delta0r = delta0 if on else side * (yr0p - z0)
    yt0r = yt0 if on else yt0p
    dhat1 = side * (hyr1 - zhat1)
    w_hat = v_t - (hyt1 - yt0r) * inv_h
    apart = split == 0.0
    srr = srr_c if apart else srr
    stt = stt_c if apart else stt
    srt = 0.0 if apart else srt
    p0 = 0.5 * kc * (delta0 + dhat1) + cc * (dhat1 - delta0r) * inv_h
    gain = 1.0 / (1.0 + kappa * (srr + hh2m))
    alpha = p0 * gain
    beta = kappa * side * srt * gain
    a_w = w_hat + side * srt * alpha * inv_h
    b_w = (stt - side * srt * beta) * inv_h
    return zhat1, delta0, delta0 + dhat1 > 0.0, alpha, beta, a_w, b_w, w_hat


@_inline
def explicit_contact(yr0, yr0v, yr0th, yt0v, yt0th, z0, zd0, omega, v_t, side, kc, cc, conv):
    """The explicit step's contact force magnitude from the start state: ``(f_c, delta_0, w)``,
    N, m and the slip (m/s); the rim's velocities at the contact include ``Omega dY/dtheta``
    with the convective terms."""
    delta0 = side * (yr0 - z0)
    fc = 0.0
    if delta0 > 0.0:
        fc = kc * delta0 + cc * side * (yr0v + conv * omega * yr0th - zd0)
        if fc < 0.0:
            fc = 0.0
    return fc, delta0, v_t - (yt0v + conv * omega * yt0th)


@_inline
def hand_hold(yr, z, zd, side, gap):
    """The player's hand keeps the puja within ``gap`` (m; 0: a free puja) of the rim
    displacement ``yr`` at the contact: ``(Z, dZ/dt, delta)`` after the sample."""
    delta = side * (yr - z)
    held = (gap > 0.0) & (delta < -gap)
    return (yr + side * gap if held else z), (0.0 if held else zd), (-gap if held else delta)


@_inline
def puja_energy(mass, kc, zd, delta):
    """The puja's kinetic energy and the contact spring's, J."""
    e = 0.5 * mass * zd * zd
    if delta > 0.0:
        e += 0.5 * kc * delta * delta
    return e

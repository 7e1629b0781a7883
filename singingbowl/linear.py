"""Linear stability of steady sliding, in the frame that turns with the puja.

For a symmetric bowl (families A and B equal) the equations written in the
frame of the contact point are time-invariant. With ``P_n = a_n + i b_n =
(q_A - i q_B) exp(i n theta_c)`` the radial and tangential rim displacements at
the contact are ``Y^R = sum a_n`` and ``Y^T = -sum b_n / n``, and Eq. 4 becomes::

    m (a'' + 2 n Omega b' - n^2 Omega^2 a) + c (a' + n Omega b) + k a = f^R
    m (b'' - 2 n Omega a' - n^2 Omega^2 b) + c (b' - n Omega a) + k b = -f^T / n

The contact point is fixed in this frame, so the material (convective)
derivatives of Eq. 11 are plain time derivatives: ``dY^R/dt = sum a_n'``;
without the convective terms the rate is the fixed-frame partial derivative
``sum (a_n' + n Omega b_n)``. Steady sliding is an equilibrium of this
system; the eigenvalues of its Jacobian give the growth rates (1/s) and the
frequencies, in the turning frame, of small motions about it. This is an
independent check of the time-domain kernel: it shares no code with it.

:func:`power_split` splits each mode's growth rate by the force that does the
work (friction through the normal force and through the slope of the friction
law, the radial contact, the modal dampers): ``docs/physics.md``, section 8c.
:func:`sliding_state` writes steady sliding, perturbed by one of those modes,
as the kernel's state (its index layout is the one thing shared), so that a
time-domain run can be started there (``tests/test_power_split.py`` compares
the two).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .layout import state_layout
from .model import Bowl, Puja


@dataclass
class StabilityResult:
    """Eigen-analysis of steady sliding.

    Attributes
    ----------
    eigenvalues : np.ndarray [complex]
        All eigenvalues, 1/s, sorted by decreasing real part.
    growth_rate : float
        Largest real part, 1/s (> 0: the bowl sings).
    frequency_hz : float
        ``|Im|/(2 pi)`` of that eigenvalue: frequency in the turning frame, Hz.
    order : int
        Mode order n with the largest share of that eigenvector.
    equilibrium : np.ndarray
        Steady state ``[a, b, a', b', Z, Z']``.
    unstable : list of UnstableMode
        Every unstable mode (growth rate > 0), fastest first; one entry per
        complex-conjugate pair (its member with Im lambda > 0).
    """

    eigenvalues: np.ndarray
    growth_rate: float
    frequency_hz: float
    order: int
    equilibrium: np.ndarray
    unstable: list = None


@dataclass(frozen=True)
class UnstableMode:
    """One growing motion about steady sliding."""

    order: int  # mode order n with the largest share of the eigenvector
    frequency_hz: float  # |Im lambda| / (2 pi), in the turning frame, Hz
    growth_rate: float  # Re lambda, 1/s


def _dominant_order(vec, n, nm):
    """Mode order n (of the array ``n``) with the largest share ``|a|^2 + |b|^2`` of the eigenvector ``vec``."""
    share = np.abs(vec[:nm]) ** 2 + np.abs(vec[nm:2 * nm]) ** 2
    return int(n[np.argmax(share)])


def _rhs_factory(bowl: Bowl, puja: Puja, side: float, force_n: float, speed: float, convective: bool):
    sym = bowl.symmetric()
    n = np.asarray(sym.orders, dtype=np.float64)
    m = sym.mass_a_kg
    omega_n = 2 * np.pi * sym.frequency_a_hz
    k = m * omega_n**2
    c = 2 * m * omega_n * sym.damping_a
    big_omega = speed / bowl.radius_m
    nm = len(n)
    kc, cc, mp = puja.contact_stiffness_n_per_m, puja.contact_damping_n_s_per_m, puja.mass_kg
    mu_s, mu_d, v0, eps = puja.mu_s, puja.mu_d, puja.v0_m_per_s, puja.eps_m_per_s

    def friction(w, normal):
        """Friction force for slips ``w`` (m/s) and normal forces ``normal`` (N), arrays."""
        aw = np.abs(w)
        stuck = (mu_d + (mu_s - mu_d) * np.exp(-eps / v0)) * w / eps
        sliding = np.sign(w) * (mu_d + (mu_s - mu_d) * np.exp(-aw / v0))
        return np.where(aw < eps, stuck, sliding) * normal

    col = (slice(None), None)  # the per-mode constants as columns: rhs takes one state per column

    def rhs(x):
        """Time derivative of the state ``x`` (shape (dim,) or (dim, K): K states at once)."""
        x = np.asarray(x, dtype=np.float64)
        one = x.ndim == 1
        x = x.reshape(x.shape[0], -1)
        nc, mc, kc_n, cc_n = n[col], m[col], k[col], c[col]
        a, b = x[:nm], x[nm:2 * nm]
        ad, bd = x[2 * nm:3 * nm], x[3 * nm:4 * nm]
        z, zd = x[4 * nm], x[4 * nm + 1]
        yr = a.sum(axis=0)
        if convective:
            rate_r = ad.sum(axis=0)
            rate_t = -(bd / nc).sum(axis=0)
        else:
            rate_r = (ad + nc * big_omega * b).sum(axis=0)
            rate_t = -((bd - nc * big_omega * a) / nc).sum(axis=0)
        delta = side * (yr - z)
        fc = np.where(delta > 0, np.maximum(0.0, kc * delta + cc * side * (rate_r - zd)), 0.0)
        fr = -side * fc
        ft = friction(speed - rate_t, fc)
        add = (fr - cc_n * (ad + nc * big_omega * b) - kc_n * a) / mc - 2 * nc * big_omega * bd \
            + (nc * big_omega) ** 2 * a
        bdd = (-ft / nc - cc_n * (bd - nc * big_omega * a) - kc_n * b) / mc + 2 * nc * big_omega * ad \
            + (nc * big_omega) ** 2 * b
        zdd = (-side * force_n - fr) / mp
        out = np.concatenate([ad, bd, add, bdd, zd[None], zdd[None]])
        return out[:, 0] if one else out

    return rhs, nm, n


def _steady_state(bowl, puja, side, force_n, speed, convective):
    """Steady sliding in the turning frame, solved in closed form.

    The puja is at rest, so the contact force is F_N; the friction force is
    mu(w) F_N with the steady slip w; each mode pair then has a 2x2 linear
    static problem. Without convective terms the slip and penetration rate
    depend (very weakly) on the deflection: a few fixed-point passes.
    """
    sym = bowl.symmetric()
    n = np.asarray(sym.orders, dtype=np.float64)
    m = sym.mass_a_kg
    om = 2 * np.pi * sym.frequency_a_hz
    k, c = m * om**2, 2 * m * om * sym.damping_a
    big_omega = speed / bowl.radius_m
    kk = k - m * (n * big_omega) ** 2
    cw = c * n * big_omega
    det = kk**2 + cw**2
    a = np.zeros_like(n)
    b = np.zeros_like(n)
    fr = -side * force_n
    for _ in range(5):
        rate_t = 0.0 if convective else big_omega * a.sum()
        rate_r = 0.0 if convective else (n * big_omega * b).sum()
        w = speed - rate_t
        mu = puja.mu_d + (puja.mu_s - puja.mu_d) * np.exp(-abs(w) / puja.v0_m_per_s)
        if abs(w) < puja.eps_m_per_s:
            mu_a = puja.mu_d + (puja.mu_s - puja.mu_d) * np.exp(-puja.eps_m_per_s / puja.v0_m_per_s)
            ft = mu_a * force_n * w / puja.eps_m_per_s
        else:
            ft = np.sign(w) * mu * force_n
        rhs_a = np.full_like(n, fr)
        rhs_b = -ft / n
        # [kk cw; -cw kk] [a; b] = [rhs_a; rhs_b]
        a = (kk * rhs_a - cw * rhs_b) / det
        b = (cw * rhs_a + kk * rhs_b) / det
    delta = (force_n - puja.contact_damping_n_s_per_m * side * rate_r) / puja.contact_stiffness_n_per_m
    z = a.sum() - side * delta
    nm = len(n)
    return np.concatenate([a, b, np.zeros(2 * nm), [z, 0.0]])


def steady_sliding_stability(bowl: Bowl, puja: Puja, side: str = "external", force_n: float = 3.0,
                             speed_m_per_s: float = 0.3, convective: bool = True) -> StabilityResult:
    """Eigenvalues of the linearised motion about steady sliding.

    Parameters
    ----------
    bowl, puja : Bowl, Puja
        The bowl is made symmetric (mean of A and B) for the analysis.
    side : {"external", "internal"}
    force_n : float
        Normal force F_N, N (> 0).
    speed_m_per_s : float
        Puja speed v_T, m/s.
    convective : bool
        Include the convective terms of Eq. 11.
    """
    s = 1.0 if side == "external" else -1.0
    rhs, nm, n = _rhs_factory(bowl, puja, s, force_n, speed_m_per_s, convective)
    xe = _steady_state(bowl, puja, s, force_n, speed_m_per_s, convective)
    # the equilibrium must be one of the equations, to rounding
    if np.max(np.abs(rhs(xe)[2 * nm:])) > 1e-6 * max(1.0, force_n / puja.mass_kg):
        raise RuntimeError("steady sliding state not found")
    typical = np.concatenate([np.full(2 * nm, 1e-9), np.full(2 * nm, 1e-6), [1e-9, 1e-6]])
    d = np.diag(typical)  # central differences, every column in one call
    jac = (rhs(xe[:, None] + d) - rhs(xe[:, None] - d)) / (2 * typical)
    lam, vec = np.linalg.eig(jac)
    order = np.argsort(-lam.real)
    lam, vec = lam[order], vec[:, order]

    def dominant_order(k):
        return _dominant_order(vec[:, k], n, nm)

    unstable = []
    for k in range(len(lam)):
        if lam[k].real <= 0:
            break
        if lam[k].imag < 0 and np.any(np.isclose(lam, np.conj(lam[k]), rtol=1e-9, atol=1e-9)):
            continue  # the other half of a conjugate pair (its member with Im > 0 is listed, before or after)
        unstable.append(UnstableMode(dominant_order(k), float(abs(lam[k].imag) / (2 * np.pi)), float(lam[k].real)))
    return StabilityResult(eigenvalues=lam, growth_rate=float(lam[0].real),
                           frequency_hz=float(abs(lam[0].imag) / (2 * np.pi)),
                           order=dominant_order(0), equilibrium=xe, unstable=unstable)


# --- power split of the eigenmodes -------------------------------------------------------------------------


@dataclass(frozen=True)
class ModePower:
    """Where the growth rate of one eigenmode of steady sliding comes from.

    Every part is a cycle-averaged power into the bowl's modes divided by twice
    the cycle-averaged modal energy of the bowl, ``<P>/(2 <E>)``, in 1/s:
    positive feeds the mode, negative takes from it (``contact_damping_loss``
    is a loss, counted positive). See :func:`power_split`. Signs as in
    ``docs/physics.md`` section 2, not the paper's: f^T and f^R are the forces
    on the bowl (Eq. 12 without its leading minus), F_N >= 0 is the push's
    magnitude and the side is s = +1 outside, -1 inside.

    Attributes
    ----------
    order : int
        Mode order n with the largest share of the eigenvector.
    frequency_hz : float
        ``Im lambda / (2 pi)``, in the frame turning with the puja, Hz (>= 0).
    growth_rate : float
        ``sigma = Re lambda``, 1/s (> 0: the mode grows).
    motion : {"tangential", "radial"}
        Which rim velocity is the larger at the contact in the eigenvector:
        ``|dY^T/dt|`` or ``|dY^R/dt|``, the rates of the rim's material point
        at theta_c (the partial derivatives at fixed theta).
    friction : float
        Work of the friction force f^T on the rim, 1/s;
        ``friction_normal + friction_slope``.
    friction_normal : float
        The part of it from ``mu(w) delta F_N``: the oscillation of the normal
        (contact) force through the friction coefficient, 1/s.
    friction_slope : float
        The part from ``F_N mu'(w) delta w``: the slope of the friction curve
        times the oscillation of the slip ``w = v_T - dY^T/dt``, 1/s.
    contact : float
        Work of the radial contact force f^R (spring K_c and damper C_c) on
        the rim, moving-load term included, 1/s;
        ``moving_load + puja - contact_damping_loss``.
    modal_damping : float
        Work of the modal dampers, ``-sum c |q'|^2``, 1/s (<= 0).
    contact_damping_loss : float
        Power the contact damper C_c dissipates (on the bowl and the puja
        together), 1/s (>= 0); reported apart: already inside ``contact``.
    moving_load : float
        Part of ``contact``: f^R times the convective rate ``-Omega dY^R/dtheta``
        (the contact moves over the rim's slope), 1/s.
    puja : float
        Part of ``contact``: f^R times the puja's velocity Z' plus the spring
        K_c delta times the penetration rate; for the eigenmode this is
        ``-sigma (E_puja + E_spring)/E``, the share of the growth stored in the
        puja's kinetic and the contact spring's energy, 1/s.

    shape : np.ndarray [complex, shape=(4 N + 2,)]
        The eigenvector ``v``, in the turning frame: ``[a, b, a', b', Z, Z']``
        (m, m/s; module docstring), scaled so that the perturbation
        ``Re(v e^(lambda t))`` has a cycle-averaged modal energy ``<E>`` of 1 J
        at t = 0. :func:`sliding_state` starts a run from it.

    ``friction + contact + modal_damping == growth_rate`` (to rounding).
    """

    order: int
    frequency_hz: float
    growth_rate: float
    motion: str
    friction: float
    friction_normal: float
    friction_slope: float
    contact: float
    modal_damping: float
    contact_damping_loss: float
    moving_load: float
    puja: float
    shape: np.ndarray = field(default=None, repr=False, compare=False)


def _modal_constants(bowl):
    """Orders n, modal masses m (kg), stiffnesses k = m omega^2 (N/m) and dampings c = 2 m omega zeta (N s/m)
    of the bowl made symmetric (family A; B is the same)."""
    sym = bowl.symmetric()
    m = sym.mass_a_kg
    omega = 2 * np.pi * sym.frequency_a_hz
    return np.asarray(sym.orders, dtype=np.float64), m, m * omega**2, 2 * m * omega * sym.damping_a


def _kinematic_rows(n, big_omega, side, convective):
    """The rim's and the puja's motion at the contact as rows acting on a state perturbation.

    The state is ``[a, b, a', b', Z, Z']`` (turning frame, module docstring),
    length ``4 N + 2``. Rows: ``y_r = sum a`` (m); the fixed-frame (material)
    rim velocities at theta_c, ``v_r = dY^R/dt|_theta = sum (a' + n Omega b)`` and
    ``v_t = dY^T/dt|_theta = -sum (b' - n Omega a)/n`` (m/s); the rates along the
    moving contact, ``along_r = sum a'``, ``along_t = -sum b'/n`` (m/s); the
    convective part ``v_conv = v_r - along_r = -Omega dY^R/dtheta`` (m/s); the
    penetration ``delta = s (Y^R - Z)`` (m) and its rate ``delta_rate`` (m/s);
    the rate the damper is given, ``damper_rate`` (``delta_rate`` with the
    convective terms, ``s (v_r - Z')`` without), and the rim rate the slip is
    made of, ``slip_rate``; ``z``, ``z_rate``; and the fixed-frame modal
    velocities seen in the turning frame, ``u_a = a' + n Omega b`` and
    ``u_b = b' - n Omega a`` (one row per mode:
    ``u_a + i u_b = (q_A' - i q_B') exp(i n theta_c)``, m/s).
    """
    nm = len(n)
    dim = 4 * nm + 2
    a, b, ad, bd = (slice(j * nm, (j + 1) * nm) for j in range(4))
    rows = {key: np.zeros(dim) for key in ("y_r", "v_r", "v_t", "along_r", "along_t", "v_conv", "z", "z_rate")}
    rows["y_r"][a] = 1.0
    rows["v_r"][ad], rows["v_r"][b] = 1.0, n * big_omega
    rows["v_t"][bd], rows["v_t"][a] = -1.0 / n, big_omega
    rows["along_r"][ad] = 1.0
    rows["along_t"][bd] = -1.0 / n
    rows["v_conv"][b] = n * big_omega
    rows["z"][4 * nm], rows["z_rate"][4 * nm + 1] = 1.0, 1.0
    rows["delta"] = side * (rows["y_r"] - rows["z"])
    rows["delta_rate"] = side * (rows["along_r"] - rows["z_rate"])
    rows["damper_rate"] = side * ((rows["along_r"] if convective else rows["v_r"]) - rows["z_rate"])
    rows["slip_rate"] = rows["along_t"] if convective else rows["v_t"]
    idx = np.arange(nm)
    rows["u_a"], rows["u_b"] = np.zeros((nm, dim)), np.zeros((nm, dim))
    rows["u_a"][idx, 2 * nm + idx], rows["u_a"][idx, nm + idx] = 1.0, n * big_omega
    rows["u_b"][idx, 3 * nm + idx], rows["u_b"][idx, idx] = 1.0, -n * big_omega
    return rows


def _friction_law(puja, w):
    """The signed friction coefficient ``mu(w) = f^T / f_c`` at the slip ``w`` (m/s) and its slope
    ``mu'(w)`` (s/m).

    Sliding (``|w| >= eps``): ``mu = sign(w) mu_d(|w|)``, ``mu' = -(mu_s - mu_d)/v0 exp(-|w|/v0)``
    (Eq. 13); pseudo-adherence: ``mu = mu_a w / eps``, ``mu' = mu_a / eps``, ``mu_a = mu_d(eps)``.
    """
    drop = puja.mu_s - puja.mu_d
    if abs(w) < puja.eps_m_per_s:
        mu_a = puja.mu_d + drop * np.exp(-puja.eps_m_per_s / puja.v0_m_per_s)
        return mu_a * w / puja.eps_m_per_s, mu_a / puja.eps_m_per_s
    e = np.exp(-abs(w) / puja.v0_m_per_s)
    return float(np.sign(w)) * (puja.mu_d + drop * e), -drop * e / puja.v0_m_per_s


def _force_rows(rows, puja, side, force_n, slip):
    """The perturbations of the contact and friction forces as rows (N per unit of the state).

    About steady sliding the contact pushes at ``f_c = F_N`` and the slip is ``w = slip`` (m/s):
    ``delta f_c = K_c delta + C_c damper_rate``, ``delta f^R = -s delta f_c`` (on the bowl) and
    ``delta f^T = mu(w) delta f_c + F_N mu'(w) delta w`` with ``delta w = -slip_rate``; the two parts
    of ``delta f^T`` are ``f_t_normal`` and ``f_t_slope``.
    """
    mu, mu_slope = _friction_law(puja, slip)
    f_c = puja.contact_stiffness_n_per_m * rows["delta"] + puja.contact_damping_n_s_per_m * rows["damper_rate"]
    return {"f_c": f_c, "f_r": -side * f_c, "f_t_normal": mu * f_c, "f_t_slope": -force_n * mu_slope * rows["slip_rate"]}


def _jacobian(n, m, k, c, big_omega, puja_mass, rows, forces):
    """The Jacobian of the turning-frame equations (module docstring) about steady sliding, exact:
    ``d/dt [a, b, a', b', Z, Z'] = J [a, b, a', b', Z, Z']`` for the perturbation."""
    nm = len(n)
    dim = 4 * nm + 2
    f_t = forces["f_t_normal"] + forces["f_t_slope"]
    no = n * big_omega
    idx = np.arange(nm)
    jac = np.zeros((dim, dim))
    jac[:2 * nm, 2 * nm:4 * nm] = np.eye(2 * nm)
    jac[4 * nm, 4 * nm + 1] = 1.0
    jac[2 * nm:3 * nm] = (forces["f_r"][None, :] - c[:, None] * rows["u_a"]) / m[:, None]
    jac[3 * nm:4 * nm] = (-f_t[None, :] / n[:, None] - c[:, None] * rows["u_b"]) / m[:, None]
    jac[2 * nm + idx, idx] += no**2 - k / m
    jac[2 * nm + idx, 3 * nm + idx] -= 2 * no
    jac[3 * nm + idx, nm + idx] += no**2 - k / m
    jac[3 * nm + idx, 2 * nm + idx] += 2 * no
    jac[4 * nm + 1] = -forces["f_r"] / puja_mass
    return jac


def _mean_product(x, y):
    """Cycle average of ``Re(x e^(lambda t)) Re(y e^(lambda t))`` (summed over elements), over ``e^(2 sigma t)``:
    ``Re(conj(x) y) / 2``."""
    return 0.5 * float(np.real(np.sum(np.conj(x) * y)))


def _mode_power(vec, lam, n, m, k, c, puja, rows, forces):
    """The :class:`ModePower` of the eigenmode ``(lam, vec)``: each part its own force times its own
    velocity, cycle-averaged, over twice the bowl's cycle-averaged modal energy."""
    nm = len(n)
    amp = {key: row @ vec for key, row in rows.items()}
    f_r, f_tn, f_ts = (forces[key] @ vec for key in ("f_r", "f_t_normal", "f_t_slope"))
    ua, ub, a, b = amp["u_a"], amp["u_b"], vec[:nm], vec[nm:2 * nm]
    energy = 0.5 * (_mean_product(m * ua, ua) + _mean_product(m * ub, ub) + _mean_product(k * a, a)
                    + _mean_product(k * b, b))
    parts = {
        "friction_normal": _mean_product(f_tn, amp["v_t"]),
        "friction_slope": _mean_product(f_ts, amp["v_t"]),
        "contact": _mean_product(f_r, amp["v_r"]),
        "modal_damping": -(_mean_product(c * ua, ua) + _mean_product(c * ub, ub)),
        "contact_damping_loss": puja.contact_damping_n_s_per_m * _mean_product(amp["damper_rate"],
                                                                                amp["delta_rate"]),
        "moving_load": _mean_product(f_r, amp["v_conv"]),
        "puja": _mean_product(f_r, amp["z_rate"])
        - _mean_product(puja.contact_stiffness_n_per_m * amp["delta"], amp["delta_rate"]),
    }
    parts = {key: value / (2.0 * energy) for key, value in parts.items()}
    motion = "tangential" if abs(amp["v_t"]) > abs(amp["v_r"]) else "radial"
    return ModePower(order=_dominant_order(vec, n, nm), frequency_hz=float(lam.imag / (2 * np.pi)),
                     growth_rate=float(lam.real), motion=motion,
                     friction=parts["friction_normal"] + parts["friction_slope"], **parts,
                     shape=vec / np.sqrt(energy))


def power_split(bowl: Bowl, puja: Puja, side: str = "external", force_n: float = 3.0,
                speed_m_per_s: float = 0.3, convective: bool = True, orders=(2, 3, 4)) -> list:
    """Split the growth rate of the modes of steady sliding by the force that does the work.

    For an eigenmode ``x(t) = Re(v e^(lambda t))``, ``lambda = sigma + i omega``,
    of the motion linearised about steady sliding in the frame turning with the
    puja (the Jacobian of :func:`steady_sliding_stability`, here exact rather
    than by central differences: the eigenvalues agree to about 1e-9 1/s), the
    bowl's modal energy averaged over a cycle grows as ``e^(2 sigma t)``, so
    ``sigma = <P> / (2 <E>)`` with ``<P>`` the cycle-averaged power into the
    bowl's modes: the work of the friction force, of the radial contact force
    and of the modal dampers on the rim, each computed from its own force
    times its own velocity (the fixed-frame rim velocity at theta_c, which the
    modal projection of Eq. 8 makes the velocity a point force works on).
    Derivation, signs and what the puja does: ``docs/physics.md``, section 8c.

    Parameters
    ----------
    bowl, puja : Bowl, Puja
        The bowl is made symmetric (mean of A and B), as for the stability check.
    side : {"external", "internal"}
    force_n : float
        Normal force F_N, N (> 0: steady sliding needs the contact).
    speed_m_per_s : float
        Puja speed v_T, m/s.
    convective : bool
        Include the convective terms of Eq. 11 in the slip and the penetration rate.
    orders : sequence of int
        The mode orders n to report (default 2, 3, 4).

    Returns
    -------
    list of ModePower
        For each order n of ``orders`` and each motion ("tangential",
        "radial"), the least stable eigenmode of that order and motion (the
        member of its conjugate pair with Im lambda >= 0), growing or not;
        sorted by growth rate, fastest first. Each satisfies
        ``friction + contact + modal_damping == growth_rate`` (to rounding,
        about 1e-12 relative) and ``contact == moving_load + puja -
        contact_damping_loss``.
    """
    if not force_n > 0:
        raise ValueError(f"force_n: steady sliding needs a normal force > 0 N, got {force_n!r}")
    s = 1.0 if side == "external" else -1.0
    n, m, k, c = _modal_constants(bowl)
    big_omega = speed_m_per_s / bowl.radius_m
    xe = _steady_state(bowl, puja, s, force_n, speed_m_per_s, convective)
    rows = _kinematic_rows(n, big_omega, s, convective)
    forces = _force_rows(rows, puja, s, force_n, speed_m_per_s - float(rows["slip_rate"] @ xe))
    lam, vec = np.linalg.eig(_jacobian(n, m, k, c, big_omega, puja.mass_kg, rows, forces))
    best = {}
    for j in np.flatnonzero(lam.imag >= 0):
        mode = _mode_power(vec[:, j], lam[j], n, m, k, c, puja, rows, forces)
        key = (mode.order, mode.motion)
        if mode.order in orders and (key not in best or mode.growth_rate > best[key].growth_rate):
            best[key] = mode
    return sorted(best.values(), key=lambda mode: -mode.growth_rate)


def sliding_state(bowl: Bowl, puja: Puja, side: str = "external", force_n: float = 3.0, speed_m_per_s: float = 0.3,
                  convective: bool = True, mode: ModePower = None, amplitude: float = 0.0,
                  contact_angle_deg: float = 0.0) -> np.ndarray:
    """The kernel's state (:mod:`singingbowl.layout`) of steady sliding, perturbed by an eigenmode, to start a
    run from: ``simulate(bowl.symmetric(), puja, side=side, force=force_n, speed=speed_m_per_s, state=...)``.

    Steady sliding is the equilibrium of :func:`steady_sliding_stability` (the bowl made symmetric, in the
    frame turning with the puja), written in the fixed frame at the contact angle theta_c: ``q_A - i q_B =
    P e^(-i n theta_c)`` and ``q_A' - i q_B' = (u_a + i u_b) e^(-i n theta_c)`` with ``P = a + i b``,
    ``u_a = a' + n Omega b``, ``u_b = b' - n Omega a``. It is an equilibrium of the time-domain kernel too,
    to its discretisation (the O(h^2) difference is itself a small perturbation): run it on
    ``bowl.symmetric()``; a split bowl has no steady sliding.

    Parameters
    ----------
    bowl, puja : Bowl, Puja
    side : {"external", "internal"}
    force_n : float
        Normal force F_N, N (> 0).
    speed_m_per_s : float
        Puja speed v_T, m/s.
    convective : bool
        The convective terms of Eq. 11, as the run will have them.
    mode : ModePower, optional
        An eigenmode of :func:`power_split` at the same bowl, puja, side, force, speed and convective
        terms: the state adds ``amplitude * Re(mode.shape)``.
    amplitude : float
        sqrt(J): the perturbation's cycle-averaged modal energy is ``amplitude**2`` J; a negative
        amplitude gives the same mode with the opposite sign (half a cycle on).
    contact_angle_deg : float
        theta_c at the start, degrees in the bowl's frame.

    Returns
    -------
    np.ndarray [shape=(6 N + 4,)]
        ``[q_A, q_A', q_B, q_B', Z, Z', cos theta_c, sin theta_c, cos n theta_c, sin n theta_c]``
        (m, m/s, m, m/s, m, m/s, then the phasors).
    """
    if not force_n > 0:
        raise ValueError(f"force_n: steady sliding needs a normal force > 0 N, got {force_n!r}")
    s = 1.0 if side == "external" else -1.0
    n = np.asarray(bowl.orders, dtype=np.float64)
    nm = len(n)
    x = _steady_state(bowl, puja, s, force_n, speed_m_per_s, convective)
    if mode is not None:
        if mode.shape is None or mode.shape.shape != x.shape:
            raise ValueError("mode: an eigenmode of power_split for this bowl (its shape has "
                             f"{x.shape[0]} entries)")
        x = x + float(amplitude) * np.real(mode.shape)
    big_omega = speed_m_per_s / bowl.radius_m
    a, b, ad, bd = (x[j * nm:(j + 1) * nm] for j in range(4))
    ua, ub = ad + n * big_omega * b, bd - n * big_omega * a
    theta = np.deg2rad(contact_angle_deg)
    c, sn = np.cos(n * theta), np.sin(n * theta)
    lay = state_layout(nm)
    state = np.zeros(lay.size)
    state[lay.qa:lay.qa + nm], state[lay.qb:lay.qb + nm] = a * c + b * sn, a * sn - b * c
    state[lay.va:lay.va + nm], state[lay.vb:lay.vb + nm] = ua * c + ub * sn, ua * sn - ub * c
    state[lay.z], state[lay.zdot] = x[4 * nm], x[4 * nm + 1]
    state[lay.cos_c], state[lay.sin_c] = np.cos(theta), np.sin(theta)
    state[lay.cos_n:lay.cos_n + nm], state[lay.sin_n:lay.sin_n + nm] = c, sn
    return state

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
        complex-conjugate pair.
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
    dim = xe.size
    typical = np.concatenate([np.full(2 * nm, 1e-9), np.full(2 * nm, 1e-6), [1e-9, 1e-6]])
    d = np.diag(typical)  # central differences, every column in one call
    jac = (rhs(xe[:, None] + d) - rhs(xe[:, None] - d)) / (2 * typical)
    lam, vec = np.linalg.eig(jac)
    order = np.argsort(-lam.real)
    lam, vec = lam[order], vec[:, order]

    def dominant_order(k):
        v = vec[:, k]
        share = np.abs(v[:nm]) ** 2 + np.abs(v[nm:2 * nm]) ** 2
        return int(n[np.argmax(share)])

    unstable = []
    for k in range(len(lam)):
        if lam[k].real <= 0:
            break
        if lam[k].imag < 0 and np.any(np.isclose(lam[:k], np.conj(lam[k]), rtol=1e-9, atol=1e-9)):
            continue  # the other half of a conjugate pair
        unstable.append(UnstableMode(dominant_order(k), float(abs(lam[k].imag) / (2 * np.pi)), float(lam[k].real)))
    return StabilityResult(eigenvalues=lam, growth_rate=float(lam[0].real),
                           frequency_hz=float(abs(lam[0].imag) / (2 * np.pi)),
                           order=dominant_order(0), equilibrium=xe, unstable=unstable)

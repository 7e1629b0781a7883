"""One bowl and its puja as plain arrays, advanced block by block.

:class:`BowlEngine` owns the arrays that :func:`singingbowl.kernel.advance_bowl`
reads and writes, and offers the operations a caller needs between blocks:
set the force and speed, press or launch the puja, change the side, save and
restore the state. It does no I/O.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .contracts import check_kernel_arrays
from .kernel import advance_bowl
from .layout import (
    N_DIAG,
    N_PARAMS,
    N_WORK_ROWS,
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
    SCHEME_EXPLICIT,
    SCHEME_IMPLICIT,
    STATUS_OK,
    W_INV_N,
    W_N,
    state_layout,
)
from .model import Bowl, Listener, Puja
from .rim import modal_energy, place_puja, reset_state, rim_displacement, set_contact_angle

SIDES = {"external": 1.0, "internal": -1.0}
SCHEMES = {"explicit": SCHEME_EXPLICIT, "implicit": SCHEME_IMPLICIT}

#: Sub-steps per output sample of the live (implicit) setting.
DEFAULT_SUBSTEPS = 1
#: Energy (J) above which a voice is declared unstable, muted and reset.
DEFAULT_MAX_ENERGY = 50.0


#: a player's lift: the force eases off over this time before the puja leaves the rim, s
LIFT_S = 0.050
#: a lifted puja is held this far off the rim, m
GAP_M = 0.002


@njit(cache=True, error_model="numpy")
def set_step(params, h):
    """The kernel parameters that depend on the sub-step ``h`` (s): ``P_H``, ``P_KAPPA``
    (K_c/2 + C_c/h, N/m), ``P_INV_H`` (1/s) and ``P_HH2M`` (h^2/(2 m), s^2/kg), from the
    puja's ``P_KC``, ``P_CC`` and ``P_MASS`` in ``params``. The one place they are computed
    (:class:`BowlEngine` and the plugin's rows at the host's rate)."""
    params[P_H] = h
    params[P_KAPPA] = 0.5 * params[P_KC] + params[P_CC] / h
    params[P_INV_H] = 1.0 / h
    params[P_HH2M] = 0.5 * (h * h) / params[P_MASS]


def kernel_params(bowl: Bowl, puja: Puja, h: float, substeps: int, *, side="external", scheme="implicit",
                  convective=True, max_energy=DEFAULT_MAX_ENERGY) -> np.ndarray:
    """The kernel's scalar parameters (``P_*`` of :mod:`singingbowl.layout`) of a bowl rubbed or struck
    by a puja at sub-step ``h`` (s), ``substeps`` per sample: :class:`BowlEngine`'s, and the MIDI map's
    presets' (whose step part, :func:`set_step`, is computed again for the rate they play at)."""
    p = np.zeros(N_PARAMS)
    p[P_KC] = puja.contact_stiffness_n_per_m
    p[P_CC] = puja.contact_damping_n_s_per_m
    p[P_MASS] = puja.mass_kg
    p[P_MUS] = puja.mu_s
    p[P_MUD] = puja.mu_d
    p[P_V0] = puja.v0_m_per_s
    p[P_EPS] = puja.eps_m_per_s
    p[P_RADIUS] = bowl.radius_m
    p[P_SIDE] = side_sign(side)
    p[P_CONVECTIVE] = 1.0 if convective else 0.0
    p[P_SCHEME] = SCHEMES[scheme]
    p[P_SUBSTEPS] = substeps
    p[P_MAX_ENERGY] = max_energy
    set_step(p, h)
    p[P_MU_A] = puja.mu_d + (puja.mu_s - puja.mu_d) * np.exp(-puja.eps_m_per_s / puja.v0_m_per_s)
    return p


def side_sign(side: str) -> float:
    """+1 for ``"external"`` (puja outside, pushing in), -1 for ``"internal"``."""
    try:
        return SIDES[side]
    except KeyError:
        raise ValueError(f"side: must be one of {sorted(SIDES)}, got {side!r}") from None


def resolve_step(sample_rate: float, dt: float | None, substeps: int | None):
    """Sub-steps per sample M and sub-step h (s) from a requested dt or M.

    ``dt`` is rounded so that a whole number of sub-steps fits in a sample:
    ``M = round(1 / (sample_rate dt))``, ``h = 1 / (sample_rate M)``.
    """
    if not (np.isfinite(sample_rate) and sample_rate > 0):
        raise ValueError(f"sample_rate: must be > 0 Hz, got {sample_rate!r}")
    if dt is not None and substeps is not None:
        raise ValueError("give dt or substeps, not both")
    if dt is not None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be > 0 s, got {dt!r}")
        m = max(1, int(round(1.0 / (sample_rate * dt))))
    elif substeps is None:
        m = DEFAULT_SUBSTEPS
    else:
        if not (float(substeps).is_integer() and substeps >= 1):
            raise ValueError(f"substeps: must be an integer >= 1, got {substeps!r}")
        m = int(substeps)
    return m, 1.0 / (sample_rate * m)


class BowlEngine:
    """A bowl, a puja and their state, stepped by the Numba kernel.

    Parameters
    ----------
    bowl : Bowl
    puja : Puja
    sample_rate : float
        Output sample rate, Hz.
    substeps : int, optional
        Sub-steps per output sample (default :data:`DEFAULT_SUBSTEPS`).
    dt : float, optional
        Requested sub-step, s (rounded, see :func:`resolve_step`).
    side : {"external", "internal"}
    scheme : {"implicit", "explicit"}
        How contact and friction forces are held over a sub-step (see
        :mod:`singingbowl.kernel`).
    convective : bool
        Include the convective (moving-load) terms of Eq. 11.
    listener : Listener, optional
    """

    def __init__(self, bowl: Bowl, puja: Puja, sample_rate: float = 48000.0, *,
                 substeps=None, dt=None, side="external", scheme="implicit",
                 convective=True, listener=None, max_energy=DEFAULT_MAX_ENERGY):
        if scheme not in SCHEMES:
            raise ValueError(f"scheme: must be one of {sorted(SCHEMES)}, got {scheme!r}")
        lowest = float(min(bowl.frequency_a_hz[0], bowl.frequency_b_hz[0]))
        if lowest >= 0.5 * float(sample_rate):
            from .presets import PresetError

            # the (2,0) pair cannot sound: the bowl would sing a higher order, aliased, with no word
            raise PresetError(f"bowl {bowl.name!r}: its lowest mode pair (2,0) at {lowest:.0f} Hz is above the "
                              f"Nyquist frequency ({0.5 * float(sample_rate):.0f} Hz at a sample rate of "
                              f"{float(sample_rate):.0f} Hz): it cannot sound; raise the sample rate or choose "
                              "a lower bowl")
        self.bowl = bowl
        self.puja = puja
        self.sample_rate = float(sample_rate)
        self.substeps, self.h = resolve_step(self.sample_rate, dt, substeps)
        self.scheme = scheme
        self.listener = listener or Listener()
        n = bowl.n_modes
        self.orders = np.asarray(bowl.orders, dtype=np.int64)
        self.coef = bowl.coefficients(self.h)
        self.params = kernel_params(bowl, puja, self.h, self.substeps, side=side, scheme=scheme,
                                    convective=convective, max_energy=max_energy)
        self.lis_c, self.lis_s = self.listener.weights(bowl, self.sample_rate)
        self.work = np.zeros((N_WORK_ROWS, n))
        self.work[W_N] = self.orders
        self.work[W_INV_N] = 1.0 / self.orders
        self.layout = state_layout(n)
        self.state = np.zeros(self.layout.size)
        self.reset()

    # -- state ------------------------------------------------------------
    @property
    def side(self) -> str:
        return "external" if self.params[P_SIDE] > 0 else "internal"

    @property
    def n_channels(self) -> int:
        return self.lis_c.shape[0]

    def reset(self):
        """Bowl at rest, puja at rest touching the rim (no penetration), contact angle 0."""
        reset_state(self.state, self.bowl.n_modes)
        self.status = STATUS_OK

    def launch(self, speed_m_per_s: float):
        """Place the puja on the rim surface at the contact angle and give it
        ``speed_m_per_s`` towards the bowl (a strike). The bowl keeps moving."""
        if not (np.isfinite(speed_m_per_s) and speed_m_per_s >= 0):
            raise ValueError(f"strike speed: must be >= 0 m/s, got {speed_m_per_s!r}")
        place_puja(self.state, self.bowl.n_modes, 0.0, -self.params[P_SIDE] * speed_m_per_s)

    def rim_displacement_at_contact(self) -> float:
        """Radial rim displacement Y^R at the current contact angle, m."""
        return float(rim_displacement(self.state, self.bowl.n_modes))

    @property
    def contact_angle(self) -> float:
        """Contact angle theta_c, rad, in (-pi, pi]."""
        L = self.layout
        return float(np.arctan2(self.state[L.sin_c], self.state[L.cos_c]))

    @contact_angle.setter
    def contact_angle(self, theta: float):
        set_contact_angle(self.state, self.bowl.n_modes, self.orders, float(theta))

    def energy(self) -> float:
        """Bowl modal energy plus puja kinetic and contact-spring energy, J."""
        L = self.layout
        e = modal_energy(self.state, self.coef, L.n)
        e += 0.5 * self.puja.mass_kg * self.state[L.zdot] ** 2
        delta = self.params[P_SIDE] * (self.rim_displacement_at_contact() - self.state[L.z])
        if delta > 0:
            e += 0.5 * self.puja.contact_stiffness_n_per_m * delta**2
        return float(e)

    def hold_off_rim(self, gap_m: float) -> None:
        """Put the puja at rest ``gap_m`` metres off the rim on its side (a lifted stick); the bowl
        keeps moving."""
        if not (np.isfinite(gap_m) and gap_m >= 0):
            raise ValueError(f"gap: must be >= 0 m, got {gap_m!r}")
        place_puja(self.state, self.bowl.n_modes, self.params[P_SIDE] * gap_m, 0.0)

    def set_hand_gap(self, metres: float) -> None:
        """Keep the puja within ``metres`` of the rim, as a hand holding it would (0: a free puja,
        the default of the physics; the instrument holds it within a few millimetres)."""
        if not (np.isfinite(metres) and metres >= 0):
            raise ValueError(f"hand_gap: must be >= 0 m, got {metres!r}")
        self.params[P_HAND_GAP] = metres

    def set_max_energy(self, joules: float) -> None:
        """Energy (J) above which the voice is declared unstable, muted and reset."""
        if not joules > 0:
            raise ValueError(f"max_energy: must be > 0 J, got {joules!r}")
        self.params[P_MAX_ENERGY] = joules

    def get_state(self) -> np.ndarray:
        return self.state.copy()

    def set_state(self, state) -> None:
        state = np.asarray(state, dtype=np.float64)
        if state.shape != self.state.shape:
            raise ValueError(f"state: expected shape {self.state.shape}, got {state.shape}")
        self.state[:] = state

    # -- stepping ---------------------------------------------------------
    def run(self, force, speed, out=None, diag=None):
        """Advance by ``len(force)`` output samples.

        Parameters
        ----------
        force, speed : np.ndarray [shape=(n,)]
            Normal force per sample (N, >= 0) and puja speed (m/s, signed).
        out : np.ndarray [shape=(channels, n)], optional
            Listener output, m/s; allocated when not given.
        diag : np.ndarray [shape=(N_DIAG, n)], optional
            Diagnostics; pass ``np.empty((N_DIAG, 0))`` to skip them.

        Returns
        -------
        (np.ndarray, np.ndarray)
            ``out`` and ``diag``.
        """
        force = np.ascontiguousarray(force, dtype=np.float64)
        speed = np.ascontiguousarray(speed, dtype=np.float64)
        n = force.shape[0]
        if out is None:
            out = np.empty((self.n_channels, n))
        if diag is None:
            diag = np.empty((N_DIAG, n))
        check_kernel_arrays(self.state, self.coef, self.orders, self.params, force, speed, self.lis_c,
                            self.lis_s, out, diag, self.work)
        return self.run_checked(force, speed, out, diag)

    def run_checked(self, force, speed, out, diag):
        """:meth:`run` without the checks of the arrays, for a caller that passed the same
        arrays (or views of the same shapes, dtypes and layouts) through :meth:`run` before:
        :class:`singingbowl.simulate.Run` streams its blocks so (the checks cost 2 % of a
        4800-sample block)."""
        if out.flags.c_contiguous and diag.flags.c_contiguous:
            self.status = advance_bowl(self.state, self.coef, self.orders, self.params,
                                       force, speed, self.lis_c, self.lis_s, out, diag, self.work)
            return out, diag
        # a view that is not contiguous (the columns of a longer buffer: a last, shorter block) runs
        # through contiguous copies: the kernel has one compiled version, for contiguous arrays (the
        # block calls it so too), not a second one compiled for strided views
        o, d = np.ascontiguousarray(out), np.ascontiguousarray(diag)
        self.status = advance_bowl(self.state, self.coef, self.orders, self.params,
                                   force, speed, self.lis_c, self.lis_s, o, d, self.work)
        out[...] = o
        diag[...] = d
        return out, diag

"""Index layout of the plain arrays that the kernels read and write.

Everything the kernel needs is in float64 arrays, so that the state of a bowl
can be saved, copied, changed between blocks and resumed exactly.

State vector of one bowl with ``N`` mode pairs (length ``6 N + 4``; offsets in
:class:`StateLayout`, from :func:`state_layout`)::

    [q_A (N) | v_A (N) | q_B (N) | v_B (N) | Z | dZ/dt | cos theta_c | sin theta_c
     | cos n theta_c (N) | sin n theta_c (N)]

``q`` in m (modal amplitudes are scaled so that the radial rim displacement
of a unit amplitude is 1 m), ``v`` in m/s, ``Z`` in m (radial position of the
puja's contact surface, positive outward from the undeformed rim), ``dZ/dt``
in m/s. The contact angle ``theta_c`` is carried as its phasor
``(cos theta_c, sin theta_c)`` and, for the mode shapes, as one phasor per
order ``(cos n theta_c, sin n theta_c)``: each is turned by ``n Omega h`` every
sub-step and renormalised every sample, so the loop needs no trigonometric
call and no recurrence over the orders.
"""

from __future__ import annotations

from collections import namedtuple

# --- state ----------------------------------------------------------------

#: Offsets of one bowl's state vector for ``n`` mode pairs. Every index into a
#: state vector, in Python or in compiled code, comes from here.
StateLayout = namedtuple("StateLayout", (
    "n",  # mode pairs N
    "qa",  # q_A: modal displacements of family A, m (N values from here)
    "va",  # dq_A/dt, m/s (N)
    "qb",  # q_B, m (N)
    "vb",  # dq_B/dt, m/s (N)
    "z",  # Z: the puja's radial position, m
    "zdot",  # dZ/dt, m/s
    "cos_c",  # cos theta_c of the contact angle
    "sin_c",  # sin theta_c
    "cos_n",  # cos n theta_c per order (N)
    "sin_n",  # sin n theta_c per order (N)
    "size",  # length of the state vector, 6 N + 4
))


def state_layout(n_modes):
    """The :class:`StateLayout` of a bowl with ``n_modes`` pairs.

    Also compiled (:data:`state_layout_jit`), so the kernels read the same
    offsets as Python.
    """
    n = n_modes
    return StateLayout(n=n, qa=0, va=n, qb=2 * n, vb=3 * n, z=4 * n, zdot=4 * n + 1, cos_c=4 * n + 2,
                       sin_c=4 * n + 3, cos_n=4 * n + 4, sin_n=5 * n + 4, size=6 * n + 4)


def state_size(n_modes: int) -> int:
    """Length of one bowl's state vector."""
    return state_layout(n_modes).size


# --- modal coefficients: coef[family, row, mode] ----------------------------
C_A, C_B, C_AP, C_BP, C_G, C_GV, C_MASS, C_DAMP, C_STIFF = range(9)
N_COEF_ROWS = 9

# --- scalar parameters: params[index] ---------------------------------------
P_KC = 0  # contact stiffness K_c, N/m
P_CC = 1  # contact damping C_c, N s/m
P_MASS = 2  # puja mass m, kg
P_MUS = 3  # static friction coefficient mu_S
P_MUD = 4  # asymptotic dynamic coefficient mu_D
P_V0 = 5  # friction decay speed v0, m/s
P_EPS = 6  # regularisation eps, m/s
P_RADIUS = 7  # rim radius R, m
P_SIDE = 8  # +1 external (puja outside, pushes in), -1 internal
P_H = 9  # sub-step h, s
P_CONVECTIVE = 10  # 1.0: convective terms of Eq. 11 on, 0.0 off
P_SCHEME = 11  # 0.0: explicit (paper), 1.0: implicit contact/friction solve
P_SUBSTEPS = 12  # sub-steps per output sample (integer-valued)
P_MAX_ENERGY = 13  # bowl + puja energy beyond this (J) marks the voice unstable
P_MU_A = 14  # pseudo-adherence coefficient mu_d(eps), derived from the friction law
P_KAPPA = 15  # K_c/2 + C_c/h, derived, N/m
P_INV_H = 16  # 1/h, derived, 1/s
P_HH2M = 17  # h^2 / (2 m), derived, s^2/kg
P_HAND_GAP = 18  # the player's hand keeps the puja within this gap of the rim, m (0: a free puja)
N_PARAMS = 19

SCHEME_EXPLICIT = 0
SCHEME_IMPLICIT = 1

# --- the scalars of the contact and friction helpers (named, never positional; all float,
# so that the lanes copy them row by row: singingbowl.lanes' first rows are these, in this order)
ContactScalars = namedtuple("ContactScalars", (
    "h",  # sub-step, s
    "side",  # +1 external, -1 internal
    "kc",  # K_c, N/m
    "cc",  # C_c, N s/m
    "inv_mp",  # 1 / puja mass, 1/kg
    "conv",  # 1.0: convective terms on
    "hh2m",  # h^2 / (2 m), s^2/kg
    "inv_h",  # 1 / h, 1/s
    "kappa",  # K_c/2 + C_c/h, N/m
    "mu_a",  # mu_d(eps)
    "mu_s",  # mu_S
    "mu_d",  # mu_D
    "inv_v0",  # 1 / v0, s/m
    "eps",  # regularisation speed, m/s
    "split",  # 1.0 when A and B differ (compliances depend on the angle), else 0.0
    "srr_c",  # radial compliance of a symmetric bowl, m/N
    "stt_c",  # tangential compliance of a symmetric bowl, m/N
))

# --- scratch rows: work[row, mode] ----------------------------------------
(
    W_CD,  # cos(n Omega h): rotation per sub-step, cached for the last speed
    W_SD,
    W_INV_N,  # 1/n, filled by the caller
    W_N,  # n, filled by the caller
) = range(4)
N_WORK_ROWS = 4

# --- diagnostics: diag[row, sample] -----------------------------------------
DIAG_NAMES = (
    "radial_velocity_contact",  # dY^R/dt at the contact (material derivative), m/s
    "tangential_velocity_contact",  # dY^T/dt at the contact, m/s
    "radial_velocity_convective",  # Omega dY^R/dtheta at the contact, m/s
    "tangential_velocity_convective",  # Omega dY^T/dtheta at the contact, m/s
    "radial_force",  # f^R on the bowl, mean over the sample, N
    "friction_force",  # f^T on the bowl, mean over the sample, N
    "power_friction",  # work of friction on the bowl / sample period, W
    "power_modal_damping",  # modal damping loss, W
    "power_contact_damping",  # contact damper loss, W
    "power_push",  # work of the player's normal push on the puja, W
    "power_moving_load",  # work of the travelling contact (Eq. 10 term), W
    "energy_modal",  # bowl modal energy at the sample end, J
    "energy_puja",  # puja kinetic + contact spring energy at the sample end, J
    "puja_position",  # Z, m
    "penetration",  # delta = side (Y^R - Z) at the contact, m
    "slip_velocity",  # w = v_T - dY^T/dt, mean over the sample, m/s
    "contact_fraction",  # fraction of sub-steps in contact
    "energy_modal_kinetic",  # kinetic part of energy_modal, J: half the vibration's energy on average, and no
    # static deflection (a pattern turning at Omega has (n Omega / omega_n)^2 of it, about 1e-5)
)
N_DIAG = len(DIAG_NAMES)
(
    D_VR,
    D_VT,
    D_VR_CONV,
    D_VT_CONV,
    D_FR,
    D_FT,
    D_PF,
    D_PMD,
    D_PCD,
    D_PPUSH,
    D_PML,
    D_EMODAL,
    D_EPUJA,
    D_Z,
    D_DELTA,
    D_SLIP,
    D_CONTACT,
    D_EKIN,
) = range(N_DIAG)

# --- status codes returned by the kernel -------------------------------------
STATUS_OK = 0
STATUS_RESET = 1  # the voice went unstable; it was muted and reset

#: below this modal energy (J) a bowl is set exactly at rest: its rim then moves at about 1e-14 m/s,
#: some 200 dB below a loud bowl, and a ring left to decay would otherwise reach subnormal numbers
#: within minutes, which make every step about 15 times as slow
E_REST_J = 1e-30


def _compiled_layout():
    from numba import njit

    return njit(inline="always")(state_layout)


#: :func:`state_layout` for compiled code
state_layout_jit = _compiled_layout()

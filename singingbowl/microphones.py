"""A stereo microphone pair in front of the bowl: where each capsule hears it from, and how loud.

Derivation (``docs/physics.md``, section "Microphones"): a rim whose radial velocity is
``V cos n(phi - phi_0)`` radiates, in the far field at distance ``r``, azimuth ``phi`` and
polar angle ``theta`` from the bowl's axis (90 deg: the rim's plane), the pressure

    p = -i omega rho a h V / (2 r) * (-i)^n * J_n(k a sin theta) * cos n(phi - phi_0) * exp(i k r)   [Pa]

(the rim a band of radius ``a`` and height ``h`` of monopole elements, ``k = omega / c``).
So a capsule hears each (n,0) pattern with the azimuthal weight the rim listener has,
``cos n(phi - phi_0)``, times a gain ``J_n(k a sin theta) / r`` that depends on its distance
and height. The preset's ``radiation_weight`` gives each order's level as heard at the
reference position (:data:`REFERENCE`); a pair elsewhere scales each order by the ratio of
its ``J_n(k a sin theta) / r`` to the reference's.

A pair aimed at the bowl has its two capsules equidistant from it: they hear it with the
same delay and, for capsules angled symmetrically (XY, ORTF, NOS), the same directivity, so
the channels differ by the azimuths they hear the bowl from: ``phi_0 +- atan(s / 2 d)``
for spacing ``s`` at horizontal distance ``d``. A near-coincident pair (ORTF, 17 cm at 1.2 m:
4.05 deg each side) hears every (n,0) partial up to n = 8 nearly in phase in both channels,
so the mono sum keeps them; rim listeners 97 deg apart (the old default) heard the (2,0)
in opposite phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

SPEED_OF_SOUND = 343.0  # m/s, air at 20 C

#: spacing (m) and included angle (deg) of the usual pairs; "ab": a spaced omni pair
PAIRS = {"xy": (0.0, 90.0), "ortf": (0.17, 110.0), "nos": (0.30, 90.0), "ab": (0.40, 0.0)}


@dataclass(frozen=True)
class MicPair:
    """A stereo pair aimed at the bowl's centre.

    Attributes
    ----------
    kind : str
        "ortf" (default), "nos", "xy" or "ab" (:data:`PAIRS`): the spacing of the capsules.
    distance_m : float
        Horizontal distance from the bowl's axis to the pair's centre, m.
    height_m : float
        Height of the pair above the rim's plane, m.
    azimuth_deg : float
        Azimuth of the pair in the bowl's frame, deg (the A family's radial shape is cos n theta).
        The default, 15 deg, sits 6 deg from the default contact angle (9 deg).
    spacing_m : float, optional
        Spacing of the capsules, m (default: the kind's).
    """

    kind: str = "ortf"
    distance_m: float = 1.2
    height_m: float = 0.5
    azimuth_deg: float = 15.0
    spacing_m: float | None = None

    def __post_init__(self):
        if self.kind not in PAIRS:
            raise ValueError(f"microphone pair: must be one of {', '.join(PAIRS)}, got {self.kind!r}")
        for name, value, lo, hi in (("distance_m", self.distance_m, 0.05, 100.0),
                                    ("height_m", self.height_m, -5.0, 50.0),
                                    ("azimuth_deg", self.azimuth_deg, -180.0, 180.0)):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"microphone pair: {name} must be {lo:g} to {hi:g}, got {value!r}")
        if self.spacing_m is not None and not (math.isfinite(self.spacing_m) and 0 <= self.spacing_m <= 5):
            raise ValueError(f"microphone pair: spacing_m must be 0 to 5 m, got {self.spacing_m!r}")

    @property
    def spacing(self) -> float:
        return PAIRS[self.kind][0] if self.spacing_m is None else float(self.spacing_m)

    def geometry(self):
        """``(left_deg, right_deg, polar_deg, range_m)``: what :func:`pair_geometry` says of this pair
        (the compiled code the plugin runs too)."""
        return pair_geometry(self.spacing, self.distance_m, self.height_m, self.azimuth_deg)

    def azimuths_deg(self) -> tuple:
        """``(left, right)``: the azimuths (deg, bowl frame) from which the two capsules hear the bowl."""
        left, right, _, _ = self.geometry()
        return (left, right)

    def polar_deg(self) -> float:
        """Polar angle of the pair seen from the bowl's centre, deg (90: in the rim's plane)."""
        return self.geometry()[2]

    def range_m(self) -> float:
        """Distance from the bowl's centre to each capsule, m."""
        return self.geometry()[3]

    def mode_gains(self, bowl) -> np.ndarray:
        """Per mode of ``bowl``: the pressure this pair hears relative to the reference position,
        ``(J_n(k a sin theta) / r) / (J_n(k a sin theta_ref) / r_ref)``, the mean of the pair's
        members (for split pairs nearly one number). :func:`mode_gains_into`, as the plugin computes it."""
        _, _, polar, rng = self.geometry()
        gains = np.ones(bowl.n_modes)
        mode_gains_into(gains, np.asarray(bowl.orders, dtype=np.int64),
                        np.asarray(bowl.frequency_a_hz, dtype=np.float64),
                        np.asarray(bowl.frequency_b_hz, dtype=np.float64), 1.0, float(bowl.radius_m), polar, rng)
        return gains


@njit(cache=True, error_model="numpy")
def pair_geometry(spacing_m, distance_m, height_m, azimuth_deg):
    """Where a pair aimed at the bowl's centre hears it from: ``(left_deg, right_deg, polar_deg, range_m)``.

    The capsules, ``spacing_m`` apart at ``distance_m`` (m) from the bowl's axis and ``height_m`` (m)
    above the rim's plane, centred on azimuth ``azimuth_deg`` (deg), hear the bowl from the azimuths
    ``azimuth_deg -+ atan(spacing / 2 distance)`` (deg), at the polar angle ``atan2(distance, height)``
    (deg; 90: in the rim's plane) and the range ``sqrt(distance^2 + height^2 + (spacing / 2)^2)`` (m).
    Compiled, and the one place they are computed: ``render --mic`` and the plugin's microphone
    parameters agree to the bit."""
    half = math.degrees(math.atan2(0.5 * spacing_m, distance_m))
    polar = math.degrees(math.atan2(distance_m, height_m))
    rng = math.sqrt(distance_m ** 2 + height_m ** 2 + (0.5 * spacing_m) ** 2)
    return azimuth_deg - half, azimuth_deg + half, polar, rng


@njit(cache=True, error_model="numpy")
def bessel_j(n, x):
    """The Bessel function of the first kind of integer order ``n >= 0``, ``J_n(x)`` for ``x >= 0``.

    Miller's backward recurrence ``J_(k-1) = (2 k / x) J_k - J_(k+1)`` from an order well above
    ``max(n, x)``, normalised by ``J_0 + 2 (J_2 + J_4 + ...) = 1`` and rescaled on the way against
    overflow: accurate to a few units in the last place of the largest ``J_k`` (``tests/test_listener.py``
    checks it against SciPy's ``jv``), with no table and no allocation, so that the plugin computes the
    microphones' gains at a preset load as ``render`` does."""
    if x == 0.0:
        return 1.0 if n == 0 else 0.0
    top = max(n, int(x)) + 20 + int(math.sqrt(40.0 * max(n, int(x) + 1)))
    top += top % 2  # even: the normalisation sums the even orders
    bj_next = 0.0
    bj = 1.0e-300
    total = 0.0
    result = 0.0
    for k in range(top, 0, -1):
        bj_prev = 2.0 * k / x * bj - bj_next  # J_(k-1), unnormalised
        bj_next = bj
        bj = bj_prev
        if abs(bj) > 1.0e250:  # rescale what the normalisation and the result hold
            bj *= 1.0e-250
            bj_next *= 1.0e-250
            total *= 1.0e-250
            result *= 1.0e-250
        if k - 1 == n:
            result = bj
        if (k - 1) % 2 == 0 and k - 1 > 0:
            total += bj
    if n == 0:
        result = bj
    return result / (bj + 2.0 * total)


@njit(cache=True, error_model="numpy")
def _pressure(order, freq_hz, radius_m, polar_deg, range_m):
    # |J_n(k a sin theta)| / r: what a capsule hears of an (n,0) rim pattern, up to the common factors
    k = 2.0 * math.pi * freq_hz / SPEED_OF_SOUND
    return abs(bessel_j(order, k * radius_m * math.sin(math.radians(polar_deg)))) / range_m


@njit(cache=True, error_model="numpy")
def mode_gains_into(gains, orders, freq_a_hz, freq_b_hz, scale, radius_m, polar_deg, range_m):
    """Multiply ``gains[i]`` (per mode) by what a pair at ``polar_deg`` (deg) and ``range_m`` (m) hears of
    mode ``i`` relative to the reference pair (:data:`REFERENCE`): the mean over the A and B members
    (frequencies ``freq_a_hz * scale``, ``freq_b_hz * scale``, Hz) of ``(J_n(k a sin theta) / r) /
    (J_n(k a sin theta_ref) / r_ref)`` (0 where the reference hears nothing), for a rim of radius
    ``radius_m`` (m). At the reference position the factor is 1 exactly. Modes whose gain is 0 are
    left alone (padding modes)."""
    for i in range(gains.shape[0]):
        if gains[i] == 0.0:
            continue
        g = 0.0
        for f in range(2):
            hz = (freq_a_hz[i] if f == 0 else freq_b_hz[i]) * scale
            ref = _pressure(orders[i], hz, radius_m, _REF_POLAR_DEG, _REF_RANGE_M)
            if ref > 0.0:
                g += _pressure(orders[i], hz, radius_m, polar_deg, range_m) / ref
        gains[i] *= 0.5 * g


REFERENCE = MicPair()  # where the presets' radiation weights give the balance heard
_, _, _REF_POLAR_DEG, _REF_RANGE_M = pair_geometry(REFERENCE.spacing, REFERENCE.distance_m, REFERENCE.height_m,
                                                   REFERENCE.azimuth_deg)


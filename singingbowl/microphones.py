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

    def azimuths_deg(self) -> tuple:
        """``(left, right)``: the azimuths (deg, bowl frame) from which the two capsules hear the bowl."""
        half = math.degrees(math.atan2(0.5 * self.spacing, self.distance_m))
        return (self.azimuth_deg - half, self.azimuth_deg + half)

    def polar_deg(self) -> float:
        """Polar angle of the pair seen from the bowl's centre, deg (90: in the rim's plane)."""
        return math.degrees(math.atan2(self.distance_m, self.height_m))

    def range_m(self) -> float:
        """Distance from the bowl's centre to each capsule, m."""
        return math.sqrt(self.distance_m ** 2 + self.height_m ** 2 + (0.5 * self.spacing) ** 2)

    def mode_gains(self, bowl) -> np.ndarray:
        """Per mode of ``bowl``: the pressure this pair hears relative to the reference position,
        ``(J_n(k a sin theta) / r) / (J_n(k a sin theta_ref) / r_ref)``, the mean of the pair's
        members (for split pairs nearly one number)."""
        return 0.5 * (_gain(self, bowl, bowl.frequency_a_hz) + _gain(self, bowl, bowl.frequency_b_hz))


REFERENCE = MicPair()  # where the presets' radiation weights give the balance heard


def _pressure(pair, bowl, freqs):
    from scipy.special import jv

    n = np.asarray(bowl.orders, dtype=np.float64)
    k = 2 * np.pi * np.asarray(freqs, dtype=np.float64) / SPEED_OF_SOUND
    x = k * bowl.radius_m * math.sin(math.radians(pair.polar_deg()))
    return np.abs(jv(n, x)) / pair.range_m()


def _gain(pair, bowl, freqs):
    ref = _pressure(REFERENCE, bowl, freqs)
    here = _pressure(pair, bowl, freqs)
    return np.where(ref > 0, here / np.where(ref > 0, ref, 1.0), 0.0)

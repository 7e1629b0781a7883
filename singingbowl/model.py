"""Bowl and puja descriptions: the physical parameters of the model.

A :class:`Bowl` is a set of modal pairs (families A and B, Eq. 3 of the seed
paper) of circumferential orders ``n``; a :class:`Puja` is a rigid mass with a
penalty contact and a friction law. Both are immutable and validated on
construction, so that an invalid value is reported where it was given.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from .integrator import step_coefficients
from .layout import C_DAMP, C_MASS, C_STIFF, N_COEF_ROWS


def _as_array(name, value, n=None):
    arr = np.array(value, dtype=np.float64).reshape(-1)
    if n is not None and arr.size == 1:
        arr = np.full(n, arr[0])
    if n is not None and arr.size != n:
        raise ValueError(f"{name}: expected {n} values (one per mode), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: values must be finite, got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class Bowl:
    """A singing bowl as a set of (n, 0) modal pairs.

    Parameters
    ----------
    name : str
        Identifier (preset name).
    radius_m : float
        Rim radius R, m (> 0). The contact point travels at Omega = v_T / R.
    orders : sequence of int
        Circumferential orders n (>= 2, strictly ascending).
    frequency_a_hz, frequency_b_hz : sequence of float
        Natural frequencies of families A (radial shape cos n theta) and B
        (sin n theta), Hz (> 0).
    damping_a, damping_b : sequence of float
        Modal damping ratios zeta, ``0 <= zeta < 1``.
    mass_a_kg, mass_b_kg : sequence of float
        Modal masses for a unit radial rim amplitude, kg (> 0).
    radiation_weight : sequence of float
        Relative weight of each mode order in what a listener hears (1).
    mass_kg : float
        Total mass of the bowl, kg (documentation and scaling only).
    source : str
        Where the numbers come from.
    thickness_m : float
        Wall thickness near the rim, m (scaling and the water-fill law).
    fill_level : float
        Water fill the frequencies and damping already include (0 empty to 1 full).
    play_puja, play_force_n, play_speed_m_per_s : str, float, float
        How to rub this bowl so that its (2,0) sings (a preset's ``[play]``
        table): the puja preset, the normal force (N) and the speed (m/s) that
        ``render``, the MIDI map and an OSC press use unless told otherwise.
    play_sung_hz : float
        The frequency this bowl sings at when rubbed so, Hz (measured in the
        time domain at the default listeners: the power-weighted mean
        frequency of the (2,0) band; the puja's loading and the split pull it
        off the mean of the pair); the MIDI map tunes rubbed notes by it.
        NaN: unknown.
    play_strike_hz : float
        The pitch heard of a strike's (2,0) pair at the default contact angle
        and listeners, Hz (measured likewise: friction during the impact
        shifts the balance of the two members a little from the impulse
        estimate); the MIDI map tunes struck notes by it. NaN: unknown.
    play_rub_tuning : tuple
        ``(shifts, cents)``: how far, in cents, the bowl transposed by each
        shift (semitones) sings from ``play_sung_hz`` times the transposition
        (measured; empty: none). The MIDI map corrects rubbed notes by it.
    """

    name: str
    radius_m: float
    orders: tuple
    frequency_a_hz: np.ndarray
    frequency_b_hz: np.ndarray
    damping_a: np.ndarray
    damping_b: np.ndarray
    mass_a_kg: np.ndarray
    mass_b_kg: np.ndarray
    radiation_weight: np.ndarray = None
    mass_kg: float = float("nan")
    source: str = ""
    description: str = ""
    thickness_m: float = float("nan")
    fill_level: float = 0.0
    play_puja: str = "soft"
    play_force_n: float = 3.0
    play_speed_m_per_s: float = 0.3
    play_sung_hz: float = float("nan")
    play_strike_hz: float = float("nan")
    play_rub_tuning: tuple = ()

    def __post_init__(self):
        orders = tuple(int(n) for n in self.orders)
        if len(orders) == 0:
            raise ValueError("orders: at least one mode order is needed")
        if any(n < 2 for n in orders) or any(b <= a for a, b in zip(orders, orders[1:])):
            raise ValueError(f"orders: need integers >= 2, strictly ascending, got {list(orders)}")
        n = len(orders)
        object.__setattr__(self, "orders", orders)
        for key in ("frequency_a_hz", "frequency_b_hz", "damping_a", "damping_b", "mass_a_kg", "mass_b_kg"):
            object.__setattr__(self, key, _as_array(key, getattr(self, key), n))
        weight = np.ones(n) if self.radiation_weight is None else self.radiation_weight
        object.__setattr__(self, "radiation_weight", _as_array("radiation_weight", weight, n))
        if not self.radius_m > 0:
            raise ValueError(f"radius_m: must be > 0 m, got {self.radius_m!r}")
        for key in ("frequency_a_hz", "frequency_b_hz", "mass_a_kg", "mass_b_kg"):
            if np.any(getattr(self, key) <= 0):
                raise ValueError(f"{key}: must be > 0, got {getattr(self, key).tolist()}")
        for key in ("damping_a", "damping_b"):
            z = getattr(self, key)
            if np.any(z < 0) or np.any(z >= 1):
                raise ValueError(f"{key}: damping ratio must be in [0, 1), got {z.tolist()}")

    @property
    def n_modes(self) -> int:
        """Number of mode pairs N."""
        return len(self.orders)

    def symmetric(self) -> "Bowl":
        """The same bowl with A and B made equal (means of the two): no split."""
        def mean(a, b):
            return 0.5 * (a + b)

        return replace(
            self,
            frequency_a_hz=mean(self.frequency_a_hz, self.frequency_b_hz),
            frequency_b_hz=mean(self.frequency_a_hz, self.frequency_b_hz),
            damping_a=mean(self.damping_a, self.damping_b),
            damping_b=mean(self.damping_a, self.damping_b),
            mass_a_kg=mean(self.mass_a_kg, self.mass_b_kg),
            mass_b_kg=mean(self.mass_a_kg, self.mass_b_kg),
        )

    def coefficients(self, h: float) -> np.ndarray:
        """Kernel coefficient array for a sub-step ``h`` (s).

        Returns
        -------
        np.ndarray [shape=(2, 9, N)]
            Per family: exact-step coefficients (see
            :func:`singingbowl.integrator.step_coefficients`), then modal
            mass (kg), damping c = 2 m omega zeta (N s/m), stiffness
            k = m omega^2 (N/m).
        """
        coef = np.empty((2, N_COEF_ROWS, self.n_modes))
        for fam, (f, z, m) in enumerate(
            ((self.frequency_a_hz, self.damping_a, self.mass_a_kg),
             (self.frequency_b_hz, self.damping_b, self.mass_b_kg))
        ):
            omega = 2 * np.pi * f
            coef[fam, :6] = step_coefficients(omega, z, m, h)
            coef[fam, C_MASS] = m
            coef[fam, C_DAMP] = 2 * m * omega * z
            coef[fam, C_STIFF] = m * omega**2
        return coef


@njit(cache=True, error_model="numpy")
def semitone_ratio(semitones):
    """The frequency ratio of a transposition by ``semitones``, 2^(s/12). Compiled, and the one place it is
    computed for a bowl's modes (a transposed bowl's in Python, a preset load's in the MIDI map): LLVM
    computes ``2.0 ** x`` as exp2, which differs from CPython's pow in the last bit for about one shift in
    a thousand."""
    return 2.0 ** (semitones / 12.0)


@njit(cache=True, error_model="numpy")
def audible_limit_hz(fraction_of_nyquist, sample_rate):
    """The highest mode frequency heard at ``sample_rate`` (Hz): ``fraction_of_nyquist`` of the
    Nyquist frequency, Hz."""
    return fraction_of_nyquist * 0.5 * sample_rate


@njit(cache=True, error_model="numpy")
def silence_above(weights, frequency_a_hz, frequency_b_hz, scale, limit_hz):
    """Set to 0, in place, the radiation weight of every mode pair whose higher frequency, times
    ``scale`` (a transposition), is above ``limit_hz`` (Hz). :meth:`Listener.mode_weights` and the
    MIDI map's preset loads (at the instrument's rate) call it. (``max(a, b) * scale`` is
    ``max(a * scale, b * scale)`` to the bit, for ``scale > 0``.)"""
    for i in range(weights.shape[0]):
        if max(frequency_a_hz[i], frequency_b_hz[i]) * scale > limit_hz:
            weights[i] = 0.0


@dataclass(frozen=True)
class Puja:
    """A rigid puja (stick): mass, penalty contact and friction law.

    Parameters
    ----------
    name : str
        Identifier (preset name).
    mass_kg : float
        Mass m, kg (> 0).
    contact_stiffness_n_per_m : float
        Penalty stiffness K_c, N/m (> 0).
    contact_damping_n_s_per_m : float
        Penalty damping C_c, N s/m (>= 0).
    mu_s, mu_d : float
        Static and asymptotic dynamic friction coefficients, ``0 <= mu_D <= mu_S``.
    v0_m_per_s : float
        Decay speed of the friction coefficient, m/s (> 0).
    eps_m_per_s : float
        Regularisation speed of pseudo-adherence, m/s (> 0).
    """

    name: str
    mass_kg: float
    contact_stiffness_n_per_m: float
    contact_damping_n_s_per_m: float
    mu_s: float
    mu_d: float
    v0_m_per_s: float
    eps_m_per_s: float = 1e-4
    source: str = ""
    description: str = ""

    def __post_init__(self):
        checks = (
            ("mass_kg", self.mass_kg > 0, "> 0 kg"),
            ("contact_stiffness_n_per_m", self.contact_stiffness_n_per_m > 0, "> 0 N/m"),
            ("contact_damping_n_s_per_m", self.contact_damping_n_s_per_m >= 0, ">= 0 N s/m"),
            ("mu_d", self.mu_d >= 0, ">= 0"),
            ("mu_s", self.mu_s >= self.mu_d, ">= mu_d"),
            ("v0_m_per_s", self.v0_m_per_s > 0, "> 0 m/s"),
            ("eps_m_per_s", self.eps_m_per_s > 0, "> 0 m/s"),
        )
        for key, ok, allowed in checks:
            value = getattr(self, key)
            if not (ok and np.isfinite(value)):
                raise ValueError(f"{key}: must be {allowed}, got {value!r}")


@dataclass(frozen=True)
class Listener:
    """What the output channels hear: a microphone pair in front of the bowl (the default), or
    listeners at azimuths on the rim.

    Azimuths are in the bowl's frame (the A family's radial shape is cos n theta). Each
    channel hears the radial rim velocity at its azimuth, weighted per mode by the bowl's
    ``radiation_weight`` (and, for a pair away from the reference position, by the pressure
    it hears of each order there: :mod:`singingbowl.microphones`); see ``docs/physics.md``.
    Modes above ``max_fraction_of_nyquist`` of the output Nyquist frequency are left out to
    avoid aliasing.

    The default: an ORTF pair 1 m from the bowl's axis, 0.5 m above the rim, at 14.5 deg
    (5.5 deg from the default contact angle of 9 deg), which hears the bowl from 9.6 and
    19.4 deg: for the default strike and rub of every factory bowl, each (n,0) partial up to
    n = 8 keeps its level in the mono sum (within 3 dB of the channels' mean), is heard in
    both channels within 20 dB of its best azimuth, and the channels differ (correlation
    0.76-0.98), ``docs/sound/stereo.md``. ``Listener(azimuths_deg=(-27, 70))``: the old rim
    listeners (97 deg apart: the (2,0) in opposite phase, 18 dB lost in mono).

    Parameters
    ----------
    azimuths_deg : tuple of float, optional
        Rim listeners, one per channel (deg); default: those of ``mic``.
    mic : MicPair, optional
        The microphone pair (default :class:`singingbowl.microphones.MicPair`); ignored when
        ``azimuths_deg`` is given.
    """

    azimuths_deg: tuple = None
    max_fraction_of_nyquist: float = 0.95
    mic: object = None

    def __post_init__(self):
        from .microphones import MicPair

        if self.azimuths_deg is None:
            mic = self.mic if self.mic is not None else MicPair()
            object.__setattr__(self, "mic", mic)
            object.__setattr__(self, "azimuths_deg", mic.azimuths_deg())
        else:
            object.__setattr__(self, "azimuths_deg", tuple(float(a) for a in self.azimuths_deg))
            object.__setattr__(self, "mic", None)

    def mode_weights(self, bowl: Bowl, sample_rate: float) -> np.ndarray:
        """The bowl's radiation weight per mode, 0 for modes above
        ``max_fraction_of_nyquist`` of the Nyquist frequency."""
        w = bowl.radiation_weight.copy()
        if self.mic is not None:
            w = w * self.mic.mode_gains(bowl)
        silence_above(w, np.asarray(bowl.frequency_a_hz, dtype=np.float64),
                      np.asarray(bowl.frequency_b_hz, dtype=np.float64), 1.0,
                      audible_limit_hz(self.max_fraction_of_nyquist, float(sample_rate)))
        return w

    def weights(self, bowl: Bowl, sample_rate: float):
        """Listener weight arrays ``(lis_c, lis_s)``, each (channels, N)."""
        alpha = np.deg2rad(np.asarray(self.azimuths_deg, dtype=np.float64)).reshape(-1, 1)
        n = np.asarray(bowl.orders, dtype=np.float64).reshape(1, -1)
        w = self.mode_weights(bowl, sample_rate)
        return np.ascontiguousarray(w * np.cos(n * alpha)), np.ascontiguousarray(w * np.sin(n * alpha))

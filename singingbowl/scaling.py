"""Scaling laws for bowls: size and thickness, water fill, A/B split, retuning.

Thin-shell law (Terwagne & Bush 2011, ``bowl-data.md`` section 3): ``f(n,0) R^2 / a``
is nearly constant for a bowl shape, so ``f(2,0) = C a / R^2`` with the rim
radius R and the wall thickness a. Their four Tibetan bowls give C = 390, 390,
403 and 403 Hz m; we use the mean, :data:`SHELL_CONSTANT_HZ_M` = 396.5 Hz m.

Water fill (Terwagne & Bush): ``(f0 / f_H)^2 = 1 + (alpha / 5) (rho_l R / (rho_s a)) (H/H0)^4``
with alpha = 1.25; a full bowl sounds 20-23 % lower. We apply the same factor
to every mode order (their law is for (2,0); a choice, documented).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

SHELL_CONSTANT_HZ_M = 396.5  # f(2,0) R^2 / a, mean of Terwagne & Bush's four bowls
WATER_ALPHA = 1.25  # Terwagne & Bush
RHO_WATER = 1000.0  # kg/m^3
RHO_BELL_METAL = 8700.0  # kg/m^3, high-tin bronze (estimate for the bowls' alloy)
#: damping ratio the water adds at a full bowl (estimate: no measurement in the seed
#: data; sloshing and viscous losses of the same order as a hand holding the bowl)
WATER_DAMPING_FULL = 2e-4


def thickness_from_frequency(f2_hz: float, radius_m: float) -> float:
    """Wall thickness a (m) that the thin-shell law gives for f(2,0) and R."""
    return f2_hz * radius_m**2 / SHELL_CONSTANT_HZ_M


def fill_factor(level: float, radius_m: float, thickness_m: float) -> float:
    """``f_H / f0``: how much a fill level (0 empty .. 1 full) lowers the frequencies."""
    if not 0.0 <= level <= 1.0:
        raise ValueError(f"fill level must be 0 (empty) to 1 (full), got {level!r}")
    k = (WATER_ALPHA / 5.0) * (RHO_WATER * radius_m / (RHO_BELL_METAL * thickness_m))
    return 1.0 / np.sqrt(1.0 + k * level**4)


def split_frequencies(frequency_hz, split_cents):
    """A/B frequencies of pairs split symmetrically by ``split_cents`` about ``frequency_hz``."""
    f = np.asarray(frequency_hz, dtype=np.float64)
    half = 2.0 ** (np.asarray(split_cents, dtype=np.float64) / 2400.0)
    return f / half, f * half


def scale_bowl(bowl, *, diameter_m=None, fundamental_hz=None, thickness_m=None, name=None, source=None):
    """The same bowl shape at another size and/or pitch, scaled consistently.

    Mode ratios, A/B splits (in cents) and damping ratios are kept; the rim
    radius becomes ``diameter_m / 2``; the thickness follows the thin-shell law
    for the new fundamental (``a' = a (f'/f)(R'/R)^2``); the total and modal
    masses scale with the shell's area times thickness, ``(R'/R)^2 (a'/a)``.

    Parameters
    ----------
    bowl : Bowl
    diameter_m, fundamental_hz : float, optional
        New diameter (m) and (2,0) frequency (Hz, the mean of the pair).
    thickness_m : float, optional
        The source's wall thickness, m (default: from the shell law).
    """
    r0 = bowl.radius_m
    f0 = 0.5 * (bowl.frequency_a_hz[0] + bowl.frequency_b_hz[0])
    r1 = r0 if diameter_m is None else 0.5 * float(diameter_m)
    f1 = f0 if fundamental_hz is None else float(fundamental_hz)
    if not (r1 > 0 and f1 > 0):
        raise ValueError("scale_bowl: diameter and fundamental must be > 0")
    a0 = thickness_from_frequency(f0, r0) if thickness_m is None else float(thickness_m)
    a1 = a0 * (f1 / f0) * (r1 / r0) ** 2
    k_f = f1 / f0
    k_m = (r1 / r0) ** 2 * (a1 / a0)
    return replace(
        bowl, name=name or f"{bowl.name}-scaled", radius_m=r1,
        frequency_a_hz=bowl.frequency_a_hz * k_f, frequency_b_hz=bowl.frequency_b_hz * k_f,
        mass_a_kg=bowl.mass_a_kg * k_m, mass_b_kg=bowl.mass_b_kg * k_m, mass_kg=bowl.mass_kg * k_m,
        thickness_m=a1, source=source or f"scaled from {bowl.name} (thin-shell law)",
        # the pitches heard were measured on the source bowl: unknown for this one until measured
        # (tools/choose_playing.py); its playing defaults are kept as a starting point
        play_sung_hz=float("nan"), play_strike_hz=float("nan"), play_rub_tuning=(),
    )

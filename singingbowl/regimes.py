"""What a bowl does when rubbed at one force and speed: the time-domain regime.

:func:`rub_regime` rubs a bowl for ``seconds`` (the live setting: 48 kHz, implicit
scheme, one sub-step a sample) and reads the verdict from the last ``window_s``
seconds. The quantities it reads (all measured, none assumed):

``vibration``
    RMS of the radial rim velocity at the contact (the material rate, which is
    zero in steady sliding: the static deflection turns with the puja) over the
    final window, divided by the puja speed v_T. Singing bowls saturate at
    0.02-0.2 mostly (1e-3 to 2 over the agreement study: the rim's tangential
    velocity approaches v_T and the slip falls to zero once a cycle); after a
    press that dies away it is 1e-7-1e-4. It
    beats where the sung pattern does not lock to the puja (slow speeds), so it
    only tells silent from vibrating.
``energy`` (per 50 ms block)
    The vibration's energy: twice the kinetic energy of the modes
    (``energy_modal_kinetic``), J. It has no static deflection in it (the
    deflection under the press turns with the puja at Omega, with a kinetic
    energy (n Omega / omega_n)^2 ~ 1e-5 of its strain energy) and does not beat
    as the pattern turns. The growth rate, the steadiness, the time to speak
    are read from it.
``growth_rate``
    Half the slope of the log of the energy over the last third of the run,
    1/s: the time domain's growth rate of the amplitude (the linear check's
    units).
``steadiness``
    Coefficient of variation of the energy over the final window: 0.001-0.05
    (mostly 0.002-0.02) in a steady song, 0.05-1 while it settles or when it is
    irregular.
``contact_fraction``
    Fraction of the sub-steps of the final window with the puja on the rim.

``wander``
    RMS of the log of the energy about that fit: small (< 0.1) for a clean
    exponential rise or decay, 0.3 and more for a song with no steady state.
``rise``
    The energy of the final window over the largest energy of the first 0.5 s
    (the ring of the touch): above 1 the vibration grew out of the touch.

The regimes, in the order they are decided (thresholds in :class:`RegimeThresholds`):

- ``chatter``: the puja leaves the rim (contact fraction < ``contact``);
- ``silent``: the touch's ring dies away: the amplitude decays cleanly (growth
  rate < -``growth_per_s``, wander < ``wander``) and is below the touch's ring
  (rise < 1), or the vibration
  is below ``silent_vibration`` and does not grow (growth rate <=
  ``growth_per_s``);
- ``sings``: steady (steadiness < ``steady_cv``);
- ``settling``: it sings, but its level is not yet steady after ``seconds``:
  the amplitude still grows, or decays towards its steady level after an
  overshoot (|growth rate| > ``growth_per_s``, cleanly: wander < ``wander``);
  a longer run gives the level;
- ``irregular``: it vibrates, in contact, but neither steady nor settling.

Per point also: the mode order n and frequency (Hz) of the dominant peak
heard in the final window (the nearest pair in log frequency), the steady
level heard (dB re 1 m/s, mean power of the default stereo listeners) and the
time to speak (s: for ``sings``, from when the energy stays within 6 dB
(in amplitude) of its steady level, 0 when the touch's own ring is that loud
already; for ``chatter`` and ``irregular``, when it first comes within 6 dB of
its final level; NaN for ``silent`` and ``settling``).

The rate: :func:`map_sample_rate` runs a bowl at 24 kHz where every mode is
below a quarter of it (Bowl 2: 5.6 kHz), else at 48 kHz (the live rate). The
measured agreement of the regimes at 24 and 48 kHz is in ``docs/maps.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import pair_bands
from .layout import D_CONTACT, D_EKIN, D_VR
from .model import Bowl, Puja
from .simulate import Run

REGIMES = ("silent", "sings", "settling", "chatter", "irregular")
SILENT, SINGS, SETTLING, CHATTER, IRREGULAR = range(len(REGIMES))


@dataclass(frozen=True)
class RegimeThresholds:
    """The measured thresholds that separate the regimes (see the module's docstring and
    ``docs/maps.md``, where the distributions they were read from are shown)."""

    window_s: float = 2.0  # the final window that the verdict is read from, s
    silent_vibration: float = 1e-3  # vibration (RMS rim velocity at the contact / v_T) below which it is silent
    growth_per_s: float = 0.02  # amplitude growth rate above which it still grows, 1/s
    steady_cv: float = 0.05  # steadiness (CV of the vibration's energy) below which it is steady
    contact: float = 0.99  # contact fraction below which the puja chatters
    wander: float = 0.25  # RMS of the log energy about its trend above which a decay or a rise is not clean


FEATURES = ("regime", "order", "frequency_hz", "level_db", "speak_s", "contact_fraction", "growth_rate",
            "steadiness", "vibration", "rise", "wander", "unstable")


def map_sample_rate(bowl: Bowl) -> float:
    """The rate a map rubs ``bowl`` at, Hz: 24 kHz where every mode of the bowl is below a
    quarter of it, else 48 kHz (the live rate)."""
    top = max(float(np.max(bowl.frequency_a_hz)), float(np.max(bowl.frequency_b_hz)))
    return 24000.0 if top < 0.25 * 24000.0 else 48000.0


def rub_regime(bowl: Bowl, puja: Puja, side: str, force_n: float, speed_m_per_s: float, seconds: float = 6.0,
               sample_rate: float = 48000.0, thresholds: RegimeThresholds = RegimeThresholds()) -> dict:
    """Rub ``bowl`` with ``puja`` on ``side`` at ``force_n`` (N) and ``speed_m_per_s`` (m/s) for
    ``seconds`` (s) and return the regime and the quantities of :data:`FEATURES`
    (``regime`` is an index into :data:`REGIMES`)."""
    th = thresholds
    if seconds < 2 * th.window_s:
        raise ValueError(f"seconds: at least twice the final window ({2 * th.window_s:g} s), got {seconds!r}")
    run = Run(bowl, puja, side=side, force=force_n, speed=speed_m_per_s, duration=seconds, sample_rate=sample_rate)
    block = max(1, int(round(0.05 * sample_rate)))
    n_blocks = run.n // block
    vib, energy, contact = np.zeros(n_blocks), np.zeros(n_blocks), np.zeros(n_blocks)
    tail_len = int(round(th.window_s * sample_rate))
    tail_from = run.n - tail_len
    tail = np.zeros((run.engine.n_channels, tail_len))
    k = 0
    for start, stop, out, diag in run.blocks(block, diagnostics=True):
        if k < n_blocks:
            vib[k] = np.sqrt(np.mean(diag[D_VR] ** 2))
            energy[k] = 2.0 * diag[D_EKIN].mean()  # the vibration's energy: twice its kinetic part
            contact[k] = diag[D_CONTACT].mean()
        if stop > tail_from:
            lo = max(start, tail_from)
            tail[:, lo - tail_from:stop - tail_from] = out[:, lo - start:]
        k += 1
    t = (np.arange(n_blocks) + 0.5) * block / sample_rate
    final = t >= seconds - th.window_s
    speed = max(abs(speed_m_per_s), 1e-9)
    vibration = float(vib[final].mean() / speed)
    third = t >= seconds * 2 / 3
    log_e = np.log(energy[third] + 1e-300)
    slope, intercept = np.polyfit(t[third], log_e, 1)
    growth = 0.5 * float(slope)  # amplitude rate
    wander = float(np.sqrt(np.mean((log_e - (slope * t[third] + intercept)) ** 2)))
    steadiness = float(energy[final].std() / max(energy[final].mean(), 1e-300))
    contact_fraction = float(contact[final].mean())
    touch = energy[t < 0.5].max() if np.any(t < 0.5) else energy[0]
    rise = float(energy[final].mean() / max(touch, 1e-300))
    if not np.all(np.isfinite(tail)) or run.unstable:
        regime = IRREGULAR
    elif contact_fraction < th.contact:
        regime = CHATTER
    elif (growth < -th.growth_per_s and rise < 1.0 and wander < th.wander) or (
            vibration < th.silent_vibration and growth <= th.growth_per_s):
        regime = SILENT
    elif steadiness < th.steady_cv:
        regime = SINGS
    elif abs(growth) > th.growth_per_s and wander < th.wander:
        regime = SETTLING
    else:
        regime = IRREGULAR
    order, frequency = _dominant_pair(bowl, tail, sample_rate)
    power = float(np.mean(tail ** 2))
    level_db = 10 * np.log10(power) if power > 0 else -np.inf
    speak = np.nan
    quarter = energy[final].mean() / 4  # 6 dB below in amplitude
    if regime == SINGS:  # it speaks from when it stays within 6 dB of its steady level
        below = np.flatnonzero(energy < quarter)
        speak = float((below[-1] + 1) * block / sample_rate) if below.size else 0.0
    elif regime in (CHATTER, IRREGULAR):  # no steady level: when it first comes within 6 dB
        speak = float(np.argmax(energy >= quarter) * block / sample_rate)
    return {"regime": regime, "order": int(order), "frequency_hz": float(frequency), "level_db": float(level_db),
            "speak_s": speak, "contact_fraction": contact_fraction, "growth_rate": growth,
            "steadiness": steadiness, "vibration": vibration, "rise": rise, "wander": wander,
            "unstable": bool(run.unstable)}


def _dominant_pair(bowl, tail, sample_rate):
    """``(order, frequency Hz)`` of the strongest peak of the listeners' summed power spectrum
    between the lowest pair band's lower edge and the highest's upper edge."""
    window = np.hanning(tail.shape[1])
    power = (np.abs(np.fft.rfft(tail * window, axis=1)) ** 2).sum(axis=0)
    freqs = np.fft.rfftfreq(tail.shape[1], 1.0 / sample_rate)
    lo, hi = pair_bands(bowl)
    band = (freqs >= lo[0]) & (freqs < min(hi[-1], 0.5 * sample_rate))
    if not band.any() or not np.any(power[band] > 0):
        return 0, float("nan")
    i = int(np.argmax(np.where(band, power, -1.0)))
    f = float(freqs[i])
    if 0 < i < len(power) - 1:  # parabolic interpolation of the log peak
        a, b, c = np.log(power[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        if den < 0:
            f += 0.5 * (a - c) / den * (freqs[1] - freqs[0])
    centres = 0.5 * (np.asarray(bowl.frequency_a_hz) + np.asarray(bowl.frequency_b_hz))
    return int(bowl.orders[int(np.argmin(np.abs(np.log(f / centres))))]), f

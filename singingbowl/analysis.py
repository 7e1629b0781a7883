"""Analysis of simulated signals: envelopes, growth rates, spectra, beating."""

from __future__ import annotations

import numpy as np


def rms_envelope(x, sample_rate, window_s=0.02):
    """RMS of ``x`` over consecutive windows.

    Returns
    -------
    (np.ndarray, np.ndarray)
        Window centre times (s) and RMS values (units of ``x``).
    """
    m = max(1, int(round(window_s * sample_rate)))
    k = len(x) // m
    frames = np.asarray(x[: k * m], dtype=np.float64).reshape(k, m)
    t = (np.arange(k) + 0.5) * m / sample_rate
    return t, np.sqrt(np.mean(frames**2, axis=1))


def fit_rate(t, env, t_start, t_stop):
    """Least-squares slope of ``log(env)`` over ``[t_start, t_stop]``, 1/s."""
    sel = (t >= t_start) & (t <= t_stop) & (env > 0)
    if sel.sum() < 3:
        raise ValueError("fit_rate: fewer than 3 points in the window")
    slope, _ = np.polyfit(t[sel], np.log(env[sel]), 1)
    return float(slope)


def growth_rate(x, sample_rate, *, window_s=0.02, t_start=None, t_stop=None, lo=3.0, hi=0.2):
    """Exponential growth (or decay) rate of the amplitude of ``x``, 1/s.

    With ``t_start``/``t_stop`` the fit is over that window. Otherwise, for a
    signal that grows, the fit runs from when the envelope first exceeds
    ``lo`` times its smallest value after the first 0.2 s (the floor left by
    the touch-down transient), to when it first reaches ``hi`` times its
    maximum: the exponential phase between the
    start-up transient and saturation.
    """
    if t_start is None or t_stop is None:
        t_start, t_stop = growth_window(x, sample_rate, window_s=window_s, lo=lo, hi=hi)
    t, env = rms_envelope(x, sample_rate, window_s)
    return fit_rate(t, env, t_start, t_stop)


def growth_window(x, sample_rate, *, window_s=0.02, lo=3.0, hi=0.2):
    """The ``(t_start, t_stop)`` window that :func:`growth_rate` fits, s."""
    t, env = rms_envelope(x, sample_rate, window_s)
    late = t > 0.2
    floor = env[late].min()
    i_floor = int(np.argmax(late & (env <= floor)))
    idx = np.arange(len(env))
    i_lo = int(np.argmax((idx > i_floor) & (env > lo * floor)))
    i_hi = int(np.argmax((idx > i_lo) & (env >= hi * env.max())))
    if i_hi <= i_lo + 3:
        raise ValueError("growth_rate: no exponential growth phase found")
    return float(t[i_lo]), float(t[i_hi])


def saturation_time(x, sample_rate, fraction=0.9, window_s=0.02):
    """First time (s) at which the RMS envelope reaches ``fraction`` of its final level
    (the mean over the last 10 % of the signal)."""
    t, env = rms_envelope(x, sample_rate, window_s)
    final = env[-max(1, len(env) // 10):].mean()
    idx = np.argmax(env >= fraction * final)
    return float(t[idx])


def dominant_frequency(x, sample_rate, f_lo=20.0):
    """Frequency (Hz) of the largest spectral peak above ``f_lo``, refined by
    parabolic interpolation of the log magnitude of a Hann-windowed FFT."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n)))
    f = np.fft.rfftfreq(n, 1 / sample_rate)
    spec[f < f_lo] = 0
    k = int(np.argmax(spec))
    if 0 < k < len(spec) - 1:
        a, b, c = np.log(spec[k - 1:k + 2] + 1e-300)
        k = k + 0.5 * (a - c) / (a - 2 * b + c)
    return float(k * sample_rate / n)


def band_envelope(x, sample_rate, f_lo, f_hi):
    """Envelope of the part of ``x`` between ``f_lo`` and ``f_hi`` (Hz): the
    magnitude of its analytic signal (FFT band mask), in the units of ``x``."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    spec = np.fft.fft(x)
    f = np.fft.fftfreq(n, 1 / sample_rate)
    mask = (f > f_lo) & (f < f_hi)
    return np.abs(np.fft.ifft(np.where(mask, 2 * spec, 0)))


def band_power(x, sample_rate, f_lo, f_hi):
    """Mean power of the part of ``x`` between ``f_lo`` and ``f_hi`` (Hz), units of x squared."""
    x = np.asarray(x, dtype=np.float64)
    spec = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(len(x), 1 / sample_rate)
    sel = (f > f_lo) & (f < f_hi)
    return float(2 * spec[sel].sum() / len(x) ** 2)


def band_centroid(x, sample_rate, f_lo, f_hi):
    """Power-weighted mean frequency (Hz) of ``x`` between ``f_lo`` and ``f_hi``:
    the pitch a listener hears of a beating pair (the time average of the
    instantaneous frequency weighted by the squared envelope)."""
    x = np.asarray(x, dtype=np.float64)
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    f = np.fft.rfftfreq(len(x), 1 / sample_rate)
    sel = (f > f_lo) & (f < f_hi)
    return float((spec[sel] * f[sel]).sum() / spec[sel].sum())


def beat_frequency(x, sample_rate, carrier_hz, f_max=20.0, band=None):
    """Frequency (Hz) of the amplitude modulation of ``x`` around ``carrier_hz``.

    The envelope is the magnitude of the analytic signal after a band-pass
    round the carrier (FFT mask ``band = (f_lo, f_hi)``, default +-30 %); the
    dominant frequency of its logarithm, less a quadratic trend (the decay of
    a strike, the growth of a rub), is returned.
    """
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    f_lo, f_hi = band if band is not None else (0.7 * carrier_hz, 1.3 * carrier_hz)
    env = band_envelope(x, sample_rate, f_lo, f_hi)
    # the modulation of the log envelope about its trend (a decay or growth)
    t = np.arange(n) / sample_rate
    log_env = np.log(env + 1e-30 * env.max() + 1e-300)
    detrended = log_env - np.polyval(np.polyfit(t, log_env, 2), t)
    env_spec = np.abs(np.fft.rfft(detrended * np.hanning(n)))
    fe = np.fft.rfftfreq(n, 1 / sample_rate)
    env_spec[(fe < 0.2) | (fe > f_max)] = 0
    k = int(np.argmax(env_spec))
    if 0 < k < len(env_spec) - 1:
        a, b, c = np.log(env_spec[k - 1:k + 2] + 1e-300)
        k = k + 0.5 * (a - c) / (a - 2 * b + c)
    return float(k * sample_rate / n)


def pair_bands(bowl):
    """``(lo, hi)``: the frequency band of each mode pair of a bowl, halfway to its
    neighbours' pair frequencies (the first from half its own, the last to 1.2 times), Hz."""
    f = 0.5 * (bowl.frequency_a_hz + bowl.frequency_b_hz)
    lo = np.concatenate([[0.5 * f[0]], 0.5 * (f[1:] + f[:-1])])
    hi = np.concatenate([0.5 * (f[1:] + f[:-1]), [1.2 * f[-1]]])
    return lo, hi


def heard_pitch(channels, sample_rate, f_lo, f_hi):
    """The pitch heard in a band, Hz: the power-weighted mean frequency (:func:`band_centroid`),
    weighted over the channels by their power in the band. A struck pair beats about it;
    a sung pattern turning with the puja is heard as two sidebands about it."""
    channels = np.atleast_2d(channels)
    powers = [band_power(ch, sample_rate, f_lo, f_hi) for ch in channels]
    return float(sum(p * band_centroid(ch, sample_rate, f_lo, f_hi) for p, ch in zip(powers, channels))
                 / sum(powers))

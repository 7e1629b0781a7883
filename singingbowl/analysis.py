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


def band_analytic(x, sample_rate, f_lo, f_hi):
    """The analytic signal of the part of ``x`` between ``f_lo`` and ``f_hi`` (Hz, FFT band mask,
    complex, the units of ``x``): :func:`band_envelope` is its magnitude."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    spec = np.fft.fft(x)
    f = np.fft.fftfreq(n, 1 / sample_rate)
    mask = (f > f_lo) & (f < f_hi)
    return np.fft.ifft(np.where(mask, 2 * spec, 0))


def windowed_pitch(channels, sample_rate, f_lo, f_hi, window_s=1.0, hop_s=None):
    """The pitch heard in a band, window by window, Hz: in each window of ``window_s`` s (one every
    ``hop_s`` s, default ``window_s``) the power-weighted mean of the instantaneous frequency of the
    band's analytic signal, taken over the whole signal so that a short window does not blur the band
    (a low note's lines a fraction of a hertz apart stay apart), weighted over the channels by their
    power. Over a window this is the power-weighted mean frequency of the window's spectrum
    (:func:`band_centroid`) without a window's leakage. A window that holds a whole number of beats
    (:func:`line_spacing`) gives the pitch heard of a beating pair exactly; one that cuts a beat short
    weighs one line more than the other. Returns ``(pitch_hz, power)`` per window (NaN where silent)."""
    channels = np.atleast_2d(np.asarray(channels, dtype=np.float64))
    n = int(round(window_s * sample_rate))
    hop = int(round((hop_s if hop_s is not None else window_s) * sample_rate))
    starts = range(0, channels.shape[1] - n + 1, hop)
    num = np.zeros(len(starts))
    den = np.zeros(len(starts))
    for ch in channels:
        z = band_analytic(ch, sample_rate, f_lo, f_hi)
        # the instantaneous frequency between samples t and t + 1, weighted by |z_t| |z_t+1|
        turn = z[1:] * np.conj(z[:-1])
        w = np.abs(turn)
        wf = w * np.angle(turn) * (sample_rate / (2 * np.pi))
        cw, cwf = np.concatenate([[0.0], np.cumsum(w)]), np.concatenate([[0.0], np.cumsum(wf)])
        for k, s in enumerate(starts):
            e = min(s + n, len(w))
            num[k] += cwf[e] - cwf[s]
            den[k] += cw[e] - cw[s]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan), den / n


def line_spacing(x, sample_rate, f_lo, f_hi, floor_db=-20.0):
    """The spacing of the spectral lines in a band, Hz: the smallest distance between the strongest
    line and the other lines within ``floor_db`` of it (a sung pattern turning with the puja: its two
    lines f +- n f_rev, 2 n f_rev apart, or a comb of them when the song is modulated). Its inverse is
    the period of the beat. NaN when the band holds one line."""
    x = np.asarray(x, dtype=np.float64)
    pad = 8 * len(x)
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x)), pad)) ** 2
    f = np.fft.rfftfreq(pad, 1 / sample_rate)
    sel = np.flatnonzero((f > f_lo) & (f < f_hi))
    s = spec[sel]
    peaks = [i for i in range(1, len(s) - 1) if s[i] >= s[i - 1] and s[i] > s[i + 1]]
    if not peaks:
        return float("nan")
    top = max(peaks, key=lambda i: s[i])
    near = [abs(f[sel[i]] - f[sel[top]]) for i in peaks if i != top and s[i] >= s[top] * 10 ** (floor_db / 10)]
    return float(min(near)) if near else float("nan")


def held_pitch(channels, sample_rate, f_lo, f_hi, speaks_db=6.0):
    """The pitch of a held note, second by second, as a listener hears it (the two lines of a turning
    pattern together).

    Parameters
    ----------
    channels : np.ndarray [shape=(channels, n)]
        The note's signals, from its start.
    sample_rate : float
        Hz.
    f_lo, f_hi : float
        The band of the note's pitch, Hz.
    speaks_db : float
        The note *speaks* at the first 1 s window within this many dB of its steady level (the
        mean power of its last 5 windows).

    Returns
    -------
    dict
        ``plain_hz``: :func:`windowed_pitch` in plain 1 s windows; ``beats_hz``: in windows of 1 s
        stretched to a whole number of beats (the lines' spacing, :func:`line_spacing`, over the second
        half of the first channel), one a second: a window that cuts a beat short weighs one line more
        than the other and swings by up to half their spacing, which is the beat, not the tuning;
        ``level_db``: power per 1 s window, dB; ``speaks``: the window it speaks in; ``beat_hz``;
        ``window_s``.
    """
    channels = np.atleast_2d(np.asarray(channels, dtype=np.float64))
    plain, power = windowed_pitch(channels, sample_rate, f_lo, f_hi, 1.0)
    level = 10 * np.log10(np.maximum(power, 1e-300))
    steady = 10 * np.log10(np.mean(power[-5:]))
    speaks = int(np.argmax(level >= steady - speaks_db))
    beat = line_spacing(channels[0, channels.shape[1] // 2:], sample_rate, f_lo, f_hi)
    window = np.ceil(beat * 1.0 - 1e-9) / beat if np.isfinite(beat) and beat > 0 else 1.0
    whole, _ = windowed_pitch(channels, sample_rate, f_lo, f_hi, window, hop_s=1.0)
    return {"plain_hz": plain, "beats_hz": whole, "level_db": level, "speaks": speaks, "beat_hz": beat,
            "window_s": window}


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

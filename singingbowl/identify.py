"""Identify a bowl's (n,0) mode pairs from a recording of a strike.

For each order the band round the mode is shifted to complex baseband and
decimated (zero-phase FIR stages), then fitted with damped complex
exponentials by the matrix-pencil method (Hua & Sarkar 1990). Two poles close
together are the A/B pair of a split mode: their frequencies, decay rates and
amplitudes come out directly, without the bias of windowed spectra, so a
split of a fraction of a hertz is resolved when the recording lasts a few
times its inverse. Damping ratio ``zeta = sigma / omega``.

The orders are found from the (2,0) mode (the strongest low peak) and the
mode ratios of real bowls: (n,0) is looked for within 15 % of
:data:`TYPICAL_RATIOS` times f(2,0) (bowls measure 1 : 2.7-3.05 : 5.0-6.0 :
7.8-9.5 ..., ``bowl-data.md``), and the strongest peak there is taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: f(n,0)/f(2,0) for n = 2..11, middle of the measured bowls (Inacio Bowls 1-4)
TYPICAL_RATIOS = np.array([1.0, 2.8, 5.2, 8.2, 11.7, 15.8, 20.3, 25.5, 30.8, 36.5])


@dataclass
class ModeFit:
    """One identified (n,0) order.

    Attributes
    ----------
    order : int
    frequency_a_hz, frequency_b_hz : float
        The pair (equal when no split was found), Hz.
    damping_a, damping_b : float
        Damping ratios.
    level_db : float
        Amplitude at the start of the fit window, dB relative to the strongest order.
    split_resolved : bool
        Whether two poles were found.
    """

    order: int
    frequency_a_hz: float
    frequency_b_hz: float
    damping_a: float
    damping_b: float
    level_db: float
    split_resolved: bool


def _baseband(x, fs, fc, half_band):
    """x shifted down by fc (complex) and decimated, in stages of zero-phase FIR
    low-passes, to a rate of about 8 half_band; the edges the filters disturb
    are trimmed. Returns ``(y, rate, t0)``: samples, rate (Hz), time of y[0] (s)."""
    from scipy.signal import decimate

    t = np.arange(len(x)) / fs
    y = x * np.exp(-2j * np.pi * fc * t)
    rate = fs
    target = 8.0 * half_band
    while rate / target >= 2:
        q = int(min(8, rate // target))
        y = decimate(y, q, ftype="fir", zero_phase=True)
        rate /= q
    trim = int(np.ceil(0.3 * rate)) + 8
    return y[trim:-trim], rate, trim / rate


def matrix_pencil(y, rate, n_poles):
    """Damped complex exponentials ``y[k] = sum A_i exp((-sigma_i + 2j pi f_i) k / rate)``.

    Returns
    -------
    (np.ndarray, np.ndarray, np.ndarray)
        Frequencies (Hz, relative to baseband 0), decay rates sigma (1/s),
        complex amplitudes at k = 0.
    """
    n = len(y)
    pencil = max(n_poles + 1, n // 3)
    rows = n - pencil
    hank = np.lib.stride_tricks.sliding_window_view(y, pencil + 1)[:rows]
    _, _, vh = np.linalg.svd(hank, full_matrices=False)
    v = vh[:n_poles].T  # the rows of vh span the z^k vectors themselves
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    freqs = np.angle(z) * rate / (2 * np.pi)
    sigma = -np.log(np.abs(z)) * rate
    vander = z[None, :] ** np.arange(n)[:, None]
    amps = np.linalg.lstsq(vander, y, rcond=None)[0]
    return freqs, sigma, amps


def _peaks(mag, freqs, lo, hi):
    sel = np.flatnonzero((freqs >= lo) & (freqs <= hi))
    if len(sel) == 0:
        return None
    return int(sel[np.argmax(mag[sel])])


def identify_modes(x, sample_rate, n_orders=7, skip_s=0.3, f_min=30.0, min_split_level=0.05, noise_ratio=10.0):
    """Fit the (n,0) pairs of a struck-bowl recording.

    Parameters
    ----------
    x : np.ndarray
        Mono recording (any units).
    sample_rate : float
        Hz.
    n_orders : int
        How many orders to identify, n = 2 .. n_orders + 1.
    skip_s : float
        Time skipped after the loudest sample (the strike and early reflections), s.
    f_min : float
        Lowest frequency considered for (2,0), Hz.
    min_split_level : float
        A second pole is taken as the other member of the pair only if its
        amplitude is at least this fraction of the first's.
    noise_ratio : float
        An order is identified only where its spectral peak is this many times
        the median of the spectrum round it (the noise floor).

    Returns
    -------
    list of ModeFit
        The orders found (an order below the noise is left out).
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or len(x) < sample_rate:
        raise ValueError("identify_modes: needs a mono recording of at least 1 s")
    start = int(np.argmax(np.abs(x))) + int(skip_s * sample_rate)
    seg = x[start:] - np.mean(x[start:])
    if len(seg) < 0.5 * sample_rate:
        raise ValueError("identify_modes: less than 0.5 s left after the strike")
    n = len(seg)
    nfft = 1 << int(np.ceil(np.log2(4 * n)))
    mag = np.abs(np.fft.rfft(seg * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, 1 / sample_rate)
    # (2,0): the lowest peak within 20 dB of the strongest below 2 kHz
    low = (freqs >= f_min) & (freqs <= 2000)
    strongest = mag[low].max()
    candidates = np.flatnonzero(low & (mag > 0.1 * strongest))
    k2 = candidates[0]
    while k2 + 1 < len(mag) and mag[k2 + 1] > mag[k2]:
        k2 += 1
    f2 = freqs[k2]
    fits = []
    for i in range(n_orders):
        order = i + 2
        ratio = TYPICAL_RATIOS[min(i, len(TYPICAL_RATIOS) - 1)] * (1 if i < len(TYPICAL_RATIOS) else
                                                                     (order / 11.0) ** 2)
        if order == 2:
            k = k2
        else:
            k = _peaks(mag, freqs, 0.85 * ratio * f2, 1.15 * ratio * f2)
        if k is None or freqs[k] > 0.45 * sample_rate:
            continue
        window = (freqs >= 0.85 * ratio * f2) & (freqs <= 1.15 * ratio * f2)
        if mag[k] < noise_ratio * np.median(mag[window]):
            continue  # not above the noise: not identified
        fc = freqs[k]
        half_band = max(6.0, 0.006 * fc)
        y, rate, _ = _baseband(seg, sample_rate, fc, half_band)
        f_rel, sigma, amps = matrix_pencil(y, rate, 4)
        ok = (np.abs(f_rel) < 0.9 * half_band) & (sigma > 0)
        order_idx = np.flatnonzero(ok)[np.argsort(-np.abs(amps[ok]))]
        if len(order_idx) == 0:
            continue
        first = order_idx[0]
        pair = [first]
        if len(order_idx) > 1 and np.abs(amps[order_idx[1]]) >= min_split_level * np.abs(amps[first]):
            pair.append(order_idx[1])
        f_pair = fc + f_rel[pair]
        sig_pair = sigma[pair]
        srt = np.argsort(f_pair)
        f_pair, sig_pair = f_pair[srt], sig_pair[srt]
        zeta = sig_pair / (2 * np.pi * f_pair)
        level = float(np.abs(amps[pair]).max())
        if len(pair) == 1:
            f_pair = np.repeat(f_pair, 2)
            zeta = np.repeat(zeta, 2)
        fits.append(ModeFit(order, float(f_pair[0]), float(f_pair[1]), float(zeta[0]), float(zeta[1]), level,
                            len(pair) == 2))
    if not fits:
        raise ValueError("identify_modes: no mode found")
    top = max(f.level_db for f in fits)
    for f in fits:
        f.level_db = 20 * np.log10(f.level_db / top)
    return fits

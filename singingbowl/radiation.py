"""A bowl's radiation weights from the levels of a recorded strike.

The model hears the radial rim velocity of each mode pair weighted by the bowl's
``radiation_weight`` (:class:`singingbowl.Listener`). A recording's relative levels
per pair are those weights times what the rim does; so the weights are the
recording's levels over the model's own, for the same strike:

    w_n = sqrt((P_rec,n / P_rec,first) / (P_model,n / P_model,first))

with ``P`` the power in the pair's band (:func:`singingbowl.analysis.pair_bands`)
over the same window after the strike, the model struck with the rigid puja at
1 m/s. A struck pair rings as a standing pattern, so one microphone hears each
order at ``cos^2 n(alpha - theta)`` of its best, alpha the microphone's and theta
the strike's azimuth: given ``mic_angle_deg`` (alpha - theta, degrees) the model
is heard there and the weights come back exactly (to the fit's noise); without
it, the model is averaged over azimuths, which is right on average over where the
microphone stood and off by the factor above for one microphone.
"""

from __future__ import annotations

import numpy as np

from .analysis import band_power, pair_bands
from .model import Bowl
from .params import BY_ID
from .simulate import simulate

#: the range a preset accepts for a weight (singingbowl.presets), and the clip applied here
WEIGHT_RANGE = (1e-3, 1e3)


def radiation_weights(bowl: Bowl, recording, sample_rate: float, skip_s: float = 0.3, window_s: float = 1.0,
                      mic_angle_deg: float | None = None) -> np.ndarray:
    """The ``radiation_weight`` per order of ``bowl`` (the first order's is 1) that makes the model's
    strike have the relative pair levels of ``recording`` (one channel, ``sample_rate`` Hz) over
    ``[skip_s, skip_s + window_s]`` s; clipped to :data:`WEIGHT_RANGE`."""
    x = np.asarray(recording, dtype=np.float64)
    start, stop = int(skip_s * sample_rate), int((skip_s + window_s) * sample_rate)
    if stop > len(x):
        raise ValueError(f"recording: {len(x) / sample_rate:.2f} s is shorter than skip + window "
                         f"({skip_s + window_s:g} s)")
    strike_deg = BY_ID["contact_angle"].default
    if mic_angle_deg is None:
        azimuths = tuple(float(a) for a in np.arange(0.0, 360.0, 5.0))
    else:
        azimuths = (strike_deg + float(mic_angle_deg),)
    unweighted = Bowl(**{**vars(bowl), "radiation_weight": np.ones(bowl.n_modes)})
    model = simulate(unweighted, "rigid", force=0.0, speed=0.0, strike=1.0, duration=skip_s + window_s,
                     sample_rate=sample_rate, listener=azimuths, diagnostics=False)
    lo, hi = pair_bands(bowl)
    nyquist = 0.5 * sample_rate
    rec = np.array([band_power(x[start:stop], sample_rate, a, min(b, nyquist)) for a, b in zip(lo, hi)])
    sim = np.array([np.mean([band_power(ch[start:stop], sample_rate, a, min(b, nyquist)) for ch in model.listener])
                    for a, b in zip(lo, hi)])
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.sqrt((rec / rec[0]) / (sim / sim[0]))
    w = np.where(np.isfinite(w), w, 1.0)
    return np.clip(w, *WEIGHT_RANGE)

"""Pictures of the sound for docs/sound/: strikes that beat in stereo, rubs that sing (2,0).

Usage: python tools/sound_figures.py [--out docs/sound]

For two factory bowls: a strike (rigid puja, 1 m/s, default contact angle and
listeners) as a spectrogram of the left channel and the envelope of the (2,0),
(3,0) and (4,0) bands in each channel (the pairs beat at |f_A - f_B|, the two
channels differently); and a rub with the bowl's playing defaults, 20 s, as a
spectrogram and the envelope of each channel (the (2,0) mode sings; the pattern
turning with the puja beats at 2 n f_rev at a fixed listener).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

import singingbowl as sb  # noqa: E402
from singingbowl.analysis import band_envelope, pair_bands, rms_envelope  # noqa: E402

FS = 48000.0
BOWLS = ("inacio-bowl2", "terwagne-tibet3")


def _channels():
    """Labels and colours of the two channels: the default microphone pair's capsules."""
    left, right = sb.Listener().azimuths_deg
    return ((f"left (hears the bowl from {left:.1f} deg)", "tab:blue"),
            (f"right (from {right:.1f} deg)", "tab:orange"))


def mono_figure(name, out):
    """A rub heard by the default pair and by the old rim listeners: each channel's and the mono sum's
    (2,0) envelope."""
    import matplotlib.pyplot as plt

    bowl = sb.load_bowl(name)
    lo, hi = pair_bands(bowl)
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for ax, (listener, what) in zip(axes, ((sb.Listener(), "the default microphone pair (ORTF, 1.2 m, 15 deg)"),
                                            (sb.Listener(azimuths_deg=(-27.0, 70.0)),
                                             "the old rim listeners at -27 and +70 deg"))):
        r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=12.0,
                        listener=listener, diagnostics=False)
        x = r.listener
        corr = np.corrcoef(x[0, int(6 * FS):], x[1, int(6 * FS):])[0, 1]
        for sig, label, color in ((x[0], "left", "tab:blue"), (x[1], "right", "tab:orange"),
                                  (0.5 * (x[0] + x[1]), "mono (L+R)/2", "k")):
            env = band_envelope(sig, FS, lo[0], hi[0])
            ax.plot(r.t, 20 * np.log10(env + 1e-12), color=color, lw=0.8, label=label)
        ax.set_title(f"{name} rubbed, (2,0) band, {what}: channels correlate at {corr:+.2f}")
        ax.set_ylabel("envelope (dB re 1 m/s)")
        ax.set_ylim(-60, 0)
        ax.legend(loc="lower right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def spectrogram(ax, x, fmax, title):
    ax.specgram(x, NFFT=8192, Fs=FS, noverlap=6144, cmap="magma", vmin=-160, vmax=-20)
    ax.set_ylim(0, fmax)
    ax.set_ylabel("frequency (Hz)")
    ax.set_title(title)


def strike_figure(name, out):
    import matplotlib.pyplot as plt

    bowl = sb.load_bowl(name)
    r = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=8.0, diagnostics=False)
    lo, hi = pair_bands(bowl)
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    spectrogram(axes[0], r.listener[0], 1.15 * bowl.frequency_b_hz[min(3, bowl.n_modes - 1)],
                f"{name}: strike, left channel (rigid puja, 1 m/s at 9 deg)")
    t = r.t
    for k, ax in enumerate(axes[1:]):
        for ch, (label, color) in enumerate(_channels()):
            env = band_envelope(r.listener[ch], FS, lo[k], hi[k])
            ax.plot(t, 20 * np.log10(env + 1e-12), color=color, lw=0.8, label=label)
        split = abs(bowl.frequency_b_hz[k] - bowl.frequency_a_hz[k])
        ax.set_title(f"({bowl.orders[k]},0) band: f_A = {bowl.frequency_a_hz[k]:.1f} Hz, f_B = "
                     f"{bowl.frequency_b_hz[k]:.1f} Hz, beats at |f_A - f_B| = {split:.2f} Hz")
        ax.set_ylabel("envelope (dB re 1 m/s)")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def rub_figure(name, out):
    import matplotlib.pyplot as plt

    bowl = sb.load_bowl(name)
    r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=20.0,
                    diagnostics=False)
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    spectrogram(axes[0], r.listener[0], 1.15 * bowl.frequency_b_hz[min(2, bowl.n_modes - 1)],
                f"{name}: rubbed outside, {bowl.play_puja} puja, {bowl.play_force_n:g} N, "
                f"{bowl.play_speed_m_per_s:g} m/s (its playing defaults), left channel")
    for ch, (label, color) in enumerate(_channels()):
        t, env = rms_envelope(r.listener[ch], FS, 0.01)
        axes[1].plot(t, 20 * np.log10(env + 1e-12), color=color, lw=0.8, label=label)
    f_rev = bowl.play_speed_m_per_s / (2 * np.pi * bowl.radius_m)
    axes[1].set_title(f"RMS envelope (10 ms): (2,0) sings; a fixed listener hears it beat at 4 f_rev = "
                      f"{4 * f_rev:.2f} Hz")
    axes[1].set_ylabel("dB re 1 m/s")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def ending_figure(wav, out):
    """The default ``singingbowl render`` (Bowl 2 rubbed 12 s) as it comes out: envelope of both
    channels over the whole file, the lift and the end seen closer."""
    import matplotlib.pyplot as plt
    import soundfile as sf

    x, fs = sf.read(wav, always_2d=True)
    t = np.arange(x.shape[0]) / fs
    fig, axes = plt.subplots(3, 1, figsize=(10, 9))
    for ch, (label, color) in enumerate((("left", "tab:blue"), ("right", "tab:orange"))):
        te, env = rms_envelope(x[:, ch], fs, 0.05)
        axes[0].plot(te, 20 * np.log10(env + 1e-12), color=color, lw=0.8, label=label)
    peak = 20 * np.log10(np.abs(x).max())
    axes[0].axhline(peak - 60, color="0.5", lw=0.6, ls="--", label="60 dB below the peak")
    axes[0].axvline(12.0, color="k", lw=0.6, ls=":", label="the stick lifts (--seconds 12)")
    axes[0].set_ylim(peak - 100, peak + 5)
    axes[0].set_title(f"singingbowl render (defaults): 12 s played, then it rings out ({t[-1]:.1f} s in all)")
    axes[0].set_ylabel("RMS, 50 ms (dBFS)")
    axes[0].legend(loc="upper right", fontsize=8)
    lift = (t > 11.9) & (t < 12.25)
    axes[1].plot(t[lift], x[lift, 0], lw=0.5, color="tab:blue")
    axes[1].set_title("the lift: the force eases off over 50 ms, the bowl rings on")
    axes[1].set_ylabel("left (full scale = 1 m/s)")
    end = t > t[-1] - 0.05
    axes[2].plot(t[end], x[end, 0], lw=0.8, color="tab:blue")
    axes[2].set_title(f"the last 50 ms: the final 10 ms fade to exact zero (last sample {x[-1, 0]:g})")
    axes[2].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def main(argv=None):
    import matplotlib

    matplotlib.use("Agg")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "sound"))
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for name in BOWLS:
        strike_figure(name, os.path.join(args.out, f"strike-{name}.png"))
        rub_figure(name, os.path.join(args.out, f"rub-{name}.png"))
    mono_figure("inacio-bowl2", os.path.join(args.out, "mono-inacio-bowl2.png"))
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        wav = os.path.join(tmp, "default.wav")
        subprocess.run([sys.executable, "-m", "singingbowl", "render", wav, "--no-progress"], check=True,
                       capture_output=True)
        ending_figure(wav, os.path.join(args.out, "ending.png"))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

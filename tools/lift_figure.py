"""Draw docs/sound/score-lift.png: the example score (examples/score.toml): its side switch and its lift.

Usage: python tools/lift_figure.py [--out docs/sound/score-lift.png]

Renders the score through ``singingbowl render --score`` (the instrument, as a user renders it), then draws
the peak per 10 ms (dBFS) and a spectrogram over the whole score, and prints the peak before and after the lift
at 20 s. A lift ramps the force to 0 over its 50 ms before the puja leaves the rim, so what the bowl rings
with afterwards is what the rub left, not a step of force (until this was fixed, 37 % of the force was cut
at once and the release rang 44 dB above the inside rub: docs/rendering.md, "Endings").
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def peaks_db(x: np.ndarray, fs: float, window_s: float = 0.010) -> np.ndarray:
    """Peak of every ``window_s`` window over the channels, dBFS."""
    w = int(window_s * fs)
    mono = np.abs(x).max(axis=1) if x.ndim > 1 else np.abs(x)
    n = len(mono) // w
    return 20 * np.log10(mono[: n * w].reshape(n, w).max(axis=1) + 1e-30)


def main(argv=None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import soundfile as sf

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "sound" / "score-lift.png"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "score.wav"
        subprocess.run([sys.executable, "-m", "singingbowl", "render", str(wav), "--score",
                        str(ROOT / "examples" / "score.toml"), "--tail", "0", "--no-progress"], check=True)
        x, fs = sf.read(wav)
    pk = peaks_db(x, fs)
    t = np.arange(len(pk)) * 0.010
    before = pk[(t > 18.0) & (t < 19.95)].max()
    after = pk[(t > 20.06) & (t < 22.0)].max()
    print(f"peak 18-19.95 s (rubbed inside): {before:.1f} dBFS; 20.06-22 s (lifted, ringing): {after:.1f} dBFS")
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(t, pk, lw=0.8)
    a1.axvline(12.0, ls=":", c="k")
    a1.axvline(20.0, ls=":", c="k")
    a1.text(12.05, -10, "switched inside", fontsize=8)
    a1.text(20.05, -10, "lifted", fontsize=8)
    a1.set_ylim(-120, 0)
    a1.set_ylabel("peak per 10 ms, dBFS")
    a1.set_title("examples/score.toml: rubbed outside, inside from 12 s (it stops singing), lifted at 20 s")
    a2.specgram(x[:, 0], NFFT=4096, Fs=fs, noverlap=3072, cmap="viridis", vmin=-200)
    a2.set_xlim(0, len(x) / fs)
    a2.set_ylim(0, 3000)
    a2.set_ylabel("Hz (left channel)")
    a2.set_xlabel("s")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

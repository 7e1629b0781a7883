"""Two MPE notes played with pressure, slide and bend: their pitch and level against the controls.

Usage: python tools/mpe_figure.py [--out docs/sound/mpe.png]

Note 60 (member channel 2) and note 67 (channel 3) are rubbed through the default map in the lower
zone. Note 60's pressure rises from 0 to 127 and back; at 10 s note 67's slide goes from the centre
to the top (1.5 times its bowl's speed); at 15 s note 67 is bent +2 semitones. The figure shows each
note's controls, its level (band around its pitch, dB) and its pitch heard (cents from its key, 0.5 s
windows; the bent note against the bent target).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

FS = 48000.0
SECONDS = 20.0


def perform():
    """The render and the controls: ``(audio, t, controls)``."""
    from singingbowl.synth.midi import MidiMap, MidiMapper
    from singingbowl.synth.processor import Processor

    p = Processor(voices=4)
    p.prepare(FS, 480)
    m = MidiMapper(p, MidiMap(mpe="lower"))
    events = [(0, m.feed, (0xB2, 74, 64)), (0, m.feed, (0x91, 60, 40)), (0, m.feed, (0x92, 67, 40))]
    t = np.arange(0.0, SECONDS, 0.02)
    pressure = np.clip(127 * np.sin(np.pi * np.clip((t - 2.0) / 14.0, 0, 1)), 0, 127).astype(int)
    slide = np.where(t < 10.0, 64, np.minimum(127, 64 + (t - 10.0) * 126)).astype(int)
    bend = np.where(t < 15.0, 0.0, np.minimum(2.0, (t - 15.0) * 4.0))  # semitones, at the member range +-48
    for k, tk in enumerate(t):
        s = int(tk * FS)
        events.append((s, m.feed, (0xD1, int(pressure[k]), 0)))
        events.append((s, m.feed, (0xB2, 74, int(slide[k]))))
        wheel = 8192 + int(round(bend[k] / 48 * 8191))
        events.append((s, m.feed, (0xE2, wheel & 0x7F, wheel >> 7)))
    events.sort(key=lambda e: e[0])
    audio = p.render_messages(events, int(SECONDS * FS)).astype(np.float64)
    return audio, t, {"pressure": pressure, "slide": slide, "bend": bend}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    ap.add_argument("--out", default=os.path.join(root, "docs", "sound", "mpe.png"))
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from singingbowl.analysis import band_envelope, windowed_pitch

    audio, t, c = perform()
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    ax[0].plot(t, c["pressure"], label="note 60: pressure (force 0.5-1.5 x the bowl's)")
    ax[0].plot(t, c["slide"], label="note 67: slide, CC 74 (speed 0.5-1.5 x)")
    ax0b = ax[0].twinx()
    ax0b.plot(t, c["bend"], "C2", label="note 67: bend (semitones)")
    ax0b.set_ylabel("bend (semitones)")
    ax[0].set_ylabel("controller (0-127)")
    ax[0].legend(loc="upper left", fontsize=8)
    ax0b.legend(loc="upper right", fontsize=8)
    hop = 0.5
    for note, colour in ((60, "C0"), (67, "C1")):
        hz = 440.0 * 2 ** ((note - 69) / 12)
        env = band_envelope(audio[0], FS, hz * 2 ** (-1 / 12), hz * 2 ** (3 / 12))
        n = int(hop * FS)
        tl = np.arange(len(env) // n) * hop + hop / 2
        level = 20 * np.log10(np.array([np.sqrt(np.mean(env[k * n:(k + 1) * n] ** 2)) for k in range(len(tl))]) + 1e-12)
        ax[1].plot(tl, level, colour, label=f"note {note}")
        bent = np.interp(tl, t, c["bend"]) if note == 67 else np.zeros_like(tl)
        cents = []
        for k, tk in enumerate(tl):
            target = hz * 2 ** (bent[k] / 12)
            f, _ = windowed_pitch(audio[:, k * n:(k + 1) * n], FS, target * 2 ** (-0.5 / 12), target * 2 ** (0.5 / 12),
                                  window_s=hop)
            cents.append(1200 * np.log2(f[0] / hz) if np.isfinite(f[0]) else np.nan)
        ax[2].plot(tl, cents, colour, label=f"note {note}")
    ax[1].set_ylabel("level (dB, band)")
    ax[1].legend(fontsize=8)
    ax[2].set_ylabel("pitch heard (cents from the key)")
    ax[2].set_xlabel("time (s)")
    ax[2].legend(fontsize=8)
    ax[0].set_title("Two MPE notes: pressure sets one's force, slide the other's speed, then a +2 semitone bend")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

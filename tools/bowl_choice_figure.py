"""Draw docs/sound/bowl-choice.png: one phrase on the keyboard bank, then on one bowl chosen by program change.

Usage: python tools/bowl_choice_figure.py [--out docs/sound/bowl-choice.png]

A MIDI file plays a rising phrase (60, 64, 67, 72, struck) and a rubbed 60 on the keyboard bank (each key the
bank bowl nearest it), then program change 7 (inacio-bowl1 on every key) and the same phrase again, rendered with
``singingbowl render --midi`` as a user renders it (the plugin and ``play`` read the same compiled map). The
figure shows the peak per 10 ms and a spectrogram: the same pitches, but the second phrase keeps one bowl's
partials (the ratios of inacio-bowl1's (n,0) pairs) on every key, while the bank changes bowl, and so its
timbre and decay, from key to key. Prints the bowl and transposition each key strikes.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TICKS_PER_S = 960
PHRASE = (60, 64, 67, 72)


def phrase_events(program: int):
    """The MIDI of the figure: (tick, bytes); the second half after ``program``."""
    ev = []
    for half, start in enumerate((0.0, 9.0)):
        if half == 1:
            ev.append((int((start - 0.5) * TICKS_PER_S), [0xC0, program]))
        for k, key in enumerate(PHRASE):
            ev.append((int((start + 1.2 * k) * TICKS_PER_S), [0x90, key, 100]))
        on = int((start + 5.0) * TICKS_PER_S)
        ev += [(on, [0x90, 60, 30]), (on + 3 * TICKS_PER_S, [0x80, 60, 0])]
    return sorted(ev)


def main(argv=None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mido
    import soundfile as sf

    from singingbowl.synth.midi import MidiBank

    sys.path.insert(0, str(ROOT / "tools"))
    from lift_figure import peaks_db

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "sound" / "bowl-choice.png"))
    ap.add_argument("--bowl", default="inacio-bowl1", help="the bank bowl chosen for the second phrase")
    args = ap.parse_args(argv)
    program = MidiBank().choices.index(args.bowl)
    with tempfile.TemporaryDirectory() as tmp:
        mid = mido.MidiFile(ticks_per_beat=480)
        track = mido.MidiTrack()
        mid.tracks.append(track)
        track.append(mido.MetaMessage("set_tempo", tempo=500000, time=0))
        last = 0
        for tick, data in phrase_events(program):
            track.append(mido.Message.from_bytes(data).copy(time=tick - last))
            last = tick
        mid.save(Path(tmp) / "phrase.mid")
        wav = Path(tmp) / "phrase.wav"
        subprocess.run([sys.executable, "-m", "singingbowl", "render", str(wav), "--midi",
                        str(Path(tmp) / "phrase.mid"), "--seconds", "18", "--tail", "0", "--no-progress"], check=True)
        x, fs = sf.read(wav)
    pk = peaks_db(x, fs)
    t = np.arange(len(pk)) * 0.010
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(t, pk, lw=0.8)
    a1.axvline(8.5, ls=":", c="k")
    a1.text(0.1, -8, "keyboard bank: each key the nearest bank bowl", fontsize=8)
    a1.text(8.6, -8, f"program {program}: {args.bowl} on every key", fontsize=8)
    a1.set_ylim(-90, 0)
    a1.set_ylabel("peak per 10 ms, dBFS")
    a1.set_title("keys 60 64 67 72 struck, 60 rubbed: the bank, then one bowl chosen by program change")
    a2.specgram(x[:, 0], NFFT=4096, Fs=fs, noverlap=3072, cmap="viridis", vmin=-200)
    a2.set_xlim(0, len(x) / fs)
    a2.set_ylim(0, 4000)
    a2.set_ylabel("Hz (left channel)")
    a2.set_xlabel("s")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    bank = MidiBank()
    for key in PHRASE:
        (b0, s0), (b1, s1) = bank.tune(key, True, 0), bank.tune(key, True, program)
        print(f"key {key}: the bank strikes {b0} {s0:+.2f} semitones; program {program}: {b1} {s1:+.2f}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

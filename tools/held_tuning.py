"""Rubbed notes held: is each one in tune from the time it speaks to the end?

Usage: python tools/held_tuning.py [--seconds 30] [--notes 55,67,74] [--workers 2] [--write]

Every note the default MIDI map rubs (or ``--notes``) is played through the instrument as a
player plays it (``render --midi``'s path: the compiled map, the voices, the stereo microphones
at 48 kHz): a note-on at velocity 40 (a rub in the default split map) held for ``--seconds``.
Its pitch is measured once a second the way a listener hears the turning pattern: the two lines
at f +- n f_rev together, as their power-weighted mean frequency within +-60 cents of the key's
target (:func:`singingbowl.analysis.windowed_pitch`: the band's instantaneous frequency weighted by
its power, both channels). Each window is 1 s stretched to a whole number of beats (the lines'
spacing, :func:`singingbowl.analysis.line_spacing`; 1.6 s at most, for the largest bowls' 0.6 Hz
beat): a window that cuts a beat short weighs one line more than the other and swings by up to
half their spacing (the table's last column shows the plain 1 s windows: up to 23 cents for the
lowest notes, whose lines are 40 cents apart), which is the beat, not the tuning. A note *speaks*
at the first 1 s window within 6 dB of its steady level (the mean power of its last 5); from there
to the end every window must be within 3 cents of the target.

``--write`` writes docs/reports/held_tuning.md (a table per note and the worst window); ``--figure PNG``
draws the first two of ``--notes`` (default 31 and 36, the two largest bowls) held 20 s: spectrogram,
envelope and the pitch heard per window (docs/sound/held-low-notes.png).
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

FS = 48000.0
VELOCITY = 40  # below the default split velocity: a rub
BAND_CENTS = 60.0
TOLERANCE_CENTS = 3.0
SPEAKS_DB = 6.0


def rubbed_notes():
    """The notes the default MIDI map rubs (a bank bowl within reach)."""
    from singingbowl.synth.midi import MidiBank

    bank = MidiBank()
    return [n for n in range(128) if bank.note_preset[1, n] >= 0]


def held_note(note: int, seconds: float):
    """The held rub of ``note``: a dict of its pitch in cents from the key's target per window, in
    plain 1 s windows (``plain``) and in windows of a whole number of beats (``beats``, one a second),
    its level per 1 s window (dB), the window it speaks in and the beat (Hz)."""
    from singingbowl.analysis import held_pitch

    audio, target = held_audio(note, seconds)
    lo, hi = target * 2 ** (-BAND_CENTS / 1200), target * 2 ** (BAND_CENTS / 1200)
    h = held_pitch(audio, FS, lo, hi, SPEAKS_DB)
    cents = lambda hz: 1200 * np.log2(hz / target)  # noqa: E731
    return {"plain": cents(h["plain_hz"]), "beats": cents(h["beats_hz"]), "level_db": h["level_db"],
            "speaks": h["speaks"], "beat_hz": h["beat_hz"], "window_s": h["window_s"]}


def held_audio(note: int, seconds: float):
    """``(stereo signal, target Hz)`` of ``note`` held ``seconds`` at ``VELOCITY``, as render --midi plays it."""
    from singingbowl.synth.midi import MidiMapper
    from singingbowl.synth.processor import Processor

    p = Processor(voices=1)
    p.prepare(FS, 480)
    mapper = MidiMapper(p)
    target = 440.0 * 2 ** ((note - 69) / 12)
    audio = p.render_messages([(0, mapper.feed, (0x90, note, VELOCITY))], int(seconds * FS)).astype(np.float64)
    return audio, target


def figure(notes, path, seconds=20.0):
    """Spectrogram (left channel), envelope and pitch heard per window of two held notes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from singingbowl.analysis import held_pitch

    fig, ax = plt.subplots(3, len(notes), figsize=(6 * len(notes), 9), squeeze=False)
    for k, note in enumerate(notes):
        audio, target = held_audio(note, seconds)
        h = held_pitch(audio, FS, target * 2 ** (-BAND_CENTS / 1200), target * 2 ** (BAND_CENTS / 1200), SPEAKS_DB)
        ax[0, k].specgram(audio[0], NFFT=2 ** 15, Fs=FS, noverlap=2 ** 14, cmap="magma", vmin=-160)
        ax[0, k].set_ylim(0, 4 * target)
        ax[0, k].set_ylabel("Hz")
        ax[0, k].set_title(f"note {note} held {seconds:g} s (velocity {VELOCITY}): left channel")
        m = int(0.1 * FS)
        env = np.sqrt(np.convolve(audio[0] ** 2, np.ones(m) / m, "same"))
        ax[1, k].plot(np.arange(len(env)) / FS, 20 * np.log10(env + 1e-12))
        ax[1, k].set_ylim(-80, 0)
        ax[1, k].set_ylabel("dBFS (0.1 s RMS)")
        cents = 1200 * np.log2(h["beats_hz"] / target)
        ax[2, k].plot(np.arange(len(cents)), cents, "o-", label="pitch heard (window of whole beats)")
        ax[2, k].axvline(h["speaks"], color="k", ls=":", label="speaks (within 6 dB of steady)")
        ax[2, k].axhspan(-TOLERANCE_CENTS, TOLERANCE_CENTS, alpha=0.2, label=f"+-{TOLERANCE_CENTS:g} cents")
        ax[2, k].set_ylim(-25, 25)
        ax[2, k].set_ylabel("cents from 12-TET")
        ax[2, k].set_xlabel("window start (s)")
        ax[2, k].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def _row(args):
    note, seconds = args
    r = held_note(note, seconds)
    held = r["beats"][r["speaks"]:]
    plain = r["plain"][r["speaks"]:]
    bad = np.flatnonzero(~(np.abs(r["beats"]) <= TOLERANCE_CENTS))
    settled = int(bad[-1] + 1) if len(bad) else 0  # the window from which every later one is in tune
    return {"settled_s": settled, "note": note, "speaks_s": r["speaks"], "beat_hz": r["beat_hz"],
            "window_s": r["window_s"],
            "min_cents": float(np.nanmin(held)), "max_cents": float(np.nanmax(held)),
            "worst_cents": float(held[np.nanargmax(np.abs(held))]),
            "plain_swing": float(np.nanmax(np.abs(plain))), "in_tune": bool(np.all(np.abs(held) <= TOLERANCE_CENTS))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--notes", help="comma-separated MIDI notes (default: every note the default map rubs)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--write", action="store_true", help="write docs/reports/held_tuning.md")
    ap.add_argument("--figure", metavar="PNG", help="draw two held notes (default 31, 36) and stop")
    args = ap.parse_args(argv)
    if args.figure:
        figure([int(x) for x in args.notes.split(",")][:2] if args.notes else [31, 36], args.figure)
        return 0
    notes = [int(x) for x in args.notes.split(",")] if args.notes else rubbed_notes()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_row, [(n, args.seconds) for n in notes]))
    lines = ["| note | speaks (s) | beat (Hz) | window (s) | lowest (cents) | highest (cents) | within 3 cents "
             "| within 3 cents from (s) | plain 1 s windows: largest (cents) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['note']} | {r['speaks_s']} | {r['beat_hz']:.3f} | {r['window_s']:.2f} | "
                     f"{r['min_cents']:+.2f} | {r['max_cents']:+.2f} | {'yes' if r['in_tune'] else '**no**'} | "
                     f"{r['settled_s']} | {r['plain_swing']:.1f} |")
        verdict = "" if r["in_tune"] else f"  OUT OF TUNE until {r['settled_s']} s"
        print(f"note {r['note']:3d}: speaks at {r['speaks_s']:2d} s, beat {r['beat_hz']:.3f} Hz, "
              f"{r['min_cents']:+6.2f} to {r['max_cents']:+6.2f} cents (plain 1 s windows: up to "
              f"{r['plain_swing']:.1f}){verdict}", flush=True)
    bad = [r["note"] for r in rows if not r["in_tune"]]
    worst = max(abs(r["worst_cents"]) for r in rows)
    summary = (f"{len(rows) - len(bad)} of {len(rows)} rubbed notes within {TOLERANCE_CENTS:g} cents in every 1 s "
               f"window from the time they speak to {args.seconds:g} s; the worst window {worst:.2f} cents"
               + (f"; out of tune: {', '.join(map(str, bad))}" if bad else ""))
    print(summary)
    if args.write:
        root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
        with open(os.path.join(root, "docs", "reports", "held_tuning.md"), "w") as fh:
            fh.write("# Rubbed notes held: in tune while they sound\n\n"
                     "Written by `python tools/held_tuning.py --write` (its docstring says how pitch is measured: "
                     "the two lines of the turning pattern together, power-weighted, within +-60 cents of the "
                     "key's 12-TET pitch at A4 = 440 Hz, once a second in windows of 1 s stretched to a whole "
                     "number of beats, both channels). Each note is held "
                     f"{args.seconds:g} s at velocity {VELOCITY} through the default map. The two largest bowls "
                     "play with the suede-wrapped stick: at a paper puja their song started up to 19 cents sharp "
                     "and settled only 2-7 s after it spoke (docs/maps.md, the chooser's glide criterion). "
                     "![Notes 31 and 36 held](../sound/held-low-notes.png)\n\n"
                     + summary + ".\n\n" + "\n".join(lines) + "\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

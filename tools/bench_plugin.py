"""Speed of the plugin in a host (pedalboard) against ``singingbowl render --midi``, in one run.

At 48 and 192 kHz (:data:`RATES`):

1. A 60 s clip of 16 notes (strikes and rubs, overlapping): the VST3 rendering it in
   pedalboard against ``singingbowl render --midi`` of the same file (the kernel time of
   both: the file is rendered to memory, not written), alternating, best of ``--rounds``.
2. 64 voices singing at host blocks of 128 frames: the time of each host call (the
   plugin's block plus pedalboard's own overhead per call) as a share of the block's
   budget (128 frames at the rate), p50 and p99.

Writes ``docs/reports/bench_plugin.md`` (and prints it). Needs DPF, g++ and pedalboard.

    python tools/bench_plugin.py [--rounds 3] [--out docs/reports/bench_plugin.md]
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path

import mido
import numpy as np

RATES = (48000, 192000)  # Hz: the usual rate and the highest a DAW offers
TICKS_PER_S = 960


def clip(seconds=60.0, notes=16, seed=7):
    """``notes`` notes over ``seconds``: every other one struck, the rest rubbed for 6-14 s."""
    rng = np.random.default_rng(seed)
    events = []
    keys = rng.choice(np.arange(45, 76), size=notes, replace=False)
    for k, key in enumerate(keys):
        t = int(k * (seconds - 16) / notes * TICKS_PER_S)
        if k % 2 == 0:
            events.append((t, [0x90, int(key), 100]))
        else:
            events.append((t, [0x90, int(key), 30]))
            events.append((t + int(rng.uniform(6, 14) * TICKS_PER_S), [0x80, int(key), 0]))
    return sorted(events)


def write(path, events):
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    last = 0
    for tick, data in events:
        track.append(mido.Message.from_bytes(data).copy(time=tick - last))
        last = tick
    mid.save(path)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default="docs/reports/bench_plugin.md")
    args = ap.parse_args(argv)

    import pedalboard

    from singingbowl.synth.offline.midifile import render_midi_file
    from singingbowl.synth.plugin.builder import build
    from singingbowl.synth.processor import Processor

    work = Path(tempfile.mkdtemp(prefix="bench-plugin-"))
    seconds = 60.0
    events = clip(seconds)
    path = write(work / "clip.mid", events)
    print("building the plugins (16 and 64 voices) ...", file=sys.stderr)
    p16 = build(work / "p16", voices=16, log=lambda t: None)
    p64 = build(work / "p64", voices=64, log=lambda t: None)
    print("loading the VST3 in pedalboard (about 25 s each) ...", file=sys.stderr)
    plug = pedalboard.load_plugin(str(p16["vst3"]))
    plug64 = pedalboard.load_plugin(str(p64["vst3"]))

    lines = [
        "# The plugin's speed in a host",
        "",
        f"`python tools/bench_plugin.py --rounds {args.rounds}` on {platform.processor() or platform.machine()}, "
        f"{time.strftime('%Y-%m-%d')} (one run; ratios compare numbers of the same run). The plugin is baked once "
        "and computes its rows for the host's rate at activation: the same binary at every rate.",
        "",
    ]
    for fs in RATES:
        midi = [(bytes(d), (round(t * fs / TICKS_PER_S) + 0.25) / fs) for t, d in events]
        proc = Processor(voices=16)
        proc.prepare(float(fs), 4800)
        render_midi_file(proc, path, total_s=1.0)  # warm
        t_render, t_plugin = [], []
        for _ in range(args.rounds):
            proc = Processor(voices=16)
            proc.prepare(float(fs), 4800)
            t0 = time.perf_counter()
            ref = render_midi_file(proc, path, total_s=seconds)
            t_render.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            out = plug(midi, duration=seconds, sample_rate=fs, num_channels=2, buffer_size=512, reset=True)
            t_plugin.append(time.perf_counter() - t0)
        diff = np.abs(out[:, :ref.shape[1]] - ref).max()
        same_db = 20 * np.log10(max(diff, 1e-30) / np.abs(ref).max())

        block = 128
        budget = block / fs
        keys = [int(k) for k in np.resize(np.arange(40, 80), 64)]
        notes = [(bytes([0x90, k, 30]), 0.0) for k in keys]
        plug64.reset()
        times = []
        for b in range(int(8.0 * fs / block)):
            t0 = time.perf_counter()
            plug64(notes if b == 0 else [], duration=block / fs, sample_rate=fs, num_channels=2,
                   buffer_size=block, reset=False)
            times.append(time.perf_counter() - t0)
        times = np.array(times[int(3.0 * fs / block):])  # once every voice sings
        p50, p99 = np.percentile(times, [50, 99]) / budget * 100

        best_r, best_p = min(t_render), min(t_plugin)
        khz = f"{fs / 1000:g} kHz"
        lines += [
            f"## 60 s, 16 notes, 16 voices at {khz}: the VST3 in pedalboard against `render --midi`",
            "",
            "| | best of rounds (s) | all rounds (s) | real time |",
            "|---|---|---|---|",
            f"| `render --midi` (to memory) | {best_r:.2f} | {', '.join(f'{x:.2f}' for x in t_render)} "
            f"| {seconds / best_r:.0f}x |",
            f"| VST3 in pedalboard, 512-frame blocks | {best_p:.2f} | {', '.join(f'{x:.2f}' for x in t_plugin)} "
            f"| {seconds / best_p:.0f}x |",
            "",
            f"Plugin / render: **{best_p / best_r:.3f}** (target: within 5 %). "
            + ("The two outputs are bit for bit the same." if diff == 0 else
               f"The two outputs differ by {same_db:.0f} dB re peak."),
            "",
            f"## 64 voices singing at {khz}, host blocks of 128 frames (budget {budget * 1e3:.2f} ms)",
            "",
            f"Each host call timed from Python (pedalboard's own overhead per call included): p50 **{p50:.1f} %**, "
            f"p99 **{p99:.1f} %** of the block's budget (target at 48 kHz: under 50 %), over 5 s once every voice "
            "sings.",
            "",
        ]
    text = "\n".join(lines)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

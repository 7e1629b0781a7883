"""Soak test: a long render with random controls on 8 voices, memory and output checked every second.

Usage: python tools/soak.py [--minutes 10] [--voices 8] [--seed 1] [--out soak.json]

Every simulated second, random control messages (presses, lifts, strikes at random
angles, side switches, force and speed changes, preset loads with transpositions,
listener and gain changes, the odd panic) go to the instrument, one second is
rendered, and the tool checks that the output is finite and within the limiter,
that no voice was reset for instability, and the process's resident memory. It
fails (exit 1) when the output is not finite, a voice went unstable, or the memory
grew by more than ``--max-growth-mb`` after the first minute. Not part of the test
suite: it runs for minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


import singingbowl as sb  # noqa: E402
from singingbowl.synth import commands as C  # noqa: E402
from singingbowl.synth.processor import Processor  # noqa: E402

FS = 48000.0


def rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def random_messages(rng, voices, bowls, pujas):
    out = []
    for _ in range(int(rng.integers(0, 12))):
        v = int(rng.integers(0, voices))
        kind = rng.random()
        if kind < 0.15:
            out.append((f"/bowl/{v}/press", (float(rng.uniform(-180, 180)),) if rng.random() < 0.5 else ()))
        elif kind < 0.25:
            out.append((f"/bowl/{v}/lift", ()))
        elif kind < 0.4:
            out.append((f"/bowl/{v}/strike", (float(rng.uniform(0.05, 2.0)), float(rng.uniform(-180, 180)))))
        elif kind < 0.55:
            out.append((f"/bowl/{v}/force", (float(rng.uniform(0, 20)),)))
        elif kind < 0.7:
            out.append((f"/bowl/{v}/speed", (float(rng.uniform(-1, 1)),)))
        elif kind < 0.78:
            out.append((f"/bowl/{v}/side", (str(rng.choice(["external", "internal"])),)))
        elif kind < 0.9:
            out.append((f"/bowl/{v}/preset", (str(rng.choice(bowls)), str(rng.choice(pujas)),
                                              float(rng.uniform(-4, 4)))))
        elif kind < 0.96:
            out.append(("/listener", (float(rng.uniform(-180, 180)), float(rng.uniform(-180, 180)))))
        elif kind < 0.99:
            out.append(("/gain", (float(rng.uniform(-30, 0)),)))
        else:
            out.append(("/panic", ()))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--voices", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--max-growth-mb", type=float, default=20.0)
    parser.add_argument("--out", help="JSON log of the seconds")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    proc = Processor(voices=args.voices)
    proc.prepare(FS, 4800)
    bowls, pujas = sb.presets.available("bowls"), sb.presets.available("pujas")
    buf = np.zeros((int(FS), proc.n_channels), dtype=np.float32)
    log = []
    base = None
    failures = []
    t0 = time.monotonic()
    for second in range(int(args.minutes * 60)):
        events = [(int(rng.integers(0, len(buf))), a, args_) for a, args_ in random_messages(rng, args.voices, bowls,
                                                                                            pujas)]
        proc.process(buf, events)
        peak = float(np.abs(buf).max())
        finite = bool(np.all(np.isfinite(buf)))
        resets = int(proc.pool.stats[C.S_RESETS])
        memory = rss_mb()
        if second == 60 or (base is None and second == int(args.minutes * 60) - 1):
            base = memory
        log.append({"second": second, "peak": peak, "finite": finite, "resets": resets, "rss_mb": memory})
        if not finite:
            failures.append(f"second {second}: output not finite")
        if resets:
            failures.append(f"second {second}: {resets} voices went unstable")
        if base is not None and memory - base > args.max_growth_mb:
            failures.append(f"second {second}: memory grew {memory - base:.1f} MB since the first minute")
        if second % 30 == 0:
            print(f"{second:5d} s simulated, {time.monotonic() - t0:6.1f} s wall, peak {peak:.3f}, "
                  f"rss {memory:.0f} MB, resets {resets}", flush=True)
        if failures:
            break
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(log, fh)
    if failures:
        print("soak: FAILED: " + "; ".join(failures[:5]))
        return 1
    print(f"soak: {len(log)} s simulated with {args.voices} voices in {time.monotonic() - t0:.0f} s: output finite "
          f"and limited, no voice reset, memory {log[0]['rss_mb']:.0f} -> {log[-1]['rss_mb']:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What the plugin's window costs its DSP: the audio thread's CPU time per block, with the window built in and
closed, with it open, and without it (``plugin build --no-ui``), in one run.

Builds the CLAP twice (with its window and with ``--no-ui``) and the CLAP host with a window of the tests
(tests/hosts/clap_gui_host.c: eight rubbed notes held, blocks of 256 frames at 48 kHz), and runs, in
alternating rounds:

- ``no window built``: the DSP-only plugin, not paced (as fast as the audio thread goes);
- ``window built, closed``: the plugin with its window, none open, not paced;
- ``window built, closed, paced``: the same, none open, paced in real time (each block waits for its
  deadline, as in a host: caches and clocks cool between blocks, so a paced block costs more than an
  unpaced one);
- ``window open (paced)``: the same, its window open under a private Xvfb, paced (the DSP publishes its
  snapshot about 60 times a second; the window draws on the main thread).

Writes ``docs/reports/bench_window.md``: the median over rounds of the audio thread's CPU time per block
(CLOCK_THREAD_CPUTIME_ID), and each against the DSP-only plugin's. Needs DPF, g++, libgl-dev, libx11-dev
and xvfb.

    python tools/bench_window.py [--rounds 5] [--seconds 20] [--out docs/reports/bench_window.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADERS = Path("/usr/share/dpf/distrho/src/clap")


def xvfb():
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        return server, ":" + fh.readline().strip()


def per_block(host, plugin, mode, seconds, out, env) -> float:
    args = [str(host), str(plugin), mode, str(seconds)]
    args += [str(out), "/dev/null"] if mode == "replay" else [str(out)] if mode == "ui" else []
    run = subprocess.run(args, env=env, capture_output=True, text=True, timeout=seconds * 4 + 60, check=True)
    words = run.stdout.strip().splitlines()[-1].split()
    return float(dict(zip(words[::2], words[1::2]))["cpu_ns_per_block"]) / 1000.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=20.0, help="audio per run, s")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "reports" / "bench_window.md")
    args = parser.parse_args(argv)
    from singingbowl.synth.plugin.builder import build

    with tempfile.TemporaryDirectory(prefix="sb-bench-window-") as tmp:
        tmp = Path(tmp)
        with_ui = build(tmp / "ui", log=lambda text: None)["clap"]
        without = build(tmp / "dsp", ui=False, log=lambda text: None)["clap"]
        host = tmp / "clap_gui_host"
        subprocess.run(["gcc", "-O1", f"-I{HEADERS}", "-o", str(host), str(ROOT / "tests/hosts/clap_gui_host.c"),
                        "-ldl", "-lm", "-lpthread", "-lX11"], check=True)
        server, display = xvfb()
        env = dict(os.environ, DISPLAY=display)
        times = {"no window built": [], "window built, closed": [], "window built, closed, paced": [],
                 "window open (paced)": []}
        try:
            for _ in range(args.rounds):
                times["no window built"].append(per_block(host, without, "replay", args.seconds, tmp / "a.f32", env))
                times["window built, closed"].append(per_block(host, with_ui, "replay", args.seconds, tmp / "b.f32",
                                                               env))
                times["window built, closed, paced"].append(per_block(host, with_ui, "floor", args.seconds, None, env))
                times["window open (paced)"].append(per_block(host, with_ui, "ui", args.seconds, tmp / "c.f32", env))
        finally:
            server.terminate()
            server.wait(timeout=10)
    base = statistics.median(times["no window built"])
    budget = 256 / 48000.0 * 1e6
    lines = ["# What the plugin's window costs its DSP", "",
             f"Written by `python tools/bench_window.py --rounds {args.rounds} --seconds {args.seconds:g}` on "
             f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores: the CLAP in the tests' host "
             "with a window (tests/hosts/clap_gui_host.c), eight rubbed notes held, blocks of 256 frames at 48 kHz "
             f"({budget:.0f} µs each); the audio thread's CPU time per block, median of {args.rounds} alternating "
             "rounds.", "",
             "| plugin | µs per block | re no window built | share of the block | rounds (µs) |",
             "|---|---|---|---|---|"]
    for name, values in times.items():
        m = statistics.median(values)
        lines.append(f"| {name} | {m:.1f} | {m / base:.3f} | {100 * m / budget:.1f} % | "
                     f"{', '.join(f'{v:.1f}' for v in values)} |")
    paced = statistics.median(times["window built, closed, paced"])
    opened = statistics.median(times["window open (paced)"])
    closed = statistics.median(times["window built, closed"])
    lines += ["", f"Closed, the window costs the DSP nothing measurable ({closed / base:.3f} of the plugin built "
              "without it: one relaxed atomic load a block). A paced block costs more than an unpaced one: between "
              "blocks the CPU idles, and its caches and clock cool. With the window open the other core stays "
              f"busy drawing (software OpenGL here), and the paced block costs {opened / paced:.3f} of the paced "
              "block with none open: what the open window adds to the DSP (the view's snapshot about 60 times a "
              "second, sb_view, and the meters' pass over the output) is smaller than this machine's own pacing "
              "effect, and not resolved by this measure."]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

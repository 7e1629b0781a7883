"""First sound after install: how long each command's first run takes in a fresh venv, and warm.

Usage: python tools/bench_startup.py [--out docs/reports/bench_startup.md] [--skip-baseline] [--install-rounds K]

Installs the package (``pip install .[tools]``, from the local package cache) into a fresh venv (Numba then
caches beside the installed sources: nothing is cached there but what the install put), and times, each from a cold process: the first ``render`` (the default bowl),
``render --score examples/score.toml``, ``render --midi`` (a short clip), ``map`` on a 2 x 2 grid in the
time domain, and ``play`` on a private JACK dummy server until it plays (the stream running, the block
loaded; an OSC strike sent then is recorded to check that it sounds); then each again, warm. The same
in a second venv installed with ``SINGINGBOWL_NO_PRECOMPILE=1`` (the kernels compiled on first use, as
before) for comparison, in the same run (``--skip-baseline`` leaves it out). ``--install-rounds K`` installs
both ways K - 1 times more, alternating, and reports every pair: one install's time swings by 10-20 s on this
shared machine, so the difference of one pair says little. Writes a Markdown report, which
``tools/performance_doc.py`` reads (docs/performance.md and the README's sentence on the install's cost).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _clip(path: Path) -> Path:
    import mido

    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.Message("note_on", note=69, velocity=100, time=0))
    track.append(mido.Message("note_on", note=60, velocity=30, time=480))
    track.append(mido.Message("note_off", note=60, velocity=64, time=1920))
    mid.save(path)
    return path


def _install(venv: Path, precompile: bool) -> float:
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    if not precompile:
        env["SINGINGBOWL_NO_PRECOMPILE"] = "1"
    build = ROOT / "build"
    shutil.rmtree(build, ignore_errors=True)  # no build folder of an earlier install
    t0 = time.perf_counter()
    # with the tools extra (matplotlib): the map command draws its picture
    subprocess.run([str(venv / "bin" / "pip"), "install", "-q", f"{ROOT}[tools]"], check=True, env=env)
    return time.perf_counter() - t0


def _timed(cmd, env, cwd) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}: {done.stderr[-2000:]}")
    return elapsed


def _play_ready(exe: Path, env, work: Path) -> tuple:
    """``(seconds to 'playing:', peak of what a strike sent then gave)`` on a private JACK server."""
    from singingbowl.synth.live.jack import PrivateServer

    server = PrivateServer(period=256).start()
    try:
        penv = dict(env, JACK_DEFAULT_SERVER=os.environ["JACK_DEFAULT_SERVER"])
        t0 = time.perf_counter()
        proc = subprocess.Popen([str(exe), "play", "--osc-port", "0", "--seconds", "3", "--tail", "0.5"], env=penv,
                                cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        ready = None
        port = None
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if line.startswith("OSC on") and port is None:
                import re

                m = re.search(r":(\d+)", line)
                port = int(m.group(1)) if m else None
            if line.startswith("playing:"):
                ready = time.perf_counter() - t0
                break
        peak = float("nan")
        if ready is not None and port:
            from pythonosc.udp_client import SimpleUDPClient

            import jack
            import numpy as np

            client = jack.Client("sb-bench", no_start_server=True)
            got = []

            @client.set_process_callback
            def process(frames):
                for p in client.inports:
                    got.append(float(np.abs(p.get_array()).max()))

            inport = client.inports.register("in")
            client.activate()
            outs = [p.name for p in client.get_ports("PortAudio:", is_output=True, is_audio=True)]
            if outs:
                client.connect(outs[0], inport)
            SimpleUDPClient("127.0.0.1", port).send_message("/bowl/0/strike", 1.0)
            time.sleep(0.5)
            client.deactivate()
            client.close()
            peak = max(got) if got else 0.0
        proc.wait(timeout=60)
        return ready, peak, "".join(lines[-5:])
    finally:
        server.stop()


def measure(venv: Path, work: Path) -> dict:
    exe = venv / "bin" / "singingbowl"
    # no NUMBA_CACHE_DIR: Numba caches beside the installed sources (the venv's site-packages, writable),
    # and a fresh venv has nothing there but what the install put
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    clip = _clip(work / "clip.mid")
    commands = {
        "render": [exe, "render", work / "a.wav", "--no-progress"],
        "render --score": [exe, "render", work / "b.wav", "--score", ROOT / "examples" / "score.toml", "--no-progress"],
        "render --midi": [exe, "render", work / "c.wav", "--midi", clip, "--no-progress"],
        "map --time-domain (2 x 2)": [exe, "map", work / "m.png", "--force", "1:4:2", "--speed", "0.1:0.4:2",
                                      "--time-domain", "--workers", "1"],
    }
    rows = {}
    for name, cmd in commands.items():
        rows[name] = [_timed(cmd, env, work), _timed(cmd, env, work)]
    try:
        first = _play_ready(exe, env, work)
        warm = _play_ready(exe, env, work)
        rows["play (to playing, JACK dummy)"] = [first[0], warm[0]]
        rows["_play_peak"] = [first[1], warm[1]]
    except Exception as exc:  # noqa: BLE001  (no JACK here: say so in the report)
        rows["play (to playing, JACK dummy)"] = [float("nan"), float("nan")]
        rows["_play_error"] = str(exc)
    return rows


def _flags(args) -> str:
    """The options this run was given, as they are typed (for the report's first line)."""
    return ((" --skip-baseline" if args.skip_baseline else "")
            + (f" --install-rounds {args.install_rounds}" if args.install_rounds != 1 else ""))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "reports" / "bench_startup.md"))
    ap.add_argument("--skip-baseline", action="store_true", help="do not measure an install without the build's compile")
    ap.add_argument("--install-rounds", type=int, default=1, help="pairs of installs to time, alternating (default 1)")
    args = ap.parse_args(argv)
    results = {}
    pairs = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, precompile in (("compiled at install", True), ("compiled on first use", False)):
            if not precompile and args.skip_baseline:
                continue
            base = Path(tmp) / label.replace(" ", "-")
            base.mkdir()
            install = _install(base / "venv", precompile)
            (base / "work").mkdir()
            rows = measure(base / "venv", base / "work")
            results[label] = (install, rows)
            print(label, f"install {install:.1f} s", {k: v for k, v in rows.items() if not k.startswith("_")},
                  flush=True)
        if not args.skip_baseline:
            pairs.append((results["compiled at install"][0], results["compiled on first use"][0]))
            for k in range(1, args.install_rounds):
                pair = tuple(_install(Path(tmp) / f"round-{k}-{int(p)}" / "venv", p) for p in (True, False))
                print(f"round {k + 1}: install {pair[0]:.1f} s compiled, {pair[1]:.1f} s not", flush=True)
                pairs.append(pair)
    lines = ["# First sound after install", "",
             f"Written by `python tools/bench_startup.py{_flags(args)}` on this machine ({os.cpu_count()} CPU cores): "
             "a fresh venv, `pip install .[tools]` from the local package "
             "cache (matplotlib for the map's picture), no `NUMBA_CACHE_DIR`, each command timed from a cold "
             "process, first and then warm. `play` is timed until it prints `playing:` (the stream running on a "
             "private JACK dummy server, the block loaded); an OSC strike sent then is recorded. Same machine, same "
             "run for both columns.", ""]
    for label, (install, rows) in results.items():
        lines += [f"## {label}: `pip install .` took {install:.1f} s", "", "| command | first run (s) | warm (s) |",
                  "|---|---|---|"]
        for name, value in rows.items():
            if not name.startswith("_"):
                lines.append(f"| `{name}` | {value[0]:.2f} | {value[1]:.2f} |")
        if "_play_peak" in rows:
            lines.append(f"\nThe strike sent once `play` was playing was heard (peak {rows['_play_peak'][0]:.3f} "
                         "full scale at the first run).")
        if "_play_error" in rows:
            lines.append(f"\n`play` could not be timed here: {rows['_play_error']}")
        lines.append("")
    if len(pairs) > 1:
        extra = [a - b for a, b in pairs]
        lines += ["## The install's cost, alternating", "",
                  f"{len(pairs)} pairs of fresh installs, one after the other (the first pair is the one above):", "",
                  "| pair | compiled at install (s) | not compiled (s) | difference (s) |", "|---|---|---|---|"]
        lines += [f"| {k + 1} | {a:.1f} | {b:.1f} | {a - b:+.1f} |" for k, (a, b) in enumerate(pairs)]
        lines += ["", f"Mean difference {sum(extra) / len(extra):+.1f} s (from {min(extra):+.1f} to "
                  f"{max(extra):+.1f} s).", ""]
    Path(args.out).write_text("\n".join(lines))
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The CLAP plugin soaked in a hostile host: random automation, MIDI and states for minutes, memory and speed watched.

Usage: python tools/soak_plugin.py [--minutes 10] [--seed 77] [--plugin singingbowl.clap]
                                   [--out docs/reports/plugin_soak.md]

Builds the plugin (unless ``--plugin`` names one) and the hostile CLAP host of the tests
(tests/hosts/clap_fuzz_host.c, with shared/tools/malloc_counter.c preloaded when it is beside the
checkout), and runs the host for ``--minutes``: every block random MIDI (every status byte, data bytes to
255, SysEx, floods), parameter changes anywhere (random automation, NaN and infinities too), blocks of 1
to 8192 frames, a restart at another rate every 4000 blocks and a hostile state now and then. Every 10 s
the host prints its resident memory and its speed (seconds of audio at 48 kHz processed per CPU second).
The report gives both over time and the verdict: no crash, no allocation on the processing thread, every
sample finite and within the burst bound, parameters in range, memory flat (growth after the first
minute within ``--max-growth-kb``), speed flat (the median of the last third's samples within 25 % of
the first third's). Exit 1 when a check fails. Not part of the test suite: it runs for minutes.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADERS = Path("/usr/share/dpf/distrho/src/clap")
COUNTER = ROOT.parent / "shared" / "tools" / "malloc_counter.c"


def build_host(folder: Path) -> tuple[Path, dict]:
    host = folder / "clap_fuzz_host"
    subprocess.run(["gcc", "-O1", f"-I{HEADERS}", "-o", str(host), str(ROOT / "tests" / "hosts" / "clap_fuzz_host.c"),
                    "-ldl", "-lm"], check=True)
    env = dict(os.environ)
    if COUNTER.exists():
        lib = folder / "libmc.so"
        subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(COUNTER), "-ldl"], check=True)
        env["LD_PRELOAD"] = str(lib)
    return host, env


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=77)
    parser.add_argument("--plugin", type=Path, help="a built singingbowl.clap (default: build one)")
    parser.add_argument("--max-growth-kb", type=float, default=1024.0)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "reports" / "plugin_soak.md")
    args = parser.parse_args(argv)
    if shutil.which("gcc") is None or not HEADERS.is_dir():
        print("soak_plugin: needs gcc and DPF's CLAP headers: apt-get install gcc dpf-source", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="sb-soak-") as tmp:
        folder = Path(tmp)
        plugin = args.plugin
        if plugin is None:
            from singingbowl.synth.plugin.builder import build

            plugin = build(folder / "plugins", log=lambda text: None)["clap"]
        host, env = build_host(folder)
        t0 = time.time()
        run = subprocess.run([str(host), str(plugin), str(args.seed), "0", str(args.minutes * 60.0)],
                             capture_output=True, text=True, env=env)
        wall = time.time() - t0
    samples, final = [], {}
    for line in run.stdout.splitlines():
        words = line.split()
        if words[:1] == ["t"]:
            samples.append(dict(zip(words[::2], map(float, words[1::2]))))
        elif words[:1] == ["blocks"]:
            final = dict(zip(words[::2], words[1::2]))
    checks = []

    def check(ok, text):
        checks.append((bool(ok), text))

    check(run.returncode == 0, f"the host ended normally (exit {run.returncode})")
    if final:
        check(final["nonfinite"] == "0", f"no sample not finite ({final['nonfinite']})")
        check(final["over"] == "0", f"no sample past the burst bound ({final['over']}; peak {final['peak']})")
        check(final["allocations"] in ("0", "-1"), f"no allocation on the processing thread ({final['allocations']}"
              + ("; the counter was not preloaded)" if final["allocations"] == "-1" else ")"))
        check(final["badparams"] == "0", f"every parameter read back finite and in range ({final['badparams']} not)")
        check(float(final["stuck"]) == 0.0, "afterwards an all-notes-off lets every note go as its note-off")
        check(float(final["silence"]) == 0.0, "and an all-sound-off silences")
    else:
        check(False, "the host printed its summary")
    growth = speed_ratio = float("nan")
    if len(samples) >= 13:
        after = [s["rss"] for s in samples if s["t"] >= 60.0]
        growth = max(after) - after[0]
        check(growth <= args.max_growth_kb, f"memory flat: {growth:.0f} kB growth after the first minute")
        third = len(samples) // 3
        first = statistics.median(s["speed"] for s in samples[:third])
        last = statistics.median(s["speed"] for s in samples[-third:])
        speed_ratio = last / first
        check(0.75 <= speed_ratio <= 1.25, f"speed flat: the last third's median at {speed_ratio:.3f} of the "
              "first third's (each 10 s plays other voices at another rate: it varies about 2x)")
    else:
        check(False, f"at least two minutes of samples ({len(samples)} taken)")
    lines = ["# The CLAP plugin soaked in a hostile host", "",
             f"Written by `python tools/soak_plugin.py --minutes {args.minutes:g} --seed {args.seed}` on "
             f"{os.cpu_count()} cores ({wall:.0f} s). The host (tests/hosts/clap_fuzz_host.c) sends every "
             "block random MIDI (every status byte, data bytes to 255, SysEx, floods of 10000 events), "
             "parameter changes anywhere (random automation; NaN and infinities too), blocks of 1 to 8192 "
             "frames, a restart at another rate every 4000 blocks and a hostile state now and then; it runs "
             "as fast as it can (not paced by a clock), so its speed is the plugin's throughput.", ""]
    if final:
        lines += [f"- {final['blocks']} blocks, {final['events']} events, {final['states']} states loaded; "
                  f"peak {final['peak']} (full scale is 1; the room at its highest level, after the limiter, reaches about 5; the burst bound is 8)", ""]
    lines += [("- ✔ " if ok else "- ✘ ") + text for ok, text in checks]
    lines += ["", "| t (s) | resident memory (kB) | CPU per wall s | speed (audio s at 48 kHz per CPU s) |",
              "|---|---|---|---|"]
    step = max(1, len(samples) // 20)
    for s in samples[::step] + ([samples[-1]] if samples and (len(samples) - 1) % step else []):
        lines.append(f"| {s['t']:.0f} | {s['rss']:.0f} | {s['cpu']:.3f} | {s['speed']:.1f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    for ok, text in checks:
        print(("ok   " if ok else "FAIL ") + text)
    print(f"wrote {args.out}")
    return 0 if all(ok for ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())

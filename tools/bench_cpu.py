"""What each CPU level of the plugin costs (``plugin build --cpu``), and how far its sound is from native's, in one run.

Builds the CLAP (without its window: the DSP is the same) for each level of
:data:`singingbowl.synth.plugin.builder.CPU_LEVELS`, and plays each in the CLAP host of the tests
(tests/hosts/clap_gui_host.c, ``replay`` mode: eight rubbed notes held for ``--seconds``, blocks of 256 frames
at 48 kHz, as fast as the audio thread goes), in alternating rounds. Writes ``docs/reports/bench_cpu.md``:
the median of the audio thread's CPU time per block, each level against native, whether the object uses
AVX registers (``objdump``), and the largest difference of its output from native's, dB re peak (the
levels without FMA round products and sums apart: ``contract`` lets LLVM fuse them where FMA exists).

    python tools/bench_cpu.py [--rounds 5] [--seconds 20] [--out docs/reports/bench_cpu.md]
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

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HEADERS = Path("/usr/share/dpf/distrho/src/clap")


def uses_avx(binary: Path) -> int:
    """How many instructions of ``binary`` name a ymm or zmm register."""
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(binary)], capture_output=True, text=True,
                          check=True).stdout
    return sum(1 for line in text.splitlines() if "%ymm" in line or "%zmm" in line)


def run(host, plugin, seconds, out) -> float:
    done = subprocess.run([str(host), str(plugin), "replay", str(seconds), str(out), "/dev/null"], capture_output=True,
                          text=True, check=True, timeout=seconds * 10 + 60)
    words = done.stdout.strip().splitlines()[-1].split()
    return float(dict(zip(words[::2], words[1::2]))["cpu_ns_per_block"]) / 1000.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "reports" / "bench_cpu.md")
    args = parser.parse_args(argv)
    from singingbowl.synth.plugin.builder import CPU_LEVELS, DEFAULT_CPU, _host_cpu, build

    levels = list(CPU_LEVELS)
    with tempfile.TemporaryDirectory(prefix="sb-bench-cpu-") as tmp:
        tmp = Path(tmp)
        plugins = {level: build(tmp / level, ui=False, cpu=level, log=lambda text: None)["clap"] for level in levels}
        host = tmp / "clap_gui_host"
        subprocess.run(["gcc", "-O1", f"-I{HEADERS}", "-o", str(host), str(ROOT / "tests/hosts/clap_gui_host.c"),
                        "-ldl", "-lm", "-lpthread", "-lX11"], check=True)
        times = {level: [] for level in levels}
        for _ in range(args.rounds):
            for level in levels:
                times[level].append(run(host, plugins[level], args.seconds, tmp / f"{level}.f32"))
        outputs = {level: np.fromfile(tmp / f"{level}.f32", dtype=np.float32) for level in levels}
        avx = {level: uses_avx(plugins[level]) for level in levels}
    native = outputs["native"]
    base = statistics.median(times["native"])
    cpu, _ = _host_cpu()
    lines = ["# The plugin's CPU levels: speed and sound", "",
             f"Written by `python tools/bench_cpu.py --rounds {args.rounds} --seconds {args.seconds:g}` on "
             f"{platform.processor() or platform.machine()} (LLVM's name: {cpu}), {os.cpu_count()} cores: the CLAP "
             "built for each level, in the tests' CLAP host, eight rubbed notes held, blocks of 256 frames at "
             f"48 kHz; the audio thread's CPU time per block, median of {args.rounds} alternating rounds. The "
             f"default is {DEFAULT_CPU}.", "",
             "| level | µs per block | re native | instructions on ymm/zmm registers | output re native (dB re peak) |",
             "|---|---|---|---|---|"]
    peak = float(np.abs(native).max())
    for level in levels:
        m = statistics.median(times[level])
        diff = float(np.abs(outputs[level].astype(np.float64) - native).max())
        db = "identical" if diff == 0.0 else f"{20 * np.log10(diff / peak):.1f}"
        lines.append(f"| {level} | {m:.1f} | {m / base:.3f} | {avx[level]} | {db} |")
    lines += ["", "What each level needs of the CPU:", ""]
    lines += [f"- **{level}**: {what}" for level, what in CPU_LEVELS.items()]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

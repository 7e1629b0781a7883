"""Kernel speed: wall time per simulated second, and compile/cache start-up time.

Usage: python tools/bench.py [--seconds S] [--out bench.json] [--against GITREF [--rounds K]]

Reports, in one run, for one bowl (inacio-bowl2, soft puja, external rub):
- the reference step (explicit, dt = 1e-6 s, output at 50 kHz, 20 sub-steps),
- the default live setting (implicit, 48 kHz, the default sub-steps),
as seconds of wall time per simulated second, the speed-up over real time and
nanoseconds per sub-step; and the start-up time of a fresh process (import and
first call: compile, or load from Numba's cache).

``--against GITREF`` compares with another commit in the same run: the kernel
timings of this tree and of a worktree of GITREF run in alternating child
processes, ``--rounds`` times each (this shared machine's speed drifts by
several per cent within minutes), and the report gives each setting's best
time for both and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


from singingbowl import BowlEngine, load_bowl, load_puja  # noqa: E402
from singingbowl.engine import DEFAULT_SUBSTEPS  # noqa: E402
from singingbowl.layout import N_DIAG  # noqa: E402

STARTUP = """
import time; t0 = time.perf_counter()
import numpy as np
from singingbowl import BowlEngine, load_bowl, load_puja
e = BowlEngine(load_bowl(), load_puja(), 48000.0)
e.run(np.full(16, 3.0), np.full(16, 0.3))
print(time.perf_counter() - t0)
"""


def time_setting(name, sample_rate, substeps, scheme, seconds, diagnostics, repeats=3):
    engine = BowlEngine(load_bowl(), load_puja(), sample_rate, substeps=substeps, scheme=scheme)
    n = int(seconds * sample_rate)
    force, speed = np.full(n, 3.0), np.full(n, 0.3)
    out = np.empty((engine.n_channels, n))
    diag = np.empty((N_DIAG, n if diagnostics else 0))
    engine.run(force[:64], speed[:64], out[:, :64], diag[:, :64] if diagnostics else diag)  # warm
    best = float("inf")
    for _ in range(repeats):
        engine.reset()
        t0 = time.perf_counter()
        engine.run(force, speed, out, diag)
        best = min(best, time.perf_counter() - t0)
    per_sim_s = best / seconds
    return {
        "setting": name, "scheme": scheme, "sample_rate_hz": sample_rate, "substeps": substeps,
        "dt_s": 1 / (sample_rate * substeps), "diagnostics": diagnostics,
        "wall_s_per_simulated_s": per_sim_s, "times_real_time": 1 / per_sim_s,
        "ns_per_substep": 1e9 * best / (n * substeps),
    }


def startup_time(cold: bool) -> float:
    env = dict(os.environ)
    if cold:
        env["NUMBA_CACHE_DIR"] = os.path.join("/tmp", f"sb-bench-cold-{os.getpid()}-{time.time_ns()}")
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


SETTINGS = (
    ("reference", 50000.0, 20, "explicit", True),
    ("reference (no diagnostics)", 50000.0, 20, "explicit", False),
    ("live default", 48000.0, DEFAULT_SUBSTEPS, "implicit", False),
    ("live default + diagnostics", 48000.0, DEFAULT_SUBSTEPS, "implicit", True),
    ("implicit at dt=1e-6", 50000.0, 20, "implicit", False),
)


def end_to_end_ratio(seconds, repeats=3):
    """Best wall time of ``singingbowl render`` (in this process, warm) against the same run
    in the kernel alone (the bowl's playing defaults, stereo, 48 kHz)."""
    import tempfile

    from singingbowl.simulate import Run
    from singingbowl.synth.cli import main as cli

    bowl = load_bowl()
    list(Run(bowl, bowl.play_puja, duration=0.1).blocks())
    kernel = cli_best = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            out = os.path.join(tmp, f"x{k}.wav")  # a new file: deleting an old one is not the render's cost
            run = Run(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=seconds)
            t0 = time.perf_counter()
            for _ in run.blocks(4800):
                pass
            kernel = min(kernel, time.perf_counter() - t0)
            t0 = time.perf_counter()
            cli(["render", out, "--seconds", str(seconds), "--no-progress"])
            cli_best = min(cli_best, time.perf_counter() - t0)
    return {"seconds": seconds, "kernel_times_real_time": seconds / kernel, "cli_times_real_time": seconds / cli_best,
            "ratio": cli_best / kernel}


def kernel_rows(seconds):
    return [time_setting(name, fs, m, scheme, seconds, diag) for name, fs, m, scheme, diag in SETTINGS]


def _child_rows(tree, seconds):
    code = (f"import json, sys; sys.path.insert(0, {tree!r}); sys.argv = ['bench'];"
            f"import importlib.util as u; s = u.spec_from_file_location('b', {os.path.abspath(__file__)!r});"
            f"b = u.module_from_spec(s); s.loader.exec_module(b); print(json.dumps(b.kernel_rows({seconds})))")
    env = dict(os.environ, PYTHONPATH=tree)
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tree, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def compare(ref, rounds, seconds):
    """Best ns per sub-step per setting for this tree and a worktree of ``ref``, alternating."""
    import tempfile

    root = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    base = tempfile.mkdtemp(prefix="sb-bench-base-")
    subprocess.run(["git", "-C", root, "worktree", "add", "--detach", base, ref], check=True, capture_output=True)
    try:
        best = {"this": {}, ref: {}}
        for _ in range(rounds):
            for label, tree in (("this", root), (ref, base)):
                for row in _child_rows(tree, seconds):
                    old = best[label].get(row["setting"], float("inf"))
                    best[label][row["setting"]] = min(old, row["ns_per_substep"])
        rows = [{"setting": name, "ns_per_substep_this": best["this"][name], f"ns_per_substep_{ref}": best[ref][name],
                 "ratio_this_over_ref": best["this"][name] / best[ref][name]} for name, *_ in SETTINGS]
        return {"against": ref, "rounds": rounds, "rows": rows}
    finally:
        subprocess.run(["git", "-C", root, "worktree", "remove", "--force", base], capture_output=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per timing")
    parser.add_argument("--out", default="bench.json", help="JSON report path")
    parser.add_argument("--against", metavar="GITREF", help="also time this commit, alternating, and give ratios")
    parser.add_argument("--rounds", type=int, default=4, help="alternations with --against (default 4)")
    args = parser.parse_args(argv)
    if args.against:
        report = compare(args.against, args.rounds, args.seconds)
        for r in report["rows"]:
            print(f"{r['setting']:28s} this {r['ns_per_substep_this']:6.1f} ns  {args.against} "
                  f"{r[f'ns_per_substep_{args.against}']:6.1f} ns  ratio {r['ratio_this_over_ref']:.3f}")
        with open(args.out, "w") as fh:
            json.dump(report, fh, indent=2)
        print(f"wrote {args.out}")
        return
    rows = kernel_rows(args.seconds)
    end_to_end = end_to_end_ratio(120.0)
    startup = {"cold_compile_s": startup_time(True), "warm_cache_s": startup_time(False)}
    report = {"bowl": "inacio-bowl2 (7 pairs)", "puja": "soft", "cpu_count": os.cpu_count(),
              "settings": rows, "startup": startup, "end_to_end": end_to_end,
              "targets": {"reference_times_real_time": 12, "live_times_real_time": 100}}
    for r in rows:
        print(f"{r['setting']:28s} {r['times_real_time']:7.1f}x real time  {r['ns_per_substep']:6.1f} ns/sub-step  "
              f"(M={r['substeps']}, {r['scheme']})")
    print(f"start-up: cold compile {startup['cold_compile_s']:.2f} s, from cache {startup['warm_cache_s']:.2f} s")
    print(f"end to end: `singingbowl render` {end_to_end['cli_times_real_time']:.0f}x real time, the same run in the "
          f"kernel alone {end_to_end['kernel_times_real_time']:.0f}x (ratio {end_to_end['ratio']:.3f})")
    with open(args.out, "w") as fh:
        json.dump(report, fh, indent=2)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

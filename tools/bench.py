"""Kernel speed: wall time per simulated second, and compile/cache start-up time.

Usage: python tools/bench.py [--seconds S] [--out FILE.json] [--against GITREF [--rounds K] [--processes P]]

Reports, in one run, for one bowl (inacio-bowl2, soft puja, external rub):
- the reference step (explicit, dt = 1e-6 s, output at 50 kHz, 20 sub-steps),
- the default live setting (implicit, 48 kHz, the default sub-steps),
as seconds of wall time per simulated second, the speed-up over real time and
nanoseconds per sub-step; and the start-up time of a fresh process (import and
first call: compile, or load from Numba's cache). Writes ``docs/reports/bench.json`` unless ``--out``
says otherwise (``docs/reports/bench_against_GITREF.json`` with ``--against``); docs/performance.md is made
from it (``python tools/performance_doc.py``).

``--against GITREF`` compares with another commit in the same run: a child process for this tree
and one for a worktree of GITREF stay up side by side and take turns, one short chunk each (20,000
sub-steps, 1-4 ms of wall time) for every setting, ``--rounds`` pairs of turns, the order swapped
every round. This shared machine has slow spells of a tenth of a second to seconds (the
explicit step then takes 75 instead of 50 ns, in whichever process runs), so whole-process rounds
compare one tree's quiet spell with the other's slow one; chunks a few milliseconds apart see the
same machine. ``--processes`` such pairs of processes run one after the other (a process's memory
layout shifts its speed by a few per cent: two processes of the same tree differ by up to 5 % in
their best chunk, 1.5 % in the median of pairs). The report gives each setting's best chunk for
both, the ratio of the bests, and the median of the ratios of the two chunks of each pair (the
steadier of the two). It also times the voices side by side (:func:`singingbowl.lanes.advance_lanes`,
eight voices of the default bowl singing, 48 kHz, 20 blocks of 128 samples a chunk, the arrays on
cache lines as the instrument's) in ns per voice-sample.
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


LANES_SETTING = "lanes, 8 voices (ns/voice-sample)"
#: sub-steps of one chunk of ``--against`` (the lanes: 20 blocks of 128 samples of 8 voices)
CHUNK_SUBSTEPS = 20000


def _line_aligned(count):
    """``count`` zeroed float64 starting on a 64-byte line (written here: an older tree has no helper)."""
    raw = np.zeros(count + 8)
    start = (-raw.ctypes.data % 64) // 8
    return raw[start:start + count]


class _Chunks:
    """The settings of one tree, set up once, each run for one chunk on request (the ``--against``
    child process's side). Only the kernel's public entries are used, so that an older tree runs it."""

    def __init__(self):
        self.runs = {}
        for name, fs, m, scheme, diagnostics in SETTINGS:
            engine = BowlEngine(load_bowl(), load_puja(), fs, substeps=m, scheme=scheme)
            n = CHUNK_SUBSTEPS // m
            force, speed = np.full(n, 3.0), np.full(n, 0.3)
            out = np.empty((engine.n_channels, n))
            diag = np.empty((N_DIAG, n if diagnostics else 0))
            for _ in range(int(0.5 * fs) // n):  # compile or load, and settle into the rub (0.5 s)
                engine.run(force, speed, out, diag)
            self.runs[name] = (self._kernel_chunk(engine, force, speed, out, diag), n * m)
        self.runs[LANES_SETTING] = self._lanes_chunk()

    @staticmethod
    def _kernel_chunk(engine, force, speed, out, diag):
        from singingbowl.kernel import advance_bowl

        start = engine.state.copy()

        def chunk():
            engine.state[:] = start  # every chunk the same stretch of the rub
            advance_bowl(engine.state, engine.coef, engine.orders, engine.params, force, speed, engine.lis_c,
                         engine.lis_s, out, diag, engine.work)
        return chunk

    @staticmethod
    def _lanes_chunk(blocksize=128, blocks=20):
        from singingbowl.lanes import LANES, advance_lanes, gather_lanes, lane_sizes, scatter_lanes

        engines = [BowlEngine(load_bowl(), load_puja(), 48000.0, substeps=DEFAULT_SUBSTEPS, scheme="implicit")
                   for _ in range(LANES)]
        for k, e in enumerate(engines):  # each voice singing, each a little differently played
            e.run(np.full(24000, 2.5 + 0.1 * k), np.full(24000, 0.25 + 0.01 * k))
        stack = lambda name: np.ascontiguousarray(np.stack([getattr(e, name) for e in engines]))  # noqa: E731
        states, coefs, orders, params, works = (stack(k) for k in ("state", "coef", "orders", "params", "work"))
        lis_c, lis_s = stack("lis_c"), stack("lis_s")
        sizes = lane_sizes(orders.shape[1], lis_c.shape[1])
        # on cache lines, as the instrument's are (synth/arrays.py; NumPy's 16 bytes would make each
        # process's speed a coin flip: 27 % apart)
        modes, consts, listen, rows = (_line_aligned(sizes[k]) for k in ("modes", "consts", "listen", "rows"))
        status = np.zeros(LANES, dtype=np.int64)
        force = _line_aligned(blocksize * LANES)
        speed = _line_aligned(blocksize * LANES)
        force[:] = np.repeat(np.linspace(2.5, 3.2, LANES)[None, :], blocksize, axis=0).ravel()
        speed[:] = np.repeat(np.linspace(0.25, 0.32, LANES)[None, :], blocksize, axis=0).ravel()
        out = _line_aligned(blocksize * lis_c.shape[1] * LANES)
        start = states.copy()

        def chunk():
            states[:] = start
            for _ in range(blocks):
                gather_lanes(states, coefs, orders, params, works, lis_c, lis_s, 0, LANES, modes, consts, listen,
                             rows)
                advance_lanes(modes, consts, listen, rows, DEFAULT_SUBSTEPS, force, speed, out, status)
                scatter_lanes(modes, rows, states, 0, LANES)
        chunk()
        return chunk, blocks * blocksize * LANES

    def serve(self, lines, reply):
        """Run the named setting's chunk for each line read; reply with its ns per sub-step."""
        reply("ready")
        for line in lines:
            chunk, steps = self.runs[line.strip()]
            t0 = time.perf_counter()
            chunk()
            reply(repr(1e9 * (time.perf_counter() - t0) / steps))


def _child(tree):
    code = (f"import sys; sys.path.insert(0, {tree!r}); sys.argv = ['bench'];"
            f"import importlib.util as u; s = u.spec_from_file_location('b', {os.path.abspath(__file__)!r});"
            f"b = u.module_from_spec(s); s.loader.exec_module(b);"
            f"b._Chunks().serve(sys.stdin, lambda t: print(t, flush=True))")
    env = dict(os.environ, PYTHONPATH=tree)
    child = subprocess.Popen([sys.executable, "-c", code], env=env, cwd=tree, stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    if child.stdout.readline().strip() != "ready":
        raise SystemExit(f"bench: the child for {tree} did not start (exit {child.wait()})")
    return child


def _turn(child, name):
    child.stdin.write(name + "\n")
    child.stdin.flush()
    return float(child.stdout.readline())


def compare(ref, rounds, processes=3):
    """Best and paired ns per sub-step per setting for this tree and a worktree of ``ref``,
    in chunks that take turns (see the module's docstring), over ``processes`` pairs of child
    processes one after the other (a process's own memory layout shifts its speed a little:
    several pairs sample it)."""
    import statistics
    import tempfile

    root = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    base = tempfile.mkdtemp(prefix="sb-bench-base-")
    subprocess.run(["git", "-C", root, "worktree", "add", "--detach", base, ref], check=True, capture_output=True)
    names = [name for name, *_ in SETTINGS] + [LANES_SETTING]
    times = {name: ([], []) for name in names}
    try:
        for p in range(processes):
            children = []
            try:
                children = [_child(root), _child(base)]
                for r in range(p * rounds // processes, (p + 1) * rounds // processes):
                    for name in names:
                        order = (0, 1) if r % 2 == 0 else (1, 0)
                        for i in order:
                            times[name][i].append(_turn(children[i], name))
            finally:
                for child in children:
                    child.stdin.close()
                    child.wait()
        rows = []
        for name in names:
            this, other = times[name]
            rows.append({"setting": name, "ns_per_substep_this": min(this), f"ns_per_substep_{ref}": min(other),
                         "ratio_this_over_ref": min(this) / min(other),
                         "median_pair_ratio": statistics.median(a / b for a, b in zip(this, other))})
        return {"against": ref, "rounds": rounds, "processes": processes, "chunk_substeps": CHUNK_SUBSTEPS,
                "rows": rows}
    finally:
        subprocess.run(["git", "-C", root, "worktree", "remove", "--force", base], capture_output=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per timing")
    parser.add_argument("--out", help="JSON report path (default docs/reports/bench.json, with --against "
                                      "docs/reports/bench_against_GITREF.json)")
    parser.add_argument("--against", metavar="GITREF", help="also time this commit, alternating, and give ratios")
    parser.add_argument("--rounds", type=int, default=150,
                        help="pairs of turns with --against, each setting (default 150)")
    parser.add_argument("--processes", type=int, default=3,
                        help="pairs of child processes with --against, one after the other (default 3)")
    args = parser.parse_args(argv)
    if args.out is None:
        name = f"bench_against_{args.against}.json" if args.against else "bench.json"
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "reports", name)
    if args.against:
        report = compare(args.against, args.rounds, args.processes)
        for r in report["rows"]:
            print(f"{r['setting']:34s} best: this {r['ns_per_substep_this']:6.1f} ns  {args.against} "
                  f"{r[f'ns_per_substep_{args.against}']:6.1f} ns  ratio {r['ratio_this_over_ref']:.3f};  "
                  f"median of pairs {r['median_pair_ratio']:.3f}")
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

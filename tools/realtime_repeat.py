"""How often the real-time tests fail by chance: the subset run N times in a row, half of them beside a busy core.

Usage: python tools/realtime_repeat.py [--runs 20] [--busy-runs 10] [--logs DIR] [--more]
                                       [--out docs/reports/realtime_repeat.md]

Each run is ``python -m pytest -v -m realtime tests/`` in a process of its own, with its whole output kept
in ``DIR/run_NN.log``. The first ``--busy-runs`` runs have a second process spinning on one core for the
whole run (the load a browser, a compile or another track puts beside a performer's instrument); the rest
run on a quiet machine. Each run is classified: passed, failed (which tests, on their own assertion),
crashed (pytest's process ended by a signal or by a fatal error: the log's last lines are quoted), or
timed out. The report says how many of each, per test, so that a red CI can be weighed against the rate
measured here. Not part of the test suite: it runs for about 2.5 minutes a run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def spin() -> subprocess.Popen:
    """A process that keeps one core busy until it is killed."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def load_now() -> float:
    """The machine's load average over the last minute (runnable processes)."""
    with open("/proc/loadavg") as fh:
        return float(fh.read().split()[0])


def classify(rc: int, log: str) -> tuple[str, list[str]]:
    """The run's outcome and the tests it names (failed ones, or the one running at a crash)."""
    failed = re.findall(r"^FAILED (\S+)", log, re.M)
    errors = re.findall(r"^ERROR (\S+)", log, re.M)
    if rc < 0 or "Fatal Python error" in log or rc in (134, 139):
        running = re.findall(r"^(tests/\S+::\S+) ", log, re.M)
        last = [running[-1]] if running else []
        return "crashed", last
    if rc == 0:
        return "passed", []
    if failed or errors:
        return "failed", failed + errors
    return f"exit {rc}", []


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--busy-runs", type=int, default=10)
    parser.add_argument("--logs", type=Path, default=Path("/tmp/realtime_repeat"))
    parser.add_argument("--timeout", type=float, default=900.0, help="s per run")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "reports" / "realtime_repeat.md")
    parser.add_argument("--more", action="store_true",
                        help="add the runs to those already in LOGS (rows.json): a second sitting, quiet ones")
    args = parser.parse_args(argv)
    args.logs.mkdir(parents=True, exist_ok=True)
    saved = args.logs / "rows.json"
    rows = json.loads(saved.read_text()) if args.more and saved.exists() else []
    first = len(rows) + 1
    for i in range(first, first + args.runs):
        busy = i - first < args.busy_runs
        spinner = spin() if busy else None
        log_path = args.logs / f"run_{i:02d}.log"
        t0 = time.monotonic()
        with open(log_path, "w") as fh:
            proc = subprocess.Popen([sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider",
                                     "-m", "realtime", "tests/"], cwd=ROOT, stdout=fh,
                                    stderr=subprocess.STDOUT, start_new_session=True)
            loads = []
            rc = None
            while time.monotonic() - t0 < args.timeout:
                try:
                    rc = proc.wait(timeout=5.0)
                    break
                except subprocess.TimeoutExpired:
                    loads.append(load_now())
            else:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        seconds = time.monotonic() - t0
        if spinner is not None:
            spinner.kill()
            spinner.wait()
        log = log_path.read_text(errors="replace")
        outcome, tests = ("timed out", []) if rc is None else classify(rc, log)
        summary = re.findall(r"^=+ (.*(?:passed|failed|error).*) =+$", log, re.M)
        tail = [line for line in log.strip().splitlines()[-4:]] if outcome == "crashed" else []
        load = sum(loads) / len(loads) if loads else load_now()
        rows.append(dict(run=i, busy=busy, load=load, outcome=outcome, tests=tests, rc=rc, seconds=seconds,
                         summary=summary[-1] if summary else "", tail=tail, log=str(log_path)))
        print(f"run {i:2d} {'busy ' if busy else 'quiet'} load {load:4.2f} {outcome:9s} {seconds:6.0f} s  "
              f"{summary[-1] if summary else ''} {' '.join(tests)}", flush=True)
        saved.write_text(json.dumps(rows, indent=1))
        write_report(args, rows)
    return 0


def write_report(args, rows) -> None:
    lines = ["# The real-time tests run again and again", "",
             f"Written by `python tools/realtime_repeat.py` ({len(rows)} runs, in sittings; `--more` adds one) "
             f"on {os.cpu_count()} cores: `pytest -v -m realtime tests/` in a fresh process each run, "
             "the first runs beside a process spinning on one core. Each test measures against the floor "
             "of the machine it runs on (tests/test_realtime.py); a run that skips the burst test for a "
             "floor too high counts as passed. The load average is the machine's (1 minute, sampled every 5 s "
             "of the run): the tests' own processes make about 1.", ""]
    for busy in (True, False):
        part = [r for r in rows if r["busy"] == busy]
        if not part:
            continue
        counts: dict[str, int] = {}
        for r in part:
            counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
        words = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
        lines.append(f"- **{'beside a busy core' if busy else 'quiet machine'}**: {len(part)} runs: {words}")
    lines += ["", "| run | beside | load average | outcome | s | pytest's summary | tests named |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['run']} | {'busy core' if r['busy'] else 'quiet'} | {r['load']:.2f} | {r['outcome']} | {r['seconds']:.0f} "
                     f"| {r['summary']} | {' '.join(r['tests'])} |")
    crashed = [r for r in rows if r["outcome"] == "crashed"]
    for r in crashed:
        lines += ["", f"Run {r['run']} crashed; the last lines of its log:", "", "```"] + r["tail"] + ["```"]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())

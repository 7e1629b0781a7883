"""Benchmark of the playability maps: wall time of a 64 x 64 linear map and a 32 x 32 time-domain
map of Bowl 2 (6 s per point), with 1 and 2 local workers, and on a Dask cluster.

Usage: python tools/bench_map.py [--json docs/reports/bench_map.json] [--markdown docs/reports/bench_map.md]
                                 [--dask local|ADDRESS|none] [--quick]

Targets (issue 9, this 2-core machine): linear 64 x 64 under 5 s; time domain
32 x 32 under 20 s with 2 workers (about 300 simulated seconds per wall second).
The time-domain maps run at the maps' rate for Bowl 2 (24 kHz:
singingbowl.regimes.map_sample_rate; docs/reports/map_agreement.md measures it against
48 kHz); the 48 kHz row is given beside it. Every wall time includes starting
the worker processes (they load the compiled kernel from the cache).
``--dask local`` starts a ``distributed.LocalCluster`` of 2 single-threaded
worker processes; its start-up time is reported apart. ``--quick``: 16 x 16
and 8 x 8 (a smoke run).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

from singingbowl.maps import playability_map  # noqa: E402

SECONDS = 6.0


def timed(label, rows, **kwargs):
    t0 = time.perf_counter()
    m = playability_map("inacio-bowl2", "soft", "external", **kwargs)
    wall = time.perf_counter() - t0
    points = m.growth_rate.size
    row = {"map": label, "points": points, "wall_s": wall, "ms_per_point": 1e3 * wall / points}
    td = m.time_domain
    if td is not None:
        row.update(seconds_per_point=td.seconds, sample_rate_hz=td.sample_rate,
                   simulated_s_per_wall_s=points * td.seconds / wall)
    rows.append(row)
    print(f"{label:45s} {wall:7.2f} s  {row['ms_per_point']:7.2f} ms/point"
          + (f"  {row['simulated_s_per_wall_s']:6.0f} simulated s per wall s" if td is not None else ""),
          flush=True)
    return m


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", default=os.path.join(ROOT, "docs", "reports", "bench_map.json"))
    ap.add_argument("--markdown", default=os.path.join(ROOT, "docs", "reports", "bench_map.md"))
    ap.add_argument("--dask", default="local", help="'local' (a LocalCluster), a scheduler address, or 'none'")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    nl, nt = (16, 8) if args.quick else (64, 32)
    lin_f, lin_v = np.geomspace(0.5, 16, nl), np.geomspace(0.05, 1.0, nl)
    td_f, td_v = np.geomspace(0.5, 16, nt), np.geomspace(0.05, 1.0, nt)
    rows = []
    # warm the compiled kernel's cache, so that no row pays for compiling
    playability_map("inacio-bowl2", "soft", "external", [3.0], [0.3], workers=1, time_domain=True, seconds=4.0)
    for w in (1, 2):
        timed(f"linear {nl} x {nl}, {w} worker(s)", rows, forces_n=lin_f, speeds_m_per_s=lin_v, workers=w)
    reference = None
    for w in (1, 2):
        m = timed(f"time domain {nt} x {nt}, {SECONDS:g} s, 24 kHz, {w} worker(s)", rows, forces_n=td_f,
                  speeds_m_per_s=td_v, workers=w, time_domain=True, seconds=SECONDS)
        if reference is None:
            reference = m.time_domain
        else:
            assert np.array_equal(reference.regime, m.time_domain.regime), "the numbers depend on the workers"
            assert np.array_equal(reference.level_db, m.time_domain.level_db), "the numbers depend on the workers"
    timed(f"time domain {nt} x {nt}, {SECONDS:g} s, 48 kHz, 2 workers", rows, forces_n=td_f, speeds_m_per_s=td_v,
          workers=2, time_domain=True, seconds=SECONDS, sample_rate=48000.0)
    dask_note = None
    if args.dask != "none":
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            dask_note = "distributed is not installed: pip install 'singingbowl[cluster]'"
        else:
            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None) if args.dask == "local" else None
            client = Client(cluster if cluster is not None else args.dask)
            start = time.perf_counter() - t0
            label = "LocalCluster, 2 workers" if cluster is not None else args.dask
            m = timed(f"time domain {nt} x {nt}, {SECONDS:g} s, 24 kHz, Dask ({label})", rows, forces_n=td_f,
                      speeds_m_per_s=td_v, time_domain=True, seconds=SECONDS, dask=client)
            same = bool(np.array_equal(reference.regime, m.time_domain.regime)
                        and np.array_equal(reference.level_db, m.time_domain.level_db))
            rows[-1].update(cluster_start_s=start, same_numbers_as_local=same)
            client.close()
            if cluster is not None:
                cluster.close()
    report = {"machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                          "python": platform.python_version()},
              "targets": {"linear_64x64_s": 5.0, "time_domain_32x32_2_workers_s": 20.0}, "rows": rows,
              "note": dask_note}
    with open(args.json, "w") as fh:
        json.dump(report, fh, indent=1)
    lines = ["# Playability maps: speed", "", f"`python tools/bench_map.py` on this machine ({os.cpu_count()} cores); "
             "each wall time includes starting the workers. Bowl 2, soft puja, outside.", "",
             "| map | points | wall (s) | ms per point | simulated s per wall s |", "|---|---|---|---|---|"]
    for r in rows:
        sim = f"{r['simulated_s_per_wall_s']:.0f}" if "simulated_s_per_wall_s" in r else ""
        lines.append(f"| {r['map']} | {r['points']} | {r['wall_s']:.2f} | {r['ms_per_point']:.2f} | {sim} |")
    for r in rows:
        if "cluster_start_s" in r:
            lines += ["", f"The Dask cluster took {r['cluster_start_s']:.1f} s to start (not in the row); its numbers "
                      f"are {'the same as' if r['same_numbers_as_local'] else 'NOT the same as'} the local run's."]
    if dask_note:
        lines += ["", dask_note]
    lines += ["", "Targets: linear 64 x 64 under 5 s; time domain 32 x 32 under 20 s with 2 workers."]
    with open(args.markdown, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(f"wrote {args.json} and {args.markdown}")


if __name__ == "__main__":
    main()

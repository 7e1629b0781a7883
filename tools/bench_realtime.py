"""Real-time benchmark: block compute time per voice count, and xruns above the machine's floor.

Usage: python tools/bench_realtime.py [--seconds S] [--out docs/reports/bench_realtime.md]

1. **Compute time** (no audio device): the instrument's block for 1 to 64 voices
   singing (Bowl 2, its playing defaults), 2000 blocks each of 64, 128 and 256
   frames, one thread: p50 and p99 per block in microseconds and as a share of
   the block's budget (frames / 48 kHz). Target (issue 10): 64 voices with p99
   under 50 % of the budget at 128 frames. Then 64 voices of which 0, 8 or 32
   sing, and the physics alone of 64 voices side by side (``singingbowl.lanes``)
   against one by one, alternating.
2. **Xruns** on a private JACK server (dummy driver, 48 kHz, period = block
   size), started as the tests start it (real-time priority where permitted):
   first the machine's *floor* (a bare stream of one silent voice), then 8, 32
   and 64 voices singing, with and without a Python thread that burns CPU holding
   the GIL; xruns are reported above the floor. A plain Python callback doing
   the same work (``VoicePool.render``, which needs the GIL) is the comparison.
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time


import numpy as np  # noqa: E402

from singingbowl.synth import commands as C  # noqa: E402
from singingbowl.synth.live.jack import JackUnavailable, PrivateServer  # noqa: E402
from singingbowl.synth.processor import Processor  # noqa: E402


def singing_processor(voices, blocksize, sing=True):
    """An instrument of ``voices`` voices; ``sing``: all of them rub (True), none (False),
    or the first ``sing`` of them."""
    proc = Processor(voices=voices)
    proc.prepare(48000.0, max(1024, blocksize), live=True)
    proc.send("/gain", -14.0 - 10 * np.log10(max(voices, 1) / 8))
    proc.pool.glob[C.G_GAIN] = proc.pool.glob[C.G_GAIN_T]
    for v in range(voices if sing is True else int(sing)):
        proc.send(f"/bowl/{v}/press")
    proc.pool.render(0)
    return proc


def singing_pool(blocksize, voices=8, sing=True):
    return singing_processor(voices, blocksize, sing).pool


def compute_times(voices, blocksize, blocks=2000, singing=None):
    """p50 and p99 of the block's compute time, s, for ``voices`` voices of which
    ``singing`` (default: all) sing and the others are silent."""
    pool = singing_pool(blocksize, voices, sing=voices if singing is None else singing)
    out = np.zeros((blocksize, pool.n_channels), dtype=np.float32)
    for _ in range(int(1.0 * 48000 / blocksize)):  # one second to sing first
        pool.render(blocksize, out)
    times = np.empty(blocks)
    for k in range(blocks):
        t0 = time.perf_counter()
        pool.render(blocksize, out)
        times[k] = time.perf_counter() - t0
    return float(np.percentile(times, 50)), float(np.percentile(times, 99))


def side_by_side_ratio(voices=64, blocksize=128, rounds=20, blocks=20):
    """The physics alone for ``voices`` singing voices over one block: groups side by
    side (singingbowl.lanes) against each voice on its own (singingbowl.kernel), from
    the same states, alternating; the best of ``rounds`` for each, s per block."""
    from singingbowl.kernel import advance_bowl
    from singingbowl.lanes import LANES, advance_lanes, gather_lanes, scatter_lanes

    pool = singing_pool(blocksize, voices)
    out = np.zeros((blocksize, pool.n_channels), dtype=np.float32)
    for _ in range(int(2.0 * 48000 / blocksize)):
        pool.render(blocksize, out)
    a = pool.arrays
    f = a.fbuf[:, :blocksize].copy()
    s = a.sbuf[:, :blocksize].copy()
    vout = np.zeros((pool.n_channels, blocksize))
    lf = np.zeros(blocksize * LANES)
    ls = np.zeros(blocksize * LANES)
    lo = np.zeros(blocksize * pool.n_channels * LANES)

    def one_by_one():
        for v in range(voices):
            advance_bowl(a.states[v], a.coefs[v], a.orders[v], a.params[v], f[v], s[v], a.lis_c[v], a.lis_s[v],
                         vout, a.no_diag, a.works[v])

    def side_by_side():
        for v0 in range(0, voices, LANES):
            gather_lanes(a.states, a.coefs, a.orders, a.params, a.works, a.lis_c, a.lis_s, v0, LANES,
                         a.lane_modes, a.lane_consts, a.lane_listen, a.lane_rows)
            lf.reshape(blocksize, LANES)[:] = f[v0:v0 + LANES].T
            ls.reshape(blocksize, LANES)[:] = s[v0:v0 + LANES].T
            advance_lanes(a.lane_modes, a.lane_consts, a.lane_listen, a.lane_rows, 1, lf, ls, lo,
                          a.lane_status)
            scatter_lanes(a.lane_modes, a.lane_rows, a.states, v0, LANES)

    best = {"one_by_one": np.inf, "side_by_side": np.inf}
    for _ in range(rounds):
        for name, fn in (("one_by_one", one_by_one), ("side_by_side", side_by_side)):
            t0 = time.perf_counter()
            for _ in range(blocks):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / blocks)
    return best


def burner(stop):
    x = 0
    while not stop.is_set():
        x = (x * 31 + 7) % 1000003


def run_compiled(blocksize, seconds, load, voices=8, sing=True):
    from singingbowl.synth.live.stream import RealtimeStream

    pool = singing_pool(blocksize, voices, sing)
    stream = RealtimeStream(pool, blocksize=blocksize).start()
    return measure(pool, stream.cpu_load, lambda: stream.xruns, stream.stop, seconds, load, stream.priority)


def run_python(blocksize, seconds, load, voices=8, sing=True):
    import sounddevice as sd

    pool = singing_pool(blocksize, voices, sing)
    xruns = [0]
    buf = np.zeros((max(1024, blocksize), pool.n_channels), dtype=np.float32)
    blocks = [0]

    def callback(outdata, frames, time_info, status):
        blocks[0] += 1
        if status.output_underflow and blocks[0] > 4:
            xruns[0] += 1
        pool.render(frames, buf)
        outdata[:] = buf[:frames]

    stream = sd.OutputStream(samplerate=48000, blocksize=blocksize, channels=pool.n_channels, dtype="float32",
                             callback=callback, latency="low")
    stream.start()
    return measure(pool, lambda: stream.cpu_load, lambda: xruns[0], stream.close, seconds, load, "normal")


def measure(pool, cpu_load, xruns, close, seconds, load, priority):
    stop = threading.Event()
    worker = threading.Thread(target=burner, args=(stop,)) if load else None
    time.sleep(0.5)
    x0 = xruns()
    if worker:
        worker.start()
    loads = []
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        time.sleep(0.25)
        loads.append(cpu_load())
    stop.set()
    if worker:
        worker.join()
    result = {"xruns": xruns() - x0, "cpu_load": sum(loads) / max(len(loads), 1), "priority": priority,
              "resets": int(pool.stats[C.S_RESETS])}
    close()
    return result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds per stream row")
    parser.add_argument("--out", default=os.path.join("docs", "reports", "bench_realtime.md"))
    args = parser.parse_args(argv)
    compute = []
    for blocksize in (64, 128, 256):
        for voices in (1, 8, 16, 32, 64):
            p50, p99 = compute_times(voices, blocksize)
            budget = blocksize / 48000.0
            compute.append({"blocksize": blocksize, "voices": voices, "p50_us": 1e6 * p50, "p99_us": 1e6 * p99,
                            "p50_budget": p50 / budget, "p99_budget": p99 / budget})
            print(f"compute {blocksize:4d} frames {voices:3d} voices  p50 {1e6 * p50:8.1f} us  p99 {1e6 * p99:8.1f} us"
                  f"  ({100 * p99 / budget:5.1f} % of the budget)", flush=True)
    partial = []
    for singing in (0, 8, 32):
        p50, p99 = compute_times(64, 128, singing=singing)
        partial.append({"voices": 64, "singing": singing, "p50_us": 1e6 * p50, "p99_us": 1e6 * p99})
        print(f"compute  128 frames  64 voices, {singing:2d} singing  p50 {1e6 * p50:8.1f} us  p99 {1e6 * p99:8.1f} us",
              flush=True)
    paths = side_by_side_ratio()
    print(f"physics of 64 voices, 128 frames: one by one {1e6 * paths['one_by_one']:.0f} us, side by side "
          f"{1e6 * paths['side_by_side']:.0f} us", flush=True)
    streams = []
    for blocksize in (64, 128, 256):
        try:
            server = PrivateServer(period=blocksize).start()
        except JackUnavailable as exc:
            print(f"bench_realtime: {exc}; no stream rows")
            break
        try:
            floor = run_compiled(blocksize, args.seconds, False, voices=1, sing=False)
            streams.append(dict(floor, blocksize=blocksize, callback="compiled (floor)", voices=1,
                                python_load=False, above_floor=0, jack_realtime=server.realtime))
            rows = len(streams)
            for kind, run in (("compiled", run_compiled), ("python", run_python)):
                for voices in ((8, 32, 64) if kind == "compiled" else (8,)):
                    for load in (False, True):
                        r = run(blocksize, args.seconds, load, voices=voices)
                        r.update(blocksize=blocksize, callback=kind, voices=voices, python_load=load,
                                 above_floor=r["xruns"] - floor["xruns"], jack_realtime=server.realtime)
                        streams.append(r)
                        print(f"{kind:8s} {blocksize:4d} frames {voices:3d} voices load {'yes' if load else 'no ':3s} "
                              f"xruns {r['xruns']:4d} (floor {floor['xruns']})  cpu {100 * r['cpu_load']:5.1f} %",
                              flush=True)
            # the floor again after the rows: how much it moves on its own is the rows' noise
            again = run_compiled(blocksize, args.seconds, False, voices=1, sing=False)
            high = max(floor["xruns"], again["xruns"])
            for r in streams[rows:]:
                r["above_floor"] = r["xruns"] - high
            streams.append(dict(again, blocksize=blocksize, callback="compiled (floor, again)", voices=1,
                                python_load=False, above_floor=0, jack_realtime=server.realtime))
        finally:
            server.stop()
    lines = ["# Real-time benchmark", "",
             f"Made by `tools/bench_realtime.py` in one run on this machine ({os.cpu_count()} CPU cores, shared).", "",
             "## Block compute time (one thread, no audio device)", "",
             "The instrument's block with every voice singing (Bowl 2, its playing defaults), 2000 blocks per row.",
             "", "| frames | voices | p50 us | p99 us | p50 share of budget | p99 share of budget |",
             "|---|---|---|---|---|---|"]
    for r in compute:
        lines.append(f"| {r['blocksize']} | {r['voices']} | {r['p50_us']:.0f} | {r['p99_us']:.0f} | "
                     f"{100 * r['p50_budget']:.1f} % | {100 * r['p99_budget']:.1f} % |")
    target = next((r for r in compute if r["blocksize"] == 128 and r["voices"] == 64), None)
    if target:
        lines += ["", f"Target (issue 10): 64 voices, p99 under 50 % of the 128-frame budget: measured "
                      f"{100 * target['p99_budget']:.1f} %{'' if target['p99_budget'] < 0.5 else ' (not met)'}; "
                      f"{target['p50_us'] / 64:.1f} us per voice per block at p50."]
    full = next((r for r in compute if r["blocksize"] == 128 and r["voices"] == 64), None)
    lines += ["", "64 voices at 128 frames of which only some sing (the others silent, never played): the block "
              "skips a silent voice, whose step would change nothing.", "",
              "| singing | p50 us | p99 us |", "|---|---|---|"]
    for r in partial + ([{"singing": 64, **full}] if full else []):
        lines.append(f"| {r['singing']} | {r['p50_us']:.0f} | {r['p99_us']:.0f} |")
    lines += ["", "The block runs its voices side by side, eight to a group (`singingbowl.lanes`: one vector "
              "instruction for eight bowls). The physics of 64 singing voices over a 128-frame block, best of 20 "
              f"rounds each, alternating, from the same states: one by one (`singingbowl.kernel`) "
              f"{1e6 * paths['one_by_one']:.0f} us, side by side {1e6 * paths['side_by_side']:.0f} us: "
              f"**{paths['one_by_one'] / paths['side_by_side']:.2f} times as fast**."]
    lines += ["", "## Xruns on a private JACK server", "",
              f"JACK dummy driver at 48 kHz, period = the block size, started as the tests start it (the server "
              f"and the callback thread at real-time priority where permitted), {args.seconds:g} s per row. The "
              "floor is a bare stream of one silent voice, measured before and after the rows: this shared "
              "machine drops the odd period whatever the client does, and how far the two floors differ is the "
              "rows' noise; 'above the floor' is counted from the higher of the two. 'python load' is a second "
              "Python thread burning CPU with the GIL.", "",
              "| callback | frames | voices | python load | xruns | above the floor | CPU load | callback thread |",
              "|---|---|---|---|---|---|---|---|"]
    for r in streams:
        lines.append(f"| {r['callback']} | {r['blocksize']} | {r['voices']} | {'yes' if r['python_load'] else 'no'} "
                     f"| {r['xruns']} | {r['above_floor']} | {100 * r['cpu_load']:.1f} % | {r['priority']} |")
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as fh:
        json.dump({"compute": compute, "partly_singing": partial, "paths_s_per_block": paths, "streams": streams},
                  fh, indent=2)
    print("wrote", args.out)


if __name__ == "__main__":
    main()

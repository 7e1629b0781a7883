"""Real-time benchmark: block compute time per voice count, and xruns above the machine's floor.

Usage: python tools/bench_realtime.py [--seconds S] [--out docs/bench_realtime.md]

1. **Compute time** (no audio device): the instrument's block for 1 to 64 voices
   singing (Bowl 2, its playing defaults), 2000 blocks each of 64, 128 and 256
   frames, one thread: p50 and p99 per block in microseconds and as a share of
   the block's budget (frames / 48 kHz). Target (issue 10): 64 voices with p99
   under 50 % of the budget at 128 frames.
2. **Xruns** on a private JACK server (dummy driver, 48 kHz, period = block
   size), started as the tests start it (real-time priority where permitted):
   first the machine's *floor* (a bare stream of one silent voice), then 8 and
   32 voices singing, with and without a Python thread that burns CPU holding
   the GIL; xruns are reported above the floor. A plain Python callback doing
   the same work (``VoicePool.render``, which needs the GIL) is the comparison.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from singingbowl.synth import commands as C  # noqa: E402
from singingbowl.synth.jack import JackUnavailable, PrivateServer  # noqa: E402
from singingbowl.synth.processor import Processor  # noqa: E402


def singing_processor(voices, blocksize, sing=True):
    proc = Processor(voices=voices)
    proc.prepare(48000.0, max(1024, blocksize), live=True)
    proc.send("/gain", -14.0 - 10 * np.log10(max(voices, 1) / 8))
    proc.pool.glob[C.G_GAIN] = proc.pool.glob[C.G_GAIN_T]
    if sing:
        for v in range(voices):
            proc.send(f"/bowl/{v}/press")
    proc.pool.render(0)
    return proc


def singing_pool(blocksize, voices=8, sing=True):
    return singing_processor(voices, blocksize, sing).pool


def compute_times(voices, blocksize, blocks=2000):
    """p50 and p99 of the block's compute time, s, for ``voices`` singing voices."""
    pool = singing_pool(blocksize, voices)
    out = np.zeros((blocksize, pool.n_channels), dtype=np.float32)
    for _ in range(int(1.0 * 48000 / blocksize)):  # one second to sing first
        pool.render(blocksize, out)
    times = np.empty(blocks)
    for k in range(blocks):
        t0 = time.perf_counter()
        pool.render(blocksize, out)
        times[k] = time.perf_counter() - t0
    return float(np.percentile(times, 50)), float(np.percentile(times, 99))


def burner(stop):
    x = 0
    while not stop.is_set():
        x = (x * 31 + 7) % 1000003


def run_compiled(blocksize, seconds, load, voices=8, sing=True):
    from singingbowl.synth.stream import RealtimeStream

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
    parser.add_argument("--out", default=os.path.join("docs", "bench_realtime.md"))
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
            for kind, run in (("compiled", run_compiled), ("python", run_python)):
                for voices in ((8, 32) if kind == "compiled" else (8,)):
                    for load in (False, True):
                        r = run(blocksize, args.seconds, load, voices=voices)
                        r.update(blocksize=blocksize, callback=kind, voices=voices, python_load=load,
                                 above_floor=r["xruns"] - floor["xruns"], jack_realtime=server.realtime)
                        streams.append(r)
                        print(f"{kind:8s} {blocksize:4d} frames {voices:3d} voices load {'yes' if load else 'no ':3s} "
                              f"xruns {r['xruns']:4d} (floor {floor['xruns']})  cpu {100 * r['cpu_load']:5.1f} %",
                              flush=True)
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
    lines += ["", "## Xruns on a private JACK server", "",
              f"JACK dummy driver at 48 kHz, period = the block size, started as the tests start it (the server "
              f"and the callback thread at real-time priority where permitted), {args.seconds:g} s per row. The "
              "floor is a bare stream of one silent voice: this shared machine drops the odd period whatever the "
              "client does. 'python load' is a second Python thread burning CPU with the GIL.", "",
              "| callback | frames | voices | python load | xruns | above the floor | CPU load | callback thread |",
              "|---|---|---|---|---|---|---|---|"]
    for r in streams:
        lines.append(f"| {r['callback']} | {r['blocksize']} | {r['voices']} | {'yes' if r['python_load'] else 'no'} "
                     f"| {r['xruns']} | {r['above_floor']} | {100 * r['cpu_load']:.1f} % | {r['priority']} |")
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as fh:
        json.dump({"compute": compute, "streams": streams}, fh, indent=2)
    print("wrote", args.out)


if __name__ == "__main__":
    main()

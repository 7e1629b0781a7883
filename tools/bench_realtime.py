"""Real-time benchmark: xruns and CPU load of the live stream at 64, 128 and 256 frames.

Usage: python tools/bench_realtime.py [--seconds S] [--out docs/bench_realtime.md]

Needs a JACK server (started here with the dummy driver if none runs:
``jackd --no-realtime -d dummy -r 48000 -p 64``) and PortAudio. Eight voices
sing (external rub, 3 N, 0.3 m/s) for each setting, with and without a Python
thread that burns CPU (holding the GIL). Two callbacks are compared in the same
run:

- ``compiled``: the instrument's Numba cfunc handed to PortAudio (``singingbowl.synth.stream``);
- ``python``: a plain sounddevice callback doing the same work
  (``VoicePool.render``), which needs the GIL for every block.

Reports xruns (underflows PortAudio reported to the callback, after the first
blocks), PortAudio's mean CPU load, and the thread priority the callback got.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from singingbowl.synth import commands as C  # noqa: E402
from singingbowl.synth.processor import Processor  # noqa: E402


def jack_running():
    try:
        import jack

        jack.Client("sb-bench-probe", no_start_server=True).close()
        return True
    except Exception:  # noqa: BLE001
        return False


def start_jack(period):
    if jack_running():
        return None
    if shutil.which("jackd") is None:
        sys.exit("bench_realtime: no JACK server and no jackd: apt-get install jackd2")
    proc = subprocess.Popen(["jackd", "--no-realtime", "-d", "dummy", "-r", "48000", "-p", str(period)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if jack_running():
            return proc
        time.sleep(0.1)
    sys.exit("bench_realtime: jackd did not start")


def singing_pool(blocksize):
    proc = Processor(voices=8)
    proc.prepare(48000.0, max(1024, blocksize), live=True)
    proc.send("/gain", -14.0)
    pool = proc.pool
    pool.glob[C.G_GAIN] = pool.glob[C.G_GAIN_T]
    for v in range(8):
        proc.send(f"/bowl/{v}/force", 3.0)
        proc.send(f"/bowl/{v}/press")
    pool.render(0)
    return pool


def burner(stop):
    x = 0
    while not stop.is_set():
        x = (x * 31 + 7) % 1000003


def run_compiled(blocksize, seconds, load):
    from singingbowl.synth.stream import RealtimeStream

    pool = singing_pool(blocksize)
    stream = RealtimeStream(pool, blocksize=blocksize).start()
    return measure(pool, stream.cpu_load, lambda: stream.xruns, stream.stop, seconds, load, stream.priority)


def run_python(blocksize, seconds, load):
    import numpy as np
    import sounddevice as sd

    pool = singing_pool(blocksize)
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
    parser.add_argument("--seconds", type=float, default=4.0, help="seconds per setting")
    parser.add_argument("--out", default=os.path.join("docs", "bench_realtime.md"))
    args = parser.parse_args(argv)
    jackd = start_jack(64)
    rows = []
    try:
        for blocksize in (64, 128, 256):
            for kind, run in (("compiled", run_compiled), ("python", run_python)):
                for load in (False, True):
                    r = run(blocksize, args.seconds, load)
                    r.update(blocksize=blocksize, callback=kind, python_load=load)
                    rows.append(r)
                    print(f"{kind:8s} {blocksize:4d} frames  python load {'yes' if load else 'no ':3s}  "
                          f"xruns {r['xruns']:4d}  cpu {100 * r['cpu_load']:5.1f} %  ({r['priority']})", flush=True)
    finally:
        if jackd is not None:
            import sounddevice as sd

            while sd._initialized:
                sd._terminate()
            jackd.terminate()
            jackd.wait()
    lines = ["# Real-time benchmark", "",
             f"Made by `tools/bench_realtime.py` in one run: JACK dummy driver at 48 kHz, period 64, 8 voices singing "
             f"(Bowl 2, 10-mode width), {args.seconds:g} s per row, {os.cpu_count()} CPU cores. 'python load' is a "
             "second Python thread burning CPU with the GIL. xruns: underflows PortAudio reported to the callback "
             "after its first blocks.", "",
             "| callback | frames | python load | xruns | CPU load | callback thread |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['callback']} | {r['blocksize']} | {'yes' if r['python_load'] else 'no'} | {r['xruns']} | "
                     f"{100 * r['cpu_load']:.1f} % | {r['priority']} |")
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as fh:
        json.dump(rows, fh, indent=2)
    print("wrote", args.out)


if __name__ == "__main__":
    main()

"""Compile every cached kernel ahead of time, so that a command's first run does not.

Usage: python -m singingbowl.precompile [--part render|lanes|phase|commands|table|block|midi ...] [--jobs N]

``pip install .`` runs this while it builds the wheel (``setup.py``'s ``build_py``), on the files it is
about to install: Numba writes each compiled function beside its source (``__pycache__``, the in-tree
cache) and the wheel carries those files. A cached function is valid where it is loaded when four things
match, and Numba checks all four: the source's *content* (a SHA-256 of the file: a moved install loads,
an edited or upgraded one recompiles), Numba's version, the CPU's name and features (a wheel built on one
machine and installed on another recompiles there) and the function's signature; the cache guard
(:mod:`singingbowl.cache_guard`) adds the files a function inlines or reads constants from, whose stamps
are written here too. Nothing here is required: where it did not run, the first use compiles, as before.

The work is what the commands run, on tiny inputs: the scalar engine (``render``, maps in the time
domain, ``simulate``) and the instrument (its block, the voices side by side, the MIDI map, the real-time
callback: ``play``, scores, MIDI files). The parts compile in two processes (``--jobs``, :data:`JOBS`): the block's
callees first, split between them, then the block; the MIDI map waits for the block.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time


def compile_render() -> None:
    """The scalar engine as ``render``, ``simulate`` and the maps use it (rubs, strikes, diagnostics)."""
    import numpy as np

    import singingbowl as sb

    for diagnostics in (False, True):
        sb.simulate("inacio-bowl2", "soft", force=8.0, speed=0.4, duration=0.002, sample_rate=48000.0,
                    diagnostics=diagnostics)
    sb.simulate("inacio-bowl2", "rigid", force=0.0, speed=0.0, strike=1.0, duration=0.002, sample_rate=48000.0,
                diagnostics=False)
    sb.simulate("inacio-bowl2", "soft", force=np.full(96, 3.0), speed=np.full(96, 0.3), duration=0.002,
                sample_rate=48000.0, diagnostics=False)
    _done("render")  # the scalar kernel, which the block calls
    from singingbowl.maps import playability_map

    playability_map("inacio-bowl2", "soft", "external", [3.0], [0.3], workers=1, time_domain=True, seconds=4.0)


def _scratch_pool(voices=8):
    """A small instrument's arrays, for the compiles that take them (nothing is rendered)."""
    from singingbowl.synth.pool import VoicePool

    return VoicePool(48000.0, voices=voices, max_block=16)


def compile_lanes() -> None:
    """The voices side by side (gather, step, scatter), as the block calls them: compiled here while the
    other process compiles the scalar kernel and the command code, so that the block's compile loads
    them all. (The block calls the scalar kernel with contiguous arrays, as ``render`` does: one compiled
    version serves both.)"""
    from singingbowl.lanes import LANES, advance_lanes, gather_lanes, lanes_supported, scatter_lanes

    a = _scratch_pool().arrays
    lanes_supported(a.params, 0, LANES)
    gather_lanes(a.states, a.coefs, a.orders, a.params, a.works, a.lis_c, a.lis_s, 0, LANES, a.lane_modes,
                 a.lane_consts, a.lane_listen, a.lane_rows)
    ns = 8
    n_ch = a.mix.shape[0]
    advance_lanes(a.lane_modes, a.lane_consts, a.lane_listen, a.lane_rows, 1, a.lane_force[:ns * LANES],
                  a.lane_speed[:ns * LANES], a.lane_out[:ns * n_ch * LANES], a.lane_status)
    scatter_lanes(a.lane_modes, a.lane_rows, a.states, 0, LANES)


def compile_table() -> None:
    """The check of the real-time callback's table of array addresses (``play``, at every start): apart
    from the callback, whose compile waits for the block's."""
    from singingbowl.synth.table import address_table

    address_table(_scratch_pool(voices=2))
    _done("table")


def compile_commands() -> None:
    """The block's command code (preset loads, presses, strikes, bends: what the MIDI map calls too), for
    the signature the block calls it with."""
    import numba

    from singingbowl.synth.block import _apply_command

    a = _scratch_pool().arrays
    _apply_command.compile((numba.int64, numba.int64, numba.float64, numba.typeof(a)))
    _done("commands")


def compile_phase() -> None:
    """The block's end of a phase (a fade over: the pending load, reset, touch down or strike), for the
    signature the block calls it with."""
    import numba

    from singingbowl.synth.block import _end_phase

    a = _scratch_pool().arrays
    _end_phase.compile((numba.int64, numba.typeof(a)))


def compile_block() -> None:
    """The instrument's block, inlined into the compiled callback that renders it for the real-time stream
    and offline alike: once the other process has cached the scalar kernel and the command code (the voices
    side by side and the end of a phase are cached by this one); then an instrument run on it, offline and
    live, which loads it (and the table's check, once the other process has cached it)."""
    from singingbowl.synth.callback import compiled_callback

    _wait("render")
    _wait("commands")
    compiled_callback()
    _done("block")
    _wait("table")
    from singingbowl.synth.processor import Processor

    for live in (False, True):
        p = Processor(voices=2)
        p.prepare(48000.0, 256, live=live)
        p.render_messages([(0, p.send, ("/bowl/0/strike", 1.0)), (10, p.send, ("/bowl/1/press", ))], 64)
        p.get_state()
    from singingbowl.synth.live import stream  # noqa: F401  (the real-time stream: loads the callback)


def compile_midi() -> None:
    """The compiled MIDI map (for ``render --midi``, ``play``): the map itself at once, what posts its commands
    (which inlines the block's command code) once the command code is cached, both for the signatures the
    instrument calls them with; then an instrument run through the map, offline and live, once the block is
    cached by the other process, which loads them all."""
    import numba
    import numpy as np

    from singingbowl.synth import midimap as M
    from singingbowl.synth.midi import MidiBank

    st, vs, chan = M.new_state(2)
    out = np.zeros((M.out_rows(2), 3))
    cfg = np.zeros(M.N_CFG)
    M.map_event(cfg, st, vs, chan, np.zeros((2, 128), dtype=np.int64), np.zeros((1, 3)), 0x90, 60, 100, out)
    pool = _scratch_pool(voices=2)
    *rows, _ = MidiBank(None).preset_tables(pool)
    _wait("commands")
    M.post_mapped.compile(tuple(numba.typeof(x) for x in (pool.arrays, cfg, *rows, out, 0, True)))
    _wait("block")
    from singingbowl.synth.midi import MidiMapper
    from singingbowl.synth.processor import Processor

    for live in (False, True):
        p = Processor(voices=2)
        p.prepare(48000.0, 256, live=live)
        mapper = MidiMapper(p, live=live)
        ring = [(0, mapper.feed, (0x90, 69, 100)), (10, mapper.feed, (0x90, 60, 30)),
                (20, mapper.feed, (0xB0, 1, 64)), (30, mapper.feed, (0xE0, 0, 80)), (40, mapper.feed, (0x80, 60, 0))]
        p.render_messages(ring, 64)


def _done(name):
    marker = os.environ.get("SINGINGBOWL_PRECOMPILE_MARKS")
    if marker:
        open(os.path.join(marker, name), "w").close()


def _wait(name, timeout_s=900.0):
    """Wait for a part run in another process (its cache files written), so that this one loads them."""
    marker = os.environ.get("SINGINGBOWL_PRECOMPILE_MARKS")
    if not marker:
        return
    end = time.monotonic() + timeout_s
    while not os.path.exists(os.path.join(marker, name)) and time.monotonic() < end:
        time.sleep(0.2)


#: the parts, and which run one after the other in each of two processes. The block's chain is the
#: critical path: its callees are compiled first, the voices side by side and the end of a phase in one
#: process, the scalar kernel and the command code in the other (about 17 s each on 2 cores), so that the
#: compile of the callback, which inlines the block, loads them. The table's check and the MIDI map are
#: compiled beside it; what posts the map's commands waits for the block, whose instrument it runs (an
#: instrument run before the callback is cached would compile it a second time)
PARTS = {"render": compile_render, "lanes": compile_lanes, "phase": compile_phase, "commands": compile_commands,
         "table": compile_table, "block": compile_block, "midi": compile_midi}
JOBS = (("lanes", "phase", "block"), ("render", "commands", "table", "midi"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--part", choices=list(PARTS), action="append", help="compile this part here (repeatable; "
                                                                           "default: every part, in parallel)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel processes for --part all (default 2)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.part:
        for name in args.part:
            t = time.perf_counter()
            PARTS[name]()
            print(f"singingbowl: compiled the {name} kernels in {time.perf_counter() - t:.1f} s", flush=True)
        return 0
    if args.jobs <= 1:
        for part in PARTS.values():
            part()
    else:
        import tempfile

        with tempfile.TemporaryDirectory() as marks:
            env = dict(os.environ, SINGINGBOWL_PRECOMPILE_MARKS=marks)
            procs = [subprocess.Popen([sys.executable, "-m", "singingbowl.precompile",
                                       *[a for name in job for a in ("--part", name)]], env=env) for job in JOBS]
            if any(p.wait() != 0 for p in procs):
                return 1
    print(f"singingbowl: compiled every kernel in {time.perf_counter() - t0:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

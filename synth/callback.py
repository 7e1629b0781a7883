"""The instrument's one compiled entry: a C function that renders the block, for PortAudio and for Python.

``callback(inp, outp, frames, time_info, status_flags, user)`` has PortAudio's stream-callback signature.
It finds the instrument's arrays through the table of their addresses passed as ``user``
(:mod:`singingbowl.synth.table`) and renders ``frames`` samples into ``outp`` (frames x channels, float32,
interleaved) with :func:`singingbowl.synth.block.render_block`, which it inlines: the block is compiled
once, here, for the real-time stream (:mod:`singingbowl.synth.live.stream`) and the offline renders
(:meth:`singingbowl.synth.pool.VoicePool.render`, which calls it through ctypes with ``OFFLINE`` in
``status_flags``) alike, so that offline renders run exactly the live path's code. (Compiled once: Numba
links a callee's code into its caller and optimises the whole again, so a block compiled on its own and then
linked into the callback cost the install 4-5 s more.)

The compiled function is made by :func:`compiled_callback` on first use and cached on disk
(``cache=True``); :func:`is_cached` says whether it is, without compiling it.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from numba import carray, cfunc, types

from singingbowl.cache_guard import ensure_fresh_cache

from .block import BLOCK_SOURCES

_HERE = Path(__file__).resolve().parent
# the callback inlines the block, the kernel and the table's views (BLOCK_SOURCES holds table.py, which the
# block reads too): its cache must follow all their sources
ensure_fresh_cache(_HERE, ("callback",), BLOCK_SOURCES + (_HERE / "callback.py",), "synth-callback")

from .block import render_block  # noqa: E402
from .commands import S_BLOCKS, S_CALLBACK_TID, S_XRUN_FLAGGED, S_XRUNS  # noqa: E402
from .table import N_ARRAYS, SLOTS, TABLE_LEN, unpack_table  # noqa: E402

# libc's gettid, resolved by name when the callback is linked (so it can be cached)
_gettid = types.ExternalFunction("gettid", types.int32())

PA_OUTPUT_UNDERFLOW = 0x4
PA_OUTPUT_OVERFLOW = 0x8
#: a flag of ``status_flags`` that no PortAudio flag uses: the caller is the instrument rendering offline,
#: not the audio device's thread (no thread id is kept, no xrun is counted)
OFFLINE = 1 << 40
PRIMING_BLOCKS = 4

CALLBACK_SIG = types.int32(types.voidptr, types.voidptr, types.uint64, types.voidptr, types.uint64, types.voidptr)


def callback(inp, outp, frames, time_info, status_flags, user):
    t = carray(user, (TABLE_LEN,), np.int64)
    n_ch = t[N_ARRAYS * SLOTS]
    max_block = t[N_ARRAYS * SLOTS + 1]
    a = unpack_table(t)
    if status_flags & OFFLINE == 0:
        stats = a.stats
        if stats[S_CALLBACK_TID] == 0:
            stats[S_CALLBACK_TID] = _gettid()  # so that the host can raise this thread's priority
        # the first callbacks of a stream may report an underflow while PortAudio
        # primes its buffers: not a dropout of the running stream
        # an xrun of the device's period flags every callback in it (four at --blocksize 32 on a JACK period
        # of 128): counted once, on the first flagged callback
        flagged = (status_flags & (PA_OUTPUT_UNDERFLOW | PA_OUTPUT_OVERFLOW)) != 0
        if flagged and stats[S_XRUN_FLAGGED] == 0 and stats[S_BLOCKS] >= PRIMING_BLOCKS:
            stats[S_XRUNS] += 1
        stats[S_XRUN_FLAGGED] = 1 if flagged else 0
    out = carray(outp, (frames, n_ch), np.float32)
    pos = 0
    while True:  # once at least: 0 frames apply the posted commands
        n = min(max_block, frames - pos)
        render_block(a, out[pos:pos + n], n)
        pos += n
        if pos >= frames:
            return 0


@functools.cache
def compiled_callback():
    """The compiled :func:`callback` (a Numba ``cfunc``: ``.address`` for PortAudio, ``.ctypes`` for Python),
    loaded from the disk cache or compiled (about 15 s on 2 cores) on the first call in a process."""
    return cfunc(CALLBACK_SIG, cache=True, error_model="numpy")(callback)


def is_cached() -> bool:
    """Whether the compiled callback is in Numba's disk cache (wherever it lives), without compiling it."""
    from numba.core.caching import FunctionCache

    try:
        return Path(FunctionCache(callback)._cache_file._index_path).exists()
    except AttributeError:  # another Numba's internals: say nothing rather than something wrong
        return True

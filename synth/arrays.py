"""The arrays of the instrument's compiled block, named in one table.

:data:`BLOCK_ARRAYS` lists every array that :func:`singingbowl.synth.block.render_block`
reads or writes: its name, dtype and shape in symbolic dimensions. The voice
pool allocates them from it, the block receives them as one
:class:`BlockArrays` record (a named tuple: fields are read by name in compiled
code, so their order cannot drift), and the real-time callback rebuilds the
same record from a table of addresses (:mod:`singingbowl.synth.live.stream`). Shapes
and dtypes are checked once against the table (:func:`check_block_arrays`).

Dimensions: ``voices``; ``modes`` (the pool's width N); ``channels``;
``max_block`` (samples); ``slots`` (preset slots, :data:`N_SLOTS_PER_VOICE` per
voice); ``state`` = 6N + 4; ``coef_rows``, ``params``, ``work_rows``,
``diag_rows`` from :mod:`singingbowl.layout`; ``ctrl``, ``glob``, ``stats``,
``ring_size`` from :mod:`singingbowl.synth.commands`; ``lanes`` and the ``lane_*``
lengths from :mod:`singingbowl.lanes` (one group of bowls side by side, the
scratch that the block gathers each group into); integers are literal.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from singingbowl.contracts import check_array
from singingbowl.lanes import LANES, lane_sizes
from singingbowl.layout import N_COEF_ROWS, N_DIAG, N_PARAMS, N_WORK_ROWS, state_size

from . import commands as C

#: preset slots per voice: a voice can hold one load waiting for its fade to end
#: while a producer fills the next
N_SLOTS_PER_VOICE = 2

BLOCK_ARRAYS = (
    # name, dtype, shape, what it holds
    ("states", np.float64, ("voices", "state"), "each voice's bowl and puja state (StateLayout)"),
    ("coefs", np.float64, ("voices", 2, "coef_rows", "modes"), "exact-step coefficients, m, c, k"),
    ("orders", np.int64, ("voices", "modes"), "circumferential orders n (padded modes: inert)"),
    ("params", np.float64, ("voices", "params"), "the kernel's scalar parameters"),
    ("works", np.float64, ("voices", "work_rows", "modes"), "the kernel's scratch rows"),
    ("weights", np.float64, ("voices", "modes"), "radiation weight per mode, 0 above the listener's limit"),
    ("lis_c", np.float64, ("voices", "channels", "modes"), "listener weights w_n cos(n alpha)"),
    ("lis_s", np.float64, ("voices", "channels", "modes"), "listener weights w_n sin(n alpha)"),
    ("lis_c_to", np.float64, ("voices", "channels", "modes"), "the listener weights lis_c glides to"),
    ("lis_s_to", np.float64, ("voices", "channels", "modes"), "the listener weights lis_s glides to"),
    ("lis_left", np.float64, ("voices",), "samples left of the glide to lis_c_to, lis_s_to (0: none)"),
    ("azimuths", np.float64, ("channels",), "listener azimuths, rad"),
    ("slot_coefs", np.float64, ("slots", 2, "coef_rows", "modes"), "presets waiting to load"),
    ("slot_orders", np.int64, ("slots", "modes"), ""),
    ("slot_params", np.float64, ("slots", "params"), ""),
    ("slot_works", np.float64, ("slots", "work_rows", "modes"), ""),
    ("slot_weights", np.float64, ("slots", "modes"), ""),
    ("slot_busy", np.int64, ("slots",), "0: free for a producer; 1: filled, the block's until it loads"),
    ("pending", np.int64, ("voices",), "slot a voice loads when its fade ends, -1: none"),
    ("ctrl", np.float64, ("voices", "ctrl"), "per-voice controls (commands.K_*)"),
    ("glob", np.float64, ("glob",), "global controls (commands.G_*)"),
    ("cmds", np.float64, ("ring_size", 3), "command ring: code, voice, value"),
    ("ring", np.int64, (2,), "command ring counters: written, read"),
    ("stats", np.int64, ("stats",), "counters (commands.S_*)"),
    ("fbuf", np.float64, ("voices", "max_block"), "scratch: force per sample, N"),
    ("sbuf", np.float64, ("voices", "max_block"), "scratch: speed per sample, m/s"),
    ("gbuf", np.float64, ("voices", "max_block"), "scratch: voice gain per sample"),
    ("vout", np.float64, ("channels", "max_block"), "scratch: one voice's output, m/s"),
    ("mix", np.float64, ("channels", "max_block"), "scratch: the mix, m/s"),
    ("no_diag", np.float64, ("diag_rows", 0), "empty diagnostics"),
    ("lane_modes", np.float64, ("lane_modes",), "scratch: a group's mode states (singingbowl.lanes layout)"),
    ("lane_consts", np.float64, ("lane_consts",), "scratch: a group's exact-step coefficients, m, k, 1/n"),
    ("lane_listen", np.float64, ("lane_listen",), "scratch: a group's listener weights"),
    ("lane_rows", np.float64, ("lane_rows",), "scratch: a group's parameters, puja state and per-step scalars"),
    ("lane_status", np.int64, ("lanes",), "scratch: a group's kernel status per lane"),
    ("lane_force", np.float64, ("lane_samples",), "scratch: a group's force per sample and lane, N"),
    ("lane_speed", np.float64, ("lane_samples",), "scratch: a group's speed per sample and lane, m/s"),
    ("lane_out", np.float64, ("lane_out",), "scratch: a group's output per sample, channel and lane, m/s"),
)

BlockArrays = namedtuple("BlockArrays", [row[0] for row in BLOCK_ARRAYS])
#: position of each field in :data:`BLOCK_ARRAYS`, by name
FIELD = namedtuple("BlockFields", BlockArrays._fields)(*range(len(BLOCK_ARRAYS)))


def dimensions(voices: int, modes: int, channels: int, max_block: int) -> dict:
    """The sizes of the symbolic dimensions of :data:`BLOCK_ARRAYS`."""
    return {
        "voices": voices, "modes": modes, "channels": channels, "max_block": max_block,
        "slots": N_SLOTS_PER_VOICE * voices, "state": state_size(modes), "coef_rows": N_COEF_ROWS,
        "params": N_PARAMS, "work_rows": N_WORK_ROWS, "diag_rows": N_DIAG, "ctrl": C.N_CTRL,
        "glob": C.N_GLOB, "stats": C.N_STATS, "ring_size": C.RING_SIZE, "lanes": LANES,
        "lane_samples": max_block * LANES, "lane_out": max_block * channels * LANES,
        **{f"lane_{k}": size for k, size in lane_sizes(modes, channels).items() if k != "status"},
    }


def _shape(dims, symbolic):
    return tuple(d if isinstance(d, int) else dims[d] for d in symbolic)


#: bytes every array starts on: a cache line. A group's lane rows are 8 float64 (64 bytes): read
#: from a row that starts 16 bytes into a line, every vector load straddles two lines, and the voices
#: side by side ran 27 % slower (86-90 against 69-71 ns a voice-sample, offsets 16 and 48 against 0
#: and 32, one process); NumPy's own alignment is 16 bytes, so that was down to chance
ALIGN_BYTES = 64


def aligned_zeros(shape, dtype, align: int = ALIGN_BYTES) -> np.ndarray:
    """A zeroed, C-contiguous array whose data starts on an ``align``-byte boundary (an empty one
    holds no data: its address is NumPy's)."""
    dtype = np.dtype(dtype)
    count = int(np.prod(shape, dtype=np.int64))
    raw = np.zeros(count * dtype.itemsize + align, dtype=np.uint8)
    start = -raw.ctypes.data % align
    return raw[start:start + count * dtype.itemsize].view(dtype).reshape(shape)


def allocate(dims: dict) -> BlockArrays:
    """Zeroed, C-contiguous arrays for the dimensions ``dims``, each on a cache line
    (:data:`ALIGN_BYTES`)."""
    return BlockArrays(*(aligned_zeros(_shape(dims, shape), dtype) for _, dtype, shape, _ in BLOCK_ARRAYS))


def check_block_arrays(arrays: BlockArrays, dims: dict) -> None:
    """Every array of ``arrays`` has the dtype and shape of the table (and is
    C-contiguous, as the real-time callback reads them by address)."""
    if not isinstance(arrays, BlockArrays):
        raise TypeError(f"expected BlockArrays, got {type(arrays).__name__}")
    for (name, dtype, shape, _), array in zip(BLOCK_ARRAYS, arrays):
        check_array(name, array, _shape(dims, shape), dtype, writable=True, contiguous=True)

"""The table of array addresses through which compiled code with no Python objects finds the
instrument's arrays: the real-time callback (:mod:`singingbowl.synth.live.stream`, PortAudio's ``userData``)
and the plugin's entry points (:mod:`singingbowl.synth.plugin.dsp`).

Per array of :data:`singingbowl.synth.arrays.BLOCK_ARRAYS`, in order, ``SLOTS`` int64: its address,
then up to four dimensions; then the number of channels and the largest block. :func:`unpack_table`
rebuilds the :class:`~singingbowl.synth.arrays.BlockArrays` from it inside compiled code;
:func:`address_table` writes it for a pool and checks that what :func:`unpack_table` rebuilds is
the pool's arrays. Apart from the callback's module, so that checking a table does not compile the
callback.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from singingbowl.cache_guard import ensure_fresh_cache

_HERE = Path(__file__).resolve().parent
# the table's check reads the arrays' layout: its cache follows it
ensure_fresh_cache(_HERE, ("table",), (_HERE / "arrays.py", _HERE / "table.py"), "synth-table")

from .arrays import BLOCK_ARRAYS, FIELD, BlockArrays, check_block_arrays  # noqa: E402

SLOTS = 5  # per array: address, then up to four dimensions
N_ARRAYS = len(BLOCK_ARRAYS)
TABLE_LEN = N_ARRAYS * SLOTS + 2  # + channels, max_block


@intrinsic
def _address_as_pointer(typingctx, address):
    """An int64 address as a ``void *`` (for carray)."""
    sig = types.voidptr(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


# views of table entry k, one per (dtype, ndim) that BLOCK_ARRAYS uses
@njit(inline="always")
def _f1(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1],), np.float64)


@njit(inline="always")
def _i1(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1],), np.int64)


@njit(inline="always")
def _f2(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1], t[b + 2]), np.float64)


@njit(inline="always")
def _i2(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1], t[b + 2]), np.int64)


@njit(inline="always")
def _f3(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1], t[b + 2], t[b + 3]), np.float64)


@njit(inline="always")
def _f4(t, k):
    b = k * SLOTS
    return carray(_address_as_pointer(t[b]), (t[b + 1], t[b + 2], t[b + 3], t[b + 4]), np.float64)




@njit(inline="always")
def unpack_table(t):
    """The pool's :class:`BlockArrays` rebuilt from the address table, field by name."""
    return BlockArrays(
        states=_f2(t, FIELD.states), coefs=_f4(t, FIELD.coefs), orders=_i2(t, FIELD.orders),
        params=_f2(t, FIELD.params), works=_f3(t, FIELD.works), weights=_f2(t, FIELD.weights),
        lis_c=_f3(t, FIELD.lis_c), lis_s=_f3(t, FIELD.lis_s),
        lis_c_to=_f3(t, FIELD.lis_c_to), lis_s_to=_f3(t, FIELD.lis_s_to), lis_left=_f1(t, FIELD.lis_left),
        azimuths=_f1(t, FIELD.azimuths),
        slot_coefs=_f4(t, FIELD.slot_coefs), slot_orders=_i2(t, FIELD.slot_orders),
        slot_params=_f2(t, FIELD.slot_params), slot_works=_f3(t, FIELD.slot_works),
        slot_weights=_f2(t, FIELD.slot_weights), slot_busy=_i1(t, FIELD.slot_busy),
        pending=_i1(t, FIELD.pending), ctrl=_f2(t, FIELD.ctrl), glob=_f1(t, FIELD.glob),
        cmds=_f2(t, FIELD.cmds), ring=_i1(t, FIELD.ring), stats=_i1(t, FIELD.stats),
        fbuf=_f2(t, FIELD.fbuf), sbuf=_f2(t, FIELD.sbuf), gbuf=_f2(t, FIELD.gbuf),
        vout=_f2(t, FIELD.vout), mix=_f2(t, FIELD.mix), no_diag=_f2(t, FIELD.no_diag),
        lane_modes=_f1(t, FIELD.lane_modes), lane_consts=_f1(t, FIELD.lane_consts),
        lane_listen=_f1(t, FIELD.lane_listen), lane_rows=_f1(t, FIELD.lane_rows),
        lane_status=_i1(t, FIELD.lane_status),
        lane_force=_f1(t, FIELD.lane_force), lane_speed=_f1(t, FIELD.lane_speed), lane_out=_f1(t, FIELD.lane_out),
    )


@njit(cache=True)  # cached: compiled at every start it cost play 2-3 s
def _unpack_for_check(t):
    return unpack_table(t)


def address_table(pool) -> np.ndarray:
    """The int64 table of array addresses and shapes that the callback reads,
    checked: the arrays the callback rebuilds from it are the pool's, field by
    field (same address, shape and dtype)."""
    check_block_arrays(pool.arrays, pool.dims)
    table = np.zeros(TABLE_LEN, dtype=np.int64)
    for k, a in enumerate(pool.arrays):
        table[k * SLOTS] = a.ctypes.data
        table[k * SLOTS + 1:k * SLOTS + 1 + a.ndim] = a.shape
    table[N_ARRAYS * SLOTS] = pool.n_channels
    table[N_ARRAYS * SLOTS + 1] = pool.max_block
    check_unpacked(_unpack_for_check(table), pool.arrays)
    return table


def check_unpacked(unpacked, arrays) -> None:
    """Every field the callback rebuilds is the pool's array (address, shape, dtype)."""
    for name in BlockArrays._fields:
        got, want = getattr(unpacked, name), getattr(arrays, name)
        if (got.ctypes.data, got.shape, got.dtype) != (want.ctypes.data, want.shape, want.dtype):
            raise RuntimeError(f"the callback's view of {name!r} is not the pool's array: "
                               f"{got.dtype}{got.shape} at {got.ctypes.data:#x}, "
                               f"expected {want.dtype}{want.shape} at {want.ctypes.data:#x}")

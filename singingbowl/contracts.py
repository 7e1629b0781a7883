"""The shapes and dtypes that compiled code relies on, checked once in Python.

Numba does not check bounds: a force array longer than the speed array, an
output array shorter than the block, or a state vector of the wrong length is
read or written past its end, silently or with a segmentation fault. Every
public entry that hands arrays to a kernel (:class:`singingbowl.BowlEngine`,
:func:`singingbowl.simulate`, the instrument's voice pool and
:class:`singingbowl.synth.processor.Processor`) checks them here first, so that
a wrong shape is a :class:`ValueError` that names the array and what was
expected.
"""

from __future__ import annotations

import numpy as np

from .layout import N_COEF_ROWS, N_DIAG, N_PARAMS, N_WORK_ROWS, state_size


class ArrayContractError(ValueError):
    """An array that does not have the shape or dtype a kernel needs."""


def check_array(name: str, array, shape, dtype=np.float64, writable=False, contiguous=False) -> None:
    """``array`` must be an ndarray of ``dtype`` and ``shape`` (C-contiguous if asked).

    ``shape`` may hold ``None`` for a dimension that can be anything. Strided
    views are fine for the kernels (Numba compiles them with strides); only
    code that passes raw addresses (the real-time callback) needs contiguity.
    """
    if not isinstance(array, np.ndarray):
        raise ArrayContractError(f"{name}: expected a numpy array, got {type(array).__name__}")
    want = tuple("any" if s is None else s for s in shape)
    if array.ndim != len(shape) or any(s is not None and a != s for a, s in zip(array.shape, shape)):
        raise ArrayContractError(f"{name}: expected shape {want}, got {array.shape}")
    if array.dtype != np.dtype(dtype):
        raise ArrayContractError(f"{name}: expected dtype {np.dtype(dtype)}, got {array.dtype}")
    if contiguous and not array.flags.c_contiguous:
        raise ArrayContractError(f"{name}: must be C-contiguous (np.ascontiguousarray)")
    if writable and not array.flags.writeable:
        raise ArrayContractError(f"{name}: must be writable")


def check_kernel_arrays(state, coef, orders, par, force, speed, lis_c, lis_s, out, diag, work) -> None:
    """The arguments of :func:`singingbowl.kernel.advance_bowl`, for a bowl of
    ``N = len(orders)`` mode pairs and a block of ``len(force)`` samples."""
    check_array("orders", orders, (None,), np.int64)
    n = orders.shape[0]
    check_array("state", state, (state_size(n),), writable=True)
    check_array("coef", coef, (2, N_COEF_ROWS, n))
    check_array("params", par, (N_PARAMS,))
    check_array("force", force, (None,))
    samples = force.shape[0]
    check_array("speed", speed, (samples,))
    check_array("lis_c", lis_c, (None, n))
    channels = lis_c.shape[0]
    check_array("lis_s", lis_s, (channels, n))
    check_array("out", out, (channels, samples), writable=True)
    if diag.ndim == 2 and diag.shape[1] == 0:
        check_array("diag", diag, (N_DIAG, 0))
    else:
        check_array("diag", diag, (N_DIAG, samples), writable=True)
    check_array("work", work, (N_WORK_ROWS, n), writable=True)


def check_lane_arrays(modes, consts, listen, lane, force, speed, out, status) -> None:
    """The arguments of :func:`singingbowl.lanes.advance_lanes` (but ``m_sub``): one group of
    ``LANES`` bowls with ``N = len(consts) / (N_MODE_CONSTS LANES)`` mode pairs and
    ``len(force) / LANES`` samples (lengths as :func:`singingbowl.lanes.lane_sizes` gives)."""
    from .lanes import LANES, N_MODE_CONSTS, lane_sizes

    check_array("consts", consts, (None,), contiguous=True)
    per_mode = N_MODE_CONSTS * LANES
    if consts.shape[0] == 0 or consts.shape[0] % per_mode:
        raise ArrayContractError(f"consts: expected a positive multiple of {per_mode} values, got {consts.shape[0]}")
    n = consts.shape[0] // per_mode
    check_array("listen", listen, (None,), contiguous=True)
    if listen.shape[0] == 0 or listen.shape[0] % (n * 2 * LANES):
        raise ArrayContractError(f"listen: expected channels x {n * 2 * LANES} values, got {listen.shape[0]}")
    sizes = lane_sizes(n, listen.shape[0] // (n * 2 * LANES))
    check_array("modes", modes, (sizes["modes"],), writable=True, contiguous=True)
    check_array("lane", lane, (sizes["rows"],), writable=True, contiguous=True)
    check_array("status", status, (LANES,), np.int64, writable=True, contiguous=True)
    check_array("force", force, (None,), contiguous=True)
    if force.shape[0] % LANES:
        raise ArrayContractError(f"force: expected samples x {LANES} values, got {force.shape[0]}")
    check_array("speed", speed, (force.shape[0],), contiguous=True)
    channels = listen.shape[0] // (n * 2 * LANES)
    check_array("out", out, (force.shape[0] * channels,), writable=True, contiguous=True)

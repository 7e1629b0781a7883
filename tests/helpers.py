"""Small helpers shared by the tests."""

from dataclasses import replace

import numpy as np

from singingbowl import BowlEngine
from singingbowl.layout import C_MASS, C_STIFF, state_layout


def damped(bowl, zeta=0.02):
    """The same bowl with heavy modal damping, to reach equilibrium quickly."""
    n = bowl.n_modes
    return replace(bowl, damping_a=np.full(n, zeta), damping_b=np.full(n, zeta))


def run_engine(bowl, puja, seconds, *, force=3.0, speed=0.3, side="external", sample_rate=48000.0,
               theta=0.0, **kw):
    """Run a BowlEngine from rest; returns (engine, out, diag)."""
    e = BowlEngine(bowl, puja, sample_rate, side=side, **kw)
    e.contact_angle = theta
    n = int(round(seconds * sample_rate))
    out, diag = e.run(np.full(n, force), np.full(n, speed))
    return e, out, diag


def modal_energies(engine):
    """Energy per mode pair (J) from the engine's state."""
    qa, va, qb, vb = (modal_block(engine, key) for key in ("qa", "va", "qb", "vb"))
    c = engine.coef
    return 0.5 * (c[0, C_MASS] * va**2 + c[0, C_STIFF] * qa**2 + c[1, C_MASS] * vb**2 + c[1, C_STIFF] * qb**2)


def modal_block(engine_or_state, key, n=None):
    """The N values of block ``key`` ("qa", "va", "qb", "vb", "cos_n", "sin_n") of a state vector."""
    state = getattr(engine_or_state, "state", engine_or_state)
    n = engine_or_state.bowl.n_modes if n is None else n
    start = getattr(state_layout(n), key)
    return state[start:start + n]


def copy_package(tree, caches=False):
    """A copy of the package's sources (the instrument's folder and the bank included) under ``tree``,
    importable with ``PYTHONPATH=tree``: for tests that edit or move an install. No compiled code, or with
    ``caches`` the checkout's ``__pycache__`` folders as they are now (what the tests before compiled:
    Numba finds a cached function by its source file's name, line, size and time, which the copy keeps), or,
    where the package is installed from the checkout rather than editable, the installed tree with the
    caches its wheel's build compiled."""
    import shutil
    from pathlib import Path

    import singingbowl

    root = Path(__file__).resolve().parents[1]
    skip = None if caches else shutil.ignore_patterns("__pycache__")
    package = Path(tree) / "singingbowl"
    installed = Path(singingbowl.__file__).resolve().parent
    if caches and installed != root / "singingbowl" and (installed / "synth").is_dir() and (installed / "bank").is_dir():
        # an install from this checkout (CI's `pip install .`): its tree as the wheel laid it out, with the
        # caches its build compiled (from the checkout's, empty there, the compile-ahead took minutes)
        shutil.copytree(installed, package)
        return Path(tree)
    shutil.copytree(root / "singingbowl", package, ignore=skip)  # laid out as pip installs it
    shutil.copytree(root / "synth", package / "synth", ignore=skip)
    shutil.copytree(root / "presets", package / "bank", ignore=skip)
    return Path(tree)


def xruns_beyond_floor(xruns, seconds, floor, floor_seconds, margin=3, p_value=1e-3):
    """Whether ``xruns`` dropped periods in a window of ``seconds`` are more than the machine's own
    floor explains, ``floor`` of them measured in ``floor_seconds`` with the same stream idle.

    They are when they exceed the floor scaled to the window plus ``margin``, *and* they would be
    unlikely if both windows dropped periods at one rate: given the two counts' total, the window's
    share is then binomial with the window's share of the time, and its upper tail at ``xruns`` is
    below ``p_value``. The first rule alone failed at random on this shared machine when its floor
    was not zero (12 in 20 s against a floor of 2 in 5 s: a tail of 0.45; 7 in 3 s against 1 in
    3 s: 0.035); what the tests guard against, a callback that waits on Python, drops hundreds
    (tools/bench_realtime.py: 622 in 10 s), far beyond either rule.
    """
    import math

    if xruns <= floor * seconds / floor_seconds + margin:
        return False
    n = xruns + floor
    share = seconds / (seconds + floor_seconds)
    tail = sum(math.comb(n, k) * share ** k * (1.0 - share) ** (n - k) for k in range(xruns, n + 1))
    return tail < p_value

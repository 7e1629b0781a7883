"""Playability maps: where a bowl sings, over a grid of normal force and puja speed.

:func:`playability_map` runs the linear check of :mod:`singingbowl.linear` at every
grid point (milliseconds each): the growth rate of the least stable motion about
steady sliding, its order and frequency, and every unstable mode. A point where
the growth rate is positive sings (or chatters: the linear check does not see
contact loss); which mode the time domain then sings is decided by mode
competition as well (``docs/physics.md``, section 8a). The grid runs on every
local core by default and gives the same numbers whatever the number of workers.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .linear import steady_sliding_stability
from .model import Bowl, Puja
from .presets import load_bowl, load_puja


@dataclass
class PlayabilityMap:
    """The linear map of a bowl, a puja and a side.

    Attributes
    ----------
    forces_n, speeds_m_per_s : np.ndarray
        The grid's axes, N and m/s.
    growth_rate : np.ndarray [shape=(forces, speeds)]
        Real part of the least stable eigenvalue, 1/s (> 0: it sings).
    order : np.ndarray [shape=(forces, speeds), dtype=int]
        The mode order n of that motion.
    frequency_hz : np.ndarray [shape=(forces, speeds)]
        Its frequency in the frame that turns with the puja, Hz.
    unstable : list of list of list
        Per point, every unstable mode as ``(order, frequency Hz, growth 1/s)``, fastest first.
    """

    bowl: str
    puja: str
    side: str
    forces_n: np.ndarray
    speeds_m_per_s: np.ndarray
    growth_rate: np.ndarray
    order: np.ndarray
    frequency_hz: np.ndarray
    unstable: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"bowl": self.bowl, "puja": self.puja, "side": self.side, "forces_n": self.forces_n.tolist(),
                "speeds_m_per_s": self.speeds_m_per_s.tolist(), "growth_rate_per_s": self.growth_rate.tolist(),
                "order": self.order.tolist(), "frequency_hz": self.frequency_hz.tolist(),
                "unstable": self.unstable}


def _point(args):
    bowl, puja, side, force, speed = args
    r = steady_sliding_stability(bowl, puja, side, force, speed)
    return (r.growth_rate, r.order, r.frequency_hz,
            [(u.order, u.frequency_hz, u.growth_rate) for u in (r.unstable or [])])


def playability_map(bowl="inacio-bowl2", puja="soft", side="external", forces_n=None, speeds_m_per_s=None,
                    workers=None, progress=None) -> PlayabilityMap:
    """The linear playability map over ``forces_n`` x ``speeds_m_per_s`` (N, m/s).

    ``workers``: processes (default: every local core; 1: in this process). The numbers do
    not depend on it. ``progress(done, total)`` is called as points finish.
    """
    bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
    puja = puja if isinstance(puja, Puja) else load_puja(puja)
    forces = np.asarray(forces_n if forces_n is not None else np.geomspace(0.5, 16, 16), dtype=np.float64)
    speeds = np.asarray(speeds_m_per_s if speeds_m_per_s is not None else np.geomspace(0.05, 1.0, 16),
                        dtype=np.float64)
    if forces.ndim != 1 or speeds.ndim != 1 or not (np.all(forces > 0) and np.all(speeds > 0)):
        raise ValueError("forces_n and speeds_m_per_s: one-dimensional grids of positive values (N, m/s)")
    grid = [(bowl, puja, side, float(f), float(v)) for f in forces for v in speeds]
    workers = workers or os.cpu_count() or 1
    results = []
    if workers == 1:
        for k, g in enumerate(grid):
            results.append(_point(g))
            if progress:
                progress(k + 1, len(grid))
    else:
        with ProcessPoolExecutor(workers) as pool:
            for k, res in enumerate(pool.map(_point, grid, chunksize=max(1, len(grid) // (8 * workers)))):
                results.append(res)
                if progress:
                    progress(k + 1, len(grid))
    shape = (len(forces), len(speeds))
    return PlayabilityMap(
        bowl=bowl.name, puja=puja.name, side=side, forces_n=forces, speeds_m_per_s=speeds,
        growth_rate=np.array([r[0] for r in results]).reshape(shape),
        order=np.array([r[1] for r in results], dtype=int).reshape(shape),
        frequency_hz=np.array([r[2] for r in results]).reshape(shape),
        unstable=[[list(map(list, r[3])) for r in results[i * shape[1]:(i + 1) * shape[1]]] for i in range(shape[0])],
    )


def plot_map(m: PlayabilityMap, path, default=None, paper=(3.0, 0.3)) -> None:
    """A heat map of the growth rate (1/s) with the zero contour, the order that grows
    fastest written in each singing region, the paper's point and the bowl's playing
    default marked; log axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    fig, ax = plt.subplots(figsize=(8, 6))
    g = m.growth_rate
    lim = max(1e-3, float(np.nanmax(np.abs(g))))
    mesh = ax.pcolormesh(m.speeds_m_per_s, m.forces_n, g, shading="nearest", cmap="RdBu_r",
                         norm=TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim))
    fig.colorbar(mesh, ax=ax, label="growth rate of the least stable mode (1/s): > 0 sings")
    if np.nanmin(g) < 0 < np.nanmax(g):
        ax.contour(m.speeds_m_per_s, m.forces_n, g, levels=[0.0], colors="k", linewidths=1.5)
    for i in range(0, len(m.forces_n), max(1, len(m.forces_n) // 8)):
        for j in range(0, len(m.speeds_m_per_s), max(1, len(m.speeds_m_per_s) // 8)):
            if g[i, j] > 0:
                ax.text(m.speeds_m_per_s[j], m.forces_n[i], f"({m.order[i, j]},0)", ha="center", va="center",
                        fontsize=7)
    ax.plot(*paper[::-1], "k*", ms=12, label=f"the paper's point ({paper[0]:g} N, {paper[1]:g} m/s)")
    if default is not None:
        ax.plot(default[1], default[0], "o", mfc="none", mec="lime", ms=12, mew=2,
                label=f"the bowl's playing default ({default[0]:g} N, {default[1]:g} m/s)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("puja speed v_T (m/s)")
    ax.set_ylabel("normal force F_N (N)")
    ax.set_title(f"{m.bowl}, {m.puja} puja, rubbed {m.side}: linear check")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)

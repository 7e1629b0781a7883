"""Playability maps: where a bowl sings, over a grid of normal force and puja speed.

:func:`playability_map` runs the linear check of :mod:`singingbowl.linear` at every
grid point (under a millisecond each): the growth rate of the least stable motion
about steady sliding, its order and frequency, and every unstable mode. A point
where the growth rate is positive sings (or chatters: the linear check does not
see contact loss). With ``time_domain=True`` it also rubs the bowl at every point
(:func:`singingbowl.regimes.rub_regime`, ``seconds`` each) and records what the
time domain does: silent, sings (n,0), settling (not yet steady), chatter or irregular, with
the mode, frequency, steady level and time to speak; which mode sings is decided
by mode competition as well (``docs/physics.md``, section 8a; ``docs/maps.md``).

With ``power=True`` it also splits the growth rate of the singing mode (the tangential
(2,0): its radial node at the puja) at every point by the force that does the work
(:func:`singingbowl.linear.power_split`): :class:`PowerMap`, where friction feeds it and
where it takes from it (``docs/physics.md``, section 8c; ``docs/why-internal.md``).

Sweeps run on every local core by default, or on a Dask cluster (``dask=``), give
the same numbers whatever the number of workers, and resume from a partial-results
file (``partial=``) after an interruption (:mod:`singingbowl.sweep`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import numpy as np

from .linear import power_split, steady_sliding_stability
from .model import Bowl, Puja
from .presets import load_bowl, load_puja
from .regimes import FEATURES, REGIMES, RegimeThresholds, map_sample_rate, rub_regime
from .sweep import run_sweep


@dataclass
class TimeDomainMap:
    """What the time domain does at every grid point (arrays of shape (forces, speeds)).

    Attributes
    ----------
    seconds, sample_rate : float
        Length of each run (s) and its rate (Hz).
    thresholds : RegimeThresholds
    regime : np.ndarray [dtype=int]
        Index into :data:`singingbowl.regimes.REGIMES`.
    order : np.ndarray [dtype=int]
        Order n of the mode heard in the final window (0 where nothing is heard).
    frequency_hz, level_db, speak_s : np.ndarray
        Its frequency (Hz), the steady level heard (dB re 1 m/s) and the time to
        speak (s; NaN where it is silent or not yet steady).
    contact_fraction, growth_rate, steadiness, vibration, rise, wander : np.ndarray
        The measured quantities the regime is decided from (:mod:`singingbowl.regimes`).
    unstable : np.ndarray [dtype=bool]
        Where the voice went unstable (muted and reset; the regime is then irregular).
    """

    seconds: float
    sample_rate: float
    thresholds: RegimeThresholds
    regime: np.ndarray
    order: np.ndarray
    frequency_hz: np.ndarray
    level_db: np.ndarray
    speak_s: np.ndarray
    contact_fraction: np.ndarray
    growth_rate: np.ndarray
    steadiness: np.ndarray
    vibration: np.ndarray
    rise: np.ndarray
    wander: np.ndarray
    unstable: np.ndarray

    def count(self, regime: str) -> int:
        """How many points are in ``regime`` (a name of REGIMES)."""
        return int((self.regime == REGIMES.index(regime)).sum())

    def to_json(self) -> dict:
        out = {"seconds": self.seconds, "sample_rate_hz": self.sample_rate, "thresholds": asdict(self.thresholds),
               "regimes": list(REGIMES)}
        for name in FEATURES:
            out[name] = getattr(self, name).tolist()
        return out


#: the parts of the singing mode's growth rate a :class:`PowerMap` holds, in this order (1/s)
POWER_PARTS = ("growth_rate", "friction_normal", "friction_slope", "contact", "contact_damping_loss",
               "modal_damping")
#: the parts :meth:`PowerMap.dominant` chooses from
DOMINANT_PARTS = ("friction_normal", "friction_slope", "contact", "modal_damping")


@dataclass
class PowerMap:
    """The power split of the singing mode, the tangential (2,0), at every grid point
    (:func:`singingbowl.linear.power_split`; arrays of shape (forces, speeds), 1/s; NaN where
    the two (2,0) motions mix so that neither is tangential at the puja).

    Attributes
    ----------
    growth_rate : np.ndarray
        sigma of the singing mode, 1/s: ``friction_normal + friction_slope + contact + modal_damping``.
    friction_normal : np.ndarray
        What friction does through the oscillation of the normal force, ``mu(w) delta F_N``, 1/s.
    friction_slope : np.ndarray
        What it does through the slope of the friction curve, ``F_N mu'(w) delta w``, 1/s.
    contact : np.ndarray
        The radial contact force's work (spring K_c, damper C_c, moving load), 1/s.
    contact_damping_loss : np.ndarray
        The contact damper's loss, already inside ``contact`` (>= 0), 1/s.
    modal_damping : np.ndarray
        The modal dampers' work (<= 0), 1/s.
    """

    growth_rate: np.ndarray
    friction_normal: np.ndarray
    friction_slope: np.ndarray
    contact: np.ndarray
    contact_damping_loss: np.ndarray
    modal_damping: np.ndarray

    @property
    def friction(self) -> np.ndarray:
        """The friction's part of the singing mode's growth rate, ``mu delta F_N + F_N mu' delta w``
        (1/s; > 0: friction feeds the singing mode, < 0: it takes from it)."""
        return self.friction_normal + self.friction_slope

    def dominant(self) -> np.ndarray:
        """Per point, the index into :data:`DOMINANT_PARTS` of the part with the largest magnitude
        (-1 where the singing mode is not defined)."""
        stack = np.abs(np.stack([getattr(self, name) for name in DOMINANT_PARTS]))
        return np.where(np.all(np.isfinite(stack), axis=0), np.argmax(np.nan_to_num(stack, nan=-1.0), axis=0), -1)

    def to_json(self) -> dict:
        return {f"{name}_per_s": getattr(self, name).tolist() for name in POWER_PARTS}


@dataclass
class PlayabilityMap:
    """The map of a bowl, a puja and a side.

    Attributes
    ----------
    forces_n, speeds_m_per_s : np.ndarray
        The grid's axes, N and m/s.
    growth_rate : np.ndarray [shape=(forces, speeds)]
        Linear check: real part of the least stable eigenvalue, 1/s (> 0: it sings).
    order : np.ndarray [shape=(forces, speeds), dtype=int]
        The mode order n of that motion.
    frequency_hz : np.ndarray [shape=(forces, speeds)]
        Its frequency in the frame that turns with the puja, Hz.
    unstable : list of list of list
        Per point, every unstable mode as ``(order, frequency Hz, growth 1/s)``, fastest first.
    time_domain : TimeDomainMap or None
        What the time domain does, where it was run.
    power : PowerMap or None
        The power split of the singing mode, where it was asked for.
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
    time_domain: TimeDomainMap | None = None
    power: PowerMap | None = None

    def to_json(self) -> dict:
        out = {"bowl": self.bowl, "puja": self.puja, "side": self.side, "forces_n": self.forces_n.tolist(),
               "speeds_m_per_s": self.speeds_m_per_s.tolist(), "growth_rate_per_s": self.growth_rate.tolist(),
               "order": self.order.tolist(), "frequency_hz": self.frequency_hz.tolist(),
               "unstable": self.unstable}
        if self.time_domain is not None:
            out["time_domain"] = self.time_domain.to_json()
        if self.power is not None:
            out["power"] = self.power.to_json()
        return out


def _linear_point(bowl, puja, side, force, speed):
    r = steady_sliding_stability(bowl, puja, side, force, speed)
    return [r.growth_rate, r.order, r.frequency_hz,
            [[u.order, u.frequency_hz, u.growth_rate] for u in (r.unstable or [])]]


def _power_point(bowl, puja, side, force, speed):
    """The singing mode's parts (:data:`POWER_PARTS`, 1/s) at one point; NaN where it is not defined."""
    mode = next((m for m in power_split(bowl, puja, side, force, speed, orders=(2,))
                 if m.motion == "tangential"), None)
    return [float("nan") if mode is None else float(getattr(mode, name)) for name in POWER_PARTS]


def _fingerprint(obj) -> str:
    """A short hash of a bowl's or puja's parameters: a partial sweep of an edited preset is another sweep."""
    fields = {k: (np.asarray(v).tolist() if isinstance(v, (np.ndarray, tuple)) else v)
              for k, v in sorted(vars(obj).items())}
    return hashlib.sha256(json.dumps(fields, sort_keys=True, default=str).encode()).hexdigest()[:16]


def playability_map(bowl="inacio-bowl2", puja="soft", side="external", forces_n=None, speeds_m_per_s=None,
                    workers=None, progress=None, *, time_domain=False, seconds=6.0, sample_rate=None,
                    thresholds=RegimeThresholds(), partial=None, dask=None, power=False) -> PlayabilityMap:
    """The playability map over ``forces_n`` x ``speeds_m_per_s`` (N, m/s).

    Parameters
    ----------
    bowl, puja : Bowl, Puja or str
    side : {"external", "internal"}
    forces_n, speeds_m_per_s : array_like
        One-dimensional grids of positive values (default: 16 log-spaced values each,
        0.5-16 N and 0.05-1 m/s).
    workers : int, optional
        Local processes (default: every core; 1: in this process). The numbers do not
        depend on it.
    progress : callable, optional
        ``progress(done, total)`` as points finish (the linear and the time-domain points).
    time_domain : bool
        Also rub the bowl at every point for ``seconds`` (s) at ``sample_rate`` (Hz; default
        :func:`singingbowl.regimes.map_sample_rate`: 24 kHz for a bowl whose modes are all
        below 6 kHz, else 48 kHz).
    thresholds : RegimeThresholds
        What separates the time-domain regimes.
    partial : str, optional
        A partial-results file: the sweep appends each finished point to it and, run
        again with the same arguments, resumes from it (:mod:`singingbowl.sweep`).
    dask : str or distributed.Client, optional
        Run the points on this Dask cluster instead of local processes.
    power : bool
        Also split the singing mode's growth rate at every point (:class:`PowerMap`, about 5 ms a point).
    """
    bowl = bowl if isinstance(bowl, Bowl) else load_bowl(bowl)
    puja = puja if isinstance(puja, Puja) else load_puja(puja)
    if side not in ("external", "internal"):
        raise ValueError(f"side: 'external' or 'internal', got {side!r}")
    forces = np.asarray(forces_n if forces_n is not None else np.geomspace(0.5, 16, 16), dtype=np.float64)
    speeds = np.asarray(speeds_m_per_s if speeds_m_per_s is not None else np.geomspace(0.05, 1.0, 16),
                        dtype=np.float64)
    if forces.ndim != 1 or speeds.ndim != 1 or not (np.all(forces > 0) and np.all(speeds > 0)):
        raise ValueError("forces_n and speeds_m_per_s: one-dimensional grids of positive values (N, m/s)")
    shape = (len(forces), len(speeds))
    points = [(float(f), float(v)) for f in forces for v in speeds]
    key = {"format": 1, "bowl": bowl.name, "bowl_hash": _fingerprint(bowl), "puja": puja.name,
           "puja_hash": _fingerprint(puja), "side": side, "forces_n": forces.tolist(),
           "speeds_m_per_s": speeds.tolist(), "time_domain": bool(time_domain)}
    tasks = [(_linear_point, (bowl, puja, side, f, v)) for f, v in points]
    if power:
        key["power"] = True  # only then: the partial files of sweeps without it stay valid
        tasks += [(_power_point, (bowl, puja, side, f, v)) for f, v in points]
    n_lin = len(tasks)
    if time_domain:
        sample_rate = map_sample_rate(bowl) if sample_rate is None else float(sample_rate)
        key.update(seconds=float(seconds), sample_rate_hz=float(sample_rate), thresholds=asdict(thresholds))
        tasks += [(rub_regime, (bowl, puja, side, f, v, float(seconds), float(sample_rate), thresholds))
                  for f, v in points]
    n_points = len(points)

    def check(i, r):  # a resumed line must look like the result of its point
        if i < n_points:
            return isinstance(r, list) and len(r) == 4 and isinstance(r[3], list)
        if i < n_lin:
            return isinstance(r, list) and len(r) == len(POWER_PARTS)
        return i < len(tasks) and isinstance(r, dict) and all(name in r for name in FEATURES)

    results = run_sweep(_call, tasks, workers=workers, chunk_size=4 if time_domain else 64, progress=progress,
                        partial=partial, key=key, dask=dask, check=check)
    lin = results[:len(points)]
    m = PlayabilityMap(
        bowl=bowl.name, puja=puja.name, side=side, forces_n=forces, speeds_m_per_s=speeds,
        growth_rate=np.array([r[0] for r in lin]).reshape(shape),
        order=np.array([r[1] for r in lin], dtype=int).reshape(shape),
        frequency_hz=np.array([r[2] for r in lin]).reshape(shape),
        unstable=[[[list(u) for u in r[3]] for r in lin[i * shape[1]:(i + 1) * shape[1]]] for i in range(shape[0])],
    )
    if power:
        split = np.array(results[n_points:n_lin], dtype=np.float64).reshape(shape + (len(POWER_PARTS),))
        m.power = PowerMap(**{name: split[..., k] for k, name in enumerate(POWER_PARTS)})
    if time_domain:
        td = results[n_lin:]

        def grid(name, dtype=float):
            return np.array([r[name] for r in td], dtype=dtype).reshape(shape)

        m.time_domain = TimeDomainMap(
            seconds=float(seconds), sample_rate=float(sample_rate), thresholds=thresholds,
            regime=grid("regime", int), order=grid("order", int), frequency_hz=grid("frequency_hz"),
            level_db=grid("level_db"), speak_s=grid("speak_s"), contact_fraction=grid("contact_fraction"),
            growth_rate=grid("growth_rate"), steadiness=grid("steadiness"), vibration=grid("vibration"),
            rise=grid("rise"), wander=grid("wander"), unstable=grid("unstable", bool))
    return m


def _call(function, args):
    return function(*args)


REGIME_COLOURS = {"silent": "#d9d9d9", "sings": "#1a9850", "settling": "#a6d96a", "chatter": "#fdae61",
                  "irregular": "#d73027"}
SINGS_COLOURS = {2: "#1a9850", 3: "#3288bd", 4: "#5e4fa2"}  # (2,0), (3,0), (4,0) and above


def plot_map(m: PlayabilityMap, path, default=None, paper=(3.0, 0.3), show="sings") -> None:
    """Draw the map to ``path`` (PNG).

    ``show="sings"`` (the default), the linear map: a heat map of the growth rate (1/s)
    with its zero contour and the order that grows fastest written in each singing
    region. With a time-domain map: the regimes (each colour named in the legend, the
    order heard written on the singing points) with the linear zero contour drawn over
    them, and below it the steady level heard (dB) and the time to speak (s).
    ``show="power"`` (the map needs its :class:`PowerMap`): the friction's part of the
    singing mode's growth rate, where it feeds the mode and where it takes from it, with
    the part of the growth rate that dominates written on the points (below the regimes,
    with a time-domain map). All: the paper's point (``paper``: N, m/s) and the playing
    default (``default``) marked; log axes.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if show not in ("sings", "power"):
        raise ValueError(f"show: 'sings' or 'power', got {show!r}")
    if show == "power":
        if m.power is None:
            raise ValueError("show='power': the map has no power split (playability_map(..., power=True))")
        if m.time_domain is None:
            fig, ax = plt.subplots(figsize=(9, 7.5))
            _power_panel(fig, ax, m)
            _axes(ax, m, default, paper, legend=True)
        else:
            fig, (top, ax) = plt.subplots(2, 1, figsize=(10, 14))
            _regime_panel(top, m)
            _axes(top, m, default, paper, legend=True)
            top.set_title(f"{m.bowl}, {m.puja} puja, rubbed {m.side}: time domain "
                          f"({m.time_domain.seconds:g} s a point) and the linear check")
            _power_panel(fig, ax, m)
            _axes(ax, m, default, paper, legend=True)
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        return
    if m.time_domain is None:
        fig, ax = plt.subplots(figsize=(9, 7))
        _linear_panel(fig, ax, m)
        title = (f"{m.bowl}, {m.puja} puja, rubbed {m.side}: the linear check only\n"
                 "red: a mode can grow out of steady sliding. Whether the bowl then sings, chatters\n"
                 "or stays irregular is not shown: `singingbowl map --time-domain` rubs it at every point")
    else:
        fig = plt.figure(figsize=(10, 11))
        grid = fig.add_gridspec(2, 2, height_ratios=(1.6, 1.0))
        ax = fig.add_subplot(grid[0, :])
        _regime_panel(ax, m)
        td = m.time_domain
        steady = np.isin(td.regime, [REGIMES.index(r) for r in ("sings", "chatter", "irregular")])
        for k, (values, label, cmap) in enumerate(((td.level_db, "steady level heard (dB re 1 m/s)", "magma"),
                                                   (td.speak_s, "time to speak (s, within 6 dB)", "viridis_r"))):
            sub = fig.add_subplot(grid[1, k])
            shown = np.ma.masked_where(~steady | ~np.isfinite(values), values)  # blank: silent or not yet steady
            mesh = sub.pcolormesh(m.speeds_m_per_s, m.forces_n, shown, shading="nearest", cmap=cmap)
            fig.colorbar(mesh, ax=sub, label=label)
            _axes(sub, m, default, paper, legend=False)
        title = (f"{m.bowl}, {m.puja} puja, rubbed {m.side}: time domain ({td.seconds:g} s a point) "
                 "and the linear check")
    _axes(ax, m, default, paper, legend=True)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _linear_panel(fig, ax, m):
    from matplotlib.colors import TwoSlopeNorm

    g = m.growth_rate
    # the colours span most of the map (a few fast-growing points would leave the rest white)
    finite = np.abs(g[np.isfinite(g)])
    lim = max(1e-3, float(np.percentile(finite, 80)) if finite.size else 1.0)
    mesh = ax.pcolormesh(m.speeds_m_per_s, m.forces_n, np.clip(g, -lim, lim), shading="nearest", cmap="RdBu_r",
                         norm=TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim))
    fig.colorbar(mesh, ax=ax, label="growth rate of the least stable mode (1/s, clipped)")
    _zero_contour(ax, m)
    for i, j in _label_points(m):
        if g[i, j] > 0:
            ax.text(m.speeds_m_per_s[j], m.forces_n[i], f"({m.order[i, j]},0)\ncan grow", ha="center",
                    va="center", fontsize=6)


#: how :func:`plot_map` writes the dominant part of the singing mode's growth rate on a point
DOMINANT_WORDS = {"friction_normal": r"$\mu\,\delta F_N$", "friction_slope": r"$F_N\,\mu'\,\delta w$",
                  "contact": "contact", "modal_damping": "modal\ndamping"}


def _power_panel(fig, ax, m):
    """The friction's part of the singing mode's growth rate (1/s, red: it feeds the mode, blue: it takes),
    its zero contour (dashed) and the singing mode's own (solid), and on the labelled points the part of the
    growth rate with the largest magnitude, with its sign."""
    from matplotlib.colors import TwoSlopeNorm

    pw = m.power
    fr = pw.friction
    finite = np.abs(fr[np.isfinite(fr)])
    lim = max(1e-3, float(np.percentile(finite, 90)) if finite.size else 1.0)
    mesh = ax.pcolormesh(m.speeds_m_per_s, m.forces_n, np.ma.masked_invalid(np.clip(fr, -lim, lim)),
                         shading="nearest", cmap="RdBu_r", norm=TwoSlopeNorm(vmin=-lim, vcenter=0.0, vmax=lim))
    fig.colorbar(mesh, ax=ax, label="friction's part of the singing mode's growth rate, "
                                    r"$\mu\,\delta F_N + F_N\,\mu'\,\delta w$ (1/s, clipped)")
    for values, style, label in ((fr, "--", "friction's part is zero"),
                                 (pw.growth_rate, "-", "the singing mode's growth rate is zero")):
        if values.shape[0] > 1 and values.shape[1] > 1 and np.nanmin(values) < 0 < np.nanmax(values):
            ax.contour(m.speeds_m_per_s, m.forces_n, np.nan_to_num(values, nan=0.0), levels=[0.0], colors="k",
                       linewidths=1.5, linestyles=style)
            ax.plot([], [], "k" + style, lw=1.5, label=label)
    dominant = pw.dominant()
    for i, j in _label_points(m):
        if dominant[i, j] >= 0:
            name = DOMINANT_PARTS[dominant[i, j]]
            ax.text(m.speeds_m_per_s[j], m.forces_n[i], f"{DOMINANT_WORDS[name]}\n{getattr(pw, name)[i, j]:+.2f}",
                    ha="center", va="center", fontsize=6)
    ax.set_title(f"{m.bowl}, {m.puja} puja, rubbed {m.side}: where friction feeds the singing mode "
                 "(tangential (2,0)) and where it takes from it\nred: friction feeds it, blue: it takes; "
                 "written: the largest part of its growth rate (1/s; docs/why-internal.md)", fontsize=9)


def _regime_panel(ax, m):
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    td = m.time_domain
    # one colour per regime; the singing points coloured by the order they sing
    codes = np.where(td.regime == REGIMES.index("sings"), len(REGIMES) - 2 + np.clip(td.order, 2, 4), td.regime)
    palette = [REGIME_COLOURS[r] for r in REGIMES] + [SINGS_COLOURS[n] for n in (2, 3, 4)]
    ax.pcolormesh(m.speeds_m_per_s, m.forces_n, codes, shading="nearest", cmap=ListedColormap(palette),
                  vmin=-0.5, vmax=len(palette) - 0.5)
    _zero_contour(ax, m)
    for i, j in _label_points(m):
        if td.regime[i, j] in (REGIMES.index("sings"), REGIMES.index("chatter"), REGIMES.index("settling")):
            ax.text(m.speeds_m_per_s[j], m.forces_n[i], f"{td.order[i, j]}", ha="center", va="center",
                    fontsize=7, color="white" if td.regime[i, j] == REGIMES.index("sings") else "black")
    handles = [Patch(color=SINGS_COLOURS[n], label=f"sings ({n},0)" if n < 4 else "sings (4,0) or higher")
               for n in (2, 3, 4) if np.any((td.regime == REGIMES.index("sings")) & (np.clip(td.order, 2, 4) == n))]
    labels = {"silent": "silent", "settling": "sings, level not yet steady", "chatter": "chatter (the puja bounces)",
              "irregular": "irregular (no steady state)"}
    handles += [Patch(color=REGIME_COLOURS[r], label=text) for r, text in labels.items() if td.count(r)]
    ax.add_artist(ax.legend(handles=handles, loc="upper left", fontsize=8, title="time domain (number: n heard)",
                            title_fontsize=8, framealpha=0.9))


def _zero_contour(ax, m):
    g = m.growth_rate
    if g.shape[0] > 1 and g.shape[1] > 1 and np.nanmin(g) < 0 < np.nanmax(g):
        ax.contour(m.speeds_m_per_s, m.forces_n, g, levels=[0.0], colors="k", linewidths=1.5)
        ax.plot([], [], "k-", lw=1.5, label="linear check: zero growth")


def _label_points(m):
    step_i = max(1, len(m.forces_n) // 8)
    step_j = max(1, len(m.speeds_m_per_s) // 8)
    return [(i, j) for i in range(0, len(m.forces_n), step_i) for j in range(0, len(m.speeds_m_per_s), step_j)]


def _axes(ax, m, default, paper, legend):
    if paper is not None:
        ax.plot(*paper[::-1], "k*", ms=12, label=f"the paper's point ({paper[0]:g} N, {paper[1]:g} m/s)")
    if default is not None:
        ax.plot(default[1], default[0], "o", mfc="none", mec="magenta", ms=12, mew=2,
                label=f"the bowl's playing default ({default[0]:g} N, {default[1]:g} m/s)")
    if len(m.speeds_m_per_s) > 1:
        ax.set_xscale("log")
    if len(m.forces_n) > 1:
        ax.set_yscale("log")
    ax.set_xlabel("puja speed v_T (m/s)")
    ax.set_ylabel("normal force F_N (N)")
    if legend:
        ax.legend(loc="lower right", fontsize=8)

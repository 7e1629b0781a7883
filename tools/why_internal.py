"""Why a bowl rubbed inside does not sing: the power split of the singing mode, measured and shown (issue 34).

Usage: python tools/why_internal.py [--quick] [--out docs/why-internal.md]

Writes docs/why-internal.md and its figures in docs/why-internal/ (the folder beside the page, named after
it). Every number on the page is computed by this run; the claims the prose makes in words (which part
changes sign, which mode is the least stable inside, what the time domain does) are checked by the run,
which stops with the claim that failed rather than write a page that no longer holds.

What it computes:

- the linear power split (``singingbowl.linear.power_split``, docs/physics.md section 8c) of the singing
  mode, the tangential (2,0), and of the least stable mode, against force (1-8 N at 0.3 m/s) and speed
  (0.1-0.6 m/s at 3 N), outside and inside, with the soft and the rigid puja of the seed paper, for three
  bank bowls of different sizes; where inside the singing mode and the radial (2,0) grow; the least stable
  mode inside over a grid of force and speed; the rigid puja's radial (2,0) against the contact damping;
- the time domain: a rub started at steady sliding plus the singing mode's shape (``sliding_state``),
  outside and inside, its cycle-averaged powers (``power_friction`` and the rest) over the growth and the
  song, and the linear check of tests/test_power_split.py; what the real (split) bowls do when rubbed
  (``singingbowl.regimes.rub_regime``); a struck bowl rubbed inside.

The full run takes about 30 s on one core (25 s of computing, the figures the rest); ``--quick`` runs coarse
grids and short runs (about 10 s; the test's path, tests/test_power_split.py): its page is not the documented
one (some of the time-domain claims need the full runs and are not checked there).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import singingbowl as sb
from singingbowl.linear import power_split, sliding_state
from singingbowl.maps import playability_map, plot_map
from singingbowl.regimes import REGIMES, map_sample_rate, rub_regime

#: three bank bowls of different sizes (rim diameter 120, 152 and 285 mm)
BOWLS = ("terwagne-tibet3", "inacio-bowl2", "imbery-285")
#: the seed paper's two pujas
PUJAS = ("soft", "rigid")
SIDES = ("external", "internal")
SIDE_WORD = {"external": "outside", "internal": "inside"}
#: the paper's point: F_N (N), v_T (m/s)
PAPER = (3.0, 0.3)
#: the points of the tables (the figures use finer grids)
TABLE_FORCES = (1.0, 2.0, 4.0, 8.0)
TABLE_SPEEDS = (0.1, 0.2, 0.3, 0.45, 0.6)
#: the picture of ``singingbowl map --show power`` the page shows (Bowl 2, soft puja, inside)
MAP_FIGURE = "map-power-inacio-bowl2-soft-internal.png"
#: the parts of a growth rate, in the order the tables give them
PARTS = ("growth_rate", "friction_normal", "friction_slope", "contact", "contact_damping_loss", "modal_damping")
PART_WORD = {"growth_rate": "σ", "friction_normal": "μ δF_N", "friction_slope": "F_N μ′ δw",
             "contact": "contact", "contact_damping_loss": "(C_c loss)", "modal_damping": "modal damping"}
PART_TEX = {"growth_rate": r"growth rate $\sigma$", "friction_normal": r"friction, $\mu\,\delta F_N$",
            "friction_slope": r"friction, $F_N\,\mu'\,\delta w$", "contact": "contact (spring, damper, moving load)",
            "contact_damping_loss": r"$C_c$ loss (inside contact)", "modal_damping": "modal damping"}
PART_COLOUR = {"growth_rate": "k", "friction_normal": "#d73027", "friction_slope": "#fc8d59", "contact": "#4575b4",
               "contact_damping_loss": "#91bfdb", "modal_damping": "#7f7f7f"}


class ClaimError(RuntimeError):
    """A sentence of the page no longer holds for the numbers of this run."""


def claim(ok, what):
    if not ok:
        raise ClaimError(what)


# --- the linear split ----------------------------------------------------------------------------------------


def mu_of(puja, v):
    """The friction coefficient mu(v) of Eq. 13 at the slip v (m/s, sliding)."""
    return puja.mu_d + (puja.mu_s - puja.mu_d) * np.exp(-abs(v) / puja.v0_m_per_s)


def split_point(bowl, puja, side, force_n, speed):
    """The split at one point: the singing mode, the radial (2,0) and the least stable mode (all orders)."""
    modes = power_split(bowl, puja, side, force_n, speed, orders=tuple(bowl.orders))

    def find(order, motion):  # None where the two (2,0) motions mix so that neither is tangential at the puja
        return next((m for m in modes if (m.order, m.motion) == (order, motion)), None)

    return {"singing": find(2, "tangential"), "radial": find(2, "radial"), "least": modes[0],
            "mu_omega": float(mu_of(puja, speed) * speed / bowl.radius_m)}


def f20(bowl):
    """The (2,0) pair's mean frequency, Hz (the bowl made symmetric)."""
    return float(bowl.symmetric().frequency_a_hz[0])


def sweeps(bowls, quick):
    """The singing mode's split against force (at 0.3 m/s) and speed (at 3 N), for the figures."""
    forces = np.geomspace(1.0, 8.0, 5 if quick else 22)
    speeds = np.linspace(0.1, 0.6, 5 if quick else 26)
    out = {"forces": forces, "speeds": speeds}
    for bowl in bowls:
        for puja_name in PUJAS:
            puja = sb.load_puja(puja_name)
            for side in SIDES:
                out[bowl.name, puja_name, side, "force"] = [split_point(bowl, puja, side, f, PAPER[1]) for f in forces]
                out[bowl.name, puja_name, side, "speed"] = [split_point(bowl, puja, side, PAPER[0], v) for v in speeds]
    return out


def crossing(fun, lo, hi, n, geometric=False, rising=None, steps=20):
    """The first x in [lo, hi] where ``fun`` changes sign (``rising``: from - to + only, or from + to -), on
    a grid of n then by ``steps`` bisections; ``lo`` where ``fun(lo)`` already has the sign it changes to
    (or is NaN), None where it never crosses."""
    xs = np.geomspace(lo, hi, n) if geometric else np.linspace(lo, hi, n)
    ys = [fun(x) for x in xs]
    if rising is not None and np.isfinite(ys[0]) and (ys[0] > 0) == rising:
        return float(lo)
    for k in range(len(xs) - 1):
        if not (np.isfinite(ys[k]) and np.isfinite(ys[k + 1])):
            continue
        if np.sign(ys[k]) != np.sign(ys[k + 1]) and (rising is None or (ys[k + 1] > ys[k]) == rising):
            a, b, fa = xs[k], xs[k + 1], ys[k]
            for _ in range(steps):
                mid = 0.5 * (a + b)
                fm = fun(mid)
                if np.sign(fm) == np.sign(fa):
                    a, fa = mid, fm
                else:
                    b = mid
            return float(0.5 * (a + b))
    return None


def inside_limits(bowls, quick):
    """Inside: the speed below which the singing mode grows, per force; the force above which it grows at
    0.3 m/s; the speed above which the radial (2,0) grows at 3 N (None: not in 0.05-1.5 m/s)."""
    n, steps = (6, 6) if quick else (30, 20)
    out = {}
    for bowl in bowls:
        for puja_name in PUJAS:
            puja = sb.load_puja(puja_name)

            def singing(force, speed):
                mode = split_point(bowl, puja, "internal", force, speed)["singing"]
                return np.nan if mode is None else mode.growth_rate

            out[bowl.name, puja_name] = {
                "speed_below": {f: crossing(lambda v: singing(f, v), 0.02, 1.5, n, True, False, steps)
                                for f in TABLE_FORCES + (16.0,)},
                "force_above": crossing(lambda f: singing(f, PAPER[1]), 0.2, 200.0, n, True, True, steps),
                "radial_speed_above": crossing(
                    lambda v: split_point(bowl, puja, "internal", PAPER[0], v)["radial"].growth_rate,
                    0.05, 1.5, n, True, True, steps),
            }
    return out


def inside_maps(bowls, quick):
    """The least stable mode inside over a grid of force and speed: order, motion, growth rate."""
    forces = np.geomspace(0.5, 16.0, 4 if quick else 18)
    speeds = np.geomspace(0.05, 1.0, 4 if quick else 18)
    out = {"forces": forces, "speeds": speeds}
    for bowl in bowls:
        for puja_name in PUJAS:
            puja = sb.load_puja(puja_name)
            out[bowl.name, puja_name] = [[split_point(bowl, puja, "internal", f, v) for v in speeds]
                                         for f in forces]
    return out


def contact_damping_scan(bowl):
    """The rigid puja inside at the paper's point, against its contact damping C_c (N s/m)."""
    rigid = sb.load_puja("rigid")
    rows = []
    for cc in (0.0, 10.0, 25.0, 50.0, 100.0, 200.0):
        point = split_point(bowl, replace(rigid, contact_damping_n_s_per_m=cc), "internal", *PAPER)
        rows.append((cc, point["radial"], point["singing"], point["least"]))
    return rows


# --- the time domain -----------------------------------------------------------------------------------------


def perturbed_rubs(bowl, puja, side, force_n, speed, amplitude, seconds):
    """Rubs of the bowl made symmetric started at steady sliding plus ``+amplitude`` and ``-amplitude``
    times the singing mode's shape (``amplitude**2`` J of modal energy) and at steady sliding itself, and
    their cycle-averaged powers: ``(X(+) + X(-))/2 - X(0)`` for every diagnostic X (the terms linear in the
    perturbation and the steady sliding's own powers cancel; tests/test_power_split.py).

    Returns the mode and, per window of 30 cycles in the turning frame: ``t`` (s, window centres),
    ``energy`` (the bowl's modal energy of the perturbation, J) and the powers into the bowl's modes
    (W): ``friction``, ``moving_load``, ``puja`` (the push's work less the change of the puja's kinetic
    and the contact spring's energy), ``contact_damping`` and ``modal_damping`` (losses, <= 0 here), and
    ``stored`` (minus the change of the modal energy): they sum to zero but for the energy residual; and
    ``slip_min_last_s``, the least slip w of the last second of the ``+`` rub (m/s).
    """
    sym = bowl.symmetric()
    mode = split_point(sym, puja, side, force_n, speed)["singing"]
    runs = {sign: sb.simulate(sym, puja, side=side, force=force_n, speed=speed, duration=seconds,
                              state=sliding_state(sym, puja, side, force_n, speed, mode=mode,
                                                  amplitude=sign * amplitude))
            for sign in (1, -1, 0)}
    fs = runs[0].sample_rate
    width = int(round(30 * fs / mode.frequency_hz))

    def diff(name):
        return 0.5 * (runs[1][name] + runs[-1][name]) - runs[0][name]

    k = (len(runs[0].t) - 1) // width  # windows (k w, (k+1) w], the sample-end energies at their edges

    def mean(x):
        return x[1:1 + k * width].reshape(k, width).mean(axis=1)

    def change(x):
        edges = x[0:k * width + 1:width]
        return np.diff(edges) * fs / width

    e_modal, e_puja = diff("energy_modal"), diff("energy_puja")
    last = runs[1].t > runs[1].t[-1] - 1.0
    out = {"mode": mode, "t": (np.arange(k) + 0.5) * width / fs + 1 / fs, "energy": mean(e_modal),
           "friction": mean(diff("power_friction")), "moving_load": mean(diff("power_moving_load")),
           "puja": mean(diff("power_push")) - change(e_puja),
           "contact_damping": -mean(diff("power_contact_damping")), "modal_damping": -mean(diff("power_modal_damping")),
           "stored": -change(e_modal), "slip_min_last_s": float(runs[1]["slip_velocity"][last].min())}
    return out


def linear_phase_check(bowl, puja, quick):
    """The time-domain check of the split (tests/test_power_split.py): 1 s from 1e-8 J, both sides."""
    out = {}
    for side in SIDES:
        r = perturbed_rubs(bowl, puja, side, *PAPER, amplitude=1e-4, seconds=0.5 if quick else 1.0)
        e2 = 2 * r["energy"]
        m = r["mode"]
        window = {"friction": r["friction"] / e2, "modal_damping": r["modal_damping"] / e2,
                  "contact_damping_loss": -r["contact_damping"] / e2}
        whole = {"friction": r["friction"].sum() / e2.sum(), "modal_damping": r["modal_damping"].sum() / e2.sum(),
                 "contact_damping_loss": -r["contact_damping"].sum() / e2.sum()}
        growth = 0.5 * np.polyfit(r["t"], np.log(r["energy"]), 1)[0]
        out[side] = {"mode": m, "whole": whole, "growth": float(growth),
                     "worst": {key: float(np.max(np.abs(window[key] / getattr(m, key) - 1))) for key in window}}
    return out


def verdicts(bowls, quick):
    """What the real (split) bowls do when rubbed, at the paper's point and at 0.1 m/s (12 s at the maps' rate)."""
    seconds = 4.0 if quick else 12.0
    cases = [(b, p, s, f, v) for b in bowls for p in PUJAS for s in SIDES for f, v in (PAPER, (PAPER[0], 0.1))]
    cases.append((sb.load_bowl("inacio-bowl3"), "soft", "external", *PAPER))  # a split (2,0) pair
    out = []
    for bowl, puja_name, side, f, v in cases:
        puja = sb.load_puja(puja_name)
        r = rub_regime(bowl, puja, side, f, v, seconds, map_sample_rate(bowl))
        out.append({"bowl": bowl, "puja": puja_name, "side": side, "force": f, "speed": v,
                    "least": split_point(bowl, puja, side, f, v)["least"], "regime": REGIMES[r["regime"]],
                    "order": int(r["order"]), "frequency_hz": float(r["frequency_hz"]),
                    "level_db": float(r["level_db"]), "speak_s": float(r["speak_s"]),
                    "contact": float(r["contact_fraction"]), "seconds": seconds})
    return out


def struck_then_rubbed_inside(bowl, quick):
    """A struck bowl rubbed inside at the paper's point: the decay rate of its vibration's energy (twice
    the kinetic) fitted over 0.5-2 s, against the least stable mode of the linear check."""
    out = {}
    for puja_name in PUJAS:
        puja = sb.load_puja(puja_name)
        r = sb.simulate(bowl, puja, side="internal", force=PAPER[0], speed=PAPER[1], duration=2.5, strike=0.3)
        width = int(round(0.05 * r.sample_rate))
        e = 2 * r["energy_modal_kinetic"]
        k = len(e) // width
        ew = e[:k * width].reshape(k, width).mean(axis=1)
        t = (np.arange(k) + 0.5) * width / r.sample_rate
        sel = (t > 0.5) & (t < 2.0)
        measured = 0.5 * float(np.polyfit(t[sel], np.log(ew[sel]), 1)[0])
        out[puja_name] = {"measured": measured, "least": split_point(bowl, puja, "internal", *PAPER)["least"],
                          "ring": split_point(bowl, puja, "internal", *PAPER)["singing"].modal_damping}
    return out


# --- figures -------------------------------------------------------------------------------------------------


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_parts(bowl, sw, path):
    """The singing mode's growth rate and its parts against force and speed, both pujas, both sides."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5), sharey="col")
    for col, puja_name in enumerate(PUJAS):
        for row, (axis, xs, label) in enumerate((("force", sw["forces"], "normal force F_N (N), at 0.3 m/s"),
                                                ("speed", sw["speeds"], "puja speed v_T (m/s), at 3 N"))):
            ax = axes[row, col]
            for side, ls in (("external", "-"), ("internal", "--")):
                pts = sw[bowl.name, puja_name, side, axis]
                for name in PARTS:
                    ys = [getattr(p["singing"], name) * (-1 if name == "contact_damping_loss" else 1) for p in pts]
                    ax.plot(xs, ys, ls, color=PART_COLOUR[name], lw=2.2 if name == "growth_rate" else 1.4,
                            label=f"{PART_TEX[name]}" if side == "external" else None)
            ax.axhline(0, color="k", lw=0.6)
            if axis == "force":
                from matplotlib.ticker import NullFormatter

                ax.set_xscale("log")
                ax.set_xticks([1, 2, 4, 8], ["1", "2", "4", "8"])
                ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel(label)
            ax.set_ylabel("1/s")
            ax.set_title(f"{puja_name} puja")
            ax.grid(alpha=0.3)
    axes[0, 0].plot([], [], "k-", label="outside (solid)")
    axes[0, 0].plot([], [], "k--", label="inside (dashed)")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8.5)
    fig.suptitle(f"{bowl.name} ({2000 * bowl.radius_m:.0f} mm, (2,0) at {f20(bowl):.0f} Hz): "
                 "the growth rate of the singing mode, tangential (2,0), and its parts\n"
                 "(C_c loss drawn negative: it is the contact damper's share of 'contact')")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=80)
    plt.close(fig)


MOTION_COLOURS = {("tangential", 2): "#1a9850", ("tangential", 3): "#66bd63", ("tangential", 4): "#a6d96a",
                  ("radial", 2): "#d73027", ("radial", 3): "#f46d43", ("radial", 4): "#fdae61"}


def figure_inside_maps(bowls, maps, path):
    """The least stable mode inside over force and speed, each bowl and puja: which mode, growing or not."""
    plt = _plt()
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    keys = list(MOTION_COLOURS)
    fig, axes = plt.subplots(len(PUJAS), len(bowls), figsize=(4.2 * len(bowls), 3.9 * len(PUJAS)), squeeze=False)
    for i, puja_name in enumerate(PUJAS):
        for j, bowl in enumerate(bowls):
            ax = axes[i, j]
            grid = [[point["least"] for point in row] for row in maps[bowl.name, puja_name]]
            code = np.array([[keys.index((m.motion, min(m.order, 4))) if (m.motion, min(m.order, 4)) in keys else 0
                              for m in row] for row in grid])
            growth = np.array([[m.growth_rate for m in row] for row in grid])
            ax.pcolormesh(maps["speeds"], maps["forces"], code, shading="nearest",
                          cmap=ListedColormap([MOTION_COLOURS[k] for k in keys]), vmin=-0.5, vmax=len(keys) - 0.5)
            stable = np.ma.masked_where(growth > 0, np.ones_like(growth))
            ax.pcolormesh(maps["speeds"], maps["forces"], stable, shading="nearest", cmap=ListedColormap(["white"]),
                          alpha=0.55)
            if np.nanmin(growth) < 0 < np.nanmax(growth) and min(growth.shape) > 1:
                ax.contour(maps["speeds"], maps["forces"], growth, levels=[0.0], colors="k", linewidths=1.3)
            ax.plot(PAPER[1], PAPER[0], "k*", ms=10)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{bowl.name}, {puja_name} puja, inside", fontsize=9)
            ax.set_xlabel("puja speed v_T (m/s)")
            ax.set_ylabel("normal force F_N (N)")
    handles = [Patch(color=MOTION_COLOURS[k], label=f"{k[0]} ({k[1]},0){' or higher' if k[1] == 4 else ''}")
               for k in keys]
    handles.append(Patch(facecolor="white", edgecolor="grey", label="pale: it decays (black line: zero growth)"))
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8)
    fig.suptitle("Rubbed inside: the least stable mode of steady sliding (the linear check; star: 3 N, 0.3 m/s)")
    fig.tight_layout(rect=(0, 0.08, 1, 0.96))
    fig.savefig(path, dpi=80)
    plt.close(fig)


FLOW_TERMS = (("friction", "friction on the rim", "#d73027"), ("moving_load", "moving load", "#984ea3"),
              ("puja", "puja (push, its motion, the contact spring)", "#a65628"),
              ("contact_damping", "contact damper C_c", "#4575b4"), ("modal_damping", "modal damping", "#7f7f7f"),
              ("stored", "stored in the bowl's vibration (-dE/dt)", "#1a9850"))


def figure_flows(flows, path):
    """The time-domain power flows, outside and inside, stacked (W), and as rates over 2 E (1/s)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    for col, side in enumerate(SIDES):
        r = flows[side]
        t = r["t"]
        ax = axes[0, col]
        pos = [np.clip(r[key], 0, None) for key, _, _ in FLOW_TERMS]
        neg = [np.clip(r[key], None, 0) for key, _, _ in FLOW_TERMS]
        colours = [c for _, _, c in FLOW_TERMS]
        ax.stackplot(t, *pos, colors=colours, labels=[label for _, label, _ in FLOW_TERMS], lw=0)
        ax.stackplot(t, *neg, colors=colours, lw=0)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("cycle-averaged power into the bowl's modes (W)")
        ax.set_title(f"rubbed {SIDE_WORD[side]}: sources above zero, where the power goes below")
        ax.grid(alpha=0.3)
        ax = axes[1, col]
        e2 = 2 * r["energy"]
        for key, label, colour in FLOW_TERMS[:-1]:
            ax.plot(t, r[key] / e2, color=colour, lw=1.5)
        ax.plot(t, -r["stored"] / e2, "k", lw=2.2, label=r"measured growth $\dot E / 2E$")
        m = r["mode"]
        for value, colour in ((m.friction, "#d73027"), (-m.contact_damping_loss, "#4575b4"),
                              (m.modal_damping, "#7f7f7f"), (m.growth_rate, "k")):
            ax.plot([t[0], t[0] + 0.25 * (t[-1] - t[0])], [value, value], ":", color=colour, lw=2.5)
        ax.plot([], [], "k:", lw=2.5, label="the linear split (power_split), dotted")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("power / (2 E), 1/s")
        ax.set_title(f"{SIDE_WORD[side]}: each power over twice the vibration's modal energy")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left" if side == "external" else "lower right")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=8.5)
    m = flows["external"]["mode"]
    fig.suptitle(f"{flows['bowl']} (made symmetric), {flows['puja']} puja, {PAPER[0]:g} N, {PAPER[1]:g} m/s: "
                 f"started at steady sliding plus {flows['energy0']:.0e} J of the singing mode "
                 f"({m.frequency_hz:.1f} Hz in the turning frame)")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=80)
    plt.close(fig)


# --- the page ------------------------------------------------------------------------------------------------


DOES = {"silent": "is silent", "sings": "sings", "settling": "is still settling", "chatter": "chatters",
        "irregular": "is irregular"}


def f3(x):
    return f"{x:+.3f}"


def mode_name(m):
    return f"{m.motion} ({m.order},0)"


def split_row(label, m):
    return (f"| {label} | {f3(m.growth_rate)} | {f3(m.friction_normal)} | {f3(m.friction_slope)} | "
            f"{f3(m.contact)} ({m.contact_damping_loss:.3f}) | {f3(m.modal_damping)} |")


SPLIT_HEAD = ["| | σ | μ δF_N | F_N μ′ δw | contact (of which C_c loss) | modal damping |",
              "|---|---|---|---|---|---|"]


def sweep_tables(bowl, puja_name):
    """Tables of the singing mode's parts at the table points, for one bowl and puja."""
    puja = sb.load_puja(puja_name)
    lines = []
    for axis, values, fixed, unit in (("F_N (N), at 0.3 m/s", TABLE_FORCES, "force", "N"),
                                      ("v_T (m/s), at 3 N", TABLE_SPEEDS, "speed", "m/s")):
        pts = {side: [split_point(bowl, puja, side, *((x, PAPER[1]) if fixed == "force" else (PAPER[0], x)))
                      for x in values] for side in SIDES}
        lines += [f"*{puja_name} puja, against {axis}*", "",
                  "| side | part | " + " | ".join(f"{x:g}" for x in values) + " |",
                  "|---|---|" + "---|" * len(values)]
        for side in SIDES:
            for name in PARTS:
                cells = [f"{getattr(p['singing'], name):+.3f}" if name != "contact_damping_loss"
                         else f"{p['singing'].contact_damping_loss:.3f}" for p in pts[side]]
                if name == "growth_rate":
                    cells = [f"**{c}**" for c in cells]
                lines.append(f"| {SIDE_WORD[side]} | {PART_WORD[name]} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def page(res) -> str:
    bowls, paper = res["bowls"], res["paper"]
    b2 = next(b for b in bowls if b.name == "inacio-bowl2")
    p2 = paper["inacio-bowl2", "soft"]
    out2, in2 = p2["external"]["singing"], p2["internal"]["singing"]
    rigid2 = paper["inacio-bowl2", "rigid"]
    big = bowls[-1]
    pbig = paper[big.name, "soft"]
    ratios = [paper[b.name, pj][side]["singing"].friction_normal
              / ((1 if side == "external" else -1) * paper[b.name, pj][side]["mu_omega"])
              for b in bowls for pj in PUJAS for side in SIDES]
    lim, chk, fl = res["limits"], res["check"], res["flows"]
    folder = res["folder"]
    elapsed = res["elapsed_s"]

    # --- the claims the words make, checked ---
    for b in bowls:
        for pj in PUJAS:
            o, i = paper[b.name, pj]["external"]["singing"], paper[b.name, pj]["internal"]["singing"]
            claim(o.friction_normal > 0 > i.friction_normal, f"{b.name} {pj}: mu dF_N is + outside, - inside")
            claim(o.friction_slope > 0 and abs(o.friction_slope / i.friction_slope - 1) < 1e-3,
                  f"{b.name} {pj}: the slope part feeds both sides alike")
            claim(o.growth_rate > 0 > i.growth_rate, f"{b.name} {pj}: at the paper's point the singing mode "
                                                     "grows outside and decays inside")
            claim(abs(o.contact_damping_loss) < 0.2 * o.friction,
                  f"{b.name} {pj}: C_c takes little of the singing mode")
    claim(rigid2["internal"]["radial"].frequency_hz < res["light_radial_hz"]
          < rigid2["internal"]["singing"].frequency_hz,
          "the puja's mass lowers the radial (2,0)")
    claim(rigid2["internal"]["least"].motion == "radial" and rigid2["internal"]["least"].order == 2,
          "Bowl 2, rigid, inside: the least stable mode is the radial (2,0)")
    rl = rigid2["internal"]["least"]
    claim(rl.friction_normal > 0 and rl.contact_damping_loss > rl.friction,
          "Bowl 2 rigid inside: the radial (2,0) is fed through the normal force and held down by C_c")
    bl = pbig["internal"]["least"]
    claim(bl.motion == "radial" and bl.order == 2 and bl.growth_rate > 0,
          f"{big.name} soft inside: the radial (2,0) grows")
    claim(all(paper[b.name, pj]["internal"]["radial"].friction_normal > 0 for b in (big,) for pj in PUJAS),
          "the large bowl's radial (2,0) is fed inside through the normal force")
    v_of = {v["bowl"].name + v["puja"] + v["side"] + f"{v['speed']:g}": v for v in res["verdicts"]}
    big_in = v_of[f"{big.name}softinternal0.3"]
    claim(big_in["regime"] == "chatter" or res["quick"], f"{big.name} soft inside at the paper's point chatters")
    for b in bowls:
        for pj in PUJAS:
            v_out, v_in = v_of[f"{b.name}{pj}external0.3"], v_of[f"{b.name}{pj}internal0.3"]
            claim(v_out["regime"] != "silent", f"{b.name} {pj} outside is not silent")
            if b is not big:
                claim(v_in["regime"] == "silent", f"{b.name} {pj} inside at 0.3 m/s is silent")
                claim(v_of[f"{b.name}{pj}internal0.1"]["regime"] == "sings" or res["quick"],
                      f"{b.name} {pj} inside at 0.1 m/s sings")
    for b in bowls:
        for pj in PUJAS:
            claim(paper[b.name, pj]["slow"]["singing"].growth_rate > 0,
                  f"{b.name} {pj}: at 0.1 m/s the singing mode grows inside")
    cc = res["cc"]
    claim(cc[0][1].growth_rate > 0 and cc[3][1].growth_rate < 0, "the rigid puja's radial (2,0) grows without C_c")
    for side in SIDES:
        for key, worst in chk[side]["worst"].items():
            claim(worst < 0.02, f"time domain vs split, {side}, {key}: within 2 % ({worst:.3%})")
        claim(abs(chk[side]["growth"] / chk[side]["mode"].growth_rate - 1) < 0.01, f"time-domain growth, {side}")
    claim(paper["inacio-bowl2", "soft"]["external"]["n3"].friction_normal > 0
          > paper["inacio-bowl2", "soft"]["internal"]["n3"].friction_normal, "(3,0): mu dF_N turns sign too")
    split_bowl = res["verdicts"][-1]
    claim(split_bowl["order"] != 2 or res["quick"], "inacio-bowl3 outside sings another order than (2,0)")

    def mu_omega_text(b, pj):
        return f"{paper[b.name, pj]['external']['mu_omega']:.3f}"

    soft, rigid = sb.load_puja("soft"), sb.load_puja("rigid")
    claim(rigid.mu_s == soft.mu_s / 2 and rigid.mu_d == soft.mu_d / 2, "the rigid puja's mu are half the soft one's")
    sw = res["sweeps"]

    def ratio(b, pj, k):
        point = sw[b.name, pj, "external", "speed"][k]
        return point["singing"].friction_normal / point["mu_omega"]

    ratio_big = (pbig["external"]["singing"].friction_normal / pbig["external"]["mu_omega"], ratio(big, "soft", -1))
    ratio_small = max(abs(ratio(b, pj, k) - 1) for b in bowls[:-1] for pj in PUJAS for k in range(len(sw["speeds"])))
    claim(ratio_big[1] < ratio_big[0] < 1 - 2 * ratio_small, "the large bowl's mu dF_N falls short of mu Omega")

    def gap(b):
        p = paper[b.name, "soft"]["external"]
        return 2 * np.pi * (p["singing"].frequency_hz - p["radial"].frequency_hz)

    gap_big, gap_2 = gap(big), gap(b2)
    # the slope's part as a formula: F_N |mu'(v_T)| / (2 n^2 m_n), n = 2
    slope_formula = (PAPER[0] * (soft.mu_s - soft.mu_d) / soft.v0_m_per_s * np.exp(-PAPER[1] / soft.v0_m_per_s)
                     / (2 * 4 * b2.symmetric().mass_a_kg[0]))
    sp2 = lim["inacio-bowl2", "soft"]
    song = fl["external"]
    tail = song["t"] > song["t"][-1] - 1.0
    pf = song["friction"][tail].mean()
    share = {key: -song[key][tail].mean() / pf for key in ("contact_damping", "modal_damping", "puja", "moving_load",
                                                           "stored")}
    small_share = abs(share["puja"]) + abs(share["moving_load"]) + abs(share["stored"])
    claim(small_share < 0.01 and share["contact_damping"] + share["modal_damping"] > 0.99 or res["quick"],
          "at the song the friction's work goes into the contact and the modal dampers")
    song_rate = float((song["friction"][tail] / (2 * song["energy"][tail])).mean())
    peak_rate = float(np.max(song["friction"] / (2 * song["energy"])))
    ins = fl["internal"]
    claim(np.all(ins["friction"] < 0) and np.all(ins["stored"] > 0), "inside friction takes, the vibration pays")
    inside_share = float(-ins["friction"].sum() / ins["stored"].sum())
    claim(abs(song["slip_min_last_s"]) < 0.1 * PAPER[1] or res["quick"], "at the song the slip reaches zero")
    sv = res["struck"]
    maps = res["maps"]
    pm, pm_out = res["power_map"].power, res["power_map_outside"].power
    claim(np.all(pm_out.friction_normal > 0) and np.all(pm_out.friction_slope > 0),
          "outside, both friction parts feed the singing mode everywhere on the map")
    takes = pm.friction < 0
    claim(takes.any() and (pm.friction > 0).any(), "the map has points where friction feeds and where it takes")
    claim(np.all(pm.dominant()[takes] == 0), "where friction takes from the singing mode inside, mu dF_N dominates")
    feeds_short = (pm.friction > 0) & (pm.growth_rate < 0)
    claim(np.all(pm.dominant()[pm.friction > 0] == 1) or res["quick"],
          "where friction feeds the singing mode inside, the slope's part dominates")
    claim(feeds_short.any() or res["quick"], "a band where friction feeds but less than the losses take")
    at_paper = "; ".join(f"{b.name} {pj}: {mode_name(paper[b.name, pj]['internal']['least'])} "
                         f"{f3(paper[b.name, pj]['internal']['least'].growth_rate)}" for b in bowls for pj in PUJAS)
    corner = [maps[b.name, pj][-1][0]["least"] for b in bowls for pj in PUJAS]  # hardest press, slowest speed
    claim(all(m.motion == "tangential" and m.order == 2 and m.growth_rate > 0 for m in corner),
          "inside, at the slowest speed and the hardest press of the maps, the tangential (2,0) grows")
    slow_hard_text = (f"At the slowest speed and the hardest press of every map ({maps['speeds'][0]:.2g} m/s, "
                      f"{maps['forces'][-1]:.3g} N) the tangential (2,0) grows inside: the slope wins and the "
                      "bowl sings inside.")
    radial_points = [point for b in bowls for pj in PUJAS for row in maps[b.name, pj] for point in row
                     if point["least"].motion == "radial"]
    n_radial = len(radial_points)
    claim(n_radial > 0, "a radial motion is the least stable inside somewhere on the maps")
    for point in radial_points:
        m = point["least"]
        claim(m.friction_normal > 0 and m.friction_normal > abs(m.friction_slope),
              "where a radial motion is the least stable inside it is fed through the normal force")
        claim(point["singing"] is None or m.contact_damping_loss > point["singing"].contact_damping_loss,
              "C_c takes more from the radial motion than from the singing mode")
    radial_cdl = (min(p["least"].contact_damping_loss for p in radial_points),
                  max(p["least"].contact_damping_loss for p in radial_points))
    singing_cdl = (min(p["singing"].contact_damping_loss for p in radial_points if p["singing"] is not None),
                   max(p["singing"].contact_damping_loss for p in radial_points if p["singing"] is not None))
    lines = [
        "# Why a bowl rubbed inside does not sing",
        "",
        f"Written by `python tools/why_internal.py` (it ran {elapsed:.0f} s); every number on this page is "
        "from its run, and the run checks every claim the words below make before it writes them.",
        "",
        "The seed paper ends: *\"Greater understanding of the dissipative behaviour of internally-excited Tibetan "
        "bowls will be addressed in future work, based on energy concerns.\"* This page gives that energy answer, "
        "for the model as implemented ([physics.md](physics.md)): the growth rate σ of each motion of steady "
        "sliding split by the force that does the work ([physics.md, section 8c](physics.md#8c-where-a-modes-"
        "growth-comes-from-the-power-split), `singingbowl/linear.py:power_split`), and the same powers measured in "
        "the time domain (the diagnostics `power_friction`, `power_push`, `power_moving_load`, "
        "`power_modal_damping`, `power_contact_damping`). Signs as in section 2 of physics.md: forces on the bowl, "
        "F_N ≥ 0, s = +1 outside and −1 inside. Each part is a cycle-averaged power over twice the bowl's modal "
        "energy, in 1/s; they sum to σ:",
        "",
        "    σ = friction + contact + modal damping,     friction = μ δF_N + F_N μ′ δw",
        "",
        "where μ δF_N is the friction coefficient times the oscillation of the normal (contact) force, "
        "F_N μ′ δw the slope of the friction curve times the oscillation of the slip, and contact the work of the "
        "radial contact force (spring K_c, damper C_c, the moving load; the damper's loss `C_c loss` is given "
        "apart as well).",
        "",
        "## The answer",
        "",
        "In the frame that turns with the puja, each (n,0) pair of the bowl becomes two motions: the **tangential** "
        "one, whose radial node sits at the puja (the rim slides under it: this is the singing mode), and the "
        "**radial** one, whose antinode sits at the puja (the puja rides on it, which lowers it: Bowl 2's radial "
        f"(2,0) is at {rigid2['internal']['radial'].frequency_hz:.1f} Hz with the rigid puja against "
        f"{rigid2['internal']['singing'].frequency_hz:.1f} Hz for the tangential one, and at "
        f"{res['light_radial_hz']:.1f} Hz under a rigid puja of a tenth the mass). The singing mode's growth "
        f"rate, Bowl 2, soft puja, {PAPER[0]:g} N, {PAPER[1]:g} m/s (the paper's point), in 1/s:",
        "",
        *SPLIT_HEAD,
        split_row("outside", out2),
        split_row("inside", in2),
        "",
        f"1. **The normal-force part turns sign with the side.** μ δF_N is {f3(out2.friction_normal)} outside and "
        f"{f3(in2.friction_normal)} inside, close to ±μ(v_T) Ω = ±{mu_omega_text(b2, 'soft')} 1/s (Ω = v_T/R). "
        "In the turning frame the tangential pattern drives the radial coordinate through the Coriolis term "
        "2 m_n nΩ b′; the stiff contact must supply that force to keep the pattern's radial node at the puja, so "
        "the normal force oscillates in step with the rim's tangential velocity, with the sign of the side: "
        "outside it presses harder while the rim moves with the puja (friction gains work), inside it presses "
        "less. It is the moving load's doing, not the friction law's: it needs only the contact travelling "
        f"at Ω. Over the three bowls and two pujas at this point μ δF_N / (s μ Ω) is {min(ratios):.3f} to "
        f"{max(ratios):.3f}.",
        f"2. **The slope part feeds both sides alike.** F_N μ′ δw is {f3(out2.friction_slope)} on both sides: "
        "the falling friction curve is a negative damper on the rim's tangential motion, "
        f"F_N |μ′(v_T)| / (2 n² m_n) = {slope_formula:.3f} 1/s here.",
        f"3. **So outside the two add and inside they oppose.** Outside the singing mode gets "
        f"{f3(out2.friction)} from friction and sings; inside it gets {f3(in2.friction)}, and with the "
        f"losses ({f3(in2.contact)} contact, {f3(in2.modal_damping)} modal damping) it decays at "
        f"{f3(in2.growth_rate)} 1/s. The contact takes little of it (its C_c loss {in2.contact_damping_loss:.3f}): "
        "the radial node is at the puja. Inside, the singing mode grows only where the slope's feed "
        "beats μΩ: slow (μ′ steep, Ω small) or pressed hard (the slope's part grows with F_N, μΩ does not).",
        f"4. **Inside, the normal-force part feeds the other motion, the radial (2,0).** With the rigid puja it is "
        f"Bowl 2's least stable motion inside ({f3(rl.growth_rate)} 1/s at {rl.frequency_hz:.1f} Hz): fed by "
        f"friction {f3(rl.friction)} (μ δF_N {f3(rl.friction_normal)}), held down by the contact damper, "
        f"whose loss is {rl.contact_damping_loss:.3f}. Where it wins, it does not become a song: its motion at "
        "the contact is radial, so as it grows it shakes the normal force until the puja leaves the rim. "
        f"The large {big.name} ({2000 * big.radius_m:.0f} mm) shows it: inside at the paper's point its radial "
        f"(2,0) grows ({f3(bl.growth_rate)} 1/s, soft puja), and rubbed for {big_in['seconds']:g} s it "
        f"{DOES[big_in['regime']]} (contact "
        f"{100 * big_in['contact']:.0f} % of the time) at {big_in['frequency_hz']:.1f} Hz, "
        f"{big_in['level_db']:.1f} dB, below its song's pitch.",
        "",
        "Where this holds and where it does not, what a player hears, and the time domain's account of "
        "the same powers follow the tables.",
        "",
        "## The split at the paper's point: three bowls, two pujas",
        "",
        f"{PAPER[0]:g} N, {PAPER[1]:g} m/s; the singing mode (tangential (2,0)) and, for each side, the least "
        "stable motion of any order (1/s). μΩ is μ(v_T) v_T / R.",
        "",
        "| bowl | puja | side | μΩ | σ | μ δF_N | F_N μ′ δw | contact (of which C_c loss) | modal damping "
        "| least stable motion: σ (its friction, its C_c loss) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for b in bowls:
        for pj in PUJAS:
            for side in SIDES:
                p = paper[b.name, pj][side]
                m, least = p["singing"], p["least"]
                lines.append(
                    f"| {b.name} ({2000 * b.radius_m:.0f} mm, {f20(b):.0f} Hz) | {pj} | "
                    f"{SIDE_WORD[side]} | {p['mu_omega']:.3f} | **{f3(m.growth_rate)}** | {f3(m.friction_normal)} | "
                    f"{f3(m.friction_slope)} | {f3(m.contact)} ({m.contact_damping_loss:.3f}) | "
                    f"{f3(m.modal_damping)} | {mode_name(least)} at {least.frequency_hz:.1f} Hz: "
                    f"{f3(least.growth_rate)} ({f3(least.friction)}, {least.contact_damping_loss:.3f}) |")
    lines += [
        "",
        "## Against force and speed",
        "",
        "The singing mode's growth rate and its parts, outside (solid) and inside (dashed), against the normal "
        "force at 0.3 m/s (top) and the speed at 3 N (below), for the soft (left) and the rigid puja (right). "
        "The two friction parts are the story: μ δF_N (red) is a mirror pair about zero, nearly flat in F_N "
        "and rising with v_T (μΩ); F_N μ′ δw (orange) is one line for both sides, rising with F_N and falling "
        "with v_T (the friction curve flattens).",
        "",
    ]
    for b in bowls:
        lines += [f"![{b.name}]({folder}/parts-{b.name}.png)", ""]
    lines += ["<details><summary>The numbers: every bowl and puja at the table's points</summary>", ""]
    for b in bowls:
        lines += [f"**{b.name}** ({2000 * b.radius_m:.0f} mm, {b.mass_kg:.3g} kg)", ""]
        for pj in PUJAS:
            lines += sweep_tables(b, pj)
    lines += ["</details>", ""]
    lines += [
        "Inside, the singing mode grows below a speed that rises with the force (the slope's feed, ∝ F_N, "
        "against μΩ, ∝ v_T), and at the paper's speed above a force:",
        "",
        "| bowl | puja | sings inside below (m/s) at " + ", ".join(f"{f:g}" for f in TABLE_FORCES + (16.0,))
        + " N | at 0.3 m/s, sings inside above | radial (2,0) grows inside at 3 N above |",
        "|---|---|---|---|---|",
    ]

    def speed(x, lo=0.05):
        return "none to 1.5 m/s" if x is None else f"from {lo:g} m/s" if x == lo else f"{x:.3f} m/s"

    def below(x):
        return "all" if x is None else "none" if x == 0.02 else f"{x:.3f}"

    for b in bowls:
        for pj in PUJAS:
            li = lim[b.name, pj]
            cells = ", ".join(below(li["speed_below"][f]) for f in TABLE_FORCES + (16.0,))
            fa = ("none to 200 N" if li["force_above"] is None else "0.2 N or less" if li["force_above"] == 0.2
                  else f"{li['force_above']:.1f} N")
            lines.append(f"| {b.name} | {pj} | {cells} | {fa} | {speed(li['radial_speed_above'])} |")
    lines += [
        "",
        "(Speeds searched: 0.02-1.5 m/s; \"all\": it grows at every speed there, \"none\": at none.)",
        "",
        "The same on a map (`singingbowl map --show power`, [maps.md](maps.md#where-friction-feeds-the-singing-"
        "mode---show-power)), Bowl 2, soft puja, inside: the colour is the friction's part of the singing mode's "
        "growth rate (red: friction feeds it, blue: it takes from it), the written part the one with the largest "
        "magnitude. Left of the dashed line friction feeds the singing mode (the slope's part, written F_N μ′ δw, "
        "wins); right of it, friction takes (μ δF_N wins); between the dashed and the solid line friction feeds "
        "it, but less than the losses take. "
        f"Over its {pm.friction.size} points friction feeds the singing mode at {int((pm.friction > 0).sum())} "
        f"and takes from it at {int((pm.friction < 0).sum())}; wherever it takes, the part written is μ δF_N. "
        f"Outside (the same grid, not drawn) it feeds it at {int((pm_out.friction > 0).sum())} of "
        f"{pm_out.friction.size}: both parts are positive there (μ δF_N at least "
        f"{np.min(pm_out.friction_normal):+.3f}, F_N μ′ δw at least {np.min(pm_out.friction_slope):+.4f} 1/s).",
        "",
        f"![map]({folder}/{MAP_FIGURE})",
        "",
        "## What the inside rub destabilises instead",
        "",
        "The least stable motion of steady sliding inside, over force and speed (any order; the linear check "
        "of the bowl made symmetric). Green: a tangential motion, the singing kind; red: a radial one; pale "
        "where it decays:",
        "",
        f"![inside]({folder}/inside-maps.png)",
        "",
        f"At the paper's point (the star) the least stable motion inside is {at_paper}. {slow_hard_text} "
        f"Of the {n_radial} points of these maps where a radial motion is the least stable inside, its friction "
        "part comes through the normal force at every one (μ δF_N > 0, and larger than F_N μ′ δw), and the "
        "contact damper takes from it more than it takes from the singing mode at the same point (C_c loss "
        f"{radial_cdl[0]:.3f} to {radial_cdl[1]:.2f} 1/s, against {singing_cdl[0]:.3f} to {singing_cdl[1]:.3f}): "
        "the moving load feeds the radial (2,0) inside as it feeds the tangential one outside, and C_c, which "
        "works on the radial motion at the contact, is what holds it. How much that damper matters: Bowl 2, "
        f"rigid puja, inside, {PAPER[0]:g} N, {PAPER[1]:g} m/s, against C_c (the seed gives none; 50 N s/m is "
        "the preset's):",
        "",
        "| C_c (N s/m) | radial (2,0): σ | its friction | its C_c loss | singing mode: σ | least stable |",
        "|---|---|---|---|---|---|",
    ]
    for value, radial, singing_mode, least in cc:
        lines.append(f"| {value:g} | **{f3(radial.growth_rate)}** | {f3(radial.friction)} | "
                     f"{radial.contact_damping_loss:.3f} | {f3(singing_mode.growth_rate)} | "
                     f"{mode_name(least)} {f3(least.growth_rate)} |")
    lines += [
        "",
        "Without the contact damper the rigid puja's inside rub is unstable, in the radial (2,0): the "
        "silence inside with a stiff puja hangs on C_c, a parameter the seed does not give "
        "([physics.md, section 9](physics.md#9-parameters-the-seed-does-not-give-and-their-sensitivity)). "
        "The singing mode's verdict does not: it decays inside whatever C_c.",
        "",
        "## The time domain: where the friction's work goes",
        "",
        "A rub of Bowl 2 made symmetric (the bowl of the linear check), soft puja, the paper's point, started "
        "at steady sliding plus a small multiple of the singing mode's shape (`singingbowl/linear.py:"
        "sliding_state`). Steady sliding has powers of its own (the friction force works on the rim's static "
        "deflection as it travels with the puja, and passes it on to the moving load), and every power has "
        "parts linear in the perturbation that only nearly average out over a cycle; so each quantity is taken "
        "as the mean of the two rubs started with the perturbation of either sign less the rub started at "
        "steady sliding, which leaves exactly the perturbation's own powers in the linear phase "
        "(`tests/test_power_split.py`). Cycle-averaged over windows of 30 cycles.",
        "",
        f"**The check** (1e-8 J, {chk['external']['mode'].frequency_hz:.2f} Hz in the turning frame, "
        f"{'0.5' if res['quick'] else '1'} s): the measured power over twice the modal energy against the "
        "split, over the whole run (and the largest departure of any window):",
        "",
        "| side | friction: time domain / split | modal damping | C_c loss | energy growth / 2σ |",
        "|---|---|---|---|---|",
    ]
    for side in SIDES:
        c = chk[side]
        m = c["mode"]
        lines.append(f"| {SIDE_WORD[side]} | {c['whole']['friction']:+.4f} / {m.friction:+.4f} "
                     f"({100 * c['worst']['friction']:.2f} %) | {c['whole']['modal_damping']:+.4f} / "
                     f"{m.modal_damping:+.4f} ({100 * c['worst']['modal_damping']:.2f} %) | "
                     f"{c['whole']['contact_damping_loss']:.4f} / {m.contact_damping_loss:.4f} "
                     f"({100 * c['worst']['contact_damping_loss']:.2f} %) | "
                     f"{2 * c['growth']:+.4f} / {2 * m.growth_rate:+.4f} |")
    lines += [
        "",
        f"**The flows** ({fl['energy0']:.0e} J at the start): outside the singing mode grows out of the "
        "perturbation into the song, inside it dies. Above, stacked, the powers into the bowl's modes (W): "
        "the sources above zero, where the power goes below (the green band is what the vibration stores as it "
        "grows, or gives back as it dies). Below, each over twice the vibration's modal energy (1/s), against "
        "the split (dotted):",
        "",
        f"![flows]({folder}/power-flows.png)",
        "",
        f"At the song (outside, the last second: {pf * 1e3:.2f} mW of friction work on the rim) the friction's "
        f"work goes {100 * share['contact_damping']:.0f} % into the contact damper and "
        f"{100 * share['modal_damping']:.0f} % into the modal damping; the puja and the contact spring, the "
        f"moving load and the change of the vibration's energy take {100 * small_share:.2f} % together. The "
        f"song has saturated where friction's feed has fallen to the losses: {song_rate:+.3f} 1/s of friction "
        f"against the linear phase's {f3(song['mode'].friction)} (it rises to {peak_rate:+.2f} just before), "
        f"with the slip w reaching zero once a cycle (its least value in the last second "
        f"{song['slip_min_last_s']:+.3f} m/s, the puja's speed {PAPER[1]:g} m/s). Inside the friction power is "
        "negative from the start: the rub takes energy out of "
        "the singing mode, the contact and the modal dampers take the rest, and the vibration's energy pays for "
        f"all of it ({100 * inside_share:.0f} % of its loss is the friction's).",
        "",
        "## Where the answer holds and where it does not",
        "",
    ]
    slow2 = paper["inacio-bowl2", "soft"]["slow"]
    lines += [
        f"- **Slow rubs sing inside.** At 0.1 m/s the slope's feed is steep and μΩ small: Bowl 2's singing mode "
        f"inside grows at {f3(slow2['singing'].growth_rate)} 1/s (soft puja; μ δF_N "
        f"{f3(slow2['singing'].friction_normal)}, F_N μ′ δw {f3(slow2['singing'].friction_slope)}); the small "
        "and the middle bowl sing inside at 0.1 m/s in the time domain with both pujas, the large one "
        f"{DOES[v_of[big.name + 'softinternal0.1']['regime']]} (table below). With the soft puja, "
        f"Bowl 2 sings inside below {sp2['speed_below'][2.0]:.3f} m/s at 2 N and below "
        f"{sp2['speed_below'][8.0]:.3f} m/s at 8 N.",
        f"- **A hard press sings inside.** The slope's part grows with F_N and μΩ does not: at 0.3 m/s Bowl 2 "
        f"sings inside above {lim['inacio-bowl2', 'soft']['force_above']:.1f} N with the soft puja and above "
        f"{lim['inacio-bowl2', 'rigid']['force_above']:.1f} N with the rigid one.",
        f"- **The rigid puja.** Its friction coefficients are half the soft one's, so both friction parts are "
        f"about halved ({f3(rigid2['external']['singing'].friction_normal)} and "
        f"{f3(rigid2['external']['singing'].friction_slope)} outside) and the verdict of the singing mode is the "
        f"same; but its stiff contact lets the radial (2,0) become the least stable motion inside "
        f"({f3(rl.growth_rate)} 1/s), held down by C_c alone (the table above): the rigid puja's silence inside "
        f"is the contact damper's, and Bowl 2 rigid inside grows in the radial (2,0) above "
        f"{speed(lim['inacio-bowl2', 'rigid']['radial_speed_above'])} at 3 N.",
        f"- **A heavy, low bowl.** The ±μΩ rule needs the two (2,0) motions well apart in frequency. On "
        f"{big.name} (modal mass of (2,0) {big.symmetric().mass_a_kg[0]:.3f} kg, the puja's "
        f"{soft.mass_kg:g} kg) they are {gap_big:.1f} rad/s apart in the turning frame, against {gap_2:.0f} "
        f"rad/s on Bowl 2, and the Coriolis coupling 2nΩ is {4 * PAPER[1] / big.radius_m:.2f} rad/s at "
        f"{PAPER[1]:g} m/s: μ δF_N is {ratio_big[0]:.2f} μΩ there and {ratio_big[1]:.2f} μΩ at "
        f"{sw['speeds'][-1]:g} m/s (2nΩ = {4 * sw['speeds'][-1] / big.radius_m:.2f} rad/s), where on the two "
        f"smaller bowls it stays within {100 * ratio_small:.1f} % of μΩ over 0.1-{sw['speeds'][-1]:g} m/s. "
        "Inside, its radial (2,0) grows, and the rub chatters instead of sitting silent.",
        f"- **A split pair.** The split is for the bowl made symmetric. A real pair split by Δf detunes the "
        "pattern that must turn with the puja ([physics.md, section 8a](physics.md#8a-which-mode-sings-the-linear-"
        "check-and-mode-competition)): inacio-bowl3, split "
        f"{abs(split_bowl['bowl'].frequency_b_hz[0] - split_bowl['bowl'].frequency_a_hz[0]):.1f} Hz, rubbed "
        f"outside at the paper's point, {DOES[split_bowl['regime']]} ({split_bowl['order']},0) at "
        f"{split_bowl['frequency_hz']:.0f} Hz in the time domain, not (2,0): which order sings is decided by the "
        "split as much as by the growth rates, while the energy answer (why inside takes) holds for every "
        "order: μ δF_N of the tangential (3,0) also turns sign with the side (the split at 3 N, 0.3 m/s "
        f"on Bowl 2, soft: (3,0) {f3(p2['external']['n3'].friction_normal)} outside, "
        f"{f3(p2['internal']['n3'].friction_normal)} inside).",
        "",
        f"What the real (split) bowls do when rubbed ({res['verdicts'][0]['seconds']:g} s each, "
        "`singingbowl.regimes.rub_regime`; the least stable motion of the linear check beside it):",
        "",
        "| bowl | puja | side | F_N, v_T | linear: least stable | time domain | heard | level (dB re 1 m/s) "
        "| contact |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v in res["verdicts"]:
        least = v["least"]
        lines.append(f"| {v['bowl'].name} | {v['puja']} | {SIDE_WORD[v['side']]} | {v['force']:g} N, "
                     f"{v['speed']:g} m/s | {mode_name(least)} {f3(least.growth_rate)} | {v['regime']} | "
                     f"({v['order']},0) {v['frequency_hz']:.1f} Hz | {v['level_db']:.1f} | "
                     f"{100 * v['contact']:.0f} % |")
    v_out = v_of["inacio-bowl2softexternal0.3"]
    v_slow = v_of["inacio-bowl2softinternal0.1"]
    lines += [
        "",
        "## What a player hears",
        "",
        f"- **Outside**, the song: Bowl 2 at the paper's point sings (2,0) at {v_out['frequency_hz']:.1f} Hz, "
        f"{v_out['level_db']:.1f} dB, speaking after {v_out['speak_s']:.1f} s.",
        f"- **Inside at the paper's speed**, nothing builds: the touch rings and dies. A bowl struck and then "
        f"rubbed inside is muted: Bowl 2's ring under the soft puja dies at {sv['soft']['measured']:+.2f} 1/s "
        f"(the linear check's least stable motion: {f3(sv['soft']['least'].growth_rate)}), a 60 dB fall in "
        f"{np.log(1000) / -sv['soft']['measured']:.1f} s, against {np.log(1000) / -sv['soft']['ring']:.0f} s "
        f"for the free ring (modal damping {f3(sv['soft']['ring'])}); under the rigid puja at "
        f"{sv['rigid']['measured']:+.2f} 1/s ({f3(sv['rigid']['least'].growth_rate)}, the "
        f"{mode_name(sv['rigid']['least'])}).",
        f"- **Inside and slow**, the bowl sings after all: Bowl 2 at 0.1 m/s inside "
        f"{DOES[v_slow['regime']]} ({v_slow['order']},0) at {v_slow['frequency_hz']:.1f} Hz, "
        f"{v_slow['level_db']:.1f} dB "
        "(quieter than outside at 0.3 m/s: the speed sets the level, [maps.md](maps.md)).",
        f"- **Inside a large bowl**, a rattle: {big.name} {DOES[big_in['regime']]} at {big_in['frequency_hz']:.1f} Hz, "
        f"the radial (2,0)'s pitch ({pbig['internal']['radial'].frequency_hz:.1f} Hz in the linear check, below "
        f"the singing mode's {pbig['internal']['singing'].frequency_hz:.1f} Hz: the puja rides on it), the puja "
        "bouncing on the rim.",
        "",
        "## How the numbers are made",
        "",
        "- The split: `power_split` of the bowl made symmetric, the eigenmodes of steady sliding in the frame "
        "turning with the puja; the singing mode is its tangential (2,0), the least stable the mode of any order "
        "with the largest growth rate (docs/physics.md, section 8c).",
        "- Thresholds: bisection of the growth rate on a grid of force or speed.",
        "- The time domain: the live setting (48 kHz, one implicit sub-step a sample) for the flows and the "
        "struck bowl; the maps' rate (`map_sample_rate`) for the regimes. The real bowls' runs start as a "
        "player's: puja at rest on the rim, the push from t = 0.",
        "- `python tools/why_internal.py --quick` runs coarse grids and short runs (the test's path, "
        "tests/test_power_split.py).",
        "",
    ]
    return "\n".join(lines)


def compute(quick=False):
    """Everything the page shows (a dict)."""
    start = time.time()
    bowls = [sb.load_bowl(name) for name in BOWLS]
    paper = {}
    for b in bowls:
        for pj in PUJAS:
            puja = sb.load_puja(pj)
            paper[b.name, pj] = {side: split_point(b, puja, side, *PAPER) for side in SIDES}
            paper[b.name, pj]["slow"] = split_point(b, puja, "internal", PAPER[0], 0.1)
            for side in SIDES:
                paper[b.name, pj][side]["n3"] = next(
                    m for m in power_split(b, puja, side, *PAPER) if (m.order, m.motion) == (3, "tangential"))
    b2 = bowls[BOWLS.index("inacio-bowl2")]
    soft, rigid = sb.load_puja("soft"), sb.load_puja("rigid")
    light = replace(rigid, mass_kg=rigid.mass_kg / 10)
    energy0 = 1e-5
    flows = {side: perturbed_rubs(b2, soft, side, *PAPER, amplitude=np.sqrt(energy0),
                                  seconds=(1.0 if quick else 4.0) if side == "external" else (0.5 if quick else 2.0))
             for side in SIDES}
    flows.update(bowl=b2.name, puja="soft", energy0=energy0)
    return {"quick": quick, "bowls": bowls, "paper": paper, "sweeps": sweeps(bowls, quick),
            "limits": inside_limits(bowls, quick), "maps": inside_maps(bowls, quick), "cc": contact_damping_scan(b2),
            "check": linear_phase_check(b2, soft, quick), "flows": flows, "verdicts": verdicts(bowls, quick),
            "struck": struck_then_rubbed_inside(b2, quick),
            "light_radial_hz": split_point(b2, light, "internal", *PAPER)["radial"].frequency_hz,
            **{key: playability_map(b2, soft, side, np.geomspace(0.5, 16, 4 if quick else 16),
                                    np.geomspace(0.05, 1.0, 4 if quick else 16), workers=1, power=True)
               for key, side in (("power_map", "internal"), ("power_map_outside", "external"))},
            "elapsed_s": time.time() - start}


def write(res, out: Path):
    """The page at ``out`` and its figures in the folder beside it (``out`` without ``.md``)."""
    folder = out.with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    res["folder"] = folder.name
    for b in res["bowls"]:
        figure_parts(b, res["sweeps"], folder / f"parts-{b.name}.png")
    figure_inside_maps(res["bowls"], res["maps"], folder / "inside-maps.png")
    figure_flows(res["flows"], folder / "power-flows.png")
    plot_map(res["power_map"], folder / MAP_FIGURE, show="power")
    text = page(res)
    out.write_text(text)
    return text


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join("docs", "why-internal.md"),
                        help="the page (its figures go in the folder of the same name beside it)")
    parser.add_argument("--quick", action="store_true", help="coarse grids and short runs (seconds)")
    args = parser.parse_args(argv)
    res = compute(args.quick)
    write(res, Path(args.out))
    print(f"wrote {args.out} and {Path(args.out).with_suffix('')}/ in {res['elapsed_s']:.0f} s")
    return res


if __name__ == "__main__":
    main()

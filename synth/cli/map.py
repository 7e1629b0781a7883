"""``singingbowl map``: where a bowl sings, over force and speed."""

from __future__ import annotations

import sys

from .options import (
    BY_ID,
    DEFAULTS,
    TIME_DOMAIN_AUTO_POINTS,
    ProgressBar,
    RenderError,
    _error,
    _grid,
    _ranged,
)


def add_parser(sub) -> None:
    """The ``map`` command's options."""
    mp = sub.add_parser("map", help="where a bowl sings: a map over force and speed",
                        description="The playability map of a bowl over a grid of force and speed (log-spaced): "
                                    "the linear check (growth rate of the least stable mode about steady sliding, "
                                    "its order, every unstable mode), and with --time-domain what the bowl does "
                                    "when rubbed there (silent, sings (n,0), settling, chatter, irregular; level, "
                                    "time to speak). A time-domain sweep resumes from its partial results.")
    mp.add_argument("out", metavar="OUT.png", help="the picture")
    mp.add_argument("--bowl", default=DEFAULTS["bowl"], help="bowl preset (default %(default)s)")
    mp.add_argument("--puja", default=None, help="puja preset (default: the bowl's own)")
    mp.add_argument("--side", choices=["external", "internal"], default="external")
    mp.add_argument("--force", type=_grid("--force", "N", BY_ID["force"].maximum), default="0.5:16:16",
                    metavar="MIN:MAX:N", help="normal forces, N (default %(default)s)")
    mp.add_argument("--speed", type=_grid("--speed", "m/s", BY_ID["speed"].maximum), default="0.05:1:16",
                    metavar="MIN:MAX:N", help="puja speeds, m/s (default %(default)s)")
    td = mp.add_mutually_exclusive_group()
    td.add_argument("--time-domain", action="store_true", default=None,
                    help="also rub the bowl at every point: regime, mode, level, time to speak (the default for "
                         f"grids of at most {TIME_DOMAIN_AUTO_POINTS} points)")
    td.add_argument("--linear", dest="time_domain", action="store_false",
                    help="the linear check only (where a mode can grow; fast, but it does not say whether the "
                         "bowl sings)")
    mp.add_argument("--show", choices=["sings", "power"], default="sings",
                    help="what the picture shows: sings (the default): where the bowl sings (the time-domain "
                         "regimes, or with --linear the growth rate of the least stable mode); power: where "
                         "friction feeds the singing mode, the tangential (2,0), and where it takes from it, and "
                         "which part of its growth rate dominates (the linear power split at every point; with "
                         "the time domain, below its regimes)")
    mp.add_argument("--seconds", type=_ranged("--seconds", 4.0, 600.0), default=6.0,
                    help="length of each time-domain run, s (default %(default)s)")
    mp.add_argument("--sample-rate", type=_ranged("--sample-rate (Hz)", 8000.0, 192000.0), default=None,
                    help="rate of the time-domain runs, Hz (default: 24000 for a bowl whose modes are all "
                         "below 6 kHz, else 48000)")
    mp.add_argument("--workers", type=_ranged("--workers", 1, 256, int), default=None,
                    help="processes (default: every core; the numbers do not depend on it)")
    mp.add_argument("--dask", metavar="ADDRESS",
                    help="run the points on this Dask scheduler (tcp://host:8786; pip install "
                         "'singingbowl[cluster]')")
    mp.add_argument("--partial", metavar="FILE",
                    help="the partial-results file a sweep resumes from (default for --time-domain: "
                         "OUT.png.partial.jsonl; removed when the map is written)")
    mp.add_argument("--no-progress", dest="progress", action="store_false", default=None,
                    help="no progress bar")
    fmt = mp.add_mutually_exclusive_group()
    fmt.add_argument("--json", metavar="FILE", help="also write every number (every unstable mode) as JSON")
    fmt.add_argument("--csv", metavar="FILE", help="also write one row a point as CSV (the linear check; with "
                     "--time-domain also regime, order and frequency heard, level, time to speak, contact)")


def run(args, parser) -> int:
    import os

    from singingbowl import PresetError, load_bowl
    from singingbowl.maps import playability_map, plot_map
    from singingbowl.regimes import REGIMES
    from singingbowl.sweep import SweepError
    from singingbowl.synth.offline.render import check_output_path

    if not args.out.lower().endswith(".png"):
        parser.error(f"OUT must end in .png, got {args.out!r}")
    if args.dask and args.workers:
        parser.error("--dask and --workers: give one (the cluster has its own workers)")
    if args.time_domain is None:  # a small grid is rubbed: the linear map alone reads "it sings everywhere"
        args.time_domain = len(args.force) * len(args.speed) <= TIME_DOMAIN_AUTO_POINTS
    partial = args.partial or (args.out + ".partial.jsonl" if args.time_domain else None)
    try:
        for path, option in ((args.out, "OUT"), (args.json, "--json"), (args.csv, "--csv"),
                             (partial, "--partial")):
            if path:
                check_output_path(path, option)
        bowl = load_bowl(args.bowl)
        puja = args.puja or bowl.play_puja
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return _error("the map's picture needs matplotlib: pip install matplotlib")
        if partial and os.path.exists(partial):
            print(f"resuming from {partial}", file=sys.stderr)
        show = args.progress if args.progress is not None else sys.stderr.isatty()
        m = playability_map(bowl, puja, args.side, args.force, args.speed, workers=args.workers,
                            progress=ProgressBar(label="mapping") if show else None,
                            time_domain=args.time_domain, seconds=args.seconds, sample_rate=args.sample_rate,
                            partial=partial, dask=args.dask, power=args.show == "power")
    except (PresetError, RenderError, SweepError) as exc:
        return _error(str(exc))
    plot_map(m, args.out, default=(bowl.play_force_n, bowl.play_speed_m_per_s)
             if args.side == "external" and puja == bowl.play_puja else None, show=args.show)
    td = m.time_domain
    if args.json:
        import json

        with open(args.json, "w") as fh:
            json.dump(m.to_json(), fh)
    if args.csv:
        with open(args.csv, "w") as fh:
            head = "force_n,speed_m_per_s,growth_rate_per_s,order,frequency_hz"
            pw = m.power
            if pw is not None:
                from singingbowl.maps import POWER_PARTS

                head += "," + ",".join(f"singing_{name}_per_s" for name in POWER_PARTS)
            if td is not None:
                head += (",regime,order_heard,frequency_heard_hz,level_db,speak_s,contact_fraction,"
                         "growth_rate_time_domain_per_s,steadiness,vibration,rise")
            fh.write(head + "\n")
            for i, f in enumerate(m.forces_n):
                for j, v in enumerate(m.speeds_m_per_s):
                    row = f"{f:.6g},{v:.6g},{m.growth_rate[i, j]:.6g},{m.order[i, j]},{m.frequency_hz[i, j]:.6g}"
                    if pw is not None:
                        row += "," + ",".join(f"{getattr(pw, name)[i, j]:.6g}" for name in POWER_PARTS)
                    if td is not None:
                        row += (f",{REGIMES[td.regime[i, j]]},{td.order[i, j]},{td.frequency_hz[i, j]:.6g},"
                                f"{td.level_db[i, j]:.4g},{td.speak_s[i, j]:.4g},{td.contact_fraction[i, j]:.4g},"
                                f"{td.growth_rate[i, j]:.4g},{td.steadiness[i, j]:.4g},{td.vibration[i, j]:.4g},"
                                f"{td.rise[i, j]:.4g}")
                    fh.write(row + "\n")
    if partial and os.path.exists(partial):
        os.remove(partial)
    sings = int((m.growth_rate > 0).sum())
    summary = f"{sings} where a mode grows (the linear check)"
    if m.power is not None:
        summary += (f"; friction feeds the singing mode at {int((m.power.friction > 0).sum())}, "
                    f"takes from it at {int((m.power.friction < 0).sum())}")
    if td is not None:
        summary += "; time domain: " + ", ".join(f"{td.count(r)} {r}" for r in REGIMES if td.count(r))
    print(f"wrote {args.out}: {m.growth_rate.size} points, {summary}")
    return 0

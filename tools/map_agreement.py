"""How far the linear check and the time domain agree on where a bowl sings, and in which mode.

Usage: python tools/map_agreement.py [--bowls a,b,c] [--n 10] [--seconds 6] [--workers N]
                                     [--dask ADDRESS] [--json docs/reports/map_agreement.json]
                                     [--markdown docs/reports/map_agreement.md] [--figures docs/]

For every bowl, both pujas of the paper (soft, rigid) and both sides, an n x n map
(forces 0.5-16 N, speeds 0.05-1 m/s, log-spaced) is made with the time domain.
Away from the margin (linear growth rate beyond +-0.05 1/s):

- *sings*: the linear check says a mode grows (rate > 0) and the time domain is not
  silent (it sings, grows, chatters or is irregular); *silent*: both say silent.
- *mode*: where both sing and the puja stays on the rim, the order the time domain
  sings is the order the linear check says grows fastest; where it is not, the case
  is named: ``contact loss`` (chatter), ``mode competition`` (another unstable order
  of the linear check wins; docs/physics.md section 8a) or ``unexplained``.

It also measures, on Bowl 2, how far the 24 kHz rate of the maps agrees with the
live 48 kHz, and draws one disagreement in detail (``--figures``).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

import singingbowl as sb  # noqa: E402
from singingbowl.maps import playability_map  # noqa: E402
from singingbowl.regimes import REGIMES  # noqa: E402

MARGIN = 0.05  # 1/s: the linear verdict is not judged within this of zero growth
SILENT, CHATTER = REGIMES.index("silent"), REGIMES.index("chatter")


def judge(m):
    """Per point of a map: ``(judged, sings_agree, mode_case)``; mode_case is None where the
    mode is not judged (not both singing), else 'agrees', 'contact loss', 'mode competition'
    or 'unexplained'."""
    td = m.time_domain
    rows = []
    for i in range(len(m.forces_n)):
        for j in range(len(m.speeds_m_per_s)):
            g = m.growth_rate[i, j]
            judged = abs(g) > MARGIN
            lin_sings, td_sings = g > 0, td.regime[i, j] != SILENT
            case = None
            if judged and lin_sings and td_sings:
                if td.order[i, j] == m.order[i, j]:
                    case = "agrees"
                elif td.regime[i, j] == CHATTER:
                    case = "contact loss"
                elif any(u[0] == td.order[i, j] for u in m.unstable[i][j]):
                    case = "mode competition"
                else:
                    case = "unexplained"
            rows.append((i, j, judged, lin_sings == td_sings, case))
    return rows


def study(bowls, n, seconds, workers, dask):
    forces, speeds = np.geomspace(0.5, 16, n), np.geomspace(0.05, 1.0, n)
    maps, table = {}, []
    for bowl in bowls:
        for puja in ("soft", "rigid"):
            for side in ("external", "internal"):
                t0 = time.perf_counter()
                m = playability_map(bowl, puja, side, forces, speeds, workers=workers, time_domain=True,
                                    seconds=seconds, dask=dask)
                wall = time.perf_counter() - t0
                maps[(bowl, puja, side)] = m
                rows = [(i, j, bool(a), bool(b), c) for i, j, a, b, c in judge(m)]
                judged = [r for r in rows if r[2]]
                cases = [r[4] for r in rows if r[4] is not None]
                entry = {"bowl": bowl, "puja": puja, "side": side, "points": len(rows), "judged": len(judged),
                         "sings_agree": int(sum(r[3] for r in judged)),
                         "linear_sings": int((m.growth_rate > MARGIN).sum()),
                         "linear_silent": int((m.growth_rate < -MARGIN).sum()),
                         "mode_judged": len(cases), "sample_rate_hz": m.time_domain.sample_rate,
                         "wall_s": wall}
                entry.update({c: cases.count(c) for c in ("agrees", "contact loss", "mode competition",
                                                          "unexplained")})
                entry.update({f"td_{r}": m.time_domain.count(r) for r in REGIMES})
                entry["disagreements"] = [
                    {"force_n": float(m.forces_n[i]), "speed_m_per_s": float(m.speeds_m_per_s[j]),
                     "linear_growth_per_s": float(m.growth_rate[i, j]), "linear_order": int(m.order[i, j]),
                     "time_domain": REGIMES[m.time_domain.regime[i, j]],
                     "time_domain_order": int(m.time_domain.order[i, j]),
                     "vibration": float(m.time_domain.vibration[i, j]),
                     "growth_rate_time_domain_per_s": float(m.time_domain.growth_rate[i, j])}
                    for i, j, judged_, agree, _ in rows if judged_ and not agree]
                table.append(entry)
                print(f"{bowl:16s} {puja:6s} {side:9s} sings/silent agree {entry['sings_agree']}/{entry['judged']}"
                      f"  mode {entry['agrees']}/{entry['mode_judged']} (contact loss {entry['contact loss']}, "
                      f"competition {entry['mode competition']}, unexplained {entry['unexplained']})"
                      f"  {wall:.1f} s", flush=True)
    return forces, speeds, maps, table


def rate_check(forces, speeds, seconds, workers):
    """Bowl 2, both pujas, outside and inside: the regimes at 24 kHz against 48 kHz."""
    out = []
    for puja in ("soft", "rigid"):
        for side in ("external", "internal"):
            a = playability_map("inacio-bowl2", puja, side, forces, speeds, workers=workers, time_domain=True,
                                seconds=seconds, sample_rate=48000.0).time_domain
            b = playability_map("inacio-bowl2", puja, side, forces, speeds, workers=workers, time_domain=True,
                                seconds=seconds, sample_rate=24000.0).time_domain
            sung = (a.regime == REGIMES.index("sings")) & (b.regime == REGIMES.index("sings"))
            out.append({"puja": puja, "side": side, "points": int(a.regime.size),
                        "same_regime": int((a.regime == b.regime).sum()),
                        "same_order": int((a.order == b.order)[a.regime != SILENT].sum()),
                        "vibrating": int((a.regime != SILENT).sum()),
                        "level_db_max_diff": float(np.max(np.abs(a.level_db - b.level_db)[sung])) if sung.any()
                        else float("nan"),
                        "speak_s_max_diff": float(np.max(np.abs(a.speak_s - b.speak_s)[sung])) if sung.any()
                        else float("nan")})
            print(f"24 vs 48 kHz, {puja} {side}: same regime {out[-1]['same_regime']}/{out[-1]['points']}",
                  flush=True)
    return out


def draw_case(case, path, seconds=12.0):
    """One disagreement in detail: the time domain's envelope per mode pair and its spectrum,
    beside the linear check's unstable modes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from singingbowl.analysis import band_envelope, pair_bands

    bowl = sb.load_bowl(case["bowl"])
    r = sb.simulate(bowl, case["puja"], side=case["side"], force=case["force_n"], speed=case["speed_m_per_s"],
                    duration=seconds, sample_rate=48000.0)
    lin = sb.steady_sliding_stability(bowl, sb.load_puja(case["puja"]), case["side"], case["force_n"],
                                      case["speed_m_per_s"])
    lo, hi = pair_bands(bowl)
    fig, axes = plt.subplots(3, 1, figsize=(9, 10))
    for k, n in enumerate(bowl.orders[:4]):
        env = band_envelope(r.listener[0], r.sample_rate, lo[k], hi[k])
        t = np.arange(len(env)) / r.sample_rate
        axes[0].semilogy(t[::240], env[::240] + 1e-12, label=f"({n},0) band")
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("envelope heard (m/s)")
    axes[0].legend(fontsize=8)
    rates = ", ".join(f"({u.order},0) {u.growth_rate:+.2f}" for u in lin.unstable[:4])
    axes[0].set_title(f"{case['bowl']}, {case['puja']} puja, {case['side']}, {case['force_n']:.2g} N, "
                      f"{case['speed_m_per_s']:.2g} m/s\nlinear check grows: {rates} 1/s")
    axes[1].plot(r.t[::48], r["contact_fraction"][::48], lw=0.6)
    axes[1].set_ylim(-0.05, 1.05)
    axes[1].set_ylabel("contact fraction")
    axes[1].set_xlabel("time (s)")
    x = r.listener[0][-int(4 * r.sample_rate):]
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    f = np.fft.rfftfreq(len(x), 1 / r.sample_rate)
    sel = f < 1.2 * hi[3]
    axes[2].semilogy(f[sel], spec[sel] + 1e-30, lw=0.7)
    for k, n in enumerate(bowl.orders[:4]):
        axes[2].axvline(0.5 * (bowl.frequency_a_hz[k] + bowl.frequency_b_hz[k]), color="grey", ls=":", lw=0.8)
        axes[2].text(0.5 * (bowl.frequency_a_hz[k] + bowl.frequency_b_hz[k]), spec[sel].max(), f"({n},0)",
                     fontsize=8)
    axes[2].set_xlabel("frequency (Hz), last 4 s")
    axes[2].set_ylabel("power heard")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def draw_thresholds(maps, path):
    """The measured quantities of every point of the study, coloured by regime, with the thresholds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from singingbowl.maps import REGIME_COLOURS
    from singingbowl.regimes import RegimeThresholds

    th = RegimeThresholds()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5))
    for k, name in enumerate(REGIMES):
        vib, grow, steady, wander = [], [], [], []
        for m in maps.values():
            td = m.time_domain
            sel = td.regime == k
            vib += list(td.vibration[sel])
            grow += list(td.growth_rate[sel])
            steady += list(td.steadiness[sel])
            wander += list(td.wander[sel])
        if vib:
            a.scatter(np.maximum(vib, 1e-9), grow, s=9, color=REGIME_COLOURS[name], label=f"{name} ({len(vib)})",
                      edgecolors="k", linewidths=0.2)
            b.scatter(np.maximum(steady, 1e-5), np.maximum(wander, 1e-4), s=9, color=REGIME_COLOURS[name],
                      label=name, edgecolors="k", linewidths=0.2)
    a.set_xscale("log")
    a.set_yscale("symlog", linthresh=0.05)
    a.axvline(th.silent_vibration, color="k", ls="--", lw=0.8)
    for g in (th.growth_per_s, -th.growth_per_s):
        a.axhline(g, color="k", ls=":", lw=0.8)
    a.set_xlabel("vibration: RMS radial rim velocity at the contact / v_T (final 2 s)")
    a.set_ylabel("growth rate of the amplitude, last third (1/s)")
    a.legend(fontsize=8)
    b.set_xscale("log")
    b.set_yscale("log")
    b.axvline(th.steady_cv, color="k", ls="--", lw=0.8)
    b.axhline(th.wander, color="k", ls=":", lw=0.8)
    b.set_xlabel("steadiness: CV of the vibration's energy (final 2 s)")
    b.set_ylabel("wander: RMS of the log energy about its trend")
    fig.suptitle("Every point of the agreement study (chatter is decided first, by the contact fraction)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _shown(path, name):
    """``path`` as a report names it: from the repository's root (``docs/reports/NAME`` when not given)."""
    if path is None:
        return f"docs/reports/{name}"
    return os.path.relpath(os.path.abspath(path), os.path.abspath(ROOT))


def write_markdown(path, table, rates, case, figures=None, json_path=None):
    judged = sum(e["judged"] for e in table)
    agree = sum(e["sings_agree"] for e in table)
    mode_judged = sum(e["mode_judged"] for e in table)
    mode_agree = sum(e["agrees"] for e in table)
    lines = ["# Linear check against time domain: the measured agreement", "",
             f"Made by `python tools/map_agreement.py` (numbers in `{_shown(json_path, 'map_agreement.json')}`).", "",
             f"**Sings or not, away from the margin (|growth| > {MARGIN} 1/s): {agree} of {judged} points agree "
             f"({100 * agree / max(judged, 1):.1f} %).** "
             f"**Mode, where both sing: {mode_agree} of {mode_judged} "
             f"({100 * mode_agree / max(mode_judged, 1):.1f} %) sing the order the linear check says grows fastest;** "
             f"of the rest, {sum(e['contact loss'] for e in table)} lose contact (chatter), "
             f"{sum(e['mode competition'] for e in table)} sing another order that the linear check also finds "
             f"unstable (mode competition), {sum(e['unexplained'] for e in table)} are unexplained.", "",
             "| bowl | puja | side | rate (kHz) | judged | sings/silent agree | mode agrees | contact loss | "
             "mode competition | unexplained | time domain: silent / sings / settling / chatter / irregular |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in table:
        lines.append(f"| {e['bowl']} | {e['puja']} | {e['side']} | {e['sample_rate_hz'] / 1000:g} | {e['judged']} | "
                     f"{e['sings_agree']} | {e['agrees']}/{e['mode_judged']} | {e['contact loss']} | "
                     f"{e['mode competition']} | {e['unexplained']} | {e['td_silent']} / {e['td_sings']} / "
                     f"{e['td_settling']} / {e['td_chatter']} / {e['td_irregular']} |")
    lines += ["", "## The maps' rate: 24 kHz against the live 48 kHz (Bowl 2)", "",
              "| puja | side | same regime | same order (vibrating) | level, max diff (dB) | "
              "time to speak, max diff (s) |", "|---|---|---|---|---|---|"]
    for r in rates:
        lines.append(f"| {r['puja']} | {r['side']} | {r['same_regime']}/{r['points']} | "
                     f"{r['same_order']}/{r['vibrating']} | {r['level_db_max_diff']:.3f} | "
                     f"{r['speak_s_max_diff']:.2f} |")
    if case:
        figure = os.path.join(figures or os.path.join(ROOT, "docs"), "map-disagreement.png")
        lines += ["", "## One disagreement in detail", "", f"`{json.dumps(case)}`", "",
                  f"![the case]({os.path.relpath(figure, os.path.dirname(os.path.abspath(path)))})"]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bowls", default="inacio-bowl2,inacio-bowl3,imbery-285")
    ap.add_argument("--n", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--dask", default=None)
    ap.add_argument("--json", default=os.path.join(ROOT, "docs", "reports", "map_agreement.json"))
    ap.add_argument("--markdown", default=os.path.join(ROOT, "docs", "reports", "map_agreement.md"))
    ap.add_argument("--figures", default=os.path.join(ROOT, "docs"))
    args = ap.parse_args(argv)
    forces, speeds, maps, table = study(args.bowls.split(","), args.n, args.seconds, args.workers, args.dask)
    rates = rate_check(forces, speeds, args.seconds, args.workers)
    case = None
    worst = [dict(bowl=e["bowl"], puja=e["puja"], side=e["side"], kind="sings or not", **d)
             for e in table for d in e["disagreements"]]
    if worst:  # the sings/silent disagreement furthest from the margin, else the first mode disagreement
        case = max(worst, key=lambda d: abs(d["linear_growth_per_s"]))
    if case is None:
        for (bowl, puja, side), m in maps.items():
            for i, j, _, _, c in judge(m):
                if c in ("mode competition", "unexplained", "contact loss"):
                    case = {"bowl": bowl, "puja": puja, "side": side, "kind": c,
                            "force_n": float(m.forces_n[i]), "speed_m_per_s": float(m.speeds_m_per_s[j]),
                            "linear_order": int(m.order[i, j]), "time_domain_order": int(m.time_domain.order[i, j])}
                    break
            if case:
                break
    if case and args.figures:
        draw_case(case, os.path.join(args.figures, "map-disagreement.png"))
    if args.figures:
        draw_thresholds(maps, os.path.join(args.figures, "map-thresholds.png"))
    with open(args.json, "w") as fh:
        json.dump({"margin_per_s": MARGIN, "forces_n": forces.tolist(), "speeds_m_per_s": speeds.tolist(),
                   "seconds": args.seconds, "table": table, "rates": rates, "case": case}, fh, indent=1)
    write_markdown(args.markdown, table, rates, case, args.figures, args.json)
    print(f"wrote {args.json} and {args.markdown}")


if __name__ == "__main__":
    main()

"""Reproduce the seed paper's four cases and write a Markdown report with figures.

Usage: python tools/reproduce_paper.py [--out docs/reproduction] [--seconds 15]

The paper's cases: Bowl 2 (7 mode pairs), a 20 g puja, F_N = 3 N, v_T = 0.3 m/s,
soft (K_c = 1e5 N/m) and rigid (1e6 N/m) pujas, rubbing outside and inside,
dt = 1e-6 s, 15 s. Each case is run

- at the paper's reference step (explicit, dt = 1e-6 s, output at 50 kHz),
- at the live setting (implicit, 2 sub-steps at 48 kHz),
- for the symmetric bowl (A and B averaged) at the reference step, to compare
  with the eigenvalues of the linearised steady sliding (singingbowl.linear).

Figures: ``fig4.png`` (radial velocity at the contact and its spectrogram, as
the paper's Fig. 4) and ``fig5.png`` (velocity at the contact and the size of
the convective terms of Eq. 11, as the paper's Fig. 5).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


import singingbowl as sb  # noqa: E402
from singingbowl.engine import DEFAULT_SUBSTEPS  # noqa: E402
from singingbowl.analysis import (  # noqa: E402
    beat_frequency,
    dominant_frequency,
    fit_rate,
    growth_window,
    rms_envelope,
    saturation_time,
)

CASES = [("soft", "external"), ("rigid", "external"), ("soft", "internal"), ("rigid", "internal")]
FORCE, SPEED = 3.0, 0.3
REF = dict(sample_rate=50000.0, dt=1e-6, scheme="explicit")
HALF = dict(sample_rate=50000.0, dt=5e-7, scheme="explicit")
LIVE = dict(sample_rate=48000.0, substeps=DEFAULT_SUBSTEPS, scheme="implicit")


def rate(result, window):
    x = result["tangential_velocity_contact"]
    return fit_rate(*rms_envelope(x, result.sample_rate), *window)


def window_for(result, side, seconds):
    x = result["tangential_velocity_contact"]
    if side == "external":
        return growth_window(x, result.sample_rate)
    # a decay: after the touch-down transient, and before the envelope reaches
    # the ~1e-8 m/s floor of the sample-end velocity diagnostic (about 6 s)
    return (1.5, min(seconds, 5.0))


def analyse_case(bowl, puja, side, seconds, listener):
    t0 = time.perf_counter()
    ref = sb.simulate(bowl, puja, side=side, force=FORCE, speed=SPEED, duration=seconds, listener=listener, **REF)
    t_ref = time.perf_counter() - t0
    live = sb.simulate(bowl, puja, side=side, force=FORCE, speed=SPEED, duration=seconds, listener=listener, **LIVE)
    win = window_for(ref, side, seconds)
    g_ref, g_live = rate(ref, win), rate(live, win)
    # the explicit step is first order in dt (the contact force acts half a
    # step late): Richardson extrapolation of dt and dt/2 gives the dt -> 0 value
    half = sb.simulate(bowl, puja, side=side, force=FORCE, speed=SPEED, duration=seconds, diagnostics=True, **HALF)
    g_half = rate(half, win)
    g_conv = 2 * g_half - g_ref
    sym = bowl.symmetric()
    sym_seconds = min(seconds, 8.0)
    ref_sym = sb.simulate(sym, puja, side=side, force=FORCE, speed=SPEED, duration=sym_seconds, **LIVE)
    win_sym = window_for(ref_sym, side, sym_seconds)
    g_sym = rate(ref_sym, win_sym)
    lin = sb.steady_sliding_stability(bowl, sb.load_puja(puja), side, FORCE, SPEED)
    x = ref["radial_velocity_contact"]
    fs = ref.sample_rate
    t, env = rms_envelope(x, fs, 0.05)
    sings = g_ref > 0 and env[-1] > 30 * env[(t > 0.3) & (t < 2.0)].min()
    last = slice(int((seconds - 3.0) * fs), None)
    row = {
        "puja": puja, "side": side, "sings": sings, "g_ref": g_ref, "g_live": g_live, "g_half": g_half,
        "g_conv": g_conv, "g_diff_pct": 100 * (g_live - g_conv) / abs(g_conv),
        "g_ref_pct": 100 * (g_ref - g_conv) / abs(g_conv), "window": win, "g_sym": g_sym, "g_lin": lin.growth_rate,
        "lin_order": lin.order, "t_ref_s": t_ref,
        "res_rel": abs(ref.energy_residual().sum()) / (np.abs(ref["power_friction"]).sum() / fs),
        "res_rel_live": abs(live.energy_residual().sum()) / (np.abs(live["power_friction"]).sum() / live.sample_rate),
        "friction_work_j": float(np.sum(ref["power_friction"]) / fs),
        "contact_fraction": float(ref["contact_fraction"][last].mean()),
    }
    if sings:
        row["t_sat"] = saturation_time(x, fs)
        row["v_rms"] = float(np.sqrt(np.mean(x[last] ** 2)))
        f_sing = dominant_frequency(x[last], fs)
        row["f_sing"] = f_sing
        n = int(bowl.orders[int(np.argmin(np.abs(0.5 * (bowl.frequency_a_hz + bowl.frequency_b_hz) - f_sing)))])
        row["order"] = n
        vt = ref["tangential_velocity_contact"][last]
        row["yt_rms"] = float(np.sqrt(np.mean(vt**2)) / (2 * np.pi * f_sing))
        f_rev = SPEED / (2 * np.pi * bowl.radius_m)
        row["f_beat"] = beat_frequency(ref.listener[0, last], fs, f_sing)
        row["f_beat_expected"] = 2 * n * f_rev
        lsym = sb.simulate(sym, puja, side=side, force=FORCE, speed=SPEED, duration=seconds, listener=listener, **LIVE)
        row["f_beat_sym"] = beat_frequency(lsym.listener[0, last.start * 48000 // 50000:], 48000.0, f_sing)
    return row, ref


def fig4(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 2, figsize=(12, 11), constrained_layout=True)
    for k, ((puja, side), r) in enumerate(results):
        x = r["radial_velocity_contact"]
        step = 25
        axes[k, 0].plot(r.t[::step], x[::step], lw=0.4, color="k")
        axes[k, 0].set_title(f"{side} rubbing, {puja} puja: radial velocity at the contact")
        axes[k, 0].set_ylabel("m/s")
        dec = 10
        xs = x[::dec] - np.mean(x[::dec])
        axes[k, 1].specgram(xs, NFFT=2048, Fs=r.sample_rate / dec, noverlap=1024, cmap="magma",
                            vmin=-200)
        axes[k, 1].set_ylim(0, 2500)
        axes[k, 1].set_ylabel("Hz")
        axes[k, 1].set_title("spectrogram")
    for ax in axes[-1]:
        ax.set_xlabel("time, s")
    fig.suptitle("Bowl 2, F_N = 3 N, v_T = 0.3 m/s, dt = 1e-6 s (cf. the seed paper's Fig. 4)")
    fig.savefig(path, dpi=80)
    plt.close(fig)


def fig5(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_end = result.t[-1]
    sel = (result.t > t_end - 0.02)
    t = result.t[sel] - result.t[sel][0]
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), constrained_layout=True, sharex=True)
    axes[0].plot(t * 1e3, result["tangential_velocity_contact"][sel], color="tab:red", label="tangential dY^T/dt")
    axes[0].plot(t * 1e3, result["radial_velocity_contact"][sel], color="tab:green", label="radial dY^R/dt")
    axes[0].set_ylabel("m/s")
    axes[0].legend(loc="upper right")
    axes[0].set_title("velocity of the rim at the contact (steady singing, soft puja, external)")
    axes[1].plot(t * 1e3, result["tangential_velocity_convective"][sel], color="tab:red",
                 label="tangential: Omega dY^T/dtheta")
    axes[1].plot(t * 1e3, result["radial_velocity_convective"][sel], color="tab:green",
                 label="radial: Omega dY^R/dtheta")
    axes[1].set_ylabel("m/s")
    axes[1].set_xlabel("time, ms")
    axes[1].legend(loc="upper right")
    axes[1].set_title("convective terms of Eq. 11 (cf. the seed paper's Fig. 5)")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    vr = np.sqrt(np.mean(result["radial_velocity_contact"][sel] ** 2))
    vt = np.sqrt(np.mean(result["tangential_velocity_contact"][sel] ** 2))
    cr = np.sqrt(np.mean(result["radial_velocity_convective"][sel] ** 2))
    ct = np.sqrt(np.mean(result["tangential_velocity_convective"][sel] ** 2))
    return vr, vt, cr, ct


def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def report(rows, conv, seconds, out_dir):
    lines = [
        "# Reproduction of the seed paper's four cases",
        "",
        f"Made by `tools/reproduce_paper.py` (Bowl 2, 7 mode pairs, 20 g puja, F_N = {FORCE} N, "
        f"v_T = {SPEED} m/s, {seconds:g} s). Reference: explicit step, dt = 1e-6 s, as in the paper. "
        f"Live: implicit step, {DEFAULT_SUBSTEPS} sub-step(s) per sample at 48 kHz (dt = {1 / 48000 / DEFAULT_SUBSTEPS:.3g} s). Growth rates are fitted to "
        "the RMS envelope (20 ms windows) of the tangential velocity at the contact, over the same window for "
        "both settings: the exponential phase for external rubbing, 1.5 s to 5 s for internal rubbing, where "
        "the rate is negative (a decay).",
        "",
        "| case | sings | growth, dt = 1e-6 (1/s) | dt = 5e-7 | converged (Richardson) | live | live vs converged | "
        "dt = 1e-6 vs converged | symmetric bowl, time domain (live) | symmetric bowl, eigenvalue | time to 90 % (s) | "
        "steady RMS v_R (m/s) | RMS Y^T (m) | sung mode, f (Hz) | beat (Hz) | 2 n f_rev (Hz) | contact | "
        "energy residual ref / live |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sung = f"({r['order']},0), {r['f_sing']:.1f}" if r["sings"] else "-"
        lines.append(
            f"| {r['side']}, {r['puja']} | {'yes' if r['sings'] else 'no'} | {r['g_ref']:+.4f} | {r['g_half']:+.4f} | "
            f"{r['g_conv']:+.4f} | {r['g_live']:+.4f} | {r['g_diff_pct']:+.2f} % | {r['g_ref_pct']:+.2f} % | "
            f"{r['g_sym']:+.3f} | {r['g_lin']:+.3f} (n={r['lin_order']}) | "
            f"{fmt(r.get('t_sat'), '.2f')} | {fmt(r.get('v_rms'), '.3g')} | {fmt(r.get('yt_rms'), '.2g')} | {sung} | "
            f"{fmt(r.get('f_beat'), '.2f')} | {fmt(r.get('f_beat_expected'), '.2f')} | {r['contact_fraction']:.2f} | "
            f"{r['res_rel']:.1e} / {r['res_rel_live']:.1e} |"
        )
    vr, vt, cr, ct = conv
    lines += [
        "",
        "Energy residual: |sum over the run of (change of bowl + puja + contact-spring energy minus the works "
        "of friction, push and moving load plus the damping losses)| divided by the total friction work.",
        "",
        "![Fig. 4](fig4.png)",
        "",
        f"Convective terms at steady singing (soft puja, external), RMS: radial velocity {vr:.3g} m/s vs its "
        f"convective part {cr:.3g} m/s (ratio {vr / cr:.0f}); tangential {vt:.3g} m/s vs {ct:.3g} m/s "
        f"(ratio {vt / ct:.0f}). The singing pattern locks with the puja near a node of the radial motion, where "
        "the tangential motion is largest: the radial velocity there is small and its convective part, "
        "Omega dY^R/dtheta, is largest. As in the paper, the convective terms are about three orders of magnitude "
        "below the (tangential) rim velocity and matter more for the radial than for the tangential component.",
        "",
        "![Fig. 5](fig5.png)",
        "",
    ]
    for r in rows:
        if r["sings"]:
            lines.append(f"- {r['side']}, {r['puja']}: beat with the measured A/B split {r['f_beat']:.2f} Hz; "
                         f"symmetric bowl {r['f_beat_sym']:.2f} Hz; 2 n f_rev = {r['f_beat_expected']:.2f} Hz.")
    lines.append("")
    lines.append("Reference run time per case (15 s at dt = 1e-6 s): "
                 + ", ".join(f"{r['side']}/{r['puja']} {r['t_ref_s']:.1f} s" for r in rows) + ".")
    path = os.path.join(out_dir, "README.md")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join("docs", "reproduction"), help="output folder")
    parser.add_argument("--seconds", type=float, default=15.0, help="duration of each case, s")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    bowl = sb.load_bowl("inacio-bowl2")
    rows, results = [], []
    for puja, side in CASES:
        row, ref = analyse_case(bowl, puja, side, args.seconds, listener=[0.0, 45.0])
        rows.append(row)
        results.append(((puja, side), ref))
        print(f"{side:8s} {puja:5s} sings={row['sings']!s:5s} growth dt=1e-6 {row['g_ref']:+.4f} "
              f"converged {row['g_conv']:+.4f} live {row['g_live']:+.4f} ({row['g_diff_pct']:+.2f} %) "
              f"sym {row['g_sym']:+.3f} eig {row['g_lin']:+.3f}", flush=True)
    fig4(results, os.path.join(args.out, "fig4.png"))
    conv = fig5(results[0][1], os.path.join(args.out, "fig5.png"))
    print("wrote", report(rows, conv, args.seconds, args.out))


if __name__ == "__main__":
    main()

"""Write the factory bowl bank (presets/bowls/*.toml) from measured anchors and scaling laws.

Usage: python tools/make_bank.py [--out presets/bowls]

Anchors (``shared/reference/bowl-data.md``):

- Inacio et al. 2006, Bowls 1-4: measured (n,0) pairs (A/B) up to n = 8 (Bowl 3:
  n <= 6; Bowl 4: single values up to n = 11), diameter, mass.
- Terwagne & Bush 2011, Tibet 1-4: measured f(2,0), rim radius, wall thickness and
  mass. Their higher modes are not published: the mode ratios (and the A/B splits
  in cents) are taken from the Inacio bowl nearest in diameter (Bowl 3's ratios,
  extended past n = 6 with Bowl 2's growth, for bowls under 152 mm).
- Imbery et al. 2014: 285 mm, 2 kg, (2,0) pair 85.5/87.1 Hz; higher modes from
  Bowl 4's ratios (large bowls: 1 : 2.9-3.05 : 5.7-6.0 : 9.1-9.5, as measured).
- Wang et al. 2018: a large tuned bowl with the doublet 66.76/67.63 Hz; its
  diameter is not published: estimated from the thin-shell law with Bowl 4's wall
  thickness.

Fills: bowls scaled by the thin-shell law (``singingbowl.scaling.scale_bowl``) from
the nearest anchor, so that every pitch from about 53 Hz to 650 Hz is within 4
semitones of a bank bowl (the MIDI map retunes within that).

Damping: zeta_n = 2e-5 (n/2)^1.45, capped at 1.5e-4 (the published range for a
freely supported bowl, 0.002-0.015 %, rising with order; per-mode values are not
published), except Bowl 2, which keeps the seed paper's 5e-5. Modal masses:
Rayleigh's hemispherical-shell modes times the bowl's mass.
"""

from __future__ import annotations

import argparse
import math
import os

import numpy as np


from singingbowl.scaling import thickness_from_frequency  # noqa: E402

INACIO = {
    "inacio-bowl1": dict(d=0.180, m=0.934, a=[219.6, 609.1, 1135.9, 1787.6, 2555.2, 3427.0, 4376.3],
                         b=[220.6, 609.9, 1139.7, 1787.9, 2564.8, 3428.3, 4389.4]),
    "inacio-bowl2": dict(d=0.152, m=0.563, a=[310.2, 828.1, 1503.4, 2328.1, 3303.7, 4413.2, 5635.4],
                         b=[312.1, 828.8, 1506.7, 2340.1, 3312.7, 4416.4, 5642.0]),
    "inacio-bowl3": dict(d=0.140, m=0.557, a=[513.0, 1451.2, 2659.9, 4083.0, 5665.6],
                         b=[523.6, 1452.2, 2682.9, 4091.7, 5669.8]),
    "inacio-bowl4": dict(d=0.262, m=1.533, a=[86.7, 252.5, 490.0, 788.0, 1135, 1533, 1963, 2429, 2936, 3480],
                         b=None),
}
DESCRIPTIONS = {
    "inacio-bowl1": "180 mm, 934 g Tibetan bowl; (2,0) at 220 Hz.",
    "inacio-bowl2": "152 mm, 563 g Tibetan bowl; (2,0) at 310 Hz. The bowl of the seed paper's simulations.",
    "inacio-bowl3": "140 mm, 557 g thick Tibetan bowl; (2,0) pair at 513/524 Hz (a wide split).",
    "inacio-bowl4": "262 mm, 1533 g large Tibetan bowl; (2,0) at 86.7 Hz; ten orders.",
}


def damping(orders, paper=False):
    if paper:
        return [5e-5] * len(orders)
    return [round(min(1.5e-4, 2e-5 * (n / 2) ** 1.45), 7) for n in orders]


def pair_means(spec):
    a = np.array(spec["a"], dtype=float)
    b = a if spec["b"] is None else np.array(spec["b"], dtype=float)
    return 0.5 * (a + b), 1200 * np.log2(b / a)


def ratios_for(diameter):
    """Mode ratios f(n,0)/f(2,0), n = 2..8, and splits (cents), from the Inacio bowl nearest in diameter."""
    name = min(INACIO, key=lambda k: abs(INACIO[k]["d"] - diameter))
    mean, cents = pair_means(INACIO[name])
    r = mean / mean[0]
    if len(r) < 7:  # Bowl 3: extend with Bowl 2's growth from n = 6
        mean2, cents2 = pair_means(INACIO["inacio-bowl2"])
        r2 = mean2 / mean2[0]
        extra = [r[-1] * r2[k] / r2[len(r) - 1] for k in range(len(r), 7)]
        r = np.concatenate([r, extra])
        cents = np.concatenate([cents, cents2[len(cents):7]])
    return name, r[:7], cents[:7]


def fmt(values, digits=6):
    return "[" + ", ".join(f"{v:.{digits}g}" for v in values) + "]"


def _existing_play_table(path):
    """The ``[play]`` table of an existing bowl file, as text ('' if none)."""
    try:
        text = open(path).read()
    except OSError:
        return ""
    at = text.find("\n[play]\n")
    return text[at + 1:] if at >= 0 else ""


def write(out, name, description, source, diameter, mass, thickness, orders, *, fa=None, fb=None, f=None,
          cents=None, zeta=None):
    lines = [f"# {description}", "schema_version = 2", "", "[bowl]", f'name = "{name}"',
             f'description = "{description}"', f'source = "{source}"', f"diameter_m = {diameter:.4g}",
             f"mass_kg = {mass:.4g}", f"wall_thickness_m = {thickness:.4g}", "", "[modes]",
             f"orders = {list(orders)}"]
    if f is not None:
        lines += [f"frequency_hz = {fmt(f)}", f"split_cents = {fmt(np.round(cents, 2), 4)}"]
    else:
        lines += [f"frequency_a_hz = {fmt(fa)}"]
        if fb is not None:
            lines += [f"frequency_b_hz = {fmt(fb)}"]
    lines += [f"damping_ratio = {fmt(zeta, 3)}", 'modal_mass = "hemispherical-shell"', ""]
    path = os.path.join(out, f"{name}.toml")
    play = _existing_play_table(path)  # chosen by tools/choose_playing.py: kept
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + (f"\n{play}" if play else ""))
    return float((f if f is not None else 0.5 * (np.array(fa) + np.array(fb if fb is not None else fa)))[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join("presets", "bowls"))
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    made = {}
    for name, spec in INACIO.items():
        extrapolated = ""
        if len(spec["a"]) < 7:  # Bowl 3: n = 7, 8 extrapolated with Bowl 2's growth, split 2 cents
            mean2, _ = pair_means(INACIO["inacio-bowl2"])
            mean, _ = pair_means(spec)
            extra = [mean[-1] * mean2[k] / mean2[len(mean) - 1] for k in range(len(mean), 7)]
            half = 2 ** (2.0 / 2400)
            spec = dict(spec, a=list(spec["a"]) + [round(f / half, 1) for f in extra],
                        b=list(spec["b"]) + [round(f * half, 1) for f in extra])
            extrapolated = (f" Orders {len(mean) + 2}-8 were not measured: extrapolated with Bowl 2's frequency "
                            "growth, split 2 cents.")
        orders = list(range(2, 2 + len(spec["a"])))
        mean, _ = pair_means(spec)
        a = thickness_from_frequency(mean[0], spec["d"] / 2)
        src = ("Frequencies, diameter, mass: Inacio et al. 2006 (measured"
               + (", one value per order, so A = B" if spec["b"] is None else ", families A/B")
               + "). Wall thickness: thin-shell law. Damping: " + ("the seed paper's 5e-5" if name == "inacio-bowl2"
                                                                  else "2e-5 (n/2)^1.45, capped at 1.5e-4")
               + ". Modal masses: hemispherical shell." + extrapolated)
        made[name] = write(args.out, name, DESCRIPTIONS[name], src, spec["d"], spec["m"], a, orders,
                           fa=spec["a"], fb=spec["b"], zeta=damping(orders, name == "inacio-bowl2"))
    terwagne = {"terwagne-tibet1": (236, 0.075, 0.0034, 0.690), "terwagne-tibet2": (187, 0.089, 0.0038, 0.814),
                "terwagne-tibet3": (347, 0.060, 0.0031, 0.306), "terwagne-tibet4": (428, 0.059, 0.0037, 0.312)}
    orders = list(range(2, 9))
    for name, (f2, r, a, m) in terwagne.items():
        ref, ratio, cents = ratios_for(2 * r)
        src = (f"f(2,0), rim radius, wall thickness, mass: Terwagne & Bush 2011 (measured). Higher modes and A/B "
               f"splits: mode ratios of {ref} (nearest in diameter). Damping: 2e-5 (n/2)^1.45. Modal masses: "
               "hemispherical shell.")
        made[name] = write(args.out, name, f"{2 * r * 1000:.0f} mm, {m * 1000:.0f} g Tibetan bowl "
                           f"(Terwagne & Bush {name[-6:].title()}); (2,0) at {f2} Hz.", src, 2 * r, m, a, orders,
                           f=f2 * ratio, cents=cents, zeta=damping(orders))
    # large bowls
    ratio4, _ = pair_means(INACIO["inacio-bowl4"])
    r4 = ratio4 / ratio4[0]
    f2 = 0.5 * (85.5 + 87.1)
    cents = np.concatenate([[1200 * math.log2(87.1 / 85.5)], np.full(6, 2.0)])
    made["imbery-285"] = write(
        args.out, "imbery-285", "285 mm, 2 kg large bowl; (2,0) pair 85.5/87.1 Hz.",
        "Diameter, mass, (2,0) pair: Imbery et al., DAGA 2014 (measured). Higher modes: Inacio Bowl 4's ratios; "
        "their splits (not measured) set to 2 cents. Wall thickness: thin-shell law. Damping: 2e-5 (n/2)^1.45.",
        0.285, 2.0, thickness_from_frequency(f2, 0.1425), orders, f=f2 * r4[:7], cents=cents, zeta=damping(orders))
    f2 = 0.5 * (66.76 + 67.63)
    a4 = thickness_from_frequency(86.7, 0.131)
    r_w = math.sqrt(396.5 * a4 / f2)
    m_w = 1.533 * (r_w / 0.131) ** 2
    cents = np.concatenate([[1200 * math.log2(67.63 / 66.76)], np.full(6, 2.0)])
    made["wang-large-67"] = write(
        args.out, "wang-large-67", f"Large tuned bowl, about {2 * r_w * 1000:.0f} mm; (2,0) doublet 66.76/67.63 Hz.",
        "(2,0) doublet: Wang et al., MATEC 2018 (measured). Diameter and mass: estimates (thin-shell law with "
        "Inacio Bowl 4's wall thickness; mass scaled from Bowl 4 by area). Higher modes: Bowl 4's ratios, splits "
        "2 cents (not measured). Damping: 2e-5 (n/2)^1.45.",
        2 * r_w, m_w, a4, orders, f=f2 * r4[:7], cents=cents, zeta=damping(orders))
    # fills: scaled from the nearest anchor, with the anchor's wall thickness
    fills = {"scaled-60": ("wang-large-67", 60.0), "scaled-110": ("inacio-bowl4", 110.0),
             "scaled-145": ("inacio-bowl1", 145.0), "scaled-600": ("inacio-bowl3", 600.0)}
    for name, (ref, f2) in fills.items():
        spec = {"wang-large-67": (r_w * 2, m_w, a4, 0.5 * (66.76 + 67.63), "wang")}.get(ref)
        if ref in INACIO:
            mean, c = pair_means(INACIO[ref])
            d, m = INACIO[ref]["d"], INACIO[ref]["m"]
            ratio = mean / mean[0]
            if len(ratio) < 7:
                _, ratio, c = ratios_for(d)
            ratio, c = ratio[:7], c[:7]
            f_ref = mean[0]
        else:
            d, m, _, f_ref, _ = spec
            ratio, c = r4[:7], np.concatenate([[1200 * math.log2(67.63 / 66.76)], np.full(6, 2.0)])
        a = thickness_from_frequency(f_ref, d / 2)
        r = math.sqrt(396.5 * a / f2)  # same wall thickness, new size: f = C a / R^2
        mass = m * (r / (d / 2)) ** 2
        made[name] = write(
            args.out, name, f"{2 * r * 1000:.0f} mm bowl; (2,0) at {f2:g} Hz (scaled).",
            f"Scaled from {ref} by the thin-shell law f = C a / R^2 at the same wall thickness ({a * 1000:.2f} mm): "
            "frequencies x f/f_ref, mode ratios and splits kept, mass scaled by area. Damping: 2e-5 (n/2)^1.45.",
            2 * r, mass, a, orders, f=f2 * ratio, cents=c, zeta=damping(orders))
    for name, f2 in sorted(made.items(), key=lambda kv: kv[1]):
        print(f"{name:18s} f(2,0) = {f2:7.1f} Hz")


if __name__ == "__main__":
    main()

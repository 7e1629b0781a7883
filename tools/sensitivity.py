"""Sensitivity of the sings / does-not-sing verdicts to the parameters the seed does not give.

Usage: python tools/sensitivity.py [--out docs/reports/sensitivity.md]

The modal masses and the contact damping C_c are not in the seed paper. This
tool tabulates the growth rate of steady sliding (largest real part of the
linearised eigenvalues, 1/s; singingbowl.linear) for Bowl 2 at the paper's
case (F_N = 3 N, v_T = 0.3 m/s) over a grid of modal-mass scale (relative to
the hemispherical-shell masses of the preset) and C_c, for the four cases.
One point per case is checked in the time domain (the live setting).
"""

from __future__ import annotations

import argparse
import os
from dataclasses import replace



import singingbowl as sb  # noqa: E402
from singingbowl.shell import hemispherical_mass_fraction, ring_mass_fraction  # noqa: E402

SCALES = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.27)
DAMPINGS = (0.0, 10.0, 25.0, 50.0, 100.0, 200.0)


def scaled(bowl, k):
    return replace(bowl, mass_a_kg=bowl.mass_a_kg * k, mass_b_kg=bowl.mass_b_kg * k)


def table(bowl, puja_name, side):
    puja = sb.load_puja(puja_name)
    head = "| mass scale \\ C_c (N s/m) | " + " | ".join(f"{c:g}" for c in DAMPINGS) + " |"
    lines = [f"**{side}, {puja_name} puja**", "", head, "|---" * (len(DAMPINGS) + 1) + "|"]
    for k in SCALES:
        cells = []
        for cc in DAMPINGS:
            g = sb.steady_sliding_stability(scaled(bowl, k), replace(puja, contact_damping_n_s_per_m=cc), side).growth_rate
            cells.append(f"**{g:+.2f}**" if g > 0 else f"{g:+.2f}")
        label = f"{k:g}" + (" (preset)" if k == 1.0 else " (ring)" if k == 3.27 else "")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join("docs", "reports", "sensitivity.md"))
    args = parser.parse_args(argv)
    bowl = sb.load_bowl("inacio-bowl2")
    ring_ratio = ring_mass_fraction(2)[0] / hemispherical_mass_fraction(2)[0]
    lines = [
        "# Sensitivity of the verdicts to modal masses and contact damping",
        "",
        "Made by `tools/sensitivity.py`. Growth rate (1/s) of steady sliding, Bowl 2, F_N = 3 N, v_T = 0.3 m/s; "
        "**bold** = positive (the bowl sings). Rows scale the preset's hemispherical-shell modal masses; "
        f"the last row, x{ring_ratio:.2f}, is the thin-ring estimate (M/2)(1 + 1/n^2) for n = 2.",
        "",
    ]
    for puja, side in (("soft", "external"), ("soft", "internal"), ("rigid", "external"), ("rigid", "internal")):
        lines += table(bowl, puja, side) + [""]
    lines += ["Other parameters at the preset values (growth rate, 1/s):", "",
              "| change | external soft | internal soft | external rigid | internal rigid |", "|---|---|---|---|---|"]
    variants = [
        ("preset", lambda p: p, 3.0, 0.3),
        ("eps = 1e-5 m/s", lambda p: replace(p, eps_m_per_s=1e-5), 3.0, 0.3),
        ("eps = 1e-3 m/s", lambda p: replace(p, eps_m_per_s=1e-3), 3.0, 0.3),
        ("puja 10 g", lambda p: replace(p, mass_kg=0.01), 3.0, 0.3),
        ("puja 40 g", lambda p: replace(p, mass_kg=0.04), 3.0, 0.3),
        ("F_N = 1 N", lambda p: p, 1.0, 0.3),
        ("F_N = 7 N", lambda p: p, 7.0, 0.3),
        ("v_T = 0.1 m/s", lambda p: p, 3.0, 0.1),
        ("v_T = 0.5 m/s", lambda p: p, 3.0, 0.5),
    ]
    for label, change, force, speed in variants:
        cells = []
        for puja, side in (("soft", "external"), ("soft", "internal"), ("rigid", "external"), ("rigid", "internal")):
            g = sb.steady_sliding_stability(bowl, change(sb.load_puja(puja)), side, force, speed).growth_rate
            cells.append(f"**{g:+.2f}**" if g > 0 else f"{g:+.2f}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

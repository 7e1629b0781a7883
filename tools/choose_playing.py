"""Choose each factory bowl's playing defaults (puja, force, speed) from a time-domain sweep.

Usage: python tools/choose_playing.py [--bowls a,b,...] [--seconds 30] [--write]
                                      [--json docs/reports/playing_sweep.json]

For every bowl, the paper's two pujas (soft, rigid) and a suede-wrapped stick, forces 1-16 N and speeds
0.1-0.6 m/s: the bowl's playability map in the time domain (singingbowl.maps,
``--seconds`` a point, default 30 s, at 48 kHz, the live setting). A point
*sings (2,0)* when the map hears (2,0) at the end with the puja on the rim
(regime sings, settling or irregular; contact fraction 1). The default is
chosen among the points all four of whose grid neighbours (one step in force or
speed, same puja) also sing (2,0), so that the default sits inside the region,
not on its edge or the grid's (where no point has that, the largest share of
singing neighbours wins); then a press of 8 N at most that speaks (comes within
6 dB of its steady level) within 2.5 s; then a song in tune from the time it speaks (every second's
pitch heard, :func:`singingbowl.analysis.held_pitch`, within ``GLIDE_CENTS`` of its steady pitch: the
largest bowls' song at a paper puja starts up to 20 cents sharp and settles in seconds, while the pattern
still grows; measured only where the criteria before it leave a choice); then a steady song (the map's regime
"sings", not a wobbling "irregular" or "settling" one); then one of the paper's
pujas (the suede-wrapped stick only where they give no steady song); then the
loudest (the speed sets the level); then the lightest press and the quickest to
speak.
The margin (how many neighbours sing) is written with it, and the pitch heard
of the bowl there (``sung_hz``, the power-weighted mean frequency of its (2,0)
band over the last 10 s at the default listeners) and of a strike (``strike_hz``,
rigid puja, 1 m/s): the MIDI map tunes notes by them. A transposed bowl does not
sing exactly its pitch times the transposition (the puja's speed does not scale,
nor its loading), so the rub is measured again at the transpositions the default
MIDI map plays each bowl at (``rub_shift_semitones``, ``rub_cents``): the map
corrects its rubbed notes by them.

``--check-map`` checks the presets' defaults on their playability maps
(singingbowl.maps, the time domain at the default and its 8 neighbours, and the
linear margin) and writes docs/reports/playing_margins.md.

``--write`` replaces the ``[play]`` table of each bowl file in presets/bowls
(tools/make_bank.py keeps it when it rewrites the bank).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

import singingbowl as sb  # noqa: E402
from singingbowl.analysis import pair_bands  # noqa: E402
from singingbowl.analysis import heard_pitch as _heard  # noqa: E402

FORCES = (1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 16.0)
SPEEDS = (0.1, 0.15, 0.25, 0.4, 0.6)
PAPER_PUJAS = ("soft", "rigid")
PUJAS = PAPER_PUJAS + ("suede-wrapped",)  # and the rubbing stick large bowls are played with
FS = 48000.0
COMFORTABLE_N = 8.0  # a press a player keeps up for a minute
QUICK_S = 2.5  # speaks (within 6 dB of steady) this soon: issue 8 asks 3 s of a MIDI note; a margin
GLIDE_CENTS = 1.5  # in tune from the time it speaks: issue 17 asks 3 cents of a held note; half for transpositions
GLIDE_SECONDS = 20.0


def map_rows(name, puja, seconds, workers):
    """The bowl rubbed outside over FORCES x SPEEDS with ``puja``: its playability map in the time
    domain (singingbowl.maps, at the live rate), one dict a grid point."""
    from singingbowl.maps import playability_map
    from singingbowl.regimes import REGIMES

    m = playability_map(name, puja, "external", FORCES, SPEEDS, workers=workers, time_domain=True, seconds=seconds,
                        sample_rate=FS)
    td = m.time_domain
    rows = []
    for i, f in enumerate(FORCES):
        for j, v in enumerate(SPEEDS):
            speak = float(td.speak_s[i, j])
            rows.append({"bowl": name, "puja": puja, "force_n": f, "speed_m_per_s": v,
                         "regime": REGIMES[td.regime[i, j]], "order_end": int(td.order[i, j]),
                         "frequency_end_hz": float(td.frequency_hz[i, j]), "steady_db": float(td.level_db[i, j]),
                         "speak_s": speak if np.isfinite(speak) else float("inf"),
                         "contact_fraction": float(td.contact_fraction[i, j]),
                         "steadiness": float(td.steadiness[i, j]), "unstable": bool(td.unstable[i, j]),
                         "linear_growth_per_s": float(m.growth_rate[i, j])})
    return rows


def heard_pitch(bowl, listener, t0=0.0):
    """The pitch heard of the (2,0) band of a run's listener signals after t0 s, Hz."""
    lo, hi = pair_bands(bowl)
    return _heard(listener[:, int(t0 * FS):], FS, lo[0], hi[0])


def measure_pitches(name, puja, force, speed, seconds=30.0):
    """``(sung_hz, strike_hz)`` of a bowl at the default listeners and contact angle: the pitch
    heard of a rub (last 10 s of ``seconds``) and of a strike (rigid puja, 1 m/s, 8 s)."""
    bowl = sb.load_bowl(name)
    rub = sb.simulate(bowl, puja, force=force, speed=speed, duration=seconds, sample_rate=FS, diagnostics=False)
    strike = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=8.0, sample_rate=FS,
                         diagnostics=False)
    return heard_pitch(bowl, rub.listener, seconds - 10), heard_pitch(bowl, strike.listener)


def onset_glide(name, puja, force, speed, seconds=GLIDE_SECONDS):
    """How far (cents) a rub's pitch heard strays from its steady pitch (the mean of the last 5 s)
    in any second from the time it speaks (singingbowl.analysis.held_pitch: windows of whole beats,
    the (2,0) band, the default listeners) to ``seconds``."""
    from singingbowl.analysis import held_pitch

    bowl = sb.load_bowl(name)
    run = sb.simulate(bowl, puja, force=force, speed=speed, duration=seconds, sample_rate=FS, diagnostics=False)
    lo, hi = pair_bands(bowl)
    h = held_pitch(run.listener, FS, lo[0], hi[0])
    cents = 1200 * np.log2(h["beats_hz"] / np.mean(h["beats_hz"][-5:]))
    held = cents[h["speaks"]:]
    return float(np.nanmax(np.abs(held))) if np.isfinite(held).any() else float("inf")


def rub_cents(name, shift):
    """How far (cents) the bowl, transposed by ``shift`` semitones and rubbed with its
    playing defaults, sings from its untransposed pitch heard times 2^(shift/12)."""
    from singingbowl.synth.control import transposed

    bowl = sb.load_bowl(name)
    moved = transposed(name, shift)
    r = sb.simulate(moved, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=15.0,
                    sample_rate=FS, diagnostics=False)
    return float(1200 * np.log2(heard_pitch(moved, r.listener, 7.0) / (bowl.play_sung_hz * 2 ** (shift / 12))))


def rub_tuning_table(name, workers):
    """``(shifts, cents)``: rub_cents at the shifts the default MIDI map plays this bowl at
    (and at -4, 0, +4 semitones): the MIDI map corrects its rubbed notes by it."""
    from singingbowl.synth.midi import MidiBank

    mapper = MidiBank()
    shifts = {-4.0, 0.0, 4.0}
    for note in range(0, 128):  # the nominal shifts (before any correction) this bowl plays notes at
        nearest = min(mapper.bank, key=lambda b: abs(note - b.rub_note))
        if nearest.name == name and abs(note - nearest.rub_note) <= mapper.map.max_shift_semitones:
            shifts.add(round(note - nearest.rub_note, 3) + 0.0)  # + 0.0: no -0.0 beside 0.0
    shifts = sorted(shifts)
    with ProcessPoolExecutor(workers) as pool:
        cents = list(pool.map(rub_cents, [name] * len(shifts), shifts))
    return shifts, cents


def sings_fundamental(row) -> bool:
    """(2,0) is heard at the end of the run, the puja on the rim, steady or settling or wobbling
    (singingbowl.regimes: not silent, no chatter), the voice stable."""
    return (row["regime"] in ("sings", "settling", "irregular") and row["order_end"] == 2
            and row["contact_fraction"] > 0.999 and not row["unstable"])


def choose(rows, glide=None, workers=1):
    """The chosen point of one bowl's rows and its margin ``(good neighbours, neighbours)``.

    ``glide(row)`` (default :func:`onset_glide`) is measured only for the rows that the criteria
    before it rank first (written into each row as ``glide_cents``)."""
    good = {(r["puja"], r["force_n"], r["speed_m_per_s"]): r for r in rows if sings_fundamental(r)}
    ranked = []
    for (puja, f, v), row in good.items():
        i, j = FORCES.index(f), SPEEDS.index(v)
        near = [(puja, FORCES[a], SPEEDS[b]) for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
                if 0 <= a < len(FORCES) and 0 <= b < len(SPEEDS)]
        margin = sum(k in good for k in near), len(near)
        # inside the region first (every neighbour on the grid, each singing (2,0)); then a
        # comfortable press (8 N at most) that speaks within 2.5 s; then in tune from the time it
        # speaks; then a steady song (no wobble: the map's regime "sings"); then one of the paper's
        # pujas (the suede-wrapped stick where they give no steady song or no song in tune); then
        # the loudest (the speed sets the level), the lightest press, the quickest to speak
        first = (margin[0] == 4, margin[0] / margin[1], f <= COMFORTABLE_N, row["speak_s"] <= QUICK_S)
        rest = (row["regime"] == "sings", puja in PAPER_PUJAS, round(row["steady_db"]), -f, -row["speak_s"])
        ranked.append((first, rest, row, margin))
    if not ranked:
        return None
    top = max(r[0] for r in ranked)
    tier = [r for r in ranked if r[0] == top]
    if glide is None:
        with ProcessPoolExecutor(workers) as pool:
            cents = list(pool.map(onset_glide, *zip(*[(r[2]["bowl"], r[2]["puja"], r[2]["force_n"],
                                                        r[2]["speed_m_per_s"]) for r in tier])))
    else:
        cents = [glide(r[2]) for r in tier]
    for r, c in zip(tier, cents):
        r[2]["glide_cents"] = c
    first, rest, row, margin = max(tier, key=lambda r: (r[0], r[2]["glide_cents"] <= GLIDE_CENTS) + r[1])
    return row, margin


def _toml_numbers(values, digits=6):
    return "[" + ", ".join(f"{v:.{digits}g}" for v in values) + "]"


def play_table(row, margin, n_good, n_points, sung_hz, strike_hz, tuning=None):
    chosen = (f"tools/choose_playing.py: (2,0) sings at {n_good} of {n_points} grid points; here "
              f"{margin[0]} of {margin[1]} neighbours sing it too; speaks in {row['speak_s']:.1f} s"
              + (f", in tune from then within {row['glide_cents']:.1f} cents" if "glide_cents" in row else "")
              + "; "
              f"steady {row['steady_db']:.0f} dB re 1 m/s")
    return (f'[play]\npuja = "{row["puja"]}"\nforce_n = {row["force_n"]:g}\n'
            f'speed_m_per_s = {row["speed_m_per_s"]:g}\nsung_hz = {sung_hz:.7g}\nstrike_hz = {strike_hz:.7g}\n'
            + (f"rub_shift_semitones = {_toml_numbers(tuning[0])}\nrub_cents = {_toml_numbers(tuning[1], 3)}\n"
               if tuning else "")
            + f'chosen = "{chosen}"\n')


def write_play(path, table):
    """Replace the bowl file's [play] table (its last) with ``table``."""
    text = open(path).read()
    at = text.find("\n[play]\n")
    text = (text if at < 0 else text[:at]).rstrip("\n") + "\n\n" + table
    with open(path, "w") as fh:
        fh.write(text)


def check_on_the_map(names, seconds, workers, path):
    """Where each bowl's playing default sits on its playability map: the time-domain regime at the
    default and at its 8 neighbours (force and speed times 1/1.5, 1, 1.5), and the linear growth
    rate there; written as a Markdown table to ``path``."""
    from singingbowl.maps import playability_map
    from singingbowl.regimes import REGIMES

    lines = ["# The factory bowls' playing defaults on their playability maps", "",
             f"`python tools/choose_playing.py --check-map` ({seconds:g} s a point). *Neighbours*: the 8 points "
             "at force and speed times 1/1.5, 1 and 1.5 around the default; *(2,0)*: the time domain sings (2,0) "
             "with the puja on the rim (steady, settling or irregular); *steadiness*: the CV of the vibration's "
             "energy over the last 2 s at the default (< 0.05 steady; 0.25 is a wobble of about 1 dB). "
             "*Linear margin*: the linear check's growth rate of "
             "(2,0) at the default, 1/s (the margin of the agreement study is 0.05 1/s).", "",
             "| bowl | puja | force (N) | speed (m/s) | at the default | neighbours singing (2,0) | "
             "steadiness | level (dB) | speaks (s) | linear margin (1/s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    inside = 0
    for name in names:
        bowl = sb.load_bowl(name)
        f0, v0 = bowl.play_force_n, bowl.play_speed_m_per_s
        m = playability_map(bowl, bowl.play_puja, "external", [f0 / 1.5, f0, f0 * 1.5], [v0 / 1.5, v0, v0 * 1.5],
                            workers=workers, time_domain=True, seconds=seconds)
        td = m.time_domain
        sing = np.isin(td.regime, [REGIMES.index(r) for r in ("sings", "settling", "irregular")]) & (td.order == 2)
        good = int(sing.sum()) - int(sing[1, 1])
        inside += bool(sing.all())
        lines.append(f"| {name} | {bowl.play_puja} | {f0:g} | {v0:g} | {REGIMES[td.regime[1, 1]]} "
                     f"({td.order[1, 1]},0) | {good}/8 | {td.steadiness[1, 1]:.3f} | {td.level_db[1, 1]:.1f} | {td.speak_s[1, 1]:.1f} | "
                     f"{m.growth_rate[1, 1]:+.2f} |")
        print(lines[-1], flush=True)
    lines += ["", f"{inside} of {len(names)} defaults sing (2,0) with all 8 neighbours."]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def remeasure_pitches(names, workers, write):
    """The pitches heard of each bowl's playing default, measured again at the default listeners
    (after a change of listeners), its [play] table otherwise kept."""
    import tomllib

    for name in names:
        path = os.path.join(ROOT, "presets", "bowls", f"{name}.toml")
        with open(path, "rb") as fh:
            play = tomllib.load(fh)["play"]
        sung_hz, strike_hz = measure_pitches(name, play["puja"], play["force_n"], play["speed_m_per_s"])
        print(f"{name:18s} sung {play.get('sung_hz', float('nan')):.3f} -> {sung_hz:.3f} Hz, struck "
              f"{play.get('strike_hz', float('nan')):.3f} -> {strike_hz:.3f} Hz", flush=True)
        if not write:
            continue
        row = {"puja": play["puja"], "force_n": play["force_n"], "speed_m_per_s": play["speed_m_per_s"]}
        kept = f'chosen = "{play.get("chosen", "")}"\n'

        def table(tuning=None):
            text = play_table({**row, "speak_s": 0.0, "steady_db": 0.0}, (0, 0), 0, 0, sung_hz, strike_hz, tuning)
            return text[:text.index("chosen = ")] + kept

        write_play(path, table())
        tuning = rub_tuning_table(name, workers)  # needs the pitches just written
        write_play(path, table(tuning))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check-map", metavar="FILE.md", nargs="?",
                        const=os.path.join(ROOT, "docs", "reports", "playing_margins.md"),
                        help="only check the presets' defaults on their maps and write this table "
                             "(default docs/reports/playing_margins.md)")
    parser.add_argument("--bowls", help="comma-separated bowl names (default: the factory bank)")
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--write", action="store_true", help="write the [play] tables into presets/bowls")
    parser.add_argument("--json", help="save every grid point here")
    parser.add_argument("--from-json", help="choose from a sweep saved with --json instead of running one")
    parser.add_argument("--pitches", action="store_true",
                        help="keep each bowl's playing default and measure again only the pitches heard (sung_hz, "
                             "strike_hz, rub_cents) at the default listeners; with --write, rewrite them")
    args = parser.parse_args(argv)
    names = args.bowls.split(",") if args.bowls else sb.presets.available("bowls")
    if args.check_map:
        check_on_the_map(names, args.seconds, args.workers, args.check_map)
        return
    if args.pitches:
        remeasure_pitches(names, args.workers, args.write)
        return
    if args.from_json:
        with open(args.from_json) as fh:
            rows = [r for r in json.load(fh) if r["bowl"] in names]
    else:
        rows = [row for n, p in itertools.product(names, PUJAS) for row in map_rows(n, p, args.seconds, args.workers)]
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    for name in names:
        mine = [r for r in rows if r["bowl"] == name]
        picked = choose(mine, workers=args.workers)
        n_good = sum(sings_fundamental(r) for r in mine)
        if picked is None:
            print(f"{name:18s} (2,0) sings nowhere on the grid: [play] left as it is")
            continue
        row, margin = picked
        sung_hz, strike_hz = measure_pitches(name, row["puja"], row["force_n"], row["speed_m_per_s"])
        print(f"{name:18s} {row['puja']:5s} {row['force_n']:3g} N {row['speed_m_per_s']:4g} m/s  speaks "
              f"{row['speak_s']:4.1f} s  glide {row.get('glide_cents', float('nan')):4.1f} cents  {row['steady_db']:5.1f} dB  margin {margin[0]}/{margin[1]}  "
              f"(2,0) at {n_good}/{len(mine)} points; sung {sung_hz:.2f} Hz, struck {strike_hz:.2f} Hz")
        if args.write:
            path = os.path.join(ROOT, "presets", "bowls", f"{name}.toml")
            write_play(path, play_table(row, margin, n_good, len(mine), sung_hz, strike_hz))
            tuning = rub_tuning_table(name, args.workers)  # needs the [play] table just written
            write_play(path, play_table(row, margin, n_good, len(mine), sung_hz, strike_hz, tuning))
            print(f"{'':18s} rubbed off its scaled pitch by {', '.join(f'{c:+.1f}' for c in tuning[1])} cents at "
                  f"{', '.join(f'{x:+.2f}' for x in tuning[0])} semitones")


if __name__ == "__main__":
    main()

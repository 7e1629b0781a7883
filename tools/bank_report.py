"""How every factory bowl sounds and plays: docs/reports/bank.md from renders.

Usage: python tools/bank_report.py [--out docs/reports/bank.md] [--bowls a,b] [--notes 31:78] [--workers N]

For every factory bowl:

- a **strike** (rigid puja, 1 m/s, the default contact angle, the default
  stereo listeners): the level of each (n,0) partial up to n = 8 in each
  channel, against its level at its best azimuth (36 listeners round the bowl),
  and the beat rate of each split pair in each channel against |f_A - f_B|;
- a **rub** with the bowl's own playing defaults (its ``[play]`` table) for
  30 s: the mode it sings after 30 s and at what frequency, the time to reach
  within 6 dB of its steady level, and the peak level at the default gain.

For every note of the default MIDI map, struck (velocity 127) and rubbed
(velocity 40) through the instrument: the tuning error in cents of the pitch
heard (the power-weighted mean frequency of the (2,0) band, both channels: for a
strike the beating pair, for a rub the pattern turning with the puja, heard as
sidebands about the frequency it sings at) against the equal-tempered pitch, the time a rub takes
to reach within 6 dB of its steady level, and the peak level.

Every figure of issue 8 that is not met is marked, with the reason where it is
known.
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

import singingbowl as sb  # noqa: E402
from singingbowl.analysis import (band_power, beat_frequency, dominant_frequency, pair_bands,  # noqa: E402
                                  rms_envelope)
from singingbowl.analysis import heard_pitch as _heard  # noqa: E402
from singingbowl.params import BY_ID  # noqa: E402

FS = 48000.0
STRIKE_S = 8.0
RUB_S = 30.0
NOTE_RUB_S = 15.0
NOTE_STRIKE_S = 6.0
AZIMUTHS = tuple(float(a) for a in np.arange(0.0, 180.0, 5.0))  # the pattern repeats after 180 deg for even n...
DEFAULT_LISTENERS = (BY_ID["listener_left"].default, BY_ID["listener_right"].default)


def db(x):
    return 10 * np.log10(max(float(x), 1e-300))


def time_to_speak(x, steady_from_s):
    """First time the RMS envelope is within 6 dB of its steady level (the mean after steady_from_s), s."""
    t, env = rms_envelope(x, FS, 0.05)
    steady = env[t >= steady_from_s].mean()
    return float(t[np.argmax(env >= steady / 2)]), 20 * np.log10(steady + 1e-30)


def heard_pitch(channels, band, t0):
    """The pitch heard in a band after t0 s, Hz (tools/choose_playing.py measures the presets' the same way)."""
    return _heard(channels[:, int(t0 * FS):], FS, *band)


def sung(bowl, x, t0):
    """(order, frequency Hz) of the dominant frequency of x after t0."""
    f = dominant_frequency(x[int(t0 * FS):], FS)
    centres = 0.5 * (bowl.frequency_a_hz + bowl.frequency_b_hz)
    return int(bowl.orders[int(np.argmin(np.abs(np.log(f / centres))))]), f


def bowl_rows(name):
    bowl = sb.load_bowl(name)
    listeners = DEFAULT_LISTENERS + AZIMUTHS
    r = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=STRIKE_S, listener=listeners,
                    diagnostics=False)
    lo, hi = pair_bands(bowl)
    partials = []
    for i, n in enumerate(bowl.orders):
        if n > 8 or max(bowl.frequency_a_hz[i], bowl.frequency_b_hz[i]) > 0.45 * FS:
            continue
        tau = 1.0 / (2 * np.pi * bowl.frequency_a_hz[i] * max(bowl.damping_a[i], 1e-9))
        window = int(min(STRIKE_S, max(0.5, 4 * tau)) * FS)  # 35 dB of decay: above the numerical floor
        levels = [db(band_power(r.listener[c][:window], FS, lo[i], hi[i])) for c in range(len(listeners))]
        beats = [beat_frequency(r.listener[c][2400:window], FS, bowl.frequency_a_hz[i], f_max=40.0,
                                band=(lo[i], hi[i])) for c in range(2)]
        partials.append({"n": int(n), "fa": float(bowl.frequency_a_hz[i]), "fb": float(bowl.frequency_b_hz[i]),
                         "left_db": levels[0], "right_db": levels[1], "best_db": max(levels[2:]),
                         "beat_left": beats[0], "beat_right": beats[1]})
    corr = float(np.corrcoef(r.listener[0], r.listener[1])[0, 1])
    strike_peak = 20 * np.log10(np.abs(r.listener[:2]).max())
    rub = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=RUB_S,
                      diagnostics=False)
    order, _ = sung(bowl, rub.listener[0], RUB_S - 10)
    lo, hi = pair_bands(bowl)
    f_sung = heard_pitch(rub.listener, (lo[0], hi[0]), RUB_S - 10)
    speak, steady_db = time_to_speak(rub.listener[0], RUB_S - 5)
    return {"name": name, "bowl": bowl, "partials": partials, "channel_correlation": corr,
            "strike_peak_db": strike_peak, "sung_order": order, "sung_hz": f_sung, "speak_s": speak,
            "steady_db": steady_db, "rub_peak_db": 20 * np.log10(np.abs(rub.listener).max())}


def note_row(args):
    note, strike = args

    from singingbowl.synth.midi import MidiMapper
    from singingbowl.synth.processor import Processor

    proc = Processor(voices=1)
    proc.prepare(FS, 4800)
    mapper = MidiMapper(proc)
    velocity = 127 if strike else 40
    preset = mapper.bank.note_preset[0 if strike else 1, note]
    if preset < 0:
        return {"note": note, "strike": strike, "played": False}
    seconds = NOTE_STRIKE_S if strike else NOTE_RUB_S
    audio = proc.render_messages([(0, mapper.feed, (0x90, note, velocity))], int(seconds * FS))
    target = mapper.map.tuning_a4_hz * 2 ** ((note - 69) / 12)
    x = audio[0].astype(np.float64)
    row = {"note": note, "strike": strike, "played": True, "target_hz": target,
           "bowl": mapper.preset(preset)[0],
           "peak_db": 20 * np.log10(np.abs(audio).max() + 1e-30)}
    band = (target * 2 ** (-3 / 12), target * 2 ** (3 / 12))
    heard = heard_pitch(audio.astype(np.float64), band, 0.0 if strike else seconds - 7)
    row.update(heard_hz=heard, cents=1200 * np.log2(heard / target))
    if not strike:
        row["speak_s"], _ = time_to_speak(x, seconds - 3)
    return row


def mark(ok):
    return "" if ok else " **(not met)**"


def write_report(path, bowls, notes):
    lines = ["# The factory bank: how each bowl sounds and plays", "",
             "Written by `python tools/bank_report.py` from renders at 48 kHz (the live setting). Strikes: rigid "
             f"puja at 1 m/s, contact angle {BY_ID['contact_angle'].default:g} deg, stereo listeners at "
             f"{DEFAULT_LISTENERS[0]:g} and {DEFAULT_LISTENERS[1]:g} deg; levels are band powers of the "
             "listener signal (dB re 1 m/s). Rubs: each bowl's playing defaults (its preset's `[play]` table).", ""]
    lines += ["## Strikes: partials per channel and beating", "",
              "Each (n,0) partial must be within 20 dB of its level at its best azimuth in both channels, and a "
              "split pair beats at |f_A - f_B|.", "",
              "| bowl | n | f_A, f_B (Hz) | left dB | right dB | best dB | beat L / R (Hz) | abs(f_A - f_B) |",
              "|---|---|---|---|---|---|---|---|"]
    for b in bowls:
        for p in b["partials"]:
            worst = min(p["left_db"], p["right_db"]) - p["best_db"]
            split = abs(p["fb"] - p["fa"])
            beat_ok = split < 0.3 or all(abs(x - split) < max(0.05 * split, 0.15) for x in (p["beat_left"],
                                                                                           p["beat_right"]))
            lines.append(f"| {b['name']} | {p['n']} | {p['fa']:.1f}, {p['fb']:.1f} | {p['left_db']:.1f} | "
                         f"{p['right_db']:.1f} | {p['best_db']:.1f}{mark(worst >= -20)} | "
                         f"{p['beat_left']:.2f} / {p['beat_right']:.2f}{mark(beat_ok)} | {split:.2f} |")
    lines += ["", "Channel correlation of each strike (1 would be mono):", "",
              "| bowl | correlation L/R | strike peak (dBFS at 0 dB) |", "|---|---|---|"]
    for b in bowls:
        lines.append(f"| {b['name']} | {b['channel_correlation']:.3f}{mark(b['channel_correlation'] < 0.999)} | "
                     f"{b['strike_peak_db']:.1f} |")
    lines += ["", "## Rubs with each bowl's playing defaults (30 s)", "",
              "Peaks are at the render's default gain (0 dB: full scale per m/s); the playing presets, the examples "
              "and the MIDI map are held to -1 dBFS (tests/test_sound.py), a plain render of a bowl is not.", "",
              "| bowl | puja | force N | speed m/s | sings after 30 s | at Hz | (2,0) pair Hz | within 6 dB of "
              "steady at (s) | steady dB | peak dBFS |", "|---|---|---|---|---|---|---|---|---|---|"]
    for b in bowls:
        bw = b["bowl"]
        lines.append(f"| {b['name']} | {bw.play_puja} | {bw.play_force_n:g} | {bw.play_speed_m_per_s:g} | "
                     f"({b['sung_order']},0){mark(b['sung_order'] == 2)} | {b['sung_hz']:.2f} | "
                     f"{bw.frequency_a_hz[0]:.1f}/{bw.frequency_b_hz[0]:.1f} | {b['speak_s']:.1f} | "
                     f"{b['steady_db']:.1f} | {b['rub_peak_db']:.1f} |")
    played = [n for n in notes if n["played"]]
    lines += ["", "## The MIDI map: tuning, speaking and headroom per note", "",
              "Struck notes at velocity 127, rubbed at velocity 40 (a light strike starts the rub); the instrument's "
              "default gain (-12 dB). Tuning must be within 3 cents; a rub must reach within 6 dB of its steady "
              "level within 3 s; peaks must stay at or below -1 dBFS. Pitch heard: the power-weighted mean frequency "
              "within +-3 semitones of the target, of the whole strike and of a rub's last 7 s taken as one window "
              "(a rub's pitch while it is held, window by window from the time it speaks, is in "
              "[held_tuning.md](held_tuning.md)).", "",
              "| note | bowl | target Hz | strike heard Hz | cents | peak dBFS | rub sings Hz | cents | speaks (s) "
              "| peak dBFS |", "|---|---|---|---|---|---|---|---|---|---|"]
    by_note = {}
    for n in played:
        by_note.setdefault(n["note"], {})["strike" if n["strike"] else "rub"] = n
    for note in sorted(by_note):
        s, r = by_note[note].get("strike"), by_note[note].get("rub")
        cells = [str(note), (s or r)["bowl"], f"{(s or r)['target_hz']:.2f}"]
        cells += ([f"{s['heard_hz']:.2f}", f"{s['cents']:+.1f}{mark(abs(s['cents']) <= 3)}",
                   f"{s['peak_db']:.1f}{mark(s['peak_db'] <= -1)}"] if s else ["", "", ""])
        cells += ([f"{r['heard_hz']:.2f}", f"{r['cents']:+.1f}{mark(abs(r['cents']) <= 3)}",
                   f"{r['speak_s']:.1f}{mark(r['speak_s'] <= 3)}", f"{r['peak_db']:.1f}{mark(r['peak_db'] <= -1)}"]
                  if r else ["", "", "", ""])
        lines.append("| " + " | ".join(cells) + " |")
    strikes = [n for n in played if n["strike"]]
    rubs = [n for n in played if not n["strike"]]
    lines += ["", "Summary:", ""]
    if strikes:
        c = np.array([n["cents"] for n in strikes])
        lines.append(f"- struck: {len(strikes)} notes, tuning error mean {c.mean():+.2f}, largest {np.abs(c).max():.2f}"
                     f" cents; {int((np.abs(c) > 3).sum())} beyond 3 cents; loudest peak "
                     f"{max(n['peak_db'] for n in strikes):.1f} dBFS")
    if rubs:
        c = np.array([n["cents"] for n in rubs])
        lines.append(f"- rubbed: {len(rubs)} notes, tuning error mean {c.mean():+.2f}, largest {np.abs(c).max():.2f}"
                     f" cents; {int((np.abs(c) > 3).sum())} beyond 3 cents; slowest to speak "
                     f"{max(n['speak_s'] for n in rubs):.1f} s; loudest peak {max(n['peak_db'] for n in rubs):.1f} dBFS")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


STEREO_AZIMUTHS = tuple(float(a) for a in np.arange(0.0, 180.0, 5.0))  # where each partial's best level is sought


def stereo_rows(name):
    """For the default strike and rub of a bowl, heard by the default microphone pair: per partial
    (n,0), n = 2..8 below Nyquist, the mono sum's level re the channels' mean power, each channel's
    level re the partial's best azimuth, and the channels' correlation."""
    bowl = sb.load_bowl(name)
    pair = sb.Listener().azimuths_deg
    rows = []
    for what in ("strike", "rub"):
        if what == "strike":
            r = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=4.0,
                            listener=pair + STEREO_AZIMUTHS, diagnostics=False)
            x = r.listener
        else:
            r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s,
                            duration=10.0, listener=pair + STEREO_AZIMUTHS, diagnostics=False)
            x = r.listener[:, int(5 * FS):]
        lo, hi = pair_bands(bowl)
        mono = 0.5 * (x[0] + x[1])
        partials = []
        for k, n in enumerate(bowl.orders):
            if n > 8 or max(bowl.frequency_a_hz[k], bowl.frequency_b_hz[k]) > 0.45 * FS:
                continue
            p = np.array([band_power(c, FS, lo[k], hi[k]) for c in x])
            if p[:2].max() <= 0:
                continue
            best = p[2:].max()
            partials.append((int(n), 10 * np.log10(band_power(mono, FS, lo[k], hi[k]) / (0.5 * (p[0] + p[1]))),
                             10 * np.log10(p[0] / best), 10 * np.log10(p[1] / best),
                             float(np.corrcoef(_band(x[0], lo[k], hi[k]), _band(x[1], lo[k], hi[k]))[0, 1])))
        rows.append({"bowl": name, "what": what, "corr": float(np.corrcoef(x[0], x[1])[0, 1]), "partials": partials})
    return rows


def _band(x, lo, hi):
    spec = np.fft.rfft(x)
    f = np.fft.rfftfreq(len(x), 1 / FS)
    return np.fft.irfft(np.where((f > lo) & (f < hi), spec, 0), len(x))


def write_stereo(path, rows):
    pair = sb.Listener()
    mic = pair.mic
    lines = ["# The default stereo: every partial survives the mono sum", "",
             f"`python tools/bank_report.py --stereo`: each factory bowl struck (rigid puja, 1 m/s at 9 deg, 4 s) and "
             "rubbed with its playing defaults (5-10 s), heard by the default microphone pair: "
             f"{mic.kind.upper()} ({100 * mic.spacing:.0f} cm) {mic.distance_m:g} m from the bowl's axis, "
             f"{mic.height_m:g} m above the rim, at {mic.azimuth_deg:g} deg (the capsules hear the bowl from "
             f"{pair.azimuths_deg[0]:.2f} and {pair.azimuths_deg[1]:.2f} deg; `docs/physics.md`, section 8).", "",
             "Per partial (n,0): **mono**, the level of (L+R)/2 re the channels' mean power (target: within 3 dB); "
             "**L, R**, each channel re the partial's level at its best azimuth round the rim, 5 deg steps "
             "(target: within 20 dB: no partial lost); **corr**, the two channels' correlation in the partial's band. "
             "**Channels**: the correlation of the whole signals (target: below 0.99, not identical).", "",
             "| bowl | played | channels corr | worst mono (dB) | worst L/R re best (dB) | per partial: n mono/L/R/corr |",
             "|---|---|---|---|---|---|"]
    worst = [0.0, 0.0, -1.0]
    for r in rows:
        ps = r["partials"]
        w_mono = min(p[1] for p in ps)
        w_best = min(min(p[2], p[3]) for p in ps)
        worst = [min(worst[0], w_mono), min(worst[1], w_best), max(worst[2], r["corr"])]
        cells = "; ".join(f"{n}: {m:+.1f}/{a:.0f}/{b:.0f}/{c:.2f}" for n, m, a, b, c in ps)
        lines.append(f"| {r['bowl']} | {r['what']} | {r['corr']:.3f} | {w_mono:+.1f} | {w_best:.1f} | {cells} |")
    lines += ["", f"Over the bank: worst mono {worst[0]:+.1f} dB, worst channel re best azimuth {worst[1]:.1f} dB, "
              f"highest channel correlation {worst[2]:.3f}."]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return worst


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "reports", "bank.md"))
    parser.add_argument("--stereo", nargs="?", const=os.path.join(ROOT, "docs", "sound", "stereo.md"),
                        metavar="FILE.md", help="only the stereo table: mono sum and correlation per partial "
                                                "(default docs/sound/stereo.md)")
    parser.add_argument("--bowls", help="comma-separated bowl names (default: the factory bank)")
    parser.add_argument("--notes", default="31:78", help="MIDI notes FIRST:LAST (default 31:78)")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args(argv)
    names = args.bowls.split(",") if args.bowls else sb.presets.available("bowls")
    if args.stereo:
        with ProcessPoolExecutor(args.workers) as pool:
            rows = [row for rows in pool.map(stereo_rows, names) for row in rows]
        worst = write_stereo(args.stereo, rows)
        print(f"wrote {args.stereo}: worst mono {worst[0]:+.1f} dB, worst re best {worst[1]:.1f} dB, "
              f"correlation at most {worst[2]:.3f}")
        return
    first, last = (int(v) for v in args.notes.split(":"))
    with ProcessPoolExecutor(args.workers) as pool:
        bowls = list(pool.map(bowl_rows, names))
        notes = list(pool.map(note_row, [(n, s) for n in range(first, last + 1) for s in (True, False)]))
    for b in bowls:  # the Bowl objects do not pickle back cheaply: reload
        b["bowl"] = sb.load_bowl(b["name"])
    write_report(args.out, bowls, notes)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

"""Make a bowl preset from a recording of your own bowl struck once.

Usage:
    python tools/fit_bowl.py RECORDING.wav --diameter 0.18 --mass 0.93 -o my_bowl.toml
    python tools/fit_bowl.py --selftest [--out docs/reports/fit_bowl.md]

Strike the bowl once (a soft mallet, away from the microphone's axis so that
both members of each pair sound), record at least 5 s of the ring in a quiet
room, and give the bowl's rim diameter (m) and mass (kg). The tool identifies
the (n,0) pairs (``singingbowl.identify``): frequencies of both members (a split
of a fraction of a hertz is resolved when the recording lasts several times
its inverse), damping ratios from the decays, and relative levels, written as
the preset's ``radiation_weight`` (the recording's pair levels over the model's
own strike: exact with ``--mic-angle``, the microphone's azimuth from the
strike point; averaged over azimuths without it); it writes a schema-2 preset with the thickness from the thin-shell law and modal masses
from the hemispherical shell. Orders below the noise are left out.

``--selftest`` renders a strike of a known preset, adds noise (40 dB below the
peak) and a room-like reverb tail (RT60 0.6 s, 30 % wet), fits it at several
recording lengths and writes how well the frequencies and damping come back.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np


import singingbowl as sb  # noqa: E402
from singingbowl.identify import identify_modes  # noqa: E402
from singingbowl.model import Bowl  # noqa: E402
from singingbowl.presets import bowl_to_toml  # noqa: E402
from singingbowl.radiation import radiation_weights  # noqa: E402
from singingbowl.scaling import thickness_from_frequency  # noqa: E402
from singingbowl.shell import hemispherical_mass_fraction  # noqa: E402


MIN_SECONDS = 3.0  # below this the damping of a pair is unreliable (docs/reports/fit_bowl.md: 1.5 s, errors of 100 %+)


def recording_problems(x, fs, skip_s=0.3):
    """What makes a recording unfit for the identification, as ``[(kind, message)]``: silence,
    clipping, mains hum, too short, or a sound that does not decay (a rub, not a strike)."""
    problems = []
    x = np.asarray(x, dtype=np.float64)
    peak = float(np.abs(x).max()) if x.size else 0.0
    seconds = len(x) / fs
    if peak < 1e-4:
        return [("silent", f"the recording is silent (peak {20 * np.log10(peak + 1e-12):.0f} dBFS)")]
    # clipping leaves flat tops: neighbouring samples exactly equal at the peak
    top = np.abs(x) >= 0.999 * peak
    flat = top[1:] & top[:-1] & (x[1:] == x[:-1])
    runs = np.sum(flat)
    if runs > max(3, 1e-5 * len(x)):
        problems.append(("clipped", f"it is clipped: {int(runs)} samples sit flat at the peak "
                                    f"({20 * np.log10(peak):.1f} dBFS); record lower"))
    if seconds - skip_s < MIN_SECONDS:
        problems.append(("short", f"it lasts {seconds:.1f} s; at least {MIN_SECONDS + skip_s:g} s are needed to "
                                  "resolve a pair and its damping (5 s or more is better)"))
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    f = np.fft.rfftfreq(len(x), 1 / fs)
    strongest = spec[f > 30].max()
    for mains in (50.0, 60.0):
        lines = [k * mains for k in (1, 2, 3)]
        hum = max(spec[np.abs(f - line) < 0.6].max() for line in lines)
        level = 10 * np.log10(hum / strongest)
        if level > -26:
            problems.append(("hum", f"mains hum at {mains:g} Hz or its harmonics, {level:.0f} dB re the strongest "
                                    "partial: it would be taken for a mode; record away from mains cables, or "
                                    "filter it out first"))
    start = int(skip_s * fs)
    if len(x) - start > int(1.0 * fs):
        # the decay of everything but the mains lines (hum does not decay and is reported above)
        full = np.fft.rfft(x)
        for mains in (50.0, 60.0):
            for k in range(1, 7):
                full[np.abs(f - k * mains) < 1.5] = 0.0
        y = np.fft.irfft(full, len(x))
        m = int(0.1 * fs)
        frames = y[start:start + (len(y) - start) // m * m].reshape(-1, m)
        env = np.sqrt(np.mean(frames**2, axis=1))
        decay_db = 20 * np.log10(env[-3:].mean() / env[:3].mean())
        # a strike is loudest at its start and then only decays (bowls ring long: 1 dB is enough);
        # a rub grows from the touch, a sustained sound does not decay
        if np.argmax(env) > max(3, len(env) // 5) or decay_db > -1.0:
            problems.append(("not_a_strike", f"the sound does not decay from its start ({decay_db:+.1f} dB, loudest "
                                             f"at {skip_s + 0.1 * np.argmax(env):.1f} s): a rub or a sustained "
                                             "sound, not one strike left to ring"))
    return problems


def preset_from_fits(fits, name, diameter, mass, recording, signal=None, fs=None, skip_s=0.3, mic_angle_deg=None):
    """The preset text of the identified pairs; with the recording (``signal``, ``fs``), the
    radiation weights that give the model's strike the recording's relative levels
    (``singingbowl.radiation``)."""
    orders = [f.order for f in fits]
    fa = np.array([f.frequency_a_hz for f in fits])
    fb = np.array([f.frequency_b_hz for f in fits])
    za = np.array([f.damping_a for f in fits])
    zb = np.array([f.damping_b for f in fits])
    masses = mass * hemispherical_mass_fraction(orders)
    levels = ", ".join(f"n={f.order}: {f.level_db:.1f} dB" for f in fits)
    split = ", ".join(str(f.order) for f in fits if not f.split_resolved) or "none"
    bowl = Bowl(name=name, radius_m=0.5 * diameter, orders=tuple(orders), frequency_a_hz=fa, frequency_b_hz=fb,
                damping_a=za, damping_b=zb, mass_a_kg=masses, mass_b_kg=masses, mass_kg=mass,
                thickness_m=thickness_from_frequency(0.5 * (fa[0] + fb[0]), 0.5 * diameter),
                description=f"{diameter * 1000:.0f} mm, {mass * 1000:.0f} g bowl identified from {recording}",
                source=f"Identified by tools/fit_bowl.py from {recording} (matrix pencil per order). Levels at the "
                       f"start of the fit: {levels}. Orders with one pole (split not resolved): {split}. Diameter "
                       "and mass: given. Thickness: thin-shell law. Modal masses: hemispherical shell.")
    if signal is not None:
        window = min(1.0, len(signal) / fs - skip_s)
        weights = radiation_weights(bowl, signal, fs, skip_s, window, mic_angle_deg)
        where = (f"the microphone {mic_angle_deg:g} deg from the strike" if mic_angle_deg is not None else
                 "the microphone's azimuth unknown: the model averaged over azimuths")
        bowl = Bowl(**{**vars(bowl), "radiation_weight": weights,
                       "source": bowl.source + f" Radiation weights: the recording's pair levels over the model's "
                                               f"strike, first {window:.1f} s after {skip_s:g} s ({where})."})
    return bowl_to_toml(bowl)


def degraded_strike(preset, seconds, rng, snr_db=40.0, wet=0.3, rt60=0.6, fs=48000.0):
    """A strike of ``preset``, one microphone, with noise and a reverb tail."""
    bowl = sb.load_bowl(preset)
    engine = sb.BowlEngine(bowl, sb.load_puja("rigid"), fs, listener=sb.Listener(azimuths_deg=(63.0,)))
    engine.contact_angle = 0.3  # not on a node of either family
    engine.launch(1.0)
    n = int(seconds * fs)
    x = engine.run(np.zeros(n), np.zeros(n))[0][0]
    t = np.arange(int(1.5 * rt60 * fs)) / fs
    ir = rng.standard_normal(len(t)) * np.exp(-6.9 * t / rt60)
    room = np.convolve(x, ir)[:n]
    y = x + wet * room * np.std(x) / np.std(room)
    return y + rng.standard_normal(n) * np.abs(x).max() * 10 ** (-snr_db / 20), bowl, fs


def selftest(out):
    rng = np.random.default_rng(7)
    lines = ["# fit_bowl: how well a recording gives back a bowl", "",
             "Made by `python tools/fit_bowl.py --selftest`: a strike of `inacio-bowl1` (rigid puja, 1 m/s, one "
             "listener), noise 40 dB below the peak, a room-like reverb tail (RT60 0.6 s, 30 % wet), fitted at "
             "several recording lengths. Errors against the preset; '-' means the order was not found above the "
             "noise. The pairs' splits: 1.0, 0.8, 3.8, 0.3, 9.6, 1.3, 13.1 Hz for n = 2..8.", "",
             "| length | orders found | max freq error A/B | max damping error | splits resolved |",
             "|---|---|---|---|---|"]
    for seconds in (1.5, 3.0, 6.0, 10.0):
        y, bowl, fs = degraded_strike("inacio-bowl1", seconds, rng)
        fits = identify_modes(y, fs, 7)
        ef, ez, resolved = [], [], []
        for f in fits:
            i = bowl.orders.index(f.order)
            ef += [abs(f.frequency_a_hz / bowl.frequency_a_hz[i] - 1), abs(f.frequency_b_hz / bowl.frequency_b_hz[i] - 1)]
            ez += [abs(f.damping_a / bowl.damping_a[i] - 1), abs(f.damping_b / bowl.damping_b[i] - 1)]
            if f.split_resolved:
                resolved.append(str(f.order))
        lines.append(f"| {seconds:g} s | {', '.join(str(f.order) for f in fits)} | {100 * max(ef):.3f} % | "
                     f"{100 * max(ez):.0f} % | {', '.join(resolved) or 'none'} |")
        print(lines[-1], flush=True)
    lines += ["", "A split of s Hz needs a recording of a few times 1/s. At 1.5 s the frequencies are still within "
              "0.05 %, but pairs are barely resolved and their beating leaks into the fitted decay: damping errors "
              "are large. From 3 s on, frequencies come back within 0.01 % and damping within about 25 % (3 s) to "
              "a few per cent (10 s). Longer recordings lose the weakest high orders under the noise (they have "
              "decayed), which the fit then leaves out rather than guess."]
    with open(out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("wrote", out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", nargs="?", help="WAV/FLAC of one strike")
    parser.add_argument("--diameter", type=float, help="rim diameter, m")
    parser.add_argument("--mass", type=float, help="mass of the bowl, kg")
    parser.add_argument("-o", "--output", help="preset file to write")
    parser.add_argument("--name", help="preset name (default: the output file's stem)")
    parser.add_argument("--orders", type=int, default=7, help="orders to look for (n = 2 .. orders+1)")
    parser.add_argument("--skip", type=float, default=0.3, help="seconds skipped after the strike")
    parser.add_argument("--mic-angle", type=float, default=None, metavar="DEG",
                        help="azimuth of the microphone from the strike point, degrees (sets the radiation weights "
                             "exactly; default: unknown, the model averaged over azimuths)")
    parser.add_argument("--force", action="store_true",
                        help="go on with a recording that looks clipped, hummy, short or not a strike (warns)")
    parser.add_argument("--selftest", action="store_true", help="fit synthetic recordings and report")
    parser.add_argument("--out", default=os.path.join("docs", "reports", "fit_bowl.md"), help="--selftest report")
    args = parser.parse_args(argv)
    if args.selftest:
        selftest(args.out)
        return 0
    if not (args.recording and args.diameter and args.mass and args.output):
        parser.error("give RECORDING, --diameter, --mass and -o (or --selftest)")
    if not (0.02 <= args.diameter <= 3.0 and 0.01 <= args.mass <= 200):
        parser.error("--diameter must be 0.02 to 3 m and --mass 0.01 to 200 kg")
    import soundfile as sf

    output = args.output if args.output.endswith(".toml") else args.output + ".toml"
    folder = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(folder):
        print(f"fit_bowl: error: -o {output}: the folder {folder} does not exist", file=sys.stderr)
        return 2
    try:
        x, fs = sf.read(args.recording, always_2d=True)
    except (RuntimeError, OSError, sf.LibsndfileError) as exc:
        print(f"fit_bowl: error: {args.recording}: cannot read: {exc}", file=sys.stderr)
        return 2
    mono = x.mean(axis=1)
    problems = recording_problems(mono, fs, args.skip)
    fatal = [p for p in problems if p[0] == "silent" or not args.force]
    for kind, message in problems:
        print(f"fit_bowl: {'error' if (kind, message) in fatal else 'warning'}: {args.recording}: {message}",
              file=sys.stderr)
    if fatal:
        if any(kind != "silent" for kind, _ in fatal):
            print("fit_bowl: give --force to fit it anyway", file=sys.stderr)
        return 2
    try:
        fits = identify_modes(mono, fs, args.orders, skip_s=args.skip)
    except (ValueError, IndexError) as exc:
        print(f"fit_bowl: error: {args.recording}: no (n,0) pair could be identified ({exc})", file=sys.stderr)
        return 2
    if not fits:
        print(f"fit_bowl: error: {args.recording}: no (n,0) pair stands above the noise", file=sys.stderr)
        return 2
    args.output = output
    name = args.name or os.path.splitext(os.path.basename(args.output))[0]
    text = preset_from_fits(fits, name, args.diameter, args.mass, os.path.basename(args.recording), mono, fs,
                            args.skip, args.mic_angle)
    with open(args.output, "w") as fh:
        fh.write(text)
    sb.load_bowl(args.output)  # what we wrote must load
    for f in fits:
        print(f"n={f.order}: {f.frequency_a_hz:9.3f} / {f.frequency_b_hz:9.3f} Hz, zeta {f.damping_a:.2e} / "
              f"{f.damping_b:.2e}, {f.level_db:6.1f} dB{'' if f.split_resolved else '  (one pole)'}")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

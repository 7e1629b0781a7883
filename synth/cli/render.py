"""``singingbowl render``: a bowl, a score or a MIDI file to a sound file, offline."""

from __future__ import annotations

import math
import sys

from singingbowl.params import BY_ID
from singingbowl.synth.offline.render import MAX_SECONDS

from .options import (
    DEFAULTS,
    MAX_DIAGNOSTICS_S,
    RENDER_BLOCK,
    ProgressBar,
    RenderError,
    _dbfs,
    _error,
    _listener,
    _midi_map,
    _param,
    _ranged,
    _room,
    _tail,
    _tuning_options,
    count,
)

GAIN = BY_ID["gain"]  # the instrument's gain (dB): render --gain-db with --score/--midi


def add_parser(sub) -> None:
    """The ``render`` command's options."""
    r = sub.add_parser("render", help="render a bowl to a WAV/FLAC file (offline, no audio device)",
                       description="Render a rubbed or struck bowl to a sound file.")
    r.add_argument("out", metavar="OUT.wav", help="output file (.wav or .flac)")
    r.add_argument("--preset", metavar="PLAYING", help="a playing preset (bowl, puja, side, force, speed, strike, "
                   "duration); the options below override it ('singingbowl presets list --kind playing')")
    r.add_argument("--bowl", default=None, help="bowl preset name or .toml file (default inacio-bowl2)")
    r.add_argument("--puja", default=None, help="puja preset name or .toml file (default soft)")
    r.add_argument("--side", choices=["external", "internal"], default=None,
                   help="rub outside (sings) or inside the rim (default external)")
    r.add_argument("--force", type=_param("--force", "force"), default=None,
                   help="normal force F_N, N (default: the bowl's playing force, its [play] table: 8 N for "
                        "inacio-bowl2; 0 with --strike alone)")
    r.add_argument("--speed", type=_param("--speed", "speed"), default=None,
                   help="puja speed along the rim, m/s, signed (default: the bowl's playing speed, its [play] "
                        "table: 0.4 m/s for inacio-bowl2; 0 with --strike alone)")
    r.add_argument("--seconds", type=_ranged("--seconds", 0.0, MAX_SECONDS, lo_open=True),
                   default=None, help="how long the bowl is played, s (default 12; with --midi: the file's length); "
                                      "then the stick lifts and the bowl rings out (--tail)")
    r.add_argument("--tail", type=_tail, default=None, metavar="auto|S",
                   help="after the playing: 'auto' (default) rings until 60 dB below the peak (at most 60 s, then a 1 s fade), "
                        "S rings for S seconds (0: the exact length); the last 10 ms fade to zero")
    r.add_argument("--sample-rate", type=_ranged("--sample-rate (Hz)", 8000, 384000, int),
                   default=48000, help="output rate, Hz (default %(default)s)")
    step = r.add_mutually_exclusive_group()
    step.add_argument("--dt", type=_ranged("--dt (s)", 1e-8, 1e-3), help="sub-step, s (rounded to a whole number per sample)")
    step.add_argument("--substeps", type=_ranged("--substeps", 1, 1000, int), help="sub-steps per output sample (default 1)")
    r.add_argument("--scheme", choices=["implicit", "explicit"], default="implicit",
                   help="contact/friction time stepping (default %(default)s; explicit is the paper's, use --dt 1e-6)")
    r.add_argument("--no-convective", action="store_true", help="leave out the convective terms of Eq. 11")
    r.add_argument("--strike", type=_param("--strike", "strike"), default=None,
                   help="launch the puja at the rim at this speed, m/s (with --force the rub starts from the strike)")
    angle = r.add_mutually_exclusive_group()
    angle.add_argument("--contact-angle", type=_param("--contact-angle", "contact_angle"), metavar="DEG",
                       help="where the puja meets the rim at the start, degrees in the bowl's frame: the strike "
                            "lands there and the rub starts there (default 9: both members of every pair ring)")
    angle.add_argument("--strike-angle", type=_param("--strike-angle", "contact_angle"), metavar="DEG",
                       dest="contact_angle", help="the same, named for strikes")
    r.add_argument("--listener", type=_param("--listener", "listener_left"), nargs="+", metavar="DEG",
                   help="listeners on the rim instead of microphones: azimuths, degrees in the bowl's frame, one "
                        "per channel (--listener 0: mono; the old stereo was -27 70)")
    r.add_argument("--room", choices=["none", "small", "hall"], default="none",
                   help="add a room: early reflections and a reverberant tail (small: RT60 0.6 s, hall: 2.2 s; "
                        "default none, the dry bowl)")
    r.add_argument("--room-level-db", type=_ranged("--room-level-db (dB)", -60.0, 12.0), default=0.0, metavar="DB",
                   help="the room's level, dB re its own (small: 0.25, hall: 0.35 of the dry signal; default 0; "
                        "the plugin's Room level)")
    r.add_argument("--mic", choices=["ortf", "nos", "xy", "ab"], default=None,
                   help="the stereo microphone pair (default ortf: 17 cm apart, 1.2 m from the bowl, 0.5 m above "
                        "its rim, at 15 deg: every partial survives the mono sum; nos 30 cm, ab 40 cm spaced omnis; "
                        "xy is coincident: both capsules hear the bowl from one direction, so its two channels are "
                        "the same, a mono recording)")
    r.add_argument("--mic-distance", type=_ranged("--mic-distance (m)", 0.05, 100.0), default=None, metavar="M",
                   help="horizontal distance of the pair from the bowl's axis, m (default 1.2)")
    r.add_argument("--mic-height", type=_ranged("--mic-height (m)", -5.0, 50.0), default=None, metavar="M",
                   help="height of the pair above the rim, m (default 0.5)")
    r.add_argument("--mic-azimuth", type=_param("--mic-azimuth", "contact_angle"), default=None, metavar="DEG",
                   help="azimuth of the pair in the bowl's frame, deg (default 15)")
    r.add_argument("--format", choices=["float", "pcm24", "pcm16"], default=None,
                   help="sample format (default: float for .wav, pcm24 for .flac, which holds integers only)")
    r.add_argument("--gain-db", type=_ranged("--gain-db", -120.0, 120.0), default=None,
                   help="file full scale per m/s of rim velocity, dB (default 0: 1.0 = 1 m/s; with --score/--midi "
                        f"the instrument's gain, {GAIN.minimum:g} to {GAIN.maximum:+g} dB, default {GAIN.default:g}, "
                        "as play --gain-db and the plugin's Gain)")
    r.add_argument("--normalize", action="store_true", help="scale the peak to -1 dBFS instead of --gain-db")
    r.add_argument("--diagnostics", metavar="FILE.npz", help="also save velocities, forces, powers, energies")
    src = r.add_mutually_exclusive_group()
    src.add_argument("--score", metavar="FILE.toml", help="render a score of timed control events (see README)")
    src.add_argument("--midi", metavar="FILE.mid", help="render a MIDI file through the instrument's MIDI map "
                     "(--seconds: how long it is played, default the whole file; then it rings out, --tail)")
    r.add_argument("--midi-map", metavar="FILE.toml", help="MIDI mapping file for --midi (default: the built-in map)")
    _tuning_options(r)
    r.add_argument("--voices", type=_ranged("--voices", 1, 64, int), default=None,
                   help="voices for --score/--midi (default: the score's, or 8 for MIDI)")
    prog = r.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None, help="always show progress")
    prog.add_argument("--no-progress", dest="progress", action="store_false", help="never show progress")


def _render_instrument(args, parser) -> int:
    """--score / --midi: the polyphonic instrument, offline, streamed to the file."""
    from singingbowl import PresetError
    from singingbowl.synth import commands as C
    from singingbowl.synth.offline.endings import natural_end, tail_text
    from singingbowl.synth.processor import Processor
    from singingbowl.synth.offline.render import write_stream

    if args.diagnostics:
        parser.error("--diagnostics is for single-bowl renders, not with --score/--midi")
    show = args.progress if args.progress is not None else sys.stderr.isatty()
    rate = float(args.sample_rate)
    try:
        if args.score:
            from singingbowl.synth.offline.score import ScoreError, expand, load_score

            try:
                score = load_score(args.score)
            except ScoreError as exc:
                return _error(str(exc))
            proc = Processor(voices=args.voices or score.voices, bowl=score.bowl or args.bowl,
                             puja=score.puja or args.puja, listener=_listener(args), substeps=args.substeps)
            proc.prepare(rate, 4800)
            messages, total = expand(score, rate), int(round(score.duration_s * rate))
        else:
            from singingbowl.synth.midi import MidiMapError
            from singingbowl.synth.offline.midifile import MidiFileError, midi_file_messages
            from singingbowl.synth.tuning import TuningError

            proc = Processor(voices=args.voices or 8, bowl=args.bowl, puja=args.puja, listener=_listener(args),
                             substeps=args.substeps)
            proc.prepare(rate, 4800)
            try:
                messages, total = midi_file_messages(proc, args.midi, 0.0, _midi_map(args), total_s=args.seconds)
            except (MidiFileError, MidiMapError, TuningError) as exc:
                return _error(str(exc))
        gain_db = _instrument_gain(proc, args.gain_db)
        room = _room(args, rate, proc.n_channels)
        play = (room(block.T) for _, block in proc.iter_messages(messages, total, ProgressBar() if show else None))
        blocks = natural_end(play, lambda: (room(block.T) for block in proc.ring_blocks()), rate, total, args.tail)
        done = write_stream(args.out, blocks, rate, proc.n_channels, fmt=args.format, gain_db=0.0,
                            normalize=args.normalize)
    except PresetError as exc:
        return _error(str(exc))
    except RenderError as exc:
        return _error(str(exc))
    stats = proc.pool.stats
    gain_db += 20 * math.log10(done.gain)  # --normalize's scaling after the instrument's gain
    print(f"wrote {args.out}: {done.format_text}, {done.frames / rate:.2f} s ({total / rate:.2f} s played, "
          f"{tail_text(args.tail)}), {count(proc.n_channels, 'channel')}, {count(proc.n_voices, 'voice')}, gain {gain_db:+.1f} dB (full scale per m/s), peak {_dbfs(done.peak)} dBFS; "
          f"limited in the instrument {count(int(stats[C.S_CLIPPED]), 'sample')}, voices reset {int(stats[C.S_RESETS])}")
    return 0


def _instrument_gain(proc, gain_db) -> float:
    """Set the instrument's gain (dB, full scale per m/s: the gain of ``play --gain-db``, OSC ``/gain`` and the
    plugin's Gain) from --gain-db, at once (no ramp from the default); returns it."""
    from singingbowl.synth import commands as C

    if gain_db is None:
        return GAIN.default
    proc.send("/gain", gain_db)
    proc.pool.render(0)  # the command applied: the gain's target
    proc.pool.glob[C.G_GAIN] = proc.pool.glob[C.G_GAIN_T]
    return gain_db


def _apply_playing_preset(args) -> None:
    """Fill the options left unset from --preset, then from the defaults."""
    play = {}
    if args.preset:
        from singingbowl.presets import load_playing

        play = load_playing(args.preset)
    pick = {"bowl": "bowl", "puja": "puja", "side": "side", "force": "force_n", "speed": "speed_m_per_s",
            "seconds": "duration_s"}
    for opt, key in pick.items():
        if getattr(args, opt) is None and key in play:
            setattr(args, opt, play[key])
    if args.strike is None and play.get("strike_m_per_s"):
        args.strike = play["strike_m_per_s"]
    # with --midi an unset --seconds stays unset: the file's length plus its ring decides
    for opt in ("bowl", "side") + (() if args.midi else ("seconds",)):
        if getattr(args, opt) is None:
            setattr(args, opt, DEFAULTS[opt])
    if args.score or args.midi:
        if args.puja is None:
            args.puja = DEFAULTS["puja"]
        return
    # what is still unset comes from the bowl's own playing defaults (its [play] table)
    from singingbowl import load_bowl

    bowl = load_bowl(args.bowl)
    strike_only = args.strike is not None and args.force is None
    if args.puja is None:
        args.puja = DEFAULTS["puja"] if strike_only else bowl.play_puja
    if args.force is None:
        args.force = 0.0 if strike_only else bowl.play_force_n
    if args.speed is None:
        args.speed = 0.0 if strike_only else bowl.play_speed_m_per_s


def run(args, parser) -> int:
    from singingbowl import PresetError, simulate
    from singingbowl.synth.offline.endings import natural_end, tail_text
    from singingbowl.synth.offline.render import write_diagnostics, write_stream

    if args.normalize and args.gain_db is not None:
        parser.error("give --gain-db or --normalize, not both (--normalize sets the peak to -1 dBFS)")

    if not args.out.lower().endswith((".wav", ".flac")):
        parser.error(f"OUT must end in .wav or .flac, got {args.out!r}")
    if args.diagnostics and not args.diagnostics.lower().endswith(".npz"):
        parser.error(f"--diagnostics must end in .npz, got {args.diagnostics!r}")
    from singingbowl.synth.offline.render import check_output_path, file_format

    try:
        check_output_path(args.out)
        file_format(args.out, args.format)  # FLAC with --format float: said before any work
        _listener(args)  # --listener with --mic...: said before any work
        if args.diagnostics:
            check_output_path(args.diagnostics, "--diagnostics")
    except RenderError as exc:
        return _error(str(exc))
    if not args.midi and any(v is not None for v in (args.tuning, args.keyboard_map, args.a4, args.reference_pitch,
                                                     args.keys, args.mpe)):
        parser.error("--tuning, --keyboard-map, --a4, --reference-pitch, --keys and --mpe set the MIDI map: they go "
                     "with --midi (or play)")
    if args.score or args.midi:
        given = [opt for opt, value in (("--preset", args.preset), ("--force", args.force), ("--speed", args.speed),
                                        ("--side", args.side), ("--strike", args.strike),
                                        ("--contact-angle/--strike-angle", args.contact_angle), ("--dt", args.dt))
                 if value is not None]
        if args.score and args.seconds is not None:
            given.append("--seconds")
        if args.scheme != "implicit":
            given.append("--scheme")
        if args.no_convective:
            given.append("--no-convective")
        if args.gain_db is not None and not GAIN.minimum <= args.gain_db <= GAIN.maximum:
            parser.error(f"--gain-db: with {'--score' if args.score else '--midi'} it is the instrument's gain, "
                         f"{GAIN.minimum:g} to {GAIN.maximum:+g} dB, got {args.gain_db:g}")
        if given:
            source = "the score" if args.score else "the MIDI file and the MIDI map"
            parser.error(f"with {'--score' if args.score else '--midi'}, {', '.join(given)} cannot be used: "
                         f"{source} plays the instrument (bowls, pujas, force, speed, side, strikes, timing)")
    try:
        _apply_playing_preset(args)
    except PresetError as exc:
        return _error(str(exc))
    if args.score or args.midi:
        return _render_instrument(args, parser)
    force, speed = args.force, args.speed
    if args.dt is not None and args.dt * args.sample_rate > 1:
        parser.error(f"--dt must be <= 1/--sample-rate = {1 / args.sample_rate:.3g} s, got {args.dt}")
    show = args.progress if args.progress is not None else (sys.stderr.isatty() and args.seconds > 2)
    try:
        setup = dict(side=args.side, force=force, speed=speed, duration=args.seconds,
                     sample_rate=float(args.sample_rate), dt=args.dt, substeps=args.substeps, scheme=args.scheme,
                     convective=not args.no_convective, listener=_listener(args), strike=args.strike,
                     contact_angle=args.contact_angle)
        bar = ProgressBar() if show else None
        if args.diagnostics:
            if args.seconds > MAX_DIAGNOSTICS_S:
                parser.error(f"--diagnostics keeps every row in memory: at most {MAX_DIAGNOSTICS_S:g} s "
                             f"(got --seconds {args.seconds:g}); render the audio alone for longer runs")
            result = simulate(args.bowl, args.puja, block_size=4800, diagnostics=True, progress=bar, **setup)
            unstable, channels = result.unstable, result.listener.shape[0]
            # the diagnostics are the run as simulated; the audio file gets the fade at its end only
            played = result.listener.shape[1]
            blocks = natural_end(iter([result.listener.copy()]), lambda: iter(()), float(args.sample_rate),
                                 played, 0.0)
        else:
            from singingbowl.simulate import Run

            run = Run(args.bowl, args.puja, **setup)
            channels = run.engine.n_channels
            played = run.n
            room = _room(args, float(args.sample_rate), channels)
            blocks = natural_end((room(o) for _, _, o, _ in run.blocks(RENDER_BLOCK, False, bar)),
                                 lambda: (room(o) for o in run.ring_blocks(4800)), float(args.sample_rate), played,
                                 args.tail)
        done = write_stream(args.out, blocks, float(args.sample_rate), channels, fmt=args.format,
                            gain_db=args.gain_db or 0.0, normalize=args.normalize)
        if args.diagnostics:
            write_diagnostics(args.diagnostics, result)
        else:
            unstable = run.unstable
    except PresetError as exc:
        return _error(str(exc))
    except RenderError as exc:
        return _error(str(exc))
    if unstable:
        print("singingbowl: warning: the simulation went unstable and was muted; try more --substeps",
              file=sys.stderr)
    rate = float(args.sample_rate)
    print(f"wrote {args.out}: {done.format_text}, {done.frames / rate:.2f} s ({played / rate:.2f} s played, "
          f"{tail_text(0.0 if args.diagnostics else args.tail)}), {count(channels, 'channel')}, {rate:.0f} Hz, gain {20 * math.log10(done.gain):+.1f} dB (full scale per m/s), "
          f"peak {_dbfs(done.peak)} dBFS")
    return 0

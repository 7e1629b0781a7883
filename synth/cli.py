"""The ``singingbowl`` command line.

``singingbowl render OUT.wav`` renders a bowl offline (no audio device needed).
Every bad argument is reported in one line that names the option and the
allowed range, with exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from singingbowl.synth.render import RenderError

from singingbowl.params import BY_ID

MAX_DIAGNOSTICS_S = 600.0  # --diagnostics keeps every row in memory (18 rows x 8 bytes x rate per second)
#: a map of at most this many points is rubbed in the time domain unless --linear is given
TIME_DOMAIN_AUTO_POINTS = 36
RENDER_BLOCK = 24000  # samples a render computes per kernel call: the arrays of a block stay below malloc's
# mmap threshold (a larger block costs a page fault per 4 kB of every fresh array)
DEFAULTS = {
    "bowl": "inacio-bowl2", "puja": "soft", "side": "external", "seconds": 12.0, "sample_rate": 48000.0,
}


def _param(option, pid):
    """An argparse type for a declared parameter: its range from singingbowl.params."""
    info = BY_ID[pid]
    return _ranged(f"{option} ({info.unit})" if info.unit else option, info.minimum, info.maximum)


def _grid(name, unit, top):
    """MIN:MAX:N, a log-spaced grid of N values (0 < MIN <= MAX <= top)."""
    def parse(text):
        try:
            lo, hi, n = text.split(":")
            lo, hi, n = float(lo), float(hi), int(n)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be MIN:MAX:N ({unit}), got {text!r}") from None
        if not (0 < lo <= hi <= top and 1 <= n <= 512):
            raise argparse.ArgumentTypeError(f"{name} must have 0 < MIN <= MAX <= {top:g} {unit} and 1 <= N <= 512, "
                                             f"got {text!r}")
        return np.geomspace(lo, hi, n)
    return parse


def _listener(args):
    """The render's listener: rim listeners (--listener), a microphone pair (--mic...), or the default pair."""
    from singingbowl import Listener
    from singingbowl.microphones import MicPair

    mic = {k: v for k, v in (("kind", args.mic), ("distance_m", args.mic_distance), ("height_m", args.mic_height),
                             ("azimuth_deg", args.mic_azimuth)) if v is not None}
    if args.listener is not None:
        if mic:
            raise RenderError("--listener puts listeners on the rim; --mic, --mic-distance, --mic-height and "
                              "--mic-azimuth place a microphone pair: give one or the other")
        return Listener(azimuths_deg=tuple(args.listener))
    return Listener(mic=MicPair(**mic)) if mic else None


def _room(args, sample_rate, channels):
    """The room to add to each block (channels x samples), or the blocks as they are."""
    if args.room == "none":
        return lambda block: block
    from singingbowl.synth.room import Room

    room = Room(args.room, sample_rate, channels)
    return lambda block: room.process(np.array(block, dtype=np.float64))


def _tuning_options(parser):
    parser.add_argument("--tuning", metavar="FILE.scl", help="a Scala scale: every key sounds its pitch in it "
                                                            "(default: twelve-tone equal temperament)")
    parser.add_argument("--keyboard-map", metavar="FILE.kbm", help="a Scala keyboard mapping for --tuning "
                                                                  "(default: degree 0 on key 60)")
    parser.add_argument("--a4", type=_ranged("--a4 (Hz)", 400.0, 480.0), default=None, metavar="HZ",
                        help="reference pitch of A4, Hz (default 440; 432 for many healing bowls)")
    parser.add_argument("--keys", choices=["tuned", "natural"], default=None,
                        help="tuned (default): each key plays the nearest bank bowl transposed to its pitch; "
                             "natural: each bank bowl at its own pitch on its nearest key, the others silent")
    parser.add_argument("--mpe", choices=["off", "lower", "upper", "both"], default=None,
                        help="MPE zones until the controller sends its own (an MPE Configuration Message): lower "
                             "(manager channel 1, notes on 2-16), upper (16; 15-1), both (7 member channels each) "
                             "or off (default: the map's, off)")


def _midi_map(args):
    """The MIDI map of --midi-map with --tuning, --keyboard-map, --a4, --keys and --mpe applied."""
    from dataclasses import replace

    from singingbowl.synth.midi import load_midi_map

    mapping = load_midi_map(args.midi_map)
    changes = {k: v for k, v in (("tuning_scl", args.tuning), ("keyboard_map", args.keyboard_map),
                                 ("tuning_a4_hz", args.a4), ("keys", args.keys), ("mpe", args.mpe))
               if v is not None}
    return replace(mapping, **changes).validate() if changes else mapping


def _tail(text):
    from singingbowl.synth.endings import parse_tail

    try:
        return parse_tail(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--tail must be 'auto' or seconds from 0 to 600, got {text!r}") from None


def _ranged(name, lo, hi, kind=float, lo_open=False):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a {'whole number' if kind is int else 'number'}, got {text!r}")
        if not (math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi):
            raise argparse.ArgumentTypeError(
                f"{name} must be {'>' if lo_open else '>='} {lo} and <= {hi}, got {text}")
        return value
    return parse


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a bad option reported in one line (and where to find the usage)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="singingbowl", description="Physically modelled Tibetan singing bowl.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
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
    r.add_argument("--seconds", type=_ranged("--seconds", 0.0, 3600.0, lo_open=True),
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
    r.add_argument("--mic", choices=["ortf", "nos", "xy", "ab"], default=None,
                   help="the stereo microphone pair (default ortf: 17 cm apart, 1.2 m from the bowl, 0.5 m above "
                        "its rim, at 15 deg: every partial survives the mono sum)")
    r.add_argument("--mic-distance", type=_ranged("--mic-distance (m)", 0.05, 100.0), default=None, metavar="M",
                   help="horizontal distance of the pair from the bowl's axis, m (default 1.2)")
    r.add_argument("--mic-height", type=_ranged("--mic-height (m)", -5.0, 50.0), default=None, metavar="M",
                   help="height of the pair above the rim, m (default 0.5)")
    r.add_argument("--mic-azimuth", type=_param("--mic-azimuth", "contact_angle"), default=None, metavar="DEG",
                   help="azimuth of the pair in the bowl's frame, deg (default 15)")
    r.add_argument("--format", choices=["float", "pcm24", "pcm16"], default=None,
                   help="sample format (default: float for .wav, pcm24 for .flac, which holds integers only)")
    r.add_argument("--gain-db", type=_ranged("--gain-db", -120.0, 120.0), default=0.0,
                   help="file full scale per m/s of rim velocity, dB (default 0: 1.0 = 1 m/s)")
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

    p = sub.add_parser("play", help="play live: audio out, MIDI and OSC in (until Ctrl-C)",
                       description="Play the instrument live through PortAudio, controlled by MIDI and OSC.")
    p.add_argument("--device", help="output device index or name (see 'singingbowl devices')")
    p.add_argument("--sample-rate", type=_ranged("--sample-rate (Hz)", 8000, 384000, int), default=48000,
                   help="Hz (default %(default)s)")
    p.add_argument("--blocksize", type=_ranged("--blocksize", 16, 8192, int), default=128,
                   help="frames per audio callback (default %(default)s)")
    p.add_argument("--latency", default="low", help="suggested output latency: low, high or seconds (default low)")
    p.add_argument("--voices", type=_ranged("--voices", 1, 64, int), default=8, help="voices (default 8)")
    p.add_argument("--bowl", default=DEFAULTS["bowl"], help="bowl preset of every voice at start")
    p.add_argument("--puja", default=DEFAULTS["puja"], help="puja preset of every voice at start")
    p.add_argument("--gain-db", type=_param("--gain-db", "gain"), default=BY_ID["gain"].default,
                   help="output gain, dB (default %(default)s)")
    p.add_argument("--osc-port", type=_ranged("--osc-port", 0, 65535, int), help="listen for OSC on this UDP port")
    p.add_argument("--osc-host", default="127.0.0.1", help="OSC address to listen on (default 127.0.0.1)")
    p.add_argument("--midi-port", metavar="NAME", help="open this MIDI input port (part of its name)")
    p.add_argument("--midi-virtual", metavar="NAME", help="create a virtual MIDI input port with this name")
    p.add_argument("--midi-api", choices=["auto", "jack", "alsa"], default="auto",
                   help="rtmidi backend (default: auto; 'jack' where there is no ALSA sequencer)")
    p.add_argument("--midi-map", metavar="FILE.toml", help="MIDI mapping file (default: the built-in map)")
    _tuning_options(p)
    p.add_argument("--seconds", type=_ranged("--seconds", 0.0, 1e7, lo_open=True), default=None,
                   help="stop after this many seconds (default: run until Ctrl-C)")
    p.add_argument("--tail", type=_tail, default=None, metavar="auto|S",
                   help="with --seconds: after it the sticks lift and the bowls ring S seconds (auto: 3), then "
                        "fade out")
    p.add_argument("--quiet", action="store_true", help="do not print xruns and CPU load every second")
    p.add_argument("--ui", metavar="[HOST:]PORT", nargs="?", const="127.0.0.1:0", default=None,
                   help="serve a control panel to a browser (default 127.0.0.1 and a free port; it prints the URL; "
                        "another address than loopback needs the token the URL carries)")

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

    sub.add_parser("devices", help="list audio output devices and MIDI input ports")

    pr = sub.add_parser("presets", help="list, show and make presets")
    psub = pr.add_subparsers(dest="presets_command", metavar="ACTION")
    pl = psub.add_parser("list", help="a table of the presets")
    pl.add_argument("--kind", choices=["bowls", "pujas", "playing"], default="bowls")
    ps = psub.add_parser("show", help="everything about one preset")
    ps.add_argument("name")
    ps.add_argument("--kind", choices=["bowls", "pujas", "playing"], default=None)
    pn = psub.add_parser("new", help="a bowl scaled from another to a new size and pitch")
    pn.add_argument("--from", dest="source", required=True, help="bowl preset to scale")
    pn.add_argument("--diameter", type=_ranged("--diameter (m)", 0.02, 3.0), help="new diameter, m")
    pn.add_argument("--fundamental", type=_ranged("--fundamental (Hz)", 10.0, 5000.0), help="new (2,0) frequency, Hz")
    pn.add_argument("--name", help="name of the new preset (default: from the source and pitch)")
    pn.add_argument("-o", "--output", help="file to write (default: the user preset folder; .toml is appended)")
    pn.add_argument("--force", action="store_true", help="replace an existing file")

    pg = sub.add_parser("plugin", help="build the instrument as LV2, VST3 and CLAP plugins (needs DPF and g++)")
    pgsub = pg.add_subparsers(dest="plugin_command", metavar="ACTION")
    pb = pgsub.add_parser("build", help="compile the block to native code and build the plugins",
                          description="Build singingbowl.lv2/, singingbowl.vst3/ and singingbowl.clap from the "
                                      "instrument's compiled block (no Python at run time). Needs Debian's "
                                      "dpf-source and g++.")
    pb.add_argument("-o", "--output", default="plugins", help="folder for the plugins (default: ./plugins)")
    pb.add_argument("--bank", metavar="DIR", help="bake this folder's bowl presets as the MIDI bank "
                                                  "(default: the factory bank)")
    pb.add_argument("--voices", type=_ranged("--voices", 1, 128, int), default=None,
                    help="voices of the plugin (default: 16)")
    pb.add_argument("--install", action="store_true", help="copy the plugins to ~/.lv2, ~/.vst3 and ~/.clap")
    return parser


class ProgressBar:
    """A one-line progress bar on stderr."""

    def __init__(self, stream=sys.stderr, width=30, label="rendering"):
        self.stream, self.width, self.t0, self.last, self.label = stream, width, time.monotonic(), -1, label

    def __call__(self, done, total):
        pct = int(100 * done / max(total, 1))
        if pct == self.last:
            return
        self.last = pct
        fill = int(self.width * done / max(total, 1))
        elapsed = time.monotonic() - self.t0
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (self.width - fill)}] {pct:3d}%  {elapsed:5.1f} s")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _render_instrument(args, parser) -> int:
    """--score / --midi: the polyphonic instrument, offline, streamed to the file."""
    from singingbowl import PresetError
    from singingbowl.synth import commands as C
    from singingbowl.synth.endings import natural_end, tail_text
    from singingbowl.synth.processor import Processor
    from singingbowl.synth.render import write_stream

    if args.diagnostics:
        parser.error("--diagnostics is for single-bowl renders, not with --score/--midi")
    show = args.progress if args.progress is not None else sys.stderr.isatty()
    rate = float(args.sample_rate)
    try:
        if args.score:
            from singingbowl.synth.score import ScoreError, expand, load_score

            try:
                score = load_score(args.score)
            except ScoreError as exc:
                return _error(str(exc))
            proc = Processor(voices=args.voices or score.voices, bowl=score.bowl or args.bowl,
                             puja=score.puja or args.puja, listener=_listener(args), substeps=args.substeps)
            proc.prepare(rate, 4800)
            messages, total = expand(score, rate), int(round(score.duration_s * rate))
        else:
            from singingbowl.synth.midi import MidiFileError, MidiMapError, midi_file_messages
            from singingbowl.synth.tuning import TuningError

            proc = Processor(voices=args.voices or 8, bowl=args.bowl, puja=args.puja, listener=_listener(args),
                             substeps=args.substeps)
            proc.prepare(rate, 4800)
            try:
                messages, total = midi_file_messages(proc, args.midi, 0.0, _midi_map(args), total_s=args.seconds)
            except (MidiFileError, MidiMapError, TuningError) as exc:
                return _error(str(exc))
        room = _room(args, rate, proc.n_channels)
        play = (room(block.T) for _, block in proc.iter_messages(messages, total, ProgressBar() if show else None))
        blocks = natural_end(play, lambda: (room(block.T) for block in proc.ring_blocks()), rate, total, args.tail)
        done = write_stream(args.out, blocks, rate, proc.n_channels, fmt=args.format, gain_db=args.gain_db,
                            normalize=args.normalize)
    except PresetError as exc:
        return _error(str(exc))
    except RenderError as exc:
        return _error(str(exc))
    stats = proc.pool.stats
    print(f"wrote {args.out}: {done.format_text}, {done.frames / rate:.2f} s ({total / rate:.2f} s played, "
          f"{tail_text(args.tail)}), {proc.n_channels} channels, {proc.n_voices} voices, gain {20 * math.log10(done.gain):+.1f} dB, peak {_dbfs(done.peak)} dBFS; "
          f"limited in the instrument {int(stats[C.S_CLIPPED])} samples, voices reset {int(stats[C.S_RESETS])}")
    return 0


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


def _render(args, parser) -> int:
    from singingbowl import PresetError, simulate
    from singingbowl.synth.endings import natural_end, tail_text
    from singingbowl.synth.render import write_diagnostics, write_stream

    if args.normalize and args.gain_db:
        parser.error("give --gain-db or --normalize, not both (--normalize sets the peak to -1 dBFS)")

    if not args.out.lower().endswith((".wav", ".flac")):
        parser.error(f"OUT must end in .wav or .flac, got {args.out!r}")
    if args.diagnostics and not args.diagnostics.lower().endswith(".npz"):
        parser.error(f"--diagnostics must end in .npz, got {args.diagnostics!r}")
    from singingbowl.synth.render import check_output_path, file_format

    try:
        check_output_path(args.out)
        file_format(args.out, args.format)  # FLAC with --format float: said before any work
        _listener(args)  # --listener with --mic...: said before any work
        if args.diagnostics:
            check_output_path(args.diagnostics, "--diagnostics")
    except RenderError as exc:
        return _error(str(exc))
    if not args.midi and any(v is not None for v in (args.tuning, args.keyboard_map, args.a4, args.keys, args.mpe)):
        parser.error("--tuning, --keyboard-map, --a4, --keys and --mpe set the MIDI map: they go with --midi "
                     "(or play)")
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
        if args.normalize and args.gain_db:
            given.append("--gain-db with --normalize")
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
                            gain_db=args.gain_db, normalize=args.normalize)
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
          f"{tail_text(0.0 if args.diagnostics else args.tail)}), {channels} channels, {rate:.0f} Hz, gain {20 * math.log10(done.gain):+.1f} dB (full scale per m/s), "
          f"peak {_dbfs(done.peak)} dBFS")
    return 0


def _map(args, parser) -> int:
    import os

    from singingbowl import PresetError, load_bowl
    from singingbowl.maps import playability_map, plot_map
    from singingbowl.regimes import REGIMES
    from singingbowl.sweep import SweepError
    from singingbowl.synth.render import check_output_path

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
                            partial=partial, dask=args.dask)
    except (PresetError, RenderError, SweepError) as exc:
        return _error(str(exc))
    plot_map(m, args.out, default=(bowl.play_force_n, bowl.play_speed_m_per_s)
             if args.side == "external" and puja == bowl.play_puja else None)
    td = m.time_domain
    if args.json:
        import json

        with open(args.json, "w") as fh:
            json.dump(m.to_json(), fh)
    if args.csv:
        with open(args.csv, "w") as fh:
            head = "force_n,speed_m_per_s,growth_rate_per_s,order,frequency_hz"
            if td is not None:
                head += (",regime,order_heard,frequency_heard_hz,level_db,speak_s,contact_fraction,"
                         "growth_rate_time_domain_per_s,steadiness,vibration,rise")
            fh.write(head + "\n")
            for i, f in enumerate(m.forces_n):
                for j, v in enumerate(m.speeds_m_per_s):
                    row = f"{f:.6g},{v:.6g},{m.growth_rate[i, j]:.6g},{m.order[i, j]},{m.frequency_hz[i, j]:.6g}"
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
    if td is not None:
        summary += "; time domain: " + ", ".join(f"{td.count(r)} {r}" for r in REGIMES if td.count(r))
    print(f"wrote {args.out}: {m.growth_rate.size} points, {summary}")
    return 0


def _devices(args) -> int:
    from singingbowl.synth.stream import AudioUnavailable, output_devices

    try:
        rows = output_devices()
    except AudioUnavailable as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        rows = None
    if rows is not None:
        print("audio output devices:" if rows else "audio output devices: none (start JACK or connect a sound card)")
        for index, name, api, channels, rate in rows:
            print(f"  {index:3d}  {name}  [{api}, {channels} out, {rate:.0f} Hz]")
    try:
        from singingbowl.synth.midi import input_port_names

        names = input_port_names("auto")
        print("MIDI input ports:" if names else "MIDI input ports: none")
        for name in names:
            print(f"  {name}")
    except Exception as exc:  # noqa: BLE001 - report any MIDI backend trouble in one line
        print(f"MIDI: unavailable: {exc}", file=sys.stderr)
    return 0 if rows is not None else 2


def _play(args, parser) -> int:
    import logging
    import signal

    from singingbowl import PresetError
    from singingbowl.synth import commands as C
    from singingbowl.synth.processor import Processor
    from singingbowl.synth.stream import AudioUnavailable, RealtimeStream

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    latency = args.latency
    if latency not in ("low", "high"):
        try:
            latency = float(latency)
        except ValueError:
            parser.error(f"--latency must be low, high or a number of seconds, got {args.latency!r}")
    try:
        proc = Processor(voices=args.voices, bowl=args.bowl, puja=args.puja)
        proc.prepare(float(args.sample_rate), max(args.blocksize, 1024), live=True)
        proc.send("/gain", args.gain_db)
    except PresetError as exc:
        return _error(str(exc))
    try:
        session = _nsm_session(proc, args)
    except _SessionFailed:
        return 2
    pool = proc.pool
    pool.glob[C.G_GAIN] = pool.glob[C.G_GAIN_T]  # start at the gain, no ramp
    pool.render(0)  # compile and warm the block with the exact types the callback uses
    osc = midi = panel = None
    try:
        stream = RealtimeStream(pool, args.device, args.blocksize, latency)
        if args.osc_port is not None:
            from singingbowl.synth.osc import OscControl

            osc = OscControl(proc, args.osc_host, args.osc_port).start()
            print(f"OSC on {osc.host}:{osc.port}")
        if args.midi_port or args.midi_virtual:
            from singingbowl.synth.midi import MidiInput

            mapping = session.mapping if session and session.mapping else _midi_map(args)
            midi = MidiInput(proc, mapping, port=args.midi_port, virtual=args.midi_virtual, api=args.midi_api).start()
            print(f"MIDI in: {midi.port_name}")
        stream.start()
        if args.ui is not None:
            from singingbowl.synth.panel import Panel, PanelUnavailable, parse_listen

            try:
                panel = Panel(proc, stream, *parse_listen(args.ui)).start()
            except (PanelUnavailable, ValueError) as exc:
                raise OSError(str(exc)) from None
            print(f"panel: {panel.url}", flush=True)
        if midi is not None:
            from singingbowl.synth.jack import ONE_LIBJACK_FIX, libjack_copies

            copies = libjack_copies()
            if len(copies) > 1:
                print(f"singingbowl: warning: {len(copies)} copies of libjack are loaded (python-rtmidi's own and "
                      f"the system's): two JACK clients; for one, {ONE_LIBJACK_FIX}", file=sys.stderr)
    except (AudioUnavailable, OSError, ValueError) as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        if osc:
            osc.stop()
        if panel:
            panel.stop()
        return 2
    block_ms = 1e3 * args.blocksize / args.sample_rate
    print(f"playing: {args.voices} voices, {args.sample_rate} Hz, blocks of {args.blocksize} frames "
          f"({block_ms:.1f} ms), output latency {stream.output_latency() * 1e3:.1f} ms (the device's, as PortAudio "
          "reports it); Ctrl-C to stop")
    stopping = []
    for sig in (signal.SIGINT, signal.SIGTERM):  # either ends the performance with its summary
        signal.signal(sig, lambda *a: stopping.append(1))
    t0 = time.monotonic()
    clipped_seen = 0
    try:
        while not stopping and (args.seconds is None or time.monotonic() - t0 < args.seconds):
            time.sleep(min(0.25, args.seconds or 0.25) if args.quiet else min(1.0, args.seconds or 1.0))
            clipped = int(pool.stats[C.S_CLIPPED])
            if clipped > clipped_seen:  # said as it happens, also with --quiet
                print(f"singingbowl: clipping: {clipped - clipped_seen} samples limited to full scale; lower the "
                      "gain (--gain-db, /gain)", file=sys.stderr, flush=True)
                clipped_seen = clipped
            if not args.quiet:
                extra = f"  {osc.summary()}" if osc else ""
                if midi:
                    extra += f"  {midi.summary()}"
                if panel:
                    extra += f"  {panel.summary()}"
                print(f"t={time.monotonic() - t0:6.1f} s  xruns {stream.xruns}  cpu {100 * stream.cpu_load():5.1f} %"
                      f"  resets {int(pool.stats[C.S_RESETS])}  clipped {clipped}{extra}", flush=True)
        if args.seconds is not None and not stopping:
            _ring_out(proc, args.tail)
    finally:
        stream.stop()
        if osc:
            osc.stop()
        if midi:
            midi.stop()
        if panel:
            panel.stop()
        if session:
            session.client.stop()
    summary = [f"xruns {stream.xruns}", f"voices reset {int(pool.stats[C.S_RESETS])}",
               f"clipped samples {int(pool.stats[C.S_CLIPPED])}"]
    if osc:
        summary.append(osc.summary())
    if midi:
        summary.append(midi.summary())
    if panel:
        summary.append(panel.summary())
    print(f"stopped after {time.monotonic() - t0:.1f} s: {', '.join(summary)}")
    return 0


class _SessionFailed(Exception):
    """The session manager could not be reached or did not open a session (said in one line)."""


class _Session:
    """``play`` under a session manager: its client, and the MIDI map the session holds."""

    def __init__(self):
        self.client = None
        self.mapping = None


def _nsm_session(proc, args):
    """Under NSM (``NSM_URL`` set): announce, wait for the session to open, take its client id as the
    JACK client name and restore its state. None without NSM; :class:`_SessionFailed` after a one-line
    error."""
    import os

    url = os.environ.get("NSM_URL")
    if not url:
        return None
    from singingbowl.synth.jack import set_portaudio_client_name
    from singingbowl.synth.nsm import NsmClient, NsmError, read_state, write_state

    session = _Session()

    def load(folder):
        state, mapping = read_state(folder)
        if state is not None:
            proc.set_state(state)
            session.mapping = mapping

    def save(folder):
        write_state(folder, proc, session.mapping or _midi_map(args))

    try:
        session.client = NsmClient(url, save, load).start()
    except (NsmError, OSError) as exc:
        print(f"singingbowl: {exc}", file=sys.stderr)
        raise _SessionFailed from None
    named = set_portaudio_client_name(session.client.client_id)
    print(f"NSM: session client {session.client.client_id} ({session.client.path})"
          + ("" if named else "; PortAudio keeps its own JACK client name"), flush=True)
    return session


def _ring_out(proc, tail_s) -> None:
    """``play --seconds``: every stick lifts and the bowls ring for ``tail_s`` (auto: 3 s), then the
    gain fades out (10 ms), so that the performance does not end on a cut."""
    from singingbowl.synth import commands as C

    proc.send("/bowl/*/lift")
    time.sleep(3.0 if tail_s is None else tail_s)
    proc.pool.post(C.CMD_GAIN, -1, 0.0)  # smoothed: 10 ms to silence
    time.sleep(0.05)


def _presets(args, parser) -> int:
    from singingbowl import PresetError, load_bowl, load_puja
    from singingbowl.presets import available, bowl_to_toml, load_playing, origin, user_dir
    from singingbowl.scaling import scale_bowl

    try:
        if args.presets_command == "list":
            names = available(args.kind)
            if args.kind == "bowls":
                rows = [(n, load_bowl(n)) for n in names]
                rows.sort(key=lambda r: r[1].frequency_a_hz[0])
                print(f"{'name':18s} {'diameter':>9s} {'f(2,0)':>9s} {'mass':>8s} {'modes':>5s}  source")
                for n, b in rows:
                    f2 = 0.5 * (b.frequency_a_hz[0] + b.frequency_b_hz[0])
                    src = b.source[:60]
                    print(f"{n:18s} {2000 * b.radius_m:7.0f} mm {f2:7.1f} Hz {b.mass_kg:6.3f} kg {b.n_modes:5d}  "
                          f"[{origin(n, 'bowls')}] {src}")
            elif args.kind == "pujas":
                print(f"{'name':16s} {'mass':>7s} {'K_c':>9s} {'C_c':>6s} {'mu_S':>5s} {'mu_D':>5s} {'v0':>5s}")
                for n in names:
                    p = load_puja(n)
                    print(f"{n:16s} {1000 * p.mass_kg:5.0f} g {p.contact_stiffness_n_per_m:9.2g} "
                          f"{p.contact_damping_n_s_per_m:6.1f} {p.mu_s:5.2f} {p.mu_d:5.2f} {p.v0_m_per_s:5.2f}  "
                          f"[{origin(n, 'pujas')}]")
            else:
                for n in names:
                    p = load_playing(n)
                    print(f"{n:20s} {p['bowl']:16s} {p['puja']:15s} {p['side']:8s} {p['force_n']:4.1f} N "
                          f"{p['speed_m_per_s']:4.2f} m/s  strike {p['strike_m_per_s']:.1f} m/s  {p['description']}")
            return 0
        if args.presets_command == "show":
            kinds = [args.kind] if args.kind else ["bowls", "pujas", "playing"]
            for kind in kinds:
                if args.name in available(kind) or args.name.endswith(".toml"):
                    if kind == "bowls":
                        b = load_bowl(args.name)
                        print(f"{b.name}: {b.description}\nsource: {b.source}\n"
                              f"diameter {2000 * b.radius_m:.0f} mm, mass {b.mass_kg:.3f} kg, wall "
                              f"{1000 * b.thickness_m:.2f} mm, fill {b.fill_level:g}")
                        print(f"{'n':>3s} {'f_A Hz':>9s} {'f_B Hz':>9s} {'split c':>8s} {'zeta':>9s} {'m_n kg':>8s}")
                        for i, n in enumerate(b.orders):
                            split = 1200 * np.log2(b.frequency_b_hz[i] / b.frequency_a_hz[i])
                            print(f"{n:3d} {b.frequency_a_hz[i]:9.1f} {b.frequency_b_hz[i]:9.1f} {split:8.2f} "
                                  f"{b.damping_a[i]:9.2e} {b.mass_a_kg[i]:8.4f}")
                        sung = f", sings at {b.play_sung_hz:.2f} Hz" if np.isfinite(b.play_sung_hz) else ""
                        struck = f", struck heard at {b.play_strike_hz:.2f} Hz" if np.isfinite(b.play_strike_hz) else ""
                        print(f"playing defaults: {b.play_puja} puja, {b.play_force_n:g} N, "
                              f"{b.play_speed_m_per_s:g} m/s{sung}{struck}")
                    elif kind == "pujas":
                        p = load_puja(args.name)
                        print(f"{p.name}: {p.description}\nsource: {p.source}")
                        for key in ("mass_kg", "contact_stiffness_n_per_m", "contact_damping_n_s_per_m", "mu_s", "mu_d",
                                    "v0_m_per_s", "eps_m_per_s"):
                            print(f"  {key} = {getattr(p, key):g}")
                    else:
                        for key, value in load_playing(args.name).items():
                            print(f"  {key} = {value}")
                    return 0
            return _error(f"no preset named {args.name!r}")
        if args.presets_command == "new":
            src = load_bowl(args.source)
            if args.diameter is None and args.fundamental is None:
                parser.error("presets new: give --diameter and/or --fundamental")
            f2 = args.fundamental or 0.5 * (src.frequency_a_hz[0] + src.frequency_b_hz[0])
            # the name it is found by is the file's stem: they agree unless --name says otherwise
            if args.name is not None:
                from singingbowl.synth.control import MAX_NAME, is_preset_name

                if not is_preset_name(args.name):
                    return _error(f"--name {args.name!r}: a preset name is letters, digits, '-', '_', '+' and '.' "
                                  f"(at most {MAX_NAME}, starting with a letter or digit), not a path")
            name = args.name or (Path(args.output).stem if args.output else f"{src.name}-{f2:.0f}hz")
            bowl = scale_bowl(src, diameter_m=args.diameter, fundamental_hz=args.fundamental, name=name,
                              thickness_m=src.thickness_m if np.isfinite(src.thickness_m) else None)
            bowl = type(bowl)(**{**bowl.__dict__, "description": f"{2000 * bowl.radius_m:.0f} mm bowl, (2,0) at "
                                 f"{f2:.1f} Hz, scaled from {src.name}"})
            path = Path(args.output) if args.output else user_dir() / "bowls" / f"{name}.toml"
            if path.suffix != ".toml":
                path = path.with_name(path.name + ".toml")
            if path.exists() and not args.force:
                return _error(f"{path} exists; give --force to replace it")
            # what would be written must load (ranges, masses) before anything is written
            import tempfile

            text = bowl_to_toml(bowl)
            with tempfile.TemporaryDirectory() as tmp:
                probe = Path(tmp) / path.name
                probe.write_text(text)
                try:
                    load_bowl(probe)
                except PresetError as exc:
                    return _error(f"the scaled bowl is not a valid preset, nothing written: "
                                  f"{str(exc).split(': ', 1)[-1]}")
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
            except OSError as exc:
                return _error(f"{path}: cannot write the preset: {exc.strerror}")
            print(f"wrote {path}: {2000 * bowl.radius_m:.0f} mm, f(2,0) {f2:.1f} Hz, {bowl.mass_kg:.3f} kg, "
                  f"wall {1000 * bowl.thickness_m:.2f} mm")
            return 0
    except PresetError as exc:
        return _error(str(exc))
    parser.parse_args(["presets", "--help"])
    return 2


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _dbfs(peak) -> str:
    return f"{20 * math.log10(peak):+.1f}" if peak > 0 else "-inf"


def _plugin(args, parser) -> int:
    """``plugin build``: the plugins from the compiled block."""
    if args.plugin_command != "build":
        parser.parse_args(["plugin", "--help"])
        return 2
    from singingbowl import PresetError
    from singingbowl.synth.plugin import DEFAULT_VOICES, PluginBuildError, build

    try:
        built = build(args.output, voices=int(args.voices or DEFAULT_VOICES), bank_dir=args.bank,
                      install=args.install, log=lambda text: print(text, file=sys.stderr, flush=True))
    except (PluginBuildError, PresetError) as exc:
        return _error(str(exc))
    for kind, path in built.items():
        print(f"{kind}: {path}")
    if "clap" in built:
        print("(the CLAP plugin is built but not tested here: no headless CLAP host)", file=sys.stderr)
    return 0


def _error(message: str) -> int:
    """The one error path of every command: one line on stderr, exit status 2."""
    print(f"singingbowl: error: {message}", file=sys.stderr)
    return 2


def _compile_notice(instrument: bool, midi: bool = False) -> None:
    """Say on stderr what compiled code a command needs that is not cached yet (a first run), and
    about how long it takes: the physics kernel, and for the instrument (scores, MIDI files, play)
    its block and the voices side by side, and the MIDI map. The cache files are where Numba keeps them (next
    to the sources, where ``pip install .`` puts them compiled, or under ``NUMBA_CACHE_DIR`` when it is set)."""
    from singingbowl.kernel import advance_bowl

    # measured on a 2-core machine: the kernel 7 s; the instrument's block and its voices side by side 30 s more
    parts = [("the physics kernel", advance_bowl, 10)]
    if instrument:
        from singingbowl.lanes import advance_lanes
        from singingbowl.synth.block import render_block

        parts += [("the voices side by side", advance_lanes, 6), ("the instrument's block", render_block, 24)]
    if midi:
        from singingbowl.synth.midimap import map_event

        parts += [("the MIDI map", map_event, 11)]
    missing = [(name, seconds) for name, dispatcher, seconds in parts if not _cached(dispatcher)]
    if missing:
        what = ", ".join(name for name, _ in missing)
        seconds = sum(s for _, s in missing)
        print(f"singingbowl: compiling {what}, once: about {seconds} s", file=sys.stderr, flush=True)


def _cached(dispatcher) -> bool:
    """Whether Numba has a cache index for ``dispatcher`` (wherever its cache lives)."""
    try:
        return Path(dispatcher._cache._cache_file._index_path).exists()
    except AttributeError:  # another Numba's internals: say nothing rather than something wrong
        return True


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _main(args, parser)
    except KeyboardInterrupt:
        print("singingbowl: interrupted; nothing was written", file=sys.stderr)
        return 130


def _main(args, parser) -> int:
    import signal

    if threading_main():
        # SIGTERM as Ctrl-C: the render stops and leaves no partial file
        signal.signal(signal.SIGTERM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt()))
    if args.command in ("render", "play"):
        _compile_notice(args.command == "play" or bool(args.score or args.midi),
                        args.command == "play" or bool(getattr(args, "midi", None)))
    if args.command == "render":
        return _render(args, parser)
    if args.command == "play":
        return _play(args, parser)
    if args.command == "devices":
        return _devices(args)
    if args.command == "map":
        return _map(args, parser)
    if args.command == "presets":
        return _presets(args, parser)
    if args.command == "plugin":
        return _plugin(args, parser)
    parser.print_help(sys.stderr)
    return 2

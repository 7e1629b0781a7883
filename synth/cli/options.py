"""What the commands share: argument types from the parameter table, the render's listener and room,
the MIDI map options, the progress bar and the one error path."""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from singingbowl.params import BY_ID
from singingbowl.synth.offline.render import RenderError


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
    from singingbowl.synth.offline.room import Room

    room = Room(args.room, sample_rate, channels, getattr(args, "room_level_db", 0.0))
    return lambda block: room.process(np.array(block, dtype=np.float64))


def _tuning_options(parser):
    parser.add_argument("--tuning", metavar="FILE.scl", help="a Scala scale: every key sounds its pitch in it "
                                                            "(default: twelve-tone equal temperament)")
    parser.add_argument("--keyboard-map", metavar="FILE.kbm", help="a Scala keyboard mapping for --tuning "
                                                                  "(default: degree 0 on key 60)")
    parser.add_argument("--a4", type=_ranged("--a4 (Hz)", 400.0, 480.0), default=None, metavar="HZ",
                        help="the tuning's A4, Hz: which bank bowl each key plays and its pitch (default 440; 432 "
                             "for many healing bowls)")
    parser.add_argument("--reference-pitch", type=_ranged("--reference-pitch (Hz)", 400.0, 480.0), default=None,
                        metavar="HZ", help="transpose every note so that A4 sounds at HZ, the keys keeping the bowls "
                                           "the tuning gives them (the plugin's Reference pitch, which moves live)")
    parser.add_argument("--keys", choices=["tuned", "natural"], default=None,
                        help="tuned (default): each key plays the nearest bank bowl transposed to its pitch; "
                             "natural: each bank bowl at its own pitch on its nearest key, the others silent")
    parser.add_argument("--mpe", choices=["off", "lower", "upper", "both"], default=None,
                        help="MPE zones until the controller sends its own (an MPE Configuration Message): lower "
                             "(manager channel 1, notes on 2-16), upper (16; 15-1), both (7 member channels each) "
                             "or off (default: the map's, off)")


def _midi_map(args):
    """The MIDI map of --midi-map with --tuning, --keyboard-map, --a4, --reference-pitch, --keys and --mpe
    applied."""
    from dataclasses import replace

    from singingbowl.synth.midi import load_midi_map

    from singingbowl.synth.tuning import load_tuning

    mapping = load_midi_map(args.midi_map)
    changes = {k: v for k, v in (("tuning_scl", args.tuning), ("keyboard_map", args.keyboard_map),
                                 ("tuning_a4_hz", args.a4), ("reference_pitch_hz", args.reference_pitch),
                                 ("keys", args.keys), ("mpe", args.mpe))
               if v is not None}
    mapping = replace(mapping, **changes).validate() if changes else mapping
    if mapping.tuning_scl or mapping.keyboard_map:  # the files read now: a bad one is said before anything starts
        load_tuning(mapping.tuning_scl, mapping.keyboard_map, mapping.tuning_a4_hz)
    return mapping


def _tail(text):
    from singingbowl.synth.offline.endings import parse_tail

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


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def count(n, noun: str) -> str:
    """``n`` and ``noun``, plural unless ``n`` is 1: ``count(1, "voice")`` is "1 voice"."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _dbfs(peak) -> str:
    return f"{20 * math.log10(peak):+.1f}" if peak > 0 else "-inf"


def _error(message: str) -> int:
    """The one error path of every command: one line on stderr, exit status 2."""
    print(f"singingbowl: error: {message}", file=sys.stderr)
    return 2

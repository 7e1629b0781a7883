"""The ``singingbowl`` command line: one module a command (:mod:`.render`, :mod:`.play` with
``devices``, :mod:`.map`, :mod:`.presets`, :mod:`.plugin`), each with its ``add_parser`` and ``run``;
:mod:`.options` holds what they share.

``singingbowl render OUT.wav`` renders a bowl offline (no audio device needed).
Every bad argument is reported in one line that names the option and the
allowed range, and every failure of a command by the one error path
(:func:`.options._error`), with exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import map as map_command, play, plugin, presets, render
from .options import OneLineParser, threading_main


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="singingbowl", description="Physically modelled Tibetan singing bowl.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    render.add_parser(sub)
    play.add_parser(sub)
    map_command.add_parser(sub)
    presets.add_parser(sub)
    plugin.add_parser(sub)
    return parser


def _compile_notice(instrument: bool, midi: bool = False) -> None:
    """Say on stderr what compiled code a command needs that is not cached yet (a first run), and
    about how long it takes: the physics kernel, and for the instrument (scores, MIDI files, play)
    its block and the voices side by side, and the MIDI map. The cache files are where Numba keeps them (next
    to the sources, where ``pip install .`` puts them compiled, or under ``NUMBA_CACHE_DIR`` when it is set)."""
    from singingbowl.kernel import advance_bowl

    # measured on a 2-core machine (docs/performance.md): the kernel 10 s; the voices side by side 14 s; the
    # block's command code 10 s and the block with the callback that inlines it 15 s; the MIDI map 12 s
    parts = [("the physics kernel", lambda: _cached(advance_bowl), 10)]
    if instrument:
        from singingbowl.lanes import advance_lanes
        from singingbowl.synth import callback
        from singingbowl.synth.block import _apply_command

        parts += [("the voices side by side", lambda: _cached(advance_lanes), 14),
                  ("the block's commands", lambda: _cached(_apply_command), 10),
                  ("the instrument's block", callback.is_cached, 15)]
    if midi:
        from singingbowl.synth.midimap import map_event

        parts += [("the MIDI map", lambda: _cached(map_event), 12)]
    missing = [(name, seconds) for name, cached, seconds in parts if not cached()]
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
    for stream in (sys.stdout, sys.stderr):  # a file name that is not UTF-8 is printed escaped, never a crash
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError):  # a captured or replaced stream
            pass
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # as given (play --reconnect starts itself again)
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
        return render.run(args, parser)
    if args.command == "play":
        return play.run(args, parser)
    if args.command == "devices":
        return play.run_devices(args)
    if args.command == "map":
        return map_command.run(args, parser)
    if args.command == "presets":
        return presets.run(args, parser)
    if args.command == "plugin":
        return plugin.run(args, parser)
    parser.print_help(sys.stderr)
    return 2

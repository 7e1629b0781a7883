"""``singingbowl plugin build``: the instrument as LV2, VST3 and CLAP plugins."""

from __future__ import annotations

import sys

from .options import _error, _ranged


def add_parser(sub) -> None:
    """The ``plugin`` command's actions."""
    pg = sub.add_parser("plugin", help="build the instrument as LV2, VST3 and CLAP plugins (needs DPF and g++)")
    pgsub = pg.add_subparsers(dest="plugin_command", metavar="ACTION")
    pb = pgsub.add_parser("build", help="compile the block to native code and build the plugins",
                          description="Build singingbowl.lv2/, singingbowl.vst3/ and singingbowl.clap from the "
                                      "instrument's compiled block (no Python at run time), each with its window "
                                      "(DPF's DGL on OpenGL) unless --no-ui. Needs Debian's dpf-source and g++ "
                                      "(the window: libgl-dev and libx11-dev too).")
    pb.add_argument("-o", "--output", default="plugins", help="folder for the plugins (default: ./plugins)")
    pb.add_argument("--bank", metavar="DIR", help="bake this folder's bowl presets as the MIDI bank "
                                                  "(default: the factory bank)")
    pb.add_argument("--voices", type=_ranged("--voices", 1, 128, int), default=None,
                    help="voices of the plugin (default: 16)")
    pb.add_argument("--install", action="store_true", help="copy the plugins to ~/.lv2, ~/.vst3 and ~/.clap")
    pb.add_argument("--cpu", choices=("x86-64-v2", "x86-64-v3", "native"), default=None,
                    help="the CPU level of the DSP code (default: x86-64-v3, AVX2 and FMA: Intel since 2013, AMD since 2015; "
                         "x86-64-v2: every x86-64 CPU since about 2009, at twice the CPU time; native: this machine's "
                         "CPU). The plugin checks it at load and stays silent, saying why, on a CPU without it")
    pb.add_argument("--target", choices=("linux", "windows"), default="linux",
                    help="the system the plugins are for (default: linux; windows: singingbowl.vst3 and "
                         "singingbowl.clap for Windows x86-64, cross-built with MinGW-w64)")
    pb.add_argument("--no-ui", dest="ui", action="store_false",
                    help="leave the window out: the DSP-only plugin (no OpenGL or X11 library needed to load it)")


def run(args, parser) -> int:
    """``plugin build``: the plugins from the compiled block."""
    if args.plugin_command != "build":
        parser.parse_args(["plugin", "--help"])
        return 2
    from singingbowl import PresetError
    from singingbowl.synth.plugin.builder import DEFAULT_CPU, DEFAULT_VOICES, PluginBuildError, build

    try:
        built = build(args.output, voices=int(args.voices or DEFAULT_VOICES), bank_dir=args.bank,
                      install=args.install, ui=args.ui, cpu=args.cpu or DEFAULT_CPU, system=args.target, log=lambda text: print(text, file=sys.stderr, flush=True))
    except (PluginBuildError, PresetError) as exc:
        return _error(str(exc))
    for kind, path in built.items():
        print(f"{kind}: {path}")
    return 0

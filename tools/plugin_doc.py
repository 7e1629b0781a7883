"""Write docs/plugin.md from docs/plugin.in.md and what the build makes: the plugin's facts are read, not typed.

Usage: python tools/plugin_doc.py [--check] [--symbols-from-page]

Filled in from the code: the host parameters with units, ranges and defaults
(``singingbowl.synth.plugin.params.PLUGIN_PARAMETERS``, the table docs/control.md shows too), the sample
rates the plugin serves and the one it is baked at, its default voices and largest block (``singingbowl.synth.plugin.builder``),
the C++ shell's length, and the DSP object's undefined symbols, which this tool gets by emitting the object
(``builder.dsp_object``: Numba compiles the plugin's entries, about a minute on 2 cores).
``--symbols-from-page`` keeps the symbols the page already lists instead (tests/test_docs.py checks the rest
of the page that way; tests/test_plugin.py checks those symbols against the object it builds).
``--check`` exits 1 when docs/plugin.md is not what this writes.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = ROOT / "docs" / "plugin.in.md"
OUT = ROOT / "docs" / "plugin.md"
SYMBOLS_LINE = re.compile(r"the DSP object's undefined symbols are ((?:`[A-Za-z0-9_]+`(?:, )?)+)")


def symbols_text(symbols) -> str:
    return ", ".join(f"`{s}`" for s in sorted(symbols))


def symbols_on_page(text: str) -> list:
    """The symbols docs/plugin.md lists for the DSP object."""
    found = SYMBOLS_LINE.search(text)
    if not found:
        raise SystemExit("docs/plugin.md lists no symbols of the DSP object")
    return re.findall(r"`([A-Za-z0-9_]+)`", found.group(1))


def built_symbols() -> list:
    from singingbowl.synth.plugin.builder import dsp_object

    with tempfile.TemporaryDirectory() as tmp:
        return dsp_object(Path(tmp) / "dsp.o")


def _rates(low, high) -> str:
    return f"from {low / 1000:g} to {high / 1000:g} kHz"


def page(symbols) -> str:
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from control_doc import plugin_table
    finally:
        sys.path.pop(0)
    from singingbowl.synth.plugin.builder import BAKED_RATE, DEFAULT_VOICES, MAX_BLOCK, SHELL
    from singingbowl.synth.plugin.dsp import RATE_RANGE

    shell_lines = len((SHELL / "SingingBowlPlugin.cpp").read_text().splitlines())
    fill = {"PLUGIN": plugin_table(), "RATES": _rates(*RATE_RANGE), "BAKED_RATE": f"{BAKED_RATE / 1000:g} kHz", "VOICES": str(DEFAULT_VOICES),
            "MAX_BLOCK": str(MAX_BLOCK), "SYMBOLS": symbols_text(symbols), "SHELL_LINES": str(shell_lines)}
    text = TEMPLATE.read_text()
    for name, value in fill.items():
        text = text.replace("{{" + name + "}}", value)
    left = re.findall(r"\{\{[A-Z_]+\}\}", text)
    if left:
        raise SystemExit(f"docs/plugin.in.md: unknown marks {left}")
    return "<!-- written by tools/plugin_doc.py from docs/plugin.in.md and the build: edit those -->\n" + text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when docs/plugin.md is out of date")
    ap.add_argument("--symbols-from-page", action="store_true",
                    help="keep the DSP object's symbols that docs/plugin.md lists (no compile)")
    args = ap.parse_args(argv)
    current = OUT.read_text() if OUT.exists() else ""
    symbols = symbols_on_page(current) if args.symbols_from_page else built_symbols()
    text = page(symbols)
    if args.check:
        if text != current:
            print("docs/plugin.md is out of date: run python tools/plugin_doc.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text)
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

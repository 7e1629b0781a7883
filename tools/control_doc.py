"""Write docs/control.md: every way to play the instrument, its tables made from the code's own tables.

Usage: python tools/control_doc.py [--check]

The parameter table (singingbowl/params.py), the OSC addresses (their ranges from that table), the MIDI
map's keys (synth/midi.py's MidiMap: defaults; examples/midi-map.toml: what each does) and the plugin's
parameters (synth/plugin/params.py) are read, not copied: a parameter added or a range changed there changes
the page. The prose between the tables is docs/control.in.md (``{{TABLE}}`` marks). ``--check`` exits 1
when docs/control.md is not what this writes (tests/test_docs.py runs it).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from dataclasses import fields

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
TEMPLATE = os.path.join(ROOT, "docs", "control.in.md")
OUT = os.path.join(ROOT, "docs", "control.md")


def _num(x: float) -> str:
    return f"{x:g}"


def parameter_table() -> str:
    from singingbowl.params import PARAMETERS

    rows = ["| id | what | unit | range | default | taper | smoothing | per voice |", "|---|---|---|---|---|---|---|---|"]
    for p in PARAMETERS:
        if p.taper == "choice":
            rng = ", ".join(p.choices) if p.choices else "a preset name"
            default = p.choices[0] if p.choices else "the bank's"
        else:
            rng, default = f"{_num(p.minimum)} to {_num(p.maximum)}", _num(p.default)
        smooth = f"{p.smoothing_s * 1000:g} ms" if p.smoothing_s else "-"
        rows.append(f"| `{p.id}` | {p.name} | {p.unit or '-'} | {rng} | {default} | {p.taper} | {smooth} | "
                    f"{'yes' if p.per_voice else 'no'} |")
    return "\n".join(rows)


def osc_table() -> str:
    from singingbowl.params import BY_ID

    def r(pid):
        return BY_ID[pid].range_text()

    rows = [
        ("/bowl/<i>/force", "f", f"normal force ({r('force')})"),
        ("/bowl/<i>/speed", "f", f"puja speed, signed = direction ({r('speed')})"),
        ("/bowl/<i>/side", "s", "`external` or `internal`: the puja is lifted, moved round the rim and pressed again"),
        ("/bowl/<i>/press", "[f]", f"put the puja on the rim [at this contact angle, {r('contact_angle')}] and push: at "
                                  "once on a quiet bowl, easing on over 50 ms on a ringing one; it lands moving with "
                                  "the rim"),
        ("/bowl/<i>/lift", "", "ease off (50 ms) and lift the puja (the bowl rings on)"),
        ("/bowl/<i>/strike", "f [f]", f"strike at this speed ({r('strike')}) [at this contact angle]; adds to the "
                                      "motion of a ringing bowl"),
        ("/bowl/<i>/angle", "f", f"contact angle for the next press or strike, in the bowl's frame ({r('contact_angle')}"
                                 f"; default {_num(BY_ID['contact_angle'].default)}); taken while the puja is off the "
                                 "rim"),
        ("/bowl/<i>/preset", "s [s [f]]", f"bowl preset, optional puja preset (default: the bowl's own) and "
                                          f"transposition ({r('transpose')}); sets the voice's force and speed to "
                                          "the bowl's playing defaults"),
        ("/bowl/<i>/puja", "s", "puja preset"),
        ("/listener", "f f", f"listener azimuths, left and right ({r('listener_left')})"),
        ("/gain", "f", f"output gain ({r('gain')})"),
        ("/panic", "", "every voice: fade out, lift, reset"),
    ]
    lines = ["| address | arguments | meaning |", "|---|---|---|"]
    lines += [f"| `{a}` | {args} | {what} |" for a, args, what in rows]
    return "\n".join(lines)


def midi_map_table() -> str:
    from singingbowl.synth.midi import MidiMap

    comments = {}  # key: its comment in the example map (a comment line just above it, then its own)
    key, above = None, ""
    with open(os.path.join(ROOT, "examples", "midi-map.toml")) as fh:
        for line in fh:
            m = re.match(r"^(\w+)\s*=\s*(.*?)\s*(?:#\s*(.*))?$", line.rstrip("\n"))
            more = re.match(r"^\s+#\s*(.*)$", line)
            if m:
                key = m.group(1)
                comments[key] = " ".join(x for x in (above, (m.group(3) or "").strip()) if x)
                above = ""
            elif line.startswith("#") and key is not None:
                above = line.lstrip("#").strip()
            elif key and more:
                comments[key] += " " + more.group(1).strip()
    d = MidiMap()
    lines = ["| key | default | what it does |", "|---|---|---|"]
    for f in fields(MidiMap):
        value = getattr(d, f.name)
        shown = (f"{len(value)} bowls: " + ", ".join(value)) if isinstance(value, tuple) else (
            f'"{value}"' if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else _num(value))
        lines.append(f"| `{f.name}` | {shown} | {comments.get(f.name, '')} |")
    return "\n".join(lines)


def plugin_table() -> str:
    from singingbowl.synth.midi import MidiBank
    from singingbowl.synth.plugin.params import plugin_parameters

    bank = MidiBank()  # the factory bank's bowls and pujas: the lists of a plugin built without --bank
    lines = ["| parameter | unit | range | default | what it does |", "|---|---|---|---|---|"]
    for pid, name, unit, lo, hi, default, what, names in plugin_parameters(bank):
        if names:
            span = f"{_num(lo)} to {len(names) - 1}: " + ", ".join(f"{k} {x}" for k, x in enumerate(names))
        else:
            span = f"{_num(lo)} to {_num(hi)}"
        lines.append(f"| {name} (`{pid}`) | {unit or '-'} | {span} | {_num(default)} | {what} |")
    return "\n".join(lines)


TABLES = {"PARAMETERS": parameter_table, "OSC": osc_table, "MIDI_MAP": midi_map_table, "PLUGIN": plugin_table}


def page() -> str:
    with open(TEMPLATE) as fh:
        text = fh.read()
    for name, make in TABLES.items():
        text = text.replace("{{" + name + "}}", make())
    head = ("<!-- written by tools/control_doc.py from docs/control.in.md and the code's tables: edit those -->\n")
    return head + text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when docs/control.md is out of date")
    args = ap.parse_args(argv)
    text = page()
    if args.check:
        with open(OUT) as fh:
            current = fh.read()
        if current != text:
            print("docs/control.md is out of date: run python tools/control_doc.py", file=sys.stderr)
            return 1
        return 0
    with open(OUT, "w") as fh:
        fh.write(text)
    print("wrote", os.path.relpath(OUT, ROOT))
    return 0


if __name__ == "__main__":
    sys.exit(main())

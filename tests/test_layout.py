"""The house's rooms: what each part of the code may import (docs/architecture.md, "The rooms").

- ``singingbowl/`` is the physics: it imports nothing of the instrument and no audio, MIDI or network library;
- ``synth/*.py`` is the instrument: it imports none of its edges (``live``, ``offline``, ``plugin``, ``cli``)
  and no I/O library;
- ``synth/live``, ``synth/offline`` and ``synth/plugin`` build on the instrument, never on each other;
- ``synth/cli`` may use them all.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EDGES = ("live", "offline", "plugin", "cli")
#: libraries that do audio, MIDI, network or process I/O: the edges' business
IO_LIBRARIES = ("sounddevice", "soundfile", "rtmidi", "mido", "jack", "socket", "aiohttp", "subprocess",
                "pythonosc", "asyncio", "http", "urllib")


def _imports(path: Path, package: str) -> set:
    """Every module ``path`` imports, absolute (relative imports resolved against ``package``)."""
    tree = ast.parse(path.read_text(), str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:  # from . import x: x is a module of that package
                    found.update(f"{module}.{alias.name}" for alias in node.names)
                    continue
            else:
                module = node.module
            found.add(module)
    return found


def _package_of(path: Path, top: str, root: Path) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = [top] + list(rel.parts)
    if parts[-1] == "__init__":
        return ".".join(parts[:-1])
    return ".".join(parts[:-1])


def _modules(folder: Path, top: str, recursive=True):
    pattern = "**/*.py" if recursive else "*.py"
    for path in sorted(folder.glob(pattern)):
        yield path, _imports(path, _package_of(path, top, folder))


def _hits(imports, prefixes):
    return sorted(m for m in imports if any(m == p or m.startswith(p + ".") for p in prefixes))


#: the physics package's two doors to the rest, and why they may open them
PHYSICS_ENTRIES = {
    "__main__.py": "python -m singingbowl runs the command line",
    "precompile.py": "the install compiles every kernel, the instrument's too, into the wheel",
}


def test_the_physics_imports_nothing_of_the_instrument_and_no_io():
    bad = {}
    for path, imports in _modules(ROOT / "singingbowl", "singingbowl"):
        if path.name in PHYSICS_ENTRIES:
            continue
        # the factory bank (presets/, installed as singingbowl.bank) is data the presets read
        hits = _hits(imports, ("singingbowl.synth",) + IO_LIBRARIES)
        if hits:
            bad[path.name] = hits
    assert not bad


def test_the_instrument_imports_none_of_its_edges_and_no_io():
    bad = {}
    for path, imports in _modules(ROOT / "synth", "singingbowl.synth", recursive=False):
        hits = _hits(imports, tuple(f"singingbowl.synth.{e}" for e in EDGES) + IO_LIBRARIES)
        if hits:
            bad[path.name] = hits
    assert not bad


@pytest.mark.parametrize("room", ["live", "offline", "plugin"])
def test_each_edge_builds_on_the_instrument_not_on_another_edge(room):
    others = tuple(f"singingbowl.synth.{e}" for e in EDGES if e != room)
    for path, imports in _modules(ROOT / "synth" / room, f"singingbowl.synth.{room}"):
        assert not _hits(imports, others), path


def test_the_rule_sees_relative_and_absolute_imports(tmp_path):
    """The check itself: an edge imported relatively or absolutely from the instrument is found."""
    (tmp_path / "a.py").write_text("from .live.stream import x\nimport singingbowl.synth.offline.render\n"
                                   "from . import commands\nfrom ..params import BY_ID\n")
    found = _imports(tmp_path / "a.py", "singingbowl.synth")
    assert {"singingbowl.synth.live.stream", "singingbowl.synth.offline.render", "singingbowl.synth.commands",
            "singingbowl.params"} <= found
    assert _hits(found, ("singingbowl.synth.live",)) == ["singingbowl.synth.live.stream"]


def test_every_room_says_what_it_owns_and_may_import():
    for room in ("synth", "synth/live", "synth/offline", "synth/plugin", "synth/cli", "singingbowl"):
        doc = ast.get_docstring(ast.parse((ROOT / room / "__init__.py").read_text()))
        assert doc and len(doc.splitlines()) >= 3, room
        if room in ("synth/live", "synth/offline", "synth/plugin"):
            assert "may import" in doc, room

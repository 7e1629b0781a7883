"""Kernels compiled ahead (what ``pip install .`` does while it builds the wheel) are what a command's first
run loads: nothing left to compile, also where the package was moved; an edited source still recompiles."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
from numba.core import event
compiled = []
class Count(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        compiled.append(getattr(getattr(e.data["dispatcher"], "py_func", None), "__qualname__", "?"))
event.register("numba:compile", Count())
from singingbowl.synth.cli import main
for args in [a.split("|") for a in sys.argv[1:]]:
    assert main(args) == 0, args
print("COMPILED", " ".join(compiled) or "-")
"""


def _run(tree, *commands):
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}  # no NUMBA_CACHE_DIR: the in-tree cache
    done = subprocess.run([sys.executable, "-c", PROBE, *commands], cwd=tree, env=env, capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    line = [x for x in done.stdout.splitlines() if x.startswith("COMPILED")][-1]
    return [] if line == "COMPILED -" else line.split()[1:]


@pytest.mark.slow
def test_compiled_ahead_nothing_is_compiled_where_the_package_is_moved_and_an_edit_recompiles(tmp_path):
    import mido

    tree = tmp_path / "built"
    shutil.copytree(ROOT / "singingbowl", tree / "singingbowl", symlinks=False,
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "presets", tree / "presets")
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-m", "singingbowl.precompile"], cwd=tree, env=env, capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    moved = tmp_path / "installed-elsewhere"
    shutil.copytree(tree, moved)  # with the caches, as a wheel carries them
    mid = mido.MidiFile()
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track += [mido.Message("note_on", note=69, velocity=100), mido.Message("note_on", note=60, velocity=30, time=480)]
    mid.save(tmp_path / "clip.mid")
    out = tmp_path / "out"
    out.mkdir()
    commands = [f"render|{out}/a.wav|--seconds|0.5|--tail|0|--no-progress",
                f"render|{out}/b.wav|--score|{ROOT}/examples/score.toml|--no-progress",
                f"render|{out}/c.wav|--midi|{tmp_path}/clip.mid|--tail|0|--no-progress",
                f"map|{out}/m.png|--force|1:4:2|--speed|0.1:0.4:2|--time-domain|--workers|1|--seconds|4"]
    assert _run(moved, *commands) == [], "every command loads what was compiled ahead"
    kernel = moved / "singingbowl" / "kernel.py"
    kernel.write_text(kernel.read_text() + "\n# edited\n")
    assert "advance_bowl" in _run(moved, commands[0]), "an edited kernel is compiled again, not loaded stale"

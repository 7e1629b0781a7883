"""Compiled code on disk follows the sources: kernels compiled ahead (what ``pip install .`` does while it
builds the wheel) are what a command's first run loads, nothing left to compile, also where the package was
moved; an edited kernel is compiled again, the live path included.

The real-time callback (a cached ``cfunc``) inlines the block and the physics kernel. Numba invalidates a
cached function when its own file changes, so an edit of the kernel alone would leave the live path running a
stale callback while the offline tests pass (the cache guard, singingbowl/cache_guard.py, clears it). Here a
copy of the package is compiled ahead, moved, and its kernel edited (the output doubled): the callback, called
as PortAudio calls it, must give the doubled output in the next process.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf

from helpers import copy_package

ROOT = Path(__file__).resolve().parents[1]
ENV = {"PATH": "/usr/bin:/bin"}  # no NUMBA_CACHE_DIR: the in-tree cache, as an install has it

COMMANDS = """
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

CALLBACK = """
import numpy as np
from singingbowl.synth.processor import Processor
from singingbowl.synth.live.stream import _callback, address_table
p = Processor(voices=1)
p.prepare(48000.0, 256, live=True)
p.send("/bowl/0/strike", 1.0)
table = address_table(p.pool)
out = np.zeros((256, 2), dtype=np.float32)
for _ in range(2):
    _callback.ctypes(None, out.ctypes.data, 256, None, 0, table.ctypes.data)
print(repr(float(np.abs(out).max())), _callback.cache_hits)
"""


def _python(tree, code, *args):
    done = subprocess.run([sys.executable, "-c", code, *args], cwd=tree, env={**ENV, "PYTHONPATH": str(tree)},
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def _compiled(tree, *commands):
    line = [x for x in _python(tree, COMMANDS, *commands).splitlines() if x.startswith("COMPILED")][-1]
    return [] if line == "COMPILED -" else line.split()[1:]


def _callback(tree):
    peak, hits = _python(tree, CALLBACK).split()
    return float(peak), int(hits)


@pytest.mark.slow
def test_compiled_ahead_moved_nothing_compiles_and_an_edited_kernel_reaches_the_live_path(tmp_path):
    import mido

    # the copy starts from what the suite has compiled in the checkout so far (the compile-ahead then adds
    # the rest): all of it from nothing took 3 of the suite's 10 minutes on 2 cores
    tree = copy_package(tmp_path / "built", caches=True)
    done = subprocess.run([sys.executable, "-m", "singingbowl.precompile"], cwd=tree,
                          env={**ENV, "PYTHONPATH": str(tree)}, capture_output=True, text=True, timeout=900)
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
    assert _compiled(moved, *commands) == [], "every command loads what was compiled ahead"
    first, hits = _callback(moved)
    assert first > 0 and hits > 0, "the live callback loads from the cache"
    kernel = moved / "singingbowl" / "kernel.py"
    text = kernel.read_text()
    assert text.count("        out[ch, j] = acc\n") == 1
    kernel.write_text(text.replace("        out[ch, j] = acc\n", "        out[ch, j] = 2.0 * acc\n"))
    edited, _ = _callback(moved)
    assert edited == pytest.approx(2 * first, rel=1e-6), "the live path runs the edited kernel, not a stale one"
    # render runs it too: the live path's process compiled it again (the block calls the kernel's one
    # compiled version, render's), or render does
    before = sf.read(out / "a.wav", dtype="float64")[0]
    _compiled(moved, commands[0].replace("a.wav", "a2.wav"))
    after = sf.read(out / "a2.wav", dtype="float64")[0]
    peak = np.abs(before).max()
    assert peak > 1e-3 and np.abs(after).max() == pytest.approx(2 * peak, rel=1e-3), "render runs the edited kernel"

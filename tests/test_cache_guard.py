"""The on-disk cache of compiled code follows the sources, live path included.

The real-time callback (a cached ``cfunc``) inlines the block and the physics
kernel. Numba invalidates a cached function only when its own file changes, so
an edit of the kernel alone would leave the live path running a stale
callback while the offline tests pass. Here a copy of the package is edited
(the kernel's output doubled) and the callback, called as PortAudio calls it,
must give the doubled output in the next process.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import numpy as np
from singingbowl.synth.processor import Processor
from singingbowl.synth.stream import _callback, address_table
p = Processor(voices=1)
p.prepare(48000.0, 256, live=True)
p.send("/bowl/0/strike", 1.0)
table = address_table(p.pool)
out = np.zeros((256, 2), dtype=np.float32)
for _ in range(2):
    _callback.ctypes(None, out.ctypes.data, 256, None, 0, table.ctypes.data)
print(repr(float(np.abs(out).max())), _callback.cache_hits)
"""


def _probe(tree):
    done = subprocess.run([sys.executable, "-c", PROBE], cwd=tree, env={"PYTHONPATH": str(tree), "PATH": ""},
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    peak, hits = done.stdout.split()
    return float(peak), int(hits)


@pytest.mark.slow
def test_editing_the_kernel_recompiles_the_live_callback(tmp_path):
    tree = tmp_path / "src"
    shutil.copytree(ROOT / "singingbowl", tree / "singingbowl", symlinks=False,
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "presets", tree / "presets")
    first, _ = _probe(tree)
    again, hits = _probe(tree)
    assert again == first and hits > 0, "the second process loads the callback from the cache"
    kernel = tree / "singingbowl" / "kernel.py"
    text = kernel.read_text()
    assert text.count("            out[ch, j] = acc\n") == 1
    kernel.write_text(text.replace("            out[ch, j] = acc\n", "            out[ch, j] = 2.0 * acc\n"))
    edited, _ = _probe(tree)
    assert first > 0 and edited == pytest.approx(2 * first, rel=1e-6), "the live path runs the edited kernel"

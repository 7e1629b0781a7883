"""What a newcomer meets first: the README's example from the checkout's root, the documented commands'
needs installed, messages worded for a person, no library noise."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _at_root(code, timeout=300):
    """``python -c code`` from the checkout's root, as a user would (the root first on sys.path)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONSAFEPATH", "PYTHONPATH")}
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_the_checkout_imports_as_a_complete_package_from_its_root():
    done = _at_root("import singingbowl, singingbowl.synth.processor, singingbowl.synth.offline.render, "
                    "singingbowl.synth.live.osc, singingbowl.synth.plugin.params, singingbowl.bank, "
                    "singingbowl.presets as p\n"
                    "print(singingbowl.__file__); print(singingbowl.synth.__file__); "
                    "print(singingbowl.bank.__file__); print(p.factory_dir())")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.split()
    assert lines[0] == str(ROOT / "singingbowl" / "__init__.py")  # the source folder, as Python finds it
    assert lines[1] == str(ROOT / "synth" / "__init__.py") and lines[2] == str(ROOT / "presets" / "__init__.py")
    assert Path(lines[3]) == ROOT / "presets"


def test_python_m_singingbowl_runs_from_the_root():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONSAFEPATH", "PYTHONPATH")}
    done = subprocess.run([sys.executable, "-m", "singingbowl", "presets", "list"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "inacio-bowl2" in done.stdout


@pytest.mark.slow
def test_the_readmes_python_example_runs_from_the_root():
    readme = (ROOT / "README.md").read_text()
    example = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    lines = example.strip().splitlines()
    # the last line shows what a REPL would print: print it, and check the shapes and units it promises
    code = "\n".join(lines[:-1]) + "\nimport numpy as np\nx = (" + lines[-1].split("#")[0].strip() + ")\n" \
        "print(x[0].shape[0], x[1].shape == x[2].shape, bool(np.all(np.isfinite(x[1]))))\n"
    done = _at_root(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["2", "True", "True"]


def test_a_documented_command_finds_what_it_needs_installed():
    """``singingbowl map`` writes a picture: matplotlib comes with the package, not only with the tests."""
    requires = metadata.requires("singingbowl") or []
    plain = [r for r in requires if "extra ==" not in r]
    assert any(r.startswith("matplotlib") for r in plain), plain


def test_devices_prints_no_library_noise(tmp_path):
    """Without ALSA devices or a JACK server, ``singingbowl devices`` says so in its own words: nothing
    from ALSA's or JACK's libraries (they print to file descriptor 2)."""
    env = dict(os.environ, JACK_NO_START_SERVER="1", JACK_DEFAULT_SERVER=f"sb-no-server-{os.getpid()}")
    done = subprocess.run([sys.executable, "-m", "singingbowl", "devices"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    for noise in ("ALSA lib", "Cannot connect to server", "JackShm", "jack server is not running"):
        assert noise not in done.stderr, done.stderr
    for line in done.stderr.strip().splitlines():
        assert line.startswith(("MIDI: ", "singingbowl: ")), line


@pytest.mark.parametrize("n,noun,text", [(1, "voice", "1 voice"), (8, "voice", "8 voices"),
                                         (1, "channel", "1 channel"), (0, "sample", "0 samples")])
def test_counts_are_worded_for_a_person(n, noun, text):
    from singingbowl.synth.cli.options import count

    assert count(n, noun) == text

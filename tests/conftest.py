"""Shared fixtures: the paper's bowl and pujas, and a small fast bowl.

The suite tests the installed package (``pip install .`` or ``pip install -e .``), never the source folder
by accident: ``python -m pytest`` puts the working folder first on ``sys.path``, where ``singingbowl/``
holds the physics but not the instrument (``synth/``, installed as ``singingbowl.synth``)."""

import os
import sys
from pathlib import Path

import pytest

_ROOT = Path(__file__).resolve().parents[1]
sys.path[:] = [p for p in sys.path if Path(p or os.curdir).resolve() != _ROOT]
os.environ["PYTHONSAFEPATH"] = "1"  # the same for the Pythons the tests start (python -m singingbowl, -c)
# never a JACK server the tests did not start (a user's may be running): PortAudio, which connects to JACK when
# sounddevice is first imported, looks for a server of this name, which does not exist, until a test's private
# server (jackserver.py) takes its place; closing a client on a user's server crashed PortAudio's terminate
os.environ["JACK_DEFAULT_SERVER"] = f"sb-tests-no-server-{os.getpid()}"
os.environ["JACK_NO_START_SERVER"] = "1"
try:
    import singingbowl.synth  # noqa: E402,F401
except ImportError as exc:
    pytest.exit(f"singingbowl is not installed ({exc}): pip install '.[test]' (or pip install -e '.[test]')", 2)

import numpy as np  # noqa: E402

import singingbowl as sb  # noqa: E402


@pytest.fixture(scope="session")
def bowl2():
    """Inacio Bowl 2 (the seed paper's simulated bowl), from the factory bank."""
    return sb.load_bowl("inacio-bowl2")


@pytest.fixture(scope="session")
def soft():
    return sb.load_puja("soft")


@pytest.fixture(scope="session")
def rigid():
    return sb.load_puja("rigid")


@pytest.fixture(scope="session")
def small_bowl():
    """Two mode pairs with a split, for fast exact checks."""
    return sb.Bowl("two-pairs", 0.07, (2, 3), [300.0, 800.0], [302.0, 801.0], 1e-4, 2e-4,
                   [0.1, 0.06], [0.11, 0.05])


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


from jackserver import jack_server  # noqa: E402,F401  (fixture for the real-time tests)


def pytest_collection_modifyitems(config, items):
    """Every test that runs on the JACK server carries the ``realtime`` marker."""
    for item in items:
        if "jack_server" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.realtime)



@pytest.hookimpl(tryfirst=True)
def pytest_sessionfinish(session, exitstatus):
    """pedalboard (JUCE) releases the VST3's last objects when Python collects them or exits, after the tests,
    and DPF's VST3 wrapper then complains on stderr of JUCE's release order ("asked to delete component while
    ... still active"): a host's noise around pytest's summary. Before the summary (written to stdout) file
    descriptor 2 goes to a file (its path in SB_TESTS_EXIT_LOG, default in the temporary folder) and what is
    left of the plugins is collected."""
    import gc
    import tempfile

    if "pedalboard" not in sys.modules:
        return
    path = os.environ.get("SB_TESTS_EXIT_LOG") or os.path.join(tempfile.gettempdir(),
                                                                 f"singingbowl-tests-exit-{os.getpid()}.log")
    try:
        sys.stderr.flush()
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 2)
        os.close(fd)
    except OSError:
        return
    gc.collect()

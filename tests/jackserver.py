"""A private JACK server (dummy driver) for the real-time tests, started and stopped by them.

The tests never use a JACK server that is already running (a user's, with
its own period and clients): they start ``jackd -n NAME`` under a name of
their own and point every client of this process and its children at it
through ``JACK_DEFAULT_SERVER`` (libjack reads it; PortAudio's JACK host API
is re-initialised after it is set). The server is stopped at the end.
"""

import os
import shutil
import subprocess
import time
from dataclasses import dataclass

import pytest

#: JACK period of the test server, frames
PERIOD = int(os.environ.get("SB_JACK_PERIOD", "256"))


def make_realtime(pid, priority=60):
    """SCHED_FIFO for every thread of a process, where permitted (as ``jackd -R``
    would give its clients); returns whether it worked."""
    ok = True
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            os.sched_setscheduler(int(task), os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            ok = False
    return ok


def _server_running(name):
    try:
        import jack

        c = jack.Client("sb-probe", no_start_server=True, servername=name)
        c.close()
        return True
    except Exception:  # noqa: BLE001 - any failure means no usable server
        return False


def _reinit_portaudio():
    """Make PortAudio enumerate JACK again (it did so when sounddevice was imported)."""
    import sys

    sd = sys.modules.get("sounddevice")
    if sd is not None:
        while sd._initialized:
            sd._terminate()
        sd._initialize()


@dataclass
class JackServer:
    name: str
    period: int
    process: subprocess.Popen


@pytest.fixture(scope="session")
def jack_server():
    """A private JACK server (dummy driver, 48 kHz, :data:`PERIOD` frames); skipped with what to install."""
    try:
        import jack  # noqa: F401
    except (ImportError, OSError) as exc:
        pytest.skip(f"JACK-Client or libjack missing ({exc}): pip install JACK-Client; apt-get install jackd2")
    if shutil.which("jackd") is None:
        pytest.skip("no JACK server: apt-get install jackd2 (the tests start their own 'jackd -n NAME -d dummy')")
    name = f"sbtest{os.getpid()}"
    env = dict(os.environ, JACK_NO_AUDIO_RESERVATION="1")
    proc = subprocess.Popen(["jackd", "-n", name, "--no-realtime", "-d", "dummy", "-r", "48000", "-p", str(PERIOD)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    before = os.environ.get("JACK_DEFAULT_SERVER")
    try:
        deadline = time.monotonic() + 10
        while not _server_running(name):
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.skip("jackd could not start")
            time.sleep(0.1)
        make_realtime(proc.pid, 75)  # as jackd -R would run: the server above its clients
        os.environ["JACK_DEFAULT_SERVER"] = name
        _reinit_portaudio()
        yield JackServer(name, PERIOD, proc)
    finally:
        # PortAudio must let go of the server before it stops, or it aborts at exit
        import sys

        sd = sys.modules.get("sounddevice")
        if sd is not None:
            while sd._initialized:
                sd._terminate()
        if before is None:
            os.environ.pop("JACK_DEFAULT_SERVER", None)
        else:
            os.environ["JACK_DEFAULT_SERVER"] = before
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
        if sd is not None:
            sd._initialize()

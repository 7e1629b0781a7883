"""A JACK server with the dummy driver for the real-time tests (started and stopped by the tests)."""

import os
import shutil
import subprocess
import time

import pytest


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


def _server_running():
    try:
        import jack

        c = jack.Client("sb-probe", no_start_server=True)
        c.close()
        return True
    except Exception:  # noqa: BLE001 - any failure means no usable server
        return False


@pytest.fixture(scope="session")
def jack_server():
    """A running JACK server (dummy driver, 48 kHz, 128 frames); skipped with what to install."""
    try:
        import jack  # noqa: F401
    except (ImportError, OSError) as exc:
        pytest.skip(f"JACK-Client or libjack missing ({exc}): pip install JACK-Client; apt-get install jackd2")
    if _server_running():
        yield None
        return
    if shutil.which("jackd") is None:
        pytest.skip("no JACK server: apt-get install jackd2 (the tests start 'jackd --no-realtime -d dummy')")
    env = dict(os.environ, JACK_NO_AUDIO_RESERVATION="1")
    proc = subprocess.Popen(["jackd", "--no-realtime", "-d", "dummy", "-r", "48000", "-p", os.environ.get("SB_JACK_PERIOD", "256")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not _server_running():
        if proc.poll() is not None:
            pytest.skip("jackd could not start")
        time.sleep(0.1)
    make_realtime(proc.pid, 75)  # as jackd -R would run: the server above its clients
    try:
        yield proc
    finally:
        # PortAudio must let go of the server before it stops, or it aborts at exit
        import sys

        sd = sys.modules.get("sounddevice")
        if sd is not None:
            while sd._initialized:
                sd._terminate()
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()

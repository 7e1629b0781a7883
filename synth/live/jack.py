"""A private JACK server for tests and benchmarks (the dummy driver: no sound card needed).

:func:`start_private_server` starts ``jackd -n NAME`` under a name of its own (never a
server that is already running, whatever its period) and points this process and its
children at it through ``JACK_DEFAULT_SERVER``; :func:`make_realtime` gives a process's
threads SCHED_FIFO where permitted, as ``jackd -R`` gives its clients.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time


#: how to get one libjack: python-rtmidi's wheel bundles a libjack of its own
ONE_LIBJACK_FIX = ("apt-get install libjack-jackd2-dev libasound2-dev && "
                   "pip install --no-binary python-rtmidi --force-reinstall --no-deps python-rtmidi")


def libjack_copies(maps="/proc/self/maps") -> list:
    """The distinct libjack files mapped into this process (Linux; empty where there is no /proc).

    PortAudio (sounddevice) loads the system's libjack; python-rtmidi's wheel brings its own
    (``python_rtmidi.libs/libjack-*.so`` or a folder of that stem), so MIDI over JACK then runs two JACK clients from two
    copies of the library. Built from source (:data:`ONE_LIBJACK_FIX`), rtmidi links the system's.
    """
    try:
        with open(maps) as fh:
            paths = {line.split()[-1] for line in fh if len(line.split()) >= 6}
    except OSError:
        return []
    return sorted(p for p in paths if os.path.basename(p).startswith("libjack"))


def rtmidi_bundles_libjack() -> bool:
    """Whether the installed python-rtmidi carries a libjack of its own (a wheel) rather than
    linking the system's (built from source)."""
    try:
        import importlib.util

        spec = importlib.util.find_spec("rtmidi")
    except (ImportError, ValueError):
        return False
    if spec is None or not spec.origin:
        return False
    import glob

    site = os.path.dirname(os.path.dirname(spec.origin))
    # the wheel's repaired libraries: python_rtmidi.libs/ (or a folder of that stem)
    return bool(glob.glob(os.path.join(glob.escape(site), "python_rtmidi*", "libjack*")))


class JackUnavailable(RuntimeError):
    """No JACK server can be started here; the message says what to install."""


def make_realtime(pid, priority=60) -> bool:
    """SCHED_FIFO for every thread of a process, where permitted; returns whether it worked."""
    ok = True
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            os.sched_setscheduler(int(task), os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            ok = False
    return ok


def server_running(name) -> bool:
    try:
        import jack

        jack.Client("sb-probe", no_start_server=True, servername=name).close()
        return True
    except Exception:  # noqa: BLE001 - any failure means no usable server
        return False


def reinit_portaudio() -> None:
    """Make PortAudio enumerate JACK again (it did so when sounddevice was imported)."""
    sd = sys.modules.get("sounddevice")
    if sd is not None:
        while sd._initialized:
            sd._terminate()
        sd._initialize()


class PrivateServer:
    """``jackd -n NAME -d dummy`` at ``rate`` Hz and ``period`` frames, real-time where permitted."""

    def __init__(self, period=256, rate=48000, name=None, priority=75):
        if shutil.which("jackd") is None:
            raise JackUnavailable("no JACK server: apt-get install jackd2")
        try:
            import jack  # noqa: F401
        except (ImportError, OSError) as exc:
            raise JackUnavailable(f"JACK-Client or libjack missing ({exc}): pip install JACK-Client") from None
        self.name = name or f"sb{os.getpid()}p{period}"
        self.period, self.rate, self.priority = period, rate, priority
        self.process = None
        self._env_before = None

    def start(self):
        env = dict(os.environ, JACK_NO_AUDIO_RESERVATION="1")
        self.process = subprocess.Popen(["jackd", "-n", self.name, "--no-realtime", "-d", "dummy", "-r",
                                         str(self.rate), "-p", str(self.period)],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        deadline = time.monotonic() + 10
        while not server_running(self.name):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise JackUnavailable("jackd could not start")
            time.sleep(0.1)
        self.realtime = make_realtime(self.process.pid, self.priority)
        self._env_before = os.environ.get("JACK_DEFAULT_SERVER")
        os.environ["JACK_DEFAULT_SERVER"] = self.name
        reinit_portaudio()
        return self

    def stop(self):
        sd = sys.modules.get("sounddevice")
        if sd is not None:  # PortAudio must let go of the server before it stops
            while sd._initialized:
                sd._terminate()
        if self._env_before is None:
            os.environ.pop("JACK_DEFAULT_SERVER", None)
        else:
            os.environ["JACK_DEFAULT_SERVER"] = self._env_before
        if self.process is not None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
            self.process = None
        if sd is not None:
            sd._initialize()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


_CLIENT_NAME = None  # PortAudio keeps the pointer: the buffer lives as long as the process


def set_portaudio_client_name(name: str) -> bool:
    """Name the JACK client PortAudio opens (``PaJack_SetClientName``; a session manager's client id).
    PortAudio reads it when it initialises, so this must come before sounddevice is imported; returns
    False where PortAudio has no JACK host API or was already initialised."""
    global _CLIENT_NAME
    import ctypes
    import ctypes.util
    import sys

    if "sounddevice" in sys.modules:
        return False
    path = ctypes.util.find_library("portaudio")
    if path is None:
        return False
    try:
        lib = ctypes.CDLL(path)
        setter = lib.PaJack_SetClientName
    except (OSError, AttributeError):
        return False
    setter.argtypes = [ctypes.c_char_p]
    _CLIENT_NAME = ctypes.create_string_buffer(name.encode()[:63])
    return setter(_CLIENT_NAME) == 0

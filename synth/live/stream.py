"""Real-time audio: a compiled PortAudio callback that never waits on Python.

A Python audio callback needs the GIL, so another busy Python thread (a GUI,
a flood of OSC messages, the garbage collector) makes it wait about a switch
interval, and the audio drops out. Here the callback is a Numba ``cfunc``
(:mod:`singingbowl.synth.callback`, the instrument's one compiled entry) handed to PortAudio itself (through sounddevice's PortAudio binding): it
finds the instrument's arrays through a table of addresses passed as
PortAudio's ``userData``, runs :func:`singingbowl.synth.block.render_block`, and returns.
It takes no lock, allocates nothing, and does not touch the interpreter.
Control threads talk to it only through the command ring
(:meth:`singingbowl.synth.pool.VoicePool.post`).
"""

from __future__ import annotations

import logging
import os
import threading
import time

from ..callback import compiled_callback
from ..commands import S_BLOCKS, S_CALLBACK_TID, S_XRUNS
# the table of the arrays' addresses that the callback reads (address_table and check_unpacked re-exported)
from ..table import N_ARRAYS, SLOTS, TABLE_LEN, address_table, check_unpacked  # noqa: F401
from .quiet import quiet_stderr

log = logging.getLogger("singingbowl.stream")
#: the longest a stop waits for PortAudio, s: with its server gone, Pa_StopStream waits for buffers that never
#: play (it hung for good when JACK quit under play)
STOP_TIMEOUT_S = 2.0
#: no block rendered for this long (and at least 20 periods): the stream's server is gone, s
LOST_AFTER_S = 1.0

PA_FLOAT32 = 0x1
PA_CLIP_OFF = 0x1

#: the compiled callback (:mod:`singingbowl.synth.callback`): PortAudio calls it, and the instrument's
#: offline renders too (:meth:`singingbowl.synth.pool.VoicePool.render`)
_callback = compiled_callback()


class AudioUnavailable(RuntimeError):
    """No way to play sound here; the message says what to install or start."""


def load_portaudio():
    """sounddevice's PortAudio binding ``(ffi, lib)``, or :class:`AudioUnavailable`."""
    try:
        with quiet_stderr():
            import sounddevice as sd
    except OSError:
        raise AudioUnavailable("PortAudio is not installed: install it (Debian/Ubuntu: "
                               "apt-get install libportaudio2; macOS: brew install portaudio)") from None
    except ImportError:
        raise AudioUnavailable("the sounddevice package is missing: pip install sounddevice") from None
    return sd, sd._ffi, sd._lib


def rescan_devices() -> None:
    """PortAudio started again, so that it sees the devices and servers there now (a JACK server started
    after it was): only while no stream of this process is open."""
    sd, _, _ = load_portaudio()
    with quiet_stderr():
        sd._terminate()
        sd._initialize()


def find_device(name, hostapi):
    """The index of the output device called ``name`` on the host API ``hostapi`` (PortAudio's names), or
    None."""
    sd, _, _ = load_portaudio()
    with quiet_stderr():
        apis = sd.query_hostapis()
        for d in sd.query_devices():
            if d["name"] == name and apis[d["hostapi"]]["name"] == hostapi and d["max_output_channels"] > 0:
                return int(d["index"])
    return None


JACK_HOSTAPI = "JACK Audio Connection Kit"  # PortAudio's name for its JACK host API


def jack_output_device(sd):
    """PortAudio's JACK output device when a JACK server is running (its host API lists devices only then),
    else None. The default output where there is one: PortAudio's own default is its first host API's
    (ALSA's), and where ALSA's plugins are installed (Debian's libasound2-plugins, on most desktops) ALSA's
    ``default`` or ``jack`` PCM goes to the same server through a second client of its own, with its own
    buffer, under a name of its own (``python.P.<pid>``, not the session manager's client id)."""
    for api in sd.query_hostapis():
        if api["name"] == JACK_HOSTAPI and api["default_output_device"] >= 0:
            return int(api["default_output_device"])
    return None


def output_devices():
    """``[(index, name, host API, max output channels, default rate)]`` of the output devices."""
    sd, _, _ = load_portaudio()
    with quiet_stderr():
        apis = sd.query_hostapis()
        devices = sd.query_devices()
    rows = []
    for d in devices:
        if d["max_output_channels"] > 0:
            rows.append((d["index"], d["name"], apis[d["hostapi"]]["name"], d["max_output_channels"],
                         d["default_samplerate"]))
    return rows


class RealtimeStream:
    """A PortAudio output stream driven by the compiled callback.

    Parameters
    ----------
    pool : singingbowl.synth.pool.VoicePool
        The instrument; its ``max_block`` must be at least ``blocksize``.
    device : int or str, optional
        Output device index or (part of) its name; default: PortAudio's default.
    blocksize : int
        Frames per callback.
    latency : float or str, optional
        Suggested output latency, s, or "low"/"high".
    """

    def __init__(self, pool, device=None, blocksize=128, latency="low", realtime_priority=70):
        self.sd, self.ffi, self.lib = load_portaudio()
        if blocksize > pool.max_block:
            raise ValueError(f"blocksize {blocksize} is larger than the pool's max_block {pool.max_block}")
        self.pool = pool
        self.blocksize = int(blocksize)
        self.device = self._find_device(device)
        try:
            info = self.sd.query_devices(self.device)
        except (self.sd.PortAudioError, ValueError):
            raise AudioUnavailable(f"no output device {device!r} (see 'singingbowl devices' for the list)") from None
        if info["max_output_channels"] < pool.n_channels:
            raise AudioUnavailable(f"device {info['name']!r} has {info['max_output_channels']} output channels, "
                                   f"the instrument needs {pool.n_channels}")
        self._identity = {"name": info["name"], "hostapi": self.sd.query_hostapis(info["hostapi"])["name"]}
        if latency in ("low", "high"):
            latency = info["default_low_output_latency" if latency == "low" else "default_high_output_latency"]
        self.latency = float(latency)
        self.table = address_table(pool)  # kept alive with the stream
        self._stream = None
        self.realtime_priority = realtime_priority
        self.priority = "normal"
        self.stop_hung = False  # a stop that PortAudio did not finish within STOP_TIMEOUT_S
        self._blocks_seen, self._blocks_at = -1, time.monotonic()
        self.lost_after_s = max(LOST_AFTER_S, 20.0 * self.blocksize / pool.sample_rate)

    def device_identity(self) -> dict:
        """``{"name", "hostapi"}`` of the device this stream plays on (PortAudio's names, as it opened)."""
        return dict(self._identity)

    def _find_device(self, device):
        sd = self.sd
        try:
            if device is None:
                jack = jack_output_device(sd)
                if jack is not None:
                    return jack
                index = sd.default.device[1]
                if index is None or index < 0:
                    index = sd.query_devices(kind="output")["index"]
                return int(index)
            if isinstance(device, str) and not device.isdigit():
                for d in sd.query_devices():
                    if device.lower() in d["name"].lower() and d["max_output_channels"] > 0:
                        return int(d["index"])
                raise AudioUnavailable(f"no output device matches {device!r} (see 'singingbowl devices')")
            return int(device)
        except sd.PortAudioError:
            raise AudioUnavailable("no audio output device: connect a sound card or start a JACK server "
                                   "(jackd -d dummy -r 48000 -p 128 works without one)") from None

    def start(self):
        ffi, lib = self.ffi, self.lib
        params = ffi.new("PaStreamParameters *")
        params.device = self.device
        params.channelCount = self.pool.n_channels
        params.sampleFormat = PA_FLOAT32
        params.suggestedLatency = self.latency
        params.hostApiSpecificStreamInfo = ffi.NULL
        stream = ffi.new("PaStream **")
        callback = ffi.cast("PaStreamCallback *", _callback.address)
        user = ffi.cast("void *", int(self.table.ctypes.data))
        err = lib.Pa_OpenStream(stream, ffi.NULL, params, self.pool.sample_rate, self.blocksize, PA_CLIP_OFF,
                                callback, user)
        if err < 0:
            raise AudioUnavailable(f"cannot open the output stream: {ffi.string(lib.Pa_GetErrorText(err)).decode()}")
        self._stream = stream[0]
        self._keep = (callback, user, params)
        err = lib.Pa_StartStream(self._stream)
        if err < 0:
            lib.Pa_CloseStream(self._stream)
            self._stream = None
            raise AudioUnavailable(f"cannot start the output stream: {ffi.string(lib.Pa_GetErrorText(err)).decode()}")
        self._blocks_seen, self._blocks_at = int(self.pool.stats[S_BLOCKS]), time.monotonic()
        self._raise_priority()
        return self

    def silent_for(self) -> float:
        """Seconds since the callback last rendered a block, as seen by the calls of this method (call it
        a few times a second): 0 while blocks come."""
        now = time.monotonic()
        blocks = int(self.pool.stats[S_BLOCKS])
        if blocks != self._blocks_seen:
            self._blocks_seen, self._blocks_at = blocks, now
        return now - self._blocks_at

    def lost(self) -> bool:
        """Whether the stream's server has gone away: no block for :attr:`lost_after_s` (JACK quit or
        restarted; a running stream renders a block every period)."""
        return self._stream is not None and self.silent_for() > self.lost_after_s

    def _raise_priority(self):
        """Give the callback's thread real-time priority where the system allows
        (as JACK does with -R): SCHED_FIFO, else a high nice value, else none."""
        if not self.realtime_priority:
            return
        deadline = time.monotonic() + 1.0
        while self.pool.stats[S_CALLBACK_TID] == 0 and time.monotonic() < deadline:
            time.sleep(0.005)
        tid = int(self.pool.stats[S_CALLBACK_TID])
        if tid <= 0:
            return
        try:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(int(self.realtime_priority)))
            self.priority = f"SCHED_FIFO {int(self.realtime_priority)}"
            return
        except (OSError, AttributeError):
            pass
        try:
            os.setpriority(os.PRIO_PROCESS, tid, -15)
            self.priority = "nice -15"
        except (OSError, AttributeError):
            log.info("no permission to raise the audio thread's priority: it runs at normal priority")

    @property
    def xruns(self) -> int:
        return int(self.pool.stats[S_XRUNS])

    def cpu_load(self) -> float:
        """PortAudio's estimate of the callback's share of the available time (0 to 1)."""
        return float(self.lib.Pa_GetStreamCpuLoad(self._stream)) if self._stream is not None else 0.0

    def output_latency(self) -> float:
        info = self.lib.Pa_GetStreamInfo(self._stream)
        return float(info.outputLatency) if info != self.ffi.NULL else float("nan")

    def stop(self, timeout_s: float = STOP_TIMEOUT_S, abort: bool = False, close: bool = True) -> bool:
        """Stop and close the stream, waiting at most ``timeout_s``; whether PortAudio returned in time.

        The calls run on a thread of their own: with the server gone, ``Pa_StopStream`` can wait for good
        (it waits for buffers to play) and so can closing a JACK client. ``abort`` (a lost server) drops the
        buffers instead (``Pa_AbortStream``); ``close=False`` leaves the stream open (a JACK client of a
        server that is gone cannot be closed: PortAudio's assertion ends the process). When the bound is hit the calls are left on their thread,
        :attr:`stop_hung` is set, and the caller should exit without PortAudio's own clean-up
        (``os._exit``), which would wait for them too."""
        if self._stream is None:
            return True
        stream, self._stream = self._stream, None
        lib = self.lib
        done = threading.Event()

        def close():
            (lib.Pa_AbortStream if abort else lib.Pa_StopStream)(stream)
            if close:
                lib.Pa_CloseStream(stream)
            done.set()

        threading.Thread(target=close, name="singingbowl-stop", daemon=True).start()
        if done.wait(timeout_s):
            return True
        self.stop_hung = True
        log.warning("PortAudio did not stop the stream within %.1f s (its server is gone?)", timeout_s)
        return False

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

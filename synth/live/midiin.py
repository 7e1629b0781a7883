"""Live MIDI input from a port (python-rtmidi, any backend: ALSA, or JACK MIDI where there is no ALSA
sequencer) through the compiled MIDI map of :mod:`singingbowl.synth.midi`."""

from __future__ import annotations

import logging
import threading
import time

from ..midi import MidiMapper
from .quiet import quiet_stderr

log = logging.getLogger("singingbowl.midi")

_APIS = {"jack": "UNIX_JACK", "alsa": "LINUX_ALSA"}


def _rtmidi(api):
    try:
        import rtmidi
    except ImportError:
        raise OSError("python-rtmidi is missing: pip install python-rtmidi") from None
    if api == "auto":
        apis = rtmidi.get_compiled_api()
        for choice in (rtmidi.API_LINUX_ALSA, rtmidi.API_UNIX_JACK, rtmidi.API_MACOSX_CORE, rtmidi.API_WINDOWS_MM):
            if choice in apis:
                try:
                    with quiet_stderr():  # ALSA's "cannot open /dev/snd/seq", JACK's "cannot connect"
                        probe = rtmidi.MidiIn(rtapi=choice)
                        probe.delete()
                    return rtmidi, choice
                except rtmidi.SystemError:
                    continue
        raise OSError("no MIDI backend works here (no ALSA sequencer, no JACK server): try --midi-api jack "
                      "with a running JACK server")
    return rtmidi, getattr(rtmidi, "API_" + _APIS[api])


def input_port_names(api="auto") -> list:
    rtmidi, rtapi = _rtmidi(api)
    with quiet_stderr():
        midi_in = rtmidi.MidiIn(rtapi=rtapi)
    try:
        return midi_in.get_ports()
    finally:
        midi_in.delete()


#: messages rtmidi's own input queue holds (a burst of this many in one period arrives whole)
RTMIDI_QUEUE = 16384
POLL_S = 0.0005  # how long the MIDI thread sleeps when rtmidi's queue is empty


class MidiInput:
    """Live MIDI input (python-rtmidi) feeding a :class:`singingbowl.synth.processor.Processor`
    through the compiled map (:class:`MidiMapper`).

    No Python runs on rtmidi's thread (with the JACK backend, JACK's process
    thread): rtmidi keeps what arrives in its own queue (:data:`RTMIDI_QUEUE`
    messages) and the MIDI thread polls it, maps each message and posts its
    commands. A queue overflow is counted (``dropped``, from rtmidi's error
    report); malformed messages are ignored and counted, never raised.
    """

    def __init__(self, processor, mapping=None, port=None, virtual=None, api="auto"):
        self.processor = processor
        self.mapper = MidiMapper(processor, mapping, live=True)
        self.malformed = 0
        self.dropped = 0  # messages rtmidi's queue had no room for
        self._stop = threading.Event()
        self._thread = None
        rtmidi, rtapi = _rtmidi(api)
        try:
            with quiet_stderr():
                self.midi_in = rtmidi.MidiIn(rtapi=rtapi, name="singingbowl", queue_size_limit=RTMIDI_QUEUE)
        except rtmidi.SystemError as exc:
            raise OSError(f"MIDI: cannot open the {api} backend: {exc}") from None
        self.midi_in.ignore_types(sysex=True, timing=True, active_sense=True)
        self.midi_in.set_error_callback(self._error)
        if virtual:
            self.midi_in.open_virtual_port(virtual)
            self.port_name = virtual
        else:
            ports = self.midi_in.get_ports()
            match = [i for i, name in enumerate(ports) if port and port.lower() in name.lower()]
            if not match:
                raise OSError(f"MIDI: no input port matches {port!r} (ports: {', '.join(ports) or 'none'})")
            self.midi_in.open_port(match[0])
            self.port_name = ports[match[0]]

    def _error(self, kind, text, data=None):
        # rtmidi reports a full queue ("message queue limit reached") through here
        if "limit" in str(text).lower():
            self.dropped += 1
        self.mapper._log.warning("input", f"rtmidi: {text}")

    def summary(self) -> str:
        """The counts a performer reads: mapped, ignored by kind, malformed, dropped."""
        kinds = ", ".join(f"{n} {k}" for k, n in self.mapper.ignored_kinds.items())
        text = f"midi {self.handled} ok / {self.ignored} ignored" + (f" ({kinds})" if kinds else "")
        if self.malformed:
            text += f", {self.malformed} malformed"
        return text + (f", {self.dropped} dropped" if self.dropped else "")

    @property
    def handled(self) -> int:
        """Messages mapped (not ignored)."""
        return self.mapper.events - self.mapper.ignored

    @property
    def ignored(self) -> int:
        return self.mapper.ignored + self.malformed

    def _work(self):
        get = self.midi_in.get_message
        while not self._stop.is_set():
            item = get()
            if item is None:
                time.sleep(POLL_S)
                continue
            self.handle_bytes(item[0])

    def handle_bytes(self, raw) -> None:
        """Map and post one message's bytes (the MIDI thread; tests call it too)."""
        if not raw or not 0x80 <= raw[0] < 0xF0 or len(raw) > 3 or any(not 0 <= b < 128 for b in raw[1:]):
            if raw and raw[0] >= 0xF0:
                return  # system messages: nothing to map
            self.malformed += 1
            self.mapper._log.warning("malformed", f"message {list(raw)[:8]} ignored")
            return
        try:
            self.mapper.feed(raw[0], raw[1] if len(raw) > 1 else 0, raw[2] if len(raw) > 2 else 0)
        except Exception:  # never let a message stop the MIDI thread
            self.malformed += 1
            log.exception("MIDI %s ignored after an unexpected error", list(raw))

    def start(self):
        self._thread = threading.Thread(target=self._work, name="singingbowl-midi", daemon=True)
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.midi_in.close_port()
        self.midi_in.delete()

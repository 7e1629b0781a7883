"""OSC control over UDP (python-osc), in the address space of :mod:`singingbowl.synth.control`.

One server thread handles the packets one after another, in the order they
arrive (no thread per packet), and turns each message into commands for the
voice pool. A bad message (unknown address, wrong type, missing argument,
value out of range, unknown preset) is logged and ignored; a malformed packet
is logged and counted. Nothing an OSC client sends can stop the server or
reach the audio thread other than as a validated command.
"""

from __future__ import annotations

import logging
import threading

from pythonosc import osc_packet
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_server import BlockingOSCUDPServer

from singingbowl import PresetError

from .control import ControlError

log = logging.getLogger("singingbowl.osc")


class _CountingDispatcher(Dispatcher):
    """A dispatcher that reports malformed packets instead of dropping them silently."""

    def __init__(self, owner):
        super().__init__()
        self.owner = owner

    def call_handlers_for_packet(self, data, client_address):
        try:
            packet = osc_packet.OscPacket(data)
        except osc_packet.ParseError as exc:
            self.owner.malformed += 1
            log.warning("OSC: malformed packet of %d bytes from %s ignored: %s", len(data), client_address[0], exc)
            return []
        for timed in packet.messages:  # bundles are applied at once, in order
            self.owner.handle(timed.message.address, timed.message.params)
        return []


class _Server(BlockingOSCUDPServer):
    """The UDP server, counting the datagrams that are not OSC at all."""

    def __init__(self, address, dispatcher, owner):
        self.owner = owner
        super().__init__(address, dispatcher)

    def verify_request(self, request, client_address):
        ok = super().verify_request(request, client_address)
        if not ok:
            self.owner.malformed += 1
            log.warning("OSC: a datagram from %s that is not OSC was ignored", client_address[0])
        return ok


class OscControl:
    """An OSC server that controls a :class:`singingbowl.synth.processor.Processor`.

    Parameters
    ----------
    processor : singingbowl.synth.processor.Processor
        The instrument (prepared); every message goes through its ``send``.
    host : str
        Address to listen on (default loopback only).
    port : int
        UDP port (0: any free port; see :attr:`port`).
    """

    def __init__(self, processor, host="127.0.0.1", port=9000):
        self.processor = processor
        self.received = 0
        self.applied = 0
        self.ignored = 0
        self.malformed = 0
        self._dispatcher = _CountingDispatcher(self)
        try:
            self.server = _Server((host, port), self._dispatcher, self)
        except OSError as exc:
            raise OSError(f"OSC: cannot listen on {host}:{port}: {exc.strerror}") from None
        self.host, self.port = self.server.server_address[:2]
        self._thread = None

    def handle(self, address, args) -> bool:
        """Validate and apply one message; returns whether it was applied."""
        self.received += 1
        try:
            self.processor.send(address, *args)
        except (ControlError, PresetError, ValueError) as exc:
            self.ignored += 1
            log.warning("OSC %s %s ignored: %s", address, list(args), exc)
            return False
        except Exception:  # never let a message stop the server
            self.ignored += 1
            log.exception("OSC %s ignored after an unexpected error", address)
            return False
        self.applied += 1
        return True

    def start(self):
        self._thread = threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.05},
                                        name="singingbowl-osc", daemon=True)
        self._thread.start()
        log.info("OSC listening on %s:%d", self.host, self.port)
        return self

    def stop(self):
        self.server.shutdown()
        self.server.server_close()
        if self._thread is not None:
            self._thread.join(timeout=2)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

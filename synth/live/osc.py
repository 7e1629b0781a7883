"""OSC control over UDP, in the address space of :mod:`singingbowl.synth.control`.

Every datagram is hostile: a control surface on a shared network is a real
client. Two threads:

- the **receiver** reads datagrams of up to 64 kB from the socket, parses each
  with the bounded parser of :mod:`singingbowl.synth.live.oscwire` (it cannot loop
  or recurse without bound, and never raises) and queues its messages;
- the **control worker** applies the queued messages to the instrument in the
  order they arrived (``Processor.send``): a preset load (which reads a file)
  happens here, so it never holds up the receiver, and the audio thread only
  ever sees validated commands through the lock-free ring.

Nothing escapes either thread: every rejected datagram or message is counted
by reason (:attr:`OscControl.rejected`), and logged at most once per reason per
second with the count since the last line. Preset names over the network are
names in the factory bank or the user folder, never paths
(:mod:`singingbowl.synth.control`).
"""

from __future__ import annotations

import logging
import queue
import socket
import sys
import threading
import time
from collections import Counter

from singingbowl import PresetError

from ..control import ControlError
from ..ratelog import RateLimitedLog
from .oscwire import MAX_DATAGRAM, OscParseError, parse_datagram

log = logging.getLogger("singingbowl.osc")

QUEUE_LIMIT = 65536  # messages waiting for the control worker; more are dropped and counted


def apply_message(processor, address, args, reject) -> bool:
    """Validate and apply one control message (OSC's, the panel's) through ``processor.send``; what is
    refused goes to ``reject(reason, text)`` (reasons: ``bad_preset``, ``bad_message``, ``internal_error``)
    and never raises. Returns whether it was applied."""
    try:
        processor.send(address, *args)
    except PresetError as exc:
        reject("bad_preset", f"{address} {list(args)!r} ignored: {exc}")
        return False
    except (ControlError, ValueError, TypeError) as exc:
        reject("bad_message", f"{address} {list(args)!r} ignored: {exc}")
        return False
    except Exception as exc:  # noqa: BLE001 - never let a message stop the thread that applies it
        reject("internal_error", f"{address} ignored after an unexpected error: {exc!r}")
        return False
    return True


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
        self.received = 0  # messages parsed from datagrams
        self.applied = 0
        self.superseded = 0  # preset loads skipped: a later load of the same voice came before they ran
        self.socket_drops = 0  # datagrams the kernel dropped (the socket's buffer was full), where it says
        self.rejected = Counter()  # reason -> datagrams or messages refused
        self._log = RateLimitedLog(log, "OSC")
        try:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * MAX_DATAGRAM)
            self._overflow_counted = _count_socket_drops(self.sock)
            self.sock.bind((host, port))
        except OSError as exc:
            raise OSError(f"OSC: cannot listen on {host}:{port}: {exc.strerror}") from None
        self.sock.settimeout(0.05)
        self.host, self.port = self.sock.getsockname()[:2]
        self._queue = queue.SimpleQueue()
        self._stop = threading.Event()
        self._threads = []

    # -- counters (the names of earlier versions) ------------------------------
    @property
    def ignored(self) -> int:
        """Messages that were parsed but not applied."""
        return sum(n for r, n in self.rejected.items() if r in MESSAGE_REASONS)

    @property
    def malformed(self) -> int:
        """Datagrams that were not valid OSC."""
        return sum(n for r, n in self.rejected.items() if r not in MESSAGE_REASONS)

    def _reject(self, reason, text):
        self.rejected[reason] += 1
        self._log.warning(reason, text)

    # -- the two threads ---------------------------------------------------------
    def handle_datagram(self, data: bytes, sender="?") -> None:
        """Parse one datagram and queue its messages (the receiver's work; never raises)."""
        try:
            messages = parse_datagram(data)
        except OscParseError as exc:
            self._reject(exc.reason, f"{len(data)}-byte datagram from {sender} ignored: {exc}")
            return
        except Exception as exc:  # noqa: BLE001 - a parser bug must not stop the receiver
            self._reject("internal_error", f"{len(data)}-byte datagram from {sender}: {exc!r}")
            return
        for address, args in messages:
            if self._queue.qsize() >= QUEUE_LIMIT:
                self._reject("queue_full", f"{address} from {sender} dropped: the control worker is behind")
                continue
            self._queue.put((address, args))

    def handle(self, address, args) -> bool:
        """Validate and apply one message (the control worker's work); returns whether it was applied."""
        self.received += 1
        if apply_message(self.processor, address, args, self._reject):
            self.applied += 1
            return True
        return False

    def summary(self) -> str:
        """The counts a performer reads: applied, refused (messages and whole datagrams), superseded, dropped."""
        text = f"osc {self.applied} ok / {self.ignored} refused, {self.malformed} datagrams refused"
        if self.superseded:
            text += f", {self.superseded} loads superseded"
        dropped = self.socket_drops + self.rejected.get("queue_full", 0)
        return text + (f", {dropped} dropped" if dropped else "")

    def _recv(self):
        if not self._overflow_counted:
            return self.sock.recvfrom(MAX_DATAGRAM + 1)
        data, ancillary, _, sender = self.sock.recvmsg(MAX_DATAGRAM + 1, socket.CMSG_SPACE(4))
        for level, kind, payload in ancillary:
            if level == socket.SOL_SOCKET and kind == _SO_RXQ_OVFL and len(payload) >= 4:
                self.socket_drops = int.from_bytes(payload[:4], sys.byteorder)  # the kernel's running count
        return data, sender

    def _receive(self):
        while not self._stop.is_set():
            try:
                data, sender = self._recv()
            except socket.timeout:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            self.handle_datagram(data, sender[0])

    def _work(self):
        while True:
            batch = [self._queue.get()]
            while len(batch) < WORK_BATCH and not self._queue.empty():
                batch.append(self._queue.get_nowait())  # what waits now: loads superseded in it are skipped
            todo = coalesce_loads(batch)
            self.superseded += len(batch) - len(todo)
            for item in todo:
                if item is None:
                    return
                self.handle(*item)

    def start(self):
        self._threads = [threading.Thread(target=self._receive, name="singingbowl-osc", daemon=True),
                         threading.Thread(target=self._work, name="singingbowl-osc-worker", daemon=True)]
        for t in self._threads:
            t.start()
        log.info("OSC listening on %s:%d", self.host, self.port)
        return self

    def drain(self) -> int:
        """Apply, in this thread, every message waiting for the control worker (for a host that runs no
        worker, and for tests); returns how many were applied."""
        applied = 0
        while not self._queue.empty():
            item = self._queue.get_nowait()
            if item is not None and self.handle(*item):
                applied += 1
        return applied

    def wait_idle(self, timeout=5.0) -> bool:
        """Wait until every queued message has been handled (for tests and hosts)."""
        deadline = time.monotonic() + timeout
        while not self._queue.empty() and time.monotonic() < deadline:
            time.sleep(0.005)
        return self._queue.empty()

    def stop(self):
        self._stop.set()
        self._queue.put(None)
        for t in self._threads:
            t.join(timeout=2)
        self.sock.close()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


WORK_BATCH = 4096  # messages the control worker takes from its queue at a time
_SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)  # Linux: the count of datagrams the socket dropped


def _count_socket_drops(sock) -> bool:
    """Ask the kernel to report, with each datagram, how many it dropped (Linux); False elsewhere."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
        return hasattr(sock, "recvmsg")
    except OSError:
        return False


def coalesce_loads(batch):
    """``batch`` without the preset loads that a later load of the same voice supersedes with
    nothing for that voice between them (the newest wins): a flood of preset changes costs one
    load per voice, and the presses, strikes and force changes behind it do not wait for the rest."""
    keep = [True] * len(batch)
    last_load = {}  # voice token -> index of its latest load not yet followed by another message
    for i, item in enumerate(batch):
        if item is None:
            continue
        parts = item[0].split("/")
        if len(parts) != 4 or parts[1] != "bowl":
            if item[0] == "/panic":
                last_load.clear()
            continue
        voice = parts[2]
        if parts[3] in ("preset", "puja"):
            if voice in last_load and voice != "*" and parts[3] == "preset":
                keep[last_load[voice]] = False
            last_load[voice] = i
        else:
            last_load.pop(voice, None)
            if voice == "*":
                last_load.clear()
    return [item for item, k in zip(batch, keep) if k]


#: reasons that concern a parsed message (the others concern a whole datagram)
MESSAGE_REASONS = {"bad_message", "bad_preset", "queue_full", "internal_error"}

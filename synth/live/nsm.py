"""Session management under NSM (the New Session Manager, and the Non Session Manager before it).

When ``NSM_URL`` is set (``osc.udp://HOST:PORT/``), ``play`` is a session client as the NSM API
(version 1.1, https://new-session-manager.jackaudio.org/api/) describes:

- it announces itself from the socket it listens on: ``/nsm/server/announce`` s:application name,
  s:capabilities, s:executable, i:API major 1, i:API minor 1, i:pid;
- it opens no JACK client before the server's ``/nsm/client/open`` s:path s:display name s:client id:
  the client id is its JACK client name, and ``path`` the folder of its files (``state.json``: the presets,
  every parameter and the MIDI map), read if it is there; it answers ``/reply "/nsm/client/open" "..."``
  or ``/error "/nsm/client/open" i:code "..."``;
- ``/nsm/client/save`` writes the state (through a temporary file, renamed) and answers ``/reply``;
- the server ends it with SIGTERM, which ``play`` takes as the end of the performance.

Every datagram is parsed by the instrument's strict OSC parser; anything else than the messages above
is ignored and counted. No NSM server is packaged here: ``tests/test_nsm.py`` runs one of its own that
follows the documented protocol.
"""

from __future__ import annotations

import json
import logging
import os
import socket
import threading
import time
from pathlib import Path
from urllib.parse import urlparse

from ..ratelog import RateLimitedLog

log = logging.getLogger("singingbowl.nsm")

API_MAJOR, API_MINOR = 1, 1
ERR_GENERAL, ERR_NO_SUCH_FILE = -1, -5
STATE_FILE = "state.json"


class NsmError(RuntimeError):
    """The session manager cannot be reached or did not open a session."""


def _message(address, *args) -> bytes:
    from pythonosc.osc_message_builder import OscMessageBuilder

    b = OscMessageBuilder(address=address)
    for a in args:
        b.add_arg(a, "i" if isinstance(a, int) else "s")
    return b.build().dgram


def parse_url(url: str):
    """``(host, port)`` of an ``osc.udp://HOST:PORT/`` URL."""
    u = urlparse(url)
    if u.scheme != "osc.udp" or not u.hostname or not u.port:
        raise NsmError(f"NSM_URL {url!r}: expected osc.udp://HOST:PORT/")
    return u.hostname, u.port


class NsmClient:
    """One session client.

    Parameters
    ----------
    url : str
        The server's ``NSM_URL``.
    save : callable
        ``save(folder: Path)``: write the state into the session's folder.
    load : callable
        ``load(folder: Path)``: read it back (the folder may be new and empty).
    """

    def __init__(self, url, save, load, name="singingbowl", executable="singingbowl"):
        self.server = parse_url(url)
        self._save, self._load = save, load
        self.name, self.executable = name, executable
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1" if self.server[0] in ("127.0.0.1", "localhost") else "", 0))
        self.sock.settimeout(0.1)
        self.path = self.client_id = self.display_name = None
        self.opened = threading.Event()
        self.saves = 0
        self.ignored = 0
        self.server_name = None
        self._stop = threading.Event()
        self._thread = None
        self._log = RateLimitedLog(log, "NSM")

    def _send(self, address, *args):
        self.sock.sendto(_message(address, *args), self.server)

    def announce(self):
        self._send("/nsm/server/announce", self.name, ":", self.executable, API_MAJOR, API_MINOR, os.getpid())
        return self

    def start(self, timeout_s=10.0):
        """Announce, listen, and wait for the session to be opened (its client id names the JACK client)."""
        self._thread = threading.Thread(target=self._listen, name="singingbowl-nsm", daemon=True)
        self._thread.start()
        self.announce()
        if not self.opened.wait(timeout_s):
            raise NsmError(f"NSM: no /nsm/client/open from {self.server[0]}:{self.server[1]} within {timeout_s:g} s")
        return self

    def _listen(self):
        from .osc import OscParseError, parse_datagram

        while not self._stop.is_set():
            try:
                data, sender = self.sock.recvfrom(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            try:
                messages = parse_datagram(data)
            except OscParseError as exc:
                self.ignored += 1
                self._log.warning("malformed", f"datagram from {sender[0]} ignored: {exc}")
                continue
            for address, args in messages:
                try:
                    self._handle(address, list(args))
                except Exception as exc:  # noqa: BLE001 - a bad message never stops the session
                    self.ignored += 1
                    self._log.warning("bad_message", f"{address} ignored: {exc!r}")

    def _handle(self, address, args):
        if address == "/nsm/client/open" and len(args) >= 3 and all(isinstance(a, str) for a in args[:3]):
            path, display, client_id = args[:3]
            try:
                folder = Path(path)
                folder.mkdir(parents=True, exist_ok=True)
                self._load(folder)
            except Exception as exc:  # noqa: BLE001 - the server is told, not the console
                self._send("/error", "/nsm/client/open", ERR_GENERAL, f"cannot open {path}: {exc}")
                return
            self.path, self.display_name, self.client_id = path, display, client_id
            self._send("/reply", "/nsm/client/open", f"opened {client_id}")
            self.opened.set()
        elif address == "/nsm/client/save":
            if self.path is None:
                self._send("/error", "/nsm/client/save", ERR_GENERAL, "no session is open")
                return
            try:
                self._save(Path(self.path))
            except Exception as exc:  # noqa: BLE001
                self._send("/error", "/nsm/client/save", ERR_GENERAL, f"cannot save: {exc}")
                return
            self.saves += 1
            self._send("/reply", "/nsm/client/save", "saved")
        elif address == "/reply" and args and args[0] == "/nsm/server/announce":
            self.server_name = args[2] if len(args) > 2 else None
        elif address == "/error" and args and args[0] == "/nsm/server/announce":
            self._log.warning("refused", f"the session manager refused the announce: {args[1:]}")
        elif address in ("/nsm/client/session_is_loaded", "/nsm/client/show_optional_gui",
                         "/nsm/client/hide_optional_gui"):
            pass  # nothing to do: every state is loaded in open; no optional GUI
        else:
            self.ignored += 1

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.sock.close()


def write_state(folder: Path, processor, mapping) -> Path:
    """The session's ``state.json``: the instrument's presets and parameters (no vibration: a session
    opens at rest) and the MIDI map's settings; written through a temporary file."""
    from dataclasses import asdict

    state = {"instrument": processor.get_state(vibration=False),
             "midi_map": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(mapping).items()},
             "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    path = folder / STATE_FILE
    tmp = folder / (STATE_FILE + ".tmp")
    tmp.write_text(json.dumps(state, indent=1))
    os.replace(tmp, path)
    return path


def read_state(folder: Path):
    """``(instrument state, MidiMap)`` from the session's folder, or ``(None, None)`` for a new session;
    a file that cannot be used is an error naming it."""
    from ..midi import MidiMap

    path = folder / STATE_FILE
    if not path.exists():
        return None, None
    try:
        state = json.loads(path.read_text())
        table = dict(state["midi_map"])
        table["bank"] = tuple(table.get("bank", MidiMap().bank))
        return state["instrument"], MidiMap(**table).validate(str(path))
    except (ValueError, KeyError, TypeError) as exc:
        raise NsmError(f"{path}: cannot be read as a singingbowl session: {exc}") from None

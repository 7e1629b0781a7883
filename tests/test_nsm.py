"""``play`` under a session manager (NSM): announce, open, save, restore. No NSM server is packaged here:
this test runs a small one that follows the documented protocol (new-session-manager API 1.1)."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from singingbowl.synth.live.oscwire import parse_datagram
from singingbowl.synth.live.nsm import _message

pytestmark = pytest.mark.realtime


class Server:
    """The session manager's side: one UDP socket, messages in and out."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(30)
        self.url = f"osc.udp://127.0.0.1:{self.sock.getsockname()[1]}/"
        self.client = None

    def receive(self):
        data, sender = self.sock.recvfrom(65536)
        self.client = sender
        return parse_datagram(data)[0]

    def send(self, address, *args):
        self.sock.sendto(_message(address, *args), self.client)


def _play(server, tmp_path):
    env = dict(os.environ, NSM_URL=server.url)
    return subprocess.Popen([sys.executable, "-m", "singingbowl", "play", "--osc-port", "0", "--quiet",
                             "--voices", "2"], env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def _session(server, proc, folder, client_id):
    address, args = server.receive()
    assert address == "/nsm/server/announce"
    name, caps, exe, major, minor, pid = list(args)
    assert (name, exe, major, minor, pid) == ("singingbowl", "singingbowl", 1, 1, proc.pid) and isinstance(caps, str)
    server.send("/reply", "/nsm/server/announce", "welcome", "test-nsm", ":server-control:")
    server.sock.sendto(b"garbage", server.client)  # hostile: ignored, the session goes on
    server.send("/nsm/client/open", str(folder), "Singing bowl", client_id)
    address, args = server.receive()
    assert (address, args[0]) == ("/reply", "/nsm/client/open"), (address, args)
    osc_port = None
    for line in proc.stdout:
        if line.startswith("OSC on"):
            osc_port = int(line.rsplit(":", 1)[1])
        if line.startswith("playing:"):
            break
    assert osc_port
    return osc_port


def _osc(port, address, *args):
    from pythonosc.udp_client import SimpleUDPClient

    SimpleUDPClient("127.0.0.1", port).send_message(address, list(args))


def _save(server, folder):
    server.send("/nsm/client/save")
    address, args = server.receive()
    assert (address, list(args[:2])) == ("/reply", ["/nsm/client/save", "saved"])
    return json.loads((folder / "state.json").read_text())


def test_play_under_nsm_names_its_jack_client_saves_and_restores(jack_server, tmp_path):
    import jack

    folder = tmp_path / "session" / "singingbowl.nTEST"
    server = Server()
    proc = _play(server, tmp_path)
    try:
        port = _session(server, proc, folder, "singingbowl.nTEST")
        client = jack.Client("sb-nsm-check", no_start_server=True)
        names = {p.name.split(":")[0] for p in client.get_ports(is_audio=True, is_output=True)}
        client.close()
        assert "singingbowl.nTEST" in names, names
        _osc(port, "/bowl/0/force", 5.5)
        _osc(port, "/bowl/1/preset", "terwagne-tibet1")
        _osc(port, "/gain", -20.0)
        time.sleep(0.5)
        state = _save(server, folder)
        assert state["instrument"]["voices"][0]["force"] == 5.5 and state["instrument"]["gain"] == -20.0
        assert state["instrument"]["voices"][1]["bowl"] == "terwagne-tibet1" and "bank" in state["midi_map"]
    finally:
        proc.send_signal(signal.SIGTERM)
        out = proc.communicate(timeout=30)[0]
    assert proc.returncode == 0 and "stopped after" in out, out
    # the session opened again: the state is back
    server = Server()
    proc = _play(server, tmp_path)
    try:
        _session(server, proc, folder, "singingbowl.nTEST")
        again = _save(server, folder)
        assert again["instrument"]["voices"] == state["instrument"]["voices"]
        assert again["instrument"]["gain"] == -20.0
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)

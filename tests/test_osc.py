"""OSC from a hostile network: nothing a datagram holds can stop the server, open a file or flood the log."""

import logging
import struct
import sys
import time

import numpy as np
import pytest

from singingbowl.synth import commands as C
from singingbowl.synth.live.osc import OscControl
from singingbowl.synth.live.oscwire import OscParseError, parse_datagram
from singingbowl.synth.processor import Processor


def osc_string(text: bytes) -> bytes:
    return text + b"\x00" * (4 - len(text) % 4)


def message(address: str, *args) -> bytes:
    tags, payload = ",", b""
    for a in args:
        if isinstance(a, float):
            tags, payload = tags + "f", payload + struct.pack(">f", a)
        elif isinstance(a, int):
            tags, payload = tags + "i", payload + struct.pack(">i", a)
        else:
            raw = a if isinstance(a, bytes) else a.encode()
            tags, payload = tags + "s", payload + osc_string(raw)
    return osc_string(address.encode()) + osc_string(tags.encode()) + payload


def bundle(*elements, timetag=1) -> bytes:
    out = b"#bundle\x00" + struct.pack(">Q", timetag)
    for e in elements:
        out += struct.pack(">i", len(e)) + e
    return out


@pytest.fixture
def server():
    p = Processor(voices=2)
    p.prepare(48000.0, 256)
    osc = OscControl(p, port=0)
    return p, osc


def drain(p, osc):
    """Apply what the receiver queued (the control worker's job), as the worker would."""
    osc.drain()
    p.pool.render(0)


def test_the_minus_four_bundle_does_not_loop_and_the_server_goes_on(server):
    p, osc = server
    evil = b"#bundle\x00" + struct.pack(">Q", 1) + struct.pack(">i", -4) + b"\x00" * 24
    assert len(evil) == 44  # the datagram of the report
    with pytest.raises(OscParseError) as info:
        parse_datagram(evil)
    assert info.value.reason == "malformed"
    t0 = time.monotonic()
    osc.handle_datagram(evil)
    assert time.monotonic() - t0 < 0.1
    osc.handle_datagram(message("/bowl/0/force", 4.0))
    drain(p, osc)
    assert osc.rejected["malformed"] == 1 and p.pool.ctrl[0, C.K_FORCE_T] == 4.0


def test_non_utf8_strings_and_deep_nesting_are_counted_not_raised(server):
    p, osc = server
    osc.handle_datagram(message("/bowl/0/preset", b"\xff\xfe\xfa"))
    osc.handle_datagram(b"/bowl/\xc3\x28/force\x00\x00\x00\x00,f\x00\x00" + struct.pack(">f", 1.0))
    deep = message("/bowl/0/force", 2.0)
    for _ in range(200):
        deep = bundle(deep)
    osc.handle_datagram(deep)
    assert osc.rejected["non_utf8"] == 2 and osc.rejected["too_deep"] == 1
    shallow = message("/bowl/0/force", 2.5)
    for _ in range(4):
        shallow = bundle(shallow)
    osc.handle_datagram(shallow)
    drain(p, osc)
    assert p.pool.ctrl[0, C.K_FORCE_T] == 2.5


def test_a_2000_message_bundle_over_a_real_socket_is_applied_whole(server):
    from pythonosc.udp_client import SimpleUDPClient  # noqa: F401 - only to be sure the client lib is there

    import socket

    p, osc = server
    elements = [message("/bowl/1/speed", 0.1 + 0.0001 * k) for k in range(2000)]
    data = bundle(*elements)
    assert 8192 < len(data) < 65536
    with osc:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.sendto(data, ("127.0.0.1", osc.port))
        s.close()
        deadline = time.monotonic() + 10
        while osc.received < 2000 and time.monotonic() < deadline:
            time.sleep(0.01)
        osc.wait_idle()
    p.pool.render(0)
    assert osc.received == 2000 and osc.applied == 2000
    assert p.pool.ctrl[1, C.K_SPEED_T] == pytest.approx(0.1 + 0.0001 * 1999, abs=1e-6)


def test_bundles_in_the_future_are_refused_immediate_ones_played(server):
    p, osc = server
    ntp_now = int((time.time() + 2208988800) * 2**32)
    osc.handle_datagram(bundle(message("/bowl/0/force", 7.0), timetag=ntp_now + 10 * 2**32))  # 10 s ahead
    osc.handle_datagram(bundle(message("/bowl/0/force", 6.0), timetag=ntp_now - 2**32))  # 1 s late: now
    drain(p, osc)
    assert osc.rejected["timetag"] == 1 and p.pool.ctrl[0, C.K_FORCE_T] == 6.0


def test_preset_names_are_names_never_paths(server, tmp_path):
    """The names of the report: nothing is opened for them (an audit hook watches every open)."""
    p, osc = server
    opened = []
    watching = [False]

    def hook(event, args):
        if watching[0] and event == "open" and isinstance(args[0], str):
            opened.append(args[0])

    sys.addaudithook(hook)
    bowl_file = tmp_path / "evil.toml"
    bowl_file.write_text("schema_version = 2\n")
    watching[0] = True
    names = ["/etc/passwd", "../../../../etc/passwd", "~/.bashrc", "/proc/self/environ", str(bowl_file),
             "evil.toml", "inacio-bowl2/../../x", "..", "a" * 300]
    try:
        for name in names:
            osc.handle_datagram(message("/bowl/0/preset", name))
            osc.handle_datagram(message("/bowl/0/puja", name))
        drain(p, osc)
    finally:
        watching[0] = False
    assert osc.rejected["bad_message"] == 2 * len(names)
    assert not [f for f in opened if "passwd" in f or "bashrc" in f or "environ" in f or "evil" in f]
    osc.handle_datagram(message("/bowl/0/preset", "inacio-bowl3"))
    drain(p, osc)
    assert p.pool.presets[0][0].name == "inacio-bowl3"


def test_random_datagrams_never_escape_and_every_one_is_counted(server):
    p, osc = server
    rng = np.random.default_rng(7)
    good = message("/bowl/0/force", 3.0)
    for k in range(3000):
        kind = k % 3
        if kind == 0:
            data = rng.integers(0, 256, size=int(rng.integers(0, 200)), dtype=np.uint8).tobytes()
        elif kind == 1:  # a real message with bytes flipped
            data = bytearray(good)
            for _ in range(3):
                data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
            data = bytes(data)
        else:  # a bundle with a random element size
            data = b"#bundle\x00" + struct.pack(">Qi", 1, int(rng.integers(-2**31, 2**31))) + good
        osc.handle_datagram(data)
    drain(p, osc)
    assert sum(osc.rejected.values()) + osc.applied == 3000 or sum(osc.rejected.values()) + osc.received >= 3000
    assert osc.rejected["internal_error"] == 0
    out = p.pool.render(256)
    assert np.all(np.isfinite(out))


def test_the_log_says_each_reason_at_most_once_a_second(server, caplog):
    p, osc = server
    with caplog.at_level(logging.WARNING, logger="singingbowl.osc"):
        for _ in range(2000):
            osc.handle_datagram(b"\x00not-osc")
            osc.handle_datagram(message("/bowl/9/force", 1.0))
        drain(p, osc)
    lines = [r for r in caplog.records if r.name == "singingbowl.osc"]
    assert osc.rejected["malformed"] == 2000 and osc.rejected["bad_message"] == 2000
    assert len(lines) <= 4, [r.getMessage() for r in lines]


def test_a_flood_of_names_does_not_stall_control(tmp_path, monkeypatch):
    """6000 unknown preset names (four 60 kB datagrams) and 2000 valid loads of one voice, with 300
    presets in the user folder: a strike sent after them lands within 0.5 s (it waited 2.9 s behind
    the unknown names, 90 s with the 300 user presets). Unknown names are refused from the index;
    the loads of one voice coalesce (the newest wins)."""
    import socket

    from singingbowl.synth.live.osc import coalesce_loads

    folder = tmp_path / "user"
    folder.mkdir()
    text = open(__import__("singingbowl.presets", fromlist=["factory_dir"]).factory_dir() / "bowls" /
                "inacio-bowl2.toml").read()
    for i in range(300):
        (folder / f"mine{i}.toml").write_text(text.replace('name = "inacio-bowl2"', f'name = "mine{i}"'))
    monkeypatch.setenv("SINGINGBOWL_PRESET_DIR", str(folder))
    p = Processor(voices=2)
    p.prepare(48000.0, 256)
    osc = OscControl(p, port=0).start()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        port = osc.sock.getsockname()[1]
        names = [message("/bowl/1/preset", f"unknown-{i}") for i in range(6000)]
        per = len(names) // 4
        for k in range(4):
            sock.sendto(bundle(*names[k * per:(k + 1) * per]), ("127.0.0.1", port))
        loads = [message("/bowl/1/preset", f"mine{i % 300}", "rigid") for i in range(2000)]
        for k in range(0, len(loads), 500):
            sock.sendto(bundle(*loads[k:k + 500]), ("127.0.0.1", port))
        t0 = time.monotonic()
        sock.sendto(message("/bowl/0/strike", 1.0), ("127.0.0.1", port))
        out = np.zeros((256, 2), dtype=np.float32)
        struck = False
        while time.monotonic() - t0 < 5.0 and not struck:
            p.pool.render(256, out)
            struck = np.abs(out).max() > 1e-3
        waited = time.monotonic() - t0
    finally:
        sock.close()
        osc.stop()
    assert struck and waited < 0.5, waited
    assert osc.rejected["bad_preset"] + osc.superseded >= 6000 + 1900, (osc.rejected, osc.superseded)
    # the rule: loads of one voice with nothing for it between them: the newest only
    batch = [("/bowl/0/preset", ("a",)), ("/bowl/1/force", (1.0,)), ("/bowl/0/preset", ("b",)),
             ("/bowl/0/strike", (1.0,)), ("/bowl/0/preset", ("c",))]
    assert coalesce_loads(batch) == batch[1:]


def test_log_lines_are_cut_to_a_length(server, caplog):
    """A datagram of 60 000 type tags is refused with one short line (it wrote one 360 kB line)."""
    p, osc = server
    data = osc_string(b"/bowl/0/force") + osc_string(b"," + b"f" * 60000) + b"\x00" * 4 * 100
    with caplog.at_level(logging.WARNING, logger="singingbowl.osc"):
        osc.handle_datagram(data[:65000])
        drain(p, osc)
    lines = [r.getMessage() for r in caplog.records if r.name == "singingbowl.osc"]
    assert lines and all(len(line) < 500 for line in lines), [len(line) for line in lines]

"""The real stream on a real JACK server: no dropouts while Python is busy.

The audio callback is compiled (numba cfunc) and handed to PortAudio, so a
Python thread that burns CPU, OSC messages arriving in a flood and the
garbage collector cannot make it wait. Eight bowls sing; jack_rec (a C
client of the JACK server) captures the output, and we count the underflows
that PortAudio reports to the callback. The callback thread runs at
real-time priority where the system allows (as under ``jackd -R``), and so
does jack_rec, so that a late capture client does not count.

A shared 2-core machine drops the odd period whatever the client does (the
*floor*: measured 1-9 xruns per 20 s with only a recorder on JACK, and up
to 17 in 3 s in its slow spells). So the test measures the floor on this run,
with the same stream and recorder but no Python load, in turns with the load
(:data:`TURNS`), and asserts that the load adds no more than
:data:`XRUN_MARGIN` xruns to it, or no more than the floor's rate explains
(``helpers.xruns_beyond_floor``). A callback that needs the GIL adds hundreds
under this load (tools/bench_realtime.py: a Python callback, 622 xruns in
10 s at 64 frames), so the test still fails for a callback that waits on
Python. Blocks of 256 frames on the test server's JACK period of 256
(SB_RT_BLOCK / SB_JACK_PERIOD override them).
"""

import shutil
import subprocess
import threading
import time
import numpy as np
import pytest

from singingbowl import load_bowl
from singingbowl.synth import commands as C
from singingbowl.synth.live.osc import OscControl
from singingbowl.synth.processor import Processor
from helpers import xruns_beyond_floor

XRUN_MARGIN = 3  # xruns the Python load may add to the measured floor
PHASE_S = 3.0  # length of the floor and of the loaded measurement, s
TURNS = 4  # the two measured in this many alternating turns


def burn_cpu(stop):
    x = 0
    while not stop.is_set():
        x = (x * 31 + 7) % 1000003  # pure Python: holds the GIL


def flood_osc(port, stop, sent):
    from pythonosc.udp_client import SimpleUDPClient

    client = SimpleUDPClient("127.0.0.1", port)
    k = 0
    while not stop.is_set():
        v = k % 8
        client.send_message(f"/bowl/{v}/force", 2.0 + (k % 10) * 0.2)
        client.send_message(f"/bowl/{v}/speed", 0.25 + (k % 5) * 0.02)
        if k % 50 == 0:
            client.send_message("/bowl/99/force", 1.0)  # bad voice: logged and ignored
            sent["bad"] += 1
        sent["good"] += 2
        k += 1
        time.sleep(0.004)  # ~500 messages/s: a busy controller surface


def stream_ports(channels):
    """The JACK output ports of the stream just opened: PortAudio keeps one JACK client per process
    and numbers the ports of each new stream on (out_2, out_3 after an earlier stereo stream)."""
    import jack

    client = jack.Client("sb-ports", no_start_server=True)
    try:
        ports = [p.name for p in client.get_ports("PortAudio:", is_output=True, is_audio=True)]
    finally:
        client.close()
    ports.sort(key=lambda name: int(name.rsplit("_", 1)[1]))
    return ports[-channels:]


@pytest.mark.parametrize("blocksize", [int(__import__("os").environ.get("SB_RT_BLOCK", "256"))])
def test_eight_bowls_stream_without_extra_xruns_under_python_load(jack_server, tmp_path, blocksize):
    import soundfile as sf

    from jackserver import make_realtime
    from singingbowl.synth.live.stream import RealtimeStream

    if shutil.which("jack_rec") is None:
        pytest.skip("jack_rec (from jackd2) is needed to capture the output")
    proc = Processor(voices=8)
    proc.prepare(48000.0, 1024, live=True)
    pool = proc.pool
    proc.send("/gain", -14.0)
    pool.glob[C.G_GAIN] = pool.glob[C.G_GAIN_T]
    for v in range(8):
        proc.send(f"/bowl/{v}/force", 3.0)
        proc.send(f"/bowl/{v}/strike", 1.0)
        proc.send(f"/bowl/{v}/press")
    pool.render(0)
    stream = RealtimeStream(pool, blocksize=blocksize).start()
    stop = threading.Event()
    sent = {"good": 0, "bad": 0}
    wav = tmp_path / "capture.wav"
    try:
        with OscControl(proc, port=0) as osc:
            time.sleep(0.3)
            rec = subprocess.Popen(["jack_rec", "-f", str(wav), "-d", str(int(2 * PHASE_S + 1)), "-b", "32",
                                    *stream_ports(2)],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(0.5)  # connected: its JACK thread exists now
            make_realtime(rec.pid, 65)
            time.sleep(0.2)
            # the floor (the same stream and recorder, Python idle) and the load in turns of
            # PHASE_S / TURNS each: the machine's slow spells drop periods in bursts, which then fall
            # on both sides alike rather than on one
            floor = 0
            xruns = 0
            for _ in range(TURNS):
                x0 = stream.xruns
                time.sleep(PHASE_S / TURNS)
                floor += stream.xruns - x0
                stop.clear()
                workers = [threading.Thread(target=burn_cpu, args=(stop,)),
                           threading.Thread(target=flood_osc, args=(osc.port, stop, sent))]
                x1 = stream.xruns
                for w in workers:
                    w.start()
                time.sleep(PHASE_S / TURNS)
                stop.set()
                for w in workers:
                    w.join()
                xruns += stream.xruns - x1
            rec.wait(timeout=15)
            applied, ignored = osc.applied, osc.ignored
    finally:
        stop.set()
        stream.stop()
    audio, rate = sf.read(wav)
    assert rate == 48000 and audio.shape[0] >= 2 * PHASE_S * 48000
    assert np.abs(audio).max() > 0.01, "sound at the output"
    assert not xruns_beyond_floor(xruns, PHASE_S, floor, PHASE_S, XRUN_MARGIN), (
        f"{xruns} xruns while Python was busy against a floor of {floor} (thread priority: {stream.priority})")
    assert applied > 100 and ignored >= sent["bad"] > 0
    assert pool.stats[C.S_RESETS] == 0 and pool.stats[C.S_NONFINITE] == 0


def test_missing_portaudio_is_one_line(monkeypatch):
    import builtins

    from singingbowl.synth.live import stream as st

    real_import = builtins.__import__

    def no_sounddevice(name, *a, **k):
        if name == "sounddevice":
            raise OSError("PortAudio library not found")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_sounddevice)
    with pytest.raises(st.AudioUnavailable, match="apt-get install libportaudio2"):
        st.load_portaudio()


def test_play_without_a_device_says_what_to_do(capsys, monkeypatch):
    from singingbowl.synth import cli
    from singingbowl.synth.live import stream

    def refuse(*a, **k):
        raise stream.AudioUnavailable("no audio output device: connect a sound card or start a JACK server")

    monkeypatch.setattr(stream.RealtimeStream, "__init__", refuse)
    assert cli.main(["play", "--seconds", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "start a JACK server" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_play_command_runs_on_jack(jack_server, capsys):
    from singingbowl.synth import cli

    assert cli.main(["play", "--seconds", "1.5", "--tail", "0.3", "--voices", "2", "--osc-port", "0"]) == 0
    out = capsys.readouterr().out
    assert "xruns" in out and "stopped after" in out and "playing: 2 voices" in out
    assert "blocks of 128 frames (2.7 ms)" in out
    assert "osc 0 ok / 0 refused, 0 datagrams refused" in out and "clipped 0" in out


def test_sigterm_ends_play_with_its_summary(jack_server):
    """SIGTERM (a session manager, systemd, kill) ends play as Ctrl-C does: the summary, exit 0
    (it said render's "interrupted; nothing was written")."""
    import os
    import signal
    import sys

    env = dict(os.environ, JACK_DEFAULT_SERVER=jack_server.name)
    proc = subprocess.Popen([sys.executable, "-m", "singingbowl", "play", "--voices", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 60
        line = ""
        while "playing" not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
        assert "playing" in line, proc.stderr.read() if proc.poll() is not None else "no start"
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "stopped after" in out and "interrupted" not in err


def test_osc_bad_and_malformed_messages_never_stop_the_server():
    import socket

    from pythonosc.udp_client import SimpleUDPClient

    proc = Processor(voices=2)
    proc.prepare(48000.0, 256)
    pool = proc.pool
    with OscControl(proc, port=0) as osc:
        c = SimpleUDPClient("127.0.0.1", osc.port)
        c.send_message("/bowl/0/force", 4.0)
        c.send_message("/bowl/0/force", "heavy")
        c.send_message("/bowl/0/force", [])
        c.send_message("/bowl/*/speed", 9.0)
        c.send_message("/bowl/1/preset", "no-such-bowl")
        c.send_message("/what", 1)
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        raw.sendto(b"\x00garbage-not-osc", ("127.0.0.1", osc.port))
        raw.close()
        c.send_message("/bowl/*/press", [])
        deadline = time.monotonic() + 3
        while osc.received + osc.malformed < 8 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert osc.applied == 2 and osc.ignored == 5 and osc.malformed == 1
    pool.render(16)
    assert pool.ctrl[0, C.K_FORCE_T] == 4.0 and pool.ctrl[1, C.K_PRESSED] == 1.0
    assert np.all(pool.ctrl[:, C.K_SPEED_T] == load_bowl().play_speed_m_per_s), "out-of-range speed ignored"


def test_the_default_output_is_jacks_when_a_jack_server_runs():
    """With no --device, play and the tests' streams open PortAudio's JACK device when a server runs:
    PortAudio's own default is its first host API's (ALSA's), and with ALSA's plugins installed
    (libasound2-plugins, which wine64 and most desktops bring) that was ALSA's ``jack`` PCM, a second client
    named ``python.P.<pid>`` (the session manager's client id and the tests' port names were lost)."""
    from singingbowl.synth.live.stream import JACK_HOSTAPI, jack_output_device

    class FakeSd:
        def __init__(self, apis):
            self.apis = apis

        def query_hostapis(self):
            return self.apis

    alsa = {"name": "ALSA", "devices": [0, 1], "default_output_device": 1}
    assert jack_output_device(FakeSd([alsa, {"name": JACK_HOSTAPI, "devices": [2], "default_output_device": 2}])) == 2
    assert jack_output_device(FakeSd([alsa, {"name": JACK_HOSTAPI, "devices": [], "default_output_device": -1}])) is None
    assert jack_output_device(FakeSd([alsa])) is None

"""``play`` when its audio server goes away (JACK quit or restarted, as qjackctl and Cadence do when a setting
changes): it says so at once and exits non-zero with its summary; stopping never hangs.

Each test starts a JACK server of its own (``jackd -n NAME``, dummy driver) and kills it by its PID under a
running ``play`` (SIGTERM: JACK quits); no other server is touched.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.realtime


def _jackd(name):
    if shutil.which("jackd") is None:
        pytest.skip("jackd is missing: apt-get install jackd2")
    server = subprocess.Popen(["jackd", "-n", name, "--no-realtime", "-d", "dummy", "-r", "48000", "-p", "256"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=dict(os.environ, JACK_NO_AUDIO_RESERVATION="1"))
    # probed from another process (jack_wait): a JACK client of a second server in this process, beside the
    # session's server that PortAudio holds, crashes libjack
    waited = subprocess.run(["jack_wait", "-w", "-t", "10", "-s", name], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL) if shutil.which("jack_wait") else None
    if waited is None or waited.returncode != 0 or server.poll() is not None:
        server.terminate()
        server.wait(timeout=10)
        pytest.skip("jackd could not start here (or jack_wait is missing: apt-get install jackd2)")
    return server


def _playing(name):
    """``singingbowl play`` on the server ``name``, once it prints that it plays."""
    env = dict(os.environ, JACK_DEFAULT_SERVER=name, JACK_NO_START_SERVER="1")
    play = subprocess.Popen([sys.executable, "-m", "singingbowl", "play", "--voices", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 90
    line = ""
    while "playing" not in line and time.monotonic() < deadline and play.poll() is None:
        line = play.stdout.readline()
    if "playing" not in line:
        play.kill()
        pytest.fail(f"play did not start: {play.stderr.read()}")
    return play


def _finish(play, timeout):
    try:
        out, err = play.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        play.kill()
        out, err = play.communicate()
        pytest.fail(f"play hung: {err}")
    return play.returncode, out, err


def _play_and_lose_the_server(name, before_kill=None):
    """play on a server of its own, the server killed by its PID (``before_kill(play)`` first);
    ``(status, stdout, stderr, seconds from the kill to play's exit)``."""
    server = _jackd(name)
    try:
        play = _playing(name)
        time.sleep(0.5)
        if before_kill:
            before_kill(play)
        gone = time.monotonic()
        # JACK quits (as a patchbay's restart does); SIGTERM, not SIGKILL: a killed jackd leaves its entry in
        # JACK's shared-memory registry, and a few of those keep any new server from starting on this machine
        server.terminate()
        server.wait(timeout=10)
        status, out, err = _finish(play, timeout=15)
        return status, out, err, time.monotonic() - gone
    finally:
        if server.poll() is None:
            server.kill()


def test_play_says_at_once_that_its_server_went_away_and_exits_non_zero():
    status, out, err, took = _play_and_lose_the_server(f"sb-loss-{os.getpid()}")
    assert status != 0, (status, out, err)
    assert "lost the audio server" in err and "Traceback" not in err, err
    assert "stopped after" in out  # its summary
    assert took < 6.0, took  # said within its bound (1 s) and stopped within the stop's (2 s)


def test_stopping_never_hangs_when_the_server_goes_away_during_the_stop():
    """SIGTERM, and the server stopped right after it (a session closing): play ends within its bounds."""
    status, out, err, took = _play_and_lose_the_server(f"sb-loss2-{os.getpid()}",
                                                       lambda play: play.send_signal(signal.SIGTERM))
    assert "Traceback" not in err, err
    assert "stopped after" in out, (status, out, err)
    assert took < 6.0, took


def test_play_reconnect_waits_for_the_server_and_plays_on_as_it_was():
    """``play --reconnect``: the server goes away and comes back (a patchbay's restart): play says it lost it
    and waits, then plays on in a fresh process with the instrument as it was (the gain set over OSC before
    the loss), and a SIGTERM then ends it with its summary, status 0."""
    import socket

    from pythonosc.osc_message_builder import OscMessageBuilder

    name = f"sb-again-{os.getpid()}"
    server = _jackd(name)
    port = _free_udp_port()
    env = dict(os.environ, JACK_DEFAULT_SERVER=name, JACK_NO_START_SERVER="1")
    play = subprocess.Popen([sys.executable, "-m", "singingbowl", "play", "--voices", "1", "--quiet", "--reconnect",
                             "--osc-port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    try:
        _wait_for(play.stdout, "playing", play)
        msg = OscMessageBuilder("/gain")
        msg.add_arg(-20.0)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(msg.build().dgram, ("127.0.0.1", port))
        time.sleep(0.5)
        server.terminate()
        server.wait(timeout=10)
        time.sleep(2.0)
        assert play.poll() is None, "play waits for its server"
        server = _jackd(name)
        resumed = _wait_for(play.stdout, "reconnected", play)
        assert "gain -20.0 dB" in resumed, resumed
        _wait_for(play.stdout, "playing", play)
        time.sleep(1.0)  # its signal handlers are set just after it says it plays
        play.send_signal(signal.SIGTERM)
        status, out, err = _finish(play, timeout=15)
        assert status == 0, (status, out, err)
        assert "stopped after" in out and "Traceback" not in err, err
    finally:
        if play.poll() is None:
            play.kill()
        if server.poll() is None:
            server.terminate()
            server.wait(timeout=10)


def _free_udp_port():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(stream, text, play, timeout=90):
    """The lines of ``stream`` up to the first holding ``text`` (joined), or the test fails."""
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline and play.poll() is None:
        line = stream.readline()
        seen.append(line)
        if text in line:
            return "".join(seen)
    play.kill()
    pytest.fail(f"play did not print {text!r}: {''.join(seen)} {play.stderr.read()}")

"""A private JACK server (dummy driver) for the real-time tests, started and stopped by them.

The tests never use a JACK server that is already running (a user's, with its own
period and clients): :class:`singingbowl.synth.live.jack.PrivateServer` starts
``jackd -n NAME`` under a name of its own and points every client of this process
and its children at it through ``JACK_DEFAULT_SERVER``. It is stopped at the end.
"""

import os

import pytest

from singingbowl.synth.live.jack import JackUnavailable, PrivateServer, make_realtime  # noqa: F401

#: JACK period of the test server, frames
PERIOD = int(os.environ.get("SB_JACK_PERIOD", "256"))


@pytest.fixture(scope="session")
def jack_server():
    """A private JACK server (dummy driver, 48 kHz, :data:`PERIOD` frames); skipped with what to install."""
    try:
        server = PrivateServer(period=PERIOD).start()
    except JackUnavailable as exc:
        pytest.skip(str(exc))
    try:
        yield server
    finally:
        server.stop()

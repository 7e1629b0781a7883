"""A fixed listener hears the pattern that turns with the puja as beating."""

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.analysis import beat_frequency, dominant_frequency


@pytest.fixture(scope="module")
def singing():
    """Symmetric Bowl 2 (no A/B split, so no beating of its own), singing steadily."""
    bowl = sb.load_bowl("inacio-bowl2").symmetric()
    r = sb.simulate(bowl, "soft", duration=9.0, listener=[0.0, 45.0])
    return bowl, r


def test_beat_rate_is_2n_times_the_revolution_rate(singing):
    bowl, r = singing
    last = slice(int(4.0 * r.sample_rate), None)
    f_sing = dominant_frequency(r.listener[0, last], r.sample_rate)
    assert f_sing == pytest.approx(bowl.frequency_a_hz[0], rel=0.02), "the (2,0) mode sings"
    f_rev = 0.3 / (2 * np.pi * bowl.radius_m)
    f_beat = beat_frequency(r.listener[0, last], r.sample_rate, f_sing)
    assert f_beat == pytest.approx(2 * 2 * f_rev, rel=0.03)


def test_listeners_45_degrees_apart_hear_alternating_maxima(singing):
    _, r = singing
    last = slice(int(4.0 * r.sample_rate), None)
    env = []
    for ch in range(2):
        x = r.listener[ch, last]
        frames = x[: len(x) // 480 * 480].reshape(-1, 480)
        env.append(np.sqrt((frames**2).mean(axis=1)))
    a, b = (e - e.mean() for e in env)
    assert np.corrcoef(a, b)[0, 1] < -0.8


def test_the_contact_point_itself_does_not_beat(singing):
    """The pattern is locked to the puja: at the contact the level is steady."""
    _, r = singing
    x = r["radial_velocity_contact"][int(5.0 * r.sample_rate):]
    frames = x[: len(x) // 480 * 480].reshape(-1, 480)
    env = np.sqrt((frames**2).mean(axis=1))
    assert env.std() < 0.1 * env.mean()


def test_modes_above_nyquist_are_left_out_of_the_listener():
    bowl = sb.load_bowl("inacio-bowl2")
    lis_c, lis_s = sb.Listener(azimuths_deg=(0.0,)).weights(bowl, 8000.0)
    f = np.maximum(bowl.frequency_a_hz, bowl.frequency_b_hz)
    assert np.all(lis_c[0, f > 0.95 * 4000] == 0)
    assert np.all(lis_c[0, f < 0.95 * 4000] != 0)


def test_an_xy_pair_hears_both_channels_alike_as_the_docs_say():
    """docs/rendering.md and render --help: XY is coincident, its two channels are the same."""
    import singingbowl as sb
    from singingbowl.microphones import MicPair

    bowl = sb.load_bowl("inacio-bowl2")
    xy = sb.Listener(mic=MicPair(kind="xy"))
    assert xy.azimuths_deg[0] == xy.azimuths_deg[1]
    ortf = sb.Listener(mic=MicPair(kind="ortf"))
    assert ortf.azimuths_deg[0] != ortf.azimuths_deg[1]
    for rows in xy.weights(bowl, 48000.0):  # (lis_c, lis_s), each (channels, modes)
        assert rows.shape[0] == 2 and np.array_equal(rows[0], rows[1])

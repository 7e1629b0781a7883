"""The optional room: a stable tail that decays as its RT60 says, streamed in blocks."""

import numpy as np
import pytest

from singingbowl.synth.offline.room import ROOMS, Room

FS = 48000.0


def decay_time(ir, fs):
    """RT60 from the Schroeder curve's fall from -5 to -25 dB (T20, times 3), s."""
    edc = np.cumsum((ir ** 2)[::-1])[::-1]
    db = 10 * np.log10(edc / edc[0])
    t5, t25 = np.argmax(db < -5), np.argmax(db < -25)
    return 3 * (t25 - t5) / fs


@pytest.mark.parametrize("name", sorted(ROOMS))
def test_the_tail_decays_as_the_room_says_and_blocks_do_not_matter(name):
    rt_low, rt_high, wet, _ = ROOMS[name]
    x = np.zeros((2, int(4 * rt_low * FS)))
    x[:, 0] = 1.0
    whole = Room(name, FS, 2).process(x.copy())
    room = Room(name, FS, 2)
    parts = np.concatenate([room.process(b.copy()) for b in np.array_split(x, 7, axis=1)], axis=1)
    assert np.array_equal(whole, parts), "a render in blocks equals one in one piece"
    assert np.all(np.isfinite(whole)) and np.abs(whole[:, 1:]).max() < 1.0
    rt = decay_time(whole[0, 1:], FS)
    assert 0.8 * rt_high < rt < 1.2 * rt_low, (name, rt)
    tail = whole[:, int(0.1 * FS):]
    assert abs(np.corrcoef(tail[0], tail[1])[0, 1]) < 0.5, "the tail is decorrelated between the channels"

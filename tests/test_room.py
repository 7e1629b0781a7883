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


def test_a_new_room_or_level_while_the_tail_rings_fades_without_a_click():
    """The plugin's Room and Room level while a tail rings (singingbowl.synth.room.room_set): a new kind
    fades the old room out (about 50 ms), clears it and fades the new one in; a new level glides (10 ms).
    The tail's level 2 ms after the change is most of what it was 2 ms before (clearing the room at once,
    what the fade avoids, drops it to nothing in one sample: a click), no sample-to-sample step after the
    change is larger than the tail's own before it, and the room ends quieter."""
    from singingbowl.synth.room import R_KIND, ROOM_KINDS, _set_up, room_set

    rng = np.random.default_rng(7)
    x = np.zeros((2, int(2.0 * FS)))
    x[:, :int(0.3 * FS)] = 0.3 * rng.standard_normal((2, int(0.3 * FS)))  # a burst, then the tail alone
    at = int(1.0 * FS)
    window, near = int(0.1 * FS), int(0.002 * FS)

    def steps(y, a, b):
        return np.abs(np.diff(y[:, a:b], axis=1)).max()

    def rms(y, a, b):
        return np.sqrt(np.mean(y[:, a:b] ** 2))

    for change in ("kind", "level"):
        room = Room("hall", FS, 2)
        first = room.process(x[:, :at].copy())
        if change == "kind":
            room_set(room.lines, room.history, room.state, ROOM_KINDS.index("small"), 0.0, FS)
        else:
            room_set(room.lines, room.history, room.state, ROOM_KINDS.index("hall"), -20.0, FS)
        y = np.concatenate([first, room.process(x[:, at:].copy())], axis=1)
        assert rms(y, at, at + near) > 0.7 * rms(y, at - near, at), change
        assert steps(y, at - 1, at + window) < 1.05 * steps(y, at - window, at), change
        assert np.abs(y[:, -window:]).max() < 0.5 * np.abs(y[:, at - window:at]).max(), change
    assert room.state[R_KIND] == ROOM_KINDS.index("hall")
    # the click the fade avoids: the hall cleared at once
    abrupt = Room("hall", FS, 2)
    first = abrupt.process(x[:, :at].copy())
    _set_up(abrupt.lines, abrupt.history, abrupt.state, ROOM_KINDS.index("small"), FS)
    after = abrupt.process(x[:, at:at + near].copy())
    assert rms(after, 0, near) < 0.01 * rms(first, at - near, at)

"""Bowls side by side (singingbowl.lanes) against the scalar kernel, bowl by bowl."""

import numpy as np
import pytest

from singingbowl.contracts import ArrayContractError, check_lane_arrays
from singingbowl.kernel import advance_bowl
from singingbowl.lanes import LANES, advance_lanes, gather_lanes, lane_sizes, scatter_lanes
from singingbowl.layout import E_REST_J, P_CONVECTIVE, P_MAX_ENERGY, STATUS_RESET, state_layout
from singingbowl.rim import modal_energy, place_puja
from singingbowl.model import Listener
from singingbowl.synth.pool import VoicePool
from singingbowl.synth.processor import Processor

FS = 48000.0

# one group of different bowls doing different things: (bowl, puja, side, force N, speed m/s)
GROUP = [
    ("inacio-bowl2", "soft", "external", 8.0, 0.4),
    ("inacio-bowl3", "rigid", "external", 5.0, 0.3),
    ("inacio-bowl2", "soft", "internal", 6.0, 0.3),  # inside: does not sing
    ("wang-large-67", "rigid", "external", 8.0, -0.15),  # the other way round
    ("inacio-bowl2", "soft", "external", 4.0, 0.2),  # convective terms off (below)
    ("inacio-bowl3", "soft", "external", 0.0, 0.0),  # struck long ago: a ring that comes to rest
    ("inacio-bowl2", "rigid", "external", 3.0, 0.5),  # unstable at once (energy limit below)
    ("inacio-bowl2", "soft", "external", 10.0, 0.25),
]


def _group_pool(listener=None):
    pool = VoicePool(FS, voices=len(GROUP), max_block=16, listener=listener)
    a = pool.arrays
    n = pool.n_modes
    for v, (bowl, puja, side, _, _) in enumerate(GROUP):
        pool.fill_voice(v, bowl=_load(bowl), puja=_load_puja(puja), side=side)
        place_puja(a.states[v], n, 0.0, 0.0)
    a.params[4, P_CONVECTIVE] = 0.0
    # voice 5: a strike at 1 m/s, then its ring scaled down to just above the energy of rest
    L = state_layout(n)
    held_off = a.states[5].copy()
    a.states[5, L.zdot] = -1.0
    quiet = np.zeros(2400)
    advance_bowl(a.states[5], a.coefs[5], a.orders[5], a.params[5], quiet, quiet, a.lis_c[5], a.lis_s[5],
                 np.zeros((pool.n_channels, 2400)), a.no_diag, a.works[5])
    a.states[5, :L.z] *= np.sqrt(1.05 * E_REST_J / modal_energy(a.states[5], a.coefs[5], n))
    a.states[5, L.z:] = held_off[L.z:]
    a.params[6, P_MAX_ENERGY] = 1e-12
    return pool


def _load(name):
    import singingbowl as sb

    return sb.load_bowl(name)


def _load_puja(name):
    import singingbowl as sb

    return sb.load_puja(name)


def _profiles(samples):
    """Force and speed per voice and sample: a press that eases on and a speed that
    glides from rest, as the instrument's smoothing makes them, then a speed change."""
    t = np.arange(samples) / FS
    force = np.zeros((len(GROUP), samples))
    speed = np.zeros((len(GROUP), samples))
    for v, (_, _, _, f, s) in enumerate(GROUP):
        force[v] = f * (1.0 - np.exp(-t / 0.01))
        target = np.where(t < 0.15, s, 1.5 * s)
        speed[v] = target * (1.0 - np.exp(-t / 0.03))
    return force, speed


def _run_scalar(pool, force, speed):
    a = pool.arrays
    states = a.states.copy()
    works = a.works.copy()
    out = np.zeros((len(GROUP), pool.n_channels, force.shape[1]))
    status = np.zeros(len(GROUP), dtype=np.int64)
    for v in range(len(GROUP)):
        status[v] = advance_bowl(states[v], a.coefs[v], a.orders[v], a.params[v], force[v], speed[v], a.lis_c[v],
                                 a.lis_s[v], out[v], a.no_diag, works[v])
    return states, out, status


def _run_lanes(pool, force, speed, blocks):
    a = pool.arrays
    n, n_ch = pool.n_modes, pool.n_channels
    sizes = lane_sizes(n, n_ch)
    modes, consts, listen, lane = (np.zeros(sizes[k]) for k in ("modes", "consts", "listen", "rows"))
    status = np.zeros(LANES, dtype=np.int64)
    states = a.states.copy()
    count = len(GROUP)
    out = np.zeros((count, n_ch, force.shape[1]))
    worst = np.zeros(count, dtype=np.int64)
    for start, stop in blocks:
        ns = stop - start
        f = np.zeros((ns, LANES))
        s = np.zeros((ns, LANES))
        f[:, :count] = force[:, start:stop].T
        s[:, :count] = speed[:, start:stop].T
        o = np.zeros(ns * n_ch * LANES)
        gather_lanes(states, a.coefs, a.orders, a.params, a.works, a.lis_c, a.lis_s, 0, count, modes, consts,
                     listen, lane)
        check_lane_arrays(modes, consts, listen, lane, f.ravel(), s.ravel(), o, status)
        advance_lanes(modes, consts, listen, lane, 1, f.ravel(), s.ravel(), o, status)
        scatter_lanes(modes, lane, states, 0, count)
        out[:, :, start:stop] = o.reshape(ns, n_ch, LANES)[:, :, :count].transpose(2, 1, 0)
        worst = np.maximum(worst, status[:count])
    return states, out, worst


@pytest.mark.parametrize("azimuths", [None, (0.0, 72.0, 144.0, 216.0, 288.0)], ids=["stereo", "five"])
def test_a_group_side_by_side_is_each_bowl_on_its_own(azimuths):
    """Eight different bowls, pujas, sides and gestures (a press from rest through
    pseudo-adherence, a glide and a change of speed, a ring decaying to rest, a voice
    that goes unstable): the group gives every bowl's own samples, to rounding, for
    any number of listeners."""
    pool = _group_pool(None if azimuths is None else Listener(azimuths_deg=azimuths))
    samples = int(0.3 * FS)
    force, speed = _profiles(samples)
    want_states, want, want_status = _run_scalar(pool, force, speed)
    got_states, got, got_status = _run_lanes(pool, force, speed, [(0, samples)])
    assert list(want_status) == list(got_status)
    assert want_status[6] == STATUS_RESET and sum(want_status) == STATUS_RESET, "only the one meant to"
    for v in range(len(GROUP)):
        scale = np.abs(want[v]).max()
        if v in (5, 6):
            quiet = np.flatnonzero(np.abs(want[v]).max(axis=0) > 0)[-1] + 1  # silent from here
            assert quiet < samples // 2 and not np.any(got[v][:, quiet:]), f"voice {v} falls silent"
            assert not np.any(got_states[v][:4 * pool.n_modes]), f"voice {v} at rest"
        else:
            assert scale > 1e-4, f"voice {v} sounds"
        np.testing.assert_allclose(got[v], want[v], rtol=0, atol=1e-8 * scale, err_msg=f"voice {v}")
        np.testing.assert_allclose(got_states[v], want_states[v], rtol=0,
                                   atol=1e-8 * np.abs(want_states[v]).max(), err_msg=f"voice {v}")


def test_a_group_gives_the_same_samples_in_blocks_of_any_size():
    pool = _group_pool()
    samples = 3000
    force, speed = _profiles(samples)
    _, whole, _ = _run_lanes(pool, force, speed, [(0, samples)])
    cuts = [0, 1, 64, 100, 1000, 1037, 2999, samples]
    _, parts, _ = _run_lanes(pool, force, speed, list(zip(cuts[:-1], cuts[1:])))
    assert np.array_equal(whole, parts)


def test_the_lane_contract_names_the_wrong_array():
    pool = _group_pool()
    sizes = lane_sizes(pool.n_modes, pool.n_channels)
    arrays = {k: np.zeros(sizes[k]) for k in ("modes", "consts", "listen", "rows")}
    status = np.zeros(LANES, dtype=np.int64)
    f = np.zeros(4 * LANES)
    good = (arrays["modes"], arrays["consts"], arrays["listen"], arrays["rows"], f, f.copy(),
            np.zeros(4 * LANES * pool.n_channels), status)
    check_lane_arrays(*good)
    for k, bad, name in ((0, np.zeros(3), "modes"), (1, np.zeros(7), "consts"), (4, np.zeros(4 * LANES + 1), "force"),
                         (7, np.zeros(LANES, dtype=np.float64), "status"), (6, np.zeros(LANES), "out")):
        args = list(good)
        args[k] = bad
        with pytest.raises(ArrayContractError, match=name):
            check_lane_arrays(*args)


def _play(voices, block, seconds=1.2, first=0, delay=0):
    """The same performance on voices ``first`` and ``first + 1`` of an instrument
    with ``voices`` voices, ``delay`` samples in, rendered in blocks of ``block``."""
    p = Processor(voices=voices)
    p.prepare(FS, 1024)
    a, b = first, first + 1
    events = [(0, "/gain", (0.0,)), (0, f"/bowl/{a}/force", (6.0,)), (0, f"/bowl/{a}/press", ()),
              (0, f"/bowl/{b}/preset", ("inacio-bowl3", "rigid", 5.0)), (0, f"/bowl/{b}/press", ()),
              (12345, f"/bowl/{b}/speed", (0.5,)), (20000, f"/bowl/{a}/strike", (0.5,)),
              (30001, f"/bowl/{b}/side", ("internal",)), (41000, f"/bowl/{a}/lift", ())]
    events = events[:1] + [(o + delay, addr, args) for (o, addr, args) in events[1:]]
    total = int(seconds * FS)
    out = np.zeros((total, p.n_channels), np.float32)
    pos = 0
    while pos < total:
        n = min(block, total - pos)
        p.process(out[pos:pos + n], [(o - pos, a, args) for (o, a, args) in events if pos <= o < pos + n])
        pos += n
    return out


@pytest.mark.slow
def test_voices_side_by_side_sound_as_voices_one_by_one():
    """Two voices of an 8-voice instrument (a group side by side), and of a
    12-voice one's second group (four voices and four empty lanes), against a
    2-voice one (one by one): the same performance, the same sound; and the group
    does not depend on the block size, whatever its voices' lifts and side
    changes cut it into."""
    one_by_one = _play(2, 512)
    side_by_side = _play(8, 512)
    peak = np.abs(one_by_one).max()
    assert peak > 1e-3
    np.testing.assert_allclose(side_by_side, one_by_one, rtol=0, atol=1e-6 * peak)
    np.testing.assert_allclose(_play(12, 512, first=8), one_by_one, rtol=0, atol=1e-6 * peak)
    assert np.array_equal(_play(8, 37, seconds=0.9), side_by_side[:int(0.9 * FS)])


def test_a_silent_group_wakes_as_it_would():
    """A group whose voices are all at rest is not stepped (what that saves:
    tools/bench_realtime.py): its voices then start from exactly where a stepped
    group would have them, in blocks of any size."""
    delay = 14000
    one_by_one = _play(2, 512, first=0, delay=delay)
    woken = _play(16, 512, first=8, delay=delay)
    peak = np.abs(one_by_one).max()
    assert not np.any(one_by_one[:delay]) and peak > 1e-3
    np.testing.assert_allclose(woken, one_by_one, rtol=0, atol=1e-6 * peak)
    assert np.array_equal(_play(16, 37, seconds=0.9, first=8, delay=delay), woken[:int(0.9 * FS)])


@pytest.mark.parametrize("voices", [1, 8, 13])
def test_every_array_of_the_block_starts_on_a_cache_line(voices):
    """A group's lane rows are 8 float64, one 64-byte line: a row starting 16 bytes into a line makes
    every vector load straddle two lines (the lanes 27 % slower, synth/arrays.py). NumPy aligns to
    16 bytes only, so the pool allocates on lines itself."""
    from singingbowl.synth.arrays import ALIGN_BYTES, aligned_zeros

    pool = VoicePool(FS, voices=voices, max_block=37)
    a = pool.arrays
    off = {name: getattr(a, name).ctypes.data % ALIGN_BYTES for name in a._fields if getattr(a, name).size}
    assert len(off) == len(a._fields) - 1  # all but the empty diagnostics, which hold no data
    assert ALIGN_BYTES == 64 and not any(off.values()), off
    for shape, dtype in (((3, 5), np.float64), ((7,), np.int64), ((4, 0), np.float64), ((2, 3, 9), np.float32)):
        z = aligned_zeros(shape, dtype)
        assert z.shape == shape and z.dtype == dtype and z.flags.c_contiguous and z.flags.writeable
        assert (z.ctypes.data % 64 == 0 or z.size == 0) and not z.any()

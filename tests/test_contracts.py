"""The contracts between Python and the compiled code: named, checked, race-free.

- every array handed to a kernel is checked once (a wrong shape is a clear
  error, never a read past an array or a segmentation fault);
- the real-time callback rebuilds the pool's arrays by name and checks them;
- preset loads reach the audio block whole, never half written, whatever
  the threads;
- the instrument's state (presets with their transposition, parameters)
  round-trips mid-note;
- every range comes from the one parameter table.
"""

import threading
import time

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.contracts import ArrayContractError
from singingbowl.layout import N_DIAG, StateLayout, state_layout
from singingbowl.params import BY_ID
from singingbowl.synth.arrays import BLOCK_ARRAYS, BlockArrays
from singingbowl.synth.processor import Processor

FS = 48000.0


def engine():
    return sb.BowlEngine(sb.load_bowl(), sb.load_puja(), FS)


def test_state_layout_names_every_offset():
    L = state_layout(7)
    assert isinstance(L, StateLayout) and L.size == 6 * 7 + 4
    blocks = [(L.qa, 7), (L.va, 7), (L.qb, 7), (L.vb, 7), (L.z, 1), (L.zdot, 1), (L.cos_c, 1), (L.sin_c, 1),
              (L.cos_n, 7), (L.sin_n, 7)]
    covered = sorted(i for start, length in blocks for i in range(start, start + length))
    assert covered == list(range(L.size)), "the named blocks tile the state vector exactly"


@pytest.mark.parametrize("what", ["speed shorter than force", "out too short", "diag too short",
                                  "out with wrong channels", "force as float32", "orders as float"])
def test_engine_run_rejects_wrong_shapes_with_a_clear_error(what):
    e = engine()
    n = 100
    force, speed = np.full(n, 3.0), np.full(n, 0.3)
    out, diag = np.empty((2, n)), np.empty((N_DIAG, 0))
    if what == "speed shorter than force":
        speed = speed[:10]
    elif what == "out too short":
        out = np.empty((2, 10))
    elif what == "diag too short":
        diag = np.empty((N_DIAG, 10))
    elif what == "out with wrong channels":
        out = np.empty((3, n))
    elif what == "force as float32":
        force = force.astype(np.float32)
        # run() converts force and speed; a float32 out is not converted
        out = np.empty((2, n), dtype=np.float32)
    elif what == "orders as float":
        e.orders = e.orders.astype(np.float64)
    with pytest.raises(ArrayContractError) as info:
        e.run(force, speed, out, diag)
    named = {"speed shorter than force": "speed", "out too short": "out", "diag too short": "diag",
             "out with wrong channels": "out", "force as float32": "out", "orders as float": "orders"}[what]
    assert named in str(info.value), str(info.value)
    # and the process is alive and the engine still works
    e.orders = np.asarray(e.bowl.orders, dtype=np.int64)
    o, _ = e.run(np.full(n, 3.0), np.full(n, 0.3), None, np.empty((N_DIAG, 0)))
    assert np.all(np.isfinite(o))


def test_simulate_checks_per_sample_controls_and_state():
    with pytest.raises(ValueError, match="speed"):
        sb.simulate(duration=0.01, speed=np.full(10, 0.3))
    with pytest.raises(ValueError, match="state"):
        sb.simulate(duration=0.01, state=np.zeros(5))


def test_processor_and_pool_check_their_output_arrays():
    p = Processor(voices=1)
    p.prepare(FS, 64)
    with pytest.raises(ValueError, match="out"):
        p.process(np.zeros((64, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="out"):
        p.pool.render(64, np.zeros((32, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="frames"):
        p.pool.render(65)


def test_callback_rebuilds_the_pools_arrays_by_name():
    """address_table checks that the record the callback rebuilds is the pool's,
    field by field (address, shape, dtype); a swap of two fields is caught."""
    from singingbowl.synth.live.stream import N_ARRAYS, address_table, check_unpacked

    p = Processor(voices=2)
    p.prepare(FS, 128, live=True)
    table = address_table(p.pool)  # raises if any field were out of step
    assert len(BLOCK_ARRAYS) == len(BlockArrays._fields) == N_ARRAYS and table.dtype == np.int64
    a = p.pool.arrays
    swapped = a._replace(fbuf=a.sbuf, sbuf=a.fbuf)  # same shape and dtype, different arrays
    with pytest.raises(RuntimeError, match="fbuf"):
        check_unpacked(swapped, a)


def test_callback_renders_what_the_offline_block_renders():
    """The compiled callback, called as PortAudio would, gives the same samples as an offline render of a
    twin instrument (the same compiled entry, called through ctypes with the OFFLINE flag), and only the
    device's calls are taken for the audio thread's (its thread id kept for the priority, xruns counted)."""
    from singingbowl.synth.commands import S_CALLBACK_TID
    from singingbowl.synth.live.stream import _callback, address_table

    twins = []
    for live in (True, False):
        p = Processor(voices=2)
        p.prepare(FS, 256, live=live)
        p.send("/bowl/0/strike", 1.0)
        p.send("/bowl/1/preset", "inacio-bowl3", "soft", 2.0)
        p.send("/bowl/1/press")
        twins.append(p)
    live, offline = twins
    table = address_table(live.pool)
    out = np.zeros((256, 2), dtype=np.float32)
    for _ in range(4):
        assert _callback.ctypes(None, out.ctypes.data, 256, None, 0, table.ctypes.data) == 0
    want = np.concatenate([offline.pool.render(256).copy() for _ in range(4)])
    assert np.array_equal(out, want[-256:]), "the last block of each"
    assert np.abs(want).max() > 0
    assert live.pool.stats[S_CALLBACK_TID] > 0 and offline.pool.stats[S_CALLBACK_TID] == 0


def _preset_rows(pool, bowl, puja):
    coefs, orders, params, works, weights = pool.engine_rows(sb.load_bowl(bowl), sb.load_puja(puja), "external")
    return coefs, orders, params


@pytest.mark.slow
def test_preset_loads_from_two_threads_during_fades_are_never_mixed():
    """Two control threads load presets into one voice as fast as they can while
    the audio block renders and the voice sounds (so every load fades first):
    after every block the voice's coefficients, orders and parameters are all
    one preset's, never a mix."""
    p = Processor(voices=2)
    p.prepare(FS, 64, live=True)  # producers wait for the block, as with a stream
    pool = p.pool
    presets = [("inacio-bowl2", "soft"), ("inacio-bowl3", "rigid")]
    rows = [_preset_rows(pool, *pr) for pr in presets]
    stop = threading.Event()
    loads = [0, 0]
    errors = []

    def producer(k):
        try:
            while not stop.is_set():
                p.send("/bowl/0/preset", *presets[k])
                p.send("/bowl/0/strike", 0.5)
                loads[k] += 1
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    claim = pool.claim_slot
    reused = []

    def watched_claim():
        # a producer may only ever write a slot that no voice waits to load
        slot = claim()
        if slot in set(pool.arrays.pending.tolist()):
            reused.append(slot)
        return slot

    pool.claim_slot = watched_claim
    threads = [threading.Thread(target=producer, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    seen = set()
    out = np.zeros((64, 2), dtype=np.float32)


    def check_block():
        pool.render(64, out)
        a = pool.arrays
        match = [k for k, (c, o, pr) in enumerate(rows)
                 if np.array_equal(a.coefs[0], c) and np.array_equal(a.orders[0], o)
                 and np.array_equal(a.params[0], pr)]
        assert len(match) == 1, "voice 0 holds a mix of two presets"
        seen.add(match[0])
        assert np.all(np.isfinite(out))

    try:
        # until both presets have sounded and each producer has loaded 40 times (a busy
        # machine may take a while: the deadline only bounds a hang)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and (len(seen) < 2 or min(loads) < 40):
            check_block()
    finally:
        stop.set()
        # the block keeps rendering until the producers have stopped: a producer
        # waiting for a slot is only freed by the block (as with a stream)
        while any(t.is_alive() for t in threads) and time.monotonic() < deadline + 5.0:
            check_block()
        for t in threads:
            t.join(timeout=5)
    assert not errors, errors
    assert not reused, f"a producer wrote into slots a voice was waiting to load: {reused[:5]}"
    assert seen == {0, 1} and min(loads) > 10, (seen, loads)
    assert np.all(pool.arrays.slot_busy[pool.arrays.pending[pool.arrays.pending >= 0]] == 1)


def test_a_stream_of_loads_faster_than_the_fade_still_loads():
    """Preset changes every 5 ms on a ringing voice (the fade is 20 ms): a load that
    arrives during a fade takes the time that fade has left, so the voice loads within
    one fade of the first change (newest wins) instead of fading for ever."""
    p = Processor(voices=1, puja="rigid")
    p.prepare(FS, 48)
    pool = p.pool
    bowl3 = _preset_rows(pool, "inacio-bowl3", "rigid")
    bowl1 = _preset_rows(pool, "inacio-bowl1", "rigid")
    out = np.zeros((48, 2), dtype=np.float32)
    p.send("/bowl/0/strike", 1.0)
    for _ in range(100):
        p.process(out)
    loaded_at = None
    for block in range(40):  # 40 ms, a load every 5 blocks of 1 ms
        if block % 5 == 0:
            p.send("/bowl/0/preset", "inacio-bowl3" if block % 10 == 0 else "inacio-bowl1", "rigid")
        p.process(out)
        a = pool.arrays
        now = [np.array_equal(a.coefs[0], r[0]) and np.array_equal(a.params[0], r[2]) for r in (bowl3, bowl1)]
        if any(now) and loaded_at is None:
            loaded_at = block
    assert loaded_at is not None and loaded_at <= 20, loaded_at
    a = pool.arrays
    assert np.array_equal(a.coefs[0], bowl1[0]), "the newest preset is the one that stays"


def saved_without_vibration(state):
    return {k: v for k, v in state.items() if k != "engine"}


def test_state_round_trips_mid_note_with_transposition():
    """Save the instrument mid-note (a transposed bowl rubbing, another struck),
    restore into a fresh instance: the same presets, transposition and
    parameters are in force (the arrays the block reads are equal)."""
    a = Processor(voices=3)
    a.prepare(FS, 256)
    a.send("/bowl/2/preset", "terwagne-tibet4", "rigid", 0.5)
    a.send("/bowl/2/force", 4.0)
    a.send("/bowl/2/speed", -0.4)
    a.send("/bowl/2/press")
    a.send("/bowl/1/strike", 1.5)
    a.send("/listener", -30.0, 40.0)
    a.send("/gain", -6.0)
    for _ in range(20):
        a.pool.render(256)
    state = a.get_state()
    assert state["voices"][2]["transpose"] == 0.5 and state["voices"][2]["bowl"] == "terwagne-tibet4"
    assert "strike" not in state["voices"][0], "a voice never struck saves no strike"
    assert state["voices"][1]["strike"] == 1.5

    b = Processor(voices=3)
    b.prepare(FS, 256)
    b.set_state(saved_without_vibration(state), apply_now=True)
    for _ in range(20):
        b.pool.render(256)  # the fade of the load is over
    saved = {k: v for k, v in state.items() if k != "engine"}
    assert b.get_state(vibration=False) == saved
    pa, pb = a.pool.arrays, b.pool.arrays
    for name in ("coefs", "orders", "params", "weights", "lis_c", "lis_s", "azimuths"):
        assert np.array_equal(getattr(pa, name), getattr(pb, name)), name


def test_ranges_come_from_the_parameter_table(tmp_path, capsys):
    from singingbowl.synth.cli import main
    from singingbowl.synth.control import ControlError, parse
    from singingbowl.synth.midi import MidiMapError, load_midi_map

    force = BY_ID["force"]
    with pytest.raises(SystemExit):
        main(["render", str(tmp_path / "x.wav"), "--force", str(force.maximum + 1)])
    assert f"<= {force.maximum}" in capsys.readouterr().err
    with pytest.raises(ControlError, match=force.range_text()):
        parse("/bowl/0/force", (force.maximum + 1,), 1)
    bad = tmp_path / "m.toml"
    bad.write_text(f"[midi]\nforce_max_n = {force.maximum + 1}\n")
    with pytest.raises(MidiMapError, match=f"<= {force.maximum}"):
        load_midi_map(bad)
    bad.write_text('[midi]\nbank = "inacio-bowl2"\n')
    with pytest.raises(MidiMapError, match="list of names"):
        load_midi_map(bad)
    bad.write_text('[midi]\nchannel = "one"\n')
    with pytest.raises(MidiMapError, match=r"key 'midi.channel' = 'one'"):
        load_midi_map(bad)
    playing = tmp_path / "play.toml"
    playing.write_text(f'schema_version = 2\n[playing]\nbowl = "inacio-bowl2"\npuja = "soft"\n'
                       f'force_n = {force.maximum + 1}\n')
    with pytest.raises(sb.PresetError, match=f"<= {force.maximum}"):
        sb.presets.load_playing(playing)


def test_the_kernels_fused_energy_pass_agrees_with_rim_helpers():
    """The kernel computes the modal energy and rim displacement in its own fused
    pass (for speed); they agree with the one reference copy in singingbowl.rim."""
    from singingbowl.rim import modal_energy, rim_displacement

    e = engine()
    e.launch(1.0)
    n = 4800
    _, diag = e.run(np.full(n, 3.0), np.full(n, 0.3))
    names = sb.layout.DIAG_NAMES
    e_kernel = diag[names.index("energy_modal"), -1]
    assert e_kernel == pytest.approx(modal_energy(e.state, e.coef, e.bowl.n_modes), rel=1e-12)
    delta = diag[names.index("penetration"), -1]
    L = e.layout
    assert delta == pytest.approx(rim_displacement(e.state, L.n) - e.state[L.z], rel=1e-9, abs=1e-18)


def test_a_restored_state_continues_bit_for_bit_in_a_fresh_instance():
    """The vibration is saved too: a fresh instance restored mid-note renders exactly what
    the original renders next (through JSON, as a host would store it)."""
    import json

    a = Processor(voices=2)
    a.prepare(FS, 256)
    a.send("/bowl/0/preset", "terwagne-tibet4", "rigid", 0.5)
    a.send("/bowl/0/press")
    a.send("/bowl/1/strike", 1.2, 40.0)
    for _ in range(100):
        a.pool.render(256)
    state = json.loads(json.dumps(a.get_state()))
    want = np.concatenate([a.pool.render(256).copy() for _ in range(40)])
    b = Processor(voices=2)
    b.prepare(FS, 256)
    b.set_state(state)
    got = np.concatenate([b.pool.render(256).copy() for _ in range(40)])
    assert np.abs(want).max() > 1e-3 and np.array_equal(got, want)


@pytest.mark.parametrize("moment", ["fade with a strike waiting", "side change"])
def test_a_state_saved_mid_fade_or_mid_side_change_continues_bit_for_bit(moment):
    """The preset a voice waits to load (with its rows), a strike waiting for it and a side
    change under way are saved too (they were lost: 0.046 and 0.022 off from the first sample)."""
    import json

    a = Processor(voices=2, puja="rigid")
    a.prepare(FS, 64)
    a.send("/bowl/0/strike", 1.0)
    a.send("/bowl/1/press")
    for _ in range(200):
        a.pool.render(64)
    if moment == "side change":
        a.send("/bowl/1/side", "internal")
    else:
        a.send("/bowl/0/preset", "inacio-bowl1", "rigid")
        a.send("/bowl/0/strike", 1.0)
    a.pool.render(64)  # inside the fade / the lift
    state = json.loads(json.dumps(a.get_state()))
    want = np.concatenate([a.pool.render(64).copy() for _ in range(60)])
    b = Processor(voices=2, puja="rigid")
    b.prepare(FS, 64)
    b.set_state(state)
    got = np.concatenate([b.pool.render(64).copy() for _ in range(60)])
    assert np.abs(want).max() > 1e-3 and np.array_equal(got, want)


def test_a_refused_state_changes_nothing_and_says_which_value():
    a = Processor(voices=2)
    a.prepare(FS, 256)
    a.send("/bowl/0/preset", "terwagne-tibet4", "rigid", 0.5)
    a.pool.render(256)
    state = a.get_state()
    state["engine"]["states"][1][17] = float("nan")
    state["voices"][0]["bowl"] = "inacio-bowl3"
    b = Processor(voices=2)
    b.prepare(FS, 256)
    before = b.get_state()
    with pytest.raises(ValueError, match=r"engine\.states\[1\]\[17\] is nan: expected finite values"):
        b.set_state(state)
    assert b.get_state() == before, "nothing was applied"
    state = a.get_state()
    state["voices"][1]["force"] = 99.0
    with pytest.raises(ValueError, match="99 is out of range"):
        b.set_state(state)
    assert b.get_state() == before

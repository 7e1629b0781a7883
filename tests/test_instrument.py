"""The polyphonic instrument: plugin contract, events, smoothing, puja sequences, state."""

import numpy as np
import pytest

from singingbowl.layout import P_SIDE
from singingbowl.synth import commands as C
from singingbowl.synth.control import ControlError
from singingbowl.synth.processor import Processor

FS = 48000.0


@pytest.fixture
def proc():
    p = Processor(voices=2)
    p.prepare(FS, 512)
    return p


def play(p, seconds, events=(), block=512):
    total = int(seconds * FS)
    out = np.zeros((total, p.n_channels), np.float32)
    pos = 0
    while pos < total:
        n = min(block, total - pos)
        ev = [(o - pos, a, args) for (o, a, args) in events if pos <= o < pos + n]
        p.process(out[pos:pos + n], ev)
        pos += n
    return out


RUB = [(0, "/gain", (0.0,)), (0, "/bowl/0/force", (3.0,)), (0, "/bowl/0/press", ())]


def test_offline_render_does_not_depend_on_block_size():
    events = RUB + [(12345, "/bowl/1/strike", (1.0,)), (40000, "/bowl/0/side", ("internal",)),
                    (70001, "/bowl/0/speed", (0.4,)), (90000, "/bowl/0/lift", ())]
    ref = None
    for block in (64, 128, 1000, 37):
        p = Processor(voices=2)
        p.prepare(FS, 1024)
        out = play(p, 2.5, events, block)
        if ref is None:
            ref = out
        assert np.array_equal(out, ref), f"block {block}"


def test_zero_length_block_and_any_length(proc):
    assert proc.process(np.zeros((0, 2), np.float32)).shape == (0, 2)
    out = proc.process(np.zeros((1777, 2), np.float32))  # longer than max_block: split
    assert np.all(np.isfinite(out))


def test_wrong_buffer_is_refused(proc):
    with pytest.raises(ValueError, match="float32"):
        proc.process(np.zeros((10, 2)))


def test_pressing_makes_it_sing_and_lifting_lets_it_ring(proc):
    out = play(proc, 6.0, RUB + [(int(5.0 * FS), "/bowl/0/lift", ())])
    level = lambda a, b: np.abs(out[int(a * FS):int(b * FS)]).max()
    assert level(4.0, 5.0) > 50 * level(0.2, 0.5), "it sings"
    assert level(5.5, 6.0) > 0.5 * level(4.5, 5.0), "lifted, it rings on (ζ = 5e-5)"
    assert proc.pool.ctrl[0, C.K_ON_RIM] == 0.0


def test_force_change_is_smoothed_no_click(proc):
    out = play(proc, 5.0, RUB + [(int(4.5 * FS), "/bowl/0/force", (6.0,))])
    def slope(a, b):  # largest sample step relative to the level: a click stands out
        x = out[int(a * FS):int(b * FS), 0]
        return np.abs(np.diff(x)).max() / np.abs(x).max()

    assert slope(4.5, 4.6) < 1.5 * slope(4.4, 4.5)


def test_gain_change_is_smoothed(proc):
    out = play(proc, 4.5, RUB + [(int(4.4 * FS), "/gain", (-20.0,))])
    x = np.abs(out[int(4.39 * FS):int(4.5 * FS), 0])
    jumps = np.abs(np.diff(x))
    assert jumps.max() < 0.2 * x.max()


def test_side_switch_lifts_moves_and_presses_again(proc):
    out = play(proc, 9.0, RUB + [(int(4.0 * FS), "/bowl/0/side", ("internal",))])
    assert proc.pool.arrays.params[0, P_SIDE] == -1.0, "now inside"
    assert proc.pool.ctrl[0, C.K_ON_RIM] == 1.0, "and pressing again"
    level = lambda a, b: np.abs(out[int(a * FS):int(b * FS)]).max()
    assert level(8.5, 9.0) < 0.5 * level(3.5, 4.0), "inside it stops singing"


def test_strike_adds_to_a_ringing_bowl(proc):
    out = play(proc, 2.0, [(0, "/gain", (0.0,)), (0, "/bowl/0/strike", (0.5,)), (int(1.0 * FS), "/bowl/0/strike", (0.5,))])
    before = np.abs(out[int(0.9 * FS):int(1.0 * FS)]).max()
    after = np.abs(out[int(1.0 * FS):int(1.1 * FS)]).max()
    assert before > 0.01, "the first strike is still ringing"
    assert after > before, "the second strike adds to it, nothing cuts it off"


def test_preset_change_loads_a_new_bowl(proc):
    out = play(proc, 1.5, [(0, "/gain", (0.0,)), (0, "/bowl/0/preset", ("inacio-bowl1", "rigid")),
                           (int(0.1 * FS), "/bowl/0/strike", (1.0,))])
    assert proc.pool.presets[0][0].name == "inacio-bowl1"
    x = out[int(0.3 * FS):, 0].astype(float)
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    freq = np.fft.rfftfreq(len(x), 1 / FS)
    band = (freq > 150) & (freq < 400)
    f = freq[band][np.argmax(spec[band])]
    assert f == pytest.approx(220.1, rel=0.01), "the (2,0) mode is Bowl 1's, not Bowl 2's 311 Hz"
    assert proc.get_parameter("bowl", 0) == "inacio-bowl1"


def test_panic_silences_every_voice(proc):
    out = play(proc, 5.0, RUB + [(0, "/bowl/1/strike", (1.0,)), (int(4.0 * FS), "/panic", ())])
    assert np.abs(out[int(4.1 * FS):]).max() < 1e-6


@pytest.mark.parametrize("address,args,fragment", [
    ("/bowl/0/force", (-1.0,), "out of range: allowed 0 to 20 N"),
    ("/bowl/0/force", ("lots",), "must be a number"),
    ("/bowl/0/force", (), "missing argument"),
    ("/bowl/9/force", (1.0,), "voice must be 0 to 1"),
    ("/bowl/x/force", (1.0,), "voice must be a number"),
    ("/bowl/0/side", ("top",), "external or internal"),
    ("/bowl/0/wobble", (1.0,), "unknown control"),
    ("/nothing", (), "unknown address"),
    ("/gain", (99.0,), "allowed -80 to 24 dB"),
    ("/listener", (1.0,), "needs two azimuths"),
])
def test_bad_messages_are_refused_with_the_address_and_range(proc, address, args, fragment):
    with pytest.raises(ControlError, match=fragment) as info:
        proc.send(address, *args)
    assert address in str(info.value)


def test_state_round_trip():
    a = Processor(voices=2)
    a.prepare(FS, 256)
    a.send("/bowl/1/preset", "inacio-bowl3", "rigid")
    a.send("/bowl/0/force", 4.5)
    a.send("/bowl/0/side", "internal")
    a.send("/gain", -6.0)
    state = a.get_state()
    b = Processor(voices=2)
    b.prepare(FS, 256)
    b.set_state(state)
    assert b.get_state() == state
    assert state["voices"][1]["bowl"] == "inacio-bowl3" and state["voices"][0]["side"] == "internal"


def test_parameter_table_is_complete():
    ids = {p.id for p in Processor.parameters}
    assert {"force", "speed", "side", "contact", "strike", "bowl", "puja", "listener_left", "listener_right",
            "gain"} <= ids
    for p in Processor.parameters:
        if p.taper in ("linear", "log"):
            assert p.minimum <= p.default <= p.maximum
            assert p.from_normalized(p.to_normalized(p.default)) == pytest.approx(p.default)
    # no parameter of the table has a log taper today: the taper itself, on one that would
    from singingbowl.params import ParamInfo

    hz = ParamInfo("cutoff", "Cutoff", "Hz", 20.0, 20000.0, 1000.0, "log")
    assert hz.from_normalized(0.0) == 20.0 and hz.from_normalized(1.0) == pytest.approx(20000.0)
    assert hz.from_normalized(0.5) == pytest.approx((20.0 * 20000.0) ** 0.5), "geometric, not arithmetic"
    assert hz.to_normalized(2000.0) == pytest.approx(2 / 3) and hz.from_normalized(hz.to_normalized(1000.0)) == \
        pytest.approx(1000.0)


def test_eight_voices_with_their_own_presets_sing_together():
    p = Processor(voices=8)
    p.prepare(FS, 512)
    names = ["inacio-bowl1", "inacio-bowl2", "inacio-bowl3", "inacio-bowl4"] * 2
    events = [(0, "/gain", (-18.0,))]
    for v, name in enumerate(names):
        events += [(0, f"/bowl/{v}/preset", (name,)), (2000, f"/bowl/{v}/force", (3.0,)),
                   (2000, f"/bowl/{v}/press", ())]
    out = play(p, 1.0, events)
    assert np.all(np.isfinite(out)) and p.pool.stats[C.S_RESETS] == 0
    assert [pr[0].name for pr in p.pool.presets] == names


def test_set_parameter_posts_validated_changes(proc):
    proc.set_parameter("force", 5.0, voice=1)
    proc.set_parameter("gain", -6.0)
    proc.set_parameter("contact", 1, voice=0)
    proc.process(np.zeros((8, 2), np.float32))
    assert proc.pool.ctrl[1, C.K_FORCE_T] == 5.0 and proc.pool.ctrl[0, C.K_PRESSED] == 1.0
    assert proc.get_parameter("gain") == -6.0 and proc.get_parameter("force", 1) == 5.0
    with pytest.raises(ControlError, match="allowed 0 to 20 N"):
        proc.set_parameter("force", 50.0, voice=0)
    with pytest.raises(ControlError, match="unknown parameter"):
        proc.set_parameter("colour", 1.0)


def test_glides_end_on_their_targets_not_on_subnormal_numbers():
    """After a lift the force and speed glide to zero: they reach it exactly (a
    one-pole glide would stall on a subnormal number some 22 s later, which makes
    every sample of the voice about twice as slow), and so do the gains."""
    from singingbowl.synth import commands as C

    p = Processor(voices=3)
    p.prepare(FS, 1024)
    for v in range(3):
        p.process(np.zeros((0, 2), np.float32), [(0, f"/bowl/{v}/press", ())])
    out = np.zeros((1024, 2), np.float32)
    for _ in range(47):
        p.process(out)
    p.process(out, [(0, "/gain", (-80.0,))] + [(0, f"/bowl/{v}/lift", ()) for v in range(3)])
    for _ in range(47 * 3):  # 3 s
        p.process(out)
    a = p.pool.arrays
    assert np.all(a.ctrl[:3, C.K_FORCE] == 0.0) and np.all(a.ctrl[:3, C.K_SPEED] == 0.0)
    assert a.glob[C.G_GAIN] == a.glob[C.G_GAIN_T]
    tiny = np.finfo(np.float64).tiny
    for name, x in (("ctrl", a.ctrl), ("glob", a.glob), ("states", a.states)):
        assert np.all((x == 0.0) | (np.abs(x) >= tiny)), name


def test_a_listener_moved_while_a_bowl_sings_glides_there_without_a_click():
    """/listener while a rub sings: the voice's listener weights glide to the new azimuths over a fade
    (20 ms, block.GLIDE_CHUNK steps), so the output has no step; after the glide it is, sample for
    sample, what a listener there from the start hears (the listener does not touch the physics)."""
    at = int(2.0 * FS)
    moved = RUB + [(at, "/listener", (100.0, -60.0))]
    there = [(0, "/listener", (100.0, -60.0))] + RUB
    outs = []
    for events in (moved, there, RUB):
        p = Processor(voices=1)
        p.prepare(FS, 512)
        outs.append(play(p, 2.2, events).astype(np.float64))
    glided, ref, stayed = outs
    fade = int(0.020 * FS) + 1
    assert np.array_equal(glided[:at], stayed[:at])
    assert np.array_equal(glided[at + fade:], ref[at + fade:]), "after the glide: the new listener's output"
    step = np.abs(ref[at] - stayed[at]).max()  # what hearing the new listener at once would jump by
    own = np.abs(np.diff(stayed[at - 4800:at], axis=0)).max()  # the sound's own largest step a sample
    jumps = np.abs(np.diff(glided[at - 1:at + fade + 1], axis=0)).max()
    assert step > 3 * own, "the test's move would click if heard at once"
    assert jumps < 1.2 * own, (jumps, own, step)

"""MIDI: the default map, files with tempo changes at sample accuracy, bad input."""

import mido
import numpy as np
import pytest

import singingbowl as sb
from singingbowl.synth import commands as C

from singingbowl.synth.cli import main
from singingbowl.synth.midi import MidiMap, MidiMapper, load_midi_map, strike_pitch
from singingbowl.synth.offline.midifile import MidiFileError, render_midi_file
from singingbowl.synth.processor import Processor

FS = 48000.0


@pytest.fixture(scope="module")
def instrument():
    p = Processor(voices=4)
    p.prepare(FS, 512)
    return p


@pytest.fixture
def mapper(instrument):
    """The compiled map bound to a 4-voice instrument, fresh for each test."""
    return MidiMapper(instrument)


def on(note, velocity):
    return mido.Message("note_on", note=note, velocity=velocity)


def cc(control, value):
    return mido.Message("control_change", control=control, value=value)


def codes(commands):
    return [(code, voice) for code, voice, _ in commands]


def test_loud_note_strikes_the_nearest_bank_bowl_retuned(mapper):
    out = mapper.handle(on(62, 100))
    assert codes(out) == [(C.CMD_LOAD, 0), (C.CMD_FORCE, 0), (C.CMD_SPEED, 0), (C.CMD_BEND, 0), (C.CMD_ANGLE, 0),
                          (C.CMD_STRIKE, 0)]
    bowl, puja, shift = mapper.preset(out[0][2])
    # tuned by the pitch heard of the struck (2,0) pair (measured in the preset), not the pair's mean;
    # the impulse estimate agrees with the measurement to a tenth of a cent for this bowl
    b2 = sb.load_bowl("inacio-bowl2")
    heard = b2.play_strike_hz
    assert abs(1200 * np.log2(strike_pitch(b2, 9.0, sb.Listener().azimuths_deg) / heard)) < 0.1
    assert abs(1200 * np.log2(0.5 * (b2.frequency_a_hz[0] + b2.frequency_b_hz[0]) / heard)) > 1
    assert bowl == "inacio-bowl2" and puja == "rigid"
    assert shift == pytest.approx(62 - (69 + 12 * np.log2(heard / 440.0)), abs=1e-9)
    assert out[1][2] == b2.play_force_n and out[2][2] == b2.play_speed_m_per_s, "a load brings the bowl's defaults"
    assert out[3][2] == 1.0, "the wheel at its centre"
    assert out[4][2] == pytest.approx(np.radians(9.0)) and out[5][2] == pytest.approx(0.1 + 1.4 * 100 / 127)


def test_soft_note_rubs_and_note_off_lifts(mapper):
    out = mapper.handle(on(62, 30))
    assert codes(out) == [(C.CMD_LOAD, 0), (C.CMD_FORCE, 0), (C.CMD_SPEED, 0), (C.CMD_BEND, 0), (C.CMD_FORCE, 0),
                          (C.CMD_SPEED, 0), (C.CMD_ANGLE, 0), (C.CMD_PRESS, 0)]
    bowl = sb.load_bowl(mapper.preset(out[0][2])[0])
    assert mapper.preset(out[0][2])[1] == bowl.play_puja, "a rub uses the bowl's own puja"
    assert mapper.handle(mido.Message("note_off", note=62)) == [(C.CMD_LIFT, 0, 0.0)]


def test_sustain_keeps_rubbing_until_released(mapper):
    mapper.handle(on(62, 30))
    mapper.handle(cc(64, 127))
    assert mapper.handle(on(62, 0)) == []
    assert mapper.handle(cc(64, 0)) == [(C.CMD_LIFT, 0, 0.0)]


def test_fourteen_bit_force_and_aftertouch(mapper):
    mapper.handle(on(62, 30))
    mapper.handle(cc(1, 127))
    (code, voice, force), = mapper.handle(cc(33, 127))
    assert (code, voice) == (C.CMD_FORCE, 0) and force == pytest.approx(MidiMap().force_max_n)
    (_, _, f2), = mapper.handle(mido.Message("aftertouch", value=0))
    assert f2 == pytest.approx(0.5)
    assert mapper.handle(cc(4, 100)) == [(C.CMD_SIDE, v, -1.0) for v in range(4)], \
        "every voice: the rubbing one goes round, the next notes rub inside"


def test_same_note_reuses_its_ringing_voice_and_new_notes_get_others(mapper):
    a = mapper.handle(on(62, 100))
    b = mapper.handle(on(62, 100))
    assert a[0][1] == 0 and codes(b) == [(C.CMD_BEND, 0), (C.CMD_ANGLE, 0), (C.CMD_STRIKE, 0)], \
        "strike adds, no reload"
    c = mapper.handle(on(58, 100))
    assert c[0][1] == 1


def test_clock_and_active_sensing_are_ignored_out_of_range_notes_counted(mapper):
    assert mapper.handle(mido.Message("clock")) == [] and mapper.ignored == 0
    assert mapper.handle(mido.Message("active_sensing")) == []
    assert mapper.handle(on(10, 100)) == []
    assert mapper.ignored == 1 and mapper.ignored_kinds == {"out_of_range": 1}


def test_a_burst_of_out_of_range_notes_logs_one_line(mapper, caplog):
    """1000 notes outside the bank: counted, one log line (was one line each)."""
    import logging

    with caplog.at_level(logging.WARNING, logger="singingbowl.midi"):
        for _ in range(1000):
            mapper.handle(on(5, 100))
    assert mapper.ignored_kinds["out_of_range"] == 1000
    lines = [r for r in caplog.records if r.name == "singingbowl.midi"]
    assert len(lines) == 1 and len(lines[0].getMessage()) < 400


def _tempo_file(path, second_note=True):
    mid = mido.MidiFile(ticks_per_beat=480)
    tr = mido.MidiTrack()
    mid.tracks.append(tr)
    tr.append(mido.MetaMessage("set_tempo", tempo=500000, time=0))  # 120 bpm
    tr.append(mido.Message("note_on", note=62, velocity=100, time=480))  # 0.5 s
    tr.append(mido.MetaMessage("set_tempo", tempo=1000000, time=0))  # 60 bpm
    tr.append(mido.Message("note_on", note=58 if second_note else 0, velocity=100 if second_note else 0,
                           time=480))  # 0.5 + 1.0 = 1.5 s
    mid.save(path)
    return path


def _render(path):
    p = Processor(voices=4, listener=[0.0])
    p.prepare(FS, 512)
    p.send("/gain", 0.0)
    return render_midi_file(p, path, tail_s=0.5)[0]


def test_midi_file_with_tempo_change_is_sample_accurate(tmp_path):
    both = _render(_tempo_file(tmp_path / "a.mid"))
    first = _render(_tempo_file(tmp_path / "b.mid", second_note=False))
    assert both.shape == (int(2.0 * FS),)
    assert np.flatnonzero(np.abs(both) > 1e-6)[0] == int(0.5 * FS), "first note at 0.5 s (120 bpm)"
    assert np.flatnonzero(both != first)[0] == int(1.5 * FS), "second note at 1.5 s (one beat at 60 bpm)"


def test_cli_renders_a_midi_file(tmp_path, capsys):
    mid = mido.MidiFile()
    tr = mido.MidiTrack()
    mid.tracks.append(tr)
    tr.append(mido.Message("note_on", note=62, velocity=90, time=0))
    path = tmp_path / "a.mid"
    mid.save(path)
    out = tmp_path / "a.wav"
    assert main(["render", str(out), "--midi", str(path), "--seconds", "0.5", "--voices", "2"]) == 0
    assert out.exists()


@pytest.mark.parametrize("held_s", [1.0, 15.0, 40.0])
def test_cli_midi_render_lasts_the_file_plus_its_ring(tmp_path, capsys, held_s):
    """Without --seconds a MIDI render plays the whole file, then its ring (--tail 4: exactly 4 s);
    a 15 s file was cut to the 12 s default of a single-bowl render."""
    import soundfile as sf

    mid = mido.MidiFile(ticks_per_beat=480)  # 120 bpm: 960 ticks a second
    tr = mido.MidiTrack()
    mid.tracks.append(tr)
    tr.append(mido.Message("note_on", note=62, velocity=30, time=0))
    tr.append(mido.Message("note_off", note=62, velocity=0, time=int(held_s * 960)))
    path = tmp_path / "held.mid"
    mid.save(path)
    out = tmp_path / "held.wav"
    assert main(["render", str(out), "--midi", str(path), "--voices", "1", "--tail", "4", "--no-progress"]) == 0
    info = sf.info(out)
    assert info.frames == int(round((held_s + 4.0) * info.samplerate)), info.frames / info.samplerate
    assert f"{held_s + 4.0:.2f} s ({held_s:.2f} s played" in capsys.readouterr().out
    if held_s == 1.0:  # by default the held note is lifted at the file's end and rings out
        assert main(["render", str(out), "--midi", str(path), "--voices", "1", "--no-progress"]) == 0
        audio, fs = sf.read(out)
        assert audio.shape[0] > (held_s + 0.5) * fs and np.all(audio[-1] == 0.0)


def test_bad_midi_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.mid"
    bad.write_bytes(b"not midi at all")
    assert main(["render", str(tmp_path / "x.wav"), "--midi", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "not a standard MIDI file" in err and "Traceback" not in err
    with pytest.raises(MidiFileError):
        p = Processor(voices=1)
        p.prepare(FS, 256)
        render_midi_file(p, bad)
    good = tmp_path / "good.mid"
    mid = mido.MidiFile()
    track = mido.MidiTrack()
    mid.tracks.append(track)
    track.append(mido.Message("note_on", note=62, velocity=100, time=480))
    mid.save(good)
    data = good.read_bytes()
    for name, content, says in (("empty.mid", b"", "is empty"), ("cut.mid", data[:-6], "truncated")):
        path = tmp_path / name
        path.write_bytes(content)
        assert main(["render", str(tmp_path / "x.wav"), "--midi", str(path)]) == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_map_file_changes_keys_and_rejects_unknown_ones(tmp_path):
    good = tmp_path / "m.toml"
    good.write_text('[midi]\nmode = "strike"\nsplit_velocity = 100\n')
    assert load_midi_map(good).mode == "strike"
    bad = tmp_path / "b.toml"
    bad.write_text('[midi]\nmod = "strike"\n')
    with pytest.raises(ValueError, match="did you mean 'midi.mode'"):
        load_midi_map(bad)
    bad.write_text('[midi]\nchannel = 17\n')
    with pytest.raises(ValueError, match="0 \\(all\\) or 1 to 16"):
        load_midi_map(bad)


def test_live_midi_over_jack_virtual_ports(jack_server):
    """A virtual JACK MIDI output plays notes and controllers into the synth's input."""
    import time

    import rtmidi

    from singingbowl.synth.live.midiin import MidiInput
    from singingbowl.synth.processor import Processor

    if rtmidi.API_UNIX_JACK not in rtmidi.get_compiled_api():
        pytest.skip("python-rtmidi was built without JACK support")
    keys = rtmidi.MidiOut(rtapi=rtmidi.API_UNIX_JACK, name="sb-test")
    keys.open_virtual_port("sb-keys")
    proc = Processor(voices=4)
    proc.prepare(FS, 256)
    pool = proc.pool
    midi = MidiInput(proc, port="sb-keys", api="jack").start()
    try:
        # sent only once the input is connected: a fixed 0.3 s was too short on a loaded machine (1 run in 20
        # of tools/realtime_repeat.py, beside a busy core and a build: every message went to no one)
        import jack

        check = jack.Client("sb-midi-check", servername=jack_server.name, no_start_server=True)
        deadline = time.monotonic() + 10
        while not check.get_all_connections("sb-test:sb-keys") and time.monotonic() < deadline:
            time.sleep(0.02)
        connected = bool(check.get_all_connections("sb-test:sb-keys"))
        check.close()
        assert connected, "the MIDI input connected to the virtual port"
        # one message per JACK period: rtmidi's JACK *output* repeats or loses
        # messages sent within one period (seen on the sending port, not ours)
        for message in ([0x90, 62, 30],  # soft note on: rub
                        [0xB0, 1, 127],  # mod wheel: force to the top
                        [0xF8],  # clock: ignored
                        [0x90, 200],  # malformed: ignored and counted
                        [0x80, 62, 0]):  # note off: lift
            keys.send_message(message)
            time.sleep(0.02)
        deadline = time.monotonic() + 3
        while midi.handled < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        pool.render(64)
    finally:
        midi.stop()
        keys.close_port()
        keys.delete()
    assert midi.handled >= 3
    assert pool.ctrl[0, C.K_FORCE_T] == pytest.approx(MidiMap().force_max_n), "the mod wheel set the force"
    assert pool.ctrl[0, C.K_PRESSED] == 0.0, "note off lifted the puja"
    assert pool.presets[0][0].name.startswith("inacio-bowl2")


def test_channel_mode_messages_do_what_the_midi_spec_says(mapper):
    from singingbowl.synth import midimap as M

    mapper.handle(on(62, 30))  # a rub
    mapper.handle(cc(1, 127))  # force up
    assert mapper.handle(cc(123, 0)) == [(C.CMD_LIFT, 0, 0.0)], "all notes off lifts the rubbing puja"
    mapper.handle(on(62, 30))
    assert mapper.st[M.ST_FORCE] == pytest.approx(MidiMap().force_max_n)
    mapper.handle(cc(121, 0))
    assert np.isnan(mapper.st[M.ST_FORCE]), "reset all controllers forgets the force controller"
    assert mapper.handle(cc(120, 0)) == [(C.CMD_PANIC, -1, 0.0)]
    before = mapper.ignored
    mapper.handle(mido.Message("program_change", program=3))
    assert mapper.ignored == before, "a program change chooses a bowl"
    mapper.handle(mido.Message("program_change", program=len(mapper.bank.choices)))
    assert mapper.ignored == before + 1 and mapper.ignored_kinds["program_change"] == 1, "beyond the bowls"


def _bowl_played(mapper, note, velocity):
    out = mapper.handle(on(note, velocity))
    loads = [value for code, _, value in out if code == C.CMD_LOAD]
    mapper.handle(mido.Message("note_off", note=note))
    return mapper.preset(loads[0]) if loads else None


def test_a_program_change_or_the_maps_bowl_plays_one_bowl_on_every_key(instrument):
    """Program 0 is the keyboard bank (each key the nearest bank bowl); program k, or ``bowl`` in the map,
    the bank's k-th bowl on every key within 24 semitones of its pitch, transposed by the key; the notes
    sounding ring on with theirs. A puja chosen in the map rubs every bowl; strikes keep the strike puja."""
    from singingbowl.synth.midi import SOLO_RANGE_SEMITONES

    mapper = MidiMapper(instrument)
    k = mapper.bank.choices.index("inacio-bowl1")
    assert _bowl_played(mapper, 45, 100)[0] != "inacio-bowl1"
    mapper.handle(mido.Message("program_change", program=k))
    played = {note: _bowl_played(mapper, note, 100) for note in range(128)}
    keys = [note for note, hit in played.items() if hit is not None]
    assert {played[n][0] for n in keys} == {"inacio-bowl1"}
    shifts = [played[n][2] for n in keys]
    assert np.allclose(np.diff(shifts), 1.0) and max(map(abs, shifts)) <= SOLO_RANGE_SEMITONES
    assert len(keys) >= 2 * SOLO_RANGE_SEMITONES, "four octaves round its pitch"
    mapper.handle(mido.Message("program_change", program=0))
    assert _bowl_played(mapper, 45, 100)[0] != "inacio-bowl1", "program 0: the bank again"

    solo = MidiMapper(instrument, MidiMap(bowl="inacio-bowl1", puja="felt"))
    bowl, puja, _ = _bowl_played(solo, 60, 30)
    assert (bowl, puja) == ("inacio-bowl1", "felt"), "rubbed with the map's puja"
    assert _bowl_played(solo, 60, 100)[1] == MidiMap().strike_puja
    with pytest.raises(ValueError, match="bowl"):
        MidiMap(bowl="no-such-bowl").validate()


def test_a_preset_load_computes_the_rows_python_prepares(instrument):
    """Every preset of the map (every bowl choice and puja), loaded by the compiled map at the
    instrument's rate, has the rows that Python's engine prepares for the transposed bowl and its puja
    (:meth:`VoicePool.engine_rows`), to the bit."""
    from singingbowl.synth import midimap as M
    from singingbowl.synth.control import transposed

    mapper = MidiMapper(instrument)
    pool = instrument.pool
    presets = mapper.bank.presets
    assert len(presets) > 1000
    for p in range(0, len(presets), 37):
        name, puja, shift = presets[p]
        want = pool.engine_rows(transposed(name, shift), sb.load_puja(puja), "external")
        got = [np.zeros_like(x) for x in want]
        M.fill_preset(mapper.cfg, *mapper.rows, p, *got)
        for x, y in zip(got, want):
            assert np.array_equal(x, y), (name, puja, shift)


@pytest.mark.parametrize("listener", ["pair far and low", "rim listeners"])
def test_a_load_hears_the_preset_as_python_s_listener_does(listener):
    """The microphones' gains are computed at each load for the transposed bowl (midimap.preset_weights):
    for a pair away from the reference position and for rim listeners (no gains), every 61st preset's
    weights equal what Python's listener gives (:meth:`singingbowl.model.Listener.mode_weights`), to the
    bit; and the transposition of the reference pitch moves the rows as a transposed bowl."""
    from singingbowl.microphones import MicPair
    from singingbowl.synth import midimap as M
    from singingbowl.synth.control import transposed

    lis = (sb.Listener(mic=MicPair(kind="ab", distance_m=2.5, height_m=0.25, azimuth_deg=-40.0))
           if listener == "pair far and low" else sb.Listener(azimuths_deg=(0.0, 90.0)))
    proc = Processor(voices=2, listener=lis)
    proc.prepare(FS, 256)
    mapper = MidiMapper(proc, MidiMap(reference_pitch_hz=432.0))
    shift = M.reference_shift(432.0, 440.0)
    assert mapper.cfg[M.CF_TRANSPOSE] == shift and -0.32 < shift < -0.31
    presets = mapper.bank.presets
    for p in range(0, len(presets), 61):
        name, puja, semitones = presets[p]
        want = proc.pool.engine_rows(transposed(name, semitones + shift), sb.load_puja(puja), "external")
        got = [np.zeros_like(x) for x in want]
        M.fill_preset(mapper.cfg, *mapper.rows, p, *got)
        for x, y in zip(got, want):
            assert np.array_equal(x, y), (name, puja, semitones)
    bowl = transposed(name, semitones + shift)
    heard = got[-1][:bowl.n_modes]
    if listener == "pair far and low":  # the gains are not 1: the test sees them
        assert np.all(np.abs(heard - bowl.radiation_weight)[heard > 0] > 1e-3 * bowl.radiation_weight[heard > 0])
    else:
        assert np.array_equal(heard[heard > 0], bowl.radiation_weight[heard > 0])


def test_midi_over_jack_beside_the_audio_stream_uses_one_libjack_or_says_how(jack_server, capsys):
    """Issue 10: python-rtmidi's wheel brings a libjack of its own beside the system's that PortAudio
    loads. Built from source (what .ci/run does) rtmidi links the system's: one copy; with the wheel,
    `play` says in one line that two are loaded and how to get one."""
    import rtmidi

    from singingbowl.synth import cli
    from singingbowl.synth.live.jack import libjack_copies, rtmidi_bundles_libjack

    if rtmidi.API_UNIX_JACK not in rtmidi.get_compiled_api():
        pytest.skip("python-rtmidi was built without JACK support")
    assert cli.main(["play", "--seconds", "1", "--voices", "1", "--midi-virtual", "sb-one", "--midi-api",
                     "jack"]) == 0
    err = capsys.readouterr().err
    copies = libjack_copies()
    if rtmidi_bundles_libjack():
        assert len(copies) == 2 and "2 copies of libjack" in err and "--no-binary python-rtmidi" in err
    else:
        assert len(copies) == 1, copies
        assert "libjack" not in err


def test_a_burst_of_1000_midi_events_in_one_jack_period_arrives_whole_and_in_order(jack_server):
    """1000 note-ons written by a JACK client in one period reach the map intact and in order
    (python-rtmidi's Python callback on the JACK thread repeated and lost events: 395 distinct
    of 950); no Python runs on rtmidi's JACK thread now: its own queue is polled."""
    import time

    import jack
    import rtmidi

    from singingbowl.synth.live.midiin import MidiInput

    if rtmidi.API_UNIX_JACK not in rtmidi.get_compiled_api():
        pytest.skip("python-rtmidi was built without JACK support")
    import threading

    proc = Processor(voices=4)
    proc.prepare(FS, 256, live=True)
    stop = threading.Event()

    def audio():  # the block, as a stream would run it
        out = np.zeros((256, 2), dtype=np.float32)
        while not stop.is_set():
            proc.pool.render(256, out)
            time.sleep(0.002)

    renderer = threading.Thread(target=audio, daemon=True)
    renderer.start()
    received = []

    class Recording(MidiInput):
        def handle_bytes(self, raw):
            received.append(tuple(raw))
            super().handle_bytes(raw)

    midi = Recording(proc, virtual="sb-burst", api="jack").start()
    burst = [(0x90 | (i % 16), 30 + i % 60, 1 + i % 127) for i in range(1000)]
    state = {"send": False, "sent": 0, "xruns": 0, "late": False}
    client = jack.Client("sb-burster", servername=jack_server.name, no_start_server=True)
    out = client.midi_outports.register("out")

    @client.set_process_callback
    def process(frames):
        out.clear_buffer()
        if state["send"]:
            state["send"] = False
            t0 = time.perf_counter()
            for k, event in enumerate(burst):
                out.write_midi_event(k * frames // len(burst), bytes(event))
                state["sent"] += 1
            # the sender itself (1000 Python calls) must fit its period, or JACK repeats or cuts its buffer
            state["late"] = time.perf_counter() - t0 > 0.8 * frames / FS

    @client.set_xrun_callback
    def xrun(delay):
        state["xruns"] += 1

    try:
        client.activate()
        target = [p for p in client.get_ports(is_midi=True, is_input=True) if "sb-burst" in p.name]
        assert target, client.get_ports(is_midi=True)
        client.connect(out, target[0])
        time.sleep(0.5)
        # a trial counts when the sending client wrote its burst within its period and JACK ran no xrun
        # meanwhile (on a loaded machine the test's own Python sender can overrun: its buffer is then
        # repeated or cut by JACK, which says nothing of the receiver); up to 5 trials
        for trial in range(5):
            received.clear()
            state["sent"], state["late"] = 0, False
            floor = state["xruns"]
            state["send"] = True
            deadline = time.monotonic() + 10
            while len(received) < len(burst) and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.3)
            if not state["late"] and state["xruns"] == floor:
                break
        else:
            pytest.skip("the test's JACK client could not send 1000 events within one period on this machine "
                        "(5 trials, each with its own xrun or overrun)")
    finally:
        client.deactivate()
        client.close()
        midi.stop()
        stop.set()
        renderer.join(timeout=2)
    assert state["sent"] == len(burst)
    assert received == burst, f"{len(received)} received, {len(set(received))} distinct"
    assert midi.dropped == 0 and midi.malformed == 0
    assert state["xruns"] - floor <= 2, state["xruns"] - floor


def test_the_pitch_wheel_bends_sounding_notes_smoothly_and_rpn_0_sets_its_range(tmp_path):
    """A held rub bent +2 semitones by the wheel (default range) sounds 200 cents up within 3 cents, with no
    jump in level at the bend (each mode's velocity and energy kept); RPN 0 set to 12 makes a full wheel an
    octave; a new note starts at the wheel's bend."""
    from singingbowl.analysis import heard_pitch
    from singingbowl.synth import midimap as M

    p = Processor(voices=2)
    p.prepare(FS, 480)
    mapper = MidiMapper(p)
    note = 69
    ring = [(0, mapper.feed, (0x90, note, 100))]  # a strike: its pitch is the bowl's, not the puja's
    ring.append((int(2.0 * FS), mapper.feed, (0xE0, 0x7F, 0x7F)))  # wheel full up: +2 semitones
    audio = p.render_messages(ring, int(4.0 * FS)).astype(np.float64)
    target = 440.0
    before = heard_pitch(audio[:, int(0.5 * FS):int(1.9 * FS)], FS, target * 2 ** (-1 / 12), target * 2 ** (1 / 12))
    after = heard_pitch(audio[:, int(2.5 * FS):], FS, target * 2 ** (1 / 12), target * 2 ** (3 / 12))
    assert abs(1200 * np.log2(after / before) - 200.0) < 3.0, 1200 * np.log2(after / before)
    at = int(2.0 * FS)
    jump = np.abs(np.diff(audio[0, at - 2:at + 2])).max()
    typical = np.abs(np.diff(audio[0, at - 200:at - 2])).max()
    assert jump < 1.5 * typical, "no click at the bend"
    # RPN 0 = 12 semitones: the wheel's full range is an octave
    for cc, value in ((101, 0), (100, 0), (6, 12), (38, 0)):
        mapper.feed(0xB0, cc, value)
    assert mapper.st[M.ST_BEND_RANGE] == 12.0
    out = mapper.feed(0xE0, 0x7F, 0x7F)
    assert out and all(code == C.CMD_BEND for code, _, _ in out) and out[0][2] == pytest.approx(2.0)
    later = mapper.feed(0x90, 57, 100)
    assert (C.CMD_BEND, later[0][1], pytest.approx(2.0)) in [(c, v, x) for c, v, x in later]
    mapper.feed(0xB0, 121, 0)  # reset all controllers: the wheel back to its centre
    assert mapper.st[M.ST_BEND] == 0.0

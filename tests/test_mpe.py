"""MPE (MIDI Polyphonic Expression 1.0): zones, per-note pressure, slide and bend; release velocity.

Played as a player's controller plays: MIDI files written with mido, rendered by ``render --midi``
(the compiled map, the instrument, the stereo microphones)."""

from pathlib import Path

import mido
import numpy as np
import pytest
import soundfile as sf

from singingbowl.analysis import band_envelope, beat_frequency, windowed_pitch
from singingbowl.synth import commands as C
from singingbowl.synth import midimap as M
from singingbowl.synth.cli import main
from singingbowl.synth.midi import MidiMap, MidiMapper
from singingbowl.synth.processor import Processor
from helpers import xruns_beyond_floor

FS = 48000


def _hz(note):
    return 440.0 * 2 ** ((note - 69) / 12)


def _clip(tmp_path, events, name="mpe.mid"):
    """A MIDI file of ``(seconds, mido.Message)`` (120 bpm, 480 ticks a beat: 960 ticks a second)."""
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    now = 0
    for t, msg in sorted(events, key=lambda e: e[0]):
        tick = int(round(t * 960))
        track.append(msg.copy(time=tick - now))
        now = tick
    path = tmp_path / name
    mid.save(path)
    return path


def _render(tmp_path, events, seconds, *extra):
    out = tmp_path / "mpe.wav"
    assert main(["render", str(out), "--midi", str(_clip(tmp_path, events)), "--voices", "4", "--tail", "0",
                 "--seconds", str(seconds), "--no-progress", *extra]) == 0
    audio, fs = sf.read(out, always_2d=True)
    assert fs == FS
    return audio.T.astype(np.float64)


def _pressure_ramp(channel, value, start, stop, step=0.02):
    """A controller's pressure stream: 0 right after the note-on (as controllers send), then ``value``."""
    events = [(start + 0.001, mido.Message("aftertouch", channel=channel, value=0))]
    t = start + step
    while t < stop:
        events.append((t, mido.Message("aftertouch", channel=channel, value=value)))
        t += step
    return events


def _speaks(audio, note, seconds):
    """When a note's band (+-50 cents) first comes within 6 dB of its level over the last 2 s, s."""
    env = band_envelope(audio[0], FS, _hz(note) * 2 ** (-0.5 / 12), _hz(note) * 2 ** (0.5 / 12))
    hop = int(0.05 * FS)
    level = np.array([env[k:k + hop].mean() for k in range(0, len(env) - hop, hop)])
    steady = level[-int(2.0 / 0.05):].mean()
    return float(np.argmax(level >= steady / 2) * 0.05)


def test_an_mpe_configuration_message_sets_the_zones_whenever_it_arrives():
    p = Processor(voices=4)
    p.prepare(FS, 480)
    mapper = MidiMapper(p)
    st = mapper.st
    assert st[M.ST_LOWER] == 0 and st[M.ST_UPPER] == 0, "off by default"

    def mcm(channel, members):
        for cc, value in ((101, 0), (100, 6), (6, members)):
            mapper.feed(0xB0 | channel, cc, value)

    mcm(0, 15)
    assert st[M.ST_LOWER] == 15 and mapper.chan[1, M.CH_RANGE] == 48 and mapper.chan[0, M.CH_RANGE] == 2
    mcm(15, 5)  # an upper zone of 5 shrinks the lower one to 9 (MPE 1.0: the newer zone wins)
    assert (st[M.ST_LOWER], st[M.ST_UPPER]) == (9, 5)
    mcm(0, 0)
    assert st[M.ST_LOWER] == 0 and st[M.ST_UPPER] == 5
    mcm(3, 7)  # only a manager channel (1 or 16) configures a zone
    assert st[M.ST_LOWER] == 0 and st[M.ST_MCM] == 3
    # RPN 0 sent to a member channel sets the range of every member channel of its zone
    for cc, value in ((101, 0), (100, 0), (6, 24)):
        mapper.feed(0xB0 | 12, cc, value)
    assert all(mapper.chan[c, M.CH_RANGE] == 24 for c in range(10, 15)) and mapper.chan[15, M.CH_RANGE] == 2
    # two notes of one key on two member channels are two voices, each released by its own note-off
    a = mapper.feed(0x90 | 14, 64, 40)
    b = mapper.feed(0x90 | 13, 64, 40)
    va = {v for c, v, x in a if c == C.CMD_PRESS}
    vb = {v for c, v, x in b if c == C.CMD_PRESS}
    assert va and vb and va != vb
    off = mapper.feed(0x80 | 13, 64, 64)
    assert {v for c, v, x in off if c == C.CMD_LIFT} == vb


def test_two_notes_pressed_differently_speak_when_the_map_says_their_forces_do(tmp_path):
    """Pressure sets each note's force: the harder-pressed note speaks as the playability map says its force
    does, compared with the same note pressed the other way (two renders, the pressures swapped)."""
    low, high = 64, 66  # one bank bowl (terwagne-tibet3), transposed: the same physics at two pitches
    seconds = 7.0

    def play(p_low, p_high):
        events = [(0.0, mido.Message("note_on", channel=1, note=low, velocity=40)),
                  (0.0, mido.Message("note_on", channel=2, note=high, velocity=40))]
        events += _pressure_ramp(1, p_low, 0.0, seconds) + _pressure_ramp(2, p_high, 0.0, seconds)
        audio = _render(tmp_path, events, seconds, "--mpe", "lower")
        return _speaks(audio, low, seconds), _speaks(audio, high, seconds)

    light_first = play(10, 120)
    heavy_first = play(120, 10)
    # the map's force for a pressure: the floor (0.5) to the top (1.5) of the bowl's playing force
    from singingbowl import load_bowl

    f_play = load_bowl("terwagne-tibet3").play_force_n
    force = lambda p: f_play * (0.5 + 1.0 * p / 127)  # noqa: E731
    from singingbowl.maps import playability_map
    from singingbowl.synth.control import transposed

    bowl = transposed("terwagne-tibet3", MidiMapper(_prepared()).bank.tune(low, strike=False)[1])
    m = playability_map(bowl, "soft", "external", [force(10), force(120)], [bowl.play_speed_m_per_s], workers=1,
                        time_domain=True, seconds=seconds, sample_rate=FS)
    map_light, map_heavy = m.time_domain.speak_s[:, 0]
    assert np.isfinite(map_light) and np.isfinite(map_heavy) and abs(map_light - map_heavy) > 0.2
    heavier_sooner = map_heavy < map_light
    # each note speaks sooner (or later) pressed hard, as the map says, and by about as much
    for k in range(2):
        hard, soft = (light_first[1], heavy_first[1]) if k else (heavy_first[0], light_first[0])
        assert (hard < soft) == heavier_sooner, (k, hard, soft, map_heavy, map_light)
        assert abs(hard - soft) > 0.2


def _prepared():
    p = Processor(voices=4)
    p.prepare(FS, 480)
    return p


def _beat_and_level(audio, note, t0, t1):
    part = audio[:, int(t0 * FS):int(t1 * FS)]
    lo, hi = _hz(note) * 2 ** (-1 / 12), _hz(note) * 2 ** (1 / 12)
    level = 10 * np.log10(np.mean(band_envelope(part[0], FS, lo, hi) ** 2))
    return beat_frequency(part[0], FS, _hz(note), band=(lo, hi)), level


def test_a_slide_moves_one_notes_speed_its_beating_and_level_and_not_the_others(tmp_path):
    seconds = 12.0
    events = [(0.0, mido.Message("control_change", channel=1, control=74, value=64)),
              (0.0, mido.Message("control_change", channel=2, control=74, value=64)),
              (0.01, mido.Message("note_on", channel=1, note=60, velocity=40)),
              (0.01, mido.Message("note_on", channel=2, note=67, velocity=40)),
              (6.0, mido.Message("control_change", channel=1, control=74, value=127))]  # note 60 only: x1.5
    audio = _render(tmp_path, events, seconds, "--mpe", "lower")
    beat_60a, level_60a = _beat_and_level(audio, 60, 3.0, 6.0)
    beat_60b, level_60b = _beat_and_level(audio, 60, 9.0, 12.0)
    beat_67a, level_67a = _beat_and_level(audio, 67, 3.0, 6.0)
    beat_67b, level_67b = _beat_and_level(audio, 67, 9.0, 12.0)
    # the beating is 2 n f_rev, f_rev = v / (2 pi R): it follows the speed
    assert beat_60b / beat_60a == pytest.approx(1.5, rel=0.05), (beat_60a, beat_60b)
    assert abs(level_60b - level_60a) > 1.0, "the speed sets the level"
    assert beat_67b / beat_67a == pytest.approx(1.0, abs=0.01) and abs(level_67b - level_67a) < 0.5


def test_a_per_note_bend_moves_that_note_200_cents_and_leaves_the_other(tmp_path):
    seconds = 10.0
    wheel = int(round(2 / 48 * 8191))  # +2 semitones at MPE's default member range, +-48
    events = [(0.0, mido.Message("note_on", channel=1, note=60, velocity=40)),
              (0.0, mido.Message("note_on", channel=2, note=67, velocity=40)),
              (5.0, mido.Message("pitchwheel", channel=2, pitch=wheel))]
    audio = _render(tmp_path, events, seconds, "--mpe", "lower")
    bent = 2 * wheel / (2 / 48 * 8191)  # the semitones the wheel's integer asks for

    def pitch(note, t0, t1, shift=0.0):
        target = _hz(note) * 2 ** (shift / 12)
        f, _ = windowed_pitch(audio[:, int(t0 * FS):int(t1 * FS)], FS, target * 2 ** (-0.5 / 12),
                              target * 2 ** (0.5 / 12), window_s=t1 - t0)
        return f[0]

    moved = 1200 * np.log2(pitch(67, 7.0, 10.0, 2.0) / pitch(67, 2.0, 5.0))
    assert abs(moved - 100 * bent) < 3.0, moved
    still = 1200 * np.log2(pitch(60, 7.0, 10.0) / pitch(60, 2.0, 5.0))
    assert abs(still) < 1.0, still
    # the manager channel's wheel bends every note of the zone (+-2 by default), added to a note's own
    p = _prepared()
    mapper = MidiMapper(p, MidiMap(mpe="lower"))
    mapper.feed(0x91, 60, 40)
    mapper.feed(0x92, 67, 40)
    raw = 8192 + wheel
    mapper.feed(0xE2, raw & 0x7F, raw >> 7)
    bends = {v: x for c, v, x in mapper.feed(0xE0, 0x7F, 0x7F) if c == C.CMD_BEND}  # manager: +2
    assert sorted(round(12 * np.log2(x), 3) for x in bends.values()) == [2.0, round(2.0 + bent, 3)]


def test_release_velocity_sets_how_quickly_the_puja_lifts():
    mapping = MidiMap(mpe="lower")
    p = _prepared()
    mapper = MidiMapper(p, mapping)
    lifts = {}
    for velocity in (127, 64, 0, 1):
        mapper.feed(0x91, 60, 40)
        lifts[velocity] = [x for c, v, x in mapper.feed(0x81, 60, velocity) if c == C.CMD_LIFT][0]
    assert lifts[64] == lifts[0] == 0.0, "64 and 0 (no release sensing): the instrument's own lift"
    assert lifts[127] == pytest.approx(M.LIFT_FASTEST_S) and lifts[1] == pytest.approx(M.LIFT_SLOWEST_S, rel=0.05)
    # in the block: a fast release lifts the puja off the rim in its time, a slow one holds it longer
    off_rim = {}
    for velocity in (127, 1):
        p = _prepared()
        mapper = MidiMapper(p, mapping)
        ring = [(0, mapper.feed, (0x91, 60, 40)), (FS, mapper.feed, (0x81, 60, velocity))]
        p.render_messages(ring, FS + int(0.03 * FS))
        off_rim[velocity] = p.pool.ctrl[0, C.K_ON_RIM]
    assert off_rim[127] == 0.0 and off_rim[1] == 1.0


def test_eight_mpe_notes_bent_and_pressed_live_add_no_xruns(jack_server):
    """``play``'s parts on a private JACK dummy server: the real-time stream and MIDI from a JACK client
    (a virtual rtmidi output) playing 8 MPE notes, each bent and pressed continuously; xruns counted
    against the floor measured on this run with the same notes held and no expression."""
    import time

    import rtmidi

    from singingbowl.synth.live.midiin import MidiInput
    from singingbowl.synth.live.stream import RealtimeStream

    if rtmidi.API_UNIX_JACK not in rtmidi.get_compiled_api():
        pytest.skip("python-rtmidi was built without JACK support")
    phase_s, margin = 3.0, 3
    proc = Processor(voices=8)
    proc.prepare(48000.0, 1024, live=True)
    pool = proc.pool
    proc.send("/gain", -14.0)
    stream = RealtimeStream(pool, blocksize=256).start()
    keys = rtmidi.MidiOut(rtapi=rtmidi.API_UNIX_JACK, name="sb-mpe")
    keys.open_virtual_port("sb-mpe-keys")
    midi = MidiInput(proc, MidiMap(mpe="lower"), port="sb-mpe-keys", api="jack").start()
    notes = [55, 57, 60, 62, 64, 67, 69, 72]
    sent = 0

    def send(message):
        nonlocal sent
        keys.send_message(message)
        sent += 1
        time.sleep(0.007)  # one message per JACK period (5.3 ms): rtmidi's JACK output loses more

    try:
        time.sleep(0.3)
        for k, note in enumerate(notes):
            send([0x91 + k, note, 40])
        time.sleep(1.0)
        x0 = stream.xruns
        time.sleep(phase_s)  # the floor: the same stream and notes, no expression
        floor = stream.xruns - x0
        x1 = stream.xruns
        end = time.monotonic() + phase_s
        step = 0
        while time.monotonic() < end:
            for k in range(len(notes)):
                wheel = 8192 + int(1500 * np.sin(0.3 * step + k))  # about +-9 semitones at +-48
                send([0xE1 + k, wheel & 0x7F, wheel >> 7])
                send([0xD1 + k, 40 + int(60 * (1 + np.sin(0.2 * step + 2 * k)) / 2)])
            step += 1
        xruns = stream.xruns - x1
        time.sleep(0.2)
        handled = midi.handled
    finally:
        midi.stop()
        stream.stop()
        keys.close_port()
        keys.delete()
    assert handled >= 0.95 * sent, (handled, sent)
    assert not xruns_beyond_floor(xruns, phase_s, floor, phase_s, margin), (
        f"{xruns} xruns while 8 MPE notes were bent and pressed, floor {floor}")
    bends = pool.ctrl[:8, C.K_BEND]
    assert len(np.unique(np.round(bends, 9))) == 8 and np.all(bends != 1.0), "each note bent by its own channel"
    forces = pool.ctrl[:8, C.K_FORCE_T]
    assert len(np.unique(forces)) > 1, "each note pressed by its own channel"
    assert pool.stats[C.S_RESETS] == 0 and pool.stats[C.S_NONFINITE] == 0

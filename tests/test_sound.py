"""How the bank sounds and plays, on a subset of bowls and notes (tools/bank_report.py does all of them).

- a strike on a split bowl beats at |f_A - f_B| per pair, in both channels,
  which differ; no (n,0) partial sits on a node of either default listener;
- MIDI notes sound their equal-tempered pitch within 3 cents, struck (the
  pitch heard of the pair) and rubbed (the frequency the bowl sings at);
- a bowl rubbed with its own playing defaults sings (2,0) and stays on it;
- a MIDI rub speaks (within 6 dB of its steady level) within 3 s;
- the examples, the playing presets and the MIDI map at full velocity peak at
  or below -1 dBFS at the default gain.
"""


import numpy as np
import pytest

import singingbowl as sb
from singingbowl.params import BY_ID
from singingbowl.analysis import (band_power, beat_frequency, dominant_frequency, heard_pitch, pair_bands,
                                  rms_envelope)
from singingbowl.synth.midi import MidiMapper
from singingbowl.synth.processor import Processor

FS = 48000.0


@pytest.mark.parametrize("name", ["inacio-bowl2", "inacio-bowl4", "scaled-110"])  # split; no split (standing)
def test_a_strike_beats_in_stereo_survives_mono_and_loses_no_partial(name):
    """The default microphone pair: every partial (n,0), n <= 8, keeps its level in the mono sum (within
    3 dB of the channels' mean), is heard in both channels within 20 dB of its best azimuth, the
    channels differ, and split pairs beat at |f_A - f_B| in both."""
    bowl = sb.load_bowl(name)
    azimuths = tuple(float(a) for a in np.arange(0.0, 180.0, 5.0))
    pair = sb.Listener().azimuths_deg
    assert sb.Listener().mic is not None and pair == (BY_ID["listener_left"].default,
                                                      BY_ID["listener_right"].default)
    r = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=3.0, diagnostics=False,
                    listener=pair + azimuths)
    check_stereo(bowl, r.listener)
    left, right = r.listener[0], r.listener[1]
    lo, hi = pair_bands(bowl)
    for i, n in enumerate(bowl.orders):
        split = abs(bowl.frequency_b_hz[i] - bowl.frequency_a_hz[i])
        if split > 0.5 and n <= 6:
            for x in (left, right):
                beat = beat_frequency(x[2400:], FS, bowl.frequency_a_hz[i], f_max=40.0, band=(lo[i], hi[i]))
                assert beat == pytest.approx(split, rel=0.05, abs=0.1), f"(n={n},0) beats at |f_A - f_B|"


@pytest.mark.parametrize("name", ["imbery-285", "terwagne-tibet1"])
def test_a_rub_survives_mono(name):
    bowl = sb.load_bowl(name)
    azimuths = tuple(float(a) for a in np.arange(0.0, 180.0, 5.0))
    r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=10.0,
                    diagnostics=False, listener=sb.Listener().azimuths_deg + azimuths)
    check_stereo(bowl, r.listener[:, int(5 * FS):])


def check_stereo(bowl, channels):
    """The criteria of a stereo that survives mono (channels 0, 1: the pair; the rest: azimuths round the rim)."""
    lo, hi = pair_bands(bowl)
    left, right = channels[0], channels[1]
    assert abs(np.corrcoef(left, right)[0, 1]) < 0.99, "the channels differ"
    mono = 0.5 * (left + right)
    for i, n in enumerate(bowl.orders):
        if n > 8 or max(bowl.frequency_a_hz[i], bowl.frequency_b_hz[i]) > 0.45 * FS:
            continue
        levels = [band_power(x, FS, lo[i], hi[i]) for x in channels]
        if max(levels[:2]) < 1e-30:
            continue
        best = max(levels[2:])
        for ch in (0, 1):
            assert 10 * np.log10(levels[ch] / best) > -20, f"(n={n},0) on a node of channel {ch}"
        mean_db = 0.5 * (10 * np.log10(levels[0]) + 10 * np.log10(levels[1]))
        mono_db = 10 * np.log10(band_power(mono, FS, lo[i], hi[i]))
        assert abs(mono_db - mean_db) < 3.0, f"(n={n},0): mono {mono_db - mean_db:+.1f} dB re the channels"


def test_the_old_rim_listeners_lose_the_fundamental_in_mono():
    """Why the default changed: rim listeners at -27 and +70 deg hear the rubbed (2,0) in opposite phase."""
    bowl = sb.load_bowl("inacio-bowl2")
    r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=8.0,
                    diagnostics=False, listener=(-27.0, 70.0))
    x = r.listener[:, int(4 * FS):]
    lo, hi = pair_bands(bowl)
    mono = band_power(0.5 * (x[0] + x[1]), FS, lo[0], hi[0])
    each = 0.5 * sum(10 * np.log10(band_power(c, FS, lo[0], hi[0])) for c in x)
    assert 10 * np.log10(mono) - each < -10


@pytest.fixture(scope="module")
def instrument():
    p = Processor(voices=1)
    p.prepare(FS, 4800)
    return p


def play_note(note, velocity, seconds):
    proc = Processor(voices=1)
    proc.prepare(FS, 4800)
    mapper = MidiMapper(proc)
    assert mapper.bank.note_preset[0 if velocity >= 64 else 1, note] >= 0, f"note {note} is in the bank's range"
    audio = proc.render_messages([(0, mapper.feed, (0x90, note, velocity))], int(seconds * FS)).astype(np.float64)
    return audio, 440.0 * 2 ** ((note - 69) / 12)


@pytest.mark.parametrize("note", [40, 62, 69, 77])
def test_a_struck_note_is_in_tune(note):
    audio, target = play_note(note, 127, 4.0)
    heard = heard_pitch(audio, FS, target * 2 ** (-3 / 12), target * 2 ** (3 / 12))
    assert abs(1200 * np.log2(heard / target)) < 3.0
    assert 20 * np.log10(np.abs(audio).max()) <= -1.0, "full velocity stays below -1 dBFS"


@pytest.mark.parametrize("note", [35, 62, 69, 77])
def test_a_rubbed_note_sings_in_tune_and_speaks_within_3_s(note):
    audio, target = play_note(note, 40, 12.0)
    heard = heard_pitch(audio[:, int(6 * FS):], FS, target * 2 ** (-3 / 12), target * 2 ** (3 / 12))
    assert abs(1200 * np.log2(heard / target)) < 3.0
    t, env = rms_envelope(audio[0], FS, 0.05)
    steady = env[t > 9].mean()
    assert t[np.argmax(env >= steady / 2)] < 3.0, "within 6 dB of its steady level within 3 s"
    assert 20 * np.log10(np.abs(audio).max()) <= -1.0


@pytest.mark.parametrize("name", ["inacio-bowl3", "scaled-600", "imbery-285"])
def test_small_and_thick_bowls_sing_their_fundamental_with_their_defaults(name):
    """These sang (3,0) with the old global defaults (soft puja, 3 N, 0.3 m/s)."""
    bowl = sb.load_bowl(name)
    r = sb.simulate(bowl, bowl.play_puja, force=bowl.play_force_n, speed=bowl.play_speed_m_per_s, duration=30.0,
                    sample_rate=FS, listener=[0.0], diagnostics=False)
    x = r.listener[0]
    for t0 in (5.0, 15.0, 25.0):
        f = dominant_frequency(x[int(t0 * FS):int((t0 + 5) * FS)], FS)
        lo, hi = pair_bands(bowl)
        assert lo[0] < f < hi[0], f"sings (2,0) at {t0:g}-{t0 + 5:g} s (got {f:.1f} Hz)"


def test_examples_and_playing_presets_leave_headroom(tmp_path):
    from singingbowl.presets import available
    from singingbowl.synth.cli import main

    outs = []
    for name in available("playing"):
        out = tmp_path / f"{name}.wav"
        assert main(["render", str(out), "--preset", name, "--seconds", "6", "--no-progress"]) == 0
        outs.append(out)
    out = tmp_path / "score.wav"
    assert main(["render", str(out), "--score", "examples/score.toml", "--no-progress"]) == 0
    outs.append(out)
    import soundfile as sf

    for out in outs:
        x, _ = sf.read(out)
        assert 20 * np.log10(np.abs(x).max()) <= -1.0, out.name

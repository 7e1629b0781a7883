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
from singingbowl.analysis import (band_power, beat_frequency, dominant_frequency, heard_pitch, pair_bands,
                                  rms_envelope)
from singingbowl.synth.midi import MidiMapper
from singingbowl.synth.processor import Processor

FS = 48000.0


@pytest.mark.parametrize("name", ["inacio-bowl2", "inacio-bowl4"])  # split pairs; no split (a standing wave)
def test_a_strike_beats_in_stereo_and_loses_no_partial(name):
    bowl = sb.load_bowl(name)
    azimuths = tuple(float(a) for a in np.arange(0.0, 180.0, 10.0))
    r = sb.simulate(bowl, "rigid", force=0.0, speed=0.0, strike=1.0, duration=3.0, diagnostics=False,
                    listener=(-27.0, 70.0) + azimuths)
    assert sb.Listener().azimuths_deg == (-27.0, 70.0), "the default stereo pair"
    lo, hi = pair_bands(bowl)
    left, right = r.listener[0], r.listener[1]
    assert abs(np.corrcoef(left, right)[0, 1]) < 0.99, "the channels differ"
    for i, n in enumerate(bowl.orders):
        if n > 8:
            continue
        levels = [band_power(x, FS, lo[i], hi[i]) for x in r.listener]
        best = max(levels[2:])
        for ch in (0, 1):
            assert 10 * np.log10(levels[ch] / best) > -20, f"(n={n},0) on a node of channel {ch}"
        split = abs(bowl.frequency_b_hz[i] - bowl.frequency_a_hz[i])
        if split > 0.5 and n <= 6:
            for x in (left, right):
                beat = beat_frequency(x[2400:], FS, bowl.frequency_a_hz[i], f_max=40.0, band=(lo[i], hi[i]))
                assert beat == pytest.approx(split, rel=0.05, abs=0.1), f"(n={n},0) beats at |f_A - f_B|"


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

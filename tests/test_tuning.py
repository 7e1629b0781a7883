"""Tunings: a reference pitch, Scala scales with their keyboard maps, and the natural map."""

from pathlib import Path

import mido
import numpy as np
import pytest
import soundfile as sf

from singingbowl.analysis import heard_pitch
from singingbowl.synth.cli import main
from singingbowl.synth.midi import MidiBank, MidiMap
from singingbowl.synth.tuning import TuningError, equal_tempered, key_frequencies, load_kbm, load_scl

DATA = Path(__file__).resolve().parent / "data"
SCL, KBM = DATA / "just.scl", DATA / "white-432.kbm"


def test_scala_pitches_and_keyboard_map_follow_the_formats_rules():
    cents = load_scl(SCL)
    assert len(cents) == 7 and cents[-1] == pytest.approx(1200.0) and cents[3] == pytest.approx(701.955, abs=1e-3)
    hz = key_frequencies(cents, load_kbm(KBM))
    assert hz[69] == pytest.approx(432.0) and hz[60] == pytest.approx(432.0 * 3 / 5)
    assert hz[64] == pytest.approx(432.0 * 3 / 5 * 5 / 4) and hz[72] == pytest.approx(2 * hz[60])
    assert np.isnan(hz[61]) and np.isnan(hz[70]), "black keys are not mapped"
    plain = key_frequencies(cents)  # no .kbm: degree 0 on key 60 at its equal-tempered pitch
    assert plain[60] == pytest.approx(equal_tempered()[60]) and plain[64] == pytest.approx(plain[60] * 3 / 2)
    assert equal_tempered(432.0)[69] == 432.0


@pytest.mark.parametrize("text,fragment", [
    ("scale\n x\n", "line 2: the number of notes must be a whole number"),
    ("scale\n 3\n 9/8\n 5/4\n", "3 notes announced on line 2, 2 given"),
    ("scale\n 2\n 9/8\n one\n", "line 4: 'one' is not a pitch"),
    ("scale\n 1\n -3/2\n", "line 3: the ratio -3/2 must be positive"),
])
def test_bad_scala_files_name_the_file_and_line(tmp_path, text, fragment):
    path = tmp_path / "bad.scl"
    path.write_text(text)
    with pytest.raises(TuningError) as info:
        load_scl(path)
    assert fragment in str(info.value) and str(path) in str(info.value)


def _clip(tmp_path, notes, velocity=110):
    mid = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack()
    mid.tracks.append(track)
    for k, note in enumerate(notes):
        track.append(mido.Message("note_on", note=note, velocity=velocity, time=0 if k == 0 else 1920))  # 2 s
    path = tmp_path / "clip.mid"
    mid.save(path)
    return path


@pytest.mark.parametrize("extra,notes,targets", [
    (["--tuning", str(SCL), "--keyboard-map", str(KBM)], [60, 64, 69], [259.2, 324.0, 432.0]),
    (["--a4", "432"], [69, 57], [432.0, 216.0]),
])
def test_a_tunings_pitches_are_sounded_within_3_cents(tmp_path, capsys, extra, notes, targets):
    out = tmp_path / "t.wav"
    assert main(["render", str(out), "--midi", str(_clip(tmp_path, notes)), "--voices", "4", "--tail", "0",
                 "--seconds", str(2 * len(notes)), "--no-progress", *extra]) == 0
    audio, fs = sf.read(out, always_2d=True)
    for k, target in enumerate(targets):
        part = audio[int(2 * k * fs):int((2 * k + 1.9) * fs)].T
        heard = heard_pitch(part, fs, target * 2 ** (-1 / 12), target * 2 ** (1 / 12))
        assert abs(1200 * np.log2(heard / target)) < 3.0, (target, heard)


def test_unmapped_keys_play_nothing_and_the_natural_map_plays_each_bowl_at_its_own_pitch():
    bank = MidiBank(MidiMap(tuning_scl=str(SCL), keyboard_map=str(KBM)))
    assert bank.tune(61) is None and bank.tune(60) is not None
    natural = MidiBank(MidiMap(keys="natural"))
    played = [natural.tune(k) for k in range(128)]
    assert sum(t is not None for t in played) == len(natural.bank), "one key per bank bowl"
    assert all(shift == 0.0 for t in played if t is not None for shift in [t[1]])


def test_tuning_options_without_midi_are_one_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["render", str(tmp_path / "x.wav"), "--a4", "432"])
    assert info.value.code == 2 and "go with --midi" in capsys.readouterr().err
    bad = tmp_path / "bad.scl"
    bad.write_text("x\n")
    assert main(["render", str(tmp_path / "x.wav"), "--midi", str(_clip(tmp_path, [60])), "--tuning",
                 str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.scl" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1

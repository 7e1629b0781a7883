"""The preset bank (issue 4): sizes and pitches, pujas, playing presets, scaling, fill, split, user presets, fitting."""

import sys
from pathlib import Path

import numpy as np
import pytest

import singingbowl as sb
from singingbowl.presets import PresetError, available, load_playing
from singingbowl.scaling import fill_factor, scale_bowl, split_frequencies, thickness_from_frequency
from singingbowl.synth.cli import main
from singingbowl.synth.midi import MidiMap

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def user_presets(tmp_path, monkeypatch):
    monkeypatch.setenv("SINGINGBOWL_PRESET_DIR", str(tmp_path))
    return tmp_path


def f2(bowl):
    return 0.5 * (bowl.frequency_a_hz[0] + bowl.frequency_b_hz[0])


def test_bank_spans_60_to_600_hz_with_ten_or_more_sizes():
    bowls = [sb.load_bowl(n) for n in available("bowls")]
    assert len(bowls) >= 10
    freqs = sorted(f2(b) for b in bowls)
    assert freqs[0] == pytest.approx(60, rel=0.02) and freqs[-1] == pytest.approx(600, rel=0.02)
    for b in bowls:
        assert b.n_modes >= 7, b.name
        assert np.all(np.isfinite([b.radius_m, b.mass_kg, b.thickness_m]))
        assert np.all(np.diff(b.damping_a) >= 0) or b.name == "inacio-bowl2", "damping rises with order"
        assert b.source and ("measured" in b.source or "Scaled" in b.source or "scaled" in b.source)
        assert b.mass_a_kg[0] == pytest.approx(0.1912 * b.mass_kg, rel=1e-3), "modal masses scale with the bowl"


def test_every_note_of_the_midi_range_is_within_four_semitones_of_a_bank_bowl():
    notes = [69 + 12 * np.log2(f2(sb.load_bowl(n)) / 440) for n in MidiMap().bank]
    for note in range(31, 79):
        assert min(abs(note - b) for b in notes) <= 4.0, note


def test_mode_ratios_drift_with_size_as_measured():
    small, large = sb.load_bowl("terwagne-tibet4"), sb.load_bowl("wang-large-67")
    r = lambda b: b.frequency_a_hz[1] / b.frequency_a_hz[0]
    assert r(small) < 2.85 < 2.9 < r(large) < 3.05


def test_pujas_cover_the_materials_and_the_paper():
    names = set(available("pujas"))
    assert {"rubber-covered", "suede-wrapped", "bare-wood", "felt", "metal-striker", "soft", "rigid"} <= names
    metal, felt = sb.load_puja("metal-striker"), sb.load_puja("felt")
    assert metal.contact_stiffness_n_per_m > 10 * sb.load_puja("rigid").contact_stiffness_n_per_m / 2
    assert felt.contact_stiffness_n_per_m < sb.load_puja("soft").contact_stiffness_n_per_m


@pytest.mark.parametrize("name", ["rub", "strike", "strike-then-rub", "gentle-internal-rub", "chattering-rub"])
def test_playing_presets_load_and_render(name, tmp_path):
    play = load_playing(name)
    assert play["bowl"] in available("bowls") and play["puja"] in available("pujas")
    assert main(["render", str(tmp_path / "p.wav"), "--preset", name, "--seconds", "0.3"]) == 0


def test_chattering_rub_is_fast_and_light_gentle_internal_is_inside():
    chat, gentle = load_playing("chattering-rub"), load_playing("gentle-internal-rub")
    assert chat["speed_m_per_s"] > 0.6 and chat["force_n"] < 1.0
    assert gentle["side"] == "internal"


def test_scaling_round_trips():
    b = sb.load_bowl("inacio-bowl1")
    big = scale_bowl(b, diameter_m=0.30, fundamental_hz=90.0, thickness_m=b.thickness_m)
    back = scale_bowl(big, diameter_m=2 * b.radius_m, fundamental_hz=f2(b), thickness_m=big.thickness_m)
    np.testing.assert_allclose(back.frequency_a_hz, b.frequency_a_hz, rtol=1e-12)
    np.testing.assert_allclose(back.mass_a_kg, b.mass_a_kg, rtol=1e-12)
    assert back.radius_m == pytest.approx(b.radius_m) and back.thickness_m == pytest.approx(b.thickness_m)
    assert f2(big) == pytest.approx(90.0)
    # the thin-shell law holds for the scaled bowl: f = C a / R^2
    assert thickness_from_frequency(f2(big), big.radius_m) == pytest.approx(big.thickness_m, rel=1e-3)


def test_split_in_cents_or_hz_shifts_the_pair_by_the_documented_amount(tmp_path):
    text = """schema_version = 2
[bowl]
name = "s"
diameter_m = 0.15
mass_kg = 0.6
wall_thickness_m = 0.0034
[modes]
orders = [2, 3]
frequency_hz = [240.0, 650.0]
damping_ratio = 5e-5
"""
    p = tmp_path / "s.toml"
    p.write_text(text + "split_cents = [10.0, 0.0]\n")
    b = sb.load_bowl(p)
    assert 1200 * np.log2(b.frequency_b_hz[0] / b.frequency_a_hz[0]) == pytest.approx(10.0)
    assert np.sqrt(b.frequency_a_hz[0] * b.frequency_b_hz[0]) == pytest.approx(240.0)
    assert b.frequency_a_hz[1] == b.frequency_b_hz[1] == 650.0
    p.write_text(text + "split_hz = 1.5\n")
    b = sb.load_bowl(p)
    assert b.frequency_b_hz - b.frequency_a_hz == pytest.approx([1.5, 1.5])
    fa, fb = split_frequencies([100.0], [1200.0])
    assert fb[0] / fa[0] == pytest.approx(2.0)


def test_fill_level_lowers_the_pitch_by_the_terwagne_bush_law(tmp_path):
    base = (ROOT / "presets" / "bowls" / "terwagne-tibet1.toml").read_text()
    full = tmp_path / "full.toml"
    full.write_text(base.replace("wall_thickness_m = 0.0034", "wall_thickness_m = 0.0034\nfill_level = 1.0"))
    half = tmp_path / "half.toml"
    half.write_text(base.replace("wall_thickness_m = 0.0034", "wall_thickness_m = 0.0034\nfill_level = 0.5"))
    empty, wet, halfway = sb.load_bowl("terwagne-tibet1"), sb.load_bowl(full), sb.load_bowl(half)
    drop = 1 - wet.frequency_a_hz / empty.frequency_a_hz
    assert np.all((drop > 0.19) & (drop < 0.24)), "a full bowl sounds 20-23 % lower (236 -> 188 Hz measured)"
    assert f2(wet) == pytest.approx(188, rel=0.03)
    k = fill_factor(0.5, empty.radius_m, empty.thickness_m)
    np.testing.assert_allclose(halfway.frequency_a_hz, empty.frequency_a_hz * k)
    assert 1 - k < 0.05, "the law goes as (H/H0)^4: half full is barely lower"
    assert np.all(wet.damping_a > empty.damping_a), "the water adds damping"
    r = sb.simulate(wet, "felt", force=0.0, speed=0.0, strike=1.0, duration=0.5)
    assert not r.unstable


def test_version_1_presets_are_migrated(tmp_path):
    old = """schema_version = 1
[bowl]
name = "old"
diameter_m = 0.152
mass_kg = 0.563
[modes]
orders = [2, 3]
frequency_a_hz = [310.2, 828.1]
damping_ratio = 5e-5
"""
    p = tmp_path / "old.toml"
    p.write_text(old)
    b = sb.load_bowl(p)
    assert b.thickness_m == pytest.approx(thickness_from_frequency(310.2, 0.076))


def test_user_presets_resolve_before_factory_ones(user_presets):
    assert main(["presets", "new", "--from", "inacio-bowl2", "--diameter", "0.2", "--fundamental", "200",
                 "--name", "my-bowl"]) == 0
    mine = sb.load_bowl("my-bowl")
    assert f2(mine) == pytest.approx(200.0) and mine.radius_m == pytest.approx(0.1)
    assert "my-bowl" in available("bowls")
    (user_presets / "bowls" / "inacio-bowl2.toml").write_text(
        (user_presets / "bowls" / "my-bowl.toml").read_text())
    assert f2(sb.load_bowl("inacio-bowl2")) == pytest.approx(200.0), "the user's copy shadows the factory one"


def test_presets_cli_list_and_show(capsys):
    assert main(["presets", "list"]) == 0
    out = capsys.readouterr().out
    assert "inacio-bowl2" in out and "311.1 Hz" in out and "152 mm" in out
    assert main(["presets", "show", "felt"]) == 0
    assert "contact_stiffness_n_per_m" in capsys.readouterr().out
    assert main(["presets", "show", "nothing-like-this"]) == 2


def test_bad_playing_preset_names_its_key(user_presets):
    (user_presets / "playing").mkdir()
    (user_presets / "playing" / "bad.toml").write_text(
        'schema_version = 2\n[playing]\nbowl = "no-such-bowl"\npuja = "soft"\n')
    with pytest.raises(PresetError, match="'playing.bowl' = 'no-such-bowl'"):
        load_playing("bad")


def test_fit_recovers_a_struck_bowl_from_a_noisy_reverberant_recording():
    sys.path.insert(0, str(ROOT / "tools"))
    from fit_bowl import degraded_strike

    from singingbowl.identify import identify_modes

    y, bowl, fs = degraded_strike("inacio-bowl1", 8.0, np.random.default_rng(11))
    fits = identify_modes(y, fs, 7)
    assert {2, 3, 4, 5, 6} <= {f.order for f in fits}
    for f in fits:
        i = bowl.orders.index(f.order)
        assert f.frequency_a_hz == pytest.approx(bowl.frequency_a_hz[i], rel=1e-3)
        assert f.frequency_b_hz == pytest.approx(bowl.frequency_b_hz[i], rel=1e-3)
        assert f.damping_a == pytest.approx(bowl.damping_a[i], rel=0.2)
        assert f.damping_b == pytest.approx(bowl.damping_b[i], rel=0.2)
    assert next(f for f in fits if f.order == 5).split_resolved, "the 0.3 Hz split of (5,0) is resolved"


def test_fit_tool_writes_a_preset_that_loads(tmp_path):
    import soundfile as sf

    sys.path.insert(0, str(ROOT / "tools"))
    from fit_bowl import degraded_strike
    from fit_bowl import main as fit_main

    y, _, fs = degraded_strike("inacio-bowl2", 5.0, np.random.default_rng(2))
    wav = tmp_path / "rec.wav"
    sf.write(wav, 0.5 * y / np.abs(y).max(), int(fs))
    out = tmp_path / "mine.toml"
    assert fit_main([str(wav), "--diameter", "0.152", "--mass", "0.563", "-o", str(out)]) == 0
    mine = sb.load_bowl(out)
    assert f2(mine) == pytest.approx(311.15, rel=1e-3)
    r = sb.simulate(mine, "felt", force=0.0, speed=0.0, strike=1.0, duration=0.3)
    assert not r.unstable


def test_fit_tool_writes_the_recorded_levels_as_radiation_weights(tmp_path):
    """A bowl whose orders radiate unequally, recorded at one microphone 40 deg from the strike:
    the fitted preset's radiation weights are those of the bowl, and its strike has the recording's levels."""
    import soundfile as sf

    sys.path.insert(0, str(ROOT / "tools"))
    from fit_bowl import main as fit_main

    from singingbowl.analysis import band_power, pair_bands
    from singingbowl.model import Bowl

    base = sb.load_bowl("inacio-bowl2")
    weights = np.array([1.0, 0.5, 2.0, 1.0, 0.3, 1.0, 1.0])
    true = Bowl(**{**vars(base), "radiation_weight": weights})
    x = sb.simulate(true, "rigid", force=0.0, speed=0.0, strike=1.0, duration=5.0, listener=[9.0 + 40.0],
                    diagnostics=False).listener[0]
    wav = tmp_path / "rec.wav"
    sf.write(wav, 0.5 * x / np.abs(x).max(), 48000)
    out = tmp_path / "mine.toml"
    assert fit_main([str(wav), "--diameter", "0.152", "--mass", "0.563", "-o", str(out), "--mic-angle", "40"]) == 0
    mine = sb.load_bowl(out)
    assert mine.orders[:5] == (2, 3, 4, 5, 6)
    assert mine.radiation_weight[:5] == pytest.approx(weights[:5], rel=0.03)
    again = sb.simulate(mine, "rigid", force=0.0, speed=0.0, strike=1.0, duration=1.3, listener=[49.0],
                        diagnostics=False).listener[0]
    lo, hi = pair_bands(mine)
    rec = [band_power(x[14400:62400], 48000, a, b) for a, b in zip(lo[:5], hi[:5])]
    sim = [band_power(again[14400:62400], 48000, a, b) for a, b in zip(lo[:5], hi[:5])]
    rel_db = 10 * np.log10(np.array(sim) / sim[0]) - 10 * np.log10(np.array(rec) / rec[0])
    assert np.all(np.abs(rel_db) < 0.5), rel_db
    # without the microphone's azimuth the model is averaged over azimuths: the weights are then
    # the bowl's times 2 cos^2 n(40 deg) on average, not the bowl's (documented)
    blind = tmp_path / "blind.toml"
    assert fit_main([str(wav), "--diameter", "0.152", "--mass", "0.563", "-o", str(blind)]) == 0
    assert "azimuth unknown" in sb.load_bowl(blind).source


@pytest.mark.parametrize("name", available("pujas"))
def test_every_factory_puja_strikes_and_rubs_stably(name):
    puja = sb.load_puja(name)
    assert puja.source
    for kw in (dict(force=0.0, speed=0.0, strike=1.0), dict(force=3.0, speed=0.3)):
        r = sb.simulate("inacio-bowl1", puja, duration=0.2, **kw)
        assert not r.unstable and np.abs(r.listener).max() > 0


def test_fit_tool_refuses_recordings_it_cannot_fit(tmp_path, capsys):
    """Silence, clipping, mains hum, a recording too short, and a rub instead of a strike are
    refused with what is wrong (or fitted with a warning given --force); -o into a missing
    folder fails before any work."""
    import importlib.util

    import soundfile as sf

    spec = importlib.util.spec_from_file_location("fit_bowl", ROOT / "tools" / "fit_bowl.py")
    fit = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fit)
    rng = np.random.default_rng(3)
    strike, _, fs = fit.degraded_strike("inacio-bowl1", 6.0, rng)
    strike = 0.5 * strike / np.abs(strike).max()
    t = np.arange(len(strike)) / fs
    cases = {
        "silent": np.zeros_like(strike),
        "clipped": np.clip(strike, -0.25, 0.25),
        "hum": strike + 0.2 * np.sin(2 * np.pi * 50 * t),
        "short": strike[:int(2.0 * fs)],
        "not_a_strike": 0.3 * np.sin(2 * np.pi * 220 * t) * (1 + 0.1 * np.sin(2 * np.pi * 2 * t)),
    }
    args = ["--diameter", "0.18", "--mass", "0.9", "-o", str(tmp_path / "b.toml")]
    for kind, x in cases.items():
        path = tmp_path / f"{kind}.wav"
        sf.write(path, x, int(fs))
        assert [k for k, _ in fit.recording_problems(x, fs)] == [kind], kind
        assert fit.main([str(path), *args]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and not (tmp_path / "b.toml").exists()
    path = tmp_path / "good.wav"
    sf.write(path, strike, int(fs))
    assert fit.recording_problems(strike, fs) == []
    assert fit.main([str(path), "--diameter", "0.18", "--mass", "0.9", "-o", str(tmp_path / "nodir" / "b")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert fit.main([str(tmp_path / "hum.wav"), *args, "--force"]) == 0
    assert "warning" in capsys.readouterr().err and (tmp_path / "b.toml").exists()

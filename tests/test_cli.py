"""The command line: renders with the defaults, and refuses bad input clearly."""

import subprocess
import sys

import numpy as np
import pytest
import soundfile as sf

from singingbowl.synth.cli import main


def test_render_with_defaults_writes_a_stereo_wav(tmp_path, capsys):
    out = tmp_path / "bowl.wav"
    assert main(["render", str(out), "--seconds", "0.5", "--tail", "0"]) == 0
    data, rate = sf.read(out)
    assert rate == 48000 and data.shape == (24000, 2)
    assert np.all(np.isfinite(data)) and np.abs(data).max() > 0
    assert "wrote" in capsys.readouterr().out
    assert np.all(data[-1] == 0.0), "--tail 0: the exact length, faded to zero"


def test_a_render_ends_naturally_the_stick_lifts_and_the_bowl_rings_out(tmp_path, capsys):
    """At --seconds the stick lifts and the bowl rings on until 60 dB below the peak (at most
    60 s), then the last 10 ms fade to exact zero: no click at the end (it ended at full level)."""
    from singingbowl.synth.offline.endings import FADE_S, TAIL_CAP_S, fade_window

    out = tmp_path / "ring.wav"
    assert main(["render", str(out), "--strike", "1.0", "--puja", "rigid", "--seconds", "0.5"]) == 0
    data, rate = sf.read(out)
    peak = np.abs(data).max()
    assert 0.5 * rate + 0.05 * rate < data.shape[0] < (0.5 + TAIL_CAP_S) * rate
    fade = int(FADE_S * rate)
    before = np.abs(data[-fade - 4800:-fade]).max()
    assert before <= peak * 10 ** (-60 / 20) * 1.5, "rang out to about -60 dB"
    assert np.all(data[-1] == 0.0) and np.abs(data[-fade:]).max() <= before
    assert "rings to -60 dB re peak" in capsys.readouterr().out
    # a fixed tail: exactly that long, faded over its last 10 ms
    fixed = tmp_path / "fixed.wav"
    assert main(["render", str(fixed), "--seconds", "1.0", "--tail", "1.5"]) == 0
    rub, _ = sf.read(fixed)
    assert rub.shape[0] == int(2.5 * rate) and np.all(rub[-1] == 0.0)
    assert np.abs(rub[int(1.4 * rate):int(1.5 * rate)]).max() > 0.01, "the bowl rings on after the lift"
    assert len(fade_window(480)) == 480 and fade_window(480)[-1] == 0.0


def test_diagnostics_archive_holds_the_documented_arrays(tmp_path):
    npz = tmp_path / "d.npz"
    assert main(["render", str(tmp_path / "b.wav"), "--seconds", "0.2", "--diagnostics", str(npz)]) == 0
    d = np.load(npz)
    for key in ("t", "radial_velocity_contact", "tangential_velocity_contact", "radial_force", "friction_force",
                "listener", "power_friction", "power_modal_damping", "power_contact_damping", "energy_modal",
                "param_bowl", "param_dt_s", "param_force_n"):
        assert key in d.files, key
    assert d["listener"].shape == (2, 9600)
    assert str(d["param_bowl"]) == "inacio-bowl2"


def test_strike_pcm24_and_gain(tmp_path):
    out = tmp_path / "s.wav"
    assert main(["render", str(out), "--strike", "1.0", "--seconds", "0.3", "--format", "pcm24",
                 "--gain-db", "-6", "--puja", "rigid", "--listener", "0"]) == 0
    info = sf.info(out)
    assert info.subtype == "PCM_24" and info.channels == 1


def test_every_output_says_its_real_format_and_any_sample_above_full_scale(tmp_path, capsys):
    """A float WAV above 0 dBFS is reported (it was silent); a FLAC is 24-bit unless told 16, and
    float FLAC is an error before any work; the closing line names the real format."""
    loud = tmp_path / "loud.wav"
    assert main(["render", str(loud), "--strike", "1.0", "--puja", "rigid", "--seconds", "0.3",
                 "--gain-db", "12"]) == 0
    captured = capsys.readouterr()
    assert sf.info(loud).subtype == "FLOAT" and np.abs(sf.read(loud)[0]).max() > 1.0
    assert "WAV 32-bit float" in captured.out
    assert "above full scale, kept in the float file" in captured.err
    flac = tmp_path / "g.flac"
    assert main(["render", str(flac), "--strike", "1.0", "--puja", "rigid", "--seconds", "0.3",
                 "--gain-db", "12"]) == 0
    captured = capsys.readouterr()
    assert sf.info(flac).subtype == "PCM_24" and "FLAC 24-bit integer" in captured.out
    assert "clipped in FLAC 24-bit integer" in captured.err and "float" not in captured.err
    assert main(["render", str(tmp_path / "x.flac"), "--format", "float", "--seconds", "0.3"]) == 2
    err = capsys.readouterr().err
    assert "FLAC holds integer samples only" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.flac").exists()


@pytest.mark.parametrize("args,fragment", [
    (["--force", "-1"], "--force (N) must be >= 0.0"),
    (["--speed", "fast"], "--speed (m/s) must be a number"),
    (["--seconds", "0"], "--seconds must be > 0.0"),
    (["--substeps", "0"], "--substeps must be >= 1"),
    (["--dt", "1e-6", "--substeps", "4"], "not allowed with argument"),
    (["--side", "top"], "invalid choice: 'top'"),
    (["--sample-rate", "100"], "--sample-rate (Hz) must be >= 8000"),
])
def test_bad_arguments_exit_2_with_a_clear_message(tmp_path, capsys, args, fragment):
    with pytest.raises(SystemExit) as info:
        main(["render", str(tmp_path / "x.wav"), *args])
    assert info.value.code == 2
    assert fragment in capsys.readouterr().err


def test_unknown_preset_is_one_line_not_a_traceback(tmp_path, capsys):
    assert main(["render", str(tmp_path / "x.wav"), "--bowl", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown bowl preset 'nope'" in err and "Traceback" not in err


def test_bad_output_path_is_reported_before_any_work(tmp_path, capsys, monkeypatch):
    import singingbowl

    def no_render(*a, **k):
        raise AssertionError("the render started before the output path was checked")

    monkeypatch.setattr(singingbowl, "simulate", no_render)
    assert main(["render", str(tmp_path / "no" / "dir" / "x.wav"), "--seconds", "0.05"]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["render", str(tmp_path / "x.wav"), "--diagnostics", str(tmp_path / "nodir" / "d.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err and not (tmp_path / "x.wav").exists()


def test_an_interrupted_render_leaves_no_file(tmp_path, capsys, monkeypatch):
    from singingbowl.simulate import Run

    blocks = Run.blocks

    def interrupted(self, *a, **k):  # Ctrl-C after the first block reached the file
        for k, block in enumerate(blocks(self, *a, **k)):
            if k == 1:
                raise KeyboardInterrupt
            yield block

    monkeypatch.setattr(Run, "blocks", interrupted)
    assert main(["render", str(tmp_path / "x.wav"), "--seconds", "1"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_options_that_a_score_sets_are_errors(tmp_path, capsys):
    for extra in (["--seconds", "2"], ["--force", "3"], ["--strike", "1"], ["--preset", "rub"]):
        with pytest.raises(SystemExit):
            main(["render", str(tmp_path / "x.wav"), "--score", "examples/score.toml", *extra])
        assert "cannot be used" in capsys.readouterr().err


def test_python_dash_m_runs_the_cli(tmp_path):
    out = tmp_path / "m.wav"
    proc = subprocess.run([sys.executable, "-m", "singingbowl", "render", str(out), "--seconds", "0.1"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert out.exists()


def test_long_renders_stream_in_constant_memory(tmp_path):
    """The peak memory of a render hardly grows with its length (it grew by 4 MB per second)."""
    code = ("import resource, sys; from singingbowl.synth.cli import main; "
            "assert main(['render', sys.argv[1], '--seconds', sys.argv[2], '--tail', '0', '--no-progress']) == 0; "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    peaks = []
    for seconds in ("5", "120"):
        done = subprocess.run([sys.executable, "-c", code, str(tmp_path / f"r{seconds}.wav"), seconds],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        peaks.append(int(done.stdout.split()[-1]) / 1024)  # MB
    assert peaks[1] - peaks[0] < 40, f"peak memory {peaks[0]:.0f} MB at 5 s, {peaks[1]:.0f} MB at 120 s"
    x, fs = sf.read(tmp_path / "r120.wav")
    assert x.shape == (120 * 48000, 2) and np.all(np.isfinite(x))


def test_microphone_pairs_and_distance_change_what_is_heard(tmp_path):
    """--mic and its geometry: a spaced pair hears the high orders from farther apart than ORTF (less
    alike), and a pair farther away hears the bowl quieter (1/r and the polar term)."""
    levels, corrs = {}, {}
    for name, extra in (("ortf", []), ("ab", ["--mic", "ab"]), ("far", ["--mic-distance", "3.0"])):
        out = tmp_path / f"{name}.wav"
        assert main(["render", str(out), "--strike", "1", "--puja", "rigid", "--seconds", "1", "--tail", "0",
                     *extra]) == 0
        x, _ = sf.read(out)
        levels[name] = np.sqrt(np.mean(x ** 2))
        corrs[name] = np.corrcoef(x[:, 0], x[:, 1])[0, 1]
    assert corrs["ab"] < corrs["ortf"]
    assert levels["far"] < 0.6 * levels["ortf"]


def test_the_compile_notice_says_what_it_compiles_also_with_numba_cache_dir(tmp_path):
    """A first run says what it compiles and about how long, wherever Numba keeps its cache (it was
    silent with NUMBA_CACHE_DIR set: an empty cache folder here)."""
    import os

    from singingbowl.kernel import advance_bowl
    from singingbowl.synth.cli import _cached

    assert isinstance(_cached(advance_bowl), bool)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    code = ("import sys; from singingbowl.synth.cli import _compile_notice; _compile_notice(True)")
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    want = ("compiling the physics kernel, the voices side by side, the block's commands, the instrument's "
            "block, once: about 49 s")
    assert want in first.stderr, first.stderr
    # the block is the compiled callback's: cached once it is compiled (or loaded) here
    from singingbowl.synth import callback

    callback.compiled_callback()
    assert callback.is_cached()

"""Scores: timed control events rendered offline; bad scores name line and field."""

from pathlib import Path

import numpy as np
import pytest

from singingbowl.synth.cli import main
from singingbowl.synth.processor import Processor
from singingbowl.synth.offline.score import ScoreError, load_score, render_score

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "score.toml"


def test_example_score_sings_then_stops_inside():
    score = load_score(EXAMPLE)
    assert score.duration_s == 30.0
    p = Processor(voices=score.voices)
    p.prepare(48000.0, 4800)
    audio = render_score(p, score)
    level = lambda a, b: np.abs(audio[:, int(a * 48000):int(b * 48000)]).max()
    assert level(8, 12) > 0.1, "sings by 8 s"
    assert level(18, 20) < 0.1 * level(8, 12), "inside it has stopped singing"


def test_ramp_reaches_its_value():
    import singingbowl.synth.offline.score as sc

    from singingbowl.synth import commands as C
    from singingbowl.synth.control import parse

    p = Processor(voices=1)
    p.prepare(48000.0, 512)
    score = sc.Score(1.0, 1, None, None, [(0.0, tuple(parse("/bowl/0/speed", (0.5,), 1)), 0.5)])
    messages = sc.expand(score, 48000.0)
    assert len(messages) == round(0.5 * 48000 / sc.RAMP_STEP_SAMPLES)  # a step every 32 samples
    assert [e.value for _, e in messages[-2:]] == pytest.approx([0.5 - 0.2 / len(messages), 0.5])
    render_score(p, score)
    assert p.get_parameter("speed", 0) == 0.5
    assert p.pool.ctrl[0, C.K_SPEED_T] == 0.5  # the block's target speed


@pytest.mark.parametrize("body,fragment", [
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\naddress = "/bowl/0/force"\nvalue = -2\n',
     "event 1 (line 3): key 'value' = -2: /bowl/0/force: -2 is out of range: allowed 0 to 20 N"),
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 9\naddress = "/bowl/0/press"\n', "key 'time_s' = 9"),
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\nadress = "/bowl/0/press"\n', "did you mean 'address'"),
    ('[score]\nduration = 5\n', "did you mean 'score.duration_s'"),
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\naddress = "/bowl/0/press"\nramp_s = 2\n',
     "only force, speed and /gain can ramp"),
    ('[scor]\n', "unknown key (did you mean 'score'?)"),
    # a wrong address is the address's fault, not the value's
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\naddress = "/bowl/0/forse"\nvalue = 3\n',
     "event 1 (line 3): key 'address' = '/bowl/0/forse': unknown control 'forse'"),
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\naddress = "/bowl/3/force"\nvalue = 3\n',
     "key 'address' = '/bowl/3/force': voice must be 0 to 0 or '*'"),
    ('[score]\nduration_s = 5\n[[event]]\ntime_s = 1\naddress = "/bell/0/force"\nvalue = 3\n',
     "key 'address' = '/bell/0/force': unknown address"),
])
def test_bad_scores_name_the_event_line_and_field(tmp_path, body, fragment):
    path = tmp_path / "s.toml"
    path.write_text(body)
    with pytest.raises(ScoreError) as info:
        load_score(path)
    assert fragment in str(info.value) and str(path) in str(info.value)


def test_cli_renders_a_score(tmp_path, capsys):
    out = tmp_path / "s.wav"
    score = tmp_path / "short.toml"
    score.write_text(EXAMPLE.read_text().replace("duration_s = 30.0", "duration_s = 1.0")
                     .replace("time_s = 12.0", "time_s = 0.5").replace("time_s = 20.0", "time_s = 0.9"))
    assert main(["render", str(out), "--score", str(score)]) == 0
    assert ", 1 voice," in capsys.readouterr().out


def test_cli_bad_score_is_one_line(tmp_path, capsys):
    score = tmp_path / "bad.toml"
    score.write_text("[score]\nduration_s = -1\n")
    assert main(["render", str(tmp_path / "x.wav"), "--score", str(score)]) == 2
    err = capsys.readouterr().err
    assert "duration_s" in err and "Traceback" not in err


@pytest.mark.parametrize("after_ms", [2.0, 10.0, 19.0])
def test_panic_silences_a_strike_that_waits_on_a_preset_load(tmp_path, after_ms):
    """As an OSC performer's messages arrive: a ringing bowl, a preset change with a
    strike (the strike waits for the load's fade), then /panic inside that fade. The
    panic wins: the voice is silent within its fade and stays silent."""
    t = 0.5 + after_ms / 1000
    body = ('[score]\nduration_s = 1.5\nvoices = 1\nbowl = "inacio-bowl2"\npuja = "rigid"\n'
            '[[event]]\ntime_s = 0.0\naddress = "/bowl/0/strike"\nvalue = 1.0\n'
            '[[event]]\ntime_s = 0.5\naddress = "/bowl/0/preset"\nargs = ["inacio-bowl1", "rigid", 0.0]\n'
            '[[event]]\ntime_s = 0.5\naddress = "/bowl/0/strike"\nvalue = 1.0\n'
            f'[[event]]\ntime_s = {t}\naddress = "/panic"\n')
    path = tmp_path / "panic.toml"
    path.write_text(body)
    p = Processor(voices=1)
    p.prepare(FS_SCORE, 480)
    audio = render_score(p, load_score(path))
    ring = np.abs(audio[:, int(0.3 * FS_SCORE):int(0.5 * FS_SCORE)]).max()
    assert ring > 1e-2, "the first strike rings"
    after = np.abs(audio[:, int((t + 0.025) * FS_SCORE):]).max()
    assert after == 0.0, f"{20 * np.log10(after / ring):.1f} dB re the ring after the panic"


FS_SCORE = 48000.0

"""Every bad input a user gives gets one line that names the file and what is wrong, exit status 2.

The cases include those of issue 11. With ``SB_WRITE_DOCS=1`` the test also writes the table
of cases, messages and exit statuses to docs/reports/bad-inputs.md.
"""

import importlib.util
import os
import re
from pathlib import Path

import mido
import numpy as np
import pytest
import soundfile as sf

from singingbowl.synth.cli import main

ROOT = Path(__file__).resolve().parents[1]
GOOD_BOWL = (ROOT / "presets" / "bowls" / "inacio-bowl2.toml").read_bytes()


def fit_tool():
    spec = importlib.util.spec_from_file_location("fit_bowl", ROOT / "tools" / "fit_bowl.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def with_env(name, value, run):
    """Run ``run()`` with the environment variable ``name`` set to ``value``."""
    def call():
        before = os.environ.get(name)
        os.environ[name] = value
        try:
            return run()
        finally:
            if before is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = before
    return call


def _midi(path, messages):
    """A one-track MIDI file of ``messages`` (delta times in ticks, 480 a beat at 120 bpm)."""
    song = mido.MidiFile(ticks_per_beat=480)
    song.tracks.append(mido.MidiTrack(messages))
    song.save(path)


def cases(tmp):
    """(what was tried, how it is run: a callable returning the exit status)"""
    (tmp / "binary.toml").write_bytes(bytes(range(256)) * 4)
    (tmp / "empty.toml").write_bytes(b"")
    (tmp / "bom.toml").write_bytes(b"\xef\xbb\xbf" + GOOD_BOWL)
    (tmp / "song.mid").write_bytes(b"MThd\x00\x00\x00\x06\x00\x01\x00\x01\x01\xe0MTrk\x00\x00\x00\x20\x00\x90")
    (tmp / "empty.mid").write_bytes(b"")
    (tmp / "text.mid").write_text("not midi")
    (tmp / "existing.toml").write_text("x")
    sf.write(tmp / "silent.wav", np.zeros(48000 * 6), 48000)
    (tmp / "zero-mode.toml").write_bytes(GOOD_BOWL.replace(b"frequency_a_hz = [310.2,", b"frequency_a_hz = [0,"))
    high = re.sub(rb"frequency_a_hz = \[.*\]", b"frequency_a_hz = [5000, 9000, 13000, 17000, 21000, 25000, 29000]",
                  GOOD_BOWL)
    high = re.sub(rb"frequency_b_hz = \[.*\]", b"frequency_b_hz = [5002, 9002, 13002, 17002, 21002, 25002, 29002]",
                  high)
    (tmp / "high.toml").write_bytes(high)  # the modes 16 times higher: (2,0) at 5 kHz
    _midi(tmp / "controllers.mid", [mido.Message("control_change", control=1, value=64, time=0)])
    _midi(tmp / "low.mid", [mido.Message("note_on", note=n, velocity=90, time=240) for n in (0, 1, 2)])
    _midi(tmp / "ten-hours.mid", [mido.Message("note_on", note=69, velocity=90, time=0),
                                  mido.Message("note_off", note=69, velocity=64, time=480 * 2 * 36000)])
    (tmp / "notes.txt").write_text("do re mi\n")
    out = str(tmp / "out.wav")
    fit = fit_tool()
    new = ["presets", "new", "--from", "inacio-bowl2", "--diameter", "0.2"]
    return [
        ("a binary file as the bowl preset", lambda: main(["render", out, "--bowl", str(tmp / "binary.toml")])),
        ("a binary file as the puja preset", lambda: main(["render", out, "--puja", str(tmp / "binary.toml")])),
        ("a binary file to presets show", lambda: main(["presets", "show", str(tmp / "binary.toml")])),
        ("an empty preset file", lambda: main(["render", out, "--bowl", str(tmp / "empty.toml")])),
        ("a preset with a UTF-8 byte-order mark (accepted)",
         lambda: main(["render", out, "--bowl", str(tmp / "bom.toml"), "--seconds", "0.05"])),
        ("an unknown preset name", lambda: main(["render", out, "--bowl", "inacio-bowl9"])),
        ("a binary score", lambda: main(["render", out, "--score", str(tmp / "binary.toml")])),
        ("a MIDI file given as the score", lambda: main(["render", out, "--score", str(tmp / "song.mid")])),
        ("a truncated MIDI file", lambda: main(["render", out, "--midi", str(tmp / "song.mid")])),
        ("an empty MIDI file", lambda: main(["render", out, "--midi", str(tmp / "empty.mid")])),
        ("a text file as the MIDI file", lambda: main(["render", out, "--midi", str(tmp / "text.mid")])),
        ("a render into a missing folder", lambda: main(["render", str(tmp / "nodir" / "x.wav")])),
        ("--diagnostics into a missing folder",
         lambda: main(["render", out, "--diagnostics", str(tmp / "nodir" / "d.npz")])),
        ("--force out of range", lambda: main(["render", out, "--force", "25"])),
        ("--room-level-db out of range", lambda: main(["render", out, "--room", "hall", "--room-level-db", "30"])),
        ("--seconds with --score", lambda: main(["render", out, "--score", "examples/score.toml", "--seconds", "2"])),
        ("--normalize with --gain-db", lambda: main(["render", out, "--normalize", "--gain-db", "3"])),
        ("presets new making a 2.9 m bowl (4795 kg)",
         lambda: main(["presets", "new", "--from", "inacio-bowl2", "--diameter", "2.9", "--fundamental", "10", "-o",
                       str(tmp / "big")])),
        ("presets new onto an existing file",
         lambda: main(["presets", "new", "--from", "inacio-bowl2", "--diameter", "0.2", "-o", str(tmp / "existing")])),
        ("SINGINGBOWL_PRESET_DIR set to a file",
         with_env("SINGINGBOWL_PRESET_DIR", str(tmp / "existing.toml"), lambda: main(["render", out]))),
        ("SINGINGBOWL_PRESET_DIR set to a file, presets list",
         with_env("SINGINGBOWL_PRESET_DIR", str(tmp / "existing.toml"), lambda: main(["presets", "list"]))),
        ("SINGINGBOWL_PRESET_DIR set to a missing folder and a user preset asked for",
         with_env("SINGINGBOWL_PRESET_DIR", str(tmp / "nodir"),
                  lambda: main(["render", out, "--bowl", "my-bowl"]))),
        ("map --dask with no scheduler there",
         lambda: main(["map", str(tmp / "m.png"), "--force", "1:2:2", "--speed", "0.2:0.3:2", "--dask",
                       "tcp://127.0.0.1:9"])),
        ("map resumed from a binary file as the partial file",
         lambda: main(["map", str(tmp / "m.png"), "--force", "1:2:2", "--speed", "0.2:0.3:2", "--partial",
                       str(tmp / "binary.toml")])),
        ("map resumed from another sweep's partial file",
         lambda: main(["map", str(tmp / "m.png"), "--force", "1:2:2", "--speed", "0.2:0.3:2", "--partial",
                       str(tmp / "existing.toml")])),
        ("a float WAV above full scale (accepted, reported)",
         lambda: main(["render", out, "--strike", "1", "--puja", "rigid", "--seconds", "0.2", "--gain-db", "12"])),
        ("a FLAC above full scale (accepted, reported)",
         lambda: main(["render", str(tmp / "g.flac"), "--strike", "1", "--puja", "rigid", "--seconds", "0.2",
                       "--gain-db", "12"])),
        ("a FLAC with --format float", lambda: main(["render", str(tmp / "x.flac"), "--format", "float"])),
        ("a bowl preset with a mode at 0 Hz", lambda: main(["render", out, "--bowl", str(tmp / "zero-mode.toml")])),
        ("a bowl whose (2,0) is above the Nyquist frequency",
         lambda: main(["render", out, "--bowl", str(tmp / "high.toml"), "--sample-rate", "8000"])),
        ("presets new into a folder that cannot be made",
         lambda: main(new + ["-o", str(tmp / "existing.toml" / "sub" / "x")])),
        ("presets new --name ' '", lambda: main(new + ["--name", " ", "-o", str(tmp / "n1")])),
        ("presets new --name '../evil'", lambda: main(new + ["--name", "../evil"])),
        ("presets new --name ''", lambda: main(new + ["--name", "", "-o", str(tmp / "n2")])),
        ("play --device 99", lambda: main(["play", "--device", "99", "--seconds", "0.5"])),
        ("--listener with --mic", lambda: main(["render", out, "--listener", "0", "--mic", "xy"])),
        ("a MIDI file with no notes (controllers only)",
         lambda: main(["render", out, "--midi", str(tmp / "controllers.mid")])),
        ("a MIDI file whose notes are all outside the bank",
         lambda: main(["render", out, "--midi", str(tmp / "low.mid")])),
        ("a MIDI file whose last event is at 10 hours", lambda: main(["render", out, "--midi",
                                                                      str(tmp / "ten-hours.mid")])),
        ("its first 0.5 s (accepted)", lambda: main(["render", out, "--midi", str(tmp / "ten-hours.mid"),
                                                     "--seconds", "0.5", "--tail", "0"])),
        ("a file name that is not UTF-8 (accepted)",
         lambda: main(["render", os.fsdecode(bytes(tmp) + b"/\xff.wav"), "--seconds", "0.05", "--tail", "0"])),
        ("play --midi-map with a text file and no MIDI input",
         lambda: main(["play", "--midi-map", str(tmp / "notes.txt"), "--seconds", "0.5"])),
        ("play --midi-map with a missing file", lambda: main(["play", "--midi-map", "/nonexistent.toml",
                                                              "--seconds", "0.5"])),
        ("play --tuning with a text file", lambda: main(["play", "--tuning", str(tmp / "notes.txt"),
                                                         "--seconds", "0.5"])),
        ("plugin build -o into a folder that cannot be made (said before any compiling)",
         lambda: main(["plugin", "build", "-o", str(tmp / "existing.toml" / "plugins")])),
        ("fit_bowl on a silent recording",
         lambda: fit.main([str(tmp / "silent.wav"), "--diameter", "0.18", "--mass", "0.9", "-o", str(tmp / "b")])),
        ("fit_bowl with -o into a missing folder",
         lambda: fit.main([str(tmp / "silent.wav"), "--diameter", "0.18", "--mass", "0.9", "-o",
                           str(tmp / "nodir" / "b")])),
    ]


def run(case, capsys):
    try:
        status = case()
    except SystemExit as exc:  # argparse
        status = exc.code
    captured = capsys.readouterr()
    return status, captured.err.strip()


def test_every_bad_input_gets_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    rows = []
    for what, case in cases(tmp_path):
        status, err = run(case, capsys)
        lines = [line for line in err.splitlines() if not line.startswith("singingbowl: compiling")]
        rows.append((what, status, lines[-1] if lines else ""))
        assert "Traceback" not in err, what
        if "accepted" in what:
            assert status == 0, (what, err)
            continue
        assert status == 2, (what, status, err)
        assert 1 <= len(lines) <= 2 and all(len(line) < 400 for line in lines), (what, lines)
    if os.environ.get("SB_WRITE_DOCS"):
        table = ["# Bad inputs and what they get", "",
                 "Written by `SB_WRITE_DOCS=1 python -m pytest tests/test_bad_inputs.py` (temporary file names "
                 "shortened to their last part).", "", "| input | exit | message |", "|---|---|---|"]
        for what, status, message in rows:
            message = message.replace(str(tmp_path) + "/", "").replace("|", "\\|")
            table.append(f"| {what} | {status} | {message} |")
        (ROOT / "docs" / "reports" / "bad-inputs.md").write_text("\n".join(table) + "\n")

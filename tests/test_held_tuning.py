"""Rubbed notes stay in tune while they are held (issue 17), and the bank's playing defaults are
chosen so that they do.

A note of the default MIDI map is played as ``render --midi`` plays it (the compiled map, one
voice, the stereo microphones at 48 kHz): a note-on at a rubbing velocity, held 30 s. Its pitch is
what a listener hears of the turning pattern's two lines, once a second
(:func:`singingbowl.analysis.held_pitch`): from the second it speaks (within 6 dB of steady) to the
end, every window within 3 cents of the key's equal-tempered pitch. The notes are the two largest
bowls' (whose song, at a paper puja, started up to 19 cents sharp and took seconds to settle), the
bowl whose default the glide criterion moved, and the two notes the issue measured flat.
``tools/held_tuning.py`` measures every rubbed note (docs/reports/held_tuning.md).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from singingbowl.analysis import held_pitch
from singingbowl.synth.midi import MidiMapper
from singingbowl.synth.processor import Processor

ROOT = Path(__file__).resolve().parents[1]
FS = 48000.0
SECONDS = 30.0
VELOCITY = 40  # below the default split velocity: a rub


def held_cents(note):
    """The held rub of ``note``: (cents from its target per window, the window it speaks in)."""
    p = Processor(voices=1)
    p.prepare(FS, 480)
    mapper = MidiMapper(p)
    target = 440.0 * 2 ** ((note - 69) / 12)
    audio = p.render_messages([(0, mapper.feed, (0x90, note, VELOCITY))], int(SECONDS * FS)).astype(np.float64)
    h = held_pitch(audio, FS, target * 2 ** (-60 / 1200), target * 2 ** (60 / 1200))
    return 1200 * np.log2(h["beats_hz"] / target), h["speaks"]


@pytest.mark.parametrize("note", [31, 35, 36, 38, 67, 72, 74])
def test_held_rub_stays_in_tune_from_the_time_it_speaks(note):
    cents, speaks = held_cents(note)
    assert speaks <= 3, f"note {note} speaks only at {speaks} s"
    held = cents[speaks:]
    assert len(held) >= 20 and np.all(np.isfinite(held))
    worst = held[np.argmax(np.abs(held))]
    assert np.all(np.abs(held) <= 3.0), f"note {note}: {worst:+.2f} cents at {speaks + np.argmax(np.abs(held))} s"


def chooser():
    spec = importlib.util.spec_from_file_location("choose_playing", ROOT / "tools" / "choose_playing.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def grid_rows(tool, puja, speak_s=1.5, steady_db=-10.0):
    return [{"bowl": "b", "puja": puja, "force_n": f, "speed_m_per_s": v, "regime": "sings", "order_end": 2,
             "speak_s": speak_s, "steady_db": steady_db + 20 * np.log10(v), "contact_fraction": 1.0,
             "unstable": False} for f in tool.FORCES for v in tool.SPEEDS]


def test_the_chooser_takes_a_song_in_tune_from_the_start_over_a_paper_puja():
    tool = chooser()
    rows = grid_rows(tool, "soft") + grid_rows(tool, "suede-wrapped")
    # the paper's puja glides 19 cents into its song; the stick stays within a fraction of a cent
    glides = {"soft": 19.0, "suede-wrapped": 0.3}
    row, margin = tool.choose(rows, glide=lambda r: glides[r["puja"]])
    assert row["puja"] == "suede-wrapped" and margin == (4, 4)
    assert row["glide_cents"] == 0.3
    # where both are in tune, the paper's puja, louder (faster) and lighter, as before
    row, _ = tool.choose(rows, glide=lambda r: 0.5)
    assert row["puja"] == "soft" and row["force_n"] <= tool.COMFORTABLE_N
    # where neither is, the glide decides nothing: the paper's puja again
    row, _ = tool.choose(rows, glide=lambda r: 10.0)
    assert row["puja"] == "soft"
    # the glide is measured only where the criteria before it leave a choice
    seen = []
    tool.choose(rows, glide=lambda r: seen.append(r) or 0.5)
    assert seen and all(r["force_n"] <= tool.COMFORTABLE_N and r["speak_s"] <= tool.QUICK_S for r in seen)
    assert len(seen) < len(rows)

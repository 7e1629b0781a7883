"""Scores: a timed list of control events (the OSC vocabulary) in a TOML file.

Example::

    [score]
    duration_s = 30.0
    voices = 1
    bowl = "inacio-bowl2"      # preset of every voice at the start (optional)
    puja = "soft"

    [[event]]                  # press at 0 s with 3 N
    time_s = 0.0
    address = "/bowl/0/force"
    value = 3.0

    [[event]]
    time_s = 0.0
    address = "/bowl/0/press"

    [[event]]                  # raise the speed to 0.4 m/s over 5 s
    time_s = 0.0
    address = "/bowl/0/speed"
    value = 0.4
    ramp_s = 5.0

    [[event]]
    time_s = 12.0
    address = "/bowl/0/side"
    value = "internal"

    [[event]]
    time_s = 20.0
    address = "/bowl/0/lift"

An event has ``time_s``, ``address`` and either ``value`` (one argument) or
``args`` (a list), and for ``force``, ``speed`` and ``/gain`` an optional
``ramp_s``: a linear ramp from the value in force at that time, sent as a
step every 32 samples (the block smooths between steps). Errors name the file,
the event, its line and the field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from singingbowl.params import BY_ID
from singingbowl.tomlfile import Table, read_toml

from ..control import ControlError, parse
from ..events import Event
from .render import MAX_SECONDS

RAMP_STEP_SAMPLES = 32
SCORE_KEYS = {"duration_s", "voices", "bowl", "puja", "sample_rate"}
EVENT_KEYS = {"time_s", "address", "value", "args", "ramp_s"}
RAMPABLE = ("force", "speed", "gain")  # the parameters a ramp_s can glide
MAX_DURATION_S = MAX_SECONDS  # s, the longest render
MAX_VOICES = 64


class ScoreError(ValueError):
    """A score file that cannot be rendered; the message names file, event, line and field."""


@dataclass
class Score:
    duration_s: float
    voices: int
    bowl: str | None
    puja: str | None
    events: list  # (time_s, events, ramp_s): the address's typed events (singingbowl.synth.events)


def _event_lines(text: str) -> list[int]:
    lines = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip().startswith("[[event]]"):
            lines.append(number)
    return lines


def load_score(path) -> Score:
    """Read and validate a score file."""
    path = Path(path)
    data = read_toml(path, ScoreError, "score")
    top = Table(path, data, "", {"score", "event"}, ScoreError)
    if not top.has("score"):
        raise ScoreError(f"{path}: missing table [score] (with duration_s)")
    head = Table(path, data["score"], "score.", SCORE_KEYS, ScoreError)
    duration = head.number("duration_s", 0.0, MAX_DURATION_S, lo_open=True, unit="s")
    voices = head.integer("voices", 1, MAX_VOICES, default=1)
    bowl = head.text("bowl", "") or None
    puja = head.text("puja", "") or None
    events_raw = data.get("event", [])
    if not isinstance(events_raw, list) or not all(isinstance(ev, dict) for ev in events_raw):
        raise ScoreError(f"{path}: 'event' must be an array of tables [[event]]")
    lines = _event_lines(data_text(path))
    events = []
    for i, raw in enumerate(events_raw):
        where = f"{path}: event {i + 1} (line {lines[i] if i < len(lines) else '?'})"
        ev = Table(where, raw, "", EVENT_KEYS, ScoreError)
        t = ev.number("time_s", 0.0, duration, unit=f"s (0 to duration_s = {duration:g})")
        address = ev.text("address")
        if ev.has("value") and ev.has("args"):
            raise ScoreError(f"{where}: give 'value' or 'args', not both")
        if ev.has("args") and not isinstance(raw["args"], list):
            raise ev.error("args", raw["args"], "must be a list of arguments")
        args = tuple(raw["args"]) if ev.has("args") else ((raw["value"],) if ev.has("value") else ())
        try:
            typed = parse(address, args, voices)
        except ControlError as exc:
            if exc.field == "address":
                raise ev.error("address", address, str(exc).removeprefix(f"{address}: ")) from None
            raise ev.error("args" if ev.has("args") else "value", args[0] if len(args) == 1 else list(args),
                           str(exc)) from None
        ramp = ev.number("ramp_s", 0.0, MAX_DURATION_S, default=0.0, unit="s")
        if ramp > 0 and not all(e.pid in RAMPABLE for e in typed):
            raise ev.error("ramp_s", ramp, f"only force, speed and /gain can ramp, not {address}")
        events.append((float(t), tuple(typed), float(ramp)))
    events.sort(key=lambda e: e[0])
    return Score(float(duration), voices, bowl, puja, events)


def data_text(path) -> str:
    """The file's text (for the line numbers of its events; read_toml has checked it)."""
    return Path(path).read_bytes().decode("utf-8", errors="replace")


def expand(score: Score, sample_rate: float) -> list:
    """The score as ``(sample, event)`` messages, ramps stepped every ``RAMP_STEP_SAMPLES``
    samples (from the value each voice has then), in time order."""
    current = {}
    out = []
    for t, events, ramp in score.events:
        start = int(round(t * sample_rate))
        if ramp > 0:
            steps = max(1, int(round(ramp * sample_rate / RAMP_STEP_SAMPLES)))
            starts = {e: current.get((e.pid, e.voice), BY_ID[e.pid].default) for e in events}
            for k in range(1, steps + 1):
                for e in events:
                    value = starts[e] + (e.value - starts[e]) * k / steps
                    out.append((start + k * RAMP_STEP_SAMPLES, Event(e.pid, e.voice, value)))
        for e in events:
            if e.pid in RAMPABLE:
                current[(e.pid, e.voice)] = e.value
            if ramp == 0:
                out.append((start, e))
    out.sort(key=lambda m: m[0])
    return out


def render_score(processor, score: Score, progress=None):
    """Render a score with a prepared :class:`singingbowl.synth.processor.Processor`.

    Returns
    -------
    np.ndarray [shape=(channels, samples)]
        The output (file full scale per m/s times the score's gain).
    """
    total = int(round(score.duration_s * processor.sample_rate))
    return processor.render_messages(expand(score, processor.sample_rate), total, progress)

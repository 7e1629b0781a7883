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

import difflib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .control import ControlError, parse
from singingbowl.params import BY_ID

RAMP_STEP_SAMPLES = 32
SCORE_KEYS = {"duration_s", "voices", "bowl", "puja", "sample_rate"}
EVENT_KEYS = {"time_s", "address", "value", "args", "ramp_s"}
RAMPABLE = {"force": "force", "speed": "speed"}


class ScoreError(ValueError):
    """A score file that cannot be rendered; the message names file, event, line and field."""


@dataclass
class Score:
    duration_s: float
    voices: int
    bowl: str | None
    puja: str | None
    events: list  # (time_s, address, args, ramp_s)


def _event_lines(text: str) -> list[int]:
    lines = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip().startswith("[[event]]"):
            lines.append(number)
    return lines


def load_score(path) -> Score:
    """Read and validate a score file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScoreError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScoreError(f"{path}: not valid TOML: {exc}") from None
    unknown = set(data) - {"score", "event"}
    if unknown:
        raise ScoreError(f"{path}: unknown table(s) {sorted(unknown)}; a score has [score] and [[event]]")
    head = data.get("score")
    if not isinstance(head, dict):
        raise ScoreError(f"{path}: missing table [score] (with duration_s)")
    for key in head:
        if key not in SCORE_KEYS:
            close = difflib.get_close_matches(key, sorted(SCORE_KEYS), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ScoreError(f"{path}: [score] unknown field '{key}'{hint}")
    duration = head.get("duration_s")
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not 0 < duration <= 3600:
        raise ScoreError(f"{path}: [score] field 'duration_s' = {duration!r}: a number of seconds, 0 < value <= 3600")
    voices = head.get("voices", 1)
    if isinstance(voices, bool) or not isinstance(voices, int) or not 1 <= voices <= 64:
        raise ScoreError(f"{path}: [score] field 'voices' = {voices!r}: a whole number 1 to 64")
    events_raw = data.get("event", [])
    if not isinstance(events_raw, list):
        raise ScoreError(f"{path}: 'event' must be an array of tables [[event]]")
    lines = _event_lines(text)
    events = []
    for i, ev in enumerate(events_raw):
        where = f"{path}: event {i + 1} (line {lines[i] if i < len(lines) else '?'})"
        for key in ev:
            if key not in EVENT_KEYS:
                close = difflib.get_close_matches(key, sorted(EVENT_KEYS), n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise ScoreError(f"{where}: unknown field '{key}'{hint}")
        t = ev.get("time_s")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or not 0 <= t <= duration:
            raise ScoreError(f"{where}: field 'time_s' = {t!r}: seconds from 0 to duration_s = {duration:g}")
        address = ev.get("address")
        if not isinstance(address, str):
            raise ScoreError(f"{where}: field 'address' = {address!r}: an OSC-style address such as '/bowl/0/force'")
        if "value" in ev and "args" in ev:
            raise ScoreError(f"{where}: give 'value' or 'args', not both")
        args = tuple(ev["args"]) if "args" in ev else ((ev["value"],) if "value" in ev else ())
        try:
            parse(address, args, voices)
        except ControlError as exc:
            raise ScoreError(f"{where}: field '{'args' if 'args' in ev else 'value'}': {exc}") from None
        ramp = ev.get("ramp_s", 0.0)
        if isinstance(ramp, bool) or not isinstance(ramp, (int, float)) or not 0 <= ramp <= 3600:
            raise ScoreError(f"{where}: field 'ramp_s' = {ramp!r}: seconds, 0 to 3600")
        if ramp > 0 and not (address.rsplit("/", 1)[-1] in RAMPABLE or address == "/gain"):
            raise ScoreError(f"{where}: field 'ramp_s': only force, speed and /gain can ramp, not {address}")
        events.append((float(t), address, args, float(ramp)))
    events.sort(key=lambda e: e[0])
    return Score(float(duration), voices, head.get("bowl"), head.get("puja"), events)


def expand(score: Score, sample_rate: float) -> list:
    """The score as ``(sample, address, args)`` messages, ramps stepped every
    ``RAMP_STEP_SAMPLES`` samples, in time order."""
    current = {}
    out = []
    for t, address, args, ramp in score.events:
        start = int(round(t * sample_rate))
        key = address.rsplit("/", 1)[-1] if address != "/gain" else "gain"
        if ramp > 0:
            voice = address.split("/")[2] if address != "/gain" else None
            start_value = current.get((key, voice), BY_ID[RAMPABLE.get(key, "gain")].default)
            end_value = float(args[0])
            steps = max(1, int(round(ramp * sample_rate / RAMP_STEP_SAMPLES)))
            for k in range(1, steps + 1):
                value = start_value + (end_value - start_value) * k / steps
                out.append((start + k * RAMP_STEP_SAMPLES, address, (value,)))
            current[(key, voice)] = end_value
        else:
            if key in RAMPABLE or key == "gain":
                voice = address.split("/")[2] if address != "/gain" else None
                current[(key, voice)] = float(args[0])
            out.append((start, address, args))
    out.sort(key=lambda e: e[0])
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

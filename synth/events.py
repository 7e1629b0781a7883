"""The one typed control event: a parameter id, a voice, a value and a frame, validated once.

OSC messages and the browser panel's (:func:`singingbowl.synth.control.parse`, where the
address strings end), scores (:mod:`singingbowl.synth.offline.score`, parsed when the file is read),
:meth:`singingbowl.synth.processor.Processor.set_parameter` and a restored state all make
:class:`Event` objects, and the instrument applies nothing else
(:meth:`singingbowl.synth.processor.Processor.apply_events`). An event is checked when it is
made, against the parameter table (:data:`singingbowl.params.PARAMETERS`): an event that
exists is valid, so nothing downstream checks it again. (MIDI does not pass through here: its
map is compiled and writes the block's commands itself, the same in the plugin.)

Values are in the parameter's own unit, as the table gives it::

    force N, speed m/s, strike m/s, contact_angle deg, transpose semitones,
    gain dB, listener_left / listener_right deg,
    side +1.0 (external) or -1.0 (internal), contact 1.0 (pressed) or 0.0 (lifted),
    bowl / puja a preset name, panic None

``voice`` is the voice (0 ..) for a per-voice parameter and ``None`` for the instrument's
(gain, listeners, panic).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from singingbowl.params import BY_ID


class ControlError(ValueError):
    """A control message or event that cannot be applied; the message says why.

    ``field`` says what is wrong: ``"address"`` (no such control, or no such voice) or ``"value"`` (the
    arguments), so that a score names the key that is wrong."""

    def __init__(self, message, field="value"):
        super().__init__(message)
        self.field = field


#: the action that is not a parameter: every voice fades out, lifts and resets
PANIC = "panic"

#: a preset name that arrives as a control message: a name in the factory bank or the
#: user folder, never a path (no "/", "\\", "..", no ".toml", no leading "~" or ".")
_PRESET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+\-]*(\.[A-Za-z0-9_+\-]+)*\Z")
MAX_NAME = 64


def is_preset_name(value) -> bool:
    """Whether ``value`` is a preset name (never a path or a file name)."""
    return (isinstance(value, str) and len(value) <= MAX_NAME and bool(_PRESET_NAME.match(value))
            and not value.lower().endswith(".toml"))


def _number(pid, value) -> float:
    """``value`` by the parameter table's own check (:meth:`singingbowl.params.ParamInfo.problem`)."""
    info = BY_ID[pid]
    wrong = info.problem(value)
    if wrong is not None:
        text, is_type = wrong
        raise ControlError(f"{info.name.lower()} {text}" if is_type else text)
    return float(value)


def _checked_value(pid, value):
    """``value`` as the event carries it for ``pid``, or ControlError saying what is allowed."""
    if pid == PANIC:
        if value is not None:
            raise ControlError(f"panic takes no value, got {value!r}")
        return None
    if pid not in BY_ID:
        raise ControlError(f"unknown parameter {pid!r} (known: {', '.join(BY_ID)}, {PANIC})")
    if pid == "side":
        if isinstance(value, str):
            if value not in ("external", "internal"):
                raise ControlError(f"side must be external or internal, got {value!r}")
            return 1.0 if value == "external" else -1.0
        if isinstance(value, bool) or not isinstance(value, (int, float)) or float(value) not in (1.0, -1.0):
            raise ControlError(f"side must be external or internal (or +1 / -1), got {value!r}")
        return float(value)
    if pid == "contact":
        if isinstance(value, bool) or value in (0, 1):
            return 1.0 if value else 0.0
        raise ControlError(f"contact must be 1 (pressed) or 0 (lifted), got {value!r}")
    if pid in ("bowl", "puja"):
        if not isinstance(value, str) or not value:
            raise ControlError(f"{pid} preset must be a non-empty string, got {value!r}")
        if not is_preset_name(value):
            raise ControlError(f"{pid} preset must be a preset name (letters, digits, '-', '_', '+', '.'; "
                               f"at most {MAX_NAME}), not a path or file: {value[:80]!r}")
        return value
    return _number(pid, value)


@dataclass(frozen=True, slots=True)
class Event:
    """One control event, checked when it is made (:class:`ControlError` says why not).

    Attributes
    ----------
    pid : str
        A parameter id of :data:`singingbowl.params.PARAMETERS`, or :data:`PANIC`.
    voice : int or None
        The voice of a per-voice parameter (0 ..); None for the instrument's.
    value : float, str or None
        In the parameter's unit (the module docstring); ``side`` given as
        "external"/"internal" and ``contact`` as a bool are stored as numbers.
    frame : int
        Sample offset in the block that :meth:`~singingbowl.synth.processor.Processor.process`
        renders (0: at its start); a render's message list gives the sample instead.
    """

    pid: str
    voice: int | None
    value: object = None
    frame: int = 0

    def __post_init__(self):
        object.__setattr__(self, "value", _checked_value(self.pid, self.value))
        per_voice = self.pid != PANIC and BY_ID[self.pid].per_voice
        if per_voice:
            if isinstance(self.voice, bool) or not isinstance(self.voice, int) or self.voice < 0:
                raise ControlError(f"{self.pid}: voice must be a voice number (0 ..), got {self.voice!r}")
        elif self.voice is not None:
            raise ControlError(f"{self.pid} belongs to the instrument, not to voice {self.voice!r}")
        if isinstance(self.frame, bool) or not isinstance(self.frame, int) or self.frame < 0:
            raise ControlError(f"{self.pid}: frame must be a sample offset (0 ..), got {self.frame!r}")

    def at(self, frame: int) -> "Event":
        """The same event at another frame."""
        return Event(self.pid, self.voice, self.value, int(frame))


def events_for(pid: str, value, voices) -> list:
    """``pid = value`` as events for each of ``voices`` (a per-voice parameter) or one event
    (the instrument's: ``voices`` ignored)."""
    if pid != PANIC and pid in BY_ID and not BY_ID[pid].per_voice:
        return [Event(pid, None, value)]
    return [Event(pid, v, value) for v in voices]

"""The control vocabulary (the OSC address space), validated in one place.

Addresses (``<i>`` is a voice number or ``*`` for every voice)::

    /bowl/<i>/force  f        normal force, N (0 to 20)
    /bowl/<i>/speed  f        puja speed, m/s, signed (-2 to 2)
    /bowl/<i>/side   s|f      "external" / "internal" (or +1 / -1)
    /bowl/<i>/press  [f]      put the puja on the rim and push [at this contact angle, deg]
    /bowl/<i>/lift            ease off and lift the puja
    /bowl/<i>/strike f [f]    strike at this speed, m/s (0 to 5) [at this contact angle, deg]
    /bowl/<i>/angle  f        contact angle for the next press or strike, deg in the bowl's
                              frame (-180 to 180; taken while the puja is off the rim)
    /bowl/<i>/preset s [s [f]] bowl preset name, optional puja preset name and
                              transposition in semitones (-12 to 12)
    /bowl/<i>/puja   s        puja preset name (same bowl)
    /listener f f             listener azimuths, degrees (-180 to 180)
    /gain f                   output gain, dB (-80 to 24)
    /panic                    every voice: fade out, lift, reset

:func:`parse` turns an address and its arguments into actions or raises
:class:`ControlError` with a message naming the address and the allowed
values. The live OSC server logs and ignores such messages; a score file
reports them with its line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from . import commands as C
from singingbowl.params import BY_ID


class ControlError(ValueError):
    """A control message that cannot be applied; the message says why."""


@dataclass(frozen=True)
class Command:
    """A command for the audio block."""

    code: int
    voice: int = -1
    value: float = 0.0


@dataclass(frozen=True)
class LoadPreset:
    """Load a bowl and/or puja preset on a voice (``None``: keep the current one),
    the bowl transposed by ``transpose`` semitones."""

    voice: int
    bowl: str | None
    puja: str | None
    transpose: float = 0.0


@dataclass(frozen=True)
class SetListener:
    azimuths_deg: tuple


def _number(address, args, index=0, name="value"):
    if len(args) <= index:
        raise ControlError(f"{address}: missing argument {name}")
    value = args[index]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ControlError(f"{address}: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ControlError(f"{address}: {name} must be finite, got {value!r}")
    return value


def _ranged(address, args, pid):
    info = BY_ID[pid]
    value = _number(address, args, 0, info.name.lower())
    if not info.in_range(value):
        raise ControlError(f"{address}: {value:g} is out of range: allowed {info.range_text()}")
    return value


def _text(address, args, index, name):
    if len(args) <= index:
        raise ControlError(f"{address}: missing argument {name}")
    value = args[index]
    if not isinstance(value, str) or not value:
        raise ControlError(f"{address}: {name} must be a non-empty string, got {value!r}")
    return value


#: a preset name that arrives as a control message: a name in the factory bank or the
#: user folder, never a path (no "/", "\\", "..", no ".toml", no leading "~" or ".")
_PRESET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+\-]*(\.[A-Za-z0-9_+\-]+)*\Z")
MAX_NAME = 64


def is_preset_name(value) -> bool:
    """Whether ``value`` is a preset name (never a path or a file name)."""
    return (isinstance(value, str) and len(value) <= MAX_NAME and bool(_PRESET_NAME.match(value))
            and not value.lower().endswith(".toml"))


def _preset_name(address, args, index, name):
    value = _text(address, args, index, name)
    if not is_preset_name(value):
        raise ControlError(f"{address}: {name} must be a preset name (letters, digits, '-', '_', '+', '.'; "
                           f"at most {MAX_NAME}), not a path or file: {value[:80]!r}")
    return value


def _voices(address, token, n_voices):
    if token == "*":
        return list(range(n_voices))
    try:
        v = int(token)
    except ValueError:
        raise ControlError(f"{address}: voice must be a number 0 to {n_voices - 1} or '*', got {token!r}") from None
    if not 0 <= v < n_voices or str(v) != token:
        raise ControlError(f"{address}: voice must be 0 to {n_voices - 1} or '*', got {token!r}")
    return [v]


def _angle(address, args, index):
    """The contact angle argument (deg), as the list of its value in rad."""
    info = BY_ID["contact_angle"]
    deg = _number(address, args, index, "contact angle")
    if not info.in_range(deg):
        raise ControlError(f"{address}: contact angle {deg:g} is out of range: allowed {info.range_text()}")
    return [math.radians(deg)]


def _with_angle(angle, voice):
    return [Command(C.CMD_ANGLE, voice, a) for a in angle]


def parse(address: str, args, n_voices: int) -> list:
    """Actions for a control message.

    Parameters
    ----------
    address : str
        OSC-style address, e.g. ``"/bowl/0/force"``.
    args : sequence
        Its arguments.
    n_voices : int
        Voices of the instrument (valid ``<i>`` are 0 .. n_voices-1).

    Returns
    -------
    list of Command, LoadPreset or SetListener
    """
    args = tuple(args)
    parts = address.split("/")
    if address == "/panic":
        return [Command(C.CMD_PANIC)]
    if address == "/gain":
        db = _ranged(address, args, "gain")
        return [Command(C.CMD_GAIN, -1, 10 ** (db / 20))]
    if address == "/listener":
        if len(args) != 2:
            raise ControlError(f"{address}: needs two azimuths in degrees (-180 to 180), got {len(args)} arguments")
        az = tuple(_number(address, args, i, f"azimuth {i + 1}") for i in range(2))
        if any(not -180 <= a <= 180 for a in az):
            raise ControlError(f"{address}: azimuths must be -180 to 180 deg, got {az}")
        return [SetListener(az)]
    if len(parts) != 4 or parts[0] != "" or parts[1] != "bowl":
        raise ControlError(f"{address}: unknown address (known: /bowl/<i>/force|speed|side|press|lift|strike|"
                           "preset|puja|angle, /listener, /gain, /panic)")
    voices = _voices(address, parts[2], n_voices)
    what = parts[3]
    if what == "force":
        value = _ranged(address, args, "force")
        return [Command(C.CMD_FORCE, v, value) for v in voices]
    if what == "speed":
        value = _ranged(address, args, "speed")
        return [Command(C.CMD_SPEED, v, value) for v in voices]
    if what == "side":
        if not args:
            raise ControlError(f"{address}: missing argument side (external or internal)")
        raw = args[0]
        if isinstance(raw, str):
            if raw not in ("external", "internal"):
                raise ControlError(f"{address}: side must be external or internal, got {raw!r}")
            sign = 1.0 if raw == "external" else -1.0
        else:
            value = _number(address, args, 0, "side")
            if value not in (1.0, -1.0):
                raise ControlError(f"{address}: side must be external or internal (or +1 / -1), got {value:g}")
            sign = value
        return [Command(C.CMD_SIDE, v, sign) for v in voices]
    if what == "lift":
        if args:
            raise ControlError(f"{address}: takes no arguments, got {len(args)}")
        return [Command(C.CMD_LIFT, v) for v in voices]
    if what == "press":
        if len(args) > 1:
            raise ControlError(f"{address}: takes at most one argument (contact angle, deg), got {len(args)}")
        angle = _angle(address, args, 0) if args else []
        return [c for v in voices for c in _with_angle(angle, v) + [Command(C.CMD_PRESS, v)]]
    if what == "angle":
        if len(args) != 1:
            raise ControlError(f"{address}: needs one argument, the contact angle in degrees "
                               f"({BY_ID['contact_angle'].range_text()})")
        return [c for v in voices for c in _with_angle(_angle(address, args, 0), v)]
    if what == "strike":
        if len(args) > 2:
            raise ControlError(f"{address}: at most 2 arguments (speed m/s, contact angle deg), got {len(args)}")
        value = _ranged(address, args, "strike")
        angle = _angle(address, args, 1) if len(args) > 1 else []
        return [c for v in voices for c in _with_angle(angle, v) + [Command(C.CMD_STRIKE, v, value)]]
    if what == "preset":
        bowl = _preset_name(address, args, 0, "bowl preset")
        puja = _preset_name(address, args, 1, "puja preset") if len(args) > 1 else None
        shift = _number(address, args, 2, "transposition") if len(args) > 2 else 0.0
        if not -12.0 <= shift <= 12.0:
            raise ControlError(f"{address}: transposition must be -12 to 12 semitones, got {shift:g}")
        if len(args) > 3:
            raise ControlError(f"{address}: at most 3 arguments (bowl, puja, semitones), got {len(args)}")
        return [LoadPreset(v, bowl, puja, shift) for v in voices]
    if what == "puja":
        puja = _preset_name(address, args, 0, "puja preset")
        return [LoadPreset(v, None, puja) for v in voices]
    raise ControlError(f"{address}: unknown control {what!r} (known: force, speed, side, press, lift, strike, "
                       "angle, preset, puja)")


_TRANSPOSED = {}


def transposed(name: str, semitones: float):
    """Bowl preset ``name`` with every frequency scaled by 2^(semitones/12).

    A retune of the same bowl by a few semitones: frequencies scale, modal
    masses and damping ratios stay (see issue 4's bank for other sizes).
    Cached, so that a note played again does not rebuild its bowl.
    """
    from dataclasses import replace

    from singingbowl import load_bowl

    key = (name, round(float(semitones), 6))
    if key not in _TRANSPOSED:
        bowl = load_bowl(name)
        if semitones:
            k = 2.0 ** (semitones / 12.0)
            bowl = replace(bowl, name=f"{bowl.name}{semitones:+.2f}st", frequency_a_hz=bowl.frequency_a_hz * k,
                           frequency_b_hz=bowl.frequency_b_hz * k)
        _TRANSPOSED[key] = bowl
    return _TRANSPOSED[key]


def apply(pool, actions) -> list:
    """Carry out parsed actions on a :class:`singingbowl.synth.pool.VoicePool`.

    Preset names are resolved here (a bad name raises
    :class:`singingbowl.PresetError`); the audio block only ever sees arrays.
    A bowl loaded without a puja comes with its own (its ``[play]`` table),
    and a bowl loaded sets the voice's force and speed to its playing
    defaults (send force or speed after the preset to change them).

    Returns
    -------
    list of Command
        Everything posted, the playing defaults included (for the caller's
        record of the parameters).
    """
    from singingbowl import Listener

    from singingbowl.presets import PresetError, is_known

    for action in actions:  # unknown names refused from the indexes, before any load (microseconds)
        if isinstance(action, LoadPreset):
            for name, kind in ((action.bowl, "bowls"), (action.puja, "pujas")):
                if name is not None and not is_known(name, kind):
                    raise PresetError(f"unknown {kind[:-1]} preset {name!r} (see 'singingbowl presets list')")
    posted = []
    for action in actions:
        if isinstance(action, Command):
            pool.post(action.code, action.voice, action.value)
            posted.append(action)
        elif isinstance(action, LoadPreset):
            bowl, puja = pool.presets[action.voice]
            if action.bowl is not None:
                bowl = transposed(action.bowl, action.transpose)
                puja = action.puja or bowl.play_puja
            else:
                puja = action.puja
            pool.load_preset(action.voice, bowl, puja)
            posted.append(action)
            if action.bowl is not None:
                for code, value in ((C.CMD_FORCE, bowl.play_force_n), (C.CMD_SPEED, bowl.play_speed_m_per_s)):
                    command = Command(code, action.voice, float(value))
                    pool.post(command.code, command.voice, command.value)
                    posted.append(command)
        elif isinstance(action, SetListener):
            pool.set_listener(Listener(azimuths_deg=action.azimuths_deg))
            posted.append(action)
    return posted

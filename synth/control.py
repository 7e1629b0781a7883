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

:func:`parse` turns an address and its arguments into the instrument's typed
events (:class:`singingbowl.synth.events.Event`: the address strings end here) or
raises :class:`ControlError` with a message naming the address and the allowed
values. The live OSC server logs and ignores such messages; a score file
reports them with its line.
"""

from __future__ import annotations

from .events import MAX_NAME, PANIC, ControlError, Event, events_for, is_preset_name  # noqa: F401
from singingbowl.params import BY_ID

__all__ = ["ControlError", "MAX_NAME", "is_preset_name", "parse", "transposed"]


def _arg(address, args, index, name):
    if len(args) <= index:
        raise ControlError(f"{address}: missing argument {name}")
    return args[index]


def _voices(address, token, n_voices):
    if token == "*":
        return list(range(n_voices))
    try:
        v = int(token)
    except ValueError:
        raise ControlError(f"{address}: voice must be a number 0 to {n_voices - 1} or '*', got {token!r}",
                           "address") from None
    if not 0 <= v < n_voices or str(v) != token:
        raise ControlError(f"{address}: voice must be 0 to {n_voices - 1} or '*', got {token!r}", "address")
    return [v]


def _events(address, pid, value, voices):
    """``pid = value`` for ``voices`` as events, a refusal naming the address."""
    try:
        return events_for(pid, value, voices)
    except ControlError as exc:
        raise ControlError(f"{address}: {exc}") from None


def _no_more(address, args, most, what):
    if len(args) > most:
        raise ControlError(f"{address}: {what}, got {len(args)}")


def parse(address: str, args, n_voices: int) -> list:
    """The events of a control message: where the OSC address strings end.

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
    list of :class:`singingbowl.synth.events.Event`
        In the order the instrument applies them (a press's angle before the press; a
        preset's bowl, puja and transposition together, voice by voice).
    """
    args = tuple(args)
    if address == "/panic":
        return [Event(PANIC, None)]
    if address == "/gain":
        return _events(address, "gain", _arg(address, args, 0, "gain"), ())
    if address == "/listener":
        if len(args) != 2:
            raise ControlError(f"{address}: needs two azimuths in degrees (-180 to 180), got {len(args)} arguments")
        return _events(address, "listener_left", args[0], ()) + _events(address, "listener_right", args[1], ())
    parts = address.split("/")
    if len(parts) != 4 or parts[0] != "" or parts[1] != "bowl":
        raise ControlError(f"{address}: unknown address (known: /bowl/<i>/force|speed|side|press|lift|strike|"
                           "preset|puja|angle, /listener, /gain, /panic)", "address")
    voices = _voices(address, parts[2], n_voices)
    what = parts[3]
    if what in ("force", "speed"):
        return _events(address, what, _arg(address, args, 0, what), voices)
    if what == "side":
        return _events(address, "side", _arg(address, args, 0, "side (external or internal)"), voices)
    if what == "lift":
        _no_more(address, args, 0, "takes no arguments")
        return _events(address, "contact", 0.0, voices)
    if what == "press":
        _no_more(address, args, 1, "takes at most one argument (contact angle, deg)")
        angle = [_events(address, "contact_angle", args[0], [v]) for v in voices] if args else [[] for _ in voices]
        return [e for v, a in zip(voices, angle) for e in a + _events(address, "contact", 1.0, [v])]
    if what == "angle":
        if len(args) != 1:
            raise ControlError(f"{address}: needs one argument, the contact angle in degrees "
                               f"({BY_ID['contact_angle'].range_text()})")
        return _events(address, "contact_angle", args[0], voices)
    if what == "strike":
        _no_more(address, args, 2, "at most 2 arguments (speed m/s, contact angle deg)")
        speed = _events(address, "strike", _arg(address, args, 0, "strike speed"), voices)
        angle = _events(address, "contact_angle", args[1], voices) if len(args) > 1 else [None] * len(voices)
        return [e for a, s in zip(angle, speed) for e in ([a] if a is not None else []) + [s]]
    if what == "preset":
        _no_more(address, args, 3, "at most 3 arguments (bowl, puja, semitones)")
        out = []
        for v in voices:
            out += _events(address, "bowl", _arg(address, args, 0, "bowl preset"), [v])
            if len(args) > 1:
                out += _events(address, "puja", args[1], [v])
            out += _events(address, "transpose", args[2] if len(args) > 2 else 0.0, [v])
        return out
    if what == "puja":
        return _events(address, "puja", _arg(address, args, 0, "puja preset"), voices)
    raise ControlError(f"{address}: unknown control {what!r} (known: force, speed, side, press, lift, strike, "
                       "angle, preset, puja)", "address")


_TRANSPOSED = {}


def transposed(name: str, semitones: float):
    """Bowl preset ``name`` with every frequency scaled by 2^(semitones/12).

    A retune of the same bowl by a few semitones: frequencies scale, modal
    masses and damping ratios stay (see issue 4's bank for other sizes).
    Cached, so that a note played again does not rebuild its bowl.
    """
    from dataclasses import replace

    from singingbowl import load_bowl
    from singingbowl.model import semitone_ratio

    key = (name, float(semitones))  # exact: a bowl transposed by a shift 1e-7 away is another bowl
    if key not in _TRANSPOSED:
        bowl = load_bowl(name)
        if semitones:
            k = semitone_ratio(float(semitones))
            bowl = replace(bowl, name=f"{bowl.name}{semitones:+.2f}st", frequency_a_hz=bowl.frequency_a_hz * k,
                           frequency_b_hz=bowl.frequency_b_hz * k)
        _TRANSPOSED[key] = bowl
    return _TRANSPOSED[key]

"""Tunings: the frequency each MIDI key asks for (twelve-tone equal temperament at a reference
pitch, or a Scala scale with its keyboard mapping).

Scala's formats (https://www.huygens-fokker.org/scala/scl_format.html, ``help kbm``):

- ``.scl``: lines starting with ``!`` are comments; the first other line is a description, the
  next the number of notes ``N``, then ``N`` pitches, each in cents (a number with a ``.``) or
  a ratio (``3/2``, or an integer ``2``); the last is the period (usually ``2/1``). Degree 0
  (the unison, 1/1) is implicit.
- ``.kbm``: after comments, seven numbers: map size, first and last MIDI note to retune, the
  middle note (where degree 0 of the mapping sits), the reference note and its frequency (Hz),
  the degree of the formal octave; then ``map size`` entries, each a scale degree or ``x``
  (the key is not mapped: it plays nothing). Map size 0: a linear mapping, key k plays degree
  ``k - middle``.

With no ``.kbm``: Scala's default, degree 0 on MIDI note 60 at the equal-tempered pitch of note
60 under the reference pitch (``a4_hz``), every key mapped.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np


class TuningError(ValueError):
    """A tuning file that cannot be used; the message names the file and the line."""


def _lines(path):
    """``[(line number, text)]`` of the non-comment lines."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TuningError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # Scala files are often Latin-1
    return [(i + 1, line.strip()) for i, line in enumerate(text.splitlines()) if not line.strip().startswith("!")]


def _cents(path, number, text) -> float:
    token = text.split()[0] if text.split() else ""
    try:
        if "." in token:
            return float(token)
        ratio = Fraction(token)
    except (ValueError, ZeroDivisionError):
        raise TuningError(f"{path}, line {number}: {text!r} is not a pitch (cents with a '.', or a ratio "
                          "such as 3/2)") from None
    if ratio <= 0:
        raise TuningError(f"{path}, line {number}: the ratio {token} must be positive")
    return 1200.0 * math.log2(ratio)


def load_scl(path) -> np.ndarray:
    """The scale's degrees 1..N in cents above degree 0 (the last: the period)."""
    lines = _lines(path)
    if len(lines) < 2:
        raise TuningError(f"{path}: not a Scala scale (a description line, the number of notes, the pitches)")
    number, text = lines[1]
    try:
        count = int(text.split()[0])
    except (ValueError, IndexError):
        raise TuningError(f"{path}, line {number}: the number of notes must be a whole number, got {text!r}") \
            from None
    if not 1 <= count <= 1024:
        raise TuningError(f"{path}, line {number}: the number of notes must be 1 to 1024, got {count}")
    pitches = [(n, t) for n, t in lines[2:] if t]
    if len(pitches) < count:
        raise TuningError(f"{path}: {count} notes announced on line {number}, {len(pitches)} given")
    cents = np.array([_cents(path, n, t) for n, t in pitches[:count]])
    if cents[-1] <= 0:
        raise TuningError(f"{path}, line {pitches[count - 1][0]}: the period must be above the unison")
    return cents


def load_kbm(path) -> dict:
    """A keyboard mapping: ``size, first, last, middle, reference note, reference Hz, octave degree, map``."""
    lines = [(n, t) for n, t in _lines(path) if t]
    names = ("map size", "first note", "last note", "middle note", "reference note", "reference frequency",
             "octave degree")
    if len(lines) < 7:
        raise TuningError(f"{path}: not a Scala keyboard mapping (seven numbers, then the map)")
    values = []
    for (number, text), name in zip(lines[:7], names):
        try:
            values.append(float(text.split()[0]) if name == "reference frequency" else int(text.split()[0]))
        except (ValueError, IndexError):
            raise TuningError(f"{path}, line {number}: the {name} must be a number, got {text!r}") from None
    size, first, last, middle, ref_note, ref_hz, octave = values
    for (number, _), name, value in zip(lines[1:5], names[1:5], values[1:5]):
        if not 0 <= value <= 127:
            raise TuningError(f"{path}, line {number}: the {name} must be a MIDI note 0 to 127, got {value}")
    if not (math.isfinite(ref_hz) and 1.0 <= ref_hz <= 20000.0):
        raise TuningError(f"{path}, line {lines[5][0]}: the reference frequency must be 1 to 20000 Hz, got {ref_hz}")
    if not 0 <= size <= 1024:
        raise TuningError(f"{path}, line {lines[0][0]}: the map size must be 0 to 1024, got {size}")
    mapping = []
    for number, text in lines[7:7 + size]:
        token = text.split()[0]
        if token.lower() == "x":
            mapping.append(None)
            continue
        try:
            mapping.append(int(token))
        except ValueError:
            raise TuningError(f"{path}, line {number}: a map entry is a scale degree or x, got {text!r}") from None
    if len(mapping) < size:
        mapping += [None] * (size - len(mapping))  # Scala: missing entries at the end are unmapped
    return {"size": size, "first": first, "last": last, "middle": middle, "reference_note": ref_note,
            "reference_hz": ref_hz, "octave_degree": octave, "map": mapping}


def equal_tempered(a4_hz: float = 440.0) -> np.ndarray:
    """Hz of every MIDI key 0..127 in twelve-tone equal temperament at A4 = ``a4_hz``."""
    return a4_hz * 2.0 ** ((np.arange(128) - 69) / 12.0)


def load_tuning(scl_path, kbm_path=None, a4_hz: float = 440.0) -> np.ndarray:
    """Frequency (Hz) of every MIDI key in the scale file ``scl_path`` with the keyboard map file
    ``kbm_path`` (None: degree 0 on key 60); :class:`TuningError` names the file that is wrong."""
    if not scl_path:
        raise TuningError(f"keyboard_map {kbm_path}: needs a scale (tuning_scl, --tuning)")
    return key_frequencies(load_scl(scl_path), load_kbm(kbm_path) if kbm_path else None, a4_hz)


def key_frequencies(scl=None, kbm=None, a4_hz: float = 440.0) -> np.ndarray:
    """Hz of every MIDI key 0..127 (NaN: not mapped) for a scale (``load_scl``) and keyboard mapping
    (``load_kbm``; default: degree 0 on key 60 at its equal-tempered pitch, every key mapped)."""
    if scl is None:
        return equal_tempered(a4_hz)
    cents = np.asarray(scl, dtype=np.float64)
    n = len(cents)
    degree_cents = np.concatenate([[0.0], cents[:-1]])  # degrees 0..n-1; cents[-1] is the period
    period = cents[-1]

    def cents_of(degree):
        octave, step = divmod(degree, n)
        return octave * period + degree_cents[step]

    out = np.full(128, np.nan)
    if kbm is None:
        ref_hz = equal_tempered(a4_hz)[60]
        for key in range(128):
            out[key] = ref_hz * 2.0 ** (cents_of(key - 60) / 1200.0)
        return out
    size, mapping = kbm["size"], kbm["map"]
    octave_degree = kbm["octave_degree"] if kbm["octave_degree"] > 0 else n

    def degree_of(key):
        if size == 0:
            return key - kbm["middle"]
        rounds, index = divmod(key - kbm["middle"], size)
        step = mapping[index]
        return None if step is None else rounds * octave_degree + step

    ref_degree = degree_of(kbm["reference_note"])
    if ref_degree is None:
        raise TuningError("keyboard map: the reference note is not mapped")
    for key in range(kbm["first"], kbm["last"] + 1):
        d = degree_of(key)
        if d is not None:
            out[key] = kbm["reference_hz"] * 2.0 ** ((cents_of(d) - cents_of(ref_degree)) / 1200.0)
    return out

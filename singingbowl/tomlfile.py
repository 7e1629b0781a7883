"""Reading and validating TOML inputs: presets, scores and MIDI maps, in one style.

Every error names the file, the key (with its table), the value and what is
allowed, and an unknown key comes with a did-you-mean. :func:`read_toml` tells
a file that is not text (a WAV given as a preset), an empty file and a UTF-8
byte-order mark apart from a TOML syntax error.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path

import numpy as np

#: largest TOML input read, bytes (a preset or score is a few kB)
MAX_TOML_BYTES = 1024 * 1024


class InputError(ValueError):
    """A user input file that cannot be used; the message names the file and why."""


def read_toml(path, error=InputError, what="file") -> dict:
    """Parse ``path`` as TOML, or raise ``error`` with a one-line reason."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_TOML_BYTES + 1)
    except IsADirectoryError:
        raise error(f"{path}: is a folder, not a {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror}") from None
    if len(raw) > MAX_TOML_BYTES:
        raise error(f"{path}: too large for a {what} (over {MAX_TOML_BYTES // 1024} kB)")
    if not raw.strip():
        raise error(f"{path}: the file is empty (expected a TOML {what})")
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]  # a UTF-8 byte-order mark, as some Windows editors write: harmless
    if b"\x00" in raw:
        raise error(f"{path}: not a text file (binary data): expected a TOML {what}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}): expected a TOML {what}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None


def did_you_mean(key, allowed, prefix="") -> str:
    """`` (did you mean 'x'?)`` for the closest of ``allowed``, or nothing."""
    close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
    return f" (did you mean '{prefix}{close[0]}'?)" if close else ""


def _range(lo, hi, lo_open, hi_open, unit):
    u = f" {unit}" if unit else ""
    return f"{lo} {'<' if lo_open else '<='} value {'<' if hi_open else '<='} {hi}{u}"


class Table:
    """Typed, range-checked access to one table of a TOML file.

    Parameters
    ----------
    where : str or Path
        The file (or file and event) that errors name.
    table : dict
        The table's contents.
    prefix : str
        The table's name as keys are shown (``"bowl."``, ``"midi."``).
    allowed : set of str
        Keys this table may hold; any other is an error with a did-you-mean.
    error : type
        Exception class raised.
    """

    def __init__(self, where, table, prefix: str, allowed, error=InputError):
        self.where, self.prefix, self.error_cls = where, prefix, error
        if not isinstance(table, dict):
            raise error(f"{where}: '{prefix.rstrip('.')}' must be a table, got {table!r}")
        self.table = table
        for key in table:
            if key not in allowed:
                raise self.error(key, table[key], f"unknown key{did_you_mean(key, allowed, prefix)}; allowed keys: "
                                 f"{', '.join(sorted(allowed))}")

    def error(self, key, value, why) -> Exception:
        return self.error_cls(f"{self.where}: key '{self.prefix}{key}' = {value!r}: {why}")

    def has(self, key) -> bool:
        return key in self.table

    def text(self, key, default=None, choices=None) -> str:
        if key not in self.table:
            if default is None:
                raise self.error(key, None, "missing (a string is required)")
            return default
        value = self.table[key]
        if not isinstance(value, str):
            raise self.error(key, value, "must be a string" + (f": one of {', '.join(choices)}" if choices else ""))
        if choices is not None and value not in choices:
            raise self.error(key, value, f"allowed {', '.join(choices)}{did_you_mean(value, choices)}")
        return value

    def texts(self, key, default=None) -> tuple:
        """A non-empty list of strings (one string is an error, not its letters)."""
        if key not in self.table:
            return default
        value = self.table[key]
        if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
            raise self.error(key, value, "must be a non-empty list of names, e.g. [\"inacio-bowl2\"]")
        return tuple(value)

    def boolean(self, key, default=None) -> bool:
        if key not in self.table:
            return default
        value = self.table[key]
        if not isinstance(value, bool):
            raise self.error(key, value, "must be true or false")
        return value

    def integer(self, key, lo, hi, default=None, allowed=None) -> int:
        allowed = allowed or f"a whole number {lo} to {hi}"
        if key not in self.table:
            if default is None:
                raise self.error(key, None, f"missing ({allowed} is required)")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(key, value, f"allowed {allowed}")
        return value

    def number(self, key, lo, hi, *, lo_open=False, hi_open=False, default=None, unit="") -> float:
        if key not in self.table:
            if default is None:
                raise self.error(key, None, f"missing (a number {_range(lo, hi, lo_open, hi_open, unit)} is required)")
            return default
        value = self.table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, value, f"must be a number {_range(lo, hi, lo_open, hi_open, unit)}")
        self._check(key, value, float(value), lo, hi, lo_open, hi_open, unit)
        return float(value)

    def parameter(self, key, info, default=None) -> float:
        """A number in the range of a declared parameter (:class:`singingbowl.params.ParamInfo`)."""
        return self.number(key, info.minimum, info.maximum, default=info.default if default is None else default,
                           unit=info.unit)

    def numbers(self, key, n, lo, hi, *, lo_open=False, hi_open=False, unit="", allow_scalar=True):
        value = self.table[key]
        if allow_scalar and isinstance(value, (int, float)) and not isinstance(value, bool):
            items = [value] * n
        elif isinstance(value, list):
            items = value
        else:
            raise self.error(key, value, f"must be a list of {n} numbers" + (" or one number" if allow_scalar else ""))
        if len(items) != n:
            raise self.error(key, value, f"must have {n} values, one per mode order, got {len(items)}")
        out = []
        for i, item in enumerate(items):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise self.error(f"{key}[{i}]", item, "must be a number")
            self._check(f"{key}[{i}]", item, float(item), lo, hi, lo_open, hi_open, unit)
            out.append(float(item))
        return np.array(out)

    def _check(self, key, shown, x, lo, hi, lo_open, hi_open, unit):
        ok = math.isfinite(x)
        ok = ok and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
        if not ok:
            raise self.error(key, shown, f"out of range: allowed {_range(lo, hi, lo_open, hi_open, unit)}")

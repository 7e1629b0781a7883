"""A strict, bounded parser of OSC 1.0 datagrams: nothing a client sends can loop it, recurse it
without bound or raise out of it.

Every datagram is hostile until parsed. :func:`parse_datagram` walks it once,
checks every size against what is left, limits bundle nesting
(:data:`MAX_DEPTH`) and the number of messages (:data:`MAX_MESSAGES`), decodes
strings as strict UTF-8, and raises :class:`OscParseError` with a short
``reason`` (the key the server counts by) for anything else. python-osc's
bundle parser loops for ever on an element size of -4 and lets non-UTF-8
strings raise ``UnicodeDecodeError``; this one does neither (tests/test_osc.py).

Bundle time tags: 1 ("immediately") and tags not later than now are applied at
once; a bundle scheduled in the future is rejected (reason ``"timetag"``):
the instrument does not schedule, so a bundle 10 s ahead is refused rather
than played early.
"""

from __future__ import annotations

import struct
import time

MAX_DEPTH = 8  # nested bundles
MAX_MESSAGES = 4096  # messages in one datagram
MAX_DATAGRAM = 65536  # bytes
IMMEDIATELY = 1
NTP_EPOCH_OFFSET = 2208988800  # seconds from 1900 to 1970
FUTURE_TOLERANCE_S = 0.010


class OscParseError(ValueError):
    """A datagram that is not valid OSC; ``reason`` names the kind."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


def _string(data: bytes, pos: int, what: str):
    end = data.find(b"\x00", pos)
    if end < 0:
        raise OscParseError("malformed", f"{what} is not terminated")
    try:
        text = data[pos:end].decode("utf-8")
    except UnicodeDecodeError:
        raise OscParseError("non_utf8", f"{what} is not UTF-8 text") from None
    return text, (end + 4) & ~3


def _need(data, pos, size, what):
    if pos + size > len(data):
        raise OscParseError("malformed", f"{what} runs past the end of the datagram")


def parse_message(data: bytes) -> tuple:
    """``(address, args)`` of one OSC message."""
    if not data.startswith(b"/"):
        raise OscParseError("malformed", "an OSC message starts with '/'")
    address, pos = _string(data, 0, "address")
    if pos >= len(data):
        return address, ()  # no type tag string: no arguments (OSC 1.0 allows it)
    tags, pos = _string(data, pos, "type tag string")
    if not tags.startswith(","):
        raise OscParseError("malformed", "the type tag string must start with ','")
    args = []
    for tag in tags[1:]:
        if tag in "if":
            _need(data, pos, 4, f"argument '{tag}'")
            args.append(struct.unpack_from(">i" if tag == "i" else ">f", data, pos)[0])
            pos += 4
        elif tag in "hdt":
            _need(data, pos, 8, f"argument '{tag}'")
            args.append(struct.unpack_from(">q" if tag == "h" else (">d" if tag == "d" else ">Q"), data, pos)[0])
            pos += 8
        elif tag in "sS":
            text, pos = _string(data, pos, "string argument")
            args.append(text)
        elif tag == "b":
            _need(data, pos, 4, "blob size")
            size = struct.unpack_from(">i", data, pos)[0]
            if size < 0:
                raise OscParseError("malformed", "negative blob size")
            _need(data, pos + 4, size, "blob")
            args.append(bytes(data[pos + 4:pos + 4 + size]))
            pos = (pos + 4 + size + 3) & ~3
        elif tag == "T":
            args.append(True)
        elif tag == "F":
            args.append(False)
        elif tag in "NI":
            args.append(None)
        else:
            raise OscParseError("unsupported", f"type tag {tag!r} is not supported")
    return address, tuple(args)


def _timetag_seconds(tag: int) -> float:
    return (tag >> 32) - NTP_EPOCH_OFFSET + (tag & 0xFFFFFFFF) / 2**32


def parse_datagram(data: bytes, now=None) -> list:
    """Every message of a datagram, in order: ``[(address, args), ...]``.

    Raises
    ------
    OscParseError
        With ``reason`` one of ``malformed``, ``non_utf8``, ``unsupported``,
        ``too_deep``, ``too_many``, ``too_large``, ``timetag``.
    """
    if len(data) > MAX_DATAGRAM:
        raise OscParseError("too_large", f"{len(data)} bytes (at most {MAX_DATAGRAM})")
    now = time.time() if now is None else now
    out = []
    # an explicit stack instead of recursion: (data, depth)
    stack = [(memoryview(data), 0)]
    while stack:
        chunk, depth = stack.pop()
        raw = bytes(chunk)
        if raw.startswith(b"#bundle\x00"):
            if depth >= MAX_DEPTH:
                raise OscParseError("too_deep", f"bundles nested more than {MAX_DEPTH} deep")
            if len(raw) < 16:
                raise OscParseError("malformed", "a bundle needs a time tag")
            tag = struct.unpack_from(">Q", raw, 8)[0]
            if tag != IMMEDIATELY and _timetag_seconds(tag) > now + FUTURE_TOLERANCE_S:
                raise OscParseError("timetag", "a bundle scheduled in the future (only immediate bundles are played)")
            pos = 16
            elements = []
            while pos < len(raw):
                _need(raw, pos, 4, "bundle element size")
                size = struct.unpack_from(">i", raw, pos)[0]
                if size <= 0 or size % 4 or pos + 4 + size > len(raw):
                    raise OscParseError("malformed", f"bundle element size {size} at byte {pos}")
                elements.append(chunk[pos + 4:pos + 4 + size])
                pos += 4 + size
            # pushed in reverse so that they are handled in order
            stack.extend((e, depth + 1) for e in reversed(elements))
        else:
            out.append(parse_message(raw))
            if len(out) > MAX_MESSAGES:
                raise OscParseError("too_many", f"more than {MAX_MESSAGES} messages in one datagram")
    return out

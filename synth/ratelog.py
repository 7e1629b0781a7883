"""Log lines a flood cannot multiply: rate-limited per reason and cut to a length."""

from __future__ import annotations

import time
from collections import Counter

LOG_INTERVAL_S = 1.0
MAX_LINE = 300  # characters of a logged text; the rest is cut and its length said


def clip_text(text: str, limit: int = MAX_LINE) -> str:
    """``text`` cut to ``limit`` characters, saying how much was left out."""
    text = str(text)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text) - limit} more characters)"


class RateLimitedLog:
    """At most one log line per reason per interval, with the count since the last line,
    each line at most :data:`MAX_LINE` characters of the text.

    Parameters
    ----------
    logger : logging.Logger
    prefix : str
        What the lines are about (``"OSC"``, ``"MIDI"``).
    interval_s : float
        Shortest time between two lines of one reason, s.
    """

    def __init__(self, logger, prefix, interval_s=LOG_INTERVAL_S):
        self.logger, self.prefix, self.interval = logger, prefix, interval_s
        self.last = {}
        self.pending = Counter()

    def warning(self, reason, text):
        now = time.monotonic()
        self.pending[reason] += 1
        if now - self.last.get(reason, -1e9) >= self.interval:
            n = self.pending.pop(reason)
            more = f" ({n - 1} more like it since the last line)" if n > 1 else ""
            self.logger.warning("%s %s: %s%s", self.prefix, reason, clip_text(text), more)
            self.last[reason] = now

"""The C libraries' own complaints kept off a user's terminal: ALSA's and JACK's libraries print to file
descriptor 2 when a probe finds nothing ("ALSA lib confmisc.c ...", "Cannot connect to server socket"),
noise for a user who is told in one line what is missing."""

from __future__ import annotations

import os
import sys


class quiet_stderr:
    """File descriptor 2 to /dev/null for a moment (a C library's probe); Python's own ``sys.stderr`` is
    flushed first and restored after."""

    def __enter__(self):
        try:
            sys.stderr.flush()
            self.saved = os.dup(2)
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 2)
            os.close(null)
        except OSError:
            self.saved = None
        return self

    def __exit__(self, *exc):
        if self.saved is not None:
            os.dup2(self.saved, 2)
            os.close(self.saved)

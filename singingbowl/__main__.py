"""``python -m singingbowl``: the command-line interface (see :mod:`synth.cli`)."""

import sys

from synth.cli import main

sys.exit(main())

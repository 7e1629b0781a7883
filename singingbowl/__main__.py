"""``python -m singingbowl``: the command-line interface (see :mod:`singingbowl.synth.cli`)."""

import sys

from singingbowl.synth.cli import main

sys.exit(main())

"""``python -m singingbowl``: the command-line interface (see :mod:`singingbowl.synth.cli`)."""

import sys

try:
    from singingbowl.synth.cli import main
except ModuleNotFoundError as exc:  # the source folder, not the installed package (run from a checkout)
    if exc.name != "singingbowl.synth":
        raise
    sys.exit("singingbowl: this is the source folder, not the installed package: run from another folder, "
             "use the singingbowl command, or pip install -e . in the checkout")

sys.exit(main())

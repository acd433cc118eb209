"""``python -m peg_utils.repro``: see `peg_utils.repro.commands`."""

import sys

from .commands import main

main(sys.argv[1:])

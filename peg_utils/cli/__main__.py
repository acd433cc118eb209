"""`python -m peg_utils.cli`: the `peglearn` command."""

import sys

from . import main

sys.exit(main())

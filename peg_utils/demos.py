"""Generate the committed demonstrations: ``python -m peg_utils.demos DOMAIN [--force]``.

Each domain's generator lives in ``peg_utils.experiments.<domain>.demos`` and writes ``data/demos/<domain>/``
from fixed seeds; it refuses to overwrite existing files unless ``--force`` is given.
"""

from __future__ import annotations

import importlib
import sys

DOMAINS = ("grid", "car2d", "mir", "driving")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in DOMAINS:
        print(f"usage: python -m peg_utils.demos {{{','.join(DOMAINS)}}} [--force]", file=sys.stderr)
        return 2
    module = importlib.import_module(f"peg_utils.experiments.{argv[0]}.demos")
    return module.main(argv[1:]) or 0


if __name__ == "__main__":
    sys.exit(main())

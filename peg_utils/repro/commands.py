"""The command line: ``python -m peg_utils.repro run|summary|readme`` (used by ``make reproduce``)."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> None:
    """Parse ``argv`` and run the command; a malformed metrics file exits with status 2, naming it."""
    from . import MetricsError, build_summary, run_notebooks, update_readme
    from . import __doc__ as package_doc

    parser = argparse.ArgumentParser(prog="python -m peg_utils.repro", description=package_doc.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="execute notebooks in place")
    run.add_argument("notebooks", nargs="+")
    run.add_argument("--only", help="run only notebooks whose file name starts with this, e.g. 03")
    sub.add_parser("summary", help="build summary.md / summary.csv / claims.md from the metrics files")
    sub.add_parser("readme", help="insert the claims and timing tables into README.md between its markers")
    args = parser.parse_args(argv)
    if args.cmd == "run":
        run_notebooks(args.notebooks, args.only)
    try:
        if args.cmd == "summary":
            for p in build_summary():
                print(f"wrote {p}")
        elif args.cmd == "readme":
            print(f"wrote {update_readme()}")
    except MetricsError as exc:
        print(f"repro: error: {exc}", file=sys.stderr)
        sys.exit(2)


"""The command line: ``python -m peg_utils.repro run|summary [--readme]`` (used by ``make reproduce``)."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> None:
    """Parse ``argv`` and run the command; a malformed metrics file exits with status 2, naming it."""
    from . import ROOT, MetricsError, build_summary, run_notebooks
    from . import __doc__ as package_doc

    parser = argparse.ArgumentParser(prog="python -m peg_utils.repro", description=package_doc.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="execute notebooks in place")
    run.add_argument("notebooks", nargs="+")
    run.add_argument("--only", help="run only notebooks whose file name starts with this, e.g. 03")
    summary = sub.add_parser("summary", help="build summary.md / summary.csv / claims.md from the metrics files, "
                             "all together or none")
    summary.add_argument("--readme", action="store_true",
                         help="also replace README.md's claims and timing block, in the same step")
    args = parser.parse_args(argv)
    if args.cmd == "run":
        run_notebooks(args.notebooks, args.only)
    try:
        if args.cmd == "summary":
            for p in build_summary(readme=ROOT / "README.md" if args.readme else None):
                print(f"wrote {p}")
    except (MetricsError, ValueError) as exc:  # a malformed metrics file or a row no rule can judge
        print(f"repro: error: {exc}", file=sys.stderr)
        sys.exit(2)


"""`peglearn`: learn a performance graph from your own score matrix (CSV).

    peglearn scores.csv [--eps 0.1] [--normalize tanh] [--scale 1] [--out graph.json] [--png graph.png] [--force]

The CSV has a header row of specification names and one row per demonstration. A first column
headed ``id``, ``demo``, ``name``, ``trial`` or left blank holds demonstration ids and is not a
score (``--id-column`` forces that reading). Malformed input exits with status 2 and one line
naming the row and column; existing output files are kept unless ``--force``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from .peglearn import learn_graph
from .repro import refuse_overwrite
from .stl import normalize

ID_HEADERS = {"", "id", "demo", "name", "trial"}


class InputError(Exception):
    """A problem with the user's input, reported as one line and exit status 2."""


def read_scores(path: Path, id_column: bool = False) -> tuple[list[str], np.ndarray]:
    """Read a score CSV into (spec names, (m, n) float matrix), validating every cell."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = [r for r in csv.reader(fh)]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path} is not a readable CSV: {exc}") from None
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise InputError(f"{path} is empty: expected a header row of spec names and one row per demonstration")
    header = [h.strip() for h in rows[0]]
    skip = 1 if id_column or header[0].lower() in ID_HEADERS else 0
    specs = header[skip:]
    if not specs:
        raise InputError(f"{path}: the header has no specification columns")
    if len(rows) == 1:
        raise InputError(f"{path} has a header but no demonstration rows")
    values = np.empty((len(rows) - 1, len(specs)))
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{path}: row {r} has {len(row)} fields, the header has {len(header)}")
        for c, cell in enumerate(row[skip:]):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a finite number")
            values[r - 2, c] = v
    return specs, values


def _check_outputs(paths: list[Path | None], force: bool) -> None:
    try:
        refuse_overwrite(paths, force, "pass --force to overwrite it")
    except FileExistsError as err:
        raise InputError(str(err)) from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="peglearn", description=__doc__.splitlines()[0])
    parser.add_argument("scores", type=Path, help="CSV: header of spec names, one row per demonstration")
    parser.add_argument("--eps", type=float, default=0.0, help="threshold of Alg. 1 and 2 (default 0)")
    parser.add_argument("--normalize", choices=["none", "tanh"], default="none",
                        help="normalise scores first: tanh(score / scale)")
    parser.add_argument("--scale", type=float, default=1.0, help="scale of the tanh normalisation")
    parser.add_argument("--id-column", action="store_true", help="the first column holds ids, not scores")
    parser.add_argument("--out", type=Path, help="write the graph as JSON here")
    parser.add_argument("--png", type=Path, help="draw the graph into this PNG")
    parser.add_argument("--force", action="store_true", help="overwrite existing --out / --png files")
    args = parser.parse_args(argv)
    try:
        _check_outputs([args.out, args.png], args.force)
        specs, Z = read_scores(args.scores, args.id_column)
        Z = normalize(Z, args.normalize, args.scale)
        graph = learn_graph(Z, args.eps, specs)
    except (InputError, ValueError) as exc:
        print(f"peglearn: error: {exc}", file=sys.stderr)
        return 2
    print(f"{Z.shape[0]} demonstrations x {Z.shape[1]} specifications, eps = {args.eps:g}")
    print("edges (better -> worse, weight):")
    for u, v, w in graph.edges():
        print(f"  {u} -> {v}  {w:.4g}")
    if not graph.edges():
        print("  (none)")
    print("weights (eq. 2): " + ", ".join(f"{s}={w}" for s, w in zip(graph.specs, graph.weights)))
    print("ordering: " + " > ".join(" = ".join(group) for group in graph.ordering()))
    if args.out:
        args.out.write_text(json.dumps(graph.to_dict(), indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from .plotting import draw_dag

        ax = draw_dag(graph, title=f"{args.scores.name} (eps = {args.eps:g})")
        ax.figure.savefig(args.png, dpi=120, bbox_inches="tight")
        print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

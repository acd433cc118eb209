"""`peglearn`: learn a performance graph from your own score matrix (CSV).

    peglearn scores.csv [--eps 0.1] [--normalize tanh] [--scale 1] [--out graph.json] [--png graph.png] [--force]

The CSV has a header row of specification names and one row per demonstration. A first column
headed ``id``, ``demo``, ``name``, ``trial`` or left blank holds demonstration ids and is not a
score (``--id-column`` forces that reading). Malformed input exits with status 2 and one line
naming the row and column. Output paths are checked before any work; outputs are written
atomically (a temp file renamed over the target), so a failed write keeps the previous file;
existing outputs are kept unless ``--force``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .peglearn import learn_graph
from .repro import atomic_write, refuse_overwrite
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
    if all(_is_number(h) for h in header if h):
        raise InputError(f"{path}: the first row ({', '.join(rows[0][:4])}{', ...' if len(header) > 4 else ''}) "
                         "is numbers, not spec names; add a header row of spec names")
    skip = 1 if id_column or header[0].lower() in ID_HEADERS else 0
    specs = header[skip:]
    if not specs:
        raise InputError(f"{path}: the header has no specification columns")
    blank = [k + skip + 1 for k, name in enumerate(specs) if not name]
    if blank:
        raise InputError(f"{path}: column {blank[0]} of the header is blank; name every specification")
    duplicated = sorted({name for name in specs if specs.count(name) > 1})
    if duplicated:
        raise InputError(f"{path}: spec names must be unique, duplicated: {duplicated}")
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


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _check_outputs(outputs: dict[str, Path | None], force: bool) -> None:
    """Every output path is usable before any work is done (one error line names path and fix)."""
    given = {flag: p for flag, p in outputs.items() if p is not None}
    if len({p.resolve() for p in given.values()}) < len(given):
        raise InputError(f"{' and '.join(given)} are the same file ({next(iter(given.values()))}); "
                         "give them different names")
    for flag, path in given.items():
        folder = path.parent
        if path.is_dir():
            raise InputError(f"{flag} {path} is a folder; give a file name, e.g. {path / 'graph' }{path.suffix or ''}")
        if not folder.exists():
            raise InputError(f"{flag} {path}: the folder {folder} does not exist; create it first (mkdir -p {folder})")
        if not folder.is_dir():
            raise InputError(f"{flag} {path}: {folder} is not a folder")
        if not os.access(folder, os.W_OK):
            raise InputError(f"{flag} {path}: cannot write into {folder} (permission denied)")
    if "--png" in given:
        formats = _image_formats()
        suffix = given["--png"].suffix.lower().lstrip(".")
        if suffix not in formats:
            raise InputError(f"--png {given['--png']}: unknown image format {('.' + suffix) if suffix else '(none)'}; "
                             f"use one of {', '.join('.' + f for f in sorted(formats))}")
    try:
        refuse_overwrite(given.values(), force, "pass --force to overwrite it")
    except FileExistsError as err:
        raise InputError(str(err)) from None


def _image_formats() -> set[str]:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return set(Figure().canvas.get_supported_filetypes())


def _render_png(graph, title: str, suffix: str) -> bytes:
    """The drawing of the graph as bytes in the format of ``suffix`` (nothing is written yet)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plotting

    ax = plotting.draw_dag(graph, title=title)
    buf = io.BytesIO()
    ax.figure.savefig(buf, format=suffix, dpi=120, bbox_inches="tight")
    plt.close(ax.figure)
    return buf.getvalue()


def _write(path: Path, data: bytes) -> None:
    try:
        atomic_write(path, lambda fh: fh.write(data))
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}; the previous file (if any) is kept") from None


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
        _check_outputs({"--out": args.out, "--png": args.png}, args.force)
        specs, Z = read_scores(args.scores, args.id_column)
        Z = normalize(Z, args.normalize, args.scale)
        graph = learn_graph(Z, args.eps, specs)
        text = json.dumps(graph.to_dict(), indent=1, allow_nan=False) + "\n" if args.out else None
        image = None
        if args.png:
            try:
                image = _render_png(graph, f"{args.scores.name} (eps = {args.eps:g})", args.png.suffix.lstrip("."))
            except Exception as exc:  # a drawing failure must not leave half of the outputs
                raise InputError(f"cannot draw the graph into {args.png}: {exc}") from None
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
    try:
        for path, data in ((args.out, text), (args.png, image)):
            if path is not None:
                _write(path, data.encode() if isinstance(data, str) else data)
                print(f"wrote {path}")
    except InputError as exc:
        print(f"peglearn: error: {exc}", file=sys.stderr)
        return 2
    return 0

if __name__ == "__main__":
    sys.exit(main())

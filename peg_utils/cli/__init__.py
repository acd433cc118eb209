"""`peglearn`: learn a performance graph from your own score matrix (CSV).

    peglearn scores.csv [--eps 0.1] [--normalize tanh [--scale 1 | 2,1,0.5 | name=2,... | std]]
                        [--id-column [NAME]] [--ignore COLUMN ...] [--missing drop] [--sep ';']
                        [--rank] [--bootstrap 1000 [--seed 0] [--min-frequency 0.8]]
                        [--out graph.json | --out -] [--png graph.png [--hasse]] [--force] [--version]

The CSV has a header row of specification names and one row per demonstration. A first column
headed like ``id``, ``demo``, ``run`` or left blank, or holding text, holds demonstration ids and is
not a score (``--id-column [NAME]`` chooses the column). ``--sep``, ``--ignore COLUMN ...`` and
``--missing drop`` read messy files. ``--rank`` ranks the demonstrations by r = Z w / sum(w), ties
sharing a rank;
``--bootstrap N`` says how often each edge recurs when the demonstrations are resampled.
Malformed input exits with status 2 and one line naming the row and column; so does an option that
cannot act given the others (``--seed`` or ``--min-frequency`` without ``--bootstrap``, ``--hasse``
without ``--png``). Output paths are checked before any work; outputs are written atomically (a temp
file renamed over the target), so a failed write keeps the previous file; existing outputs are kept
unless ``--force``. ``--out -`` writes the JSON to standard output (the report then goes to standard
error). The JSON records how it was made: package version, the input's sha256, the id column, every
option and the warnings printed. Warnings (stderr) flag raw columns whose spreads differ by more than
5x and tanh scales that saturate most of a column. README, "PeGLearn on your own scores", says how
to choose eps and scales.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

from .. import __version__

EPILOG = """eps is in the units of the scores the graph is learned on: of the raw scores, or of tanh(score /
scale) in (-1, 1) with --normalize tanh. A difference below eps is no edge; 0 keeps every difference
(ties are never edges). For tanh-normalised robustness, 0.05-0.1 ignores differences of a few percent
of the range; for Likert means, eps < 1 / (number of raters) changes nothing.

examples:
  peglearn ratings.csv --rank --bootstrap 1000 --png graph.png --out graph.json
  peglearn robustness.csv --normalize tanh --scale std --eps 0.05 --out -

More: the README's section "PeGLearn on your own scores"."""


def parser() -> argparse.ArgumentParser:
    """The command line's options, with their defaults and guidance (``peglearn --help``)."""
    p = argparse.ArgumentParser(prog="peglearn", description=__doc__.splitlines()[0], epilog=EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scores", type=Path, help="CSV: header of spec names, one row per demonstration")
    p.add_argument("--eps", type=float, default=0.0,
                   help="threshold of Alg. 1 and 2, in the units of the (normalised) scores; see below (default 0)")
    p.add_argument("--normalize", choices=["none", "tanh"], default="none",
                   help="normalise scores first: tanh(score / scale) (default none)")
    p.add_argument("--scale", help="tanh scale: a number, one per column (2,1,0.5), name=number pairs, or std "
                                   "(each column's standard deviation); default 1 with --normalize tanh")
    p.add_argument("--id-column", nargs="?", const=True, default=False, metavar="NAME",
                   help="the column NAME (or, alone, the first column) holds the demonstration ids, not scores; "
                        "default: a first column named like id/demo/run or holding text")
    p.add_argument("--ignore", nargs="+", default=[], metavar="COLUMN", help="columns that are not scores (comments)")
    p.add_argument("--missing", choices=["error", "drop"], default="error",
                   help="an empty cell: an error naming it, or drop its row (listed by id) (default error)")
    p.add_argument("--sep", help="the delimiter (default: the header's own, one of , ; tab |)")
    p.add_argument("--rank", action="store_true",
                   help="rank the demonstrations by r = Z w / sum(w), the weighted mean of their (normalised) "
                        "scores; tied scores share a rank (4=)")
    p.add_argument("--bootstrap", type=int, metavar="N", help="resample the demonstrations N times (e.g. 1000)")
    p.add_argument("--seed", type=int, help="seed of the bootstrap (default 0; needs --bootstrap)")
    p.add_argument("--min-frequency", type=float,
                   help="in the drawing, dash edges found in fewer bootstrap resamples (default 0.8; needs "
                        "--bootstrap)")
    p.add_argument("--hasse", action="store_true", help="draw without transitive edges (needs --png)")
    p.add_argument("--out", type=Path, help="write the graph as JSON here ('-': standard output)")
    p.add_argument("--png", type=Path, help="draw the graph here (.png at 300 dpi, .pdf or .svg as vectors)")
    p.add_argument("--force", action="store_true", help="overwrite existing --out / --png files")
    p.add_argument("--version", action="version", version=f"peglearn (peg_utils) {__version__}")
    return p


def _refuse_inert(args) -> None:
    """An option that cannot act given the others is an error, with the reason."""
    from .scores import InputError

    if args.bootstrap is None and (args.seed is not None or args.min_frequency is not None):
        flag = "--seed" if args.seed is not None else "--min-frequency"
        raise InputError(f"{flag} needs --bootstrap N: without resamples there is nothing to seed or count")
    if args.hasse and args.png is None:
        raise InputError("--hasse needs --png: it changes only the drawing")
    if args.bootstrap is not None and args.bootstrap < 1:
        raise InputError(f"--bootstrap needs a positive number of resamples, got {args.bootstrap}")
    if args.min_frequency is not None and not 0.0 < args.min_frequency <= 1.0:
        raise InputError(f"--min-frequency must be in (0, 1], got {args.min_frequency}")


def main(argv: list[str] | None = None) -> int:
    from ..analysis import bootstrap_edges
    from ..peglearn import learn_graph
    from ..stl import normalize
    from .document import graph_document, provenance
    from .output import check_outputs, render_graph, write_output
    from .scores import InputError, parse_scale, read_scores, scale_warnings

    args = parser().parse_args(argv)
    to_stdout = args.out is not None and str(args.out) == "-"
    report = sys.stderr if to_stdout else sys.stdout
    try:
        _refuse_inert(args)
        seed = 0 if args.seed is None else args.seed
        min_frequency = 0.8 if args.min_frequency is None else args.min_frequency
        check_outputs({"--out": None if to_stdout else args.out, "--png": args.png}, args.force)
        read = read_scores(args.scores, args.id_column, args.ignore, args.missing, args.sep)
        specs, raw, ids = read.specs, read.values, read.ids
        scale = parse_scale(args.scale, specs, raw, args.normalize)
        Z = normalize(raw, args.normalize, [scale[s] for s in specs] if isinstance(scale, dict) else scale)
        graph = learn_graph(Z, args.eps, specs)
        boot = bootstrap_edges(Z, args.eps, args.bootstrap, seed, specs=specs) if args.bootstrap else None
        ranking = rank(ids, graph.scores(Z) / graph.weights.sum()) if args.rank else None
        warnings = scale_warnings(specs, raw, args.normalize, scale, args.scale)
        made = provenance(args.scores, vars(args), read.id_column, warnings, read.dropped, read.notes)
        doc = graph_document(graph, args.scores, Z, args.normalize, scale, boot, ranking, made)
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n" if args.out else None
        image = None
        if args.png:
            uncertain = [(u, v) for u, v, f in boot.edge_frequencies() if f < min_frequency] if boot else []
            try:
                image = render_graph(graph, f"{args.scores.name} (eps = {args.eps:g})", args.png.suffix.lstrip("."),
                                     uncertain, min_frequency, args.hasse)
            except Exception as exc:  # a drawing failure must not leave half of the outputs
                raise InputError(f"cannot draw the graph into {args.png}: {exc}") from None
    except (InputError, ValueError) as exc:
        print(f"peglearn: error: {exc}", file=sys.stderr)
        return 2
    for note in read.notes:
        print(f"peglearn: note: {note}", file=sys.stderr)
    for warning in warnings:
        print(f"peglearn: warning: {warning}", file=sys.stderr)
    _print_report(graph, boot, ranking, Z, args, seed, report)
    try:
        if to_stdout:
            sys.stdout.write(text)
        for path, data in ((None if to_stdout else args.out, text), (args.png, image)):
            if path is not None:
                write_output(path, data.encode() if isinstance(data, str) else data)
                print(f"wrote {path}", file=report)
    except InputError as exc:
        print(f"peglearn: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _print_report(graph, boot, ranking, Z, args, seed: int, out) -> None:
    """The human-readable report: edges, weights, ordering, and the ranking when asked for."""
    def say(line=""):
        print(line, file=out)

    say(f"{Z.shape[0]} demonstrations x {Z.shape[1]} specifications, eps = {args.eps:g}")
    freq = {(u, v): f for u, v, f in boot.edge_frequencies()} if boot else {}
    say("edges (better -> worse, weight" + (f", frequency in {args.bootstrap} resamples):" if boot else "):"))
    for u, v, w in graph.edges():
        say(f"  {u} -> {v}  {w:.4g}" + (f"  {freq[(u, v)]:.2f}" if boot else ""))
    if not graph.edges():
        say("  (none)")
    if boot:
        say(f"the exact edge set recurs in {boot.same_graph:.0%} of the resamples (seed {seed})")
    say("weights (eq. 2): " + ", ".join(f"{s}={w}" for s, w in zip(graph.specs, graph.weights)))
    say("ordering: " + " > ".join(" = ".join(group) for group in graph.ordering()))
    if ranking:
        say("demonstrations by r = Z w / sum(w), the weighted mean score (best first; = marks a tie):")
        width = max(len(i) for _, i, _ in ranking)
        shared = Counter(position for position, _, _ in ranking)
        for position, i, score in ranking:
            mark = "=" if shared[position] > 1 else "."
            say(f"  {str(position) + mark:>4} {i:<{width}}  {score:.4g}")


def rank(ids, scores, tol: float = 1e-9) -> list[tuple[int, str, float]]:
    """(rank, id, score), best first, in competition ranking: scores within ``tol`` share the rank of
    the first of them, and the next rank skips (1, 2, 2, 4)."""
    order = sorted(zip(ids, (float(v) for v in scores)), key=lambda p: -p[1])
    out, position, head = [], 0, None
    for k, (i, score) in enumerate(order):
        if head is None or score < head - tol:  # a new score: its rank is its place in the order
            position, head = k + 1, score
        out.append((position, i, score))
    return out


if __name__ == "__main__":
    sys.exit(main())

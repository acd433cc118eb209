"""`peglearn`: learn a performance graph from your own score matrix (CSV).

    peglearn scores.csv [--eps 0.1] [--normalize tanh [--scale 1 | 2,1,0.5 | name=2,... | std]]
                        [--id-column [NAME]] [--ignore COLUMN ...] [--missing drop] [--sep ';']
                        [--rank] [--bootstrap 1000 [--seed 0] [--min-frequency 0.8] [--cluster COLUMN]]
                        [--out graph.json | --out -] [--png graph.png [--hasse]] [--force] [--version]

The CSV has a header row of specification names and one row per demonstration. A first column
headed like ``id``, ``demo``, ``run`` or left blank, or holding text, holds demonstration ids and is
not a score (``--id-column [NAME]`` chooses the column). ``--sep``, ``--ignore COLUMN ...`` and
``--missing drop`` read messy files. ``--rank`` ranks the demonstrations by r = Z w / sum(w), ties
sharing a rank;
``--bootstrap N`` says how often each edge recurs when the demonstrations (or, with ``--cluster
COLUMN``, whole clusters such as raters) are resampled, how often every pair of specs is ordered
either way and by how much (the net mean difference with its 95% interval, so a tie at the eps border
shows beside a reversal), and, with ``--rank``, each demonstration's 95% rank interval.
Malformed input exits with status 2 and one line naming the row and column; so does an option that
cannot act given the others (``--seed``, ``--min-frequency`` or ``--cluster`` without ``--bootstrap``,
``--hasse`` without ``--png``). Output paths are checked before any work; outputs are written atomically (a temp
file renamed over the target), so a failed write keeps the previous file; existing outputs are kept
unless ``--force``. ``--out -`` writes the JSON to standard output (the report then goes to standard
error). The JSON records how it was made: package version, the input's sha256, the id column, every
option and the warnings printed. Warnings (stderr) flag raw columns whose units decide the graph
(`peglearn.scale_warning`) and tanh scales that saturate most of a column. README, "PeGLearn on your own
scores", says how to choose eps and scales.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from .. import __version__

EPILOG = """eps is in the units of the scores the graph is learned on: of the raw scores, or of tanh(score /
scale) in (-1, 1) with --normalize tanh. A difference below eps is no edge; 0 keeps every difference
(ties are never edges). For tanh-normalised robustness, 0.05-0.1 ignores differences of a few percent
of the range; for Likert means, eps < 1 / (number of raters) changes nothing.

examples:
  peglearn ratings.csv --rank --bootstrap 1000 --cluster rater --png graph.png --out graph.json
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
    p.add_argument("--cluster", metavar="COLUMN",
                   help="resample whole clusters (the rows sharing this column's value, e.g. a rater or subject) "
                        "instead of single rows; the column is not a score (needs --bootstrap)")
    p.add_argument("--hasse", action="store_true",
                   help="draw without transitive edges, keeping edges under --min-frequency (needs --png)")
    p.add_argument("--out", type=Path, help="write the graph as JSON here ('-': standard output)")
    p.add_argument("--png", type=Path, help="draw the graph here (.png at 300 dpi, .pdf or .svg as vectors)")
    p.add_argument("--force", action="store_true", help="overwrite existing --out / --png files")
    p.add_argument("--version", action="version", version=f"peglearn (peg_utils) {__version__}")
    return p


def _refuse_inert(args) -> None:
    """An option that cannot act given the others is an error, with the reason."""
    from .scores import InputError

    given = [f for f, v in (("--seed", args.seed), ("--min-frequency", args.min_frequency),
                            ("--cluster", args.cluster)) if v is not None]
    if args.bootstrap is None and given:
        raise InputError(f"{given[0]} needs --bootstrap N: without resamples there is nothing to seed, count or "
                         "resample by cluster")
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
    from .uncertainty import demo_scores, net_differences, rank_intervals

    args = parser().parse_args(argv)
    to_stdout = args.out is not None and str(args.out) == "-"
    report = sys.stderr if to_stdout else sys.stdout
    try:
        _refuse_inert(args)
        seed = 0 if args.seed is None else args.seed
        min_frequency = 0.8 if args.min_frequency is None else args.min_frequency
        check_outputs({"--out": None if to_stdout else args.out, "--png": args.png}, args.force)
        read = read_scores(args.scores, args.id_column, args.ignore, args.missing, args.sep, args.cluster)
        specs, raw, ids = read.specs, read.values, read.ids
        scale = parse_scale(args.scale, specs, raw, args.normalize)
        Z = normalize(raw, args.normalize, [scale[s] for s in specs] if isinstance(scale, dict) else scale)
        graph = learn_graph(Z, args.eps, specs, check_scales=False)  # scale_warnings reports it, once
        boot = (bootstrap_edges(Z, args.eps, args.bootstrap, seed, read.clusters, specs, check_scales=False)
                if args.bootstrap else None)  # scale_warnings reports it, once
        net = net_differences(Z, boot, read.clusters) if boot else None
        ranking = rank(ids, demo_scores(Z, graph.weights)) if args.rank else None
        intervals = rank_intervals(Z, boot.present) if boot and ranking else None
        warnings = scale_warnings(specs, raw, args.normalize, scale, args.scale, args.eps)
        made = provenance(args.scores, vars(args), read.id_column, warnings, read.dropped, read.notes)
        summary = bootstrap_summary(boot, net, ids, intervals, min_frequency, args.cluster) if boot else None
        doc = graph_document(graph, args.scores, Z, args.normalize, scale, boot, ranking, made, summary)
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
    _print_report(graph, doc, Z, args, seed, report)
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


def bootstrap_summary(boot, net, ids, intervals, min_frequency: float, cluster: str | None) -> dict:
    """The bootstrap beyond the final edges, for the report and the JSON: every pair's directions and net
    difference, the top group's frequency, and each demonstration's rank interval (by id)."""
    from .uncertainty import pair_report, top_group_frequency

    out = {"cluster": cluster, "min_frequency": min_frequency, "top_group": top_group_frequency(boot),
           "pairs": pair_report(boot, net)}
    if intervals is not None:
        out["rank_intervals"] = {i: [int(lo), int(hi)] for i, (lo, hi) in zip(ids, intervals)}
    return out


def _print_report(graph, doc, Z, args, seed: int, out) -> None:
    """The human-readable report: edges, weights, ordering, what the bootstrap adds, and the ranking."""
    from .uncertainty import ALSO_SEEN

    def say(line=""):
        print(line, file=out)

    def net(p):
        lo, hi = p["net_interval"]
        return f"net G'[a,b] - G'[b,a] = {p['net_mean']:.3g} [{lo:.3g}, {hi:.3g}]: {p['reading']}"

    boot = doc.get("bootstrap")
    say(f"{Z.shape[0]} demonstrations x {Z.shape[1]} specifications, eps = {args.eps:g}")
    say("edges (better -> worse, weight" + (f", frequency in {args.bootstrap} resamples):" if boot else "):"))
    for e in doc["edges"]:
        weak = boot and e["frequency"] < boot["min_frequency"]
        say(f"  {e['from']} -> {e['to']}  {e['weight']:.4g}" + (f"  {e['frequency']:.2f}" if boot else "")
            + (f"  weak (< {boot['min_frequency']:g})" if weak else ""))
    if not doc["edges"]:
        say("  (none)")
    if boot:
        unit = f"whole clusters of {args.cluster!r}" if args.cluster else "demonstrations (rows)"
        say(f"bootstrap: {args.bootstrap} resamples of the {unit} with replacement (seed {seed}), the graph "
            "relearned on each")
        say(f"  the exact edge set recurs in {boot['same_graph']:.0%} of them, the top group "
            f"({' = '.join(graph.ordering()[0])}) in {boot['top_group']:.0%}")
        seen = [p for p in boot["pairs"] if not p["in_graph"] and p["frequency"] >= ALSO_SEEN]
        say(f"  also seen (not in the graph, in >= {ALSO_SEEN:.0%} of resamples):" + ("" if seen else " none"))
        for p in seen:
            say(f"    a = {p['from']} -> b = {p['to']}  {p['frequency']:.2f}; {net(p)}")
        both = [p for p in boot["pairs"] if p["frequency"] > 0 and p["reverse_frequency"] > 0]
        say("  both directions seen (net difference with its 95% interval over the resamples):"
            + ("" if both else " none"))
        for p in both:
            say(f"    a = {p['from']}, b = {p['to']}: a -> b {p['frequency']:.2f}, "
                f"b -> a {p['reverse_frequency']:.2f}, neither {p['neither']:.2f}; {net(p)}")
    say("weights (eq. 2): " + ", ".join(f"{s}={w}" for s, w in zip(graph.specs, graph.weights)))
    say("ordering: " + " > ".join(" = ".join(group) for group in graph.ordering()))
    ranking = doc.get("demo_scores")
    if ranking:
        say("demonstrations by r = Z w / sum(w), the weighted mean score (best first; = marks a tie):")
        intervals = boot and boot.get("rank_intervals")
        if intervals:
            say("  [95% rank interval: the rank of the same scores under the graph relearned on each resample; it "
                "covers the graph's uncertainty, not the scores']")
        width = max(len(d["id"]) for d in ranking)
        shared = Counter(d["rank"] for d in ranking)
        for d in ranking:
            mark = "=" if shared[d["rank"]] > 1 else "."
            band = f"  [{intervals[d['id']][0]}-{intervals[d['id']][1]}]" if intervals else ""
            say(f"  {str(d['rank']) + mark:>4} {d['id']:<{width}}  {d['score']:.4g}{band}")


def rank(ids, scores, tol: float = 1e-9) -> list[tuple[int, str, float]]:
    """(rank, id, score), best first, in competition ranking (`uncertainty.competition_ranks`): a score
    within ``tol`` of the one before it shares its rank, and the next rank skips (1, 2, 2, 4)."""
    from .uncertainty import competition_ranks

    scores = np.asarray(scores, dtype=float)
    ranks = competition_ranks(scores, tol)
    return [(int(ranks[k]), ids[k], float(scores[k])) for k in np.argsort(-scores, kind="stable")]


if __name__ == "__main__":
    sys.exit(main())

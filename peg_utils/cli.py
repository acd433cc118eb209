"""`peglearn`: learn a performance graph from your own score matrix (CSV).

    peglearn scores.csv [--eps 0.1] [--normalize tanh [--scale 1 | 2,1,0.5 | name=2,... | std]]
                        [--rank] [--bootstrap 1000 [--seed 0]] [--out graph.json] [--png graph.png]
                        [--hasse] [--min-frequency 0.8] [--force] [--version]

The CSV has a header row of specification names and one row per demonstration. A first column
headed ``id``, ``demo``, ``name``, ``trial`` or left blank holds demonstration ids and is not a
score (``--id-column`` forces that reading). ``--rank`` ranks the demonstrations by r = Z w;
``--bootstrap N`` says how often each edge recurs when the demonstrations are resampled.
Malformed input exits with status 2 and one line naming the row and column. Output paths are
checked before any work; outputs are written atomically (a temp file renamed over the target),
so a failed write keeps the previous file; existing outputs are kept unless ``--force``.
Warnings (stderr) flag raw columns whose spreads differ by more than 5x and tanh scales that
saturate most of a column. README, "PeGLearn on your own scores", says how to choose eps and scales.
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

from . import __version__
from .analysis import bootstrap_edges
from .io import atomic_write, refuse_overwrite
from .peglearn import learn_graph
from .stl import normalize

ID_HEADERS = {"", "id", "demo", "name", "trial"}
SCHEMA = "peglearn-graph/1"
#: Warn when raw columns' spreads (std) differ by more than this factor.
SPREAD_RATIO = 5.0
#: Warn when more than this fraction of a column has |z / scale| > 2 (tanh beyond 0.96).
SATURATED = 0.5
FIELDS = {
    "schema": "version of this file's layout",
    "input": "the score CSV the graph was learned from",
    "m, n": "demonstrations (rows) and specifications (columns) of the input",
    "eps": "threshold of Alg. 1 and Alg. 2: differences below eps are no edge",
    "normalization": "how scores were transformed before learning: tanh(score / scale) per spec, or none",
    "specs": "specification names, in column order",
    "weights": "eq. 2 node weights |specs| - |ancestors|: higher = more important (roots get n)",
    "ordering": "specs grouped by weight, most important group first",
    "edges": "u -> v: u was performed better than v on average (weight = net mean difference); "
             "frequency = fraction of bootstrap resamples with this edge",
    "mean_graph": "G', the edge-wise mean of the demonstrations' local graphs (Alg. 2, lines 2-3)",
    "adjacency": "the DAG: max(0, G'[i, j] - G'[j, i]), zeroed below eps (Alg. 2, lines 4-8)",
    "bootstrap": "resamples of the demonstrations (with replacement), their seed, and the fraction "
                 "giving exactly this edge set",
    "demo_scores": "each demonstration's score r = Z w (normalised scores, eq. 2 weights), best first",
}


class InputError(Exception):
    """A problem with the user's input, reported as one line and exit status 2."""


def read_scores(path: Path, id_column: bool = False) -> tuple[list[str], np.ndarray, list[str]]:
    """Read a score CSV into (spec names, (m, n) float matrix, demonstration ids), validating every
    cell. Without an id column the ids are "row 2", "row 3", ... (the file's line numbers)."""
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
    if any(header) and all(_is_number(h) for h in header if h):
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
    ids = [row[0].strip() if skip else f"row {r}" for r, row in enumerate(rows[1:], start=2)]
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
    return specs, values, ids


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def parse_scale(text: str | None, specs: list[str], Z: np.ndarray, method: str):
    """The tanh scales from ``--scale``: one number, one per column ("2,1,0.5"), by name
    ("goal=2,speed=0.5", every spec), or "std" (each column's standard deviation)."""
    if text is None:
        return 1.0
    if method != "tanh":
        raise InputError("--scale needs --normalize tanh (without normalisation there is nothing to scale)")
    text = text.strip()
    if text == "std":
        std = Z.std(axis=0)
        flat = [s for s, v in zip(specs, std) if not v > 0]
        if flat:
            raise InputError(f"--scale std: column(s) {flat} are constant, so their spread cannot scale them")
        return {s: float(v) for s, v in zip(specs, std)}
    parts = [p.strip() for p in text.split(",")]
    try:
        if all("=" in p for p in parts):
            named = {k.strip(): float(v) for k, v in (p.split("=", 1) for p in parts)}
            if set(named) != set(specs):
                raise InputError(f"--scale names {sorted(named)} must be the specs {specs}")
            values = [named[s] for s in specs]
        else:
            values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"--scale {text!r}: use a number, one number per column, name=number pairs or 'std'") from None
    if len(values) not in (1, len(specs)):
        raise InputError(f"--scale gives {len(values)} values for {len(specs)} columns")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise InputError(f"--scale values must be positive numbers, got {text!r}")
    return values[0] if len(values) == 1 else dict(zip(specs, values))


def scale_warnings(specs: list[str], Z: np.ndarray, method: str, scale) -> list[str]:
    """What the user should know about units and scales before trusting the graph."""
    warnings = []
    if method == "none" and len(specs) > 1:
        std = Z.std(axis=0)
        if std.min() > 0 and std.max() / std.min() > SPREAD_RATIO:
            wide, narrow = specs[int(std.argmax())], specs[int(std.argmin())]
            warnings.append(f"raw columns' spreads differ {std.max() / std.min():.0f}x ({wide}: {std.max():.3g}, "
                            f"{narrow}: {std.min():.3g}); differences in the wide one decide the edges. Put the "
                            "scores on one scale first (--normalize tanh --scale std), see the README")
    if method == "tanh":
        scales = np.array([scale[s] for s in specs] if isinstance(scale, dict) else [scale] * len(specs), float)
        saturated = (np.abs(Z / scales) > 2).mean(axis=0)
        for s, frac, sc in zip(specs, saturated, scales):
            if frac > SATURATED:
                warnings.append(f"tanh saturates {frac:.0%} of column {s} at scale {sc:g}: its differences are "
                                "flattened and can reverse the ordering; use a larger --scale (or --scale std)")
    return warnings


def graph_document(graph, path: Path, Z: np.ndarray, method: str, scale, boot=None, ranking=None) -> dict:
    """The JSON output: the graph (`PerformanceGraph.to_dict` loads it back) and how it was made."""
    scales = None if method == "none" else ({s: float(scale[s]) for s in graph.specs} if isinstance(scale, dict)
                                            else {s: float(scale) for s in graph.specs})
    doc = {"schema": SCHEMA, "fields": FIELDS, "input": str(path), "m": int(Z.shape[0]), "n": int(Z.shape[1]),
           "eps": graph.eps, "normalization": {"method": method, "scales": scales}, **graph.to_dict(),
           "ordering": graph.ordering()}
    if boot is not None:
        freq = {(u, v): f for u, v, f in boot.edge_frequencies()}
        doc["edges"] = [{**e, "frequency": freq[(e["from"], e["to"])]} for e in doc["edges"]]
        doc["bootstrap"] = {"resamples": int(boot.present.shape[0]), "seed": boot.seed, "same_graph": boot.same_graph}
    if ranking is not None:
        doc["demo_scores"] = [{"rank": k + 1, "id": i, "score": float(r)} for k, (i, r) in enumerate(ranking)]
    return doc


def _check_outputs(outputs: dict[str, Path | None], force: bool) -> None:
    """Every output path is usable before any work is done (one error line names path and fix)."""
    given = {flag: p for flag, p in outputs.items() if p is not None}
    if len({p.resolve() for p in given.values()}) < len(given):
        raise InputError(f"{' and '.join(given)} are the same file ({next(iter(given.values()))}); "
                         "give them different names")
    for flag, path in given.items():
        folder = path.parent
        if path.is_dir():
            example = path / ("graph.json" if flag == "--out" else "graph.png")
            raise InputError(f"{flag} {path} is a folder; give a file name, e.g. {example}")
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


def _render_png(graph, title: str, suffix: str, uncertain=(), min_frequency: float = 0.8,
                hasse: bool = False) -> bytes:
    """The drawing of the graph as bytes in the format of ``suffix`` (nothing is written yet):
    300 dpi for raster formats, node size and figure size fitted to the labels and layers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    from . import plotting

    full = graph.to_networkx()
    g = full
    if hasse:
        g = nx.transitive_reduction(full)
        g.add_weighted_edges_from((u, v, full[u][v]["weight"]) for u, v in g.edges)
    layers = list(nx.topological_generations(g)) or [[]]
    longest = max((len(s) for s in graph.specs), default=4)
    fig, ax = plt.subplots(figsize=(max(4.5, 2.0 * max(len(layer) for layer in layers)), max(3.5, 1.8 * len(layers))))
    rename = {s: f"{s}\n(w={w})" for s, w in zip(graph.specs, graph.weights)}
    g = nx.relabel_nodes(g, rename)
    plotting.draw_dag(g, ax=ax, title=title, node_size=max(1800, 170 * longest ** 1.5),
                      highlight=[(rename[u], rename[v]) for u, v in uncertain if g.has_edge(rename[u], rename[v])])
    if uncertain:
        from matplotlib.lines import Line2D

        ax.legend([Line2D([], [], color="crimson", ls="--")], [f"edge in < {min_frequency:.0%} of bootstrap resamples"],
                  loc="upper center", bbox_to_anchor=(0.5, 0.0), fontsize=8, frameon=False)
    buf = io.BytesIO()
    fig.savefig(buf, format=suffix, dpi=300, bbox_inches="tight")
    plt.close(fig)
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
    parser.add_argument("--scale", help="tanh scale: a number, one per column (2,1,0.5), name=number pairs, or std")
    parser.add_argument("--id-column", action="store_true", help="the first column holds ids, not scores")
    parser.add_argument("--rank", action="store_true", help="rank the demonstrations by r = Z w")
    parser.add_argument("--bootstrap", type=int, metavar="N", help="resample the demonstrations N times")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    parser.add_argument("--min-frequency", type=float, default=0.8,
                        help="in the drawing, dash edges found in fewer bootstrap resamples (default 0.8)")
    parser.add_argument("--hasse", action="store_true", help="draw without transitive edges")
    parser.add_argument("--out", type=Path, help="write the graph as JSON here")
    parser.add_argument("--png", type=Path, help="draw the graph here (.png at 300 dpi, .pdf or .svg as vectors)")
    parser.add_argument("--force", action="store_true", help="overwrite existing --out / --png files")
    parser.add_argument("--version", action="version", version=f"peglearn (peg_utils) {__version__}")
    args = parser.parse_args(argv)
    try:
        if args.bootstrap is not None and args.bootstrap < 1:
            raise InputError(f"--bootstrap needs a positive number of resamples, got {args.bootstrap}")
        if not 0.0 < args.min_frequency <= 1.0:
            raise InputError(f"--min-frequency must be in (0, 1], got {args.min_frequency}")
        _check_outputs({"--out": args.out, "--png": args.png}, args.force)
        specs, raw, ids = read_scores(args.scores, args.id_column)
        scale = parse_scale(args.scale, specs, raw, args.normalize)
        Z = normalize(raw, args.normalize, [scale[s] for s in specs] if isinstance(scale, dict) else scale)
        graph = learn_graph(Z, args.eps, specs)
        boot = bootstrap_edges(Z, args.eps, args.bootstrap, args.seed, specs=specs) if args.bootstrap else None
        r = graph.scores(Z)
        ranking = sorted(zip(ids, r.tolist()), key=lambda p: -p[1]) if args.rank else None
        doc = graph_document(graph, args.scores, Z, args.normalize, scale, boot, ranking)
        text = json.dumps(doc, indent=1, allow_nan=False) + "\n" if args.out else None
        image = None
        if args.png:
            uncertain = [(u, v) for u, v, f in boot.edge_frequencies() if f < args.min_frequency] if boot else []
            try:
                image = _render_png(graph, f"{args.scores.name} (eps = {args.eps:g})", args.png.suffix.lstrip("."),
                                    uncertain, args.min_frequency, args.hasse)
            except Exception as exc:  # a drawing failure must not leave half of the outputs
                raise InputError(f"cannot draw the graph into {args.png}: {exc}") from None
    except (InputError, ValueError) as exc:
        print(f"peglearn: error: {exc}", file=sys.stderr)
        return 2
    for warning in scale_warnings(specs, raw, args.normalize, scale):
        print(f"peglearn: warning: {warning}", file=sys.stderr)
    print(f"{Z.shape[0]} demonstrations x {Z.shape[1]} specifications, eps = {args.eps:g}")
    freq = {(u, v): f for u, v, f in boot.edge_frequencies()} if boot else {}
    print("edges (better -> worse, weight" + (f", frequency in {args.bootstrap} resamples):" if boot else "):"))
    for u, v, w in graph.edges():
        print(f"  {u} -> {v}  {w:.4g}" + (f"  {freq[(u, v)]:.2f}" if boot else ""))
    if not graph.edges():
        print("  (none)")
    if boot:
        print(f"the exact edge set recurs in {boot.same_graph:.0%} of the resamples (seed {args.seed})")
    print("weights (eq. 2): " + ", ".join(f"{s}={w}" for s, w in zip(graph.specs, graph.weights)))
    print("ordering: " + " > ".join(" = ".join(group) for group in graph.ordering()))
    if ranking:
        print("demonstrations by r = Z w (best first):")
        width = max(len(i) for i, _ in ranking)
        for k, (i, score) in enumerate(ranking, start=1):
            print(f"  {k:>3}. {i:<{width}}  {score:.4g}")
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

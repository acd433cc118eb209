"""The JSON the CLI writes: the graph (`PerformanceGraph.from_dict` loads it back) and how it was made."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

SCHEMA = "peglearn-graph/1"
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
             "frequency = fraction of bootstrap resamples with this edge, weak = below bootstrap.min_frequency",
    "mean_graph": "G', the edge-wise mean of the demonstrations' local graphs (Alg. 2, lines 2-3)",
    "adjacency": "the DAG: max(0, G'[i, j] - G'[j, i]), zeroed below eps (Alg. 2, lines 4-8)",
    "score_range": "[min, max] of the (normalised) scores the graph was learned on; PerformanceGraph.scores "
                   "refuses scores outside [-1, 1] when this range lies inside it",
    "bootstrap": "resamples of the demonstrations, or of whole clusters (`cluster`: the column), with "
                 "replacement, the graph relearned on each: their seed, the fraction giving exactly this edge set "
                 "(same_graph) and this top group (top_group); `pairs`: for every pair of specs, the fraction of "
                 "resamples with from -> to (frequency), to -> from (reverse_frequency) and neither, and the net "
                 "difference G'[from, to] - G'[to, from] over resamples (net_mean, net_interval: central 95%; "
                 "near 0 = a near-tie, near eps = a tie at the eps border); `rank_intervals`: per demonstration id, "
                 "the central 95% interval of its rank (competition ranking) among these demonstrations under each "
                 "resample's graph, its scores held fixed",
    "demo_scores": "each demonstration's score r = Z w / sum(w), the weighted mean of its (normalised) scores "
                   "with the eq. 2 weights, best first; tied scores share a rank (competition ranking); "
                   "rank_interval: as bootstrap.rank_intervals",
    "provenance": "the package version, the input file's sha256, the id column, the rows left out for a missing "
                  "value, every option as given, and the notes and warnings printed",
}


def provenance(path: Path, options: dict, id_column: str | None, warnings: list[str], dropped=(), notes=()) -> dict:
    """How the graph was made: the package version, the input file's sha256, the id column, the rows
    left out, every option as given, and the notes and warnings printed."""
    from .. import __version__

    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return {"package": f"peg_utils {__version__}", "input_sha256": digest, "id_column": id_column,
            "dropped_rows": list(dropped),
            "options": {k: (str(v) if isinstance(v, Path) else v) for k, v in options.items()},
            "notes": list(notes), "warnings": list(warnings)}


def graph_document(graph, path: Path, Z: np.ndarray, method: str, scale, boot=None, ranking=None,
                   made=None, uncertainty=None) -> dict:
    """The JSON output: the graph (`PerformanceGraph.to_dict` loads it back), how it was made
    (``made``: `provenance`) and what the bootstrap adds (``uncertainty``: `cli.uncertainty`)."""
    scales = None if method == "none" else ({s: float(scale[s]) for s in graph.specs} if isinstance(scale, dict)
                                            else {s: float(scale) for s in graph.specs})
    doc = {"schema": SCHEMA, "fields": FIELDS, "input": str(path), "m": int(Z.shape[0]), "n": int(Z.shape[1]),
           "eps": graph.eps, "normalization": {"method": method, "scales": scales}, **graph.to_dict(),
           "ordering": graph.ordering()}
    if boot is not None:
        freq = {(u, v): f for u, v, f in boot.edge_frequencies()}
        weak = (uncertainty or {}).get("min_frequency", 0.0)
        doc["edges"] = [{**e, "frequency": freq[(e["from"], e["to"])], "weak": freq[(e["from"], e["to"])] < weak}
                        for e in doc["edges"]]
        doc["bootstrap"] = {"resamples": int(boot.present.shape[0]), "seed": boot.seed, "same_graph": boot.same_graph,
                            **(uncertainty or {})}
    if ranking is not None:
        bands = doc.get("bootstrap", {}).get("rank_intervals", {})
        doc["demo_scores"] = [{"rank": k, "id": i, "score": float(r), **({"rank_interval": bands[i]} if bands else {})}
                              for k, i, r in ranking]
    if made is not None:
        doc["provenance"] = made
    return doc



"""Analyses of learned performance graphs: how one compares with a reference graph (the paper's,
a user's) edge by edge, and whether two graphs order the specifications alike."""

from __future__ import annotations

import networkx as nx

from .peglearn import PerformanceGraph


def compare_edges(learned, reference) -> dict:
    """Compare a learned graph with a reference one, edge by edge.

    Parameters
    ----------
    learned, reference : PerformanceGraph, networkx DiGraph or iterable of (u, v[, weight]) edges

    Returns
    -------
    dict
        Counts ``reference_edges``, ``learned_edges``, ``matched`` (same edge, same direction),
        ``reversed`` (a reference edge learned the other way), ``missing`` (a reference pair with no
        edge either way), ``extra`` (a learned pair absent from the reference either way), and the
        sorted edges of each as ``<name>_list``. So reference = matched + reversed + missing and
        learned = matched + reversed + extra.
    """
    got, ref = _edge_pairs(learned), _edge_pairs(reference)
    matched = got & ref
    reversed_ = {(u, v) for u, v in ref if (v, u) in got}
    missing = ref - matched - reversed_
    extra = {(u, v) for u, v in got if (u, v) not in ref and (v, u) not in ref}
    lists = {"matched": matched, "reversed": reversed_, "missing": missing, "extra": extra}
    return {"reference_edges": len(ref), "learned_edges": len(got),
            **{k: len(v) for k, v in lists.items()},
            **{f"{k}_list": sorted(v) for k, v in lists.items()}}


def same_ordering(a: PerformanceGraph, b: PerformanceGraph) -> bool:
    """Whether two graphs over the same specs order them alike: equal transitive closures (a graph
    with the transitive edges i -> k of i -> j -> k drawn orders the specs as one without them)."""
    if a.specs != b.specs:
        raise ValueError(f"the graphs have different specs: {a.specs} vs {b.specs}")
    closure = [set(nx.transitive_closure_dag(g.to_networkx()).edges()) for g in (a, b)]
    return closure[0] == closure[1]


def _edge_pairs(graph) -> set[tuple[str, str]]:
    if isinstance(graph, PerformanceGraph):
        return graph.edge_set()
    if isinstance(graph, nx.DiGraph):
        return {(str(u), str(v)) for u, v in graph.edges()}
    return {(str(e[0]), str(e[1])) for e in graph}

"""Analyses of learned performance graphs: how much to trust each edge (a bootstrap over the
demonstrations), how a graph compares with a reference graph (the paper's, a user's) edge by edge,
and whether two graphs order the specifications alike."""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from .peglearn import PerformanceGraph, learn_graph, local_graph, reduce_graph


@dataclass(frozen=True)
class EdgeBootstrap:
    """Edges of the graphs learned on bootstrap resamples of the demonstrations.

    Attributes
    ----------
    graph : PerformanceGraph
        The graph learned on all demonstrations.
    present : ndarray of bool, shape (n_resamples, n, n)
        ``present[b, i, j]``: edge i -> j in resample b.
    seed : int or None
        The seed, when an int was given (None for a numpy Generator).
    """

    graph: PerformanceGraph
    present: np.ndarray
    seed: int | None

    @property
    def frequency(self) -> np.ndarray:
        """(n, n): the fraction of resamples with edge i -> j."""
        return self.present.mean(axis=0)

    @property
    def same_graph(self) -> float:
        """Fraction of resamples whose edge set is exactly the full-data graph's."""
        return float((self.present == (self.graph.adjacency > 0)).all(axis=(1, 2)).mean())

    def edge_frequencies(self) -> list[tuple[str, str, float]]:
        """``(u, v, frequency)`` for each edge of the full-data graph, in `PerformanceGraph.edges` order."""
        index = {s: k for k, s in enumerate(self.graph.specs)}
        return [(u, v, float(self.frequency[index[u], index[v]])) for u, v, _ in self.graph.edges()]


def bootstrap_edges(Z, eps: float = 0.0, n_resamples: int = 1000, seed=0, clusters=None,
                    specs=None) -> EdgeBootstrap:
    """Learn the graph on ``n_resamples`` bootstrap resamples of the rows (demonstrations) of Z.

    Vectorised and identical to `learn_graph` on each resample: Alg. 1 runs once per row; a
    resample's mean graph (Alg. 2, lines 2-3) is the count-weighted mean of its rows' local graphs;
    the reduction (lines 4-8) runs on all resamples at once. 1000 resamples of 40 x 6 take a few
    milliseconds.

    Parameters
    ----------
    Z : array-like or DataFrame, shape (m, n)
    eps : float
    n_resamples : int
    seed : int or numpy Generator
        Resample b draws its rows from ``numpy.random.default_rng(seed).integers(0, m, (n_resamples, m))[b]``.
    clusters : array-like of length m, optional
        Resample whole clusters (e.g. raters or surgeons) with replacement instead of single rows.
    specs : sequence of str, optional
        Spec names, as for `learn_graph`.

    Returns
    -------
    EdgeBootstrap
    """
    graph = learn_graph(Z, eps, specs)  # validates Z, eps and specs
    arr = np.asarray(getattr(Z, "to_numpy", lambda: Z)(), dtype=float)
    m, n = arr.shape
    if not isinstance(n_resamples, int | np.integer) or n_resamples < 1:
        raise ValueError(f"n_resamples must be a positive integer, got {n_resamples!r}")
    if clusters is None:
        inverse, k = np.arange(m), m
    else:
        labels = np.asarray(clusters)
        if labels.shape != (m,):
            raise ValueError(f"clusters must have one label per row ({m}), got shape {labels.shape}")
        _, inverse = np.unique(labels, return_inverse=True)
        k = int(inverse.max()) + 1
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, k, size=(n_resamples, k)) + k * np.arange(n_resamples)[:, None]
    counts = np.bincount(picks.ravel(), minlength=n_resamples * k).reshape(n_resamples, k)[:, inverse]
    local = np.stack([local_graph(row, graph.eps) for row in arr]).reshape(m, n * n)
    mean = (counts @ local / counts.sum(axis=1, keepdims=True)).reshape(n_resamples, n, n)
    given = int(seed) if isinstance(seed, int | np.integer) else None
    return EdgeBootstrap(graph, reduce_graph(mean, graph.eps) > 0, given)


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

"""Analyses of learned performance graphs: how much to trust each edge (a bootstrap over the
demonstrations), how a graph compares with a reference graph (the paper's, a user's) edge by edge,
and whether two graphs order the specifications alike."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import networkx as nx
import numpy as np

from .peglearn import TOL, WORK_BYTES, PerformanceGraph, learn_graph, reduce_graph
from .progress import progress as bar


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

    @functools.cached_property
    def frequency(self) -> np.ndarray:
        """(n, n): the fraction of resamples with edge i -> j (computed once)."""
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
                    specs=None, progress: bool | None = None, check_scales: bool = True) -> EdgeBootstrap:
    """Learn the graph on ``n_resamples`` bootstrap resamples of the rows (demonstrations) of Z.

    Vectorised and identical to `learn_graph` on each resample (up to float rounding, far inside
    the 1e-9 tolerance): a resample's mean graph (Alg. 2, lines 2-3) is the count-weighted mean of
    its rows' local graphs (Alg. 1), summed pair by pair as in `learn_graph`, as one matrix product
    over a block of resamples; the reduction (lines 4-8) runs on the block at once. Blocks of
    resamples and chunks of rows are sized so that the working memory stays near `WORK_BYTES` for
    any m, n and number of resamples (the result, one bool per resample and ordered pair, aside).

    Parameters
    ----------
    Z : array-like or DataFrame, shape (m, n)
    eps : float
    n_resamples : int
    seed : int or numpy Generator
        Resample b draws its rows (or clusters) as the b-th of ``n_resamples`` successive
        ``rng.integers(0, k, size=k)`` calls, ``rng = numpy.random.default_rng(seed)`` (the same
        numbers as one ``rng.integers(0, k, (n_resamples, k))``).
    clusters : array-like of length m, optional
        Resample whole clusters (e.g. raters or surgeons) with replacement instead of single rows.
    specs : sequence of str, optional
        Spec names, as for `learn_graph`.
    progress : bool, optional
        Show a progress bar over the blocks; default: when there is more than one block.
    check_scales : bool, default True
        Warn on columns in different units, as `learn_graph` does (off for a caller that has warned).

    Returns
    -------
    EdgeBootstrap
    """
    graph = learn_graph(Z, eps, specs, check_scales=check_scales)  # validates Z, eps and specs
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
    per_resample = 8 * (3 * n * n + 4 * m)  # bytes: mean graphs; draws, their counts and the counts per row
    block = int(max(1, min(n_resamples, WORK_BYTES // per_resample)))
    starts = range(0, int(n_resamples), block)
    present = np.empty((int(n_resamples), n, n), dtype=bool)
    show = len(starts) > 1 if progress is None else progress
    for start in bar(starts, desc="bootstrap", unit="blocks", disable=not show):
        size = min(block, int(n_resamples) - start)
        draws = rng.integers(0, k, size=(size, k)) + k * np.arange(size)[:, None]  # row b: resample b's draws
        counts = np.bincount(draws.ravel(), minlength=size * k).reshape(size, k)[:, inverse].astype(float)
        mean = _weighted_mean_graphs(arr, graph.eps, counts)
        present[start:start + size] = reduce_graph(mean, graph.eps) > 0
    given = int(seed) if isinstance(seed, int | np.integer) else None
    return EdgeBootstrap(graph, present, given)


def _weighted_mean_graphs(Z: np.ndarray, eps: float, weights: np.ndarray) -> np.ndarray:
    """(B, n, n): for each row of ``weights`` (B, m), the weighted mean of the rows' local graphs.

    The same pair-by-pair sums as `learn_graph`'s mean graph (spec i against every j > i), each a
    product with the weights, over chunks of rows sized to keep the temporaries near `WORK_BYTES`.
    """
    m, n = Z.shape
    threshold = eps - TOL
    chunk = max(1, WORK_BYTES // (8 * (3 * n + len(weights))))  # the differences and the chunk's weights
    total = np.zeros((len(weights), n, n))
    for start in range(0, m, chunk):
        Zt = np.ascontiguousarray(Z[start:start + chunk].T)  # (n, rows)
        W = np.ascontiguousarray(weights[:, start:start + chunk].T)  # (rows, B)
        for i in range(n - 1):
            D = Zt[i + 1:] - Zt[i]
            if threshold > 0:  # differences below eps are no edge either way (Alg. 1, line 8)
                D = np.where(np.abs(D) >= threshold, D, 0.0)
            total[:, i + 1:, i] += (np.maximum(D, 0.0) @ W).T
            total[:, i, i + 1:] -= (np.minimum(D, 0.0) @ W).T
    return total / weights.sum(axis=1)[:, None, None]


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

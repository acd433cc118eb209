"""PeGLearn: performance graphs from a score matrix (Alg. 1, Alg. 2 and eq. 2 of the paper).

Z is an (m, n) matrix: m demonstrations scored on n task specifications. An edge i -> j means
specification i was performed better than j (rho_i - rho_j >= eps). This module imports only
numpy, networkx and `score_input` (its input checks, numpy only), so a researcher can use the two
files on any score matrix.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from .score_input import as_score_matrix, as_vector, check_eps, check_specs

#: Threshold comparisons are ``difference >= eps - TOL`` so that a difference equal to eps on
#: paper (e.g. Likert means 2.8 - 2.7 against eps = 0.1) is kept despite float rounding.
TOL = 1e-9

#: Working memory of `learn_graph` beyond Z and the (n, n) result: rows are processed in chunks
#: small enough that the temporaries (about 3 float arrays of n x chunk) stay under this many bytes.
WORK_BYTES = 256 * 2**20

#: Raw columns whose typical magnitudes (root mean square) differ by more than this factor may be in
#: different units; ratings on one 1..5 scale never do.
UNIT_RATIO = 5.0


def local_graph(scores, eps: float = 0.0) -> np.ndarray:
    """Local performance graph of one demonstration's scores (n,) (Alg. 1): (n, n), with
    ``G[i, j] = scores[i] - scores[j]`` where that is > 0 and >= eps, 0 elsewhere.

    Raises ValueError if scores is not 1-D, empty, non-numeric or not finite, or eps is invalid.
    """
    arr, _ = as_score_matrix(np.atleast_2d(as_vector(scores)))
    return _local_graphs(arr, check_eps(eps))[0]


def _local_graphs(Z: np.ndarray, eps: float) -> np.ndarray:
    """Alg. 1 for every row of Z at once: (m, n, n). Sorting is implicit: only positive
    differences above the threshold become edges, which is what lines 6-14 keep."""
    diff = Z[:, :, None] - Z[:, None, :]
    return np.where((diff > 0) & (diff >= eps - TOL), diff, 0.0)


def _mean_graph(Z: np.ndarray, eps: float, specs: Sequence[str] | None = None) -> np.ndarray:
    """Edge-wise mean of the local graphs (Alg. 2, lines 2-3), one spec against all later ones.

    For spec i and every j > i, D = z_j - z_i over the rows gives G[j, i] (its positive part, where
    D >= eps) and G[i, j] (its negative part, where -D >= eps), so each difference is computed
    once. Z is transposed so that those differences are contiguous; rows go in chunks sized so
    that the temporaries stay under `WORK_BYTES` whatever n is.
    """
    m, n = Z.shape
    threshold = eps - TOL
    chunk = max(1, WORK_BYTES // (3 * 8 * n))
    total = np.zeros((n, n))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, by name
        for start in range(0, m, chunk):
            Zt = np.ascontiguousarray(Z[start:start + chunk].T)  # (n, rows)
            for i in range(n - 1):
                D = Zt[i + 1:] - Zt[i]
                if threshold > 0:  # differences below eps are no edge either way (Alg. 1, line 8)
                    D = np.where(np.abs(D) >= threshold, D, 0.0)
                total[i + 1:, i] += np.maximum(D, 0.0).sum(axis=1)
                total[i, i + 1:] -= np.minimum(D, 0.0).sum(axis=1)
    if not np.isfinite(total).all():
        _raise_overflow(Z, total, specs or [f"phi{k + 1}" for k in range(n)])
    return total / m


def _raise_overflow(Z: np.ndarray, total: np.ndarray, specs: Sequence[str]):
    """Name the first pair of specs whose differences overflow float64, and where."""
    i, j = sorted(np.argwhere(~np.isfinite(total))[0])
    with np.errstate(over="ignore", invalid="ignore"):
        rows = np.flatnonzero(~np.isfinite(Z[:, j] - Z[:, i]))
    where = f"demonstration {rows[0] + 1} (row index {rows[0]})" if rows.size else "the sum over the demonstrations"
    raise ValueError(f"scores too large: the difference of {specs[i]!r} and {specs[j]!r} overflows float64 "
                     f"in {where}; rescale the scores (e.g. divide by their largest magnitude)")


def reduce_graph(mean_graph: np.ndarray, eps: float = 0.0) -> np.ndarray:
    """Reduce the mean graph G' to a weighted DAG (Alg. 2, lines 4-8).

    ``G[i, j] = max(0, G'[i, j] - G'[j, i])``, set to 0 when below eps, and (at eps = 0) when within
    TOL of 0: a tie on paper (equal means) is no edge, whatever the float rounding of the two sums.
    Works on a stack of mean graphs (..., n, n) too, e.g. one per bootstrap resample.
    """
    net = np.maximum(0.0, mean_graph - np.swapaxes(mean_graph, -1, -2))
    net[(net < check_eps(eps) - TOL) | (net <= TOL)] = 0.0
    return net


def dag_weights(adjacency) -> np.ndarray:
    """Node weights (n,) int of a DAG (eq. 2), ``w(phi) = |Phi| - |ancestors(phi)|``, where
    ``adjacency[i, j] > 0`` is an edge i -> j. Roots get n; a node below all others gets 1 (Lemma:
    every weight is in [1, n]). Raises ValueError if adjacency is not square or not acyclic.
    """
    A = np.asarray(adjacency, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"adjacency must be a square (n, n) matrix, got shape {A.shape}")
    n = A.shape[0]
    graph = nx.from_numpy_array(A > 0, create_using=nx.DiGraph)
    if not nx.is_directed_acyclic_graph(graph):
        raise ValueError(f"adjacency has a cycle: {nx.find_cycle(graph)}")
    return np.array([n - len(nx.ancestors(graph, v)) for v in range(n)], dtype=int)


def rank_levels(values, tol: float = 0.0) -> np.ndarray:
    """Eq. 2 weights of Alg. 1's local graph, vectorised over leading axes of ``values``.

    ``rank_levels(v, tol)`` equals ``dag_weights(local_graph(v, tol))`` for a 1-D ``v``:
    ``n - #{t : v_t - v_s >= tol (within TOL), v_t > v_s}``. The best spec gets n; ties share.
    Used to turn stated priorities or regression coefficients into levels.
    """
    v = np.asarray(values, dtype=float)
    d = v[..., :, None] - v[..., None, :]   # d[..., t, s] = v_t - v_s
    better = (d > 0) & (d >= tol - TOL)
    return v.shape[-1] - better.sum(axis=-2)


@dataclass(frozen=True, eq=False)
class PerformanceGraph:
    """A performance graph over named specifications (learned, or given by a user).

    Attributes
    ----------
    specs : tuple of str
        Specification names, in column order.
    eps : float
        Threshold used by Alg. 1 and Alg. 2.
    mean_graph : ndarray (n, n), read-only
        G', the edge-wise mean of the local graphs (a user's graph is its own mean graph).
    adjacency : ndarray (n, n), read-only
        The reduced DAG; ``adjacency[i, j] > 0`` is an edge i -> j.
    score_range : (min, max) of the scores the graph was learned on, or None (a user's graph). It
        lets `scores` refuse raw scores for a graph learned on normalised ones.

    Two graphs are equal when specs, eps and both matrices are equal.
    """

    specs: tuple[str, ...]
    eps: float
    mean_graph: np.ndarray
    adjacency: np.ndarray
    score_range: tuple[float, float] | None = None

    def __post_init__(self):
        for name in ("mean_graph", "adjacency"):
            arr = np.array(getattr(self, name), dtype=float)  # a private copy, then frozen
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "specs", tuple(self.specs))

    def __eq__(self, other) -> bool:
        if not isinstance(other, PerformanceGraph):
            return NotImplemented
        return (self.specs == other.specs and self.eps == other.eps
                and np.array_equal(self.mean_graph, other.mean_graph)
                and np.array_equal(self.adjacency, other.adjacency))

    __hash__ = None  # mutable-looking arrays inside: equal graphs need not hash alike

    @classmethod
    def from_edges(cls, specs: Sequence[str], edges, eps: float = 0.0) -> PerformanceGraph:
        """A user-defined graph from ``(u, v)`` or ``(u, v, weight)`` edges over ``specs``.

        Unweighted edges get weight 1. The graph is its own mean graph, so
        ``reduce_graph(g.mean_graph, eps) == g.adjacency`` holds as for a learned graph.

        Raises
        ------
        ValueError
            An edge names an unknown spec, is a self-loop or is repeated, a weight is not
            positive or is below eps (Alg. 2 would drop it, so the graph could not be saved and
            loaded back), or the edges form a cycle.
        """
        eps = check_eps(eps)
        names = check_specs(specs, len(specs))
        index = {s: i for i, s in enumerate(names)}
        A = np.zeros((len(names), len(names)))
        for edge in edges:
            u, v, *w = edge
            if u not in index or v not in index:
                raise ValueError(f"edge ({u}, {v}) names a spec not in {list(names)}")
            if u == v or A[index[u], index[v]]:
                raise ValueError(f"edge ({u}, {v}) is a self-loop or given twice")
            weight = float(w[0]) if w else 1.0
            if not (np.isfinite(weight) and weight > TOL):
                raise ValueError(f"edge ({u}, {v}) needs a positive weight, got {weight}")
            if weight < eps - TOL:
                raise ValueError(f"edge ({u}, {v}) has weight {weight}, below eps = {eps}: a graph keeps only "
                                 f"edges of weight >= eps (Alg. 2); give it a weight >= {eps}, or a smaller eps")
            A[index[u], index[v]] = weight
        dag_weights(A)  # raises on a cycle
        return cls(names, eps, A, A)

    def edge_set(self) -> set[tuple[str, str]]:
        """The edges as a set of ``(u, v)`` spec-name pairs."""
        return {(u, v) for u, v, _ in self.edges()}

    @property
    def weights(self) -> np.ndarray:
        """Eq. 2 weights of `adjacency`, shape (n,)."""
        return dag_weights(self.adjacency)

    def edges(self) -> list[tuple[str, str, float]]:
        """Edges as ``(u, v, weight)`` by spec name, in row-major order."""
        return [(self.specs[i], self.specs[j], float(self.adjacency[i, j]))
                for i, j in zip(*np.nonzero(self.adjacency > 0))]

    def to_networkx(self) -> nx.DiGraph:
        """The DAG as a networkx DiGraph with node attribute ``weight`` (eq. 2) and edge ``weight``."""
        graph = nx.DiGraph()
        for name, w in zip(self.specs, self.weights):
            graph.add_node(name, weight=int(w))
        graph.add_weighted_edges_from(self.edges())
        return graph

    def scores(self, Z, check_range: bool = True):
        """Demonstration scores ``r = Z w`` (Sec. 3.1): an ndarray (m,), or for a DataFrame a Series
        named "score" indexed by its rows (the demonstrations' ids), its columns matched to the specs
        by name in any order. Refuses NaN/inf, columns that are not the specs and, with ``check_range``,
        scores outside [-1, 1] for a graph learned on scores inside it (raw scores for normalised ones).
        """
        columns = getattr(Z, "columns", None)
        if columns is not None:
            names = [str(c) for c in columns]
            if sorted(names) != sorted(self.specs):
                missing, extra = sorted(set(self.specs) - set(names)), sorted(set(names) - set(self.specs))
                raise ValueError(f"Z's columns are not the graph's specs: missing {missing}, unknown {extra}")
            Z = Z[[columns[names.index(s)] for s in self.specs]]
        arr, _ = as_score_matrix(Z)
        if arr.shape[1] != len(self.specs):
            raise ValueError(f"Z has {arr.shape[1]} columns but the graph has {len(self.specs)} specs")
        if check_range and self.score_range and max(map(abs, self.score_range)) <= 1 < np.abs(arr).max():
            raise ValueError(f"the graph was learned on scores in [-1, 1] (normalised) but Z reaches |z| = "
                             f"{np.abs(arr).max():.3g}: normalise Z as the graph's scores were (e.g. stl.normalize), "
                             "or pass check_range=False")
        return arr @ self.weights if columns is None else (Z.astype(float) @ self.weights).rename("score")

    def priorities(self) -> dict[str, int]:
        """Priority level of each spec, 1..k with ties: the highest weight gets level k.

        Specs with equal eq. 2 weight share a level; levels are dense (no gaps).
        """
        levels = {w: k + 1 for k, w in enumerate(sorted(set(self.weights.tolist())))}
        return {s: levels[int(w)] for s, w in zip(self.specs, self.weights)}

    def ordering(self) -> list[list[str]]:
        """Specs grouped by priority, most important group first."""
        prio = self.priorities()
        return [[s for s in self.specs if prio[s] == k] for k in sorted(set(prio.values()), reverse=True)]

    def to_dict(self) -> dict:
        """JSON-ready representation; `from_dict` inverts it exactly."""
        return {"specs": list(self.specs), "eps": self.eps,
                "mean_graph": self.mean_graph.tolist(), "adjacency": self.adjacency.tolist(),
                "score_range": None if self.score_range is None else list(self.score_range),
                "weights": self.weights.tolist(),
                "edges": [{"from": u, "to": v, "weight": w} for u, v, w in self.edges()]}

    @classmethod
    def from_dict(cls, d: dict) -> PerformanceGraph:
        """Rebuild a graph written by `to_dict`, refusing anything `to_dict` could not have written.

        Raises
        ------
        ValueError
            A key is missing; ``specs`` is not a list of distinct strings; a matrix is not (n, n),
            holds a non-number, NaN, inf or a negative cell; ``adjacency`` is not
            ``reduce_graph(mean_graph, eps)`` (tolerance 1e-9) or has a cycle; ``score_range``
            (optional) is not two finite numbers, min <= max.
        """
        if not isinstance(d, dict):
            raise ValueError(f"a graph dict is needed, got {type(d).__name__}")
        missing = [k for k in ("specs", "eps", "mean_graph", "adjacency") if k not in d]
        if missing:
            raise ValueError(f"graph dict is missing the key(s) {missing}")
        specs = d["specs"]
        if not isinstance(specs, list | tuple) or not all(isinstance(x, str) for x in specs):
            raise ValueError(f"'specs' must be a list of names (strings), got {specs!r}")
        eps = check_eps(d["eps"])
        matrices = {}
        for key in ("mean_graph", "adjacency"):
            try:
                M = np.asarray(d[key], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{key!r} must be an (n, n) matrix of numbers") from None
            if M.shape != (len(specs), len(specs)):
                raise ValueError(f"{key!r} has shape {M.shape}, expected ({len(specs)}, {len(specs)}) for the specs")
            if not np.isfinite(M).all() or (M < 0).any():
                raise ValueError(f"{key!r} must hold finite, non-negative weights")
            matrices[key] = M
        specs = check_specs(specs, len(specs))
        if not np.allclose(reduce_graph(matrices["mean_graph"], eps), matrices["adjacency"], rtol=0, atol=TOL):
            raise ValueError("'adjacency' is not the reduction of 'mean_graph' at eps (Alg. 2): "
                             "the file was edited or is not a PeGLearn graph")
        dag_weights(matrices["adjacency"])  # validates acyclicity
        bounds = d.get("score_range")
        if bounds is not None and not (isinstance(bounds, list | tuple) and len(bounds) == 2
                                       and all(isinstance(b, int | float) and np.isfinite(b) for b in bounds)
                                       and bounds[0] <= bounds[1]):
            raise ValueError(f"'score_range' must be [min, max], two finite numbers, got {bounds!r}")
        return cls(specs, eps, matrices["mean_graph"], matrices["adjacency"],
                   None if bounds is None else (float(bounds[0]), float(bounds[1])))


def learn_graph(Z, eps: float = 0.0, specs: Sequence[str] | None = None,
                check_scales: bool = True) -> PerformanceGraph:
    """Learn the performance graph of an (m, n) score matrix (Alg. 1 for every row, then Alg. 2).

    Z is array-like or a DataFrame whose columns name the specs; ``specs`` overrides them (default
    "phi1".."phin"). eps is the threshold of Alg. 1 and Alg. 2, in Z's units (tolerance `TOL`).
    With ``check_scales``, a `UserWarning` says when the columns' units decide the graph
    (`scale_warning`). Raises ValueError on Z not 2-D, empty, non-numeric or NaN/inf, eps < 0 or not
    finite, specs of the wrong length or duplicated.
    """
    eps = check_eps(eps)
    arr, names = as_score_matrix(Z, specs)
    mean = _mean_graph(arr, eps, names)
    graph = PerformanceGraph(names, eps, mean, reduce_graph(mean, eps), (float(arr.min()), float(arr.max())))
    message = _scale_warning(arr, eps, names, graph.weights) if check_scales else None
    if message:
        warnings.warn(message, UserWarning, stacklevel=2)
    return graph


def scale_warning(Z, eps: float = 0.0, specs: Sequence[str] | None = None) -> str | None:
    """Why the units of Z's columns may decide its graph, or None.

    Raw scores (not all in [-1, 1], where normalised ones lie) are warned about when two columns'
    typical magnitudes (root mean square) differ by more than `UNIT_RATIO` and rescaling every column
    to one common magnitude changes the eq. 2 weights, so that a change of unit (m to cm) could reorder
    the specs. A ratio of spreads would miss columns in different units that spread alike.
    """
    eps = check_eps(eps)
    arr, names = as_score_matrix(Z, specs)
    return _scale_warning(arr, eps, names, learn_graph(arr, eps, names, check_scales=False).weights)


def _scale_warning(arr: np.ndarray, eps: float, names: tuple[str, ...], weights: np.ndarray) -> str | None:
    rms = np.hypot.reduce(arr / np.sqrt(len(arr)), axis=0)  # root mean square; hypot cannot overflow
    live = rms > 0  # an all-zero column has no unit to compare
    if np.abs(arr).max() <= 1 or live.sum() < 2 or rms[live].max() <= UNIT_RATIO * rms[live].min():
        return None
    common = np.exp(np.log(rms[live]).mean())
    rescaled = learn_graph(arr * (common / np.where(live, rms, 1.0)), eps, names, check_scales=False)
    if np.array_equal(rescaled.weights, weights):
        return None
    wide, narrow = int(rms.argmax()), int(np.where(live, rms, np.inf).argmin())
    return (f"columns {names[wide]!r} (typical magnitude {rms[wide]:.3g}) and {names[narrow]!r} "
            f"({rms[narrow]:.3g}) differ {rms[wide] / rms[narrow]:.0f}x in magnitude, and putting every column "
            "on one magnitude changes the graph: the units, not the demonstrations, decide it. Put the "
            "scores on one scale first, e.g. stl.normalize(Z, 'std') or a tanh scale per column "
            "(stl.normalize(Z, 'tanh', scale=...)); pass check_scales=False if the scales are meant")

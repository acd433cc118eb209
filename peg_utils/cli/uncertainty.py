"""What the bootstrap says beyond the final graph's edges: each pair's directions and net difference
over the resamples, how often the top group recurs, and each demonstration's rank interval."""

from __future__ import annotations

import numpy as np

from ..analysis import _weighted_mean_graphs
from ..peglearn import WORK_BYTES, reduce_graph

#: An edge absent from the final graph is reported ("also seen") when this fraction of resamples has it.
ALSO_SEEN = 0.2
#: The central interval reported for net differences and ranks.
LEVEL = 0.95


def net_differences(Z: np.ndarray, boot, clusters=None) -> np.ndarray:
    """(B, n, n): ``G'[i, j] - G'[j, i]`` of each resample's mean graph (Alg. 2, lines 2-4, before eps).

    `analysis.bootstrap_edges` keeps only which edges each resample has; its resamples are documented
    (resample b is the b-th ``rng.integers(0, k, size=k)`` of ``default_rng(seed)``), so they are
    drawn again here, in the same blocks of working memory, and checked against ``boot.present``.
    """
    if boot.seed is None:
        raise ValueError("the net differences need the bootstrap's integer seed to redraw its resamples")
    m, n = Z.shape
    inverse = np.arange(m) if clusters is None else np.unique(np.asarray(clusters), return_inverse=True)[1]
    k = int(inverse.max()) + 1
    rng = np.random.default_rng(boot.seed)
    total = boot.present.shape[0]
    block = int(max(1, min(total, WORK_BYTES // (8 * (3 * n * n + 2 * m)))))
    net = np.empty((total, n, n))
    for start in range(0, total, block):
        size = min(block, total - start)
        draws = np.stack([rng.integers(0, k, size=k) for _ in range(size)])
        counts = np.zeros((size, k))
        np.add.at(counts, (np.arange(size)[:, None], draws), 1.0)
        mean = _weighted_mean_graphs(Z, boot.graph.eps, counts[:, inverse])
        if not np.array_equal(reduce_graph(mean, boot.graph.eps) > 0, boot.present[start:start + size]):
            raise RuntimeError("the redrawn resamples differ from bootstrap_edges' (its resampling changed?)")
        net[start:start + size] = mean - np.swapaxes(mean, 1, 2)
    return net


def resample_weights(present: np.ndarray) -> np.ndarray:
    """(B, n): eq. 2 weights ``n - |ancestors|`` of each resample's graph (``present``: (B, n, n) edges),
    by a transitive closure of the whole stack at once."""
    n = present.shape[-1]
    reach = present.astype(bool)
    while True:
        longer = reach | (np.matmul(reach.astype(float), reach.astype(float)) > 0)
        if np.array_equal(longer, reach):
            return n - reach.sum(axis=-2)
        reach = longer


def competition_ranks(scores, tol: float = 1e-9) -> np.ndarray:
    """Ranks along axis 0, best (highest) first, in competition ranking: a score within ``tol`` of the one
    before it shares its rank, and the next rank skips (1, 2, 2, 4). Vectorised over further axes."""
    S = np.asarray(scores, dtype=float)
    order = np.argsort(-S, axis=0, kind="stable")
    s = np.take_along_axis(S, order, axis=0)
    place = np.arange(1, len(S) + 1).reshape(-1, *[1] * (S.ndim - 1))
    new = np.ones(s.shape, dtype=bool)
    new[1:] = s[1:] < s[:-1] - tol
    ranked = np.maximum.accumulate(np.where(new, place, 0), axis=0)
    out = np.empty_like(ranked)
    np.put_along_axis(out, order, ranked, axis=0)
    return out


def demo_scores(Z: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """r = Z w / sum(w) (the weighted mean score) for one weight vector (n,) -> (m,), or a stack (B, n) -> (m, B)."""
    W = np.atleast_2d(weights).astype(float)
    r = Z @ W.T / W.sum(axis=1)
    return r[:, 0] if np.ndim(weights) == 1 else r


def rank_intervals(Z: np.ndarray, present: np.ndarray) -> np.ndarray:
    """(m, 2): the central `LEVEL` interval of each demonstration's rank among these demonstrations under
    each resample's graph (its eq. 2 weights); the scores themselves are held fixed."""
    ranks = competition_ranks(demo_scores(Z, resample_weights(present)))
    tail = (1 - LEVEL) / 2
    return np.stack([np.quantile(ranks, tail, axis=1, method="inverted_cdf"),
                     np.quantile(ranks, 1 - tail, axis=1, method="inverted_cdf")], axis=1).astype(int)


def pair_report(boot, net: np.ndarray) -> list[dict]:
    """One entry per pair of specs: how often the resamples have a -> b, b -> a and neither, and the net
    difference G'[a, b] - G'[b, a] (mean and central `LEVEL` interval over resamples). a -> b is the
    final graph's edge when there is one, else the more frequent direction."""
    specs, freq, adjacency = boot.graph.specs, boot.frequency, boot.graph.adjacency
    tail = (1 - LEVEL) / 2
    i, j = np.triu_indices(len(specs), 1)
    flip = (adjacency[j, i] > 0) | ((adjacency[i, j] == 0) & (freq[j, i] > freq[i, j]))
    a, b = np.where(flip, j, i), np.where(flip, i, j)
    d = net[:, a, b]
    low, high = np.quantile(d, [tail, 1 - tail], axis=0)
    return [{"from": specs[x], "to": specs[y], "in_graph": bool(adjacency[x, y] > 0),
             "frequency": float(freq[x, y]), "reverse_frequency": float(freq[y, x]),
             "neither": float(1 - freq[x, y] - freq[y, x]), "net_mean": float(mean),
             "net_interval": [float(lo), float(hi)], "reading": reading(lo, hi, boot.graph.eps)}
            for x, y, mean, lo, hi in zip(a, b, d.mean(axis=0), low, high)]


def reading(low: float, high: float, eps: float) -> str:
    """What a net difference's interval [low, high] says about a pair: its order, then its edge."""
    if low <= 0 <= high:
        return "near-tie: the order itself is uncertain"
    if low < eps <= high:
        return "tie at the eps border: the order is clear, whether the difference reaches eps is not"
    return "clear"


def top_group_frequency(boot) -> float:
    """Fraction of resamples whose top group (the specs no other beats: the roots) is the final graph's."""
    roots = ~boot.present.any(axis=1)  # (B, n): no incoming edge
    return float((roots == ~(boot.graph.adjacency > 0).any(axis=0)).all(axis=1).mean())

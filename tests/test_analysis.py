"""Analyses of learned graphs: the bootstrap of edges (against a literal loop over resamples),
edge-by-edge comparison with a reference, and equal orderings."""

import networkx as nx
import numpy as np
import pandas as pd
import pytest

from peg_utils.analysis import bootstrap_edges, compare_edges, same_ordering
from peg_utils.peglearn import PerformanceGraph, learn_graph


def likert(m, seed, n=6):
    return pd.DataFrame(np.random.default_rng(seed).integers(1, 6, size=(m, n)), columns=[f"c{k}" for k in range(n)])


@pytest.mark.parametrize("eps", [0.0, 0.1, 0.5, 1.5])
def test_bootstrap_equals_learn_graph_on_each_resample(eps):
    Z = likert(12, 3)
    boot = bootstrap_edges(Z, eps, n_resamples=25, seed=7).present
    picks = np.random.default_rng(7).integers(0, 12, size=(25, 12))
    for b in range(25):
        np.testing.assert_array_equal(boot[b], learn_graph(Z.iloc[picks[b]], eps).adjacency > 0)
    np.testing.assert_array_equal(boot, bootstrap_edges(Z, eps, n_resamples=25, seed=7).present)


def test_cluster_bootstrap_resamples_whole_surgeons():
    Z = likert(9, 4)
    surgeons = np.array(list("BBBCCDDDD"))
    boot = bootstrap_edges(Z, 0.0, n_resamples=20, seed=1, clusters=surgeons).present
    picks = np.random.default_rng(1).integers(0, 3, size=(20, 3))
    labels = np.unique(surgeons)
    for b in range(20):
        rows = np.concatenate([np.flatnonzero(surgeons == labels[k]) for k in picks[b]])
        np.testing.assert_array_equal(boot[b], learn_graph(Z.iloc[rows], 0.0).adjacency > 0)
    with pytest.raises(ValueError, match="one label per row"):
        bootstrap_edges(Z, clusters=surgeons[:5])
    with pytest.raises(ValueError, match="n_resamples must be a positive integer"):
        bootstrap_edges(Z, n_resamples=0)


def test_bootstrap_frequencies_and_the_exact_graph():
    Z = likert(15, 5)
    boot = bootstrap_edges(Z, 0.0, n_resamples=300, seed=2)
    g = learn_graph(Z)
    assert boot.graph == g and boot.present.shape == (300, 6, 6)
    np.testing.assert_allclose(boot.frequency, boot.present.mean(axis=0))
    for u, v, f in boot.edge_frequencies():
        i, j = g.specs.index(u), g.specs.index(v)
        assert f == boot.present[:, i, j].mean() and 0 < f <= 1
    assert boot.same_graph == np.mean([(b == (g.adjacency > 0)).all() for b in boot.present])
    assert bootstrap_edges(Z, 0.0, 300, seed=2).present.tobytes() == boot.present.tobytes()  # seeded


@pytest.mark.parametrize("eps", [0.0, 0.2])
def test_bootstrap_in_small_blocks_equals_learn_graph_on_each_unequal_cluster_resample(eps, monkeypatch):
    """With a tiny working-memory budget (blocks of one or two resamples, chunks of a few rows) the
    bootstrap is still learn_graph on each resample, and a resample's mean divides by its own size
    (clusters of 1 to 4 rows, so a resample's size is not m)."""
    from peg_utils import analysis

    Z = likert(13, 8) / 5.0
    raters = np.array(list("AAAABCCDDDEEF"))
    expected = bootstrap_edges(Z, eps, n_resamples=30, seed=4, clusters=raters).present
    monkeypatch.setattr(analysis, "WORK_BYTES", 3000)
    boot = bootstrap_edges(Z, eps, n_resamples=30, seed=4, clusters=raters, progress=False).present
    np.testing.assert_array_equal(boot, expected)
    picks = np.random.default_rng(4).integers(0, 6, size=(30, 6))
    labels = np.unique(raters)
    for b in range(30):
        rows = np.concatenate([np.flatnonzero(raters == labels[k]) for k in picks[b]])
        np.testing.assert_array_equal(boot[b], learn_graph(Z.iloc[rows], eps).adjacency > 0)


def test_bootstrap_memory_stays_near_its_budget(monkeypatch):
    """1000 x 60 with 200 resamples: all resamples' mean graphs and counts at once take about 19 MB; with
    a 2 MB budget the bootstrap's peak stays under 10 MB, and without one (the control) it does not."""
    import tracemalloc

    from peg_utils import analysis

    Z = np.random.default_rng(0).normal(size=(1000, 60))

    def bootstrap_and_peak(budget):
        monkeypatch.setattr(analysis, "WORK_BYTES", budget)
        tracemalloc.start()
        try:
            boot = bootstrap_edges(Z, 0.05, n_resamples=200, seed=0, progress=False)
            return boot, tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    boot, peak = bootstrap_and_peak(2 * 2**20)
    unbounded, unbounded_peak = bootstrap_and_peak(2**30)
    assert boot.present.shape == (200, 60, 60) and np.array_equal(boot.present, unbounded.present)
    assert peak < 10 * 2**20, f"peak {peak / 2**20:.0f} MB"
    assert unbounded_peak > 10 * 2**20, "the bound cannot fail at this size"


def test_edge_frequencies_are_computed_once():
    boot = bootstrap_edges(likert(20, 1), 0.0, n_resamples=50, seed=0)
    assert boot.frequency is boot.frequency  # cached: edge_frequencies no longer averages once per edge
    assert [f for *_, f in boot.edge_frequencies()] == [boot.frequency[boot.graph.specs.index(u),
                                                                      boot.graph.specs.index(v)]
                                                       for u, v, _ in boot.graph.edges()]


def test_compare_edges_counts_every_pair_once():
    ref = [("Q", "TR"), ("TR", "TM"), ("SNH", "TM"), ("Q", "FO")]
    got = [("Q", "TR"), ("TM", "TR"), ("P", "TM")]
    d = compare_edges(got, ref)
    assert (d["matched"], d["reversed"], d["missing"], d["extra"]) == (1, 1, 2, 1)
    assert d["reversed_list"] == [("TR", "TM")] and d["extra_list"] == [("P", "TM")]
    assert d["matched"] + d["reversed"] + d["missing"] == d["reference_edges"]
    assert d["matched"] + d["reversed"] + d["extra"] == d["learned_edges"]


def test_compare_edges_accepts_graphs_digraphs_and_weighted_triples():
    g = PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b", 0.5), ("b", "c")])
    ref = nx.DiGraph([("a", "b"), ("c", "b"), ("a", "c")])
    for learned in (g, g.edges(), nx.DiGraph(g.edge_set())):
        d = compare_edges(learned, ref)
        assert d["matched_list"] == [("a", "b")] and d["reversed_list"] == [("c", "b")]
        assert d["missing_list"] == [("a", "c")] and d["extra_list"] == []


def test_same_ordering_ignores_transitive_edges_only():
    chain = PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b"), ("b", "c")])
    closed = PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b"), ("b", "c"), ("a", "c")])
    other = PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b"), ("a", "c")])
    assert same_ordering(chain, closed) and not same_ordering(chain, other)
    with pytest.raises(ValueError, match="different specs"):
        same_ordering(chain, PerformanceGraph.from_edges(["a", "b", "d"], []))



"""PeGLearn core: the paper's worked examples, properties (Lemma, Theorem 1, acyclicity), bad input."""

import json
import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from peg_utils.bench import literal_learn_graph, literal_local_graph
from peg_utils.peglearn import PerformanceGraph, dag_weights, learn_graph, local_graph, reduce_graph, scale_warning
from peg_utils.stl import normalize


def edge_set(A, specs=None):
    names = specs or [f"phi{i + 1}" for i in range(len(A))]
    return {(names[i], names[j]) for i, j in zip(*np.nonzero(np.asarray(A) > 0))}


# --- the paper's worked examples ---

def test_local_graph_example_figure():
    """Fig. "Example local graph": rho_1 >= ... >= rho_4 with edges 1->2, 1->3, 2->3, 2->4, 3->4.

    The figure leaves out 1->4 (it is commented out in the paper's source), but Alg. 1 cannot:
    delta_14 = delta_12 + delta_24 >= delta_24 >= eps, so drawing 2->4 forces 1->4.
    """
    rho = [4.0, 3.0, 1.5, 0.5]
    G = local_graph(rho, eps=0.5)
    assert edge_set(G) == {("phi1", "phi2"), ("phi1", "phi3"), ("phi2", "phi3"), ("phi2", "phi4"),
                           ("phi3", "phi4"), ("phi1", "phi4")}
    assert G[0, 1] == 1.0 and G[1, 3] == 2.5 and G[0, 3] == 3.5
    assert dag_weights(G).tolist() == [4, 3, 2, 1]


def test_local_graph_threshold_filters_close_scores():
    """Sec. 3.2: 1.0 vs 0.99 performed alike, so no edge at eps = 0.1; a tie never makes an edge."""
    G = local_graph([1.0, 0.99, 0.5, 0.5], eps=0.1)
    assert edge_set(G) == {("phi1", "phi3"), ("phi1", "phi4"), ("phi2", "phi3"), ("phi2", "phi4")}


# Demo 1 of Fig. "Example global graph": 1->2, 1->3, 1->4, 2->4 (2-3 and 3-4 within eps);
# demo 2: 2->1, 2->3, 2->4, 4->3 (1-3 and 1-4 within eps). eps = 0.1; note 0.5 - 0.4 is
# 0.0999... in floating point, so the 2->4 edge of demo 1 exists only thanks to the 1e-9 tolerance.
FIG_GLOBAL_Z = np.array([[1.0, 0.5, 0.45, 0.4],
                         [0.5, 0.9, 0.42, 0.55]])


def test_global_graph_example_local_graphs():
    assert edge_set(local_graph(FIG_GLOBAL_Z[0], 0.1)) == {
        ("phi1", "phi2"), ("phi1", "phi3"), ("phi1", "phi4"), ("phi2", "phi4")}
    assert edge_set(local_graph(FIG_GLOBAL_Z[1], 0.1)) == {
        ("phi2", "phi1"), ("phi2", "phi3"), ("phi2", "phi4"), ("phi4", "phi3")}


def test_global_graph_example_interim_and_final():
    """The interim graph is the figure's (with the 1 <-> 2 pair); the pair collapses in Alg. 2.

    The figure's final DAG also keeps 4->3, which no choice of numbers can give with one eps:
    demo 2 needs rho_4 - rho_3 < 2 eps (1-3 and 1-4 are within eps), so its mean over the two
    demos is < eps and line 8 removes it. We therefore check the other four edges exactly.
    """
    g = learn_graph(FIG_GLOBAL_Z, eps=0.1)
    assert edge_set(g.mean_graph) == {("phi1", "phi2"), ("phi1", "phi3"), ("phi1", "phi4"), ("phi2", "phi1"),
                                      ("phi2", "phi3"), ("phi2", "phi4"), ("phi4", "phi3")}
    np.testing.assert_allclose(g.mean_graph[0, 1], 0.25)   # w'_12 = (0.5 + 0) / 2
    np.testing.assert_allclose(g.mean_graph[1, 0], 0.20)   # w'_21 = (0 + 0.4) / 2
    assert edge_set(g.adjacency) == {("phi1", "phi3"), ("phi1", "phi4"), ("phi2", "phi3"), ("phi2", "phi4")}
    np.testing.assert_allclose(g.adjacency[1, 3], (0.1 + 0.35) / 2)
    assert g.weights.tolist() == [4, 4, 2, 2]
    assert g.priorities() == {"phi1": 2, "phi2": 2, "phi3": 1, "phi4": 1}


def test_equal_to_eps_on_paper_is_kept():
    """Likert means 2.8 and 2.7 differ by 0.1 on paper but by 0.0999... in floats."""
    Z = np.array([[2.8, 2.7]])
    assert learn_graph(Z, eps=0.1).edges() == [("phi1", "phi2", pytest.approx(0.1))]


# --- the PerformanceGraph object ---

def test_dataframe_columns_become_specs_and_roundtrip():
    Z = pd.DataFrame([[3, 1, 3], [2, 0, 2]], columns=["goal", "speed", "safe"])
    g = learn_graph(Z, eps=0.5)
    assert g.specs == ("goal", "speed", "safe")
    assert {(u, v) for u, v, _ in g.edges()} == {("goal", "speed"), ("safe", "speed")}
    assert g.ordering() == [["goal", "safe"], ["speed"]]
    np.testing.assert_array_equal(g.scores(Z), Z.to_numpy() @ g.weights)
    back = PerformanceGraph.from_dict(g.to_dict())
    assert back.specs == g.specs and back.eps == g.eps
    np.testing.assert_array_equal(back.adjacency, g.adjacency)
    assert nx.utils.graphs_equal(back.to_networkx(), g.to_networkx())
    assert g.to_networkx().nodes["speed"]["weight"] == 1


def test_specs_argument_overrides_and_defaults():
    assert learn_graph([[1, 0]]).specs == ("phi1", "phi2")
    assert learn_graph([[1, 0]], specs=["a", "b"]).specs == ("a", "b")


def test_dag_weights_chain_and_isolated():
    A = np.zeros((4, 4))
    A[0, 1] = A[1, 2] = 1
    assert dag_weights(A).tolist() == [4, 3, 2, 4]


# --- bad input (docs/design.md, section 3) ---

@pytest.mark.parametrize("Z, eps, specs, match", [
    ([1.0, 2.0], 0.0, None, "2-D"),
    (np.zeros((0, 3)), 0.0, None, "empty"),
    ([[1.0, np.nan]], 0.0, None, "NaN"),
    ([[1.0, np.inf]], 0.0, None, "NaN or inf"),
    ([["a", "b"]], 0.0, None, "numeric"),
    ([[1.0, 2.0]], -0.1, None, "eps"),
    ([[1.0, 2.0]], float("nan"), None, "eps"),
    ([[1.0, 2.0]], "big", None, "eps"),
    ([[1.0, 2.0]], 0.0, ["a"], "2 columns"),
    ([[1.0, 2.0]], 0.0, ["a", "a"], "duplicated"),
])
def test_bad_input_raises(Z, eps, specs, match):
    with pytest.raises(ValueError, match=match):
        learn_graph(Z, eps, specs)


def test_local_graph_bad_input():
    with pytest.raises(ValueError, match="1-D"):
        local_graph([[1, 2]])
    with pytest.raises(ValueError, match="NaN"):
        local_graph([1, np.nan])


def test_dag_weights_rejects_cycles_and_non_square():
    with pytest.raises(ValueError, match="cycle"):
        dag_weights([[0, 1], [1, 0]])
    with pytest.raises(ValueError, match="square"):
        dag_weights([[0, 1, 0]])


def test_scores_checks_columns():
    with pytest.raises(ValueError, match="3 columns"):
        learn_graph([[1, 0]]).scores([[1, 2, 3]])


# --- properties ---

grid_values = st.integers(-40, 40).map(lambda k: k / 8)  # exact in binary: sums are exact
score_matrices = st.integers(1, 12).flatmap(lambda m: st.integers(2, 7).flatmap(
    lambda n: arrays(float, (m, n), elements=grid_values)))
eps_values = st.sampled_from([0.0, 0.125, 0.25, 0.5, 1.0, 2.0])


@settings(max_examples=150, deadline=None)
@given(score_matrices, eps_values)
def test_equals_literal_transcription(Z, eps):
    g = learn_graph(Z, eps, check_scales=False)  # arbitrary columns: their units are the point
    Gp, G = literal_learn_graph(Z, eps)
    np.testing.assert_allclose(g.mean_graph, Gp, atol=1e-12)
    np.testing.assert_allclose(g.adjacency, G, atol=1e-12)
    for row in Z:
        np.testing.assert_allclose(local_graph(row, eps), literal_local_graph(row, eps), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 30).flatmap(lambda m: st.integers(2, 8).flatmap(
    lambda n: arrays(float, (m, n), elements=st.floats(-5, 5)))),
       st.floats(0, 3))
def test_acyclic_and_lemma(Z, eps):
    g = learn_graph(Z, eps, check_scales=False)  # arbitrary columns: their units are the point
    assert nx.is_directed_acyclic_graph(g.to_networkx())
    n = Z.shape[1]
    assert ((g.weights >= 1) & (g.weights <= n)).all()   # Lemma (and the upper bound n)
    assert (g.adjacency >= 0).all()


@settings(max_examples=100, deadline=None)
@given(score_matrices, eps_values, st.data())
def test_theorem_dominance_preserved(Z, eps, data):
    """Theorem 1: if demo a <= demo b on every spec, then score(a) <= score(b)."""
    g = learn_graph(Z, eps, check_scales=False)  # arbitrary columns: their units are the point
    a = Z[0]
    b = a + data.draw(arrays(float, a.shape, elements=st.integers(0, 16).map(lambda k: k / 8)))
    sa, sb = g.scores(np.vstack([a, b]))
    assert sa <= sb


@settings(max_examples=100, deadline=None)
@given(score_matrices, eps_values, st.randoms(use_true_random=False))
def test_permuting_specs_permutes_graph(Z, eps, rnd):
    perm = list(range(Z.shape[1]))
    rnd.shuffle(perm)
    g, gp = learn_graph(Z, eps), learn_graph(Z[:, perm], eps)
    np.testing.assert_allclose(gp.adjacency, g.adjacency[np.ix_(perm, perm)], atol=1e-12)
    np.testing.assert_array_equal(gp.weights, g.weights[perm])


@settings(max_examples=100, deadline=None)
@given(arrays(float, st.integers(2, 8), elements=grid_values), eps_values, grid_values)
def test_constant_shift_keeps_local_graph(row, eps, c):
    np.testing.assert_allclose(local_graph(row + c, eps), local_graph(row, eps), atol=1e-12)


def test_eps_zero_orders_by_mean_score():
    """At eps = 0 the net weight of a pair is the difference of the specs' mean scores."""
    rng = np.random.default_rng(0)
    Z = rng.normal(size=(50, 6))
    g = learn_graph(Z, 0.0)
    means = Z.mean(axis=0)
    expected = np.maximum(0, means[:, None] - means[None, :])
    np.testing.assert_allclose(g.adjacency, expected, atol=1e-12)


def test_chunking_matches_unchunked(monkeypatch):
    import peg_utils.peglearn as pl
    rng = np.random.default_rng(1)
    Z = rng.normal(size=(1000, 5))
    full = learn_graph(Z, 0.3)
    monkeypatch.setattr(pl, "WORK_BYTES", 7 * 3 * 8 * 5)  # 7 rows per chunk
    chunked = learn_graph(Z, 0.3)
    np.testing.assert_allclose(chunked.mean_graph, full.mean_graph, atol=1e-12)
    np.testing.assert_array_equal(chunked.adjacency > 0, full.adjacency > 0)


# --- graph utilities: from_edges, edge_set, compare_edges, equality ---

def test_from_edges_builds_a_dag_that_reduces_to_itself():
    g = PerformanceGraph.from_edges(["p1", "p2", "p3", "p4"], [("p2", "p1"), ("p3", "p1"), ("p1", "p4", 2.0)])
    assert g.edge_set() == {("p2", "p1"), ("p3", "p1"), ("p1", "p4")}
    assert g.adjacency[0, 3] == 2.0 and g.adjacency[1, 0] == 1.0
    assert g.weights.tolist() == [2, 4, 4, 1]
    np.testing.assert_array_equal(reduce_graph(g.mean_graph, g.eps), g.adjacency)
    assert PerformanceGraph.from_dict(g.to_dict()) == g


@pytest.mark.parametrize("edges, match", [
    ([("a", "z")], "not in"), ([("a", "a")], "self-loop"), ([("a", "b"), ("a", "b")], "twice"),
    ([("a", "b", 0.0)], "positive weight"), ([("a", "b"), ("b", "a")], "cycle"),
])
def test_from_edges_rejects_bad_edges(edges, match):
    with pytest.raises(ValueError, match=match):
        PerformanceGraph.from_edges(["a", "b"], edges)


def test_from_edges_refuses_weights_below_eps_so_every_graph_it_builds_loads_back():
    with pytest.raises(ValueError, match="weight 0.05, below eps = 0.1"):
        PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b", 0.05), ("b", "c", 1.0)], eps=0.1)
    g = PerformanceGraph.from_edges(["a", "b", "c"], [("a", "b", 0.1), ("b", "c")], eps=0.1)  # = eps: kept
    assert PerformanceGraph.from_dict(g.to_dict()) == g


@given(st.integers(2, 6), st.integers(0, 10_000), st.floats(0.0, 1.0))
def test_every_graph_from_edges_survives_to_dict_and_from_dict(n, seed, eps):
    rng = np.random.default_rng(seed)
    names = [f"s{k}" for k in range(n)]
    pairs = [(names[i], names[j], float(rng.uniform(0, 2))) for i in range(n) for j in range(i + 1, n)
             if rng.random() < 0.5]
    try:
        g = PerformanceGraph.from_edges(names, pairs, eps=eps)
    except ValueError as err:
        assert "below eps" in str(err)
        return
    assert PerformanceGraph.from_dict(g.to_dict()) == g


def test_a_tie_is_no_edge_whatever_the_rounding_at_eps_0():
    """Likert ratings divided by 5: a tied pair's two sums round differently (net 2.8e-17), which
    must not make an edge."""
    Z = np.random.default_rng(8).integers(1, 6, size=(13, 6)) / 5.0
    g = learn_graph(Z, 0.0)
    net = g.mean_graph - g.mean_graph.T
    ties = (np.abs(net) < 1e-9) & (net != 0)
    assert ties.any(), "the example needs a tie that rounds to a non-zero net weight"
    assert not (g.adjacency[ties] > 0).any()
    assert (reduce_graph(np.array([[0.0, 0.3 + 1e-16], [0.3, 0.0]]), 0.0) == 0).all()


def test_graphs_compare_by_value_and_their_arrays_are_read_only():
    Z = [[1.0, 0.5, 0.2], [0.9, 0.6, 0.1]]
    g, h = learn_graph(Z, 0.1), learn_graph(np.array(Z), 0.1)
    assert g == h and g is not h and g != learn_graph(Z, 0.0) and g != "graph"
    with pytest.raises(ValueError, match="read-only"):
        g.adjacency[0, 1] = 5.0
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    k = PerformanceGraph(("a", "b"), 0.0, A, A)
    A[0, 1] = 7.0  # the caller's array is copied, not shared
    assert k.adjacency[0, 1] == 1.0


def test_graphs_with_the_same_dag_but_different_mean_graphs_differ():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    same_dag = PerformanceGraph(("a", "b"), 0.0, np.array([[0.0, 1.5], [0.5, 0.0]]), A)
    assert same_dag != PerformanceGraph(("a", "b"), 0.0, A, A)
    assert same_dag != PerformanceGraph(("a", "b"), 0.1, same_dag.mean_graph, A)  # eps too
    assert same_dag != PerformanceGraph(("x", "b"), 0.0, same_dag.mean_graph, A)  # and the names


def test_working_memory_is_bounded_whatever_n(monkeypatch):
    """numpy reports its buffers to tracemalloc: beyond Z and the (n, n) results, learn_graph's
    temporaries stay within WORK_BYTES (here 2 MB) although one chunk of the old layout was 50 MB."""
    import tracemalloc

    import peg_utils.peglearn as pl

    monkeypatch.setattr(pl, "WORK_BYTES", 2 * 2**20)
    Z = np.random.default_rng(0).normal(size=(2000, 200))
    tracemalloc.start()
    learn_graph(Z, 0.1)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    fixed = Z.nbytes + 4 * Z.shape[1] ** 2 * 8  # the transposed copy of Z and a few (n, n) results
    assert peak < fixed + 2 * 2 * 2**20, peak / 2**20


def test_a_masked_array_with_masked_cells_is_refused():
    Z = np.ma.masked_array([[1.0, 2.0], [3.0, 4.0]], mask=[[False, True], [False, False]])
    with pytest.raises(ValueError, match="masked cells"):
        learn_graph(Z)
    unmasked = np.ma.masked_array([[1.0, 2.0], [3.0, 0.0]])
    assert learn_graph(unmasked) == learn_graph(unmasked.data)


def test_differences_that_overflow_are_named():
    with pytest.raises(ValueError, match=r"'phi1' and 'phi2' overflows float64 in demonstration 1 \(row index 0\)"):
        learn_graph([[1e308, -1e308], [0.0, 1.0]])
    with pytest.raises(ValueError, match="in the sum over the demonstrations"):
        learn_graph([[1.5e308, 0.0], [1.5e308, 0.0]])


def _tampered(**changes):
    d = learn_graph([[1.0, 0.5, 0.2], [0.9, 0.6, 0.1]], 0.1, specs=["a", "b", "c"]).to_dict()
    d.update(changes)
    return d


@pytest.mark.parametrize("changes, match", [
    ({"adjacency": [[0, float("nan"), 0.6], [0, 0, 0.3], [0, 0, 0]]}, "finite, non-negative"),
    ({"adjacency": [[0, None, 0.6], [0, 0, 0.3], [0, 0, 0]]}, "finite, non-negative"),
    ({"adjacency": [[0, "x", 0.6], [0, 0, 0.3], [0, 0, 0]]}, "matrix of numbers"),
    ({"adjacency": [[0, -0.5, 0.6], [0, 0, 0.3], [0, 0, 0]]}, "finite, non-negative"),
    ({"adjacency": [[0, 0.9, 0.6], [0, 0, 0.3], [0, 0, 0]]}, "not the reduction of 'mean_graph'"),
    ({"mean_graph": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}, "not the reduction of 'mean_graph'"),
    ({"specs": None}, "list of names"),
    ({"specs": "abc"}, "list of names"),
    ({"specs": ["a", "b"]}, "expected \\(2, 2\\)"),
    ({"specs": ["a", "a", "c"]}, "unique"),
    ({"eps": -1}, "eps must be"),
    ({"score_range": [1.0]}, "two finite numbers"),
    ({"score_range": [1.0, 0.0]}, "two finite numbers"),
    ({"score_range": ["a", 1.0]}, "two finite numbers"),
])
def test_from_dict_refuses_tampered_graphs(changes, match):
    with pytest.raises(ValueError, match=match):
        PerformanceGraph.from_dict(_tampered(**changes))


def test_from_dict_names_missing_keys():
    d = _tampered()
    del d["mean_graph"]
    with pytest.raises(ValueError, match="missing the key"):
        PerformanceGraph.from_dict(d)
    assert PerformanceGraph.from_dict(_tampered()) == PerformanceGraph.from_dict(_tampered())


def test_scores_match_dataframe_columns_by_name():
    Z = pd.DataFrame({"a": [1.0, 0.0], "b": [0.0, 1.0], "c": [0.5, 0.5]})
    g = learn_graph(Z.assign(a=[2.0, 1.0]), 0.1)
    reordered = Z[["c", "a", "b"]]
    np.testing.assert_allclose(g.scores(reordered), g.scores(Z))
    np.testing.assert_allclose(g.scores(Z), Z.to_numpy() @ g.weights)
    with pytest.raises(ValueError, match=r"missing \['c'\], unknown \['d'\]"):
        g.scores(Z.rename(columns={"c": "d"}))


def test_scores_of_a_dataframe_are_a_series_indexed_by_the_demonstrations():
    Z = pd.DataFrame({"a": [2.0, 1.0, 0.0], "b": [0.0, 1.0, 0.5]}, index=pd.Index(["d1", "d2", "d3"], name="demo"))
    g = learn_graph(Z, 0.1)
    r = g.scores(Z[["b", "a"]])
    assert isinstance(r, pd.Series) and r.name == "score" and r.index.equals(Z.index)
    np.testing.assert_allclose(r.to_numpy(), Z.to_numpy() @ g.weights)
    plain = g.scores(Z.to_numpy())
    assert type(plain) is np.ndarray
    np.testing.assert_allclose(plain, r.to_numpy())


@pytest.mark.parametrize("Z, match", [
    (pd.DataFrame({"a": [1.0, np.nan], "b": [0.0, 1.0]}), "NaN or inf"),
    ([[1.0, np.inf]], "NaN or inf"),
    (pd.DataFrame({"a": [1.0], "b": [0.0], "c": [2.0]}), r"missing \[\], unknown \['c'\]"),
])
def test_scores_refuses_nan_and_columns_that_are_not_the_specs(Z, match):
    with pytest.raises(ValueError, match=match):
        learn_graph(pd.DataFrame({"a": [1.0], "b": [0.0]})).scores(Z)


def test_a_graph_of_normalised_scores_refuses_raw_ones_and_keeps_its_range_through_json():
    normalised = np.array([[0.9, 0.2, -0.4], [0.7, 0.3, -0.1]])
    g = learn_graph(normalised, 0.1)
    assert g.score_range == (-0.4, 0.9)
    np.testing.assert_allclose(g.scores(normalised), normalised @ g.weights)
    raw = normalised * 50.0  # the same runs in their own units (cm, s)
    with pytest.raises(ValueError, match=r"learned on scores in \[-1, 1\].*reaches \|z\| = 45"):
        g.scores(raw)
    np.testing.assert_allclose(g.scores(raw, check_range=False), raw @ g.weights)
    loaded = PerformanceGraph.from_dict(json.loads(json.dumps(g.to_dict())))
    assert loaded.score_range == g.score_range
    with pytest.raises(ValueError, match="normalised"):
        loaded.scores(raw)


def test_a_graph_of_raw_scores_and_a_users_graph_score_anything():
    ratings = np.array([[5.0, 3.0, 1.0], [4.0, 4.0, 2.0]])
    g = learn_graph(ratings, 0.5)
    np.testing.assert_allclose(g.scores(ratings / 5), ratings / 5 @ g.weights)
    user = PerformanceGraph.from_edges(["a", "b"], [("a", "b")])
    assert user.score_range is None and user.scores([[3.0, 7.0]]).tolist() == [13.0]
    assert PerformanceGraph.from_dict({k: v for k, v in user.to_dict().items() if k != "score_range"}) == user


# --- units: learn_graph warns when the columns' scales decide the graph ---

DATA = Path(__file__).resolve().parents[1] / "data"


def robustness_in_mixed_units(metres_per_unit: float) -> pd.DataFrame:
    """40 runs on clearance (m or cm), time margin (s), speed margin (m/s or cm/s), heading (degrees)."""
    rng = np.random.default_rng(0)
    noise = rng.standard_normal((40, 4))
    metres = pd.DataFrame(noise * [0.1, 2.5, 0.08, 5.0] + [0.4, 3.0, 0.2, 15.0],
                          columns=["clearance", "time", "speed", "heading"])
    return metres.assign(clearance=metres.clearance / metres_per_unit, speed=metres.speed / metres_per_unit)


def test_learn_graph_warns_when_units_decide_the_graph():
    cm, metres = robustness_in_mixed_units(0.01), robustness_in_mixed_units(1.0)
    assert cm.std().max() / cm.std().min() < 5  # a ratio of spreads (the CLI's 5x) sees nothing
    with pytest.warns(UserWarning, match=r"'clearance' .* and 'time' .*stl\.normalize\(Z, 'std'\)") as caught:
        in_cm = learn_graph(cm, 0.1)
    assert caught[0].filename == __file__  # the warning points at the caller
    with pytest.warns(UserWarning, match=r"'heading' .* and 'speed'"):
        in_metres = learn_graph(metres, 0.1)
    assert in_cm.ordering()[0] == ["clearance"] and in_metres.ordering()[0] == ["heading"]  # what it warns of
    assert scale_warning(cm, 0.1) == str(caught[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        learn_graph(cm, 0.1, check_scales=False)
        unit_free = [learn_graph(normalize(Z, "std"), 0.1).edge_set() for Z in (cm, metres)]
    assert unit_free[0] == unit_free[1]


def test_no_unit_warning_when_rescaling_would_not_change_the_graph():
    Z = pd.DataFrame({"dist_m": [1500.0, 900.0, 2500.0], "margin_s": [2.0, 1.0, 3.0]})  # 900x, one order
    assert scale_warning(Z) is None


def _likert_and_normalised_inputs():
    """Typical inputs of the package: Likert ratings (1..7, 1..5) and the tanh-normalised robustness
    of the grid-world and 2D-car experiments, read from the committed data."""
    ratings = pd.read_csv(DATA / "examples" / "ratings.csv", index_col=0)
    survey = pd.read_csv(DATA / "survey" / "simulated_study.csv")
    car = pd.read_csv(DATA / "demos" / "car2d" / "scores.csv", index_col=0)
    car_tanh = car[[f"phi{k}_tanh" for k in range(1, 5)]]
    yield ratings
    yield ratings.groupby(ratings.index.str.split("_").str[0]).mean()
    for v in range(1, 6):
        yield survey[[f"likert_v{v}_phi{k}" for k in (1, 2, 3)]]
    yield car_tanh
    yield car_tanh[car["label"] == "good"]  # phi1 near 0, phi3 saturated: 6x apart, yet on one scale
    for name in ("grid5_p0.2.npz", "grid8_p0.2.npz", "grid15_p0.2.npz"):
        with np.load(DATA / "demos" / "grid" / name) as f:
            yield normalize(f["Z"], "tanh")


@pytest.mark.parametrize("eps", [0.0, 0.1, 0.5])
def test_no_unit_warning_on_ratings_or_normalised_scores(eps):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for Z in _likert_and_normalised_inputs():
            learn_graph(Z, eps)

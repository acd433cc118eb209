"""DAG drawing: layered layout (roots on top) and the drawing itself."""

import matplotlib

matplotlib.use("Agg")
import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402

from peg_utils.peglearn import learn_graph  # noqa: E402
from peg_utils.plotting import draw_dag, layered_positions  # noqa: E402


def test_layered_positions_put_roots_on_top():
    g = nx.DiGraph([("a", "b"), ("b", "c"), ("a", "c"), ("d", "c")])
    pos = layered_positions(g)
    assert pos["a"][1] == pos["d"][1] == 0 and pos["b"][1] == -1 and pos["c"][1] == -2


def test_draw_dag_labels_nodes_and_edges():
    g = learn_graph(np.array([[3.0, 1.0, 2.0]]), eps=0.5, specs=["goal", "speed", "safe"])
    ax = draw_dag(g, title="demo", highlight=[("goal", "speed")])
    texts = {t.get_text() for t in ax.texts}
    assert {"goal\n(w=3)", "speed\n(w=1)", "safe\n(w=2)"} <= texts
    assert {"2.00", "1.00"} <= texts  # edge labels goal->speed and goal->safe / safe->speed
    assert ax.get_title() == "demo"


def test_draw_dag_accepts_explicit_positions():
    g = learn_graph(np.array([[3.0, 1.0, 2.0]]), eps=0.5)
    pos = {"phi1": (0, 1), "phi2": (1, 0), "phi3": (-1, 0)}
    ax = draw_dag(g, pos=pos, edge_labels=False)
    assert ax.get_xlim() == (-1.8, 1.8)


def test_a_layer_skipping_edge_bends_only_around_a_node_in_its_way():
    from peg_utils.plotting import _blocked

    pos = {"a": (0.0, 0.0), "b": (-0.5, -1.0), "c": (0.5, -1.0), "d": (0.0, -2.0)}
    assert not _blocked(("a", "d"), pos)  # passes between b and c
    pos["b"] = (0.1, -1.0)
    assert _blocked(("a", "d"), pos)  # b sits on the straight line


def test_a_chain_zigzags_so_skipping_edges_miss_the_nodes_between():
    from peg_utils.plotting import _blocked

    g = learn_graph(np.array([[4.0, 3.0, 2.0, 1.0]]), eps=0.5)  # a total order: every pair is an edge
    pos = layered_positions(g.to_networkx())
    xs = [pos[s][0] for s in ("phi1", "phi2", "phi3", "phi4")]
    assert all(a != b for a, b in zip(xs, xs[1:]))
    assert not _blocked(("phi1", "phi3"), pos) and not _blocked(("phi2", "phi4"), pos)


def test_crowded_edge_labels_are_listed_under_the_drawing():
    Z = np.array([[3.0, 3.0, 2.0, 1.0, 1.0]])  # two roots over one middle node over two sinks, crossing edges
    g = learn_graph(Z, eps=0.5, specs=["v", "w", "s", "g", "t"])
    ax = draw_dag(g)
    listed = [t.get_text() for t in ax.texts if t.get_text().startswith("edge weights:")]
    assert len(listed) == 1 and all(f"{u}\u2192{v}" in listed[0] for u, v in g.edge_set())
    ax = draw_dag(g, edge_labels=True)  # asked for on the edges: no list
    assert not any(t.get_text().startswith("edge weights:") for t in ax.texts)
    small = draw_dag(learn_graph(np.array([[3.0, 1.0, 2.0]]), eps=0.5))  # three nodes: labels fit on the edges
    assert not any(t.get_text().startswith("edge weights:") for t in small.texts)


def test_one_method_has_one_colour():
    from peg_utils.experiments.car2d import report as car
    from peg_utils.experiments.grid import report as grid
    from peg_utils.experiments.mir import report as mir
    from peg_utils.plotting import METHOD_COLORS

    peglearn = METHOD_COLORS["PeGLearn"]
    assert grid.STYLE["peglearn"][1] == car.COLORS["peglearn"] == mir.COLORS["PPO_peglearn"] == peglearn
    assert grid.STYLE["manual"][1] == car.COLORS["manual"] == METHOD_COLORS["user DAG"]
    assert mir.COLORS["TD3_expert"] == mir.COLORS["PPO_expert"] == METHOD_COLORS["expert"]

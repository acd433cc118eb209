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

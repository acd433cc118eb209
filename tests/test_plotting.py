"""DAG drawing: layered layout (roots on top) and the drawing itself."""

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402

from peg_utils.peglearn import learn_graph  # noqa: E402
from peg_utils.plotting import bar_chart, draw_dag, layered_positions  # noqa: E402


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
    centre = {p.get_gid()[5:]: p.center for p in ax.patches if p.get_gid().startswith("node:")}
    assert centre["phi3"][0] < centre["phi1"][0] < centre["phi2"][0] and centre["phi2"][1] < centre["phi1"][1]
    assert centre["phi2"][1] == centre["phi3"][1]  # scaled uniformly: the shape is kept


def test_a_layer_skipping_edge_bends_only_around_a_node_in_its_way():
    from peg_utils.plotting import BENDS, _arcs, _bend

    pos = {"a": (0.0, 0.0), "b": (-0.5, -1.0), "c": (0.5, -1.0), "d": (0.0, -2.0)}
    assert _bend(("a", "d"), pos, 0.3) == BENDS[0]  # passes between b and c: the smallest bend
    pos["b"] = (0.1, -1.0)
    rad = _bend(("a", "d"), pos, 0.3)  # b sits on the straight line: bent around it, clear of b and c
    arc = _arcs(pos["a"], pos["d"], [rad])[0]
    assert abs(rad) > BENDS[0] and min(np.linalg.norm(arc - pos[k], axis=1).min() for k in "bc") >= 0.3


def test_a_chain_zigzags_so_skipping_edges_miss_the_nodes_between():
    from peg_utils.plotting import BENDS, _bend

    g = learn_graph(np.array([[4.0, 3.0, 2.0, 1.0]]), eps=0.5)  # a total order: every pair is an edge
    pos = layered_positions(g.to_networkx())
    xs = [pos[s][0] for s in ("phi1", "phi2", "phi3", "phi4")]
    assert all(a != b for a, b in zip(xs, xs[1:]))
    assert _bend(("phi1", "phi3"), pos, 0.3) == _bend(("phi2", "phi4"), pos, 0.3) == BENDS[0]


def test_crowded_edge_labels_are_listed_under_the_drawing():
    Z = np.array([[3.0, 3.0, 2.0, 1.0, 1.0]])  # two roots over one middle node over two sinks, crossing edges
    g = learn_graph(Z, eps=0.5, specs=["v", "w", "s", "g", "t"])
    ax = draw_dag(g)
    listed = "\n".join(t.get_text() for t in ax.texts if t.get_gid() == "edge-list")
    assert listed.startswith("edge weights") and all(f"{u} \u2192 {v}  " in listed for u, v in g.edge_set())
    assert "(w=" not in listed  # edges are listed by spec name, not by node label
    ax = draw_dag(g, edge_labels=True)  # asked for on the edges: no list
    assert not any(t.get_gid() == "edge-list" for t in ax.texts)
    small = draw_dag(learn_graph(np.array([[3.0, 1.0, 2.0]]), eps=0.5))  # three nodes: labels fit on the edges
    assert not any(t.get_gid() == "edge-list" for t in small.texts)


def test_one_method_has_one_colour():
    from peg_utils.experiments.car2d import report as car
    from peg_utils.experiments.grid import report as grid
    from peg_utils.experiments.mir import report as mir
    from peg_utils.plotting import METHOD_COLORS

    peglearn = METHOD_COLORS["PeGLearn"]
    assert grid.STYLE["peglearn"][1] == car.COLORS["peglearn"] == mir.COLORS["PPO_peglearn"] == peglearn
    assert grid.STYLE["manual"][1] == car.COLORS["manual"] == METHOD_COLORS["user DAG"]
    assert mir.COLORS["TD3_expert"] == mir.COLORS["PPO_expert"] == METHOD_COLORS["expert"]


# ---- figures that fit their labels: checked on the drawn artists' window extents --------------------

LONG_NAMES = ["Safety (no collisions)", "Reach the goal within the time limit", "Keep a smooth acceleration profile",
              "Stay in the lane centre", "Comfort of the passengers", "Energy use per kilometre",
              "Yield to pedestrians at crossings", "Low jerk over the whole run"]  # 22-36 characters


def _long_graph(kind: str):
    import warnings

    if kind == "chain":  # a total order of 6: every pair an edge, each skipping edge past the nodes between
        Z, eps = np.array([[6.0, 5.0, 4.0, 3.0, 2.0, 1.0]]), 0.5
    elif kind == "diamond":  # one top, two middles, one under both, one bottom
        Z, eps = np.array([[4.0, 3.0, 3.0, 2.0, 1.0]]), 0.5
    else:  # dense: 8 noisy specs, most pairs an edge
        Z, eps = np.random.default_rng(1).normal(size=(30, 8)) + 0.3 * np.arange(8)[::-1], 0.1
    with warnings.catch_warnings():  # made-up scores on one scale
        warnings.simplefilter("ignore")
        return learn_graph(Z, eps, LONG_NAMES[:Z.shape[1]])


def _curve_points(patch, renderer) -> np.ndarray:
    """Points along a drawn arrow's path, in display coordinates."""
    path = patch.get_transform().transform_path(patch.get_path())
    t = np.linspace(0.0, 1.0, 25)
    return np.vstack([curve(t) if curve.degree else curve.control_points for curve, _ in
                      path.iter_bezier()])


def _geometry_problems(fig, specs) -> list[str]:
    """What overlaps or leaves the canvas in a drawn DAG, from the artists' window extents."""
    import re

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    page = fig.bbox
    problems = []

    def inside(box, what):
        if box.x0 < page.x0 - 0.5 or box.y0 < page.y0 - 0.5 or box.x1 > page.x1 + 0.5 or box.y1 > page.y1 + 0.5:
            problems.append(f"{what} leaves the figure: {box.bounds} not in {page.bounds}")

    texts = [t for t in ax.texts if t.get_text().strip()]
    flat = {t: " ".join(t.get_text().split()) for t in texts}
    labels = {s: t for s in specs for t in texts if re.fullmatch(re.escape(s) + r"( \(w=\d+\))?", flat[t])}
    weights = [t for t in texts if re.fullmatch(r"-?\d+(\.\d+)?", flat[t])]
    footer = [t for t in texts if t not in labels.values() and t not in weights]
    boxes = {s: t.get_window_extent(renderer) for s, t in labels.items()}
    problems += [f"no label for {s!r}" for s in specs if s not in labels]
    for a, b in ((a, b) for k, a in enumerate(boxes) for b in list(boxes)[k + 1:]):
        if boxes[a].overlaps(boxes[b]):
            problems.append(f"the labels of {a!r} and {b!r} overlap")
    for t in texts + ([ax.title] if ax.get_title() else []):
        inside(t.get_window_extent(renderer), f"text {flat.get(t, ax.get_title())[:30]!r}")
    drawn = [a for a in ax.patches + ax.collections + ax.lines if a.get_visible()]
    for t in footer:
        box = t.get_window_extent(renderer)
        for other in [*boxes.values(), *(w.get_window_extent(renderer) for w in weights),
                      *(a.get_window_extent(renderer) for a in drawn if a.get_gid() != "key")]:
            if box.overlaps(other):
                problems.append(f"footer text {flat[t][:30]!r} overlaps the drawing")
                break
    nodes = {p.get_gid()[5:]: p for p in ax.patches if (p.get_gid() or "").startswith("node:")}
    if sorted(nodes) != sorted(specs):
        return problems + [f"nodes drawn: {sorted(nodes)}, expected one circle per spec"]
    circles = {}
    for s, p in nodes.items():
        box = p.get_window_extent(renderer)
        circles[s] = (np.array([(box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2]), box.width / 2)
        inside(box, f"node {s!r}")
    for a, b in ((a, b) for k, a in enumerate(specs) for b in specs[k + 1:]):
        (ca, ra), (cb, rb) = circles[a], circles[b]
        if np.linalg.norm(ca - cb) < ra + rb:
            problems.append(f"the nodes {a!r} and {b!r} overlap")
    for s, (c, r) in circles.items():
        box = boxes.get(s)
        corners = np.array([[box.x0, box.y0], [box.x0, box.y1], [box.x1, box.y0], [box.x1, box.y1]]) if box else c[None]
        if np.linalg.norm(corners - c, axis=1).max() > r:
            problems.append(f"the label of {s!r} sticks out of its node")
    for t in weights:
        box = t.get_window_extent(renderer)
        for s, (c, r) in circles.items():
            if np.linalg.norm(np.clip(c, [box.x0, box.y0], [box.x1, box.y1]) - c) < r:
                problems.append(f"edge weight {flat[t]} lies on node {s!r}")
    arrows = {p.get_gid()[5:]: p for p in ax.patches if (p.get_gid() or "").startswith("edge:")}
    for name, p in arrows.items():
        u, v = name.split("->")
        points = _curve_points(p, renderer)
        for s, (c, r) in circles.items():
            if s not in (u, v) and np.linalg.norm(points - c, axis=1).min() < r:
                problems.append(f"edge {u} -> {v} runs under node {s!r}")
        low, high = points.min(axis=0), points.max(axis=0)
        if (low < [page.x0 - 0.5, page.y0 - 0.5]).any() or (high > [page.x1 + 0.5, page.y1 + 0.5]).any():
            problems.append(f"edge {u} -> {v} leaves the figure")
    return problems


@pytest.mark.parametrize("kind", ["chain", "diamond", "dense"])
@pytest.mark.parametrize("how", ["draw_dag", "cli", "cli --hasse", "small axes"])
def test_long_names_fit_without_overlap_or_clipping(kind, how):
    import matplotlib.pyplot as plt

    from peg_utils.cli.output import graph_figure

    g = _long_graph(kind)
    weak = [g.edges()[0][:2], g.edges()[-1][:2]]  # dashed, with the key under the drawing
    if how == "draw_dag":
        fig = draw_dag(g, title=f"{kind} of long names, dashed = in < 80% of the resamples", highlight=weak,
                       highlight_label="edge in < 80% of bootstrap resamples").figure
    elif how == "small axes":  # a panel smaller than the drawing: it shrinks, fonts too
        fig, ax = plt.subplots(figsize=(3.0, 3.0))
        draw_dag(g, ax=ax, highlight=weak)
    else:
        fig = graph_figure(g, f"scores.csv ({kind})", weak, 0.8, hasse=how.endswith("hasse"))
    try:
        assert len(fig.axes[0].patches) > len(g.specs)  # the edges are drawn
        assert _geometry_problems(fig, list(g.specs)) == []
    finally:
        plt.close(fig)


def test_the_hasse_drawing_keeps_weights_and_weak_edges_but_drops_transitive_ones():
    from peg_utils.cli.output import hasse_graph

    g = _long_graph("chain")
    top, third = g.specs[0], g.specs[2]
    h = hasse_graph(g, keep=[(top, third)])
    assert h.weights.tolist() == g.weights.tolist()
    assert h.edge_set() == {(a, b) for a, b in zip(g.specs, g.specs[1:])} | {(top, third)}


def test_bar_chart_draws_one_dot_per_seed_on_its_bar():
    fig, ax = plt.subplots()
    bar_chart(["A", "B"], {"paper": [0.8, 0.9], "ours": [0.5, 0.6]}, ax=ax,
              points={"ours": [[0.2, 0.5, 0.8], [0.6, 0.6]]})
    dots = [line for line in ax.lines if line.get_marker() == "o"]
    assert [len(d.get_xdata()) for d in dots] == [3, 2]
    bars = {round(p.get_x() + p.get_width() / 2, 6) for p in ax.patches}
    assert all(round(float(np.mean(d.get_xdata())), 6) in bars for d in dots)  # centred on a bar of "ours"
    assert [t.get_text() for t in ax.get_legend().get_texts()].count("per seed") == 1
    plt.close(fig)


@pytest.mark.parametrize("seed", range(20))
def test_random_graphs_with_long_names_fit(seed):
    """20 seeded random graphs of 5-8 specs with 20-40 character names, drawn as the CLI draws them."""
    import warnings

    import matplotlib.pyplot as plt

    from peg_utils.cli.output import graph_figure

    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 9))
    words = ["safety", "comfort", "lane keeping", "goal reached", "smooth steering", "energy", "yielding",
             "timing", "distance kept", "speed limit"]
    names = []
    while len(names) < n:
        name = " ".join(rng.choice(words, size=3, replace=False)).capitalize()
        name = (name + " of the whole drive")[:int(rng.integers(20, 41))].strip()
        if len(name) >= 20 and name not in names:
            names.append(name)
    Z = rng.normal(size=(int(rng.integers(5, 40)), n)) + rng.uniform(0, 1.5) * rng.permutation(n)
    with warnings.catch_warnings():  # made-up scores on one scale
        warnings.simplefilter("ignore")
        g = learn_graph(Z, float(rng.choice([0.0, 0.1, 0.3])), names)
    fig = graph_figure(g, f"random graph {seed}", g.edges()[:1] and [g.edges()[0][:2]], 0.8,
                       hasse=bool(seed % 2))
    try:
        assert _geometry_problems(fig, list(g.specs)) == []
    finally:
        plt.close(fig)


@pytest.mark.parametrize("n_seeds, label, bands", [
    (1, "A (1 seed)", 0),
    (2, "A (mean of 2 seeds; no band below 3)", 0),  # an interval over 2 seeds is no more drawn than written
    (3, "A (mean of 3 seeds, 95% band)", 1),
    (5, "A (mean of 5 seeds, 95% band)", 1),
])
def test_learning_curves_draw_a_band_only_from_the_seeds_a_metrics_interval_needs(n_seeds, label, bands):
    from matplotlib.collections import PolyCollection

    from peg_utils.plotting import learning_curves
    from peg_utils.stats import MIN_SEEDS

    assert MIN_SEEDS == 3
    rates = np.linspace(0.2, 0.8, 4 * n_seeds).reshape(n_seeds, 4)
    ax = learning_curves({"A": (np.array([1, 2, 3, 4]) * 100_000, rates)})
    try:
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [label]
        assert sum(isinstance(c, PolyCollection) for c in ax.collections) == bands
        assert len(ax.lines) == 1 + n_seeds  # the mean and every seed
    finally:
        plt.close(ax.figure)


def test_learning_curves_name_each_curve_by_its_label_and_colour_it_by_its_key():
    """Curves keyed by agent, with ``labels`` for the legend: the legend shows the label, the colour and line
    style come from the key's entries, and a key without a label keeps its own name."""
    from matplotlib.colors import to_hex

    from peg_utils.plotting import learning_curves

    steps, rates = np.array([1, 2, 3]) * 100_000, np.full((3, 3), 0.5)
    ax = learning_curves({"PPO_expert": (steps, rates), "other": (steps, rates)}, colors={"PPO_expert": "#ff0000"},
                         linestyles={"PPO_expert": "--"}, labels={"PPO_expert": "PPO, expert reward"})
    try:
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [
            "PPO, expert reward (mean of 3 seeds, 95% band)", "other (mean of 3 seeds, 95% band)"]
        assert to_hex(ax.lines[0].get_color()) == "#ff0000" and ax.lines[0].get_linestyle() == "--"
    finally:
        plt.close(ax.figure)

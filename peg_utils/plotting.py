"""Figures shared by the notebooks: performance-graph drawings, reward heatmaps, bar charts, learning
curves; and the one style they share (`STYLE`, applied on import; `METHOD_COLORS`: one colour per method
in every figure; the paper's values drawn hatched)."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib as mpl
import matplotlib.pyplot as plt
import networkx as nx
import numpy as np

from .peglearn import PerformanceGraph

NODE_COLOR = "#e8f4fa"
EDGE_COLOR = "#35627a"
#: One colour per method (reward source), the same in every notebook's figures.
METHOD_COLORS = {"PeGLearn": "#1f77b4", "user DAG": "#ff7f0e", "MaxEnt IRL": "#2ca02c", "MCE IRL": "#d62728",
                 "goal only": "#7f7f7f", "expert": "#9467bd", "demonstrations": "#8c564b", "optimal": "#000000"}
#: The style of every figure: readable at print size; savefig resolution from `repro.save_figure`.
STYLE = {"figure.dpi": 100, "font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
         "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.spines.top": False, "axes.spines.right": False,
         "legend.frameon": False,
         "axes.prop_cycle": mpl.cycler(color=list(METHOD_COLORS.values())[:6] + ["#17becf", "#bcbd22"])}
mpl.rcParams.update(STYLE)


def layered_positions(graph: nx.DiGraph) -> dict:
    """Node positions with roots on top and each topological generation one row lower. A run of
    one-node rows (a chain) zigzags left and right, so an edge skipping a row misses the node between."""
    pos, layers = {}, [sorted(layer, key=str) for layer in nx.topological_generations(graph)]
    for depth, layer in enumerate(layers):
        single = len(layer) == 1 and any(len(layers[d]) == 1 for d in (depth - 1, depth + 1) if 0 <= d < len(layers))
        shift = (0.45 if depth % 2 else -0.45) if single else 0.0
        for k, node in enumerate(layer):
            pos[node] = (k - (len(layer) - 1) / 2 + shift, -depth)
    return pos


def _label_points(edges, pos, bends) -> dict:
    """Where each edge's label sits: the middle of its arc (arc3 with the edge's bend)."""
    out = {}
    for e in edges:
        p, q = np.asarray(pos[e[0]], float), np.asarray(pos[e[1]], float)
        d = q - p
        out[e] = (p + q) / 2 + bends[e] / 2 * np.array([d[1], -d[0]])
    return out


def _crowded(edges, pos, bends, gap: float = 0.3) -> bool:
    """Whether edge labels would collide: two labels closer than ``gap``, or a label on another edge's line."""
    points = _label_points(edges, pos, bends)
    for e, xy in points.items():
        for f, other in points.items():
            if f != e and np.linalg.norm(xy - other) < gap:
                return True
            on_line = not set(e) & set(f) and bends[f] < 0.1  # a straight edge not sharing a node
            if f != e and on_line and _segment_distance(xy, pos[f[0]], pos[f[1]]) < gap / 2:
                return True
    return False


def _segment_distance(xy, p, q) -> float:
    """Distance from the point ``xy`` to the segment p-q."""
    xy, p, q = (np.asarray(a, float) for a in (xy, p, q))
    t = np.clip(np.dot(xy - p, q - p) / max(np.dot(q - p, q - p), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(xy - (p + t * (q - p))))


def _blocked(edge, pos, clearance: float = 0.3) -> bool:
    """Whether the straight segment of ``edge`` passes within ``clearance`` of another node."""
    return any(_segment_distance(xy, pos[edge[0]], pos[edge[1]]) < clearance
               for node, xy in pos.items() if node not in edge)


def draw_dag(graph: PerformanceGraph | nx.DiGraph, ax=None, title: str | None = None,
             edge_labels: bool | str = "auto", node_weights: bool = True, decimals: int = 2,
             highlight: Sequence[tuple[str, str]] = (), node_size: int = 1300, pos: dict | None = None):
    """Draw a performance graph in the paper's style: circled specs, arrows from better to worse.

    Parameters
    ----------
    graph : PerformanceGraph or networkx.DiGraph
        The DAG; a DiGraph's edges may carry a ``weight``.
    ax : matplotlib Axes, optional
        Where to draw (a new figure otherwise).
    title : str, optional
    edge_labels : bool or "auto" or "list"
        Show edge weights (rounded to ``decimals``): on the edges (True), listed under the drawing
        ("list"), or on the edges unless two labels would collide, then listed ("auto"); False: none.
    node_weights : bool
        Write each node's eq. 2 weight under its name (PerformanceGraph only).
    highlight : sequence of (u, v)
        Edges drawn dashed red (e.g. edges missing from a reference graph).
    pos : dict, optional
        Node -> (x, y); default `layered_positions` (roots on top). Pass one when a layered
        layout would hide a transitive edge behind a path (e.g. the paper's triangles).

    Returns
    -------
    matplotlib Axes
    """
    if isinstance(graph, PerformanceGraph):
        g = graph.to_networkx()
        labels = {s: f"{s}\n(w={w})" if node_weights else s for s, w in zip(graph.specs, graph.weights)}
    else:
        g = graph
        labels = {s: str(s) for s in g.nodes}
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4))
    pos = layered_positions(g) if pos is None else pos
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color=NODE_COLOR, edgecolors=EDGE_COLOR,
                           linewidths=1.5, node_size=node_size)
    nx.draw_networkx_labels(g, pos, labels=labels, ax=ax, font_size=8)
    # An edge skipping layers that would run through a node between is bent by its span.
    bends = {e: 0.08 + 0.3 * max(0, round(abs(pos[e[0]][1] - pos[e[1]][1])) - 1) if _blocked(e, pos) else 0.08
             for e in g.edges}
    red = {tuple(e) for e in highlight}
    weights = nx.get_edge_attributes(g, "weight") if edge_labels else {}
    listed = bool(weights) and (edge_labels == "list" or (edge_labels == "auto" and _crowded(g.edges, pos, bends)))
    for rad in sorted(set(bends.values())):
        style = dict(ax=ax, node_size=node_size, arrowsize=14, connectionstyle=f"arc3,rad={rad}")
        group = [e for e in g.edges if bends[e] == rad]
        for color, line, edges in ((EDGE_COLOR, "solid", [e for e in group if e not in red]),
                                   ("crimson", "dashed", [e for e in group if e in red])):
            if edges:
                nx.draw_networkx_edges(g, pos, edgelist=edges, edge_color=color, style=line, **style)
        if weights and not listed:
            labels = {e: f"{w:.{decimals}f}" for e, w in weights.items() if bends[e] == rad}
            nx.draw_networkx_edge_labels(g, pos, edge_labels=labels, ax=ax, font_size=7, label_pos=0.5,
                                         connectionstyle=f"arc3,rad={rad}")
    if listed:
        items = [f"{u}\u2192{v} {w:.{decimals}f}" for (u, v), w in sorted(weights.items(), key=lambda kv: -kv[1])]
        rows = ["    ".join(items[k:k + 3]) for k in range(0, len(items), 3)]
        ax.text(0.5, 0.0, "edge weights:\n" + "\n".join(rows), transform=ax.transAxes, ha="center", va="top",
                fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    xs = [p[0] for p in pos.values()] or [0]
    ys = [p[1] for p in pos.values()] or [0]
    ax.set_xlim(min(xs) - 0.8, max(xs) + 0.8)
    ax.set_ylim(min(ys) - 0.6, max(ys) + 0.6)
    ax.set_axis_off()
    return ax


def reward_heatmap(values: np.ndarray, extent: Sequence[float], ax=None, title: str | None = None,
                   cmap: str = "viridis", colorbar: bool = True, colorbar_label: str = "reward",
                   **imshow_kwargs):
    """Show a 2-D reward map ``values[row=y, col=x]`` over ``extent = (x0, x1, y0, y1)``; pass the same
    ``vmin``/``vmax`` to maps that are compared, so one colour means one value."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4))
    im = ax.imshow(values, origin="lower", extent=extent, cmap=cmap, aspect="auto", **imshow_kwargs)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label=colorbar_label)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def bar_chart(groups: Sequence[str], series: dict[str, Sequence[float]], ax=None, errors=None,
              ylabel: str = "", title: str | None = None, colors: dict[str, str] | None = None,
              hatched: Sequence[str] = (), legend_outside: bool = True):
    """Grouped bars: one group per entry of ``groups``, one bar per series (optional error bars;
    ``colors`` maps a series to its colour, so a quantity keeps its colour across panels). Series named
    in ``hatched`` (e.g. the paper's values) are drawn as hatched outlines, so they do not read as ours;
    ``legend_outside`` puts the legend right of the axes, off the data."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(groups))
    for k, (name, vals) in enumerate(series.items()):
        yerr = None if errors is None else errors.get(name)
        color = (colors or {}).get(name)
        style = {"facecolor": "none", "edgecolor": color or "0.3", "hatch": "///", "lw": 1.0} if name in hatched \
            else {"color": color}
        ax.bar(x + (k - (len(series) - 1) / 2) * width, vals, width, label=name, yerr=yerr, capsize=3, **style)
    ax.set_xticks(x, groups)
    ax.set_ylabel(ylabel)
    if legend_outside:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def learning_curves(curves: dict[str, tuple[np.ndarray, np.ndarray]], ax=None, title: str | None = None,
                    colors: dict[str, str] | None = None, ylabel: str = "success rate",
                    linestyles: dict[str, str] | None = None):
    """Success vs training steps: per label, the mean over seeds (line), its 95% t-interval over seeds
    (band, clipped to [0, 1]) and each seed (thin line). ``curves[label] = (steps (P,), rates (seeds, P))``;
    ``colors`` / ``linestyles`` map a label to its colour (the method's) and line style (e.g. the algorithm's)."""
    from .stats import rate_interval

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    for name, (steps, rates) in curves.items():
        rates = np.atleast_2d(np.asarray(rates, dtype=float))
        if rates.shape[1] != len(steps):
            raise ValueError(f"{name}: {rates.shape[1]} rates per seed for {len(steps)} steps")
        color = (colors or {}).get(name)
        per_step = [rate_interval(col) for col in rates.T]
        mean = np.array([m for m, _ in per_step])
        (line,) = ax.plot(steps, mean, marker="o", ms=3, lw=1.8, color=color, ls=(linestyles or {}).get(name, "-"),
                          label=f"{name} (mean of {len(rates)} seeds, 95% band)")
        ax.fill_between(steps, [ci[0] for _, ci in per_step], [ci[1] for _, ci in per_step], color=line.get_color(),
                        alpha=0.2, lw=0)
        for seed_rates in rates:
            ax.plot(steps, seed_rates, lw=0.6, alpha=0.5, color=line.get_color())
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("training env steps")
    ax.xaxis.set_major_formatter(mpl.ticker.EngFormatter(sep=""))  # 200k, not 200000 run into its neighbour
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2))  # below the axes, off the data
    if title:
        ax.set_title(title, fontsize=10)
    return ax

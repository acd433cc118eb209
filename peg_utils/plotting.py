"""Figures shared by the notebooks: performance-graph drawings, reward heatmaps, bar charts, learning
curves; and the one style they share (`STYLE`, applied on import; `METHOD_COLORS`: one colour per method
in every figure; the paper's values drawn hatched)."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from types import SimpleNamespace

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


#: Characters per line of a node label: longer spec names wrap at word boundaries.
LABEL_CHARS = 15
#: Font sizes (points) of node labels, edge weights and footer, and title, at full scale.
NODE_FONT, EDGE_FONT, TITLE_FONT = 8.0, 7.0, 10.0
#: Inches (at full scale) between two node circles, around the drawing, and inside a circle around its label.
NODE_GAP, MARGIN, LABEL_PAD = 0.45, 0.15, 0.06
#: Bends tried for an edge (arc3 ``rad``), smallest first: the first whose arc clears every other node is used.
BENDS = (0.08, -0.08, 0.2, -0.2, 0.35, -0.35, 0.5, -0.5, 0.7, -0.7, 0.9, -0.9)
_T = np.linspace(0.0, 1.0, 41)[:, None]  # parameters at which arcs are sampled


def _node_label(name, weight=None) -> str:
    """A node's label: its name wrapped at `LABEL_CHARS` characters, then its eq. 2 weight if given."""
    text = textwrap.fill(str(name), LABEL_CHARS) or str(name)
    return text if weight is None else f"{text}\n(w={weight})"


def _text_sizes(fig, texts, size: float) -> np.ndarray:
    """(k, 2): width and height in inches of each text at font ``size``, as ``fig``'s renderer draws it."""
    renderer = fig.canvas.get_renderer()
    out = []
    for s in texts:
        t = fig.text(0, 0, s, fontsize=size, ha="center", va="center", multialignment="center")
        box = t.get_window_extent(renderer)
        t.remove()
        out.append((box.width / fig.dpi, box.height / fig.dpi))
    return np.array(out, dtype=float).reshape(-1, 2)


def _arcs(p, q, rads) -> np.ndarray:
    """(len(rads), len(_T), 2): points along matplotlib's ``arc3`` curve from p to q for each bend."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = q - p
    control = (p + q) / 2 + np.asarray(rads, float)[:, None] * np.array([d[1], -d[0]])  # arc3's control point
    t = _T[None]
    return (1 - t) ** 2 * p + 2 * (1 - t) * t * control[:, None, :] + t ** 2 * q


def _bend(edge, pos: dict, clearance: float) -> float:
    """The smallest bend in `BENDS` whose arc keeps ``clearance`` from every node but the edge's own
    (the arc with the most room when none does)."""
    others = np.array([xy for node, xy in pos.items() if node not in edge], dtype=float).reshape(-1, 2)
    if not len(others):
        return BENDS[0]
    points = _arcs(pos[edge[0]], pos[edge[1]], BENDS)
    room = np.linalg.norm(points[:, :, None, :] - others[None, None], axis=-1).min(axis=(1, 2))
    clear = np.flatnonzero(room >= clearance)
    return BENDS[int(clear[0]) if len(clear) else int(room.argmax())]


def _crowded(centers, sizes, curves, owner, nodes, radius: float) -> bool:
    """Whether edge labels (boxes ``sizes`` at ``centers``) would collide: with each other, with a node
    (circles of ``radius`` at ``nodes``), or with another edge's arc (``curves``; label k is on ``owner[k]``)."""
    half = sizes / 2 + 0.02
    overlap = (np.abs(centers[:, None] - centers[None]) < half[:, None] + half[None]).all(axis=-1)
    np.fill_diagonal(overlap, False)
    nearest = np.clip(nodes[None], centers[:, None] - half[:, None], centers[:, None] + half[:, None])
    on_node = np.linalg.norm(nearest - nodes[None], axis=-1) < radius
    inside = (np.abs(curves[None] - centers[:, None, None]) < half[:, None, None]).all(axis=-1).any(axis=-1)
    inside[np.arange(len(owner)), owner] = False  # a label sits on its own arc
    return bool(overlap.any() or on_node.any() or inside.any())


def _columns(items: list[str], widths: np.ndarray, room: float, gap: float = 0.25) -> list[list[str]]:
    """``items`` in column-major order over as many columns as fit in ``room`` inches."""
    cols = max(1, int((room + gap) // (widths.max() + gap)))
    rows = -(-len(items) // cols)
    return [items[k:k + rows] for k in range(0, len(items), rows)]


def _layout(fig, g, labels, edge_labels, decimals, highlight, highlight_label, node_size, pos, scale):
    """Where everything goes, in inches at full scale, with the texts measured at ``scale`` times their size
    (a text does not shrink exactly in proportion): nodes, bends, edge labels or the footer listing them."""
    def measure(texts, size):
        return _text_sizes(fig, texts, size * scale) / scale

    nodes, edges = list(g.nodes), list(g.edges)
    radius = float(np.hypot(*measure([labels[v] for v in nodes], NODE_FONT).T).max(initial=0.2)) / 2
    radius = max(radius + LABEL_PAD, np.sqrt(node_size or 0.0) / 144)
    unit = layered_positions(g) if pos is None else pos
    missing = [v for v in nodes if v not in unit]
    if missing:
        raise ValueError(f"pos has no position for {missing}")
    xy = np.array([unit[v] for v in nodes], dtype=float).reshape(-1, 2)
    if len(nodes) > 1:
        closest = np.linalg.norm(xy[:, None] - xy[None], axis=-1)[np.triu_indices(len(nodes), 1)].min()
        if closest == 0:
            raise ValueError("two nodes have the same position; give every node its own place in pos")
        xy = xy * (2 * radius + NODE_GAP) / closest
    at = dict(zip(nodes, xy))
    bends = {e: _bend(e, at, radius + 0.1) for e in edges}
    curves = np.array([_arcs(at[u], at[v], [bends[(u, v)]])[0] for u, v in edges]).reshape(len(edges), len(_T), 2)
    weights = nx.get_edge_attributes(g, "weight") if edge_labels else {}
    labelled = [k for k, e in enumerate(edges) if e in weights]
    texts = [f"{weights[edges[k]]:.{decimals}f}" for k in labelled]
    mids, sizes = curves[labelled, len(_T) // 2].reshape(-1, 2), measure(texts, EDGE_FONT)
    on_edges = bool(texts) and (edge_labels is True or (edge_labels == "auto" and not _crowded(
        mids, sizes, curves, np.array(labelled, dtype=int), xy, radius)))
    # The drawing's extent in inches (at full scale): circles, arcs, labels on the edges.
    corners = [xy - radius, xy + radius, curves.reshape(-1, 2)] + ([mids - sizes / 2, mids + sizes / 2] if on_edges
                                                                   else [])
    lo, hi = np.vstack(corners).min(axis=0) - MARGIN, np.vstack(corners).max(axis=0) + MARGIN
    # Under it, the footer: the key of the dashed edges, then the edge weights by spec name.
    red = {tuple(e) for e in highlight} & set(edges)
    key = highlight_label if red and highlight_label else None
    key_size = measure([key], EDGE_FONT)[0] + [0.4, 0.0] if key else np.zeros(2)
    items = [] if on_edges or not texts else [f"{u} \u2192 {v}  {w:.{decimals}f}" for (u, v), w in
                                              sorted(((edges[k], weights[edges[k]]) for k in labelled),
                                                     key=lambda kv: -kv[1])]
    header = "edge weights (better \u2192 worse):"
    columns, column_sizes, line = [], np.zeros((0, 2)), 0.0
    if items:
        head = measure([header], EDGE_FONT)[0]
        columns = _columns(items, measure(items, EDGE_FONT)[:, 0], max(hi[0] - lo[0] - 2 * MARGIN, head[0]))
        column_sizes, line = measure(["\n".join(c) for c in columns], EDGE_FONT), head[1]
    list_size = np.array([column_sizes[:, 0].sum() + 0.25 * (len(columns) - 1), line + column_sizes[:, 1].max()]) \
        if items else np.zeros(2)
    footer = np.array([max(key_size[0], list_size[0]), key_size[1] + list_size[1] + 0.08 * (bool(key) and bool(items))])
    center_x = (lo[0] + hi[0]) / 2
    top = lo[1]  # the footer hangs under the drawing
    lo = np.array([min(lo[0], center_x - footer[0] / 2 - MARGIN), lo[1] - footer[1] - MARGIN * (footer[1] > 0)])
    hi = np.array([max(hi[0], center_x + footer[0] / 2 + MARGIN), hi[1]])
    return SimpleNamespace(radius=radius, at=at, edges=edges, bends=bends, on_edges=on_edges, labelled=labelled,
                           texts=texts, mids=mids, red=red, key=key, key_size=key_size, items=items, header=header,
                           columns=columns, column_sizes=column_sizes, line=line, list_size=list_size,
                           center_x=center_x, top=top, lo=lo, hi=hi, need=hi - lo)


def draw_dag(graph: PerformanceGraph | nx.DiGraph, ax=None, title: str | None = None,
             edge_labels: bool | str = "auto", node_weights: bool = True, decimals: int = 2,
             highlight: Sequence[tuple[str, str]] = (), node_size: float | None = None, pos: dict | None = None,
             highlight_label: str | None = None):
    """Draw a performance graph in the paper's style: circled specs, arrows from better to worse,
    sized from its labels so that nothing overlaps.

    Long names wrap at `LABEL_CHARS` characters; every circle fits the largest label; nodes are
    spaced by `NODE_GAP`; an edge whose straight line would pass a node bends around it; the drawing's
    extent (bent arcs included) sets the figure size. With ``ax`` given, the whole drawing (fonts
    too) shrinks to fit the axes when it is smaller. Artists carry gids (``node:NAME``,
    ``label:NAME``, ``edge:U->V``, ``weight:U->V``, ``edge-list``, ``key``) for checks.

    Parameters
    ----------
    graph : PerformanceGraph or networkx.DiGraph
        The DAG; a DiGraph's edges may carry a ``weight``.
    ax : matplotlib Axes, optional
        Where to draw; default a new figure of the drawing's size.
    title : str, optional
        Wrapped to the figure's width when the figure is new.
    edge_labels : bool or "auto" or "list"
        Show edge weights (rounded to ``decimals``): on the edges (True), listed by spec name under
        the drawing ("list"), or on the edges unless two labels, a label and a node or a label and
        another edge would collide, then listed ("auto"); False: none.
    node_weights : bool
        Write each node's eq. 2 weight under its name (PerformanceGraph only).
    highlight : sequence of (u, v)
        Edges drawn dashed red (e.g. edges missing from a reference graph).
    node_size : float, optional
        Smallest node area in points^2 (a circle of diameter sqrt(node_size) points); default: the labels'.
    pos : dict, optional
        Node -> (x, y); default `layered_positions` (roots on top). Pass one when a layered
        layout would hide a transitive edge behind a path (e.g. the paper's triangles); it is
        scaled uniformly so that the closest two nodes are `NODE_GAP` apart.
    highlight_label : str, optional
        What a dashed red edge means, written as a key under the drawing (when one is drawn).

    Returns
    -------
    matplotlib Axes
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, FancyArrowPatch

    if edge_labels not in (True, False, "auto", "list"):
        raise ValueError(f"edge_labels must be True, False, 'auto' or 'list', got {edge_labels!r}")
    if isinstance(graph, PerformanceGraph):
        g = graph.to_networkx()
        labels = {s: _node_label(s, int(w) if node_weights else None) for s, w in zip(graph.specs, graph.weights)}
    else:
        g = graph
        labels = {s: _node_label(s) for s in g.nodes}
    fig = plt.figure() if ax is None else ax.figure
    lay = _layout(fig, g, labels, edge_labels, decimals, highlight, highlight_label, node_size, pos, 1.0)
    scale = 1.0
    if ax is None:
        room = lay.need
        if title:
            width = _text_sizes(fig, [title], TITLE_FONT)[0, 0]
            if width > room[0]:
                title = textwrap.fill(title, max(20, int(0.9 * len(title) * room[0] / width)))
        band = _text_sizes(fig, [title], TITLE_FONT)[0, 1] + 0.2 if title else 0.0
        fig.set_size_inches(room[0], room[1] + band)
        ax = fig.add_axes((0.0, 0.0, 1.0, room[1] / (room[1] + band)))
    else:  # shrink the drawing, fonts too, until it fits the axes
        box = ax.get_position()
        room = np.array([box.width * fig.get_figwidth(), box.height * fig.get_figheight()])
        for _ in range(4):
            if (lay.need * scale <= room * 1.001).all():
                break
            scale *= 0.98 * float(min(room / (lay.need * scale)))
            lay = _layout(fig, g, labels, edge_labels, decimals, highlight, highlight_label, node_size, pos, scale)
    middle = (lay.lo + lay.hi) / 2
    ax.set_xlim(middle[0] - room[0] / scale / 2, middle[0] + room[0] / scale / 2)
    ax.set_ylim(middle[1] - room[1] / scale / 2, middle[1] + room[1] / scale / 2)
    ax.set_aspect("equal", adjustable="datalim")
    points, small = 72 * scale, EDGE_FONT * scale  # points per data unit (an inch at full scale)
    for v, (x, y) in lay.at.items():
        ax.add_patch(Circle((x, y), lay.radius, facecolor=NODE_COLOR, edgecolor=EDGE_COLOR, lw=1.5 * scale, zorder=2,
                            gid=f"node:{v}"))
        ax.text(x, y, labels[v], ha="center", va="center", multialignment="center", fontsize=NODE_FONT * scale,
                zorder=3, gid=f"label:{v}")
    for u, v in lay.edges:
        dashed = (u, v) in lay.red
        ax.add_patch(FancyArrowPatch(lay.at[u], lay.at[v], connectionstyle=f"arc3,rad={lay.bends[(u, v)]}",
                                     arrowstyle="-|>", mutation_scale=12 * scale, shrinkA=lay.radius * points,
                                     shrinkB=lay.radius * points + 1, color="crimson" if dashed else EDGE_COLOR,
                                     ls="--" if dashed else "-", lw=1.2 * scale, zorder=1, gid=f"edge:{u}->{v}"))
    if lay.on_edges:
        for k, text, (x, y) in zip(lay.labelled, lay.texts, lay.mids):
            ax.text(x, y, text, ha="center", va="center", fontsize=small, zorder=4,
                    bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none"),
                    gid="weight:{}->{}".format(*lay.edges[k]))
    y = lay.top  # the footer hangs under the drawing
    if lay.key:
        x = lay.center_x - lay.key_size[0] / 2
        ax.add_line(Line2D([x, x + 0.3], [y - lay.key_size[1] / 2] * 2, color="crimson", ls="--", lw=1.2 * scale,
                           gid="key"))
        ax.text(x + 0.4, y - lay.key_size[1] / 2, lay.key, ha="left", va="center", fontsize=small, gid="key")
        y -= lay.key_size[1] + 0.08
    if lay.items:
        x = lay.center_x - lay.list_size[0] / 2
        ax.text(x, y, lay.header, ha="left", va="top", fontsize=small, gid="edge-list")
        for column, (w, _) in zip(lay.columns, lay.column_sizes):
            ax.text(x, y - lay.line, "\n".join(column), ha="left", va="top", fontsize=small, gid="edge-list")
            x += w + 0.25
    if title:
        ax.set_title(title, fontsize=TITLE_FONT)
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
              hatched: Sequence[str] = (), legend_outside: bool = True, points: dict | None = None):
    """Grouped bars: one group per entry of ``groups``, one bar per series (optional error bars;
    ``colors`` maps a series to its colour, so a quantity keeps its colour across panels). Series named
    in ``hatched`` (e.g. the paper's values) are drawn as hatched outlines, so they do not read as ours;
    ``legend_outside`` puts the legend right of the axes, off the data. ``points`` maps a series to
    one list of values per group (e.g. per seed), drawn as dots on its bar, spread sideways."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(groups))
    dots_label = "per seed"  # one legend entry for all the dots
    for k, (name, vals) in enumerate(series.items()):
        yerr = None if errors is None else errors.get(name)
        color = (colors or {}).get(name)
        style = {"facecolor": "none", "edgecolor": color or "0.3", "hatch": "///", "lw": 1.0} if name in hatched \
            else {"color": color}
        centre = x + (k - (len(series) - 1) / 2) * width
        ax.bar(centre, vals, width, label=name, yerr=yerr, capsize=3, **style)
        for at, values in zip(centre, (points or {}).get(name, ())):
            spread = np.linspace(-0.25, 0.25, len(values)) * width if len(values) > 1 else np.zeros(1)
            ax.plot(at + spread, values, "o", ms=3.5, mfc="white", mec="k", mew=0.8, zorder=4, label=dots_label)
            dots_label = None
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
                    linestyles: dict[str, str] | None = None, labels: dict[str, str] | None = None):
    """Success vs training steps: per curve, the mean over seeds (line), its 95% t-interval over seeds
    (band, clipped to [0, 1]; only from `stats.MIN_SEEDS` seeds, as for a metrics row) and each seed (thin
    line). ``curves[key] = (steps (P,), rates (seeds, P))``; ``colors`` / ``linestyles`` map a key to its
    colour (the method's) and line style (e.g. the algorithm's), ``labels`` to its legend name (default: the key)."""
    from .stats import MIN_SEEDS, rate_interval

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.5))
    for name, (steps, rates) in curves.items():
        rates = np.atleast_2d(np.asarray(rates, dtype=float))
        if rates.shape[1] != len(steps):
            raise ValueError(f"{name}: {rates.shape[1]} rates per seed for {len(steps)} steps")
        color = (colors or {}).get(name)
        per_step = [rate_interval(col) for col in rates.T]
        mean = np.array([m for m, _ in per_step])
        n, band = len(rates), len(rates) >= MIN_SEEDS
        shown = (labels or {}).get(name, name)
        label = (f"{shown} (1 seed)" if n == 1 else f"{shown} (mean of {n} seeds, 95% band)" if band
                 else f"{shown} (mean of {n} seeds; no band below {MIN_SEEDS})")
        (line,) = ax.plot(steps, mean, marker="o", ms=3, lw=1.8, color=color, ls=(linestyles or {}).get(name, "-"),
                          label=label)
        if band:
            ax.fill_between(steps, [ci[0] for _, ci in per_step], [ci[1] for _, ci in per_step],
                            color=line.get_color(), alpha=0.2, lw=0)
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

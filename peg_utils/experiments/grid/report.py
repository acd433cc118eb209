"""Figures and tables of notebook 01: one colour and line style per method in every figure (its generated
text is `discussion`)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils.plotting import METHOD_COLORS

#: Display name, colour (the package's method colours) and line style of every method and control.
STYLE = {
    "peglearn": ("PeGLearn DAG", METHOD_COLORS["PeGLearn"], "-"),
    "manual": ("user DAG", METHOD_COLORS["user DAG"], "--"),
    "maxent": ("MaxEnt IRL", METHOD_COLORS["MaxEnt IRL"], "-."),
    "mce": ("MCE IRL", METHOD_COLORS["MCE IRL"], ":"),
    "goal only": ("goal only (no demos)", METHOD_COLORS["goal only"], "-"),
    "maxent (γ=1)": ("MaxEnt IRL, γ = 1", "#98df8a", "-."),
    "mce (γ=1)": ("MCE IRL, γ = 1", "#ff9896", ":"),
}
UNVISITED = "#d9d9d9"  # reward-map colour of cells no demonstration visited
#: Marker per method in line plots, so two methods with equal values stay apart (filled vs hollow).
MARKERS = {"peglearn": ("o", True), "manual": ("s", False), "maxent": ("^", True), "mce": ("v", True),
           "goal only": ("D", True)}
SPEC_LEGEND = "φ1: avoid obstacles · φ2: reach the goal · φ3: reach it within T_goal steps"


def name(method: str) -> str:
    """The display name of ``method``."""
    return STYLE[method][0]


def _mark_cells(ax, env):
    """Obstacles (x), start (S) and goal (G) on a map drawn with row 0 on top."""
    n = env.size
    for r, c in env.obstacles:
        ax.text(c + 0.5, n - r - 0.5, "x", ha="center", va="center", color="black", fontsize=9)
    for s, label in ((env.start, "S"), (env.goal, "G")):
        r, c = env.cell(s)
        ax.text(c + 0.5, n - r - 0.5, label, ha="center", va="center", color="black", fontsize=9,
                fontweight="bold")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_reward_maps(rewards_by_size: dict, envs: dict, visited: dict):
    """Reward maps, one row per grid size and one column per method, each map divided by its own
    max |reward| so that one diverging colour scale serves every panel. Cells no demonstration
    visited are grey for the DAG methods (LfD-STL gives them no reward); IRL learns a value for
    every cell."""
    import matplotlib.pyplot as plt
    sizes = list(rewards_by_size)
    methods = list(next(iter(rewards_by_size.values())))
    fig, axes = plt.subplots(len(sizes), len(methods), figsize=(2.6 * len(methods) + 1, 2.6 * len(sizes)),
                             squeeze=False, constrained_layout=True)
    cmap = plt.get_cmap("RdBu_r").copy()
    cmap.set_bad(UNVISITED)
    for i, n in enumerate(sizes):
        for j, method in enumerate(methods):
            ax, values = axes[i, j], np.asarray(rewards_by_size[n][method].values, dtype=float)
            scaled = values / max(np.abs(values).max(), 1e-12)
            if method in ("peglearn", "manual"):
                scaled = np.where(visited[n], scaled, np.nan)
            im = ax.imshow(np.flipud(scaled.reshape(n, n)), origin="lower", extent=(0, n, 0, n),
                           cmap=cmap, vmin=-1, vmax=1)
            ax.set_title(f"{n}x{n}: {name(method)}", fontsize=9)
            _mark_cells(ax, envs[n])
    bar = fig.colorbar(im, ax=axes, shrink=0.6, label="reward / max |reward| of the map")
    bar.ax.tick_params(labelsize=8)
    fig.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=UNVISITED)], loc="outside lower center", fontsize=8,
               labels=["no demonstration visited (DAG methods: reward 0)"], frameon=False)
    return fig


def plot_dags(graphs: dict):
    """The learned DAG of every grid next to the user's DAG (one panel each), with the specs' legend and
    what an edge means in each (a learned edge's weight is a measured difference; a user's edge has none)."""
    import matplotlib.pyplot as plt

    from peg_utils.plotting import draw_dag

    fig, axes = plt.subplots(1, len(graphs), figsize=(3.0 * len(graphs), 3.5), squeeze=False)
    for ax, (title, graph) in zip(axes[0], graphs.items()):
        draw_dag(graph, ax=ax, title=title, edge_labels=graph.score_range is not None)  # a user's edges: no weight
    fig.text(0.5, 0.095, SPEC_LEGEND, ha="center", fontsize=8)
    fig.text(0.5, 0.01, "learned: edge i → j, i was performed better than j, by the net mean difference of "
             "normalised robustness shown;\nuser: edge i → j, the user ranks i above j (no weight). Eq. 2 gives "
             "the spec at the top the highest weight in both.", ha="center", fontsize=7.5)
    fig.tight_layout(rect=(0, 0.15, 1, 1))
    return fig


def plot_success_bars(summary: pd.DataFrame, optimal: dict, methods, paper: dict | None = None,
                      title: str = ""):
    """Mean success per grid size and method with its 95% interval; the optimal policy's success as
    a labelled black line over each group, the paper's value as hollow markers; legend outside."""
    import matplotlib.pyplot as plt

    sizes = list(optimal)
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    width = 0.8 / len(methods)
    for k, method in enumerate(methods):
        g = summary[summary["method"] == method].set_index("size").loc[sizes]
        x = np.arange(len(sizes)) + (k - (len(methods) - 1) / 2) * width
        ax.bar(x, g["success"], width, color=STYLE[method][1], label=name(method),
               yerr=[g["success"] - g["ci_lo"], g["ci_hi"] - g["success"]], capsize=2,
               error_kw={"elinewidth": 1, "ecolor": "#333333"})
        for xi, value in zip(x, g["success"]):
            if value < 0.005:  # a bar of height 0 would not show: say it is there, and 0
                ax.text(xi, 0.01, "0", ha="center", va="bottom", fontsize=7, color=STYLE[method][1],
                        fontweight="bold")
        if paper and method in paper:
            ax.plot(x, [paper[method]] * len(sizes), "D", mfc="white", mec=STYLE[method][1], mew=1.5, ms=6,
                    label=f"paper, {name(method)}: {paper[method]:.2f} (size not stated)")
    for i, n in enumerate(sizes):
        ax.hlines(optimal[n], i - 0.45, i + 0.45, colors="black", lw=1.2, linestyles=(0, (4, 2)),
                  label="optimal policy (true dynamics), dashed" if i == 0 else None)
    ax.set_xticks(np.arange(len(sizes)), [f"{n}x{n}" for n in sizes])
    return _finish(fig, ax, title)


def plot_success_vs(summary: pd.DataFrame, x: str, optimal, methods, xlabel: str, title: str,
                    log2: bool = False, target: float | None = None):
    """Mean success (line, marker) and its 95% interval (error bar) against ``x`` per method, the
    methods side by side at each x so that no interval hides another (bands would merge into one);
    the optimal policy as a black line (a dict x -> value, or one number) and an optional target line."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    values = np.sort(summary[x].unique())
    step = np.diff(np.log2(values) if log2 else values).min() if len(values) > 1 else 1.0
    for k, method in enumerate(methods):
        g = summary[summary["method"] == method].sort_values(x)
        _, color, ls = STYLE[method]
        marker, filled = MARKERS.get(method, ("o", True))
        shift = (k - (len(methods) - 1) / 2) * 0.07 * step
        xs = g[x] * 2.0 ** shift if log2 else g[x] + shift
        ax.errorbar(xs, g["success"], yerr=[g["success"] - g["ci_lo"], g["ci_hi"] - g["success"]], fmt=ls,
                    marker=marker, color=color, label=name(method), lw=1.6, ms=4 if filled else 7,
                    mfc=color if filled else "none", mew=1.4, elinewidth=0.9, capsize=2)
    if isinstance(optimal, dict):
        ax.plot(list(optimal), list(optimal.values()), color="black", lw=1.2, label="optimal policy")
    else:
        ax.axhline(optimal, color="black", lw=1.2, label="optimal policy (mean over layouts)")
    if target is not None:
        ax.axhline(target, color="black", lw=0.8, ls=(0, (1, 3)), label="90% of the optimal policy")
    if log2:
        ax.set_xscale("log", base=2)
        ticks = sorted(summary[x].unique())
        ax.set_xticks(ticks, [str(int(t)) for t in ticks])
    ax.set_xlabel(xlabel)
    return _finish(fig, ax, title)


def _finish(fig, ax, title: str):
    """The success axis, the title and the legend outside the axes, shared by the success figures."""
    ax.set_ylabel("success rate (100 trials)")
    ax.set_ylim(0, 1.05)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def success_table(summary: pd.DataFrame, index=("method",), columns="size") -> pd.DataFrame:
    """Pivot of `summarize` output with cells "mean [lo, hi]" (two decimals)."""
    cells = summary.assign(cell=[f"{s:.2f} [{lo:.2f}, {hi:.2f}]" for s, lo, hi in
                                 zip(summary["success"], summary["ci_lo"], summary["ci_hi"])])
    return cells.pivot_table(index=list(index), columns=columns, values="cell", aggfunc="first", sort=False)


def _paths(ax, env, states_list):
    """Each demonstration's path as a thin white line (cell centres, row 0 on top)."""
    n = env.size
    for states in states_list:
        r, c = np.divmod(np.asarray(states), n)
        ax.plot(c + 0.5, n - r - 0.5, color="white", lw=0.8, alpha=0.8)


def plot_irl_by_p(irl_by_p: dict, demos_by_p: dict, sweep: pd.DataFrame):
    """Per slip probability (rows): the demonstrations' visit counts and the MaxEnt / MCE reward maps
    (each divided by its max |reward|) with the demonstrated paths, titled with each reward's success."""
    import matplotlib.pyplot as plt

    ps = list(irl_by_p)
    methods = list(next(iter(irl_by_p.values())))
    fig, axes = plt.subplots(len(ps), len(methods) + 1, figsize=(3.0 * (len(methods) + 1) + 1, 2.9 * len(ps)),
                             squeeze=False, constrained_layout=True)
    for i, p in enumerate(ps):
        d = demos_by_p[p]
        env, n = d.env, d.env.size
        visits = np.bincount(np.concatenate(d.states), minlength=env.n_states).astype(float)
        im0 = axes[i, 0].imshow(np.flipud(visits.reshape(n, n)), origin="lower", extent=(0, n, 0, n), cmap="Greys")
        axes[i, 0].set_title(f"p = {p}: visits of the {len(d.states)} demos\n"
                             f"({int(d.success.sum())} reach the goal)", fontsize=9)
        _mark_cells(axes[i, 0], env)
        for j, method in enumerate(methods, start=1):
            values = np.asarray(irl_by_p[p][method].values, dtype=float)
            im = axes[i, j].imshow(np.flipud((values / np.abs(values).max()).reshape(n, n)), origin="lower",
                                   extent=(0, n, 0, n), cmap="RdBu_r", vmin=-1, vmax=1)
            _paths(axes[i, j], env, d.states)
            _mark_cells(axes[i, j], env)
            success = summary_row(sweep, method, p=p)["success"]
            axes[i, j].set_title(f"p = {p}: {name(method)}\nsuccess {success:.2f}", fontsize=9)
    fig.colorbar(im0, ax=axes[:, 0], shrink=0.6, label="visits (all demos)")
    fig.colorbar(im, ax=axes[:, 1:], shrink=0.6, label="reward / max |reward| of the map")
    return fig


def summary_row(summary: pd.DataFrame, method: str, **where) -> pd.Series:
    """The row of a `summarize` table for ``method`` and the column values ``where`` (e.g. size=8, p=0.2)."""
    match = summary["method"] == method
    for column, value in where.items():
        match &= np.isclose(summary[column], value)
    return summary[match].iloc[0]

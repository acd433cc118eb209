"""Figures and tables of notebook 01: one colour and line style per method in every figure."""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.plotting import METHOD_COLORS

from . import experiment as ge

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
            success = _row(sweep, method, p=p)["success"]
            axes[i, j].set_title(f"p = {p}: {name(method)}\nsuccess {success:.2f}", fontsize=9)
    fig.colorbar(im0, ax=axes[:, 0], shrink=0.6, label="visits (all demos)")
    fig.colorbar(im, ax=axes[:, 1:], shrink=0.6, label="reward / max |reward| of the map")
    return fig


def _row(summary: pd.DataFrame, method: str, **where) -> pd.Series:
    """The row of a `summarize` table for ``method`` and the column values ``where`` (e.g. size=8, p=0.2)."""
    match = summary["method"] == method
    for column, value in where.items():
        match &= np.isclose(summary[column], value)
    return summary[match].iloc[0]


def _cell(summary: pd.DataFrame, size: int, method: str) -> str:
    """"0.80 [0.71, 0.88]" for one (size, method) of a `summarize` table."""
    s = _row(summary, method, size=size)
    return f"{s['success']:.2f} [{s['ci_lo']:.2f}, {s['ci_hi']:.2f}]"


def _per_size(summary: pd.DataFrame, method: str, sizes) -> str:
    return " / ".join(_cell(summary, n, method) for n in sizes)


def discussion(*, with_tv, no_tv, parity, optimal, m_star, ratio_text, agree, gap, ablation, spacing, sweep,
               optimal_p, fits, overhead, graphs, runtime, layouts, m_max, m_summary, target, margin,
               dilution) -> str:
    """The notebook's closing discussion as Markdown, every number formatted from the results; ``margin``:
    the parity margin of the verdicts (`rules.PARITY_MARGIN`)."""
    peg = paper.value(paper.GRID_SUCCESS)
    sizes = list(optimal)
    grids = " / ".join(f"{n}x{n}" for n in sizes)
    beaten = [f"{n}x{n}" for n in sizes if _row(with_tv, "goal only", size=n)["success"]
              >= max(_row(with_tv, m, size=n)["success"] for m in ("peglearn", "manual", "maxent", "mce"))]
    out = [f"All success rates: mean over {layouts} layouts, [95% interval over layouts], on {grids}.", ""]
    out.append(
        f"* **The headline caveat: the learner's terminal values carry much of the success.** With no "
        f"demonstrations at all, the goal-only control reaches {_per_size(with_tv, 'goal only', sizes)}; "
        + (f"it is at least as good as the best method on {', '.join(beaten)}. " if beaten else
           "it is below the best method on every size. ")
        + "Without the terminal values (learned rewards alone) the methods reach: "
        + "; ".join(f"{name(m)} {_per_size(no_tv, m, sizes)}" for m in ("peglearn", "manual", "maxent", "mce"))
        + ". Every comparison below is therefore a comparison of rewards *under this reconstruction* of "
          "LfD-STL's unpublished learner changes.")
    parts = []
    for _, d in parity.iterrows():
        n = int(d["size"])
        parts.append(f"{n}x{n}: {_cell(with_tv, n, 'peglearn')} vs {_cell(with_tv, n, 'manual')}, difference "
                     f"{d['difference']:+.2f} [{d['ci_lo']:+.2f}, {d['ci_hi']:+.2f}] → **{d['verdict']}**")
    out.append(f"* **PeGLearn vs the user DAG** (paper {peg['peglearn']:.2f} vs {peg['manual']:.2f} at p = 0.2; "
               f"rule: parity if the paired difference's interval lies inside ±{margin:.2f}). " + "; ".join(parts)
               + ". The optimal policy reaches "
               + " / ".join(f"{optimal[n]:.2f}" for n in sizes) + " (mean over layouts).")
    n_grids, n_user = len(graphs), int((graphs["matched"] + graphs["reversed"] + graphs["missing"]).iloc[0])
    counts = graphs["matched"].value_counts().sort_index(ascending=False)
    out.append(f"* **Similar graphs?** Of the user DAG's {n_user} edges the learned DAG has "
               + ", ".join(f"{int(k)} on {int(v)} grid{'s' * (v != 1)}" for k, v in counts.items())
               + f" ({int(graphs['matched'].sum())} of {n_user * n_grids} in all; {int(graphs['reversed'].sum())} "
               f"reversed, {int(graphs['extra'].sum())} extra); it orders the specs as the user's DAG on "
               f"{int(graphs['same ordering'].sum())} of {n_grids} grids, and the two DAGs rank the demonstrations "
               f"identically on {int(graphs['same demo ranking'].sum())} of {n_grids}. The learned DAGs put φ2 "
               "(reach the goal) at or near the top, because a safe demonstration that passes next to an obstacle "
               "scores 0 on φ1 (min d_obs − 1) but 1 on φ2.")
    out.append("* **Same policies?** Share of optimally reachable cells where the PeGLearn and user-DAG policies "
               "(same layout and seed) choose the same action: "
               + " / ".join(f"{agree.loc[n, 'PeGLearn vs user DAG']:.2f}" for n in sizes)
               + "; two user-DAG policies that differ only in their seed agree on "
               + " / ".join(f"{agree.loc[n, 'user DAG, seed i vs i+1']:.2f}" for n in sizes)
               + ", and each DAG's policy agrees with the optimal one on "
               + " / ".join(f"{agree.loc[n, 'PeGLearn vs optimal']:.2f}" for n in sizes) + " (PeGLearn) and "
               + " / ".join(f"{agree.loc[n, 'user DAG vs optimal']:.2f}" for n in sizes) + " (user DAG). "
               + _agreement_verdict(gap, margin))
    stars = ", ".join(f"{name(k)} {v if v is not None else f'> {m_max}'}" for k, v in m_star.items())
    out.append(f"* **Demonstrations needed (8x8)**, m* by the rule written before the runs: {stars}; "
               f"m*(PeGLearn) / m*(best IRL) = {ratio_text} (the claim, 'at least "
               f"{paper.FEWER_DEMOS_THAN_IRL.value} times fewer', needs at most "
               f"{1 / paper.FEWER_DEMOS_THAN_IRL.value:g} "
               "over the whole interval). " + _m_curves(m_summary, target) + " "
               + _dilution_text(dilution, m_summary))
    main_d = ablation.loc["(a) main"]
    lines = "; ".join(f"{v}: {r['peglearn']:.2f} vs {r['manual']:.2f}, difference {r['difference']:+.2f} "
                      f"[{r['ci_lo']:+.2f}, {r['ci_hi']:+.2f}]" for v, r in ablation.iterrows())
    sp = spacing.groupby("method").mean(numeric_only=True)
    out.append(f"* **15x15, PeGLearn vs user DAG** (main difference {main_d['difference']:+.2f}). Ablation: {lines}. "
               f"The DAGs order the demonstrations alike but space them differently: successful demonstrations "
               f"score {sp.loc['peglearn', 'mean r, reached the goal']:.2f} (PeGLearn) vs "
               f"{sp.loc['manual', 'mean r, reached the goal']:.2f} (user DAG), failed ones "
               f"{sp.loc['peglearn', 'mean r, did not']:.2f} vs {sp.loc['manual', 'mean r, did not']:.2f}, and "
               f"M = max |R| is {sp.loc['peglearn', 'max |R| (= M)']:.2f} vs {sp.loc['manual', 'max |R| (= M)']:.2f}: "
               "the goal's value M / (1 − γ) is set by the failures for both, and the rewards along successful paths "
               "are a different fraction of it. "
               + _ablation_verdict(ablation, margin))
    ps = sorted(sweep["p"].unique())
    sw = {m: " / ".join(f"{_row(sweep, m, p=p)['success']:.2f}" for p in ps)
          for m in ("peglearn", "manual", "maxent", "mce")}
    out.append(f"* **Success vs p (8x8, layout 0; p = {' / '.join(f'{p:g}' for p in ps)}).** "
               + "; ".join(f"{name(m)} {v}" for m, v in sw.items()) + "; the optimal policy "
               + " / ".join(f"{optimal_p[p]:.2f}" for p in ps) + ".")
    ok, bad = fits[fits["converged"]], fits[~fits["converged"]]
    flagged = "; ".join(f"{r['method']} on {r['size']}x{r['size']} layout {r['layout']} (m = {r['m']}): residual "
                        f"{r['grad_max']:.2g}, gap {r['gap_l1']:.2f}" for _, r in bad.iterrows())
    out.append(f"* **IRL fits.** {len(ok)} of {len(fits)} IRL fits reached the residual tolerance 1e-4; the largest "
               f"L1 feature-matching gap among them (the L2 penalty's pull) is {ok['gap_l1'].max():.2f} visits. "
               + (f"Not converged (flagged, kept in the tables): {flagged}. " if len(bad) else "")
               + "At p = 0.1 vs 0.2 the converged fits give MaxEnt "
               + " vs ".join(f"{_row(sweep, 'maxent', p=p)['success']:.2f}" for p in (0.1, 0.2)) + " and MCE "
               + " vs ".join(f"{_row(sweep, 'mce', p=p)['success']:.2f}" for p in (0.1, 0.2))
               + " (section 8 draws both rewards).")
    out.append(f"* **Run time.** PeGLearn adds at most {1000 * max(overhead.values()):.1f} ms to reward inference "
               f"over the user DAG (paper: within {paper.GRID_OVERHEAD_SECONDS.value:g} s; a bound that cannot bind "
               "at this scale). IRL fits took up to {fits['seconds'].max():.1f} s. The "
               f"whole notebook ran in {runtime / 60:.1f} min.")
    return "\n".join(out)


def _ablation_verdict(ablation: pd.DataFrame, margin: float) -> str:
    """One sentence on what the 15x15 ablation isolates, from its intervals (inside +-margin = no difference)."""
    def small(v):
        r = ablation.loc[v]
        return r["ci_lo"] > -margin and r["ci_hi"] < margin
    main, rescaled, longer = (ablation.loc[v] for v in ablation.index)
    text = []
    if small(ablation.index[1]) and not small(ablation.index[0]):
        text.append(f"With the scores rescaled, the difference's interval lies inside ±{margin:.2f}: the two DAGs "
                    "differ through the spacing of their demonstration scores against M, not through their order.")
    elif small(ablation.index[1]):
        text.append(f"With the scores rescaled the difference stays inside ±{margin:.2f}, as it already was.")
    else:
        text.append(f"Rescaling the scores does not bring the difference inside ±{margin:.2f}.")
    both = rescaled["peglearn"] - main["peglearn"], rescaled["manual"] - main["manual"]
    more = longer["peglearn"] - main["peglearn"], longer["manual"] - main["manual"]
    text.append(f"Rescaling changes the success by {both[0]:+.2f} (PeGLearn) and {both[1]:+.2f} (user DAG); twice "
                f"the episodes by {more[0]:+.2f} and {more[1]:+.2f}.")
    return " ".join(text)


def _agreement_verdict(gap: pd.DataFrame, margin: float) -> str:
    """What the agreement gap (`rules.agreement_gap`) says per size, by its parity verdicts."""
    parts = [f"{n}x{n} {g['gap']:+.2f} [{g['ci_lo']:+.2f}, {g['ci_hi']:+.2f}] → {g['verdict']}"
             if g["verdict"] != "missing" else f"{n}x{n}: one seed, no reference" for n, g in gap.iterrows()]
    verdicts = set(gap["verdict"])
    reading = ("the two DAGs' policies are as alike as two training seeds of one DAG: 'the same policies' up to the "
               "learner's own seed-to-seed variation, not action for action" if verdicts == {"consistent"} else
               "on no size do they differ from it beyond the margin; where the interval is wider than the margin, "
               "more layouts would decide" if "differs" not in verdicts else
               "on some size they differ beyond the margin")
    return (f"Their agreement minus the seed-to-seed one (paired by layout; parity within ±{margin:.2f}): "
            + "; ".join(parts) + f": {reading}.")


def reward_dilution(demos: dict, m_values, method: str = "peglearn") -> pd.DataFrame:
    """LfD-STL's reward table per m, mean over the layouts of ``demos`` (layout -> GridDemos): the share of
    the first m demonstrations reaching the goal, M = max |R|, and on the optimally reachable cells the share
    with R < 0 and their mean R / M (a cell's reward averages all its visits, failed ones included)."""
    rows = []
    for k, d in demos.items():
        best = ge.optimal_policy(d.env)
        cells = ge.reachable(d.env, best)
        for m in m_values:
            sub = d.first(m)
            values = ge.lfdstl_rewards(sub, method).values
            top = float(np.abs(values).max())
            rows.append({"layout": k, "m": m, "demos reaching the goal": float(sub.success.mean()), "M = max |R|": top,
                         "reachable cells with R < 0": float((values[cells] < 0).mean()),
                         "mean R / M on reachable cells": float(values[cells].mean() / top)})
    return pd.DataFrame(rows).groupby("m").mean(numeric_only=True).drop(columns="layout")


def _dilution_text(dilution: pd.DataFrame, m_summary: pd.DataFrame) -> str:
    """The reward table's drift with m (`reward_dilution`), first m against last."""
    a, b = dilution.iloc[0], dilution.iloc[-1]
    ma, mb = dilution.index[0], dilution.index[-1]
    return (f"From m = {ma} to {mb} the share of the demonstrations that reach the goal goes from "
            f"{a['demos reaching the goal']:.2f} to {b['demos reaching the goal']:.2f}; on the optimally reachable "
            f"cells the share with a negative PeGLearn reward goes from {a['reachable cells with R < 0']:.2f} to "
            f"{b['reachable cells with R < 0']:.2f} and their mean reward from "
            f"{a['mean R / M on reachable cells']:.3f} to {b['mean R / M on reachable cells']:.3f} of M, while M goes "
            f"from {a['M = max |R|']:.2f} to "
            f"{b['M = max |R|']:.2f}: each cell's reward is the mean over all its visits, so more failed "
            "demonstrations crossing the good routes dilute them, while the goal's terminal value M / (1 − γ) "
            "stays. Over the same m, success goes from "
            + "; ".join(f"{name(meth)} {g.loc[ma, 'success']:.2f} to {g.loc[mb, 'success']:.2f}"
                        for meth, g in ((meth, m_summary[m_summary["method"] == meth].set_index("m"))
                                        for meth in ("peglearn", "manual", "maxent", "mce")))
            + " (IRL's rewards do not average demonstration scores).")


def _m_curves(m_summary: pd.DataFrame, target: float) -> str:
    """How flat the success-vs-m curves are and how often their intervals straddle the target."""
    parts = []
    for method, g in m_summary.groupby("method", sort=False):
        g = g.sort_values("m")
        straddle = int(((g["ci_lo"] <= target) & (g["ci_hi"] >= target)).sum())
        parts.append(f"{name(method)} {g['success'].min():.2f}–{g['success'].max():.2f} (its interval contains the "
                     f"target at {straddle} of {len(g)} m)")
    return ("How firm m* is: over m the mean success ranges " + "; ".join(parts)
            + f", around a target of {target:.2f}.")

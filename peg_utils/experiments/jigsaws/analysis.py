"""Performance graphs from JIGSAWS Likert ratings: per-level graphs, mean tables, the bootstrap
summaries over trials, eps sensitivity and the comparison with a reference (the paper's) edge set.

A trial is a demonstration and the six GRS elements are its scores, so a group's graph is
`learn_graph` (Alg. 1 + Alg. 2) on that group's rows of ``CRITERIA``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import networkx as nx
import numpy as np
import pandas as pd

from peg_utils.analysis import compare_edges
from peg_utils.io import select_config
from peg_utils.peglearn import PerformanceGraph, _mean_graph, learn_graph, reduce_graph
from peg_utils.score_input import as_score_matrix, check_eps

from .data import CRITERIA, SKILLS

#: The groups of the paper's figure: each self-proclaimed level, then all surgeons together.
GROUPS = (*SKILLS, "all")

#: eps used by the notebook. Ratings are integers, so every local graph (Alg. 1) is the same for
#: any eps in [0, 1]; Alg. 2 then thresholds mean differences, which are multiples of 1/n for a
#: group of n trials (n = 8..39 here). eps = 0 keeps every non-zero mean difference in every group
#: alike (any eps <= 1/39 gives identical graphs); a larger eps would drop one-vote differences
#: in big groups but not in small ones. The bootstrap, not eps, then says which edges to trust.
EPS = 0.0


#: The eps sweep of notebook 05's sensitivity figure: 0 to 1 in steps of `EPS_STEP`.
EPS_STEP = 0.0025
EPS_SWEEP = np.round(np.arange(0.0, 1.0 + EPS_STEP / 2, EPS_STEP), 4)
#: A count of reproduced paper edges is read as fragile when fewer than this share of the bootstrap
#: resamples reproduce at least as many (`fragility_text`): then most resamples lose an edge.
FRAGILE_BELOW = 0.5
#: Bootstrap frequencies at which `bootstrap_summary` counts an edge as recurring.
STABLE_FREQUENCIES = (0.95, 0.80)


@dataclass(frozen=True)
class Config:
    """Everything notebook 05 sets, recorded in metrics.json."""

    n_boot: int                     # trial-bootstrap resamples per graph
    seed: int = 2024                # seed of the bootstrap
    eps: float = EPS


CONFIGS = {"fast": Config(n_boot=1_000), "full": Config(n_boot=10_000)}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast" or "full"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)


def level_groups(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Rows of each skill level (E, I, N) and of all trials ("all"); raises if a level is empty."""
    out = {}
    for level in SKILLS:
        rows = df[df["skill"] == level]
        if rows.empty:
            raise ValueError(f"no trials of skill level {level!r} in {df.attrs.get('source', 'the table')}")
        out[level] = rows
    out["all"] = df
    return out


def level_graphs(df: pd.DataFrame, eps: float = EPS) -> dict[str, PerformanceGraph]:
    """`learn_graph` on the six criteria of each group in `GROUPS`."""
    return {g: learn_graph(rows[list(CRITERIA)], eps) for g, rows in level_groups(df).items()}


def mean_table(df: pd.DataFrame) -> pd.DataFrame:
    """Mean rating per criterion (and GRS total) for each group, with its number of trials ``n``."""
    rows = {g: {"n": len(r), **r[[*CRITERIA, "grs_total"]].mean().to_dict()}
            for g, r in level_groups(df).items()}
    table = pd.DataFrame.from_dict(rows, orient="index")
    table["n"] = table["n"].astype(int)
    return table


def comparison_table(learned: Mapping, reference: Mapping) -> pd.DataFrame:
    """`compare_edges` per group (keys of ``reference``) plus a total row; counts only."""
    rows = {g: compare_edges(learned[g], reference[g]) for g in reference}
    table = pd.DataFrame.from_dict(rows, orient="index")
    counts = ["reference_edges", "learned_edges", "matched", "reversed", "missing", "extra"]
    table = table[counts]
    table.loc["total"] = table.sum()
    return table


def bootstrap_summary(boot: np.ndarray, graph: PerformanceGraph) -> dict:
    """How much of ``graph`` survives resampling: its edges, how many recur in at least each of
    `STABLE_FREQUENCIES` of the resamples, the least stable edge's frequency and the fraction of resamples giving
    exactly the same edge set."""
    freq = boot.mean(axis=0)
    mask = graph.adjacency > 0
    edge_freq = freq[mask]
    same = (boot == mask).all(axis=(1, 2)).mean()
    return {"edges": int(mask.sum()), **{f"freq>={f:.2f}": int((edge_freq >= f).sum()) for f in STABLE_FREQUENCIES},
            "min_edge_freq": float(edge_freq.min()) if edge_freq.size else float("nan"),
            "same_graph": float(same)}


def edge_frequency_table(graph: PerformanceGraph, boot: np.ndarray) -> pd.DataFrame:
    """One row per edge of ``graph``: its weight (net mean difference), how often the bootstrap
    finds it and how often it finds the reverse edge."""
    freq = boot.mean(axis=0)
    rows = [{"edge": f"{graph.specs[i]} -> {graph.specs[j]}", "weight": graph.adjacency[i, j],
             "freq": freq[i, j], "reverse_freq": freq[j, i]}
            for i, j in zip(*np.nonzero(graph.adjacency > 0))]
    return pd.DataFrame(rows, columns=["edge", "weight", "freq", "reverse_freq"]).sort_values("freq")


def frequency_digraph(graph: PerformanceGraph, boot: np.ndarray) -> nx.DiGraph:
    """``graph`` as a DiGraph whose edge weights are bootstrap frequencies (for `draw_dag`)."""
    freq = boot.mean(axis=0)
    out = nx.DiGraph()
    out.add_nodes_from(graph.specs)
    out.add_weighted_edges_from((graph.specs[i], graph.specs[j], float(freq[i, j]))
                                for i, j in zip(*np.nonzero(graph.adjacency > 0)))
    return out


def _edges_over_eps(Z, eps_grid: Iterable[float]) -> tuple[tuple[str, ...], list[np.ndarray]]:
    """The spec names and, for each eps of the grid, the (n, n) edge mask of `learn_graph(Z, eps)`: its mean graph
    reduced at that eps, as `learn_graph` computes them, without building each graph (its networkx DAG and
    weights, most of the time)."""
    arr, names = as_score_matrix(Z)
    return names, [reduce_graph(_mean_graph(arr, check_eps(e), names), e) > 0 for e in eps_grid]


def eps_sensitivity(Z, eps_grid: Iterable[float]) -> np.ndarray:
    """Number of edges of `learn_graph(Z, eps)` for each eps of the grid."""
    return np.array([edges.sum() for edges in _edges_over_eps(Z, eps_grid)[1]], dtype=int)


def matched_over_eps(df: pd.DataFrame, reference: Mapping, eps_grid: Iterable[float]) -> np.ndarray:
    """For each eps of the grid, the reference edges (group -> edges) that the groups' graphs at that eps match,
    summed over the reference's groups: `comparison_table`'s total "matched" of `level_graphs(df, eps)`."""
    eps_grid, groups = list(eps_grid), level_groups(df)
    total = np.zeros(len(eps_grid), dtype=int)
    for g in reference:
        names, masks = _edges_over_eps(groups[g][list(CRITERIA)], eps_grid)
        total += [compare_edges([(names[i], names[j]) for i, j in np.argwhere(mask)], reference[g])["matched"]
                  for mask in masks]
    return total


def vote_graph(graphs: Iterable[PerformanceGraph]) -> PerformanceGraph:
    """Alg. 2 (eps = 0) over other graphs' edges, each graph voting like one local graph with unit
    edge weights: an edge i -> j is kept when more graphs have i -> j than j -> i."""
    graphs = list(graphs)
    specs = graphs[0].specs
    if any(g.specs != specs for g in graphs):
        raise ValueError("vote_graph needs graphs over the same specs in the same order")
    votes = np.mean([(g.adjacency > 0).astype(float) for g in graphs], axis=0)
    return PerformanceGraph(specs, 0.0, votes, reduce_graph(votes, 0.0))


def extremes(graph) -> tuple[list[str], list[str]]:
    """(roots, sinks): the specs no other spec beats and the specs that beat no other spec."""
    g = graph.to_networkx() if isinstance(graph, PerformanceGraph) else graph
    return ([v for v in g.nodes if g.in_degree(v) == 0], [v for v in g.nodes if g.out_degree(v) == 0])


def hasse_diagram(graph, keep: Iterable[tuple[str, str]] = ()):
    """The transitive reduction of a DAG, for drawing (plus any ``keep`` edges of the graph).

    A PerformanceGraph stays one (same specs, eps, mean graph; eq. 2 weights are unchanged since
    ancestors are); a DiGraph stays a DiGraph with its edge attributes.
    """
    g = graph.to_networkx() if isinstance(graph, PerformanceGraph) else graph
    keep = {tuple(e) for e in keep if g.has_edge(*e)}
    edges = set(nx.transitive_reduction(g).edges()) | keep
    if not isinstance(graph, PerformanceGraph):
        out = nx.DiGraph()
        out.add_nodes_from(g.nodes(data=True))
        out.add_edges_from((u, v, g.edges[u, v]) for u, v in edges)
        return out
    index = {s: k for k, s in enumerate(graph.specs)}
    adjacency = np.zeros_like(graph.adjacency)
    for u, v in edges:
        adjacency[index[u], index[v]] = graph.adjacency[index[u], index[v]]
    return PerformanceGraph(graph.specs, graph.eps, graph.mean_graph, adjacency)


def edges_present(boot: np.ndarray, specs, edges: Iterable[tuple[str, str]]) -> np.ndarray:
    """How many of ``edges`` (by spec name) each bootstrap resample has, (n_boot,); ``boot`` is
    `analysis.bootstrap_edges(...).present`."""
    index = {s: k for k, s in enumerate(specs)}
    pairs = np.array([[index[u], index[v]] for u, v in edges], dtype=int).reshape(-1, 2)
    return boot[:, pairs[:, 0], pairs[:, 1]].sum(axis=1)


#: The six criteria's meanings, for figure captions.
CRITERIA_LEGEND = ("TR: respect for tissue · SNH: suture/needle handling · TM: time and motion · FO: flow of "
                   "operation · P: overall performance · Q: quality of final product")
#: How a pair of criteria compares in the paper's figure and in the learned graph, for `paper_edge_table`.
AGREEMENT = ("matched", "reversed", "missing", "extra")
#: What the learned graph has between the pair, per agreement: the edge itself, its reverse, or nothing.
OURS = {"matched": "same", "reversed": "reversed", "missing": "none", "extra": "same"}


def paper_edge_table(graph: PerformanceGraph, paper_edges: Iterable[tuple[str, str]],
                     boot: np.ndarray | None = None) -> pd.DataFrame:
    """One row per edge of the paper's graph or of ours: the edge (in the paper's direction, else ours),
    whether the paper and we have it (``ours``: same / reversed / none), the net mean difference of the
    ratings (its weight in the learned graph at eps = 0) and, given the bootstrap's ``present`` array,
    how often it finds the edge."""
    specs = list(graph.specs)
    net = graph.mean_graph - graph.mean_graph.T
    freq = boot.mean(axis=0) if boot is not None else np.full(net.shape, np.nan)
    found = compare_edges(graph, paper_edges)
    status = {edge: name for name in AGREEMENT for edge in found[f"{name}_list"]}
    rows = []
    for u, v in sorted(status, key=lambda e: (specs.index(e[0]), e[1])):
        i, j = specs.index(u), specs.index(v)
        rows.append({"edge": f"{u} -> {v}", "paper": "no" if status[u, v] == "extra" else "yes",
                     "ours": OURS[status[u, v]], "status": status[u, v], "mean difference": float(net[i, j]),
                     "bootstrap frequency": float(freq[i, j])})
    return pd.DataFrame(rows)


def plot_agreement(tables: Mapping[str, pd.DataFrame], specs, titles: Mapping[str, str]):
    """Per group, a criteria x criteria matrix: cell (row u, column v) is the pair's verdict for the edge
    u -> v (matched, reversed, missing, extra), so every disagreement with the paper shows at a glance."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    colors = {"matched": "#c7e9c0", "reversed": "#d62728", "missing": "#ff7f0e", "extra": "#9467bd"}
    cmap = ListedColormap(["white", *colors.values()])
    fig, axes = plt.subplots(1, len(tables), figsize=(3.3 * len(tables), 3.6), squeeze=False)
    index = {s: k for k, s in enumerate(specs)}
    for ax, (group, table) in zip(axes[0], tables.items()):
        grid = np.zeros((len(specs), len(specs)))
        for row in table.itertuples():
            u, v = (index[s] for s in row.edge.split(" -> "))
            grid[u, v] = 1 + AGREEMENT.index(row.status)
            if row.status != "matched":
                ax.text(v, u, row.status[0].upper(), ha="center", va="center", fontsize=9, fontweight="bold",
                        color="white")
        ax.imshow(grid, cmap=cmap, vmin=0, vmax=len(AGREEMENT))
        ax.set_xticks(range(len(specs)), specs, fontsize=8)
        ax.set_yticks(range(len(specs)), specs, fontsize=8)
        ax.set_xlabel("worse (v)")
        ax.set_ylabel("better (u)")
        ax.set_title(titles[group], fontsize=9)
        for spine in ax.spines.values():
            spine.set_visible(True)
    fig.legend(handles=[Patch(color=c, label=k) for k, c in colors.items()], loc="outside right center",
               title="edge u -> v", fontsize=8)
    fig.subplots_adjust(right=0.88, wspace=0.45)
    return fig


def criterion_ranks(means: pd.DataFrame, groups: Iterable[str] | None = None) -> pd.DataFrame:
    """Per group (row of `mean_table`; default all): each criterion's rank by mean rating, 1 = best, ties
    sharing the better rank."""
    rows = means if groups is None else means.loc[list(groups)]
    return rows[list(CRITERIA)].rank(axis=1, ascending=False, method="min").astype(int)


def best_on(means: pd.DataFrame, criteria: Iterable[str], groups: Iterable[str] = ("E", "I", "N"),
            top: int = 2) -> pd.Series:
    """Per group: whether every one of ``criteria`` ranks among its ``top`` best mean ratings (`criterion_ranks`)."""
    return (criterion_ranks(means, groups)[list(criteria)] <= top).all(axis=1)


def count_probabilities(matched_boot: Mapping[str, np.ndarray], comparison: pd.DataFrame) -> pd.DataFrame:
    """Per graph (and "total"): the paper's edges we reproduce (the point), the paper's count, and over
    the bootstrap resamples the mean count, P(count >= point) and P(every paper edge reproduced).

    A percentile interval of a count near its ceiling can lie below its own point (most resamples lose
    an edge the full data has), so the counts get these probabilities, which say how fragile the point
    is, instead of an interval; the rows are judged by equality of the counts."""
    rows = {}
    for key, counts in matched_boot.items():
        point, paper = int(comparison.loc[key, "matched"]), int(comparison.loc[key, "reference_edges"])
        counts = np.asarray(counts)
        rows[key] = {"point": point, "paper": paper, "bootstrap_mean": round(float(counts.mean()), 2),
                     "p_at_least_point": round(float((counts >= point).mean()), 3),
                     "p_all_paper_edges": round(float((counts >= paper).mean()), 3)}
    return pd.DataFrame(rows).T


def decisions(cfg: Config) -> dict:
    """The seed and thresholds notebook 05's results rest on, for metrics.json."""
    return {"seeds": {"bootstrap": cfg.seed},
            "thresholds": {"eps": cfg.eps, "fragile_below": FRAGILE_BELOW,
                           "stable_frequencies": list(STABLE_FREQUENCIES)}}


def fragility_text(p_at_least_point: float) -> str:
    """How to read a count of reproduced edges given P(resampled count >= it) (`count_probabilities`)."""
    if p_at_least_point < FRAGILE_BELOW:
        return "most resamples reproduce fewer, so the count is fragile and a percentile interval would lie below it. "
    return "at least half reproduce as many. "


def metrics_rows(groups, means: Mapping[str, pd.DataFrame], detail: Mapping[str, dict], paper_edges: Mapping,
                 comparison: pd.DataFrame, counts: pd.DataFrame, graphs: Mapping, n_best: int, n_levels: int,
                 n_knot: int, eps: float, synthetic: bool) -> list[dict]:
    """Notebook 05's rows of metrics.json (``counts``: `count_probabilities`); every row is "simulated"
    on the synthetic sample, which gets no verdicts."""
    note = " (SYNTHETIC data, not JIGSAWS)" if synthetic else ""
    short = {"Needle_Passing": "needle", "Suturing": "suturing"}

    def fragility(key):
        c = counts.loc[key]
        return {"bootstrap_p_at_least_point": float(c.p_at_least_point),
                "bootstrap_p_all_paper_edges": float(c.p_all_paper_edges)}

    rows = []
    for g in groups:
        n, d = int(means["Knot_Tying"].loc[g, "n"]), detail[g]
        rows += [
            {"key": f"knot_{g}_paper_edges", "label": f"Knot-Tying {g}: edges in the graph (paper figure vs learned, "
             f"eps={eps}; equal counts, not equal edges: see edges_matched){note}",
             "paper": len(paper_edges[g]), "reproduced": d["learned_edges"], "unit": "edges", "n": n},
            {"key": f"knot_{g}_edges_matched", "label": f"Knot-Tying {g}: paper edges reproduced with the same "
             f"direction (judged by equality; bootstrap P(count >= ours) beside it){note}",
             "paper": len(paper_edges[g]), "reproduced": d["matched"], "unit": "edges", "n": n, **fragility(g)},
            {"key": f"knot_{g}_edges_reversed", "label": f"Knot-Tying {g}: paper edges learned reversed{note}",
             "paper": 0, "reproduced": d["reversed"], "unit": "edges", "n": n},
        ]
    rows.append({"key": "knot_edges_matched_total", "label": f"Knot-Tying: paper edges reproduced, all four graphs "
                 f"(eps={eps}; judged by equality; bootstrap P(count >= ours) beside it){note}",
                 "paper": int(comparison.loc["total", "reference_edges"]),
                 "reproduced": int(comparison.loc["total", "matched"]), "unit": "edges", "n": n_knot,
                 **fragility("total")})
    rows.append({"key": "jigsaws_levels_best_on_Q_and_TM", "label": "JIGSAWS: task x level groups (E, I, N of 3 tasks) "
                 f"whose two best mean ratings are Q and TM (paper: all){note}",
                 "paper": n_levels, "reproduced": n_best, "unit": "groups"})
    for task, tag in short.items():
        for g in groups:
            rows.append({"key": f"{tag}_{g}_edges", "label": f"{task.replace('_', '-')} {g}: edges of the learned "
                         f"graph (eps={eps}){note}", "paper": None, "reproduced": len(graphs[task][g].edges()),
                         "unit": "edges", "n": int(means[task].loc[g, "n"])})
    return [{**row, "kind": "simulated"} for row in rows] if synthetic else rows

"""What decides the learned grid-world DAG: the reconstruction's choices varied one grid at a time.

Notebook 01 fixed, before looking at the data, choices the paper does not give: eps, the tanh scale
of the normalisation (in cells), phi3's deadline (T_goal, the BFS time) and m = 8 demonstrations. This
module re-scores the committed demonstrations of every grid (3 sizes x 5 layouts at p = 0.2) on a
grid of those choices and learns the DAG in each cell, without any RL:

* ``eps``: Alg. 1/2's threshold on the normalised robustness;
* ``scale``: the tanh scale (robustness in cells: phi1's is d_obs - 1, often 0 next to an obstacle,
  phi2's 1 - min d_goal, so one cell of clearance counts as much as reaching the goal at scale 1);
* ``deadline``: phi3's deadline as a multiple of T_goal;
* ``m``: the first m demonstrations of the recorded rounds.

Each cell sums, over the 15 grids, the user DAG's 3 edges matched and reversed in the learned DAG, and
counts the grids whose DAG orders the specs as the user's does and those with phi1 (the hard spec)
above both others, as the user DAG has it. `text` says which choices move the comparison.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from peg_utils.analysis import compare_edges, same_ordering
from peg_utils.peglearn import learn_graph
from peg_utils.stl import normalize

from . import demos as dg
from . import experiment as ge

EPS_VALUES = (0.0, 0.05, 0.1, 0.2)
SCALES = (0.5, 1.0, 2.0)
DEADLINES = (1.0, 1.5, 2.0)   # x T_goal
M_VALUES = (8, 32)


def raw_scores(demos: dg.GridDemos, deadline: float) -> pd.DataFrame:
    """Robustness (cells) of ``demos`` with phi3's deadline at ``deadline`` x T_goal."""
    return dg.scores(demos.env, demos.states, T_goal=int(round(deadline * demos.env.T_goal)))


def phi1_on_top(graph) -> bool:
    """phi1 has an edge to both other specs (the user DAG's top)."""
    return {("phi1", "phi2"), ("phi1", "phi3")} <= graph.edge_set()


def grid(demos: dict, eps_values=EPS_VALUES, scales=SCALES, deadlines=DEADLINES, m_values=M_VALUES) -> pd.DataFrame:
    """One row per choice (m, deadline, scale, eps): over the grids of ``demos`` ((size, layout) ->
    GridDemos with at least max(m_values) demonstrations), the user DAG's edges matched and reversed,
    and the grids with the user's ordering and with phi1 on top."""
    user = ge.user_graph()
    rows = []
    for m, deadline in itertools.product(m_values, deadlines):
        raws = {key: raw_scores(d.first(m), deadline) for key, d in demos.items()}
        for scale, eps in itertools.product(scales, eps_values):
            graphs = [learn_graph(normalize(raw, "tanh", scale), eps) for raw in raws.values()]
            compared = [compare_edges(g, user) for g in graphs]
            rows.append({"m": m, "deadline": deadline, "scale": scale, "eps": eps, "grids": len(graphs),
                         "matched": sum(c["matched"] for c in compared),
                         "reversed": sum(c["reversed"] for c in compared),
                         "of": sum(c["reference_edges"] for c in compared),
                         "same ordering": sum(same_ordering(g, user) for g in graphs),
                         "phi1 on top": sum(phi1_on_top(g) for g in graphs)})
    return pd.DataFrame(rows)


def spec_means(demos: dict, m: int, deadline: float, scale: float) -> pd.Series:
    """Mean normalised robustness per spec over the first ``m`` demonstrations of every grid."""
    return pd.concat([normalize(raw_scores(d.first(m), deadline), "tanh", scale) for d in demos.values()]).mean()


def text(table: pd.DataFrame, chosen: dict, means: pd.Series) -> str:
    """Which choice moves the comparison with the user DAG: the chosen cell (``chosen``: m, deadline,
    scale, eps) and, per choice, the matched edges and the grids with phi1 on top when only that choice
    varies from the chosen cell; ``means`` (`spec_means` at the chosen cell) says where phi1 stands."""
    at = table.loc[np.logical_and.reduce([np.isclose(table[k], v) for k, v in chosen.items()])].iloc[0]
    parts = []
    for k in chosen:
        others = [np.isclose(table[o], v) for o, v in chosen.items() if o != k]
        line = table.loc[np.logical_and.reduce(others)].sort_values(k)
        parts.append(f"{k} " + " / ".join(f"{v:g}" for v in line[k]) + ": matched "
                     + " / ".join(str(int(x)) for x in line["matched"]) + ", phi1 on top "
                     + " / ".join(str(int(x)) for x in line["phi1 on top"]))
    best = table.loc[table["matched"].idxmax()]
    grids = int(at["grids"])
    found = (f"At the notebook's choices ({', '.join(f'{k} = {v:g}' for k, v in chosen.items())}) the learned DAGs "
             f"match {int(at['matched'])} of the user DAG's {int(at['of'])} edges and reverse {int(at['reversed'])}; "
             f"{int(at['phi1 on top'])} of {grids} grids put phi1 on top and {int(at['same ordering'])} order the "
             "specs as the user does. Varying one choice at a time: " + "; ".join(parts) + ". Over the whole grid "
             f"the most matched edges are {int(best['matched'])} (m = {best['m']:g}, deadline {best['deadline']:g}, "
             f"scale {best['scale']:g}, eps {best['eps']:g}).")
    level = ", ".join(f"{k} {v:.2f}" for k, v in means.items())
    if means["phi1"] < means["phi2"]:
        why = (f" The demonstrations' mean normalised robustness is {level}: they perform phi2 (reaching the goal) "
               "better than phi1, whose robustness d_obs - 1 is 0 for a demonstration that passes next to an "
               "obstacle, so Alg. 1 puts phi2 above phi1. The user ranks phi1 first by importance, which the "
               f"scores do not measure; no choice above puts phi1 on top in more than "
               f"{int(table['phi1 on top'].max())} of {grids} grids.")
    else:
        why = f" The demonstrations' mean normalised robustness is {level}: phi1 is not below phi2 on average."
    return found + why

"""What decides the learned 2-D car DAG: the reconstruction's choices varied one grid at a time.

The paper does not give the goal tolerance delta, the deadline of phi4, the normalisation scale or
eps for this domain, so notebook 02 fixed them before looking at the data (`experiment`). This module
re-scores the same 8 demonstrations on a grid of those choices and learns the DAG in each cell:

* ``delta``: the goal tolerance of phi1 and phi4 in the *specs* (the env still ends an episode at
  d_goal < 1). Goal-terminating demonstrations cap phi1's robustness at delta - min d_goal, one step of
  travel at delta = 1; a larger delta lifts that cap, which tests whether the cap puts phi1 low.
* ``t_fast``: phi4's deadline, 1, 1.25 and 1.75 times the shortest lawful drive (`experiment.T_FAST`);
  the good demonstrations take 9.5-16.3 s.
* ``scale``: "common" (tanh(rho / 1) for every spec, all distances in one unit) or "per-spec"
  (tanh(rho / s_j) with s_j the median |rho_j| over the demonstrations, each spec's own margin).
* ``eps``: Alg. 1/2's threshold.
* ``demos``: all 8 demonstrations, or the 6 good ones only (the two bad ones fail phi1 by 6.7 and
  13.6 units while keeping phi2 or phi3, which alone can rank phi2 and phi3 above phi1).

Each cell reports the learned DAG's edges, its edge comparison with the paper's figure (``matched``,
``reversed``, ``missing``, ``extra``) and with the user DAG (``user_*``), whether it orders the specs as
the user DAG does (equal transitive closures) and whether phi1 is above every other spec, as the
paper's figure has it.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pandas as pd

from peg_utils.analysis import compare_edges, same_ordering
from peg_utils.peglearn import learn_graph
from peg_utils.stl import Spec, normalize, score_matrix

from . import env as car2d
from . import experiment as ce

DELTAS = (1.0, 2.0, 3.0)
T_FAST_FACTORS = (1, 1.25, 1.75)  # x the shortest lawful drive
T_FASTS = tuple(ce.T_FAST if f == 1 else round(f * ce.T_FAST, 1) for f in T_FAST_FACTORS)
SCALES = ("common", "per-spec")
EPSILONS = (0.0, 0.05, 0.1, 0.2, 0.3)
DEMO_SETS = ("all", "good")
#: The main setting of notebook 02 (fixed before looking at the data).
MAIN = {"demos": "all", "delta": car2d.GOAL_TOL, "t_fast": ce.T_FAST, "scale": "common", "eps": ce.EPS}


def specs(delta: float, t_fast: float) -> tuple[Spec, ...]:
    """`experiment.SPECS` with goal tolerance ``delta`` in phi1 and phi4 and phi4's deadline ``t_fast``."""
    return ce.make_specs(t_fast, delta)


def normalised(raw: pd.DataFrame, scale: str) -> pd.DataFrame:
    """tanh-normalised scores: one scale of 1 ("common") or each spec's median |rho| ("per-spec")."""
    if scale == "common":
        return normalize(raw, "tanh", scale=1.0)
    if scale == "per-spec":
        margins = raw.abs().median()
        if (margins <= 0).any():
            raise ValueError(f"a spec has median |rho| = 0, no per-spec scale: {margins.to_dict()}")
        return normalize(raw, "tanh", scale=margins.to_dict())
    raise ValueError(f"scale must be one of {SCALES}, got {scale!r}")


def phi1_on_top(graph) -> bool:
    """Whether phi1 is an ancestor of every other spec (the paper's figure)."""
    reach = nx.descendants(graph.to_networkx(), "phi1")
    return reach == set(graph.specs) - {"phi1"}


def grid(demos, demo_sets=DEMO_SETS, deltas=DELTAS, t_fasts=T_FASTS, scales=SCALES,
         epsilons=EPSILONS) -> pd.DataFrame:
    """One row per cell of the grid (module doc); ``main`` marks notebook 02's setting."""
    rows = []
    for demo_set, delta, t_fast in itertools.product(demo_sets, deltas, t_fasts):
        if demo_set not in DEMO_SETS:
            raise ValueError(f"demo sets must be in {DEMO_SETS}, got {demo_set!r}")
        chosen = [d for d in demos if demo_set == "all" or d.attrs["label"] == "good"]
        raw = score_matrix(specs(delta, t_fast), chosen, dt=car2d.DT, names=[d.attrs["name"] for d in chosen])
        for scale in scales:
            Z = normalised(raw, scale)
            for eps in epsilons:
                g = learn_graph(Z, eps=eps)
                vs_paper, vs_user = compare_edges(g, ce.PAPER_GRAPH), compare_edges(g, ce.USER_GRAPH)
                cell = {"demos": demo_set, "delta": delta, "t_fast": t_fast, "scale": scale, "eps": eps}
                rows.append({**cell, "edges": " ".join(f"{u}>{v}" for u, v, _ in g.edges()),
                             **{k: vs_paper[k] for k in ("matched", "reversed", "missing", "extra")},
                             **{f"user_{k}": vs_user[k] for k in ("matched", "reversed", "missing", "extra")},
                             "same_order_as_user_dag": same_ordering(g, ce.USER_GRAPH),
                             "same_order_as_paper": same_ordering(g, ce.PAPER_GRAPH),
                             "phi1_on_top": phi1_on_top(g), "main": cell == MAIN})
    return pd.DataFrame(rows)


def overview(table: pd.DataFrame) -> pd.DataFrame:
    """Per (demos, delta, t_fast, scale): at how many of the eps values the DAG has the paper's edges,
    orders the specs as the user DAG, and has phi1 on top; and its most edges matched with the paper's (of 5)
    and with the user DAG's (of 3)."""
    keys = ["demos", "delta", "t_fast", "scale"]
    out = table.assign(paper_dag=(table.matched == 5) & (table.extra == 0)).groupby(keys).agg(
        paper_dag=("paper_dag", "sum"), user_order=("same_order_as_user_dag", "sum"),
        phi1_on_top=("phi1_on_top", "sum"), best_match=("matched", "max"), best_user_match=("user_matched", "max"),
        cells=("eps", "size"))
    return out.reset_index()


def per_spec_margins(demos, delta: float = car2d.GOAL_TOL, t_fast: float = ce.T_FAST) -> dict:
    """Each spec's median |rho| over the demonstrations (the per-spec tanh scales) at one setting."""
    raw = score_matrix(specs(delta, t_fast), list(demos), dt=car2d.DT, names=[d.attrs["name"] for d in demos])
    return {k: round(float(v), 3) for k, v in raw.abs().median().items()} | {"min/max ratio": round(
        float(np.min(raw.abs().median()) / np.max(raw.abs().median())), 3)}

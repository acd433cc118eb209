"""The MiR specs that rank nothing: which specs' robustness is the same for every demonstration, what leaving
them out does to the demonstrations' ranking, and notebook 03's generated reading of both (every number and
every finding in it from the data it is given)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from .env import ACTION_SCALE, MAX_VEL


def constant_specs(raw: pd.DataFrame, tol: float = 1e-9) -> list[str]:
    """Specs whose raw robustness is the same for every demonstration (a column that ranks nothing)."""
    return [c for c in raw.columns if float(raw[c].max() - raw[c].min()) <= tol]


def ranking_without(Z: pd.DataFrame, drop: list[str], eps: float) -> dict:
    """How the demonstrations' ranking by r = Z w changes when the specs ``drop`` are left out:
    the DAG is relearned on the rest and the two rankings compared (Spearman)."""
    from peg_utils.peglearn import learn_graph
    from peg_utils.rewards import demo_scores

    full = learn_graph(Z, eps=eps)
    kept = Z.drop(columns=drop)
    reduced = learn_graph(kept, eps=eps)
    rho = stats.spearmanr(demo_scores(Z, full.weights), demo_scores(kept, reduced.weights)).statistic
    return {"weights_all": dict(zip(full.specs, full.weights.tolist())),
            "weights_without": dict(zip(reduced.specs, reduced.weights.tolist())), "rank_corr": float(rho)}


def speed_specs_text(raw: pd.DataFrame, graph, constant: list[str], without: dict) -> str:
    """The reading of the speed-limit specs phi_v and phi_w: the caps (`env.ACTION_SCALE` against the robot's
    `env.MAX_VEL`), their spread over the demonstrations ``raw``, where ``graph`` puts them, and whether leaving the
    ``constant`` specs out (`ranking_without`'s ``without``) reorders the demonstrations."""
    spread = raw.max() - raw.min()
    weight = dict(zip(graph.specs, graph.weights.tolist()))
    top = [s for s in ("phi_v", "phi_w") if s not in {v for _, v, _ in graph.edges()}]
    place = (f"so {' and '.join(top)} {'sit' if len(top) > 1 else 'sits'} on top of the DAG, with no spec above"
             if top else "yet neither sits on top of the DAG here")
    same_order = bool(np.isclose(without["rank_corr"], 1.0))
    if not constant:
        reading = "No spec is constant over these demonstrations, so none is left out."
    else:
        reading = (f"Relearning the DAG without {', '.join(constant)} gives weights {without['weights_without']}, and "
                   f"the demonstrations' ranking by r has Spearman correlation {without['rank_corr']:.3f} with the "
                   "full one: " + ("the constant specs shift the scores' level, not the order of the demonstrations."
                                   if same_order else "leaving them out also reorders the demonstrations."))
    return (f"**Speed-limit specs.** The commanded speeds are capped at {ACTION_SCALE[0]} m/s and {ACTION_SCALE[1]} "
            f"rad/s ({ACTION_SCALE[0] / MAX_VEL[0]:.0%} and {ACTION_SCALE[1] / MAX_VEL[1]:.0%} of the robot's "
            f"{MAX_VEL[0]} m/s and {MAX_VEL[1]} rad/s), so the demonstrations' margins on φ_v and φ_w spread by "
            f"{spread['phi_v']:.3f} m/s and {spread['phi_w']:.3f} rad/s over the {len(raw)} demonstrations "
            f"(constant: {', '.join(constant) or 'none'}). A spec that varies so little orders almost nothing among "
            f"the demonstrations, yet Alg. 1 puts it above every spec it beats on a row, {place} (weights "
            f"{weight['phi_v']} and {weight['phi_w']}). A constant column's term w·z is the same for every "
            f"demonstration: it adds a constant to the scores r and takes weight from the informative specs. "
            f"{reading} Whether that level pays a policy to wait instead of reaching the goal is a different question, "
            "tested on the agents' own episodes in section 7.")

"""Notebook 03's comparisons and generated text: expert vs PeGLearn differences over seeds, what the
learning curves say about the budget, the constant specs of the DAG, and the closing table."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from peg_utils import paper
from peg_utils.plotting import METHOD_COLORS
from peg_utils.repro.summary import verdict
from peg_utils.stats import welch_difference

#: The paper's success rates and its demonstrations' (`peg_utils.paper`, Sec. 4.2).
PAPER = paper.value(paper.MIR_SUCCESS)
PAPER_DEMO_SUCCESS = paper.MIR_DEMO_SUCCESS.value
LABELS = {"PPO_expert": "PPO, expert reward", "PPO_peglearn": "PPO, PeGLearn reward",
          "TD3_expert": "TD3 (for D4PG), expert reward", "TD3_peglearn": "TD3 (for D4PG), PeGLearn reward"}
#: The reward's colour (the package's method colours), one line style per algorithm.
COLORS = {f"{algo}_{reward}": METHOD_COLORS[name] for algo in ("PPO", "TD3")
          for reward, name in (("expert", "expert"), ("peglearn", "PeGLearn"))}
LINESTYLES = {agent: "-" if agent.startswith("PPO") else "--" for agent in COLORS}
#: What each row verdict means, in the notebook's words.
READING = {"consistent": "consistent with the paper (inside an informative interval)",
           "inconclusive": "inside our interval, but the interval is too wide to tell (inconclusive)",
           "differs": "outside our interval (differs)"}
#: Budget rule, fixed before the runs: a curve has reached its plateau when the mean success of its last
#: three checkpoints is within PLATEAU_TOL of the three before them.
PLATEAU_TOL = 0.05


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


def difference(a, b) -> tuple[float, list[float]]:
    """mean(a) - mean(b) over independent seeds and its 95% Welch t-interval in [-1, 1]
    (`stats.welch_difference`: a point only when neither arm has any spread)."""
    return welch_difference(a, b)


def comparisons(summary: pd.DataFrame) -> pd.DataFrame:
    """Per algorithm: PeGLearn minus expert success (ours, with its interval) beside the paper's, and
    whether the paper's difference lies inside our interval."""
    rows = []
    for algo in ("PPO", "TD3"):
        ours, ci = difference(summary.loc[f"{algo}_peglearn", "per_seed"], summary.loc[f"{algo}_expert", "per_seed"])
        paper = PAPER[f"{algo}_peglearn"] - PAPER[f"{algo}_expert"]
        rows.append({"algo": algo, "paper_diff": round(paper, 3), "ours_diff": round(ours, 3),
                     "ci_lo": round(ci[0], 3), "ci_hi": round(ci[1], 3),
                     "paper_diff_inside_ours": bool(ci[0] <= paper <= ci[1])})
    return pd.DataFrame(rows).set_index("algo")


def budget_verdicts(curves: dict) -> pd.DataFrame:
    """Per agent: the mean curve at half and at the full budget, and whether it has plateaued (`PLATEAU_TOL`)."""
    rows = []
    for agent, (steps, rates) in curves.items():
        mean = np.asarray(rates, dtype=float).mean(axis=0)
        half = int(np.argmin(np.abs(steps - steps[-1] / 2)))
        rise = float(mean[-3:].mean() - mean[-6:-3].mean()) if len(mean) >= 6 else float("nan")
        rows.append({"agent": agent, "steps": int(steps[-1]), "success_at_half": round(float(mean[half]), 3),
                     "success_at_end": round(float(mean[-1]), 3), "rise_last_30pct": round(rise, 3),
                     "plateaued": bool(rise < PLATEAU_TOL) if np.isfinite(rise) else False})
    return pd.DataFrame(rows).set_index("agent")


def results_text(summary: pd.DataFrame, comp: pd.DataFrame, budget: pd.DataFrame, episodes: int) -> str:
    """The notebook's reading of its results, every number from the computed tables."""
    lines = []
    for agent, row in summary.iterrows():
        said = verdict(PAPER[agent], float(row.success), ci95=[row.ci_lo, row.ci_hi], unit="fraction")
        lines.append(f"- **{LABELS[agent]}**: {row.success:.2f} [{row.ci_lo:.2f}, {row.ci_hi:.2f}] over "
                     f"{row.n_seeds} seeds (per seed {row.per_seed}, {episodes} test layouts each); the paper's "
                     f"{PAPER[agent]:.2f} is {READING[said]}.")
    for algo, row in comp.iterrows():
        lines.append(f"- **{algo}: PeGLearn minus expert** {row.ours_diff:+.2f} [{row.ci_lo:+.2f}, {row.ci_hi:+.2f}] "
                     f"(Welch 95% interval over seeds) vs the paper's {row.paper_diff:+.2f}: the paper's difference is "
                     f"{READING[verdict(row.paper_diff, row.ours_diff, ci95=[row.ci_lo, row.ci_hi], unit='fraction')]}."
                     )
    for agent, row in budget.iterrows():
        state = ("has plateaued" if row.plateaued else "is still rising")
        lines.append(f"- **Budget, {LABELS[agent]}**: mean success {row.success_at_half:.2f} at half of the "
                     f"{row.steps:,} steps, {row.success_at_end:.2f} at the end; the last 30% of training changed it "
                     f"by {row.rise_last_30pct:+.2f}, so the curve {state} (rule: change < {PLATEAU_TOL}).")
    return "\n".join(lines)


def improvement_over_demos(summary: pd.DataFrame, demo_success: float) -> pd.DataFrame:
    """PeGLearn agents' success minus the demonstrations' (by construction 0.50), with the interval over
    seeds shifted alike, beside the paper's +0.29 (PPO) and +0.40 (D4PG)."""
    rows = []
    for algo, key in (("PPO", "ppo"), ("TD3", "offpolicy")):
        row = summary.loc[f"{algo}_peglearn"]
        rows.append({"key": key, "algo": algo, "paper": round(PAPER[f"{algo}_peglearn"] - PAPER_DEMO_SUCCESS, 3),
                     "ours": round(float(row.success) - demo_success, 3),
                     "ci_lo": round(float(row.ci_lo) - demo_success, 3),
                     "ci_hi": round(float(row.ci_hi) - demo_success, 3)})
    return pd.DataFrame(rows).set_index("key")

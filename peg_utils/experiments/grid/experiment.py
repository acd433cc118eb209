"""The grid-world experiment of notebook 01 (paper Sec. 4.1, App. "Discrete-World").

Per grid and method: demonstrations -> rewards -> Double Q-learning (`peg_utils.rl.tabular`) -> success
over 100 seeded trials, for several training seeds. Rewards come from

* ``peglearn``: tanh-normalised STL robustness Z -> learned DAG (`learn_graph`) -> eq. 2 weights
  -> demo scores r = Z w / sum w -> tabular state rewards (`rewards.lfdstl_tabular`, LfD-STL);
* ``manual``: the same with the user's DAG phi1 -> phi2 -> phi3, phi1 -> phi3 (`USER_EDGES`);
* ``maxent`` / ``mce``: tabular MaxEnt / MCE IRL on the same demonstrations (`peg_utils.baselines`),
  discounted with the learner's gamma.

Every method uses the same Double Q-learning hyperparameters, episodes, seeds and trials.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from peg_utils.baselines import irl
from peg_utils.peglearn import PerformanceGraph, learn_graph
from peg_utils.repro import select_config
from peg_utils.rewards import lfdstl_tabular
from peg_utils.rl import tabular as rl
from peg_utils.stl import normalize

from .demos import SPEC_NAMES, GridDemos, scores

METHODS = ("peglearn", "manual", "maxent", "mce")
#: Threshold of Alg. 1/2 on tanh-normalised robustness, and the tanh scale in cells (see notebook).
EPS, TANH_SCALE = 0.1, 1.0
#: User-defined DAG of the paper: phi1 -> phi2 -> phi3 and phi1 -> phi3 (edge i -> j: i more important).
USER_EDGES = (("phi1", "phi2"), ("phi1", "phi3"), ("phi2", "phi3"))
#: Double Q-learning (paper: gamma 0.8, alpha 0.1, decaying epsilon-greedy) and evaluation settings.
GAMMA, ALPHA, TRIALS = 0.8, 0.1, 100


@dataclass(frozen=True)
class Config:
    """Everything notebook 01 sets: the budget's sizes and the fixed settings, recorded in metrics.json."""

    seeds: int                      # Double-Q training seeds per (grid, method)
    episodes: dict                  # Double-Q episodes per grid size
    irl_iterations: int             # gradient steps of MaxEnt / MCE IRL
    eps: float = EPS
    tanh_scale: float = TANH_SCALE
    gamma: float = GAMMA
    alpha: float = ALPHA
    trials: int = TRIALS


CONFIGS = {
    "fast": Config(seeds=2, episodes={5: 1500, 8: 4000, 15: 12000}, irl_iterations=100),
    "full": Config(seeds=10, episodes={5: 3000, 8: 8000, 15: 30000}, irl_iterations=200),
}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast" or "full"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)


@dataclass
class Rewards:
    """State rewards of one method on one grid, how long inferring them took, and (for DAG methods)
    the graph, its weights and the demo scores."""

    method: str
    values: np.ndarray
    seconds: float
    graph: PerformanceGraph | None = None
    weights: np.ndarray | None = None
    demo_scores: np.ndarray | None = None


def user_graph() -> PerformanceGraph:
    """The user's DAG (`USER_EDGES`) as a PerformanceGraph."""
    return PerformanceGraph.from_edges(SPEC_NAMES, USER_EDGES)


def lfdstl_rewards(demos: GridDemos, method: str, eps: float = EPS, scale: float = TANH_SCALE) -> Rewards:
    """LfD-STL state rewards from the learned (``"peglearn"``) or user (``"manual"``) DAG, timed
    from the raw traces (rtamt scores included) to the reward table."""
    start = time.perf_counter()
    Z = normalize(scores(demos.env, demos.states), "tanh", scale)
    graph = learn_graph(Z, eps) if method == "peglearn" else user_graph()
    res = lfdstl_tabular(graph, Z, demos.states, demos.env.n_states)
    return Rewards(method, res.reward, time.perf_counter() - start, graph, res.weights, res.demo_scores)


def irl_rewards(demos: GridDemos, method: str, iterations: int = 200, discount: float = GAMMA) -> Rewards:
    """MaxEnt or MCE IRL state rewards (one-hot features, exact transitions), timed. The default
    discount is the learner's gamma, so the rewards are fitted for the objective Double Q optimises;
    ``discount=1`` is Ziebart's undiscounted finite-horizon form."""
    env = demos.env
    res = irl(env.P, env.terminal, env.start, demos.states, env.horizon, method=method, iterations=iterations,
              discount=discount)
    return Rewards(method, res.rewards, res.seconds)


def goal_only_rewards(env) -> Rewards:
    """Control without demonstrations: reward 1 on the goal cell, 0 elsewhere (with the learner's
    change 2 this is the task's own sparse reward)."""
    values = np.zeros(env.n_states)
    values[env.goal] = 1.0
    return Rewards("goal only", values, 0.0)


def infer(demos: GridDemos, method: str, irl_iterations: int = 200) -> Rewards:
    """Rewards of ``method`` (one of `METHODS`) from ``demos``."""
    if method in ("peglearn", "manual"):
        return lfdstl_rewards(demos, method)
    if method in ("maxent", "mce"):
        return irl_rewards(demos, method, irl_iterations)
    raise ValueError(f"method must be one of {METHODS}, got {method!r}")


def evaluate(env, rewards: np.ndarray, seeds: int, episodes: int, trials: int = TRIALS) -> list[dict]:
    """Train Double Q on ``rewards`` with seeds 0..seeds-1 and score each greedy policy on ``trials``
    rollouts (evaluation seed 10_000 + seed, shared by all methods)."""
    rows, goal = [], np.arange(env.n_states) == env.goal
    for seed in range(seeds):
        res = rl.double_q_learning(env.P, rewards, env.start, env.terminal, env.horizon, episodes,
                                   goal=goal, unsafe=env.obstacle_mask, gamma=GAMMA, alpha=ALPHA, seed=seed)
        success = rl.success_rate(env.P, res.policy, env.start, env.goal, env.terminal, env.horizon,
                                  trials, seed=10_000 + seed)
        rows.append({"seed": seed, "success": success, "train_s": res.train_seconds})
    return rows


def run(demos: GridDemos, methods, m: int, seeds: int, episodes: int, irl_iterations: int = 200,
        label: dict | None = None, inferred: dict | None = None) -> tuple[pd.DataFrame, dict]:
    """All of ``methods`` on the first ``m`` demonstrations: one row per (method, seed), and the
    Rewards by method (``inferred`` supplies rewards already computed on the same m demos)."""
    subset = demos.first(m)
    rows, inferred = [], dict(inferred or {})
    for method in methods:
        if method not in inferred:
            inferred[method] = infer(subset, method, irl_iterations)
        for row in evaluate(subset.env, inferred[method].values, seeds, episodes):
            rows.append({**(label or {}), "method": method, "m": m,
                         "reward_s": inferred[method].seconds, **row})
    return pd.DataFrame(rows), inferred


def overhead(demos: GridDemos, repeats: int = 5) -> float:
    """Extra seconds PeGLearn's reward inference takes over the user-DAG one (median of ``repeats``)."""
    diffs = [lfdstl_rewards(demos, "peglearn").seconds - lfdstl_rewards(demos, "manual").seconds
             for _ in range(repeats)]
    return float(np.median(diffs))


def mean_ci(values) -> tuple[float, list[float]]:
    """Mean and 95% t-interval over seeds, clipped to [0, 1]."""
    x = np.asarray(values, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, [mean, mean]
    half = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    return mean, [max(0.0, mean - half), min(1.0, mean + half)]


def summarize(df: pd.DataFrame, by) -> pd.DataFrame:
    """Mean success, 95% interval and seeds per group of ``by`` columns."""
    out = []
    for key, g in df.groupby(list(by), sort=False):
        mean, ci = mean_ci(g["success"])
        out.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "success": mean,
                    "ci_lo": ci[0], "ci_hi": ci[1], "seeds": len(g)})
    return pd.DataFrame(out)


def outcome(env, states) -> str:
    """How a demonstration ended: "goal", "obstacle", "horizon" or "gave up"."""
    last = int(states[-1])
    if last == env.goal:
        return "goal"
    if env.obstacle_mask[last]:
        return "obstacle"
    return "horizon" if len(states) > env.horizon else "gave up"


def demo_table(demos: GridDemos) -> pd.DataFrame:
    """One row per demonstration: who made it, its length, how it ended and its raw robustness."""
    table = pd.DataFrame({"demonstrator": demos.demonstrators,
                          "steps": [len(s) - 1 for s in demos.states],
                          "outcome": [outcome(demos.env, s) for s in demos.states]})
    return pd.concat([table, demos.Z.reset_index(drop=True)], axis=1)


def _mark_cells(ax, env):
    """Obstacles (x), start (S) and goal (G) on a map drawn with row 0 on top."""
    n = env.size
    for r, c in env.obstacles:
        ax.text(c + 0.5, n - r - 0.5, "x", ha="center", va="center", color="crimson", fontsize=9)
    for s, label in ((env.start, "S"), (env.goal, "G")):
        r, c = env.cell(s)
        ax.text(c + 0.5, n - r - 0.5, label, ha="center", va="center", color="white", fontsize=9,
                fontweight="bold")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_reward_maps(rewards_by_size: dict, envs: dict):
    """Grid of reward maps: one row per grid size, one column per method."""
    import matplotlib.pyplot as plt

    from peg_utils.plotting import reward_heatmap

    sizes = list(rewards_by_size)
    methods = list(next(iter(rewards_by_size.values())))
    fig, axes = plt.subplots(len(sizes), len(methods), figsize=(3.3 * len(methods), 2.9 * len(sizes)),
                             squeeze=False)
    for i, n in enumerate(sizes):
        for j, method in enumerate(methods):
            ax = axes[i, j]
            values = np.flipud(rewards_by_size[n][method].values.reshape(n, n))
            reward_heatmap(values, (0, n, 0, n), ax=ax, title=f"{n}x{n}: {method}")
            _mark_cells(ax, envs[n])
    fig.tight_layout()
    return fig


def plot_dags(graphs: dict):
    """The learned DAG of every grid next to the user's DAG (one panel each)."""
    import matplotlib.pyplot as plt

    from peg_utils.plotting import draw_dag

    fig, axes = plt.subplots(1, len(graphs), figsize=(3.2 * len(graphs), 3.2), squeeze=False)
    for ax, (title, graph) in zip(axes[0], graphs.items()):
        draw_dag(graph, ax=ax, title=title, edge_labels=graph.mean_graph.any())
    fig.tight_layout()
    return fig


def plot_success_vs_p(summary: pd.DataFrame, optimal: dict):
    """Success rate (mean and 95% interval over seeds) against the slip probability, per method,
    with the optimal policy's success on the true dynamics for reference."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6))
    for method, g in summary.groupby("method", sort=False):
        ax.errorbar(g["p"], g["success"], yerr=[g["success"] - g["ci_lo"], g["ci_hi"] - g["success"]],
                    marker="o", capsize=3, label=method)
    ax.plot(list(optimal), list(optimal.values()), "k--", label="optimal policy (true P)")
    ax.set_xlabel("slip probability p")
    ax.set_ylabel("success rate (100 trials)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("8x8 grid: success vs stochasticity", fontsize=10)
    return fig


def success_table(summary: pd.DataFrame, index=("method", "m"), columns="size") -> pd.DataFrame:
    """Pivot of `summarize` output with cells "mean [lo, hi]" (two decimals)."""
    cells = summary.assign(cell=[f"{s:.2f} [{lo:.2f}, {hi:.2f}]" for s, lo, hi in
                                 zip(summary["success"], summary["ci_lo"], summary["ci_hi"])])
    return cells.pivot_table(index=list(index), columns=columns, values="cell", aggfunc="first", sort=False)

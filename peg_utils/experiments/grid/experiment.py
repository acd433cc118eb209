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

import functools
import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.baselines import IRL_METHODS, IRLResult, irl
from peg_utils.io import select_config
from peg_utils.peglearn import PerformanceGraph, learn_graph
from peg_utils.rewards import lfdstl_tabular, tabular_rewards
from peg_utils.rl import tabular as rl
from peg_utils.rl.runs import run_parallel
from peg_utils.stats import paired_difference as paired_interval
from peg_utils.stats import rate_interval, t_interval
from peg_utils.stl import normalize

from .demos import DEMOS_PER_GRID, P_MAIN, SIZES, SLIPS, SPEC_NAMES, GridDemos, load, scores

METHODS = ("peglearn", "manual", "maxent", "mce")
#: Controls beside the four methods: no demonstrations at all, and IRL in Ziebart's undiscounted form.
CONTROLS = ("goal only", "maxent (γ=1)", "mce (γ=1)")
#: Ablation of the DAG methods: demonstration scores rescaled to [-1, 1] before the reward table.
RESCALED = ("peglearn (r rescaled)", "manual (r rescaled)")
#: Threshold of Alg. 1/2 on tanh-normalised robustness, and the tanh scale in cells (see notebook).
EPS, TANH_SCALE = 0.1, 1.0
#: User-defined DAG of the paper: phi1 -> phi2 -> phi3 and phi1 -> phi3 (edge i -> j: i more important).
USER_EDGES = (("phi1", "phi2"), ("phi1", "phi3"), ("phi2", "phi3"))
#: Double Q-learning (the paper's gamma and alpha, `peg_utils.paper`; decaying epsilon-greedy) and the
#: evaluation's trials.
GAMMA, ALPHA, TRIALS = paper.GRID_GAMMA.value, paper.GRID_ALPHA.value, 100
#: m*(method): the smallest m whose mean success reaches this fraction of the optimal policy's.
M_NEEDED_FRACTION = 0.9


@dataclass(frozen=True)
class Config:
    """Everything notebook 01 sets: the budget's sizes and the fixed settings, recorded in metrics.json."""

    layouts: int                    # random layouts per grid size at p = 0.2 (layout k from seed k)
    seeds: dict                     # Double-Q training seeds per (layout, method), per grid size
    m_seeds: int                    # training seeds per (layout, method, m) of the 8x8 sample-size study
    sweep_seeds: int                # training seeds of the slip-probability sweep (layout 0 only)
    episodes: dict                  # Double-Q episodes per grid size
    m_values: tuple                 # demonstration counts of the 8x8 sample-size study
    irl_iterations: int = 1000      # L-BFGS steps of MaxEnt / MCE IRL at most
    eps: float = EPS
    tanh_scale: float = TANH_SCALE
    gamma: float = GAMMA
    alpha: float = ALPHA
    trials: int = TRIALS


CONFIGS = {
    "fast": Config(layouts=2, seeds={5: 1, 8: 1, 15: 1}, m_seeds=1, sweep_seeds=2, irl_iterations=10,
                   episodes={5: 300, 8: 500, 15: 500}, m_values=(2, 8, 32)),
    "full": Config(layouts=5, seeds={5: 6, 8: 6, 15: 3}, m_seeds=6, sweep_seeds=10,
                   episodes={5: 3000, 8: 8000, 15: 30000}, m_values=(2, 4, 8, 16, 32, 64, 128)),
}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast" or "full"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)


@dataclass
class Rewards:
    """State rewards of one method on one grid, how long inferring them took, and (for DAG methods)
    the graph, its weights and the demo scores, (for IRL) the fit."""

    method: str
    values: np.ndarray
    seconds: float
    graph: PerformanceGraph | None = None
    weights: np.ndarray | None = None
    demo_scores: np.ndarray | None = None
    fit: IRLResult | None = None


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


def rescaled_rewards(demos: GridDemos, method: str, eps: float = EPS, scale: float = TANH_SCALE) -> Rewards:
    """LfD-STL rewards with the demonstration scores mapped affinely onto [-1, 1] (best 1, worst -1):
    the DAG's ordering of the demonstrations is kept, the spacing of its scores is not."""
    res = lfdstl_rewards(demos, method, eps, scale)
    r = np.asarray(res.demo_scores, dtype=float)
    span = r.max() - r.min()
    scaled = 2 * (r - r.min()) / span - 1 if span > 0 else np.zeros_like(r)
    values = tabular_rewards(demos.states, scaled, demos.env.n_states)
    return replace(res, method=f"{method} (r rescaled)", values=values, demo_scores=scaled)


def irl_rewards(demos: GridDemos, method: str, iterations: int = 1000, discount: float = GAMMA) -> Rewards:
    """MaxEnt or MCE IRL state rewards (one-hot features, exact transitions), timed. The default
    discount is the learner's gamma, so the rewards are fitted for the objective Double Q optimises;
    ``discount=1`` is Ziebart's undiscounted finite-horizon form."""
    env = demos.env
    res = irl(env.P, env.terminal, env.start, demos.states, env.horizon, method=method, iterations=iterations,
              discount=discount)
    return Rewards(method, res.rewards, res.seconds, fit=res)


def goal_only_rewards(env) -> Rewards:
    """Control without demonstrations: reward 1 on the goal cell, 0 elsewhere (with the learner's
    change 2 this is the task's own sparse reward)."""
    values = np.zeros(env.n_states)
    values[env.goal] = 1.0
    return Rewards("goal only", values, 0.0)


def infer(demos: GridDemos, method: str, irl_iterations: int = 1000, eps: float = EPS,
          scale: float = TANH_SCALE, gamma: float = GAMMA) -> Rewards:
    """Rewards of ``method`` (one of `METHODS` or `CONTROLS`) from ``demos``: the DAG methods at ``eps``
    and tanh ``scale``, IRL fitted at the learner's ``gamma`` (or 1 for the "(γ=1)" variants)."""
    if method in ("peglearn", "manual"):
        return lfdstl_rewards(demos, method, eps, scale)
    if method in IRL_METHODS:
        return irl_rewards(demos, method, irl_iterations, discount=gamma)
    if method in ("maxent (γ=1)", "mce (γ=1)"):
        return replace(irl_rewards(demos, method.split()[0], irl_iterations, discount=1.0), method=method)
    if method == "goal only":
        return goal_only_rewards(demos.env)
    if method in RESCALED:
        return rescaled_rewards(demos, method.split()[0], eps, scale)
    raise ValueError(f"method must be one of {METHODS + CONTROLS + RESCALED}, got {method!r}")


def train(env, rewards: np.ndarray, seed: int, episodes: int, terminal_values: bool = True, gamma: float = GAMMA,
          alpha: float = ALPHA):
    """Double Q on ``rewards`` with training seed ``seed`` (discount ``gamma``, step size ``alpha``);
    ``terminal_values=False`` drops change 2's goal and obstacle values (the learned rewards alone)."""
    goal = np.arange(env.n_states) == env.goal
    return rl.double_q_learning(env.P, rewards, env.start, env.terminal, env.horizon, episodes,
                                goal=goal if terminal_values else None,
                                unsafe=env.obstacle_mask if terminal_values else None,
                                gamma=gamma, alpha=alpha, seed=seed)


def evaluate(env, rewards: np.ndarray, seeds: int, episodes: int, trials: int = TRIALS,
             terminal_values: bool = True, gamma: float = GAMMA, alpha: float = ALPHA) -> tuple[list[dict], np.ndarray]:
    """Train Double Q on ``rewards`` with seeds 0..seeds-1 and score each greedy policy on ``trials``
    rollouts (evaluation seed 10_000 + seed, shared by all methods). Returns the rows and the greedy
    policies (seeds, S)."""
    rows, policies = [], []
    for seed in range(seeds):
        res = train(env, rewards, seed, episodes, terminal_values, gamma, alpha)
        success = rl.success_rate(env.P, res.policy, env.start, env.goal, env.terminal, env.horizon,
                                  trials, seed=10_000 + seed)
        rows.append({"seed": seed, "success": success, "train_s": res.train_seconds})
        policies.append(res.policy)
    return rows, np.array(policies)


@dataclass(frozen=True)
class Job:
    """One method on the first ``m`` demonstrations of one (size, p, layout), trained with and/or
    without the terminal values: an independent unit of work."""

    size: int
    p: float
    layout: int
    m: int
    method: str
    terminal_values: tuple = (True,)
    seeds: int = 1                  # Double-Q training seeds 0..seeds-1
    episodes: int = 1000            # Double-Q episodes per seed
    study: str = "main"             # which part of the notebook the job belongs to
    settings: tuple = ()            # (name, value) pairs of the Config's fixed settings (`job_settings`)

    def setting(self, name: str, default):
        return dict(self.settings).get(name, default)


#: The fixed settings of `Config` a job runs with (`plan` copies them from the Config into every job).
SETTINGS = ("irl_iterations", "eps", "tanh_scale", "gamma", "alpha", "trials")


def job_settings(cfg: Config) -> tuple:
    """``cfg``'s `SETTINGS` as (name, value) pairs, hashable, for `Job.settings`."""
    return tuple((name, getattr(cfg, name)) for name in SETTINGS)


@dataclass
class JobResult:
    job: Job
    rows: list
    policies: dict          # terminal_values -> (seeds, S) greedy policies
    rewards: Rewards


def run_job(job: Job, irl_iterations: int | None = None) -> JobResult:
    """Infer the rewards of ``job`` and train its seeds' Double-Q policies per terminal-value setting,
    with the job's settings (`Job.settings`; ``irl_iterations``, when given, overrides its own)."""
    demos = load(job.size, job.p, layout=job.layout).first(job.m)
    gamma, alpha = job.setting("gamma", GAMMA), job.setting("alpha", ALPHA)
    iterations = irl_iterations if irl_iterations is not None else job.setting("irl_iterations", 1000)
    rewards = infer(demos, job.method, iterations, job.setting("eps", EPS), job.setting("tanh_scale", TANH_SCALE),
                    gamma)
    rows, policies = [], {}
    for tv in job.terminal_values:
        evaluated, policies[tv] = evaluate(demos.env, rewards.values, job.seeds, job.episodes,
                                           trials=job.setting("trials", TRIALS), terminal_values=tv,
                                           gamma=gamma, alpha=alpha)
        label = {"study": job.study, "size": job.size, "p": job.p, "layout": job.layout, "m": job.m,
                 "method": job.method, "terminal_values": tv, "episodes": job.episodes, "reward_s": rewards.seconds}
        rows += [{**label, **row} for row in evaluated]
    return JobResult(job, rows, policies, rewards)


def run_jobs(jobs, irl_iterations: int | None = None, n_jobs: int | None = None,
             desc: str = "grid runs") -> list[JobResult]:
    """`run_job` over ``jobs`` in parallel (`peg_utils.rl.runs.run_parallel`: every core, or a Dask
    cluster), results in the order of ``jobs`` (`plan` lists the largest grid first, so the workers
    finish together)."""
    return run_parallel(functools.partial(run_job, irl_iterations=irl_iterations), jobs, desc=desc, n_jobs=n_jobs)


def plan(cfg: Config, sizes=SIZES, p: float = P_MAIN, m: int = DEMOS_PER_GRID) -> list[Job]:
    """Every job of notebook 01, largest grid first: ``main`` (every size and layout at p, m; the four
    methods with and without terminal values, the controls with), ``m`` (8x8, every layout, the
    methods at each m of ``cfg.m_values`` except m itself, whose runs come from ``main``), ``ablation``
    (15x15: rescaled demonstration scores; twice the episodes) and ``p`` (8x8 layout 0 at every slip
    probability)."""
    jobs, fixed = [], job_settings(cfg)
    for n in sorted(sizes, reverse=True):
        seeds, episodes = cfg.seeds[n], cfg.episodes[n]
        for k in range(cfg.layouts):
            jobs += [Job(n, p, k, m, meth, (True, False), seeds, episodes, settings=fixed) for meth in METHODS]
            jobs += [Job(n, p, k, m, meth, (True,), seeds, episodes, settings=fixed) for meth in CONTROLS]
            if n == max(sizes):
                jobs += [Job(n, p, k, m, meth, (True,), seeds, episodes, "ablation", fixed) for meth in RESCALED]
                jobs += [Job(n, p, k, m, meth, (True,), seeds, 2 * episodes, "ablation", fixed)
                         for meth in ("peglearn", "manual")]
        if n == 8:
            jobs += [Job(8, p, k, mm, meth, (True,), cfg.m_seeds, episodes, "m", fixed)
                     for mm in cfg.m_values if mm != m for k in range(cfg.layouts) for meth in METHODS]
            jobs += [Job(8, pp, 0, m, meth, (True,), cfg.sweep_seeds, episodes, "p", fixed)
                     for pp in SLIPS for meth in METHODS]
    return jobs


def frame(results) -> pd.DataFrame:
    """The per-seed rows of ``results`` as one DataFrame."""
    return pd.DataFrame([row for r in results for row in r.rows])


def irl_fits(results) -> pd.DataFrame:
    """One row per IRL fit of ``results``: the feature-matching gap, final gradient and convergence."""
    rows = [{"size": r.job.size, "p": r.job.p, "layout": r.job.layout, "m": r.job.m, "method": r.job.method,
             "gap_l1": r.rewards.fit.gap, "grad_max": r.rewards.fit.grad_max,
             "converged": r.rewards.fit.converged, "iterations": r.rewards.fit.iterations,
             "seconds": r.rewards.fit.seconds} for r in results if r.rewards.fit is not None]
    return pd.DataFrame(rows)


def overhead(demos: GridDemos, repeats: int = 5) -> float:
    """Extra seconds PeGLearn's reward inference takes over the user-DAG one (median of ``repeats``)."""
    diffs = [lfdstl_rewards(demos, "peglearn").seconds - lfdstl_rewards(demos, "manual").seconds
             for _ in range(repeats)]
    return float(np.median(diffs))


def summarize(df: pd.DataFrame, by) -> pd.DataFrame:
    """Mean success and 95% interval per group of ``by`` columns.

    With several layouts in a group the interval is the t-interval over the layouts' means (each the
    mean over its training seeds), so it covers layouts, demonstration sets and seeds together
    (``ci_over`` "layouts"); with one layout it is over the seeds (``ci_over`` "seeds"). ``half_width`` is the
    unclipped one, on which an interval is judged informative."""
    out = []
    for key, g in df.groupby(list(by), sort=False):
        layouts = g.groupby("layout")["success"].mean() if "layout" in g else pd.Series([g["success"].mean()])
        several = len(layouts) > 1
        values = layouts if several else g["success"]
        mean, ci = rate_interval(values)
        out.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "success": mean,
                    "ci_lo": ci[0], "ci_hi": ci[1], "half_width": t_interval(values)[1], "n_layouts": len(layouts),
                    "seeds": int(len(g) / len(layouts)), "ci_over": "layouts" if several else "seeds"})
    return pd.DataFrame(out)


def paired_difference(df: pd.DataFrame, a: str, b: str, by=("size",)) -> pd.DataFrame:
    """Success of method ``a`` minus method ``b`` per group of ``by``: the mean over layouts of the
    per-layout differences (each layout's mean over its seeds) and their 95% t-interval (in [-1, 1])."""
    out = []
    for key, g in df.groupby(list(by), sort=False):
        means = g.groupby(["layout", "method"])["success"].mean().unstack()
        d = (means[a] - means[b]).dropna()
        mean, ci = paired_interval(d)
        out.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "difference": mean,
                    "ci_lo": ci[0], "ci_hi": ci[1], "n_layouts": len(d)})
    return pd.DataFrame(out)


def first_m_reaching(means, target, m_values, beyond: int) -> np.ndarray:
    """The m* rule, vectorised: per leading index of ``means`` (last axis: increasing ``m_values``), the first
    m whose mean reaches ``target`` (to 1e-12 of float rounding), else ``beyond``."""
    means, m_values = np.asarray(means, dtype=float), np.asarray(m_values)
    hit = means >= np.asarray(target, dtype=float)[..., None] - 1e-12
    return np.where(hit.any(-1), m_values[np.argmax(hit, axis=-1)], beyond)


def m_needed(summary: pd.DataFrame, optimal: float, fraction: float = M_NEEDED_FRACTION) -> dict:
    """m*(method): the smallest m whose mean success reaches ``fraction * optimal`` (None if none does)."""
    out = {}
    for method, g in summary.groupby("method", sort=False):
        g = g.sort_values("m")
        star = int(first_m_reaching(g["success"], fraction * optimal, g["m"], beyond=0))
        out[method] = star or None
    return out


def optimal_policy(env) -> np.ndarray:
    """`rl.optimal_policy` of the grid ``env`` (greedy on the reach probability, ties to shorter paths)."""
    return rl.optimal_policy(env.P, env.start, env.goal, env.terminal, env.horizon)


def reachable(env, policy) -> np.ndarray:
    """Non-terminal cells the policy can visit from the start with positive probability (mask)."""
    seen = np.zeros(env.n_states, dtype=bool)
    seen[env.start], frontier = True, [env.start]
    while frontier:
        s = frontier.pop()
        if env.terminal[s]:
            continue
        for t in np.flatnonzero(env.P[s, policy[s]] > 0):
            if not seen[t]:
                seen[t] = True
                frontier.append(t)
    return seen & ~env.terminal


def agreement(a, b, cells) -> float:
    """Fraction of ``cells`` (mask) where the greedy policies ``a`` and ``b`` pick the same action."""
    return float((np.asarray(a)[cells] == np.asarray(b)[cells]).mean())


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



"""Notebook 02 beyond the paper: PPO on each learned reward, over training seeds, with learning curves.

One run = one (DAG, seed): the reward MLP is fitted with that seed, PPO is trained with it on
`Car2DEnv` paying the learned reward under the terminal-state rule of
`peg_utils.rl.sb3.LearnedRewardVecEnv` (clipped to the demonstrated states' range; success absorbs
at the best, any failure - collision, leaving the workspace, time-out - at the worst demonstrated
state's reward), a learning curve is recorded on ``Config.curve_episodes`` fixed episodes, and the final policy
is evaluated on `Config.episodes` episodes seeded ``EVAL_SEED + k``. Runs are independent and go
through `peg_utils.rl.runs.run_parallel` (every core, or a Dask cluster).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from peg_utils.peglearn import PerformanceGraph, learn_graph
from peg_utils.rewards import RewardModel
from peg_utils.rl.runs import curve_arrays, group_runs, success_over_seeds
from peg_utils.rl.sb3 import SuccessRate

from . import demos as car2d_demos
from . import env as car2d
from . import experiment as ce

DAGS = ("peglearn", "manual")
#: Evaluation episodes are reset with EVAL_SEED + k; the learning curve's with CURVE_SEED + k.
EVAL_SEED, CURVE_SEED = 10_000, 20_000
#: Evaluation episodes whose paths are kept for the figures.
N_PATHS = 10


@dataclass(frozen=True)
class PolicyRun:
    """What one (DAG, seed) run produced (module doc)."""

    dag: str
    seed: int
    reward: RewardModel
    reward_seconds: float
    reward_range: tuple[float, float]
    success: SuccessRate
    curve: list[tuple[int, float]]
    paths: list[pd.DataFrame]
    train_seconds: float
    gamma: float = ce.PPO_KWARGS["gamma"]  # PPO's, and the terminal rule's (Config.ppo)

    def paid(self, frame: pd.DataFrame) -> np.ndarray:
        """What this run's agent is paid in each state (row) of a path or demonstration (`paid_reward`)."""
        return paid_reward(self.reward, self.reward_range, frame)


def paid_reward(model, reward_range: tuple[float, float], frame: pd.DataFrame) -> np.ndarray:
    """The learned reward of each state (row) of ``frame`` clipped to ``reward_range``: a step's pay under
    the terminal-state rule."""
    return np.clip(model(frame[list(car2d.STATE_NAMES)].to_numpy(dtype=np.float32)), *reward_range)


def dag_graph(dag: str, Z, eps: float = ce.EPS) -> PerformanceGraph:
    """The PeGLearn DAG learned from ``Z`` at ``eps``, or the user DAG."""
    if dag not in DAGS:
        raise ValueError(f"dag must be one of {DAGS}, got {dag!r}")
    return learn_graph(Z, eps=eps) if dag == "peglearn" else ce.USER_GRAPH


def run_policy(job: tuple[str, int, ce.Config]) -> PolicyRun:
    """Fit the reward of DAG ``job[0]`` with seed ``job[1]``, train PPO on it, evaluate (module doc)."""
    import time

    import torch

    from peg_utils.rl.sb3 import SuccessCurve, demo_reward_range, evaluate_success, train

    dag, seed, cfg = job
    torch.set_num_threads(1)
    demos = car2d_demos.load_demos()
    _, Z = ce.score_demos(demos, names=[d.attrs["name"] for d in demos], t_fast=cfg.t_fast, tanh_scale=cfg.tanh_scale)
    res = ce.infer_dag_rewards(demos, Z, dag_graph(dag, Z, cfg.eps), seed=seed, hidden=cfg.reward_hidden,
                               max_epochs=cfg.max_epochs)
    reward_range = demo_reward_range(res.reward, ce.demo_state_arrays(demos))
    curve = SuccessCurve(car2d.Car2DEnv, cfg.timesteps, cfg.curve_points, cfg.curve_episodes, seed=CURVE_SEED)
    start = time.perf_counter()
    env = ce.learned_env(res.reward, reward_range, seed, gamma=cfg.ppo["gamma"], n_envs=cfg.n_envs)
    policy = train("PPO", env, cfg.timesteps, seed=seed, progress=False, callback=curve, **cfg.ppo)
    seconds = time.perf_counter() - start
    success = evaluate_success(policy, car2d.Car2DEnv, n_episodes=cfg.episodes, seed=EVAL_SEED)
    paths = [ce.rollout(policy, EVAL_SEED + k) for k in range(N_PATHS)]
    return PolicyRun(dag, seed, res.reward, res.seconds, reward_range, success, curve.points, paths, seconds,
                     gamma=cfg.ppo["gamma"])


def run_policies(cfg: ce.Config, dags=DAGS, n_jobs: int | None = None) -> list[PolicyRun]:
    """`run_policy` for every DAG and seed ``0 .. cfg.seeds - 1``, in parallel."""
    from peg_utils.rl.runs import run_parallel

    jobs = [(dag, seed, cfg) for dag in dags for seed in range(cfg.seeds)]
    return run_parallel(run_policy, jobs, desc="PPO runs", n_jobs=n_jobs)


def runs_table(runs: list[PolicyRun]) -> pd.DataFrame:
    """One row per run: success, events of the kept paths, reward range and times."""
    rows = []
    for run in runs:
        events = pd.Series([p.attrs["event"] for p in run.paths]).value_counts().to_dict()
        rows.append({"dag": run.dag, "seed": run.seed, "success": run.success.rate, "episodes": run.success.n,
                     "time_outs": run.success.truncated, "reward_lo": round(run.reward_range[0], 3),
                     "reward_hi": round(run.reward_range[1], 3), "reward_s": round(run.reward_seconds, 1),
                     "train_s": round(run.train_seconds, 1),
                     **{f"paths_{e}": events.get(e, 0) for e in (*car2d.EVENTS, "horizon")}})
    return pd.DataFrame(rows)


def success_summary(runs: list[PolicyRun]) -> pd.DataFrame:
    """Per DAG: mean success over seeds and its 95% t-interval over seeds (`rl.runs.seed_summary`)."""
    return success_over_seeds(group_runs(runs, lambda r: r.dag))


def curves(runs: list[PolicyRun]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per DAG: the checkpoints' env steps (P,) and the success rates (seeds, P) of its runs."""
    return curve_arrays(group_runs(runs, lambda r: r.dag))

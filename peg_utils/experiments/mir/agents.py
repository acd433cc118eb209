"""Notebook 03's agents: (PPO, TD3) x (expert reward, PeGLearn reward) x training seeds, with learning curves.

One run = one (algorithm, reward, seed). A PeGLearn run fits its own reward MLP with its seed (so the
spread over seeds includes the reward model's), takes the learned reward's range over the demonstrated
states for the terminal-state rule, trains the agent with a `SuccessCurve` on ``Config.curve_episodes``
fixed layouts (seeds ``CURVE_SEED + k``) and evaluates the final policy on the ``Config.episodes`` test
layouts (seeds ``TEST_SEED + k``, the same for every run). Runs are independent jobs for
`peg_utils.rl.runs.run_parallel`: every local core, or a Dask cluster named by ``PEG_DASK_SCHEDULER``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from peg_utils.rewards import RewardModel
from peg_utils.rl.runs import curve_arrays, group_runs, success_over_seeds
from peg_utils.rl.sb3 import SuccessRate

from . import experiment as me

AGENTS = (("PPO", "expert"), ("PPO", "peglearn"), ("TD3", "expert"), ("TD3", "peglearn"))
AGENT_KEYS = tuple(f"{algo}_{kind}" for algo, kind in AGENTS)
#: Learning-curve layouts: seeds CURVE_SEED .. + curve_episodes - 1 (test layouts start at TEST_SEED).
CURVE_SEED = 60_000


@dataclass(frozen=True)
class AgentRun:
    """What one run produced (module doc); ``reward`` and ``reward_seconds`` only on the PeGLearn reward."""

    algo: str
    reward_kind: str
    seed: int
    steps: int
    success: SuccessRate
    curve: list[tuple[int, float]]
    train_seconds: float
    reward: RewardModel | None = None
    reward_seconds: float | None = None
    reward_range: tuple[float, float] | None = None

    @property
    def agent(self) -> str:
        return f"{self.algo}_{self.reward_kind}"


def fit_reward(seed: int, cfg: me.Config):
    """The PeGLearn reward of the saved demonstrations, fitted with ``seed``: (LfDSTLRewards, range)."""
    from peg_utils.peglearn import learn_graph
    from peg_utils.rl.sb3 import demo_reward_range

    from . import demos as mir_demos

    demos = mir_demos.load_demos()
    specs = me.make_specs(*me.time_limits(me.demo_durations(demos)))
    _, Z = me.score_demos(demos, specs, scales=cfg.scales)
    res = me.peglearn_reward(demos, Z, learn_graph(Z, eps=cfg.eps), seed=seed, hidden=cfg.reward_hidden,
                             max_epochs=cfg.max_epochs)
    return res, demo_reward_range(res.reward, [d["states"] for d in demos])


def run_agent(job: tuple[str, str, int, me.Config]) -> AgentRun:
    """Train and evaluate one (algorithm, reward kind, seed) under ``cfg`` (module doc)."""
    import torch

    from peg_utils.rl.sb3 import SuccessCurve

    algo, kind, seed, cfg = job
    if (algo, kind) not in AGENTS:
        raise ValueError(f"unknown agent {(algo, kind)}; expected one of {AGENTS}")
    torch.set_num_threads(1)
    res, reward_range = fit_reward(seed, cfg) if kind == "peglearn" else (None, None)
    steps = cfg.ppo_steps if algo == "PPO" else cfg.td3_steps
    curve = SuccessCurve(me.MirNavEnv, steps, cfg.curve_points, cfg.curve_episodes, seed=CURVE_SEED)
    start = time.perf_counter()
    policy = me.train_agent(algo, res.reward if res else None, reward_range, steps, seed=seed, progress=False,
                            callback=curve, gamma=cfg.gamma, n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs,
                            td3=cfg.td3)
    seconds = time.perf_counter() - start
    return AgentRun(algo, kind, seed, steps, me.evaluate(policy, n_episodes=cfg.episodes), curve.points, seconds,
                    res.reward if res else None, res.seconds if res else None, reward_range)


def plan(cfg: me.Config, agents=AGENTS) -> list[tuple]:
    """Every (algo, reward kind, seed, cfg) job, longest first (TD3 steps cost ~4x PPO's), so the
    workers finish together."""
    jobs = [(algo, kind, seed, cfg) for algo, kind in agents for seed in range(cfg.seeds)]
    return sorted(jobs, key=lambda j: -(4 * cfg.td3_steps if j[0] == "TD3" else cfg.ppo_steps))


def run_agents(cfg: me.Config, agents=AGENTS, n_jobs: int | None = None) -> list[AgentRun]:
    """`run_agent` over `plan` in parallel; results in the plan's order."""
    from peg_utils.rl.runs import run_parallel

    return run_parallel(run_agent, plan(cfg, agents), desc="MiR runs", n_jobs=n_jobs)


def runs_table(runs: list[AgentRun]) -> pd.DataFrame:
    """One row per run: agent, seed, steps, successes on the test layouts, time-outs, times."""
    return pd.DataFrame([{"agent": r.agent, "algo": r.algo, "reward": r.reward_kind, "seed": r.seed, "steps": r.steps,
                          "success": r.success.rate, "successes": r.success.successes, "episodes": r.success.n,
                          "time_outs": r.success.truncated, "train_s": round(r.train_seconds, 1),
                          "steps_per_s": round(r.steps / r.train_seconds),
                          "reward_inference_s": None if r.reward_seconds is None else round(r.reward_seconds, 1)}
                         for r in runs]).sort_values(["algo", "reward", "seed"]).reset_index(drop=True)


def success_summary(runs: list[AgentRun]) -> pd.DataFrame:
    """Per agent (in `AGENTS` order): mean success over seeds and its 95% t-interval over seeds."""
    return success_over_seeds(group_runs(runs, lambda r: r.agent, AGENT_KEYS))


def curves(runs: list[AgentRun]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per agent: the checkpoints' env steps (P,) and the success rates (seeds, P)."""
    return curve_arrays(group_runs(runs, lambda r: r.agent, AGENT_KEYS))

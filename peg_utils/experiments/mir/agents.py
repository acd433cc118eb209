"""Notebook 03's agents: (PPO, TD3) x (expert reward, PeGLearn reward) x training seeds, with learning curves.

One run = one (algorithm, reward, seed). A PeGLearn run fits its own reward MLP with its seed (so the
spread over seeds includes the reward model's), takes the learned reward's range over the demonstrated
states for the terminal-state rule, trains the agent with a `SuccessCurve` on ``Config.curve_episodes``
fixed layouts (seeds ``CURVE_SEED + k``) and evaluates the final policy on the ``Config.episodes`` test
layouts (seeds ``TEST_SEED + k``, the same for every run). Runs are independent jobs for
`peg_utils.rl.runs.run_parallel` (`report.run_agents`): every local core, or a Dask cluster named by
``PEG_DASK_SCHEDULER``. This module is only the job, so that its code hash (which names a saved run)
changes only with the code a run executes, not with how runs are summarised.

Every test episode's outcome is kept (`evaluate_episodes`: goal, collision or time-out, its length and the
robot's final distance to the goal; on the PeGLearn reward also the learned reward it was paid, under
the training env's terminal-state rule), so the notebook can say where failing policies end. A run
is saved as a small JSON record (`run_record`, `AgentRun.from_record`): the files under
``results/03_mir_navigation/runs/`` are the runs themselves, and a call with the same Config and code
skips the runs whose file is there (`report.run_agents`' ``cache``). Such a run also checkpoints its training
(``$PEG_CHECKPOINT``, `peg_utils.rl.checkpoint`), so a run longer than one sitting resumes where it stopped.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

import numpy as np

from peg_utils.rewards import RewardModel
from peg_utils.rl.checkpoint import CHECKPOINT_VARIABLE
from peg_utils.rl.sb3 import SuccessRate, success_interval

from . import experiment as me

AGENTS = (("PPO", "expert"), ("PPO", "peglearn"), ("TD3", "expert"), ("TD3", "peglearn"))
AGENT_KEYS = tuple(f"{algo}_{kind}" for algo, kind in AGENTS)
#: Learning-curve layouts: seeds CURVE_SEED .. + curve_episodes - 1 (test layouts start at TEST_SEED).
CURVE_SEED = 60_000
OUTCOMES = ("goal", "collision", "time-out")


@dataclass(frozen=True)
class AgentRun:
    """What one run produced (module doc); ``reward`` and ``reward_seconds`` only on the PeGLearn reward.

    ``episodes`` holds one list per test episode field (`evaluate_episodes`); ``reward`` (the fitted
    model) is kept in memory only, not in the saved record.
    """

    algo: str
    reward_kind: str
    seed: int
    steps: int
    success: SuccessRate
    curve: list[tuple[int, float]]
    train_seconds: float             # the training alone (the learning curve's evaluations left out)
    reward: RewardModel | None = None
    reward_seconds: float | None = None
    reward_range: tuple[float, float] | None = None
    episodes: dict | None = None

    @property
    def agent(self) -> str:
        return f"{self.algo}_{self.reward_kind}"

    def record(self) -> dict:
        """The run as plain JSON data (everything but the reward model)."""
        data = dataclasses.asdict(dataclasses.replace(self, reward=None))
        data.pop("reward")
        return data

    @classmethod
    def from_record(cls, data: dict) -> AgentRun:
        """The run of a `record` (its reward model is not saved: ``reward`` is None)."""
        data = dict(data)
        success = data.pop("success")
        success = SuccessRate(**dict(success, ci95=tuple(success["ci95"])))
        curve = [tuple(point) for point in data.pop("curve")]
        reward_range = data.pop("reward_range")
        return cls(success=success, curve=curve, reward_range=None if reward_range is None else tuple(reward_range),
                   **data)


def evaluate_episodes(policy, n_episodes: int, seed: int = me.TEST_SEED, reward_fn=None, reward_range=None, *,
                      gamma: float) -> dict:
    """Run the test layouts ``seed`` .. ``seed + n_episodes - 1`` (deterministic actions) and keep each
    episode's ``outcome`` (`OUTCOMES`), ``steps``, ``final_distance`` (m, robot to goal) and, with a
    learned ``reward_fn``, the reward it paid under `peg_utils.rl.sb3.LearnedRewardVecEnv`'s rule at
    ``gamma``: ``return`` (discounted from the start) and ``mean_step`` (mean clipped per-step reward)."""
    env = me.MirNavEnv()
    out = {"outcome": [], "steps": [], "final_distance": []}
    if reward_fn is not None:
        out.update({"return": [], "mean_step": []})
        lo, hi = reward_range
    try:
        for k in range(int(n_episodes)):
            obs, info = env.reset(seed=seed + k)
            states, terminated, truncated = [], False, False
            while not (terminated or truncated):
                obs, _, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True)[0])
                states.append(obs)
            outcome = "goal" if info["is_success"] else "collision" if terminated else "time-out"
            out["outcome"].append(outcome)
            out["steps"].append(len(states))
            out["final_distance"].append(round(float(obs[0]), 4))
            if reward_fn is not None:
                paid = np.clip(np.asarray(reward_fn(np.asarray(states, dtype=np.float32)), dtype=float), lo, hi)
                if terminated:  # absorbing: the goal pays hi / (1 - gamma), a collision lo / (1 - gamma)
                    paid[-1] = (hi if outcome == "goal" else lo) / (1.0 - gamma)
                out["return"].append(round(float(paid @ gamma ** np.arange(len(paid))), 4))
                out["mean_step"].append(round(float(paid[:-1].mean() if terminated and len(paid) > 1
                                                    else paid.mean()), 4))
    finally:
        env.close()
    return out


def episodes_success(episodes: dict) -> SuccessRate:
    """The success rate (Wilson 95% interval) of `evaluate_episodes`' outcomes, time-outs counted."""
    outcomes = episodes["outcome"]
    rate = success_interval(outcomes.count("goal"), len(outcomes))
    return dataclasses.replace(rate, truncated=outcomes.count("time-out"))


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
    policy = me.train_agent(algo, res.reward if res else None, reward_range, steps, seed=seed, progress=False,
                            callback=curve, gamma=cfg.gamma, n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs,
                            td3=cfg.td3, ppo=cfg.ppo, checkpoint=os.environ.get(CHECKPOINT_VARIABLE))
    seconds = policy.trained_seconds - curve.seconds
    episodes = evaluate_episodes(policy, cfg.episodes, reward_fn=res.reward if res else None, reward_range=reward_range,
                             gamma=cfg.gamma)
    return AgentRun(algo, kind, seed, steps, episodes_success(episodes), curve.points, seconds,
                    res.reward if res else None, res.seconds if res else None, reward_range, episodes)


def run_record(job: tuple[str, str, int, me.Config]) -> dict:
    """`run_agent` as a JSON record (the job of a resumable run)."""
    return run_agent(job).record()


def plan(cfg: me.Config, agents=AGENTS) -> list[tuple]:
    """Every (algo, reward kind, seed, cfg) job, longest first (a TD3 step costs ~15x a PPO step at 5
    TD3 envs: about 130 against 2,000 steps/s in the pilots), so the workers finish together."""
    jobs = [(algo, kind, seed, cfg) for algo, kind in agents for seed in range(cfg.seeds)]
    return sorted(jobs, key=lambda j: -(15 * cfg.td3_steps if j[0] == "TD3" else cfg.ppo_steps))

"""The centred PeGLearn reward and one training run on it: the job of the loitering test (`loitering`).

Its own module so that a centred run's saved record depends only on the code that computes it (this module and
`agents`' imports; `peg_utils.rl.runs.code_hash`), not on the harness that drives the runs."""

from __future__ import annotations

import time

from . import agents as ma
from . import experiment as me


def centred(reward_fn, hi: float):
    """``reward_fn`` minus ``hi``: the same ordering of states, every state worth at most 0."""
    def shifted(X):
        return reward_fn(X) - hi
    return shifted


def run_centred(job: tuple[str, int, me.Config]) -> dict:
    """Train and evaluate one (algorithm, seed) on the centred PeGLearn reward (module doc); its record."""
    import torch

    from peg_utils.rl.sb3 import SuccessCurve

    algo, seed, cfg = job
    torch.set_num_threads(1)
    res, (lo, hi) = ma.fit_reward(seed, cfg)
    reward, reward_range = centred(res.reward, hi), (lo - hi, 0.0)
    steps = cfg.ppo_steps if algo == "PPO" else cfg.td3_steps
    curve = SuccessCurve(me.MirNavEnv, steps, cfg.curve_points, cfg.curve_episodes, seed=ma.CURVE_SEED)
    start = time.perf_counter()
    policy = me.train_agent(algo, reward, reward_range, steps, seed=seed, progress=False, callback=curve,
                            gamma=cfg.gamma, n_envs=cfg.ppo_envs if algo == "PPO" else cfg.td3_envs,
                            td3=cfg.td3, ppo=cfg.ppo)
    seconds = time.perf_counter() - start - curve.seconds
    episodes = ma.evaluate_episodes(policy, cfg.episodes, reward_fn=reward, reward_range=reward_range,
                                    gamma=cfg.gamma)
    return ma.AgentRun(algo, "centred", seed, steps, ma.episodes_success(episodes), curve.points, seconds,
                       None, res.seconds, reward_range, episodes).record()

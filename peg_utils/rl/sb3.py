"""stable-baselines3 helpers: train on a learned reward, evaluate success rates.

Generic over any gymnasium env with a ``Box`` observation and any reward callable
``reward_fn(states: (B, d) array) -> (B,) array`` (e.g. a `rewards.RewardModel`):

* `LearnedRewardVecEnv` replaces the env's reward by the learned reward of the state reached,
  evaluated once per step in batch over all sub-envs; the env's own reward is kept in
  ``info["true_reward"]``.
* `train` builds an sb3 algorithm (PPO, SAC, TD3, ...) and trains it with a tqdm progress bar.
* `evaluate_success` runs N seeded episodes and returns the success rate with a 95% Wilson interval.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper


class LearnedRewardVecEnv(VecEnvWrapper):
    """A VecEnv whose reward is ``reward_fn(s_{t+1})`` for the state each sub-env reached.

    Parameters
    ----------
    venv : VecEnv
        The wrapped vectorised env (Box observations).
    reward_fn : callable (B, d) -> (B,)
        The learned reward, called once per step on the next states of all sub-envs. When a sub-env
        finished and was auto-reset, its final state ``infos[i]["terminal_observation"]`` is used,
        so the last transition of an episode is rewarded for where it ended, not for the new start.
    absorbing_gamma : float in [0, 1), optional
        If given, a *terminated* episode (not a time-limit truncation) treats its final state as
        absorbing: the final transition gets ``reward_fn(s_T) / (1 - absorbing_gamma)``, the discounted
        value of staying in s_T for ever. Without this, an agent with positive learned rewards is paid
        for avoiding the goal and, with negative ones, for crashing early; pass the algorithm's gamma.
    absorbing_key : str, optional
        Absorb only terminations whose info has this key true (e.g. ``"is_success"``); others end
        with the plain ``reward_fn(s_T)``. Default: every termination is absorbing.

    Each step's ``infos[i]["true_reward"]`` holds the env's own reward.
    """

    def __init__(self, venv: VecEnv, reward_fn: Callable[[np.ndarray], np.ndarray],
                 absorbing_gamma: float | None = None, absorbing_key: str | None = None):
        if not callable(reward_fn):
            raise ValueError(f"reward_fn must be callable (B, d) -> (B,), got {type(reward_fn).__name__}")
        if absorbing_gamma is not None and not 0.0 <= absorbing_gamma < 1.0:
            raise ValueError(f"absorbing_gamma must be in [0, 1), got {absorbing_gamma}")
        super().__init__(venv)
        self.reward_fn = reward_fn
        self.absorbing_gamma = absorbing_gamma
        self.absorbing_key = absorbing_key

    def reset(self):
        return self.venv.reset()

    def _absorbs(self, info) -> bool:
        if info.get("TimeLimit.truncated", False):
            return False
        return bool(info.get(self.absorbing_key, False)) if self.absorbing_key else True

    def step_wait(self):
        obs, true_rewards, dones, infos = self.venv.step_wait()
        if not isinstance(obs, np.ndarray):
            raise ValueError("LearnedRewardVecEnv needs Box (array) observations")
        reached = np.array(obs, dtype=np.float32, copy=True)
        for i in np.flatnonzero(dones):
            reached[i] = infos[i]["terminal_observation"]
        rewards = np.asarray(self.reward_fn(reached), dtype=np.float64).reshape(-1)
        if rewards.shape != (self.num_envs,) or not np.isfinite(rewards).all():
            raise ValueError(f"reward_fn must return {self.num_envs} finite rewards, got {rewards!r}")
        if self.absorbing_gamma is not None:
            absorbed = dones & np.array([self._absorbs(info) for info in infos])
            rewards = np.where(absorbed, rewards / (1.0 - self.absorbing_gamma), rewards)
        for info, true in zip(infos, true_rewards):
            info["true_reward"] = float(true)
        return obs, rewards.astype(np.float32), dones, infos


def learned_reward_env(env_fn: Callable, reward_fn, n_envs: int = 4, seed: int = 0,
                       absorbing_gamma: float | None = None, absorbing_key: str | None = None) -> LearnedRewardVecEnv:
    """``n_envs`` monitored copies of ``env_fn()`` (seeded seed, seed+1, ...) with the learned reward."""
    if int(n_envs) != n_envs or n_envs < 1:
        raise ValueError(f"n_envs must be a positive integer, got {n_envs}")
    return LearnedRewardVecEnv(make_vec_env(env_fn, n_envs=int(n_envs), seed=seed), reward_fn, absorbing_gamma,
                               absorbing_key)


class TqdmCallback(BaseCallback):
    """A tqdm progress bar over environment steps (sb3's own bar needs `rich`, which we do not ship)."""

    def __init__(self, total: int, desc: str = "training", mininterval: float = 10.0):
        super().__init__()
        self.total, self.desc, self.mininterval, self.bar = total, desc, mininterval, None

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, desc=self.desc, unit="step", mininterval=self.mininterval)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


@contextlib.contextmanager
def torch_threads(n: int):
    """Run a block with ``torch.set_num_threads(n)``, restoring the previous value afterwards."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def train(algo, venv: VecEnv, total_timesteps: int, seed: int = 0, progress: bool = True,
          desc: str = "training", threads: int = 1, **algo_kwargs):
    """Train ``algo`` (an sb3 class or its name: "PPO", "SAC", "TD3", ...) on ``venv``.

    Parameters
    ----------
    algo : str or sb3 algorithm class
    venv : VecEnv
        Usually a `LearnedRewardVecEnv`.
    total_timesteps : int
    seed : int
        Seeds the algorithm (networks, exploration).
    progress : bool
        Show a tqdm bar.
    threads : int
        torch threads during training (1 by default: the machine is shared).
    **algo_kwargs
        Passed to the algorithm, e.g. ``n_steps=512`` or ``policy_kwargs=...``.

    Returns
    -------
    The trained sb3 model.
    """
    import stable_baselines3

    if isinstance(algo, str):
        if not hasattr(stable_baselines3, algo):
            raise ValueError(f"unknown sb3 algorithm {algo!r}")
        algo = getattr(stable_baselines3, algo)
    if int(total_timesteps) != total_timesteps or total_timesteps < 1:
        raise ValueError(f"total_timesteps must be a positive integer, got {total_timesteps}")
    algo_kwargs.setdefault("policy", "MlpPolicy")
    with torch_threads(threads):
        model = algo(env=venv, seed=seed, verbose=0, device="cpu", **algo_kwargs)
        model.learn(int(total_timesteps), callback=TqdmCallback(int(total_timesteps), desc) if progress else None)
    return model


@dataclass(frozen=True)
class SuccessRate:
    """Outcome of `evaluate_success`: successes out of n, the rate and its 95% Wilson interval.

    ``truncated`` counts episodes the env ended by its own time limit and ``cut`` those stopped by
    the ``max_steps`` safety cap; both are failures, reported so that a time-out is not silent.
    """

    successes: int
    n: int
    rate: float
    ci95: tuple[float, float]
    truncated: int = 0
    cut: int = 0


def success_interval(successes: int, n: int) -> SuccessRate:
    """Success rate with its 95% Wilson score interval."""
    from statsmodels.stats.proportion import proportion_confint

    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes} of {n}")
    lo, hi = proportion_confint(successes, n, alpha=0.05, method="wilson")
    return SuccessRate(int(successes), int(n), successes / n, (float(lo), float(hi)))


def evaluate_success(policy, env_fn: Callable, n_episodes: int = 100, seed: int = 0,
                     deterministic: bool = True, success_key: str = "is_success",
                     max_steps: int = 100_000) -> SuccessRate:
    """Run ``n_episodes`` episodes (episode k reset with ``seed + k``) and count successes.

    Parameters
    ----------
    policy : sb3 model (has ``predict``) or callable obs -> action
    env_fn : callable returning a fresh gymnasium env
    success_key : info key that is true on the last step of a successful episode (sb3's
        ``is_success``, which every env of this package sets)
    max_steps : safety cap on steps per episode, for envs without a time limit

    Returns
    -------
    SuccessRate, with the env's time-limit truncations and the capped episodes counted apart.

    Raises
    ------
    ValueError
        If the env's final info lacks ``success_key`` (a wrong key would read as 0% success).
    """
    if int(n_episodes) != n_episodes or n_episodes < 1:
        raise ValueError(f"n_episodes must be a positive integer, got {n_episodes}")
    act = (lambda o: policy.predict(o, deterministic=deterministic)[0]) if hasattr(policy, "predict") else policy
    env = env_fn()
    successes = truncations = cut = 0
    try:
        for k in range(int(n_episodes)):
            obs, info = env.reset(seed=seed + k)
            terminated = truncated = False
            steps = 0
            while not (terminated or truncated) and steps < max_steps:
                obs, _, terminated, truncated, info = env.step(act(obs))
                steps += 1
            if not (terminated or truncated):
                cut += 1
            elif success_key not in info:
                raise ValueError(f"the env's final info has no {success_key!r} key (keys: {sorted(info)}); "
                                 "pass the env's success key as success_key")
            successes += bool(info.get(success_key, False))
            truncations += bool(truncated and not terminated)
    finally:
        env.close()
    rate = success_interval(successes, int(n_episodes))
    return SuccessRate(rate.successes, rate.n, rate.rate, rate.ci95, truncations, cut)

"""stable-baselines3 helpers: train on a learned reward, evaluate success rates.

Generic over any gymnasium env with a ``Box`` observation and any reward callable
``reward_fn(states: (B, d) array) -> (B,) array`` (e.g. a `rewards.RewardModel`):

* `LearnedRewardVecEnv` replaces the env's reward by the learned reward of the state reached,
  evaluated once per step in batch over all sub-envs, under one terminal-state rule (its docstring);
  the env's own reward is kept in ``info["true_reward"]``.
* `train` builds an sb3 algorithm (PPO, SAC, TD3, ...) and trains it with a progress bar (`peg_utils.progress`).
* `evaluate_success` runs N seeded episodes and returns the success rate with a 95% Wilson interval.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper


class LearnedRewardVecEnv(VecEnvWrapper):
    """A VecEnv whose reward is the learned reward ``reward_fn(s_{t+1})`` of the state each sub-env reached.

    The terminal-state rule, one for every learned-reward env of the package: a learned reward must not
    make a failure pay, nor make a state worth more than the goal.

    * Each step pays ``reward_fn(s_{t+1})`` clipped to ``reward_range`` = (lo, hi), the lowest and highest
      learned reward of the demonstrated states (`demo_reward_range`): a state no demonstration came
      near is worth no more than the best demonstrated state and no less than the worst.
    * A termination is absorbing at ``gamma``: a success (``info[success_key]`` true) pays
      ``hi / (1 - gamma)``, the value of staying in the best demonstrated state for ever; any other
      termination (collision, leaving the workspace) pays ``lo / (1 - gamma)``, the worst one's.
      So no failure pays more than the worst demonstration, and no loop before the goal pays more than
      reaching it.
    * A time-limit truncation pays the clipped ``reward_fn(s_T)`` and is bootstrapped by the algorithm.

    Parameters
    ----------
    venv : VecEnv
        The wrapped vectorised env (Box observations).
    reward_fn : callable (B, d) -> (B,)
        The learned reward, called once per step on the next states of all sub-envs. When a sub-env
        finished and was auto-reset, its final state ``infos[i]["terminal_observation"]`` is used.
    gamma : float in [0, 1)
        The algorithm's discount.
    reward_range : (lo, hi)
        lo <= hi, finite.
    success_key : str
        The info key that is true on a successful termination.

    Each step's ``infos[i]["true_reward"]`` holds the env's own reward.
    """

    def __init__(self, venv: VecEnv, reward_fn: Callable[[np.ndarray], np.ndarray], gamma: float,
                 reward_range: tuple[float, float], success_key: str = "is_success"):
        if not callable(reward_fn):
            raise ValueError(f"reward_fn must be callable (B, d) -> (B,), got {type(reward_fn).__name__}")
        if not 0.0 <= gamma < 1.0:
            raise ValueError(f"gamma must be in [0, 1), got {gamma}")
        lo, hi = (float(v) for v in reward_range)
        if not (np.isfinite([lo, hi]).all() and lo <= hi):
            raise ValueError(f"reward_range must be finite (lo, hi) with lo <= hi, got {reward_range}")
        super().__init__(venv)
        self.reward_fn, self.gamma, self.reward_range, self.success_key = reward_fn, float(gamma), (lo, hi), success_key

    def __getstate__(self):  # sb3 keeps the class's members, which do not pickle; `__setstate__` reads them again
        return {k: v for k, v in self.__dict__.items() if k != "class_attributes"}

    def __setstate__(self, state):
        import inspect

        self.__dict__.update(state, class_attributes=dict(inspect.getmembers(type(self))))

    def reset(self):
        return self.venv.reset()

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
        lo, hi = self.reward_range
        rewards = np.clip(rewards, lo, hi)
        for i in np.flatnonzero(dones):
            if not infos[i].get("TimeLimit.truncated", False):
                if self.success_key not in infos[i]:  # a misspelt key would make every success pay like a crash
                    raise KeyError(f"the env's info at a termination has no {self.success_key!r} key (it has "
                                   f"{sorted(infos[i])}); pass the key it sets as success_key")
                rewards[i] = (hi if infos[i][self.success_key] else lo) / (1.0 - self.gamma)
        for info, true in zip(infos, true_rewards):
            info["true_reward"] = float(true)
        return obs, rewards.astype(np.float32), dones, infos


def silent_logger():
    """An sb3 logger that writes nothing: sb3's default makes a folder in the temp directory per `learn`."""
    from stable_baselines3.common.logger import Logger

    return Logger(folder=None, output_formats=[])


def demo_reward_range(reward_fn: Callable[[np.ndarray], np.ndarray], demo_states) -> tuple[float, float]:
    """(lowest, highest) learned reward over the demonstrated states (a list of (L, d) arrays)."""
    states = np.concatenate([np.asarray(s, dtype=np.float32) for s in demo_states])
    values = np.asarray(reward_fn(states), dtype=np.float64)
    if not np.isfinite(values).all():
        raise ValueError("reward_fn returned non-finite rewards on the demonstrated states")
    return float(values.min()), float(values.max())


def learned_reward_env(env_fn: Callable, reward_fn, gamma: float, reward_range: tuple[float, float],
                       n_envs: int = 4, seed: int = 0) -> LearnedRewardVecEnv:
    """``n_envs`` monitored copies of ``env_fn()`` (seeded seed, seed+1, ...) with the learned reward."""
    if int(n_envs) != n_envs or n_envs < 1:
        raise ValueError(f"n_envs must be a positive integer, got {n_envs}")
    return LearnedRewardVecEnv(make_vec_env(env_fn, n_envs=int(n_envs), seed=seed), reward_fn, gamma, reward_range)


class TqdmCallback(BaseCallback):
    """A progress bar over env steps (`peg_utils.progress`; sb3's own bar needs `rich`, which we do not ship)."""

    def __init__(self, total: int, desc: str = "training", mininterval: float = 10.0):
        super().__init__()
        self.total, self.desc, self.mininterval, self.bar = total, desc, mininterval, None

    def _on_training_start(self) -> None:
        from ..progress import progress

        self.bar = progress(total=self.total, desc=self.desc, unit="steps", mininterval=self.mininterval)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class SuccessCurve(BaseCallback):
    """A learning curve: the success rate of the current policy at ``n_points`` evenly spaced training steps.

    At steps total/n, 2 total/n, ... (the last point is taken on the trained model, after the final
    update) the policy runs the same ``n_episodes`` seeded episodes (`evaluate_success`, deterministic),
    so the points differ only by training. ``points`` is a list of (env steps, success rate); ``seconds``
    is the wall time the evaluations took (so a run's training speed can leave them out).
    """

    def __init__(self, env_fn: Callable, total_timesteps: int, n_points: int = 10, n_episodes: int = 20,
                 seed: int = 0):
        super().__init__()
        if int(n_points) != n_points or n_points < 1 or int(n_episodes) != n_episodes or n_episodes < 1:
            raise ValueError(f"n_points and n_episodes must be positive integers, got {n_points}, {n_episodes}")
        self.env_fn, self.n_episodes, self.seed = env_fn, int(n_episodes), seed
        self.marks = [round(total_timesteps * k / n_points) for k in range(1, int(n_points))]
        self.points: list[tuple[int, float]] = []
        self.seconds = 0.0

    def _evaluate(self) -> None:
        import time

        start = time.perf_counter()
        rate = evaluate_success(self.model, self.env_fn, self.n_episodes, seed=self.seed).rate
        self.points.append((int(self.num_timesteps), rate))
        self.seconds += time.perf_counter() - start

    def _on_step(self) -> bool:
        while len(self.points) < len(self.marks) and self.num_timesteps >= self.marks[len(self.points)]:
            self._evaluate()
        return True

    def _on_training_end(self) -> None:
        self._evaluate()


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
          desc: str = "training", threads: int = 1, callback: BaseCallback | None = None, checkpoint=None,
          checkpoint_seconds: float | None = None, **algo_kwargs):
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
        Show a progress bar.
    threads : int
        torch threads during training (1 by default: the machine is shared).
    callback : sb3 callback, optional
        Called during training besides the progress bar (e.g. a `SuccessCurve`).
    checkpoint : path, optional
        A file for the training state (`peg_utils.rl.checkpoint`), saved every ``checkpoint_seconds``
        (default `checkpoint.CHECKPOINT_SECONDS`). If it holds a state, training goes on from there (``venv``
        and the algorithm's settings are then the saved ones), ``callback`` gets its saved state back, and
        the result is the model an uninterrupted run gives. The file is left for the caller to remove.
    **algo_kwargs
        Passed to the algorithm, e.g. ``n_steps=512`` or ``policy_kwargs=...``.

    Returns
    -------
    The trained sb3 model; its ``trained_seconds`` is the wall time of training over every sitting.
    """
    import stable_baselines3

    if isinstance(algo, str):
        if not hasattr(stable_baselines3, algo):
            raise ValueError(f"unknown sb3 algorithm {algo!r}")
        algo = getattr(stable_baselines3, algo)
    if int(total_timesteps) != total_timesteps or total_timesteps < 1:
        raise ValueError(f"total_timesteps must be a positive integer, got {total_timesteps}")
    algo_kwargs.setdefault("policy", "MlpPolicy")
    from . import checkpoint as ckpt

    with torch_threads(threads):
        saved = ckpt.load(checkpoint) if checkpoint is not None and Path(checkpoint).exists() else None
        if saved is None:
            model = algo(env=venv, seed=seed, verbose=0, device="cpu", **algo_kwargs)
        else:
            venv.close()
            model = saved["model"]
            if callback is not None:
                vars(callback).update(saved["callback"])
        model.set_logger(silent_logger())
        callbacks = [TqdmCallback(int(total_timesteps), desc)] if progress else []
        callbacks += [callback] if callback is not None else []
        if checkpoint is not None:
            clock = ckpt.checkpointer(checkpoint, callback, saved["trained_seconds"] if saved else 0.0,
                                      checkpoint_seconds if checkpoint_seconds is not None else ckpt.CHECKPOINT_SECONDS)
            callbacks.append(clock)
        start = time.perf_counter()
        model.learn(int(total_timesteps) - model.num_timesteps, callback=callbacks, reset_num_timesteps=saved is None)
        model.trained_seconds = clock.trained_seconds() if checkpoint is not None else time.perf_counter() - start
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

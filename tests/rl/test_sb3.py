"""Tests of peg_utils.rl.sb3: learned-reward VecEnv, training helper, success-rate evaluation."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from peg_utils.rl import sb3 as rl_sb3


class Walk(gym.Env):
    """1-D walk: obs [position, 1]; action > 0 steps +1, else -1. Reaching +3 succeeds (reward 10),
    reaching -3 fails (reward -10); truncated after `horizon` steps."""

    def __init__(self, horizon=10):
        self.observation_space = spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.horizon = horizon

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos, self.t = 0.0, 0
        return np.array([self.pos, 1.0], np.float32), {}

    def step(self, action):
        self.pos += 1.0 if float(np.asarray(action).ravel()[0]) > 0 else -1.0
        self.t += 1
        success, failure = self.pos >= 3, self.pos <= -3
        reward = 10.0 if success else -10.0 if failure else 0.0
        truncated = not (success or failure) and self.t >= self.horizon
        return np.array([self.pos, 1.0], np.float32), reward, success or failure, truncated, {"is_success": success}


class CountingReward:
    """reward = position, recording every batch it was called on."""

    def __init__(self):
        self.calls = []

    def __call__(self, X):
        self.calls.append(np.array(X))
        return X[:, 0]


def step_all(venv, actions):
    venv.step_async(np.asarray(actions, dtype=np.float32).reshape(venv.num_envs, 1))
    return venv.step_wait()


WIDE = (-100.0, 100.0)  # a reward range that clips nothing here


def test_reward_is_the_learned_reward_of_the_state_reached_in_one_batch():
    fn = CountingReward()
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk, Walk, Walk]), fn, 0.9, WIDE)
    venv.reset()
    obs, rewards, dones, infos = step_all(venv, [1, -1, 1])
    np.testing.assert_allclose(rewards, [1, -1, 1])
    assert len(fn.calls) == 1 and fn.calls[0].shape == (3, 2)  # one batched call per step
    assert [i["true_reward"] for i in infos] == [0.0, 0.0, 0.0]
    assert rewards.dtype == np.float32


def test_a_truncated_episode_is_rewarded_for_its_terminal_observation_not_the_reset_state():
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([lambda: Walk(horizon=2)] * 2), CountingReward(), 0.9, WIDE)
    venv.reset()
    step_all(venv, [1, -1])
    obs, rewards, dones, infos = step_all(venv, [1, -1])
    assert dones.tolist() == [True, True] and all(i["TimeLimit.truncated"] for i in infos)
    np.testing.assert_allclose(obs[:, 0], [0, 0])  # auto-reset happened
    np.testing.assert_allclose(rewards, [2, -2])  # but the reward is for where the episode ended


def test_terminal_rule_success_absorbs_at_the_best_failure_at_the_worst_demonstrated_reward():
    """Walk ends at +3 (success) or -3 (failure); the learned reward there is 3 / -3, but the rule pays
    hi / (1 - gamma) and lo / (1 - gamma) whatever the reward of the final state."""
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk, Walk]), CountingReward(), 0.5, (-1.0, 2.0))
    venv.reset()
    for _ in range(2):
        _, rewards, _, _ = step_all(venv, [1, -1])
    np.testing.assert_allclose(rewards, [2.0, -1.0])  # positions 2 and -2: -2 is clipped to lo
    _, rewards, dones, infos = step_all(venv, [1, -1])
    assert dones.tolist() == [True, True] and infos[0]["is_success"] and not infos[1]["is_success"]
    np.testing.assert_allclose(rewards, [2.0 / 0.5, -1.0 / 0.5])
    assert [i["true_reward"] for i in infos] == [10.0, -10.0]


def test_a_failure_never_pays_more_than_the_worst_demonstrated_state_even_where_the_reward_is_high():
    high_everywhere = lambda X: np.full(len(X), 50.0)  # noqa: E731
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk]), high_everywhere, 0.9, (0.5, 1.0))
    venv.reset()
    for _ in range(3):
        _, rewards, dones, _ = step_all(venv, [-1])
    assert dones.tolist() == [True]
    np.testing.assert_allclose(rewards, [0.5 / (1 - 0.9)], rtol=1e-6)


def test_a_misspelt_success_key_fails_loudly_at_the_first_termination():
    """With a wrong key every reached goal would silently pay like a crash."""
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk]), CountingReward(), 0.9, WIDE, success_key="succes")
    venv.reset()
    step_all(venv, [1])
    step_all(venv, [1])
    with pytest.raises(KeyError, match="no 'succes' key.*is_success"):
        step_all(venv, [1])


def test_demo_reward_range_is_the_min_and_max_over_every_demonstrated_state():
    lo, hi = rl_sb3.demo_reward_range(CountingReward(), [np.array([[1.0, 1], [4, 1]]), np.array([[-2.0, 1]])])
    assert (lo, hi) == (-2.0, 4.0)
    with pytest.raises(ValueError, match="non-finite"):
        rl_sb3.demo_reward_range(lambda X: np.full(len(X), np.inf), [np.zeros((2, 2))])


@pytest.mark.parametrize("fn, match", [(lambda X: X[:1, 0], "finite rewards"),
                                       (lambda X: np.full(len(X), np.nan), "finite rewards")])
def test_bad_reward_outputs_are_rejected(fn, match):
    venv = rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk, Walk]), fn, 0.9, WIDE)
    venv.reset()
    with pytest.raises(ValueError, match=match):
        step_all(venv, [1, 1])


def test_constructor_rejects_bad_arguments():
    with pytest.raises(ValueError, match="callable"):
        rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk]), 3.0, 0.9, WIDE)
    with pytest.raises(ValueError, match="gamma"):
        rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk]), CountingReward(), 1.0, WIDE)
    for bad in ((2.0, 1.0), (0.0, np.nan)):
        with pytest.raises(ValueError, match="reward_range"):
            rl_sb3.LearnedRewardVecEnv(DummyVecEnv([Walk]), CountingReward(), 0.9, bad)
    with pytest.raises(ValueError, match="n_envs"):
        rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=0)


def test_learned_reward_env_is_seeded_and_monitored():
    venv = rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=2, seed=4)
    assert venv.num_envs == 2
    venv.reset()
    for _ in range(3):
        _, _, dones, infos = step_all(venv, [1, 1])
    assert dones.all() and "episode" in infos[0]  # Monitor reports the env's own return
    assert infos[0]["episode"]["r"] == 10.0


def test_evaluate_success_counts_successes_with_a_wilson_interval():
    always_right = rl_sb3.evaluate_success(lambda obs: np.array([1.0]), Walk, n_episodes=20, seed=0)
    assert (always_right.successes, always_right.n, always_right.rate) == (20, 20, 1.0)
    lo, hi = always_right.ci95
    assert lo == pytest.approx(0.8389, abs=1e-3) and hi == pytest.approx(1.0)
    never = rl_sb3.evaluate_success(lambda obs: np.array([-1.0]), Walk, n_episodes=10)
    assert never.successes == 0 and never.ci95[0] == 0.0 and 0.2 < never.ci95[1] < 0.35


class SilentWalk(Walk):
    """Walk whose info has no success key (as MirNavEnv had before it adopted ``is_success``)."""

    def step(self, action):
        obs, reward, terminated, truncated, _ = super().step(action)
        return obs, reward, terminated, truncated, {}


class NeverEnds(Walk):
    """Walk with neither a goal nor a time limit."""

    def step(self, action):
        obs, reward, _, _, info = super().step(action)
        return obs, reward, False, False, info


def test_evaluate_success_fails_loudly_on_a_missing_success_key():
    with pytest.raises(ValueError, match="no 'is_success' key"):
        rl_sb3.evaluate_success(lambda obs: np.array([1.0]), SilentWalk, n_episodes=2)


def test_evaluate_success_counts_time_limits_and_capped_episodes_apart():
    stay = lambda obs: np.array([1.0 if obs[0] < 1 else -1.0])  # noqa: E731 - oscillates, never ends
    limited = rl_sb3.evaluate_success(stay, Walk, n_episodes=4)
    assert (limited.successes, limited.truncated, limited.cut) == (0, 4, 0)
    capped = rl_sb3.evaluate_success(stay, NeverEnds, n_episodes=3, max_steps=20)
    assert (capped.successes, capped.truncated, capped.cut) == (0, 0, 3)
    right = rl_sb3.evaluate_success(lambda obs: np.array([1.0]), Walk, n_episodes=2)
    assert (right.successes, right.truncated, right.cut) == (2, 0, 0)


def test_td3_trains_and_evaluates_on_a_learned_reward():
    venv = rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=1, seed=0)
    model = rl_sb3.train("TD3", venv, 200, seed=0, learning_starts=50, buffer_size=500, batch_size=32,
                         policy_kwargs={"net_arch": [16, 16]})
    assert model.num_timesteps >= 200 and model.replay_buffer.size() > 0
    rate = rl_sb3.evaluate_success(model, Walk, n_episodes=2)
    assert rate == rl_sb3.evaluate_success(model, Walk, n_episodes=2)  # deterministic actions, seeded episodes
    assert rate.n == 2 and rate.cut == 0  # Walk always ends (goal, failure or its time limit)


class RandomStartWalk(Walk):
    """Walk starting at -2 or +2, drawn from the env's seeded rng."""

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed)
        self.pos = float(self.np_random.choice([-2.0, 2.0]))
        return np.array([self.pos, 1.0], np.float32), info


def test_evaluate_success_seeds_episode_k_with_seed_plus_k():
    toward_nearest_end = lambda obs: np.array([np.sign(obs[0])])  # noqa: E731
    result = rl_sb3.evaluate_success(toward_nearest_end, RandomStartWalk, n_episodes=30, seed=7)
    starts = [RandomStartWalk().reset(seed=7 + k)[0][0] for k in range(30)]
    assert result.successes == sum(s > 0 for s in starts)
    assert 0 < result.successes < 30
    assert rl_sb3.evaluate_success(toward_nearest_end, RandomStartWalk, n_episodes=30, seed=7) == result


def test_success_interval_matches_statsmodels_and_validates():
    s = rl_sb3.success_interval(80, 100)
    assert s.rate == 0.8 and s.ci95 == pytest.approx((0.7112, 0.8666), abs=1e-4)
    with pytest.raises(ValueError):
        rl_sb3.success_interval(5, 4)
    with pytest.raises(ValueError, match="n_episodes"):
        rl_sb3.evaluate_success(lambda o: np.array([1.0]), Walk, n_episodes=0)


def test_train_runs_ppo_seeded_and_restores_torch_threads():
    import tempfile
    from pathlib import Path

    import torch

    logs = set(Path(tempfile.gettempdir()).glob("SB3-*"))
    before = torch.get_num_threads()
    models = [rl_sb3.train("PPO", rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=2, seed=0), 128,
                           seed=1, progress=True, n_steps=32, batch_size=32, n_epochs=2) for _ in range(2)]
    assert torch.get_num_threads() == before
    assert set(Path(tempfile.gettempdir()).glob("SB3-*")) == logs  # sb3 wrote no log folder outside the test
    assert models[0].num_timesteps >= 128
    obs = np.array([[0.0, 1.0], [2.0, 1.0]], np.float32)
    np.testing.assert_array_equal(models[0].predict(obs, deterministic=True)[0],
                                  models[1].predict(obs, deterministic=True)[0])
    # the two identically seeded models behave identically on identically seeded episodes
    rates = [rl_sb3.evaluate_success(m, Walk, n_episodes=3, seed=5) for m in models]
    assert rates[0] == rates[1] and rates[0].n == 3


def test_train_validates_arguments():
    venv = rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=1)
    with pytest.raises(ValueError, match="unknown sb3 algorithm"):
        rl_sb3.train("NotAnAlgo", venv, 10)
    with pytest.raises(ValueError, match="total_timesteps"):
        rl_sb3.train("PPO", venv, 0)


def test_success_curve_evaluates_the_same_episodes_at_evenly_spaced_steps_and_after_training():
    venv = rl_sb3.learned_reward_env(Walk, CountingReward(), 0.9, WIDE, n_envs=2, seed=0)
    curve = rl_sb3.SuccessCurve(Walk, 256, n_points=4, n_episodes=3, seed=11)
    model = rl_sb3.train("PPO", venv, 256, seed=0, progress=False, callback=curve, n_steps=32, batch_size=32,
                         n_epochs=1)
    steps = [s for s, _ in curve.points]
    assert len(steps) == 4 and steps == sorted(steps) and steps[-1] == model.num_timesteps
    assert steps[0] >= 64 and all(r in (0.0, 1 / 3, 2 / 3, 1.0) for _, r in curve.points)
    assert curve.points[-1][1] == rl_sb3.evaluate_success(model, Walk, n_episodes=3, seed=11).rate
    with pytest.raises(ValueError, match="positive integers"):
        rl_sb3.SuccessCurve(Walk, 100, n_points=0)

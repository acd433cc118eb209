"""Tabular Double Q-learning (with the reconstructed LfD-STL changes) and success-rate evaluation."""

import numpy as np
import pytest

from peg_utils.experiments.grid.env import GridWorldEnv
from peg_utils.rl import tabular as rl


def goal_mask(env):
    return np.arange(env.n_states) == env.goal


def train(env, R, episodes, seed=0, **kw):
    return rl.double_q_learning(env.P, R, env.start, env.terminal, env.horizon, episodes,
                                goal=goal_mask(env), unsafe=env.obstacle_mask, seed=seed, **kw)


def path_length(env, policy):
    s, steps = env.start, 0
    while not env.terminal[s] and steps < env.horizon:
        s, steps = env.moves[s, policy[s]], steps + 1
    return s, steps


def test_solves_a_deterministic_3x3_grid():
    env = GridWorldEnv(3, 0.0, obstacles=[(1, 1)], horizon=20)
    R = np.zeros(9)
    R[env.goal] = 1.0
    res = train(env, R, 500)
    end, steps = path_length(env, res.policy)
    assert end == env.goal and steps == env.T_goal == 4
    assert rl.success_rate(env.P, res.policy, env.start, env.goal, env.terminal, env.horizon) == 1.0


def test_terminal_targets_of_goal_and_unsafe_cells():
    env = GridWorldEnv(3, 0.0, obstacles=[(1, 1)], horizon=20)
    R = np.full(9, 0.1)
    R[env.goal] = -0.5  # replaced: reaching the goal pays M = max|R| = 0.5 for ever
    res = train(env, R, 3000, gamma=0.8)
    Q = (res.Q1 + res.Q2) / 2
    # (1, 0) --right--> obstacle (1, 1) pays -M once; (2, 1) --right--> goal pays M / (1 - gamma)
    assert Q[3, 2] == pytest.approx(-0.5, abs=0.02)
    assert Q[7, 2] == pytest.approx(0.5 / 0.2, abs=0.02)


def test_state_rewards_are_paid_once_per_episode():
    # 2x2 grid, one rewarding cell next to the start and no other reward: paid on every entry,
    # bouncing 0 <-> 1 would be worth 1 / (1 - gamma^2) = 2.78; paid once, no action is worth 1
    env = GridWorldEnv(2, 0.0, obstacles=[], horizon=20)
    R = np.zeros(4)
    R[1] = 1.0
    for seed in range(3):
        res = rl.double_q_learning(env.P, R, 0, env.terminal, env.horizon, 3000, seed=seed)
        assert ((res.Q1 + res.Q2) / 2).max() < 1.0


def test_seeded_runs_are_reproducible():
    env = GridWorldEnv(5, 0.2, seed=0, density=0.1)
    R = np.linspace(-1, 1, env.n_states)
    a, b = train(env, R, 300, seed=7), train(env, R, 300, seed=7)
    np.testing.assert_array_equal(a.Q1, b.Q1)
    assert not np.array_equal(a.Q1, train(env, R, 300, seed=8).Q1)


def test_sampling_tables_reproduce_P():
    env = GridWorldEnv(5, 0.3, obstacles=[(2, 2)])
    succ, cum = rl.sampling_tables(env.P)
    u = np.random.default_rng(0).random(40_000)
    for s, a in [(0, 0), (11, 2), (12, 1)]:
        k = (cum[s, a][None, :] <= u[:, None]).sum(axis=1)
        freq = np.bincount(succ[s, a, k], minlength=env.n_states) / u.size
        np.testing.assert_allclose(freq, env.P[s, a], atol=0.01)


def test_rollouts_and_optimal_success():
    env = GridWorldEnv(4, 0.0, obstacles=[(1, 1)])
    right_then_down = np.where(np.arange(16) % 4 < 3, 2, 1)  # along row 0, then down column 3
    into_obstacle = np.where(np.arange(16) == 0, 1, 2)       # down, then right into (1, 1)
    assert rl.success_rate(env.P, right_then_down, 0, env.goal, env.terminal, env.horizon) == 1.0
    assert rl.success_rate(env.P, into_obstacle, 0, env.goal, env.terminal, env.horizon) == 0.0
    assert rl.optimal_success(env.P, 0, env.goal, env.terminal, env.horizon) == pytest.approx(1.0)
    assert rl.optimal_success(env.P, 0, env.goal, env.terminal, env.T_goal - 1) == 0.0
    slippery = GridWorldEnv(4, 0.3, obstacles=[(1, 1)])
    best = rl.optimal_success(slippery.P, 0, slippery.goal, slippery.terminal, slippery.horizon)
    rate = rl.success_rate(slippery.P, right_then_down, 0, slippery.goal, slippery.terminal,
                           slippery.horizon, trials=4000, seed=1)
    assert 0 < rate <= best + 0.03 and best < 1


def test_epsilon_schedule_and_input_checks():
    eps = rl.epsilon_schedule(100, 1.0, 0.05, 0.5)
    assert eps[0] == 1.0 and np.all(np.diff(eps) <= 0) and eps[50:].max() == pytest.approx(0.05)
    env = GridWorldEnv(3, 0.1, obstacles=[])
    with pytest.raises(ValueError, match="rewards"):
        rl.double_q_learning(env.P, np.zeros(4), 0, env.terminal, 5, 10)
    with pytest.raises(ValueError, match="unsafe"):
        rl.double_q_learning(env.P, np.zeros(9), 0, env.terminal, 5, 10, unsafe=np.ones(9, bool))
    with pytest.raises(ValueError, match="probability"):
        rl.double_q_learning(env.P * 2, np.zeros(9), 0, env.terminal, 5, 10)
    with pytest.raises(ValueError, match="policy"):
        rl.success_rate(env.P, np.full(9, 7), 0, env.goal, env.terminal, 5)

"""Tabular RL helpers: the exploration schedule's floor and the rollout's full horizon."""

import numpy as np
import pytest

from peg_utils.rl.tabular import epsilon_schedule, rollout_success, success_rate


def test_epsilon_never_falls_below_its_end_value_after_the_decay():
    eps = epsilon_schedule(100, eps_start=1.0, eps_end=0.05, decay_frac=0.5)
    assert eps[0] == 1.0 and np.all(np.diff(eps) <= 0)
    assert eps.min() == pytest.approx(0.05) and np.all(eps >= 0.05 - 1e-12)
    assert np.allclose(eps[50:], 0.05)  # flat at eps_end once the decay is over


def chain(n):
    """A deterministic corridor 0 -> 1 -> ... -> n - 1 (the goal, absorbing) under its one action."""
    P = np.zeros((n, 1, n))
    for s in range(n - 1):
        P[s, 0, s + 1] = 1.0
    P[n - 1, 0, n - 1] = 1.0
    terminal = np.zeros(n, dtype=bool)
    terminal[n - 1] = True
    return P, terminal


def test_a_goal_exactly_horizon_steps_away_is_reached_within_the_horizon():
    P, terminal = chain(4)  # the goal is 3 steps from the start
    policy = np.zeros(4, dtype=int)
    assert rollout_success(P, policy, 0, 3, terminal, horizon=3, trials=5).all()
    assert not rollout_success(P, policy, 0, 3, terminal, horizon=2, trials=5).any()
    assert success_rate(P, policy, 0, 3, terminal, horizon=3, trials=5) == 1.0

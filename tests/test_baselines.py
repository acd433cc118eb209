"""Tabular MaxEnt / MCE IRL: feature matching on tiny MDPs, visitation bookkeeping, input checks."""

import numpy as np
import pytest

from peg_utils import baselines as bl
from peg_utils.experiments.grid.env import GridWorldEnv


def tiny(p=0.1):
    return GridWorldEnv(3, p, obstacles=[(1, 1)], horizon=6)


def tables(env):
    return bl._successors(env.P)


@pytest.mark.parametrize("discount", [1.0, 0.8])
@pytest.mark.parametrize("method", bl.IRL_METHODS)
def test_recovers_feature_expectations_of_a_soft_optimal_expert(method, discount):
    env = tiny()
    succ, prob = tables(env)
    R_true = np.random.default_rng(0).normal(0, 1, env.n_states)
    pis = bl.soft_policy(R_true, succ, prob, env.terminal, env.horizon + 1, method, discount)
    mu = bl.expected_visitation(pis, succ, prob, env.terminal, env.start, discount)
    res = bl.irl_from_visitation(env.P, env.terminal, env.start, mu, env.horizon, method,
                                 iterations=3000, lr=0.5, tol=1e-6, discount=discount)
    np.testing.assert_allclose(res.svf, mu, atol=1e-4)
    assert res.grad_norms[-1] < 1e-4 < res.grad_norms[0]


def sample(env, pis, n, rng):
    """Trajectories (state sequences) of the time-varying policy pis on env."""
    out = []
    for _ in range(n):
        s, states = env.start, [env.start]
        for pi in pis:
            if env.terminal[s]:
                break
            a = rng.choice(4, p=pi[s])
            s = rng.choice(env.n_states, p=env.P[s, a])
            states.append(s)
        out.append(states)
    return out


def test_mce_matches_the_visitation_of_sampled_demonstrations():
    env = tiny(p=0.2)
    succ, prob = tables(env)
    R_true = np.zeros(env.n_states)
    R_true[env.goal] = 3.0
    pis = bl.soft_policy(R_true, succ, prob, env.terminal, env.horizon + 1, "mce")
    demos = sample(env, pis, 3000, np.random.default_rng(1))
    res = bl.mce_irl(env.P, env.terminal, env.start, demos, env.horizon, iterations=2000)
    mu = bl.visitation_counts(demos, env.n_states)
    np.testing.assert_allclose(res.svf, mu, atol=2e-3)
    # the learned reward puts the goal above every other cell, like the expert's
    assert res.rewards.argmax() == env.goal


def test_maxent_and_mce_agree_on_deterministic_dynamics():
    env = tiny(p=0.0)
    demos = [[0, 1, 2, 5, 8], [0, 3, 6, 7, 8]]
    a = bl.maxent_irl(env.P, env.terminal, env.start, demos, env.horizon, iterations=50)
    b = bl.mce_irl(env.P, env.terminal, env.start, demos, env.horizon, iterations=50)
    np.testing.assert_allclose(a.rewards, b.rewards, atol=1e-9)


def test_expected_visitation_counts_each_step_once():
    env = tiny(p=0.3)
    succ, prob = tables(env)
    T = env.horizon + 1
    pis = bl.soft_policy(np.zeros(env.n_states), succ, prob, env.terminal, T, "mce")
    D = bl.expected_visitation(pis, succ, prob, env.terminal, env.start)
    assert D[env.start] >= 1.0
    assert 1.0 < D.sum() <= T + 1e-12  # runs end early only at terminal cells
    np.testing.assert_allclose(pis.sum(axis=2), 1.0)


def test_visitation_counts_and_input_checks():
    np.testing.assert_allclose(bl.visitation_counts([[0, 1, 1], [0]], 3), [1.0, 1.0, 0.0])
    np.testing.assert_allclose(bl.visitation_counts([[0, 1, 1], [0]], 3, discount=0.5), [1.0, 0.375, 0.0])
    env = tiny()
    with pytest.raises(ValueError, match="method"):
        bl.irl(env.P, env.terminal, 0, [[0, 1]], 6, method="bc")
    with pytest.raises(ValueError, match="horizon"):
        bl.irl(env.P, env.terminal, 0, [[0] * 9], 6)
    with pytest.raises(ValueError, match="discount"):
        bl.irl(env.P, env.terminal, 0, [[0, 1]], 6, discount=0.0)
    with pytest.raises(ValueError, match="demonstration 0"):
        bl.visitation_counts([[0, 99]], 9)
    with pytest.raises(ValueError, match="at least one"):
        bl.visitation_counts([], 9)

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
def test_known_answer_feature_expectations_of_a_soft_optimal_expert(method, discount):
    """mu is the exact visitation of the soft-optimal policy of a known reward: the fit (no penalty)
    reaches the tolerance and reproduces that visitation."""
    env = tiny()
    succ, prob = tables(env)
    R_true = np.random.default_rng(0).normal(0, 1, env.n_states)
    pis = bl.soft_policy(R_true, succ, prob, env.terminal, env.horizon + 1, method, discount)
    mu = bl.expected_visitation(pis, succ, prob, env.terminal, env.start, discount)
    res = bl.irl_from_visitation(env.P, env.terminal, env.start, mu, env.horizon, method, tol=1e-6,
                                 discount=discount, iterations=5000, l2=0.0)
    assert res.converged and res.grad_max < 1e-6 < res.grad_history[0]
    np.testing.assert_allclose(res.svf, mu, atol=1e-5)
    assert res.gap < 1e-4


def test_the_mce_gradient_is_the_derivative_of_the_soft_value():
    """MCE's D is exactly d V_0(start) / d theta (finite differences), so L-BFGS works on a true objective."""
    env, discount = tiny(p=0.3), 0.8
    succ, prob = tables(env)
    theta = np.random.default_rng(2).normal(0, 1, env.n_states)
    T = env.horizon + 1
    D = bl.expected_visitation(bl.soft_policy(theta, succ, prob, env.terminal, T, "mce", discount), succ, prob,
                               env.terminal, env.start, discount)
    h, fd = 1e-6, np.empty(env.n_states)
    for s in range(env.n_states):
        e = np.eye(env.n_states)[s] * h
        up = bl._backward(theta + e, succ, prob, env.terminal, T, "mce", discount)[1][env.start]
        down = bl._backward(theta - e, succ, prob, env.terminal, T, "mce", discount)[1][env.start]
        fd[s] = (up - down) / (2 * h)
    np.testing.assert_allclose(D, fd, atol=1e-7)


@pytest.mark.parametrize("discount", [1.0, 0.8])
@pytest.mark.parametrize("method", bl.IRL_METHODS)
def test_converges_on_a_few_slipping_demonstrations_with_the_penalty(method, discount):
    """Eight sampled demonstrations (slips included, one giving up): with the penalty the fit reaches
    the tolerance, and the gap it leaves is the penalty's pull."""
    env = tiny(p=0.2)
    succ, prob = tables(env)
    R_true = np.zeros(env.n_states)
    R_true[env.goal] = 2.0
    pis = bl.soft_policy(R_true, succ, prob, env.terminal, env.horizon + 1, "mce", discount)
    demos = sample(env, pis, 8, np.random.default_rng(4))
    demos[-1] = demos[-1][:2]  # a user giving up after one step
    res = bl.irl(env.P, env.terminal, env.start, demos, env.horizon, method, discount=discount)
    assert res.converged and res.grad_max < 1e-4
    assert res.l2 == bl.L2
    mu = bl.visitation_counts(demos, env.n_states, discount)
    # at the optimum the gradient is zero, so the gap left is exactly the penalty's pull l2 * theta
    np.testing.assert_allclose(mu - res.svf, res.l2 * res.rewards, atol=1e-4)


@pytest.mark.parametrize("method", bl.IRL_METHODS)
def test_an_infeasible_demonstration_is_flagged_without_the_penalty(method):
    """One step, one slip: the demonstration went down (0 -> 3), which no action does with probability
    above 0.8, so no reward matches it (L1 gap >= 2 * 0.2): the plain fit is flagged, the penalised fit converges."""
    env = GridWorldEnv(3, 0.2, obstacles=[(1, 1)], horizon=1)
    assert env.P[0, :, 3].max() == pytest.approx(0.8)
    plain = bl.irl(env.P, env.terminal, env.start, [[0, 3]], env.horizon, method, l2=0.0, iterations=300)
    assert not plain.converged and plain.grad_max >= 1e-4
    assert plain.gap >= 0.4 - 1e-6
    assert bl.irl(env.P, env.terminal, env.start, [[0, 3]], env.horizon, method).converged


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
    res = bl.mce_irl(env.P, env.terminal, env.start, demos, env.horizon, l2=1e-4)
    mu = bl.visitation_counts(demos, env.n_states)
    assert res.converged
    np.testing.assert_allclose(res.svf, mu, atol=2e-3)
    # the learned reward puts the goal above every other cell, like the expert's
    assert res.rewards.argmax() == env.goal


def test_maxent_and_mce_agree_on_deterministic_dynamics():
    env = tiny(p=0.0)
    demos = [[0, 1, 2, 5, 8], [0, 3, 6, 7, 8]]
    a = bl.maxent_irl(env.P, env.terminal, env.start, demos, env.horizon, tol=1e-8, iterations=5000)
    b = bl.mce_irl(env.P, env.terminal, env.start, demos, env.horizon, tol=1e-8)
    assert a.converged and b.converged
    np.testing.assert_allclose(a.rewards, b.rewards, atol=1e-6)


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
    with pytest.raises(ValueError, match="l2"):
        bl.irl(env.P, env.terminal, 0, [[0, 1]], 6, l2=-1.0)
    with pytest.raises(ValueError, match="demonstration 0"):
        bl.visitation_counts([[0, 99]], 9)
    with pytest.raises(ValueError, match="at least one"):
        bl.visitation_counts([], 9)

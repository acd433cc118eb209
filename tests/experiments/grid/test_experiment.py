"""The grid-world experiment (notebook 01): rewards by hand on a 3x3 grid, the seed protocol, the
interval, and the configuration."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from peg_utils.experiments.grid import experiment as ge
from peg_utils.experiments.grid.demos import GridDemos, scores
from peg_utils.experiments.grid.env import GridWorldEnv
from peg_utils.stats import rate_interval

T1 = np.tanh(1.0)


@pytest.fixture
def tiny():
    """3x3, obstacle in the centre, no slips. Demo A goes round the top to the goal in 4 steps;
    demo B walks into the obstacle. Robustness (cells): A = (0, 1, 1), B = (-1, -1, -1)."""
    env = GridWorldEnv(3, 0.0, obstacles=[(1, 1)])
    states = [np.array([0, 1, 2, 5, 8]), np.array([0, 3, 4])]
    actions = [np.zeros(len(s) - 1, dtype=int) for s in states]
    return GridDemos(env, states, actions, ["A", "B"], scores(env, states))


def test_robustness_of_the_tiny_demos(tiny):
    np.testing.assert_array_equal(tiny.Z.to_numpy(), [[0.0, 1.0, 1.0], [-1.0, -1.0, -1.0]])


def test_peglearn_rewards_by_hand(tiny):
    """tanh Z: A = (0, t, t), B = (-t, -t, -t) with t = tanh 1. Alg. 1 at eps = 0.1: only A has
    edges, phi2 -> phi1 and phi3 -> phi1 (t each); the means (t/2) pass eps, so w = (1, 3, 3),
    w_hat = w / 7, r_A = 6t/7, r_B = -t. Cell rewards: r_d (k+1) / L_d averaged over visits."""
    res = ge.lfdstl_rewards(tiny, "peglearn")
    assert res.graph.edge_set() == {("phi2", "phi1"), ("phi3", "phi1")}
    assert res.weights.tolist() == [1, 3, 3]
    rA, rB = 6 * T1 / 7, -T1
    np.testing.assert_allclose(res.demo_scores, [rA, rB])
    expected = np.zeros(9)
    expected[[1, 2, 5, 8]] = rA * np.array([2, 3, 4, 5]) / 5
    expected[[3, 4]] = rB * np.array([2, 3]) / 3
    expected[0] = (rA / 5 + rB / 3) / 2
    np.testing.assert_allclose(res.values, expected)


def test_user_dag_rewards_by_hand(tiny):
    """The user's DAG phi1 -> phi2 -> phi3 (+ phi1 -> phi3): w = (3, 2, 1), r_A = 3t/6, r_B = -t."""
    res = ge.lfdstl_rewards(tiny, "manual")
    assert res.weights.tolist() == [3, 2, 1]
    np.testing.assert_allclose(res.demo_scores, [T1 / 2, -T1])
    np.testing.assert_allclose(res.values[[8, 4]], [T1 / 2, -T1])


def test_evaluate_trains_seeds_0_to_k_and_scores_each_on_its_own_evaluation_seed(monkeypatch, tiny):
    calls = []

    class Trained:
        policy, train_seconds = np.zeros(9, dtype=int), 0.0

    def fake_train(P, R, start, terminal, horizon, episodes, **kw):
        calls.append(("train", kw["seed"], episodes, kw["gamma"], kw["alpha"]))
        return Trained()

    def fake_success(P, policy, start, goal, terminal, horizon, trials, seed):
        calls.append(("eval", seed, trials))
        return seed / 100_000

    monkeypatch.setattr(ge.rl, "double_q_learning", fake_train)
    monkeypatch.setattr(ge.rl, "success_rate", fake_success)
    rows, policies = ge.evaluate(tiny.env, np.zeros(9), seeds=3, episodes=7, trials=11)
    assert policies.shape == (3, 9)
    assert calls == [("train", 0, 7, ge.GAMMA, ge.ALPHA), ("eval", 10_000, 11),
                     ("train", 1, 7, ge.GAMMA, ge.ALPHA), ("eval", 10_001, 11),
                     ("train", 2, 7, ge.GAMMA, ge.ALPHA), ("eval", 10_002, 11)]
    assert [r["seed"] for r in rows] == [0, 1, 2] and rows[2]["success"] == 0.10002


def test_summarize_groups_and_counts_seeds():
    df = pd.DataFrame({"method": ["a", "a", "b", "b"], "success": [0.5, 0.7, 0.2, 0.2]})
    out = ge.summarize(df, ["method"]).set_index("method")
    assert out.loc["a", "success"] == pytest.approx(0.6) and out.loc["b", "seeds"] == 2
    assert out.loc["b", "ci_lo"] == out.loc["b", "ci_hi"] == pytest.approx(0.2)
    assert out.loc["a", "ci_over"] == "seeds" and out.loc["a", "n_layouts"] == 1


def test_with_several_layouts_the_interval_is_over_the_layout_means():
    """Layout means 0.6, 0.8, 0.4 (two seeds each): the t-interval of those three numbers."""
    df = pd.DataFrame({"method": "a", "layout": [0, 0, 1, 1, 2, 2],
                       "success": [0.5, 0.7, 0.8, 0.8, 0.3, 0.5]})
    out = ge.summarize(df, ["method"]).iloc[0]
    mean, ci = rate_interval([0.6, 0.8, 0.4])
    assert out["success"] == pytest.approx(mean) and [out["ci_lo"], out["ci_hi"]] == pytest.approx(ci)
    assert out["n_layouts"] == 3 and out["seeds"] == 2 and out["ci_over"] == "layouts"


def test_m_needed_is_the_smallest_m_reaching_90_percent_of_the_optimum():
    summary = pd.DataFrame({"method": ["a"] * 3 + ["b"] * 3, "m": [2, 8, 32] * 2,
                            "success": [0.5, 0.73, 0.9, 0.1, 0.2, 0.71]})
    assert ge.m_needed(summary, optimal=0.8) == {"a": 8, "b": None}  # 0.9 * 0.8 = 0.72


def test_m_needed_counts_a_success_exactly_at_the_target_as_reaching_it():
    summary = pd.DataFrame({"method": ["a"] * 3, "m": [2, 8, 32], "success": [0.5, 0.75, 0.9]})
    assert ge.m_needed(summary, optimal=1.0, fraction=0.75) == {"a": 8}  # 0.75 >= 0.75 (exact in binary)


def test_reachable_cells_and_agreement():
    env = GridWorldEnv(3, 0.0, obstacles=[(1, 1)])
    right_then_down = np.array([2, 2, 1, 1, 0, 1, 2, 2, 0])  # 0 -> 1 -> 2 -> 5 -> 8
    cells = ge.reachable(env, right_then_down)
    assert np.flatnonzero(cells).tolist() == [0, 1, 2, 5]
    other = right_then_down.copy()
    other[5] = 0  # disagrees on one of the four reachable cells
    other[6] = 3  # and on an unreachable one, which does not count
    assert ge.agreement(right_then_down, other, cells) == 0.75
    assert ge.rl.success_rate(env.P, ge.optimal_policy(env), env.start, env.goal, env.terminal,
                              env.horizon) == 1.0


def test_rescaled_scores_keep_the_order_and_span_minus_one_to_one(tiny):
    res = ge.infer(tiny, "manual (r rescaled)")
    np.testing.assert_allclose(res.demo_scores, [1.0, -1.0])
    np.testing.assert_allclose(res.values[[8, 4]], [1.0, -1.0])
    assert ge.infer(tiny, "peglearn (r rescaled)").values == pytest.approx(res.values)


def test_paired_difference_is_over_layouts():
    df = pd.DataFrame({"size": 5, "layout": [0, 0, 1, 1, 2, 2] * 2, "method": ["a"] * 6 + ["b"] * 6,
                       "success": [0.8, 0.6, 0.9, 0.9, 0.5, 0.5, 0.6, 0.6, 0.8, 0.8, 0.6, 0.6]})
    out = ge.paired_difference(df, "a", "b").iloc[0]
    d = np.array([0.1, 0.1, -0.1])
    half = stats.t.ppf(0.975, 2) * d.std(ddof=1) / np.sqrt(3)
    assert out["difference"] == pytest.approx(d.mean()) and out["n_layouts"] == 3
    assert [out["ci_lo"], out["ci_hi"]] == pytest.approx([d.mean() - half, d.mean() + half])

"""Tests of peg_utils.rewards: the reconstructed LfD-STL reward inference (docs/design.md, section 6)."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.peglearn import PerformanceGraph, learn_graph
from peg_utils.rewards import (
    LfDSTLRewards,
    RewardModel,
    demo_scores,
    fit_reward_mlp,
    gaussian_samples,
    infer_rewards,
    lfdstl_continuous,
    lfdstl_tabular,
    state_rewards,
    tabular_rewards,
)

# ---- demo_scores: r = Z (w / sum w) ------------------------------------------------------------

def test_demo_scores_is_the_normalised_weighted_sum():
    Z = np.array([[1.0, 0.0, -1.0], [0.5, 0.5, 0.5]])
    w = np.array([3, 2, 1])
    np.testing.assert_allclose(demo_scores(Z, w), [(3 - 1) / 6, 0.5])


def test_demo_scores_ignore_the_scale_of_the_weights():
    rng = np.random.default_rng(0)
    Z, w = rng.uniform(-1, 1, (5, 4)), np.array([4, 3, 3, 1])
    np.testing.assert_allclose(demo_scores(Z, w), demo_scores(Z, 10 * w))


def test_demo_scores_of_a_dominating_demo_are_higher():
    # Theorem 1: row-wise dominance implies a higher score for positive weights
    Z = np.array([[0.2, 0.1, -0.3], [0.3, 0.1, 0.0]])
    r = demo_scores(Z, [2, 3, 1])
    assert r[1] > r[0]


@pytest.mark.parametrize("Z, w, match", [
    (np.ones(3), [1, 1, 1], "must be"),
    (np.ones((2, 3)), [1, 1], "must be"),
    (np.array([[np.nan, 0.0]]), [1, 1], "NaN"),
    (np.ones((2, 2)), [1, 0], "positive"),
    (np.ones((2, 2)), [1, -2], "positive"),
])
def test_demo_scores_reject_bad_input(Z, w, match):
    with pytest.raises(ValueError, match=match):
        demo_scores(Z, w)


# ---- state_rewards: step t of demo d gets r_d (t + 1) / L_d -------------------------------------

def test_state_rewards_ramp_to_the_demo_score():
    out = state_rewards([4, 2], [1.0, -0.5])
    np.testing.assert_allclose(out[0], [0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(out[1], [-0.25, -0.5])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 60), st.floats(-1, 1, allow_nan=False)), min_size=1, max_size=6))
def test_state_rewards_keep_the_sign_grow_in_magnitude_and_sum_to_r_times_mean_ramp(demos):
    lengths, r = zip(*demos)
    for L, rd, rewards in zip(lengths, r, state_rewards(list(lengths), np.array(r))):
        assert rewards.shape == (L,)
        assert np.all(np.sign(rewards) == np.sign(rd))
        assert np.all(np.diff(np.abs(rewards)) >= -1e-12)
        assert np.isclose(rewards[-1], rd)
        assert np.isclose(rewards.sum(), rd * (L + 1) / 2)


def test_state_rewards_reject_mismatch_and_empty_demos():
    with pytest.raises(ValueError, match="scores"):
        state_rewards([3, 3], [1.0])
    with pytest.raises(ValueError, match="at least one state"):
        state_rewards([3, 0], [1.0, 1.0])


# ---- tabular_rewards: mean over visits, 0 where unvisited ---------------------------------------

def test_tabular_rewards_average_all_visits():
    # demo 0 visits 0, 1, 2 (rewards 1/3, 2/3, 1); demo 1 visits 2, 3 (rewards -0.25, -0.5)
    R = tabular_rewards([[0, 1, 2], [2, 3]], [1.0, -0.5], n_states=5)
    np.testing.assert_allclose(R, [1 / 3, 2 / 3, (1.0 - 0.25) / 2, -0.5, 0.0])


def test_tabular_rewards_count_repeated_visits_of_one_demo():
    R = tabular_rewards([[1, 1]], [1.0], n_states=2)
    np.testing.assert_allclose(R, [0.0, 0.75])


@pytest.mark.parametrize("seqs", [[[0, 5]], [[-1, 0]], [[]], [[[0, 1]]]])
def test_tabular_rewards_reject_out_of_range_or_malformed_states(seqs):
    with pytest.raises(ValueError, match="demonstration 0"):
        tabular_rewards(seqs, [1.0], n_states=5)


# ---- gaussian_samples ---------------------------------------------------------------------------

def test_gaussian_samples_are_grouped_per_state_with_the_right_spread():
    X = np.array([[0.2, 0.8], [0.6, 0.1]])
    S = gaussian_samples(X, k=5000, sigma=0.03, rng=1)
    assert S.shape == (10_000, 2)
    groups = S.reshape(2, 5000, 2)
    np.testing.assert_allclose(groups.mean(axis=1), X, atol=3e-3)
    np.testing.assert_allclose(groups.std(axis=1), 0.03, rtol=0.05)


def test_gaussian_samples_are_seeded():
    X = np.zeros((3, 4))
    np.testing.assert_array_equal(gaussian_samples(X, 20, 0.03, rng=7), gaussian_samples(X, 20, 0.03, rng=7))
    assert not np.array_equal(gaussian_samples(X, 20, 0.03, rng=7), gaussian_samples(X, 20, 0.03, rng=8))


@pytest.mark.parametrize("X, k, sigma", [(np.zeros(3), 2, 0.1), (np.zeros((2, 2)), 0, 0.1),
                                         (np.zeros((2, 2)), 2, 0.0), (np.zeros((2, 2)), 2, np.nan)])
def test_gaussian_samples_reject_bad_arguments(X, k, sigma):
    with pytest.raises(ValueError, match="need X"):
        gaussian_samples(X, k, sigma)


# ---- fit_reward_mlp / infer_rewards -------------------------------------------------------------

def smooth(X):
    """A known smooth function on [0, 1]^2."""
    return np.sin(2 * np.pi * X[:, 0]) * 0.5 + (X[:, 1] - 0.5) ** 2


def test_fit_reward_mlp_reproduces_a_known_smooth_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (3000, 2)).astype(np.float32)
    net, epochs, val_loss, history = fit_reward_mlp(X, smooth(X), hidden=(64, 64), seed=0, lr=3e-3,
                                                    batch_size=128, max_epochs=150)
    import torch

    Xt = rng.uniform(0, 1, (1000, 2)).astype(np.float32)
    with torch.no_grad():
        pred = net(torch.from_numpy(Xt)).squeeze(-1).numpy()
    y = smooth(Xt)
    r2 = 1 - np.mean((pred - y) ** 2) / np.var(y)
    assert r2 > 0.97
    assert val_loss == pytest.approx(min(history))
    assert epochs == len(history)


def test_fit_reward_mlp_is_seeded_and_stops_early():
    rng = np.random.default_rng(1)
    X = rng.uniform(0, 1, (200, 2)).astype(np.float32)
    y = rng.normal(0.0, 0.1, 200)  # pure noise: the validation loss cannot keep improving
    a = fit_reward_mlp(X, y, hidden=(8,), seed=3, max_epochs=300, patience=3, lr=0.05, batch_size=32)
    b = fit_reward_mlp(X, y, hidden=(8,), seed=3, max_epochs=300, patience=3, lr=0.05, batch_size=32)
    assert a[1] == b[1] and a[2] == b[2]
    assert a[1] < 300
    for pa, pb in zip(a[0].parameters(), b[0].parameters()):
        assert np.array_equal(pa.detach().numpy(), pb.detach().numpy())


def test_fit_reward_mlp_rejects_mismatched_or_tiny_data():
    with pytest.raises(ValueError, match="N >= 10"):
        fit_reward_mlp(np.zeros((20, 2)), np.zeros(19))
    with pytest.raises(ValueError, match="N >= 10"):
        fit_reward_mlp(np.zeros((5, 2)), np.zeros(5))
    with pytest.raises(ValueError, match="N >= 10"):  # (10, 2) targets are not 20 targets for 20 rows
        fit_reward_mlp(np.zeros((20, 2)), np.zeros((10, 2)))


@pytest.mark.parametrize("kwargs, match", [
    ({"val_frac": 1.0}, "val_frac"), ({"val_frac": 0.0}, "val_frac"), ({"batch_size": 0}, "batch_size"),
    ({"max_epochs": 0}, "max_epochs"), ({"patience": 0.5}, "patience"),
])
def test_fit_reward_mlp_rejects_bad_settings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_reward_mlp(np.zeros((20, 2)), np.zeros(20), **kwargs)


def test_tabular_rewards_refuse_fractional_states():
    with pytest.raises(ValueError, match="whole numbers"):
        tabular_rewards([[0.7, 1.9]], [1.0], n_states=3)
    np.testing.assert_allclose(tabular_rewards([np.array([0.0, 1.0])], [1.0], 2), [0.5, 1.0])


def toy_demos():
    """Two straight demos in a 2-D box [0, 10] x [0, 5]: a good one along y = 4, a bad one along y = 1."""
    t = np.linspace(0, 10, 30)
    return [np.column_stack([t, np.full_like(t, 4.0)]), np.column_stack([t, np.full_like(t, 1.0)])]


def test_infer_rewards_follows_the_state_reward_rule():
    model = infer_rewards(toy_demos(), [1.0, -1.0], low=[0, 0], high=[10, 5], hidden=(32, 32), seed=0,
                          max_epochs=100, lr=3e-3)
    assert isinstance(model, RewardModel)
    probe = np.array([[9.5, 4.0], [0.5, 4.0], [9.5, 1.0]])
    good_end, good_start, bad_end = model(probe)
    assert good_end > 0.7 and bad_end < -0.7 and abs(good_start) < 0.3
    assert model(probe[0]).shape == (1,)
    assert model.train_seconds > 0 and model.epochs >= 1


def test_infer_rewards_scales_states_into_the_unit_box():
    model = infer_rewards(toy_demos(), [1.0, -1.0], low=[0, 0], high=[10, 5], hidden=(4,), seed=0, max_epochs=2)
    np.testing.assert_allclose(model.scale([[10.0, 5.0], [5.0, 0.0]]), [[1.0, 1.0], [0.5, 0.0]])


def test_infer_rewards_is_seeded():
    kw = dict(low=[0, 0], high=[10, 5], hidden=(16,), seed=5, max_epochs=5)
    a, b = infer_rewards(toy_demos(), [1.0, -1.0], **kw), infer_rewards(toy_demos(), [1.0, -1.0], **kw)
    grid = np.random.default_rng(0).uniform(0, 10, (50, 2))
    np.testing.assert_array_equal(a(grid), b(grid))


@pytest.mark.parametrize("low, high, match", [([0, 0], [10, 0], "low < high"), ([0], [10], "every demonstration")])
def test_infer_rewards_reject_bad_bounds_and_shapes(low, high, match):
    with pytest.raises(ValueError, match=match):
        infer_rewards(toy_demos(), [1.0, -1.0], low=low, high=high)


def test_infer_rewards_reject_a_score_per_demo_mismatch():
    with pytest.raises(ValueError, match="scores"):
        infer_rewards(toy_demos(), [1.0], low=[0, 0], high=[10, 5])


def test_bad_values_are_named():
    import numpy as np
    import pytest

    from peg_utils import rewards

    with pytest.raises(ValueError, match="weights must be positive"):
        rewards.demo_scores(np.ones((2, 2)), [np.nan, 1])
    with pytest.raises(ValueError, match="whole numbers"):
        rewards.state_rewards([2.7], [1.0])
    with pytest.raises(ValueError, match="k >= 1"):
        rewards.gaussian_samples(np.zeros((3, 2)), k=2.5)
    with pytest.raises(ValueError, match="finite"):
        rewards.fit_reward_mlp(np.zeros((20, 2)), np.full(20, np.nan))


# ---- the pipeline: graph -> eq. 2 weights -> demo scores -> rewards -----------------------------

def test_lfdstl_tabular_is_the_steps_in_order():
    Z = pd.DataFrame([[0.9, 0.1], [-0.5, 0.2]], columns=["a", "b"])
    graph = PerformanceGraph.from_edges(["a", "b"], [("b", "a")])  # w = (1, 2)
    res = lfdstl_tabular(graph, Z, [[0, 1, 2], [2, 3]], n_states=4)
    assert isinstance(res, LfDSTLRewards) and res.graph is graph and res.weights.tolist() == [1, 2]
    r = Z.to_numpy() @ np.array([1, 2]) / 3
    np.testing.assert_allclose(res.demo_scores, r)
    np.testing.assert_allclose(res.reward, tabular_rewards([[0, 1, 2], [2, 3]], r, 4))
    assert res.seconds >= 0


def test_lfdstl_continuous_uses_the_graph_it_is_given():
    Z = np.array([[0.8, 0.6], [-0.9, 0.7]])  # the learned graph puts b above a; the given one a above b
    given = PerformanceGraph.from_edges(["phi1", "phi2"], [("phi1", "phi2")])
    assert learn_graph(Z, 0.1).edge_set() == {("phi2", "phi1")}
    res = lfdstl_continuous(given, Z, toy_demos(), low=[0, 0], high=[10, 5], hidden=(8,), seed=0, max_epochs=2)
    assert res.weights.tolist() == [2, 1] and isinstance(res.reward, RewardModel)
    np.testing.assert_allclose(res.demo_scores, Z @ np.array([2, 1]) / 3)


def test_lfdstl_refuses_columns_that_are_not_the_graphs_specs():
    graph = PerformanceGraph.from_edges(["a", "b"], [("a", "b")])
    with pytest.raises(ValueError, match="not the graph's specs"):
        lfdstl_tabular(graph, pd.DataFrame([[1.0, 0.0]], columns=["b", "a"]), [[0]], 1)
    with pytest.raises(ValueError, match="PerformanceGraph"):
        lfdstl_tabular(np.eye(2), np.ones((1, 2)), [[0]], 1)

"""Reward inference: the unit box of a reward model, and early stopping after `patience` stale epochs."""

import numpy as np
import pytest
import torch

from peg_utils.rewards import RewardModel, fit_reward_mlp

# torch's one-time set-up of its optimisers (about 2 s) runs here, at collection, not inside a test
torch.optim.Adam([torch.zeros(1, requires_grad=True)])


def test_reward_model_scales_the_domain_bounds_onto_the_unit_box():
    model = RewardModel(net=None, low=np.array([-2.0, 10.0], np.float32), high=np.array([2.0, 20.0], np.float32))
    unit = model.scale([[-2.0, 10.0], [2.0, 20.0], [0.0, 15.0], [1.0, 12.5]])
    assert unit == pytest.approx(np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5], [0.75, 0.25]]))


@pytest.mark.parametrize("patience", [1, 3])
def test_training_stops_after_patience_epochs_without_improvement(patience):
    """With a learning rate of 0 the validation loss never improves after epoch 1: training runs
    1 + patience epochs and keeps epoch 1's weights."""
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (40, 2))
    y = X.sum(axis=1)
    net, epochs, best, history = fit_reward_mlp(X, y, hidden=(4,), seed=0, lr=0.0, max_epochs=50, patience=patience)
    assert epochs == 1 + patience and len(history) == 1 + patience
    assert best == pytest.approx(history[0]) and np.allclose(history, history[0])

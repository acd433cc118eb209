"""The loitering test's centred reward: the same ordering of states, no state worth more than 0, and a run."""

import numpy as np

from peg_utils.experiments.mir import experiment as me
from peg_utils.experiments.mir import loitering as ml
from peg_utils.experiments.mir.agents import AgentRun


def test_the_centred_reward_keeps_the_order_of_states_and_makes_every_step_cost():
    X = np.random.default_rng(0).uniform(size=(50, 3))
    reward = lambda X: X.sum(axis=1)  # noqa: E731 - a stand-in learned reward
    shifted = ml.centred(reward, hi=3.0)(X)
    np.testing.assert_allclose(shifted, reward(X) - 3.0)
    assert (np.argsort(shifted) == np.argsort(reward(X))).all() and (shifted <= 0).all()


def test_a_centred_run_on_the_fast_budget_pays_no_positive_reward_and_is_saved_as_a_run(tmp_path):
    cfg = me.config("fast")
    [run] = ml.run(cfg, "TD3", seeds=1, cache=tmp_path, n_jobs=1)
    assert isinstance(run, AgentRun) and run.agent == "TD3_centred" and run.steps == cfg.td3_steps
    lo, hi = run.reward_range
    assert lo < hi == 0.0 and len(list(tmp_path.glob("*.json"))) == 1
    assert all(ret <= 1e-9 for ret in run.episodes["return"])  # waiting never pays, the goal absorbs at 0
    assert set(run.episodes["outcome"]) <= {"collision", "goal", "time-out"}

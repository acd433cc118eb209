"""The loitering test's centred reward: the same ordering of states, no state worth more than 0, and a run."""

import dataclasses

import numpy as np
import pytest

from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import loitering as ml
from peg_utils.experiments.mir.agents import AgentRun
from peg_utils.experiments.mir.centred import centred


def test_the_centred_reward_keeps_the_order_of_states_and_makes_every_step_cost():
    X = np.random.default_rng(0).uniform(size=(50, 3))
    reward = lambda X: X.sum(axis=1)  # noqa: E731 - a stand-in learned reward
    shifted = centred(reward, hi=3.0)(X)
    np.testing.assert_allclose(shifted, reward(X) - 3.0)
    assert (np.argsort(shifted) == np.argsort(reward(X))).all() and (shifted <= 0).all()


def test_a_centred_run_on_the_fast_budget_pays_no_positive_reward_and_is_saved_as_a_run(tmp_path):
    cfg = dataclasses.replace(budgets.config("fast"), episodes=3, curve_points=1, curve_episodes=1)
    [run] = ml.run(cfg, "TD3", seeds=1, cache=tmp_path, n_jobs=1)
    assert isinstance(run, AgentRun) and run.agent == "TD3_centred" and run.steps == cfg.td3_steps
    lo, hi = run.reward_range
    assert lo < hi == 0.0 and len(list(tmp_path.glob("*.json"))) == 1
    assert all(ret <= 1e-9 for ret in run.episodes["return"])  # waiting never pays, the goal absorbs at 0
    assert set(run.episodes["outcome"]) <= {"collision", "goal", "time-out"}


def test_a_centred_runs_saved_record_depends_on_the_run_code_not_on_the_harness():
    from peg_utils.rl.runs import imported_modules

    hashed = imported_modules("peg_utils.experiments.mir.centred")
    assert "peg_utils.experiments.mir.agents" in hashed and "peg_utils.rl.sb3" in hashed
    assert not [m for m in hashed if m.startswith(("peg_utils.repro", "peg_utils.rl.runs"))], hashed
    assert "peg_utils.repro" in imported_modules("peg_utils.experiments.mir.loitering")  # the control: its driver


def _run(kind, seed, outcomes):
    from peg_utils.experiments.mir.agents import episodes_success

    episodes = {"outcome": outcomes, "return": [0.0] * len(outcomes)}
    return AgentRun("TD3", kind, seed, 10, episodes_success(episodes), [], 1.0, episodes=episodes)


def _pairs(peglearn_goals, centred_goals, n=10):
    def outcomes(goals):
        return ["goal"] * goals + ["time-out"] * (n - goals)
    return ([_run("peglearn", s, outcomes(g)) for s, g in enumerate(peglearn_goals)],
            [_run("centred", s, outcomes(g)) for s, g in enumerate(centred_goals)])


def test_the_loitering_rule_reads_a_gain_a_loss_no_gain_and_too_few_seeds():
    judge = lambda p, c: ml.verdict(ml.comparison(*_pairs(p, c)))  # noqa: E731
    gain = judge([1, 2, 1, 2, 1], [8, 9, 9, 8, 9])
    assert gain["verdict"] == "supported" and gain["gain"] > 0 and gain["seeds_better"] == 5
    assert gain["time_outs"] == {"peglearn": 43, "centred": 7}
    assert judge([8, 9, 9, 8, 9], [1, 2, 1, 2, 1])["verdict"] == "not supported"   # centred does worse
    assert judge([5, 5, 6, 5, 5], [5, 6, 5, 5, 5])["verdict"] == "not supported"   # no gain, narrow interval
    assert judge([0, 10, 0, 10, 0], [10, 0, 10, 0, 10])["verdict"] == "inconclusive"  # bimodal seeds: too wide
    assert judge([1], [9])["verdict"] == "inconclusive"                              # one seed decides nothing
    text = ml.verdict_text("TD3", gain, episodes=10)
    assert "**supported**" in text and "7 of 50" in text and "43" in text
    row = ml.row("TD3", gain)
    assert row["key"] == "mir_offpolicy_centred_minus_peglearn_success" and row["loitering_verdict"] == "supported"
    assert row["reproduced"] == gain["gain"] and row["paper"] is None  # a diagnosis of ours: no paper number


def test_a_centred_run_without_its_peglearn_seed_is_refused():
    peglearn, centred_runs = _pairs([1, 2], [8, 9, 7])
    with pytest.raises(ValueError, match="seed 2 has no PeGLearn run"):
        ml.comparison(peglearn, centred_runs)


def test_the_per_seed_pattern_names_the_seeds_that_fail_on_both_rewards_and_their_time_outs():
    table = ml.comparison(*_pairs([0, 9, 1, 0, 8], [0, 9, 9, 1, 7]))
    pattern = ml.seed_pattern(table, episodes=10)
    assert pattern["seeds_failing_peglearn"] == [0, 2, 3] and pattern["failing_centred_too"] == 2
    assert pattern["centred_time_outs"] == [9, 10]            # seed 3: 1 goal, 9 time-outs; seed 0: 10
    text = ml.seed_pattern_text(pattern)
    assert "3 of 5 seeds fail on the PeGLearn reward (seeds 0, 2, 3)" in text
    assert "2 of them fail on the centred reward too" in text and "9 to 10 of 10" in text
    assert "after the runs were seen" in text
    rescued = ml.seed_pattern(ml.comparison(*_pairs([0, 1], [9, 8])), episodes=10)
    assert rescued["failing_centred_too"] == 0 and "turned failures into successes" in ml.seed_pattern_text(rescued)
    assert "no failing seeds" in ml.seed_pattern_text(ml.seed_pattern(ml.comparison(*_pairs([9], [9])), 10))

"""Notebook 02's sensitivity grid, policy runs and generated text, on the committed demonstrations."""

import numpy as np
import pandas as pd
import pytest

from peg_utils.experiments.car2d import demos as demos_car2d
from peg_utils.experiments.car2d import env as car2d
from peg_utils.experiments.car2d import experiment as ce
from peg_utils.experiments.car2d import policies as cp
from peg_utils.experiments.car2d import report as cr
from peg_utils.experiments.car2d import sensitivity as sv
from peg_utils.peglearn import PerformanceGraph


@pytest.fixture(scope="module")
def demos():
    return demos_car2d.load_demos()


def test_specs_move_the_goal_tolerance_of_phi1_and_phi4_only():
    phi1, phi2, phi3, phi4 = sv.specs(2.0, 12.0)
    assert phi1.formula == "eventually(d_goal < 2.0)" and phi4.formula == "eventually[0:12.0](d_goal < 2.0)"
    assert (phi2, phi3) == ce.SPECS[1:3]
    with pytest.raises(ValueError, match="delta and t_fast"):
        sv.specs(0.0, 9.6)


def test_a_larger_delta_lifts_phi1_of_goal_terminating_demos_by_the_same_amount(demos):
    """phi1 = delta - min d_goal, so one more unit of delta adds exactly one unit to every good demo's phi1."""
    from peg_utils.stl import score_matrix

    good = [d for d in demos if d.attrs["label"] == "good"]
    one, two = (score_matrix(sv.specs(delta, ce.T_FAST), good, dt=car2d.DT)["phi1"] for delta in (1.0, 2.0))
    np.testing.assert_allclose(two - one, 1.0, atol=1e-6)
    assert (one < 0.3).all()  # the cap: one step of travel at most


def test_per_spec_scales_are_each_specs_median_margin():
    raw = pd.DataFrame({"a": [0.1, -0.3, 0.2], "b": [4.0, 2.0, -8.0]})
    Z = sv.normalised(raw, "per-spec")
    np.testing.assert_allclose(Z["a"], np.tanh(raw["a"] / 0.2))
    np.testing.assert_allclose(Z["b"], np.tanh(raw["b"] / 4.0))
    np.testing.assert_allclose(sv.normalised(raw, "common"), np.tanh(raw))
    with pytest.raises(ValueError, match="scale must be one of"):
        sv.normalised(raw, "max")


def test_phi1_on_top_holds_for_the_papers_dag_not_the_users():
    assert sv.phi1_on_top(ce.PAPER_GRAPH) and not sv.phi1_on_top(ce.USER_GRAPH)
    chain = PerformanceGraph.from_edges(ce.SPEC_NAMES, [("phi1", "phi2"), ("phi2", "phi3"), ("phi3", "phi4")])
    assert sv.phi1_on_top(chain)  # through descendants, not only direct edges


def test_grid_covers_every_cell_once_and_marks_the_main_setting(demos):
    grid = sv.grid(demos, deltas=(1.0, 2.0), t_fasts=(ce.T_FAST,), epsilons=(0.0, 0.1))
    assert len(grid) == 2 * 2 * 1 * 2 * 2 and grid.main.sum() == 1
    main = grid[grid.main].iloc[0]
    cmp_main = (main.matched, main.reversed, main.extra)
    assert cmp_main == (3, 2, 1)  # the notebook's learned DAG against the paper's figure
    assert (grid.matched + grid.reversed + grid.missing == 5).all()
    over = sv.overview(grid)
    assert len(over) == 2 * 2 * 2 and (over.cells == 2).all()
    text = cr.sensitivity_text(grid)
    assert "Main setting" in text and f"in {int(grid.phi1_on_top.sum())} of {len(grid)} cells" in text


def test_dag_graph_and_bad_names():
    Z = ce.score_demos(demos_car2d.load_demos())[1]
    assert cp.dag_graph("manual", Z) is ce.USER_GRAPH
    assert cp.dag_graph("peglearn", Z).specs == ce.SPEC_NAMES
    with pytest.raises(ValueError, match="dag must be one of"):
        cp.dag_graph("irl", Z)


def test_policy_text_reads_the_interval_against_the_target():
    summary = pd.DataFrame({"success": [0.9, 0.5, 0.7], "ci_lo": [0.85, 0.3, 0.5], "ci_hi": [0.95, 0.7, 0.9],
                            "n_seeds": [3, 3, 3], "seeds_learned": [3, 0, 1],
                            "per_seed": [[0.9] * 3, [0.5] * 3, [0.7] * 3]},
                           index=["peglearn", "manual", "peglearn"])
    lines = cr.policy_text(summary).splitlines()
    assert "meets" in lines[0] and "is below" in lines[1] and "inconclusive" in lines[2]
    assert "3 of 3 seeds learned the task" in lines[0] and "0 of 3 seeds" in lines[1]


def test_one_tiny_policy_run_end_to_end(monkeypatch):
    """Trained with seed 3, evaluated on the fixed episodes EVAL_SEED + k whatever the training seed."""
    from peg_utils.rl import sb3

    seeds, evaluate = [], sb3.evaluate_success
    monkeypatch.setattr(sb3, "evaluate_success", lambda *a, **kw: seeds.append(kw["seed"]) or evaluate(*a, **kw))
    cfg = ce.Config(max_epochs=2, timesteps=1_024, episodes=3, seeds=1, curve_points=2, curve_episodes=2)
    run = cp.run_policy(("manual", 3, cfg))
    assert seeds[-1] == cp.EVAL_SEED and set(seeds[:-1]) == {cp.CURVE_SEED}  # the curve's episodes, then the test
    assert run.dag == "manual" and run.success.n == 3 and len(run.curve) == 2 and len(run.paths) == cp.N_PATHS
    lo, hi = run.reward_range
    assert lo < hi and run.reward_seconds > 0
    table = cp.runs_table([run])
    assert table.loc[0, "paths_goal":"paths_horizon"].sum() == cp.N_PATHS
    finals = cr.final_states([run])
    assert finals.loc["manual", "value_of_the_goal"] == pytest.approx(hi / (1 - 0.99), abs=0.1)

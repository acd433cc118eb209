"""Notebook 03's run plan, summaries over seeds and the comparisons and budget rule of its report."""


import numpy as np
import pandas as pd
import pytest

from peg_utils.experiments.mir import agents as ma
from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import report as mr
from peg_utils.experiments.mir import runs as mruns
from peg_utils.rl.sb3 import success_interval


def test_plan_has_every_agent_and_seed_longest_first():
    cfg = budgets.config("full")
    jobs = ma.plan(cfg)
    assert len(jobs) == 4 * cfg.seeds and {(a, k) for a, k, _, _ in jobs} == set(ma.AGENTS)
    assert [j[0] for j in jobs[: 2 * cfg.seeds]] == ["TD3"] * (2 * cfg.seeds)  # 150k TD3 steps cost more than 800k PPO
    assert all(j[3] is cfg for j in jobs)


def fake_run(algo, kind, seed, rate, curve):
    return ma.AgentRun(algo, kind, seed, 100, success_interval(round(rate * 10), 10), curve, 1.0)


def test_summary_and_curves_group_runs_by_agent():
    runs = [fake_run("PPO", "expert", s, r, [(50, r / 2), (100, r)]) for s, r in enumerate([0.6, 0.8])]
    runs += [fake_run("TD3", "peglearn", 0, 0.9, [(50, 0.5), (100, 0.9)])]
    summary = mruns.success_summary(runs)
    assert list(summary.index) == ["PPO_expert", "TD3_peglearn"]
    assert summary.loc["PPO_expert", "success"] == pytest.approx(0.7) and summary.loc["PPO_expert", "n_seeds"] == 2
    steps, rates = mruns.curves(runs)["PPO_expert"]
    assert steps.tolist() == [50, 100] and rates.tolist() == [[0.3, 0.6], [0.4, 0.8]]
    with pytest.raises(ValueError, match="unknown agent"):
        ma.run_agent(("SAC", "expert", 0, budgets.config("fast")))


def test_comparisons_check_the_papers_difference_against_ours():
    summary = pd.DataFrame({"per_seed": [[0.8, 0.82, 0.84], [0.8, 0.78, 0.79], [0.9, 0.95, 0.92], [0.5, 0.55, 0.6]]},
                           index=["PPO_expert", "PPO_peglearn", "TD3_expert", "TD3_peglearn"])
    comp = mr.comparisons(summary)
    assert comp.loc["PPO", "paper_diff"] == pytest.approx(-0.02) and comp.loc["PPO", "paper_diff_inside_ours"]
    assert not comp.loc["TD3", "paper_diff_inside_ours"]  # ours is about -0.37


def test_budget_rule_flags_a_curve_still_rising():
    steps = np.arange(1, 11) * 100
    flat = np.array([[0.1, 0.3, 0.5, 0.6, 0.7, 0.72, 0.73, 0.74, 0.73, 0.74]])
    rising = np.array([np.linspace(0.0, 0.9, 10)])
    out = mr.budget_verdicts({"a": (steps, flat), "b": (steps, rising)})
    assert out.loc["a", "plateaued"] and not out.loc["b", "plateaued"]
    assert out.loc["b", "success_at_end"] == pytest.approx(0.9)
    assert out.loc["a", "success_at_half"] == pytest.approx(0.7)


def test_improvement_over_demos_shifts_mean_and_interval():
    summary = pd.DataFrame({"success": [0.8, 0.9], "ci_lo": [0.7, 0.85], "ci_hi": [0.9, 0.95]},
                           index=["PPO_peglearn", "TD3_peglearn"])
    out = mr.improvement_over_demos(summary, 0.5)
    assert out.loc["ppo", "paper"] == pytest.approx(0.29) and out.loc["offpolicy", "paper"] == pytest.approx(0.40)
    assert out.loc["ppo", "ours"] == pytest.approx(0.3) and out.loc["offpolicy", "ci_lo"] == pytest.approx(0.35)


def test_arms_that_never_vary_get_no_interval_and_no_seed_count():
    """Every seed of both TD3 arms at 0.0 (nothing learned): no interval, no verdict, and the seeds
    'needed' are undefined rather than 2 (more seeds of the same say nothing)."""
    summary = pd.DataFrame({"per_seed": [[0.8, 0.6, 0.7], [0.7, 0.75, 0.6], [0.0] * 3, [0.0] * 3]},
                           index=["PPO_expert", "PPO_peglearn", "TD3_expert", "TD3_peglearn"])
    comp = mr.comparisons(summary)
    assert comp.loc["TD3", "no_interval"] and comp.loc["TD3", "paper_diff_inside_ours"] is None
    assert comp.loc["TD3", "verdict"] == "no interval" and comp.loc["PPO", "verdict"] == "inconclusive"
    assert not comp.loc["PPO", "no_interval"]
    runs = pd.DataFrame({"algo": ["PPO", "PPO", "TD3", "TD3"], "reward": ["expert", "peglearn"] * 2,
                         "train_s": [100.0, 110.0, 400.0, 420.0]})
    decisive = mr.decisive_seeds(summary, runs)
    assert pd.isna(decisive.loc["TD3", "seeds_needed"]) and decisive.loc["TD3", "arms_constant"]
    assert decisive.loc["PPO", "seeds_needed"] >= 2 and not decisive.loc["PPO", "arms_constant"]
    table = summary.assign(success=0.5, ci_lo=0.0, ci_hi=1.0, half_width=0.5, n_seeds=3)
    assert "no interval" in mr.results_text(table, comp, pd.DataFrame(), 100)
    assert "train further" in mr.decisive_text(decisive, comp)


def test_decided_means_the_rows_verdict_decides_and_an_undecided_row_is_costed_to_the_verdict_rules_bound(
        monkeypatch):
    """One rule: an interval of half-width 0.15 around the paper's difference is decided (its row verdict is
    consistent), a wide one beside the paper's value is costed in seeds and hours up to the verdict rule's
    half-width, and a wide one that excludes the paper's value is decided too (differs)."""
    from peg_utils.repro.summary import RATE_HALF_WIDTH
    from peg_utils.stats import welch_difference

    ppo = ([0.8, 0.95, 0.7, 0.9, 0.7], [0.8, 0.9, 0.7, 0.85, 0.75])       # PeGLearn, expert: half-width 0.15
    td3 = ([0.9, 0.4, 0.8, 0.3, 0.95], [0.9, 0.1, 0.5, 0.8, 0.2])         # half-width 0.48
    summary = pd.DataFrame({"per_seed": [ppo[1], ppo[0], td3[1], td3[0]]},
                           index=["PPO_expert", "PPO_peglearn", "TD3_expert", "TD3_peglearn"])
    comp = mr.comparisons(summary)
    runs = pd.DataFrame({"algo": ["PPO", "PPO", "TD3", "TD3"], "reward": ["expert", "peglearn"] * 2,
                         "train_s": [1800.0, 1800.0, 3600.0, 7200.0]})
    decisive = mr.decisive_seeds(summary, runs)
    assert mr.DECISIVE_HALF_WIDTH == RATE_HALF_WIDTH
    lines = mr.decisive_text(decisive, comp).splitlines()
    assert 0.1 < (comp.loc["PPO", "ci_hi"] - comp.loc["PPO", "ci_lo"]) / 2 <= RATE_HALF_WIDTH
    assert lines[0].endswith("decides the claim (consistent).")
    need = int(decisive.loc["TD3", "seeds_needed"])
    _, ci = welch_difference(td3[0] * 5, td3[1] * 5)                       # 25 seeds spread alike: narrower
    assert 5 < need < 25 and (ci[1] - ci[0]) / 2 < RATE_HALF_WIDTH
    assert f"about {need} seeds per arm ({need - 5} more)" in lines[1] and "too wide to tell" in lines[1]
    assert f"about {round((need - 5) * 3, 1):g} CPU-hours at this budget" in lines[1]   # 1 h + 2 h per pair
    assert comp.verdict.tolist() == ["consistent", "inconclusive"]
    monkeypatch.setitem(mr.PAPER, "TD3_peglearn", mr.PAPER["TD3_expert"] - 0.9)   # the paper outside the interval
    far = mr.comparisons(summary)
    assert far.loc["TD3", "verdict"] == "differs"
    assert mr.decisive_text(decisive, far).splitlines()[1].endswith("decides the claim (differs).")


def test_moved_text_blames_budget_or_settings_only_for_an_expert_agent_that_moved():
    moved = pd.DataFrame({"before (1 seed)": [0.72, 0.75, 0.91], "before steps": [800_000, 300_000, 300_000],
                          "now (mean)": [0.758, 0.02, 0.194],
                          "now 95% interval": ["[0.71, 0.80]", "[0.00, 0.05]", "[0.00, 0.59]"]},
                         index=["PPO_expert", "TD3_expert", "TD3_peglearn"])
    lines = mr.moved_text(moved, {"PPO_expert": 800_000, "TD3_expert": 150_000, "TD3_peglearn": 150_000}).splitlines()
    assert "inside today's interval" in lines[0] and "budget" not in lines[0]
    assert "outside" in lines[1] and "expert reward did not change" in lines[1] and "300,000 then" in lines[1]
    assert "outside" in lines[2] and "not why" in lines[2]


def test_earlier_runs_summarise_the_records_of_other_budgets_and_leave_todays_out(tmp_path):
    import json

    from peg_utils.experiments.mir.agents import AgentRun, plan, run_record
    from peg_utils.rl.runs import code_hash, job_key
    from peg_utils.rl.sb3 import SuccessRate

    cfg = budgets.config("fast")

    def write(name, key, item, commit, algo, kind, seed, rate, steps):
        success = SuccessRate(int(rate * 100), 100, rate, (0.0, 1.0))
        run = AgentRun(algo, kind, seed, steps, success, [(steps, rate)], 1.0)
        (tmp_path / f"{name}.json").write_text(json.dumps({"key": key, "item": item, "commit": commit,
                                                           "result": run.record()}))

    for seed, rate in enumerate((0.1, 0.3)):
        write(f"old{seed}", f"old{seed}", "('TD3', 'expert', 0, Config(td3_envs=10))", "aaa", "TD3", "expert", seed,
              rate, 150)
    today = plan(cfg)[0]
    write("today", job_key(run_record, today, code_hash(run_record.__module__)), repr(today), "bbb", today[0],
          today[1], today[2], 0.9, 500)
    table = mruns.earlier_runs(tmp_path, cfg)
    assert table[["agent", "steps", "envs", "commit", "seeds"]].values.tolist() == [["TD3_expert", 150, 10, "aaa", 2]]
    assert table.loc[0, "success"] == pytest.approx(0.2) and table.loc[0, "ci_lo"] < 0.2 < table.loc[0, "ci_hi"]


def test_earlier_text_says_whether_a_change_of_budget_moved_the_success():
    earlier = pd.DataFrame([{"agent": "TD3_expert", "steps": 150_000, "envs": 10, "commit": "aaa", "seeds": 5,
                             "success": 0.02, "ci_lo": 0.0, "ci_hi": 0.05},
                            {"agent": "PPO_expert", "steps": 800_000, "envs": 16, "commit": "aaa", "seeds": 5,
                             "success": 0.76, "ci_lo": 0.71, "ci_hi": 0.81}])
    summary = pd.DataFrame({"success": [0.7, 0.8], "ci_lo": [0.5, 0.75], "ci_hi": [0.9, 0.85]},
                           index=["TD3_expert", "PPO_expert"])
    text = mr.earlier_text(earlier, summary, {"TD3_expert": 300_000, "PPO_expert": 1_600_000},
                           {"TD3_expert": 5, "PPO_expert": 16}).splitlines()
    assert text[0].startswith("- **TD3 (for D4PG), expert reward**: 0.02 [0.00, 0.05] at 150,000 steps with 10 envs "
                              "(5 seeds")
    assert text[0].endswith("do not overlap, so the budget and settings moved it.")
    assert text[1].endswith("the intervals overlap.")
    assert mr.earlier_text(earlier.iloc[:0], summary, {}, {}) == "No records of earlier budgets or settings."

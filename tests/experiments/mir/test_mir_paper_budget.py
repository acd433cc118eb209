"""The PPO and TD3 runs at the paper's 3e6-step budget: read from their records only, the budget rule on their
curves, their rows beside the paper's numbers (missing until recorded), and left out of the "earlier runs" they
are not."""

import json

import pandas as pd
import pytest

from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import paper_budget as pb
from peg_utils.experiments.mir import runs as mruns
from peg_utils.experiments.mir.agents import AgentRun, plan, run_record
from peg_utils.rl.runs import code_hash, job_key
from peg_utils.rl.sb3 import SuccessRate

PAPER_CFG = budgets.config("paper")
CODE = code_hash(run_record.__module__)


def _write(folder, name, item, rate, curve, train_seconds=1.0, started="2026-01-01T00:00:00", commit="ccc"):
    key = job_key(run_record, item, CODE)
    run = AgentRun(item[0], item[1], item[2], PAPER_CFG.ppo_steps, SuccessRate(int(rate * 100), 100, rate, (0.0, 1.0)),
                   curve, train_seconds)
    (folder / f"{name}.json").write_text(json.dumps({"key": key, "item": repr(item), "commit": commit,
                                                     "call_started": started, "result": run.record()}))
    return key


def _curve(values):
    return [(300_000 * (k + 1), v) for k, v in enumerate(values)]


@pytest.fixture
def folder(tmp_path):
    flat, rising = _curve([0.5, 0.6, 0.7, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8]), _curve([0.1] * 7 + [0.5] * 3)
    keys = set()
    for item in plan(PAPER_CFG, pb.AGENTS):
        _, kind, seed, _ = item
        if seed < 3:
            keys.add(_write(tmp_path, f"{kind}{seed}", item, 0.8 if kind == "expert" else 0.7 + 0.05 * seed,
                            flat if kind == "expert" else rising))
    td3_item = plan(PAPER_CFG)[0]                           # a TD3 paper-budget record (seed 0, expert)
    _write(tmp_path, "td3", td3_item, 0.5, flat, train_seconds=PAPER_CFG.td3_steps / 300)   # 300 steps/s
    return tmp_path, keys


def test_only_the_records_of_the_paper_plan_are_read_and_by_algorithm(folder):
    path, _ = folder
    ppo = [("PPO_expert", s) for s in range(3)] + [("PPO_peglearn", s) for s in range(3)]
    assert [(r.agent, r.seed) for r in pb.recorded(path, agents=pb.AGENTS)] == ppo
    assert [(r.agent, r.seed) for r in pb.recorded(path, agents=pb.TD3_AGENTS)] == [("TD3_expert", 0)]
    assert sorted((r.agent, r.seed) for r in pb.recorded(path)) == sorted(ppo + [("TD3_expert", 0)])
    assert pb.recorded(path, budgets.config("full")) == []          # another budget's plan names other records


def test_the_table_applies_the_budget_rule_to_the_paper_budgets_curves(folder):
    path, _ = folder
    summary = pd.DataFrame({"success": [0.84, 0.84]}, index=["PPO_expert", "PPO_peglearn"])
    table = pb.table(pb.recorded(path, agents=pb.AGENTS), summary, budgets.config("full"))
    assert table.loc["PPO_expert", "plateaued"] and not table.loc["PPO_peglearn", "plateaued"]
    assert table.loc["PPO_peglearn", "rise_last_30pct"] == pytest.approx(0.4)
    assert table.loc["PPO_expert", "success"] == pytest.approx(0.8) and table.loc["PPO_expert", "n_seeds"] == 3
    assert table.loc["PPO_expert", "steps_budget"] == 1_600_000 and table.loc["PPO_expert", "steps"] == 3_000_000
    diffs = pb.differences(table)
    diff = diffs["PPO"]
    assert diff["ours"] == pytest.approx(-0.05) and diff["paper"] == pytest.approx(-0.02) and diffs["TD3"] is None
    assert diff["ci95"][0] < diff["ours"] < diff["ci95"][1]
    text = pb.text(table, diffs, planned_seeds=5).splitlines()
    assert "3,000,000 steps" in text[0] and "3 of 5 planned seeds" in text[0] and "has plateaued" in text[0]
    assert "is still rising" in text[1] and text[2].startswith("- **PPO, PeGLearn minus expert at the paper's budget")
    rows = pb.rows(table, diffs, PAPER_CFG, agents=pb.AGENTS)
    assert [r["key"] for r in rows] == ["mir_ppo_paper_budget_success_expert", "mir_ppo_paper_budget_success_peglearn",
                                        "mir_ppo_paper_budget_difference_peglearn_expert"]
    assert rows[0]["paper"] == pytest.approx(0.81) and rows[1]["paper"] == pytest.approx(0.79)
    assert rows[0]["n_seeds"] == 3 and "mean over 3 seeds" in rows[0]["label"] and rows[2]["reproduced"] == diff["ours"]


def test_an_agent_without_records_has_its_rows_recorded_as_missing_beside_the_papers_number(folder):
    from peg_utils.repro.summary import MISSING, verdict

    path, _ = folder
    summary = pd.DataFrame({"success": [0.84] * 3}, index=["PPO_expert", "PPO_peglearn", "TD3_expert"])
    table = pb.table(pb.recorded(path), summary, budgets.config("full"))   # TD3: one expert seed, no PeGLearn run
    rows = {r["key"]: r for r in pb.rows(table, pb.differences(table), PAPER_CFG)}
    assert len(rows) == 6 and rows["mir_ppo_paper_budget_difference_peglearn_expert"]["reproduced"] is not None
    missing = rows["mir_td3_paper_budget_success_peglearn"]
    assert missing["reproduced"] is None and missing["paper"] == pytest.approx(0.90) and "--algo TD3" in missing["note"]
    td3_diff = rows["mir_td3_paper_budget_difference_peglearn_expert"]
    assert td3_diff["reproduced"] is None and td3_diff["paper"] == pytest.approx(-0.03)
    assert verdict(missing["paper"], missing["reproduced"], unit="fraction") == MISSING
    one_seed = rows["mir_td3_paper_budget_success_expert"]                 # recorded, one seed: no value yet
    assert one_seed["reproduced"] is None and "ci95" not in one_seed and one_seed["per_seed"] == [0.5]
    assert "the paper's PPO budget" in one_seed["label"] and "3,000,000 steps" in one_seed["label"]


def test_one_arm_or_one_seed_gives_no_difference_and_no_records_say_so(folder):
    path, _ = folder
    summary = pd.DataFrame({"success": [0.84, 0.84]}, index=["PPO_expert", "PPO_peglearn"])
    ppo = pb.recorded(path, agents=pb.AGENTS)
    experts = [r for r in ppo if r.reward_kind == "expert"]
    assert pb.difference(pb.table(experts, summary, budgets.config("full"))) is None
    assert pb.difference(pb.table(ppo[:1] + ppo[3:4], summary, budgets.config("full"))) is None
    empty = pb.table([], summary, budgets.config("full"))
    assert empty.empty and "No paper-budget runs" in pb.text(empty, pb.differences(empty), 5)
    assert all(r["reproduced"] is None for r in pb.rows(empty, pb.differences(empty), PAPER_CFG))


def test_earlier_runs_leave_out_the_records_shown_at_the_paper_budget(folder):
    path, keys = folder
    full = budgets.config("full")
    assert set(mruns.earlier_runs(path, full).steps) == {3_000_000}     # the control: without besides they count
    left = mruns.earlier_runs(path, full, besides=keys)
    assert left.agent.tolist() == ["TD3_expert"]


def test_the_progress_counts_each_algorithms_recorded_runs_and_costs_the_rest_from_the_measured_speed(folder):
    path, _ = folder
    text = pb.progress_text(path, 250.0, PAPER_CFG).splitlines()
    planned = 2 * PAPER_CFG.seeds
    assert text[0].startswith("- **PPO at 3,000,000 steps**") and f"6 of {planned} planned runs recorded" in text[0]
    assert "finished by 1 invocation of `python -m peg_utils.experiments.mir.paper_budget` (commit ccc)" in text[0]
    hours = PAPER_CFG.td3_steps / 300 / 3600          # the recorded TD3 run's own speed, not the 250 given
    assert f"1 of {planned} planned runs recorded" in text[1] and "--algo TD3" in text[1]
    assert f"{hours:.1f} h" in text[1] and f"{hours * (planned - 1):.0f} CPU-hours for the rest" in text[1]
    assert "300 steps/s per run (the recorded runs' mean)" in text[1]
    assert "counts in the invocation that finished it" in text[1] and "checkpoints" not in text[0]
    (path / "td3.json").unlink()
    before = pb.progress_text(path, 250.0, PAPER_CFG).splitlines()
    assert "0 of" in before[1] and "250 steps/s per run (this budget's TD3 runs)" in before[1]   # no TD3 record yet
    assert f"{PAPER_CFG.td3_steps / 250 / 3600:.1f} h" in before[1] and "invocation" not in before[1]


def test_a_complete_algorithm_says_how_many_invocations_and_commits_finished_its_runs(tmp_path):
    flat = _curve([0.8] * 10)
    for item in plan(PAPER_CFG, pb.AGENTS):
        late = item[2] >= 3                           # seeds 3 and 4 come from a second invocation at another commit
        _write(tmp_path, f"{item[1]}{item[2]}", item, 0.8, flat, started="2026-01-0" + ("2" if late else "1"),
               commit="bbb" if late else "aaa")
    ppo = pb.progress_text(tmp_path, 250.0, PAPER_CFG).splitlines()[0]
    assert ppo == (f"- **PPO at 3,000,000 steps**: {2 * PAPER_CFG.seeds} of {2 * PAPER_CFG.seeds} planned runs "
                   "recorded, finished by 2 invocations of `python -m peg_utils.experiments.mir.paper_budget` "
                   "(commits aaa, bbb).")
    assert "runs the rest" not in ppo and "CPU-hours" not in ppo


def test_the_curves_figure_is_drawn_per_algorithm_from_its_records_only(folder):
    import matplotlib.pyplot as plt

    path, _ = folder
    runs = pb.recorded(path)
    td3 = pb.curves_figure(runs, "TD3", PAPER_CFG)
    (ax,) = td3.axes
    assert "TD3 at 3,000,000 steps (the paper's PPO budget)" in ax.get_title()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["TD3 (for D4PG), expert reward (1 seed)"]
    ppo = pb.curves_figure(runs, "PPO", PAPER_CFG)
    legend = [t.get_text() for t in ppo.axes[0].get_legend().get_texts()]
    assert len(legend) == 2 and all("(mean of 3 seeds, 95% band)" in t for t in legend)
    assert pb.curves_figure(pb.recorded(path, agents=pb.AGENTS), "TD3", PAPER_CFG) is None
    plt.close("all")


@pytest.mark.parametrize("seeds", [1, 2])
def test_fewer_than_min_seeds_give_no_value_no_interval_and_no_verdict(folder, seeds):
    from peg_utils.repro.summary import MISSING, verdict

    path, _ = folder
    summary = pd.DataFrame({"success": [0.84, 0.84]}, index=["PPO_expert", "PPO_peglearn"])
    first = [r for r in pb.recorded(path, agents=pb.AGENTS) if r.seed < seeds]
    table = pb.table(first, summary, budgets.config("full"))
    assert table.success.isna().all() and table.ci_lo.isna().all() and table.half_width.isna().all()
    assert pb.differences(table)["PPO"] is None
    text = pb.text(table, pb.differences(table), 5)
    assert "Fewer than 3 seeds give no value and no verdict yet" in text and "differs" not in text
    rows = pb.rows(table, pb.differences(table), PAPER_CFG, agents=pb.AGENTS)[:2]
    assert all(r["reproduced"] is None and "ci95" not in r and len(r["per_seed"]) == seeds for r in rows)
    assert all(r["label"].endswith(f"success, {seeds} of 5 seeds recorded (no value before 3)") for r in rows)
    assert {verdict(r["paper"], r["reproduced"], ci95=r.get("ci95"), unit=r["unit"]) for r in rows} == {MISSING}


def test_an_undecided_paper_budget_difference_says_the_seeds_and_cpu_hours_that_would_decide_it(tmp_path, folder):
    """Seeds that spread widely leave the difference inconclusive: its line adds the seeds per arm that would
    bring the interval to the verdict rule's bound and what they cost at the runs' own training time; the
    fixture's narrow difference (consistent) adds nothing."""
    from peg_utils.repro.summary import RATE_HALF_WIDTH

    rates, wide = {"expert": [0.9, 0.4, 0.8], "peglearn": [0.5, 0.95, 0.6]}, tmp_path / "wide"
    wide.mkdir()
    for item in plan(PAPER_CFG, pb.AGENTS):
        _, kind, seed, _ = item
        if seed < 3:
            _write(wide, f"{kind}{seed}", item, rates[kind][seed], _curve([0.8] * 10), train_seconds=5400.0)
    summary = pd.DataFrame({"success": [0.84, 0.84]}, index=["PPO_expert", "PPO_peglearn"])
    table = pb.table(pb.recorded(wide, agents=pb.AGENTS), summary, budgets.config("full"))
    assert table.loc["PPO_expert", "train_s"] == pytest.approx(5400.0)
    line = pb.text(table, pb.differences(table), 5).splitlines()[2]
    cost = pb._cost(table, "PPO")
    more = cost["seeds_needed"] - 3
    assert "inconclusive" in line and more > 0 and f"+-{RATE_HALF_WIDTH}, the verdict rule's bound" in line
    assert f"({more} more)" in line and f"about {round(more * 3.0, 1):g} CPU-hours at 3e6 steps" in line  # 1.5 h x 2
    path, _ = folder
    narrow = pb.table(pb.recorded(path, agents=pb.AGENTS), summary, budgets.config("full"))
    assert "CPU-hours" not in pb.text(narrow, pb.differences(narrow), 5)


def test_a_paper_budget_difference_whose_seeds_are_all_alike_has_no_interval_and_no_verdict(tmp_path):
    """Every seed of both arms at 1.0 (as plateaued agents can end): the difference line and its metrics row
    say there is no interval, and the summary's rule judges the row "no interval", as at notebook 03's budget."""
    from peg_utils.repro.summary import verdict

    alike = tmp_path / "alike"
    alike.mkdir()
    for item in plan(PAPER_CFG, pb.AGENTS):
        _, kind, seed, _ = item
        if seed < 3:
            _write(alike, f"{kind}{seed}", item, 1.0, _curve([1.0] * 10), train_seconds=5400.0)
    summary = pd.DataFrame({"success": [0.84, 0.84]}, index=["PPO_expert", "PPO_peglearn"])
    table = pb.table(pb.recorded(alike, agents=pb.AGENTS), summary, budgets.config("full"))
    diffs = pb.differences(table)
    assert diffs["PPO"]["no_interval"] and diffs["PPO"]["verdict"] == "no interval"
    line = pb.text(table, diffs, 5).splitlines()[2]
    assert "no interval and no verdict" in line and "CPU-hours" not in line
    row = pb.rows(table, diffs, PAPER_CFG, agents=pb.AGENTS)[2]
    assert "ci95" not in row and verdict(row["paper"], row["reproduced"], ci95=row.get("ci95"),
                                         unit=row["unit"]) == "no interval"


def test_the_paper_budget_improvement_table_has_the_algorithms_with_a_difference_and_counts_the_pairs(folder):
    """P(PeGLearn > expert) at the paper's budget is the share of (PeGLearn, expert) seed pairs PeGLearn wins, ties
    half: PeGLearn 0.70/0.75/0.80 against expert 0.80 three times wins none and ties 3 of 9 pairs, 1/6. TD3, with one
    seed of one arm, has no difference and no row; before any algorithm has one the table is empty."""
    path, _ = folder
    summary = pd.DataFrame({"success": [0.84, 0.84, 0.5]}, index=["PPO_expert", "PPO_peglearn", "TD3_expert"])
    table = pb.table(pb.recorded(path), summary, budgets.config("full"))
    imp = pb.improvement(table)
    assert list(imp.index) == ["PPO"]
    assert imp.loc["PPO", "P(PeGLearn > expert)"] == pytest.approx(1 / 6, abs=5e-4)
    assert imp.loc["PPO", "IQM expert"] == pytest.approx(0.8) and imp.loc["PPO", "IQM PeGLearn"] == pytest.approx(0.75)
    first = [r for r in pb.recorded(path) if r.seed < 2]
    assert pb.improvement(pb.table(first, summary, budgets.config("full"))).empty


def test_the_paper_budget_command_runs_its_jobs_where_sigterm_stops_the_workers_and_restores_the_handler_after(
        monkeypatch):
    """`kill PID` of the hours-long command must stop its training workers (`rl.terminate`): its jobs run under
    the SIGTERM handler that does it, and the process's own handler is back once they are done."""
    import signal

    from peg_utils.rl import runs

    monkeypatch.setenv("PEG_BUDGET", "fast")          # main sets it to full; restored after the test
    seen = []
    monkeypatch.setattr(runs, "run_parallel", lambda *a, **k: seen.append(signal.getsignal(signal.SIGTERM)) or [])
    monkeypatch.setattr(pb.mruns, "recorded_runs", lambda *a, **k: [])
    before = signal.getsignal(signal.SIGTERM)
    pb.main(["--algo", "PPO"])
    assert len(seen) == 1 and callable(seen[0]) and seen[0] is not before
    assert signal.getsignal(signal.SIGTERM) is before

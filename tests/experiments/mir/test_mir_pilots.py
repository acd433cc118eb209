"""Notebook 03's pilots: the choice rule, and every budget's Config uses the committed pilots' choice."""

import pandas as pd
import pytest

from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import pilots as mp
from peg_utils.repro import ROOT

TODAY_PPO, FAST_PPO, WIDE_PPO = list(mp.SETTINGS)[:3]
TODAY_TD3, WIDE_TD3 = list(mp.SETTINGS)[3:5]


def table(curves: dict, speeds: dict) -> pd.DataFrame:
    rows = []
    for name, curve in curves.items():
        for seed in (0, 1):
            rows += [{"setting": name, "algo": mp.SETTINGS[name][0], "seed": seed, "step": 100 * (k + 1), "success": v,
                      "steps_per_s": speeds[name], "final_success": curve[-1]} for k, v in enumerate(curve)]
    return pd.DataFrame(rows)


def test_the_fastest_setting_that_learns_no_worse_is_chosen(monkeypatch):
    monkeypatch.setattr(mp, "SET_ASIDE", {})
    speeds = {TODAY_PPO: 2000, FAST_PPO: 4000, WIDE_PPO: 5000, TODAY_TD3: 300, WIDE_TD3: 600}
    curves = {TODAY_PPO: [0.2, 0.6, 0.8], FAST_PPO: [0.1, 0.5, 0.75], WIDE_PPO: [0.0, 0.2, 0.5],
              TODAY_TD3: [0.0, 0.1, 0.2], WIDE_TD3: [0.0, 0.05, 0.1]}
    choice = mp.choose(table(curves, speeds))
    # WIDE_PPO is fastest but learns 0.3 less on average than today's (beyond PILOT_TOL): not chosen
    assert choice.query("chosen").index.tolist() == [FAST_PPO, WIDE_TD3]
    assert choice.loc[FAST_PPO, "speedup"] == 2.0 and not choice.loc[WIDE_PPO, "no_worse"]
    curves[FAST_PPO] = [0.0, 0.4, 0.6]  # now 0.17 worse: today's setting stays
    assert mp.choose(table(curves, speeds)).query("chosen").index.tolist() == [TODAY_PPO, WIDE_TD3]
    with pytest.raises(ValueError, match="lack today's setting"):
        mp.choose(table({FAST_PPO: [0.5]}, speeds))


def test_a_setting_set_aside_by_the_full_runs_is_not_chosen_and_the_text_says_why(monkeypatch):
    speeds = {TODAY_PPO: 2000, FAST_PPO: 4000, WIDE_PPO: 5000, TODAY_TD3: 300, WIDE_TD3: 600}
    curves = {name: [0.0, 0.0, 0.01] for name in speeds}  # nothing learned: the choice is on speed alone
    monkeypatch.setattr(mp, "SET_ASIDE", {})
    assert mp.choose(table(curves, speeds)).loc[WIDE_TD3, "chosen"]
    monkeypatch.setattr(mp, "SET_ASIDE", {WIDE_TD3: "it did not learn in the full runs"})
    choice = mp.choose(table(curves, speeds))
    assert choice.query("chosen").index.tolist() == [WIDE_PPO, TODAY_TD3]
    assert f"{WIDE_TD3!r} is set aside: it did not learn in the full runs." in mp.choice_text(choice)


def test_the_full_and_paper_budgets_use_the_committed_pilots_choice():
    committed = ROOT / "results" / "03_mir_navigation" / "pilots.csv"
    fields = mp.chosen_fields(pd.read_csv(committed))
    for name in ("full", "paper"):
        cfg = budgets.config(name)
        assert {k: getattr(cfg, k) for k in fields} == fields, f"the {name} budget does not use the pilots' choice"
    fast = budgets.config("fast")  # the smoke test: the pilots' envs and minibatch, a shorter rollout
    assert fast.ppo_envs == fields["ppo_envs"] and fast.td3_envs == fields["td3_envs"]
    assert fast.ppo == dict(fields["ppo"], n_steps=64)

"""Notebook 03's runs resume: a run is a JSON record written as it finishes, read back whole, and a
killed call followed by a new one runs only the missing runs."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from peg_utils.experiments.mir import agents as ma
from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import runs as mruns
from peg_utils.repro import ROOT

TINY = dataclasses.replace(budgets.config("fast"), seeds=2, episodes=2, curve_points=1, curve_episodes=1)


class Straight:
    """Full speed ahead: hits a wall or a cube within a few seconds."""

    def predict(self, obs, deterministic=True):
        return np.array([1.0, 0.0], dtype=np.float32), None


class Still:
    """Never moves: every episode times out."""

    def predict(self, obs, deterministic=True):
        return np.zeros(2, dtype=np.float32), None


def test_test_episodes_keep_each_outcome_and_pay_the_terminal_rule():
    gamma, lo, hi = 0.9, -3.0, 0.0
    crash = ma.evaluate_episodes(Straight(), 2, reward_fn=lambda X: -X[:, 0], reward_range=(lo, hi), gamma=gamma)
    wait = ma.evaluate_episodes(Still(), 1, reward_fn=lambda X: np.full(len(X), 0.5), reward_range=(lo, 1.0),
                                gamma=gamma)
    assert crash["outcome"] == ["collision", "collision"] and wait["outcome"] == ["time-out"]
    assert wait["steps"] == [500] and wait["mean_step"] == [0.5]
    assert wait["return"][0] == pytest.approx(0.5 * (1 - gamma ** 500) / (1 - gamma), abs=1e-3)
    # every step of a crash is clipped to lo, and the collision absorbs at lo / (1 - gamma): lo / (1 - gamma) in all
    assert crash["return"] == pytest.approx([lo / (1 - gamma)] * 2, abs=1e-3)
    assert ma.episodes_success(crash).successes == 0 and ma.episodes_success(wait).truncated == 1


def fake_run():
    episodes = {"outcome": ["goal", "time-out", "collision"], "steps": [80, 500, 12], "final_distance": [0.1, 2.0, 3.0]}
    return ma.AgentRun("PPO", "peglearn", 3, 1000, ma.episodes_success(episodes), [(500, 0.0), (1000, 1 / 3)], 2.5,
                       reward=lambda X: X, reward_seconds=1.5, reward_range=(-0.1, 0.6), episodes=episodes)


def test_a_record_is_plain_json_and_reads_back_as_the_same_run():
    run = fake_run()
    record = json.loads(json.dumps(run.record()))
    assert "reward" not in record and record["success"]["truncated"] == 1
    back = ma.AgentRun.from_record(record)
    assert back == dataclasses.replace(run, reward=None)
    table = mruns.runs_table([back])
    assert table.loc[0, ["goal", "collision", "time_out"]].tolist() == [1, 1, 1]


def test_a_killed_call_is_finished_by_the_next_running_only_the_missing_runs(tmp_path, monkeypatch):
    monkeypatch.delenv("PEG_DASK_SCHEDULER", raising=False)
    cache = tmp_path / "runs"
    agents = [("PPO", "expert")]
    child = ("import dataclasses; from peg_utils.experiments.mir import budgets, runs as mruns; "
             "cfg = dataclasses.replace(budgets.config('fast'), seeds=2, episodes=2, curve_points=1, "
             "curve_episodes=1); "
             f"mruns.run_agents(cfg, agents={agents!r}, n_jobs=1, cache={str(cache)!r})")
    proc = subprocess.Popen([sys.executable, "-c", child], env={**os.environ, "PYTHONPATH": str(ROOT)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while not list(cache.glob("*.json")) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    first = {p.name: p.read_bytes() for p in cache.glob("*.json")}
    assert len(first) == 1, "the first run's record should be there, the second run killed in flight"
    ran = []
    real = ma.run_agent
    monkeypatch.setattr(ma, "run_agent", lambda job: ran.append(job[2]) or real(job))
    runs = mruns.run_agents(TINY, agents=agents, n_jobs=1, cache=cache, note={"commit": "test"})
    assert [r.seed for r in runs] == [0, 1] and len(ran) == 1  # only the missing seed ran
    assert {p.name: p.read_bytes() for p in cache.glob("*.json") if p.name in first} == first  # never rewritten
    assert len(list(cache.glob("*.json"))) == 2


def test_carried_over_runs_of_every_budget_are_found_by_todays_plan(tmp_path):
    from peg_utils.experiments.mir.centred import run_centred
    from peg_utils.rl.runs import job_key

    old = {"agents": "a" * 64, "centred": "c" * 64}
    cache = tmp_path / "runs"
    jobs = {(ma.run_record, cache): [ma.plan(budgets.config(b))[-1] for b in budgets.CONFIGS],
            (run_centred, cache.with_name("runs_centred")): [("TD3", 4, budgets.config("full"))]}
    for (fn, folder), items in jobs.items():
        folder.mkdir()
        code = old["agents" if fn is ma.run_record else "centred"]
        for item in items:
            key = job_key(fn, item, code)
            (folder / f"{key}.json").write_text(json.dumps({"key": key, "code_hash": code, "result": {}}))
    assert mruns.carry_over_runs(cache, old, why="settings moved") == {"agents": 3, "centred": 1}
    names = {p.stem for p in cache.glob("*.json")}
    assert len(names) == 3 and names <= set().union(*(mruns.plan_keys(budgets.config(b)) for b in budgets.CONFIGS))
    assert mruns.carry_over_runs(cache, old, why="again") == {"agents": 0, "centred": 0}  # nothing left to carry

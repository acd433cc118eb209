"""Notebook 03's Config is the one source of its settings: changing any recorded field changes what a
run does (the arguments its steps get), the run plan, or (bench_steps) the notebook's benchmark."""

import dataclasses
import json

import numpy as np
import pytest

from peg_utils.experiments.mir import agents as ma
from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import experiment as me
from peg_utils.repro import ROOT

BASE = dataclasses.replace(budgets.config("full"), ppo_steps=2_048, td3_steps=500, max_epochs=2, episodes=10,
                           bench_steps=3_000, seeds=2, curve_points=2, curve_episodes=2)
CHANGED = {"ppo_steps": 4_096, "td3_steps": 1_000, "max_epochs": 3, "episodes": 20, "seeds": 3, "curve_points": 3,
           "curve_episodes": 3, "eps": 0.3, "scales": {**me.SCALES, "phi_g": 0.4}, "reward_hidden": (64, 64),
           "gamma": 0.95, "ppo_envs": 2, "td3_envs": 2, "td3": {**BASE.td3, "action_noise": 0.1},
           "ppo": {"batch_size": 128},
           "bench_steps": 6_000}


class Recorder:
    """Stand-ins for the expensive steps of `run_agent` that record what each was given."""

    def __init__(self, monkeypatch, scored):
        from peg_utils.experiments.mir import demos as mir_demos
        from peg_utils.rl import sb3
        from peg_utils.stl import normalize

        self.calls = []
        demos, raw = scored

        def score(demos, specs, names=None, scales=me.SCALES):  # the demos' robustness, scored once
            return raw, normalize(raw, "tanh", scale=dict(scales))

        class Result:
            reward, seconds = staticmethod(lambda X: np.asarray(X, dtype=float)[:, 0]), 0.0

        def record(name, value=None):
            def spy(*args, **kwargs):
                shown = () if name in ("score_demos", "reward") else args  # (the demos themselves never change)
                self.calls.append((name, repr(shown), repr(sorted(kwargs.items()))))
                return value(*args, **kwargs) if callable(value) else value
            return spy

        monkeypatch.setattr(mir_demos, "load_demos", lambda: demos)
        monkeypatch.setattr(me, "score_demos", record("score_demos", score))
        monkeypatch.setattr(me, "peglearn_reward", record("reward", lambda demos, Z, graph, **kw: (
            self.calls.append(("graph", repr(graph.edges()), repr(graph.eps))) or Result())))
        monkeypatch.setattr(me, "make_venv", record("make_venv"))
        monkeypatch.setattr(ma, "evaluate_episodes", record("evaluate", lambda *a, **k: {"outcome": ["goal"]}))
        monkeypatch.setattr(sb3, "train", record("train", lambda *a, **k: type("M", (), {"trained_seconds": 0.0})()))
        monkeypatch.setattr(sb3, "SuccessCurve",
                            record("curve", lambda *a, **k: type("C", (), {"points": [], "seconds": 0.0})()))

    def run(self, cfg) -> list:
        self.calls.clear()
        for algo, kind in (("PPO", "peglearn"), ("TD3", "peglearn")):
            ma.run_agent((algo, kind, 0, cfg))
        self.calls.append(("plan", repr([(a, k, s) for a, k, s, _ in ma.plan(cfg)]), ""))
        return list(self.calls)


def test_every_config_field_is_exercised_here():
    assert set(CHANGED) == {f.name for f in dataclasses.fields(me.Config)}


@pytest.fixture(scope="module")
def scored():
    from peg_utils.experiments.mir import demos as mir_demos

    demos = mir_demos.load_demos()
    raw, _ = me.score_demos(demos, me.make_specs(*me.time_limits(me.demo_durations(demos))))
    return demos, raw


@pytest.mark.parametrize("field", sorted(set(CHANGED) - {"bench_steps"}))
def test_changing_a_recorded_field_changes_the_run(field, monkeypatch, scored):
    recorder = Recorder(monkeypatch, scored)
    base = recorder.run(BASE)
    changed = recorder.run(dataclasses.replace(BASE, **{field: CHANGED[field]}))
    assert changed != base, f"Config.{field} is recorded in metrics.json but changes nothing"


def test_bench_steps_sizes_the_notebooks_speed_benchmark():
    cells = json.loads((ROOT / "notebooks" / "03_mir_navigation.ipynb").read_text())["cells"]
    assert any("measure_best(CFG.bench_steps)" in "".join(c["source"]) for c in cells if c["cell_type"] == "code")

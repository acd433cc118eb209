"""Notebook 02's Config is the one source of its settings: changing any recorded field changes what a
run does (the arguments its steps get) or the run plan, so no field is recorded but ignored."""

import dataclasses

import numpy as np
import pytest

from peg_utils.experiments.car2d import experiment as ce
from peg_utils.experiments.car2d import policies as cp

BASE = ce.Config(max_epochs=2, timesteps=1_024, episodes=3, seeds=2, curve_points=2, curve_episodes=2)
CHANGED = {"max_epochs": 3, "timesteps": 2_048, "episodes": 4, "seeds": 3, "curve_points": 3, "curve_episodes": 3,
           "eps": 0.3, "tanh_scale": 2.0, "t_fast": 12.0, "reward_hidden": (64, 64),
           "ppo": {**ce.PPO_KWARGS, "gamma": 0.95}, "n_envs": 2}


class Recorder:
    """Stand-ins for the expensive steps of `run_policy` that record what each was given."""

    def __init__(self, monkeypatch):
        from peg_utils.rl import runs, sb3

        self.calls = []
        score = ce.score_demos

        class Result:
            reward, seconds = staticmethod(lambda X: np.asarray(X, dtype=float)[:, 0]), 0.0

        def record(name, value=None):
            def spy(*args, **kwargs):
                shown = () if name in ("score_demos", "infer") else args  # (the demos themselves never change)
                self.calls.append((name, repr(shown), repr(kwargs)))
                return value(*args, **kwargs) if callable(value) else value
            return spy

        monkeypatch.setattr(ce, "score_demos", record("score_demos", score))
        monkeypatch.setattr(ce, "infer_dag_rewards", record("infer", lambda demos, Z, graph, **kw: (
            self.calls.append(("graph", repr(graph.edges()), repr(graph.eps))) or Result())))
        monkeypatch.setattr(ce, "learned_env", record("learned_env"))
        monkeypatch.setattr(ce, "rollout", lambda policy, seed: _path())
        monkeypatch.setattr(sb3, "SuccessCurve", record("curve", lambda *a, **k: type("C", (), {"points": []})()))
        monkeypatch.setattr(sb3, "train", record("train"))
        monkeypatch.setattr(sb3, "evaluate_success", record("evaluate"))
        monkeypatch.setattr(runs, "run_parallel", lambda fn, jobs, **kw: [self.calls.append(("plan", repr(
            [(d, s) for d, s, _ in jobs]), "")) or []][0])

    def run(self, cfg) -> list:
        self.calls.clear()
        cp.run_policy(("peglearn", 0, cfg))
        cp.run_policies(cfg)
        return list(self.calls)


def _path():
    import pandas as pd

    frame = pd.DataFrame(np.zeros((2, 8)), columns=list(ce.car2d.STATE_NAMES))
    frame.attrs["event"] = "horizon"
    return frame


def test_every_config_field_is_exercised_here():
    assert set(CHANGED) == {f.name for f in dataclasses.fields(ce.Config)}


@pytest.mark.parametrize("field", sorted(CHANGED))
def test_changing_a_recorded_field_changes_the_run(field, monkeypatch):
    recorder = Recorder(monkeypatch)
    base = recorder.run(BASE)
    changed = recorder.run(dataclasses.replace(BASE, **{field: CHANGED[field]}))
    assert changed != base, f"Config.{field} is recorded in metrics.json but changes nothing"


def test_ppo_without_gamma_is_refused():
    with pytest.raises(ValueError, match="gamma"):
        ce.Config(max_epochs=1, timesteps=1, episodes=1, seeds=1, ppo={"n_steps": 8})

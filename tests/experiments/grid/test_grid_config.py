"""Notebook 01's Config is the one source of its settings: every recorded field changes the run plan,
and every fixed setting a job carries reaches the step that uses it."""

import dataclasses

import pytest

from peg_utils.experiments.grid import experiment as ge

BASE = ge.CONFIGS["fast"]
CHANGED = {"layouts": 3, "seeds": {5: 3, 8: 2, 15: 1}, "m_seeds": 2, "sweep_seeds": 3,
           "episodes": {5: 1000, 8: 4000, 15: 12000}, "m_values": (2, 8, 16), "irl_iterations": 500, "eps": 0.2,
           "tanh_scale": 2.0, "gamma": 0.9, "alpha": 0.2, "trials": 500}


def test_every_config_field_is_exercised_here():
    assert set(CHANGED) == {f.name for f in dataclasses.fields(ge.Config)}


@pytest.mark.parametrize("field", sorted(CHANGED))
def test_changing_a_recorded_field_changes_the_plan(field):
    changed = dataclasses.replace(BASE, **{field: CHANGED[field]})
    assert ge.plan(changed) != ge.plan(BASE), f"Config.{field} is recorded in metrics.json but changes nothing"


@pytest.mark.parametrize("method", ["peglearn", "mce"])
def test_a_jobs_settings_reach_inference_training_and_evaluation(method, monkeypatch):
    seen = {}
    real_infer, real_evaluate = ge.infer, ge.evaluate

    def infer(demos, meth, iterations, eps, scale, gamma):
        seen.update(iterations=iterations, eps=eps, tanh_scale=scale, gamma_irl=gamma)
        return real_infer(demos, meth, 5, eps, scale, gamma)

    def evaluate(env, rewards, seeds, episodes, trials, terminal_values, gamma, alpha):
        seen.update(trials=trials, gamma=gamma, alpha=alpha)
        return real_evaluate(env, rewards, 1, 50, 10, terminal_values, gamma, alpha)

    monkeypatch.setattr(ge, "infer", infer)
    monkeypatch.setattr(ge, "evaluate", evaluate)
    cfg = dataclasses.replace(BASE, **{k: CHANGED[k] for k in ge.SETTINGS})
    job = next(j for j in ge.plan(cfg) if j.size == 5 and j.method == method)
    ge.run_job(job)
    assert seen == {"iterations": 500, "eps": 0.2, "tanh_scale": 2.0, "gamma_irl": 0.9, "trials": 500,
                    "gamma": 0.9, "alpha": 0.2}

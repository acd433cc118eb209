"""Notebook 03's runs as a whole: running the plan (resumable), and the tables over runs and seeds.

`run_agents` runs `agents.plan` through `peg_utils.rl.runs.run_parallel`; with a ``cache`` folder
(`peg_utils.repro.runs_cache`) each finished run is saved as its JSON record at once and a run whose
record is there is skipped, so a budget longer than one sitting completes over several calls.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils.rl.runs import curve_arrays, group_runs, run_parallel, success_over_seeds

from . import experiment as me
from .agents import AGENT_KEYS, AGENTS, OUTCOMES, AgentRun, plan, run_agent, run_record


def run_agents(cfg: me.Config, agents=AGENTS, n_jobs: int | None = None, cache=None,
               note: dict | None = None) -> list[AgentRun]:
    """`agents.run_agent` over `agents.plan` in parallel; results in the plan's order. With a ``cache``
    folder each finished run is saved there as its JSON record at once (with ``note``, e.g. the code
    commit) and a run whose record is there is not run again."""
    if cache is None:
        return run_parallel(run_agent, plan(cfg, agents), desc="MiR runs", n_jobs=n_jobs)
    records = run_parallel(run_record, plan(cfg, agents), desc="MiR runs", n_jobs=n_jobs, cache=cache, note=note)
    return [AgentRun.from_record(r) for r in records]


def runs_table(runs: list[AgentRun]) -> pd.DataFrame:
    """One row per run: agent, seed, steps, test outcomes (goal, collision, time-out), times."""
    rows = []
    for r in runs:
        outcomes = r.episodes["outcome"]
        rows.append({"agent": r.agent, "algo": r.algo, "reward": r.reward_kind, "seed": r.seed, "steps": r.steps,
                     "success": r.success.rate, "episodes": r.success.n,
                     **{name.replace("-", "_"): outcomes.count(name) for name in OUTCOMES},
                     "train_s": round(r.train_seconds, 1), "steps_per_s": round(r.steps / r.train_seconds),
                     "reward_inference_s": None if r.reward_seconds is None else round(r.reward_seconds, 1)})
    return pd.DataFrame(rows).sort_values(["algo", "reward", "seed"]).reset_index(drop=True)


def success_summary(runs: list[AgentRun]) -> pd.DataFrame:
    """Per agent (in `agents.AGENTS` order): mean success over seeds and its 95% t-interval over seeds."""
    return success_over_seeds(group_runs(runs, lambda r: r.agent, AGENT_KEYS))


def curves(runs: list[AgentRun]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per agent: the checkpoints' env steps (P,) and the success rates (seeds, P)."""
    return curve_arrays(group_runs(runs, lambda r: r.agent, AGENT_KEYS))


def curves_table(runs: list[AgentRun]) -> pd.DataFrame:
    """The learning curves, one row per (agent, seed, checkpoint): env steps and success there."""
    return pd.DataFrame([{"agent": r.agent, "seed": r.seed, "step": step, "success": rate}
                         for r in runs for step, rate in r.curve])


def episodes_table(runs: list[AgentRun]) -> pd.DataFrame:
    """Every test episode of every run: agent, seed, episode, outcome, steps, final distance (m) and,
    on the PeGLearn reward, the learned reward it was paid (`agents.evaluate_episodes`)."""
    frames = [pd.DataFrame(r.episodes).assign(agent=r.agent, seed=r.seed, episode=np.arange(len(r.episodes["outcome"])))
              for r in runs]
    table = pd.concat(frames, ignore_index=True)
    first = ["agent", "seed", "episode"]
    return table[first + [c for c in table.columns if c not in first]]


def plan_keys(cfg: me.Config, agents=AGENTS) -> set[str]:
    """The record names (`rl.runs.job_key`) of the runs of ``cfg``'s plan under today's code."""
    from peg_utils.rl.runs import code_hash, job_key

    code = code_hash(run_record.__module__)
    return {job_key(run_record, item, code) for item in plan(cfg, agents)}


def _records(cache) -> list[dict]:
    """Every run record in ``cache``, by file name."""
    from pathlib import Path

    from peg_utils.rl.runs import load_record

    return [load_record(p) for p in sorted(Path(cache).glob("*.json"))]


def recorded_runs(cache, cfg: me.Config, agents=AGENTS) -> list[AgentRun]:
    """The runs of ``cfg``'s plan whose records are in ``cache``, sorted by agent and seed; none is run."""
    keys = plan_keys(cfg, agents)
    runs = [AgentRun.from_record(r["result"]) for r in _records(cache) if r["key"] in keys]
    return sorted(runs, key=lambda r: (r.agent, r.seed))


def records_provenance(cache, cfg: me.Config, agents=AGENTS) -> dict:
    """What the run records in ``cache`` say about the runs of ``cfg``'s plan: how many are there, how
    many invocations and which commits wrote them, and how many other records (other budgets or code)."""
    keys = plan_keys(cfg, agents)
    records = _records(cache)
    mine = [r for r in records if r["key"] in keys]
    return {"runs": len(mine), "invocations": len({r["call_started"] for r in mine}),
            "commits": sorted({str(r.get("commit")) for r in mine}), "other": len(records) - len(mine)}


def earlier_runs(cache, cfg: me.Config, agents=AGENTS, besides: set[str] = frozenset()) -> pd.DataFrame:
    """The records in ``cache`` that are not of ``cfg``'s plan nor named in ``besides`` (record names of
    runs shown elsewhere, e.g. `paper_budget`'s: so the rest are earlier budgets, settings or code), one
    row per (agent, steps, envs, commit): their seeds and mean success with the 95% t-interval over seeds,
    read from the records themselves, so a change of budget or setting can be compared with today's runs."""
    import re

    keys = plan_keys(cfg, agents) | set(besides)
    groups: dict = {}
    for record in _records(cache):
        if record["key"] in keys:
            continue
        run = AgentRun.from_record(record["result"])
        envs = re.search(rf"{run.algo.lower()}_envs=(\d+)", record["item"])
        groups.setdefault((run.agent, run.steps, int(envs.group(1)) if envs else None, record.get("commit")),
                          []).append(run)
    rows = []
    for (agent, steps, envs, commit), members in sorted(groups.items(), key=lambda g: (AGENT_KEYS.index(g[0][0]),
                                                                                       g[0][1])):
        summary = success_over_seeds({agent: sorted(members, key=lambda r: r.seed)}).iloc[0]
        rows.append({"agent": agent, "steps": steps, "envs": envs, "commit": commit, "seeds": len(members),
                     "success": summary["success"], "ci_lo": summary["ci_lo"], "ci_hi": summary["ci_hi"]})
    return pd.DataFrame(rows, columns=["agent", "steps", "envs", "commit", "seeds", "success", "ci_lo", "ci_hi"])



def every_budgets_jobs() -> dict:
    """Notebook 03's jobs over every budget of `budgets.CONFIGS`, per records folder: ``{"runs": (run_record,
    items), "runs_centred": (centred.run_centred, items)}`` (the loitering test's for either algorithm)."""
    from .budgets import CONFIGS
    from .centred import run_centred

    agents = [item for cfg in CONFIGS.values() for item in plan(cfg)]
    centred = [(algo, seed, cfg) for cfg in CONFIGS.values() for algo in ("PPO", "TD3") for seed in range(cfg.seeds)]
    return {"runs": (run_record, agents), "runs_centred": (run_centred, centred)}


def carry_over_runs(cache, old_codes: dict, why: str, note: dict | None = None) -> dict:
    """`peg_utils.rl.carry_over.carry_over` for every budget's runs in ``cache`` (``results/03_mir_navigation/
    runs``): notebook 03's (`agents.run_record` over `agents.plan` of each budget in `budgets.CONFIGS`) and,
    in ``runs_centred/`` beside it, the loitering test's (`centred.run_centred`, either algorithm).
    ``old_codes``: the code hash each was written under, ``{"agents": ..., "centred": ...}``. Returns the
    number of records carried over per job."""
    from pathlib import Path

    from peg_utils.rl.carry_over import carry_over

    cache, jobs, moved = Path(cache), every_budgets_jobs(), {}
    for job, folder in (("agents", "runs"), ("centred", "runs_centred")):
        fn, items = jobs[folder]
        moved[job] = len(carry_over(fn, items, cache.with_name(folder), old_codes[job], why, note))
    return moved

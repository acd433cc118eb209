"""Notebook 03's PPO agents at the paper's budget (3e6 env steps), beside the full budget's.

The paper trains PPO for 3e6 steps. The full budget (1.6M steps) keeps notebook 03's own runs within a
sitting; the budget rule (`report.budget_verdicts`) says whether its curves have levelled off by then.
The paper-budget runs are the same jobs (`agents.run_record`) under the ``paper`` Config, run by one resumable command,
``python -m peg_utils.experiments.mir.paper_budget`` (one record per run under ``results/03_mir_navigation/runs/``,
beside the full budget's: a record's name holds its Config). Notebook 03 reads whichever of their records are
there and trains none of them, so its own run time does not grow. TD3 at 3e6 steps (``--algo TD3``) takes
several sittings; the notebook does not show it yet (`text` says what it costs at the measured speed).
"""

from __future__ import annotations

import argparse

import pandas as pd

from peg_utils.repro.summary import verdict

from . import budgets
from . import experiment as me
from . import report as mr
from . import runs as mruns
from .agents import AgentRun, plan, run_record

#: The agents run at the paper's budget; TD3's, hours a run, are run by ``--algo TD3`` over several sittings
#: (each run checkpoints its training, `peg_utils.rl.checkpoint`) and are not yet part of the notebook.
AGENTS = (("PPO", "expert"), ("PPO", "peglearn"))
TD3_AGENTS = (("TD3", "expert"), ("TD3", "peglearn"))


def recorded(cache, cfg: me.Config | None = None) -> list[AgentRun]:
    """The runs of the paper budget's plan (`AGENTS`) whose records are in ``cache`` (`runs.recorded_runs`);
    none is trained here."""
    return mruns.recorded_runs(cache, cfg or budgets.config("paper"), AGENTS)


def table(longer: list[AgentRun], summary: pd.DataFrame, cfg: me.Config) -> pd.DataFrame:
    """Per agent with paper-budget runs: their success over seeds (95% t-interval over seeds), the
    budget rule on their mean curve, and the same agent's success at ``cfg``'s budget (``summary``)."""
    if not longer:
        return pd.DataFrame()
    here = mruns.success_summary(longer)
    rule = mr.budget_verdicts(mruns.curves(longer))
    rows = []
    for agent, s in here.iterrows():
        now, spread = summary.loc[agent], s.n_seeds >= 2  # one seed has no interval over seeds
        rows.append({"agent": agent, "steps": int(rule.loc[agent, "steps"]), "n_seeds": int(s.n_seeds),
                     "success": round(float(s.success), 3), "ci_lo": round(float(s.ci_lo), 3) if spread else None,
                     "ci_hi": round(float(s.ci_hi), 3) if spread else None,
                     "half_width": round(float(s.half_width), 3) if spread else None,
                     "per_seed": s.per_seed, "rise_last_30pct": rule.loc[agent, "rise_last_30pct"],
                     "plateaued": bool(rule.loc[agent, "plateaued"]), "success_budget": round(float(now.success), 3),
                     "steps_budget": cfg.ppo_steps if agent.startswith("PPO") else cfg.td3_steps})
    return pd.DataFrame(rows).set_index("agent")


def difference(longer_table: pd.DataFrame) -> dict | None:
    """PPO PeGLearn minus expert at the paper's budget (`report.difference`: Welch 95% interval over
    seeds), beside the paper's; None unless both agents have at least 2 seeds."""
    agents = [f"PPO_{kind}" for kind in ("peglearn", "expert")]
    if not set(agents) <= set(longer_table.index) or (longer_table.loc[agents, "n_seeds"] < 2).any():
        return None
    comp = mr.comparisons(longer_table, algos=("PPO",)).loc["PPO"]
    return {"ours": float(comp.ours_diff), "ci95": [float(comp.ci_lo), float(comp.ci_hi)],
            "paper": float(comp.paper_diff)}


def td3_cost_text(td3_steps_per_s: float, cfg: me.Config | None = None) -> str:
    """What the TD3 agents would cost at the paper's budget, at ``td3_steps_per_s`` per run."""
    cfg = cfg or budgets.config("paper")
    hours = cfg.td3_steps / td3_steps_per_s / 3600
    runs = 2 * cfg.seeds
    return (f"- **TD3 at {cfg.td3_steps:,} steps** is not run: at {td3_steps_per_s:,.0f} steps/s per run (this "
            f"budget's runs) that is {hours:.1f} h per run, {hours * runs:.0f} CPU-hours for {cfg.seeds} seeds of "
            f"both rewards.")


def text(longer_table: pd.DataFrame, diff: dict | None, planned_seeds: int) -> str:
    """The generated reading of `table` and `difference`, every number from them."""
    if longer_table.empty:
        return ("No paper-budget runs are recorded yet (`python -m peg_utils.experiments.mir.paper_budget` "
                "runs them).")
    lines = []
    for agent, row in longer_table.iterrows():
        state = "has plateaued" if row.plateaued else "is still rising"
        if row.n_seeds >= 2:
            said = verdict(mr.PAPER[agent], row.success, ci95=[row.ci_lo, row.ci_hi], unit="fraction",
                           half_width=float(row.half_width))
            value = f"[{row.ci_lo:.2f}, {row.ci_hi:.2f}] "
            reading = f"The paper's {mr.PAPER[agent]:.2f} is {mr.READING[said]}."
        else:
            value, reading = "", f"One seed has no interval, so no verdict yet (the paper: {mr.PAPER[agent]:.2f})."
        lines.append(f"- **{mr.LABELS[agent]}, {row.steps:,} steps**: {row.success:.2f} {value}over {row.n_seeds} of "
                     f"{planned_seeds} planned seeds (per seed {row.per_seed}; {row.success_budget:.2f} at "
                     f"{row.steps_budget:,} steps). The last 30% of training changed its mean curve by "
                     f"{row.rise_last_30pct:+.2f}, so it {state} (rule: change < {mr.PLATEAU_TOL}). {reading}")
    if diff is not None:
        lo, hi = diff["ci95"]
        said = verdict(diff["paper"], diff["ours"], ci95=[lo, hi], unit="fraction")
        lines.append(f"- **PPO, PeGLearn minus expert at the paper's budget**: {diff['ours']:+.2f} [{lo:+.2f}, "
                     f"{hi:+.2f}] (Welch 95% interval over seeds) against the paper's {diff['paper']:+.2f}, which is "
                     f"{mr.READING[said]}.")
    return "\n".join(lines)


def rows(longer_table: pd.DataFrame, diff: dict | None, cfg: me.Config) -> list[dict]:
    """The paper-budget rows of metrics.json, beside the paper's numbers (none when nothing is recorded)."""
    out = []
    for agent, row in longer_table.iterrows():
        out.append({"key": f"mir_ppo_paper_budget_success_{agent.split('_')[1]}",
                    "label": f"{mr.LABELS[agent]} ({row.steps:,} steps, the paper's budget): success, mean over "
                             f"{row.n_seeds} seeds (95% t-interval over seeds)",
                    "paper": mr.PAPER[agent], "reproduced": row.success, "unit": "fraction", "n": cfg.episodes,
                    **({"ci95": [row.ci_lo, row.ci_hi], "half_width": row.half_width, "ci_over": "seeds"}
                       if row.n_seeds >= 2 else {"note": "one seed: no interval over seeds"}),
                    "n_seeds": row.n_seeds, "n_test_layouts": cfg.episodes, "per_seed": row.per_seed,
                    "plateaued": row.plateaued})
    if diff is not None:
        out.append({"key": "mir_ppo_paper_budget_difference_peglearn_expert",
                    "label": "PPO at the paper's budget: PeGLearn minus expert success (Welch 95% interval over seeds)",
                    "paper": diff["paper"], "reproduced": diff["ours"], "unit": "fraction", "ci95": diff["ci95"],
                    "n_seeds": int(longer_table["n_seeds"].min()), "ci_over": "seeds"})
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-jobs", type=int, default=None, help="parallel runs (default: one per core)")
    parser.add_argument("--algo", choices=("PPO", "TD3"), default="PPO",
                        help="the agents to run (default PPO; TD3's runs resume from their checkpoints)")
    args = parser.parse_args(argv)
    import os

    from peg_utils import repro

    os.environ["PEG_BUDGET"] = "full"  # the records sit beside the full budget's runs, committed with them
    from peg_utils.rl.runs import run_parallel

    cfg = budgets.config("paper")
    agents = AGENTS if args.algo == "PPO" else TD3_AGENTS
    jobs = sorted(plan(cfg, agents), key=lambda j: (j[2], j[1]))  # expert and PeGLearn interleaved by seed
    run_parallel(run_record, jobs, desc=f"{args.algo} at 3e6 steps", n_jobs=args.n_jobs,
                 cache=repro.runs_cache("03_mir_navigation"), note={"commit": repro.stamp_commit()})
    for run in mruns.recorded_runs(repro.runs_cache("03_mir_navigation"), cfg, agents):
        print(run.agent, run.seed, run.success.rate)


if __name__ == "__main__":
    main()

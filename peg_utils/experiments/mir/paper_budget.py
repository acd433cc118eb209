"""Notebook 03's agents at the paper's budget (3e6 env steps), beside the full budget's.

The paper trains PPO for 3e6 steps; for D4PG it gives hours, not steps, so its TD3 stand-in gets the same
3e6 (our assumption). The full budget (1.6M PPO steps, 300k TD3) keeps notebook 03's own runs within a
sitting; the budget rule (`report.budget_verdicts`) says whether its curves have levelled off by then.
The paper-budget runs are the same jobs (`agents.run_record`) under the ``paper`` Config, run by one resumable
command, ``python -m peg_utils.experiments.mir.paper_budget [--algo TD3]`` (one record per run under
``results/03_mir_navigation/runs/``, beside the full budget's: a record's name holds its Config; a TD3 run, hours
long, also checkpoints its training, `peg_utils.rl.checkpoint`). Notebook 03 reads whichever of their records
are there and trains none of them, so its own run time does not grow. Every planned agent has its rows in
metrics.json, recorded as missing until its runs are there, so each claim's rule stands before its data.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from peg_utils.repro.summary import BAD, GOOD, verdict
from peg_utils.stats import MIN_SEEDS

from . import budgets
from . import experiment as me
from . import report as mr
from . import runs as mruns
from .agents import AgentRun, plan, run_record

#: The agents run at the paper's budget, by algorithm (``--algo``).
ALGOS = {"PPO": (("PPO", "expert"), ("PPO", "peglearn")), "TD3": (("TD3", "expert"), ("TD3", "peglearn"))}
AGENTS, TD3_AGENTS = ALGOS["PPO"], ALGOS["TD3"]
ALL_AGENTS = AGENTS + TD3_AGENTS
RUN_COMMAND = "python -m peg_utils.experiments.mir.paper_budget"


def _planned_steps(cfg: me.Config, algo: str) -> int:
    return cfg.ppo_steps if algo == "PPO" else cfg.td3_steps


def _command(algo: str) -> str:
    """The command that runs ``algo``'s paper-budget agents."""
    return RUN_COMMAND + (" --algo TD3" if algo == "TD3" else "")


def recorded(cache, cfg: me.Config | None = None, agents=ALL_AGENTS) -> list[AgentRun]:
    """The runs of the paper budget's plan for ``agents`` whose records are in ``cache``
    (`runs.recorded_runs`); none is trained here."""
    return mruns.recorded_runs(cache, cfg or budgets.config("paper"), agents)


def table(longer: list[AgentRun], summary: pd.DataFrame, cfg: me.Config) -> pd.DataFrame:
    """Per agent with paper-budget runs: their success over seeds (95% t-interval over seeds), the
    budget rule on their mean curve, the same agent's success at ``cfg``'s budget (``summary``) and its runs'
    mean training seconds."""
    if not longer:
        return pd.DataFrame()
    here = mruns.success_summary(longer)
    rule = mr.budget_verdicts(mruns.curves(longer))
    rows = []
    for agent, s in here.iterrows():
        now, enough = summary.loc[agent], s.n_seeds >= MIN_SEEDS  # fewer seeds: no value, no interval
        rows.append({"agent": agent, "steps": int(rule.loc[agent, "steps"]), "n_seeds": int(s.n_seeds),
                     **{name: round(float(s[name]), 3) if enough else None
                        for name in ("success", "ci_lo", "ci_hi", "half_width")},
                     "per_seed": s.per_seed, "rise_last_30pct": rule.loc[agent, "rise_last_30pct"],
                     "plateaued": bool(rule.loc[agent, "plateaued"]), "success_budget": round(float(now.success), 3),
                     "steps_budget": _planned_steps(cfg, agent.split("_")[0]),
                     "train_s": round(float(np.mean([r.train_seconds for r in longer if r.agent == agent])), 1)})
    return pd.DataFrame(rows).set_index("agent")


def difference(longer_table: pd.DataFrame, algo: str = "PPO") -> dict | None:
    """``algo``'s PeGLearn minus expert at the paper's budget (`stats.welch_difference`: Welch 95% interval over
    seeds), beside the paper's; None unless `table` gave both agents a value (at least `MIN_SEEDS` seeds)."""
    agents = [f"{algo}_{kind}" for kind in ("peglearn", "expert")]
    if not set(agents) <= set(longer_table.index) or longer_table.loc[agents, "success"].isna().any():
        return None
    comp = mr.comparisons(longer_table, algos=(algo,)).loc[algo]
    return {"ours": float(comp.ours_diff), "ci95": [float(comp.ci_lo), float(comp.ci_hi)],
            "paper": float(comp.paper_diff), "verdict": comp.verdict, "no_interval": bool(comp.no_interval)}


def improvement(longer_table: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """`report.improvement_probability` (P(PeGLearn > expert), IQMs, stratified-bootstrap intervals) at the
    paper's budget, for every algorithm whose `difference` can be formed (an empty table before any)."""
    algos = [a for a, d in differences(longer_table).items() if d is not None]
    return mr.improvement_probability(longer_table, seed=seed, algos=algos) if algos else pd.DataFrame()


def _cost(longer_table: pd.DataFrame, algo: str) -> dict:
    """`report.seeds_to_decide` for ``algo``'s paper-budget difference, a run costing its arm's mean here."""
    peglearn, expert = (longer_table.loc[f"{algo}_{kind}"] for kind in ("peglearn", "expert"))
    return mr.seeds_to_decide(peglearn.per_seed, expert.per_seed, peglearn.train_s + expert.train_s)


def differences(longer_table: pd.DataFrame) -> dict:
    """`difference` of every algorithm of `ALGOS` (None where it cannot be formed yet)."""
    return {algo: difference(longer_table, algo) for algo in ALGOS}


def curves_figure(longer: list[AgentRun], algo: str, cfg: me.Config | None = None):
    """``algo``'s paper-budget learning curves (mean over its recorded seeds, each seed thin), or None while
    it has no record."""
    import matplotlib.pyplot as plt

    from peg_utils.plotting import learning_curves

    runs = [r for r in longer if r.algo == algo]
    if not runs:
        return None
    cfg = cfg or budgets.config("paper")
    whose = "the paper's PPO budget" if algo == "TD3" else "the paper's budget"
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    learning_curves(mruns.curves(runs), ax=ax, colors=mr.COLORS, labels=mr.LABELS,
                    title=f"{algo} at {_planned_steps(cfg, algo):,} steps ({whose}): success on {cfg.curve_episodes} "
                          "fixed layouts")
    fig.tight_layout()
    return fig


def progress_text(cache, steps_per_s: float, cfg: me.Config | None = None) -> str:
    """Per algorithm, how many of its planned paper-budget runs have records in ``cache``, how many invocations
    of the command finished them and at which commits (`runs.records_provenance`), and, for TD3 while not
    complete, what the rest cost per run: at the recorded TD3 paper-budget runs' own mean speed, or before there
    is one at ``steps_per_s`` (this budget's measured TD3 speed)."""
    cfg = cfg or budgets.config("paper")
    lines = []
    for algo, agents in ALGOS.items():
        longer, made = recorded(cache, cfg, agents), mruns.records_provenance(cache, cfg, agents)
        planned, done, steps = len(agents) * cfg.seeds, len(longer), _planned_steps(cfg, algo)
        line = f"- **{algo} at {steps:,} steps**: {done} of {planned} planned runs recorded"
        if done:
            resumed = ("; a run resumed from its checkpoints counts in the invocation that finished it"
                       if algo == "TD3" else "")
            calls, commits = made["invocations"], made["commits"]
            line += (f", finished by {calls} invocation{'s' if calls > 1 else ''} of `{_command(algo)}` "
                     f"(commit{'s' if len(commits) > 1 else ''} {', '.join(commits)}{resumed})")
        if done < planned:
            own = [r.steps / r.train_seconds for r in longer]
            speed, whose = ((sum(own) / len(own), "the recorded runs' mean") if own
                            else (steps_per_s, "this budget's TD3 runs"))
            line += f"; `{_command(algo)}` runs the rest, resuming where it stopped."
            if algo == "TD3":
                hours = steps / speed / 3600
                line += (f" At {speed:,.0f} steps/s per run ({whose}) a run takes {hours:.1f} h, "
                         f"{hours * (planned - done):.0f} CPU-hours for the rest.")
        else:
            line += "."
        lines.append(line)
    return "\n".join(lines)


def text(longer_table: pd.DataFrame, diffs: dict, planned_seeds: int) -> str:
    """The generated reading of `table` and `differences`, every number from them."""
    if longer_table.empty:
        return f"No paper-budget runs are recorded yet (`{RUN_COMMAND}` runs them)."
    lines = []
    for agent, row in longer_table.iterrows():
        state = "has plateaued" if row.plateaued else "is still rising"
        if pd.notna(row.success):  # `table` gives a value from `MIN_SEEDS` seeds
            said = verdict(mr.PAPER[agent], row.success, ci95=[row.ci_lo, row.ci_hi], unit="fraction",
                           half_width=float(row.half_width))
            value = f"{row.success:.2f} [{row.ci_lo:.2f}, {row.ci_hi:.2f}] over"
            reading = f"The paper's {mr.PAPER[agent]:.2f} is {mr.READING[said]}."
        else:
            value = "no value yet:"
            reading = (f"Fewer than {MIN_SEEDS} seeds give no value and no verdict yet (the paper: "
                       f"{mr.PAPER[agent]:.2f}).")
        lines.append(f"- **{mr.LABELS[agent]}, {row.steps:,} steps**: {value} {row.n_seeds} of "
                     f"{planned_seeds} planned seeds (per seed {row.per_seed}; {row.success_budget:.2f} at "
                     f"{row.steps_budget:,} steps). The last 30% of training changed its mean curve by "
                     f"{row.rise_last_30pct:+.2f}, so it {state} (rule: change < {mr.PLATEAU_TOL}). {reading}")
    for algo, diff in diffs.items():
        if diff is not None and diff["no_interval"]:
            lines.append(f"- **{algo}, PeGLearn minus expert at the paper's budget**: {diff['ours']:+.2f}: every seed "
                         f"of both arms alike, so no interval and no verdict (the paper: {diff['paper']:+.2f}).")
        elif diff is not None:
            lo, hi = diff["ci95"]
            said = diff["verdict"]
            undecided = "" if said in GOOD | BAD else " " + mr.cost_text(_cost(longer_table, algo), "at 3e6 steps")
            lines.append(f"- **{algo}, PeGLearn minus expert at the paper's budget**: {diff['ours']:+.2f} [{lo:+.2f}, "
                         f"{hi:+.2f}] (Welch 95% interval over seeds) against the paper's {diff['paper']:+.2f}, "
                         f"which is {mr.READING[said]}.{undecided}")
    return "\n".join(lines)


def _label(agent: str, steps: int) -> str:
    """A paper-budget agent's name, its steps and whose budget they are (TD3's: the paper's PPO budget)."""
    return f"{mr.LABELS[agent]} ({steps:,} steps, the paper's {'PPO ' if agent.startswith('TD3') else ''}budget)"


def rows(longer_table: pd.DataFrame, diffs: dict, cfg: me.Config, agents=ALL_AGENTS) -> list[dict]:
    """The paper-budget rows of metrics.json beside the paper's numbers: one success row per planned agent of
    ``agents`` and one difference row per algorithm, each recorded as missing (null) until its runs are there."""
    out = []
    for algo, kind in agents:
        agent = f"{algo}_{kind}"
        key = f"mir_{algo.lower()}_paper_budget_success_{kind}"
        if agent not in longer_table.index:
            out.append({"key": key, "label": f"{_label(agent, _planned_steps(cfg, algo))}: success (no run recorded "
                        "yet)", "paper": mr.PAPER[agent], "reproduced": None, "unit": "fraction",
                        "note": f"no run recorded yet ({_command(algo)})"})
            continue
        row = longer_table.loc[agent]
        enough = pd.notna(row.success)  # `table` gives a value from `MIN_SEEDS` seeds
        label = f"{_label(agent, int(row.steps))}: success, " + (
            f"mean over {int(row.n_seeds)} seeds (95% t-interval over seeds)" if enough
            else f"{int(row.n_seeds)} of {cfg.seeds} seeds recorded (no value before {MIN_SEEDS})")
        out.append({"key": key, "label": label, "paper": mr.PAPER[agent], "reproduced": row.success if enough else None,
                    "unit": "fraction", "n": cfg.episodes,
                    **({"ci95": [row.ci_lo, row.ci_hi], "half_width": row.half_width, "ci_over": "seeds"} if enough
                       else {"note": f"fewer than {MIN_SEEDS} seeds: no value and no interval yet (per-seed values "
                                     "kept)"}),
                    "n_seeds": int(row.n_seeds), "n_test_layouts": cfg.episodes, "per_seed": row.per_seed,
                    "plateaued": bool(row.plateaued)})
    for algo in dict.fromkeys(a for a, _ in agents):
        diff, key = diffs.get(algo), f"mir_{algo.lower()}_paper_budget_difference_peglearn_expert"
        label = f"{algo} at the paper's budget: PeGLearn minus expert success (Welch 95% interval over seeds)"
        paper = round(mr.PAPER[f"{algo}_peglearn"] - mr.PAPER[f"{algo}_expert"], 3)  # as `difference` has it
        if diff is None:
            out.append({"key": key, "label": label, "paper": paper, "reproduced": None, "unit": "fraction",
                        "note": f"needs at least {MIN_SEEDS} recorded seeds of both rewards"})
            continue
        out.append({"key": key, "label": label, "paper": paper, "reproduced": diff["ours"], "unit": "fraction",
                    **({"note": "every seed of both arms alike: no interval"} if diff["no_interval"] else
                       {"ci95": diff["ci95"], "ci_over": "seeds"}),
                    "n_seeds": int(longer_table.loc[[f"{algo}_expert", f"{algo}_peglearn"], "n_seeds"].min())})
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-jobs", type=int, default=None, help="parallel runs (default: one per core)")
    parser.add_argument("--algo", choices=tuple(ALGOS), default="PPO",
                        help="the agents to run (default PPO; TD3's runs resume from their checkpoints)")
    args = parser.parse_args(argv)
    import os

    from peg_utils import repro

    os.environ["PEG_BUDGET"] = "full"  # the records sit beside the full budget's runs, committed with them
    from peg_utils.rl.runs import run_parallel
    from peg_utils.rl.terminate import workers_end_with_the_run

    cfg = budgets.config("paper")
    agents = ALGOS[args.algo]
    jobs = sorted(plan(cfg, agents), key=lambda j: (j[2], j[1]))  # expert and PeGLearn interleaved by seed
    with workers_end_with_the_run():  # `kill PID` stops the training workers too, not only this process
        run_parallel(run_record, jobs, desc=f"{args.algo} at 3e6 steps", n_jobs=args.n_jobs,
                     cache=repro.runs_cache("03_mir_navigation"), note={"commit": repro.stamp_commit()})
    for run in mruns.recorded_runs(repro.runs_cache("03_mir_navigation"), cfg, agents):
        print(run.agent, run.seed, run.success.rate)


if __name__ == "__main__":
    main()

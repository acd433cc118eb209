"""Pilots for notebook 03's training settings: is a faster setting as good per env step as today's?

Each pilot trains one agent on the expert reward (`agents.run_agent`) with one candidate setting of
`SETTINGS` for a short budget and records its learning curve (success on the fixed curve layouts at
evenly spaced steps) and its training speed (env steps per second of training, the curve's
evaluations left out). Candidates of one algorithm share the same steps, seeds and curve layouts, so
their curves are compared step for step.

Run: ``python -m peg_utils.experiments.mir.pilots [--seeds N] [--ppo-steps N] [--td3-steps N] [--force]``
writes ``results/03_mir_navigation/pilots.csv`` (one row per curve point) and keeps each finished run
in ``results/_runs/03_pilots`` so an interrupted call resumes. Both cores are kept busy, as in the
experiment itself, so the speeds are those of a real run.

How the committed pilots.csv was made, as it bears on its speeds: the TD3 pilots' speeds include
the learning curve's evaluations (the PPO pilots' do not: the split came between them), and the two
runs of today's TD3 setting shared the machine with test suites, so its speed is understated and the
TD3 speed-up overstated; `make bench` measures the chosen settings' own speed. The curves, which
decide "no worse", are unaffected.
"""

from __future__ import annotations

import argparse
import dataclasses

import pandas as pd

from peg_utils.io import ROOT, atomic_write, refuse_overwrite

from . import agents as ma
from . import budgets
from . import experiment as me

#: Candidate settings: name -> (algorithm, Config fields); every candidate names all the fields any
#: candidate of its algorithm sets, so that the chosen one's fields fully describe it.
SETTINGS = {
    "PPO today (minibatch 64, 4 envs)": ("PPO", {"ppo": {}, "ppo_envs": 4}),
    "PPO minibatch 512, 4 envs": ("PPO", {"ppo": {"batch_size": 512}, "ppo_envs": 4}),
    "PPO minibatch 512, 16 envs x 512 steps": ("PPO", {"ppo": {"batch_size": 512, "n_steps": 512}, "ppo_envs": 16}),
    "TD3 today (5 envs, 1 update per 5 transitions)": ("TD3", {"td3_envs": 5}),
    "TD3 10 envs, 1 update per 10 transitions": ("TD3", {"td3_envs": 10}),
}
#: The settings before the pilots, the reference of the choice rule.
TODAY = {"PPO": "PPO today (minibatch 64, 4 envs)", "TD3": "TD3 today (5 envs, 1 update per 5 transitions)"}
#: The choice rule, fixed before the pilots ran: per algorithm, a setting learns "no worse per env step"
#: when its mean success over the curve's checkpoints and seeds is at least today's minus PILOT_TOL
#: (2 seeds x 20 layouts per checkpoint: the pilots' own noise is about this size); of those, the fastest
#: (mean env steps/s of training) is chosen.
PILOT_TOL = 0.10
#: Settings that full runs showed not to learn, after the pilots chose them on speed alone (no pilot of
#: the algorithm learned, `choice_text`): setting -> the evidence. Such a setting is never chosen.
SET_ASIDE = {
    "TD3 10 envs, 1 update per 10 transitions":
        "chosen on speed alone, it reached 0.02 (expert) and 0.19 (PeGLearn) mean success at 150k steps over 5 "
        "seeds (runs of commit 37a627f), where today's 5 envs had reached 0.75 and 0.91 at 300k steps in one seed "
        "(archive_single_seed_run.csv)",
}
OUT = ROOT / "results" / "03_mir_navigation" / "pilots.csv"
CACHE = ROOT / "results" / "_runs" / "03_pilots"


#: Learning-curve checkpoints and layouts per pilot.
CURVE_POINTS, CURVE_EPISODES = 6, 20


def pilot_config(setting: str, ppo_steps: int, td3_steps: int, curve_points: int = CURVE_POINTS,
                 curve_episodes: int = CURVE_EPISODES) -> me.Config:
    """The full budget's Config with ``setting``'s fields and the pilots' short budget (the other
    algorithm's fields stay the full budget's: they do not act on this one's run)."""
    if setting not in SETTINGS:
        raise ValueError(f"unknown pilot setting {setting!r}; expected one of {list(SETTINGS)}")
    base = budgets.config("full")
    return dataclasses.replace(base, ppo_steps=ppo_steps, td3_steps=td3_steps, curve_points=curve_points,
                               curve_episodes=curve_episodes, **SETTINGS[setting][1])


def pilot_jobs(seeds: int, ppo_steps: int, td3_steps: int) -> list[tuple]:
    """Every (setting, job) pair, TD3 first (the longest)."""
    jobs = [(name, (algo, "expert", seed, pilot_config(name, ppo_steps, td3_steps)))
            for name, (algo, _) in SETTINGS.items() for seed in range(seeds)]
    return sorted(jobs, key=lambda j: j[1][0] != "TD3")


def pilot_table(names: list[str], runs: list[ma.AgentRun]) -> pd.DataFrame:
    """One row per (setting, seed, curve point): success there, and the run's speed and final success."""
    return pd.DataFrame([{"setting": name, "algo": run.algo, "seed": run.seed, "step": step, "success": rate,
                          "steps_per_s": round(run.steps / run.train_seconds), "final_success": run.success.rate}
                         for name, run in zip(names, runs) for step, rate in run.curve])


def choose(table: pd.DataFrame) -> pd.DataFrame:
    """Per setting: mean success over its checkpoints and seeds, mean speed, whether it learns no
    worse than today's (`PILOT_TOL`) and whether it is its algorithm's choice (the fastest of those not
    in `SET_ASIDE`)."""
    per = table.groupby("setting", sort=False).agg(algo=("algo", "first"), curve_mean=("success", "mean"),
                                                    final_success=("final_success", "mean"),
                                                    steps_per_s=("steps_per_s", "mean"), seeds=("seed", "nunique"))
    missing = {algo for algo in set(per.algo) if TODAY[algo] not in per.index}
    if missing:
        raise ValueError(f"the pilots lack today's setting for {sorted(missing)}")
    today = per.loc[[TODAY[algo] for algo in per.algo]].set_index(per.index)
    per["no_worse"] = per.curve_mean >= today.curve_mean - PILOT_TOL - 1e-12
    per["speedup"] = per.steps_per_s / today.steps_per_s
    per["set_aside"] = per.index.isin(list(SET_ASIDE))
    fastest = per[per.no_worse & ~per.set_aside].groupby("algo").steps_per_s.idxmax()
    per["chosen"] = per.index.isin(fastest.values)
    return per.round({"curve_mean": 3, "final_success": 3, "steps_per_s": 0, "speedup": 2})


def chosen_fields(table: pd.DataFrame) -> dict:
    """The Config fields of the chosen settings (`choose`), for both algorithms together."""
    fields = {}
    for name in choose(table).query("chosen").index:
        fields.update(SETTINGS[name][1])
    return fields


def choice_text(choice: pd.DataFrame, learned: float = 0.05) -> str:
    """Per algorithm, generated from `choose`'s table: what was chosen and on what evidence; when no
    setting's curve rose above ``learned``, the rule compared nothing but speed, and says so."""
    lines = []
    for algo, rows in choice.groupby("algo", sort=False):
        chosen = rows[rows.chosen].index[0]
        aside = "".join(f" {name!r} is set aside: {SET_ASIDE[name]}." for name in rows[rows.set_aside].index)
        if rows.curve_mean.max() < learned:
            lines.append(f"- **{algo}**: no setting learned within the pilots' budget (mean success at most "
                         f"{rows.curve_mean.max():.3f}), so \"no worse\" held for all of them trivially and "
                         f"{chosen!r} was chosen on speed alone ({rows.loc[chosen, 'speedup']:.2f}x today's); the full "
                         "runs show whether it learns." + aside)
        else:
            lines.append(f"- **{algo}**: {chosen!r}, {rows.loc[chosen, 'speedup']:.2f}x today's speed, mean success "
                         "over "
                         f"the curve {rows.loc[chosen, 'curve_mean']:.3f} against today's "
                         f"{rows.loc[TODAY[algo], 'curve_mean']:.3f} (rule: at most {PILOT_TOL} lower)." + aside)
    return "\n".join(lines)


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="seeds per setting (default 2)")
    parser.add_argument("--ppo-steps", type=int, default=300_000, help="env steps per PPO pilot (default 300000)")
    parser.add_argument("--td3-steps", type=int, default=60_000, help="env steps per TD3 pilot (default 60000)")
    parser.add_argument("--force", action="store_true", help=f"replace an existing {OUT.name}")
    args = parser.parse_args(argv)
    if min(args.seeds, args.ppo_steps, args.td3_steps) < 1:
        parser.error("--seeds, --ppo-steps and --td3-steps must be positive")
    refuse_overwrite([OUT], args.force)
    from peg_utils.rl.runs import run_parallel

    jobs = pilot_jobs(args.seeds, args.ppo_steps, args.td3_steps)
    records = run_parallel(ma.run_record, [job for _, job in jobs], desc="pilots", cache=CACHE)
    runs = [ma.AgentRun.from_record(r) for r in records]
    table = pilot_table([name for name, _ in jobs], runs)
    atomic_write(OUT, table.to_csv(index=False))
    print(f"wrote {OUT.relative_to(ROOT)} ({len(table)} rows)")
    return table


if __name__ == "__main__":
    main()

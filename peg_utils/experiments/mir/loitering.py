"""A test of the loitering explanation: the same agents on the PeGLearn reward shifted so that waiting costs.

Under the terminal-state rule (`peg_utils.rl.sb3.LearnedRewardVecEnv`) almost every state pays a positive
learned reward, so an agent that avoids the obstacles and never reaches the goal still collects a return
close to hi / (1 - gamma) from its time-outs: a survival bonus, against which a path to the goal, with
collisions on the way while it is learned, may not look better. The "centred" reward is R(s) - hi with the
range (lo - hi, 0): every step costs at least 0, the goal absorbs at 0 (the costs stop), a collision at
(lo - hi) / (1 - gamma). Its ordering of the states is the PeGLearn reward's own, only waiting no longer
pays. If the PeGLearn agents' time-outs come from the survival bonus, the centred agents reach the goal
more often and time out less.

A run is one (algorithm, seed) under notebook 03's Config, with the same fitted reward (same seed), curve
layouts, test layouts and settings as the PeGLearn run of that seed (`agents.run_agent`); it is saved as an
`agents.AgentRun` record with the reward kind ``"centred"``. Run:
``python -m peg_utils.experiments.mir.loitering [--algo TD3] [--seeds N]`` (records under
``results/03_mir_navigation/runs_centred/``, resumable).
"""

from __future__ import annotations

import argparse

import pandas as pd

from peg_utils.stats import paired_difference, t_interval

from . import agents as ma
from . import budgets
from . import experiment as me
from .centred import run_centred

#: The test's rule, fixed before its runs (our target). On the centred minus the PeGLearn success, paired by
#: seed (same fitted reward, curve and test layouts), with its 95% t-interval over seeds: "supported" when
#: the interval lies above 0; "not supported" when it lies below 0, or contains 0 with a half-width of at
#: most NO_GAIN_HALF_WIDTH, unclipped (then the centred agents are shown to do no better); otherwise, or with
#: fewer than 2 seeds, "inconclusive".
NO_GAIN_HALF_WIDTH = 0.10
#: A run "fails" below this success on the test layouts. Chosen after these runs had been seen, for
#: `seed_pattern` only (a description of the seeds, not part of the rule above): half the test layouts.
FAILED_BELOW = 0.5


def run(cfg: me.Config, algo: str = "TD3", seeds: int | None = None, cache=None, n_jobs: int | None = None,
        note: dict | None = None) -> list[ma.AgentRun]:
    """`run_centred` for ``seeds`` (default the Config's) seeds of ``algo``, resumable through ``cache``
    (default ``runs_centred/`` beside notebook 03's own runs, `peg_utils.repro.runs_cache`)."""
    from peg_utils import repro
    from peg_utils.rl.runs import run_parallel

    cache = cache or repro.runs_cache("03_mir_navigation").with_name("runs_centred")

    jobs = [(algo, seed, cfg) for seed in range(cfg.seeds if seeds is None else seeds)]
    records = run_parallel(run_centred, jobs, desc=f"{algo} centred", n_jobs=n_jobs, cache=cache, note=note)
    return [ma.AgentRun.from_record(r) for r in records]


def comparison(peglearn: list[ma.AgentRun], centred_runs: list[ma.AgentRun]) -> pd.DataFrame:
    """Per seed with both runs: the PeGLearn and the centred run's success and outcomes (goal, collision,
    time-out) on the test layouts, and the centred minus PeGLearn success."""
    by_seed = {r.seed: r for r in peglearn}
    rows = []
    for c in sorted(centred_runs, key=lambda r: r.seed):
        if c.seed not in by_seed:
            raise ValueError(f"centred run of seed {c.seed} has no PeGLearn run of that seed to pair with")
        p = by_seed[c.seed]
        row = {"seed": c.seed}
        for name, run in (("peglearn", p), ("centred", c)):
            row[f"{name}_success"] = run.success.rate
            row |= {f"{name}_{k.replace('-', '_')}": run.episodes["outcome"].count(k) for k in ma.OUTCOMES}
        rows.append(row | {"gain": row["centred_success"] - row["peglearn_success"]})
    return pd.DataFrame(rows).set_index("seed")


def verdict(table: pd.DataFrame) -> dict:
    """The rule above applied to `comparison`: the mean gain, its interval and the verdict."""
    gain, (lo, hi) = paired_difference(table["gain"])
    half = t_interval(table["gain"])[1]
    if len(table) < 2:
        outcome = "inconclusive"
    elif lo > 0:
        outcome = "supported"
    elif hi < 0 or half <= NO_GAIN_HALF_WIDTH:
        outcome = "not supported"
    else:
        outcome = "inconclusive"
    return {"gain": round(gain, 3), "ci95": [round(lo, 3), round(hi, 3)], "n_seeds": int(len(table)),
            "verdict": outcome, "seeds_better": int((table["gain"] > 0).sum()),
            "time_outs": {name: int(table[f"{name}_time_out"].sum()) for name in ("peglearn", "centred")}}


def verdict_text(algo: str, judged: dict, episodes: int) -> str:
    """The generated sentence of the test's result."""
    n, lo, hi = judged["n_seeds"], *judged["ci95"]
    t_p, t_c = judged["time_outs"]["peglearn"], judged["time_outs"]["centred"]
    reading = {"supported": "waiting that pays explains the time-outs",
               "not supported": "waiting that pays does not explain the time-outs",
               "inconclusive": "the seeds are too few or too spread to tell"}[judged["verdict"]]
    return (f"**Loitering test ({algo}, {n} seeds).** Success on the centred reward minus success on the PeGLearn "
            f"reward: {judged['gain']:+.2f} (95% t-interval over seeds, paired by seed: [{lo:.2f}, {hi:.2f}]; higher "
            f"in {judged['seeds_better']} of {n} seeds). Time-outs: {t_c} of {n * episodes} test episodes on the "
            f"centred reward against {t_p} on the PeGLearn reward. By the rule fixed before these runs the "
            f"explanation is **{judged['verdict']}**: {reading}.")


def seed_pattern(table: pd.DataFrame, episodes: int) -> dict:
    """What `verdict` does not ask: the seeds that fail on the PeGLearn reward (success below
    FAILED_BELOW), how many of them fail on the centred reward too, and those centred runs' time-outs."""
    failed = table[table["peglearn_success"] < FAILED_BELOW]
    both = failed[failed["centred_success"] < FAILED_BELOW]
    time_outs = both["centred_time_out"]
    return {"seeds_failing_peglearn": [int(s) for s in failed.index], "failing_centred_too": int(len(both)),
            "centred_time_outs": [int(time_outs.min()), int(time_outs.max())] if len(both) else None,
            "n_seeds": int(len(table)), "episodes": int(episodes)}


def seed_pattern_text(pattern: dict) -> str:
    """The generated sentence of `seed_pattern`, saying that its threshold came after the data."""
    failed, both = pattern["seeds_failing_peglearn"], pattern["failing_centred_too"]
    if not failed:
        return (f"**Per seed** (read after the runs were seen): no seed falls below {FAILED_BELOW:.0%} success on the "
                "PeGLearn reward, so there are no failing seeds to compare.")
    lead = (f"**Per seed** (read after the runs were seen, with a threshold chosen then: success below "
            f"{FAILED_BELOW:.0%}): {len(failed)} of {pattern['n_seeds']} seeds fail on the PeGLearn reward (seeds "
            f"{', '.join(map(str, failed))}); {both} of them fail on the centred reward too")
    if not both:
        return lead + ", so for these seeds the centred reward turned failures into successes."
    lo, hi = pattern["centred_time_outs"]
    span = f"{lo}" if lo == hi else f"{lo} to {hi}"
    return (lead + f", and there still time out in {span} of {pattern['episodes']} test episodes although waiting "
            "now costs. Where that holds, the failures point to the seed's exploration, not to a survival bonus; "
            "the rule above, fixed before the runs, stays the test's verdict.")


def row(algo: str, judged: dict) -> dict:
    """The test's metrics row (no paper number: a diagnosis of ours)."""
    return {"key": f"mir_{'offpolicy' if algo == 'TD3' else 'ppo'}_centred_minus_peglearn_success",
            "label": f"{algo}: success on the centred PeGLearn reward minus on the PeGLearn reward (loitering test; "
                     "95% t-interval over seeds, paired)",
            "paper": None, "reproduced": judged["gain"], "unit": "fraction", "ci95": judged["ci95"],
            "n_seeds": judged["n_seeds"], "ci_over": "seeds", "loitering_verdict": judged["verdict"]}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=("PPO", "TD3"), default="TD3")
    parser.add_argument("--seeds", type=int, default=None, help="seeds (default: the budget's)")
    args = parser.parse_args(argv)
    from peg_utils import repro

    runs = run(budgets.config(), args.algo, args.seeds, note={"commit": repro.stamp_commit()})
    for r in runs:
        print(r.agent, r.seed, r.success.rate, {k: r.episodes["outcome"].count(k) for k in ma.OUTCOMES})


if __name__ == "__main__":
    main()

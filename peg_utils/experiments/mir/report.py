"""Notebook 03's comparisons and generated text: expert vs PeGLearn differences over seeds, what the
learning curves say about the budget, and the closing table (the constant specs: `constant_specs`)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.plotting import METHOD_COLORS
from peg_utils.repro.summary import BAD, GOOD, RATE_HALF_WIDTH, verdict
from peg_utils.stats import welch_difference

#: The paper's success rates and its demonstrations' (`peg_utils.paper`, Sec. 4.2).
PAPER = paper.value(paper.MIR_SUCCESS)
PAPER_DEMO_SUCCESS = paper.MIR_DEMO_SUCCESS.value
REWARD_SECONDS = paper.MIR_REWARD_SECONDS.value
LABELS = {"PPO_expert": "PPO, expert reward", "PPO_peglearn": "PPO, PeGLearn reward",
          "TD3_expert": "TD3 (for D4PG), expert reward", "TD3_peglearn": "TD3 (for D4PG), PeGLearn reward"}
#: The reward's colour (the package's method colours), one line style per algorithm.
COLORS = {f"{algo}_{reward}": METHOD_COLORS[name] for algo in ("PPO", "TD3")
          for reward, name in (("expert", "expert"), ("peglearn", "PeGLearn"))}
LINESTYLES = {agent: "-" if agent.startswith("PPO") else "--" for agent in COLORS}
#: What each row verdict means, in the notebook's words.
READING = {"consistent": "inside our interval, which is narrow enough to tell (consistent)",
           "inconclusive": "inside our interval, but the interval is too wide to tell (inconclusive)",
           "differs": "outside our interval (differs)"}
#: Budget rule, fixed before the runs: a curve has reached its plateau when the mean success of its last
#: three checkpoints is within PLATEAU_TOL of the three before them.
PLATEAU_TOL = 0.05


def comparisons(summary: pd.DataFrame, algos=("PPO", "TD3")) -> pd.DataFrame:
    """Per algorithm of ``algos``: PeGLearn minus expert success (ours, with its interval) beside the
    paper's, whether the paper's difference lies inside our interval, and the row verdict (computed here once,
    as summary.md judges the metrics row: "no interval" when every seed of both arms is alike)."""
    rows = []
    for algo in algos:
        peglearn, expert = summary.loc[f"{algo}_peglearn", "per_seed"], summary.loc[f"{algo}_expert", "per_seed"]
        ours, ci = welch_difference(peglearn, expert)  # 95% Welch interval in [-1, 1]; a point if neither varies
        paper = round(PAPER[f"{algo}_peglearn"] - PAPER[f"{algo}_expert"], 3)
        a = peglearn + expert
        constant = len(set(a)) == 1  # every seed of both arms alike: no interval can be formed
        ours, lo, hi = round(ours, 3), round(ci[0], 3), round(ci[1], 3)
        rows.append({"algo": algo, "paper_diff": paper, "ours_diff": ours, "ci_lo": lo, "ci_hi": hi,
                     "paper_diff_inside_ours": None if constant else bool(ci[0] <= paper <= ci[1]),
                     "no_interval": constant,
                     "verdict": verdict(paper, ours, ci95=None if constant else [lo, hi], unit="fraction")})
    return pd.DataFrame(rows).set_index("algo")


def moved_text(moved: pd.DataFrame, steps_now: dict) -> str:
    """Per agent, whether the previous single-seed value lies inside today's interval (``moved``: the
    notebook's before/now table; ``steps_now``: today's training steps per agent). The expert reward is the
    same in both versions, so an expert agent that moved did so through its training budget or settings."""
    lines = []
    for agent, row in moved.iterrows():
        lo, hi = (float(v) for v in row["now 95% interval"].strip("[]").split(","))
        before, now = float(row["before (1 seed)"]), float(row["now (mean)"])
        inside = lo <= before <= hi
        text = (f"- **{LABELS[agent]}**: {before:.2f} before (1 seed, {int(row['before steps']):,} steps), "
                f"{now:.2f} [{lo:.2f}, {hi:.2f}] now ({steps_now[agent]:,} steps): "
                + ("inside today's interval." if inside else "outside today's interval"))
        if not inside and agent.endswith("_expert"):
            text += (" — the expert reward did not change, so this move comes from the training budget "
                     f"({int(row['before steps']):,} then, {steps_now[agent]:,} now) or the training settings.")
        elif not inside:
            text += ": the budget, the settings and the reward rule all changed, so this says it moved, not why."
        lines.append(text)
    return "\n".join(lines)


def earlier_text(earlier: pd.DataFrame, summary: pd.DataFrame, steps_now: dict, envs_now: dict) -> str:
    """Per agent of ``earlier`` (`runs.earlier_runs`), its earlier budget's success beside today's
    (``summary``: `runs.success_summary`; ``steps_now``, ``envs_now``: per agent), and whether the two
    95% intervals over seeds overlap (if not, the change of budget or setting moved the success)."""
    lines = []
    for row in earlier.itertuples():
        now = summary.loc[row.agent]
        apart = row.ci_hi < now.ci_lo or now.ci_hi < row.ci_lo
        lines.append(f"- **{LABELS[row.agent]}**: {row.success:.2f} [{row.ci_lo:.2f}, {row.ci_hi:.2f}] at "
                     f"{row.steps:,} steps with {row.envs} envs ({row.seeds} seeds, commit {row.commit}); now "
                     f"{now.success:.2f} [{now.ci_lo:.2f}, {now.ci_hi:.2f}] at {steps_now[row.agent]:,} steps with "
                     f"{envs_now[row.agent]} envs: "
                     + ("the intervals do not overlap, so the budget and settings moved it." if apart else
                        "the intervals overlap."))
    return "\n".join(lines) if lines else "No records of earlier budgets or settings."


def budget_verdicts(curves: dict) -> pd.DataFrame:
    """Per agent: the mean curve at half and at the full budget, and whether it has plateaued (`PLATEAU_TOL`)."""
    rows = []
    for agent, (steps, rates) in curves.items():
        mean = np.asarray(rates, dtype=float).mean(axis=0)
        half = int(np.argmin(np.abs(steps - steps[-1] / 2)))
        rise = float(mean[-3:].mean() - mean[-6:-3].mean()) if len(mean) >= 6 else float("nan")
        rows.append({"agent": agent, "steps": int(steps[-1]), "success_at_half": round(float(mean[half]), 3),
                     "success_at_end": round(float(mean[-1]), 3), "rise_last_30pct": round(rise, 3),
                     "plateaued": bool(rise < PLATEAU_TOL) if np.isfinite(rise) else False})
    return pd.DataFrame(rows).set_index("agent")


def results_text(summary: pd.DataFrame, comp: pd.DataFrame, budget: pd.DataFrame, episodes: int) -> str:
    """The notebook's reading of its results, every number from the computed tables."""
    lines = []
    for agent, row in summary.iterrows():
        said = verdict(PAPER[agent], float(row.success), ci95=[row.ci_lo, row.ci_hi], unit="fraction",
                       half_width=float(row.half_width))
        lines.append(f"- **{LABELS[agent]}**: {row.success:.2f} [{row.ci_lo:.2f}, {row.ci_hi:.2f}] over "
                     f"{row.n_seeds} seeds (per seed {row.per_seed}, {episodes} test layouts each); the paper's "
                     f"{PAPER[agent]:.2f} is {READING[said]}.")
    for algo, row in comp.iterrows():
        if row.no_interval:
            lines.append(f"- **{algo}: PeGLearn minus expert** {row.ours_diff:+.2f}: every seed of both arms alike, so "
                         f"no interval and no verdict (the paper's {row.paper_diff:+.2f} cannot be tested here).")
            continue
        lines.append(f"- **{algo}: PeGLearn minus expert** {row.ours_diff:+.2f} [{row.ci_lo:+.2f}, {row.ci_hi:+.2f}] "
                     f"(Welch 95% interval over seeds) vs the paper's {row.paper_diff:+.2f}: the paper's difference is "
                     f"{READING[row.verdict]}.")
    for agent, row in budget.iterrows():
        state = ("has plateaued" if row.plateaued else "is still rising")
        lines.append(f"- **Budget, {LABELS[agent]}**: mean success {row.success_at_half:.2f} at half of the "
                     f"{row.steps:,} steps, {row.success_at_end:.2f} at the end; the last 30% of training changed it "
                     f"by {row.rise_last_30pct:+.2f}, so the curve {state} (rule: change < {PLATEAU_TOL}).")
    return "\n".join(lines)


def improvement_over_demos(summary: pd.DataFrame, demo_success: float) -> pd.DataFrame:
    """PeGLearn agents' success minus the demonstrations' (by construction 0.50), with the interval over
    seeds shifted alike, beside the paper's +0.29 (PPO) and +0.40 (D4PG)."""
    rows = []
    for algo, key in (("PPO", "ppo"), ("TD3", "offpolicy")):
        row = summary.loc[f"{algo}_peglearn"]
        rows.append({"key": key, "algo": algo, "paper": round(PAPER[f"{algo}_peglearn"] - PAPER_DEMO_SUCCESS, 3),
                     "ours": round(float(row.success) - demo_success, 3),
                     "ci_lo": round(float(row.ci_lo) - demo_success, 3),
                     "ci_hi": round(float(row.ci_hi) - demo_success, 3)})
    return pd.DataFrame(rows).set_index("key")


#: The half-width a PeGLearn-minus-expert interval must reach to decide its claim: the verdict rule's own
#: bound for an informative interval of a difference of rates (`peg_utils.repro.summary`), so that "decided"
#: and the row's verdict are one rule.
DECISIVE_HALF_WIDTH = RATE_HALF_WIDTH


def outcomes(runs_table: pd.DataFrame) -> pd.DataFrame:
    """Per agent: the test episodes' outcomes summed over seeds (goal, collision, time-out) and per seed."""
    counts = runs_table.groupby("agent", sort=False)[["goal", "collision", "time_out"]].sum()
    per_seed = runs_table.groupby("agent", sort=False).apply(
        lambda g: " ".join(f"{a}/{b}/{c}" for a, b, c in zip(g.goal, g.collision, g.time_out)), include_groups=False)
    return counts.assign(per_seed_goal_collision_timeout=per_seed)


def loitering(episodes: pd.DataFrame) -> pd.DataFrame:
    """Does the PeGLearn reward pay waiting? Per PeGLearn agent and outcome: the episodes, their mean
    discounted learned return and mean per-step reward, and the final distance to the goal (m).

    If time-out episodes earn at least what goal episodes earn under the same reward, the reward pays
    the policy to loiter (the reward's fault); if they earn less, a better-paying path exists that the
    agent did not find (the optimiser's fault)."""
    paid = episodes.dropna(subset=["return"])
    return (paid.groupby(["agent", "outcome"]).agg(episodes=("return", "size"), mean_return=("return", "mean"),
                                                   mean_step_reward=("mean_step", "mean"),
                                                   final_distance=("final_distance", "mean"))
            .round(3))


def loitering_text(table: pd.DataFrame, gamma: float) -> str:
    """One generated sentence per PeGLearn agent: which of the two readings of `loitering` the data support."""
    lines = []
    for agent in table.index.get_level_values(0).unique():
        rows = table.loc[agent]
        if "time-out" not in rows.index:
            lines.append(f"- **{LABELS[agent]}**: no test episode timed out.")
            continue
        wait = rows.loc["time-out"]
        if "goal" not in rows.index:
            lines.append(f"- **{LABELS[agent]}**: {int(wait.episodes)} time-outs, no goal reached, so there is no goal "
                         f"path to compare; the time-outs earned {wait.mean_return:.1f} (mean per step "
                         f"{wait.mean_step_reward:.3f}, ending {wait.final_distance:.2f} m from the goal).")
            continue
        goal = rows.loc["goal"]
        pays = wait.mean_return >= goal.mean_return
        lines.append(f"- **{LABELS[agent]}**: {int(wait.episodes)} time-outs earned {wait.mean_return:.1f} on average "
                     f"(discounted at gamma = {gamma}; {wait.mean_step_reward:.3f} per step, ending "
                     f"{wait.final_distance:.2f} m from the goal) against {goal.mean_return:.1f} for its "
                     f"{int(goal.episodes)} goal episodes: "
                     + ("waiting pays at least as much as the goal, so the reward itself invites loitering."
                        if pays else "reaching the goal pays more, so the reward does not favour waiting; "
                        "the agent failed to find the better path (exploration or optimisation)."))
    return "\n".join(lines)


def seeds_to_decide(a, b, seconds_per_pair: float, workers: int = 2) -> dict:
    """Seeds per arm that would bring the Welch interval of mean(a) - mean(b) to `DECISIVE_HALF_WIDTH` if the
    seeds spread as they do here (`stats.seeds_for_half_width`; None when neither arm varies), and what the
    seeds beyond today's cost at ``seconds_per_pair`` (one run of each arm): CPU-hours, hours on ``workers``
    cores."""
    from peg_utils.stats import seeds_for_half_width

    n = seeds_for_half_width(a, b, DECISIVE_HALF_WIDTH)
    more = None if n is None else max(int(n) - len(a), 0)
    hours = None if n is None else more * seconds_per_pair / 3600
    return {"seeds_now": len(a), "seeds_needed": None if n is None else int(n), "more_seeds": more,
            "cpu_hours": None if n is None else round(hours, 1),
            "hours_on_cores": None if n is None else round(hours / workers, 1),
            "arms_constant": n is None, "level": float(np.mean(a))}


def decisive_seeds(summary: pd.DataFrame, runs_table: pd.DataFrame, workers: int = 2) -> pd.DataFrame:
    """`seeds_to_decide` per algorithm, each run costing the mean training seconds of its arm here."""
    rows = []
    for algo in ("PPO", "TD3"):
        seconds = runs_table[runs_table.algo == algo].groupby("reward").train_s.mean().sum()  # one run of each arm
        rows.append({"algo": algo, **seeds_to_decide(summary.loc[f"{algo}_peglearn", "per_seed"],
                                                     summary.loc[f"{algo}_expert", "per_seed"], seconds, workers)})
    return pd.DataFrame(rows).set_index("algo")


def improvement_probability(summary: pd.DataFrame, seed: int = 0, algos=("PPO", "TD3")) -> pd.DataFrame:
    """Per algorithm of ``algos``, beside the t-interval verdicts, what few-run deep-RL comparisons report: the
    probability that a PeGLearn run beats an expert run, and each arm's interquartile mean over seeds,
    each with a 95% stratified-bootstrap interval (seeds resampled within each arm)."""
    from peg_utils.stats import interquartile_mean, probability_of_improvement, stratified_bootstrap

    rows = []
    for algo in algos:
        a, b = summary.loc[f"{algo}_peglearn", "per_seed"], summary.loc[f"{algo}_expert", "per_seed"]
        p, p_ci = stratified_bootstrap(probability_of_improvement, [a, b], seed=seed)
        iqm_a, a_ci = stratified_bootstrap(interquartile_mean, [a], seed=seed)
        iqm_b, b_ci = stratified_bootstrap(interquartile_mean, [b], seed=seed)
        rows.append({"algo": algo, "P(PeGLearn > expert)": round(p, 3), "P_ci": [round(v, 3) for v in p_ci],
                     "IQM PeGLearn": round(iqm_a, 3), "IQM_PeGLearn_ci": [round(v, 3) for v in a_ci],
                     "IQM expert": round(iqm_b, 3), "IQM_expert_ci": [round(v, 3) for v in b_ci]})
    return pd.DataFrame(rows).set_index("algo")


def metrics_rows(summary: pd.DataFrame, comp: pd.DataFrame, improvement: pd.DataFrame, runs_table: pd.DataFrame,
                 cfg, demo_success, collisions_rated_safe: int, n_collisions: int,
                 env_bench: dict, fitted, fit_busy: float) -> list[dict]:
    """Notebook 03's rows of metrics.json, the paper's numbers from `peg_utils.paper`.
    ``env_bench``: `bench.measure_best`'s result (the fastest repeat, every repeat, the cores busy elsewhere).
    ``fitted``: the reward inference (`agents.fit_reward`'s LfD-STL result) timed in the notebook itself, with no
    runs beside it (the runs' own times share the cores with another run and are only quoted); ``fit_busy``: the
    cores other processes kept busy just before it (`bench.cores_busy_elsewhere`)."""
    def success_row(key, agent, steps):
        s = summary.loc[agent]
        return {"key": key, "label": f"{LABELS[agent]} ({steps:,} steps): success, mean over {int(s.n_seeds)} seeds "
                                     "(95% t-interval over seeds)",
                "paper": PAPER[agent], "reproduced": round(float(s.success), 3), "unit": "fraction", "n": cfg.episodes,
                "ci95": [round(float(s.ci_lo), 3), round(float(s.ci_hi), 3)],
                "half_width": round(float(s.half_width), 3), "n_seeds": int(s.n_seeds),
                "ci_over": "seeds", "n_test_layouts": cfg.episodes, "per_seed": s.per_seed}

    speed = runs_table.groupby("algo").steps_per_s.mean()
    rows = [{"key": "mir_demo_success", "label": "demonstrations: success rate (by construction)",
             "paper": PAPER_DEMO_SUCCESS, "reproduced": demo_success.rate, "unit": "fraction", "n": demo_success.n,
             "kind": "setup"},
            success_row("mir_ppo_success_expert", "PPO_expert", cfg.ppo_steps),
            success_row("mir_ppo_success_peglearn", "PPO_peglearn", cfg.ppo_steps),
            success_row("mir_offpolicy_success_expert", "TD3_expert", cfg.td3_steps),
            success_row("mir_offpolicy_success_peglearn", "TD3_peglearn", cfg.td3_steps)]
    for algo, key in (("PPO", "ppo"), ("TD3", "offpolicy")):
        row = comp.loc[algo]
        rows.append({"key": f"mir_{key}_difference_peglearn_expert",
                     "label": f"{algo}: PeGLearn minus expert success (paper {PAPER[algo + '_peglearn']:.2f} - "
                              f"{PAPER[algo + '_expert']:.2f}; Welch 95% interval over seeds)",
                     "paper": row.paper_diff, "reproduced": row.ours_diff, "unit": "fraction",
                     **({"note": "every seed of both arms alike: no interval"} if row.no_interval else
                        {"ci95": [row.ci_lo, row.ci_hi]}),
                     "n_seeds": int(summary.loc[f"{algo}_peglearn", "n_seeds"]), "ci_over": "seeds"})
    for row in improvement.itertuples():
        rows.append({"key": f"mir_improvement_over_demos_{row.Index}",
                     "label": f"{row.algo} PeGLearn success minus the demonstrations' {PAPER_DEMO_SUCCESS:.2f} "
                              "(95% t-interval over seeds)",
                     "paper": row.paper, "reproduced": row.ours, "unit": "fraction", "ci95": [row.ci_lo, row.ci_hi],
                     "n_seeds": int(summary.loc[f"{row.algo}_peglearn", "n_seeds"]), "ci_over": "seeds"})
    during_runs = runs_table.reward_inference_s.dropna()
    rows += [{"key": "mir_collisions_rated_safe",
              "label": f"collision demonstrations with phi_s >= 0 (of {n_collisions}; phi_s is defined on the env's "
                       "collision test, so 0 by construction)",
              "paper": 0, "reproduced": collisions_rated_safe, "unit": "demos", "kind": "setup"},
             {"key": "mir_env_steps_per_s",
              "label": f"MirNavEnv env steps/s, one core, random actions (fastest of {len(env_bench['repeats'])} "
                       f"repeats of {env_bench['steps']:,} steps; other processes: "
                       f"{env_bench['cores_busy_elsewhere']:.2f} cores busy just before)", "paper": None,
              "reproduced": round(env_bench["steps_per_s"]), "unit": "steps/s",
              "repeats_steps_per_s": [round(rep["steps_per_s"]) for rep in env_bench["repeats"]],
              "cores_busy_elsewhere": env_bench["cores_busy_elsewhere"]},
             {"key": "mir_ppo_train_steps_per_s", "label": "PPO training env steps/s per run, both cores busy "
              "(learning-curve evaluations left out; mean over runs)", "paper": None,
              "reproduced": round(float(speed["PPO"])), "unit": "steps/s"},
             {"key": "mir_offpolicy_train_steps_per_s", "label": "TD3 training env steps/s per run, both cores busy "
              "(learning-curve evaluations left out; mean over runs)", "paper": None,
              "reproduced": round(float(speed["TD3"])), "unit": "steps/s"},
             {"key": "mir_reward_inference_s",
              "label": f"PeGLearn reward inference (scores + MLP), CPU, seed 0, timed in the notebook (other "
                       f"processes: {fit_busy:.2f} cores busy just before; inside the {len(during_runs)} runs, sharing "
                       f"the 2 cores: "
                       f"{during_runs.min():.1f}-{during_runs.max():.1f} s; paper: < {REWARD_SECONDS:g} s)",
              "paper": REWARD_SECONDS, "reproduced": round(float(fitted.seconds), 1), "unit": "s",
              "mlp_s": round(float(fitted.reward.train_seconds), 1), "mlp_epochs": int(fitted.reward.epochs),
              "bound": "upper", "during_runs_s": [round(float(v), 1) for v in during_runs],
              "cores_busy_elsewhere": fit_busy}]
    return rows


def decided_text(algo: str, cost, said: str, ci95, where: str) -> str:
    """One generated line: is ``algo``'s PeGLearn-minus-expert interval ``ci95`` (its row verdict ``said``)
    decided, and if not, the seeds and hours (`seeds_to_decide`'s ``cost``, runs ``where``) that would decide it."""
    if cost["arms_constant"]:
        return (f"- **{algo}**: every seed of both arms succeeded in the same fraction {cost['level']:.2f} of the "
                f"test layouts, so there is no interval and more seeds would say nothing new: the agents must train "
                f"further (see the budget rule) before the claim can be tested.")
    lo, hi = ci95
    if said in GOOD | BAD:
        return (f"- **{algo}**: the interval [{lo:+.2f}, {hi:+.2f}] with {int(cost['seeds_now'])} seeds per arm "
                f"decides the claim ({said}).")
    return (f"- **{algo}**: the interval [{lo:+.2f}, {hi:+.2f}] (half-width {(hi - lo) / 2:.2f}) with "
            f"{int(cost['seeds_now'])} seeds per arm is too wide to tell. {cost_text(cost, where)}")


def cost_text(cost, where: str) -> str:
    """What `seeds_to_decide`'s ``cost`` says an undecided interval needs, for runs ``where``."""
    return (f"At the spread seen here about {int(cost['seeds_needed'])} seeds per arm ({int(cost['more_seeds'])} "
            f"more) would bring it to +-{DECISIVE_HALF_WIDTH}, the verdict rule's bound: about "
            f"{cost['cpu_hours']:g} CPU-hours {where} ({cost['hours_on_cores']:g} h on 2 cores).")


def decisive_text(decisive: pd.DataFrame, comp: pd.DataFrame) -> str:
    """Per algorithm, generated: whether its PeGLearn-minus-expert row is decided (`decided_text`)."""
    lines = []
    for algo, cost in decisive.iterrows():
        c = comp.loc[algo]
        lines.append(decided_text(algo, cost, c.verdict, [c.ci_lo, c.ci_hi], "at this budget"))
    return "\n".join(lines)


def reward_map_controls(demos, Z: pd.DataFrame, graph, layout: dict, cfg, seed: int = 0) -> pd.DataFrame:
    """Does the PeGLearn reward rise towards the goal because of what the demonstrations show? The rank
    correlation of its reward map with the expert's potential -50 p (`experiment.reward_maps`), beside
    two controls fitted the same way: the demonstrations' scores shuffled among them (each demonstration
    gets another's r), and the DAG replaced by a random chain of the specs (random eq. 2 weights). A
    control that correlated as well would show the map's shape comes from the fitting, not the scores."""
    from scipy.stats import spearmanr

    from peg_utils.peglearn import PerformanceGraph
    from peg_utils.rl.sb3 import demo_reward_range

    from . import experiment as me

    rng = np.random.default_rng(seed)
    shuffled = pd.DataFrame(Z.to_numpy()[rng.permutation(len(Z))], index=Z.index, columns=Z.columns)
    order = list(rng.permutation(graph.specs))
    chain = PerformanceGraph.from_edges(graph.specs, [(u, v, 1.0) for u, v in zip(order, order[1:])])
    rows = []
    for name, scores, dag in (("PeGLearn", Z, graph), ("control: shuffled demonstration scores", shuffled, graph),
                              (f"control: random DAG ({' > '.join(order)})", Z, chain)):
        fit = me.peglearn_reward(demos, scores, dag, seed=seed, hidden=cfg.reward_hidden, max_epochs=cfg.max_epochs)
        lo, hi = demo_reward_range(fit.reward, [d["states"] for d in demos])
        maps = me.reward_maps(lambda X, f=fit.reward, a=lo, b=hi: np.clip(f(X), a, b), layout)
        free = maps["free"]
        rows.append({"reward": name, "spearman_vs_potential": float(spearmanr(maps["learned"][free],
                                                                             maps["expert"][free]).statistic)})
    return pd.DataFrame(rows).set_index("reward").round(3)


def reward_map_row(controls: pd.DataFrame) -> dict:
    """The metrics row of `reward_map_controls`: PeGLearn's map correlation minus the best control's,
    which must be above 0 (a lower bound) for "the reward rises towards the goal" to rest on the data."""
    ours = float(controls.iloc[0].spearman_vs_potential)
    best = float(controls.iloc[1:].spearman_vs_potential.max())
    return {"key": "mir_reward_map_beats_controls",
            "label": "reward map: Spearman rho of the PeGLearn reward vs the expert's potential, minus the best "
                     f"control's (ours {ours:.3f}; shuffled scores and random DAG: "
                     f"{', '.join(f'{v:.3f}' for v in controls.iloc[1:].spearman_vs_potential)})",
            "paper": 0.0, "reproduced": round(ours - best, 3), "unit": "rank correlation", "bound": "lower",
            "spearman": ours, "controls": controls.iloc[1:].spearman_vs_potential.to_dict()}

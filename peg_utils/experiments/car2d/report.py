"""Notebook 02's figures, tables and generated text: reward maps with the scene drawn on them, the
policies' paths over the reward they were trained on, the reward along the good demonstrations (the
diagnosis of a failed policy) and the closing "paper vs ours" table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils.plotting import METHOD_COLORS, reward_heatmap
from peg_utils.rl.runs import LEARNED_RATE, group_runs

from . import env as car2d
from . import experiment as ce
from .policies import paid_reward

#: One colour per DAG in every figure of the notebook.
COLORS = {"peglearn": METHOD_COLORS["PeGLearn"], "manual": METHOD_COLORS["user DAG"]}
LABELS = {"peglearn": "PeGLearn DAG", "manual": "user DAG"}
EVENT_COLORS = {"goal": "tab:green", "collision": "tab:red", "left_workspace": "tab:purple", "horizon": "k"}
SPEC_LEGEND = ("phi1: reach the goal (d_goal < 1); phi2: avoid the parked car (d_obs >= 3); "
               "phi3: stay in the workspace; phi4: reach the goal within T_FAST")


def shared_maps(models: dict, reward_ranges: dict) -> tuple[dict, tuple, tuple[float, float]]:
    """Each model's reward map, clipped to its demonstrated range (what the agent is paid), the extent,
    and one colour range (vmin, vmax) for all of them."""
    maps = {}
    for key, model in models.items():
        values, extent = ce.reward_map(model)
        maps[key] = np.clip(values, *reward_ranges[key])
    lo = min(float(v.min()) for v in maps.values())
    hi = max(float(v.max()) for v in maps.values())
    return maps, extent, (lo, hi)


def goal_minus_obstacle(values: np.ndarray, extent) -> float:
    """How the map follows the entities: mean reward where the goal is reached (d_goal < GOAL_TOL) minus the
    mean over the parked car's hindrance region (0 < d_obs < D_SAFE), as a share of the map's range."""
    ny, nx = values.shape
    X, Y = np.meshgrid(np.linspace(extent[0], extent[1], nx), np.linspace(extent[2], extent[3], ny))
    xy = np.stack([X, Y], axis=-1)
    goal = car2d.goal_distance(xy) < car2d.GOAL_TOL
    d_obs = car2d.obstacle_distance(xy)
    near = (d_obs > 0) & (d_obs < car2d.D_SAFE)
    span = float(values.max() - values.min()) or 1.0
    return float(values[goal].mean() - values[near].mean()) / span


def draw_map(ax, values, extent, vlim, title, colorbar=True):
    """One reward map with the lane border, the parked car, its d_obs = 3 hindrance region and the goal."""
    reward_heatmap(values, extent, ax=ax, title=title, vmin=vlim[0], vmax=vlim[1], colorbar=colorbar,
                   colorbar_label="learned reward R(s) (clipped)")
    car2d.draw_layout(ax, lane=False)
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    return ax


def draw_paths(ax, paths, lw=0.8):
    """Policy paths coloured by how they ended (goal / collision / left the workspace / time limit)."""
    for path in paths:
        ax.plot(path["x"], path["y"], color=EVENT_COLORS[path.attrs["event"]], lw=lw, alpha=0.8)
        ax.plot(path["x"].iloc[-1], path["y"].iloc[-1], "o", ms=3, color=EVENT_COLORS[path.attrs["event"]])
    return ax


def draw_reward_along_paths(ax, runs, dag: str, title: str):
    """The clipped learned reward R(s_t) each kept path of ``dag``'s runs was paid, against time, coloured
    by how the path ended; the dashed line is the best demonstrated reward hi, the goal's value per step."""
    for run in (r for r in runs if r.dag == dag):
        for path in run.paths:
            r = run.paid(path)
            ax.plot(np.arange(len(r)) * car2d.DT, r, color=EVENT_COLORS[path.attrs["event"]], lw=0.7, alpha=0.7)
        ax.axhline(run.reward_range[1], color="k", ls="--", lw=0.8)
    ax.set_xlabel("time in the episode (s)")
    ax.set_ylabel("R(s_t), clipped")
    ax.set_title(title, fontsize=10)
    return ax


def event_legend(ax, **kwargs):
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, lw=1.5, label="ended: " + e.replace("_", " ")) for e, c in EVENT_COLORS.items()]
    return ax.legend(handles=handles, **kwargs)


def reward_along_demos(model, demos, reward_range) -> pd.DataFrame:
    """For each good demonstration: the clipped learned reward at its final (goal) state, its peak along
    the drive, where the peak is (time, distance to the goal) - a peak short of the goal is a place
    where stopping pays as much as arriving."""
    rows = []
    for d in demos:
        if d.attrs["label"] != "good":
            continue
        r = paid_reward(model, reward_range, d)
        k = int(np.argmax(r))
        rows.append({"demo": d.attrs["name"], "R_at_goal": round(float(r[-1]), 3), "R_peak": round(float(r[k]), 3),
                     "peak_t_s": round(float(d["t"].iloc[k]), 1), "peak_d_goal": round(float(d["d_goal"].iloc[k]), 2),
                     "duration_s": round(float(d["t"].iloc[-1]), 1)})
    return pd.DataFrame(rows).set_index("demo")


def final_states(runs) -> pd.DataFrame:
    """Per DAG, over every seed's kept paths: how they ended, the mean clipped reward at their final states,
    and the value of staying there for ever vs the value of the goal, hi / (1 - gamma) at the runs' gamma."""
    rows = []
    for dag, mine in group_runs(runs, lambda r: r.dag).items():
        events = pd.Series([p.attrs["event"] for r in mine for p in r.paths]).value_counts()
        final = np.mean([r.paid(p.iloc[[-1]])[0] for r in mine for p in r.paths])
        hi = np.mean([r.reward_range[1] for r in mine])
        gamma = mine[0].gamma
        rows.append({"dag": dag, **{f"ended_{e}": int(events.get(e, 0)) for e in EVENT_COLORS},
                     "R_final_mean": round(float(final), 3),
                     "value_staying_there": round(float(final) / (1 - gamma), 1),
                     "value_of_the_goal": round(float(hi) / (1 - gamma), 1)})
    return pd.DataFrame(rows).set_index("dag")


def sensitivity_text(table: pd.DataFrame) -> str:
    """The sensitivity grid's findings, from its rows (notebook 02, section 3b)."""
    main = table[table.main].iloc[0]
    top = table[table.phi1_on_top]
    user = table[table.same_order_as_user_dag]
    full = table[(table.matched == 5) & (table.extra == 0)]
    settings = lambda t: sorted({f"demos={r.demos}, delta={r.delta:g}, T_FAST={r.t_fast:g}, {r.scale} scale"  # noqa: E731
                                 for r in t.itertuples()})
    lines = [f"- **Main setting** (all demos, delta = {main.delta:g}, T_FAST = {main.t_fast:g} s, common scale, "
             f"eps = {main.eps:g}): {main.matched} of the paper's 5 edges, {main.reversed} reversed, "
             f"{main.extra} extra; "
             f"orders the specs as the user DAG: {'yes' if main.same_order_as_user_dag else 'no'}.",
             f"- **phi1 on top** (the paper's figure) in {len(top)} of {len(table)} cells"
             + (": " + "; ".join(settings(top)) + "." if len(top) else ".")]
    lines.append(f"- **The paper's DAG exactly** (5 matched, no extra edge) in {len(full)} cells"
                 + (": " + "; ".join(settings(full)) + "." if len(full) else "."))
    at_main = user[(user.demos == "all") & (user.delta == main.delta) & (user.t_fast == main.t_fast)
                   & (user.scale == main.scale)]
    lines.append(f"- **The user DAG's order** in {len(user)} cells; at the main setting for eps in "
                 f"{sorted(at_main.eps.tolist())}.")
    return "\n".join(lines)


#: Our target for a usable reward (beyond the paper, which trains no policy here): mean success >= 0.8.
POLICY_TARGET = 0.8


def policy_text(summary: pd.DataFrame, target: float = POLICY_TARGET) -> str:
    """One line per DAG: mean success over seeds with its interval, and whether it meets ``target``."""
    lines = []
    for dag, row in summary.iterrows():
        verdict = "meets" if row.ci_lo >= target else "is below" if row.ci_hi < target else "is inconclusive for"
        lines.append(f"- **{LABELS[dag]}**: {row.seeds_learned} of {row.n_seeds} seeds learned the task (success >= "
                     f"{LEARNED_RATE} on the test episodes); mean success {row.success:.2f}, 95% interval over the "
                     f"seeds [{row.ci_lo:.2f}, {row.ci_hi:.2f}] (per seed {row.per_seed}): {verdict} our target of "
                     f"{target:.2f}.")
    return "\n".join(lines)


def closing_table(cmp: dict, matches_user: bool, seconds: dict, summary: pd.DataFrame,
                  rank_corr: float) -> pd.DataFrame:
    """Paper vs ours for every quantity of notebook 02, from the computed values."""
    rows = [(f"learned DAG: paper's edges matched (of {len(ce.PAPER_EDGES)})", str(len(ce.PAPER_EDGES)),
             str(cmp["matched"])),
            ("learned DAG: edges reversed / extra", "0 / 0", f"{cmp['reversed']} / {cmp['extra']}"),
            ("learned DAG orders the specs as the user DAG", "no (phi1 on top)", "yes" if matches_user else "no"),
            ("reward inference, PeGLearn DAG (s, max over seeds)", f"< {ce.PAPER_REWARD_SECONDS:g}",
             f"{seconds['peglearn']:.1f}"),
            ("reward inference, user DAG (s, max over seeds)", f"< {ce.PAPER_REWARD_SECONDS:g}",
             f"{seconds['manual']:.1f}"),
            ("reward maps: rank correlation PeGLearn vs user", "not given", f"{rank_corr:.2f}")]
    for dag, row in summary.iterrows():
        rows.append((f"PPO success on the {LABELS[dag]} reward (beyond the paper)", "not trained",
                     f"{row.seeds_learned} of {row.n_seeds} seeds learned it; mean {row.success:.2f} "
                     f"[{row.ci_lo:.2f}, {row.ci_hi:.2f}]"))
    return pd.DataFrame(rows, columns=["quantity", "paper", "ours"]).set_index("quantity")


def diagnosis_text(summary: pd.DataFrame, finals: pd.DataFrame, profiles: dict,
                   target: float = POLICY_TARGET) -> str:
    """Per DAG, from the measured paths and rewards: how the episodes end, what staying there is worth
    against the goal, and whether the reward peaks before the goal along the good demonstrations."""
    lines = []
    for dag, row in summary.iterrows():
        f, prof = finals.loc[dag], profiles[dag]
        ended = {e: int(f[f"ended_{e}"]) for e in EVENT_COLORS if f[f"ended_{e}"]}
        total = sum(ended.values())
        how = ", ".join(f"{n} of {total} {e.replace('_', ' ')}" for e, n in sorted(ended.items(), key=lambda x: -x[1]))
        before = prof[prof.R_peak > prof.R_at_goal + 1e-3]
        peak = (f"along {len(before)} of the {len(prof)} good demonstrations the reward peaks before the goal "
                f"(at d_goal {before.peak_d_goal.min():.1f}-{before.peak_d_goal.max():.1f}; peak "
                f"{before.R_peak.mean():.2f} vs {before.R_at_goal.mean():.2f} at the goal, means)" if len(before)
                else "along every good demonstration the reward is highest at the goal "
                f"({prof.R_at_goal.mean():.2f} mean)")
        status = "reaches" if row.success >= target else "falls short of"
        reading = ("the goal is worth more than where the paths end, so the reward does not pay for stopping short: "
                   "where the policy fails, PPO did not find the goal (exploration or optimisation); the reward did "
                   "not lead it away" if f.value_staying_there < f.value_of_the_goal else
                   "staying where the paths end pays at least as much as the goal: the reward itself leads the agent "
                   "away from it")
        lines.append(f"- **{LABELS[dag]}** ({status} the {target:.1f} target, mean {row.success:.2f}): the kept paths "
                     f"ended {how}. At their final states the clipped reward averages {f.R_final_mean:.2f}: staying "
                     f"there for ever is worth {f.value_staying_there:.0f}, the goal {f.value_of_the_goal:.0f}; "
                     f"{reading}. {peak[0].upper() + peak[1:]}.")
    return "\n".join(lines)


def entity_controls(demos, Z: pd.DataFrame, graph, cfg, seed: int = 0) -> pd.DataFrame:
    """Does "the reward follows the entities" (`goal_minus_obstacle` > 0) need the demonstrations'
    scores at all? The PeGLearn reward's contrast beside two controls fitted the same way: the scores
    shuffled among the demonstrations, and the DAG replaced by a random chain of the specs. Given the
    reward rule's time ramp (later states of a demonstration get more of its score), almost any reward
    could pass "> 0"; the claim rests on the data only if PeGLearn's contrast beats both controls."""
    from peg_utils.peglearn import PerformanceGraph
    from peg_utils.rl.sb3 import demo_reward_range

    rng = np.random.default_rng(seed)
    shuffled = pd.DataFrame(Z.to_numpy()[rng.permutation(len(Z))], index=Z.index, columns=Z.columns)
    order = list(rng.permutation(graph.specs))
    chain = PerformanceGraph.from_edges(graph.specs, [(u, v, 1.0) for u, v in zip(order, order[1:])])
    rows = []
    for name, scores, dag in (("PeGLearn", Z, graph), ("control: shuffled demonstration scores", shuffled, graph),
                              (f"control: random DAG ({' > '.join(order)})", Z, chain)):
        fit = ce.infer_dag_rewards(demos, scores, dag, seed=seed, hidden=cfg.reward_hidden, max_epochs=cfg.max_epochs)
        values, extent = ce.reward_map(fit.reward)
        values = np.clip(values, *demo_reward_range(fit.reward, ce.demo_state_arrays(demos)))
        rows.append({"reward": name, "goal_minus_obstacle": goal_minus_obstacle(values, extent)})
    return pd.DataFrame(rows).set_index("reward").round(4)


def metrics_rows(cmp: dict, matches_user: bool, contrast: dict, controls: pd.DataFrame, rank_corr: float,
                 seconds: dict, summary: pd.DataFrame, cfg) -> list[dict]:
    """Notebook 02's rows of metrics.json, the paper's numbers from `peg_utils.paper`."""
    n_paper = len(ce.PAPER_EDGES)
    ours, best = float(controls.iloc[0].goal_minus_obstacle), float(controls.iloc[1:].goal_minus_obstacle.max())
    rows = [
        {"key": "car2d_dag_edges_matched", "label": f"2D car: edges of the paper's DAG learned with the same direction "
         f"(of {n_paper})", "paper": n_paper, "reproduced": cmp["matched"], "unit": "edges"},
        {"key": "car2d_dag_edges_reversed", "label": "2D car: edges of the paper's DAG learned reversed",
         "paper": 0, "reproduced": cmp["reversed"], "unit": "edges"},
        {"key": "car2d_dag_edges_extra",
         "label": "2D car: learned edges between specs the paper's DAG leaves unordered",
         "paper": 0, "reproduced": cmp["extra"], "unit": "edges"},
        {"key": "car2d_dag_matches_user_dag", "label": "2D car: the learned DAG orders the specs as the user DAG "
         "(1 = yes; context: the paper's DAG does not, and the user DAG's place for phi4 is our guess)", "paper": None,
         "reproduced": int(matches_user), "unit": "0/1"},
    ] + [
        {"key": f"car2d_reward_goal_minus_obstacle_{k}",
         "label": f"2D car, {LABELS[k]} reward (seed 0): mean at the goal minus mean in the parked car's d_obs < 3 "
                  "region, share of the map's range (paper: rewards follow the entities, read as > 0; almost any "
                  "reward passes this, see car2d_reward_beats_controls)",
         "paper": 0.0, "reproduced": round(v, 4), "unit": "fraction", "bound": "lower"} for k, v in contrast.items()
    ] + [
        {"key": "car2d_reward_beats_controls",
         "label": "2D car: the PeGLearn reward's goal-minus-obstacle contrast minus the best control's (shuffled "
                  "demonstration scores, random DAG: "
                  f"{', '.join(f'{v:.3f}' for v in controls.iloc[1:].goal_minus_obstacle)};"
                  f" ours {ours:.3f}); > 0 when the scores, not the fitting, make the reward follow the entities",
         "paper": 0.0, "reproduced": round(ours - best, 4), "unit": "fraction", "bound": "lower",
         "controls": controls.iloc[1:].goal_minus_obstacle.to_dict()},
        {"key": "car2d_reward_rank_corr", "label": "2D car: Spearman rank correlation of the PeGLearn and user-DAG "
         "reward maps (seed 0)", "paper": None, "reproduced": round(rank_corr, 4), "unit": "rho"},
    ] + [
        {"key": f"car2d_reward_inference_s_{key}", "label": f"2D car: reward inference wall time, {LABELS[key]}, max "
         f"over {cfg.seeds} seeds (paper: < {ce.PAPER_REWARD_SECONDS:g} s)", "paper": ce.PAPER_REWARD_SECONDS,
         "reproduced": round(seconds[key], 2), "unit": "s", "bound": "upper"} for key in ("peglearn", "manual")
    ]
    for key in ("peglearn", "manual"):
        s = summary.loc[key]
        rows.append({"key": f"car2d_policy_success_{key}",
                     "label": f"2D car: PPO success on the {LABELS[key]} reward, mean over seeds (beyond the paper; "
                              "95% t-interval over seeds)",
                     "paper": None, "reproduced": round(float(s.success), 4), "unit": "fraction", "n": cfg.episodes,
                     "ci95": [round(float(s.ci_lo), 4), round(float(s.ci_hi), 4)],
                     "half_width": round(float(s.half_width), 4), "n_seeds": int(s.n_seeds),
                     "seeds_learned": int(s.seeds_learned), "ci_over": "seeds", "per_seed": s.per_seed})
    return rows


#: The 3-seed full run of notebook 02 made on another CPU (its runs.csv with ``cpu``, ``commit``, ``timesteps``).
ARCHIVE_OTHER_CPU = "archive_3_seeds_xeon_runs.csv"


def across_machines(archive: pd.DataFrame, runs: pd.DataFrame, timesteps: int) -> pd.DataFrame:
    """Per (DAG, seed) run both in ``archive`` (an earlier run's runs.csv, with its ``cpu``, ``commit`` and
    ``timesteps``) and in ``runs`` (this run's, trained ``timesteps`` steps): success and the fitted reward's
    demonstrated range, then and now. Empty when the two budgets differ (nothing to compare)."""
    keys = ["dag", "seed"]
    if (archive.timesteps != timesteps).any():
        return pd.DataFrame()
    both = archive.merge(runs, on=keys, suffixes=("_then", "_now"))
    cols = [f"{c}_{when}" for c in ("success", "reward_lo", "reward_hi") for when in ("then", "now")]
    return both[keys + cols].assign(range_moved=(both.reward_lo_now - both.reward_lo_then).abs()
                                    .combine((both.reward_hi_now - both.reward_hi_then).abs(), max).round(3))


def across_machines_text(table: pd.DataFrame, then: dict, now: dict) -> str:
    """The generated reading of `across_machines`: ``then`` and ``now`` name each run's ``cpu`` and
    ``commit``. Each seed's outcome then and now, how far its reward's range moved, and whether the
    share of seeds that learn moved (Fisher's exact test)."""
    from peg_utils.stats import fisher_exact_p

    if table.empty:
        return "**Across machines.** The archived runs trained another budget's steps: nothing to compare here."
    per = "; ".join(f"{LABELS[dag]} " + ", ".join(f"{r.success_then:.2f} -> {r.success_now:.2f}"
                                                   for r in rows.itertuples())
                    for dag, rows in table.groupby("dag", sort=False))
    learned = {w: int((table[f"success_{w}"] >= LEARNED_RATE).sum()) for w in ("then", "now")}
    flipped = int(((table.success_then >= LEARNED_RATE) != (table.success_now >= LEARNED_RATE)).sum())
    n, moved = len(table), float(table.range_moved.max())
    p = fisher_exact_p(learned["then"], n, learned["now"], n)
    text = (f"**Across machines.** Seeds {', '.join(map(str, sorted(table.seed.unique())))} were first run at commit "
            f"{then['commit']} on {then['cpu']!r} (`results/02_car2d/{ARCHIVE_OTHER_CPU}`) and now at {now['commit']} "
            f"on {now['cpu']!r}, with the same per-run settings. Success then -> now, per seed: {per}. The fitted "
            f"rewards' demonstrated ranges moved by up to {moved:.3f} (a seeded fit repeats exactly on one machine: "
            f"`tests/test_rewards.py`), and {flipped} of {n} runs changed between learning the task and not. ")
    if flipped:
        text += ("So a seed's outcome is not reproducible across machines"
                 + (" (the code around the runs changed between the two commits too, so not every flip is shown to "
                    "come from the CPU)" if then["commit"] != now["commit"] else "") + ". ")
    return text + (f"What we report is the share of seeds that learn: {learned['then']} of {n} then, "
                   f"{learned['now']} of {n} now (Fisher's exact test p = {p:.2f}"
                   + (": no evidence that the share moved)." if p >= 0.05 else ": the share moved).")).strip()

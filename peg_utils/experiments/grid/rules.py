"""Notebook 01's decision rules and its rows of metrics.json: every threshold a named constant, every
verdict from the one rule of `peg_utils.repro.summary` that judges its row, so the notebook and
results/claims.md print the same verdict.

* parity (PeGLearn vs the user DAG, and PeGLearn's policies vs the seed-to-seed agreement of one DAG):
  the 95% interval of a paired difference inside +-`PARITY_MARGIN` (the summary's ``parity`` rule);
* demonstrations needed: m*(method) by `experiment.m_needed`, with a bootstrap over layouts and seeds
  (`m_star_bootstrap`); the claim's ratio read in its own direction, m*(PeGLearn) / m*(best IRL),
  reproduced when the whole interval is at most 1 / `paper.FEWER_DEMOS_THAN_IRL` (the ``bound`` rule);
* similar graphs: the user DAG's edges matched and reversed by each learned DAG, counted over the grids
  (the ``count`` rule), and whether both DAGs rank the demonstrations alike.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils import paper
from peg_utils.analysis import compare_edges, same_ordering
from peg_utils.repro.summary import verdict
from peg_utils.stats import paired_difference as paired_interval

from . import experiment as ge
from .report import name

#: Parity of two success rates, and of two policies' agreement: the paired difference's 95% interval lies
#: inside +-PARITY_MARGIN (our target: the paper's 0.80 vs 0.81 read as "the same" up to 0.10).
PARITY_MARGIN = 0.10
#: The claim "at least 4x fewer demonstrations" as m*(PeGLearn) / m*(best IRL) <= RATIO_BOUND.
RATIO_BOUND = 1 / paper.FEWER_DEMOS_THAN_IRL.value
#: An m* beyond the largest m of the study counts as CENSORED_FACTOR x that m (the next doubling): a ratio
#: built on it is then a bound on the true one, in the direction the label says.
CENSORED_FACTOR = 2
#: Resamples and seed of the bootstrap over layouts and training seeds.
RESAMPLES, BOOTSTRAP_SEED = 2000, 0


def decisions(cfg) -> dict:
    """The seeds and thresholds notebook 01's verdicts use, for metrics.json."""
    return {"seeds": {"layouts": list(range(cfg.layouts)), "training": {str(n): list(range(s))
                                                                         for n, s in cfg.seeds.items()},
                      "m_study_training": list(range(cfg.m_seeds)), "sweep_training": list(range(cfg.sweep_seeds)),
                      "bootstrap": BOOTSTRAP_SEED},
            "thresholds": {"parity_margin": PARITY_MARGIN, "m_needed_fraction": ge.M_NEEDED_FRACTION,
                           "ratio_bound": RATIO_BOUND, "censored_factor": CENSORED_FACTOR,
                           "bootstrap_resamples": RESAMPLES}}


def parity_table(main_tv: pd.DataFrame) -> pd.DataFrame:
    """PeGLearn - user DAG per size, paired by layout (`experiment.paired_difference`), with the verdict
    of the ``parity`` rule at `PARITY_MARGIN`."""
    table = ge.paired_difference(main_tv, "peglearn", "manual")
    table["verdict"] = [verdict(None, d, ci95=[lo, hi], unit="fraction", margin=PARITY_MARGIN)
                        for d, lo, hi in zip(table["difference"], table["ci_lo"], table["ci_hi"])]
    return table


def policy_agreement(results, demos: dict, sizes, layouts) -> pd.DataFrame:
    """Per (size, layout, seed): the share of optimally reachable cells where the PeGLearn and user-DAG
    greedy policies agree, the same for two user-DAG seeds (i, i + 1; NaN with one seed), and each
    policy's agreement with the optimal one."""
    pol = {(r.job.size, r.job.layout, r.job.method): r.policies[True] for r in results
           if r.job.study == "main" and r.job.method in ("peglearn", "manual")}
    rows = []
    for n in sizes:
        for k in layouts:
            env = demos[n, k].env
            best = ge.optimal_policy(env)
            cells = ge.reachable(env, best)
            a, b = pol[n, k, "peglearn"], pol[n, k, "manual"]
            for i in range(len(a)):
                rows.append({"size": n, "layout": k, "seed": i, "PeGLearn vs user DAG": ge.agreement(a[i], b[i], cells),
                             "user DAG, seed i vs i+1": (ge.agreement(b[i], b[(i + 1) % len(b)], cells)
                                                         if len(b) > 1 else np.nan),
                             "PeGLearn vs optimal": ge.agreement(a[i], best, cells),
                             "user DAG vs optimal": ge.agreement(b[i], best, cells), "cells": int(cells.sum())})
    return pd.DataFrame(rows)


def agreement_gap(agree: pd.DataFrame) -> pd.DataFrame:
    """Per size: (PeGLearn vs user DAG) - (user DAG seed i vs i+1), each layout's mean over its seeds, then
    the mean over layouts with its paired 95% t-interval and the ``parity`` verdict: "the same policies"
    read as "as alike as two seeds of one DAG", up to `PARITY_MARGIN`. NaN without a second seed."""
    out = []
    for n, g in agree.groupby("size", sort=False):
        per_layout = (g["PeGLearn vs user DAG"] - g["user DAG, seed i vs i+1"]).groupby(g["layout"]).mean().dropna()
        if len(per_layout) < 2:
            out.append({"size": n, "gap": np.nan, "ci_lo": np.nan, "ci_hi": np.nan, "n_layouts": len(per_layout),
                        "verdict": "missing"})
            continue
        mean, (lo, hi) = paired_interval(per_layout)
        out.append({"size": n, "gap": mean, "ci_lo": lo, "ci_hi": hi, "n_layouts": len(per_layout),
                    "verdict": verdict(None, mean, ci95=[lo, hi], unit="fraction", margin=PARITY_MARGIN)})
    return pd.DataFrame(out).set_index("size")


def _m_star(means: np.ndarray, target: np.ndarray, m_values: np.ndarray) -> np.ndarray:
    """`experiment.first_m_reaching`, censored at `CENSORED_FACTOR` x the largest m."""
    return ge.first_m_reaching(means, target, m_values, beyond=CENSORED_FACTOR * m_values.max())


def m_star_bootstrap(m_runs: pd.DataFrame, optimal: dict, methods=ge.METHODS, resamples: int = RESAMPLES,
                     seed: int = BOOTSTRAP_SEED) -> dict:
    """m* per method and the ratio m*(PeGLearn) / m*(best IRL), with percentile 95% intervals from a
    bootstrap over layouts (with replacement) and, within each, training seeds (with replacement; the
    same resampled seeds for every method and m); the target moves with the resampled layouts' optimal
    success. ``m_runs``: the 8x8 rows of the sample-size study (method, m, layout, seed, success);
    ``optimal``: optimal success per layout. An m* beyond the study counts as `CENSORED_FACTOR` x its
    largest m; the ratio is undefined when neither PeGLearn nor any IRL method reaches the target.

    Returns the points (``m_star``: None when censored; ``ratio``: None when undefined), the intervals
    (``m_star_ci``, ``ratio_ci`` over the defined resamples) and the bootstrap shares
    ``p_ratio_at_most_bound``, ``p_ratio_at_most_1`` and ``p_undefined``."""
    m_values = np.array(sorted(m_runs["m"].unique()))
    layouts = sorted(m_runs["layout"].unique())
    cube = (m_runs.set_index(["method", "m", "layout", "seed"])["success"].sort_index()
            .unstack(["layout", "seed"]).reindex(pd.MultiIndex.from_product([methods, m_values])))
    seeds = cube.columns.get_level_values("seed").unique()
    if cube.isna().any().any() or len(cube.columns) != len(layouts) * len(seeds):
        raise ValueError("m_star_bootstrap needs every (method, m, layout, seed) of the sample-size study once; "
                         f"missing: {int(cube.isna().sum().sum())} of {cube.size}")
    x = cube.to_numpy().reshape(len(methods), len(m_values), len(layouts), len(seeds))
    opt = np.array([optimal[k] for k in layouts])
    rng = np.random.default_rng(seed)
    li = rng.integers(0, len(layouts), (resamples, len(layouts)))
    si = rng.integers(0, len(seeds), (resamples, len(layouts), len(seeds)))
    picked = x[:, :, li[:, :, None], si]                          # (method, m, B, layouts, seeds)
    means = picked.mean(axis=(3, 4)).transpose(2, 0, 1)          # (B, method, m)
    target = ge.M_NEEDED_FRACTION * opt[li].mean(axis=1)         # (B,)
    boot = _m_star(means, target[:, None], m_values)             # (B, method)
    point = _m_star(x.mean(axis=(2, 3)), np.full(len(methods), ge.M_NEEDED_FRACTION * opt.mean()), m_values)
    irl = [methods.index(m) for m in methods if m in ("maxent", "mce")]
    peg, censored = methods.index("peglearn"), CENSORED_FACTOR * m_values.max()

    def ratio(stars):
        best_irl = stars[..., irl].min(-1)
        undefined = (stars[..., peg] == censored) & (best_irl == censored)
        return np.where(undefined, np.nan, stars[..., peg] / best_irl)

    r_point, r_boot = ratio(point), ratio(boot)
    defined = r_boot[~np.isnan(r_boot)]
    q = (2.5, 97.5)
    return {"m_star": {m: (None if point[i] == censored else int(point[i])) for i, m in enumerate(methods)},
            "m_star_ci": {m: [float(v) for v in np.percentile(boot[:, i], q)] for i, m in enumerate(methods)},
            "censored": int(censored), "resamples": resamples,
            "ratio": None if np.isnan(r_point) else float(r_point),
            "ratio_ci": [float(v) for v in np.percentile(defined, q)] if len(defined) else None,
            "p_ratio_at_most_bound": float((defined <= RATIO_BOUND + 1e-12).sum() / resamples),
            "p_ratio_at_most_1": float((defined <= 1 + 1e-12).sum() / resamples),
            "p_undefined": float(np.isnan(r_boot).mean())}


def ratio_text(boot: dict) -> str:
    """The ratio, its interval and what the bootstrap says, in one line."""
    if boot["ratio"] is None:
        return "undefined (neither PeGLearn nor an IRL method reaches the target)"
    lo, hi = boot["ratio_ci"]
    return (f"{boot['ratio']:g} [{lo:g}, {hi:g}]; bootstrap P(<= {RATIO_BOUND:g}) = "
            f"{boot['p_ratio_at_most_bound']:.2f}, "
            f"P(<= 1) = {boot['p_ratio_at_most_1']:.2f}, undefined in {boot['p_undefined']:.2f}")


def graph_counts(lfd: dict, user) -> pd.DataFrame:
    """Per grid (size, layout): the user DAG's edges matched, reversed and missing in the learned DAG,
    the learned DAG's extra edges, the same ordering of the specs, and the same ranking of the
    demonstrations by both DAGs' scores."""
    rows = []
    for (n, k), r in lfd.items():
        c = compare_edges(r["peglearn"].graph, user)
        rows.append({"size": n, "layout": k, "matched": c["matched"], "reversed": c["reversed"],
                     "missing": c["missing"], "extra": c["extra"],
                     "same ordering": same_ordering(r["peglearn"].graph, user),
                     "same demo ranking": bool((np.argsort(-r["peglearn"].demo_scores, kind="stable")
                                                == np.argsort(-r["manual"].demo_scores, kind="stable")).all())})
    return pd.DataFrame(rows)


def metrics_rows(*, cfg, with_tv, no_tv, parity, agree, gap, boot, fits, sweep, overhead, graphs,
                 n_user_edges: int, slips) -> list[dict]:
    """Notebook 01's rows of metrics.json; the paper's numbers from `peg_utils.paper`."""
    peg_paper = paper.value(paper.GRID_SUCCESS)
    rows = []

    def row(key, label, reproduced, paper_value=None, unit="fraction", **extra):
        rows.append({"key": key, "label": label, "paper": paper_value, "reproduced": reproduced, "unit": unit, **extra})

    def success_row(key, s, label, paper_value=None):
        row(key, label, round(float(s["success"]), 4), paper_value,
            ci95=[round(float(s["ci_lo"]), 4), round(float(s["ci_hi"]), 4)],
            half_width=round(float(s["half_width"]), 4),
            n_layouts=int(s["n_layouts"]), n_seeds=int(s["seeds"]), ci_over=s["ci_over"])

    for n in sorted(with_tv["size"].unique()):
        for meth in ge.METHODS + ("goal only",):
            s = with_tv[(with_tv["size"] == n) & (with_tv["method"] == meth)].iloc[0]
            note = (" (paper: one number for all p = 0.2 grids, size not stated)" if meth in peg_paper else
                    " (control without demonstrations)" if meth == "goal only" else
                    f" (IRL discounted with gamma = {cfg.gamma:g})")
            success_row(f"grid{n}_p0.2_success_{meth.replace(' ', '_')}", s,
                        f"{n}x{n}, p=0.2, {name(meth)}: success, mean over layouts{note}", peg_paper.get(meth))
        for meth in ge.METHODS:
            s = no_tv[(no_tv["size"] == n) & (no_tv["method"] == meth)].iloc[0]
            success_row(f"grid{n}_p0.2_success_{meth}_no_terminal_values", s,
                        f"{n}x{n}, p=0.2, {name(meth)} without terminal values: success, mean over layouts")
        d = parity[parity["size"] == n].iloc[0]
        row(f"grid{n}_p0.2_difference_peglearn_manual",
            f"{n}x{n}: PeGLearn - user DAG, paired by layout (paper {peg_paper['peglearn']:.2f} - "
            f"{peg_paper['manual']:.2f}; parity when the interval lies inside +-{PARITY_MARGIN:g})",
            round(float(d["difference"]), 4), round(peg_paper["peglearn"] - peg_paper["manual"], 4),
            ci95=[round(float(d["ci_lo"]), 4), round(float(d["ci_hi"]), 4)], margin=PARITY_MARGIN,
            n_layouts=int(d["n_layouts"]))
        row(f"grid{n}_policy_agreement", f"{n}x{n}: share of optimally reachable cells where the PeGLearn and "
            "user-DAG policies act alike (mean over layouts and seeds)",
            round(float(agree[agree["size"] == n]["PeGLearn vs user DAG"].mean()), 4),
            n_layouts=cfg.layouts, n_seeds=cfg.seeds[n])
        gp = gap.loc[n]
        row(f"grid{n}_policy_agreement_minus_seed_agreement",
            f"{n}x{n}: policy agreement PeGLearn vs user DAG minus that of two user-DAG seeds, paired by layout "
            f"(paper: 'the same policies', read as parity with seed-to-seed agreement, +-{PARITY_MARGIN:g})",
            None if np.isnan(gp["gap"]) else round(float(gp["gap"]), 4), None,
            **({} if np.isnan(gp["gap"]) else {"ci95": [round(float(gp["ci_lo"]), 4), round(float(gp["ci_hi"]), 4)]}),
            margin=PARITY_MARGIN, n_layouts=int(gp["n_layouts"]))
    m_max = boot["censored"] // CENSORED_FACTOR
    for meth in ge.METHODS:
        row(f"grid8_m_needed_{meth}", f"8x8: smallest m whose mean success reaches {ge.M_NEEDED_FRACTION} x optimal "
            f"({name(meth)}; null: > {m_max}; interval: bootstrap over layouts and seeds, > {m_max} counted as "
            f"{boot['censored']})", boot["m_star"][meth], unit="demonstrations",
            **({"ci95": boot["m_star_ci"][meth]} if boot["m_star"][meth] is not None else
               {"bootstrap_interval": boot["m_star_ci"][meth]}),
            n_layouts=cfg.layouts, n_seeds=cfg.m_seeds)
    row("grid8_m_needed_ratio_peglearn_over_irl",
        f"8x8: m*(PeGLearn) / m*(best IRL) (paper: 'at least 4 times fewer', i.e. <= {RATIO_BOUND:g}; m* beyond "
        f"{m_max} counted as {boot['censored']}; interval: bootstrap over layouts and seeds, null when undefined)",
        None if boot["ratio"] is None else round(boot["ratio"], 4), RATIO_BOUND, unit="ratio", bound="upper",
        **({"ci95": [round(v, 4) for v in boot["ratio_ci"]]} if boot["ratio"] is not None else {}),
        p_ratio_at_most_bound=boot["p_ratio_at_most_bound"], p_ratio_at_most_1=boot["p_ratio_at_most_1"],
        p_undefined=boot["p_undefined"], resamples=boot["resamples"], note=ratio_text(boot))
    row("grid_irl_max_gap", "worst L1 feature-matching gap of any IRL fit in this notebook (converged fits: the L2 "
        "penalty's pull; see grid_irl_not_converged for the flagged ones)", round(float(fits["gap_l1"].max()), 4),
        unit="visits", max_gap_converged=round(float(fits[fits["converged"]]["gap_l1"].max()), 4))
    row("grid_irl_not_converged", "IRL fits whose residual did not reach 1e-4", int((~fits["converged"]).sum()),
        unit="fits", n=len(fits),
        flagged=fits[~fits["converged"]][["size", "layout", "m", "method"]].to_dict("records"))
    for meth in ge.METHODS:
        g = sweep[sweep["method"] == meth].sort_values("p")
        row(f"grid8_success_vs_p_{meth}", f"8x8 layout 0, {name(meth)}: success at p = {list(slips)}",
            [round(float(v), 4) for v in g["success"]], n_seeds=cfg.sweep_seeds, n_layouts=1)
    row("peglearn_overhead_s", "PeGLearn's extra reward-inference time over the user DAG, max over grids "
        "(paper: within 2 s, an upper bound; at 8 demonstrations x 3 specs a bound far from binding)",
        round(max(overhead.values()), 4), paper.GRID_OVERHEAD_SECONDS.value, unit="s", bound="upper")
    n_grids = len(graphs)
    row("grid_dag_user_edges_matched", f"user-DAG edges the learned DAG has in the same direction, summed over "
        f"{n_grids} grids (paper: 'similar graphs', read as all {n_user_edges} in every grid)",
        int(graphs["matched"].sum()), n_user_edges * n_grids, unit="edges",
        per_grid=graphs["matched"].tolist())
    row("grid_dag_user_edges_reversed", f"user-DAG edges the learned DAG has the other way round, summed over "
        f"{n_grids} grids (paper: 'similar graphs', read as none)", int(graphs["reversed"].sum()), 0, unit="edges",
        per_grid=graphs["reversed"].tolist())
    row("grid_dags_same_ordering", f"grids whose learned DAG orders the specs as the user DAG does, of {n_grids}",
        int(graphs["same ordering"].sum()), unit="grids")
    row("grid_demo_ranking_identical", f"grids where both DAGs rank the {ge.DEMOS_PER_GRID} demonstrations alike "
        f"(paper: 'similar graphs', read as: every grid of {n_grids})", int(graphs["same demo ranking"].sum()),
        n_grids, unit="grids")
    return rows

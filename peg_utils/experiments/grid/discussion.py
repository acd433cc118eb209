"""Notebook 01's generated discussion: each finding as a sentence built from the notebook's own tables
(the success tables, the parity and agreement rules, m*, the 15x15 ablation, the reward dilution)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from peg_utils import paper

from . import experiment as ge
from .report import name, summary_row


def _cell(summary: pd.DataFrame, size: int, method: str) -> str:
    """"0.80 [0.71, 0.88]" for one (size, method) of a `summarize` table."""
    s = summary_row(summary, method, size=size)
    return f"{s['success']:.2f} [{s['ci_lo']:.2f}, {s['ci_hi']:.2f}]"


def _per_size(summary: pd.DataFrame, method: str, sizes) -> str:
    return " / ".join(_cell(summary, n, method) for n in sizes)


def discussion(*, with_tv, no_tv, parity, optimal, m_star, ratio_text, agree, gap, ablation, spacing, sweep,
               optimal_p, fits, overhead, graphs, runtime, layouts, m_max, m_summary, target, margin,
               dilution) -> str:
    """The notebook's closing discussion as Markdown, every number formatted from the results; ``margin``:
    the parity margin of the verdicts (`rules.PARITY_MARGIN`)."""
    peg = paper.value(paper.GRID_SUCCESS)
    sizes = list(optimal)
    grids = " / ".join(f"{n}x{n}" for n in sizes)
    beaten = [f"{n}x{n}" for n in sizes if summary_row(with_tv, "goal only", size=n)["success"]
              >= max(summary_row(with_tv, m, size=n)["success"] for m in ("peglearn", "manual", "maxent", "mce"))]
    out = [f"All success rates: mean over {layouts} layouts, [95% interval over layouts], on {grids}.", ""]
    out.append(
        f"* **The headline caveat: the learner's terminal values carry much of the success.** With no "
        f"demonstrations at all, the goal-only control reaches {_per_size(with_tv, 'goal only', sizes)}; "
        + (f"it is at least as good as the best method on {', '.join(beaten)}. " if beaten else
           "it is below the best method on every size. ")
        + "Without the terminal values (learned rewards alone) the methods reach: "
        + "; ".join(f"{name(m)} {_per_size(no_tv, m, sizes)}" for m in ("peglearn", "manual", "maxent", "mce"))
        + ". Every comparison below is therefore a comparison of rewards *under this reconstruction* of "
          "LfD-STL's unpublished learner changes.")
    parts = []
    for _, d in parity.iterrows():
        n = int(d["size"])
        parts.append(f"{n}x{n}: {_cell(with_tv, n, 'peglearn')} vs {_cell(with_tv, n, 'manual')}, difference "
                     f"{d['difference']:+.2f} [{d['ci_lo']:+.2f}, {d['ci_hi']:+.2f}] → **{d['verdict']}**")
    out.append(f"* **PeGLearn vs the user DAG** (paper {peg['peglearn']:.2f} vs {peg['manual']:.2f} at p = 0.2; "
               f"rule: parity if the paired difference's interval lies inside ±{margin:.2f}). " + "; ".join(parts)
               + ". The optimal policy reaches "
               + " / ".join(f"{optimal[n]:.2f}" for n in sizes) + " (mean over layouts).")
    n_grids, n_user = len(graphs), int((graphs["matched"] + graphs["reversed"] + graphs["missing"]).iloc[0])
    counts = graphs["matched"].value_counts().sort_index(ascending=False)
    out.append(f"* **Similar graphs?** Of the user DAG's {n_user} edges the learned DAG has "
               + ", ".join(f"{int(k)} on {int(v)} grid{'s' * (v != 1)}" for k, v in counts.items())
               + f" ({int(graphs['matched'].sum())} of {n_user * n_grids} in all; {int(graphs['reversed'].sum())} "
               f"reversed, {int(graphs['extra'].sum())} extra); it orders the specs as the user's DAG on "
               f"{int(graphs['same ordering'].sum())} of {n_grids} grids, and the two DAGs rank the demonstrations "
               f"identically on {int(graphs['same demo ranking'].sum())} of {n_grids}. The learned DAGs put φ2 "
               "(reach the goal) at or near the top, because a safe demonstration that passes next to an obstacle "
               "scores 0 on φ1 (min d_obs − 1) but 1 on φ2.")
    out.append("* **Same policies?** Share of optimally reachable cells where the PeGLearn and user-DAG policies "
               "(same layout and seed) choose the same action: "
               + " / ".join(f"{agree.loc[n, 'PeGLearn vs user DAG']:.2f}" for n in sizes)
               + "; two user-DAG policies that differ only in their seed agree on "
               + " / ".join(f"{agree.loc[n, 'user DAG, seed i vs i+1']:.2f}" for n in sizes)
               + ", and each DAG's policy agrees with the optimal one on "
               + " / ".join(f"{agree.loc[n, 'PeGLearn vs optimal']:.2f}" for n in sizes) + " (PeGLearn) and "
               + " / ".join(f"{agree.loc[n, 'user DAG vs optimal']:.2f}" for n in sizes) + " (user DAG). "
               + _agreement_verdict(gap, margin))
    stars = ", ".join(f"{name(k)} {v if v is not None else f'> {m_max}'}" for k, v in m_star.items())
    out.append(f"* **Demonstrations needed (8x8)**, m* by the rule written before the runs: {stars}; "
               f"m*(PeGLearn) / m*(best IRL) = {ratio_text} (the claim, 'at least "
               f"{paper.FEWER_DEMOS_THAN_IRL.value} times fewer', needs at most "
               f"{1 / paper.FEWER_DEMOS_THAN_IRL.value:g} "
               "over the whole interval). " + _m_curves(m_summary, target) + " "
               + _dilution_text(dilution, m_summary))
    main_d = ablation.loc["(a) main"]
    lines = "; ".join(f"{v}: {r['peglearn']:.2f} vs {r['manual']:.2f}, difference {r['difference']:+.2f} "
                      f"[{r['ci_lo']:+.2f}, {r['ci_hi']:+.2f}]" for v, r in ablation.iterrows())
    sp = spacing.groupby("method").mean(numeric_only=True)
    out.append(f"* **15x15, PeGLearn vs user DAG** (main difference {main_d['difference']:+.2f}). Ablation: {lines}. "
               f"The DAGs order the demonstrations alike but space them differently: successful demonstrations "
               f"score {sp.loc['peglearn', 'mean r, reached the goal']:.2f} (PeGLearn) vs "
               f"{sp.loc['manual', 'mean r, reached the goal']:.2f} (user DAG), failed ones "
               f"{sp.loc['peglearn', 'mean r, did not']:.2f} vs {sp.loc['manual', 'mean r, did not']:.2f}, and "
               f"M = max |R| is {sp.loc['peglearn', 'max |R| (= M)']:.2f} vs {sp.loc['manual', 'max |R| (= M)']:.2f}: "
               "the goal's value M / (1 − γ) is set by the failures for both, and the rewards along successful paths "
               "are a different fraction of it. "
               + _ablation_verdict(ablation, margin) + " "
               + _large_grid_diagnosis(ablation, margin, optimal[max(optimal)], sp,
                                       {m: summary_row(with_tv, m, size=max(optimal))["success"]
                                        for m in ("maxent", "mce")}))
    ps = sorted(sweep["p"].unique())
    sw = {m: " / ".join(f"{summary_row(sweep, m, p=p)['success']:.2f}" for p in ps)
          for m in ("peglearn", "manual", "maxent", "mce")}
    out.append(f"* **Success vs p (8x8, layout 0; p = {' / '.join(f'{p:g}' for p in ps)}).** "
               + "; ".join(f"{name(m)} {v}" for m, v in sw.items()) + "; the optimal policy "
               + " / ".join(f"{optimal_p[p]:.2f}" for p in ps) + ".")
    ok, bad = fits[fits["converged"]], fits[~fits["converged"]]
    flagged = "; ".join(f"{r['method']} on {r['size']}x{r['size']} layout {r['layout']} (m = {r['m']}): residual "
                        f"{r['grad_max']:.2g}, gap {r['gap_l1']:.2f}" for _, r in bad.iterrows())
    out.append(f"* **IRL fits.** {len(ok)} of {len(fits)} IRL fits reached the residual tolerance 1e-4; the largest "
               f"L1 feature-matching gap among them (the L2 penalty's pull) is {ok['gap_l1'].max():.2f} visits. "
               + (f"Not converged (flagged, kept in the tables): {flagged}. " if len(bad) else "")
               + "At p = 0.1 vs 0.2 the converged fits give MaxEnt "
               + " vs ".join(f"{summary_row(sweep, 'maxent', p=p)['success']:.2f}" for p in (0.1, 0.2)) + " and MCE "
               + " vs ".join(f"{summary_row(sweep, 'mce', p=p)['success']:.2f}" for p in (0.1, 0.2))
               + " (section 8 draws both rewards).")
    out.append(f"* **Run time.** PeGLearn adds at most {1000 * max(overhead.values()):.1f} ms to reward inference "
               f"over the user DAG (paper: within {paper.GRID_OVERHEAD_SECONDS.value:g} s; a bound that cannot bind "
               "at this scale). IRL fits took up to {fits['seconds'].max():.1f} s. The "
               f"whole notebook ran in {runtime / 60:.1f} min.")
    return "\n".join(out)


def _ablation_gains(ablation: pd.DataFrame) -> tuple[tuple[float, float], tuple[float, float]]:
    """Success gained over the main runs by (PeGLearn, user DAG): with the scores rescaled, with twice the episodes."""
    main, rescaled, longer = (ablation.loc[v] for v in ablation.index)
    return ((rescaled["peglearn"] - main["peglearn"], rescaled["manual"] - main["manual"]),
            (longer["peglearn"] - main["peglearn"], longer["manual"] - main["manual"]))


def _ablation_verdict(ablation: pd.DataFrame, margin: float) -> str:
    """One sentence on what the 15x15 ablation isolates, from its intervals (inside +-margin = no difference)."""
    def small(v):
        r = ablation.loc[v]
        return r["ci_lo"] > -margin and r["ci_hi"] < margin
    text = []
    if small(ablation.index[1]) and not small(ablation.index[0]):
        text.append(f"With the scores rescaled, the difference's interval lies inside ±{margin:.2f}: the two DAGs "
                    "differ through the spacing of their demonstration scores against M, not through their order.")
    elif small(ablation.index[1]):
        text.append(f"With the scores rescaled the difference stays inside ±{margin:.2f}, as it already was.")
    else:
        text.append(f"Rescaling the scores does not bring the difference inside ±{margin:.2f}.")
    both, more = _ablation_gains(ablation)
    text.append(f"Rescaling changes the success by {both[0]:+.2f} (PeGLearn) and {both[1]:+.2f} (user DAG); twice "
                f"the episodes by {more[0]:+.2f} and {more[1]:+.2f}.")
    return " ".join(text)


def _large_grid_diagnosis(ablation: pd.DataFrame, margin: float, optimal: float, spacing: pd.DataFrame,
                          irl: dict) -> str:
    """Why both DAG methods fall short on the largest grid, from the ablation: a rescaling of the
    demonstration scores that lifts both (by more than ``margin``) while twice the episodes does not
    says the scale of the rewards, not the DAG or the training length, holds them back. ``spacing``:
    the mean scores per method (rows) of the demonstrations that reached the goal and of those that did not."""
    main, rescaled, _ = (ablation.loc[v] for v in ablation.index)
    both, more = _ablation_gains(ablation)
    lifted, trained = min(both), max(map(abs, more))
    best_irl = max(irl.values())
    facts = (f"Both DAG methods fall short on this grid: {main['peglearn']:.2f} (PeGLearn) and {main['manual']:.2f} "
             f"(user DAG) against the optimal policy's {optimal:.2f} and IRL's "
             + " / ".join(f"{v:.2f}" for v in irl.values()) + " (" + " / ".join(name(m) for m in irl) + ").")
    if lifted > margin and trained < margin:
        low = min(rescaled["peglearn"], rescaled["manual"])
        level = "level with or above" if low >= best_irl - margin else "still below"
        return (f"{facts} Diagnosis: the scale of the demonstration scores, not the DAGs or the training length. "
                f"Rescaled to [−1, 1], both rise by at least {lifted:.2f}, to {rescaled['peglearn']:.2f} and "
                f"{rescaled['manual']:.2f}, {level} IRL (within ±{margin:.2f}), while twice the episodes moves "
                f"neither by more than {trained:.2f}. Unscaled, the demonstrations that reached the goal score "
                f"{spacing.loc['peglearn', 'mean r, reached the goal']:.2f} and "
                f"{spacing.loc['manual', 'mean r, reached the goal']:.2f} on average against "
                f"{spacing.loc['peglearn', 'mean r, did not']:.2f} and {spacing.loc['manual', 'mean r, did not']:.2f} "
                "for the failures, so the cells of the successful routes earn little against M, which the failures "
                "set.")
    return (f"{facts} The ablation does not isolate one cause: rescaling changes both by at least {lifted:+.2f} "
            f"and twice the episodes moves one by up to {trained:.2f} (the rule: a lift above ±{margin:.2f} from "
            "rescaling alone).")


def _agreement_verdict(gap: pd.DataFrame, margin: float) -> str:
    """What the agreement gap (`rules.agreement_gap`) says per size, by its parity verdicts."""
    parts = [f"{n}x{n} {g['gap']:+.2f} [{g['ci_lo']:+.2f}, {g['ci_hi']:+.2f}] → {g['verdict']}"
             if g["verdict"] != "missing" else f"{n}x{n}: one seed, no reference" for n, g in gap.iterrows()]
    verdicts = set(gap["verdict"])
    reading = ("the two DAGs' policies are as alike as two training seeds of one DAG: 'the same policies' up to the "
               "learner's own seed-to-seed variation, not action for action" if verdicts == {"consistent"} else
               "on no size do they differ from it beyond the margin; where the interval is wider than the margin, "
               "more layouts would decide" if "differs" not in verdicts else
               "on some size they differ beyond the margin")
    return (f"Their agreement minus the seed-to-seed one (paired by layout; parity within ±{margin:.2f}): "
            + "; ".join(parts) + f": {reading}.")


def reward_dilution(demos: dict, m_values, method: str = "peglearn") -> pd.DataFrame:
    """LfD-STL's reward table per m, mean over the layouts of ``demos`` (layout -> GridDemos): the share of
    the first m demonstrations reaching the goal, M = max |R|, and on the optimally reachable cells the share
    with R < 0 and their mean R / M (a cell's reward averages all its visits, failed ones included)."""
    rows = []
    for k, d in demos.items():
        best = ge.optimal_policy(d.env)
        cells = ge.reachable(d.env, best)
        for m in m_values:
            sub = d.first(m)
            values = ge.lfdstl_rewards(sub, method).values
            top = float(np.abs(values).max())
            rows.append({"layout": k, "m": m, "demos reaching the goal": float(sub.success.mean()), "M = max |R|": top,
                         "reachable cells with R < 0": float((values[cells] < 0).mean()),
                         "mean R / M on reachable cells": float(values[cells].mean() / top)})
    return pd.DataFrame(rows).groupby("m").mean(numeric_only=True).drop(columns="layout")


def _dilution_text(dilution: pd.DataFrame, m_summary: pd.DataFrame) -> str:
    """The reward table's drift with m (`reward_dilution`), first m against last."""
    a, b = dilution.iloc[0], dilution.iloc[-1]
    ma, mb = dilution.index[0], dilution.index[-1]
    return (f"From m = {ma} to {mb} the share of the demonstrations that reach the goal goes from "
            f"{a['demos reaching the goal']:.2f} to {b['demos reaching the goal']:.2f}; on the optimally reachable "
            f"cells the share with a negative PeGLearn reward goes from {a['reachable cells with R < 0']:.2f} to "
            f"{b['reachable cells with R < 0']:.2f} and their mean reward from "
            f"{a['mean R / M on reachable cells']:.3f} to {b['mean R / M on reachable cells']:.3f} of M, while M goes "
            f"from {a['M = max |R|']:.2f} to "
            f"{b['M = max |R|']:.2f}: each cell's reward is the mean over all its visits, so more failed "
            "demonstrations crossing the good routes dilute them, while the goal's terminal value M / (1 − γ) "
            "stays. Over the same m, success goes from "
            + "; ".join(f"{name(meth)} {g.loc[ma, 'success']:.2f} to {g.loc[mb, 'success']:.2f}"
                        for meth, g in ((meth, m_summary[m_summary["method"] == meth].set_index("m"))
                                        for meth in ("peglearn", "manual", "maxent", "mce")))
            + " (IRL's rewards do not average demonstration scores).")


def _m_curves(m_summary: pd.DataFrame, target: float) -> str:
    """How flat the success-vs-m curves are and how often their intervals straddle the target."""
    parts = []
    for method, g in m_summary.groupby("method", sort=False):
        g = g.sort_values("m")
        straddle = int(((g["ci_lo"] <= target) & (g["ci_hi"] >= target)).sum())
        parts.append(f"{name(method)} {g['success'].min():.2f}–{g['success'].max():.2f} (its interval contains the "
                     f"target at {straddle} of {len(g)} m)")
    return ("How firm m* is: over m the mean success ranges " + "; ".join(parts)
            + f", around a target of {target:.2f}.")

"""Analysis of the driving user study (Sec. 4.3 "Analysis"): orderings, Hamming scores, two-way ANOVA.

Three agents give each participant an ordering of phi1..phi3 as priority levels 1..3 (3 = highest):

- PeGLearn: the eq. 2 weights of the batch's learned graph (`peglearn_levels`);
- Km+SVM: K-means on the batch's score matrix (k by the inertia elbow; the paper found k = 2),
  then a linear SVM trained on the cluster labels; |coef| ranked into levels
  (`baselines.kmeans_svm_levels`);
- random: a uniform draw from the 27 = 3^3 assignments of a level 1..3 to each spec, one per
  participant (`baselines.random_levels`).

Score = normalised Hamming distance (`baselines.hamming`) to the participant's stated priorities (PH, KH, RH). The
two-way ANOVA ``score ~ C(agent, Sum) * C(batch, Sum)`` uses type III sums of squares (SPSS's
default, which the paper's report follows); marginal means are estimated marginal means (the
unweighted mean of the cell means) with the model's SE; pairwise agent comparisons are t tests on
those means with the residual df, Bonferroni-adjusted (p times 3, CIs at 1 - 0.05/3).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

from peg_utils import paper
from peg_utils.baselines import hamming, random_levels
from peg_utils.io import select_config
from peg_utils.stats import bonferroni_p, t_critical

from .survey import PRIORITY_COLUMNS, SPECS

AGENTS = ("PH", "KH", "RH")
N_LEVELS = 3
#: The paper's numbers (`peg_utils.paper`, Sec. 4.3 "Analysis"): F(df, 429), p, partial eta^2; marginal means, SE.
PAPER_ANOVA = paper.SURVEY_ANOVA.value
PAPER_MEANS = paper.SURVEY_MEANS.value
PAPER_SE = paper.SURVEY_SE.value
PAPER_PARTICIPANTS = paper.SURVEY_PARTICIPANTS.value


@dataclass(frozen=True)
class Config:
    """Everything notebook 04 sets, recorded in metrics.json."""

    n_studies: int                  # simulated studies per generative model (main, inverse; the paper design)
    n_null_studies: int             # simulated studies of the null model, whose false-positive rates are reported
    eps: float = 0.1                # PeGLearn threshold on tanh-normalised scores (why: notebook 04, Sec. 2)
    seed_study: int = 20220110      # seed of the simulated study: the paper's survey date, fixed before simulating
    seed_random: int = 2022         # seed of the uniform-random orderings
    k_clusters: int = 2             # K-means k of Km+SVM (the paper's choice; the elbow is shown too)
    montecarlo_seed: int = 1000     # study k of a Monte Carlo run is simulate_study(seed = montecarlo_seed + k)
    eps_grid: tuple = (0.0, 0.05, 0.1, 0.2, 0.3)  # the sensitivity table's eps


#: ``full``: 5,000 null studies put a 95% Wilson interval of about +-0.7 points around a 5% rate.
CONFIGS = {"fast": Config(n_studies=30, n_null_studies=30), "full": Config(n_studies=500, n_null_studies=5_000)}


def config(budget: str | None = None) -> Config:
    """The configuration of a budget ("fast" or "full"; default the current PEG_BUDGET)."""
    return select_config(CONFIGS, budget)


def decisions(cfg: Config, survey_csv: str | None = None, attention: str | None = None) -> dict:
    """The seeds, thresholds and inputs notebook 04's results rest on, for metrics.json."""
    from .montecarlo import ALPHA  # montecarlo builds on this module

    return {"seeds": {"study": cfg.seed_study, "random_orderings": cfg.seed_random, "montecarlo": cfg.montecarlo_seed},
            "thresholds": {"eps": cfg.eps, "alpha": ALPHA, "k_clusters": cfg.k_clusters},
            "inputs": {"survey_csv": survey_csv, "attention": attention}}


def peglearn_levels(graph) -> np.ndarray:
    """PeGLearn priority levels: the eq. 2 weights (in [1, n] = [1, 3], roots 3).

    For a total order they equal ``graph.priorities()``; they differ when specs tie, e.g. a graph
    without edges gives weights (3, 3, 3) ("all equally, highly important") where the dense
    ``priorities()`` gives (1, 1, 1).
    """
    return np.asarray(graph.weights, dtype=int)


def stated_levels(survey: pd.DataFrame) -> np.ndarray:
    """Participants' stated priorities as an (N, 3) int array (columns phi1..phi3)."""
    return survey[list(PRIORITY_COLUMNS)].to_numpy(dtype=int)


def hamming_scores(survey: pd.DataFrame, pegl: Mapping[int, np.ndarray], kmsvm: Mapping[int, np.ndarray],
                   rng: np.random.Generator) -> pd.DataFrame:
    """Long table (participant_id, batch, agent, score): PH, KH, RH for every participant.

    ``pegl`` and ``kmsvm`` map batch -> levels (3,); the random ordering is drawn per participant.
    """
    human = stated_levels(survey)
    batch = survey["batch"].to_numpy()
    for name, table in (("PeGLearn", pegl), ("Km+SVM", kmsvm)):
        missing = set(np.unique(batch)) - set(table)
        if missing:
            raise ValueError(f"{name} levels lack the batches {sorted(missing)}")
    agents = {"PH": np.array([pegl[b] for b in batch]), "KH": np.array([kmsvm[b] for b in batch]),
              "RH": random_levels(len(survey), rng)}
    return pd.concat([pd.DataFrame({"participant_id": survey["participant_id"].to_numpy(), "batch": batch,
                                    "agent": a, "score": hamming(levels, human)})
                      for a, levels in agents.items()], ignore_index=True)


def fit_anova(scores: pd.DataFrame):
    """OLS fit of ``score ~ C(agent, Sum) * C(batch, Sum)`` (sum-to-zero coding, for type III)."""
    needed = {"agent", "batch", "score"}
    if not needed <= set(scores.columns):
        raise ValueError(f"scores need the columns {sorted(needed)}, got {list(scores.columns)}")
    return smf.ols("score ~ C(agent, Sum) * C(batch, Sum)", data=scores).fit()


def anova_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Two-way ANOVA (type III): rows agent, batch, agent:batch, Residual; SS, df, F, p, partial eta^2."""
    fit = fit_anova(scores)
    table = anova_lm(fit, typ=3).drop(index="Intercept")
    table.index = ["agent", "batch", "agent:batch", "Residual"]
    table.columns = ["SS", "df", "F", "p"]
    ss_res = table.loc["Residual", "SS"]
    table["partial_eta2"] = table["SS"] / (table["SS"] + ss_res)
    table.loc["Residual", ["F", "p", "partial_eta2"]] = np.nan
    return table


def _cells(scores: pd.DataFrame, fit) -> tuple[pd.DataFrame, float, float]:
    cells = scores.groupby(["agent", "batch"])["score"].agg(["mean", "size"])
    return cells, float(fit.mse_resid), float(fit.df_resid)


def marginal_means(scores: pd.DataFrame) -> pd.DataFrame:
    """Estimated marginal means of the score per agent (mean of cell means), SE and 95% CI."""
    fit = fit_anova(scores)
    cells, mse, df = _cells(scores, fit)
    rows = []
    for agent, g in cells.groupby(level="agent"):
        b = len(g)
        mean = g["mean"].mean()
        se = np.sqrt(mse * (1.0 / g["size"]).sum()) / b
        half = t_critical(df) * se
        rows.append({"agent": agent, "mean": mean, "se": se, "ci_lo": mean - half, "ci_hi": mean + half})
    present = cells.index.unique("agent")
    return pd.DataFrame(rows).set_index("agent").reindex([a for a in AGENTS if a in present])


def pairwise_bonferroni(scores: pd.DataFrame) -> pd.DataFrame:
    """Pairwise differences of the agents' marginal means: t, Bonferroni p and 95% CI."""
    fit = fit_anova(scores)
    cells, mse, df = _cells(scores, fit)
    agents = [a for a in AGENTS if a in cells.index.unique("agent")]
    m = len(agents) * (len(agents) - 1) // 2
    tcrit = t_critical(df, comparisons=m)
    rows = []
    for a, b in combinations(agents, 2):
        ga, gb = cells.loc[a], cells.loc[b]
        diff = ga["mean"].mean() - gb["mean"].mean()
        se = np.sqrt(mse * ((1.0 / ga["size"]).sum() + (1.0 / gb["size"]).sum())) / len(ga)
        t = diff / se
        rows.append({"pair": f"{a} - {b}", "diff": diff, "se": se, "t": t,
                     "p_bonferroni": bonferroni_p(t, df, m),
                     "ci_lo": diff - tcrit * se, "ci_hi": diff + tcrit * se})
    return pd.DataFrame(rows).set_index("pair")


def batch_orderings(survey: pd.DataFrame, pegl: Mapping[int, np.ndarray]) -> pd.DataFrame:
    """Per batch and spec, on the questionnaire's own 1..3 scales: users' mean stated priority
    (importance) and overall rating (performance), each with its SE, and PeGLearn's level
    (App. "CARLA-AMT Survey", batch summaries)."""
    rows = []
    for b, g in survey.groupby("batch"):
        for k, s in enumerate(SPECS):
            prio, over = g[f"priority_{s}"], g[f"overall_{s}"]
            rows.append({"batch": b, "spec": s, "user_priority": prio.mean(), "user_priority_se": prio.sem(),
                         "user_overall": over.mean(), "user_overall_se": over.sem(), "auto": float(pegl[b][k])})
    return pd.DataFrame(rows)


def run_analysis(survey: pd.DataFrame, pegl: Mapping[int, np.ndarray], kmsvm: Mapping[int, np.ndarray],
                 seed: int = 0) -> dict[str, pd.DataFrame]:
    """The whole Sec. 4.3 analysis of a validated survey: Hamming scores, ANOVA, marginal means, pairs.

    Returns a dict with ``scores`` (long table), ``cell_means`` (agent x batch), ``anova``,
    ``means`` and ``pairs``; the random orderings are drawn from ``np.random.default_rng(seed)``.
    """
    scores = hamming_scores(survey, pegl, kmsvm, np.random.default_rng(seed))
    cell_means = scores.pivot_table(index="agent", columns="batch", values="score").reindex(list(AGENTS))
    return {"scores": scores, "cell_means": cell_means, "anova": anova_table(scores),
            "means": marginal_means(scores), "pairs": pairwise_bonferroni(scores)}


def eps_stability_text(sensitivity: pd.DataFrame, eps: float) -> str:
    """Which batches' graphs stay the same over the sensitivity table's eps (columns) and which change,
    and from where: generated from the table."""
    parts = []
    for batch, row in sensitivity.iterrows():
        values = list(row.items())
        if len({v for _, v in values}) == 1:
            parts.append(f"{batch} has the same graph ({values[0][1]}) at every eps of the table")
        else:
            changes = [f"{v} at eps = {e:g}" for k, (e, v) in enumerate(values) if k == 0 or v != values[k - 1][1]]
            parts.append(f"{batch} changes with eps ({'; '.join(changes)})")
    return f"At eps = {eps:g} (used): " + "; ".join(parts) + "."


def simple_effects(scores: pd.DataFrame) -> pd.DataFrame:
    """The agent effect within each batch (one-way ANOVA of the score on the agent, Bonferroni-adjusted
    over the batches) and the agents' means there: what a significant agent x batch interaction calls
    for instead of reading the main effect alone."""
    from scipy import stats

    rows = []
    batches = sorted(scores["batch"].unique())
    for b in batches:
        cell = scores[scores["batch"] == b]
        F, p = stats.f_oneway(*(cell.loc[cell["agent"] == a, "score"] for a in AGENTS))
        rows.append({"batch": b, **{a: float(cell.loc[cell["agent"] == a, "score"].mean()) for a in AGENTS},
                     "F_agent": float(F), "p_bonferroni": min(1.0, float(p) * len(batches))})
    return pd.DataFrame(rows).set_index("batch")


def interaction_text(anova: pd.DataFrame, simple: pd.DataFrame, alpha: float = 0.05) -> str:
    """What the interaction test says about how to read the agent effect, from the tables."""
    F, p = float(anova.loc["agent:batch", "F"]), float(anova.loc["agent:batch", "p"])
    best = {b: min(AGENTS, key=lambda a: row[a]) for b, row in simple.iterrows()}
    per_batch = "; ".join(f"batch {b}: {best[b]} lowest, F = {row.F_agent:.1f}, Bonferroni p = {row.p_bonferroni:.2g}"
                          for b, row in simple.iterrows())
    if p < alpha:
        return (f"The agent x batch interaction is significant here (F = {F:.2f}, p = {p:.2g}), unlike the paper's "
                f"(F = {PAPER_ANOVA['agent:batch']['F']}, p = {PAPER_ANOVA['agent:batch']['p']}): the agent effect "
                f"differs between batches, so its main effect alone would mislead, and the analysis a real study "
                f"with such an interaction needs is the agent effect within each batch ({per_batch}).")
    return (f"The agent x batch interaction is not significant (F = {F:.2f}, p = {p:.2g}), as in the paper, so the "
            f"main effect of agent can be read on its own; within each batch: {per_batch}.")


def null_inflation_text(rates: Mapping, runs: pd.DataFrame, alpha: float = 0.05) -> str:
    """The null model's false-positive rates with their intervals, and why H2's exceeds the nominal rate
    when it does: a participant's PH and KH scores are correlated, which the pairwise test (on the
    ANOVA's pooled error, as if the three scores were independent) ignores."""
    r = float(runs["corr_PH_KH"].median())
    lines = [f"Over {rates['n']:,} null studies: the agent test rejects in {rates['agent_effect']:.1%} "
             f"[{rates['agent_effect_ci'][0]:.1%}, {rates['agent_effect_ci'][1]:.1%}], H1 is accepted in "
             f"{rates['H1']:.1%} [{rates['H1_ci'][0]:.1%}, {rates['H1_ci'][1]:.1%}] and H2 in {rates['H2']:.1%} "
             f"[{rates['H2_ci'][0]:.1%}, {rates['H2_ci'][1]:.1%}] (95% Wilson intervals over the studies; nominal "
             f"{alpha:.0%} for the agent test; accepting a hypothesis needs a Bonferroni p (3 pairs, two-sided) "
             f"below {alpha:g} in its direction, so at most {alpha / 6:.2%} per hypothesis)."]
    if rates["H2_ci"][0] > alpha / 6:
        lines.append(f"H2's rate is above what the rule allows. Under the null a participant's PH and KH scores "
                     f"correlate (median r = {r:.2f} over the studies): both are distances from the same random "
                     f"priorities to two fixed orderings. The test of PH - KH uses the ANOVA's pooled error as if "
                     f"the two were independent; with r < 0 their difference varies more than that assumes "
                     f"(Var(PH - KH) = Var(PH) + Var(KH) - 2 Cov), so it rejects too often. A paired test per "
                     f"participant, or the repeated-measures ANOVA below, takes the correlation into account.")
    else:
        lines.append(f"A participant's PH and KH scores correlate at a median r = {r:.2f}; H2's rate stays within "
                     f"what the rule allows.")
    return " ".join(lines)


def anova_with_paper(anova: pd.DataFrame) -> pd.DataFrame:
    """The two-way ANOVA's df, F, p and partial eta^2 per effect (``anova``: `run_analysis`'s) with the
    paper's beside them (columns prefixed ``paper_``)."""
    return pd.concat([anova[["df", "F", "p", "partial_eta2"]], pd.DataFrame(PAPER_ANOVA).T.add_prefix("paper_")],
                     axis=1)


def means_with_paper(means: pd.DataFrame) -> pd.DataFrame:
    """The marginal means per agent (``means``: `marginal_means`) with the paper's mean and SE beside them
    (columns ``paper_mean``, ``paper_se``)."""
    return means.assign(paper_mean=pd.Series(PAPER_MEANS), paper_se=PAPER_SE)


def means_beside_paper(means: pd.DataFrame) -> tuple[dict, dict]:
    """`means_with_paper` as the series and the SE error bars of a bar chart:
    ({"ours (simulated)": ..., "paper": ...}, the same keys -> SE)."""
    table = means_with_paper(means).loc[list(AGENTS)]
    series = {"ours (simulated)": table["mean"].to_numpy(), "paper": table["paper_mean"].to_numpy()}
    errors = {"ours (simulated)": table["se"].to_numpy(), "paper": table["paper_se"].to_numpy()}
    return series, errors


def same_edges_as_paper(graph, batch: int) -> bool:
    """Whether ``graph`` has exactly the paper's edges for ``batch`` (`paper.DRIVING_EDGES`), weights aside."""
    return {(u, v) for u, v, _ in graph.edges()} == set(paper.DRIVING_EDGES.value[batch])


def draw_means_beside_paper(ax, means: pd.DataFrame) -> None:
    """The marginal means +- SE per agent, ours beside the paper's (hatched), on ``ax`` (`means_beside_paper`)."""
    from peg_utils.plotting import bar_chart

    series, errors = means_beside_paper(means)
    bar_chart(list(AGENTS), series, ax=ax, errors=errors, ylabel="marginal mean", title="marginal means +- SE",
              hatched=("paper",), colors=dict.fromkeys(series, "#4d4d4d"))


def rank_agreement(a, b) -> np.ndarray:
    """Kendall's tau-a of two level vectors along the last axis: the mean over spec pairs of
    sign(a_i - a_j) * sign(b_i - b_j) (a tie counts 0). 1: the same order, -1: reversed, 0: unrelated."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    i, j = np.triu_indices(a.shape[-1], k=1)
    return (np.sign(a[..., i] - a[..., j]) * np.sign(b[..., i] - b[..., j])).mean(axis=-1)


def direction_blindness(studies: Mapping[str, pd.DataFrame],
                        pegl: Mapping[int, np.ndarray]) -> tuple[pd.DataFrame, str]:
    """Why the inverse model scores like the null one: per model (``studies``: name -> one simulated
    survey), PeGLearn's mean Hamming score and mean rank agreement (`rank_agreement`) against the stated
    priorities, and a sentence. The Hamming score counts differing levels, not their direction: the
    exact reversal of 3 > 2 > 1 keeps the middle level and so differs in 2 of 3, which is also what a
    uniformly random assignment of levels differs in on average."""
    rows = {}
    for name, survey in studies.items():
        human, levels = stated_levels(survey), np.array([pegl[b] for b in survey["batch"]])
        rows[name] = {"PH_hamming": float(hamming(levels, human).mean()),
                      "PH_rank_agreement": float(rank_agreement(levels, human).mean())}
    table = pd.DataFrame(rows).T
    strict = np.arange(N_LEVELS, 0, -1)
    reversal = float(hamming(strict, strict[::-1]))
    grid = np.stack(np.meshgrid(*[np.arange(1, N_LEVELS + 1)] * N_LEVELS, indexing="ij"), -1).reshape(-1, N_LEVELS)
    uniform = float(hamming(grid, strict).mean())  # all 3^3 assignments, equally likely
    inv, null = table.loc["inverse"], table.loc["null"]
    text = (f"Under the inverse model PeGLearn's mean Hamming score is {inv.PH_hamming:.3f}, against "
            f"{null.PH_hamming:.3f} under the null: the Hamming score cannot tell an opposite ordering from an "
            f"unrelated one. Reversing {' > '.join(map(str, strict))} keeps the middle level, so it differs in "
            f"{reversal:.3f} of the specs, which is also the expected score of a uniformly random assignment "
            f"({uniform:.3f} over the {len(grid)} assignments). The rank agreement (Kendall's tau-a, ties 0) tells "
            f"them apart: {inv.PH_rank_agreement:+.2f} under the inverse model, {null.PH_rank_agreement:+.2f} under "
            f"the null, {table.loc['main', 'PH_rank_agreement']:+.2f} under the main model. The paper's score is "
            "Hamming, so the analysis keeps it; a real study that wants to tell 'opposite' from 'unrelated' "
            "needs a rank measure beside it.")
    return table, text


def metrics_rows(kept: pd.DataFrame, res: Mapping, rates: pd.DataFrame, null_rates: Mapping,
                 power_analytic: float, calibrated: pd.DataFrame, rm: Mapping, cfg: Config) -> list[dict]:
    """Notebook 04's rows of metrics.json, the paper's numbers from `peg_utils.paper`; every row is
    "simulated" (the answers are)."""
    an, mm, pr = res["anova"], res["means"], res["pairs"]
    rows = [
        {"key": "survey_n_participants", "label": "participants kept after the attention check",
         "paper": PAPER_PARTICIPANTS, "reproduced": len(kept), "unit": "participants",
         "n": kept.attrs["n_recruited"]},
        {"key": "survey_df_resid", "label": "ANOVA residual df", "paper": PAPER_ANOVA["Residual"]["df"],
         "reproduced": int(an.loc["Residual", "df"]), "unit": "df"},
    ] + [
        {"key": key, "label": f"ANOVA F, {label} (simulated answers)", "paper": PAPER_ANOVA[term]["F"],
         "reproduced": float(an.loc[term, "F"]), "unit": "F"}
        for key, term, label in (("survey_F_interaction", "agent:batch", "agent x batch"),
                                 ("survey_F_agent", "agent", "agent"), ("survey_F_batch", "batch", "batch"))
    ] + [
        {"key": "survey_partial_eta2_agent", "label": "partial eta^2, agent (simulated answers)",
         "paper": PAPER_ANOVA["agent"]["partial_eta2"], "reproduced": float(an.loc["agent", "partial_eta2"]),
         "unit": "fraction"},
    ] + [
        {"key": f"survey_mean_{a}", "label": f"marginal mean Hamming score {a} (simulated answers)",
         "paper": PAPER_MEANS[a], "reproduced": float(mm.loc[a, "mean"]), "unit": "fraction",
         "n": int((res["scores"]["agent"] == a).sum()), "ci95": [float(mm.loc[a, "ci_lo"]), float(mm.loc[a, "ci_hi"])]}
        for a in AGENTS
    ] + [
        {"key": f"survey_p_PH_vs_{o}", "label": f"Bonferroni p, PH vs {o} (paper: p < .001; simulated answers)",
         "paper": None, "reproduced": float(pr.loc[f"PH - {o}" if f"PH - {o}" in pr.index else f"{o} - PH",
                                                   "p_bonferroni"]), "unit": "p"} for o in ("RH", "KH")
    ] + [
        {"key": f"survey_null_{name}_rate", "label": f"null model (priorities independent of the videos): {what}, "
         f"over {null_rates['n']:,} studies (95% Wilson interval)", "paper": None,
         "reproduced": null_rates[name], "unit": "fraction", "n": null_rates["n"], "ci95": null_rates[f"{name}_ci"]}
        for name, what in (("agent_effect", "agent test rejects"), ("H1", "H1 accepted"), ("H2", "H2 accepted"))
    ] + [
        {"key": "survey_power_main_sim", "label": "main model: H1 accepted (power)", "paper": None,
         "reproduced": float(rates.loc["main", "H1"]), "unit": "fraction", "n": cfg.n_studies},
        {"key": "survey_power_paper_design", "label": "power of the agent test, paper's design at the paper's "
         "partial eta^2 (analytic)", "paper": None, "reproduced": power_analytic, "unit": "fraction"},
        {"key": "survey_F_agent_calibrated", "label": "ANOVA F, agent: paper's design with the paper's marginal "
         "means (median)", "paper": PAPER_ANOVA["agent"]["F"], "reproduced": float(calibrated["F_agent"].median()),
         "unit": "F", "n": cfg.n_studies},
        {"key": "survey_mixed_p_agent", "label": "repeated-measures ANOVA p, agent (main simulated study)",
         "paper": None, "reproduced": rm["p_agent"], "unit": "p"},
    ]
    return [{**r, "kind": "simulated"} for r in rows]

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
from itertools import combinations

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

from peg_utils import paper
from peg_utils.baselines import hamming, random_levels
from peg_utils.stats import bonferroni_p, t_critical

from .survey import PRIORITY_COLUMNS, SPECS

AGENTS = ("PH", "KH", "RH")
N_LEVELS = 3
#: The paper's numbers (`peg_utils.paper`, Sec. 4.3 "Analysis"): F(df, 429), p, partial eta^2; marginal means, SE.
PAPER_ANOVA = paper.SURVEY_ANOVA.value
PAPER_MEANS = paper.SURVEY_MEANS.value
PAPER_SE = paper.SURVEY_SE.value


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

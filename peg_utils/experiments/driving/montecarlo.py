"""Can the user-study analysis fail? Many simulated studies per generative model, power, a mixed model.

- `study_statistics`: what one study reports (F and p of the agent effect, the marginal means
  PH / KH / RH, and whether H1 "PH < RH" and H2 "PH < KH" are accepted: Bonferroni p < alpha
  with the difference in the right direction). The type III F is computed with numpy least
  squares, equal to `analysis.anova_table` (tested), so hundreds of studies take seconds.
- `monte_carlo`: that, over ``n_studies`` seeded simulated studies of one `StudyModel`: under the
  null model (priorities independent of the videos) the rejection rates are false-positive rates.
- `paper_design_scores` and `analytic_power`: the paper's design (146 participants, 3 agents,
  3 batches) with Hamming scores drawn so that their expected marginal means are the paper's,
  and the power of its agent test at the paper's effect size (noncentral F).
- `model_sensitivity`: one simulated study per setting of the generative model's two free parameters
  (`BIAS_SDS` x `P_RANDOMS`): how much the means and F depend on them.
- `repeated_measures_agent_test`: agent as a within-participant factor (a repeated-measures
  ANOVA), a check of the two-way ANOVA's assumption that one person's three scores are independent.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from peg_utils import paper
from peg_utils.stats import bonferroni_p

from .analysis import AGENTS, PAPER_ANOVA, PAPER_MEANS, hamming_scores, run_analysis
from .survey import BATCHES, StudyModel, load_survey, simulate_study

ALPHA = 0.05


def _design(scores: pd.DataFrame) -> tuple[np.ndarray, dict[str, slice]]:
    """Sum-coded design of ``score ~ agent * batch``: columns and the slice of each term."""
    a = pd.Categorical(scores["agent"], categories=list(AGENTS))
    b = pd.Categorical(scores["batch"], categories=list(BATCHES))
    A = np.eye(len(AGENTS))[a.codes]
    B = np.eye(len(BATCHES))[b.codes]
    A = A[:, :-1] - A[:, [-1]]  # sum-to-zero coding: the last level is minus the others
    B = B[:, :-1] - B[:, [-1]]
    AB = (A[:, :, None] * B[:, None, :]).reshape(len(scores), -1)
    X = np.column_stack([np.ones(len(scores)), A, B, AB])
    k_a, k_b = A.shape[1], B.shape[1]
    return X, {"agent": slice(1, 1 + k_a), "batch": slice(1 + k_a, 1 + k_a + k_b),
               "agent:batch": slice(1 + k_a + k_b, None)}


def _rss(X: np.ndarray, y: np.ndarray) -> float:
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ beta
    return float(r @ r)


def _type3(X, terms, y, term: str, rss_full: float) -> tuple[float, float, int, int]:
    keep = np.ones(X.shape[1], dtype=bool)
    keep[terms[term]] = False
    df_term, df_res = int((~keep).sum()), len(y) - X.shape[1]
    F = ((_rss(X[:, keep], y) - rss_full) / df_term) / (rss_full / df_res)
    return F, float(stats.f.sf(F, df_term, df_res)), df_term, df_res


def type3_F(scores: pd.DataFrame, term: str = "agent") -> tuple[float, float, int, int]:
    """Type III F test of one term of ``score ~ agent * batch``: (F, p, df_term, df_resid)."""
    X, terms = _design(scores)
    y = scores["score"].to_numpy(dtype=float)
    return _type3(X, terms, y, term, _rss(X, y))


def study_statistics(scores: pd.DataFrame, alpha: float = ALPHA) -> dict:
    """F and p of the agent effect, the marginal means, and the verdicts on H1 (PH < RH) and H2
    (PH < KH): Bonferroni-adjusted (x3) t tests on the estimated marginal means."""
    X, terms = _design(scores)
    y = scores["score"].to_numpy(dtype=float)
    rss = _rss(X, y)
    F, p, _, df = _type3(X, terms, y, "agent", rss)
    mse = rss / df
    cells = scores.groupby(["agent", "batch"])["score"].agg(["mean", "size"])
    means = {a: cells.loc[a, "mean"].mean() for a in AGENTS}
    var = {a: mse * (1.0 / cells.loc[a, "size"]).sum() / len(BATCHES) ** 2 for a in AGENTS}
    wide = scores.pivot(index="participant_id", columns="agent", values="score")
    out = {"F_agent": F, "p_agent": p, **means, "corr_PH_KH": float(wide["PH"].corr(wide["KH"]))}
    for h, other in (("H1", "RH"), ("H2", "KH")):
        t = (means["PH"] - means[other]) / np.sqrt(var["PH"] + var[other])
        p_bonf = bonferroni_p(t, df, 3)
        out[f"{h}_accepted"] = bool(t < 0 and p_bonf < alpha)
    return out


def monte_carlo(video_scores, pegl, kmsvm, model: StudyModel, n_studies: int = 500, seed: int = 0,
                alpha: float = ALPHA) -> pd.DataFrame:
    """`study_statistics` of ``n_studies`` simulated studies (study k: ``simulate_study(seed=seed + k)``
    and random orderings from ``default_rng(seed + k)``), one row each."""
    rows = []
    for k in range(int(n_studies)):
        kept = load_survey(simulate_study(video_scores, model, seed=seed + k))
        scores = hamming_scores(kept, pegl, kmsvm, np.random.default_rng(seed + k))
        rows.append({"study": k, **study_statistics(scores, alpha)})
    return pd.DataFrame(rows)


def rejection_rates(runs: pd.DataFrame, alpha: float = ALPHA) -> dict:
    """Fraction of studies with p_agent < alpha, H1 accepted and H2 accepted (with n), each with its
    95% Wilson interval over the studies (``<name>_ci``)."""
    from statsmodels.stats.proportion import proportion_confint

    hits = {"agent_effect": runs["p_agent"] < alpha, "H1": runs["H1_accepted"], "H2": runs["H2_accepted"]}
    out = {"n": len(runs)}
    for name, hit in hits.items():
        out[name] = float(hit.mean())
        out[f"{name}_ci"] = [float(v) for v in proportion_confint(int(hit.sum()), len(runs), alpha=0.05,
                                                                  method="wilson")]
    return out


def paper_design_scores(rng: np.random.Generator, n_per_batch=(49, 49, 48), means=None) -> pd.DataFrame:
    """Hamming scores of the paper's design whose expected marginal means are ``means`` (default
    the paper's .475 / .724 / .660): each of the 3 specs disagrees independently with probability
    equal to the mean, so a score is Binomial(3, mean) / 3. Participants' agents are independent."""
    means = PAPER_MEANS if means is None else means
    rows = []
    pid = 0
    for b, n in zip(BATCHES, n_per_batch):
        for _ in range(n):
            pid += 1
            for a in AGENTS:
                rows.append({"participant_id": f"S{pid:03d}", "batch": b, "agent": a,
                             "score": rng.binomial(3, means[a]) / 3})
    return pd.DataFrame(rows)


#: The paper's agent test (Sec. 4.3): df (2, 429) over 146 participants x 3 agents.
PAPER_AGENT_DF = (PAPER_ANOVA["agent"]["df"], PAPER_ANOVA["Residual"]["df"])
PAPER_N_OBS = paper.SURVEY_PARTICIPANTS.value * len(AGENTS)


def analytic_power(partial_eta2: float, df_term: int = PAPER_AGENT_DF[0], df_resid: int = PAPER_AGENT_DF[1],
                   n_obs: int = PAPER_N_OBS, alpha: float = ALPHA) -> float:
    """Power of the F test of a term with this partial eta^2 (Cohen's f^2 = eta^2 / (1 - eta^2),
    noncentrality f^2 * n_obs as G*Power computes it): 1 - ncf.cdf(F_crit). The defaults are the
    paper's agent test."""
    f2 = partial_eta2 / (1.0 - partial_eta2)
    crit = stats.f.ppf(1 - alpha, df_term, df_resid)
    return float(stats.ncf.sf(crit, df_term, df_resid, f2 * n_obs))


def paper_power_text(power: float) -> str:
    """The line that reports `analytic_power` at the paper's own effect size and degrees of freedom."""
    return (f"analytic power at the paper's partial eta^2 = {PAPER_ANOVA['agent']['partial_eta2']}, "
            f"df {PAPER_AGENT_DF}: {power:.4f}")


#: The generative model's settings of `model_sensitivity`: a participant's persistent bias per spec
#: (`survey.StudyModel.bias_sd`) and the share who answer priorities at random (``p_random_priority``).
BIAS_SDS, P_RANDOMS = (0.2, 0.35, 0.6), (0.0, 0.2, 0.4)


def model_sensitivity(z_by_batch: dict, pegl: dict, kmsvm: dict, seed_study: int, seed_random: int,
                      bias_sds=BIAS_SDS, p_randoms=P_RANDOMS) -> pd.DataFrame:
    """One simulated study (seed ``seed_study``) per (bias_sd, p_random_priority), analysed as the main
    one (`analysis.run_analysis`, random orderings from ``seed_random``): its marginal means, the agent F
    and the interaction F, one row per setting."""
    rows = []
    for bias_sd in bias_sds:
        for p_random in p_randoms:
            model = StudyModel(bias_sd=bias_sd, p_random_priority=p_random)
            study = load_survey(simulate_study(z_by_batch, model, seed=seed_study))
            res = run_analysis(study, pegl, kmsvm, seed=seed_random)
            rows.append({"bias_sd": bias_sd, "p_random_priority": p_random, **res["means"]["mean"].round(3).to_dict(),
                         "F_agent": round(res["anova"].loc["agent", "F"], 1),
                         "F_interaction": round(res["anova"].loc["agent:batch", "F"], 2)})
    return pd.DataFrame(rows)


def calibrated_text(calibrated: pd.DataFrame) -> str:
    """The line on ``calibrated`` (`study_statistics` of `paper_design_scores` studies) beside the paper's F."""
    f = calibrated["F_agent"]
    return (f"paper design, means calibrated to the paper's ({len(calibrated)} simulated studies): F agent median "
            f"{f.median():.1f} (5%-95% {f.quantile(.05):.1f}-{f.quantile(.95):.1f}; "
            f"paper {PAPER_ANOVA['agent']['F']}), power {np.mean(calibrated['p_agent'] < ALPHA):.3f}, "
            f"H1 accepted {calibrated['H1_accepted'].mean():.3f}, H2 accepted {calibrated['H2_accepted'].mean():.3f}")


def findings_lines(res: dict, alt: dict, rates: pd.DataFrame, n_studies: int, n_null: int) -> list[str]:
    """Notebook 04's "paper vs reproduced" lines, each number beside the paper's: ``res`` and ``alt`` are
    `run_analysis` with the eq. 2 weights and with ``priorities()``, ``rates`` `acceptance_rates` per model."""
    an, mm, paper_means = res["anova"], res["means"], PAPER_MEANS
    return [
        f"- main model: PH {mm.loc['PH', 'mean']:.3f} (paper {paper_means['PH']}), KH {mm.loc['KH', 'mean']:.3f} "
        f"({paper_means['KH']}), RH {mm.loc['RH', 'mean']:.3f} ({paper_means['RH']}); F agent "
        f"{an.loc['agent', 'F']:.1f} ({PAPER_ANOVA['agent']['F']}), interaction F {an.loc['agent:batch', 'F']:.2f} "
        f"({PAPER_ANOVA['agent:batch']['F']}, p {an.loc['agent:batch', 'p']:.2g})",
        f"- PH per batch: {res['cell_means'].loc['PH'].round(2).to_dict()}",
        f"- null model: H1 accepted in {rates.loc['null', 'H1']:.1%} of {n_null} studies (false positives), "
        f"main model: {rates.loc['main', 'H1']:.1%} of {n_studies} (power); inverse model: "
        f"{rates.loc['inverse', 'H1']:.1%}",
        f"- the ANOVA's agent test alone rejects in {rates.loc['null', 'agent_effect']:.1%} of the null studies "
        f"(nominal {ALPHA:.0%}): a participant's three scores share their priorities, which the two-way ANOVA "
        "treats as independent",
        f"- the level convention: batch-3 PH {res['cell_means'].loc['PH', 3]:.2f} with the eq. 2 weights, "
        f"{alt['cell_means'].loc['PH', 3]:.2f} with priorities()",
        f"- Km+SVM vs random: KH {mm.loc['KH', 'mean']:.3f} vs RH {mm.loc['RH', 'mean']:.3f} "
        f"(paper {paper_means['KH']} vs {paper_means['RH']})",
    ]


def repeated_measures_agent_test(scores: pd.DataFrame) -> dict:
    """Repeated-measures ANOVA of the agent effect (statsmodels ``AnovaRM``): each participant scores
    all three agents, so agent is a within-participant factor; participants' overall level is taken
    out instead of treating the three scores of one person as independent (batch, between
    participants, is left to the two-way ANOVA)."""
    from statsmodels.stats.anova import AnovaRM

    table = AnovaRM(scores, depvar="score", subject="participant_id", within=["agent"]).fit().anova_table
    row = table.loc["agent"]
    return {"F": float(row["F Value"]), "df": (int(row["Num DF"]), int(row["Den DF"])), "p_agent": float(row["Pr > F"])}

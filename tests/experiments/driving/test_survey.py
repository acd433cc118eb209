"""Tests for the driving survey: schema, loader, simulated study (`survey`) and the analysis (`analysis`)."""

from itertools import product

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils import baselines as bl
from peg_utils.experiments.driving import analysis as sa
from peg_utils.experiments.driving import survey as sv
from peg_utils.peglearn import dag_weights, learn_graph, local_graph, rank_levels
from peg_utils.repro import ROOT

EXAMPLE = ROOT / "data" / "survey" / "example_format.csv"
SIMULATED = ROOT / "data" / "survey" / "simulated_study.csv"
#: per-batch video scores with the orderings of the paper's batches (phi2>phi3>phi1, phi3>phi2>phi1, ties)
VIDEOS = {1: np.tile([-0.7, 0.9, 0.0], (5, 1)), 2: np.tile([-0.9, -0.5, 0.0], (5, 1)),
          3: np.tile([-0.8, -0.8, -0.76], (5, 1))}


@pytest.fixture(scope="module")
def study():
    return sv.simulate_study(VIDEOS, seed=1)


def ordered_graphs():
    return {b: learn_graph(pd.DataFrame(z, columns=sv.SPECS), eps=0.1) for b, z in VIDEOS.items()}


# --- schema validation -------------------------------------------------------------------------


@pytest.mark.parametrize("column, value, problem", [
    ("participant_id", "  ", "missing"),
    ("batch", 4, "outside 1..3"),
    ("batch", "two", "not a number"),
    ("age", 17, "outside 18..100"),
    ("age", 30.5, "not an integer"),
    ("gender", "robot", "not one of"),
    ("games", "daily", "not one of"),
    ("likert_v3_phi2", 0, "outside 1..5"),
    ("likert_v5_phi3", 6, "outside 1..5"),
    ("overall_phi1", 4, "outside 1..3"),
    ("priority_phi2", 0, "outside 1..3"),
    ("priority_phi3", None, "missing"),
    ("attention_answer", None, "missing"),
])
def test_each_malformed_field_is_reported_with_its_row(study, column, value, problem):
    bad = study.astype(object)
    bad.loc[6, column] = value
    label = "row 7" if column == "participant_id" else r"row 7 \(P007\)"
    with pytest.raises(ValueError, match=rf"{label}: {column} = .*{problem}"):
        sv.validate_survey(bad)


def test_duplicated_ids_years_beyond_age_and_missing_columns(study):
    bad = study.copy()
    bad.loc[3, "participant_id"] = "P001"
    with pytest.raises(ValueError, match=r"row 1 \(P001\).*duplicated[\s\S]*row 4 \(P001\)"):
        sv.validate_survey(bad)
    bad = study.copy()
    bad.loc[2, ["age", "years_driving"]] = [25, 30]
    with pytest.raises(ValueError, match=r"row 3 \(P003\): years_driving = 30: exceeds"):
        sv.validate_survey(bad)
    with pytest.raises(ValueError, match=r"lacks the columns \['games'\]"):
        sv.validate_survey(study.drop(columns="games"))
    with pytest.raises(ValueError, match="no rows"):
        sv.validate_survey(study.iloc[:0])


def test_many_errors_are_listed_and_counted(study):
    bad = study.copy()
    bad["likert_v1_phi1"] = 9
    with pytest.raises(ValueError, match=r"150 invalid fields[\s\S]*and 130 more"):
        sv.validate_survey(bad)


def test_validation_types_and_normalises(study):
    raw = study.astype(str)
    raw.loc[0, "gender"] = " Female "
    out = sv.validate_survey(raw)
    assert out.loc[0, "gender"] == "female" and out["likert_v1_phi1"].dtype == np.int64
    assert out.drop(columns="gender").equals(sv.validate_survey(study).drop(columns="gender"))


# --- attention check and loading ---------------------------------------------------------------


def test_attention_filtering_keeps_146_of_150(study):
    kept = sv.load_survey(study)
    assert len(kept) == 146 and kept.attrs == {"n_recruited": 150, "n_failed_attention": 4}
    assert sv.attention_passed(kept).all()
    assert len(sv.load_survey(study, drop_failed=False)) == 150
    assert len(sv.load_survey(study, correct_answer="red")) == (study["attention_answer"] == "red").sum()


def test_a_survey_where_everyone_failed_the_check_is_a_clear_error(study):
    with pytest.raises(ValueError, match="every one of the 150 participants failed the attention check"):
        sv.load_survey(study, correct_answer="no such colour")
    assert len(sv.load_survey(study, correct_answer="no such colour", drop_failed=False)) == 150


def test_attention_ignores_case_and_spaces():
    df = pd.DataFrame({"attention_answer": [" Blue", "BLUE", "blue ", "navy", None]})
    assert sv.attention_passed(df).fillna(False).tolist() == [True, True, True, False, False]


def test_save_refuses_to_overwrite_and_round_trips(tmp_path, study):
    path = sv.save_survey(study, tmp_path / "s.csv")
    with pytest.raises(FileExistsError, match="overwrite=True"):
        sv.save_survey(study, path)
    back = sv.load_survey(path, drop_failed=False)
    assert back.equals(sv.validate_survey(study))


# --- simulated study ---------------------------------------------------------------------------


def test_simulated_study_is_reproducible_from_its_seed(study):
    assert study.equals(sv.simulate_study(VIDEOS, seed=1))
    assert not study.equals(sv.simulate_study(VIDEOS, seed=2))
    assert (study["batch"].value_counts() == 50).all() and len(study) == 150
    sv.validate_survey(study)


def test_committed_simulated_study_matches_the_seed():
    from peg_utils.experiments.driving import demos as dd
    meta, demos = dd.load()
    Z = dd.scores(demos).to_numpy()
    videos = {b: Z[meta["batch"].to_numpy() == b] for b in sv.BATCHES}
    committed = sv.load_survey(SIMULATED, drop_failed=False)
    assert committed.equals(sv.validate_survey(sv.simulate_study(videos, seed=sv.STUDY_SEED)))


def test_attentive_noiseless_participants_state_the_videos_ordering():
    model = sv.StudyModel(bias_sd=0.0, noise_sd=0.0, p_random_priority=0.0, n_attention_fail=0)
    s = sv.simulate_study(VIDEOS, model, seed=0)
    levels = sa.stated_levels(s)
    assert (levels[s["batch"] == 1] == [1, 3, 2]).all() and (levels[s["batch"] == 2] == [1, 2, 3]).all()
    assert (levels[s["batch"] == 3] == [3, 3, 3]).all()
    assert (s.loc[s["batch"] == 1, "likert_v1_phi2"] == 5).all()   # 3 + 2 * 0.9 = 4.8 -> 5


def test_bad_model_and_video_scores():
    with pytest.raises(ValueError, match="p_random_priority"):
        sv.StudyModel(p_random_priority=1.5)
    with pytest.raises(ValueError, match="batches"):
        sv.simulate_study({1: VIDEOS[1]})
    with pytest.raises(ValueError, match=r"shape \(5, 3\)"):
        sv.simulate_study({**VIDEOS, 2: np.zeros((4, 3))})


@settings(deadline=None, max_examples=100)
@given(st.lists(st.integers(-6, 6), min_size=3, max_size=3), st.sampled_from([0.0, 0.5, 1.0, 2.0]))
def test_rank_levels_are_eq2_weights_of_the_local_graph(v, tol):
    values = np.array(v, dtype=float) / 2
    assert np.array_equal(rank_levels(values, tol), dag_weights(local_graph(values, tol)))


# --- orderings and Hamming ---------------------------------------------------------------------


def test_the_27_orderings_are_every_level_assignment():
    grid = bl.all_assignments()
    assert grid.shape == (27, 3) == (3 ** 3, 3)
    assert {tuple(r) for r in grid} == set(product((1, 2, 3), repeat=3))
    draws = bl.random_levels(27_000, np.random.default_rng(0))
    counts = pd.Series(map(tuple, draws)).value_counts()
    assert len(counts) == 27 and counts.between(850, 1150).all()


def test_hamming_distance():
    assert bl.hamming([1, 3, 2], [1, 3, 2]) == 0
    assert bl.hamming([1, 3, 2], [1, 2, 3]) == pytest.approx(2 / 3)
    assert bl.hamming([[3, 3, 3], [1, 1, 1]], [1, 2, 3]).tolist() == pytest.approx([2 / 3, 2 / 3])
    # a uniform random ordering is at expected distance 2/3 from any fixed ordering
    assert bl.hamming(bl.all_assignments(), [2, 1, 3]).mean() == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match="equal length"):
        bl.hamming([1, 2], [1, 2, 3])


@settings(deadline=None, max_examples=100)
@given(*[st.lists(st.integers(1, 3), min_size=3, max_size=3)] * 2)
def test_hamming_properties(a, b):
    d = bl.hamming(a, b)
    assert 0 <= d <= 1 and d == bl.hamming(b, a) and (d == 0) == (a == b) and d * 3 == round(d * 3)


def test_peglearn_levels_are_eq2_weights():
    graphs = ordered_graphs()
    assert [sa.peglearn_levels(graphs[b]).tolist() for b in (1, 2, 3)] == [[1, 3, 2], [1, 2, 3], [3, 3, 3]]
    assert list(graphs[1].priorities().values()) == [1, 3, 2]
    assert set(graphs[3].priorities().values()) == {1}


def test_kmeans_svm_on_a_toy_set():
    """Two tight clusters that differ only in phi2: elbow k = 2, phi2 gets the top level."""
    rng = np.random.default_rng(0)
    Z = np.vstack([rng.normal([0.5, -0.8, 0.0], 0.01, (4, 3)), rng.normal([0.5, 0.8, 0.0], 0.01, (4, 3))])
    levels, info = bl.kmeans_svm_levels(Z)
    assert info["k"] == 2 and len(set(info["labels"][:4])) == 1 and info["labels"][0] != info["labels"][4]
    assert levels[1] == 3 and info["coef"][1] > 10 * max(info["coef"][0], info["coef"][2])
    assert np.all(np.diff(info["inertia"]) <= 1e-12)
    assert bl.kmeans_svm_levels(Z, k=2)[0].tolist() == levels.tolist()


def test_elbow_and_bad_inputs():
    assert bl.elbow([10.0, 2.0, 1.5, 1.2]) == 2
    assert bl.elbow([10.0, 8.0, 1.0, 0.8]) == 3
    with pytest.raises(ValueError, match="at least"):
        bl.elbow([3.0, 1.0])
    two_rows = np.array([[0.0, 0.0, 0.0]] * 3 + [[1.0, 0.0, 0.0]] * 2)
    levels, info = bl.kmeans_svm_levels(two_rows)
    assert info["k"] == 2 and levels.tolist() == [3, 2, 2]
    with pytest.raises(ValueError, match="identical scores"):
        bl.kmeans_svm_levels(np.zeros((5, 3)), k=2)
    with pytest.raises(ValueError, match="m >= 3"):
        bl.kmeans_svm_levels(np.zeros((2, 3)))


# --- the analysis ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scores(study):
    kept = sv.load_survey(study)
    pegl = {b: sa.peglearn_levels(g) for b, g in ordered_graphs().items()}
    kmsvm = {b: np.array([3, 2, 1]) for b in sv.BATCHES}
    return sa.hamming_scores(kept, pegl, kmsvm, np.random.default_rng(0))


def test_anova_degrees_of_freedom_for_146_participants(scores):
    assert len(scores) == 438 == 146 * 3
    table = sa.anova_table(scores)
    assert table["df"].to_dict() == {"agent": 2, "batch": 2, "agent:batch": 4, "Residual": 429}
    assert ((table["partial_eta2"].dropna() >= 0) & (table["partial_eta2"].dropna() <= 1)).all()


def test_anova_matches_hand_computation_on_a_balanced_design():
    rng = np.random.default_rng(3)
    cells = list(product(sa.AGENTS, sv.BATCHES))
    df = pd.DataFrame([(a, b, rng.normal({"PH": 0.4, "KH": 0.7, "RH": 0.66}[a], 0.25))
                       for a, b in cells for _ in range(10)], columns=["agent", "batch", "score"])
    grand = df["score"].mean()
    cell_mean = df.groupby(["agent", "batch"])["score"].transform("mean")
    ss_res = ((df["score"] - cell_mean) ** 2).sum()
    ss_agent = 30 * ((df.groupby("agent")["score"].mean() - grand) ** 2).sum()
    table = sa.anova_table(df)
    f_agent = (ss_agent / 2) / (ss_res / (90 - 9))
    assert table.loc["agent", "F"] == pytest.approx(f_agent)
    assert table.loc["agent", "partial_eta2"] == pytest.approx(ss_agent / (ss_agent + ss_res))
    mm = sa.marginal_means(df)
    assert mm["mean"].to_dict() == pytest.approx(df.groupby("agent")["score"].mean().to_dict())
    assert mm["se"].tolist() == pytest.approx([np.sqrt(ss_res / 81 / 30)] * 3)
    pairs = sa.pairwise_bonferroni(df)
    from scipy import stats
    diff = mm.loc["PH", "mean"] - mm.loc["KH", "mean"]
    se = np.sqrt(ss_res / 81 * 2 / 30)
    p = 2 * stats.t.sf(abs(diff / se), 81)
    assert pairs.loc["PH - KH", "p_bonferroni"] == pytest.approx(min(1, 3 * p))
    half = stats.t.ppf(1 - 0.05 / 6, 81) * se
    assert pairs.loc["PH - KH", ["ci_lo", "ci_hi"]].tolist() == pytest.approx([diff - half, diff + half])


def test_hamming_scores_need_every_batch(study):
    with pytest.raises(ValueError, match="PeGLearn levels lack the batches"):
        sa.hamming_scores(sv.load_survey(study), {1: np.ones(3)}, {b: np.ones(3) for b in sv.BATCHES},
                          np.random.default_rng(0))


def test_tiny_real_format_csv_runs_through_the_whole_analysis():
    kept = sv.load_survey(EXAMPLE)
    assert kept.attrs == {"n_recruited": 12, "n_failed_attention": 1}
    graphs = ordered_graphs()
    pegl = {b: sa.peglearn_levels(g) for b, g in graphs.items()}
    kmsvm = {b: bl.kmeans_svm_levels(np.array(VIDEOS[b]) + np.linspace(0, 0.1, 15).reshape(5, 3), k=2)[0]
             for b in sv.BATCHES}
    scores = sa.hamming_scores(kept, pegl, kmsvm, np.random.default_rng(0))
    table = sa.anova_table(scores)
    assert table.loc["Residual", "df"] == 11 * 3 - 9
    assert np.isfinite(table["F"].dropna()).all()
    assert list(sa.marginal_means(scores).index) == list(sa.AGENTS)
    assert len(sa.pairwise_bonferroni(scores)) == 3
    res = sa.run_analysis(kept, pegl, kmsvm, seed=0)
    assert res["anova"].equals(table) and res["cell_means"].shape == (3, 3)
    ph1 = scores.query("agent == 'PH' and batch == 1")["score"].mean()
    assert res["cell_means"].loc["PH", 1] == pytest.approx(ph1)
    summary = sa.batch_orderings(kept, pegl)
    cols = ["user_priority", "user_overall", "auto"]
    assert len(summary) == 9 and summary[cols].stack().between(1, 3).all()  # the questionnaire's 1..3 scales
    first = summary.iloc[0]
    assert first["user_priority"] == kept.loc[kept["batch"] == first["batch"], f"priority_{first['spec']}"].mean()


# ---- can the analysis fail? null models, Monte Carlo, power, repeated measures ----

def _agents():
    from peg_utils.experiments.driving import demos as dd
    from peg_utils.peglearn import learn_graph

    meta, demos = dd.load()
    Z = dd.scores(demos)
    Zb = {b: Z[meta["batch"].to_numpy() == b] for b in sv.BATCHES}
    pegl = {b: sa.peglearn_levels(learn_graph(Zb[b], 0.1)) for b in sv.BATCHES}
    kmsvm = {b: bl.kmeans_svm_levels(Zb[b].to_numpy(), k=2)[0] for b in sv.BATCHES}
    return {b: Zb[b].to_numpy() for b in sv.BATCHES}, pegl, kmsvm


def test_fast_type3_F_equals_the_statsmodels_anova(study):
    from peg_utils.experiments.driving import montecarlo as mc

    videos, pegl, kmsvm = _agents()
    scores = sa.hamming_scores(sv.load_survey(study), pegl, kmsvm, np.random.default_rng(0))
    table = sa.anova_table(scores)
    for term in ("agent", "batch", "agent:batch"):
        F, p, df, df_res = mc.type3_F(scores, term)
        assert F == pytest.approx(table.loc[term, "F"], rel=1e-9) and p == pytest.approx(table.loc[term, "p"], rel=1e-6)
        assert (df, df_res) == (table.loc[term, "df"], table.loc["Residual", "df"])
    stats_ = mc.study_statistics(scores)
    means = sa.marginal_means(scores)["mean"]
    assert all(stats_[a] == pytest.approx(means[a]) for a in sa.AGENTS)


def test_the_analysis_can_fail_null_and_inverse_models_reject_rarely():
    from peg_utils.experiments.driving import montecarlo as mc

    videos, pegl, kmsvm = _agents()
    rates = {p: mc.rejection_rates(mc.monte_carlo(videos, pegl, kmsvm, sv.StudyModel(priorities=p), 40, seed=7))
             for p in sv.PRIORITY_MODELS}
    assert rates["perceived"]["H1"] > 0.9          # the main model agrees with PeGLearn by construction
    assert rates["random"]["H1"] <= 0.15           # the null: PH and RH are both 2/3 in expectation
    assert rates["inverse"]["H1"] <= 0.1           # people who prioritise the weakest spec disagree with PeGLearn


def test_paper_design_scores_hit_the_paper_means_and_power_matches_statsmodels():
    from statsmodels.stats.power import FTestPowerF2

    from peg_utils.experiments.driving import montecarlo as mc

    scores = pd.concat([mc.paper_design_scores(np.random.default_rng(k)) for k in range(30)])
    means = scores.groupby("agent")["score"].mean()
    for a in sa.AGENTS:
        assert means[a] == pytest.approx(sa.PAPER_MEANS[a], abs=0.01)
    one = mc.paper_design_scores(np.random.default_rng(0))
    assert len(one) == 438 and one["participant_id"].nunique() == 146
    for eta2 in (0.01, 0.03, 0.139):
        f2 = eta2 / (1 - eta2)
        ref = FTestPowerF2().power(effect_size=f2, df_num=2, df_denom=429, alpha=0.05)  # lambda = f2 (2 + 429 + 1)
        assert mc.analytic_power(eta2, n_obs=432) == pytest.approx(ref, rel=1e-9)
    assert mc.PAPER_N_OBS == 438 and mc.PAPER_AGENT_DF == (2, 429)  # 146 participants x 3 agents; F(2, 429)
    assert mc.paper_power_text(0.5) == "analytic power at the paper's partial eta^2 = 0.139, df (2, 429): 0.5000"


def test_repeated_measures_sees_agent_within_participants():
    from peg_utils.experiments.driving import montecarlo as mc

    scores = mc.paper_design_scores(np.random.default_rng(1))
    out = mc.repeated_measures_agent_test(scores)
    assert out["df"] == (2, 290) and out["p_agent"] < 0.001
    flat = mc.paper_design_scores(np.random.default_rng(1), means=dict.fromkeys(sa.AGENTS, 0.6))  # no agent effect
    assert mc.repeated_measures_agent_test(flat)["p_agent"] > 0.01


def test_model_sensitivity_is_one_analysed_study_per_setting_and_the_settings_move_it():
    from peg_utils.experiments.driving import montecarlo as mc

    pegl = {b: sa.peglearn_levels(g) for b, g in ordered_graphs().items()}
    kmsvm = {b: np.array([3, 2, 1]) for b in sv.BATCHES}
    table = mc.model_sensitivity(VIDEOS, pegl, kmsvm, seed_study=1, seed_random=0, bias_sds=(0.2,),
                                 p_randoms=(0.0, 1.0))
    assert table[["bias_sd", "p_random_priority"]].values.tolist() == [[0.2, 0.0], [0.2, 1.0]]
    direct = sa.run_analysis(sv.load_survey(sv.simulate_study(VIDEOS, sv.StudyModel(bias_sd=0.2, p_random_priority=0.0),
                                                              seed=1)), pegl, kmsvm, seed=0)
    assert table.loc[0, "F_agent"] == round(direct["anova"].loc["agent", "F"], 1)
    assert table.loc[0, "PH"] == round(direct["means"].loc["PH", "mean"], 3)
    assert table.loc[0, "F_agent"] != table.loc[1, "F_agent"]  # every answer at random: another study


def test_decisions_record_the_seeds_and_thresholds_of_the_config():
    from peg_utils.experiments.driving import analysis as sa
    from peg_utils.experiments.driving import montecarlo as mc

    cfg = sa.config("fast")
    d = sa.decisions(cfg, "study.csv", "Blue")
    assert d["seeds"] == {"study": cfg.seed_study, "random_orderings": cfg.seed_random,
                          "montecarlo": cfg.montecarlo_seed}
    assert d["thresholds"] == {"eps": cfg.eps, "alpha": mc.ALPHA, "k_clusters": cfg.k_clusters}
    assert d["inputs"] == {"survey_csv": "study.csv", "attention": "Blue"}


def test_rank_agreement_is_one_for_the_same_order_minus_one_reversed_and_ties_count_zero():
    assert sa.rank_agreement([3, 2, 1], [3, 2, 1]) == 1.0
    assert sa.rank_agreement([3, 2, 1], [1, 2, 3]) == -1.0
    assert sa.rank_agreement([3, 2, 1], [2, 2, 2]) == 0.0
    np.testing.assert_allclose(sa.rank_agreement([[3, 2, 1]], [[3, 1, 1]]), [2 / 3])  # one tied pair


def _stated(levels) -> pd.DataFrame:
    levels = np.atleast_2d(levels)
    return pd.DataFrame({**{c: levels[:, k] for k, c in enumerate(sv.PRIORITY_COLUMNS)}, "batch": 1})


def test_hamming_scores_a_reversal_like_random_levels_and_the_rank_agreement_tells_them_apart():
    pegl = {1: np.array([3, 2, 1])}
    studies = {"main": _stated([3, 2, 1]), "inverse": _stated([1, 2, 3]),
               "null": _stated(list(product([1, 2, 3], repeat=3)))}  # every assignment once: the uniform law
    table, text = sa.direction_blindness(studies, pegl)
    np.testing.assert_allclose(table.PH_hamming, [0.0, 2 / 3, 2 / 3])
    np.testing.assert_allclose(table.PH_rank_agreement, [1.0, -1.0, 0.0], atol=1e-12)
    assert "0.667 of the specs" in text and "(0.667 over the 27 assignments)" in text
    assert "-1.00 under the inverse model, +0.00 under the null, +1.00 under the main model" in text


def test_the_marginal_means_are_set_beside_the_papers_in_agent_order():
    means = pd.DataFrame({"mean": [0.6, 0.4, 0.7], "se": [0.02, 0.03, 0.04]}, index=["RH", "PH", "KH"])
    series, errors = sa.means_beside_paper(means)
    np.testing.assert_allclose(series["ours (simulated)"], [0.4, 0.7, 0.6])  # PH, KH, RH
    np.testing.assert_allclose(series["paper"], [sa.PAPER_MEANS[a] for a in sa.AGENTS])
    np.testing.assert_allclose(errors["ours (simulated)"], [0.03, 0.04, 0.02])
    assert (errors["paper"] == sa.PAPER_SE).all() and errors.keys() == series.keys()


def test_the_marginal_means_table_carries_the_papers_mean_and_se_per_agent():
    means = pd.DataFrame({"mean": [0.6, 0.4, 0.7], "se": [0.02, 0.03, 0.04]}, index=["RH", "PH", "KH"])
    table = sa.means_with_paper(means)
    assert table.loc["PH", "paper_mean"] == sa.PAPER_MEANS["PH"] and (table["paper_se"] == sa.PAPER_SE).all()
    assert table.loc["RH", "mean"] == 0.6  # ours untouched


def test_the_anova_table_carries_the_papers_f_and_p_per_effect():
    anova = pd.DataFrame({"df": [2.0, 2.0], "F": [30.0, 1.5], "p": [1e-9, 0.2], "partial_eta2": [0.2, 0.01],
                          "sum_sq": [1.0, 0.1]}, index=["agent", "batch"])
    table = sa.anova_with_paper(anova)
    assert table.loc["agent", "paper_F"] == sa.PAPER_ANOVA["agent"]["F"] and "sum_sq" not in table
    assert table.loc["agent", "F"] == 30.0  # ours untouched


def test_the_paper_comparison_lines_set_each_number_beside_the_papers():
    from peg_utils.experiments.driving import montecarlo as mc

    calibrated = pd.DataFrame({"F_agent": [30.0, 34.0, 40.0], "p_agent": [0.01, 0.2, 0.001],
                               "H1_accepted": [True, False, True], "H2_accepted": [True, True, True]})
    assert mc.calibrated_text(calibrated) == (
        "paper design, means calibrated to the paper's (3 simulated studies): F agent median 34.0 "
        f"(5%-95% 30.4-39.4; paper {sa.PAPER_ANOVA['agent']['F']}), power 0.667, H1 accepted 0.667, H2 accepted 1.000")
    cells = pd.DataFrame({1: [0.2], 2: [0.4], 3: [0.6]}, index=["PH"])
    res = {"anova": pd.DataFrame({"F": [70.0, 14.0], "p": [1e-20, 1e-10]}, index=["agent", "agent:batch"]),
           "means": pd.DataFrame({"mean": [0.4, 0.77, 0.61]}, index=["PH", "KH", "RH"]), "cell_means": cells}
    rates = pd.DataFrame({"H1": [1.0, 0.009, 0.06], "agent_effect": [1.0, 0.073, 0.5]},
                         index=["main", "null", "inverse"])
    lines = mc.findings_lines(res, {"cell_means": cells * 2}, rates, 500, 5000)
    assert lines[0].startswith(f"- main model: PH 0.400 (paper {sa.PAPER_MEANS['PH']})")
    assert "- PH per batch: {1: 0.2, 2: 0.4, 3: 0.6}" in lines
    assert "H1 accepted in 0.9% of 5000 studies (false positives), main model: 100.0% of 500" in lines[2]
    assert "7.3% of the null studies (nominal 5%)" in lines[3] and "0.60 with the eq. 2 weights, 1.20" in lines[4]


def test_same_edges_as_paper_compares_the_edge_sets_only():
    from peg_utils import paper
    from peg_utils.experiments.driving import analysis as sa
    from peg_utils.peglearn import PerformanceGraph

    edges = paper.DRIVING_EDGES.value[2]
    specs = ["phi1", "phi2", "phi3"]
    assert sa.same_edges_as_paper(PerformanceGraph.from_edges(specs, [(u, v, 0.3) for u, v in edges]), 2)
    assert not sa.same_edges_as_paper(PerformanceGraph.from_edges(specs, [(u, v, 1.0) for u, v in edges[:-1]]), 2)

"""Notebook 01's decision rules: parity, m* with its bootstrap, the ratio in the claim's direction, the
policy-agreement gap and the edge counts behind 'similar graphs'."""

import numpy as np
import pandas as pd
import pytest

from peg_utils.experiments.grid import experiment as ge
from peg_utils.experiments.grid import rules
from peg_utils.peglearn import PerformanceGraph


def study(success: dict, layouts=3, seeds=2, noise=0.0, seed=0) -> pd.DataFrame:
    """Sample-size study rows: success[method][m] on every layout and seed (plus optional noise)."""
    rng = np.random.default_rng(seed)
    return pd.DataFrame([{"method": meth, "m": m, "layout": k, "seed": s,
                          "success": float(np.clip(v + noise * rng.standard_normal(), 0, 1))}
                         for meth, curve in success.items() for m, v in curve.items()
                         for k in range(layouts) for s in range(seeds)])


CURVES = {"peglearn": {2: 0.5, 8: 0.9, 32: 0.9}, "manual": {2: 0.9, 8: 0.9, 32: 0.9},
          "maxent": {2: 0.1, 8: 0.1, 32: 0.95}, "mce": {2: 0.2, 8: 0.3, 32: 0.3}}
OPTIMAL = {0: 1.0, 1: 1.0, 2: 1.0}


def test_m_star_points_agree_with_the_notebook_rule_and_the_ratio_reads_in_the_claims_direction():
    runs = study(CURVES)
    boot = rules.m_star_bootstrap(runs, OPTIMAL, resamples=200)
    assert boot["m_star"] == ge.m_needed(ge.summarize(runs, ["method", "m"]), 1.0)
    assert boot["m_star"] == {"peglearn": 8, "manual": 2, "maxent": 32, "mce": None}
    assert boot["ratio"] == pytest.approx(8 / 32)  # m*(PeGLearn) / m*(best IRL): <= 1/4 supports the claim
    assert boot["ratio_ci"] == [pytest.approx(0.25), pytest.approx(0.25)]  # no noise: every resample alike
    assert boot["p_ratio_at_most_bound"] == 1.0 and boot["p_undefined"] == 0.0


def test_an_m_star_beyond_the_study_is_censored_and_both_censored_is_undefined():
    never = {m: 0.1 for m in (2, 8, 32)}
    boot = rules.m_star_bootstrap(study({"peglearn": CURVES["peglearn"], "manual": never, "maxent": never,
                                         "mce": never}), OPTIMAL, resamples=100)
    assert boot["censored"] == 64 and boot["ratio"] == pytest.approx(8 / 64)  # IRL never reaches: a bound
    undefined = rules.m_star_bootstrap(study({k: never for k in ge.METHODS}), OPTIMAL, resamples=100)
    assert undefined["ratio"] is None and undefined["ratio_ci"] is None and undefined["p_undefined"] == 1.0
    assert "undefined" in rules.ratio_text(undefined)


def test_the_bootstrap_spreads_with_the_seeds_and_is_seeded():
    runs = study(CURVES, layouts=5, seeds=4, noise=0.15)
    a, b = (rules.m_star_bootstrap(runs, {k: 1.0 for k in range(5)}, resamples=300, seed=1) for _ in range(2))
    assert a == b
    lo, hi = a["m_star_ci"]["peglearn"]
    assert lo <= 8 <= hi and hi > lo  # noisy seeds move m* between resamples


def test_the_bootstrap_refuses_an_incomplete_study():
    runs = study(CURVES).iloc[1:]
    with pytest.raises(ValueError, match="every \\(method, m, layout, seed\\)"):
        rules.m_star_bootstrap(runs, OPTIMAL)


def test_parity_table_uses_the_margin_rule():
    rows = [{"size": 5, "layout": k, "method": meth, "seed": 0, "success": v}
            for k, (a, b) in enumerate([(0.80, 0.81), (0.82, 0.80), (0.79, 0.80)])
            for meth, v in (("peglearn", a), ("manual", b))]
    table = rules.parity_table(pd.DataFrame(rows))
    assert table["verdict"].tolist() == ["consistent"]
    far = pd.DataFrame([{**r, "success": r["success"] - 0.5 * (r["method"] == "peglearn")} for r in rows])
    assert rules.parity_table(far)["verdict"].tolist() == ["differs"]


def test_agreement_gap_is_paired_by_layout_and_missing_with_one_seed():
    agree = pd.DataFrame([{"size": 5, "layout": k, "seed": s, "PeGLearn vs user DAG": 0.80 + 0.01 * k,
                           "user DAG, seed i vs i+1": 0.82 + 0.01 * k} for k in range(4) for s in range(2)]
                         + [{"size": 15, "layout": k, "seed": 0, "PeGLearn vs user DAG": 0.5,
                             "user DAG, seed i vs i+1": np.nan} for k in range(4)])
    gap = rules.agreement_gap(agree)
    assert gap.loc[5, "gap"] == pytest.approx(-0.02) and gap.loc[5, "verdict"] == "consistent"
    assert gap.loc[15, "verdict"] == "missing" and np.isnan(gap.loc[15, "gap"])


def test_graph_counts_count_matched_and_reversed_user_edges():
    class R:
        def __init__(self, graph, scores):
            self.graph, self.demo_scores = graph, np.asarray(scores)

    user = ge.user_graph()
    flipped = PerformanceGraph.from_edges(list(user.specs), [("phi2", "phi1"), ("phi1", "phi3"), ("phi2", "phi3")])
    lfd = {(5, 0): {"peglearn": R(user, [3, 1, 2]), "manual": R(user, [3, 1, 2])},
           (5, 1): {"peglearn": R(flipped, [3, 1, 2]), "manual": R(user, [1, 3, 2])}}
    counts = rules.graph_counts(lfd, user)
    assert counts["matched"].tolist() == [3, 2] and counts["reversed"].tolist() == [0, 1]
    assert counts["same ordering"].tolist() == [True, False]
    assert counts["same demo ranking"].tolist() == [True, False]


def test_decisions_record_every_threshold_and_seed():
    d = rules.decisions(ge.config("fast"))
    assert d["thresholds"]["parity_margin"] == rules.PARITY_MARGIN and d["thresholds"]["ratio_bound"] == 0.25
    assert d["seeds"]["bootstrap"] == rules.BOOTSTRAP_SEED and d["seeds"]["layouts"] == [0, 1]


def test_reward_dilution_tracks_failed_demonstrations_crossing_the_optimal_route():
    """On the committed 8x8 layout 0, adding demonstrations (more failures among them) turns more of the
    optimally reachable cells negative: the reward rule's mean over visits, which the notebook discusses."""
    from peg_utils.experiments.grid import demos as dg
    from peg_utils.experiments.grid import discussion as gd

    table = gd.reward_dilution({0: dg.load(8, dg.P_MAIN, layout=0)}, (2, 128))
    assert table.index.tolist() == [2, 128]
    assert ((table["reachable cells with R < 0"] >= 0) & (table["reachable cells with R < 0"] <= 1)).all()
    assert table.loc[128, "reachable cells with R < 0"] > table.loc[2, "reachable cells with R < 0"]
    assert (table["M = max |R|"] > 0).all() and (table["mean R / M on reachable cells"].abs() <= 1).all()

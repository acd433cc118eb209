"""Notebook 01's DAG sensitivity grid: it reproduces the notebook's own DAGs at its choices, and its text."""

import pandas as pd

from peg_utils.analysis import compare_edges
from peg_utils.experiments.grid import demos as dg
from peg_utils.experiments.grid import experiment as ge
from peg_utils.experiments.grid import sensitivity as gs


def test_at_the_notebooks_choices_the_grid_learns_the_notebooks_dags():
    demos = {(n, 0): dg.load(n, dg.P_MAIN, layout=0) for n in (5, 8)}
    table = gs.grid(demos, eps_values=(ge.EPS, 0.3), scales=(ge.TANH_SCALE,), deadlines=(1.0,), m_values=(8,))
    at = table[table["eps"] == ge.EPS].iloc[0]
    graphs = [ge.lfdstl_rewards(d.first(8), "peglearn").graph for d in demos.values()]
    compared = [compare_edges(g, ge.user_graph()) for g in graphs]
    assert at["matched"] == sum(c["matched"] for c in compared)
    assert at["reversed"] == sum(c["reversed"] for c in compared)
    assert at["of"] == 6 and at["grids"] == 2
    assert at["phi1 on top"] == sum(gs.phi1_on_top(g) for g in graphs)
    assert table[table["eps"] == 0.3].iloc[0]["matched"] <= at["matched"]  # a larger eps keeps fewer edges


def test_phi1_on_top_needs_both_of_its_edges():
    from peg_utils.peglearn import PerformanceGraph
    specs = ["phi1", "phi2", "phi3"]
    assert gs.phi1_on_top(ge.user_graph())
    assert not gs.phi1_on_top(PerformanceGraph.from_edges(specs, [("phi1", "phi2"), ("phi2", "phi3")]))


def test_the_text_reports_the_chosen_cell_and_says_why_phi1_is_not_on_top_only_when_the_scores_say_so():
    rows = [{"m": 8, "deadline": 1.0, "scale": s, "eps": 0.1, "grids": 15, "matched": mt, "reversed": rv, "of": 45,
             "same ordering": 0, "phi1 on top": top} for s, mt, rv, top in ((1.0, 29, 12, 0), (2.0, 33, 5, 3))]
    table, chosen = pd.DataFrame(rows), {"m": 8, "deadline": 1.0, "scale": 1.0, "eps": 0.1}
    low = gs.text(table, chosen, pd.Series({"phi1": -0.13, "phi2": 0.12, "phi3": -0.73}))
    assert "match 29 of the user DAG's 45 edges and reverse 12" in low and "scale 1 / 2: matched 29 / 33" in low
    assert "Alg. 1 puts phi2 above phi1" in low and "more than 3 of 15 grids" in low
    high = gs.text(table, chosen, pd.Series({"phi1": 0.5, "phi2": 0.12, "phi3": -0.73}))
    assert "phi1 is not below phi2" in high and "Alg. 1 puts phi2 above phi1" not in high

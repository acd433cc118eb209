"""peg_utils.experiments.mir.constant_specs: the specs that rank nothing, and notebook 03's reading of them, each
finding in it following the data it is given."""

import numpy as np
import pandas as pd

from peg_utils.experiments.mir import constant_specs as mcs
from peg_utils.peglearn import PerformanceGraph

SPECS = ["phi_g", "phi_v", "phi_w", "phi_s", "phi_t"]


def _raw(n=12, w_spread=0.026):
    rng = np.random.default_rng(0)
    return pd.DataFrame({"phi_g": rng.uniform(-1, 1, n), "phi_v": np.full(n, 0.5),
                         "phi_w": 0.7 + np.linspace(0, w_spread, n), "phi_s": rng.uniform(-1, 1, n),
                         "phi_t": rng.uniform(-1, 1, n)})


def test_constant_specs_and_their_effect_on_the_ranking():
    rng = np.random.default_rng(0)
    Z = pd.DataFrame({"g": rng.uniform(-1, 1, 12), "v": np.full(12, 0.76), "s": rng.uniform(-1, 1, 12)})
    assert mcs.constant_specs(Z) == ["v"]
    out = mcs.ranking_without(Z, ["v"], eps=0.1)
    assert set(out["weights_without"]) == {"g", "s"} and -1 <= out["rank_corr"] <= 1


def test_the_speed_specs_reading_takes_the_caps_from_the_env_and_its_findings_from_the_data():
    on_top = PerformanceGraph.from_edges(SPECS, [("phi_v", "phi_g"), ("phi_w", "phi_g"), ("phi_v", "phi_s")])
    same = {"weights_without": {"phi_g": 2}, "rank_corr": 1.0}
    text = mcs.speed_specs_text(_raw(), on_top, ["phi_v"], same)
    assert "capped at 0.5 m/s and 0.7 rad/s (50% and 47% of the robot's 1.0 m/s and 1.5 rad/s)" in text
    assert "over the 12 demonstrations (constant: phi_v)" in text and "spread by 0.000 m/s and 0.026 rad/s" in text
    assert "so phi_v and phi_w sit on top of the DAG" in text and "not the order of the demonstrations" in text
    reordered = mcs.speed_specs_text(_raw(), on_top, ["phi_v"], {**same, "rank_corr": 0.8})  # the control
    assert "also reorders the demonstrations" in reordered and "not the order" not in reordered
    below = PerformanceGraph.from_edges(SPECS, [("phi_g", "phi_w"), ("phi_g", "phi_v")])
    assert "neither sits on top of the DAG" in mcs.speed_specs_text(_raw(), below, ["phi_v"], same)
    one = PerformanceGraph.from_edges(SPECS, [("phi_g", "phi_w")])
    assert "so phi_v sits on top of the DAG" in mcs.speed_specs_text(_raw(), one, ["phi_v"], same)
    varied = mcs.speed_specs_text(_raw(), on_top, [], same)
    assert "(constant: none)" in varied and "No spec is constant over these demonstrations" in varied

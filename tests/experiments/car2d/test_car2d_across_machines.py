"""Notebook 02's comparison of one seed's runs on two machines: outcomes, reward ranges and the share that learns."""

import pandas as pd
import pytest

from peg_utils import repro
from peg_utils.experiments.car2d import report as cr
from peg_utils.stats import fisher_exact_p


def _runs(success, lo, **extra):
    n = len(success)
    return pd.DataFrame({"dag": ["peglearn"] * (n // 2) + ["manual"] * (n - n // 2), "seed": list(range(n // 2)) * 2,
                         "success": success, "reward_lo": lo, "reward_hi": [0.7] * n, **extra})


def test_the_comparison_pairs_runs_by_dag_and_seed_and_says_which_flipped():
    then = _runs([1.0, 0.0, 1.0, 0.99], [-0.24, -0.23, -0.30, -0.31], cpu=["X"] * 4, commit=["aaa"] * 4,
                 timesteps=[600] * 4)
    now = _runs([0.96, 0.0, 0.0, 0.0], [-0.245, -0.23, -0.313, -0.31])
    table = cr.across_machines(then, now, timesteps=600)
    assert table[["dag", "seed"]].values.tolist() == [["peglearn", 0], ["peglearn", 1], ["manual", 0], ["manual", 1]]
    assert table.range_moved.max() == pytest.approx(0.013)
    text = cr.across_machines_text(table, {"cpu": "X", "commit": "aaa"}, {"cpu": "Y", "commit": "bbb"})
    assert "1.00 -> 0.96, 0.00 -> 0.00" in text and "2 of 4 runs changed" in text and "up to 0.013" in text
    assert "not reproducible across machines" in text and "code around the runs changed" in text
    assert "3 of 4 then, 1 of 4 now" in text and f"p = {fisher_exact_p(3, 4, 1, 4):.2f}" in text
    same_code = cr.across_machines_text(table, {"cpu": "X", "commit": "aaa"}, {"cpu": "Y", "commit": "aaa"})
    assert "code around the runs" not in same_code


def test_no_flip_says_no_flip_and_another_budget_compares_nothing():
    then = _runs([1.0, 0.0], [-0.2, -0.2], cpu=["X"] * 2, commit=["aaa"] * 2, timesteps=[600] * 2)
    table = cr.across_machines(then, _runs([1.0, 0.0], [-0.2, -0.2]), timesteps=600)
    text = cr.across_machines_text(table, {"cpu": "X", "commit": "aaa"}, {"cpu": "Y", "commit": "aaa"})
    assert "0 of 2 runs changed" in text and "not reproducible" not in text and "no evidence" in text
    assert cr.across_machines(then, _runs([1.0, 0.0], [-0.2, -0.2]), timesteps=2_000).empty
    assert "nothing to compare" in cr.across_machines_text(pd.DataFrame(), {}, {})


def test_fisher_exact_p_is_one_for_equal_shares_and_small_for_opposite_ones():
    assert fisher_exact_p(3, 6, 3, 6) == pytest.approx(1.0)
    assert fisher_exact_p(10, 10, 0, 10) < 1e-4


def test_the_archive_is_the_three_seed_run_on_the_other_cpu():
    archive = pd.read_csv(repro.ROOT / "results" / "02_car2d" / cr.ARCHIVE_OTHER_CPU)
    assert sorted(archive.seed.unique()) == [0, 1, 2] and set(archive.dag) == {"peglearn", "manual"}
    assert archive.cpu.nunique() == archive.commit.nunique() == archive.timesteps.nunique() == 1

"""peg_utils.stats: the one home of the package's intervals, differences, Bonferroni and clipping."""

import warnings

import numpy as np
import pytest
from scipy import stats as sps

from peg_utils import stats


def test_t_interval_is_the_95_percent_t_interval_unclipped():
    x = [0.7, 0.8, 0.75, 0.9, 0.6]
    mean, half = stats.t_interval(x)
    ref = sps.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=sps.sem(x))
    assert mean == pytest.approx(np.mean(x)) and (mean - half, mean + half) == pytest.approx(ref)
    mean, half = stats.t_interval([0.0, 1.0, 1.0])
    assert mean + half > 1.0 and mean - half < 0.0  # unclipped: the informativeness rule reads this half-width
    assert stats.t_interval([0.4]) == (0.4, 0.0)
    mean, half = stats.t_interval([0.7, 0.8, 0.9])
    assert mean == pytest.approx(0.8) and half == pytest.approx(4.3027 * 0.1 / np.sqrt(3), rel=1e-4)


@pytest.mark.parametrize("bad", [[], [[0.5, 0.6]], [0.5, np.nan]])
def test_bad_values_are_refused(bad):
    with pytest.raises(ValueError, match="values"):
        stats.t_interval(bad)


def test_rates_clip_to_0_1_and_differences_to_minus_1_1():
    assert stats.rate_interval([0.0, 1.0, 1.0])[1] == [0.0, 1.0]
    assert stats.rate_interval([0.4]) == (0.4, [0.4, 0.4])
    mean, (lo, hi) = stats.paired_difference([-0.9, 0.9, 0.8])
    assert lo == -1.0 and hi == 1.0 and mean == pytest.approx(0.8 / 3)
    diff, (lo, hi) = stats.welch_difference([0.0, 0.9, 0.0], [1.0, 0.1, 1.0])
    ref = sps.ttest_ind([0.0, 0.9, 0.0], [1.0, 0.1, 1.0], equal_var=False).confidence_interval(0.95)
    assert ref.low < -1.0 and lo == -1.0 and hi == pytest.approx(min(1.0, ref.high))


def test_welch_is_scipys_interval_and_a_point_only_when_neither_arm_spreads():
    a, b = [0.8, 0.7, 0.9], [0.6, 0.65, 0.8]
    diff, (lo, hi) = stats.welch_difference(a, b)
    ref = sps.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert diff == pytest.approx(np.mean(a) - np.mean(b)) and (lo, hi) == pytest.approx((ref.low, ref.high))
    assert stats.welch_difference([0.5, 0.5], [0.4, 0.4]) == (pytest.approx(0.1), [pytest.approx(0.1)] * 2)
    _, (lo, hi) = stats.welch_difference([1.0, 1.0, 1.0], [0.2, 0.5, 0.8])  # one arm without spread: an interval
    with warnings.catch_warnings():  # scipy warns of the arm without spread
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = sps.ttest_ind([1.0, 1.0, 1.0], [0.2, 0.5, 0.8], equal_var=False).confidence_interval(0.95)
    assert hi - lo > 0.5 and (lo, hi) == pytest.approx((max(-1.0, ref.low), min(1.0, ref.high)))


def test_bonferroni_adjusts_the_critical_value_and_the_p_value():
    assert stats.t_critical(20) == pytest.approx(sps.t.ppf(0.975, 20))
    assert stats.t_critical(20, comparisons=3) == pytest.approx(sps.t.ppf(1 - 0.05 / 6, 20))
    assert stats.bonferroni_p(2.0, 20, 3) == pytest.approx(3 * 2 * sps.t.sf(2.0, 20))
    assert stats.bonferroni_p(0.1, 20, 3) == 1.0  # capped
    with pytest.raises(ValueError, match="comparisons"):
        stats.t_critical(20, comparisons=0)


def test_seeds_for_half_width_inverts_the_welch_interval():
    from peg_utils.stats import seeds_for_half_width

    a, b = [0.0, 0.86, 0.5, 0.3], [0.8, 0.7, 0.9, 0.6]
    n = seeds_for_half_width(a, b, 0.10)
    va, vb = np.var(a, ddof=1), np.var(b, ddof=1)
    for k, inside in ((n, True), (n - 1, False)):  # n seeds per arm reach the half-width, n - 1 do not
        df = (va + vb) ** 2 / ((va ** 2 + vb ** 2) / (k - 1))
        assert bool(sps.t.ppf(0.975, df) * np.sqrt((va + vb) / k) <= 0.10) is inside
    assert seeds_for_half_width([0.0, 0.0], [0.0, 0.0], 0.1) is None  # no spread: seeds cannot help
    assert seeds_for_half_width(a, b, 1e-6, most=50) == 51


def test_probability_of_improvement_and_interquartile_mean_match_direct_counts():
    from peg_utils.stats import interquartile_mean, probability_of_improvement, stratified_bootstrap

    assert probability_of_improvement([1.0, 0.0], [0.5]) == 0.5
    assert probability_of_improvement([0.9, 0.8, 0.7], [0.1, 0.2]) == 1.0
    assert probability_of_improvement([0.5, 0.5], [0.5]) == 0.5  # ties count half
    assert interquartile_mean([0, 1, 2, 3, 100, 200, 300, 400]) == np.mean([2, 3, 100, 200])
    # floor(n / 4) whole runs dropped at each end, as rliable's IQM (not 1.25 runs weighted off each end: 1.6)
    assert interquartile_mean([4, 0, 1, 0, 4]) == pytest.approx(5 / 3)
    assert interquartile_mean([5, 0, 1, 2, 3, 4, 100]) == pytest.approx(3.0)
    point, (lo, hi) = stratified_bootstrap(probability_of_improvement, [[0.9, 0.8, 0.1], [0.2, 0.3]], seed=1)
    assert point == pytest.approx(2 / 3) and 0 <= lo <= point <= hi <= 1

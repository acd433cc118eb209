"""Statistics: the seeds needed for a Welch half-width, and the bootstrap's central 95% interval."""

import numpy as np
import pytest
from scipy import stats as scipy_stats

from peg_utils import stats


def arms_with_spread(sd: float, n: int) -> np.ndarray:
    """n evenly spaced values whose sample standard deviation (ddof 1) is sd."""
    z = np.arange(n, dtype=float)
    return sd * (z - z.mean()) / z.std(ddof=1)


def welch_half_width(a, b) -> float:
    ci = scipy_stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    return (ci.high - ci.low) / 2


@pytest.mark.parametrize("a, b, half_width", [
    ([0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0, 1.0], 0.5),
    ([0.0, 1.0], [0.5, 0.5, 0.6], 1.0),
])
def test_seeds_for_half_width_is_the_fewest_seeds_whose_welch_interval_is_that_narrow(a, b, half_width):
    """Arms spread as a and b with n seeds each give scipy's Welch interval of half-width <= h; n - 1 do not."""
    n = stats.seeds_for_half_width(a, b, half_width)
    sa, sb = np.std(a, ddof=1), np.std(b, ddof=1)
    assert welch_half_width(arms_with_spread(sa, n), arms_with_spread(sb, n)) <= half_width
    assert welch_half_width(arms_with_spread(sa, n - 1), arms_with_spread(sb, n - 1)) > half_width


def test_stratified_bootstrap_interval_is_the_central_95_percent_of_the_resampled_statistic():
    seen = []

    def mean_difference(a, b):
        value = float(a.mean() - b.mean())
        seen.append(value)
        return value

    a, b = np.linspace(0.0, 1.0, 7), np.array([0.1, 0.4, 0.2, 0.9, 0.3])
    point, (lo, hi) = stats.stratified_bootstrap(mean_difference, [a, b], n_resamples=400, seed=3)
    draws = np.array(seen[:400])  # the resamples come first, then the statistic on the data itself
    assert point == pytest.approx(a.mean() - b.mean()) and seen[-1] == point
    assert [lo, hi] == pytest.approx(list(np.percentile(draws, [2.5, 97.5])))
    inside = np.mean((draws >= lo) & (draws <= hi))
    assert 0.94 <= inside <= 0.96

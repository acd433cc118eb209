"""The package's statistics in one place: 95% intervals over seeds or layouts, paired and Welch
differences, Bonferroni adjustment, and one clipping convention.

Clipping: an interval for a rate (a success rate, a fraction) is clipped to [0, 1] (`RATE_RANGE`),
one for a difference of rates to [-1, 1] (`DIFFERENCE_RANGE`): no rate lies outside them, so the
clipped interval still covers what the unclipped one does. Whether an interval is informative is
judged on the unclipped half-width, which `t_interval` returns.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

#: The fewest training seeds whose mean gets a 95% interval over seeds: in a full-budget metrics row beside the
#: paper's number (fewer: the row is written as missing, its per-seed values kept) and as a band in a figure.
MIN_SEEDS = 3

RATE_RANGE = (0.0, 1.0)
DIFFERENCE_RANGE = (-1.0, 1.0)
LEVEL = 0.95


def _values(values) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size == 0 or not np.isfinite(x).all():
        raise ValueError(f"values must be a non-empty 1-D array of finite numbers, got {values!r}")
    return x


def t_interval(values) -> tuple[float, float]:
    """Mean of ``values`` and the half-width of its 95% t-interval (0 for a single value), unclipped."""
    x = _values(values)
    half = float(stats.t.ppf(0.5 + LEVEL / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0
    return float(x.mean()), half


def clip(low: float, high: float, bounds: tuple[float, float]) -> list[float]:
    """``[low, high]`` clipped to ``bounds`` (e.g. `RATE_RANGE`)."""
    return [max(bounds[0], float(low)), min(bounds[1], float(high))]


def rate_interval(values) -> tuple[float, list[float]]:
    """Mean and 95% t-interval of rates (e.g. per-seed or per-layout success), clipped to `RATE_RANGE`."""
    mean, half = t_interval(values)
    return mean, clip(mean - half, mean + half, RATE_RANGE)


def paired_difference(differences) -> tuple[float, list[float]]:
    """Mean of paired differences of rates (one per layout or seed) and its 95% t-interval, clipped to
    `DIFFERENCE_RANGE`."""
    mean, half = t_interval(differences)
    return mean, clip(mean - half, mean + half, DIFFERENCE_RANGE)


def welch_difference(a, b) -> tuple[float, list[float]]:
    """mean(a) - mean(b) of rates over independent seeds and its 95% Welch t-interval, clipped to
    `DIFFERENCE_RANGE`; a point only when neither arm has any spread."""
    a, b = _values(a), _values(b)
    diff = float(a.mean() - b.mean())
    if a.var() == 0 and b.var() == 0:
        return diff, [diff, diff]
    with warnings.catch_warnings():  # an arm without spread (all seeds 1.0) is expected, not a precision loss
        warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
        ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(LEVEL)
    return diff, clip(ci.low, ci.high, DIFFERENCE_RANGE)


def t_critical(df: float, comparisons: int = 1) -> float:
    """The two-sided 95% t critical value at ``df``, Bonferroni-adjusted for ``comparisons`` tests."""
    if comparisons < 1:
        raise ValueError(f"comparisons must be >= 1, got {comparisons}")
    return float(stats.t.ppf(1 - (1 - LEVEL) / (2 * comparisons), df))


def bonferroni_p(t: float, df: float, comparisons: int) -> float:
    """The two-sided p of a t statistic at ``df``, Bonferroni-adjusted: min(1, comparisons x p)."""
    if comparisons < 1:
        raise ValueError(f"comparisons must be >= 1, got {comparisons}")
    return min(1.0, comparisons * 2 * float(stats.t.sf(abs(t), df)))


def seeds_for_half_width(a, b, half_width: float, most: int = 10_000) -> int | None:
    """Seeds per arm for which the 95% Welch interval of mean(a) - mean(b) would have ``half_width``
    (unclipped), if the arms spread as ``a`` and ``b`` do (sample variances, equal seeds per arm): the
    smallest n with t(df) sqrt((s_a^2 + s_b^2) / n) <= half_width, df from Welch-Satterthwaite.
    ``most`` + 1 means "more than ``most``"; None when neither arm varies (more seeds of the same
    say nothing new)."""
    a, b = _values(a), _values(b)
    if not half_width > 0 or a.size < 2 or b.size < 2:
        raise ValueError(f"need half_width > 0 and >= 2 values per arm, got {half_width}, {a.size}, {b.size}")
    va, vb = a.var(ddof=1), b.var(ddof=1)
    if va + vb == 0:
        return None
    for n in range(2, most + 1):
        df = (va + vb) ** 2 / ((va ** 2 + vb ** 2) / (n - 1))
        if stats.t.ppf(0.5 + LEVEL / 2, df) * np.sqrt((va + vb) / n) <= half_width:
            return n
    return most + 1


def probability_of_improvement(a, b) -> float:
    """P(X > Y) + P(X = Y) / 2 for X a run of arm ``a`` and Y one of arm ``b`` (the Mann-Whitney
    statistic over all pairs of runs): the chance that a run of ``a`` beats a run of ``b``."""
    a, b = _values(a), _values(b)
    return float((a[:, None] > b[None, :]).mean() + 0.5 * (a[:, None] == b[None, :]).mean())


def interquartile_mean(values) -> float:
    """Mean of the middle 50% of ``values``: a quarter of them, rounded down, dropped at each end
    (scipy's ``trim_mean(values, 0.25)``, as rliable computes its IQM), robust to one outlying run
    where the mean is not."""
    return float(stats.trim_mean(_values(values), 0.25))


def stratified_bootstrap(statistic, arms, n_resamples: int = 2000, seed: int = 0) -> tuple[float, list[float]]:
    """``statistic(*arms)`` and its 95% percentile interval when each arm's runs are resampled with
    replacement on their own (the strata), as is done for few training runs per agent."""
    arms = [_values(a) for a in arms]
    rng = np.random.default_rng(seed)
    draws = [statistic(*(a[rng.integers(0, a.size, a.size)] for a in arms)) for _ in range(int(n_resamples))]
    lo, hi = np.percentile(draws, [50 * (1 - LEVEL), 50 * (1 + LEVEL)])
    return float(statistic(*arms)), [float(lo), float(hi)]


def fisher_exact_p(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided Fisher exact p-value that ``k1`` of ``n1`` and ``k2`` of ``n2`` (e.g. seeds that learned
    the task, on two machines) come from one share."""
    from scipy.stats import fisher_exact

    return float(fisher_exact([[k1, n1 - k1], [k2, n2 - k2]])[1])

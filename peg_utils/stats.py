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

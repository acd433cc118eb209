"""Independent runs (seeds, layouts, agents): executing them in parallel, and their success over seeds.

`run_parallel(fn, items)` calls ``fn(item)`` for every item and returns the results in the order of
``items``. Locally it uses joblib's loky backend with one worker per core. With a Dask scheduler
address (argument ``scheduler`` or the environment variable ``PEG_DASK_SCHEDULER``, e.g.
``tcp://10.0.0.5:8786``) the same calls go to that cluster through joblib's ``dask`` backend, with no
change to the code that calls it. Workers must be able to import ``peg_utils`` (same environment).

A success rate measured over a few training seeds varies from seed to seed far more than its
binomial interval over test episodes says, so every success rate the notebooks report over seeds
uses the t-interval of the per-seed rates (`mean_ci`, `seed_summary`), which covers that variation.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

SCHEDULER_VARIABLE = "PEG_DASK_SCHEDULER"


@contextlib.contextmanager
def _backend(scheduler: str | None):
    """joblib's dask backend on a client of ``scheduler``, or nothing (loky) when it is None."""
    if not scheduler:
        yield None
        return
    try:
        from dask.distributed import Client
    except ImportError as err:  # pragma: no cover - dask is in environment.lock
        raise RuntimeError(f"{SCHEDULER_VARIABLE} is set but dask.distributed is not installed") from err
    from joblib import parallel_backend

    with Client(scheduler) as client, parallel_backend("dask"):
        yield client


def run_parallel(fn: Callable, items: Iterable, desc: str = "runs", n_jobs: int | None = None,
                 scheduler: str | None = None, progress: bool = True) -> list:
    """``[fn(item) for item in items]``, computed in parallel (module doc); results in input order.

    Parameters
    ----------
    fn : picklable callable (a module-level function)
    items : the arguments, one call each
    desc : label of the progress bar (`peg_utils.progress`: live, or one final line in a saved notebook)
    n_jobs : local workers (default: every core); ignored on a Dask cluster, which uses all its workers
    scheduler : Dask scheduler address; default ``$PEG_DASK_SCHEDULER``; empty or None runs locally
    progress : show the progress bar
    """
    from joblib import Parallel, delayed

    from ..progress import progress as bar

    items = list(items)
    scheduler = scheduler if scheduler is not None else os.environ.get(SCHEDULER_VARIABLE)
    if n_jobs is not None and (int(n_jobs) != n_jobs or n_jobs < 1):
        raise ValueError(f"n_jobs must be a positive integer, got {n_jobs}")
    with _backend(scheduler) as client:
        workers = -1 if client is not None else int(n_jobs or os.cpu_count() or 1)
        out = Parallel(n_jobs=workers, return_as="generator")(delayed(fn)(item) for item in items)
        return list(bar(out, total=len(items), desc=desc, unit="runs", disable=not progress))


def t_interval(values) -> tuple[float, float]:
    """Mean of ``values`` and the half-width of its 95% t-interval (0 for a single value)."""
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size == 0 or not np.isfinite(x).all():
        raise ValueError(f"values must be a non-empty 1-D array of finite numbers, got {values!r}")
    half = float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0
    return float(x.mean()), half


def mean_ci(values) -> tuple[float, list[float]]:
    """Mean and 95% t-interval of ``values`` (e.g. per-seed success rates), clipped to [0, 1]."""
    mean, half = t_interval(values)
    return mean, [max(0.0, mean - half), min(1.0, mean + half)]


def seed_summary(rates: dict) -> pd.DataFrame:
    """Per group (e.g. agent): mean over its seeds, the 95% t-interval over seeds (clipped to [0, 1]),
    the number of seeds and the per-seed values. ``rates`` maps a group to its per-seed rates."""
    rows = []
    for group, values in rates.items():
        mean, ci = mean_ci(values)
        rows.append({"group": group, "success": mean, "ci_lo": ci[0], "ci_hi": ci[1], "n_seeds": len(values),
                     "per_seed": [round(float(v), 3) for v in values]})
    return pd.DataFrame(rows).set_index("group")


def group_runs(runs: Iterable, key: Callable, order: Sequence = ()) -> dict[str, list]:
    """Runs (objects with ``seed``, ``success`` and ``curve``) grouped by ``key(run)``: groups in ``order``,
    then in order of first appearance, empty ones dropped; each group sorted by seed."""
    groups = {group: [] for group in order}
    for run in runs:
        groups.setdefault(key(run), []).append(run)
    return {group: sorted(members, key=lambda r: r.seed) for group, members in groups.items() if members}


def success_over_seeds(groups: dict[str, list]) -> pd.DataFrame:
    """`seed_summary` of each group's per-seed success rates (`group_runs`)."""
    return seed_summary({group: [r.success.rate for r in members] for group, members in groups.items()})


def curve_arrays(groups: dict[str, list]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per group: the learning curve's env steps (P,), taken from its first run, and the success rates
    (seeds, P) of all its runs (each run's ``curve`` is a list of (steps, rate))."""
    return {group: (np.array([s for s, _ in members[0].curve]), np.array([[v for _, v in r.curve] for r in members]))
            for group, members in groups.items()}

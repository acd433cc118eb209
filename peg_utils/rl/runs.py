"""Independent runs (seeds, layouts, agents): executing them in parallel, and their success over seeds.

`run_parallel(fn, items)` calls ``fn(item)`` for every item and returns the results in the order of
``items``. Locally it uses joblib's loky backend with one worker per core, or ``$PEG_JOBS`` workers
(``PEG_JOBS=1`` runs the jobs one after the other in the calling process: what `make test-notebooks`
does, where pytest-xdist already runs one notebook per core). With a Dask scheduler
address (argument ``scheduler`` or the environment variable ``PEG_DASK_SCHEDULER``, e.g.
``tcp://10.0.0.5:8786``) each call is a task on that cluster (``Client.submit``: every task goes to
the cluster's workers, however few), with no change to the code that calls it; a task whose worker
dies is retried by the scheduler a bounded number of times and then reported by name (`JobError`), and
no wait is without a timeout. Workers must be able to import ``peg_utils`` (same environment).

A success rate measured over a few training seeds varies from seed to seed far more than its
binomial interval over test episodes says, so every success rate the notebooks report over seeds
uses the t-interval of the per-seed rates (`seed_summary`, through `peg_utils.stats`), which covers that
variation.
"""

from __future__ import annotations

import contextlib
import functools
import os
import uuid
import warnings
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..stats import rate_interval, t_interval

SCHEDULER_VARIABLE = "PEG_DASK_SCHEDULER"
#: Seconds to wait for the next result before reporting the jobs still running (env ``PEG_JOB_TIMEOUT``):
#: far above the longest job here (a MiR agent at the paper's 3e6 steps, about 3 h), so it only ends a hang.
TIMEOUT_VARIABLE, DEFAULT_TIMEOUT_S = "PEG_JOB_TIMEOUT", 12 * 3600.0
#: Local workers when a call gives no ``n_jobs`` (default: every core).
JOBS_VARIABLE = "PEG_JOBS"


class JobError(RuntimeError):
    """A job of `run_parallel` that failed, was lost with its worker, or did not finish in time; names it."""


def _timeout(timeout: float | None) -> float:
    value = float(os.environ.get(TIMEOUT_VARIABLE, DEFAULT_TIMEOUT_S) if timeout is None else timeout)
    if not value > 0:
        raise ValueError(f"the job timeout must be a positive number of seconds, got {value}")
    return value


def _name(desc: str, index: int, item) -> str:
    text = repr(item)
    return f"{desc} job {index} ({text[:80] + '...' if len(text) > 80 else text})"


def _cluster_results(fn: Callable, items: list, scheduler, desc: str, progress: bool, timeout: float):
    """Each item as its own task on the Dask cluster ``scheduler`` (an address or a cluster object),
    whatever the cluster's size; yields ``(index, result)`` as the tasks finish.

    A task whose worker dies is retried by the scheduler up to its ``distributed.scheduler.allowed-failures``
    (default 3) times, then reported here by name with Dask's error; so is a task that raises, and a wait
    of ``timeout`` seconds with no result.
    """
    from dask.distributed import Client, KilledWorker, wait

    from ..progress import progress as bar

    with Client(scheduler) as client:
        futures = [client.submit(fn, item, key=f"{desc}-{i}-{uuid.uuid4().hex}", pure=False)
                   for i, item in enumerate(items)]
        index = {f.key: i for i, f in enumerate(futures)}
        pending = set(futures)
        with bar(total=len(items), desc=desc, unit="runs", disable=not progress) as shown:
            try:
                while pending:
                    done, pending = wait(pending, timeout=timeout, return_when="FIRST_COMPLETED")
                    for future in done:
                        i = index[future.key]
                        try:
                            result = future.result()
                        except KilledWorker as exc:
                            raise JobError(f"{_name(desc, i, items[i])} was lost: the workers that ran it died "
                                           f"(Dask gave up after its allowed retries): {exc}") from exc
                        except Exception as exc:
                            raise JobError(f"{_name(desc, i, items[i])} failed on the cluster: "
                                           f"{type(exc).__name__}: {exc}") from exc
                        shown.update(1)
                        yield i, result
            except TimeoutError:
                names = ", ".join(_name(desc, index[f.key], items[index[f.key]]) for f in sorted(
                    pending, key=lambda f: index[f.key])[:5])
                raise JobError(f"no result for {timeout:.0f} s ({TIMEOUT_VARIABLE}); still running: {names}"
                               f"{' and more' if len(pending) > 5 else ''}") from None
            finally:
                client.cancel(list(pending))


def _run_on_cluster(fn: Callable, items: list, scheduler, desc: str, progress: bool, timeout: float) -> list:
    """`_cluster_results` in input order."""
    results = [None] * len(items)
    for i, result in _cluster_results(fn, items, scheduler, desc, progress, timeout):
        results[i] = result
    return results


def _module_file(name: str) -> Path | None:
    """The source file of ``peg_utils`` module ``name`` (found by path: nothing is imported), or None."""
    parts = name.split(".")
    if parts[0] != "peg_utils":
        return None
    base = Path(__file__).resolve().parents[1].joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def imported_modules(module: str) -> list[str]:
    """``module`` and every ``peg_utils`` module it imports, directly or not (read from the sources with
    `ast`; nothing is imported), sorted."""
    import ast

    seen, todo = set(), [module]
    while todo:
        name = todo.pop()
        path = _module_file(name) if name not in seen else None
        if path is None:
            continue
        seen.add(name)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_bytes())):
            if isinstance(node, ast.Import):
                todo += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                anchor = package.rsplit(".", node.level - 1)[0] if node.level else ""
                base = ".".join(x for x in (anchor, node.module) if x)
                todo += [base] + [f"{base}.{a.name}" for a in node.names]  # an imported name may be a module
    return sorted(seen)


def code_hash(module: str) -> str:
    """sha256 of the code of `imported_modules` of ``module``: what can change what a job computes. An
    edit elsewhere in the package leaves it alone, and so does an edit to a comment, a docstring or
    the layout (`code_fingerprint`), so a wording fix does not invalidate saved runs."""
    import hashlib

    digest = hashlib.sha256()
    for name in imported_modules(module):
        digest.update(name.encode() + b"\0" + code_fingerprint(_module_file(name).read_bytes()))
    return digest.hexdigest()


def code_fingerprint(source: bytes) -> bytes:
    """The syntax tree of ``source`` without its docstrings, as text (`ast.dump`: no comments, no
    line numbers): equal for two sources that differ only in comments, docstrings or layout."""
    import ast

    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            first = node.body[0].value if node.body and isinstance(node.body[0], ast.Expr) else None
            if isinstance(first, ast.Constant) and isinstance(first.value, str):
                node.body = node.body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


def job_key(fn: Callable, item, code: str) -> str:
    """The name of a job's saved result: a hash of the function, its argument (e.g. (agent, seed,
    Config)) and ``code`` (`code_hash` of the function's module)."""
    import joblib

    return joblib.hash((getattr(fn, "__module__", ""), getattr(fn, "__qualname__", repr(fn)), item, code))


def _numbered(fn: Callable, pair):
    index, item = pair
    return index, fn(item)


def run_parallel(fn: Callable, items: Iterable, desc: str = "runs", n_jobs: int | None = None,
                 scheduler: str | None = None, progress: bool = True, timeout: float | None = None,
                 cache: Path | str | None = None, note: dict | None = None) -> list:
    """``[fn(item) for item in items]``, computed in parallel (module doc); results in input order.

    Parameters
    ----------
    fn : picklable callable (a module-level function)
    items : the arguments, one call each
    desc : label of the progress bar (`peg_utils.progress`: live, or one final line in a saved notebook)
        and of the jobs in errors
    n_jobs : local workers (default: ``$PEG_JOBS``, else every core); ignored on a Dask cluster, which uses
        all its workers
    scheduler : Dask scheduler address (or cluster object); default ``$PEG_DASK_SCHEDULER``; empty or None
        runs locally
    progress : show the progress bar
    timeout : seconds a job may run locally, or the cluster may go without returning a result (default
        ``$PEG_JOB_TIMEOUT``, else `DEFAULT_TIMEOUT_S`); past it, `JobError` names the jobs
    cache : folder of finished jobs. Each job's result is saved there as soon as it finishes, as a JSON
        record ``<job_key>.json`` (`job_key`: the function, its item and the code it runs; the record
        also names the function, the item, the code hash, when this call started and when the job
        finished, plus ``note``), and a job whose record is there is not run again: a run interrupted
        or killed loses only its jobs in flight, and the next call finishes the rest. ``fn`` must then
        return JSON data (dicts, lists, strings, finite numbers, None). Run locally, each job also has a
        checkpoint file named in ``$PEG_CHECKPOINT`` (``<cache>/_checkpoints/<job_key>.pkl``, removed once its
        record is saved): a job that checkpoints its training there (`peg_utils.rl.checkpoint`) loses not even
        its work in flight.
    note : extra fields of every record this call writes (e.g. the code commit); needs ``cache``

    Raises
    ------
    JobError
        On a cluster: a job raised, its worker died more often than the scheduler retries, or the wait
        timed out; the message names the job and its item. Locally, joblib's own errors (a worker
        killed: ``TerminatedWorkerError``; a timeout) pass through.
    """
    from joblib import Parallel, delayed

    from ..progress import progress as bar

    items = list(items)
    scheduler = scheduler if scheduler is not None else os.environ.get(SCHEDULER_VARIABLE)
    n_jobs = _workers(n_jobs)
    limit = _timeout(timeout)
    if note is not None and cache is None:
        raise ValueError("note is written into the cache's records: pass cache too")
    if cache is not None:
        return _run_cached(fn, items, Path(cache), desc, n_jobs, scheduler, progress, limit, note or {})
    if scheduler:
        return _run_on_cluster(fn, items, scheduler, desc, progress, limit)
    out = Parallel(n_jobs=n_jobs, return_as="generator", timeout=limit if n_jobs > 1 else None)(
        delayed(fn)(item) for item in items)
    with _quiet_worker_restarts():
        return list(bar(out, total=len(items), desc=desc, unit="runs", disable=not progress))


def _record(fn: Callable, item, key: str, code: str, started: str, note: dict, result, index: int,
            desc: str) -> str:
    """The JSON text of one finished job's record (`run_parallel`'s ``cache``)."""
    import datetime
    import json

    record = {"key": key, "function": f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', repr(fn))}",
              "item": repr(item), "code_hash": code, "call_started": started,
              "finished": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"), **note,
              "result": result}
    try:
        return json.dumps(record, indent=1, allow_nan=False) + "\n"
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{_name(desc, index, item)} returned {type(result).__name__}, which a cache record cannot "
                        f"hold as JSON ({exc}); return plain data (dicts, lists, strings, finite numbers)") from None


def load_record(path: Path) -> dict:
    """One job's record in a `run_parallel` cache (its ``result`` is what the job returned)."""
    import json

    try:
        record = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path} is not a readable run record ({exc}); remove it to run its job again") from None
    if not isinstance(record, dict) or "result" not in record:
        raise ValueError(f"{path} is not a run record (no 'result'); remove it to run its job again")
    return record


def _workers(n_jobs) -> int:
    """Local workers: ``n_jobs``, else ``$PEG_JOBS``, else every core; a clear error for anything but a
    positive integer."""
    if n_jobs is None and os.environ.get(JOBS_VARIABLE):
        text = os.environ[JOBS_VARIABLE]
        if not text.isdigit() or int(text) < 1:
            raise ValueError(f"{JOBS_VARIABLE} must be a positive integer, got {text!r}")
        n_jobs = int(text)
    if n_jobs is not None and (int(n_jobs) != n_jobs or n_jobs < 1):
        raise ValueError(f"n_jobs must be a positive integer, got {n_jobs}")
    return int(n_jobs or os.cpu_count() or 1)


def _run_cached(fn: Callable, items: list, cache: Path, desc: str, n_jobs, scheduler, progress: bool,
                limit: float, note: dict) -> list:
    """`run_parallel` with a folder of finished jobs (its ``cache`` parameter)."""
    import datetime

    from joblib import Parallel, delayed

    from ..io import atomic_write
    from ..progress import progress as bar

    code = code_hash(getattr(fn, "__module__", "") or "")
    keys = [job_key(fn, item, code) for item in items]
    paths = [cache / f"{key}.json" for key in keys]
    results = [load_record(p)["result"] if p.exists() else None for p in paths]
    todo = [(i, item) for i, (item, p) in enumerate(zip(items, paths)) if not p.exists()]
    if todo and len(todo) < len(items):
        print(f"{desc}: {len(items) - len(todo)} of {len(items)} runs already finished in {cache}; running the other "
              f"{len(todo)}", flush=True)
    if not todo:
        return results
    cache.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    if scheduler:  # the cluster's own progress bar; results as they finish, by position in todo
        finished = ((todo[k][0], result) for k, result in
                    _cluster_results(fn, [item for _, item in todo], scheduler, desc, progress, limit))
    else:  # each job may keep a training checkpoint beside its record (`checkpoint`), removed once it is saved
        jobs = Parallel(n_jobs=n_jobs, return_as="generator_unordered", timeout=limit if n_jobs > 1 else None)
        run = functools.partial(_numbered, functools.partial(_with_checkpoint, fn))
        calls = (delayed(run)((i, (item, str(_checkpoint(paths[i]))))) for i, item in todo)
        finished = bar(jobs(calls), total=len(todo), desc=desc, unit="runs", disable=not progress)
    with _quiet_worker_restarts():
        for index, result in finished:  # saved as soon as it is back
            atomic_write(paths[index], _record(fn, items[index], keys[index], code, started, note, result, index, desc))
            _checkpoint(paths[index]).unlink(missing_ok=True)
            results[index] = result
    return results


def _checkpoint(record: Path) -> Path:
    """Where the job of ``record`` keeps its training checkpoint while it runs (`peg_utils.rl.checkpoint`)."""
    return record.parent / "_checkpoints" / f"{record.stem}.pkl"


def _with_checkpoint(fn: Callable, job):
    """``fn(item)`` for ``job = (item, path)``, with `checkpoint.CHECKPOINT_VARIABLE` set to the path meanwhile."""
    from .checkpoint import CHECKPOINT_VARIABLE

    item, path = job
    before = os.environ.get(CHECKPOINT_VARIABLE)
    os.environ[CHECKPOINT_VARIABLE] = path
    try:
        return fn(item)
    finally:
        if before is None:
            os.environ.pop(CHECKPOINT_VARIABLE)
        else:
            os.environ[CHECKPOINT_VARIABLE] = before


@contextlib.contextmanager
def _quiet_worker_restarts():
    """Silence loky's "A worker stopped while some jobs were given to the executor" warning: its
    memory-leak guard retires a worker whose memory grew by more than a few hundred MB since its
    first job (a run of torch and PyBullet does) after that job returns, and starts a fresh one; the
    queued jobs stay queued for it (loky's ``_ExecutorManagerThread``), none is lost or run twice."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "A worker stopped while some jobs were given to the executor", UserWarning)
        yield


#: A seed "learned the task" when its policy succeeds in at least this fraction of the test episodes:
#: with near-binary seeds, "k of n seeds learned it" says more than a mean with an interval of [0, 1].
LEARNED_RATE = 0.9


def seed_summary(rates: dict) -> pd.DataFrame:
    """Per group (e.g. agent): mean over its seeds, the 95% t-interval over seeds (clipped to [0, 1]; its
    unclipped ``half_width`` beside it),
    the number of seeds, how many of them learned the task (`LEARNED_RATE`) and the per-seed values.
    ``rates`` maps a group to its per-seed rates."""
    rows = []
    for group, values in rates.items():
        mean, ci = rate_interval(values)
        rows.append({"group": group, "success": mean, "ci_lo": ci[0], "ci_hi": ci[1],
                     "half_width": t_interval(values)[1], "n_seeds": len(values),
                     "seeds_learned": int(sum(float(v) >= LEARNED_RATE for v in values)),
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

"""peg_utils.rl.runs: local joblib runs and the same calls on a Dask cluster (a LocalCluster here)."""

import os
from pathlib import Path

import numpy as np
import pytest

from peg_utils.rl.runs import JOBS_VARIABLE, SCHEDULER_VARIABLE, JobError, run_parallel, seed_summary
from peg_utils.stats import rate_interval


def square(x):
    return x * x


def square_and_worker(x):
    from dask.distributed import get_worker

    return x * x, get_worker().address


def test_local_runs_return_results_in_input_order(monkeypatch):
    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    assert run_parallel(square, [3, 1, 2], n_jobs=2, progress=False) == [9, 1, 4]
    with pytest.raises(ValueError, match="n_jobs"):
        run_parallel(square, [1], n_jobs=0)


def pid_of(_):
    import os

    return os.getpid()


def test_peg_jobs_1_runs_every_job_in_the_calling_process_and_a_bad_value_is_named(monkeypatch):
    import os

    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    monkeypatch.setenv(JOBS_VARIABLE, "1")
    assert set(run_parallel(pid_of, range(3), progress=False)) == {os.getpid()}
    monkeypatch.setenv(JOBS_VARIABLE, "2")   # the control: two workers are other processes
    assert os.getpid() not in run_parallel(pid_of, range(4), progress=False)
    assert set(run_parallel(pid_of, range(2), n_jobs=1, progress=False)) == {os.getpid()}  # n_jobs wins
    monkeypatch.setenv(JOBS_VARIABLE, "two")
    with pytest.raises(ValueError, match="PEG_JOBS must be a positive integer, got 'two'"):
        run_parallel(square, [1], progress=False)


def test_the_same_calls_run_on_a_dask_cluster_named_by_the_environment(monkeypatch):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster:
        monkeypatch.setenv(SCHEDULER_VARIABLE, cluster.scheduler_address)
        out = run_parallel(square_and_worker, [3, 4], progress=False)
        workers = set(cluster.scheduler.workers)
    assert [value for value, _ in out] == [9, 16]
    assert {address for _, address in out} <= workers  # computed by the cluster's workers, not locally


@pytest.fixture
def one_worker_cluster(monkeypatch):
    """A cluster of one worker process with one thread; a dead worker's task is retried once."""
    import dask

    distributed = pytest.importorskip("dask.distributed")
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                     dashboard_address=":0") as cluster:
        monkeypatch.setenv(SCHEDULER_VARIABLE, cluster.scheduler_address)
        yield cluster
        with distributed.Client(cluster) as client:  # a killed worker's restart must end before the cluster closes
            client.wait_for_workers(1, timeout=60)   # (closing amid it raised "can only join a started process")


def test_tasks_go_to_a_one_worker_one_thread_cluster_not_the_caller(one_worker_cluster):
    import os

    assert run_parallel(abs, [], progress=False) == []
    out = run_parallel(abs, [-1, -2, -3], progress=False)
    assert out == [1, 2, 3]
    worker_pids = set(run_parallel(_pid, [0, 1, 2], progress=False))
    assert os.getpid() not in worker_pids and len(worker_pids) == 1


def _pid(_):
    import os

    return os.getpid()


def test_a_job_that_kills_its_worker_is_reported_by_name_within_a_minute(one_worker_cluster):
    import os
    import time

    start = time.time()
    with pytest.raises(JobError, match=r"MiR runs job 0 \(3\) was lost: the workers that ran it died"):
        run_parallel(os._exit, [3], desc="MiR runs", progress=False)
    assert time.time() - start < 60


def test_a_job_that_raises_on_the_cluster_is_reported_by_name(one_worker_cluster):
    import math

    with pytest.raises(JobError, match=r"runs job 1 \(-1.0\) failed on the cluster: ValueError"):
        run_parallel(math.sqrt, [4.0, -1.0], progress=False)


def test_a_cluster_that_returns_nothing_in_time_is_reported(one_worker_cluster):
    import time

    with pytest.raises(JobError, match=r"no result for 1 s .*runs job 0 \(3\)"):
        run_parallel(time.sleep, [3], progress=False, timeout=1)
    with pytest.raises(ValueError, match="timeout"):
        run_parallel(abs, [1], timeout=0)


def test_seed_summary_gives_each_group_its_mean_and_interval_over_seeds():
    out = seed_summary({"a": [0.7, 0.8, 0.9], "b": [0.5]})
    assert out.loc["a", "success"] == pytest.approx(0.8) and out.loc["a", "n_seeds"] == 3
    assert [out.loc["a", "ci_lo"], out.loc["a", "ci_hi"]] == pytest.approx(rate_interval([0.7, 0.8, 0.9])[1])
    assert out.loc["b", "ci_lo"] == out.loc["b", "ci_hi"] == 0.5 and out.loc["a", "per_seed"] == [0.7, 0.8, 0.9]
    assert out.loc["a", "seeds_learned"] == 1 and out.loc["b", "seeds_learned"] == 0  # 0.9 counts, 0.8 does not


def test_group_runs_orders_groups_and_sorts_each_by_seed():
    from types import SimpleNamespace as Run

    from peg_utils.rl.runs import curve_arrays, group_runs, success_over_seeds

    runs = [Run(name=n, seed=s, success=Run(rate=r), curve=[(10, r / 2), (20, r)])
            for n, s, r in (("b", 1, 0.4), ("a", 0, 0.9), ("b", 0, 0.6))]
    groups = group_runs(runs, lambda r: r.name, order=("a", "missing"))
    assert list(groups) == ["a", "b"] and [r.seed for r in groups["b"]] == [0, 1]
    assert success_over_seeds(groups).loc["b", "per_seed"] == [0.6, 0.4]
    steps, rates = curve_arrays(groups)["b"]
    assert steps.tolist() == [10, 20] and rates.tolist() == [[0.3, 0.6], [0.2, 0.4]]


# ---- runs that resume: finished jobs are saved as they finish and not run again -----------------

def logged(item):
    """Square ``k``, logging that it ran; fail on ``k == 3`` while the flag file exists; sleep a little."""
    import time
    from pathlib import Path

    log, k, flag, pause = item
    with open(log, "a") as fh:
        fh.write(f"{k}\n")
    if k == 3 and Path(flag).exists():
        raise ValueError("interrupted at 3")
    time.sleep(pause)
    return k * k


def ran(log) -> list[int]:
    return [int(x) for x in log.read_text().split()] if log.exists() else []


def test_a_failed_run_saves_what_finished_and_the_next_call_runs_only_the_rest(tmp_path, monkeypatch):
    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    log, flag, cache = tmp_path / "log", tmp_path / "flag", tmp_path / "cache"
    flag.touch()
    items = [(str(log), k, str(flag), 0.0) for k in range(6)]
    with pytest.raises(ValueError, match="interrupted at 3"):
        run_parallel(logged, items, n_jobs=1, progress=False, cache=cache)
    assert ran(log) == [0, 1, 2, 3] and len(list(cache.glob("*.json"))) == 3
    flag.unlink()
    assert run_parallel(logged, items, n_jobs=2, progress=False, cache=cache) == [k * k for k in range(6)]
    assert sorted(ran(log)[4:]) == [3, 4, 5]  # only the missing runs
    assert run_parallel(logged, items, n_jobs=2, progress=False, cache=cache) == [k * k for k in range(6)]
    assert len(ran(log)) == 7  # nothing ran again
    changed = [(str(log), k, str(flag), 0.001) for k in range(6)]  # another setting: another job
    run_parallel(logged, changed[:1], n_jobs=1, progress=False, cache=cache)
    assert len(ran(log)) == 8


def test_a_cache_record_says_what_ran_and_refuses_what_json_cannot_hold(tmp_path, monkeypatch):
    from peg_utils.rl.runs import load_record

    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    log, cache = tmp_path / "log", tmp_path / "cache"
    items = [(str(log), k, str(tmp_path / "no-flag"), 0.0) for k in range(2)]
    with pytest.raises(ValueError, match="needs cache|pass cache"):
        run_parallel(logged, items, n_jobs=1, progress=False, note={"commit": "abc"})
    run_parallel(logged, items, n_jobs=1, progress=False, cache=cache, note={"commit": "abc1234"})
    records = sorted((load_record(p) for p in cache.glob("*.json")), key=lambda r: r["result"])
    assert [r["result"] for r in records] == [0, 1] and {r["commit"] for r in records} == {"abc1234"}
    assert records[1]["item"] == repr(items[1]) and records[0]["function"].endswith("logged")
    assert records[0]["call_started"] <= records[0]["finished"] and len(records[0]["code_hash"]) == 64
    with pytest.raises(TypeError, match="cannot hold as JSON"):
        run_parallel(np.ones, [3], n_jobs=1, progress=False, cache=cache)
    broken = next(cache.glob("*.json"))
    broken.write_text("{not json")
    with pytest.raises(ValueError, match="not a readable run record"):
        run_parallel(logged, items, n_jobs=1, progress=False, cache=cache)


def _child(code: str):
    """A Python process running ``code`` after ``run_parallel`` and this folder's modules are importable, with no
    Dask scheduler named."""
    import subprocess
    import sys

    here = Path(__file__).parent
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_VARIABLE}
    prelude = f"import sys\nsys.path.insert(0, {str(here)!r})\nfrom peg_utils.rl.runs import run_parallel\n"
    return subprocess.Popen([sys.executable, "-c", prelude + code], env={**env, "PYTHONPATH": str(here.parents[1])})


def _wait_until(done, seconds: float = 60.0) -> None:
    import time

    deadline = time.time() + seconds
    while not done() and time.time() < deadline:
        time.sleep(0.05)


def test_a_killed_run_loses_only_its_jobs_in_flight(tmp_path, monkeypatch):
    """SIGKILL (no clean-up at all) half way: the finished jobs' files are whole, the next call finishes."""
    import signal

    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    log, cache = tmp_path / "log", tmp_path / "cache"
    items = [(str(log), k, str(tmp_path / "no-flag"), 0.4) for k in range(8)]
    proc = _child("from test_runs import logged\n"
                  f"run_parallel(logged, {items!r}, n_jobs=1, progress=False, cache={str(cache)!r})")
    _wait_until(lambda: len(list(cache.glob("*.json"))) >= 3)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    finished = len(list(cache.glob("*.json")))
    assert 3 <= finished < 8 and not list(cache.glob(".*tmp"))
    assert run_parallel(logged, items, n_jobs=1, progress=False, cache=cache) == [k * k for k in range(8)]
    assert len(ran(log)) <= 8 + 1  # at most the one job that was in flight ran twice


def pid_then_sleep(folder):
    """A long job that names its worker: it writes ``<pid>.pid`` in ``folder``, then sleeps."""
    import time

    Path(folder, f"{os.getpid()}.pid").write_text("")
    time.sleep(120)
    return 0


@pytest.mark.parametrize("cached", [True, False])
def test_a_terminated_run_stops_its_workers_too(tmp_path, monkeypatch, cached):
    """SIGTERM to the calling process (`kill PID`, a batch system's stop) inside `workers_end_with_the_run` ends
    its joblib workers with it, rather than leaving them training for hours beside a restarted run (without it
    they outlive the run: this test fails)."""
    import signal
    import time

    import psutil

    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    cache = repr(str(tmp_path / "cache")) if cached else "None"
    proc = _child("from test_runs import pid_then_sleep\nfrom peg_utils.rl.terminate import workers_end_with_the_run\n"
                  "with workers_end_with_the_run():\n"
                  f"    run_parallel(pid_then_sleep, [{str(tmp_path)!r}] * 2, n_jobs=2, progress=False, cache={cache})")
    _wait_until(lambda: len(list(tmp_path.glob("*.pid"))) >= 2)
    workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(workers) == 2 and proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) != 0

    def alive(pid):
        try:
            return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    deadline = time.time() + 20
    while any(alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if alive(pid)], "the workers outlived the terminated run"
    if cached:
        assert not list((tmp_path / "cache").glob("*.json"))  # nothing finished, nothing recorded


def test_the_code_hash_follows_the_imports():
    from peg_utils.rl.runs import code_hash, imported_modules

    reached = imported_modules("peg_utils.experiments.mir.agents")
    assert {"peg_utils.experiments.mir.agents", "peg_utils.experiments.mir.experiment", "peg_utils.experiments.mir.env",
            "peg_utils.peglearn", "peg_utils.rewards", "peg_utils.rl.sb3", "peg_utils.stl"} <= set(reached)
    assert "peg_utils.cli" not in reached and "peg_utils.experiments.car2d.env" not in reached

    assert code_hash("peg_utils.stats") == code_hash("peg_utils.stats")
    assert code_hash("peg_utils.experiments.mir.agents") != code_hash("peg_utils.experiments.car2d.policies")
    assert code_hash("peg_utils.stats") != code_hash("peg_utils.peglearn")


def test_the_code_fingerprint_ignores_comments_docstrings_and_layout_but_not_code():
    from peg_utils.rl.runs import code_fingerprint

    source = b'"""A module."""\n\ndef f(x):\n    """Twice x."""\n    return 2 * x  # doubled\n'
    reworded = b'"""The module, reworded."""\n\n\ndef f(x):\n    # a comment\n    return 2 * x\n'
    only_doc = b'def f(x):\n    """Only a docstring."""\n'
    assert code_fingerprint(source) == code_fingerprint(reworded)
    assert code_fingerprint(source) != code_fingerprint(source.replace(b"2 * x", b"3 * x"))
    assert code_fingerprint(source) != code_fingerprint(source.replace(b"def f(x)", b"def f(y)"))
    assert code_fingerprint(only_doc) == code_fingerprint(b"def f(x):\n    pass\n")
    assert code_fingerprint(b'x = "a string that is data"\n') != code_fingerprint(b'x = "other data"\n')


def leaves_a_checkpoint(k):
    """Write a file where `$PEG_CHECKPOINT` says (as a training run checkpoints) and return that path."""
    path = Path(os.environ["PEG_CHECKPOINT"])
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(str(k))
    return str(path)


def test_a_cached_job_gets_a_checkpoint_file_beside_its_record_removed_once_saved(tmp_path, monkeypatch):
    from peg_utils.rl.checkpoint import CHECKPOINT_VARIABLE

    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    monkeypatch.delenv(CHECKPOINT_VARIABLE, raising=False)
    cache = tmp_path / "cache"
    for n_jobs in (1, 2):
        paths = run_parallel(leaves_a_checkpoint, [n_jobs * 10, n_jobs * 10 + 1], n_jobs=n_jobs, progress=False,
                             cache=cache)
        records = {p.stem for p in cache.glob("*.json")}
        assert {Path(p).parent for p in paths} == {cache / "_checkpoints"} and {Path(p).stem for p in paths} <= records
        assert not any(Path(p).exists() for p in paths)  # removed once the record was written
    assert CHECKPOINT_VARIABLE not in os.environ          # set only while a job runs
    with pytest.raises(KeyError):
        run_parallel(leaves_a_checkpoint, [1], n_jobs=1, progress=False)  # an uncached job has no checkpoint

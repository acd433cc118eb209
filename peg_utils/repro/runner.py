"""Execute the notebooks (``python -m peg_utils.repro run``), keeping the committed results whole.

A run is staged: the notebook's kernel writes every result (figures, CSVs, metrics.json) into a
staging folder ``<results>/_staging-*`` (``PEG_RESULTS_DIR`` points there while it runs), and the
harness adds the machine record and the executed notebook. Only when the whole notebook ran are the
staged files moved over the committed ones, together, with interrupts held back until the last
rename (`io.commit_moves`). A failed or interrupted run (an error in a cell, Ctrl-C, SIGTERM) leaves
every committed file byte-identical; what it had written goes to ``<results>/_failed/<notebook>/``.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import tempfile
import time
from pathlib import Path

from ..io import commit_moves, tree_moves
from ..progress import PROGRESS_VARIABLE
from . import MARKER_VARIABLE, ROOT, RUNNING, RUNS_VARIABLE, budget, results_dir, stamp_commit
from .provenance import write_environment

#: Where a failed or interrupted run's partial outputs go, under the results root.
FAILED = "_failed"


@contextlib.contextmanager
def _environment(**values):
    """Set environment variables (None removes one) for the block, then restore them."""
    def set_all(pairs):
        for k, v in pairs.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v

    old = {k: os.environ.get(k) for k in values}
    try:
        set_all(values)
        yield
    finally:
        set_all(old)


@contextlib.contextmanager
def _sigterm_interrupts():
    """Turn SIGTERM into KeyboardInterrupt for the block (a killed `make reproduce` cleans up as Ctrl-C)."""
    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")
    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave SIGTERM as it is
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _keep_failed(stage: Path, executed: Path, target: Path, name: str) -> Path:
    """Move a failed run's staged outputs and its executed notebook to ``<target>/_failed/<stem>/``."""
    failed = target / FAILED / Path(name).stem
    shutil.rmtree(failed, ignore_errors=True)
    failed.parent.mkdir(parents=True, exist_ok=True)
    os.replace(stage, failed)
    moved = failed / executed.relative_to(stage)
    if moved.exists():
        os.replace(moved, failed / name)
    return failed


def _shown(target: Path) -> str:
    """How outputs name the results folder: relative to the repository when inside it (``results``)."""
    try:
        return str(target.resolve().relative_to(ROOT.resolve()))
    except ValueError:
        return str(target)


def _settle_paths(executed: Path, stage: Path, target: Path, path: str) -> None:
    """Outputs name where the files end up, not the run's staging folder (``results/...``, the same on
    every run), papermill's record names the notebook, not the temporary copy, and the progress bars'
    widget state (kilobytes of Jupyter metadata that change on every run and show nothing) is dropped."""
    import nbformat

    nb = nbformat.read(executed, as_version=4)
    staged, shown = str(stage), _shown(target)
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if "text" in out:
                out["text"] = out["text"].replace(staged, shown)
            for key, value in out.get("data", {}).items():
                if key.startswith("text/") and isinstance(value, str):
                    out["data"][key] = value.replace(staged, shown)
    record = nb.metadata.get("papermill", {})
    if "output_path" in record:
        record["output_path"] = record.get("input_path", Path(path).name)
    nb.metadata.pop("widgets", None)
    nbformat.write(nb, executed)


def _run_one(path: str, target: Path) -> tuple[Path, dict]:
    """Execute one notebook staged under ``target``; commit its outputs on success (module doc)."""
    import papermill as pm

    name = Path(path).name
    target.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=target, prefix="_staging-"))
    executed, report = stage / ".executed.ipynb", stage / ".report.json"
    beside = None
    RUNNING.mkdir(parents=True, exist_ok=True)
    marker = RUNNING / f"{Path(path).stem}.{os.getpid()}"  # other runs' metrics name this one while it runs
    marker.touch()
    try:
        with _environment(PEG_RESULTS_DIR=str(stage), PEG_RESULTS_VARIANT=None, PEG_RUN_REPORT=str(report),
                          **{MARKER_VARIABLE: str(marker)},
                          **{PROGRESS_VARIABLE: "final"},  # one line per loop in the saved notebook
                          **{RUNS_VARIABLE: os.environ.get(RUNS_VARIABLE) or str(target)}):
            pm.execute_notebook(path, str(executed), cwd=str(Path(path).parent), progress_bar=True,
                                log_output=False, kernel_name="python3")
        info = json.loads(report.read_text()) if report.exists() else {}
        report.unlink(missing_ok=True)
        _settle_paths(executed, stage, target, path)
        own = Path(info["results_dir"]) if info else stage  # a variant's results stay under its own folder
        write_environment(own / "environment.json")  # the machine record goes with the results it describes
        if budget() == "full" and not info:  # the committed notebook: a temp file beside it, renamed with the rest
            beside = Path(path).parent / f".{name}.{os.getpid()}.tmp"
            shutil.copyfile(executed, beside)
            extra, notebook_out = [(beside, Path(path))], Path(path)
        else:
            relative = own.relative_to(stage) / "notebooks" / name
            (stage / relative).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(executed, stage / relative)
            extra, notebook_out = [], target / relative
        executed.unlink()
        moves = tree_moves(stage, target) + extra
        commit_moves(moves)
        if info:
            info["results_dir"] = str(target / Path(info["results_dir"]).relative_to(stage))
        shutil.rmtree(stage, ignore_errors=True)
        return notebook_out, info
    except pm.PapermillExecutionError as exc:
        failed = _keep_failed(stage, executed, target, name)
        raise SystemExit(f"FAILED {path}: cell {exc.exec_count}: {exc.ename}: {exc.evalue} (the committed notebook "
                         f"and results are untouched; the executed copy and partial outputs: {failed})") from None
    except BaseException as exc:
        failed = _keep_failed(stage, executed, target, name)
        why = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"failed ({type(exc).__name__}: {exc})"
        raise SystemExit(f"{why} {path}: the committed notebook and results are untouched; partial outputs: "
                         f"{failed}") from None
    finally:
        marker.unlink(missing_ok=True)
        if beside is not None:
            beside.unlink(missing_ok=True)


def run_notebooks(paths: list[str], only: str | None = None) -> None:
    """Execute notebooks with papermill (progress per cell), each staged (module doc); stop at the first
    failure.

    On success a notebook's executed copy replaces the committed notebook at the full budget, or goes
    to ``<results>/notebooks/`` at ``fast`` (under the variant the notebook chose with
    `use_results_variant`, with that variant's results and machine record). A full run into the
    committed results refuses uncommitted code before it starts (`stamp_commit`).
    """
    selected = [p for p in paths if only is None or Path(p).name.startswith(only)]
    if not selected:
        raise SystemExit(f"no notebook matches {only!r} among {paths}")
    try:
        stamp_commit()
    except RuntimeError as exc:
        raise SystemExit(f"not running: {exc}") from None
    target = results_dir()
    with _sigterm_interrupts():
        for path in selected:
            start = time.time()
            print(f"--- {path} (PEG_BUDGET={budget()})", flush=True)
            out, info = _run_one(path, target)
            if info:
                print(f"--- {Path(path).name}: {info['reason']}; its executed copy and results went to "
                      f"{info['results_dir']}, the committed ones are untouched", flush=True)
            print(f"--- {path} -> {out}: done in {time.time() - start:.0f} s", flush=True)

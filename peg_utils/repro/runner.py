"""Execute the notebooks (``python -m peg_utils.repro run``), keeping the committed ones safe."""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from ..progress import PROGRESS_VARIABLE
from . import atomic_write, budget, results_dir, stamp_commit
from .provenance import write_environment


def _copy(src: Path, dst: Path) -> Path:
    data = Path(src).read_bytes()
    return atomic_write(Path(dst), lambda fh: fh.write(data))


def run_notebooks(paths: list[str], only: str | None = None) -> None:
    """Execute notebooks with papermill (progress per cell); stop at the first failure.

    Each runs into a temporary file. On success it replaces the committed notebook at the full
    budget, or goes to ``<results>/notebooks/`` at ``fast`` (or under the variant the notebook chose,
    `use_results_variant`). On a failure or an interrupt the committed notebook is untouched; the
    executed copy of a failed run goes to ``<results>/_failed/``. A full run into the committed
    results refuses uncommitted code before it starts (`stamp_commit`); every run records this
    machine in ``<results>/environment.json``.
    """
    import papermill as pm

    selected = [p for p in paths if only is None or Path(p).name.startswith(only)]
    if not selected:
        raise SystemExit(f"no notebook matches {only!r} among {paths}")
    try:
        stamp_commit()
    except RuntimeError as exc:
        raise SystemExit(f"not running: {exc}") from None
    write_environment(results_dir() / "environment.json")
    for path in selected:
        start, name = time.time(), Path(path).name
        print(f"--- {path} (PEG_BUDGET={budget()})", flush=True)
        with tempfile.TemporaryDirectory(prefix="peg_run_") as tmp:
            executed, report = Path(tmp) / name, Path(tmp) / "report.json"
            os.environ["PEG_RUN_REPORT"] = str(report)
            os.environ[PROGRESS_VARIABLE] = "final"  # one line per loop in the saved notebook (peg_utils.progress)
            try:
                pm.execute_notebook(path, str(executed), cwd=str(Path(path).parent), progress_bar=True,
                                    log_output=False, kernel_name="python3")
            except pm.PapermillExecutionError as exc:
                failed = results_dir() / "_failed" / name
                _copy(executed, failed)
                raise SystemExit(f"FAILED {path}: cell {exc.exec_count}: {exc.ename}: {exc.evalue} (the notebook "
                                 f"is untouched; the executed copy with the error: {failed})") from None
            except KeyboardInterrupt:
                raise SystemExit(f"interrupted {path}: the notebook is untouched") from None
            finally:
                os.environ.pop("PEG_RUN_REPORT", None)
                os.environ.pop(PROGRESS_VARIABLE, None)
            info = json.loads(report.read_text()) if report.exists() else {}
            if info:
                out = Path(info["results_dir"]) / "notebooks" / name
            else:
                out = Path(path) if budget() == "full" else results_dir() / "notebooks" / name
            _copy(executed, out)
        if info:
            print(f"--- {name}: {info['reason']}; its executed copy and results went to {info['results_dir']}, "
                  "the committed ones are untouched", flush=True)
        print(f"--- {path} -> {out}: done in {time.time() - start:.0f} s", flush=True)

"""The notebooks' harness: budget, seeding, figures and metrics.json (docs/design.md, sections 4-5).

Where results go: at ``PEG_BUDGET=full`` into ``results/`` (committed); at ``fast`` (what
``make test`` runs) into ``results/_fast/`` (ignored by git), so a test run never replaces the
committed full-budget results. ``PEG_RESULTS_DIR`` overrides both. A notebook that cannot
reproduce the committed results on this machine (notebook 05 without the licensed JIGSAWS files)
calls `use_results_variant`, and its results and executed copy go to ``<results>/_<variant>/``.

Submodules: `runner` executes the notebooks (a failed or interrupted run leaves the committed
notebook untouched), `summary` builds results/summary.md, `claims` results/claims.md, and
`provenance` stamps each run with its commit and this machine.

Command line (used by ``make reproduce``)::

    python -m peg_utils.repro run [--only 03] notebooks/*.ipynb
    python -m peg_utils.repro summary [--readme]   # results/summary.md, summary.csv, claims.md
                                                   # (and the README's claims and timing block), together
"""

from __future__ import annotations

import json
import os
import random
from pathlib import Path

import numpy as np

from ..io import BUDGETS, ROOT, atomic_write, budget, select_config
from ..stats import MIN_SEEDS

#: Set to 1 to let a full-budget run stamp results from a tree with uncommitted changes.
ALLOW_DIRTY_VARIABLE = "PEG_ALLOW_DIRTY"


def config_record(config) -> dict:
    """A JSON-ready dict of a configuration (a dataclass or a mapping), for metrics.json."""
    import dataclasses

    if dataclasses.is_dataclass(config):
        config = dataclasses.asdict(config)
    if not isinstance(config, dict):
        raise ValueError(f"config must be a dataclass or a dict, got {type(config).__name__}")
    return json.loads(json.dumps(config, default=_json_default))


def results_dir() -> Path:
    """Root of the results for the current budget and variant (see module docstring)."""
    override = os.environ.get("PEG_RESULTS_DIR")
    if override:
        base = Path(override)
    else:
        base = ROOT / "results" if budget() == "full" else ROOT / "results" / f"_{budget()}"
    variant = os.environ.get("PEG_RESULTS_VARIANT")
    return base / variant if variant else base


#: The results folder a run's records go to (`rl.runs.run_parallel`'s ``cache``): the harness points it at
#: the committed results, not the run's staging folder, so a failed or interrupted run's records are kept.
RUNS_VARIABLE = "PEG_RUNS_DIR"


def runs_cache(notebook: str) -> Path:
    """The folder of ``notebook``'s finished runs: ``<results>/<notebook>/runs`` (``<results>`` is
    ``$PEG_RUNS_DIR`` when the harness runs the notebook). One small JSON record per run, named by its
    function, its argument (budget sizes and settings included) and its code, so budgets and code versions
    never mix; a run whose record is there is not run again. At the full budget they are committed with
    the other results, so a fresh clone resumes from them too."""
    base = os.environ.get(RUNS_VARIABLE)
    return (Path(base) if base else results_dir()) / notebook / "runs"


def use_results_variant(name: str, reason: str) -> Path:
    """Send the rest of this run's results (figures, metrics.json, the executed notebook) to
    ``<results>/<name>/`` instead of the committed ones, and say why (one line, also to the harness).

    For a run that cannot reproduce the committed results here, e.g. notebook 05 on the synthetic
    sample when this machine lacks the licensed JIGSAWS files. ``name`` is a plain folder name
    starting with "_" (git ignores ``results/_*``).
    """
    if not (name.startswith("_") and name[1:].isidentifier()):
        raise ValueError(f"a results variant is a plain name starting with '_', got {name!r}")
    os.environ["PEG_RESULTS_VARIANT"] = name
    target = results_dir()
    report = os.environ.get("PEG_RUN_REPORT")
    if report:
        Path(report).write_text(json.dumps({"variant": name, "reason": reason, "results_dir": str(target)}))
    print(f"{reason}: the results of this run go to {target}, the committed ones are untouched")
    return target


def seed_everything(seed: int) -> np.random.Generator:
    """Seed python, numpy and (if installed) torch; return a fresh numpy Generator."""
    random.seed(seed)
    np.random.seed(seed)
    try:
        import torch
    except ImportError:
        pass
    else:
        torch.manual_seed(seed)
    return np.random.default_rng(seed)


#: Every figure is saved at this resolution (PNG) and as a PDF.
FIGURE_DPI = 200


def save_figure(fig, name: str, dpi: int = FIGURE_DPI) -> Path:
    """Save a matplotlib figure as ``<results>/figures/<name>.png`` (at ``dpi``, at least 200) and
    ``<name>.pdf``, atomically; return the PNG's path. At the fast budget (CI's smoke test, whose results
    are never kept) only the PNG, which saves about half a second per figure."""
    if not name or "/" in name or name.endswith((".png", ".pdf")):
        raise ValueError(f"figure name must be a plain stem like '05_knot_dags', got {name!r}")
    if dpi < FIGURE_DPI:
        raise ValueError(f"figures are saved at >= {FIGURE_DPI} dpi, got {dpi}")
    folder = results_dir() / "figures"
    if budget() != "fast":
        atomic_write(folder / f"{name}.pdf", lambda fh: fig.savefig(fh, format="pdf", bbox_inches="tight",
                                                                   metadata={"CreationDate": None}))  # same bytes
    return atomic_write(folder / f"{name}.png",
                        lambda fh: fig.savefig(fh, format="png", dpi=dpi, bbox_inches="tight"))


ROW_KEYS = {"key", "label", "paper", "reproduced", "unit"}


def _check_seeds(row: dict, budget_name: str) -> None:
    """Outside the fast budget (CI's smoke test, one or two seeds by design), a value over training seeds (a row
    with ``n_seeds``) beside the paper's number needs its 95% interval, and an interval over seeds (``ci_over:
    "seeds"``) at least `MIN_SEEDS` seeds; else the row must be written as missing (null)."""
    if budget_name == "fast" or "n_seeds" not in row or not _is_number(row["paper"]) or row["reproduced"] is None:
        return
    ci = row.get("ci95")
    if ci is None or (row.get("ci_over") == "seeds" and row["n_seeds"] < MIN_SEEDS):
        raise ValueError(f"metrics row {row['key']!r} ({budget_name} budget): a value over {row['n_seeds']} seeds "
                         f"{'without a ci95' if ci is None else 'with an interval over them'}; beside the paper's "
                         f"number it needs its interval over at least {MIN_SEEDS} seeds (write null until then)")


def _check_row(row: dict) -> dict:
    missing = ROW_KEYS - row.keys()
    if missing:
        raise ValueError(f"metrics row {row.get('key', row)!r} lacks {sorted(missing)}")
    if row.get("bound") not in (None, "upper", "lower"):
        raise ValueError(f"metrics row {row['key']!r}: bound must be 'upper', 'lower' or absent")
    if row.get("kind") not in (None, "setup", "simulated"):
        raise ValueError(f"metrics row {row['key']!r}: kind must be 'setup', 'simulated' or absent")
    for field in ("paper", "reproduced", "ci95", "n"):
        if _has_non_finite(row.get(field)):
            raise ValueError(f"metrics row {row['key']!r}: {field} is {row[field]!r}; a number must be finite "
                             "(write null for a value that is missing, and the summary shows it as missing)")
    if _is_number(row["paper"]) and not (row["reproduced"] is None or _is_number(row["reproduced"])):
        raise ValueError(f"metrics row {row['key']!r}: reproduced is {row['reproduced']!r}; beside the paper's number "
                         "it must be a number (or null for a missing value)")
    ci = row.get("ci95")
    if ci is not None and not (isinstance(ci, list | tuple | np.ndarray) and len(ci) == 2
                               and all(_is_number(x) for x in ci) and ci[0] <= ci[1]):
        raise ValueError(f"metrics row {row['key']!r}: ci95 must be [low, high] with low <= high, got {ci!r}")
    return row


def _is_number(x) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


def _has_non_finite(x) -> bool:
    """Whether ``x`` is, or holds (in a list, tuple, dict or array), a NaN or an infinity."""
    if isinstance(x, float | np.floating):
        return not np.isfinite(x)
    if isinstance(x, np.ndarray):
        return x.dtype.kind == "f" and not np.isfinite(x).all()
    if isinstance(x, list | tuple):
        return any(_has_non_finite(v) for v in x)
    if isinstance(x, dict):
        return any(_has_non_finite(v) for v in x.values())
    return False


def stamp_commit() -> str:
    """The commit to stamp results with. Results that go into the committed ``results/`` at the
    full budget must come from committed code: a ``+dirty`` tree is refused unless
    ``PEG_ALLOW_DIRTY=1`` says so (the stamp then still says ``+dirty``)."""
    commit = git_commit()
    committed = results_dir().resolve().is_relative_to((ROOT / "results").resolve())
    if (commit.endswith("+dirty") and budget() == "full" and committed
            and os.environ.get(ALLOW_DIRTY_VARIABLE) != "1"):
        from .provenance import changed_inputs

        changed = changed_inputs()
        named = ", ".join(changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
        raise RuntimeError(f"the code differs from commit {commit[:-6]} ({named or 'see git status'}): commit it "
                           f"before a full run, so the results can name the code that made them (or set "
                           f"{ALLOW_DIRTY_VARIABLE}=1)")
    return commit


#: The harness's registry of running notebooks (one marker file ``<notebook>.<pid>`` each) and the
#: variable naming the current run's own marker.
RUNNING = ROOT / "results" / "_running"
MARKER_VARIABLE = "PEG_RUN_MARKER"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def run_conditions() -> dict:
    """What else the machine was doing when a notebook's metrics were written: host, cores, the load
    average (1, 5, 15 min) and the other notebooks the harness was running at that moment."""
    import platform

    own = os.environ.get(MARKER_VARIABLE)
    others = []
    for marker in sorted(RUNNING.glob("*.*")) if RUNNING.is_dir() else []:
        name, _, pid = marker.name.rpartition(".")
        if str(marker) != own and pid.isdigit() and _alive(int(pid)):
            others.append(name)
    return {"host": platform.node(), "cores": os.cpu_count(),
            "load_average_1_5_15_min": [round(x, 2) for x in os.getloadavg()], "other_notebooks_running": others}


def write_metrics(notebook: str, rows: list[dict], runtime_s: float | None = None, config=None,
                  decisions: dict | None = None) -> Path:
    """Write ``<results>/<notebook>/metrics.json`` atomically (schema: docs/design.md, section 5).

    Each row needs key, label, paper (None if the paper gives no number), reproduced, unit;
    n, ci95 and bound ("upper" when the paper's number is an upper bound such as "< 30 s",
    "lower" for a lower bound) are optional. Keys must be unique. ``config`` (the experiment's
    resolved configuration: budget sizes, eps, scales, hyperparameters) is recorded as "config", and
    ``decisions`` (the seeds used and every threshold a verdict or rule applied) as "decisions";
    "run_conditions" says what else the machine was doing (`run_conditions`), so a timing can be read.
    A row's "kind" is "setup" (a design constant, equal to the paper's by construction) or
    "simulated" (computed on invented data); neither gets a verdict. The commit stamp is
    `stamp_commit`'s: a full-budget run into the committed results refuses uncommitted code.
    """
    rows = [_check_row(dict(r)) for r in rows]
    for r in rows:
        _check_seeds(r, budget())
    keys = [r["key"] for r in rows]
    if len(set(keys)) != len(keys):
        raise ValueError(f"duplicate metrics keys: {sorted({k for k in keys if keys.count(k) > 1})}")
    commit = stamp_commit()
    doc = {"notebook": notebook, "budget": budget(),
           "runtime_s": None if runtime_s is None else round(float(runtime_s), 1),
           "git_commit": commit,
           "config": None if config is None else config_record(config), "decisions": decisions,
           "run_conditions": run_conditions(), "rows": rows}
    data = json.dumps(doc, indent=1, default=_json_default, allow_nan=False).encode() + b"\n"
    return atomic_write(results_dir() / notebook / "metrics.json", lambda fh: fh.write(data))


def rows_table(rows: list[dict]):
    """Metrics rows as a notebook's closing table (pandas): label, the paper's number, ours with its
    95% interval, the unit and the row's kind, one row per key."""
    import pandas as pd

    def ours(r):
        ci = r.get("ci95")
        return f"{r['reproduced']}" + (f" [{ci[0]}, {ci[1]}]" if ci else "")

    return pd.DataFrame([{"key": r["key"], "quantity": r["label"], "paper": r["paper"], "ours": ours(r),
                          "unit": r["unit"], "kind": r.get("kind", "result")} for r in rows]).set_index("key")


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


class MetricsError(ValueError):
    """A metrics.json that cannot be read or does not follow the schema; names the file."""


def read_metrics(path: Path) -> dict:
    """A metrics.json, checked against the schema (notebook, rows with the required keys)."""
    try:
        doc = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise MetricsError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}); "
                           "re-run its notebook or restore it from git") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("notebook"), str) or not isinstance(doc.get("rows"), list):
        raise MetricsError(f"{path}: needs a 'notebook' name and a 'rows' list")
    try:
        for r in doc["rows"]:
            _check_seeds(_check_row(r if isinstance(r, dict) else {"key": r}), str(doc.get("budget")))
    except ValueError as exc:
        raise MetricsError(f"{path}: {exc}") from None
    keys = [r["key"] for r in doc["rows"]]
    if len(set(keys)) != len(keys):
        raise MetricsError(f"{path}: duplicate metrics keys {sorted({k for k in keys if keys.count(k) > 1})}")
    runtime = doc.get("runtime_s")
    if runtime is not None and not (_is_number(runtime) and np.isfinite(runtime) and runtime >= 0):
        raise MetricsError(f"{path}: runtime_s must be a non-negative number of seconds or null, got {runtime!r}")
    return doc


from .commands import main  # noqa: E402
from .provenance import git_commit  # noqa: E402  (after the helpers it builds on)
from .runner import run_notebooks  # noqa: E402
from .summary import README_END, README_START, build_summary, readme_text, summary_rows, verdict  # noqa: E402

__all__ = ["BUDGETS", "FIGURE_DPI", "ROOT", "MetricsError", "README_END", "README_START", "budget",
           "build_summary", "config_record", "git_commit", "main", "read_metrics", "results_dir",
           "run_notebooks", "save_figure", "seed_everything", "select_config", "stamp_commit", "summary_rows",
           "readme_text", "rows_table", "run_conditions", "runs_cache", "use_results_variant", "verdict",
           "write_metrics"]

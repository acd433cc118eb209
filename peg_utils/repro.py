"""The notebooks' harness: budget, seeding, figures, metrics.json and the summary (docs/design.md, sections 4-5).

Where results go: at ``PEG_BUDGET=full`` into ``results/`` (committed); at ``fast`` (what
``make test`` runs) into ``results/_fast/`` (ignored by git), so a test run never replaces the
committed full-budget results. ``PEG_RESULTS_DIR`` overrides both. A notebook that cannot
reproduce the committed results on this machine (notebook 05 without the licensed JIGSAWS files)
calls `use_results_variant`, and its results and executed copy go to ``<results>/_<variant>/``.

`run_notebooks` executes each notebook into a temporary file and puts it in place only when the
run succeeded: a failed or interrupted run leaves the committed notebook untouched.

Command line (used by ``make reproduce``)::

    python -m peg_utils.repro run [--only 03] notebooks/*.ipynb
    python -m peg_utils.repro summary
    python -m peg_utils.repro readme
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: fast: CI (< 3 min per notebook); full: the committed results; paper: the paper's own training budgets
#: where they exceed ours (notebook 03; other notebooks run their full budget), results to results/_paper/.
BUDGETS = ("fast", "full", "paper")
ROOT = Path(__file__).resolve().parent.parent
#: A reproduced value within this relative difference of the paper's "matches"; within CLOSE, "close".
MATCH_RTOL, CLOSE_RTOL = 0.02, 0.10


def budget() -> str:
    """The run budget from ``PEG_BUDGET`` (default ``full``); anything else is an error."""
    value = os.environ.get("PEG_BUDGET", "full").strip().lower()
    if value not in BUDGETS:
        raise ValueError(f"PEG_BUDGET must be one of {BUDGETS}, got {value!r}")
    return value


def select_config(configs: dict, name: str | None = None):
    """The configuration of budget ``name`` (default: the current `budget()`) from an experiment's
    ``CONFIGS = {"fast": Config(...), "full": Config(...)}``; an unknown budget is an error.
    ``paper`` falls back to ``full`` for an experiment without a paper-scale configuration."""
    name = budget() if name is None else name
    if name == "paper" and "paper" not in configs and "full" in configs:
        name = "full"
    if name not in configs:
        raise ValueError(f"budget must be one of {tuple(configs)}, got {name!r}")
    return configs[name]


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


_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write(path: Path, write) -> Path:
    """Write ``path`` through ``write(binary_file)`` into a temp file in the same folder, then rename
    it over ``path``: a failed or interrupted write leaves the previous file whole and no temp file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give results the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def refuse_overwrite(paths, force: bool, how: str = "pass --force to overwrite") -> None:
    """The one overwrite guard: unless ``force``, raise FileExistsError naming the first existing
    path among ``paths`` and how many exist, with ``how`` as the fix."""
    existing = [Path(p) for p in paths if p is not None and Path(p).exists()]
    if existing and not force:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        raise FileExistsError(f"{existing[0]} exists{more}; {how}")


def save_figure(fig, name: str, dpi: int = 120) -> Path:
    """Save a matplotlib figure as ``<results>/figures/<name>.png`` (atomically) and return the path."""
    if not name or "/" in name or name.endswith(".png"):
        raise ValueError(f"figure name must be a plain stem like '05_knot_dags', got {name!r}")
    return atomic_write(results_dir() / "figures" / f"{name}.png",
                         lambda fh: fig.savefig(fh, format="png", dpi=dpi, bbox_inches="tight"))


ROW_KEYS = {"key", "label", "paper", "reproduced", "unit"}


def _check_row(row: dict) -> dict:
    missing = ROW_KEYS - row.keys()
    if missing:
        raise ValueError(f"metrics row {row.get('key', row)!r} lacks {sorted(missing)}")
    if row.get("bound") not in (None, "upper", "lower"):
        raise ValueError(f"metrics row {row['key']!r}: bound must be 'upper', 'lower' or absent")
    return row


def git_commit() -> str:
    """Short commit of the working tree, '+dirty' when tracked code differs from it.

    Notebooks and results/ are left out of the check: `make reproduce` rewrites them in place
    while it runs, which must not mark its own run as dirty.
    """
    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    changed = git("status", "--porcelain", "--untracked-files=no", "--", ".",
                  ":!notebooks/*.ipynb", ":!results")
    return commit + ("+dirty" if changed else "")


def write_metrics(notebook: str, rows: list[dict], runtime_s: float | None = None, config=None) -> Path:
    """Write ``<results>/<notebook>/metrics.json`` atomically (schema: docs/design.md, section 5).

    Each row needs key, label, paper (None if the paper gives no number), reproduced, unit;
    n, ci95 and bound ("upper" when the paper's number is an upper bound such as "< 30 s",
    "lower" for a lower bound) are optional. Keys must be unique. ``config`` (the experiment's
    resolved configuration: budget sizes, eps, scales, hyperparameters) is recorded as "config".
    """
    rows = [_check_row(dict(r)) for r in rows]
    keys = [r["key"] for r in rows]
    if len(set(keys)) != len(keys):
        raise ValueError(f"duplicate metrics keys: {sorted({k for k in keys if keys.count(k) > 1})}")
    doc = {"notebook": notebook, "budget": budget(),
           "runtime_s": None if runtime_s is None else round(float(runtime_s), 1),
           "git_commit": git_commit(),
           "config": None if config is None else config_record(config), "rows": rows}
    data = json.dumps(doc, indent=1, default=_json_default).encode() + b"\n"
    return atomic_write(results_dir() / notebook / "metrics.json", lambda fh: fh.write(data))


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def verdict(paper, reproduced, bound: str | None = None) -> str:
    """'matches' / 'close' / 'differs' for a scalar pair; '' when either is not a number.

    Values: relative tolerance 2% (matches) and 10% (close). ``bound="upper"`` (the paper says
    "< paper") or ``"lower"`` ("> paper"): matches when the reproduced value is on the right side.
    """
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (paper, reproduced)):
        return ""
    if bound == "upper":
        return "matches" if reproduced <= paper else "differs"
    if bound == "lower":
        return "matches" if reproduced >= paper else "differs"
    scale = max(abs(paper), 1e-12)
    rel = abs(reproduced - paper) / scale
    return "matches" if rel <= MATCH_RTOL else "close" if rel <= CLOSE_RTOL else "differs"


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    return str(v)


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
            _check_row(r if isinstance(r, dict) else {"key": r})
    except ValueError as exc:
        raise MetricsError(f"{path}: {exc}") from None
    return doc


def summary_rows(root: Path) -> list[dict]:
    """One row per metrics row of every ``<root>/*/metrics.json``, sorted by notebook."""
    out = []
    for path in sorted(root.glob("*/metrics.json")):
        doc = read_metrics(path)
        for r in doc["rows"]:
            num = all(isinstance(r[k], int | float) and not isinstance(r[k], bool) for k in ("paper", "reproduced"))
            out.append({"notebook": doc["notebook"], "key": r["key"], "label": r["label"],
                        "paper": r["paper"], "reproduced": r["reproduced"],
                        "difference": (r["reproduced"] - r["paper"]) if num else None,
                        "verdict": "" if r.get("kind") in ("setup", "simulated")
                        else verdict(r["paper"], r["reproduced"], r.get("bound")),
                        "bound": r.get("bound"),
                        "runtime_s": doc.get("runtime_s"), "budget": doc.get("budget")})
    return out


def build_summary(root: Path | None = None) -> tuple[Path, Path]:
    """Write ``summary.md`` and ``summary.csv`` under the results root from the metrics files."""
    root = Path(root) if root else results_dir()
    rows = summary_rows(root)
    buf = io.StringIO()
    cols = ["notebook", "key", "label", "paper", "reproduced", "difference", "verdict"]
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    csv_path = atomic_write(root / "summary.csv", lambda fh: fh.write(buf.getvalue().encode()))
    commits = sorted({read_metrics(p).get("git_commit") or "unknown" for p in root.glob("*/metrics.json")})
    lines = ["# Paper vs reproduced", "",
             f"Built from `*/metrics.json` (runs at commits {', '.join(commits)}). Verdict: "
             f"|reproduced - paper| / |paper| <= {MATCH_RTOL:.0%} matches, <= {CLOSE_RTOL:.0%} close, else "
             "differs; for a bound (< or >) matches when on its side; none for simulated or setup rows; blank "
             "where not a scalar pair.", ""]
    runtimes = {}
    for r in rows:
        runtimes.setdefault(r["notebook"], (r["runtime_s"], r["budget"]))
    lines += ["| notebook | budget | wall time (s) |", "|---|---|---|"]
    lines += [f"| {nb} | {b} | {_fmt(t)} |" for nb, (t, b) in runtimes.items()]
    lines += ["", "| notebook | quantity | paper | reproduced | difference | verdict |", "|---|---|---|---|---|---|"]
    sign = {"upper": "< ", "lower": "> ", None: ""}
    lines += [f"| {r['notebook']} | {r['label']} (`{r['key']}`) | {sign[r['bound']]}{_fmt(r['paper'])} "
              f"| {_fmt(r['reproduced'])} | {_fmt(r['difference'])} | {r['verdict']} |" for r in rows]
    text = "\n".join(lines) + "\n"
    md_path = atomic_write(root / "summary.md", lambda fh: fh.write(text.encode()))
    return md_path, csv_path


README_START, README_END = "<!-- summary:start -->", "<!-- summary:end -->"


def update_readme(readme: Path | None = None, root: Path | None = None) -> Path:
    """Replace the block between the summary markers of README.md with results/summary.md (each
    notebook's wall time, then the paper-vs-reproduced table): a function of the committed metrics
    files only, so a run that changed no metrics leaves README.md unchanged."""
    readme = Path(readme) if readme else ROOT / "README.md"
    root = Path(root) if root else results_dir()
    text = readme.read_text()
    if text.count(README_START) != 1 or text.count(README_END) != 1:
        raise ValueError(f"{readme} needs exactly one {README_START} ... {README_END} block")
    summary = (root / "summary.md").read_text().split("\n", 2)[2].strip()  # drop the title line
    head, rest = text.split(README_START)
    tail = rest.split(README_END)[1]
    body = (f"{README_START}\n<!-- generated by `python -m peg_utils.repro readme` from results/summary.md -->\n"
            f"Wall time per notebook at the full budget on this machine (2 cores), then every headline number:\n\n"
            f"{summary}\n")
    return atomic_write(readme, lambda fh: fh.write((head + body + README_END + tail).encode()))


def _copy(src: Path, dst: Path) -> Path:
    data = Path(src).read_bytes()
    return atomic_write(Path(dst), lambda fh: fh.write(data))


def run_notebooks(paths: list[str], only: str | None = None) -> None:
    """Execute notebooks with papermill (progress per cell); stop at the first failure.

    Each runs into a temporary file. On success it replaces the committed notebook at the full
    budget, or goes to ``<results>/notebooks/`` at ``fast`` (or under the variant the notebook chose,
    `use_results_variant`). On a failure or an interrupt the committed notebook is untouched; the
    executed copy of a failed run goes to ``<results>/_failed/``.
    """
    import papermill as pm

    selected = [p for p in paths if only is None or Path(p).name.startswith(only)]
    if not selected:
        raise SystemExit(f"no notebook matches {only!r} among {paths}")
    for path in selected:
        start, name = time.time(), Path(path).name
        print(f"--- {path} (PEG_BUDGET={budget()})", flush=True)
        with tempfile.TemporaryDirectory(prefix="peg_run_") as tmp:
            executed, report = Path(tmp) / name, Path(tmp) / "report.json"
            os.environ["PEG_RUN_REPORT"] = str(report)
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


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m peg_utils.repro", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="execute notebooks in place")
    run.add_argument("notebooks", nargs="+")
    run.add_argument("--only", help="run only notebooks whose file name starts with this, e.g. 03")
    sub.add_parser("summary", help="build summary.md / summary.csv from the metrics files")
    sub.add_parser("readme", help="insert results/summary.md into README.md between its markers")
    args = parser.parse_args(argv)
    if args.cmd == "run":
        run_notebooks(args.notebooks, args.only)
    try:
        if args.cmd == "summary":
            for p in build_summary():
                print(f"wrote {p}")
        elif args.cmd == "readme":
            print(f"wrote {update_readme()}")
    except MetricsError as exc:
        print(f"repro: error: {exc}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main(sys.argv[1:])

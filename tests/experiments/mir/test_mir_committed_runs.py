"""Notebook 03's committed runs are found under the names today's code gives them.

A run's record name hashes the code its job imports (`rl.runs.job_key`), so an edit there renames every run: without
`mir.runs.carry_over_runs` (for a change shown not to change the runs) or new runs, notebook 03 at its full budget
would train every agent again, for hours, and the fast-budget CI would not notice."""

import json
from pathlib import Path

from peg_utils.experiments.mir import budgets
from peg_utils.experiments.mir import runs as mruns
from peg_utils.experiments.mir.centred import run_centred
from peg_utils.rl.runs import code_hash, job_key

RESULTS = Path(__file__).resolve().parents[3] / "results" / "03_mir_navigation"


def _misnamed(code_of) -> tuple[list[str], int]:
    """The committed records of today's plan items whose name is not ``job_key`` under ``code_of(fn)``, and how
    many such records were checked. Records of earlier settings (other Configs) are left to `mruns.earlier_runs`."""
    wrong, checked = [], 0
    for folder, (fn, jobs) in mruns.every_budgets_jobs().items():
        code, items = code_of(fn), {repr(i): i for i in jobs}  # a record keeps its item's repr
        for path in sorted((RESULTS / folder).glob("*.json")):
            item = items.get(json.loads(path.read_text())["item"])
            if item is not None:
                checked += 1
                if path.stem != job_key(fn, item, code):
                    wrong.append(f"{folder}/{path.name}")
    return wrong, checked


def test_every_committed_run_of_todays_plans_is_named_by_todays_code():
    """If this fails, carry the runs over (`mir.runs.carry_over_runs`) when the change leaves them as they were, or
    run them again. Control: under any other code hash every checked record is misnamed."""
    wrong, checked = _misnamed(lambda fn: code_hash(fn.__module__))
    assert wrong == [] and checked >= len(mruns.plan_keys(budgets.config("full")))
    assert len(_misnamed(lambda fn: "0" * 64)[0]) == checked


def test_the_full_budgets_runs_and_their_loitering_test_are_all_committed():
    full = budgets.config("full")
    assert mruns.plan_keys(full) <= {p.stem for p in (RESULTS / "runs").glob("*.json")}
    code = code_hash(run_centred.__module__)
    centred = {job_key(run_centred, ("TD3", seed, full), code) for seed in range(full.seeds)}
    assert centred <= {p.stem for p in (RESULTS / "runs_centred").glob("*.json")}

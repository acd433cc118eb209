"""Carrying saved runs over a code change that does not change what they compute.

A run's record is named by its function, its item and the code hash of the modules the function
imports (`runs.job_key`), so any edit to that code gives every run a new name and the next call runs it
again. When an edit is shown not to change what a job computes (e.g. settings moved out of the job's
modules while every item stays equal), `carry_over` renames the records to today's names instead of
re-running hours of training. Each record keeps its result, its item and when and by which commit it
was written; its ``key`` and ``code_hash`` become today's, and ``carried_over`` lists the old ones with
the reason, oldest first (a record may be carried more than once), so a reader sees which code produced
the result.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path


def carry_over(fn: Callable, items: Iterable, cache: Path | str, old_code: str, why: str,
               note: dict | None = None) -> list[Path]:
    """Rename the records in ``cache`` of ``fn`` over ``items`` written under code hash ``old_code`` to
    their names under today's code (module doc); ``why`` says how the change was shown not to change
    the results, ``note`` adds fields (e.g. the commit). Returns the new paths; an item without an old
    record is skipped. Nothing is overwritten: a record that already has today's name is an error."""
    from ..io import atomic_write
    from .runs import code_hash, job_key, load_record

    cache, code = Path(cache), code_hash(getattr(fn, "__module__", "") or "")
    if old_code == code:
        raise ValueError(f"the code hash is still {old_code[:12]}...: the records keep their names")
    if not why.strip():
        raise ValueError("say why the results are unchanged (why=...): it is kept in each record")
    moved = []
    for item in items:
        old, new = (cache / f"{job_key(fn, item, c)}.json" for c in (old_code, code))
        if not old.exists():
            continue
        if new.exists():
            raise FileExistsError(f"{new} exists already (a run of {item!r} under today's code); {old} is left")
        record = load_record(old)
        if record.get("code_hash") != old_code:
            raise ValueError(f"{old} records code hash {record.get('code_hash')!r}, not {old_code!r}")
        earlier = record.get("carried_over", [])  # the first carried records held one entry, not a list
        carried = [*([earlier] if isinstance(earlier, dict) else earlier),
                   {"key": record["key"], "code_hash": old_code, "why": why, **(note or {})}]
        record.update(key=new.stem, code_hash=code, carried_over=carried)
        atomic_write(new, json.dumps(record, indent=1, allow_nan=False) + "\n")
        old.unlink()
        moved.append(new)
    return moved

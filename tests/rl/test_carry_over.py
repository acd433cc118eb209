"""Saved runs carried over a code change that does not change them: renamed, not re-run, never overwritten."""

import json

import pytest

from peg_utils.rl import runs
from peg_utils.rl.carry_over import carry_over
from peg_utils.rl.runs import SCHEDULER_VARIABLE, code_hash, load_record, run_parallel

OLD = "0" * 64


def counted(item):
    """Square ``k`` and log that it ran (so a test sees which runs were run again)."""
    log, k = item
    with open(log, "a") as fh:
        fh.write(f"{k}\n")
    return k * k


def saved_under_old_code(monkeypatch, cache, items):
    """Run ``items`` as if the code hash were `OLD`, then restore today's hash."""
    with monkeypatch.context() as patch:
        patch.setattr(runs, "code_hash", lambda module: OLD)
        run_parallel(counted, items, n_jobs=1, progress=False, cache=cache, note={"commit": "abc1234"})


def test_carried_records_are_found_under_todays_code_and_keep_what_wrote_them(tmp_path, monkeypatch):
    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    log, cache = tmp_path / "log", tmp_path / "cache"
    items = [(str(log), k) for k in range(3)]
    saved_under_old_code(monkeypatch, cache, items)
    before = {load_record(p)["item"]: load_record(p) for p in cache.glob("*.json")}
    moved = carry_over(counted, items[:2], cache, OLD, why="only settings moved", note={"by": "def5678"})
    assert len(moved) == 2 and len(list(cache.glob("*.json"))) == 3     # the third item was not asked for
    assert run_parallel(counted, items[:2], n_jobs=1, progress=False, cache=cache) == [0, 1]
    assert log.read_text().split() == ["0", "1", "2"]                   # nothing ran again
    today = code_hash(counted.__module__)
    for path in moved:
        record = load_record(path)
        old = before[record["item"]]
        assert record["key"] == path.stem and record["code_hash"] == today
        assert record["carried_over"] == [{"key": old["key"], "code_hash": OLD, "why": "only settings moved",
                                           "by": "def5678"}]
        assert {k: record[k] for k in ("result", "commit", "finished", "call_started")} == \
               {k: old[k] for k in ("result", "commit", "finished", "call_started")}
    run_parallel(counted, items[2:], n_jobs=1, progress=False, cache=cache)  # the uncarried one runs again
    assert log.read_text().split() == ["0", "1", "2", "2"]


def test_carry_over_refuses_to_overwrite_a_mismatch_or_no_reason(tmp_path, monkeypatch):
    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    log, cache = tmp_path / "log", tmp_path / "cache"
    items = [(str(log), 1)]
    saved_under_old_code(monkeypatch, cache, items)
    today = code_hash(counted.__module__)
    with pytest.raises(ValueError, match="keep their names"):
        carry_over(counted, items, cache, today, why="x")
    with pytest.raises(ValueError, match="say why"):
        carry_over(counted, items, cache, OLD, why=" ")
    (old,) = cache.glob("*.json")
    record = json.loads(old.read_text())
    old.write_text(json.dumps(dict(record, code_hash="f" * 64)))
    with pytest.raises(ValueError, match="records code hash"):
        carry_over(counted, items, cache, OLD, why="x")
    old.write_text(json.dumps(record))
    run_parallel(counted, items, n_jobs=1, progress=False, cache=cache)    # today's run of the same item
    with pytest.raises(FileExistsError, match="exists already"):
        carry_over(counted, items, cache, OLD, why="x")
    assert old.exists() and len(list(cache.glob("*.json"))) == 2          # both kept
    assert carry_over(counted, [(str(log), 7)], cache, OLD, why="x") == []  # no old record: nothing to do


def test_a_record_carried_again_keeps_every_earlier_carry(tmp_path, monkeypatch):
    monkeypatch.delenv(SCHEDULER_VARIABLE, raising=False)
    cache, items = tmp_path / "cache", [(str(tmp_path / "log"), 2)]
    saved_under_old_code(monkeypatch, cache, items)
    (path,) = cache.glob("*.json")
    first = {"key": "k0", "code_hash": "1" * 64, "why": "an earlier move"}
    for earlier in (first, [first]):  # one entry (as the first carried records hold it) or a list
        path.write_text(json.dumps(dict(load_record(path), carried_over=earlier, code_hash=OLD)))
        (moved,) = carry_over(counted, items, cache, OLD, why="again")
        assert [c["why"] for c in load_record(moved)["carried_over"]] == ["an earlier move", "again"]
        moved.rename(path)

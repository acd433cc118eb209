"""The harness's rules beyond the existing tests: where the paper budget's results go, what a metrics
file may hold (point intervals, finite interval ends, a zero runtime), how a count is told from a
measured value, and the interval columns of summary.csv."""

import csv
import json

import pytest

from peg_utils import repro
from peg_utils.repro.summary import verdict


def metrics_file(folder, rows, runtime_s=1.0):
    path = folder / "01_x" / "metrics.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"notebook": "01_x", "budget": "fast", "runtime_s": runtime_s, "git_commit": "abc",
                                "rows": rows}))
    return path


def row(**kw):
    return {"key": "k", "label": "K", "paper": 0.8, "reproduced": 0.8, "unit": "fraction", **kw}


def test_paper_budget_results_go_to_their_own_folder_not_the_committed_one(monkeypatch):
    monkeypatch.delenv("PEG_RESULTS_DIR", raising=False)
    monkeypatch.setenv("PEG_BUDGET", "paper")
    assert repro.results_dir() == repro.ROOT / "results" / "_paper"


def test_a_point_interval_is_a_valid_ci95(tmp_path):
    doc = repro.read_metrics(metrics_file(tmp_path, [row(ci95=[0.8, 0.8])]))
    assert doc["rows"][0]["ci95"] == [0.8, 0.8]


def test_an_infinite_interval_end_is_refused_by_name(tmp_path):
    path = tmp_path / "01_x" / "metrics.json"
    path.parent.mkdir()
    # JSON has no infinity, but Python's reader accepts the token: a hand-edited file may hold it
    path.write_text('{"notebook": "01_x", "runtime_s": 1, "rows": [{"key": "k", "label": "K", "paper": 0.8, '
                    '"reproduced": 0.8, "unit": "fraction", "ci95": [0.1, Infinity]}]}')
    with pytest.raises(repro.MetricsError, match=r"01_x/metrics.json: metrics row 'k': ci95 is \[0.1, inf\]"):
        repro.read_metrics(path)


def test_a_zero_runtime_is_a_valid_runtime(tmp_path):
    assert repro.read_metrics(metrics_file(tmp_path, [row()], runtime_s=0))["runtime_s"] == 0
    with pytest.raises(repro.MetricsError, match="runtime_s must be a non-negative"):
        repro.read_metrics(metrics_file(tmp_path, [row()], runtime_s=-1))


def test_only_an_integer_paper_and_an_integer_result_are_judged_as_a_count():
    assert verdict(3, 3) == "equal" and verdict(3, 4) == "differs"
    # an integer paper value beside a measured (float) one is judged by the interval rule
    assert verdict(3, 3.0) == "no interval"
    assert verdict(3, 2.9, ci95=[2.8, 3.1]) == "consistent"
    assert verdict(3, 2.5, ci95=[2.0, 4.0]) == "inconclusive"
    assert verdict(3.0, 3) == "no interval"


def test_summary_csv_gives_each_interval_its_low_and_high_end(tmp_path):
    metrics_file(tmp_path, [row(key="a", ci95=[0.7, 0.9]), row(key="b")])
    _, table, _ = repro.build_summary(tmp_path)
    lines = {r["key"]: r for r in csv.DictReader(table.read_text().splitlines())}
    assert (lines["a"]["ci95_lo"], lines["a"]["ci95_hi"]) == ("0.7", "0.9")
    assert (lines["b"]["ci95_lo"], lines["b"]["ci95_hi"]) == ("", "")

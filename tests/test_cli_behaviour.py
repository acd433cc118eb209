"""The `peglearn` CLI's bootstrap reading and outputs: the default weak-edge threshold, what "weak"
means at the threshold, the eps border, the direction of a pair never ordered, the tanh saturation
threshold, and one output file named two ways."""

import json

import numpy as np

from peg_utils.analysis import bootstrap_edges
from peg_utils.cli import main
from peg_utils.cli.scores import scale_warnings
from peg_utils.cli.uncertainty import net_differences, pair_report, reading

CLEAR = "id,a,b,c\n" + "".join(f"r{k},{5 + k % 2},{3 + k % 3},2\n" for k in range(12))


def run(tmp_path, capsys, *args):
    csv = tmp_path / "scores.csv"
    csv.write_text(CLEAR)
    code = main([str(csv), *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_default_weak_edge_threshold_is_80_percent(tmp_path, capsys):
    out = tmp_path / "g.json"
    assert run(tmp_path, capsys, "--bootstrap", "50", "--out", out)[0] == 0
    doc = json.loads(out.read_text())
    assert doc["bootstrap"]["min_frequency"] == 0.8
    assert all(e["weak"] == (e["frequency"] < 0.8) for e in doc["edges"])


def test_an_edge_found_in_exactly_min_frequency_of_the_resamples_is_not_weak(tmp_path, capsys):
    out = tmp_path / "g.json"
    code, text, _ = run(tmp_path, capsys, "--bootstrap", "50", "--min-frequency", "1", "--out", out)
    doc = json.loads(out.read_text())
    assert code == 0 and doc["edges"] and all(e["frequency"] == 1.0 for e in doc["edges"])
    assert not any(e["weak"] for e in doc["edges"]) and "weak" not in text.split("bootstrap:")[0]


def test_a_net_difference_whose_interval_starts_at_eps_is_clear():
    assert reading(0.3, 0.5, 0.3) == "clear"  # every resample reaches eps
    assert reading(0.29, 0.5, 0.3).startswith("tie at the eps border")
    assert reading(-0.1, 0.5, 0.3).startswith("near-tie")
    assert reading(0.0, 0.5, 0.0).startswith("near-tie")


def test_a_pair_never_ordered_either_way_is_reported_in_column_order():
    Z = np.array([[3.0, 3.0, 1.0], [2.0, 2.0, 0.0], [4.0, 4.0, 1.5], [3.5, 3.5, 0.5]])  # a and b always tie
    boot = bootstrap_edges(Z, 0.0, 40, seed=1, specs=["a", "b", "c"])
    pairs = pair_report(boot, net_differences(Z, boot))
    tie = [p for p in pairs if {p["from"], p["to"]} == {"a", "b"}]
    assert len(tie) == 1 and (tie[0]["from"], tie[0]["to"]) == ("a", "b")
    assert tie[0]["frequency"] == tie[0]["reverse_frequency"] == 0.0 and tie[0]["neither"] == 1.0


def test_tanh_saturation_is_warned_about_beyond_twice_the_scale_only():
    Z = np.array([[1.5, 2.5], [-1.5, -2.5], [1.9, 3.0]])
    warnings = scale_warnings(["mild", "strong"], Z, "tanh", 1.0)
    assert len(warnings) == 1 and "column strong" in warnings[0] and "100%" in warnings[0]


def test_one_output_file_named_two_ways_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(tmp_path, capsys, "--out", "g.png", "--png", tmp_path / "g.png")
    assert code == 2 and "are the same file" in err and out == ""
    assert not (tmp_path / "g.png").exists()

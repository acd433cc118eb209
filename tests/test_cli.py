"""The `peglearn` command line: happy path, malformed input (exit 2, one line), no overwriting."""

import json
import subprocess
import sys

import pytest

from peg_utils.cli import main


def write(tmp_path, text, name="scores.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_happy_path_with_id_column(tmp_path, capsys):
    csv = write(tmp_path, "demo,goal,speed,safe\nd1,3,1,3\nd2,2,0,2\n")
    out, png = tmp_path / "g.json", tmp_path / "g.png"
    assert main([str(csv), "--eps", "0.5", "--out", str(out), "--png", str(png)]) == 0
    text = capsys.readouterr().out
    assert "goal -> speed" in text and "safe -> speed" in text
    assert "weights (eq. 2): goal=3, speed=1, safe=3" in text
    assert "ordering: goal = safe > speed" in text
    graph = json.loads(out.read_text())
    assert graph["specs"] == ["goal", "speed", "safe"] and graph["weights"] == [3, 1, 3]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_without_id_column_and_tanh(tmp_path, capsys):
    csv = write(tmp_path, "a,b\n10,0\n8,1\n")
    assert main([str(csv), "--normalize", "tanh", "--scale", "5", "--eps", "0.1"]) == 0
    assert "a -> b" in capsys.readouterr().out


@pytest.mark.parametrize("text, match", [
    ("", "is empty"),
    ("a,b\n", "no demonstration rows"),
    ("a,b\n1,2\n3\n", "row 3 has 1 fields"),
    ("a,b\n1,x\n", "row 2, column 'b': 'x' is not a number"),
    ("a,b\n1,nan\n", "row 2, column 'b': 'nan' is not a finite number"),
    ("id\nd1\n", "no specification columns"),
    ("a,a\n1,2\n", "duplicated"),
])
def test_malformed_input_exits_2_with_one_line(tmp_path, capsys, text, match):
    csv = write(tmp_path, text)
    assert main([str(csv)]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_missing_file(tmp_path, capsys):
    assert main([str(tmp_path / "nope.csv")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_refuses_to_overwrite_without_force(tmp_path, capsys):
    csv = write(tmp_path, "a,b\n1,0\n")
    out = write(tmp_path, "precious", "g.json")
    assert main([str(csv), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert out.read_text() == "precious"
    assert main([str(csv), "--out", str(out), "--force"]) == 0
    assert json.loads(out.read_text())["specs"] == ["a", "b"]


def test_console_script_runs_as_a_process(tmp_path):
    csv = write(tmp_path, "a,b\n1,x\n")
    proc = subprocess.run([sys.executable, "-m", "peg_utils.cli", str(csv)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.startswith("peglearn: error:") and "Traceback" not in proc.stderr


# ---- hardening: output paths checked before any work, atomic writes, strict JSON, header checks ----

def run_cli(args, capsys):
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("make_args, match", [
    (lambda d: ["--out", d / "missing" / "g.json"], "does not exist"),
    (lambda d: ["--out", d / "file.txt" / "g.json"], "is not a folder"),
    (lambda d: ["--out", d, "--force"], "is a folder"),
    (lambda d: ["--png", d / "g.bmpx"], "unknown image format"),
    (lambda d: ["--out", d / "same", "--png", d / "same"], "the same file"),
])
def test_bad_output_paths_exit_2_before_any_work(tmp_path, capsys, make_args, match):
    csv = write(tmp_path, "a,b\n1,0\n")
    write(tmp_path, "not a folder", "file.txt")
    before = sorted(p.name for p in tmp_path.iterdir())
    code, out, err = run_cli([csv, *make_args(tmp_path)], capsys)
    assert code == 2 and match in err and err.count("\n") == 1 and "Traceback" not in err
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == before


def test_unwritable_folder_is_named(tmp_path, capsys, monkeypatch):
    import os

    csv = write(tmp_path, "a,b\n1,0\n")
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if mode == os.W_OK else real(p, mode))
    code, _, err = run_cli([csv, "--out", tmp_path / "g.json"], capsys)
    assert code == 2 and "cannot write into" in err and str(tmp_path) in err


def test_a_failed_write_keeps_the_previous_output(tmp_path, capsys, monkeypatch):
    """A full disk during the write: the old graph.json survives whole and no temp file is left."""
    import os

    from peg_utils import repro

    csv = write(tmp_path, "a,b\n1,0\n")
    out = write(tmp_path, '{"old": true}\n', "g.json")

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(repro.os, "replace", full_disk)
    code, _, err = run_cli([csv, "--out", out, "--force"], capsys)
    assert code == 2 and "No space left on device" in err and str(out) in err
    assert out.read_text() == '{"old": true}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json", "scores.csv"]
    assert os.replace is full_disk


def test_png_failure_writes_nothing(tmp_path, capsys, monkeypatch):
    from peg_utils import plotting

    csv = write(tmp_path, "a,b\n1,0\n")
    monkeypatch.setattr(plotting, "draw_dag", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("boom")))
    code, _, err = run_cli([csv, "--out", tmp_path / "g.json", "--png", tmp_path / "g.png"], capsys)
    assert code == 2 and "boom" in err
    assert not (tmp_path / "g.json").exists() and not (tmp_path / "g.png").exists()


@pytest.mark.parametrize("text, match", [
    ("1,2,3\n4,5,6\n", "add a header row"),
    ("a,b,\n1,2,3\n", "column 3 of the header is blank"),
    ("id,,\nd1,2,3\n", "column 2 of the header is blank"),
    ("id,a,a\nd1,1,2\n", "duplicated: ['a']"),
])
def test_header_problems_are_named(tmp_path, capsys, text, match):
    code, _, err = run_cli([write(tmp_path, text)], capsys)
    assert code == 2 and match in err


def test_huge_values_are_an_error_and_json_is_strict(tmp_path, capsys):
    csv = write(tmp_path, "a,b\n1e308,-1e308\n")
    code, _, err = run_cli([csv, "--out", tmp_path / "g.json"], capsys)
    assert code == 2 and "overflows" in err and "demonstration 1" in err
    assert not (tmp_path / "g.json").exists()


# ---- rankings, scales, bootstrap, self-explaining outputs ----------------------------------------

LIKERT = "id,clarity,safety,speed\nr1,6,7,2\nr2,5,7,3\nr3,7,6,1\nr4,6,7,2\n"


def test_rank_prints_and_writes_every_demonstration_best_first(tmp_path, capsys):
    out = tmp_path / "g.json"
    code, text, _ = run_cli([write(tmp_path, LIKERT), "--rank", "--out", out], capsys)
    assert code == 0 and "demonstrations by r = Z w / sum(w), the weighted mean score" in text
    doc = json.loads(out.read_text())
    scores = [d["score"] for d in doc["demo_scores"]]
    assert scores == sorted(scores, reverse=True)
    by_id = {d["id"]: d for d in doc["demo_scores"]}
    assert by_id["r1"]["rank"] == by_id["r4"]["rank"]  # r1 and r4 have the same ratings: they share a rank
    assert sorted(d["rank"] for d in doc["demo_scores"]) in ([1, 1, 3, 4], [1, 2, 2, 4], [1, 2, 3, 3])
    w = dict(zip(doc["specs"], doc["weights"]))
    r2 = (5 * w["clarity"] + 7 * w["safety"] + 3 * w["speed"]) / sum(w.values())
    assert by_id["r2"]["score"] == pytest.approx(r2)
    assert f"{by_id['r1']['rank']}= r1" in text.replace("  ", " ")
    assert text.index("r2") < text.index("r3")  # printed in rank order too (r2: 5/7/3 beats r3: 7/6/1)


def test_json_explains_itself_and_loads_back(tmp_path, capsys):
    from peg_utils.peglearn import PerformanceGraph

    out = tmp_path / "g.json"
    csv = write(tmp_path, LIKERT)
    assert run_cli([csv, "--normalize", "tanh", "--scale", "3", "--eps", "0.1", "--out", out], capsys)[0] == 0
    doc = json.loads(out.read_text())
    assert doc["schema"] == "peglearn-graph/1" and doc["input"] == str(csv) and (doc["m"], doc["n"]) == (4, 3)
    assert doc["normalization"]["method"] == "tanh" and set(doc["normalization"]["scales"]) == set(doc["specs"])
    described = {k for key in doc["fields"] for k in key.split(", ")}  # "m, n" describes both
    assert set(doc) - {"schema", "fields"} <= described, set(doc) - described
    graph = PerformanceGraph.from_dict(doc)
    assert graph.eps == 0.1 and graph.weights.tolist() == doc["weights"] and graph.ordering() == doc["ordering"]
    assert graph.score_range == tuple(doc["score_range"]) and max(map(abs, graph.score_range)) <= 1  # tanh


def test_bootstrap_frequencies_are_printed_written_and_seeded(tmp_path, capsys):
    csv, out = write(tmp_path, LIKERT), tmp_path / "g.json"
    code, text, _ = run_cli([csv, "--bootstrap", "200", "--seed", "3", "--out", out, "--png", tmp_path / "g.png"],
                            capsys)
    assert code == 0 and "frequency in 200 resamples" in text and "recurs in" in text
    doc = json.loads(out.read_text())
    assert doc["bootstrap"]["resamples"] == 200 and doc["bootstrap"]["seed"] == 3
    assert all(0 < e["frequency"] <= 1 for e in doc["edges"])
    out.unlink()
    run_cli([csv, "--bootstrap", "200", "--seed", "3", "--out", out], capsys)
    assert json.loads(out.read_text())["edges"] == doc["edges"]  # the same command, the same numbers


@pytest.mark.parametrize("scale, expected", [
    ("2", 2.0), ("1,2,4", {"clarity": 1.0, "safety": 2.0, "speed": 4.0}),
    ("speed=4,clarity=1,safety=2", {"clarity": 1.0, "safety": 2.0, "speed": 4.0}),
])
def test_scale_forms(tmp_path, capsys, scale, expected):
    out = tmp_path / "g.json"
    assert run_cli([write(tmp_path, LIKERT), "--normalize", "tanh", "--scale", scale, "--out", out], capsys)[0] == 0
    scales = json.loads(out.read_text())["normalization"]["scales"]
    assert scales == (expected if isinstance(expected, dict) else dict.fromkeys(scales, expected))


@pytest.mark.parametrize("args, match", [
    (["--scale", "2"], "--scale needs --normalize tanh"),
    (["--normalize", "tanh", "--scale", "1,2"], "2 values for 3 columns"),
    (["--normalize", "tanh", "--scale", "a=1,b=2,c=3"], "must be the specs"),
    (["--normalize", "tanh", "--scale", "-1"], "positive numbers"),
    (["--normalize", "tanh", "--scale", "big"], "use a number"),
    (["--bootstrap", "0"], "positive number of resamples"),
    (["--bootstrap", "10", "--min-frequency", "1.5"], "--min-frequency must be in"),
    (["--min-frequency", "0.5"], "--min-frequency needs --bootstrap"),
    (["--seed", "3"], "--seed needs --bootstrap"),
    (["--hasse"], "--hasse needs --png"),
])
def test_bad_new_options_exit_2(tmp_path, capsys, args, match):
    code, _, err = run_cli([write(tmp_path, LIKERT), *args], capsys)
    assert code == 2 and match in err and "Traceback" not in err


def test_units_and_saturation_are_warned_about(tmp_path, capsys):
    metres_km = "dist_cm,time_s\n100,0.1\n50,0.2\n80,0.1\n"  # on one magnitude, the edge dist -> time goes
    _, _, err = run_cli([write(tmp_path, metres_km), "--eps", "0.5"], capsys)
    assert "differ 561x in magnitude" in err and "--normalize tanh --scale std" in err
    assert err.count("in magnitude") == 1  # one units check, not the CLI's and learn_graph's both
    _, _, err = run_cli([write(tmp_path, LIKERT), "--normalize", "tanh"], capsys)
    assert "tanh saturates" in err and "clarity" in err
    _, _, err = run_cli([write(tmp_path, LIKERT), "--normalize", "tanh", "--scale", "std"], capsys)
    assert "tanh saturates" in err  # Likert ratings sit far from 0: std scales do not help, raw ratings do
    robustness = "reach,avoid\n0.5,-0.2\n-0.3,0.4\n0.1,0.0\n"
    for args in ([], ["--normalize", "tanh"], ["--normalize", "tanh", "--scale", "std"]):
        assert "warning" not in run_cli([write(tmp_path, robustness), *args], capsys)[2]


def test_the_units_warning_is_printed_once_with_the_bootstrap_too(tmp_path, capsys, recwarn):
    metres_km = "dist_cm,time_s\n100,0.1\n50,0.2\n80,0.1\n"
    _, _, err = run_cli([write(tmp_path, metres_km), "--eps", "0.5", "--bootstrap", "20"], capsys)
    assert err.count("in magnitude") == 1
    assert not [w for w in recwarn if "in magnitude" in str(w.message)]  # no second, Python-level copy


def test_constant_column_cannot_be_scaled_by_its_spread(tmp_path, capsys):
    code, _, err = run_cli([write(tmp_path, "a,b\n1,3\n1,4\n"), "--normalize", "tanh", "--scale", "std"], capsys)
    assert code == 2 and "['a'] are constant" in err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and "peglearn (peg_utils)" in capsys.readouterr().out


def test_the_method_and_the_cli_import_no_reproduction_stack(tmp_path):
    """What a light install (numpy, pandas, networkx, matplotlib) runs: no torch, gymnasium,
    pybullet or stable-baselines3 is imported by the core or the CLI, even with --png and --bootstrap."""
    csv = write(tmp_path, LIKERT)
    code = ("import sys; from peg_utils import peglearn, analysis; from peg_utils.cli import main; "
            f"assert main([{str(csv)!r}, '--rank', '--bootstrap', '50', '--png', {str(tmp_path / 'g.png')!r}]) == 0; "
            "heavy = {'torch', 'gymnasium', 'pybullet', 'stable_baselines3', 'rtamt', 'sklearn', 'scipy'}; "
            "print(sorted(heavy & set(sys.modules)))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"


def test_out_dash_writes_the_json_to_stdout_and_the_report_to_stderr(tmp_path, capsys):
    csv = write(tmp_path, LIKERT)
    code, out, err = run_cli([csv, "--rank", "--out", "-"], capsys)
    assert code == 0 and not (tmp_path / "-").exists()
    doc = json.loads(out)  # standard output is the JSON alone
    assert doc["schema"] == "peglearn-graph/1" and "weights (eq. 2)" in err


def test_the_json_records_how_it_was_made(tmp_path, capsys):
    import hashlib

    csv = write(tmp_path, "demo,a,b\nd1,100,0.1\nd2,50,0.2\nd3,80,0.1\n")
    out = tmp_path / "g.json"
    assert run_cli([csv, "--eps", "0.5", "--out", out], capsys)[0] == 0
    made = json.loads(out.read_text())["provenance"]
    assert made["input_sha256"] == hashlib.sha256(csv.read_bytes()).hexdigest()
    assert made["id_column"] == "demo" and made["options"]["eps"] == 0.5 and made["package"].startswith("peg_utils ")
    assert any("in magnitude" in w for w in made["warnings"])  # the raw mixed units were warned about


def test_help_gives_the_unit_of_eps_defaults_and_examples(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "units of the" in text and "(default 0)" in text and "examples:" in text and "README" in text


def test_the_saturation_warning_never_recommends_the_scale_in_use(tmp_path, capsys):
    csv = write(tmp_path, "a,b\n" + "".join(f"{10 + v},{v}\n" for v in (-0.1, 0.0, 0.1, 0.05)))  # a far from 0
    _, _, err = run_cli([csv, "--normalize", "tanh", "--scale", "std"], capsys)
    assert "tanh saturates 100% of column a" in err and "--scale std" not in err
    _, _, err = run_cli([csv, "--normalize", "tanh", "--scale", "0.01"], capsys)
    assert "(or --scale std)" in err


MESSY = ('"Demo ID";"Safety (no collisions)";"Speed, m/s";comment\n'
         "d1;3;1;good run\nd2;2;;missed a rating\nd3;1;2;\nd4;3;0;late\n")


def test_a_messy_csv_gets_errors_that_name_the_fix_and_options_that_read_it(tmp_path, capsys):
    csv = write(tmp_path, MESSY)
    code, _, err = run_cli([csv], capsys)  # ';'-separated, "Demo ID" as ids: read; the comments are not scores
    assert code == 2 and "'good run' is not a number; if 'comment' is not a score, pass --ignore 'comment'" in err
    code, _, err = run_cli([csv, "--ignore", "comment"], capsys)
    assert code == 2 and "column 'Speed, m/s' is empty (a missing value)" in err and "--missing drop" in err
    out = tmp_path / "g.json"
    code, text, err = run_cli([csv, "--ignore", "comment", "--missing", "drop", "--rank", "--out", out], capsys)
    assert code == 0 and "left out 1 row(s) with a missing value (--missing drop): d2" in err
    doc = json.loads(out.read_text())
    assert doc["specs"] == ["Safety (no collisions)", "Speed, m/s"] and doc["m"] == 3
    assert doc["provenance"]["id_column"] == "Demo ID" and doc["provenance"]["dropped_rows"] == ["d2"]
    assert {d["id"] for d in doc["demo_scores"]} == {"d1", "d3", "d4"}


def test_ids_by_name_by_text_and_a_named_separator(tmp_path, capsys):
    csv = write(tmp_path, "score_a,run label,score_b\n1,first,2\n3,second,1\n")
    code, _, err = run_cli([csv, "--id-column", "run label", "--rank"], capsys)
    assert code == 0
    code, _, err = run_cli([csv, "--id-column", "nope"], capsys)
    assert code == 2 and "--id-column 'nope' is not a column" in err
    text_ids = write(tmp_path, "who,a,b\nann,1,2\nbob,2,1\n", "t.csv")
    code, _, err = run_cli([text_ids], capsys)
    assert code == 0 and "column 'who' holds text, so it was read as the demonstration ids" in err
    tabbed = write(tmp_path, "a|b\n1|2\n2|1\n", "p.csv")
    assert run_cli([tabbed, "--sep", "|"], capsys)[0] == 0
    code, _, err = run_cli([write(tmp_path, "a b\n1 2\n2 1 3\n", "s.csv")], capsys)
    assert code == 2 and "--sep" in err


def test_competition_ranking_shares_ranks_and_skips():
    from peg_utils.cli import rank

    assert [(k, i) for k, i, _ in rank(["a", "b", "c", "d"], [0.5, 0.9, 0.5, 0.1])] == \
        [(1, "b"), (2, "a"), (2, "c"), (4, "d")]


# ---- the bootstrap beyond the final edges: pairs, clusters, rank intervals --------------------------

def _near_tie_csv(tmp_path):
    """a and b tie on average (their order flips from resample to resample); both beat c clearly; d is
    better than c by eps = 0.3 on average (an edge at the eps border)."""
    import numpy as np

    rng = np.random.default_rng(4)
    a = 5 + rng.normal(0, 1.5, 30)
    b = rng.permutation(a)  # the same ratings in another order: equal means
    d = 2 + rng.permutation(np.repeat([0.2, 0.6], 15))  # over c: Alg. 1 keeps the 0.6s, G'[d, c] = 0.3 = eps
    rows = "".join(f"r{k},{x:.3f},{y:.3f},2,{z:.3f}\n" for k, (x, y, z) in enumerate(zip(a, b, d)))
    return write(tmp_path, "id,a,b,c,d\n" + rows)


def test_the_bootstrap_reports_every_pair_both_directions_and_the_net_difference(tmp_path, capsys):
    out = tmp_path / "g.json"
    code, text, _ = run_cli([_near_tie_csv(tmp_path), "--eps", "0.3", "--bootstrap", "300", "--out", out], capsys)
    assert code == 0
    doc = json.loads(out.read_text())
    pairs = {(p["from"], p["to"]): p for p in doc["bootstrap"]["pairs"]}
    assert len(pairs) == 6 and all(abs(p["frequency"] + p["reverse_frequency"] + p["neither"] - 1) < 1e-9
                                   for p in pairs.values())
    tie = next(p for (u, v), p in pairs.items() if {u, v} == {"a", "b"})
    assert tie["frequency"] > 0.1 and tie["reverse_frequency"] > 0.1  # the order flips between resamples
    assert tie["net_interval"][0] < 0 < tie["net_interval"][1] and tie["reading"].startswith("near-tie")
    assert pairs[("a", "c")]["frequency"] == 1.0 and pairs[("a", "c")]["reading"] == "clear"
    border = pairs[("d", "c")]  # net difference about eps: in some resamples an edge, in others none
    assert 0 < border["frequency"] < 1 and border["reverse_frequency"] == 0
    assert border["net_interval"][0] < 0.3 <= border["net_interval"][1] and "eps border" in border["reading"]
    section = text.split("both directions seen")[1]
    assert f"a = {tie['from']}, b = {tie['to']}:" in section and "near-tie" in section


def test_weak_edges_are_flagged_and_absent_frequent_edges_are_also_shown(tmp_path, capsys):
    out = tmp_path / "g.json"
    code, text, _ = run_cli([_near_tie_csv(tmp_path), "--eps", "0.3", "--bootstrap", "300", "--min-frequency", "0.9",
                             "--out", out], capsys)
    doc = json.loads(out.read_text())
    in_graph = {(e["from"], e["to"]): e for e in doc["edges"]}
    weak = [e for e in in_graph.values() if e["frequency"] < 0.9]
    assert weak and all(e["weak"] for e in weak) and not any(e["weak"] for e in in_graph.values() if e not in weak)
    for e in weak:
        assert f"{e['from']} -> {e['to']}  " in text and "weak (< 0.9)" in text
    absent = [p for p in doc["bootstrap"]["pairs"] if not p["in_graph"] and p["frequency"] >= 0.2]
    assert absent, "the data were made to have an absent edge found often"
    section = text.split("also seen")[1].split("both directions")[0]
    assert all(f"a = {p['from']} -> b = {p['to']}" in section for p in absent)


CLUSTERED = "id,rater,a,b\n" + "".join(
    f"{r}{k},{r},{3 if r != 'D' else 1},{2 if r != 'D' else 2}\n" for r in "ABCD" for k in range(10))


def test_cluster_resampling_keeps_raters_whole(tmp_path, capsys):
    """Raters A-C rate a over b, rater D the other way: resampling rows hardly ever loses a -> b, resampling
    raters loses it whenever D is drawn as often as the others (about a quarter of the resamples)."""
    csv, out = write(tmp_path, CLUSTERED), tmp_path / "g.json"
    freq = {}
    for by_rater in (False, True):
        out.unlink(missing_ok=True)
        how = ["--cluster", "rater"] if by_rater else ["--ignore", "rater"]
        code, text, err = run_cli([csv, "--bootstrap", "400", "--out", out, *how], capsys)
        assert code == 0, err
        doc = json.loads(out.read_text())
        assert doc["specs"] == ["a", "b"]  # the cluster column is not a score
        freq[by_rater] = doc["edges"][0]["frequency"]
    assert freq[False] > 0.99 and 0.6 < freq[True] < 0.9
    assert doc["bootstrap"]["cluster"] == "rater" and "whole clusters of 'rater'" in text


@pytest.mark.parametrize("args, match", [
    (["--cluster", "rater"], "--cluster needs --bootstrap"),
    (["--bootstrap", "10", "--cluster", "nope"], "--cluster 'nope' is not a column"),
])
def test_bad_cluster_options_exit_2(tmp_path, capsys, args, match):
    code, _, err = run_cli([write(tmp_path, CLUSTERED), *args], capsys)
    assert code == 2 and match in err


def test_one_cluster_and_an_empty_label_are_named(tmp_path, capsys):
    one = write(tmp_path, "rater,a,b\nA,1,2\nA,2,1\n", "one.csv")
    code, _, err = run_cli([one, "--bootstrap", "10", "--cluster", "rater"], capsys)
    assert code == 2 and "has one value ('A')" in err
    empty = write(tmp_path, "rater,a,b\nA,1,2\n,2,1\n", "empty.csv")
    code, _, err = run_cli([empty, "--bootstrap", "10", "--cluster", "rater"], capsys)
    assert code == 2 and "row 3, column 'rater' (--cluster) is empty" in err


def test_rank_intervals_are_the_ranks_under_each_resamples_graph(tmp_path, capsys):
    """Checked against a plain loop: the same resamples (bootstrap_edges' documented draws), learn_graph
    on each, the same scores ranked under its weights."""
    import numpy as np

    from peg_utils.cli import rank
    from peg_utils.peglearn import learn_graph

    csv, out = _near_tie_csv(tmp_path), tmp_path / "g.json"
    code, text, _ = run_cli([csv, "--eps", "0.3", "--bootstrap", "200", "--seed", "5", "--rank", "--out", out],
                            capsys)
    assert code == 0 and "95% rank interval" in text and "graph relearned on each resample" in text
    doc = json.loads(out.read_text())
    Z = np.array([[float(c) for c in line.split(",")[1:]] for line in csv.read_text().splitlines()[1:]])
    ids = [f"r{k}" for k in range(len(Z))]
    rng = np.random.default_rng(5)
    ranks, nets = [], []
    for _ in range(200):
        g = learn_graph(Z[rng.integers(0, len(Z), size=len(Z))], 0.3, doc["specs"])
        ranks.append({i: k for k, i, _ in rank(ids, Z @ g.weights / g.weights.sum())})
        nets.append(g.mean_graph - g.mean_graph.T)
    for d in doc["demo_scores"]:
        lo, hi = np.quantile([r[d["id"]] for r in ranks], [0.025, 0.975], method="inverted_cdf")
        assert d["rank_interval"] == [lo, hi] == doc["bootstrap"]["rank_intervals"][d["id"]]
    assert any(lo < hi for lo, hi in doc["bootstrap"]["rank_intervals"].values())
    index = {s: k for k, s in enumerate(doc["specs"])}
    for p in doc["bootstrap"]["pairs"]:
        net = np.array(nets)[:, index[p["from"]], index[p["to"]]]
        assert p["net_mean"] == pytest.approx(net.mean(), abs=1e-9)


def test_vectorised_weights_and_ranks_match_the_plain_ones():
    import numpy as np

    from peg_utils.cli.uncertainty import competition_ranks, resample_weights
    from peg_utils.peglearn import dag_weights

    rng = np.random.default_rng(0)
    order = [rng.permutation(6) for _ in range(20)]  # random DAGs: a random upper triangle, specs shuffled
    graphs = [np.triu(rng.random((6, 6)) < 0.4, 1)[np.ix_(np.argsort(p), np.argsort(p))] for p in order]
    assert resample_weights(np.array(graphs)).tolist() == [dag_weights(a).tolist() for a in graphs]
    S = np.array([[0.5, 1.0], [0.9, 1.0], [0.5, 0.2], [0.1, 1.0]])
    assert competition_ranks(S).T.tolist() == [[2, 1, 2, 4], [1, 1, 4, 1]]

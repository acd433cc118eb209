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

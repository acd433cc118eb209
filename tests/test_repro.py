"""The notebooks' harness: budget validation, results location, metrics.json, summary."""

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from peg_utils import repro  # noqa: E402


@pytest.fixture
def results(tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_RESULTS_DIR", str(tmp_path))
    return tmp_path


def test_budget_default_and_validation(monkeypatch):
    monkeypatch.delenv("PEG_BUDGET", raising=False)
    assert repro.budget() == "full"
    monkeypatch.setenv("PEG_BUDGET", " FAST ")
    assert repro.budget() == "fast"
    monkeypatch.setenv("PEG_BUDGET", "quick")
    with pytest.raises(ValueError, match="PEG_BUDGET must be one of"):
        repro.budget()


def test_fast_results_never_land_in_committed_folder(monkeypatch):
    monkeypatch.delenv("PEG_RESULTS_DIR", raising=False)
    monkeypatch.setenv("PEG_BUDGET", "fast")
    assert repro.results_dir() == repro.ROOT / "results" / "_fast"
    monkeypatch.setenv("PEG_BUDGET", "full")
    assert repro.results_dir() == repro.ROOT / "results"


def test_seed_everything_is_deterministic():
    a = repro.seed_everything(3).normal(size=3), np.random.rand()
    b = repro.seed_everything(3).normal(size=3), np.random.rand()
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]


def test_save_figure(results):
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    path = repro.save_figure(fig, "00_line")
    assert path == results / "figures" / "00_line.png" and path.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="plain stem"):
        repro.save_figure(fig, "x.png")
    plt.close(fig)


def test_write_metrics_and_summary(results, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "fast")
    rows = [{"key": "a", "label": "A", "paper": 0.80, "reproduced": np.float64(0.79), "unit": "fraction"},
            {"key": "b", "label": "B", "paper": None, "reproduced": [1, 2], "unit": "list"},
            {"key": "c", "label": "C", "paper": 10, "reproduced": 20, "unit": "count"}]
    path = repro.write_metrics("01_x", rows, runtime_s=12.34)
    doc = json.loads(path.read_text())
    assert doc["notebook"] == "01_x" and doc["budget"] == "fast" and doc["runtime_s"] == 12.3
    assert doc["rows"][0]["reproduced"] == 0.79
    assert not list(path.parent.glob(".*tmp"))  # the temp file was renamed away
    md, csv = repro.build_summary()
    text = md.read_text()
    assert "| 01_x | A (`a`) | 0.8 | 0.79 | -0.01 | matches |" in text
    assert "| 01_x | C (`c`) | 10 | 20 | 10 | differs |" in text
    assert csv.read_text().splitlines()[0] == "notebook,key,label,paper,reproduced,difference,verdict"


def test_write_metrics_rejects_bad_rows(results):
    with pytest.raises(ValueError, match="lacks"):
        repro.write_metrics("01_x", [{"key": "a", "label": "A"}])
    row = {"key": "a", "label": "A", "paper": None, "reproduced": 1, "unit": ""}
    with pytest.raises(ValueError, match="duplicate"):
        repro.write_metrics("01_x", [row, row])


def test_verdict_tolerances():
    assert repro.verdict(0.80, 0.81) == "matches"
    assert repro.verdict(0.80, 0.75) == "close"
    assert repro.verdict(0.80, 0.50) == "differs"
    assert repro.verdict(None, 0.5) == ""


def test_verdict_bounds():
    assert repro.verdict(30.0, 4.2, "upper") == "matches"
    assert repro.verdict(30.0, 31.0, "upper") == "differs"
    assert repro.verdict(0.5, 0.7, "lower") == "matches"


def test_summary_marks_bounds(results):
    repro.write_metrics("02_y", [{"key": "t", "label": "time", "paper": 30.0, "reproduced": 4.0,
                                  "unit": "s", "bound": "upper"}])
    md, _ = repro.build_summary()
    assert "| 02_y | time (`t`) | < 30 | 4 | -26 | matches |" in md.read_text()
    with pytest.raises(ValueError, match="bound"):
        repro.write_metrics("02_y", [{"key": "t", "label": "", "paper": 1, "reproduced": 1, "unit": "",
                                      "bound": "below"}])


def test_update_readme_replaces_only_the_marked_block(results, tmp_path):
    repro.write_metrics("03_z", [{"key": "k", "label": "K", "paper": 1.0, "reproduced": 1.0, "unit": ""}])
    repro.build_summary()
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{repro.README_START}\nold table\n{repro.README_END}\nafter\n")
    repro.update_readme(readme)
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith(f"{repro.README_END}\nafter\n")
    assert "old table" not in text and "| 03_z | K (`k`) | 1 | 1 | 0 | matches |" in text
    repro.update_readme(readme)
    assert readme.read_text() == text  # idempotent
    readme.write_text("no markers\n")
    with pytest.raises(ValueError, match="summary:start"):
        repro.update_readme(readme)


def test_committed_summary_matches_committed_metrics(tmp_path):
    """results/summary.md (and the README table) must be what the committed metrics.json files give."""
    import shutil

    committed = repro.ROOT / "results"
    assert (committed / "summary.md").exists(), "results/summary.md is committed; `make reproduce` writes it"
    for path in committed.glob("*/metrics.json"):
        (tmp_path / path.parent.name).mkdir()
        shutil.copy(path, tmp_path / path.parent.name / "metrics.json")
    md, _ = repro.build_summary(tmp_path)

    def body(text):
        return [line for line in text.splitlines() if not line.startswith("Built from")]
    assert body(md.read_text()) == body((committed / "summary.md").read_text())
    readme = (repro.ROOT / "README.md").read_text()
    assert "\n".join(body(md.read_text())[2:]) in readme


# ---- run: a failed or interrupted run leaves the committed notebook untouched -----------------

def make_notebook(path, sources):
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(s) for s in sources]
    nb.cells[0].metadata["tags"] = ["parameters"]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)
    return path


def test_a_failing_notebook_leaves_the_committed_one_untouched(results, tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "full")
    nb = make_notebook(tmp_path / "09_fails.ipynb", ["x = 1", "raise RuntimeError('boom')"])
    before = nb.read_bytes()
    with pytest.raises(SystemExit, match="FAILED.*boom"):
        repro.run_notebooks([str(nb)])
    assert nb.read_bytes() == before
    assert (results / "_failed" / "09_fails.ipynb").exists()  # the executed copy, for debugging


def test_a_successful_full_run_replaces_the_notebook_in_place(results, tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "full")
    nb = make_notebook(tmp_path / "09_ok.ipynb", ["x = 1", "print(x + 1)"])
    repro.run_notebooks([str(nb)])
    cells = json.loads(nb.read_text())["cells"]
    assert "".join(cells[1]["outputs"][0]["text"]) == "2\n"
    assert not list(tmp_path.glob(".*tmp"))


def test_a_notebook_can_send_its_results_elsewhere(results, tmp_path, monkeypatch, capsys):
    """A run that declares a results variant (e.g. data it lacked) never replaces the committed copy."""
    monkeypatch.setenv("PEG_BUDGET", "full")
    nb = make_notebook(tmp_path / "09_elsewhere.ipynb", [
        "x = 1",
        "from peg_utils import repro\nrepro.use_results_variant('_synthetic', 'this machine lacked the files')\n"
        "repro.write_metrics('09_elsewhere', [{'key': 'k', 'label': 'K', 'paper': 1, 'reproduced': 1, 'unit': ''}])"])
    before = nb.read_bytes()
    repro.run_notebooks([str(nb)])
    assert nb.read_bytes() == before
    assert (results / "_synthetic" / "notebooks" / "09_elsewhere.ipynb").exists()
    assert (results / "_synthetic" / "09_elsewhere" / "metrics.json").exists()
    assert not (results / "09_elsewhere").exists()
    out = capsys.readouterr().out
    assert "this machine lacked the files" in out and str(results / "_synthetic") in out


def test_summary_names_a_corrupt_metrics_file_and_exits_2(results, capsys):
    (results / "01_x").mkdir()
    (results / "01_x" / "metrics.json").write_text('{"notebook": "01_x", "rows": [')
    with pytest.raises(SystemExit) as exc:
        repro.main(["summary"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "01_x/metrics.json" in err and "not valid JSON" in err
    (results / "01_x" / "metrics.json").write_text('{"notebook": "01_x", "rows": [{"key": "a"}]}')
    with pytest.raises(SystemExit):
        repro.main(["summary"])
    assert "lacks" in capsys.readouterr().err

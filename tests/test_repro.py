"""The notebooks' harness: budget validation, results location, metrics.json, summary."""

import json
import re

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
    md, csv, claims = repro.build_summary()
    text = md.read_text()
    assert "| 01_x | A (`a`) | 0.8 | 0.79 | -0.01 | no interval |" in text
    assert "| 01_x | C (`c`) | 10 | 20 | 10 | differs (count) |" in text
    header = "notebook,key,kind,label,paper,reproduced,ci95_lo,ci95_hi,difference,verdict,rule"
    assert csv.read_text().splitlines()[0] == header
    assert claims.name == "claims.md" and "not run" in claims.read_text()  # no paper metrics here


def test_write_metrics_rejects_bad_rows(results):
    with pytest.raises(ValueError, match="lacks"):
        repro.write_metrics("01_x", [{"key": "a", "label": "A"}])
    row = {"key": "a", "label": "A", "paper": None, "reproduced": 1, "unit": ""}
    with pytest.raises(ValueError, match="duplicate"):
        repro.write_metrics("01_x", [row, row])


def test_verdict_follows_the_interval_rule():
    """The paper's value inside an informative interval is consistent, inside a wide one inconclusive,
    outside differs; counts must be equal; a value without an interval gets no verdict."""
    v = repro.verdict
    assert v(0.80, 0.81, ci95=[0.65, 0.98], unit="fraction") == "consistent"
    assert v(0.81, 0.64, ci95=[0.35, 0.92], unit="fraction") == "inconclusive"  # half-width 0.29 > 0.2
    assert v(0.80, 0.91, ci95=[0.83, 1.0], unit="fraction") == "differs"
    assert v(58, 57, ci95=[49.0, 56.0]) == "differs" and v(15, 15, ci95=[12.0, 15.0]) == "equal"
    assert v(15, 14, ci95=[11.0, 15.0]) == "differs"  # a count is reproduced only when equal
    assert v(10.0, 11.0, ci95=[8.0, 12.0]) == "consistent" and v(10.0, 11.0, ci95=[5.0, 16.0]) == "inconclusive"
    assert v(0.72, 0.80) == "no interval"  # no float-rounding tolerance decides anything
    assert v(0.8, 0.9, ci95=[0.8, 1.0], unit="fraction") == "consistent"  # an interval's ends are inside it
    assert v(1.0, 0.9, ci95=[0.8, 1.0], unit="fraction") == "consistent"
    assert v(0.5, 0.5, ci95=[0.3, 0.7], unit="fraction") == "consistent"  # half-width exactly 0.2 is informative
    assert v(None, 0.5) == "" and v(0.5, 0.5, kind="setup") == "" and v(146, 146, kind="simulated") == ""


def test_verdict_bounds_use_the_far_end_of_the_interval():
    assert repro.verdict(30.0, 4.2, "upper") == "bound met"
    assert repro.verdict(30.0, 31.0, "upper") == "bound missed"
    assert repro.verdict(30.0, 30.0, "upper") == "bound met" and repro.verdict(0.5, 0.5, "lower") == "bound met"
    assert repro.verdict(30.0, 25.0, "upper", ci95=[20.0, 33.0]) == "inconclusive"  # straddles the bound
    assert repro.verdict(30.0, 35.0, "upper", ci95=[31.0, 39.0]) == "bound missed"
    assert repro.verdict(0.25, 0.5, "upper", ci95=[0.0625, 4.0]) == "inconclusive"
    assert repro.verdict(0.5, 0.7, "lower") == "bound met"
    assert repro.verdict(0.5, 0.7, "lower", ci95=[0.55, 0.9]) == "bound met"
    assert repro.verdict(0.5, 0.3, "lower", ci95=[0.1, 0.45]) == "bound missed"


def test_parity_rows_are_judged_by_their_margin_alone():
    """A row with a margin: parity when its interval lies inside +-margin, not when wholly outside, else
    inconclusive; the paper's point does not enter (it may be absent)."""
    v = repro.verdict
    assert v(-0.01, -0.028, ci95=[-0.112, 0.057], unit="fraction", margin=0.10) == "inconclusive"
    assert v(-0.01, 0.0, ci95=[-0.08, 0.09], unit="fraction", margin=0.10) == "consistent"
    assert v(None, 0.0, ci95=[-0.08, 0.09], unit="fraction", margin=0.10) == "consistent"
    assert v(-0.01, 0.3, ci95=[0.10, 0.5], unit="fraction", margin=0.10) == "differs"
    assert v(-0.01, -0.3, ci95=[-0.5, -0.2], unit="fraction", margin=0.10) == "differs"
    assert v(-0.01, 0.0, ci95=[-0.1, 0.05], unit="fraction", margin=0.10) == "inconclusive"  # touches the margin
    assert v(-0.01, None, margin=0.10) == "missing" and v(-0.01, 0.0, margin=0.10) == "no interval"


def test_informative_is_judged_on_the_unclipped_half_width():
    """[0.6, 1.0] clipped from a half-width of 0.2017 is not informative, though its clipped half-width is 0.2."""
    assert repro.verdict(0.81, 0.8, ci95=[0.6, 1.0], unit="fraction") == "consistent"
    assert repro.verdict(0.81, 0.8, ci95=[0.6, 1.0], unit="fraction", half_width=0.2017) == "inconclusive"


def test_every_row_names_its_rule():
    from peg_utils.repro.summary import RULES, row_rule

    assert row_rule({"paper": 0.8, "reproduced": 0.7}) == "interval"
    assert row_rule({"paper": 15, "reproduced": 14}) == "count"
    assert row_rule({"paper": 2.0, "reproduced": 0.1, "bound": "upper"}) == "bound"
    assert row_rule({"paper": -0.01, "reproduced": 0.0, "margin": 0.1}) == "parity"
    assert row_rule({"paper": 1, "reproduced": 1, "kind": "setup"}) == ""
    assert set(RULES) == {"interval", "parity", "count", "bound"}
    assert all(rule.text and rule.entered for rule in RULES.values())


def test_summary_refuses_a_point_outside_its_own_interval(results):
    repro.write_metrics("05_z", [{"key": "k", "label": "count", "paper": 58, "reproduced": 57, "unit": "edges",
                                  "ci95": [49, 56]}])
    with pytest.raises(repro.MetricsError, match="outside its own interval"):
        repro.build_summary()


def test_summary_marks_bounds(results):
    repro.write_metrics("02_y", [{"key": "t", "label": "time", "paper": 30.0, "reproduced": 4.0,
                                  "unit": "s", "bound": "upper"}])
    md, *_ = repro.build_summary()
    assert "| 02_y | time (`t`) | < 30 | 4 | -26 | bound met (bound) |" in md.read_text()
    with pytest.raises(ValueError, match="bound"):
        repro.write_metrics("02_y", [{"key": "t", "label": "", "paper": 1, "reproduced": 1, "unit": "",
                                      "bound": "below"}])


def test_the_readme_block_is_replaced_with_the_summary_and_only_it(results, tmp_path):
    repro.write_metrics("03_z", [{"key": "k", "label": "K", "paper": 1.0, "reproduced": 1.0, "unit": ""}])
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{repro.README_START}\nold table\n{repro.README_END}\nafter\n")
    written = repro.build_summary(readme=readme)
    assert written[-1] == readme
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith(f"{repro.README_END}\nafter\n")
    assert "old table" not in text and "| 03_z | " in text and "# The paper's claims" not in text
    assert "| Sec. 4.1, grid world |" in text  # the claims table, first
    repro.build_summary(readme=readme)
    assert readme.read_text() == text  # idempotent
    readme.write_text("no markers\n")
    with pytest.raises(ValueError, match="summary:start"):
        repro.build_summary(readme=readme)


def test_committed_summary_matches_committed_metrics(tmp_path):
    """results/summary.md (and the README table) must be what the committed metrics.json files give."""
    import shutil

    committed = repro.ROOT / "results"
    assert (committed / "summary.md").exists(), "results/summary.md is committed; `make reproduce` writes it"
    for path in committed.glob("*/metrics.json"):
        (tmp_path / path.parent.name).mkdir()
        shutil.copy(path, tmp_path / path.parent.name / "metrics.json")
    shutil.copy(committed / "environment.json", tmp_path / "environment.json")
    md, _, claims = repro.build_summary(tmp_path)
    assert md.read_text() == (committed / "summary.md").read_text()
    assert claims.read_text() == (committed / "claims.md").read_text()
    readme = (repro.ROOT / "README.md").read_text()
    assert claims.read_text().split("\n", 2)[2].strip() in readme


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
    assert (results / "_failed" / "09_fails" / "09_fails.ipynb").exists()  # the executed copy, for debugging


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


# ---- provenance: clean commits, the machine, figures -------------------------------------------

def test_a_full_run_into_the_committed_results_refuses_uncommitted_code(monkeypatch):
    from peg_utils.repro import provenance

    monkeypatch.delenv("PEG_RESULTS_DIR", raising=False)
    monkeypatch.delenv("PEG_ALLOW_DIRTY", raising=False)
    monkeypatch.setenv("PEG_BUDGET", "full")
    monkeypatch.setattr(repro, "git_commit", lambda: "abc1234+dirty")
    with pytest.raises(RuntimeError, match="commit it before a full run"):
        repro.stamp_commit()
    with pytest.raises(SystemExit, match="not running"):
        repro.run_notebooks(["notebooks/05_jigsaws.ipynb"])
    monkeypatch.setenv("PEG_ALLOW_DIRTY", "1")
    assert repro.stamp_commit() == "abc1234+dirty"  # told to: the stamp still says so
    monkeypatch.delenv("PEG_ALLOW_DIRTY")
    monkeypatch.setenv("PEG_BUDGET", "fast")
    assert repro.stamp_commit() == "abc1234+dirty"  # fast results are never committed
    assert re.fullmatch(r"[0-9a-f]{7,40}(\+dirty)?", provenance.git_commit())  # the real one names a commit


def test_environment_names_the_machine_and_the_direct_dependencies(tmp_path):
    from peg_utils.repro import provenance

    path = provenance.write_environment(tmp_path / "environment.json")
    env = json.loads(path.read_text())
    assert env["cores"] >= 1 and env["cpu"] and env["os"] and env["python"].startswith("3.")
    assert env["memory_gib"] > 0 and env["packages"]["numpy"] == np.__version__
    assert set(env["packages"]) == set(provenance.direct_dependencies()) >= {"torch", "stable-baselines3"}


def test_every_figure_is_a_pdf_and_a_200_dpi_png(results, monkeypatch):
    """At the full budget; the fast budget (CI's smoke test) writes the PNG only."""
    from PIL import Image

    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1])
    png = repro.save_figure(fig, "01_line")
    assert png.with_suffix(".pdf").read_bytes().startswith(b"%PDF")
    assert Image.open(png).info["dpi"][0] == pytest.approx(200, abs=1)
    with pytest.raises(ValueError, match="200 dpi"):
        repro.save_figure(fig, "01_low", dpi=90)
    monkeypatch.setenv("PEG_BUDGET", "fast")
    png = repro.save_figure(fig, "01_fast")
    assert Image.open(png).info["dpi"][0] == pytest.approx(200, abs=1) and not png.with_suffix(".pdf").exists()
    plt.close(fig)


def test_committed_figures_are_paper_ready():
    """Every committed figure has a PDF beside a PNG of at least 200 dpi."""
    from PIL import Image

    figures = sorted((repro.ROOT / "results" / "figures").glob("*.png"))
    assert figures
    for png in figures:
        assert png.with_suffix(".pdf").exists(), f"{png.name} has no PDF"
        assert Image.open(png).info.get("dpi", (0,))[0] >= 199, f"{png.name} is below 200 dpi"


# ---- claims: one verdict per claim of the paper, from its rows ---------------------------------

def test_claim_verdicts_combine_the_row_verdicts():
    from peg_utils.repro.claims import Claim, claim_verdict

    rows = {k: {"verdict": v} for k, v in (("ok", "consistent"), ("eq", "equal"), ("bad", "differs"),
                                           ("wide", "inconclusive"), ("met", "bound met"))}
    assert claim_verdict(Claim("s", "c", ("ok", "eq", "met")), rows) == "reproduced"
    assert claim_verdict(Claim("s", "c", ("bad",)), rows) == "not reproduced"
    assert claim_verdict(Claim("s", "c", ("ok", "bad")), rows) == "partly"
    assert claim_verdict(Claim("s", "c", ("ok", "wide")), rows) == "partly"
    assert claim_verdict(Claim("s", "c", ("wide",)), rows) == "inconclusive"
    assert claim_verdict(Claim("s", "c", ("bad", "wide")), rows) == "not reproduced (rest inconclusive)"
    assert claim_verdict(Claim("s", "c", ("ok", "gone")), rows).startswith("not run (gone")
    assert claim_verdict(Claim("s", "c", ("ok",), untestable="no data"), rows) == "not testable here"


def test_every_claim_is_backed_by_committed_metrics():
    from peg_utils.repro.claims import CLAIMS

    keys = {r["key"] for r in repro.summary_rows(repro.ROOT / "results")}
    missing = sorted(k for c in CLAIMS for k in c.keys if k not in keys)
    assert missing == [], "claims cite metrics no notebook writes"


def test_a_progress_bar_leaves_one_final_line_under_the_harness(monkeypatch, capsys):
    from peg_utils.progress import progress

    monkeypatch.setenv("PEG_PROGRESS", "final")
    assert list(progress(range(3), desc="bootstrap")) == [0, 1, 2]
    bar = progress(total=10, desc="training", unit="steps")
    bar.update(4)
    bar.close()
    bar.close()
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("bootstrap: 3/3 it in ") and lines[1].startswith("training: 4/10 steps")


# ---- nothing lost: a failed, interrupted or variant run leaves the committed results whole ----------

def notebook_dir(tmp_path):
    folder = tmp_path.parent / f"{tmp_path.name}-notebooks"  # beside the results folder, not in it
    folder.mkdir(exist_ok=True)
    return folder


def committed_results(results):
    """A committed-looking results folder: figures, a notebook's metrics and CSV, the machine record."""
    (results / "figures").mkdir(parents=True)
    (results / "figures" / "09_x.png").write_bytes(b"old png")
    (results / "09_x").mkdir()
    (results / "09_x" / "metrics.json").write_text('{"notebook": "09_x", "rows": []}\n')
    (results / "09_x" / "runs.csv").write_text("seed,success\n0,1.0\n")
    (results / "environment.json").write_text('{"cpu": "the committed machine"}\n')
    return {p: p.read_bytes() for p in results.rglob("*") if p.is_file()}


WRITES = ("from peg_utils import repro\nprint('results in', repro.results_dir())\n"
          "print('runs kept in', repro.runs_cache('09_x'))\n"
          "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
          "out = repro.results_dir() / '09_x'\nout.mkdir(parents=True, exist_ok=True)\n"
          "(out / 'runs.csv').write_text('seed,success\\n0,0.0\\n')\n"
          "repro.save_figure(plt.figure(), '09_x')\n"
          "repro.write_metrics('09_x', [{'key': 'k', 'label': 'K', 'paper': 1, 'reproduced': 2, 'unit': ''}])")


def test_a_run_that_fails_late_leaves_every_committed_file_byte_identical(results, tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "full")
    before = committed_results(results)
    nb = make_notebook(notebook_dir(tmp_path) / "09_x.ipynb", ["x = 1", WRITES, "raise RuntimeError('late failure')"])
    notebook = nb.read_bytes()
    with pytest.raises(SystemExit, match="late failure"):
        repro.run_notebooks([str(nb)])
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file() and "_failed" not in p.parts} == before
    assert nb.read_bytes() == notebook
    failed = results / "_failed" / "09_x"
    assert json.loads((failed / "09_x" / "metrics.json").read_text())["rows"][0]["reproduced"] == 2
    assert (failed / "figures" / "09_x.png").exists() and (failed / "09_x.ipynb").exists()
    assert not list(results.glob("_staging-*"))
    executed = json.loads((failed / "09_x.ipynb").read_text())
    assert f"runs kept in {results / '09_x' / 'runs'}" in json.dumps(executed)  # not in the staging folder


def test_a_successful_run_replaces_the_committed_results_together(results, tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "full")
    committed_results(results)
    bar = "from tqdm.auto import tqdm\nx = sum(tqdm(range(3)))"  # a progress bar leaves widget state behind
    nb = make_notebook(notebook_dir(tmp_path) / "09_x.ipynb", [bar, WRITES])
    repro.run_notebooks([str(nb)])
    assert json.loads((results / "09_x" / "metrics.json").read_text())["rows"][0]["reproduced"] == 2
    assert (results / "09_x" / "runs.csv").read_text() == "seed,success\n0,0.0\n"
    assert (results / "figures" / "09_x.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((results / "environment.json").read_text())["cores"] >= 1  # this machine now
    assert "outputs" in json.loads(nb.read_text())["cells"][1]
    shown = json.loads(nb.read_text())
    assert "_staging-" not in json.dumps(shown), "outputs must name where files end up, not the staging folder"
    assert shown["metadata"]["papermill"]["output_path"] == shown["metadata"]["papermill"]["input_path"] == str(nb)
    assert "widgets" not in shown["metadata"], "the progress bar's widget state is dropped"
    assert not list(results.glob("_staging-*")) and not list(nb.parent.glob(".*tmp"))


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_an_interrupted_run_leaves_every_committed_file_byte_identical(results, tmp_path, signame):
    """Ctrl-C (or a kill) in the middle of a cell: the harness stops the kernel, keeps the partial
    outputs in _failed/ and leaves every committed file as it was."""
    import os
    import signal
    import subprocess
    import sys
    import time

    before = committed_results(results)
    started = notebook_dir(tmp_path) / "started"
    nb = make_notebook(notebook_dir(tmp_path) / "09_x.ipynb", [
        "x = 1", WRITES, f"import pathlib, time\npathlib.Path({str(started)!r}).touch()\ntime.sleep(120)"])
    notebook = nb.read_bytes()
    env = {**os.environ, "PEG_BUDGET": "full", "PEG_RESULTS_DIR": str(results), "MPLBACKEND": "Agg",
           "PYTHONPATH": str(repro.ROOT)}
    # as from a terminal: a background job (`cmd &` in a script) inherits SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler, so the child gets SIGINT's default disposition back first
    proc = subprocess.Popen([sys.executable, "-m", "peg_utils.repro", "run", str(nb)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 90
    while not started.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert started.exists(), "the notebook never reached its long cell"
    proc.send_signal(getattr(signal, signame))
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "interrupted" in out, out[-2000:]
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file() and "_failed" not in p.parts} == before
    assert nb.read_bytes() == notebook
    assert (results / "_failed" / "09_x" / "09_x" / "metrics.json").exists()
    assert not list(results.glob("_staging-*"))


def test_a_variant_run_writes_its_machine_record_with_its_results(results, tmp_path, monkeypatch):
    monkeypatch.setenv("PEG_BUDGET", "full")
    before = committed_results(results)
    nb = make_notebook(notebook_dir(tmp_path) / "09_x.ipynb", [
        "x = 1", "from peg_utils import repro\nrepro.use_results_variant('_synthetic', 'no licensed files here')",
        WRITES])
    repro.run_notebooks([str(nb)])
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file() and "_synthetic" not in p.parts} == before
    variant = results / "_synthetic"
    assert json.loads((variant / "environment.json").read_text())["cores"] >= 1
    assert (variant / "09_x" / "metrics.json").exists() and (variant / "notebooks" / "09_x.ipynb").exists()


# ---- summary: every row checked before anything is written -----------------------------------

def test_metrics_refuse_non_finite_numbers_and_accept_an_explicit_missing_value(results):
    row = {"key": "a", "label": "A", "paper": 0.8, "unit": "fraction"}
    for bad in ({"reproduced": float("nan")}, {"reproduced": float("inf")}, {"reproduced": 0.5, "ci95": [0.1, np.nan]},
                {"reproduced": 0.5, "ci95": [0.6, 0.4]}, {"reproduced": [1.0, float("nan")]}):
        with pytest.raises(ValueError, match="'a': (reproduced|ci95)"):
            repro.write_metrics("01_x", [{**row, **bad}])
    assert not (results / "01_x").exists()
    repro.write_metrics("01_x", [{**row, "reproduced": None}])
    md, _, claims = repro.build_summary()
    assert "| 01_x | A (`a`) | 0.8 | missing (no value recorded) | - | missing |" in md.read_text()


@pytest.mark.parametrize("value", ["NaN", "Infinity", '"0.5"'])
def test_a_tampered_metrics_file_fails_the_summary_before_anything_is_written(results, value, capsys):
    from peg_utils.repro.claims import CLAIMS

    key = CLAIMS[0].keys[0]  # a claim's evidence row
    repro.write_metrics("01_x", [{"key": key, "label": "A", "paper": 0.8, "reproduced": 0.7, "unit": "fraction"}])
    readme = results / "README.md"
    readme.write_text(f"{repro.README_START}\n{repro.README_END}\n")
    repro.build_summary(readme=readme)
    before = {p: p.read_bytes() for p in results.rglob("*") if p.is_file()}
    path = results / "01_x" / "metrics.json"
    path.write_text(path.read_text().replace('"reproduced": 0.7', f'"reproduced": {value}'))
    before[path] = path.read_bytes()
    with pytest.raises(ValueError, match=key):
        repro.build_summary(readme=readme)
    with pytest.raises(SystemExit) as exc:
        repro.main(["summary"])
    assert exc.value.code == 2 and key in capsys.readouterr().err
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file()} == before


def test_a_claim_with_a_missing_value_says_so(results):
    from peg_utils.repro.claims import CLAIMS, claims_table

    key = CLAIMS[0].keys[0]
    repro.write_metrics("01_x", [{"key": key, "label": "A", "paper": 0.8, "reproduced": None, "unit": "fraction"}])
    table = claims_table(repro.summary_rows(results))
    assert table[0]["verdict"] == f"not run ({', '.join(CLAIMS[0].keys)} missing)"
    assert table[0]["evidence"] == f"`{key}` = missing (no value recorded)"  # said once, not again as its verdict


@pytest.mark.parametrize("tamper, message", [
    (lambda doc: doc["rows"].append(dict(doc["rows"][0])), "duplicate metrics keys"),
    (lambda doc: doc.update(runtime_s="slow"), "runtime_s"),
    (lambda doc: doc["rows"][0].update(ci95=[0.5]), "ci95"),
    (lambda doc: doc["rows"][0].update(kind="made up"), "kind"),
])
def test_tampered_metrics_are_named_and_nothing_is_written(results, tamper, message):
    repro.write_metrics("01_x", [{"key": "a", "label": "A", "paper": 0.8, "reproduced": 0.7, "unit": "fraction"}])
    repro.build_summary()
    path = results / "01_x" / "metrics.json"
    doc = json.loads(path.read_text())
    tamper(doc)
    path.write_text(json.dumps(doc))
    before = {p: p.read_bytes() for p in results.rglob("*") if p.is_file()}
    with pytest.raises(repro.MetricsError, match=message):
        repro.build_summary()
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("extra, allowed", [
    ({"n_seeds": 2, "ci95": [0.5, 0.9], "ci_over": "seeds"}, False),  # an interval over too few seeds
    ({"n_seeds": 5}, False),  # a value over seeds without its interval
    ({"n_seeds": 5, "ci95": [0.5, 0.9], "ci_over": "seeds"}, True),
    ({"n_seeds": 1, "ci95": [0.5, 0.9], "ci_over": "layouts"}, True),  # one seed, an interval over layouts
    ({"n_seeds": 1, "reproduced": None}, True),  # missing until there are enough seeds
])
def test_outside_the_fast_budget_a_value_over_seeds_needs_its_interval_over_enough_seeds(results, monkeypatch,
                                                                                        extra, allowed):
    row = {"key": "a", "label": "A", "paper": 0.8, "reproduced": 0.7, "unit": "fraction", **extra}
    monkeypatch.setenv("PEG_BUDGET", "fast")  # CI's smoke test has 1-2 seeds by design: never refused
    repro.write_metrics("01_x", [row])
    path = results / "01_x" / "metrics.json"
    for name in ("full", "paper"):
        monkeypatch.setenv("PEG_BUDGET", name)
        if allowed:
            repro.write_metrics("01_x", [row])
            continue
        with pytest.raises(ValueError, match=f"'a' \\({name} budget\\): a value over {extra['n_seeds']} seeds"):
            repro.write_metrics("01_x", [row])
        doc = json.loads(path.read_text())
        assert doc["budget"] == "fast"  # the refused write left the file as it was; read by its own budget:
        repro.read_metrics(path)
        path.write_text(json.dumps({**doc, "budget": name}))
        with pytest.raises(repro.MetricsError, match=f"{name} budget"):
            repro.read_metrics(path)
        path.write_text(json.dumps(doc))


def test_a_key_in_two_notebooks_is_refused(results):
    row = {"key": "same", "label": "A", "paper": 1, "reproduced": 1, "unit": ""}
    repro.write_metrics("01_x", [row])
    repro.write_metrics("02_y", [row])
    with pytest.raises(repro.MetricsError, match="'same' is also in"):
        repro.build_summary()


def test_metrics_say_what_else_the_machine_was_doing(results, tmp_path, monkeypatch):
    import os
    import subprocess
    import sys

    monkeypatch.setattr(repro, "RUNNING", tmp_path / "running")
    (tmp_path / "running").mkdir()
    (tmp_path / "running" / f"02_car2d.{os.getpid()}").touch()  # a live run
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / "running" / f"01_gridworld.{int(dead.stdout)}").touch()  # a run whose process has ended
    own = tmp_path / "running" / f"09_x.{os.getppid()}"
    own.touch()
    monkeypatch.setenv(repro.MARKER_VARIABLE, str(own))
    path = repro.write_metrics("09_x", [{"key": "k", "label": "K", "paper": None, "reproduced": 1, "unit": ""}])
    conditions = json.loads(path.read_text())["run_conditions"]
    assert conditions["other_notebooks_running"] == ["02_car2d"]  # not the ended one, not its own
    assert conditions["cores"] == os.cpu_count() and len(conditions["load_average_1_5_15_min"]) == 3

"""The commit stamp, tested on real temporary git repositories (no monkeypatching): it is dirty when
a file that can change a result differs from the commit, and outputs never make it dirty."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from peg_utils.repro import ROOT, provenance

GIT = ["git", "-c", "user.email=test@example.org", "-c", "user.name=test", "-c", "commit.gpgsign=false"]


def git(root: Path, *args):
    subprocess.run([*GIT, *args], cwd=root, check=True, capture_output=True)


def notebook(path: Path, code: str, markdown: str = "# title", output: str | None = None) -> Path:
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell(code)
    cell.metadata["tags"] = ["parameters"]
    if output is not None:
        cell.outputs = [nbformat.v4.new_output("stream", text=output)]
        cell.execution_count = 1
    nb.cells = [nbformat.v4.new_markdown_cell(markdown), cell]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


@pytest.fixture
def repo(tmp_path):
    root = tmp_path / "repo"
    for name, text in {"peg_utils/a.py": "A = 1\n", "data/x.csv": "a\n1\n", "environment.lock": "numpy==1\n",
                       "results/01_a/metrics.json": "{}\n", "README.md": "readme\n", "docs/design.md": "doc\n",
                       ".gitignore": "__pycache__/\nresults/_*/\n"}.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    notebook(root / "notebooks" / "01_a.ipynb", "x = 1", output="1\n")
    git(root, "init", "-q")
    git(root, "add", "-A")
    git(root, "commit", "-q", "-m", "start")
    assert not provenance.git_commit(root).endswith("+dirty")
    return root


def test_outputs_and_prose_never_make_the_stamp_dirty(repo):
    (repo / "results" / "01_a" / "metrics.json").write_text('{"rows": []}\n')
    (repo / "results" / "figures").mkdir()
    (repo / "results" / "figures" / "01_new.png").write_bytes(b"png")  # an untracked output
    (repo / "results" / "_fast").mkdir()
    (repo / "results" / "_fast" / "x.json").write_text("{}")
    (repo / "README.md").write_text("readme with a new claims table\n")
    (repo / "docs" / "design.md").write_text("doc, edited\n")
    notebook(repo / "notebooks" / "01_a.ipynb", "x = 1", markdown="# new prose", output="2\n")  # outputs re-run
    (repo / "peg_utils" / "__pycache__").mkdir()
    (repo / "peg_utils" / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"\0")  # ignored by git
    assert provenance.changed_inputs(repo) == []
    assert not provenance.git_commit(repo).endswith("+dirty")


@pytest.mark.parametrize("change, named", [
    (lambda r: (r / "peg_utils" / "a.py").write_text("A = 2\n"), "peg_utils/a.py"),
    (lambda r: (r / "peg_utils" / "new.py").write_text("B = 1\n"), "peg_utils/new.py"),  # untracked module
    (lambda r: (r / "data" / "meta_file_Knot_Tying.txt").write_text("real\n"), "data/meta_file_Knot_Tying.txt"),
    (lambda r: (r / "environment.lock").write_text("numpy==2\n"), "environment.lock"),
    (lambda r: notebook(r / "notebooks" / "01_a.ipynb", "x = 2", output="1\n"), "notebooks/01_a.ipynb (code cells)"),
    (lambda r: notebook(r / "notebooks" / "02_b.ipynb", "y = 1"), "notebooks/02_b.ipynb (code cells)"),
    (lambda r: (r / "peg_utils" / "a.py").unlink(), "peg_utils/a.py"),
])
def test_a_change_that_can_change_a_result_makes_the_stamp_dirty(repo, change, named):
    commit = provenance.git_commit(repo)
    change(repo)
    assert named in provenance.changed_inputs(repo)
    assert provenance.git_commit(repo) == commit + "+dirty"


def test_two_full_runs_in_a_row_then_a_code_change_is_refused(tmp_path):
    """`make reproduce NOTEBOOK=01` then `NOTEBOOK=02` on a clean clone: the first run rewrites its
    notebook, its results and the README, and the second still runs; an edit to the package then
    stops the third before it starts, naming the file."""
    root = tmp_path / "clone"
    shutil.copytree(ROOT / "peg_utils", root / "peg_utils", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "requirements.in", root / "requirements.in")
    (root / ".gitignore").write_text("__pycache__/\nresults/_*/\n")
    (root / "README.md").write_text("intro\n<!-- summary:start -->\n<!-- summary:end -->\n")
    for name in ("01_a", "02_b"):
        notebook(root / "notebooks" / f"{name}.ipynb", "x = 1\n", "# t")
        nb = nbformat.read(root / "notebooks" / f"{name}.ipynb", as_version=4)
        nb.cells.append(nbformat.v4.new_code_cell(
            "from peg_utils import repro\n"
            f"repro.write_metrics({name!r}, [{{'key': '{name}_k', 'label': 'K', 'paper': 1, 'reproduced': 1, "
            "'unit': ''}])"))
        nbformat.write(nb, root / "notebooks" / f"{name}.ipynb")
    git(root, "init", "-q")
    git(root, "add", "-A")
    git(root, "commit", "-q", "-m", "clone")
    env = {k: v for k, v in os.environ.items() if k not in ("PEG_RESULTS_DIR", "PEG_RESULTS_VARIANT",
                                                            "PEG_ALLOW_DIRTY")}
    env.update(PEG_BUDGET="full", PYTHONPATH=str(root), MPLBACKEND="Agg")

    def repro(*args):
        return subprocess.run([sys.executable, "-m", "peg_utils.repro", *args], cwd=root, env=env,
                              capture_output=True, text=True, timeout=300)

    for step in (("run", "notebooks/01_a.ipynb"), ("summary", "--readme"), ("run", "notebooks/02_b.ipynb")):
        proc = repro(*step)
        assert proc.returncode == 0, (step, proc.stdout[-1500:], proc.stderr[-1500:])
    stamps = {json.loads((root / "results" / n / "metrics.json").read_text())["git_commit"] for n in ("01_a", "02_b")}
    assert len(stamps) == 1 and not stamps.pop().endswith("+dirty")
    (root / "peg_utils" / "extra.py").write_text("X = 1\n")
    proc = repro("run", "notebooks/01_a.ipynb")
    assert proc.returncode != 0 and "not running" in proc.stderr + proc.stdout
    assert "peg_utils/extra.py" in proc.stderr + proc.stdout

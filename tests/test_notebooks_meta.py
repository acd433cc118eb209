"""Every notebook follows docs/design.md (section 4): a `parameters` cell reading PEG_BUDGET and a metrics writer."""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXPECTED = ["01_gridworld", "02_car2d", "03_mir_navigation", "04_driving_survey", "05_jigsaws"]  # paper sections


def test_every_paper_section_has_its_committed_notebook():
    assert [p.stem for p in NOTEBOOKS][:len(EXPECTED)] == EXPECTED


def cells(path):
    return json.loads(path.read_text())["cells"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_has_parameters_cell_and_metrics_writer(path):
    code = [c for c in cells(path) if c["cell_type"] == "code"]
    params = [c for c in code if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(params) == 1, "exactly one cell tagged `parameters`"
    assert 'os.environ.get("PEG_BUDGET", "full")' in "".join(params[0]["source"])
    if path.stem in EXPECTED:  # the paper's notebooks report metrics; a tutorial does not
        assert any(f'write_metrics("{path.stem}"' in "".join(c["source"]) for c in code), "no write_metrics call"
    assert cells(path)[0]["cell_type"] == "markdown", "the first cell says what the notebook reproduces"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_small_and_executed(path):
    assert path.stat().st_size < 2 * 2**20, "keep committed notebooks under 2 MB"
    code = [c for c in cells(path) if c["cell_type"] == "code" and c["source"]]
    assert all(c.get("execution_count") for c in code), "commit notebooks with the outputs of a full run"
    assert "widgets" not in json.loads(path.read_text())["metadata"], "the harness drops progress-bar widget state"


def _texts(cell) -> list[str]:
    out = []
    for o in cell.get("outputs", []):
        if "text" in o:
            out.append("".join(o["text"]))
        out += ["".join(v) for k, v in o.get("data", {}).items() if k.startswith("text/")]
    return out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_outputs_hold_no_progress_widgets_or_update_streams(path):
    """Progress bars leave at most their final line in a committed notebook: no widget state, no \\r updates."""
    for k, c in enumerate(cells(path)):
        for o in c.get("outputs", []):
            assert "application/vnd.jupyter.widget-view+json" not in o.get("data", {}), f"cell {k}: a widget"
            assert "\r" not in "".join(o.get("text", "")), f"cell {k}: a stream of progress updates"


#: Text that differs from run to run of the same code: a memory address, a temp folder's random name.
RUN_DEPENDENT = re.compile(r" at 0x[0-9A-Fa-f]{6,}|/tmp/[\w.-]*(?:tmp|pytest)[\w-]*|_staging-\w+")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_outputs_hold_no_run_dependent_strings(path):
    """Two runs of the same commit give the same outputs, so none may print an object's address."""
    found = [(k, m.group()) for k, c in enumerate(cells(path)) for t in _texts(c) for m in RUN_DEPENDENT.finditer(t)]
    assert found == [], "run-dependent text in outputs: (cell, text)"


def test_the_run_dependent_check_can_fail():
    assert RUN_DEPENDENT.search("Generator(PCG64) at 0x7F6D877312A0")
    assert RUN_DEPENDENT.search("wrote /tmp/results/_staging-abc123/figures/x.png")


def _paper_numbers() -> set[float]:
    """The paper module's distinctive numbers: at least 0.01 and not multiples of 0.05 (0.81, 34.558, 0.022;
    2, 30 or 0.5 are too common in plotting code to tell)."""
    from peg_utils import paper

    found = set()

    def walk(v):
        if isinstance(v, bool):
            return
        if isinstance(v, float) and abs(v) >= 0.01 and abs(v * 20 - round(v * 20)) > 1e-9:
            found.add(v)
        elif isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, (list, tuple)):
            for x in v:
                walk(x)
        elif isinstance(v, paper.PaperValue):
            walk(v.value)

    for name in dir(paper):
        walk(getattr(paper, name))
    return found


DECIMAL_IN_TEXT = re.compile(r"(?<![\w.])(\d+\.\d+|\.\d+)(?![\w.])")


def typed_paper_numbers(path) -> list[str]:
    """Lines of a notebook's code cells that type one of the paper's numbers as a literal."""
    import io
    import tokenize

    numbers, hits = _paper_numbers(), []
    for cell in json.loads(path.read_text())["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        code = "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())
        for tok in tokenize.generate_tokens(io.StringIO(code).readline):
            if tok.type == tokenize.NUMBER:
                typed = [tok.string.replace("_", "")]
            elif tok.type == tokenize.STRING:  # a number written into a printed sentence: "paper .139"
                typed = DECIMAL_IN_TEXT.findall(tok.string)
            else:
                continue
            if any(float(t) in numbers for t in typed):
                hits.append(f"{path.name}: {tok.line.strip()}")
    return hits


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_paper_number_is_typed_in_a_notebook_cell(path):
    """The paper's numbers live in peg_utils.paper; a cell that types one would not follow a correction."""
    hits = typed_paper_numbers(path)
    assert not hits, "paper numbers typed in cells (take them from peg_utils.paper):\n" + "\n".join(hits)


def test_the_typed_paper_number_check_can_fail(tmp_path):
    nb = {"cells": [{"cell_type": "code", "source": ["fig = plot(paper={'peglearn': 0.80, 'manual': 0.81})\n",
                                                     "print(f'power at eta^2 = .139: {p:.4f}, 0.8 or 1.139')\n"]}]}
    path = tmp_path / "x.ipynb"
    path.write_text(json.dumps(nb))
    assert [h.split(": ", 1)[1][:5] for h in typed_paper_numbers(path)] == ["fig =", "print"]


#: Code lines (not blank, not comments) a notebook's cells may hold, and all notebooks together: cells
#: call the package and show results; rules, rows and loops of work live in peg_utils, where tests and
#: the commit stamp see them. Set at today's level (1,174 in all; 01 and 04 are the largest) so that
#: logic cannot drift back into cells; lowered as notebooks move more into the package.
MAX_CODE_LINES, MAX_CODE_LINES_TOTAL = 300, 1_200


def code_lines(path) -> int:
    cells = json.loads(path.read_text())["cells"]
    return sum(1 for c in cells if c["cell_type"] == "code" for line in "".join(c["source"]).splitlines()
               if line.strip() and not line.strip().startswith("#"))


def test_notebook_cells_hold_little_code():
    counts = {p.name: code_lines(p) for p in NOTEBOOKS}
    assert all(n <= MAX_CODE_LINES for n in counts.values()), counts
    assert sum(counts.values()) <= MAX_CODE_LINES_TOTAL, counts


def _readme_figures() -> set[str]:
    return set(re.findall(r"\]\(results/figures/([\w.-]+)\.png\)", (ROOT / "README.md").read_text()))


def _saved_figures() -> tuple[set[str], set[str]]:
    """The figure names the notebooks save, and the fixed starts of those named by an f-string."""
    names, starts = set(), set()
    for path in NOTEBOOKS:
        code = "".join("".join(c["source"]) for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code")
        names |= set(re.findall(r"save_figure\(\w+, \"([\w.-]+)\"", code))
        starts |= set(re.findall(r"save_figure\(\w+, f\"([\w.-]+)\{", code))
    return names, starts


def test_every_figure_a_notebook_saves_is_committed_and_linked_from_the_readme():
    saved, starts = _saved_figures()
    assert len(saved) >= 20 and starts == {"05_"}  # the control: the patterns find the notebooks' figures
    for name in saved:
        assert (ROOT / "results" / "figures" / f"{name}.png").exists(), name
        assert (ROOT / "results" / "figures" / f"{name}.pdf").exists(), name
    linked = _readme_figures()
    assert sorted(saved - linked) == [], "figures the README's table does not link"
    unknown = [n for n in linked - saved if not n.startswith(tuple(starts))]
    assert unknown == [], "README links to figures no notebook saves"
    assert all((ROOT / "results" / "figures" / f"{n}.png").exists() for n in linked)

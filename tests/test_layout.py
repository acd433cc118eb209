"""The package layout and its dependency rule, checked on the source (docs/design.md, "Layout").

Dependencies point one way: notebooks -> experiments -> method core. Concretely:

- the method core (`peglearn`, `analysis`, `stl`, `rewards`, `baselines`, `plotting`, `io`, `stats`, `rl/`) imports no
  experiment and none of the entry points;
- `peglearn.py` imports only the standard library, numpy, networkx and `score_input` (numpy only): a
  researcher can lift the two files;
- an experiment (`experiments/<section>/`) imports no other experiment (what they share is in
  `experiments/shared.py`);
- the harness and the CLI (`repro`, `cli`) import no experiment; only the dispatchers
  (`demos`, `bench`) reach into experiments.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "peg_utils"
CORE = {"peglearn", "score_input", "analysis", "stl", "rewards", "baselines", "plotting", "progress", "io", "stats",
        "paper", "rl"}
ENTRY_POINTS = {"repro", "cli", "bench", "demos"}
DISPATCHERS = {"bench", "demos"}
#: What the liftable core may import beyond the standard library (peg_utils modules by their short name).
LIFTABLE = {"peglearn": {"numpy", "networkx", "score_input"}, "score_input": {"numpy"}}
MAX_TOP_LEVEL_MODULES = 13
MAX_LINES = 400


def module_name(path: Path, package: Path) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path, package: Path) -> set[str]:
    """Absolute names of every module imported by the file, relative imports resolved."""
    name = module_name(path, package)
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module
            found.add(prefix)
            found.update(f"{prefix}.{alias.name}" for alias in node.names)
    return found


def violations(package: Path) -> list[str]:
    """Every import that breaks the dependency rule, as 'module imports target (rule)'."""
    root = package.name
    out = []
    for path in sorted(package.rglob("*.py")):
        name = module_name(path, package)
        parts = name.split(".")
        top = parts[1] if len(parts) > 1 else None
        for target in sorted(imports_of(path, package)):
            tparts = target.split(".")
            ttop = tparts[1] if len(tparts) > 1 else None
            if top in LIFTABLE and (tparts[0] == root and ttop not in LIFTABLE[top] | {None}
                                    or tparts[0] not in {root, *LIFTABLE[top], *sys.stdlib_module_names}):
                out.append(f"{name} imports {target} ({top}.py uses only {', '.join(sorted(LIFTABLE[top]))})")
            if tparts[0] != root:
                continue
            if top in CORE and (ttop == "experiments" or ttop in ENTRY_POINTS):
                out.append(f"{name} imports {target} (the method core imports no experiment or entry point)")
            elif top == "experiments" and ttop == "experiments" and len(parts) > 2 and len(tparts) > 2 \
                    and tparts[2] != parts[2] and (package / "experiments" / tparts[2]).is_dir():
                out.append(f"{name} imports {target} (an experiment imports no other experiment)")
            elif top in ENTRY_POINTS - DISPATCHERS and ttop == "experiments":
                out.append(f"{name} imports {target} (the harness and the CLI import no experiment)")
    return out


def test_the_package_follows_the_dependency_rule():
    assert violations(PACKAGE) == []


@pytest.mark.parametrize("module, line, rule", [
    ("peglearn.py", "import pandas", "uses only networkx, numpy, score_input"),
    ("peglearn.py", "from .stats import t_interval", "uses only networkx, numpy, score_input"),
    ("score_input.py", "import networkx", "uses only numpy"),
    ("rewards.py", "from .experiments.grid import env", "no experiment"),
    ("stl.py", "from peg_utils import repro", "no experiment or entry point"),
    ("experiments/grid/experiment.py", "from peg_utils.experiments.car2d import env", "no other experiment"),
    ("experiments/mir/demos.py", "from ..car2d.env import Car", "no other experiment"),
    ("repro/__init__.py", "from ..experiments.jigsaws import data", "import no experiment"),
    ("repro/claims.py", "from ..experiments.jigsaws import data", "import no experiment"),
])
def test_a_forbidden_import_is_reported(tmp_path, module, line, rule):
    """The checker itself can fail: a copy of the package with one forbidden import is caught."""
    import shutil
    copy = tmp_path / "peg_utils"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / module
    target.write_text(line + "\n" + target.read_text())
    found = violations(copy)
    assert found and all(rule in f for f in found), found


def test_the_top_level_is_small_and_modules_are_short():
    top = sorted(p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py")
    assert len(top) <= MAX_TOP_LEVEL_MODULES, top
    sections = sorted(p.name for p in (PACKAGE / "experiments").iterdir() if (p / "__init__.py").exists())
    assert sections == ["car2d", "driving", "grid", "jigsaws", "mir"]
    long = {str(p.relative_to(PACKAGE)): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}, f"modules over {MAX_LINES} lines: split them by job"



def test_the_design_documents_layout_map_names_every_module():
    """docs/design.md's map of peg_utils/ lists every module in its folder's entry, so it cannot go stale."""
    text = (PACKAGE.parent / "docs" / "design.md").read_text()
    block = text.split("## 2. Layout")[1].split("```")[1]
    entries, current = {}, None
    for line in block.splitlines():
        head = line.strip().split()[0] if line.strip() else ""
        if head.endswith("/") and line.startswith("  ") and not line.startswith("      "):
            current = head.rstrip("/")
            entries.setdefault(current, "")
        if current is not None:
            entries[current] += " " + line
    missing = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.name in ("__init__.py", "__main__.py"):
            continue
        if len(rel.parts) == 1 or rel.parts[-2] == "experiments":  # a line of its own
            found = any(line.strip().startswith(rel.name) for line in block.splitlines())
        else:
            found = rel.name in entries.get(rel.parts[-2], "") or rel.name in entries.get(rel.parts[0], "")
        if not found:
            missing.append(str(rel))
    assert missing == [], "modules the layout map in docs/design.md does not list"


def typed_paper_constants(source: str) -> list[int]:
    """Lines that set a PAPER_* name to a value written out in literals (a constant, or containers of
    constants), not taken from peg_utils.paper."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id.startswith("PAPER")
                                                for t in node.targets):
            try:
                ast.literal_eval(node.value)
            except ValueError:
                continue
            lines.append(node.lineno)
    return lines


def test_the_papers_numbers_are_typed_in_paper_py_only():
    """The package's modules take the paper's numbers from peg_utils.paper (one source)."""
    typed = [f"{path.relative_to(PACKAGE)}:{line}" for path in sorted(PACKAGE.rglob("*.py"))
             if path.name != "paper.py" for line in typed_paper_constants(path.read_text())]
    assert typed == [], "PAPER constants typed outside peg_utils/paper.py"


def test_the_typed_paper_constant_check_can_fail():
    source = ("PAPER_F = 34.558\nPAPER_DF = (2, 429)\nPAPER_MEANS = {'PH': 0.475}\n"
              "PAPER_OK = paper.SURVEY_MEANS.value\nPAPER_DERIVED = (A['df'], B['df'])\n")
    assert typed_paper_constants(source) == [1, 2, 3]

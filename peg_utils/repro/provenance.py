"""Where a result came from: the commit of the code that made it and the machine it ran on."""

from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from ..io import atomic_write
from . import ROOT

#: Everything besides the notebooks' code cells that can change a result: the package, the data, the
#: pinned environment and the build. Outputs (results/, the notebooks' outputs, README.md) and prose
#: (docs/) cannot, so rewriting them never marks a run dirty.
RESULT_INPUTS = ("peg_utils", "data", "environment.lock", "pyproject.toml", "requirements.in", "Makefile")


def _git(root: Path, *args) -> str:
    return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True).stdout


def _code_cells(text: str) -> list[str]:
    """The sources of a notebook's code cells (what a run executes), from its JSON text."""
    try:
        cells = json.loads(text).get("cells", [])
    except (json.JSONDecodeError, AttributeError):
        return ["<not a notebook>", text]
    return ["".join(c.get("source", "")) for c in cells if c.get("cell_type") == "code"]


def changed_inputs(root: Path = ROOT) -> list[str]:
    """Files that can change a result and differ from the commit: tracked or untracked (not ignored)
    under `RESULT_INPUTS`, and notebooks whose code cells differ from the committed ones (or that
    are not committed). Empty outside a git repository."""
    root = Path(root)
    status = _git(root, "status", "--porcelain", "--untracked-files=all", "--", *RESULT_INPUTS)
    changed = [line[3:].strip('"') for line in status.splitlines() if line.strip()]
    notebooks = _git(root, "ls-files", "--cached", "--others", "--exclude-standard", "--", "notebooks/*.ipynb")
    for name in sorted(set(notebooks.split())):
        committed = subprocess.run(["git", "show", f"HEAD:{name}"], cwd=root, capture_output=True, text=True)
        here = root / name
        now = here.read_text() if here.exists() else ""
        if committed.returncode != 0 or _code_cells(committed.stdout) != _code_cells(now):
            changed.append(f"{name} (code cells)")
    return changed


def git_commit(root: Path = ROOT) -> str:
    """Short commit of the working tree, '+dirty' when a file that can change a result differs from
    it (`changed_inputs`); 'unknown' outside a git repository."""
    commit = _git(root, "rev-parse", "--short", "HEAD").strip() or "unknown"
    return commit + ("+dirty" if commit != "unknown" and changed_inputs(root) else "")


def _cpu_model() -> str:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.processor() or "unknown"
    found = re.search(r"^model name\s*:\s*(.+)$", text, re.MULTILINE)
    return found.group(1).strip() if found else platform.processor() or "unknown"


def _memory_gib() -> float | None:
    try:
        return round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError, AttributeError):
        return None


def direct_dependencies() -> list[str]:
    """The package names in requirements.in (the direct dependencies the lock resolves)."""
    names = []
    for line in (ROOT / "requirements.in").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            names.append(re.split(r"[\s<>=!~\[;]", line, maxsplit=1)[0])
    return names


def environment() -> dict:
    """This machine and software: CPU model, cores, memory, OS, Python, the direct dependencies' versions."""
    versions = {}
    for name in direct_dependencies():
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "memory_gib": _memory_gib(),
            "os": platform.platform(), "python": sys.version.split()[0], "packages": versions}


def write_environment(path: Path) -> Path:
    """Write `environment` as JSON to ``path`` (atomically)."""
    data = (json.dumps(environment(), indent=1, sort_keys=True) + "\n").encode()
    return atomic_write(Path(path), lambda fh: fh.write(data))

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


def git_commit() -> str:
    """Short commit of the working tree, '+dirty' when tracked code differs from it.

    Notebooks and results/ are left out of the check: `make reproduce` rewrites them in place
    while it runs, which must not mark its own run as dirty.
    """
    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    changed = git("status", "--porcelain", "--untracked-files=no", "--", ".",
                  ":!notebooks/*.ipynb", ":!results")
    return commit + ("+dirty" if changed else "")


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

"""What the experiments share (no section imports another; they import this): the angle wrap of
the environments and the manifests that guard the committed demonstrations."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from peg_utils.io import atomic_write


def wrap_angle(a):
    """Wrap angle(s) in radians to [-pi, pi) (robo-gym's ``normalize_angle_rad`` convention).

    A Python float stays a float (plain arithmetic: the MiR env wraps two scalars every step);
    anything else is handled as an array. Both give the same values.
    """
    if isinstance(a, float):
        return (a + math.pi) % (2 * math.pi) - math.pi
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


#: The file in every ``data/demos/<section>/`` folder that records what its generator wrote.
MANIFEST = "manifest.json"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def record_files(folder, counts: dict[str, str], replace: bool = False) -> Path:
    """Record files of ``folder`` in its manifest: sha256, size and what each holds.

    Parameters
    ----------
    counts : {file name: what it holds}, e.g. ``{"demo_0.csv": "107 rows"}``.
    replace : start a new manifest (a generator that rewrote the whole folder) instead of
        updating the entries of these files.
    """
    folder = Path(folder)
    path = folder / MANIFEST
    entries = {} if replace or not path.exists() else json.loads(path.read_text())["files"]
    for name, holds in counts.items():
        entries[name] = {"sha256": _sha256(folder / name), "bytes": (folder / name).stat().st_size, "holds": holds}
    text = json.dumps({"files": dict(sorted(entries.items()))}, indent=1) + "\n"
    return atomic_write(path, lambda fh: fh.write(text.encode()))


def verify_files(folder, names, regenerate: str) -> None:
    """Check files of ``folder`` against its manifest; a missing manifest, an unrecorded file or a
    file whose size or sha256 differs (truncated or edited) is a ValueError naming the file, what
    differs and ``regenerate``, the command that rewrites it."""
    folder = Path(folder)
    path = folder / MANIFEST
    if not path.exists():
        raise ValueError(f"{folder} has no {MANIFEST}, so its files cannot be checked; run `{regenerate}`")
    entries = json.loads(path.read_text())["files"]
    for name in names:
        file = folder / name
        if name not in entries:
            raise ValueError(f"{file} is not recorded in {path}; run `{regenerate}`")
        expected = entries[name]
        if not file.exists():
            raise ValueError(f"{file} is missing ({path} records {expected['holds']}); run `{regenerate}` "
                             "or restore it with git")
        size = file.stat().st_size
        if size != expected["bytes"] or _sha256(file) != expected["sha256"]:
            raise ValueError(f"{file} differs from {path} ({size} bytes; the manifest records {expected['bytes']} "
                             f"bytes holding {expected['holds']}): it was truncated or edited. Run `{regenerate}` "
                             "or restore it with git")

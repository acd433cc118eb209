"""Paths, budgets, and files that are never left half-written nor overwritten by accident.

What the experiments, the CLI and the notebooks' harness share, with no harness in it:

- `ROOT`, the repository; `budget` (``PEG_BUDGET``) and `select_config`, an experiment's
  configuration for the budget;

- `atomic_write`: one file through a temp file in the same folder, renamed over the old one;
- `replace_files`: several files written first, then renamed into place together;
- `staged_folder`: a folder's whole set of files written into a staging folder beside it and moved
  into place only when every file was written (old files of the set that the new one lacks go too);
- `commit_moves`: the renames themselves, with SIGINT and SIGTERM held back until the last one, so an
  interrupt never leaves half of a set replaced;
- `refuse_overwrite`: the one overwrite guard (``--force`` / ``overwrite=True``).

A full disk or an interrupt while writing leaves the old files byte-identical and no temp file.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

#: fast: CI (< 3 min per notebook); full: the committed results; paper: the paper's own training budgets
#: where they exceed ours (notebook 03; other notebooks run their full budget), results to results/_paper/.
BUDGETS = ("fast", "full", "paper")
#: The repository: where data/ and results/ are.
ROOT = Path(__file__).resolve().parents[1]


def budget() -> str:
    """The run budget from ``PEG_BUDGET`` (default ``full``); anything else is an error."""
    value = os.environ.get("PEG_BUDGET", "full").strip().lower()
    if value not in BUDGETS:
        raise ValueError(f"PEG_BUDGET must be one of {BUDGETS}, got {value!r}")
    return value


def select_config(configs: dict, name: str | None = None):
    """The configuration of budget ``name`` (default: the current `budget()`) from an experiment's
    ``CONFIGS = {"fast": Config(...), "full": Config(...)}``; an unknown budget is an error.
    ``paper`` falls back to ``full`` for an experiment without a paper-scale configuration."""
    name = budget() if name is None else name
    if name == "paper" and "paper" not in configs and "full" in configs:
        name = "full"
    if name not in configs:
        raise ValueError(f"budget must be one of {tuple(configs)}, got {name!r}")
    return configs[name]


def _temp_beside(path: Path) -> Path:
    """A fresh hidden name in ``path``'s folder (same file system, so a rename is atomic)."""
    return path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"


def _write_temp(path: Path, write: Callable) -> Path:
    """Write ``path``'s new content into a temp file beside it (mode 0666 less the umask, like any new
    file); the temp file is removed if writing fails."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temp_beside(path)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def _writer(content) -> Callable:
    if isinstance(content, bytes | bytearray):
        return lambda fh: fh.write(content)
    if isinstance(content, str):
        return lambda fh: fh.write(content.encode())
    if callable(content):
        return content
    raise TypeError(f"content must be bytes, str or a write(binary_file) callable, got {type(content).__name__}")


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM back (delivered on exit) where the platform allows it."""
    held = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Linux has it
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def commit_moves(moves: Iterable[tuple[Path, Path]], remove: Iterable[Path] = ()) -> list[Path]:
    """Rename every ``(source, target)`` (same file system) and then delete ``remove``, with interrupts
    held back until all are done; return the targets."""
    moves, done = list(moves), []
    with _signals_held():
        for src, dst in moves:
            Path(dst).parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
            done.append(Path(dst))
        for stale in remove:
            Path(stale).unlink(missing_ok=True)
    return done


def atomic_write(path: Path, write) -> Path:
    """Write ``path`` through ``write(binary_file)`` (or from bytes / str) into a temp file in the same
    folder, then rename it over ``path``: a failed or interrupted write leaves the old file whole."""
    return replace_files({Path(path): write})[0]


def replace_files(contents: dict) -> list[Path]:
    """Write ``{path: bytes | str | write(binary_file)}`` as one set: every file is written to a temp
    file first; only when all were written are they renamed into place (`commit_moves`). A failure
    while writing leaves every old file whole and no temp file."""
    temps = []
    try:
        for path, content in contents.items():
            temps.append((_write_temp(Path(path), _writer(content)), Path(path)))
        return commit_moves(temps)
    finally:  # whatever was not renamed into place (a failed write or rename) leaves no temp file
        for tmp, _ in temps:
            tmp.unlink(missing_ok=True)


def tree_moves(source: Path, target: Path) -> list[tuple[Path, Path]]:
    """``(file, its place under target)`` for every file under ``source``, by relative path."""
    source = Path(source)
    return [(f, Path(target) / f.relative_to(source)) for f in sorted(source.rglob("*")) if f.is_file()]


@contextlib.contextmanager
def staged_folder(folder, replaces: str | None = None, force: bool = True):
    """Stage a new set of files for ``folder``: yields a staging folder beside it to write into.

    When the block ends without an error, the staged files replace their namesakes in ``folder``
    together (`commit_moves`), and old files matching the glob ``replaces`` that the new set lacks are
    removed; on an error (a full disk, an interrupt) ``folder`` is left as it was and the staging
    folder is deleted. Unless ``force``, existing ``replaces`` files are refused first (`refuse_overwrite`).
    """
    folder = Path(folder)
    old = sorted(folder.glob(replaces)) if replaces and folder.exists() else []
    refuse_overwrite(old, force)
    folder.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}.", suffix=".staging"))
    try:
        yield stage
        moves = tree_moves(stage, folder)
        new = {dst for _, dst in moves}
        commit_moves(moves, remove=[p for p in old if p not in new])
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def refuse_overwrite(paths, force: bool, how: str = "pass --force to overwrite") -> None:
    """The one overwrite guard: unless ``force``, raise FileExistsError naming the first existing
    path among ``paths`` and how many exist, with ``how`` as the fix."""
    existing = [Path(p) for p in paths if p is not None and Path(p).exists()]
    if existing and not force:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        raise FileExistsError(f"{existing[0]} exists{more}; {how}")

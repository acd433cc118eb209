"""Reading a user's score CSV and its scales: every cell validated, one-line errors naming row and column."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

ID_HEADERS = {"", "id", "demo", "name", "trial", "run", "demo id", "demo_id", "demonstration"}
#: Warn when raw columns' spreads (std) differ by more than this factor.
#: Warn when more than this fraction of a column has |z / scale| > 2 (tanh beyond 0.96).
SATURATED = 0.5

class InputError(Exception):
    """A problem with the user's input, reported as one line and exit status 2."""


class Scores(NamedTuple):
    """A score CSV as read: spec names, the (m, n) matrix, an id per row, the id column's header (or
    None), the rows left out for a missing value (by id), one-line notes on what was inferred, and
    each row's cluster label (None without a cluster column)."""

    specs: list[str]
    values: np.ndarray
    ids: list[str]
    id_column: str | None
    dropped: list[str]
    notes: list[str]
    clusters: list[str] | None = None


def _delimiter(text: str, sep: str | None) -> str:
    """``sep`` if given, else the delimiter the header line uses: the one of , ; tab | it has most of."""
    if sep:
        return "\t" if sep in ("\\t", "tab") else sep
    first = text.splitlines()[0] if text.strip() else ""
    return max(",;\t|", key=first.count) if any(d in first for d in ",;\t|") else ","


def read_scores(path: Path, id_column: bool | str = False, ignore=(), missing: str = "error",
                sep: str | None = None, cluster: str | None = None) -> Scores:
    """Read a score CSV, validating every cell (see `Scores`).

    The delimiter is ``sep`` or the header's (, ; tab |). Ids: the column named ``id_column``, the
    first column when ``id_column`` is True, when its header is id-like (`ID_HEADERS`, or containing
    "id"), or when it holds text rather than numbers (a note says so); else "row 2", "row 3", ...
    (the file's line numbers). ``ignore`` names columns to leave out; ``cluster`` names a column of
    cluster labels (e.g. the rater), which is not a score either (it may be the id column). An empty
    cell is a missing value: an error naming row and column, or with ``missing="drop"`` the row is
    left out (listed by id).
    Every error names the option that fixes it.
    """
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
        rows = list(csv.reader(text.splitlines(), delimiter=_delimiter(text, sep)))
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path} is not a readable CSV: {exc}") from None
    numbered = [(r, row) for r, row in enumerate(rows, start=1) if any(cell.strip() for cell in row)]
    if not numbered:
        raise InputError(f"{path} is empty: expected a header row of spec names and one row per demonstration")
    header = [h.strip() for h in numbered[0][1]]
    if any(header) and all(_is_number(h) for h in header if h):
        raise InputError(f"{path}: the first row ({', '.join(header[:4])}{', ...' if len(header) > 4 else ''}) "
                         "is numbers, not spec names; add a header row of spec names")
    body = numbered[1:]
    for r, row in body:
        if len(row) != len(header):
            hint = (" (is the file separated by another character? name it with --sep)"
                    if len(header) == 1 or len(row) == 1 else "")
            raise InputError(f"{path}: row {r} has {len(row)} fields, the header has {len(header)}{hint}")
    notes = []
    if isinstance(id_column, str):
        if id_column not in header:
            raise InputError(f"--id-column {id_column!r} is not a column of {path}; its columns are {header}")
        id_index = header.index(id_column)
    elif id_column or header[0].lower() in ID_HEADERS or "id" in header[0].lower().split():
        id_index = 0
    elif body and not any(_is_number(row[0]) for _, row in body if row[0].strip()):
        id_index = 0
        notes.append(f"column {header[0]!r} holds text, so it was read as the demonstration ids "
                     "(--id-column NAME chooses another)")
    else:
        id_index = None
    unknown = [c for c in ignore if c not in header]
    if unknown:
        raise InputError(f"--ignore {unknown[0]!r} is not a column of {path}; its columns are {header}")
    if cluster is not None and cluster not in header:
        raise InputError(f"--cluster {cluster!r} is not a column of {path}; its columns are {header}")
    cluster_index = None if cluster is None else header.index(cluster)
    keep = [k for k, h in enumerate(header) if k not in (id_index, cluster_index) and h not in ignore]
    specs = [header[k] for k in keep]
    if not specs:
        hint = "; it has one column: is the file separated by another character? name it with --sep" \
            if len(header) == 1 else ""
        raise InputError(f"{path}: the header has no specification columns{hint}")
    blank = [k + 1 for k in keep if not header[k]]
    if blank:
        raise InputError(f"{path}: column {blank[0]} of the header is blank; name every specification")
    duplicated = sorted({name for name in specs if specs.count(name) > 1})
    if duplicated:
        raise InputError(f"{path}: spec names must be unique, duplicated: {duplicated}")
    if not body:
        raise InputError(f"{path} has a header but no demonstration rows")
    values, ids, dropped, labels = [], [], [], []
    for r, row in body:
        rid = row[id_index].strip() if id_index is not None else f"row {r}"
        label = row[cluster_index].strip() if cluster_index is not None else None
        if label == "":
            raise InputError(f"{path}: row {r}, column {cluster!r} (--cluster) is empty; give every row its "
                             "cluster (e.g. its rater)")
        cells = [row[k].strip() for k in keep]
        empty = [specs[c] for c, cell in enumerate(cells) if cell == ""]
        if empty and missing == "drop":
            dropped.append(rid)
            continue
        if empty:
            raise InputError(f"{path}: row {r}, column {empty[0]!r} is empty (a missing value); fill it in, or pass "
                             "--missing drop to leave out incomplete rows")
        out = []
        for c, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a number; if {specs[c]!r} "
                                 f"is not a score, pass --ignore {specs[c]!r}") from None
            if not math.isfinite(v):
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a finite number")
            out.append(v)
        values.append(out)
        ids.append(rid)
        labels.append(label)
    if dropped:
        notes.append(f"left out {len(dropped)} row(s) with a missing value (--missing drop): {', '.join(dropped)}")
    if not values:
        raise InputError(f"{path}: every row has a missing value, nothing is left to learn from")
    if cluster is not None and len(set(labels)) < 2:
        raise InputError(f"--cluster {cluster!r} has one value ({labels[0]!r}) in the rows used: resampling it gives "
                         "the same rows every time; name a column with several clusters, or leave --cluster out")
    return Scores(specs, np.array(values, dtype=float), ids, header[id_index] if id_index is not None else None,
                  dropped, notes, None if cluster is None else labels)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def parse_scale(text: str | None, specs: list[str], Z: np.ndarray, method: str):
    """The tanh scales from ``--scale``: one number, one per column ("2,1,0.5"), by name
    ("goal=2,speed=0.5", every spec), or "std" (each column's standard deviation)."""
    if text is None:
        return 1.0
    if method != "tanh":
        raise InputError("--scale needs --normalize tanh (without normalisation there is nothing to scale)")
    text = text.strip()
    if text == "std":
        std = Z.std(axis=0)
        flat = [s for s, v in zip(specs, std) if not v > 0]
        if flat:
            raise InputError(f"--scale std: column(s) {flat} are constant, so their spread cannot scale them")
        return {s: float(v) for s, v in zip(specs, std)}
    parts = [p.strip() for p in text.split(",")]
    try:
        if all("=" in p for p in parts):
            named = {k.strip(): float(v) for k, v in (p.split("=", 1) for p in parts)}
            if set(named) != set(specs):
                raise InputError(f"--scale names {sorted(named)} must be the specs {specs}")
            values = [named[s] for s in specs]
        else:
            values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"--scale {text!r}: use a number, one number per column, name=number pairs or 'std'") from None
    if len(values) not in (1, len(specs)):
        raise InputError(f"--scale gives {len(values)} values for {len(specs)} columns")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise InputError(f"--scale values must be positive numbers, got {text!r}")
    return values[0] if len(values) == 1 else dict(zip(specs, values))


def scale_warnings(specs: list[str], Z: np.ndarray, method: str, scale, scale_text: str | None = None,
                   eps: float = 0.0) -> list[str]:
    """What the user should know about units and scales before trusting the graph (``scale_text``:
    the --scale given, so that no warning recommends the option already in use). Raw scores get the
    package's one units check, `peglearn.scale_warning`."""
    from ..peglearn import scale_warning

    warnings = []
    units = scale_warning(Z, eps, specs) if method == "none" and len(specs) > 1 else None
    if units:
        warnings.append(f"{units.split('. Put the scores')[0]}. Put the scores on one scale first "
                        "(--normalize tanh --scale std), see the README")
    if method == "tanh":
        scales = np.array([scale[s] for s in specs] if isinstance(scale, dict) else [scale] * len(specs), float)
        saturated = (np.abs(Z / scales) > 2).mean(axis=0)
        for s, frac, sc in zip(specs, saturated, scales):
            if frac > SATURATED:
                other = "" if (scale_text or "").strip() == "std" else " (or --scale std)"
                warnings.append(f"tanh saturates {frac:.0%} of column {s} at scale {sc:g}: its differences are "
                                f"flattened and can reverse the ordering; use a larger --scale{other}")
    return warnings



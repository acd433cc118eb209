"""Reading a user's score CSV and its scales: every cell validated, one-line errors naming row and column."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

ID_HEADERS = {"", "id", "demo", "name", "trial"}
#: Warn when raw columns' spreads (std) differ by more than this factor.
SPREAD_RATIO = 5.0
#: Warn when more than this fraction of a column has |z / scale| > 2 (tanh beyond 0.96).
SATURATED = 0.5

class InputError(Exception):
    """A problem with the user's input, reported as one line and exit status 2."""


def read_scores(path: Path, id_column: bool = False) -> tuple[list[str], np.ndarray, list[str], str | None]:
    """Read a score CSV into (spec names, (m, n) float matrix, demonstration ids, the id column's
    header or None), validating every cell. Without an id column the ids are "row 2", "row 3", ...
    (the file's line numbers)."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = [r for r in csv.reader(fh)]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path} is not a readable CSV: {exc}") from None
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise InputError(f"{path} is empty: expected a header row of spec names and one row per demonstration")
    header = [h.strip() for h in rows[0]]
    if any(header) and all(_is_number(h) for h in header if h):
        raise InputError(f"{path}: the first row ({', '.join(rows[0][:4])}{', ...' if len(header) > 4 else ''}) "
                         "is numbers, not spec names; add a header row of spec names")
    skip = 1 if id_column or header[0].lower() in ID_HEADERS else 0
    specs = header[skip:]
    if not specs:
        raise InputError(f"{path}: the header has no specification columns")
    blank = [k + skip + 1 for k, name in enumerate(specs) if not name]
    if blank:
        raise InputError(f"{path}: column {blank[0]} of the header is blank; name every specification")
    duplicated = sorted({name for name in specs if specs.count(name) > 1})
    if duplicated:
        raise InputError(f"{path}: spec names must be unique, duplicated: {duplicated}")
    if len(rows) == 1:
        raise InputError(f"{path} has a header but no demonstration rows")
    values = np.empty((len(rows) - 1, len(specs)))
    ids = [row[0].strip() if skip else f"row {r}" for r, row in enumerate(rows[1:], start=2)]
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{path}: row {r} has {len(row)} fields, the header has {len(header)}")
        for c, cell in enumerate(row[skip:]):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{path}: row {r}, column {specs[c]!r}: {cell!r} is not a finite number")
            values[r - 2, c] = v
    return specs, values, ids, (header[0] if skip else None)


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


def scale_warnings(specs: list[str], Z: np.ndarray, method: str, scale, scale_text: str | None = None) -> list[str]:
    """What the user should know about units and scales before trusting the graph (``scale_text``:
    the --scale given, so that no warning recommends the option already in use)."""
    warnings = []
    if method == "none" and len(specs) > 1:
        std = Z.std(axis=0)
        if std.min() > 0 and std.max() / std.min() > SPREAD_RATIO:
            wide, narrow = specs[int(std.argmax())], specs[int(std.argmin())]
            warnings.append(f"raw columns' spreads differ {std.max() / std.min():.0f}x ({wide}: {std.max():.3g}, "
                            f"{narrow}: {std.min():.3g}); differences in the wide one decide the edges. Put the "
                            "scores on one scale first (--normalize tanh --scale std), see the README")
    if method == "tanh":
        scales = np.array([scale[s] for s in specs] if isinstance(scale, dict) else [scale] * len(specs), float)
        saturated = (np.abs(Z / scales) > 2).mean(axis=0)
        for s, frac, sc in zip(specs, saturated, scales):
            if frac > SATURATED:
                other = "" if (scale_text or "").strip() == "std" else " (or --scale std)"
                warnings.append(f"tanh saturates {frac:.0%} of column {s} at scale {sc:g}: its differences are "
                                f"flattened and can reverse the ordering; use a larger --scale{other}")
    return warnings



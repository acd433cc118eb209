"""Checks on what a user passes to `peglearn`: the score matrix, one demonstration's scores, the spec
names and eps, each refused with an error that names what is wrong (shape, NaN, duplicate name)."""

from __future__ import annotations

import numpy as np


def check_eps(eps) -> float:
    try:
        eps = float(eps)
    except (TypeError, ValueError):
        raise ValueError(f"eps must be a number, got {eps!r}") from None
    if not np.isfinite(eps) or eps < 0:
        raise ValueError(f"eps must be finite and >= 0, got {eps}")
    return eps


def as_score_matrix(Z, specs=None) -> tuple[np.ndarray, tuple[str, ...]]:
    """Validate Z (array-like or DataFrame) and return it as float (m, n) with the spec names."""
    columns = getattr(Z, "columns", None)
    if columns is not None and specs is None:
        specs = [str(c) for c in columns]
    if isinstance(Z, np.ma.MaskedArray):
        if np.ma.getmaskarray(Z).any():
            raise ValueError("scores are a masked array with masked cells: PeGLearn needs every score; "
                             "drop or fill those rows first (np.ma.compress_rows, Z.filled(value))")
        Z = Z.data
    values = getattr(Z, "to_numpy", None)
    try:
        arr = np.asarray(values() if callable(values) else Z, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"scores must be numeric (an (m, n) array of numbers): {exc}") from None
    if arr.ndim != 2:
        raise ValueError(f"scores must be 2-D (m demonstrations x n specifications), got shape {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"scores are empty: shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"scores contain NaN or inf ({int(bad.sum())} cells), first at row {r}, column {c}")
    return arr, check_specs(specs, arr.shape[1])


def check_specs(specs, n: int) -> tuple[str, ...]:
    if specs is None:
        return tuple(f"phi{i + 1}" for i in range(n))
    specs = tuple(str(s) for s in specs)
    if len(specs) != n:
        raise ValueError(f"specs has {len(specs)} names but the scores have {n} columns")
    if len(set(specs)) != n:
        dup = sorted({s for s in specs if specs.count(s) > 1})
        raise ValueError(f"specs must be unique, duplicated: {dup}")
    return specs


def as_vector(scores) -> np.ndarray:
    try:
        row = np.asarray(scores, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"scores must be numeric, got {scores!r}") from None
    if row.ndim != 1:
        raise ValueError(f"scores of one demonstration must be 1-D (n,), got shape {row.shape}")
    return row

"""STL specifications as rtamt formulas: robustness of traces, the score matrix Z, tanh normalisation.

Robustness is rtamt's standard quantitative semantics (``rtamt.Semantics.STANDARD``, discrete time,
offline monitor; paper App. "Signal Temporal Logic"): ``x >= c`` and ``x > c`` give ``x - c``,
``x <= c`` and ``x < c`` give ``c - x``, and/always take the min, or/eventually the max. A trace is
read as samples at times ``0, dt, 2 dt, ...``; its score is the robustness at t = 0.

``dt`` is the sampling period in the formula's time unit (rtamt's default, seconds), read as the
shortest round-tripping decimal (0.1 is exactly 1/10) like the formula's bounds, which must be
multiples of it: ``eventually[0:0.5]`` with ``dt = 0.1`` covers the first 6 samples. A window running
past the end of the trace uses the samples that exist; if none exist the robustness is infinite and
a ``ValueError`` is raised. rtamt cannot evaluate one sample, so a one-sample trace is padded by
repeating it once: exact for predicates, Boolean operators, until and unbounded or ``[0:b]``
always/eventually; strictly-ahead operators (``next``, ``[a:b]`` with a > 0) see the held sample.
"""

import contextlib
import functools
import logging
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import pandas as pd

_RTAMT_PATH = f"{os.sep}rtamt{os.sep}"


@contextlib.contextmanager
def _quiet_rtamt():
    """Silence rtamt's known noise: antlr's ``typing.io`` DeprecationWarning and rtamt's root-logger
    warnings, which would also make ``logging.warning`` install a stderr handler via basicConfig."""
    root = logging.getLogger()
    guard = logging.NullHandler()

    def not_rtamt(record):
        return _RTAMT_PATH not in record.pathname

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"typing\.io is deprecated", category=DeprecationWarning)
        root.addHandler(guard)
        root.addFilter(not_rtamt)
        try:
            yield
        finally:
            root.removeFilter(not_rtamt)
            root.removeHandler(guard)


@functools.cache
def _monitor(formula, variables):
    """Parse ``formula`` once into an rtamt offline monitor over float ``variables``."""
    with _quiet_rtamt():
        import rtamt

        monitor = rtamt.StlDiscreteTimeSpecification(semantics=rtamt.Semantics.STANDARD)
        for var in variables:
            monitor.declare_var(var, "float")
        monitor.spec = formula
        try:
            monitor.parse()
        except KeyError as err:
            raise ValueError(f"formula {formula!r} uses variable {err.args[0]!r}, "
                             f"which is not in variables {variables}") from None
        except Exception as err:  # rtamt raises RTAMTException (and antlr its own errors) on bad syntax
            raise ValueError(f"cannot parse formula {formula!r}: {err}") from None
    return monitor


def _sampling_period(dt):
    """Validate ``dt`` and return it as an exact Fraction (shortest round-tripping decimal)."""
    try:
        value = float(dt)
    except (TypeError, ValueError):
        raise ValueError(f"dt must be a positive number, got {dt!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    return Fraction(repr(value))


@dataclass(frozen=True)
class Spec:
    """An STL specification: a named rtamt formula over float signals.

    Parameters
    ----------
    name : str
        Column name of the spec in the score matrix, e.g. ``"phi1"``.
    formula : str
        rtamt discrete-time STL, e.g. ``"always(d_obs >= 1.0)"`` or ``"eventually[0:5](d_goal < 1)"``.
    variables : tuple of str
        Signal names used in the formula (a list is converted to a tuple).
    description : str, default=""
        Human-readable text.

    Raises
    ------
    ValueError
        If ``name`` is empty, ``variables`` is empty or repeats a name, or the formula (parsed once,
        here) fails to parse or uses a variable not in ``variables``.
    """

    name: str
    formula: str
    variables: tuple[str, ...]
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"spec name must be a non-empty string, got {self.name!r}")
        variables = (self.variables,) if isinstance(self.variables, str) else tuple(self.variables)
        object.__setattr__(self, "variables", variables)
        if not variables or len(set(variables)) != len(variables):
            raise ValueError(f"spec {self.name!r}: variables must be non-empty and unique, got {variables}")
        try:
            _monitor(self.formula, variables)
        except ValueError as err:
            raise ValueError(f"spec {self.name!r}: {err}") from None

    def robustness(self, trace, dt=1.0):
        """Robustness at t = 0 of this spec on one trace.

        Parameters
        ----------
        trace : mapping or pandas.DataFrame
            Maps each name in ``variables`` to a 1-D array-like of equal length (extra keys ignored).
        dt : float, default=1.0
            Sampling period in the formula's time unit.

        Returns
        -------
        float
            The standard robustness of the trace at its first sample.

        Raises
        ------
        ValueError
            If ``dt`` is not positive and finite, a variable is missing from the trace, a signal is
            not 1-D numeric, is empty or contains NaN/inf, the signals differ in length, a bound is
            not a multiple of ``dt``, or the trace is too short for the formula's bounds.
        """
        period = _sampling_period(dt)
        where = f"spec {self.name!r}"
        if not isinstance(trace, Mapping | pd.DataFrame):
            raise ValueError(f"{where}: a trace must be a mapping or DataFrame, got {type(trace).__name__}")
        signals = {}
        for var in self.variables:
            if var not in trace:
                raise ValueError(f"{where}: variable {var!r} is missing from the trace")
            try:
                signal = np.asarray(trace[var], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{where}: signal {var!r} is not numeric") from None
            if signal.ndim != 1 or signal.size == 0:
                raise ValueError(f"{where}: signal {var!r} must be 1-D and non-empty, not {signal.shape}")
            if not np.isfinite(signal).all():
                raise ValueError(f"{where}: signal {var!r} contains NaN or inf")
            signals[var] = signal
        lengths = {var: s.size for var, s in signals.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"{where}: signals have different lengths {lengths}")
        n = max(2, signal.size)  # rtamt fails on one sample: repeat it once
        # .tolist() hands rtamt fresh lists, which it may extend in place
        dataset = {var: np.resize(s, n).tolist() for var, s in signals.items()}
        dataset["time"] = (np.arange(n) * float(period)).tolist()
        monitor = _monitor(self.formula, self.variables)
        monitor.set_sampling_period(period, "s")
        try:
            value = float(monitor.evaluate(dataset)[0][1])
        except Exception as err:  # rtamt raises RTAMTException, ValueError, ArithmeticError, ...
            raise ValueError(f"{where}: rtamt cannot evaluate {self.formula!r}, dt={dt!r}: {err}") from None
        if not math.isfinite(value):
            raise ValueError(f"{where}: robustness is {value}, not finite; is the trace ({signal.size} "
                             f"samples) too short for the bounds of {self.formula!r}?")
        return value


def score_matrix(specs, demos, dt=1.0, names=None):
    """Robustness of every spec on every demonstration: the matrix Z (eq. 1).

    Parameters
    ----------
    specs : sequence of Spec
        The n specifications; their names become the columns.
    demos : sequence of traces
        The m demonstrations, each as accepted by :meth:`Spec.robustness`.
    dt : float, default=1.0
        Sampling period in the formulas' time unit, shared by all demonstrations.
    names : sequence, optional
        Row labels (default ``0..m-1``).

    Returns
    -------
    pandas.DataFrame
        Shape (m, n), float; index = ``names``, columns = spec names.

    Raises
    ------
    ValueError
        On empty or duplicated specs, empty demos or a single trace, bad ``names``, or a robustness
        that cannot be computed (the message names the demonstration).
    """
    specs = list(specs)
    if not specs or not all(isinstance(s, Spec) for s in specs):
        raise ValueError("specs must be a non-empty sequence of Spec")
    columns = [s.name for s in specs]
    if len(set(columns)) != len(columns):
        raise ValueError(f"spec names must be unique, got {columns}")
    if isinstance(demos, Mapping | pd.DataFrame) or not isinstance(demos, Sequence):
        raise ValueError("demos must be a sequence of traces (wrap a single trace in a list)")
    if not demos:
        raise ValueError("demos is empty")
    index = pd.RangeIndex(len(demos)) if names is None else pd.Index(list(names))
    if len(index) != len(demos) or not index.is_unique:
        raise ValueError(f"names must be unique and one per demo ({len(demos)}), got {list(index)}")
    Z = np.empty((len(demos), len(specs)))
    for i, (label, trace) in enumerate(zip(index, demos, strict=True)):
        for j, spec in enumerate(specs):
            try:
                Z[i, j] = spec.robustness(trace, dt)
            except ValueError as err:
                raise ValueError(f"demo {label!r}: {err}") from None
    return pd.DataFrame(Z, index=index, columns=columns)


def _column_names(frame, mask):
    """Labels of the columns where ``mask`` is true: names for a DataFrame, positions otherwise."""
    k = np.flatnonzero(mask)
    return [str(c) for c in frame.columns[k]] if frame is not None else k.tolist()


def _column_scales(scale, frame, values):
    """Scales as a float scalar or one per column, validated positive and finite. ``"std"`` is each
    column's standard deviation (ddof 0, as the CLI's ``--scale std``), refused for a constant column."""
    n = values.shape[-1] if values.ndim else 1
    if isinstance(scale, str) and scale == "std":
        std = values.std(axis=tuple(range(values.ndim - 1)))  # over the rows (all axes but the last)
        flat = _column_names(frame, ~(std > 0))
        if flat:
            raise ValueError(f"scale 'std': column(s) {flat} are constant, so their spread cannot scale them; "
                             "drop them or give each column a number")
        return std
    if isinstance(scale, Mapping):
        if frame is None:
            raise ValueError("a dict scale needs a DataFrame Z (scales are keyed by column name)")
        if set(scale) != set(frame.columns):
            raise ValueError(f"scale keys {sorted(map(str, scale))} must match the columns {list(frame.columns)}")
        scale = [scale[c] for c in frame.columns]
    try:
        scales = np.asarray(scale, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"scale must be a number, one number per column or 'std', got {scale!r}") from None
    if scales.ndim > 1 or (scales.ndim == 1 and scales.size != n):
        raise ValueError(f"scale must be a scalar or one value per column ({n}), not shape {scales.shape}")
    if not (np.isfinite(scales).all() and (scales > 0).all()):
        raise ValueError(f"scale must be positive and finite, got {scale!r}")
    return scales


def normalize(Z, method="tanh", scale=None):
    """Normalise robustness values per spec, ``tanh(Z / scale)``, into (-1, 1), so that specs in
    different units become comparable (Alg. 1 subtracts them).

    Parameters
    ----------
    Z : pandas.DataFrame or array-like
        Robustness values; columns (last axis) are specs.
    method : {"tanh", "std", "none"}, default="tanh"
        ``"std"`` is ``"tanh"`` with ``scale="std"``, the CLI's ``--normalize tanh --scale std``;
        ``"none"`` returns the values unchanged (for ablations; ``scale`` is ignored).
    scale : float, sequence, dict or "std", optional
        For ``"tanh"`` (default 1): a positive scalar, one value per column, (DataFrame only) a dict
        keyed by column name, or ``"std"``, each column's standard deviation (ddof 0).

    Returns
    -------
    pandas.DataFrame or numpy.ndarray
        A DataFrame keeps its index and columns; any other input gives an ndarray.

    Raises
    ------
    ValueError
        If ``method`` is unknown, Z is not numeric or holds NaN or inf, or ``scale`` is given with
        ``"std"``, is not positive and finite, does not fit the columns, or is ``"std"`` for a
        constant column.
    """
    if method not in ("tanh", "std", "none"):
        raise ValueError(f"unknown normalisation method {method!r}; use 'tanh', 'std' or 'none'")
    if method == "std" and scale is not None:
        raise ValueError(f"method 'std' sets the scales itself (got scale={scale!r}); use method 'tanh' to give them")
    frame = Z if isinstance(Z, pd.DataFrame) else None
    try:
        values = np.asarray(Z, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("Z must hold numbers only") from None
    bad = _column_names(frame, ~np.isfinite(values).all(axis=tuple(range(values.ndim - 1))))
    if bad:
        raise ValueError(f"Z has NaN or inf in column(s) {bad}; drop or fill those rows first")
    if method == "none":
        out = values.copy()
    else:
        scale = "std" if method == "std" else 1.0 if scale is None else scale
        out = np.tanh(values / _column_scales(scale, frame, values))
    return out if frame is None else pd.DataFrame(out, index=frame.index, columns=frame.columns)

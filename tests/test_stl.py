"""Tests for peg_utils.stl: rtamt robustness against numpy min/max references, guards, Z, tanh."""

import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peg_utils.cli.scores import parse_scale
from peg_utils.stl import Spec, normalize, score_matrix

quick = settings(deadline=None, max_examples=60)  # the first call parses the formula

values = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
signals = st.lists(values, min_size=1, max_size=30)
constants = st.integers(-200, 200).map(lambda k: k / 4)  # exact decimals for the formula text
pairs = st.integers(1, 30).flatmap(lambda n: st.tuples(*[st.lists(values, min_size=n, max_size=n)] * 2))


def rob(formula, variables=("x",), dt=1.0, **trace):
    return Spec("phi", formula, variables).robustness(trace, dt=dt)


# --- robustness equals the numpy reference (App. STL, quantitative semantics) ---------------------


@quick
@given(signals, constants)
def test_always_is_min_margin(x, c):
    assert rob(f"always(x >= {c})", x=x) == np.min(np.subtract(x, c))


@quick
@given(signals, constants)
def test_eventually_strict_less_is_max_margin(x, c):
    assert rob(f"eventually(x < {c})", x=x) == np.max(np.subtract(c, x))


@quick
@given(pairs, constants, constants)
def test_always_conjunction_is_min_of_mins(ab, c1, c2):
    a, b = (np.asarray(s) for s in ab)
    got = rob(f"always(a >= {c1} and b <= {c2})", ("a", "b"), a=list(a), b=list(b))
    assert got == np.min(np.minimum(a - c1, c2 - b))


@quick
@given(signals, constants, st.integers(0, 6))
def test_bounded_eventually_is_max_over_first_k_plus_1(x, c, k):
    assert rob(f"eventually[0:{k}](x >= {c})", x=x) == np.max(np.subtract(x[: k + 1], c))


@quick
@given(signals, constants, st.integers(0, 6))
def test_bounded_always_is_min_over_first_k_plus_1(x, c, k):
    assert rob(f"always[0:{k}](x <= {c})", x=x) == np.min(np.subtract(c, x[: k + 1]))


@pytest.mark.parametrize(
    ("formula", "dt", "window"),
    [("eventually[0:0.5](x >= 1)", 0.1, 6), ("eventually[0:2](x >= 1)", 0.5, 5),
     ("eventually[0:2](x >= 1)", 1.0, 3), ("eventually[0:0.03](x >= 1)", 0.01, 4)],
)
def test_bounds_are_in_units_of_dt(formula, dt, window):
    x = np.arange(20.0)
    assert rob(formula, dt=dt, x=x) == x[window - 1] - 1
    assert rob(formula.replace("eventually", "always").replace(">=", "<="), dt=dt, x=x) == 1 - x[window - 1]


def test_same_spec_across_dts_and_traces_matches_fresh_specs():
    # the parsed monitor is cached per formula text; the padded formulas below get monitors of their own
    spec = Spec("phi", "eventually[0:1](x >= 0)", ("x",))
    x, y = np.arange(20.0), -np.arange(20.0)
    got = [spec.robustness({"x": t}, dt=d) for t, d in [(x, 0.1), (y, 1.0), (x, 1.0)]]
    fresh = [Spec("phi", f"eventually[0:1]({' ' * (i + 1)}x >= 0)", ("x",)).robustness({"x": t}, dt=d)
             for i, (t, d) in enumerate([(x, 0.1), (y, 1.0), (x, 1.0)])]
    assert got == fresh == [10.0, 0.0, 1.0]


def test_window_past_end_uses_existing_samples():
    assert rob("eventually[0:10](x >= 0)", x=[1.0, 5.0, 2.0]) == 5.0
    assert rob("always[0:10](x >= 0)", x=[1.0, 5.0, 2.0]) == 1.0


def test_one_sample_trace_is_held_and_matches_reference():
    for formula, expected in [("always(x >= 1)", 2.0), ("eventually(x < 1)", -2.0),
                              ("eventually[0:5](x >= 1)", 2.0), ("always[0:3](x <= 1)", -2.0)]:
        assert rob(formula, x=[3.0]) == expected
    assert rob("always(a >= 1 and b <= 0)", ("a", "b"), a=np.array([3.0]), b=np.array([-0.5])) == 0.5


def test_dataframe_trace_and_extra_columns():
    df = pd.DataFrame({"x": [3.0, 2.0, 4.0], "unused": [0.0, 0.0, 0.0]})
    assert rob("always(x >= 1)", x=df["x"]) == 1.0
    assert Spec("phi", "always(x >= 1)", ["x"]).robustness(df) == 1.0


def test_caller_list_is_not_mutated():
    x = [1.0, 2.0]  # rtamt pads a bare variable's list in place for bounded operators
    assert rob("eventually[0:5](x)", x=x) == 2.0
    assert x == [1.0, 2.0]


# --- guards -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("trace", "match"),
    [({"x": [], "y": []}, "non-empty"), ({"x": [1.0, 2.0], "y": [1.0]}, "different lengths"),
     ({"y": [1.0, 2.0]}, "'x' is missing"), ({"x": [1.0, np.nan], "y": [0.0, 0.0]}, "NaN"),
     ({"x": [1.0, np.inf], "y": [0.0, 0.0]}, "inf"), ({"x": [[1.0, 2.0]], "y": [[0.0, 0.0]]}, "1-D"),
     ({"x": ["a", "b"], "y": [0.0, 0.0]}, "not numeric"), ([1.0, 2.0], "mapping")],
)
def test_bad_trace_raises(trace, match):
    spec = Spec("phi1", "always(x >= y)", ("x", "y"))
    with pytest.raises(ValueError, match=match) as info:
        spec.robustness(trace)
    assert "phi1" in str(info.value)


@pytest.mark.parametrize(
    ("formula", "variables", "match"),
    [("always(x >= )", ("x",), "cannot parse formula 'always\\(x >= \\)'"),
     ("always(x >= 1", ("x",), "cannot parse"), ("eventually[0:T](x >= 1)", ("x",), "cannot parse"),
     ("always(x >= 1 and y <= 2)", ("x",), "uses variable 'y', which is not in variables"),
     ("always(x >= 1)", (), "non-empty"), ("always(x >= 1)", ("x", "x"), "unique")],
)
def test_bad_spec_raises(formula, variables, match):
    with pytest.raises(ValueError, match=match) as info:
        Spec("phi2", formula, variables)
    assert "phi2" in str(info.value)


@pytest.mark.parametrize("dt", [0, -0.1, np.nan, np.inf, "fast"])
def test_bad_dt_raises(dt):
    with pytest.raises(ValueError, match="dt must be"):
        rob("always(x >= 0)", dt=dt, x=[1.0, 2.0])


def test_bound_not_multiple_of_dt_and_too_short_trace_raise():
    with pytest.raises(ValueError, match="multiple of the sampling period"):
        rob("eventually[0:0.25](x >= 0)", dt=0.1, x=[1.0, 2.0])
    with pytest.raises(ValueError, match="too short"):
        rob("eventually[5:6](x >= 0)", x=[1.0, 2.0, 3.0])


def test_scoring_prints_nothing(capfd):
    specs = [Spec("phi1", "always(x >= 0)", ("x",)), Spec("phi2", "eventually[0:0.2](x > 1)", ("x",))]
    score_matrix(specs, [{"x": np.linspace(0, 2, 50)}, {"x": [1.0]}], dt=0.1)
    with pytest.raises(ValueError):
        Spec("phi3", "always(undeclared >= 0)", ("x",))
    assert capfd.readouterr() == ("", "")


def test_fresh_import_is_silent_and_leaves_logging_alone():
    script = textwrap.dedent("""
        import logging
        from peg_utils.stl import Spec
        assert Spec("phi1", "always(x >= 1)", ("x",)).robustness({"x": [1.0, 2.0]}) == 0.0
        try:
            Spec("bad", "always(y >= 1)", ("x",))
        except ValueError:
            pass
        assert not logging.getLogger().handlers, "rtamt's logging.warning installed a handler"
    """)
    out = subprocess.run([sys.executable, "-W", "default", "-c", script], capture_output=True, text=True)
    assert (out.returncode, out.stdout, out.stderr) == (0, "", "")


# --- score matrix Z (eq. 1) ---------------------------------------------------------------------


def test_score_matrix_shape_index_columns():
    specs = [Spec("phi1", "always(x >= 0)", ("x",)), Spec("phi2", "eventually(x >= 3)", ("x",))]
    demos = [{"x": [1.0, 2.0, 4.0]}, {"x": [-1.0, 0.5]}, pd.DataFrame({"x": [2.0]})]
    Z = score_matrix(specs, demos)
    assert Z.shape == (3, 2) and list(Z.columns) == ["phi1", "phi2"] and list(Z.index) == [0, 1, 2]
    assert Z.dtypes.eq(float).all()
    np.testing.assert_array_equal(Z.to_numpy(), [[1.0, 1.0], [-1.0, -2.5], [2.0, -1.0]])
    named = score_matrix(specs, demos, names=["a", "b", "c"])
    assert list(named.index) == ["a", "b", "c"]


@pytest.mark.parametrize(
    ("specs", "demos", "names", "match"),
    [([], [{"x": [1.0]}], None, "non-empty sequence of Spec"),
     (["always(x >= 0)"], [{"x": [1.0]}], None, "Spec"),
     ([Spec("p", "always(x >= 0)", ("x",))] * 2, [{"x": [1.0]}], None, "unique"),
     ([Spec("p", "always(x >= 0)", ("x",))], {"x": [1.0]}, None, "wrap a single trace"),
     ([Spec("p", "always(x >= 0)", ("x",))], [], None, "empty"),
     ([Spec("p", "always(x >= 0)", ("x",))], [{"x": [1.0]}], ["a", "b"], "one per demo"),
     ([Spec("p", "always(x >= 0)", ("x",))], [{"x": [1.0]}, {"y": [1.0]}], "ab", "demo 'b'.*'x' is missing")],
)
def test_score_matrix_bad_input_raises(specs, demos, names, match):
    with pytest.raises(ValueError, match=match):
        score_matrix(specs, demos, names=names)


# --- tanh normalisation -------------------------------------------------------------------------


def test_normalize_dataframe_keeps_labels_and_per_column_scale():
    Z = pd.DataFrame([[1.0, -2.0], [0.0, 4.0]], index=["d1", "d2"], columns=["phi1", "phi2"])
    out = normalize(Z)
    assert isinstance(out, pd.DataFrame) and out.index.equals(Z.index) and out.columns.equals(Z.columns)
    np.testing.assert_allclose(out.to_numpy(), np.tanh(Z.to_numpy()))
    expected = np.tanh(Z.to_numpy() / [1.0, 2.0])
    np.testing.assert_allclose(normalize(Z, scale={"phi2": 2.0, "phi1": 1.0}).to_numpy(), expected)
    np.testing.assert_allclose(normalize(Z, scale=[1.0, 2.0]).to_numpy(), expected)
    pd.testing.assert_frame_equal(normalize(Z, method="none"), Z)


def test_normalize_ndarray_stays_ndarray():
    Z = np.array([[1.0, -2.0], [0.5, 4.0]])
    out = normalize(Z, scale=0.5)
    assert isinstance(out, np.ndarray)
    np.testing.assert_allclose(out, np.tanh(2 * Z))
    np.testing.assert_allclose(normalize(Z, scale=(1.0, 4.0)), np.tanh(Z / [1.0, 4.0]))
    np.testing.assert_allclose(normalize(Z), np.tanh(Z))  # the default scale is 1
    assert (np.argsort(normalize(Z), axis=0) == np.argsort(Z, axis=0)).all()  # order within a spec is kept


def test_normalize_std_is_the_clis_scale_std():
    """``normalize(Z, "std")`` is tanh of each column over its standard deviation (ddof 0), what the CLI's
    ``--normalize tanh --scale std`` computes with `parse_scale`: a unit change of a column is undone."""
    Z = pd.DataFrame({"dist_m": [1500.0, 900.0, 2500.0], "dist_km": [1.2, 0.4, 2.0]}, index=["a", "b", "c"])
    out = normalize(Z, "std")
    assert out.index.equals(Z.index) and out.columns.equals(Z.columns)
    np.testing.assert_allclose(out.to_numpy(), np.tanh(Z.to_numpy() / Z.to_numpy().std(axis=0)))
    pd.testing.assert_frame_equal(normalize(Z, "tanh", scale="std"), out)
    cli = parse_scale("std", list(Z.columns), Z.to_numpy(), "tanh")
    np.testing.assert_allclose(normalize(Z.to_numpy(), "tanh", [cli[s] for s in Z.columns]), out.to_numpy())
    np.testing.assert_allclose(normalize(Z.assign(dist_m=Z.dist_m / 1000), "std"), out)


@pytest.mark.parametrize(
    ("Z", "kwargs", "match"),
    [(np.ones((2, 2)), {"method": "softmax"}, "unknown normalisation method"),
     (np.ones((2, 2)), {"scale": 0.0}, "positive and finite"),
     (np.ones((2, 2)), {"scale": -1.0}, "positive and finite"),
     (np.ones((2, 2)), {"scale": np.nan}, "positive and finite"),
     (np.ones((2, 2)), {"scale": np.inf}, "positive and finite"),
     (np.ones((2, 2)), {"scale": [1.0, 2.0, 3.0]}, "one value per column"),
     (np.ones((2, 2)), {"scale": {"a": 1.0}}, "needs a DataFrame"),
     (pd.DataFrame({"a": [1.0], "b": [2.0]}), {"scale": {"a": 1.0}}, "must match the columns"),
     (np.ones((2, 2)), {"scale": "big"}, "scale must be a number"),
     (np.ones((2, 2)), {"method": "std", "scale": 2.0}, "sets the scales itself"),
     (pd.DataFrame({"a": [1.0, 2.0], "b": [3.0, 3.0]}), {"method": "std"}, r"column\(s\) \['b'\] are constant"),
     (np.array([[1.0, 2.0], [1.0, 2.0]]), {"scale": "std"}, r"column\(s\) \[0, 1\] are constant"),
     (np.array([[1.0, np.nan], [2.0, 3.0]]), {}, r"NaN or inf in column\(s\) \[1\]"),
     (pd.DataFrame({"a": [np.inf], "b": [0.0]}), {"method": "none"}, r"NaN or inf in column\(s\) \['a'\]"),
     (np.array([["x", "1"]]), {}, "numbers only")],
)
def test_normalize_bad_input_raises(Z, kwargs, match):
    with pytest.raises(ValueError, match=match):
        normalize(Z, **kwargs)

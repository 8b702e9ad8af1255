"""The declarative parameter constraints (romkit._param_validation via romkit.utils)."""

import re

import numpy as np
import pytest

from romkit.sampling import latin_hypercube
from romkit.stability import SVMBoundary, dmd_stability
from romkit.utils import (
    Interval,
    Options,
    check_positive,
    check_random_state,
    check_scalar,
    validate_params,
)
from romkit.validation import bootstrap_median_ci


@pytest.mark.parametrize(
    ("constraint", "good", "expected"),
    [
        (Interval(int, 2, 255), 2, 2),
        (Interval(int, 2, 255), np.int64(255), 255),
        (Interval(int, 1, None, integral_floats=True), 3.0, 3),
        (Interval(float, 0, None, closed="neither"), 1, 1.0),
        (Interval(float, 0, None, closed="left"), 0.0, 0.0),
        (Interval(float, 0, np.inf), np.inf, np.inf),
        (Interval(float, 0, 1), np.array(0.5), 0.5),
        (Options(("rbf", "linear")), "linear", "linear"),
        ("boolean", np.bool_(True), True),
        (None, None, None),
    ],
)
def test_accepts_and_converts(constraint, good, expected):
    out = check_scalar(good, "p", constraint)
    assert out == expected
    assert type(out) is type(expected)


@pytest.mark.parametrize(
    ("constraint", "bad", "rule"),
    [
        (Interval(int, 2, 255), 511, "an int in the range [2, 255]"),
        (Interval(int, 2, 255), 3.0, "an int in the range [2, 255]"),
        (Interval(int, 2, 255), True, "an int in the range [2, 255]"),
        (Interval(int, 1, None, integral_floats=True), 2.5, "an int in the range [1, inf)"),
        (Interval(float, 0, None, closed="neither"), 0, "a float in the range (0, inf)"),
        (Interval(float, 0, None, closed="neither"), np.inf, "a float in the range (0, inf)"),
        (Interval(float, 0, None, closed="neither"), np.nan, "a float in the range (0, inf)"),
        (Interval(float, 0, None, closed="neither"), "1.5", "a float in the range (0, inf)"),
        (Interval(float, 0, 1, closed="right"), 0.0, "a float in the range (0, 1]"),
        (Options(("rbf", "linear")), "poly", "a str among {'linear', 'rbf'}"),
        (Options((0, 1)), True, "a value among {0, 1}"),
        ("boolean", 1, "a bool"),
    ],
)
def test_rejects_with_rule_and_value(constraint, bad, rule):
    with pytest.raises(ValueError) as err:
        check_scalar(bad, "max_bins", constraint, owner="Model")
    msg = str(err.value)
    assert msg.startswith("The `max_bins` parameter of Model must be ")
    assert rule in msg
    assert msg.endswith(f"; got {bad!r}.")


def test_any_of_several_constraints():
    rule = [Options(("auto",)), Interval(float, 0, None, closed="neither")]
    assert check_scalar("auto", "gamma", rule) == "auto"
    assert check_scalar(2, "gamma", rule) == 2.0
    with pytest.raises(ValueError, match=r"must be a str among \{'auto'\} or a float in the range"):
        check_scalar(-1.0, "gamma", rule)


def test_validate_params_table_converts_and_passes_unknown_names():
    table = {"n": [Interval(int, 1, None)], "tol": [Interval(float, 0, None, closed="neither")]}
    out = validate_params({"n": np.int32(4), "tol": 1, "other": [1, 2]}, table, owner="f")
    assert out == {"n": 4, "tol": 1.0, "other": [1, 2]}
    assert type(out["n"]) is int and type(out["tol"]) is float
    with pytest.raises(ValueError, match=r"The `n` parameter of f must be an int in the range"):
        validate_params({"n": 0, "tol": 1.0}, table, owner="f")


def test_check_positive_wrapper_keeps_its_contract():
    assert check_positive(np.float32(2.5), "dt") == 2.5
    assert check_positive(0, "ridge", strict=False) == 0.0
    with pytest.raises(ValueError, match=re.escape("`dt` must be a float in the range (0, inf)")):
        check_positive(0.0, "dt")
    with pytest.raises(ValueError, match="`dt`"):
        check_positive("abc", "dt")


@pytest.mark.parametrize("bad", [1.5, "0", -1, True, [1, 2]])
def test_random_state_rejects_non_seeds(bad):
    with pytest.raises(ValueError, match="`random_state` must be None, an int >= 0"):
        check_random_state(bad)


def test_random_state_generators():
    g = np.random.default_rng(3)
    assert check_random_state(g) is g
    assert check_random_state(7).random() == np.random.default_rng(7).random()
    assert isinstance(check_random_state(None), np.random.Generator)


def test_bad_constraint_definitions_are_caught():
    with pytest.raises(ValueError, match="`kind`"):
        Interval(complex, 0, 1)
    with pytest.raises(ValueError, match="low"):
        Interval(float, 2, 1)
    with pytest.raises(TypeError, match="Unknown parameter constraint"):
        check_scalar(1, "x", "positive")


# callers of the table: the messages name the owner, the parameter and the value
def test_callers_use_the_table():
    with pytest.raises(ValueError, match=r"The `random_state` parameter of bootstrap_median_ci"):
        bootstrap_median_ci([1.0, 2.0, 3.0], random_state=0.5)
    with pytest.raises(ValueError, match=r"The `level` parameter of bootstrap_median_ci"):
        bootstrap_median_ci([1.0, 2.0, 3.0], level=1.0)
    with pytest.raises(ValueError, match="`random_state` must be None, an int >= 0"):
        latin_hypercube(4, [[0, 1]], random_state=2.5)
    with pytest.raises(ValueError, match="`n` must be an int in the range"):
        latin_hypercube(2.0, [[0, 1]])
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    with pytest.raises(ValueError, match="The `kernel` parameter of SVMBoundary"):
        SVMBoundary(kernel="poly").fit(X, [0, 0, 1, 1])
    with pytest.raises(ValueError, match="The `gamma` parameter of SVMBoundary"):
        SVMBoundary(gamma="1").fit(X, [0, 0, 1, 1])
    with pytest.raises(ValueError, match="The `svd_rank` parameter of dmd_stability"):
        dmd_stability(np.ones((10, 2)), 0.1, svd_rank=1.0)

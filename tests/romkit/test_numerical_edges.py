"""Silent numerical failures (issue 14 sec. 3): each gives a right result or a clear error."""

import re

import numpy as np
import pytest

import romkit
from romkit.sampling import halton, latin_hypercube, scale_from_bounds, scale_to_bounds
from romkit.stability import SVMBoundary, arma_stability
from romkit.validation import bootstrap_median_ci, leave_one_out

BIG = 1.7e308


# ------------------------------------------------------- overflow near float max
def test_bootstrap_median_ci_near_the_float_maximum():
    e = np.array([1.7, 1.6, 1.75, 1.5, 1.65])
    ref = bootstrap_median_ci(e)
    big = bootstrap_median_ci(e * 1e308)
    for col in ("median", "lower", "upper"):
        assert np.isfinite(big[col]).all()
        np.testing.assert_allclose(big[col], ref[col] * 1e308, rtol=1e-15)
    mixed = bootstrap_median_ci(np.array([-BIG, 1.6e308, -1.75e308, 1.5e308]))
    assert np.isfinite(mixed[["median", "lower", "upper"]].to_numpy()).all()
    assert mixed["median"].iloc[0] == pytest.approx(-0.1e308)  # (-1.7 + 1.5) / 2


def test_bootstrap_median_ci_ordinary_values_unchanged():
    """The overflow path is taken only near the float maximum (same numbers otherwise)."""
    e = np.random.default_rng(1).lognormal(size=30)
    out = bootstrap_median_ci(e, n_resamples=500)
    rng = np.random.default_rng(0)
    idx = rng.integers(0, e.size, size=(500, e.size))
    lo, hi = np.quantile(np.median(e[idx], axis=1), [0.025, 0.975])
    assert (out["lower"].iloc[0], out["upper"].iloc[0]) == (lo, hi)
    assert out["median"].iloc[0] == np.median(e)


@pytest.mark.parametrize("sampler", [latin_hypercube, halton])
def test_designs_with_bounds_near_the_float_maximum_are_finite_and_inside(sampler):
    X = sampler(50, [[-BIG, BIG], [0.0, 1.0]])
    assert np.isfinite(X).all()
    assert X[:, 0].min() >= -BIG and X[:, 0].max() <= BIG
    assert X[:, 0].min() < -0.5 * BIG and X[:, 0].max() > 0.5 * BIG  # spread over the box
    U = scale_from_bounds(X, [[-BIG, BIG], [0.0, 1.0]])
    assert np.isfinite(U).all() and U.min() >= 0.0 and U.max() <= 1.0
    np.testing.assert_allclose(scale_to_bounds(U, [[-BIG, BIG], [0.0, 1.0]]), X, rtol=1e-12)


def test_svm_boundary_with_bounds_near_the_float_maximum():
    rng = np.random.default_rng(0)
    Z = rng.uniform(-1.0, 1.0, (60, 2))
    labels = (np.hypot(*Z.T) > 0.6).astype(int)
    unit = SVMBoundary(bounds=[[-1, 1], [-1, 1]]).fit(Z, labels)
    huge = SVMBoundary(bounds=[[-1e308, 1e308], [-1e308, 1e308]]).fit(Z * 1e308, labels)
    assert huge.training_errors_ == unit.training_errors_ == 0
    np.testing.assert_array_equal(huge.predict(Z * 1e308), labels)  # was all 0
    np.testing.assert_allclose(
        huge.decision_function(Z * 1e308), unit.decision_function(Z), rtol=1e-9, atol=1e-9
    )
    pts = huge.boundary_points(n=15)
    assert np.isfinite(pts).all()
    np.testing.assert_allclose(pts / 1e308, unit.boundary_points(n=15), atol=1e-6)


# ----------------------------------------------------------------- underflow
@pytest.mark.parametrize("scale", [1e-300, 1e200, 1e300])
def test_arma_response_of_extreme_magnitude(scale):
    """Underflowing squares gave 'y is constant'; overflowing ones a bogus verdict."""
    t = np.arange(400) * 0.01
    y = np.exp(-0.3 * t) * np.sin(2 * np.pi * 2.0 * t)
    ref = arma_stability(y, 0.01)
    out = arma_stability(y * scale, 0.01)
    assert out.stable == ref.stable
    np.testing.assert_allclose(out.margin, ref.margin, rtol=1e-4)
    np.testing.assert_allclose(out.critical_frequency_hz, ref.critical_frequency_hz, rtol=1e-4)
    with pytest.raises(ValueError, match="`y` is constant"):
        arma_stability(np.full(100, scale), 0.01)


# ------------------------------------------------------ NaN from an estimator
class _NaNAt(romkit.Kriging):
    """A regressor whose prediction is NaN (as a singular fit would give)."""

    def predict(self, X, return_std=False):
        return np.full(np.asarray(X).shape[0], np.nan)


def test_leave_one_out_refuses_nan_predictions():
    X = np.linspace(0.0, 1.0, 8)[:, None]
    y = np.sin(5 * X[:, 0])
    with pytest.raises(ValueError, match=r"_NaNAt returned NaN or infinite leave-one-out"):
        leave_one_out(_NaNAt(), X, y, method="refit")

    class NaNClosedForm(romkit.Kriging):
        def loo_predict(self):
            out = super().loo_predict()
            out[3] = np.nan
            return out

    with pytest.raises(ValueError, match=r"first left-out rows \[3\]"):
        leave_one_out(NaNClosedForm(), X, y)


# -------------------------------------------- strings and non-integer seeds
@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: latin_hypercube(3, [["a", 1.0]]), "`bounds`"),
        (lambda: bootstrap_median_ci(["0.1", "x"]), "`errors['error']`"),
        (lambda: leave_one_out(romkit.Kriging(), [["a"]] * 4, [1.0] * 4), "`X`"),
        (lambda: SVMBoundary().fit([[0.0], [1.0]], ["0", "z"]), "`labels`"),
        (lambda: SVMBoundary(C="big").fit([[0.0], [1.0]], [0, 1]), "`C`"),
        (lambda: arma_stability(["a"] * 40, 0.1), "`y`"),
        (lambda: arma_stability(np.ones(40), "0.1"), "`dt`"),
    ],
)
def test_strings_in_numeric_inputs_name_the_argument(call, name):
    with pytest.raises(ValueError, match=re.escape(name)):
        call()


@pytest.mark.parametrize("seed", [1.5, "3", -1, [0.5]])
def test_non_integer_random_state_names_the_argument(seed):
    for call in (
        lambda: latin_hypercube(4, [[0, 1]], random_state=seed),
        lambda: halton(4, [[0, 1]], random_state=seed),
        lambda: bootstrap_median_ci([1.0, 2.0, 3.0], random_state=seed),
    ):
        with pytest.raises(ValueError, match="`random_state`.* must be None, an int >= 0"):
            call()

import concurrent.futures as cf

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.linear_model import LinearRegression

from romkit.validation import (
    bootstrap_median_ci,
    leave_one_out,
    mae_peak_to_peak,
    normalized_l2_error,
    relative_error,
    relative_error_percent,
)


class OLSWithLOO(RegressorMixin, BaseEstimator):
    """Least squares with the hat-matrix closed-form LOO (test helper)."""

    def fit(self, X, y):
        self.F_ = np.column_stack([np.ones(len(X)), X])
        self.coef_, *_ = np.linalg.lstsq(self.F_, y, rcond=None)
        self.y_ = np.asarray(y, dtype=float)
        return self

    def predict(self, X):
        return np.column_stack([np.ones(len(X)), X]) @ self.coef_

    def loo_predict(self):
        H = self.F_ @ np.linalg.pinv(self.F_)
        r = self.y_ - H @ self.y_
        h = np.diag(H).reshape((-1,) + (1,) * (self.y_.ndim - 1))
        return self.y_ - r / (1 - h)


def _data(n=20, m=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    y = X @ rng.normal(size=(2, m)) + 0.1 * rng.normal(size=(n, m))
    return X, y


def test_closed_form_equals_refit():
    X, y = _data()
    closed = leave_one_out(OLSWithLOO(), X, y)
    refit = leave_one_out(OLSWithLOO(), X, y, method="refit")
    assert closed.method == "closed_form"
    assert refit.method == "refit"
    np.testing.assert_allclose(closed.predictions, refit.predictions, atol=1e-10)
    np.testing.assert_allclose(closed.residuals, closed.predictions - y)


def test_refit_without_loo_predict_and_parallel_executor():
    X, y = _data(n=12, m=1)
    y = y[:, 0]
    res = leave_one_out(LinearRegression(), X, y)
    assert res.method == "refit" and res.predictions.shape == y.shape
    manual = []
    for i in range(len(y)):
        m = np.arange(len(y)) != i
        manual.append(LinearRegression().fit(X[m], y[m]).predict(X[i : i + 1])[0])
    np.testing.assert_allclose(res.predictions, manual)
    ticks = []
    with cf.ThreadPoolExecutor(2) as ex:
        par = leave_one_out(LinearRegression(), X, y, executor=ex, progress=ticks.append)
    np.testing.assert_allclose(par.predictions, manual)
    assert len(ticks) == len(y)


class _CountingOLS(LinearRegression):
    """LinearRegression that counts its fits (test helper; no loo_predict)."""

    fits = 0

    def fit(self, X, y):
        type(self).fits += 1
        return super().fit(X, y)


def test_auto_refit_fits_exactly_n_models():
    X, y = _data(n=9, m=1)
    _CountingOLS.fits = 0
    res = leave_one_out(_CountingOLS(), X, y[:, 0])
    assert res.method == "refit"
    assert _CountingOLS.fits == 9  # no extra fit on all samples before falling back


def test_leave_one_out_bad_input():
    X, y = _data()
    with pytest.raises(ValueError, match="same number of rows"):
        leave_one_out(LinearRegression(), X[:-1], y)
    with pytest.raises(ValueError, match="`method`"):
        leave_one_out(LinearRegression(), X, y, method="magic")
    with pytest.raises(ValueError, match="loo_predict"):
        leave_one_out(LinearRegression(), X, y, method="closed_form")
    with pytest.raises(ValueError, match="`X`"):
        leave_one_out(LinearRegression(), np.full_like(X, np.nan), y)


def test_metrics_known_values():
    y0 = np.array([[3.0, 4.0], [1.0, 0.0]])
    y1 = np.array([[3.0, 5.0], [1.0, 1.0]])
    np.testing.assert_allclose(normalized_l2_error(y0, y1), [1 / 5, 1.0])
    np.testing.assert_allclose(relative_error_percent(y0, y1), [20.0, 100.0])
    np.testing.assert_allclose(normalized_l2_error(y0, y1, reference=2.0), [0.5, 0.5])
    q0, q1 = np.array([2.0, -4.0]), np.array([2.5, -3.0])
    np.testing.assert_allclose(relative_error(q0, q1), [0.25, 0.25])
    t = np.linspace(0, 1, 101)
    ref = np.sin(2 * np.pi * t)
    np.testing.assert_allclose(mae_peak_to_peak(ref, ref + 0.1), 0.1 / np.ptp(ref))


def test_metrics_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        normalized_l2_error(np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="undefined"):
        relative_error(np.array([0.0, 1.0]), np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="peak-to-peak"):
        mae_peak_to_peak(np.ones(5), np.zeros(5))
    with pytest.raises(ValueError, match="`y_pred`"):
        normalized_l2_error(np.ones(3), np.array([1.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match="`reference`"):
        relative_error(np.ones(2), np.ones(2), reference=0.0)


def test_bootstrap_table_shape_and_seed():
    rng = np.random.default_rng(0)
    errs = {"l2": rng.exponential(size=40), "force": rng.exponential(size=40)}
    t = bootstrap_median_ci(errs, random_state=1)
    assert list(t.columns) == ["metric", "n", "median", "lower", "upper"]
    assert list(t.metric) == ["l2", "force"]
    assert np.all(t.lower <= t["median"]) and np.all(t["median"] <= t.upper)
    pd.testing.assert_frame_equal(t, bootstrap_median_ci(pd.DataFrame(errs), random_state=1))
    assert not t.equals(bootstrap_median_ci(errs, random_state=2))
    single = bootstrap_median_ci(errs["l2"], n_resamples=500)
    assert single.metric.tolist() == ["error"] and single["n"].iloc[0] == 40


def test_bootstrap_covers_true_median_at_nominal_rate():
    # exponential(1): true median ln 2; percentile bootstrap, n = 61
    rng = np.random.default_rng(123)
    reps, n = 300, 61
    hits = 0
    for _ in range(reps):
        e = rng.exponential(size=n)
        row = bootstrap_median_ci(e, n_resamples=1000, random_state=rng).iloc[0]
        hits += row.lower <= np.log(2) <= row.upper
    coverage = hits / reps
    assert 0.90 <= coverage <= 0.99, coverage
    # a 50% interval covers far less often
    hits50 = 0
    for _ in range(100):
        e = rng.exponential(size=n)
        row = bootstrap_median_ci(e, n_resamples=500, level=0.5, random_state=rng).iloc[0]
        hits50 += row.lower <= np.log(2) <= row.upper
    assert 0.3 <= hits50 / 100 <= 0.7


def test_bootstrap_bad_input():
    with pytest.raises(ValueError, match="level"):
        bootstrap_median_ci(np.ones(5), level=1.5)
    with pytest.raises(ValueError, match="n_resamples"):
        bootstrap_median_ci(np.ones(5), n_resamples=0)
    with pytest.raises(ValueError, match="errors"):
        bootstrap_median_ci({"a": [1.0, np.nan, 2.0]})
    with pytest.raises(ValueError, match="empty"):
        bootstrap_median_ci({})

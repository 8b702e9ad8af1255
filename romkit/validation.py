"""Leave-one-out cross-validation, error metrics and bootstrap confidence intervals.

The dissertation validates every surrogate by leave-one-out (LOO): each sample
is removed, the model is rebuilt on the others and evaluated at the removed
point (Sec. 2.3.3, 6.2). Error metrics are then summarized by the median and a
95 % bootstrap confidence interval of the median, with a number of resamples
equal to 100 times the number of samples (Sec. 2.3.3; Table 4.2 used 1000 times),
as in Tables 4.2 and 6.4.

Functions
---------
leave_one_out
    Closed form when the estimator offers ``loo_predict`` (e.g. Kriging,
    hyperparameters held fixed), otherwise refits (in parallel through any
    :class:`concurrent.futures.Executor`).
normalized_l2_error, relative_error_percent, relative_error, mae_peak_to_peak
    Error metrics of fields and integrated quantities.
bootstrap_median_ci
    Median and bootstrap CI per metric, as a DataFrame shaped like Table 4.2.
interval_coverage, calibration_report
    How often the Gaussian intervals ``mean +- z std`` of a surrogate with a
    predictive standard deviation contain the truth, on leave-one-out and on
    test data.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.base import clone

from romkit.utils import (
    Interval,
    check_array,
    check_callable,
    check_estimator,
    check_executor,
    check_random_state,
    check_scalar,
    executor_map,
)

__all__ = [
    "LeaveOneOutResult",
    "bootstrap_median_ci",
    "calibration_report",
    "interval_coverage",
    "leave_one_out",
    "mae_peak_to_peak",
    "normalized_l2_error",
    "relative_error",
    "relative_error_percent",
]


# --------------------------------------------------------------------------
# leave-one-out
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class LeaveOneOutResult:
    """Leave-one-out predictions.

    Attributes
    ----------
    predictions : ndarray
        Prediction at each sample by the model built without it; same shape as
        ``y``.
    y : ndarray
        The reference values (the ``y`` passed in).
    method : str
        ``"closed_form"`` (estimator's ``loo_predict``, hyperparameters held
        fixed) or ``"refit"`` (one refit per sample, hyperparameters re-estimated
        if the estimator does so).
    """

    predictions: np.ndarray
    y: np.ndarray
    method: str

    @property
    def residuals(self) -> np.ndarray:
        """``predictions - y``."""
        return self.predictions - self.y


def _fit_predict_left_out(task):
    """Refit a clone without sample ``i`` and predict at it (picklable task)."""
    estimator, X, y, i = task
    mask = np.ones(X.shape[0], dtype=bool)
    mask[i] = False
    model = clone(estimator).fit(X[mask], y[mask])
    return np.asarray(model.predict(X[i : i + 1]), dtype=float).reshape(y[i : i + 1].shape)[0]


def leave_one_out(
    estimator,
    X,
    y,
    *,
    method: str = "auto",
    executor: Executor | None = None,
    progress=None,
) -> LeaveOneOutResult:
    """Leave-one-out predictions of ``estimator`` on ``(X, y)``.

    Parameters
    ----------
    estimator : estimator
        An unfitted scikit-learn style regressor (it is cloned, never modified).
    X : array_like of shape (n_samples, n_features)
    y : array_like of shape (n_samples,) or (n_samples, n_outputs)
        Outputs; for a :class:`romkit.PODSurrogate` one field per row.
    method : {"auto", "closed_form", "refit"}, default "auto"
        ``"closed_form"`` fits once and calls the fitted estimator's
        ``loo_predict()`` (for Kriging: Dubrule's formula, theta held fixed at
        the value fitted on all samples); ``"refit"`` fits ``n_samples`` clones,
        each without one sample (hyperparameters are re-estimated each time if
        the estimator optimizes them); ``"auto"`` uses the closed form when the
        estimator has ``loo_predict`` and refits otherwise (without a wasted
        fit on all samples).
    executor : concurrent.futures.Executor, optional
        Runs the refits (ignored by the closed form). ``None`` runs serially.
        Process and Dask executors need a picklable estimator.
    progress : callable, optional
        ``progress(1)`` after each finished refit (e.g. ``tqdm.update``).

    Returns
    -------
    LeaveOneOutResult
    """
    check_estimator(estimator, "estimator", methods=("fit", "predict"))
    check_executor(executor)
    check_callable(progress, "progress")
    X = check_array(X, "X", ndim=2, min_rows=3)
    y = check_array(y, "y", ndim=(1, 2), min_rows=3)
    if X.shape[0] != y.shape[0]:
        raise ValueError(
            f"`X` and `y` must have the same number of rows; got {X.shape[0]} and {y.shape[0]}."
        )
    if method not in ("auto", "closed_form", "refit"):
        raise ValueError(f"`method` must be one of 'auto', 'closed_form', 'refit'; got {method!r}.")
    # "auto" checks the unfitted estimator first (``loo_predict`` is a method, or an
    # ``available_if`` property that looks at the unfitted regressor), so an estimator
    # without it is not fitted once on all samples for nothing
    if method == "closed_form" or (method == "auto" and hasattr(estimator, "loo_predict")):
        fitted = clone(estimator).fit(X, y)
        if hasattr(fitted, "loo_predict"):
            pred = np.asarray(fitted.loo_predict(), dtype=float).reshape(y.shape)
            _check_finite_predictions(pred, estimator, "closed form")
            return LeaveOneOutResult(predictions=pred, y=y, method="closed_form")
        if method == "closed_form":
            raise ValueError(
                f"`method`='closed_form' needs an estimator with loo_predict; "
                f"{type(estimator).__name__} has none. Use method='refit' or 'auto'."
            )
    tasks = [(estimator, X, y, i) for i in range(X.shape[0])]
    rows = executor_map(_fit_predict_left_out, tasks, executor, progress=progress)
    pred = np.stack(rows).reshape(y.shape)
    _check_finite_predictions(pred, estimator, "refits")
    return LeaveOneOutResult(predictions=pred, y=y, method="refit")


def _check_finite_predictions(pred: np.ndarray, estimator, how: str) -> None:
    """No silent NaN: a leave-one-out prediction that is NaN or infinite is an error."""
    bad = ~np.isfinite(pred)
    if bad.any():
        rows = np.flatnonzero(bad.reshape(pred.shape[0], -1).any(axis=1))
        raise ValueError(
            f"{type(estimator).__name__} returned NaN or infinite leave-one-out predictions "
            f"({how}) for {rows.size} of {pred.shape[0]} samples (first left-out rows "
            f"{rows[:5].tolist()}); the error metrics would be NaN. Check the estimator on "
            "those samples (e.g. a singular fit without them)."
        )


# --------------------------------------------------------------------------
# error metrics
# --------------------------------------------------------------------------
def _pair(y_true, y_pred):
    y_true = check_array(y_true, "y_true", ndim=(1, 2))
    y_pred = check_array(y_pred, "y_pred", ndim=(1, 2))
    if y_true.shape != y_pred.shape:
        raise ValueError(
            f"`y_true` and `y_pred` must have the same shape; got {y_true.shape} and "
            f"{y_pred.shape}."
        )
    return y_true, y_pred


_REF_HINT = " Normalize by a reference value instead (`reference=`)."


def _nonzero(den, what, hint=_REF_HINT):
    bad = np.flatnonzero(np.ravel(den) == 0)
    if bad.size:
        raise ValueError(
            f"`y_true` has zero {what} at {bad.size} position(s) (first flat index {bad[0]}); "
            f"the relative error is undefined there.{hint}"
        )


def normalized_l2_error(y_true, y_pred, *, reference=None) -> np.ndarray:
    """Compute the normalized L2 norm of a field error, one value per row.

    ``e = ||p_pred - p_true||_2 / ||p_true||_2`` (the "Normalized L2-Norm" of
    Table 4.2: the error of the predicted surface pressure normalized by the
    value at the validation point).

    Parameters
    ----------
    y_true, y_pred : array_like of shape (n, n_points) or (n_points,)
    reference : float or array_like of shape (n,), optional
        Denominator instead of ``||p_true||_2`` (e.g. ``q_ref * sqrt(n_points)``).

    Returns
    -------
    ndarray of shape (n,) (a 0-d array for 1-D input)
    """
    y_true, y_pred = _pair(y_true, y_pred)
    diff = _difference(y_pred, y_true)
    return _ratio(_row_norm(diff), _row_norm(y_true), "L2 norm", reference)


def relative_error_percent(y_true, y_pred) -> np.ndarray:
    """Percent relative error RE of Sec. 5.1, one value per row.

    ``RE = ||y_1 - y_0||_2 / ||y_0||_2 * 100`` with ``y_0 = y_true`` the
    reference (e.g. CFD) signal and ``y_1 = y_pred`` the approximation.

    Parameters
    ----------
    y_true, y_pred : array_like of shape (n, n_steps) or (n_steps,)

    Returns
    -------
    ndarray of shape (n,) (a 0-d array for 1-D input)
    """
    y_true, y_pred = _pair(y_true, y_pred)
    diff = _difference(y_pred, y_true)
    return 100.0 * _ratio(_row_norm(diff), _row_norm(y_true), "L2 norm", hint="")


def relative_error(y_true, y_pred, *, reference=None) -> np.ndarray:
    """Element-wise relative error of integrated quantities.

    ``e = |q_pred - q_true| / |q_true|`` (applied force, moment and
    generalized force errors of Tables 4.2 and 6.4, "normalized by the values
    associated with the validation point").

    Parameters
    ----------
    y_true, y_pred : array_like of shape (n, n_quantities) or (n,)
    reference : float or array_like broadcastable to ``y_true``, optional
        Denominator instead of ``|q_true|`` (e.g. a reference force).

    Returns
    -------
    ndarray, same shape as ``y_true``

    Raises
    ------
    ValueError
        If a denominator is zero (no silent inf/NaN).
    """
    y_true, y_pred = _pair(y_true, y_pred)
    return _ratio(np.abs(_difference(y_pred, y_true)), np.abs(y_true), "value", reference)


def mae_peak_to_peak(y_true, y_pred) -> np.ndarray:
    """Mean absolute error normalized by the reference peak-to-peak amplitude (Sec. 6.3.2).

    ``e = mean(|y_pred - y_true|) / (max(y_true) - min(y_true))`` along the last
    axis (time), the relative error of the dynamic-model comparisons of
    Figs. 6.18-6.26.

    Parameters
    ----------
    y_true, y_pred : array_like of shape (n, n_steps) or (n_steps,)

    Returns
    -------
    ndarray of shape (n,) (a 0-d array for 1-D input)
    """
    y_true, y_pred = _pair(y_true, y_pred)
    return _ratio(
        np.mean(np.abs(_difference(y_pred, y_true)), axis=-1),
        np.ptp(y_true, axis=-1),
        "peak-to-peak amplitude",
        hint="",
    )


def _row_norm(a: np.ndarray) -> np.ndarray:
    """L2 norm along the last axis, without overflow or underflow.

    ``np.linalg.norm`` squares the entries: rows near 1e160 overflow to inf and
    rows near 1e-160 underflow to zero. Those rows (only those, so that other
    results stay bit-identical) are recomputed scaled by their largest entry.
    """
    with np.errstate(over="ignore", under="ignore"):  # such rows are redone below
        n = np.linalg.norm(a, axis=-1)
    redo = ~((n > 1e-150) & (n < 1e150)) & np.any(a != 0, axis=-1)
    if np.any(redo):
        s = np.max(np.abs(a), axis=-1, keepdims=True)
        s = np.where(s > 0, s, 1.0)
        scaled = s[..., 0] * np.linalg.norm(a / s, axis=-1)
        n = np.where(redo, scaled, n)
    return n


def _difference(y_pred, y_true) -> np.ndarray:
    """``y_pred - y_true``, or an error naming both when the difference overflows."""
    with np.errstate(over="ignore", invalid="ignore"):
        d = y_pred - y_true
    if np.all(np.isfinite(d)):
        return d
    raise ValueError(
        "`y_pred - y_true` overflows the float range (values near 1.8e308 of opposite "
        "sign); rescale both arrays by a common factor first."
    )


def _ratio(num, den, what, reference=None, hint=_REF_HINT):
    """``num / den`` (``den`` replaced by ``|reference|`` when given), never dividing by zero."""
    if reference is not None:
        return num / _reference(reference, num.shape)
    _nonzero(den, what, hint=hint)
    return num / den


def _reference(reference, shape):
    ref = check_array(reference, "reference", ndim=(0, 1, 2))
    if np.any(ref <= 0):
        bad = ref[ref <= 0].ravel()[:3].tolist()
        raise ValueError(
            f"`reference` must be > 0 (a magnitude the errors are divided by); got {bad}."
        )
    try:
        return np.broadcast_to(ref, shape)
    except ValueError:
        raise ValueError(
            f"`reference` of shape {ref.shape} does not broadcast to the error shape {shape}."
        ) from None


# --------------------------------------------------------------------------
# bootstrap CI of the median
# --------------------------------------------------------------------------
def _as_metric_dict(errors) -> dict[str, np.ndarray]:
    if isinstance(errors, pd.Series):
        errors = {str(errors.name) if errors.name is not None else "error": errors.to_numpy()}
    elif isinstance(errors, pd.DataFrame):
        errors = {str(c): errors[c].to_numpy() for c in errors.columns}
    elif not isinstance(errors, dict):
        errors = {"error": errors}
    if not errors:
        raise ValueError("`errors` is empty: give at least one metric.")
    out = {}
    for name, values in errors.items():
        arr = check_array(values, f"errors[{name!r}]", ndim=1, min_rows=2)
        out[str(name)] = arr
    return out


def bootstrap_median_ci(
    errors,
    *,
    n_resamples: int | None = None,
    level: float = 0.95,
    random_state=0,
) -> pd.DataFrame:
    """Median of each error metric with a bootstrap confidence interval (Sec. 2.3.3).

    For each metric, ``n_resamples`` resamples of the errors are drawn with
    replacement, their medians computed, and the ``(1 - level)/2`` and
    ``(1 + level)/2`` percentiles of those medians taken as the interval
    (percentile bootstrap), as for Tables 4.2 and 6.4.

    Parameters
    ----------
    errors : array_like of shape (n,), dict of name -> array_like, pandas.Series or DataFrame
        One or several metrics (each column of a DataFrame is one metric).
    n_resamples : int, optional
        Number of bootstrap resamples; default ``100 * n`` (Sec. 2.3.3;
        Table 4.2 used ``1000 * n``).
    level : float in (0, 1), default 0.95
        Confidence level.
    random_state : int, numpy.random.Generator or None, default 0
        Seed of the resampling.

    Returns
    -------
    pandas.DataFrame
        Columns ``metric, n, median, lower, upper``, one row per metric.
    """
    metrics = _as_metric_dict(errors)
    owner = "bootstrap_median_ci"
    level = check_scalar(level, "level", Interval(float, 0, 1, closed="neither"), owner=owner)
    n_resamples = check_scalar(
        n_resamples, "n_resamples", [None, Interval(int, 1, None)], owner=owner
    )
    rng = check_random_state(random_state, owner=owner)
    alpha = (1.0 - level) / 2.0
    rows = []
    for name, e in metrics.items():
        n = e.size
        B = 100 * n if n_resamples is None else int(n_resamples)
        # values near the float maximum (1.7e308): the mean of the two middle values
        # and the quantile interpolation would overflow, so work on e / 2^k
        peak = float(np.max(np.abs(e)))
        k = int(np.ceil(np.log2(peak))) if peak > 1e300 else 0  # exact scaling by 2^-k
        es = np.ldexp(e, -k) if k else e
        medians = _bootstrap_medians(es, B, rng)
        lo, hi = np.quantile(medians, [alpha, 1.0 - alpha])
        med = np.median(es)
        if k:
            lo, hi, med = np.ldexp(lo, k), np.ldexp(hi, k), np.ldexp(med, k)
        med = float(med)
        rows.append({"metric": name, "n": n, "median": med, "lower": lo, "upper": hi})
    return pd.DataFrame(rows, columns=["metric", "n", "median", "lower", "upper"])


def _bootstrap_medians(e: np.ndarray, B: int, rng: np.random.Generator) -> np.ndarray:
    """Medians of ``B`` resamples of ``e``, computed in memory-bounded chunks."""
    n = e.size
    chunk = max(1, (1 << 22) // n)
    out = np.empty(B)
    for start in range(0, B, chunk):
        stop = min(B, start + chunk)
        idx = rng.integers(0, n, size=(stop - start, n))
        out[start:stop] = np.median(e[idx], axis=1)
    return out


# --------------------------------------------------------------------------
# calibration of predictive standard deviations
# --------------------------------------------------------------------------
#: central interval levels of :func:`calibration_report`
COVERAGE_LEVELS = (0.5, 0.9, 0.95)


def interval_coverage(y_true, y_pred, y_std, *, levels=COVERAGE_LEVELS) -> dict[str, float]:
    """Fraction of errors inside the central Gaussian intervals ``y_pred +- z_l y_std``.

    Parameters
    ----------
    y_true, y_pred, y_std : array_like of the same shape
        Truth, predicted mean and predicted standard deviation (all outputs
        are pooled).
    levels : sequence of float in (0, 1), default (0.5, 0.9, 0.95)
        Nominal coverages; ``z_l`` is the ``(1 + l) / 2`` normal quantile.

    Returns
    -------
    dict
        ``"coverage_50"`` etc. (one per level, in [0, 1]), ``"rms_z"`` (root mean
        square of the standardized errors ``(y_true - y_pred) / y_std``: 1 when
        calibrated, above 1 when the std is too small) and ``"n"``.
    """
    from scipy.stats import norm

    yt = check_array(y_true, "y_true", ndim=(1, 2))
    yp = check_array(y_pred, "y_pred", ndim=(1, 2))
    ys = check_array(y_std, "y_std", ndim=(1, 2))
    if not (yt.shape == yp.shape == ys.shape):
        raise ValueError(
            "`y_true`, `y_pred` and `y_std` must have the same shape; got "
            f"{yt.shape}, {yp.shape} and {ys.shape}."
        )
    if np.any(ys < 0):
        raise ValueError("`y_std` must be >= 0.")
    lv = np.asarray(levels, dtype=float).ravel()
    if lv.size == 0 or np.any((lv <= 0) | (lv >= 1)):
        raise ValueError(f"`levels` must be coverages in (0, 1); got {levels!r}.")
    err = np.abs(yt - yp).ravel()
    sd = ys.ravel()
    out = {}
    for level in lv:
        z = norm.ppf(0.5 + level / 2.0)
        out[f"coverage_{100 * level:g}"] = float(np.mean(err <= z * sd))
    with np.errstate(divide="ignore", invalid="ignore"):
        zs = np.where(sd > 0, err / sd, np.where(err > 0, np.inf, 0.0))
    out["rms_z"] = float(np.sqrt(np.mean(zs**2)))
    out["n"] = int(err.size)
    return out


def calibration_report(
    estimator, X_test=None, y_test=None, *, y=None, levels=COVERAGE_LEVELS, include_noise=False
) -> pd.DataFrame:
    """Coverage of a fitted surrogate's predictive intervals on LOO and on test data.

    Parameters
    ----------
    estimator : fitted estimator
        With ``loo_predict(return_std=True)`` (Kriging, CoKriging, the POD
        surrogates with a Kriging regressor: Dubrule's closed form) and/or
        ``predict(X, return_std=True)``.
    X_test, y_test : array_like, optional
        Hold-out data; without them only the LOO row is reported.
    y : array_like, optional
        Training outputs the LOO predictions are compared with. Default the
        estimator's ``y_train_`` (Kriging) or ``y_exp_`` (CoKriging); pass the
        training (expensive) fields for the POD surrogates.
    levels : sequence of float, default (0.5, 0.9, 0.95)
    include_noise : bool, default False
        Pass ``include_noise=True`` to ``predict`` (intervals for new noisy
        observations rather than for the latent function; Kriging only).

    Returns
    -------
    pandas.DataFrame
        One row per data set (``"loo"``, ``"test"``), columns as
        :func:`interval_coverage`. Well calibrated: each ``coverage_*`` near its
        level and ``rms_z`` near 1.
    """
    rows, index = [], []
    if hasattr(estimator, "loo_predict"):
        pred, std = estimator.loo_predict(return_std=True)
        if y is None:
            y = getattr(estimator, "y_train_", getattr(estimator, "y_exp_", None))
        if y is None:
            raise ValueError(
                f"`y` (the training outputs) is needed for the LOO row of "
                f"{type(estimator).__name__}."
            )
        rows.append(interval_coverage(y, pred, std, levels=levels))
        index.append("loo")
    if (X_test is None) != (y_test is None):
        raise ValueError("`X_test` and `y_test` must be given together.")
    if X_test is not None:
        kw = {"include_noise": True} if include_noise else {}
        mean, std = estimator.predict(X_test, return_std=True, **kw)
        rows.append(interval_coverage(y_test, mean, std, levels=levels))
        index.append("test")
    if not rows:
        raise ValueError(
            f"{type(estimator).__name__} has no loo_predict and no test data was given; "
            "pass `X_test` and `y_test`."
        )
    return pd.DataFrame(rows, index=pd.Index(index, name="data"))

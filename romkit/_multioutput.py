"""Input checks shared by romkit's multi-output regressors that wrap other models.

:class:`romkit.ColumnGroupRegressor` and :class:`romkit.SMTRegressor` take a 1-D or
2-D ``y``, train on a 2-D array and give back the shape they were given; both check
and convert their inputs here, so they agree on messages and shapes.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit.utils import check_numeric, check_same_rows, check_scalar

__all__ = ["validate_fit_data", "validate_predict_data"]


def validate_fit_data(estimator, X, y) -> tuple[np.ndarray, np.ndarray]:
    """Check ``(X, y)`` of ``fit`` and return them as float arrays, ``y`` 2-D.

    Sets ``n_features_in_`` (and ``feature_names_in_`` for a DataFrame ``X``) and
    ``estimator._single`` (whether ``y`` was 1-D, so predictions are given back 1-D).

    Parameters
    ----------
    estimator : estimator
        The regressor being fitted.
    X : array_like of shape (n_samples, n_features)
    y : array_like of shape (n_samples,) or (n_samples, n_outputs)

    Returns
    -------
    X : numpy.ndarray of shape (n_samples, n_features)
    Y : numpy.ndarray of shape (n_samples, n_outputs)

    Raises
    ------
    ValueError
        If ``X`` or ``y`` is not numeric or finite, they differ in rows, or there are
        fewer than two samples.
    """
    check_same_rows(check_numeric(X, "X"), check_numeric(y, "y"))
    X, y = validate_data(
        estimator, X, y, multi_output=True, y_numeric=True, dtype=np.float64, ensure_min_samples=2
    )
    estimator._single = np.ndim(y) == 1
    return X, np.asarray(y, dtype=float).reshape(X.shape[0], -1)


def validate_predict_data(estimator, X, return_std, owner: str) -> tuple[np.ndarray, bool]:
    """Check a fitted ``estimator`` and the ``X`` and ``return_std`` of ``predict``.

    Parameters
    ----------
    estimator : estimator
        The fitted regressor.
    X : array_like of shape (n, n_features)
    return_std : bool
    owner : str
        Named in the message about ``return_std``.

    Returns
    -------
    X : numpy.ndarray of shape (n, n_features)
    return_std : bool

    Raises
    ------
    sklearn.exceptions.NotFittedError
        If ``estimator`` is not fitted.
    ValueError
        If ``return_std`` is not a bool, or ``X`` is not numeric or has another number
        of features than in ``fit``.
    """
    check_is_fitted(estimator)
    return_std = check_scalar(return_std, "return_std", "boolean", owner=owner)
    check_numeric(X, "X")
    return validate_data(estimator, X, reset=False, dtype=np.float64), return_std

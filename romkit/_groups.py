"""One regressor per group of output columns (own hyperparameters per group)."""

from __future__ import annotations

import copy

import numpy as np
from sklearn.base import BaseEstimator, MultiOutputMixin, RegressorMixin, clone
from sklearn.utils.metaestimators import available_if
from sklearn.utils.validation import check_is_fitted

from romkit._multioutput import validate_fit_data, validate_predict_data
from romkit.utils import (
    Interval,
    Options,
    check_estimator,
    check_scalar,
)

__all__ = ["ColumnGroupRegressor", "check_groups", "group_modes"]

#: ``mode_groups="auto"``: at most this many groups of modes ...
AUTO_MAX_GROUPS = 8
#: ... each spanning at most this factor in amplitude variance
GROUP_VARIANCE_RATIO = 3.0


def check_groups(groups, n_outputs: int, owner: str = "ColumnGroupRegressor") -> list[np.ndarray]:
    """Validate explicit column groups: every column ``0 .. n_outputs - 1`` exactly once.

    Parameters
    ----------
    groups : sequence of sequences of int
    n_outputs : int
    owner : str, default "ColumnGroupRegressor"
        Named in the message.

    Returns
    -------
    list of numpy.ndarray
        Sorted column indices per group, in the order given.

    Raises
    ------
    ValueError
        If a group is empty, holds a non-integer or out-of-range index, or the
        groups do not cover every column exactly once.
    """
    out = []
    for i, g in enumerate(groups):
        arr = np.asarray(g)
        if arr.ndim == 0:
            arr = arr[None]
        if arr.size == 0 or arr.ndim != 1 or arr.dtype.kind not in "iu":
            raise ValueError(
                f"The `groups` parameter of {owner} must list integer column indices per group; "
                f"group {i} is {g!r}."
            )
        out.append(np.sort(arr.astype(int)))
    cols = np.concatenate(out) if out else np.array([], dtype=int)
    if cols.size != n_outputs or not np.array_equal(np.sort(cols), np.arange(n_outputs)):
        raise ValueError(
            f"The `groups` parameter of {owner} must cover every output column 0..{n_outputs - 1} "
            f"exactly once; got {[g.tolist() for g in out]}."
        )
    return out


def group_modes(amplitudes, mode_groups="auto") -> list[np.ndarray]:
    """Split modal amplitudes into groups of similar energy, each fitted by its own regressor.

    The modes are sorted by the variance of their amplitudes over the training
    samples and cut into consecutive groups whose variances lie within a
    factor :data:`GROUP_VARIANCE_RATIO` of the group's first mode; the last
    allowed group takes all remaining modes. With a Kriging regressor each
    group gets its own correlation model: the dominant modes no longer share
    the theta that the many low-energy modes (each normalized to unit
    variance) pull towards noise, and modes of similar energy still share one
    fit. On the 5-D field benchmark (``benchmarks/bench_cokriging.py
    --field-defaults --quick``) this reached 1.13x (MultiFidelityPOD) and
    0.96x (PODSurrogate) the field error of one model per mode at 6.0x and
    4.3x the cost of one shared fit; one shared model had 7.9x and 18.6x the
    per-mode error.

    Parameters
    ----------
    amplitudes : numpy.ndarray of shape (n_samples, n_modes)
        Modal amplitudes in field units (scaled, ``PODBasis.transform``).
    mode_groups : "auto", "separate" or int >= 1
        Largest number of groups (``"auto"``: :data:`AUTO_MAX_GROUPS`; ``1``:
        all modes in one group); ``"separate"``: one group per mode.

    Returns
    -------
    list of numpy.ndarray
        Column indices (ascending) per group, most energetic group first.
    """
    m = amplitudes.shape[1]
    if mode_groups == "separate":
        return [np.array([j]) for j in range(m)]
    max_groups = AUTO_MAX_GROUPS if mode_groups == "auto" else int(mode_groups)
    var = np.var(amplitudes, axis=0)
    order = np.argsort(-var, kind="stable")
    groups, chunk = [], []
    for j in order:
        if chunk and len(groups) < max_groups - 1 and var[j] * GROUP_VARIANCE_RATIO < var[chunk[0]]:
            groups.append(np.sort(np.array(chunk)))
            chunk = []
        chunk.append(j)
    groups.append(np.sort(np.array(chunk)))
    return groups


def _has_loo(self) -> bool:
    ests = getattr(self, "estimators_", None)
    if ests is not None:
        return all(hasattr(e, "loo_predict") for e in ests)
    try:
        return hasattr(self._base(), "loo_predict")
    except (TypeError, ValueError):  # a bad regressor: fit will say so
        return False


class ColumnGroupRegressor(MultiOutputMixin, RegressorMixin, BaseEstimator):
    """Fit one clone of a regressor per group of output columns.

    A multi-output :class:`romkit.Kriging` shares one correlation model (one
    theta) between all its outputs; here each group of columns gets its own
    clone, so outputs of very different smoothness or energy do not pull each
    other's hyperparameters. With the default Kriging a constant output column
    is predicted as that constant (zero standard deviation). This is the
    regressor :class:`romkit.PODSurrogate` uses for ``mode_groups``.

    Parameters
    ----------
    regressor : estimator, optional
        Unfitted regressor, cloned per group (single-column groups are fitted
        on 1-D ``y``). Default :class:`romkit.Kriging`.
    groups : "separate", "auto", int >= 1 or sequence of sequences of int, default "separate"
        ``"separate"``: one regressor per column; ``"auto"`` or an int: at most
        8 (or that many) groups of columns of similar variance
        (:func:`romkit._groups.group_modes`); a sequence: explicit column indices
        per group, covering every column exactly once.

    Attributes
    ----------
    groups_ : list of numpy.ndarray
        Output columns of each group.
    estimators_ : list of fitted estimators
        One per group.
    n_outputs_ : int
    n_features_in_ : int
    feature_names_in_ : numpy.ndarray
        Only when ``X`` had column names (a DataFrame).

    Examples
    --------
    >>> import numpy as np
    >>> from romkit import ColumnGroupRegressor, Kriging
    >>> X = np.linspace(0, 1, 8)[:, None]
    >>> Y = np.column_stack([np.sin(6 * X[:, 0]), X[:, 0] ** 2, np.full(8, 2.0)])
    >>> model = ColumnGroupRegressor(Kriging()).fit(X, Y)
    >>> [g.tolist() for g in model.groups_]
    [[0], [1], [2]]
    >>> model.predict([[0.3]])[0, 2]
    np.float64(2.0)
    """

    def __init__(self, regressor=None, groups="separate"):
        self.regressor = regressor
        self.groups = groups

    def _base(self):
        if self.regressor is None:
            from romkit._kriging import Kriging

            return Kriging()
        check_estimator(
            self.regressor, "regressor", owner=type(self).__name__, methods=("fit", "predict")
        )
        return self.regressor

    def _groups(self, Y) -> list[np.ndarray]:
        g = self.groups
        if isinstance(g, str) or isinstance(g, int | np.integer) and not isinstance(g, bool):
            allowed = [Options(("separate", "auto")), Interval(int, 1, None)]
            g = check_scalar(g, "groups", allowed, owner="ColumnGroupRegressor")
            return group_modes(Y, g)
        if isinstance(g, bool) or not hasattr(g, "__iter__"):
            raise ValueError(
                "The `groups` parameter of ColumnGroupRegressor must be 'separate', 'auto', an "
                f"int >= 1 or a sequence of column-index sequences; got {g!r}."
            )
        return check_groups(g, Y.shape[1])

    def fit(self, X, y):
        """Fit one clone of ``regressor`` per column group.

        Parameters
        ----------
        X : array_like of shape (n_samples, n_features)
        y : array_like of shape (n_samples,) or (n_samples, n_outputs)

        Returns
        -------
        self
        """
        X, Y = validate_fit_data(self, X, y)
        base = self._base()
        self.groups_ = self._groups(Y)
        self.estimators_ = [
            clone(base).fit(X, Y[:, g[0]] if g.size == 1 else Y[:, g]) for g in self.groups_
        ]
        self._takes = None
        self.n_outputs_ = Y.shape[1]
        return self

    def _gather(self, outputs):
        n = np.asarray(outputs[0]).shape[0]
        out = np.empty((n, self.n_outputs_))
        takes = self._takes or [None] * len(self.groups_)
        for g, o, t in zip(self.groups_, outputs, takes):
            o = np.asarray(o, dtype=float).reshape(n, -1)
            out[:, g] = o if t is None else o[:, t]
        return out[:, 0] if self._single else out

    def predict(self, X, return_std=False):
        """Predictions of every group's regressor.

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Also return each group's predictive standard deviation (the
            regressors must support ``predict(X, return_std=True)``, e.g. Kriging).

        Returns
        -------
        numpy.ndarray of shape (n, n_outputs) (``(n,)`` for a 1-D training ``y``)
        numpy.ndarray, same shape, only with ``return_std``
        """
        X, return_std = validate_predict_data(self, X, return_std, owner=type(self).__name__)
        if not return_std:
            return self._gather([e.predict(X) for e in self.estimators_])
        outs = [e.predict(X, return_std=True) for e in self.estimators_]
        return self._gather([o[0] for o in outs]), self._gather([o[1] for o in outs])

    @available_if(_has_loo)
    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out predictions, each group's own (when they have one).

        Parameters
        ----------
        return_std : bool, default False
            Also return the standard deviations of the leave-one-out errors
            (the regressors must support ``loo_predict(return_std=True)``).

        Returns
        -------
        numpy.ndarray, same shape as the training ``y``
        numpy.ndarray, same shape, only with ``return_std``
        """
        check_is_fitted(self)
        return_std = check_scalar(return_std, "return_std", "boolean", owner=type(self).__name__)
        if not return_std:
            return self._gather([e.loo_predict() for e in self.estimators_])
        outs = [e.loo_predict(return_std=True) for e in self.estimators_]
        return self._gather([o[0] for o in outs]), self._gather([o[1] for o in outs])

    @property
    def noise_(self):
        """Noise variance of every output column (each group's regressor's ``noise_``)."""
        check_is_fitted(self)
        out = self._gather([np.atleast_1d(e.noise_)[None, :] for e in self.estimators_])
        return out if self._single else out[0]

    def first_columns(self, k: int) -> ColumnGroupRegressor:
        """Return a copy that predicts only the first ``k`` output columns.

        Groups beyond ``k`` are dropped; a group split by ``k`` keeps its
        fitted regressor and uses only its columns below ``k`` (so with
        ``groups="separate"`` the result equals a fit on the first ``k``
        columns).

        Parameters
        ----------
        k : int in [1, n_outputs_]

        Returns
        -------
        ColumnGroupRegressor
            Fitted; ``n_outputs_ = k``.
        """
        check_is_fitted(self)
        k = check_scalar(k, "k", Interval(int, 1, self.n_outputs_), owner="first_columns")
        out = copy.copy(self)
        takes = self._takes or [np.arange(g.size) for g in self.groups_]
        kept = [(g, e, t) for g, e, t in zip(self.groups_, self.estimators_, takes) if g.min() < k]
        out.groups_ = [g[g < k] for g, _, _ in kept]
        out.estimators_ = [e for _, e, _ in kept]
        out._takes = [t[g < k] for g, _, t in kept]
        out.n_outputs_ = k
        out._single = False
        return out

    @classmethod
    def _from_fitted(cls, estimator, n_outputs: int, X_shape) -> ColumnGroupRegressor:
        """Wrap one fitted multi-output regressor as a single-group ColumnGroupRegressor."""
        out = cls(regressor=estimator, groups=[list(range(n_outputs))])
        out.groups_ = [np.arange(n_outputs)]
        out.estimators_ = [estimator]
        out._takes = None
        out._single = False
        out.n_outputs_ = n_outputs
        out.n_features_in_ = int(X_shape[1])
        return out

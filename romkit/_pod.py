"""POD/SVD basis, the POD + regressor field surrogate and its multi-fidelity variant.

Conventions
-----------
Snapshots are **rows**: a snapshot matrix ``P`` has shape ``(n_snapshots,
n_points)``. The dissertation (Sec. 2.3.2-2.3.3) writes the transposed matrix
``A = P^T`` (one column per CFD solution) with ``A = U S V^T``. Here the SVD is
taken of ``P`` itself, ``P = V S U^T``, so

* ``components_`` holds ``U^T``: one orthonormal spatial mode per row,
  shape ``(n_components, n_points)``;
* ``singular_values_`` holds the diagonal of ``S``;
* the dissertation's modal coefficients (rows of ``V``) are returned by
  :meth:`PODBasis.project` (Eq. 2.28-2.30) and the basis
  ``Xi = U S`` by :attr:`PODBasis.basis_vectors_`, so that a field is
  ``p = Xi v`` (:meth:`PODBasis.reconstruct`);
* :meth:`PODBasis.transform` returns the *scaled* amplitudes ``a = P U = V S``
  (the scikit-learn / PCA convention) and :meth:`PODBasis.inverse_transform`
  maps them back, ``P = a U^T``.

Both conventions describe the same subspace; they differ by the diagonal
scaling ``S`` only.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import (
    BaseEstimator,
    MultiOutputMixin,
    RegressorMixin,
    TransformerMixin,
    clone,
)
from sklearn.utils.metaestimators import available_if
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit._groups import (  # noqa: F401 - the constants keep their romkit._pod path
    AUTO_MAX_GROUPS,
    GROUP_VARIANCE_RATIO,
    ColumnGroupRegressor,
    group_modes,
)
from romkit.utils import (
    Interval,
    Options,
    check_array,
    check_estimator,
    check_numeric,
    check_same_rows,
    check_scalar,
    validate_params,
)

__all__ = ["ModeGroups", "MultiFidelityPOD", "PODBasis", "PODSurrogate", "group_modes"]


def _check_fields(P, name: str, n_points: int | None = None) -> np.ndarray:
    P = check_array(P, name, ndim=2, min_rows=1)
    if n_points is not None and P.shape[1] != n_points:
        raise ValueError(
            f"`{name}` must have {n_points} columns (points per snapshot, as in fit); "
            f"got shape {P.shape}."
        )
    return P


def _check_rows(A, name: str, width: int, what: str) -> np.ndarray:
    """Check a 1-D (one row) or 2-D array has ``width`` columns; return it 2-D."""
    A = check_array(A, name, ndim=(1, 2))
    if A.ndim == 1:
        A = A[None, :]
    if A.shape[1] != width:
        raise ValueError(f"`{name}` must have {what} ({width}); got shape {A.shape}.")
    return A


def _check_functionals(functionals, n_points: int) -> np.ndarray:
    return _check_rows(functionals, "functionals", n_points, "one column per field point")


def _integrate(owner, fields) -> np.ndarray:
    """``fields @ functionals.T`` for a fitted field surrogate ``owner``."""
    if owner.functionals is None:
        raise ValueError(
            "`functionals` is None: pass a (n_quantities, n_points) matrix to "
            f"{type(owner).__name__} to compute integrated quantities."
        )
    L = _check_functionals(owner.functionals, owner.n_points_)
    return _check_fields(fields, "fields", owner.n_points_) @ L.T


def _clone_basis(basis) -> PODBasis:
    """Return an unfitted copy of ``basis`` (``None``: ``PODBasis()``)."""
    if basis is None:
        return PODBasis()
    if not isinstance(basis, PODBasis):
        raise ValueError(f"`basis` must be a PODBasis or None; got {type(basis).__name__}.")
    return clone(basis)


class PODBasis(TransformerMixin, BaseEstimator):
    """Proper orthogonal decomposition (SVD) of a snapshot matrix.

    Parameters
    ----------
    n_components : int, optional
        Number of modes kept. ``None`` (with ``energy=None``) keeps all
        ``min(n_snapshots, n_points)`` modes, as the dissertation does
        (Sec. 2.3.2: "all singular values are retained").
    energy : float in (0, 1], optional
        Keep the smallest number of modes whose cumulative energy fraction
        ``sum(s_k**2) / sum(s**2)`` reaches ``energy`` (Fig. 4.8). Exclusive
        with ``n_components``.
    center : bool, default False
        Subtract the mean snapshot before the SVD. The dissertation does
        **not** center (its basis is the SVD of the raw pressure snapshots),
        hence the default.

    Attributes
    ----------
    components_ : ndarray of shape (n_components_, n_points)
        Orthonormal spatial modes (``U^T`` in the dissertation's notation).
    singular_values_ : ndarray of shape (n_components_,)
        Retained singular values, descending.
    all_singular_values_ : ndarray of shape (min(n_snapshots, n_points),)
        Every singular value of the (centered) snapshot matrix.
    energy_ratio_ : ndarray of shape (min(n_snapshots, n_points),)
        Cumulative energy fraction ``cumsum(s**2) / sum(s**2)`` over all
        modes (the curve of Fig. 4.8).
    n_components_ : int
        Number of retained modes.
    mean_ : ndarray of shape (n_points,)
        Mean snapshot (zeros when ``center=False``).
    n_features_in_ : int
        Number of points per snapshot.

    Notes
    -----
    Energy is measured by squared singular values, the usual POD convention
    (the squared Frobenius norm of the snapshot matrix is their sum).
    """

    def __init__(self, n_components=None, energy=None, center=False):
        self.n_components = n_components
        self.energy = energy
        self.center = center

    #: declarative constraints of the hyperparameters (checked in ``fit``)
    _PARAMETER_CONSTRAINTS = {
        "n_components": [None, Interval(int, 1, None)],
        "energy": [None, Interval(float, 0, 1, closed="right")],
        "center": ["boolean"],
    }

    def fit(self, P, y=None):
        """Compute the SVD of the snapshot matrix ``P`` (snapshots as rows).

        Parameters
        ----------
        P : array_like of shape (n_snapshots, n_points)
        y : ignored

        Returns
        -------
        self
        """
        validate_params(self.get_params(deep=False), self._PARAMETER_CONSTRAINTS, owner="PODBasis")
        check_numeric(P, "P")
        P = validate_data(self, P, dtype=np.float64)
        if self.n_components is not None and self.energy is not None:
            raise ValueError(
                "Give at most one of `n_components` and `energy`; got "
                f"n_components={self.n_components!r} and energy={self.energy!r}."
            )
        if self.center and P.shape[0] < 2:
            raise ValueError(
                "PODBasis(center=True) needs at least 2 snapshots (rows of `P`); "
                f"got n_samples={P.shape[0]}."
            )
        kmax = min(P.shape)
        k = self.n_components
        if k is not None and k > kmax:
            raise ValueError(
                f"`n_components` must be an integer in [1, min(n_snapshots, n_points)] = "
                f"[1, {kmax}]; got {k!r}."
            )
        e = self.energy
        self.mean_ = P.mean(axis=0) if self.center else np.zeros(P.shape[1])
        _, s, vt = np.linalg.svd(P - self.mean_, full_matrices=False)
        if s[0] == 0.0:
            raise ValueError("`P` is all zeros (after centering): its POD basis is undefined.")
        w = (s / s[0]) ** 2  # relative energies: s**2 overflows for fields of order 1e155
        ratio = np.cumsum(w) / np.sum(w)
        if k is not None:
            k = int(k)
        elif e is not None:
            # tolerance: a fraction of 1.0 must not be missed by rounding
            k = int(np.searchsorted(ratio, float(e) - 1e-12) + 1)
            k = min(k, kmax)
        else:
            k = kmax
        self.all_singular_values_ = s
        self.energy_ratio_ = ratio
        self.singular_values_ = s[:k].copy()
        self.components_ = vt[:k].copy()
        self.n_components_ = k
        return self

    @property
    def basis_vectors_(self) -> np.ndarray:
        """The dissertation's basis ``Xi = U S``, shape ``(n_points, n_components_)``."""
        check_is_fitted(self)
        return self.components_.T * self.singular_values_

    def transform(self, P):
        """Scaled modal amplitudes ``a = (P - mean) U`` (PCA convention).

        Parameters
        ----------
        P : array_like of shape (n, n_points)

        Returns
        -------
        ndarray of shape (n, n_components_)
        """
        check_is_fitted(self)
        check_numeric(P, "P")
        P = validate_data(self, P, reset=False, dtype=np.float64)
        return (P - self.mean_) @ self.components_.T

    def inverse_transform(self, A):
        """Fields from scaled amplitudes: ``P = mean + A U^T``.

        Parameters
        ----------
        A : array_like of shape (n, n_components_)

        Returns
        -------
        ndarray of shape (n, n_points)
        """
        check_is_fitted(self)
        A = self._check_amplitudes(A, "A")
        return self.mean_ + A @ self.components_

    def project(self, P):
        """Project snapshots onto the basis, Eq. 2.28-2.30.

        Solves ``U S V_c^T = p_c`` for the coefficients,
        ``V_c^T = S^-1 U^T p_c`` (Eq. 2.30), where ``p_c`` holds the snapshots
        as columns. With snapshots as rows this reads ``V_c = (P - mean) U S^-1``.
        Applied to the fitted snapshots it returns the rows of ``V`` of their
        own SVD; applied to a second (e.g. cheap) snapshot set it gives that
        set's coefficients in the expensive basis (Sec. 2.3.3).

        Parameters
        ----------
        P : array_like of shape (n, n_points)

        Returns
        -------
        ndarray of shape (n, n_components_)
            The coefficients ``V_c`` (one row per snapshot), so that
            ``reconstruct(V_c)`` is the best approximation of ``P`` in the span.

        Raises
        ------
        ValueError
            If a retained singular value is zero (the snapshot matrix has lower
            rank than ``n_components_``), since ``S^-1`` does not exist.
        """
        check_is_fitted(self)
        check_numeric(P, "P")
        P = validate_data(self, P, reset=False, dtype=np.float64)
        s = self.singular_values_
        tol = s[0] * max(self.components_.shape) * np.finfo(float).eps
        if np.any(s <= tol):
            rank = int(np.count_nonzero(s > tol))
            raise ValueError(
                f"Cannot project: {s.size - rank} retained singular value(s) are zero "
                f"(numerical rank {rank} < n_components_={s.size}), so S^-1 in Eq. 2.30 does "
                f"not exist. Refit PODBasis with n_components <= {rank} or an `energy` "
                "fraction below 1."
            )
        return ((P - self.mean_) @ self.components_.T) / s

    def reconstruct(self, V):
        """Fields from dissertation coefficients: ``p = mean + Xi v`` (Fig. 2.6).

        Parameters
        ----------
        V : array_like of shape (n, n_components_)
            Coefficients as returned by :meth:`project` (rows of ``V``).

        Returns
        -------
        ndarray of shape (n, n_points)
        """
        check_is_fitted(self)
        V = self._check_amplitudes(V, "V")
        return self.mean_ + (V * self.singular_values_) @ self.components_

    def _check_amplitudes(self, A, name):
        return _check_rows(A, name, self.n_components_, "n_components_ columns")


class _IntegratedQuantitiesMixin:
    """``integrate`` / ``predict_integrated`` of the field surrogates (one copy for both).

    Integrated quantities (forces, moments, generalized forces) are linear
    functionals of the field, the rows of ``functionals``.
    """

    def integrate(self, fields):
        """Apply the linear ``functionals`` to fields: ``q = fields @ functionals.T``.

        Parameters
        ----------
        fields : array_like of shape (n, n_points)

        Returns
        -------
        ndarray of shape (n, n_quantities)
        """
        check_is_fitted(self)
        if getattr(self, "_single", False):
            fields = np.reshape(fields, (-1, 1))
        return _integrate(self, fields)

    def predict_integrated(self, X):
        """Integrated quantities (forces, moments, generalized forces) at ``X``.

        Parameters
        ----------
        X : array_like of shape (n, n_features)

        Returns
        -------
        ndarray of shape (n, n_quantities)
            ``predict(X) @ functionals.T``.
        """
        return self.integrate(self.predict(X))


def _check_mode_groups(value, owner):
    return check_scalar(
        value, "mode_groups", [Options(("auto", "separate")), Interval(int, 1, None)], owner=owner
    )


class ModeGroups:
    """Fitted regressors of groups of modal amplitudes, used as one multi-output regressor.

    Built by :class:`PODSurrogate` and :class:`MultiFidelityPOD` when
    ``mode_groups`` splits the modes (see :func:`group_modes`).

    Attributes
    ----------
    groups : list of numpy.ndarray
        Output columns of each group.
    estimators : list
        One fitted estimator per group (single-mode groups fitted on 1-D ``y``).
    n_outputs_ : int
        Total number of outputs.
    """

    def __init__(self, groups, estimators, n_outputs):
        self.groups = groups
        self.estimators = estimators
        self.n_outputs_ = n_outputs

    def _gather(self, outputs):
        n = np.asarray(outputs[0]).shape[0]
        out = np.empty((n, self.n_outputs_))
        for g, o in zip(self.groups, outputs):
            out[:, g] = np.asarray(o, dtype=float).reshape(n, -1)
        return out

    def predict(self, X, return_std=False):
        """Predictions of all outputs, shape (n, n_outputs_) (and their std)."""
        if not return_std:
            return self._gather([e.predict(X) for e in self.estimators])
        outs = [e.predict(X, return_std=True) for e in self.estimators]
        return self._gather([o[0] for o in outs]), self._gather([o[1] for o in outs])

    @available_if(lambda self: all(hasattr(e, "loo_predict") for e in self.estimators))
    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out predictions of all outputs (each group's own)."""
        if not return_std:
            return self._gather([e.loo_predict() for e in self.estimators])
        outs = [e.loo_predict(return_std=True) for e in self.estimators]
        return self._gather([o[0] for o in outs]), self._gather([o[1] for o in outs])

    @property
    def noise_(self):
        """Noise variance of every output (each group's regressor's ``noise_``)."""
        return self._gather([np.atleast_1d(e.noise_)[None, :] for e in self.estimators])[0]

    @property
    def rho_(self):
        """Co-Kriging scale factors of all outputs (when the estimators are co-Krigings)."""
        return self._gather([np.atleast_1d(e.rho_)[None, :] for e in self.estimators])[0]


def _fit_groups(estimator, groups, fit):
    """Fit a clone of ``estimator`` per group: ``fit(est, cols, single)`` returns it fitted."""
    if len(groups) == 1 and groups[0].size > 1:
        return fit(clone(estimator), groups[0], False)
    fitted = [fit(clone(estimator), g, g.size == 1) for g in groups]
    return ModeGroups(groups, fitted, int(sum(g.size for g in groups)))


def _field_std(linear, S):
    """Field standard deviation from independent modal standard deviations ``S`` (n, k).

    ``linear(A)`` maps amplitudes to fields (affine); the modes are treated as
    independent, so ``var(field) = sum_k (phi_k s_k)^2``.
    """
    k = S.shape[1]
    Phi = linear(np.eye(k)) - linear(np.zeros((1, k)))
    return np.sqrt((S**2) @ (Phi**2))


def _regressor_has_loo(self) -> bool:
    reg = getattr(self, "regressor_", None)
    if reg is None:
        reg = self.regressor
    return reg is None or hasattr(reg, "loo_predict")


class PODSurrogate(_IntegratedQuantitiesMixin, MultiOutputMixin, RegressorMixin, BaseEstimator):
    """Field surrogate: POD basis of the output fields plus a regressor of the amplitudes.

    The flow of Fig. 2.6 (single fidelity): the training fields are reduced to
    modal amplitudes by a :class:`PODBasis`, a regressor maps inputs to the
    amplitudes, and predicted amplitudes are expanded back to fields.
    Integrated quantities (forces, moments, generalized forces) are linear
    functionals of the field, given as a matrix.

    Parameters
    ----------
    basis : PODBasis, optional
        Unfitted basis (cloned in ``fit``). Default ``PODBasis()`` (all modes,
        no centering).
    regressor : estimator, optional
        Any scikit-learn regressor accepting multi-output ``y`` (cloned in
        ``fit``). Default :class:`romkit.Kriging` with its default settings.
    functionals : array_like of shape (n_quantities, n_points), optional
        Rows are linear functionals of the field: ``q = functionals @ p``
        (e.g. panel area times normal component for a force). Needed only by
        :meth:`predict_integrated`.
    mode_groups : "auto", "separate" or int >= 1, default "auto"
        The modes are fitted in groups of similar amplitude variance, each
        with its own clone of ``regressor`` (see :func:`group_modes`):
        ``"auto"`` makes at most 8 groups, an int at most that many, ``1`` one
        regressor for all modes (one shared Kriging theta, as DACE and the
        dissertation), ``"separate"`` one per mode. Outputs of very different
        energy are the reason: with one shared theta the many low-energy modes,
        each normalized to unit variance, pull the correlation model of the
        dominant modes towards noise.

    Attributes
    ----------
    basis_ : PODBasis
        Fitted basis.
    regressor_ : estimator or ColumnGroupRegressor
        Fitted regressor of the scaled amplitudes (``basis_.transform``) of the
        first ``n_modes_regressed_`` modes; a :class:`romkit.ColumnGroupRegressor`
        (one fitted clone per group) when ``mode_groups`` splits them.
    mode_groups_ : list of numpy.ndarray
        The groups of regressed modes (:func:`group_modes`).
    n_modes_regressed_ : int
        Modes whose singular value is numerically nonzero (above
        ``s_max * max(n_samples, n_points) * eps``). Only these are given to
        the regressor; the others have zero amplitude at every training field
        and are predicted as zero. Without this, the round-off amplitudes of a
        rank-deficient snapshot set (e.g. 20 fields of rank 3 with all modes
        kept) reach a Kriging regressor as outputs that its per-output
        normalization scales up to unit variance, and the shared theta is
        fitted to noise.
    n_features_in_ : int
        Number of inputs.
    n_points_ : int
        Points per field.

    Examples
    --------
    >>> import numpy as np
    >>> from romkit import PODSurrogate
    >>> t = np.linspace(0.0, 1.0, 50)
    >>> def field(x):  # 50 points, two shapes
    ...     return x * np.sin(np.pi * t) + x**2 * np.cos(np.pi * t)
    >>> X = np.linspace(0.5, 2.0, 10).reshape(-1, 1)
    >>> pod = PODSurrogate().fit(X, np.array([field(x) for x in X[:, 0]]))
    >>> p = pod.predict([[1.3]])
    >>> print(p.shape, f"largest error {np.abs(p[0] - field(1.3)).max() < 1e-3}")
    (1, 50) largest error True
    """

    def __init__(self, basis=None, regressor=None, functionals=None, mode_groups="auto"):
        self.basis = basis
        self.regressor = regressor
        self.functionals = functionals
        self.mode_groups = mode_groups

    def fit(self, X, Y):
        """Fit the basis on the fields ``Y`` and the regressor on their amplitudes.

        Parameters
        ----------
        X : array_like of shape (n_samples, n_features)
        Y : array_like of shape (n_samples, n_points)
            One field per row (a 1-D ``Y`` is a one-point field; predictions
            are then 1-D too).

        Returns
        -------
        self
        """
        check_same_rows(check_numeric(X, "X"), check_numeric(Y, "Y"), "X", "Y")
        X, Y = validate_data(
            self, X, Y, multi_output=True, y_numeric=True, dtype=np.float64, ensure_min_samples=2
        )
        self._single = np.ndim(Y) == 1
        Y = np.asarray(Y, dtype=float).reshape(X.shape[0], -1)
        basis = _clone_basis(self.basis)
        groups = _check_mode_groups(self.mode_groups, "PODSurrogate")
        if self.functionals is not None:
            _check_functionals(self.functionals, Y.shape[1])
        if self.regressor is None:
            from romkit._kriging import Kriging

            regressor = Kriging()
        else:
            check_estimator(
                self.regressor, "regressor", owner="PODSurrogate", methods=("fit", "predict")
            )
            regressor = clone(self.regressor)
        self.basis_ = basis.fit(Y)
        sv = self.basis_.singular_values_
        k = int(np.count_nonzero(sv > sv[0] * max(Y.shape) * np.finfo(float).eps))
        self.n_modes_regressed_ = k
        A = self.basis_.transform(Y)[:, :k]
        self.mode_groups_ = group_modes(A, groups)
        if len(self.mode_groups_) == 1 and self.mode_groups_[0].size > 1:
            self.regressor_ = regressor.fit(X, A[:, self.mode_groups_[0]])
        else:
            self.regressor_ = ColumnGroupRegressor(regressor, groups=self.mode_groups_).fit(X, A)
        self.n_points_ = Y.shape[1]
        return self

    def truncate(self, r: int) -> PODSurrogate:
        """Return a fitted copy that uses only the first ``r`` POD modes (no refit).

        The first ``r`` modes of an SVD do not depend on how many are kept, so
        with ``mode_groups="separate"`` (one regressor per mode, each fitted on
        its own amplitude) the result equals the model fitted with
        ``basis=PODBasis(n_components=r)``, at no cost. With shared groups the
        regressors keep the hyperparameters fitted on all their modes and only
        the first ``r`` amplitudes are used (a refit on ``r`` modes could group
        and fit them differently).

        Parameters
        ----------
        r : int >= 1
            Modes to keep (at most ``basis_.n_components_``; a larger value
            keeps them all).

        Returns
        -------
        PODSurrogate
            Fitted, with ``basis`` set to ``PODBasis(n_components=r)`` (same
            centering) so that ``clone`` of it refits with ``r`` modes.
        """
        check_is_fitted(self)
        r = check_scalar(r, "r", Interval(int, 1, None), owner="PODSurrogate.truncate")
        import copy

        b = self.basis_
        r = min(r, b.n_components_)
        out = copy.copy(self)
        basis = copy.copy(b)
        basis.components_ = b.components_[:r].copy()
        basis.singular_values_ = b.singular_values_[:r].copy()
        basis.n_components_ = r
        params = _clone_basis(self.basis).get_params()
        basis.n_components, basis.energy = r, None
        out.basis_ = basis
        out.basis = PODBasis(**{**params, "n_components": r, "energy": None})
        k = min(r, self.n_modes_regressed_)
        out.n_modes_regressed_ = k
        reg = self.regressor_
        if k < self.n_modes_regressed_:
            if not isinstance(reg, ColumnGroupRegressor):
                reg = ColumnGroupRegressor._from_fitted(
                    reg, self.n_modes_regressed_, (0, self.n_features_in_)
                )
            reg = reg.first_columns(k)
        out.regressor_ = reg
        out.mode_groups_ = [g[g < k] for g in self.mode_groups_ if g.min() < k]
        return out

    def _pad_amplitudes(self, A):
        """Regressed amplitudes, shape (n, n_modes_regressed_), padded with the zero modes."""
        A = np.asarray(A, dtype=float).reshape(-1, self.n_modes_regressed_)
        out = np.zeros((A.shape[0], self.basis_.n_components_))
        out[:, : self.n_modes_regressed_] = A
        return out

    def predict_amplitudes(self, X):
        """Predicted scaled modal amplitudes at ``X`` (PCA convention, ``basis_.transform``).

        Parameters
        ----------
        X : array_like of shape (n, n_features)

        Returns
        -------
        ndarray of shape (n, basis_.n_components_)
            Modes beyond ``n_modes_regressed_`` are zero.
        """
        check_is_fitted(self)
        check_numeric(X, "X")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._pad_amplitudes(self.regressor_.predict(X))

    def predict(self, X, return_std=False):
        """Predicted fields at ``X``.

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Also return the field standard deviation from the regressor's
            modal standard deviations, the modes taken as independent:
            ``sqrt(sum_k phi_k(x)^2 s_k^2)`` (needs a regressor with
            ``predict(X, return_std=True)``, e.g. Kriging). The truncation
            error of the basis is not included.

        Returns
        -------
        ndarray of shape (n, n_points)
        ndarray of shape (n, n_points), only with ``return_std``
        """
        check_is_fitted(self)
        if not return_std:
            fields = self.basis_.inverse_transform(self.predict_amplitudes(X))
            return fields[:, 0] if self._single else fields
        check_numeric(X, "X")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        A, S = self.regressor_.predict(X, return_std=True)
        return self._fields_and_std(A, S)

    def _fields_and_std(self, A, S):
        k = self.n_modes_regressed_
        fields = self.basis_.inverse_transform(self._pad_amplitudes(A))
        std = _field_std(
            lambda B: self.basis_.inverse_transform(self._pad_amplitudes(B)),
            np.asarray(S, dtype=float).reshape(-1, k),
        )
        if self._single:
            return fields[:, 0], std[:, 0]
        return fields, std

    @available_if(_regressor_has_loo)
    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out fields (when the regressor has ``loo_predict``).

        Returns the ``(n_samples, n_points)`` fields predicted at each training
        input by the model without that sample. The regressor's
        hyperparameters (e.g. the Kriging theta) **and the POD basis** are held
        fixed. With all modes retained and a linear predictor (Kriging with a
        constant term in its trend), fixing the basis is exact: each left-out
        field is the same linear combination of the remaining fields as after a
        refit at the same theta. With a truncated basis the left-out snapshot
        still shaped the modes, so the estimate is slightly optimistic.

        Only available when the regressor offers ``loo_predict``; otherwise
        :func:`romkit.validation.leave_one_out` falls back to refitting.

        Parameters
        ----------
        return_std : bool, default False
            Also return the field standard deviation of each leave-one-out
            error from the modal ones (Dubrule's, per mode group; the modes
            taken as independent, as :meth:`predict`).

        Returns
        -------
        ndarray of shape (n_samples, n_points)
        ndarray of shape (n_samples, n_points), only with ``return_std``
        """
        check_is_fitted(self)
        if return_std:
            return self._fields_and_std(*self.regressor_.loo_predict(return_std=True))
        fields = self.basis_.inverse_transform(self._pad_amplitudes(self.regressor_.loo_predict()))
        return fields[:, 0] if self._single else fields


class MultiFidelityPOD(_IntegratedQuantitiesMixin, RegressorMixin, BaseEstimator):
    """Multi-fidelity field surrogate: expensive POD basis + co-Kriging of modal coefficients.

    The pre-processing block of Fig. 2.6: the SVD of the expensive snapshots
    gives the basis ``Xi = U_e S_e``; the expensive coefficients are the rows of
    ``V_e`` and the cheap snapshots are projected onto the same basis,
    ``V_c^T = S_e^-1 U_e^T p_c`` (Eq. 2.28-2.30); a co-Kriging maps inputs to
    the coefficients, and a field is reconstructed as ``p_hat = Xi v_hat``.

    Parameters
    ----------
    basis : PODBasis, optional
        Unfitted basis for the expensive snapshots (cloned). Default
        ``PODBasis()``: all modes, as the dissertation (Fig. 4.8 shows that
        an ``energy`` truncation loses little).
    cokriging : CoKriging, optional
        Unfitted co-Kriging (cloned). Default ``CoKriging()``: the recursive
        ``rho="mle"`` fit for groups of several modes and for nested designs
        (expensive sites among the cheap ones), the joint fit of both levels for
        a single-mode group on a non-nested design; the dissertation's fast rho
        is ``CoKriging(rho="fast")``.
    functionals : array_like of shape (n_quantities, n_points), optional
        Linear functionals for :meth:`predict_integrated` (forces, moments,
        generalized forces).
    mode_groups : "auto", "separate" or int >= 1, default "auto"
        Modes fitted in groups of similar (expensive) amplitude variance, each
        with its own co-Kriging, as in :class:`PODSurrogate`; ``1`` fits all
        modes with one co-Kriging (shared correlation per level, the
        dissertation's setting).

    Attributes
    ----------
    basis_ : PODBasis
    cokriging_ : CoKriging or ModeGroups
        One fitted co-Kriging, or a :class:`ModeGroups` of one per group.
    mode_groups_ : list of numpy.ndarray
    n_features_in_ : int
    n_points_ : int
    """

    def __init__(self, basis=None, cokriging=None, functionals=None, mode_groups="auto"):
        self.basis = basis
        self.cokriging = cokriging
        self.functionals = functionals
        self.mode_groups = mode_groups

    def fit(self, X_cheap, P_cheap, X_exp, P_exp):
        """Build the expensive basis, project both snapshot sets and fit the co-Kriging.

        Parameters
        ----------
        X_cheap : array_like of shape (n_cheap, n_features)
        P_cheap : array_like of shape (n_cheap, n_points)
            Cheap snapshots, one field per row.
        X_exp : array_like of shape (n_exp, n_features)
        P_exp : array_like of shape (n_exp, n_points)
            Expensive snapshots on the same points.

        Returns
        -------
        self
        """
        Pe = _check_fields(P_exp, "P_exp")
        Pc = _check_fields(P_cheap, "P_cheap")
        if Pc.shape[1] != Pe.shape[1]:
            raise ValueError(
                f"`P_cheap` and `P_exp` must have the same number of points (columns); got "
                f"{Pc.shape[1]} and {Pe.shape[1]}."
            )
        from romkit._cokriging import CoKriging

        basis = _clone_basis(self.basis)
        groups = _check_mode_groups(self.mode_groups, "MultiFidelityPOD")
        if self.cokriging is not None and not isinstance(self.cokriging, CoKriging):
            raise ValueError(
                f"`cokriging` must be a CoKriging or None; got {type(self.cokriging).__name__}."
            )
        if self.functionals is not None:
            _check_functionals(self.functionals, Pe.shape[1])
        self.basis_ = basis.fit(Pe)
        Ve = self.basis_.project(Pe)  # rows of V_e
        Vc = self.basis_.project(Pc)  # Eq. 2.30
        ck = CoKriging() if self.cokriging is None else clone(self.cokriging)
        # groups by the variance of the expensive amplitudes in field units (V S)
        self.mode_groups_ = group_modes(Ve * self.basis_.singular_values_, groups)

        def fit(est, g, single):
            cols = g[0] if single else g
            return est.fit(X_cheap, Vc[:, cols], X_exp, Ve[:, cols])

        self.cokriging_ = _fit_groups(ck, self.mode_groups_, fit)
        self.n_features_in_ = int(np.asarray(X_exp).shape[1])  # validated by CoKriging.fit
        self.n_points_ = Pe.shape[1]
        return self

    def predict_coefficients(self, X):
        """Co-Kriging prediction of the modal coefficients ``v_hat`` (rows of ``V``, Eq. 2.30).

        Parameters
        ----------
        X : array_like of shape (n, n_features)

        Returns
        -------
        ndarray of shape (n, basis_.n_components_)
        """
        check_is_fitted(self)
        V = np.asarray(self.cokriging_.predict(X), dtype=float)
        return V.reshape(V.shape[0], -1)

    def predict(self, X, return_std=False):
        """Predicted fields ``p_hat = Xi v_hat`` at ``X`` (Fig. 2.6).

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Also return the field standard deviation from the co-Kriging
            standard deviations of the coefficients (modes independent).

        Returns
        -------
        ndarray of shape (n, n_points)
        ndarray of shape (n, n_points), only with ``return_std``
        """
        check_is_fitted(self)
        if not return_std:
            return self.basis_.reconstruct(self.predict_coefficients(X))
        V, S = self.cokriging_.predict(X, return_std=True)
        return self._fields_and_std(V, S)

    def _fields_and_std(self, V, S):
        V = np.asarray(V, dtype=float)
        V = V.reshape(V.shape[0], -1)
        S = np.asarray(S, dtype=float).reshape(V.shape)
        return self.basis_.reconstruct(V), _field_std(self.basis_.reconstruct, S)

    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out fields at the expensive points.

        The cheap level, ``rho``, the difference theta and the POD basis are
        held fixed (see :meth:`CoKriging.loo_predict`).

        Parameters
        ----------
        return_std : bool, default False
            Also return the field standard deviation (see :meth:`predict`).

        Returns
        -------
        ndarray of shape (n_exp, n_points)
        ndarray of shape (n_exp, n_points), only with ``return_std``
        """
        check_is_fitted(self)
        if return_std:
            return self._fields_and_std(*self.cokriging_.loo_predict(return_std=True))
        V = np.asarray(self.cokriging_.loo_predict(), dtype=float)
        return self.basis_.reconstruct(V.reshape(V.shape[0], -1))

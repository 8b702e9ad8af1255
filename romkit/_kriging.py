"""Universal Kriging in the DACE tradition (dissertation Sec. 2.1, 2.3.2-2.3.3).

The model is ``y(x) = f(x)^T beta + z(x)`` with a polynomial trend ``f`` of
total order ``poly`` (0-3) on normalized inputs and a stationary Gaussian
process ``z`` with anisotropic correlation ``R(x, x') = psi(x - x'; theta)``.
The correlation parameters are fitted by maximizing the concentrated
(profile) likelihood over ``log(theta)`` with analytic gradients (L-BFGS-B)
from a few deterministic, seeded starts. Several outputs share one
correlation model, so each likelihood evaluation costs one Cholesky
factorization whatever the number of outputs.

Notation (all on normalized data): ``R = Psi + nugget * I`` (n x n),
``R = L L^T``, ``F`` the trend matrix (n x p), ``F~ = L^-1 F = Q G`` (thin QR),
``y~ = L^-1 y``, ``beta = G^-1 Q^T y~`` (generalized least squares),
``rho = y~ - F~ beta``, ``sigma2 = |rho|^2 / n`` and ``alpha = L^-T rho``.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import linalg
from scipy.linalg import blas, lapack
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit.utils import check_array, check_positive

__all__ = [
    "EXPECTED_FAILED_CHECKS",
    "IllConditionedWarning",
    "Kriging",
    "OptimizationRun",
    "n_trend_terms",
    "trend_powers",
]

_CORRS = ("gauss", "matern52", "exp")
_EPS = np.finfo(float).eps
_MAX_NUGGET = 1e-1  # R + 0.1 I is always numerically positive definite
_SQRT5 = math.sqrt(5.0)
_N_SCAN = 9  # isotropic theta values scanned for the first start

#: scikit-learn estimator checks that Kriging fails by design, with the reason
#: (pass to ``parametrize_with_checks(..., expected_failed_checks=...)``).
EXPECTED_FAILED_CHECKS: dict[str, str] = {
    "check_positive_only_tag_during_fit": (
        "the check fits on the iris data, which has duplicated rows; an interpolating Kriging "
        "model is singular at duplicated sites, so fit raises a ValueError by design "
        "(a fixed nugget > 0 accepts them)"
    ),
}


class IllConditionedWarning(RuntimeWarning):
    """The correlation matrix was ill-conditioned and the nugget was raised."""


@dataclass(frozen=True)
class OptimizationRun:
    """One L-BFGS-B run of the likelihood maximization.

    Attributes
    ----------
    theta_start : numpy.ndarray
        Starting correlation parameters, shape (n_features,).
    theta : numpy.ndarray
        Final correlation parameters of this run.
    log_likelihood : float
        Concentrated log-likelihood at ``theta`` (normalized data, summed over outputs).
    n_evaluations : int
        Likelihood (and gradient) evaluations used.
    converged : bool
        Whether L-BFGS-B reported success.
    message : str
        L-BFGS-B status message.
    """

    theta_start: np.ndarray
    theta: np.ndarray
    log_likelihood: float
    n_evaluations: int
    converged: bool
    message: str


# --------------------------------------------------------------------------
# trend
# --------------------------------------------------------------------------
def trend_powers(poly: int, n_features: int) -> np.ndarray:
    """Exponents of all monomials of total order <= ``poly`` in ``n_features`` variables.

    Parameters
    ----------
    poly : int
        Total polynomial order (0, 1, 2 or 3).
    n_features : int
        Number of input variables.

    Returns
    -------
    numpy.ndarray
        Integer array of shape (n_terms, n_features); row ``t`` holds the
        exponents of monomial ``t`` (constant first, then by increasing order).
    """
    rows = []
    for order in range(poly + 1):
        for combo in itertools.combinations_with_replacement(range(n_features), order):
            row = np.zeros(n_features, dtype=int)
            for k in combo:
                row[k] += 1
            rows.append(row)
    return np.array(rows, dtype=int).reshape(len(rows), n_features)


def n_trend_terms(poly: int, n_features: int) -> int:
    """Count the trend terms of a total-order ``poly`` polynomial: C(n_features + poly, poly).

    Parameters
    ----------
    poly : int
        Total polynomial order.
    n_features : int
        Number of input variables.

    Returns
    -------
    int
    """
    return math.comb(int(n_features) + int(poly), int(poly))


def _trend_matrix(Xn: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Evaluate the monomials ``powers`` at the (normalized) points ``Xn``."""
    n = Xn.shape[0]
    F = np.ones((n, powers.shape[0]))
    for t, row in enumerate(powers):
        for k in np.flatnonzero(row):
            F[:, t] *= Xn[:, k] ** row[k]
    return F


def _check_poly(value, name: str, owner: str) -> int:
    """Validate a trend order: an int in {0, 1, 2, 3} (shared by Kriging and CoKriging)."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or value not in (0, 1, 2, 3)
    ):
        raise ValueError(
            f"The '{name}' parameter of {owner} must be an int in {{0, 1, 2, 3}}. "
            f"Got {value!r} instead."
        )
    return int(value)


def _mean_std(A: np.ndarray, *, unit_if_zero: bool = False):
    """Column means and standard deviations (``ddof=1``) without overflow or underflow.

    The deviations are scaled by their largest magnitude before squaring, so data of
    order 1e200 or 1e-300 get a finite, nonzero std (``A.std`` returns inf or 0 there,
    which turned into NaN predictions or a misleading singular-matrix error). With
    ``unit_if_zero`` a zero std (constant column) is replaced by 1.
    """
    mean = A.mean(axis=0)
    dev = A - mean
    scale = np.max(np.abs(dev), axis=0)
    safe = np.where(scale > 0, scale, 1.0)
    std = safe * np.sqrt(np.sum((dev / safe) ** 2, axis=0) / max(A.shape[0] - 1, 1))
    std = np.where(scale > 0, std, 0.0)
    if unit_if_zero:
        std = np.where(std > 0, std, 1.0)
    return mean, std


def _nugget_ladder(n: int, nugget) -> list[float]:
    """Nuggets to try in turn (shared by Kriging and CoKriging's likelihood).

    ``[nugget]`` if fixed, else DACE's ``(10 + n) eps`` times ``10**k`` up to ``_MAX_NUGGET``.
    """
    if nugget is not None:
        return [float(nugget)]
    base = (10 + n) * _EPS
    return [base * 10.0**i for i in range(int(np.ceil(np.log10(_MAX_NUGGET / base))) + 1)]


# --------------------------------------------------------------------------
# correlation functions
# --------------------------------------------------------------------------
def _correlation(A: np.ndarray, B: np.ndarray | None, theta: np.ndarray, corr: str):
    """Correlation matrix between rows of ``A`` and rows of ``B`` (``B=None``: A with itself).

    Returns ``(Psi, G)`` where, for the squared-distance kernels (gauss,
    matern52), ``dPsi/dlog(theta_k) = theta_k * (a_k - b_k)^2 * G``; for "exp"
    ``G`` is ``None``.
    """
    if corr == "exp":
        d1 = cdist(A * theta, A * theta if B is None else B * theta, "cityblock")
        return np.exp(-d1), None
    s = np.sqrt(theta)
    d2 = cdist(A * s, A * s if B is None else B * s, "sqeuclidean")
    if corr == "gauss":
        psi = np.exp(-d2)
        return psi, -psi
    h = np.sqrt(d2)
    e = np.exp(-_SQRT5 * h)
    psi = (1.0 + _SQRT5 * h + (5.0 / 3.0) * d2) * e
    return psi, -(5.0 / 6.0) * (1.0 + _SQRT5 * h) * e


def _cholesky(Psi: np.ndarray, nugget: float):
    """Lower Cholesky factor of ``Psi + nugget I`` or ``None`` if not positive definite."""
    R = Psi.copy()
    R.flat[:: R.shape[0] + 1] += nugget
    c, info = lapack.dpotrf(R, lower=1, clean=1, overwrite_a=1)
    if info != 0 or not np.all(np.isfinite(np.diag(c))):
        return None
    return c


@dataclass
class _Fit:
    """Everything computed at one theta (internal)."""

    L: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    beta: np.ndarray
    rho: np.ndarray
    sigma2: np.ndarray
    logdet: float
    loglik: float
    nugget: float
    Psi: np.ndarray
    dPsi: np.ndarray | None
    obj_var: np.ndarray  # process variance per output as seen by the objective


def _fit_at(theta, Xn, F, Y, corr, nuggets, pooled=False):
    """Fit the GLS trend at ``theta`` trying each nugget of the ladder in turn.

    ``pooled=False``: one process variance per output (sum of per-output
    concentrated log-likelihoods); ``pooled=True``: one common variance for all
    (normalized) outputs, DACE's objective ``(sum_j sigma2_j) |R|^(1/n)``.
    Returns ``None`` when no nugget gives a positive definite matrix.
    """
    n, m = Y.shape
    Psi, dPsi = _correlation(Xn, None, theta, corr)
    for nug in nuggets:
        L = _cholesky(Psi, nug)
        if L is None:
            continue
        Ft = linalg.solve_triangular(L, F, lower=True, check_finite=False)
        Yt = linalg.solve_triangular(L, Y, lower=True, check_finite=False)
        Q, G = linalg.qr(Ft, mode="economic", check_finite=False)
        dG = np.abs(np.diag(G))
        if dG.min() <= 1e-12 * max(dG.max(), 1e-300):
            continue
        beta = linalg.solve_triangular(G, Q.T @ Yt, lower=False, check_finite=False)
        rho = Yt - Ft @ beta
        sigma2 = np.einsum("ij,ij->j", rho, rho) / n
        if not np.all(np.isfinite(sigma2)):
            continue
        # an output exactly in the trend space has sigma2 ~ 0: keep the log finite
        sigma2 = np.maximum(sigma2, 1e-30 * np.mean(Y**2, axis=0) + 1e-300)
        logdet = 2.0 * np.sum(np.log(np.diag(L)))
        obj_var = np.full(m, sigma2.mean()) if pooled else sigma2
        loglik = -0.5 * n * np.sum(np.log(2.0 * np.pi * obj_var) + 1.0) - 0.5 * m * logdet
        return _Fit(L, Q, G, beta, rho, sigma2, logdet, float(loglik), nug, Psi, dPsi, obj_var)
    return None


def _gradient(fit: _Fit, theta, Xn, corr):
    """Analytic gradient of the concentrated log-likelihood w.r.t. log(theta).

    ``d l / d log theta_k = 1/2 sum_il W_il dR_il/dlog theta_k`` with
    ``W = sum_j alpha_j alpha_j^T / sigma2_j - m R^-1`` (beta and sigma2 at
    their optimum, so their own derivatives drop out).
    """
    n, m = fit.rho.shape
    A = linalg.solve_triangular(
        fit.L, fit.rho / np.sqrt(fit.obj_var), lower=True, trans="T", check_finite=False
    )
    # lower triangles only (W and the kernel derivative are symmetric, D_ii = 0):
    # sum_il W_il dR_il = 2 sum_{i>=l} W_il dR_il
    W = blas.dsyrk(1.0, A, lower=1)
    Rinv, _ = lapack.dpotri(fit.L, lower=1)
    W -= m * np.tril(Rinv)
    if corr == "exp":
        M = W * fit.Psi
        g = np.empty(Xn.shape[1])
        for k in range(Xn.shape[1]):
            g[k] = -theta[k] * np.sum(M * np.abs(Xn[:, k, None] - Xn[None, :, k]))
        return g
    M = W * fit.dPsi
    # sum_{i>=l} M_il (x_ik - x_lk)^2 = sum_i x_ik^2 (M 1)_i + sum_l x_lk^2 (1^T M)_l
    #                                   - 2 x_k^T M x_k
    X2 = Xn**2
    quad = np.einsum("ik,ik->k", Xn, M @ Xn)
    return theta * (X2.T @ M.sum(axis=1) + X2.T @ M.sum(axis=0) - 2.0 * quad)


# --------------------------------------------------------------------------
# estimator
# --------------------------------------------------------------------------
class Kriging(RegressorMixin, BaseEstimator):
    """Universal Kriging regressor (DACE-style), single- or multi-output.

    Parameters
    ----------
    poly : int, default 0
        Total order of the polynomial trend: 0 (ordinary Kriging), 1, 2 or 3.
        All monomials up to that order in the normalized inputs are used
        (``n_trend_terms(poly, d) = C(d + poly, poly)`` terms).
    corr : {"gauss", "matern52", "exp"}, default "gauss"
        Correlation function, with ``h2 = sum_k theta_k (x_k - x'_k)^2`` on
        normalized inputs: "gauss" ``exp(-h2)`` (DACE ``corrgauss``);
        "matern52" ``(1 + sqrt(5) h + 5/3 h2) exp(-sqrt(5) h)`` with ``h = sqrt(h2)``;
        "exp" ``exp(-sum_k theta_k |x_k - x'_k|)`` (DACE ``correxp``).
    theta0 : float or array-like of shape (n_features,), optional
        Starting (``optimize=True``) or fixed (``optimize=False``) correlation
        parameters; a scalar is broadcast. With ``optimize=True`` the start is
        clipped into ``theta_bounds``; ``None`` (only with ``optimize=True``)
        starts from the best of 9 isotropic values log-spaced across the
        bounds (likelihood scan).
    theta_bounds : tuple (low, high), default (1e-3, 1e2)
        Bounds of theta during optimization; each of ``low`` and ``high`` is a
        scalar (broadcast) or an array of shape (n_features,). The
        dissertation used [1, 200] with DACE.
    optimize : bool, default True
        Maximize the concentrated likelihood over ``log(theta)``. ``False``
        uses ``theta0`` unchanged (needed for fixed-theta validation and
        by :class:`romkit.CoKriging`).
    normalize : bool, default True
        Normalize inputs and each output column by mean and standard
        deviation (``ddof=1``, as DACE). Constant input columns are left
        unscaled.
    nugget : float, optional
        ``None``: start from DACE's ``(10 + n) eps`` and raise it by factors
        of 10 (up to 0.1), with an :class:`IllConditionedWarning`, when the
        correlation matrix is not numerically positive definite at the final
        theta. A float ``>= 0`` is used as given (duplicated sites are then
        allowed when it is ``> 0``); a ValueError is raised if it is too small.
    output_variance : {"pooled", "separate"}, default "pooled"
        Multi-output objective (see Notes): one process variance for all
        normalized outputs (DACE) or one per output.
    n_starts : int, default 3
        Number of L-BFGS-B runs: the first from ``theta0`` (or the scan),
        the others from log-uniform points drawn with ``random_state`` within
        the bounds and within a factor 10 of the first start, per feature.
    random_state : int, RandomState or None, default 0
        Seed of the extra starting points.

    Attributes
    ----------
    theta_ : numpy.ndarray of shape (n_features,)
        Correlation parameters (for normalized inputs).
    beta_ : numpy.ndarray of shape (p,) or (p, m)
        GLS trend coefficients, for normalized inputs and outputs.
    sigma2_ : float or numpy.ndarray of shape (m,)
        Process variance per output, in the units of ``y`` squared.
    nugget_ : float
        Nugget added to the diagonal of the correlation matrix at ``theta_``.
    log_likelihood_ : float
        Concentrated log-likelihood at ``theta_`` on the normalized data,
        summed over outputs.
    n_trend_terms_ : int
        Number of trend terms ``p``.
    n_features_in_ : int
        Number of input features.
    X_train_, y_train_ : numpy.ndarray
        Training data as given (``y_train_`` keeps the shape of ``y``).
    optimization_runs_ : list of OptimizationRun
        One entry per L-BFGS-B run (empty when ``optimize=False``).

    Notes
    -----
    Multi-output objective. The outputs are normalized separately and share
    one correlation matrix. With ``output_variance="pooled"`` (default) all
    normalized outputs also share one process variance in the objective,
    ``l = -nm/2 log(mean_j sigma2_j) - m/2 log|R| + const``, which is
    minimizing DACE's ``(sum_j sigma2_j) |R|^(1/n)``; with ``"separate"`` each
    output has its own variance, ``l = -n/2 sum_j log(sigma2_j) - m/2 log|R|``,
    i.e. minimizing ``(prod_j sigma2_j)^(1/m) |R|^(1/n)`` (geometric instead of
    arithmetic mean; smooth outputs weigh more). Both are exact likelihoods of
    a model; for one output they coincide. On the 200-output benchmark the
    pooled objective gave the lower hold-out error. Predictions and their
    standard deviations always use the per-output ``sigma2_``. One Cholesky
    factorization (plus one inverse for the gradient) is computed per
    evaluation whatever ``m``.

    Duplicated sites make the interpolating model singular: with the
    default ``nugget=None`` (or ``nugget=0``) they raise a ValueError.
    """

    def __init__(
        self,
        poly=0,
        corr="gauss",
        theta0=None,
        theta_bounds=(1e-3, 1e2),
        optimize=True,
        normalize=True,
        nugget=None,
        n_starts=3,
        random_state=0,
        output_variance="pooled",
    ):
        self.poly = poly
        self.corr = corr
        self.theta0 = theta0
        self.theta_bounds = theta_bounds
        self.optimize = optimize
        self.normalize = normalize
        self.nugget = nugget
        self.n_starts = n_starts
        self.random_state = random_state
        self.output_variance = output_variance

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags

    # ------------------------------------------------------------------
    def _check_params(self, d: int):
        _check_poly(self.poly, "poly", "Kriging")
        for name in ("optimize", "normalize"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(
                    f"The '{name}' parameter of Kriging must be True or False. "
                    f"Got {getattr(self, name)!r} instead."
                )
        if self.corr not in _CORRS:
            raise ValueError(
                f"The 'corr' parameter of Kriging must be one of {_CORRS}. "
                f"Got {self.corr!r} instead."
            )
        if self.output_variance not in ("separate", "pooled"):
            raise ValueError(
                "The 'output_variance' parameter of Kriging must be one of "
                f"('separate', 'pooled'). Got {self.output_variance!r} instead."
            )
        if (
            not isinstance(self.n_starts, int | np.integer)
            or isinstance(self.n_starts, bool)
            or self.n_starts < 1
        ):
            raise ValueError(
                f"The 'n_starts' parameter of Kriging must be an int >= 1. "
                f"Got {self.n_starts!r} instead."
            )
        try:
            lo, hi = self.theta_bounds
        except (TypeError, ValueError):
            raise ValueError(
                "The 'theta_bounds' parameter of Kriging must be a pair (low, high). "
                f"Got {self.theta_bounds!r} instead."
            ) from None
        lo = self._broadcast(lo, "theta_bounds[0]", d)
        hi = self._broadcast(hi, "theta_bounds[1]", d)
        if np.any(lo <= 0) or np.any(hi < lo):
            raise ValueError(
                "The 'theta_bounds' parameter of Kriging must satisfy "
                "0 < low <= high. "
                f"Got {self.theta_bounds!r} instead."
            )
        theta0 = None
        if self.theta0 is not None:
            theta0 = self._broadcast(self.theta0, "theta0", d)
            if np.any(theta0 <= 0):
                raise ValueError(
                    f"The 'theta0' parameter of Kriging must be > 0. Got {self.theta0!r} instead."
                )
        elif not self.optimize:
            raise ValueError(
                "The 'theta0' parameter of Kriging must be given when optimize=False. "
                "Got None instead."
            )
        if self.nugget is not None:
            check_positive(self.nugget, "nugget", strict=False)
        return theta0, lo, hi

    @staticmethod
    def _broadcast(value, name, d):
        arr = check_array(value, name, ndim=(0, 1)).ravel()
        if arr.size == 1:
            return np.full(d, float(arr[0]))
        if arr.size != d:
            raise ValueError(
                f"`{name}` must be a scalar or have one entry per feature ({d}); "
                f"got {arr.size} entries."
            )
        return arr.astype(float)

    # ------------------------------------------------------------------
    def fit(self, X, y):
        """Fit the trend, the process variance and (optionally) theta.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Sample sites.
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
            Observations; several outputs share one correlation model.

        Returns
        -------
        self : Kriging
        """
        try:
            X, y = validate_data(
                self,
                X,
                y,
                multi_output=True,
                y_numeric=True,
                dtype=np.float64,
                ensure_min_samples=2,
                allow_nd=True,
            )
        except ValueError as exc:
            if "inconsistent numbers of samples" in str(exc):
                raise ValueError(f"`y` must have one row per row of `X`: {exc}") from None
            raise
        if X.ndim != 2:
            raise ValueError(
                f"`X` must be 2-D (n_samples, n_features); got an array of shape {X.shape}."
            )
        y = np.asarray(y, dtype=float)
        if y.ndim > 2:
            raise ValueError(f"`y` must be 1-D or 2-D; got shape {y.shape}.")
        Y = y.reshape(len(y), -1)
        n, d = X.shape
        theta0, lo, hi = self._check_params(d)
        p = n_trend_terms(self.poly, d)
        if n <= p:
            raise ValueError(
                f"`X` has {n} samples but poly={self.poly} with {d} features has {p} "
                f"trend terms; Kriging needs more samples than trend terms."
            )
        ptp = np.ptp(Y, axis=0)
        if np.any(ptp == 0):
            cols = np.flatnonzero(ptp == 0).tolist()
            raise ValueError(
                f"`y` has constant output column(s) {cols}; a constant output has "
                "zero process variance and cannot be modelled."
            )
        if self.nugget is None or float(self.nugget) == 0.0:
            _, idx, counts = np.unique(X, axis=0, return_index=True, return_counts=True)
            if np.any(counts > 1):
                dup = np.sort(idx[counts > 1]).tolist()[:10]
                raise ValueError(
                    f"`X` has duplicated sites (first occurrences at rows {dup}); "
                    "the interpolating Kriging model is singular there. Remove or "
                    "average them, or set a fixed nugget > 0."
                )

        if self.normalize:
            x_mean, x_std = _mean_std(X, unit_if_zero=True)
            y_mean, y_std = _mean_std(Y)
        else:
            x_mean, x_std = np.zeros(d), np.ones(d)
            y_mean, y_std = np.zeros(Y.shape[1]), np.ones(Y.shape[1])
        Xn = (X - x_mean) / x_std
        Yn = (Y - y_mean) / y_std
        powers = trend_powers(self.poly, d)
        F = _trend_matrix(Xn, powers)
        sv = linalg.svdvals(F)
        if sv[-1] <= 1e-10 * sv[0]:
            raise ValueError(
                f"`X` makes the poly={self.poly} trend matrix rank deficient "
                f"(condition number {sv[0] / max(sv[-1], 1e-300):.3g}); a constant "
                "or collinear input column cannot carry a polynomial trend."
            )

        ladder = _nugget_ladder(n, self.nugget)

        runs = []
        if self.optimize:
            theta, runs = self._optimize(Xn, F, Yn, theta0, lo, hi, ladder)
        else:
            theta = theta0
        pooled = self.output_variance == "pooled"
        fit = _fit_at(theta, Xn, F, Yn, self.corr, ladder, pooled)
        if fit is None:
            if self.nugget is not None:
                raise ValueError(
                    f"`nugget`={self.nugget!r} is too small: the correlation "
                    "matrix is "
                    f"not positive definite at theta={theta}. Use nugget=None for "
                    "automatic escalation or a larger value."
                )
            raise ValueError(
                f"The correlation matrix is not positive definite at theta={theta} "
                f"even with nugget={ladder[-1]:g}; check `X` for (near) duplicates."
            )
        if self.nugget is None and fit.nugget > ladder[0]:
            warnings.warn(
                f"Kriging: correlation matrix ill-conditioned at theta={theta}; nugget "
                f"raised from {ladder[0]:.3g} to {fit.nugget:.3g}.",
                IllConditionedWarning,
                stacklevel=2,
            )

        single = y.ndim == 1
        self.X_train_ = X
        self.y_train_ = y
        self.theta_ = np.asarray(theta, dtype=float)
        self.beta_ = fit.beta[:, 0].copy() if single else fit.beta
        sigma2 = fit.sigma2 * y_std**2
        self.sigma2_ = float(sigma2[0]) if single else sigma2
        self.nugget_ = float(fit.nugget)
        self.log_likelihood_ = fit.loglik
        self.n_trend_terms_ = p
        self.optimization_runs_ = runs
        self._x_mean, self._x_std, self._y_mean, self._y_std = x_mean, x_std, y_mean, y_std
        self._Xn, self._powers, self._single = Xn, powers, single
        self._L, self._Q, self._G, self._rho = fit.L, fit.Q, fit.G, fit.rho
        self._sigma2n = fit.sigma2
        self._gamma = linalg.solve_triangular(
            fit.L, fit.rho, lower=True, trans="T", check_finite=False
        )
        return self

    def _optimize(self, Xn, F, Yn, theta0, lo, hi, ladder):
        n, d = Xn.shape
        m = Yn.shape[1]
        scale = 1.0 / (n * m)
        corr = self.corr
        pooled = self.output_variance == "pooled"
        scan = []
        if theta0 is None:
            # isotropic scan over the bounds (likelihood only, no gradient); the best point
            # is the first start: anisotropic local searches from one default point miss
            # the small-theta (near-polynomial) optimum of smooth functions
            grid = np.exp(np.linspace(np.mean(np.log(lo)), np.mean(np.log(hi)), _N_SCAN))
            for g in grid:
                th = np.clip(np.full(d, g), lo, hi)
                fit = _fit_at(th, Xn, F, Yn, corr, ladder, pooled)
                if fit is not None:
                    scan.append((fit.loglik, th))
            theta0 = max(scan, key=lambda t: t[0])[1] if scan else np.sqrt(lo * hi)
        start0 = np.clip(theta0, lo, hi)
        rng = check_random_state(self.random_state)
        starts = [start0]
        llo = np.maximum(np.log(lo), np.log(start0) - np.log(10.0))
        lhi = np.minimum(np.log(hi), np.log(start0) + np.log(10.0))
        for _ in range(int(self.n_starts) - 1):
            starts.append(np.exp(rng.uniform(llo, lhi)))
        bounds = list(zip(np.log(lo), np.log(hi)))
        worst = [0.0]  # largest objective seen; returned (plus a margin) where R is singular

        def objective(logt):
            theta = np.exp(logt)
            fit = _fit_at(theta, Xn, F, Yn, corr, ladder, pooled)
            if fit is None:  # only with a fixed, too small nugget
                return worst[0] + 10.0, np.zeros(d)
            g = _gradient(fit, theta, Xn, corr)
            val = -fit.loglik * scale
            worst[0] = max(worst[0], val)
            return val, -g * scale

        runs, best, best_val = [], None, np.inf
        for s in starts:
            res = minimize(
                objective,
                np.log(s),
                jac=True,
                method="L-BFGS-B",
                bounds=bounds,
                options={"maxiter": 200},
            )
            theta = np.exp(res.x)
            runs.append(
                OptimizationRun(
                    theta_start=s,
                    theta=theta,
                    log_likelihood=-res.fun / scale,
                    n_evaluations=int(res.nfev),
                    converged=bool(res.success),
                    message=str(res.message),
                )
            )
            if res.fun < best_val:
                best, best_val = theta, res.fun
        if best is None:
            best = start0
        return best, runs

    # ------------------------------------------------------------------
    def _as_output(self, Yn):
        out = Yn * self._y_std + self._y_mean
        return out[:, 0] if self._single else out

    def predict(self, X, return_std=False):
        """Kriging predictor (BLUP) and optionally its standard error.

        Parameters
        ----------
        X : array-like of shape (n_points, n_features)
            Prediction sites.
        return_std : bool, default False
            Also return the standard deviation from DACE's mean squared error
            ``sigma2 (1 + u^T (F^T R^-1 F)^-1 u - r^T R^-1 r)``,
            ``u = F^T R^-1 r - f``.

        Returns
        -------
        mean : numpy.ndarray of shape (n_points,) or (n_points, n_outputs)
        std : numpy.ndarray, same shape as ``mean``
            Only when ``return_std`` is True.
        """
        check_is_fitted(self, "theta_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        Xn = (X - self._x_mean) / self._x_std
        n = self._Xn.shape[0]
        m = self._gamma.shape[1]
        mean = np.empty((X.shape[0], m))
        mse = np.empty(X.shape[0]) if return_std else None
        chunk = max(1, 2**21 // max(n, 1))
        for a in range(0, X.shape[0], chunk):
            xb = Xn[a : a + chunk]
            r, _ = _correlation(xb, self._Xn, self.theta_, self.corr)
            f = _trend_matrix(xb, self._powers)
            mean[a : a + chunk] = f @ self._beta_n + r @ self._gamma
            if return_std:
                rt = linalg.solve_triangular(self._L, r.T, lower=True, check_finite=False)
                # G^-T u with u = F^T R^-1 r - f and F~ = Q G: Q^T r~ - G^-T f
                u = self._Q.T @ rt - linalg.solve_triangular(
                    self._G, f.T, lower=False, trans="T", check_finite=False
                )
                mse[a : a + chunk] = 1.0 + np.sum(u**2, axis=0) - np.sum(rt**2, axis=0)
        mean = self._as_output(mean)
        if not return_std:
            return mean
        std = np.sqrt(np.maximum(mse, 0.0))[:, None] * np.sqrt(self._sigma2n) * self._y_std
        return mean, (std[:, 0] if self._single else std)

    @property
    def _beta_n(self):
        return self.beta_[:, None] if self._single else self.beta_

    def loo_predict(self):
        """Closed-form leave-one-out predictions at the training sites.

        Dubrule (1983): with theta (and the nugget and normalization) held
        fixed at their fitted values, the leave-one-out error at site ``i`` is
        ``e_i = [Q y]_i / Q_ii`` with
        ``Q = R^-1 - R^-1 F (F^T R^-1 F)^-1 F^T R^-1``; the trend is re-estimated
        without point ``i``. This equals refitting on the other ``n - 1``
        points with fixed theta, at the cost of one fit. Here ``Q y = alpha``
        and ``Q_ii = [R^-1]_ii - |row_i(L^-T Q_F)|^2``.

        Returns
        -------
        numpy.ndarray
            LOO predictions, same shape as the training ``y``.
        """
        check_is_fitted(self, "theta_")
        Rinv, _ = lapack.dpotri(self._L, lower=1)
        diag = np.diag(Rinv).copy()
        B = linalg.solve_triangular(self._L, self._Q, lower=True, trans="T", check_finite=False)
        qii = diag - np.einsum("ij,ij->i", B, B)
        Yn = (self.y_train_.reshape(len(self.y_train_), -1) - self._y_mean) / self._y_std
        pred = Yn - self._gamma / qii[:, None]
        return self._as_output(pred)

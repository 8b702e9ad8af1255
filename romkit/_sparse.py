"""Kriging for large designs: the exact predictor up to a memory limit, local beyond.

The exact fit (:class:`romkit.Kriging`) costs O(n^3) per likelihood evaluation
(about a hundred of them in an optimization) and holds a few n x n matrices, which
ends its use at a few thousand samples. :class:`LocalKriging` keeps the same model,
``y(x) = f(x)^T beta + z(x)``, and approximates it in the two places where n enters:

* the correlation parameters, process variance and nugget are the maximum-likelihood
  estimates of an exact :class:`romkit.Kriging` fitted on a random subset of ``n_fit``
  samples (all of them when ``n <= n_fit``);
* up to ``exact_max_n`` samples, the predictor is the exact universal Kriging
  predictor (BLUP, trend by generalized least squares) of all n samples at those
  hyperparameters: one Cholesky factorization of the n x n correlation matrix, held
  as one array (8 n^2 bytes: 3.2 GB at n = 20,000) and factorized in place;
* beyond it, the design is covered by overlapping neighbourhoods: ``n_centers``
  k-means centres of the sites (in the metric of the fitted correlation,
  ``sqrt(theta_k) x_k`` for the squared-distance kernels, ``theta_k x_k`` for
  "exp"), each with the ``n_neighbors`` sites nearest to it, and one exact universal
  Kriging predictor per neighbourhood, fitted once. A prediction uses the
  neighbourhood whose centre is nearest to the site (kriging with a moving
  neighbourhood, shared by the sites of one cell). The prediction is continuous
  within a cell and may step by a small amount across the boundary of two cells.

With ``n_fit >= n`` the predictor and its standard deviation are those of the exact
:class:`romkit.Kriging` fit. Memory stays at one square matrix of the size of a
factorization (n, or ``n_neighbors`` beyond ``exact_max_n``); with the exact
predictor the fitted model keeps that one (its Cholesky factor), in memory only.

Why the exact predictor first, by measurement (``benchmarks/bench_scale.py``, 5-D
sum of sines): with the long correlation lengths a smooth function fits, the sites
of a whole 5-D design stay correlated, and neighbourhoods of 1500-3000 sites were
1.3-1.9x the error of the exact predictor at the same hyperparameters at n = 5000;
a conjugate-gradient solve of the full system preconditioned by the neighbourhood
factorizations (additive Schwarz) needed more than 160 iterations for that accuracy.
The exact factorization costs n^3 / 3 flops: about 60 s of CPU at n = 20,000, shared
by the BLAS threads (above 8192 samples a blocked Cholesky of multi-threaded BLAS-3
calls, :func:`romkit._gp.potrf_lower`: OpenBLAS's threaded Cholesky crashes on large
matrices): 30-33 s on 2 free cores, a whole fit of 42 s.
A low-rank (inducing-point, FITC/VFE) model smooths the interpolant and loses most of
what many samples buy; the benchmark runs SMT's SGP
(the inducing-point method) beside it.
"""

from __future__ import annotations

import math
import warnings
import weakref

import numpy as np
from scipy import linalg
from scipy.cluster.vq import kmeans2
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit import _gp
from romkit._gp import IllConditionedWarning, n_trend_terms
from romkit._kriging import EXPECTED_FAILED_CHECKS as _KRIGING_FAILED_CHECKS
from romkit._kriging import Kriging
from romkit.utils import Interval, Options, validate_params

__all__ = ["EXPECTED_FAILED_CHECKS", "LocalKriging"]

#: scikit-learn estimator checks that LocalKriging fails by design (those of Kriging:
#: the subset fit is an exact Kriging fit)
EXPECTED_FAILED_CHECKS: dict[str, str] = dict(_KRIGING_FAILED_CHECKS)

#: prediction sites per block of the cross-correlation matrix (at most)
_BLOCK = 2048
#: entries of one block of the cross-correlation matrix (bounds its memory: 128 MiB)
_BLOCK_ENTRIES = 2**24
#: The Cholesky factor of the exact predictor of each fitted model, kept in memory so
#: that ``predict(return_std=True)`` does not refactorize; outside the model's
#: ``__dict__``, so neither a model file nor a pickle nor a copy holds it (a loaded or
#: copied model refactorizes once, on its first standard deviation), and dropped with
#: the model.
_FACTORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class LocalKriging(RegressorMixin, BaseEstimator):
    """Universal Kriging for large designs: subset hyperparameters, exact or local predictor.

    The approximate path of romkit for n beyond a few thousand samples (see the module
    notes): theta, the process variance and the nugget come from an exact
    :class:`romkit.Kriging` fitted on ``n_fit`` randomly chosen samples. Up to
    ``exact_max_n`` samples the predictor is the exact universal Kriging predictor of
    all samples at these hyperparameters (one factorization, no optimization); beyond,
    the design is covered by overlapping neighbourhoods of ``n_neighbors`` sites around
    k-means centres, each with its own exact universal Kriging predictor (trend
    re-estimated in it), and a prediction uses the neighbourhood of the nearest
    centre. With ``n_fit >= n`` it is the exact :class:`romkit.Kriging` model.

    Parameters
    ----------
    n_neighbors : int, default 1500
        Sites per neighbourhood when ``n > exact_max_n`` (with ``n_neighbors >= n``
        there is one neighbourhood of all sites); must exceed the number of trend
        terms. Larger is closer to the exact predictor and slower (one Cholesky
        factorization of this size per neighbourhood).
    exact_max_n : int, default 20000
        Largest number of samples for which the predictor is the exact one of all
        samples (one neighbourhood). Its factorization holds one n x n float64 array
        (8 n^2 bytes: 0.8 GB at 10,000, 3.2 GB at 20,000), kept after the fit for
        ``predict(return_std=True)``, and costs n^3 / 3 flops (about 60 s of CPU at
        20,000, shared by the BLAS threads: 30-33 s on 2 free cores); lower it to
        bound memory or time, ``0`` for neighbourhoods at every size.
    n_fit : int, default 1000
        Size of the random subset on which the hyperparameters are fitted by
        maximum likelihood (an exact Kriging fit, O(n_fit^3) per evaluation).
    overlap : float, default 2.0
        Number of neighbourhoods a site belongs to on average:
        ``n_centers = ceil(overlap * n / n_neighbors)`` (one when
        ``n_neighbors >= n``). More overlap puts each prediction site nearer the
        centre of its neighbourhood.
    poly : int, default 0
        Total order of the polynomial trend (0-3), as :class:`romkit.Kriging`.
    corr : {"gauss", "matern52", "exp"}, default "gauss"
        Correlation function, as :class:`romkit.Kriging`.
    theta_bounds : tuple (low, high), default (1e-12, 1e2)
        Bounds of theta (normalized inputs) in the subset fit, as
        :class:`romkit.Kriging`.
    nugget : float, optional
        ``None``: the subset fit's automatic nugget, raised by factors of 10 (up to
        0.1, with an :class:`IllConditionedWarning`) in a neighbourhood whose
        correlation matrix is not numerically positive definite (it is denser than
        the subset). A float ``>= 0`` is used everywhere as given.
    n_starts : int, default 3
        Optimizer starts of the subset fit.
    random_state : int, RandomState, Generator or None, default 0
        Seed of the subset, of the k-means centres and of the optimizer starts.

    Attributes
    ----------
    kriging_ : Kriging
        The exact Kriging fitted on the subset (hyperparameters, normalization).
    theta_ : numpy.ndarray of shape (n_features,)
        Correlation parameters (normalized inputs), from ``kriging_``.
    sigma2_ : float or numpy.ndarray of shape (n_outputs,)
        Process variance, from ``kriging_``.
    nugget_ : float
        Nugget of the subset fit.
    neighbourhood_nuggets_ : numpy.ndarray of shape (n_centers,)
        Nugget used in each neighbourhood.
    fit_indices_ : numpy.ndarray of int
        Rows of ``X`` in the subset fit (sorted).
    centers_ : numpy.ndarray of shape (n_centers, n_features)
        Neighbourhood centres, in the units of ``X``.
    n_neighbors_ : int
        Neighbourhood size used: ``n_samples`` if ``n_samples <= exact_max_n``, else
        ``min(n_neighbors, n_samples)``.
    n_features_in_ : int
        Number of input features.
    X_train_, y_train_ : numpy.ndarray
        Training data as given.

    See Also
    --------
    romkit.Kriging : the exact fit.

    Notes
    -----
    The predicted standard deviation is the universal Kriging one of the
    neighbourhood, ``sigma2 (1 - r^T R^-1 r + u^T (F^T R^-1 F)^-1 u)`` with
    ``u = F^T R^-1 r - f``; it ignores the sites outside the neighbourhood, so it is
    slightly larger than the exact one (equal to it up to ``exact_max_n`` samples).
    With the exact predictor (``n <= exact_max_n``) the fitted model keeps its
    Cholesky factor in memory (one n x n array, the one the fit built), so
    ``predict(return_std=True)`` costs triangular solves only; the factor is not an
    attribute: a model file, a pickle or a copy does not hold it, and such a model
    refactorizes once, on its first standard deviation. Neighbourhood factors are
    not kept (memory stays at one square matrix of their size):
    ``predict(return_std=True)`` refactorizes the neighbourhoods it needs.
    """

    def __init__(
        self,
        n_neighbors=1500,
        exact_max_n=20000,
        n_fit=1000,
        overlap=2.0,
        poly=0,
        corr="gauss",
        theta_bounds=(1e-12, 1e2),
        nugget=None,
        n_starts=3,
        random_state=0,
    ):
        self.n_neighbors = n_neighbors
        self.exact_max_n = exact_max_n
        self.n_fit = n_fit
        self.overlap = overlap
        self.poly = poly
        self.corr = corr
        self.theta_bounds = theta_bounds
        self.nugget = nugget
        self.n_starts = n_starts
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags

    _PARAMETER_CONSTRAINTS = {
        "n_neighbors": [Interval(int, 2, None)],
        "exact_max_n": [Interval(int, 0, None)],
        "n_fit": [Interval(int, 2, None)],
        "overlap": [Interval(float, 1, None, closed="left")],
        "poly": [Interval(int, 0, 3)],
        "corr": [Options(_gp.CORRS)],
        "nugget": [None, Interval(float, 0, None, closed="left")],
        "n_starts": [Interval(int, 1, None)],
        "random_state": _gp.RANDOM_STATE,
    }

    # ------------------------------------------------------------------
    def fit(self, X, y):
        """Fit the hyperparameters on a subset and the Kriging of each neighbourhood.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Sample sites.
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
            Observations; several outputs share one correlation model.

        Returns
        -------
        self : LocalKriging
        """
        validate_params(
            self.get_params(deep=False), self._PARAMETER_CONSTRAINTS, owner="LocalKriging"
        )
        _gp.check_same_rows(_gp.check_numeric(X, "X"), _gp.check_numeric(y, "y"))
        X, y = validate_data(
            self, X, y, multi_output=True, y_numeric=True, dtype=np.float64, ensure_min_samples=2
        )
        y = np.asarray(y, dtype=float)
        n, d = X.shape
        p = n_trend_terms(self.poly, d)
        k = min(int(self.n_neighbors), n)
        if k <= p:
            raise ValueError(
                f"`n_neighbors`={self.n_neighbors} (with {n} samples: {k} per neighbourhood) "
                f"must exceed the {p} trend terms of poly={self.poly} with {d} features; "
                "raise `n_neighbors` or lower `poly`."
            )
        if n <= self.exact_max_n:
            k = n  # the exact predictor of all samples
        rng = _gp.as_generator(self.random_state)
        sub = np.arange(n)
        if n > self.n_fit:
            sub = np.sort(rng.choice(n, int(self.n_fit), replace=False))
        model = Kriging(
            poly=self.poly,
            corr=self.corr,
            theta_bounds=self.theta_bounds,
            nugget=self.nugget,
            n_starts=self.n_starts,
            random_state=self.random_state,
        )
        try:
            model.fit(X[sub], y[sub])
        except ValueError as exc:
            raise ValueError(f"LocalKriging subset fit ({sub.size} samples): {exc}") from exc
        if (self.nugget is None or float(self.nugget) == 0.0) and sub.size < n:
            _, idx, counts = np.unique(X, axis=0, return_index=True, return_counts=True)
            if np.any(counts > 1):
                dup = np.sort(idx[counts > 1]).tolist()[:10]
                raise ValueError(
                    f"`X` has duplicated sites (first occurrences at rows {dup}); "
                    "the interpolating Kriging model is singular there. Remove or "
                    "average them, or set a fixed nugget > 0."
                )
        self.kriging_ = model
        self.fit_indices_ = sub
        self.theta_ = model.theta_
        self.sigma2_ = model.sigma2_
        self.nugget_ = model.nugget_
        self.n_neighbors_ = k
        self.X_train_, self.y_train_ = X, y
        Y = y.reshape(n, -1)
        self._Xn = (X - model._x_mean) / model._x_std
        self._Yn = (Y - model._y_mean) / model._y_std
        self._F = _gp.trend_matrix(self._Xn, model._powers)
        Z = self._metric(self._Xn)
        if k == n:
            centers = Z.mean(axis=0, keepdims=True)
            members = [np.arange(n)]
        else:
            n_centers = math.ceil(float(self.overlap) * n / k)
            draw = rng.integers if hasattr(rng, "integers") else rng.randint
            seed = int(draw(2**31 - 1))
            centers, _ = kmeans2(Z, n_centers, minit="++", seed=seed)
            _, nearest = cKDTree(Z).query(centers, k=k, p=self._p_norm)
            members = [np.sort(row) for row in nearest.reshape(len(centers), k)]
        self._ladder = self._nugget_ladder(k)
        self._hoods = []
        nuggets = []
        _FACTORS.pop(self, None)
        for J in members:
            hood = self._factor(J)
            if hood is None:
                raise ValueError(
                    "LocalKriging: the correlation matrix of a neighbourhood is not positive "
                    f"definite even with nugget={self._ladder[-1]:g}; check `X` for near "
                    "duplicates or pass a larger fixed `nugget`."
                )
            L, Q, G, beta, gamma, nug = hood
            self._hoods.append((J, beta, gamma))
            nuggets.append(nug)
            if len(members) == 1:  # the exact predictor: its factor serves every std
                _FACTORS[self] = (gamma, (L, Q, G))
            del hood, L, Q, G
        self.neighbourhood_nuggets_ = np.array(nuggets)
        raised = int(np.count_nonzero(self.neighbourhood_nuggets_ > self._ladder[0]))
        if raised and self.nugget is None:
            warnings.warn(
                f"LocalKriging: the correlation matrix of {raised} of {len(members)} "
                "neighbourhoods was not numerically positive definite at the nugget "
                f"{self._ladder[0]:.3g} (they are denser than the subset); the nugget was "
                f"raised there up to {self.neighbourhood_nuggets_.max():.3g}.",
                IllConditionedWarning,
                stacklevel=2,
            )
        self._centers_metric = centers  # plain array: the model file holds no tree object
        self.centers_ = self._from_metric(centers)
        return self

    @property
    def _p_norm(self):
        return 1 if self.corr == "exp" else 2

    def _metric(self, Xn):
        """Coordinates in which distance (city-block for "exp") orders the correlation."""
        if self.corr == "exp":
            return Xn * self.theta_
        return Xn * np.sqrt(self.theta_)

    def _from_metric(self, Z):
        km = self.kriging_
        scale = self.theta_ if self.corr == "exp" else np.sqrt(self.theta_)
        return Z / scale * km._x_std + km._x_mean

    def _nugget_ladder(self, k):
        """Nuggets to try in a neighbourhood of ``k`` sites.

        The subset's nugget, or the smallest of the exact fit's ladder for ``k``
        samples (:func:`romkit._gp.nugget_ladder`) where that is larger, then that
        ladder: a neighbourhood is factorized as :class:`romkit.Kriging` would
        factorize its sites.
        """
        if self.nugget is not None:
            return [float(self.nugget)]
        ladder = _gp.nugget_ladder(k, None)
        start = max(self.nugget_, ladder[0])
        return [start] + [v for v in ladder if v > start]

    def _cholesky(self, J, nugget):
        """Lower Cholesky factor of the correlation of sites ``J`` plus ``nugget``, or None.

        The correlation matrix is computed and factorized in place: one square array
        of the size of ``J``. Only its upper triangle (C order) is computed, by blocks
        of rows: its transpose, a Fortran-ordered view, is the lower triangle LAPACK
        reads and factorizes without a copy.
        """
        Xj = self._Xn[J]
        k = Xj.shape[0]
        Psi = np.empty((k, k))
        rows = max(1, min(k // 16, _BLOCK_ENTRIES // (4 * k)))  # <= 1/16 of Psi, 32 MiB
        for a in range(0, k, rows):
            b = min(k, a + rows)
            Psi[a:b, a:], _ = _gp.correlation(
                Xj[a:b], Xj[a:], self.theta_, self.corr, derivative=False
            )
        R = Psi.T
        R.flat[:: R.shape[0] + 1] += nugget
        L, info = _gp.potrf_lower(R)
        if info != 0 or not np.all(np.isfinite(np.diag(L))):
            return None
        return L

    def _factor(self, J):
        """Cholesky factor, whitened-trend QR and GLS fit of neighbourhood ``J``."""
        Fj, Yj = self._F[J], self._Yn[J]
        p = Fj.shape[1]
        for nug in self._ladder:
            L = self._cholesky(J, nug)
            if L is None:
                continue
            B = linalg.solve_triangular(L, np.hstack([Fj, Yj]), lower=True, check_finite=False)
            Ft, Yt = B[:, :p], B[:, p:]
            Q, G = linalg.qr(Ft, mode="economic", check_finite=False)
            dG = np.abs(np.diag(G))
            if dG.min() <= 1e-12 * max(dG.max(), 1e-300):
                continue
            beta = linalg.solve_triangular(G, Q.T @ Yt, lower=False, check_finite=False)
            gamma = linalg.solve_triangular(
                L, Yt - Ft @ beta, lower=True, trans="T", check_finite=False
            )
            return L, Q, G, beta, gamma, nug
        return None

    def _neighbourhood_factor(self, c):
        """``(L, Q, G)`` of neighbourhood ``c``: kept from the fit (exact path) or recomputed."""
        J, _, gamma = self._hoods[c]
        kept = _FACTORS.get(self)
        if kept is not None and kept[0] is gamma:
            return kept[1]
        fac = self._factor(J)
        if fac is None:  # cannot happen for a fitted model: the fit factorized it
            raise RuntimeError("LocalKriging: a neighbourhood could not be refactorized.")
        if len(self._hoods) == 1:
            _FACTORS[self] = (gamma, fac[:3])
        return fac[:3]

    # ------------------------------------------------------------------
    def predict(self, X, return_std=False):
        """Predictor of the nearest neighbourhood and optionally its standard deviation.

        Parameters
        ----------
        X : array-like of shape (n_points, n_features)
            Prediction sites.
        return_std : bool, default False
            Also return the universal Kriging standard deviation of the neighbourhood
            (see Notes of the class).

        Returns
        -------
        mean : numpy.ndarray of shape (n_points,) or (n_points, n_outputs)
        std : numpy.ndarray, same shape as ``mean``
            Only when ``return_std`` is True.
        """
        check_is_fitted(self, "kriging_")
        _gp.check_numeric(X, "X")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        km = self.kriging_
        Xn = (X - km._x_mean) / km._x_std
        m = self._Yn.shape[1]
        mean = np.empty((X.shape[0], m))
        mse = np.empty(X.shape[0]) if return_std else None
        metric = "cityblock" if self._p_norm == 1 else "sqeuclidean"
        cell = np.empty(X.shape[0], dtype=int)
        for a in range(0, X.shape[0], _BLOCK):  # nearest centre, in blocks of rows
            d = cdist(self._metric(Xn[a : a + _BLOCK]), self._centers_metric, metric)
            cell[a : a + _BLOCK] = np.argmin(d, axis=1)
        for c in np.unique(cell):
            rows = np.flatnonzero(cell == c)
            J, beta, gamma = self._hoods[c]
            fac = self._neighbourhood_factor(c) if return_std else None
            block = max(1, min(_BLOCK, _BLOCK_ENTRIES // J.size))
            for a in range(0, rows.size, block):
                sel = rows[a : a + block]
                xb = Xn[sel]
                r, _ = _gp.correlation(xb, self._Xn[J], self.theta_, self.corr, derivative=False)
                f = _gp.trend_matrix(xb, km._powers)
                mean[sel] = f @ beta + r @ gamma
                if return_std:
                    L, Q, G = fac[:3]
                    rt = linalg.solve_triangular(  # r is not needed again: solved in place
                        L, r.T, lower=True, overwrite_b=True, check_finite=False
                    )
                    u = Q.T @ rt - linalg.solve_triangular(
                        G, f.T, lower=False, trans="T", check_finite=False
                    )
                    mse[sel] = 1.0 + np.einsum("ij,ij->j", u, u) - np.einsum("ij,ij->j", rt, rt)
        mean = mean * km._y_std + km._y_mean
        single = self.y_train_.ndim == 1
        if not return_std:
            return mean[:, 0] if single else mean
        std = np.sqrt(np.maximum(mse, 0.0))[:, None] * np.sqrt(km._sigma2n) * km._y_std
        return (mean[:, 0], std[:, 0]) if single else (mean, std)

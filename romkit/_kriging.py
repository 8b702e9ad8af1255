"""Universal Kriging in the DACE tradition (dissertation Sec. 2.1, 2.3.2-2.3.3).

The model is ``y(x) = f(x)^T beta + z(x)`` with a polynomial trend ``f`` of
total order ``poly`` (0-3) on normalized inputs and a stationary Gaussian
process ``z`` with anisotropic correlation ``R(x, x') = psi(x - x'; theta)``.
The correlation parameters are fitted by maximizing the concentrated
(profile) likelihood over ``log(theta)`` with analytic gradients (L-BFGS-B)
from a few deterministic, seeded starts. Several outputs share one
correlation model, so each likelihood evaluation costs one Cholesky
factorization whatever the number of outputs.

The numerics (correlation, trend, likelihood and gradient, nugget ladder,
optimizer, closed-form LOO, BLAS threads) live in :mod:`romkit._gp`, shared
with :class:`romkit.CoKriging`; this module is the estimator around them.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import linalg
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, MultiOutputMixin, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit import _gp, _theta_mixture
from romkit._gp import (
    IllConditionedWarning,
    OptimizationRun,
    ThetaBoundWarning,
    n_trend_terms,
    trend_powers,
)
from romkit._warn import user_stacklevel
from romkit.exceptions import ThetaMixtureWarning
from romkit.utils import (
    Interval,
    Options,
    check_array,
    check_numeric,
    check_same_rows,
    check_scalar,
    validate_params,
)

__all__ = [
    "EXPECTED_FAILED_CHECKS",
    "IllConditionedWarning",
    "Kriging",
    "OptimizationRun",
    "ThetaBoundWarning",
    "n_trend_terms",
    "trend_powers",
]

#: largest off-diagonal correlation below which the training sites count as uncorrelated
_UNCORRELATED = 1e-6
#: relative rounding level of the predicted variance (cond(R) * eps) above which it is
#: reported as meaningless
_VARIANCE_RESOLUTION = 1.0

#: ``std_calibration`` choices (see :class:`Kriging`)
STD_CALIBRATIONS = ("loo", "cv")
#: ``likelihood`` choices (see :class:`Kriging`)
LIKELIHOODS = ("auto", "ml", "reml", "loo")
#: folds of ``std_calibration="cv"`` (fewer when there are fewer samples)
CV_FOLDS = 10
#: upper bound and start of the estimated noise-to-signal variance ratio (normalized data);
#: the lower bound is DACE's nugget (10 + n) eps (see :func:`noise_ratio_bounds`)
NOISE_RATIO_MAX = 10.0
NOISE_RATIO_START = 1e-2
#: bounds of the process variance (normalized data) with known noise
KNOWN_NOISE_SIGMA2_BOUNDS = (1e-6, 1e3)
#: runs started from the profiles through the optimum with ``profile_starts=None``: for
#: the REML candidate of ``likelihood="loo"`` only (see :class:`Kriging`)
LOO_REML_PROFILE_STARTS = 2
#: factors applied to one theta_k at a time in the profiles through the optimum
#: (see :func:`profile_restarts`)
PROFILE_FACTORS = (0.125, 8.0)

#: scikit-learn estimator checks that Kriging fails by design, with the reason
#: (pass to ``parametrize_with_checks(..., expected_failed_checks=...)``).
EXPECTED_FAILED_CHECKS: dict[str, str] = {
    "check_positive_only_tag_during_fit": (
        "the check fits on the iris data, which has duplicated rows; an interpolating Kriging "
        "model is singular at duplicated sites, so fit raises a ValueError by design "
        "(a fixed nugget > 0 accepts them)"
    ),
}


# --------------------------------------------------------------------------
# estimator
# --------------------------------------------------------------------------
class Kriging(MultiOutputMixin, RegressorMixin, BaseEstimator):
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
        starts from the best of an isotropic likelihood scan log-spaced across
        the bounds (1.6 values per decade: 23 for the default bounds).
    theta_bounds : tuple (low, high), default (1e-12, 1e2)
        Bounds of theta during optimization; each of ``low`` and ``high`` is a
        scalar (broadcast) or an array of shape (n_features,). The low bound
        is that of SMT GPX (egobox: ``theta^2 / 2`` with ``theta >= 1e-6``, on
        standardized inputs). Along an input that the trend explains exactly
        (or that does not matter) the likelihood keeps rising as theta goes to
        0, so the bound decides the fit there: with 1e-6 (SMT KRG's, the
        default before) Friedman's 5-D function with a quadratic trend was fitted
        at a likelihood 300 log-units below GPX's optimum and 5x less accurately
        (``benchmarks/bench_gpx.py``); 1e-3 made very smooth functions
        (Sphere, WaterFlow, WingWeight of ``smt.problems``) 2-10x less accurate
        than SMT. A
        :class:`ThetaBoundWarning` is issued when an optimized theta ends on
        a bound. The dissertation used [1, 200] with DACE.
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
    random_state : int, RandomState, Generator or None, default 0
        Seed (an int in [0, 2**32 - 1]) or generator of the extra starting points.
    noise : None, "estimate", float or array-like of shape (n_samples,), default None
        Observation noise. ``None``: the model interpolates (only the nugget
        above). ``"estimate"``: homoscedastic Gaussian noise whose variance
        ratio to the process variance is estimated jointly with theta (by the
        restricted likelihood unless ``likelihood="ml"``; ``R = Psi + lambda I``,
        ``lambda`` from DACE's nugget ``(10 + n) eps`` to 10 on normalized
        data); the variance is ``noise_``. A float is a
        known noise variance (units of ``y`` squared), an array one known
        variance per sample (heteroscedastic, e.g. from replicates); the process
        variance is then estimated without concentrating it out
        (``K = sigma2 Psi + diag(noise)``; one output only). With noise,
        duplicated sites are allowed. The default stays an interpolator: on the
        noiseless suite of ``benchmarks/bench_calibration.py`` ``"estimate"``
        had the same test RMSE in the median case but was worse than 1.1x in
        16 of 48 cases, up to 31x.
    std_calibration : {None, "loo", "cv"}, default None
        Rescale the predicted standard deviations (``std_scale_``) so that
        their intervals cover the errors: ``"cv"`` refits the model (theta and
        noise re-estimated) on 10 folds, ``"loo"`` uses the closed-form
        leave-one-out (theta fixed, no refit), and ``std_scale_`` is the root
        mean square ``s`` of the ``n`` standardized held-out errors (at least 1)
        times ``sqrt(n / (n - 2))``, the standard deviation of the Student-t
        predictive of a new error when its scale is estimated from ``n`` errors
        (``romkit._kriging.student_t_factor``). Only the standard deviations change, never
        the mean. Plain Kriging standard deviations are too small on small
        designs because theta is treated as known; ``"cv"`` costs 10 more fits
        and is the one that helps (see Notes and
        ``benchmarks/bench_calibration.py``). Needs at least 3 samples.
    likelihood : {"auto", "ml", "reml", "loo"}, default "auto"
        Objective of theta (and of the noise ratio): the concentrated
        likelihood (DACE, ``sigma2 = |r|^2 / n``) or the restricted likelihood
        of the ``n - p`` error contrasts (Patterson and Thompson 1971),
        ``-(n - p)/2 log(sigma2) - 1/2 log|R| - 1/2 log|F^T R^-1 F|`` with
        ``sigma2 = |r|^2 / (n - p)``: the process variance is not biased low by
        the ``p`` fitted trend terms, which matters when ``p`` is a sizeable
        fraction of ``n`` (``poly=2`` in 5-D has 21 terms). ``"auto"`` is
        ``"reml"`` with ``noise="estimate"`` and ``"ml"`` otherwise
        (``likelihood_`` says which). Measured with ``benchmarks/bench_calibration.py
        --noise-seeds 20`` (n = 60, 20 designs per function, 6 noisy functions):
        with an estimated noise REML's latent-mean test RMSE was at or below ML's
        on all 6 (Friedman 5-D with ``poly=2``: 1.07 against 1.67 noise std) and
        its noise estimate nearer the truth (median ratio 0.56 against 0.00 with
        ``poly=2``, 0.78 against 0.73 with a constant trend). Without noise the
        default stays DACE's (and the dissertation's) ``"ml"``: REML was at or
        below its test error on 15 of 17 rows of ``benchmarks/bench_gpx.py
        --reml`` but passed no row ML missed, and its plain 95 % coverage on
        small designs was lower (median 80 % against 83 %). ``"loo"`` maximizes
        both and keeps the optimum whose closed-form leave-one-out predictive
        density (Sundararajan and Keerthi 2001, the scale profiled out:
        :func:`romkit._kriging.loo_log_density`) is higher, reported in
        ``loo_log_density_``; it costs two fits, the REML one with two more
        runs (``profile_starts``). On the 48 small designs of
        ``benchmarks/bench_calibration.py`` it kept REML on most and changed the
        test RMSE by a geometric mean of 0.92x (six-hump camel n = 40: 15x
        lower, the ML optimum being a poor one; at worst 1.17x higher); on the
        GPX suite it was at or below the default's error on 11 of 13 problems
        (1 % above on the others), and on the 5-D sum of sines with a quadratic
        trend (n = 200, 5 designs) at 0.99-1.03x SMT GPX's error where the
        default is at 1.25-1.50x. It is not the default: it costs 1.6-3x the
        default's fit time (slower than GPX on the 96-point rows of
        ``benchmarks/bench_gpx.py``), and its plain intervals inherit REML's
        lower coverage.
    profile_starts : int, optional
        More L-BFGS-B runs after the ``n_starts`` ones, started from the best
        of the ``2 d`` points where one theta at a time of the optimum is
        multiplied by 1/8 or 8 (:func:`romkit._kriging.profile_restarts`); the
        highest likelihood of all runs is kept. ``None``: 2 for the REML
        candidate of ``likelihood="loo"``, else 0. The restricted likelihood of
        the 5-D sum of sines with a quadratic trend (n = 200) has a maximum
        where the two inputs of its ``cos(x1 x5)`` term take a larger theta,
        beside an isotropic one that the scan and the starts near it share:
        over 5 designs the profile runs reached it on all 5 (3 starts alone: on
        3), and ``likelihood="loo"`` kept it, at 0.99-1.03x SMT GPX's test
        error against 1.25-1.50x for the default (``benchmarks/bench_gpx.py
        --profile``). On the 48 small designs of
        ``benchmarks/bench_calibration.py`` the higher maxima they find
        predicted worse where they changed the fit, with either likelihood
        (Rosenbrock at n = 40, up to 4.6x; six-hump camel 1.3x): the full
        likelihood's optimum, without them, is the candidate the leave-one-out
        selection keeps there, so they are not added to it or to the plain
        likelihoods. They cost ``likelihood="loo"`` 1.2-1.3x its fit time.
    theta_uncertainty : {None, "mixture"}, default None
        ``None``: predict with the fitted ``theta_`` as if it were known (the
        plug-in predictive). ``"mixture"``: average the predictive over the
        posterior of ``log(theta)`` (flat prior on the trend coefficients,
        ``1 / sigma2`` on the process variance, uniform on ``log(theta)`` within
        ``theta_bounds``). Its marginal posterior is the restricted likelihood, and
        given theta the predictive is Student's t with ``n - p`` degrees of
        freedom (Handcock and Stein 1993), so that ``predict`` returns the
        mixture's mean and its standard deviation from the law of total
        variance (the draws' t variances plus the spread of their means: the mean
        changes too). The posterior is approximated by ``THETA_DRAWS = 64``
        self-normalized importance draws: 32 from a multivariate t around the
        restricted-likelihood optimum with the inverse Hessian as scale (a
        Laplace approximation; re-centred on a new optimum found from any
        draw that beats it), 32 from a t fitted to the first half's weighted
        draws (``romkit._theta_mixture``); ``theta_ess_`` is their effective
        sample size. ``loo_predict`` mixes the draws' closed-form leave-one-out
        predictives, and ``std_calibration`` scales the mixture's standard
        deviation (``"cv"`` refits the mixture on each fold). Needs
        ``optimize=True``, ``noise=None`` and ``n >= p + 3``; keeps one n x n
        factor per draw (64 n^2 floats: 33 MB at n = 250, 2 GB at n = 2000),
        meant for small designs. See Notes for what it measured.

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
        Concentrated (or restricted) log-likelihood at ``theta_`` on the
        normalized data, summed over outputs.
    likelihood_ : {"ml", "reml"}
        The likelihood that was maximized (``likelihood="auto"`` resolved).
    n_trend_terms_ : int
        Number of trend terms ``p``.
    n_features_in_ : int
        Number of input features.
    X_train_, y_train_ : numpy.ndarray
        Training data as given (``y_train_`` keeps the shape of ``y``).
    noise_ : float or numpy.ndarray
        Noise variance in the units of ``y`` squared: estimated (per output,
        ``lambda * sigma2_``), as given, or 0 without a noise model.
    noise_ratio_ : float
        Only with ``noise="estimate"``: the fitted noise-to-process variance ratio.
    std_scale_ : float or numpy.ndarray of shape (m,)
        Factor applied to the predicted and leave-one-out standard deviations
        (1 without ``std_calibration``).
    calibration_z_ : numpy.ndarray of shape (n_samples,) or (n_samples, m), or None
        With ``std_calibration``: the standardized held-out errors
        ``(y_i - mean_i) / std_i`` the scale was computed from (10-fold refits for
        ``"cv"``, the closed-form LOO for ``"loo"``; plain standard deviations).
        ``None`` without it.
    loo_log_density_ : dict or None
        With ``likelihood="loo"``: the leave-one-out log predictive density of the
        ``"ml"`` and the ``"reml"`` optimum (normalized data, summed over
        outputs); ``likelihood_`` is the one kept. ``None`` otherwise.
    optimization_runs_ : list of OptimizationRun
        One entry per L-BFGS-B run (empty when ``optimize=False``).
    theta_draws_ : numpy.ndarray of shape (k, n_features) or None
        With ``theta_uncertainty="mixture"``: the importance draws of theta kept
        in the mixture (those inside the bounds with a non-negligible weight).
        ``None`` otherwise.
    theta_weights_ : numpy.ndarray of shape (k,) or None
        Their normalized importance weights (sum 1); ``None`` without the mixture.
    theta_ess_ : float or None
        Effective sample size ``1 / sum w_j^2`` of the weights of all draws (Kong
        1992); a :class:`romkit.exceptions.ThetaMixtureWarning` is issued below
        2 (the mixture is then that of one or two draws, e.g. when the likelihood
        has several optima). ``None`` without the mixture.
    condition_number_ : float
        LAPACK estimate of the 1-norm condition number of the correlation
        matrix (nugget included) at ``theta_``. ``predict(return_std=True)``
        issues an :class:`IllConditionedWarning` when ``condition_number_ * eps``
        exceeds 1 (no significant digit left) or when the computed variance is
        zero or negative (clipped) at sites that are not training sites: the
        standard deviation is then dominated by rounding.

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

    Calibration. On the suite of ``benchmarks/bench_calibration.py`` (8
    functions x 3 design sizes of 5, 10 and 20 points per input x 2 designs,
    2000 test points each) the 95 % interval of the plain standard deviation
    covered a median 83 % of the test errors (minimum 35 %, 27 of the 48 cases
    at 80 % or more; SMT KRG: 80 % and 14 %, SMT GPX: 83 % and 17 %).
    ``std_calibration="cv"`` gave a median of 97 % (45 of 48) for 10.5x the cost
    of the fit and prediction; ``theta_uncertainty="mixture"`` 92 % (40 of 48,
    the 50 % interval covering a median 51 %) for 3.7x; both together 97 % and
    all 48 cases (minimum 80 %; 50 % and 90 % intervals 62 % and 93 %) for
    22.8x; that count is Monte Carlo luck (46 of 48 with 256 draws instead of
    64, 47 with another seed of the draws: one case sits at 78-80 % in every
    run), so 47 of 48 is what holds. The mixture fixes the cases where
    theta is poorly determined (a 10-point design that has not resolved the
    function: 35 % plain, 65 % with ``"cv"``, 92 % with both), the
    cross-validated scale those where the model is wrong and theta well
    determined. The mixture changes the mean (test RMSE
    over the plug-in's: geometric mean 0.995, at worst 4x where the posterior
    mode of theta predicts worse than the fitted optimum). A closed-form LOO scale (``"loo"``)
    keeps theta fixed and inherits its overconfidence (34 of 48 cases); one
    scale per level (the studentized conformal quantile), a locally adaptive
    scale, a variance floor, theta maximizing the LOO density and the
    first-order correction of the plug-in variance for estimated theta did no
    better. The defaults stay ``None`` for their cost and the changed mean.

    Silent failures are reported: a theta on a bound and training sites that
    are all uncorrelated at the fitted theta (e.g. ``normalize=False`` with
    inputs in units of 1e6: the model is then the trend plus spikes) give a
    :class:`ThetaBoundWarning`; a correlation matrix whose conditioning makes
    the predicted variance meaningless gives an :class:`IllConditionedWarning`.

    Threads: fits below 1750 samples run with one BLAS thread
    (threadpoolctl), larger ones with the library default. On a 2-core
    machine a second OpenBLAS thread made ``Kriging(poly=2).fit`` at n = 500,
    d = 5 2.5x slower (3.0 s against 1.2 s) and still 1.35x slower
    at n = 1500, while at n = 2000 two threads were 1.4x faster; the
    crossover was measured with ``benchmarks/bench_kriging.py --threads-scan``
    (benchmarks/README.md).

    Examples
    --------
    >>> import numpy as np
    >>> from romkit import Kriging
    >>> X = np.linspace(0.0, 1.0, 8).reshape(-1, 1)
    >>> k = Kriging().fit(X, np.sin(2 * np.pi * X[:, 0]))
    >>> mean, std = k.predict([[0.3]], return_std=True)
    >>> print(f"{mean[0]:.2f} (exact {np.sin(2 * np.pi * 0.3):.2f}), std {std[0]:.2f}")
    0.95 (exact 0.95), std 0.00
    """

    def __init__(
        self,
        poly=0,
        corr="gauss",
        theta0=None,
        theta_bounds=(1e-12, 1e2),
        optimize=True,
        normalize=True,
        nugget=None,
        n_starts=3,
        random_state=0,
        output_variance="pooled",
        noise=None,
        std_calibration=None,
        likelihood="auto",
        profile_starts=None,
        theta_uncertainty=None,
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
        self.noise = noise
        self.std_calibration = std_calibration
        self.likelihood = likelihood
        self.profile_starts = profile_starts
        self.theta_uncertainty = theta_uncertainty

    # ------------------------------------------------------------------
    #: declarative constraints of the scalar hyperparameters (checked in ``fit``)
    _PARAMETER_CONSTRAINTS = {
        "poly": [Interval(int, 0, 3)],
        "corr": [Options(_gp.CORRS)],
        "optimize": ["boolean"],
        "normalize": ["boolean"],
        "nugget": [None, Interval(float, 0, None, closed="left")],
        "n_starts": [Interval(int, 1, None)],
        "random_state": _gp.RANDOM_STATE,
        "output_variance": [Options(("pooled", "separate"))],
        "std_calibration": [None, Options(STD_CALIBRATIONS)],
        "likelihood": [Options(LIKELIHOODS)],
        "profile_starts": [None, Interval(int, 0, None)],
        "theta_uncertainty": [None, Options(_theta_mixture.THETA_UNCERTAINTIES)],
    }

    def _check_params(self, d: int):
        validate_params(self.get_params(deep=False), self._PARAMETER_CONSTRAINTS, owner="Kriging")
        lo, hi = _gp.check_theta_bounds(self.theta_bounds, d, "Kriging")
        theta0 = None
        if self.theta0 is not None:
            theta0 = _gp.check_theta(self.theta0, "theta0", d, "Kriging")
        elif not self.optimize:
            raise ValueError(
                "The `theta0` parameter of Kriging must be given when optimize=False. "
                "Got None instead."
            )
        return theta0, lo, hi

    @staticmethod
    def _broadcast(value, name, d):
        return _gp.broadcast_theta(value, name, d)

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
        check_same_rows(check_numeric(X, "X"), check_numeric(y, "y"))
        if _plain_finite(X, y):  # what validate_data would return unchanged: skip its cost
            self.n_features_in_ = X.shape[1]
            if hasattr(self, "feature_names_in_"):  # as validate_data's reset does
                del self.feature_names_in_
        else:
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
        if self.std_calibration is not None:
            _check_calibration_size(self.std_calibration, n, p, self.poly)
        if self.theta_uncertainty is not None:
            self._check_theta_uncertainty(n, p)
        # a constant output column has zero process variance: it is predicted as that
        # constant (zero std) and left out of the likelihood, so the other columns get
        # the fit they would get without it
        varying = np.ptp(Y, axis=0) > 0
        noise_model = self._noise_model(y, Y)
        if noise_model is None and (self.nugget is None or float(self.nugget) == 0.0):
            if _has_duplicate_rows(X):
                _, idx, counts = np.unique(X, axis=0, return_index=True, return_counts=True)
                dup = np.sort(idx[counts > 1]).tolist()[:10]
                raise ValueError(
                    f"`X` has duplicated sites (first occurrences at rows {dup}); "
                    "the interpolating Kriging model is singular there. Remove or "
                    "average them, or set a fixed nugget > 0."
                )

        if self.normalize:
            x_mean, x_std = _gp.mean_std(X, unit_if_zero=True)
            y_mean, y_std = _gp.mean_std(Y)
        else:
            x_mean, x_std = np.zeros(d), np.ones(d)
            y_mean, y_std = np.zeros(Y.shape[1]), np.ones(Y.shape[1])
        if not varying.all():
            y_mean = np.where(varying, y_mean, Y[0])
            y_std = np.where(varying, y_std, 1.0)
        Xn = (X - x_mean) / x_std
        Yn = (Y - y_mean) / y_std
        powers = trend_powers(self.poly, d)
        F = _gp.trend_matrix(Xn, powers)
        sv = linalg.svdvals(F)
        if sv[-1] <= 1e-10 * sv[0]:
            raise ValueError(
                f"`X` makes the poly={self.poly} trend matrix rank deficient "
                f"(condition number {sv[0] / max(sv[-1], 1e-300):.3g}); a constant "
                "or collinear input column cannot carry a polynomial trend."
            )

        ladder = _gp.nugget_ladder(n, self.nugget)
        pooled = self.output_variance == "pooled"
        Yv = Yn[:, varying]
        if not varying.any():  # nothing to optimize: theta0, else the middle of the bounds
            theta0 = np.sqrt(lo * hi) if theta0 is None else theta0
        noise = None
        if noise_model is not None and varying.any():
            noise = noise_model(y_std)
        estimate = isinstance(self.noise, str) and self.noise == "estimate"
        if self.likelihood == "loo":
            candidates = (False, True)
        else:
            candidates = (self.likelihood == "reml" or (self.likelihood == "auto" and estimate),)
        args = (Xn, F, Yv, lo, hi, theta0, ladder, pooled, noise, varying)
        self.loo_log_density_ = None
        best, best_dens, dens = None, -np.inf, {}
        with _gp.blas_threads(n):
            for reml in candidates:
                cand = self._optimize_fit(reml, *args)
                if self.likelihood != "loo":
                    best = (reml, cand)
                    break
                dens["reml" if reml else "ml"] = value = loo_log_density(cand[3])
                if best is None or value > best_dens:
                    best, best_dens = (reml, cand), value
                del cand  # at most two candidates' factors alive at once
        if self.likelihood == "loo":
            self.loo_log_density_ = dens
        reml, (theta, eta, runs, fit) = best
        if fit is not None and not varying.all():
            fit = _with_constant_columns(fit, varying)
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
        if self.nugget is None and fit.nugget > ladder[0] and varying.any():
            warnings.warn(
                f"Kriging: correlation matrix ill-conditioned at theta={theta}; nugget "
                f"raised from {ladder[0]:.3g} to {fit.nugget:.3g}.",
                IllConditionedWarning,
                stacklevel=user_stacklevel(),
            )
        self._diagnose(
            fit, theta, lo, hi, x_std if self.normalize else _gp.mean_std(X)[1], varying.any()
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
        self.likelihood_ = "reml" if reml else "ml"
        self.n_trend_terms_ = p
        self.optimization_runs_ = runs
        self._x_mean, self._x_std, self._y_mean, self._y_std = x_mean, x_std, y_mean, y_std
        self._Xn, self._powers, self._single = Xn, powers, single
        self._L, self._Q, self._G = fit.L, fit.Q, fit.G
        self._sigma2n = fit.sigma2
        self._gamma = linalg.solve_triangular(
            fit.L, fit.resid, lower=True, trans="T", check_finite=False
        )
        self._noise_kind = None if noise is None else noise.mode
        if noise is None:
            self.noise_ = 0.0 if single else np.zeros(Y.shape[1])
            self._noise_n = None
        elif noise.mode == "ratio":
            self.noise_ratio_ = float(np.exp(eta))
            self._noise_n = self.noise_ratio_ * fit.sigma2  # per output, normalized units
            noise_y = self._noise_n * y_std**2
            self.noise_ = float(noise_y[0]) if single else noise_y
        else:
            self._noise_n = fit.noise_diag * fit.sigma2[0]  # known variances, normalized
            self.noise_ = self._known_noise
        self._qii = None
        self._mixture = None
        self.theta_draws_ = self.theta_weights_ = self.theta_ess_ = None
        if self.theta_uncertainty is not None and varying.any():
            self._fit_mixture(F, Yv, ladder, pooled and varying.any(), lo, hi, reml, varying)
        self.std_scale_ = 1.0 if single else np.ones(Y.shape[1])
        self.calibration_z_ = None
        if self.std_calibration is not None:
            z = self._loo_standardized() if self.std_calibration == "loo" else self._cv_z(X, y)
            self.calibration_z_ = z[:, 0].copy() if single else z
            scale = np.maximum(1.0, np.sqrt(np.mean(z**2, axis=0))) * student_t_factor(n)
            self.std_scale_ = float(scale[0]) if single else scale
        return self

    def _check_theta_uncertainty(self, n, p):
        """Clear errors for the combinations ``theta_uncertainty`` does not support."""
        if not self.optimize:
            raise ValueError(
                "`theta_uncertainty`='mixture' averages over theta's posterior around the "
                "fitted optimum; with optimize=False theta is given as known. Use "
                "optimize=True or theta_uncertainty=None."
            )
        if self.noise is not None:
            raise ValueError(
                "`theta_uncertainty`='mixture' supports noise=None only (the noise "
                f"parameter is not part of the mixture); got noise={self.noise!r}."
            )
        _theta_mixture.check_size(n, p)

    def _fit_mixture(self, F, Yv, ladder, pooled, lo, hi, reml, varying):
        """Importance-weighted draws of theta around the fit (``theta_uncertainty``)."""
        rng = _gp.as_generator(self.random_state)  # a fresh RandomState for an int seed
        draw = rng.integers if isinstance(rng, np.random.Generator) else rng.randint
        seed = int(draw(2**31 - 1))
        mix = _theta_mixture.build_mixture(
            self._Xn,
            F,
            Yv,
            self.corr,
            ladder,
            pooled,
            self.theta_,
            lo,
            hi,
            fitted_reml=reml,
            n_draws=_theta_mixture.THETA_DRAWS,
            seed=seed,
            varying=varying,
        )
        self._mixture = mix
        self.theta_draws_ = mix["theta"]
        self.theta_weights_ = mix["weight"]
        self.theta_ess_ = mix["ess"]
        if mix["ess"] < _theta_mixture.ESS_WARN:
            warnings.warn(
                f"Kriging: the importance weights of the theta mixture collapsed (effective "
                f"sample size {mix['ess']:.2g} of {mix['n_draws']} draws): the likelihood of "
                "theta is far from its Laplace approximation (e.g. several optima), and the "
                "predictive is that of a few draws.",
                ThetaMixtureWarning,
                stacklevel=user_stacklevel(),
            )

    def _optimize_fit(self, reml, Xn, F, Yv, lo, hi, theta0, ladder, pooled, noise, varying):
        """Theta (optimized or given), noise parameter, runs and the GLS fit at theta."""
        d = Xn.shape[1]
        runs, eta = [], None
        if self.optimize and varying.any():
            theta, runs = _gp.maximize_likelihood(
                Xn,
                F,
                Yv,
                corr=self.corr,
                lo=lo,
                hi=hi,
                ladder=ladder,
                pooled=pooled,
                theta0=theta0,
                n_starts=self.n_starts,
                random_state=self.random_state,
                noise=noise,
                reml=reml,
            )
            k = self._n_profile_starts(reml)
            if k:
                theta, runs = profile_restarts(
                    theta, runs, k, Xn, F, Yv, self.corr, lo, hi, ladder, pooled, noise, reml
                )
            if noise is not None:
                theta, eta = theta[:d], float(np.log(theta[d]))
        else:
            theta = theta0
            if noise is not None:
                eta = _optimize_eta(theta, Xn, F, Yv, self.corr, ladder, pooled, noise, reml)
        fit = _gp.fit_at(
            theta, Xn, F, Yv, self.corr, ladder, pooled and varying.any(), None, noise, eta, reml
        )
        return theta, eta, runs, fit

    def _n_profile_starts(self, reml: bool) -> int:
        """Return how many runs start from the profiles through the optimum."""
        if self.profile_starts is not None:
            return int(self.profile_starts)
        return LOO_REML_PROFILE_STARTS if self.likelihood == "loo" and reml else 0

    def _cv_z(self, X, y):
        """Standardized errors of a K-fold cross-validation with theta (and noise) refitted."""
        from sklearn.base import clone
        from sklearn.model_selection import KFold

        n = X.shape[0]
        Y = y.reshape(n, -1)
        z = np.empty_like(Y)
        folds = KFold(min(CV_FOLDS, n), shuffle=True, random_state=0)
        known = np.ndim(self.noise) == 1 and not isinstance(self.noise, str)
        for train, test in folds.split(X):
            params = {"std_calibration": None}
            if known:
                params["noise"] = np.asarray(self.noise, dtype=float)[train]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model = clone(self).set_params(**params).fit(X[train], y[train])
                extra = np.asarray(self.noise, dtype=float)[test] if known else True
                mean, std = model.predict(X[test], return_std=True, include_noise=extra)
            err = Y[test] - np.reshape(mean, (len(test), -1))
            z[test] = err / np.maximum(np.reshape(std, (len(test), -1)), 1e-300)
        return z

    def _noise_model(self, y, Y):
        """Validate ``noise``; return a factory of the :class:`_gp.Noise` given ``y_std``."""
        noise = self.noise
        if noise is None:
            return None
        n, m = Y.shape
        if isinstance(noise, str):
            if noise != "estimate":
                raise ValueError(
                    "The `noise` parameter of Kriging must be None, 'estimate', a variance >= 0 "
                    f"or an array of one variance >= 0 per sample. Got {noise!r} instead."
                )
            lo, hi = noise_ratio_bounds(n)
            return lambda y_std: _gp.Noise("ratio", np.ones(n), lo, hi, NOISE_RATIO_START)
        arr = check_array(noise, "noise", ndim=(0, 1))
        if arr.ndim == 1 and arr.size != n:
            raise ValueError(
                f"`noise` must be a scalar or have one variance per sample ({n}); got "
                f"{arr.size} entries."
            )
        if np.any(arr < 0):
            raise ValueError(f"`noise` variances must be >= 0; got a minimum of {arr.min():.3g}.")
        if m > 1:
            raise ValueError(
                "A known `noise` variance supports one output; got y with "
                f"{m} outputs. Use noise='estimate' or one Kriging per output."
            )
        self._known_noise = float(arr) if arr.ndim == 0 else arr.copy()
        base = np.broadcast_to(arr, (n,)).astype(float)
        lo, hi = KNOWN_NOISE_SIGMA2_BOUNDS

        def make(y_std):
            b = base / float(y_std[0]) ** 2
            return _gp.Noise("known", b, lo, hi, float(np.clip(1.0 - b.mean(), 0.05, 1.0)))

        return make

    def _diagnose(self, fit, theta, lo, hi, input_std, fitted=True):
        """Warn about fits that look fine but are not.

        * theta ended on a bound (``ThetaBoundWarning``), only when optimized;
        * every pair of training sites is (numerically) uncorrelated: the model
          is the trend plus spikes at the data, whatever the optimizer reports
          (e.g. ``normalize=False`` with inputs in units of 1e6 and the default
          bounds); the message names the input scale;
        * the condition number of the correlation matrix is kept in
          ``condition_number_``; ``predict(return_std=True)`` warns when it
          makes the predicted variance meaningless.
        """
        n = fit.Psi.shape[0]
        diag = fit.Psi.diagonal().copy()
        fit.Psi.flat[:: n + 1] = 0.0  # largest off-diagonal correlation, without a copy
        off_max = float(fit.Psi.max())
        fit.Psi.flat[:: n + 1] = diag
        uncorrelated = fitted and n > 1 and off_max < _UNCORRELATED
        if self.optimize and fitted and not uncorrelated:
            _gp.warn_theta_on_bounds("Kriging", theta, lo, hi, stacklevel=4)
        if uncorrelated:
            hint = ""
            if not self.normalize:
                hint = (
                    f" With normalize=False the inputs keep their units (std per feature "
                    f"{np.array2string(np.asarray(input_std), precision=3)}): pass "
                    "normalize=True or theta_bounds scaled by 1 / std**2."
                )
            warnings.warn(
                f"Kriging: at theta={np.array2string(theta, precision=3)} no two training "
                f"sites are correlated (largest correlation {off_max:.2g}); predictions "
                "revert to the trend between the data." + hint,
                ThetaBoundWarning if self.optimize else IllConditionedWarning,
                stacklevel=user_stacklevel(),
            )
        rcond = _gp.reciprocal_condition(fit)
        self.condition_number_ = float(np.inf) if rcond <= 0 else 1.0 / rcond

    # ------------------------------------------------------------------
    def _as_output(self, Yn):
        out = Yn * self._y_std + self._y_mean
        return out[:, 0] if self._single else out

    def predict(self, X, return_std=False, include_noise=False):
        """Kriging predictor (BLUP) and optionally its standard error.

        Parameters
        ----------
        X : array-like of shape (n_points, n_features)
            Prediction sites.
        return_std : bool, default False
            Also return the standard deviation from DACE's mean squared error
            ``sigma2 (1 + u^T (F^T R^-1 F)^-1 u - r^T R^-1 r)``,
            ``u = F^T R^-1 r - f``: the error of the predicted **latent** mean
            (noise-free function). With ``std_calibration`` it is multiplied by
            ``std_scale_``. With ``theta_uncertainty="mixture"`` the mean and the
            standard deviation are those of the mixture over the draws of theta
            (``theta_draws_``, ``theta_weights_``).
        include_noise : bool or array-like of shape (n_points,), default False
            Only with ``return_std``: the standard deviation of a **new
            observation** at ``X`` (latent variance plus noise variance) instead
            of the latent mean's. ``True`` adds the fitted or given homoscedastic
            ``noise_``; an array gives the noise variance (units of ``y``
            squared) at each point, needed for heteroscedastic noise. Without a
            noise model the noise is 0.

        Returns
        -------
        mean : numpy.ndarray of shape (n_points,) or (n_points, n_outputs)
            Latent mean (the noise has zero mean).
        std : numpy.ndarray, same shape as ``mean``
            Only when ``return_std`` is True.
        """
        check_is_fitted(self, "theta_")
        return_std = check_scalar(return_std, "return_std", "boolean", owner="Kriging.predict")
        check_numeric(X, "X")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        extra = self._new_noise(include_noise, X.shape[0]) if return_std else None
        Xn = (X - self._x_mean) / self._x_std
        if getattr(self, "_mixture", None) is not None:
            return self._predict_mixture(Xn, return_std, extra)
        n = self._Xn.shape[0]
        m = self._gamma.shape[1]
        mean = np.empty((X.shape[0], m))
        mse = np.empty(X.shape[0]) if return_std else None
        chunk = max(1, 2**21 // max(n, 1))
        for a in range(0, X.shape[0], chunk):
            xb = Xn[a : a + chunk]
            r, _ = _gp.correlation(xb, self._Xn, self.theta_, self.corr, derivative=False)
            f = _gp.trend_matrix(xb, self._powers)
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
        self._check_variance(mse, Xn)
        var = np.maximum(mse, 0.0)[:, None] * self._sigma2n
        if extra is not None:
            var = var + extra
        std = np.sqrt(var) * self._y_std * np.atleast_1d(self.std_scale_)
        return mean, (std[:, 0] if self._single else std)

    def _predict_mixture(self, Xn, return_std, extra):
        """``predict`` with ``theta_uncertainty="mixture"``."""
        mean, var, mse = _theta_mixture.mixture_predict(
            self._mixture, Xn, self._Xn, self._powers, self.corr, return_var=return_std
        )
        mean = self._as_output(mean)
        if not return_std:
            return mean
        self._check_variance(mse, Xn)
        if extra is not None:
            var = var + extra
        std = np.sqrt(var) * self._y_std * np.atleast_1d(self.std_scale_)
        return mean, (std[:, 0] if self._single else std)

    def _new_noise(self, include_noise, n_points):
        """Noise variance (normalized, (n_points, m) or None) added by ``include_noise``."""
        if isinstance(include_noise, (bool, np.bool_)):
            if not include_noise or self._noise_kind is None:
                return None
            if self._noise_kind == "ratio":
                return self._noise_n[None, :]
            if np.ndim(self._known_noise) == 1:
                raise ValueError(
                    "`include_noise=True` needs one noise variance for the new points, but "
                    "Kriging was fitted with one variance per sample (heteroscedastic); pass "
                    "`include_noise` as an array of the noise variance at each point."
                )
            return np.full((1, 1), self._known_noise / self._y_std[0] ** 2)
        arr = check_array(include_noise, "include_noise", ndim=(0, 1))
        if arr.ndim == 1 and arr.size != n_points:
            raise ValueError(
                f"`include_noise` must be a bool, a scalar or one variance per point "
                f"({n_points}); got {arr.size} entries."
            )
        if np.any(arr < 0):
            raise ValueError("`include_noise` variances must be >= 0.")
        return np.reshape(arr, (-1, 1)) / self._y_std**2

    def _check_variance(self, mse, Xn):
        """Warn when rounding dominates the predicted variance.

        Two signs: the condition number of R exceeds 1/eps (no significant
        digit left in ``r^T R^-1 r``), or the computed variance is zero or
        negative (clipped) at a site that is not a training site.
        """
        if not np.any(self._sigma2n > 0):  # every output constant: the std is exactly zero
            return
        bad = np.flatnonzero(mse <= 0.0)
        n_new = 0
        if bad.size:
            # a zero variance is right at a training site (interpolation): skip those
            d2 = cdist(Xn[bad], self._Xn, "sqeuclidean").min(axis=1)
            n_new = int(np.count_nonzero(d2 > 1e-20 * max(1.0, float(np.max(self._Xn**2)))))
        cond = self.condition_number_
        if n_new == 0 and cond * _gp.EPS <= _VARIANCE_RESOLUTION:
            return
        what = (
            f"the computed variance is zero or negative at {n_new} of {mse.size} sites that "
            "are not training sites"
            if n_new
            else "the variance can be far too small away from the data"
        )
        warnings.warn(
            f"Kriging.predict: the predicted standard deviation is dominated by rounding: "
            f"the correlation matrix has condition number ~{cond:.2g} (nugget "
            f"{self.nugget_:.2g}), beyond 1/eps, and {what}. Use a larger fixed `nugget`, "
            "fewer or more spread-out sites, or a larger theta.",
            IllConditionedWarning,
            stacklevel=user_stacklevel(),
        )

    @property
    def _beta_n(self):
        return self.beta_[:, None] if self._single else self.beta_

    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out predictions at the training sites.

        Dubrule (1983): with theta (and the nugget, the noise and the
        normalization) held fixed at their fitted values, the leave-one-out
        error at site ``i`` is ``e_i = [Q y]_i / Q_ii`` with
        ``Q = R^-1 - R^-1 F (F^T R^-1 F)^-1 F^T R^-1``; the trend is re-estimated
        without point ``i``. This equals refitting on the other ``n - 1``
        points with fixed theta, at the cost of one fit. Here ``Q y = alpha``
        and ``Q_ii = [R^-1]_ii - |row_i(L^-T Q_F)|^2``. With a noise model the
        formula is exact as well (the noise is on the diagonal of ``R``).

        Parameters
        ----------
        return_std : bool, default False
            Also return the standard deviation of each leave-one-out error
            ``y_i - y_hat_{-i}(x_i)``, ``sqrt(sigma2 / Q_ii)`` (Dubrule; the
            process variance held fixed, noise included, times ``std_scale_``).
            ``(y - pred) / std`` are the standardized LOO residuals, which
            should look like N(0, 1) draws when the model is calibrated.

        Returns
        -------
        numpy.ndarray
            LOO predictions, same shape as the training ``y``.
        numpy.ndarray
            Their standard deviations, same shape; only with ``return_std``.
        """
        check_is_fitted(self, "theta_")
        e, var = self._loo_n()
        Yn = (self.y_train_.reshape(len(self.y_train_), -1) - self._y_mean) / self._y_std
        pred = self._as_output(Yn - e)
        if not return_std:
            return pred
        std = np.sqrt(var) * self._y_std * np.atleast_1d(self.std_scale_)
        return pred, (std[:, 0] if self._single else std)

    def _loo_n(self):
        """Return the normalized LOO errors (n, m) and their variances ``sigma2 / Q_ii``."""
        if getattr(self, "_mixture", None) is not None:
            return _theta_mixture.mixture_loo(self._mixture)
        e, qii = _gp.loo_residuals(self._L, self._Q, self._gamma, return_q=True)
        return e, self._sigma2n[None, :] / qii[:, None]

    def _loo_standardized(self):
        e, var = self._loo_n()
        # a constant output column has zero LOO error and zero variance: z = 0 there
        return np.where(var > 0, e / np.sqrt(np.where(var > 0, var, 1.0)), 0.0)


def _plain_finite(X, y) -> bool:
    """Tell whether scikit-learn's ``validate_data`` would return ``X`` and ``y`` as given.

    Float64 ndarrays, ``X`` 2-D with at least 2 rows and 1 column, ``y`` 1-D or 2-D
    (at least 1 column) with the rows of ``X``, all finite: the validation would
    return the same objects and only set ``n_features_in_`` (a fit of 12-24 points
    spent ~0.8 ms, 6 % of its time, in it). Anything else goes through it.
    """
    return (
        type(X) is np.ndarray
        and type(y) is np.ndarray
        and X.dtype == np.float64
        and y.dtype == np.float64
        and X.ndim == 2
        and X.shape[0] >= 2
        and X.shape[1] >= 1
        and y.ndim in (1, 2)
        and y.shape[0] == X.shape[0]
        and (y.ndim == 1 or y.shape[1] >= 1)
        and bool(np.isfinite(X).all())
        and bool(np.isfinite(y).all())
    )


def _has_duplicate_rows(X) -> bool:
    """Tell whether two rows of ``X`` are equal (sorted lexicographically, then neighbours)."""
    if X.shape[0] < 2:
        return False
    Xs = X[np.lexsort(X.T[::-1])]
    return bool(np.any(np.all(Xs[1:] == Xs[:-1], axis=1)))


def profile_restarts(best, runs, k, Xn, F, Y, corr, lo, hi, ladder, pooled, noise, reml):
    """More L-BFGS-B runs, from the best points of 1-D profiles through the optimum.

    From the optimum ``best`` of the first runs, each ``theta_j`` in turn is
    multiplied by each of :data:`PROFILE_FACTORS` (the others and the noise
    parameter kept): ``2 d`` likelihood evaluations. The ``k`` points with the
    highest likelihood start one L-BFGS-B run each; the best of all runs is
    returned with the runs appended. A local maximum that the isotropic scan and
    the starts near it share (the restricted likelihood of an anisotropic
    function, where one or two inputs need a larger theta than the others) is
    then left along the input whose profile rises again away from it.

    Parameters
    ----------
    best : numpy.ndarray
        Optimum of the first runs, as returned by
        :func:`romkit._gp.maximize_likelihood`.
    runs : list of OptimizationRun
        The first runs.
    k : int
        Number of extra runs.
    Xn, F, Y, corr, lo, hi, ladder, pooled, noise, reml
        As for :func:`romkit._gp.maximize_likelihood`.

    Returns
    -------
    best : numpy.ndarray
        As returned by :func:`romkit._gp.maximize_likelihood` (theta, then the
        noise parameter with a noise model).
    runs : list of OptimizationRun
    """
    d = Xn.shape[1]
    theta = np.asarray(best[:d], dtype=float)
    eta = None if noise is None else float(np.log(best[d]))
    cands = []
    for j in range(d):
        for f in PROFILE_FACTORS:
            th = theta.copy()
            th[j] = np.clip(th[j] * f, lo[j], hi[j])
            if th[j] == theta[j]:
                continue
            fit = _gp.fit_at(th, Xn, F, Y, corr, ladder, pooled, None, noise, eta, reml)
            if fit is not None:
                cands.append((fit.loglik, j, th))
            del fit  # one candidate's n x n arrays alive at a time
    cands.sort(key=lambda c: -c[0])
    best_ll = max((r.log_likelihood for r in runs), default=-np.inf)
    runs = list(runs)
    for _, _, th in cands[:k]:
        t, r = _gp.maximize_likelihood(
            Xn,
            F,
            Y,
            corr=corr,
            lo=lo,
            hi=hi,
            ladder=ladder,
            pooled=pooled,
            theta0=th,
            n_starts=1,
            random_state=0,
            noise=noise,
            reml=reml,
        )
        runs.extend(r)
        if r[0].log_likelihood > best_ll:
            best, best_ll = t, r[0].log_likelihood
    return best, runs


def student_t_factor(n: int) -> float:
    """Return the standard deviation of Student's t with ``n`` degrees of freedom.

    That is ``sqrt(n / (n - 2))``.

    ``std_calibration`` estimates the scale ``s`` of the standardized errors
    from ``n`` held-out errors, ``s^2 = mean(z_i^2)``. For a new standardized
    error ``z`` of the same Gaussian law, ``z / s`` follows Student's t with
    ``n`` degrees of freedom (the prediction interval of a new draw when the
    variance is estimated), whose standard deviation is ``s sqrt(n / (n - 2))``:
    that is the calibrated factor, so that ``mean +- 1.96 std`` is close to the
    t interval (``n = 10``: 2.19 s against ``t_0.975 = 2.23`` s). It tends to 1 as
    ``n`` grows (1.05 at ``n = 20``, 1.01 at ``n = 100``).
    """
    if n < 3:
        raise ValueError(f"the t factor needs at least 3 held-out errors; got {n}.")
    return math.sqrt(n / (n - 2.0))


def loo_log_density(fit) -> float:
    """Leave-one-out log predictive density of a GLS fit, its scale profiled out.

    The cross-validation (pseudo-)likelihood of Sundararajan and Keerthi (2001)
    from Dubrule's closed-form LOO (:func:`romkit._gp.loo_residuals`): with the
    LOO errors ``e_i`` and ``Q_ii`` of one output, the predictive variance of
    ``e_i`` is ``s / Q_ii``, and the scale ``s`` that maximizes
    ``sum_i log N(e_i; 0, s / Q_ii)`` is ``mean_i(e_i^2 Q_ii)``, so that

    ``l_LOO = 1/2 sum_i log Q_ii - n/2 log(2 pi mean_i(e_i^2 Q_ii)) - n/2``,

    summed over outputs. It does not depend on the process variance, so it
    ranks the maximum and the restricted likelihood's theta (whose ``sigma2``
    differ by ``n / (n - p)``) on the correlation model alone. ``-inf`` for a
    failed fit (``None``).
    """
    if fit is None:
        return -np.inf
    gamma = linalg.solve_triangular(fit.L, fit.resid, lower=True, trans="T", check_finite=False)
    e, qii = _gp.loo_residuals(fit.L, fit.Q, gamma, return_q=True)
    n = e.shape[0]
    ms = np.mean(e**2 * qii[:, None], axis=0)
    ms = np.maximum(ms, 1e-300)  # an output interpolated exactly by the trend
    return float(np.sum(0.5 * np.sum(np.log(qii)) - 0.5 * n * np.log(2.0 * np.pi * ms) - 0.5 * n))


def _check_calibration_size(how: str, n: int, p: int, poly: int) -> None:
    """Clear error when ``std_calibration`` cannot work with ``n`` samples and ``p`` terms."""
    if n < 3:
        raise ValueError(
            f"`std_calibration`={how!r} needs at least 3 samples (its scale is estimated "
            f"from the held-out errors); got {n}. Use std_calibration=None."
        )
    if how == "cv":
        k = min(CV_FOLDS, n)
        smallest = n - math.ceil(n / k)
        if smallest <= p:
            raise ValueError(
                f"`std_calibration`='cv' refits on folds of {smallest} of the {n} samples, "
                f"not more than the {p} trend terms of poly={poly}; use more samples, a "
                "lower `poly` or std_calibration='loo'."
            )


def noise_ratio_bounds(n: int) -> tuple[float, float]:
    """Bounds of the estimated noise ratio: DACE's ``(10 + n) eps`` to ``NOISE_RATIO_MAX``.

    At the lower bound the model is the interpolator of ``noise=None`` (a higher
    floor, 1e-10, smoothed noiseless data: test RMSE up to 45x the interpolator's on
    the calibration suite).
    """
    return _gp.nugget_ladder(n, None)[0], NOISE_RATIO_MAX


def _optimize_eta(theta, Xn, F, Y, corr, ladder, pooled, noise, reml=False):
    """Maximize the likelihood over the noise parameter alone (theta fixed)."""
    from scipy.optimize import minimize_scalar

    def nll(eta):
        fit = _gp.fit_at(theta, Xn, F, Y, corr, ladder, pooled, None, noise, eta, reml)
        return np.inf if fit is None else -fit.loglik

    res = minimize_scalar(
        nll,
        bounds=(np.log(noise.lo), np.log(noise.hi)),
        method="bounded",
        options={"xatol": 1e-6},
    )
    return float(res.x)


def _with_constant_columns(fit, varying):
    """``fit`` of the varying columns, widened by exact zeros for the constant ones.

    A constant column is zero after its shift (``y_mean`` = the constant,
    ``y_std`` = 1): zero trend coefficients, zero residual and zero process
    variance, so it is predicted as the constant with zero standard deviation.
    """
    m = varying.size

    def widen(A):
        out = np.zeros((*A.shape[:-1], m))
        out[..., varying] = A
        return out

    fit.beta, fit.resid = widen(fit.beta), widen(fit.resid)
    fit.sigma2, fit.obj_var = widen(fit.sigma2), widen(fit.obj_var)
    return fit

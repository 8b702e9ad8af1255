"""Two-fidelity co-Kriging and the multi-fidelity POD field surrogate (Sec. 2.3.3).

The expensive function is modelled as ``Z_e(x) = rho Z_c(x) + Z_d(x)``
(Eq. 2.31; Kennedy & O'Hagan 2000, Forrester et al. 2007) and fitted in the
recursive way: a Kriging of the cheap data, then ``rho`` and a Kriging of the
differences ``y_e - rho y_c_hat(X_e)`` on the expensive points (Eq. 2.36).
``rho`` is obtained in one of three ways (``CoKriging(rho=...)``):

``"fast"``
    The dissertation's method, exactly: cheap and expensive outputs are
    normalized by their mean and standard deviation, the cheap Kriging has an
    order-3 trend and Gaussian correlation, ``rho`` is the cosine similarity of
    the normalized cheap prediction at ``X_e`` and the normalized expensive data
    (Eq. 2.35), and the difference Kriging (order 3, Gaussian) is fitted to the
    normalized differences (Eq. 2.36). Theta bounds default to [1, 200] as with
    DACE in the dissertation. A cosine lies in [-1, 1], so this ``rho`` is a
    correlation, not a scale factor.
``"ls"``
    Closed-form least squares: ``y_e`` regressed on ``[y_c_hat(X_e), f(X_e)]``
    (the cheap prediction plus the difference trend), i.e. the projection of
    ``y_e`` on the cheap prediction after removing the trend. It can exceed 1.
``"mle"``
    Maximum likelihood of the difference process with ``rho`` as an extra GLS
    trend coefficient (Le Gratiet 2013): for each ``theta_d`` the GLS estimates
    of ``rho`` and of the trend coefficients are in closed form and the
    concentrated likelihood is maximized over ``theta_d``.

``"joint"``
    The ``"mle"`` fit, then the likelihood of **all** data of both levels
    (:mod:`romkit._mf_joint`: Eq. 2.31 as one Gaussian process over both
    levels, Kennedy & O'Hagan 2000) is maximized over both levels' theta,
    ``rho`` and the variance ratio, started from the recursive estimates, from
    the difference theta tied to the cheap one and from two smooth
    (small-theta) discrepancies, with a one-sided prior that keeps the
    discrepancy no rougher than the cheap response unless the data insist
    (``discrepancy_prior``); the optimum kept is the most probable one, or, where
    the expensive level has no more points than parameters of its own, the one
    of smallest closed-form leave-one-out error (``selection``); the predictor
    and the leave-one-out formulas use the joint covariance. The expensive
    level's correlation is then informed by the cheap data, not by the few
    expensive points alone. Multi-output data share one ``rho`` on normalized
    data.

Multi-output data get one ``rho`` per output column (``"joint"``: one on
normalized data) and one shared correlation model per level (as
:class:`romkit.Kriging`). :class:`MultiLevelCoKriging` chains the same steps
over more than two levels.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import linalg
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data

from romkit import _gp, _mf_joint
from romkit._gp import IllConditionedWarning, n_trend_terms, trend_powers
from romkit._kriging import Kriging
from romkit._warn import user_stacklevel
from romkit.utils import Interval, Options, check_array, check_scalar, validate_params

__all__ = ["CoKriging", "MultiLevelCoKriging"]

_RHO_MODES = ("fast", "ls", "mle", "joint")
#: how the joint fit chooses among its starts' optima (:func:`resolved_selection`)
SELECTIONS = ("auto",) + _mf_joint.SELECTIONS
#: theta of the extra starts of the joint fit with smooth (near-polynomial) discrepancies
FLAT_STARTS = (1e-4, 1e-2)


class CoKriging(RegressorMixin, BaseEstimator):
    """Two-fidelity co-Kriging ``Z_e = rho Z_c + Z_d`` (Eq. 2.31-2.36).

    Parameters
    ----------
    rho : {"joint", "mle", "ls", "fast"} or None, default None
        How ``rho`` (and the correlation of each level) is obtained (see the
        module docstring): ``"fast"`` is the dissertation's cosine (Eq. 2.35)
        on normalized data, ``"ls"`` closed-form least squares, ``"mle"``
        maximum likelihood of the difference level (GLS, Le Gratiet), all three
        recursive; ``"joint"`` the ``"mle"`` fit followed by the maximum of the
        likelihood of both levels' data at once (theta of both levels, ``rho``
        and the variance ratio), its predictor conditioning on all
        observations. ``None`` is ``"joint"`` for a single output on a
        non-nested design without ``noise``, ``std_calibration`` or fixed theta
        (which ``"joint"`` does not support), ``"mle"`` otherwise (one ``rho``
        per output column). On a nested design (every expensive site is a cheap
        site) the joint likelihood factorizes into the two levels' (Le Gratiet
        2013), so the recursive fit is the joint one at a fraction of the cost.
        Chosen by measurement over the two-fidelity suite and the emukit
        designs, non-nested, 5 seeds (``benchmarks/bench_mf_suite.py``): the
        joint fit's median error is at or below the recursive one's on all
        twelve designs, by up to 2.3x (Park 30/5; 2.1x on Borehole 80/20, 1.7x
        on Currin 12/5).
        The default was ``"fast"`` (the dissertation's method) until the suite
        showed that its order-3 difference trend cannot fit the small expensive
        designs; pass ``rho="fast"`` for the dissertation's setting.
    poly : int, optional
        Trend order of the cheap Kriging. Default: 3 for ``"fast"`` (the
        dissertation), 0 (ordinary Kriging, as SMT's MFK) otherwise.
    poly_diff : int, optional
        Trend order of the difference Kriging. Default: 3 for ``"fast"``, 1
        for ``"ls"``, 0 for ``"mle"`` (as SMT's MFK). ``"ls"`` regresses
        ``y_e`` on the cheap prediction and this trend by ordinary least
        squares, so the trend must absorb the discrepancy (Forrester's linear
        ``-20 x + 20``: rho 0.94 and RMSE 2.8 with order 0, rho 2.000 and RMSE
        0.057 with order 1). ``"mle"`` estimates rho by GLS under the
        correlated difference process and needs no such help; on the
        two-fidelity suite (``benchmarks/bench_mf_suite.py``) its former
        linear default cost 2x on Park (15 expensive points, 4 inputs: 5 trend
        terms plus rho) and up to 2x on Branin. The expensive design needs
        more points than trend terms (plus one for ``rho`` in
        ``"ls"``/``"mle"``).
    corr : {"gauss", "matern52", "exp"}, default "gauss"
        Correlation of both levels (the dissertation: Gaussian).
    theta_bounds : tuple (low, high), optional
        Bounds of theta on normalized inputs, both levels. Default ``(1, 200)``
        for ``"fast"`` (DACE in the dissertation), ``(1e-6, 1e2)`` otherwise
        (:class:`romkit.Kriging`'s; the former ``1e-3`` lower bound made the
        Borehole problem 3x less accurate than SMT's MFK).
    theta_cheap, theta_diff : float or array_like, optional
        Fixed correlation parameters of the cheap / difference level (no
        optimization of that level), e.g. 10 and 20 as in the dissertation's
        Ch. 4 model. ``None`` optimizes within ``theta_bounds``.
    nugget : float, optional
        Passed to both Kriging levels (``None``: automatic, as Kriging).
    n_starts : int, default 3
        Optimizer starts per level.
    random_state : int, RandomState, Generator or None, default 0
        Seed (an int in [0, 2**32 - 1]) or generator of the extra starts.
    noise : None, "estimate" or tuple (noise_cheap, noise_exp), default None
        Observation noise of each level, as :class:`romkit.Kriging`'s ``noise``
        (``None``, ``"estimate"``, a known variance or one per sample); a single
        value applies to both levels. The expensive level's noise is that of
        the difference model (the cheap prediction at ``X_exp`` is smooth); with
        ``rho="mle"`` an estimated noise ratio is part of the joint likelihood
        of ``rho`` and ``theta_d``, while a known expensive-level variance
        enters only the difference Kriging (its process variance is fitted at
        the ``theta_d`` of the noise-free joint likelihood).
    std_calibration : {None, "loo", "cv"}, default None
        Passed to both levels (see :class:`romkit.Kriging`); each level's
        standard deviation is rescaled before they are combined. The difference
        level is fitted at the ``theta_d`` of the joint likelihood (``"mle"``)
        or of ``theta_diff``, so its folds keep that theta: there ``"cv"``
        rescales for the variance estimate only, not for theta's uncertainty.
    shared_theta : bool, default True
        Multi-output ``y``: ``True`` fits one correlation model per level for
        all outputs (as DACE and the dissertation; one factorization per
        likelihood evaluation whatever the number of outputs). ``False`` fits
        an independent co-Kriging per output column (``estimators_``), which
        is ``n_outputs`` times the work but lets each output have its own
        theta: better when outputs of very different energy (POD modes) share
        one model (docs/reproduction.md, "A limitation found (shared theta across
        many outputs)"; benchmarks/README.md, "5-D field problem").
    discrepancy_prior : float or None, default 1.0
        ``rho="joint"`` only: scale ``s`` of a one-sided prior on the difference
        level's correlation, ``log(theta_d / theta_c)`` half-normal with std ``s``
        per input (the fit maximizes the posterior, not the likelihood): a
        difference no rougher than the cheap response costs nothing, one ``e``
        times rougher along an input costs ``1 / (2 s^2)`` log-likelihood units.
        The discrepancy is then as smooth as the data allow (Kennedy & O'Hagan's
        smooth discrepancy); with a few expensive points in several inputs the
        likelihood alone tends to a short-correlation discrepancy. ``None``:
        maximum likelihood. Over the twelve benchmark designs (non-nested, 5 seeds,
        ``selection="auto"``) the prior lowered the median error on nine (by up to
        60 %, Park 30/5; 10 % on Park 60/15), left two unchanged and raised it on one
        (Hartmann-3 40/12, 3 %) (``benchmarks/bench_mf_suite.py``).
    selection : {"auto", "likelihood", "loo"}, default "auto"
        Joint fit only: which of the optimizer starts' optima is kept. ``"likelihood"``:
        the most likely one (a posteriori, with ``discrepancy_prior``); ``"loo"``: the one
        of smallest closed-form leave-one-out error of the expensive level (Dubrule's
        formula on the joint covariance, each expensive observation predicted from all
        other observations of both levels); ``"auto"``: ``"loo"`` when the expensive
        level has no more points than parameters of its own (trend terms, ``rho``, ``d``
        theta and the variance ratio: ``n_exp <= p + d + 2``), where the likelihood has
        no degree of freedom left to choose the discrepancy, ``"likelihood"`` otherwise.
        Measured over the twelve benchmark designs (``benchmarks/bench_mf_suite.py``,
        non-nested, 5 seeds): ``"auto"`` chooses by LOO on Park 30/5, Borehole 60/5,
        Currin 12/5 and Forrester 11/4 and lowers the median error on Park 30/5 from
        1.59x to 0.83x SMT MFK's; choosing by LOO everywhere would raise it on
        Branin 30/10 from 0.84x to 1.34x the better peer's (10 points in 2 inputs,
        where the likelihood is the better judge).

    Attributes
    ----------
    rho_ : float or ndarray of shape (n_outputs,)
        Scale factor(s). For ``"fast"`` it is the Eq. 2.35 cosine between the
        **normalized** data (so the raw-unit factor is
        ``rho_ * y_exp_std / y_cheap_std``, given as ``rho_raw_``); for ``"ls"``
        and ``"mle"`` it is in the units of the data.
    rho_raw_ : float or ndarray of shape (n_outputs,)
        Scale factor in the units of the data: ``y_e ~ rho_raw_ * y_c + delta``.
    cheap_model_ : Kriging
        Kriging of the cheap data (``"joint"``: of the recursive fit that
        started the joint one).
    diff_model_ : Kriging
        Kriging of the differences on the expensive points (``"joint"``: as
        ``cheap_model_``).
    joint_ : JointFit or None
        The joint fit of both levels (``"joint"``), else ``None``.
    selection_ : {"likelihood", "loo"} or None
        How the joint fit's optimum was chosen (``selection`` resolved), ``None``
        without a joint fit.
    estimators_ : list of CoKriging or None
        ``shared_theta=False`` with several outputs: one fitted single-output
        co-Kriging per column (``cheap_model_`` and ``diff_model_`` are then
        lists of their levels); otherwise ``None``.
    theta_diff_log_likelihood_ : float
        ``"mle"`` only: concentrated log-likelihood of the difference level at
        the optimum (normalized data, summed over outputs).
    n_features_in_ : int
    n_outputs_ : int

    Examples
    --------
    >>> import numpy as np
    >>> from romkit import CoKriging
    >>> def f_e(x):  # expensive
    ...     return (6 * x - 2) ** 2 * np.sin(12 * x - 4)
    >>> def f_c(x):  # cheap: scaled and shifted
    ...     return 0.5 * f_e(x) + 10 * (x - 0.5) - 5
    >>> Xc = np.linspace(0.0, 1.0, 11).reshape(-1, 1)
    >>> Xe = np.array([[0.0], [0.4], [0.6], [1.0]])
    >>> ck = CoKriging().fit(Xc, f_c(Xc[:, 0]), Xe, f_e(Xe[:, 0]))
    >>> print(f"{ck.predict([[0.75]])[0]:.1f} (exact {f_e(0.75):.1f})")
    -6.0 (exact -6.0)
    """

    def __init__(
        self,
        rho=None,
        poly=None,
        poly_diff=None,
        corr="gauss",
        theta_bounds=None,
        theta_cheap=None,
        theta_diff=None,
        nugget=None,
        n_starts=3,
        random_state=0,
        shared_theta=True,
        noise=None,
        std_calibration=None,
        discrepancy_prior=1.0,
        selection="auto",
    ):
        self.rho = rho
        self.poly = poly
        self.poly_diff = poly_diff
        self.corr = corr
        self.theta_bounds = theta_bounds
        self.theta_cheap = theta_cheap
        self.theta_diff = theta_diff
        self.nugget = nugget
        self.n_starts = n_starts
        self.random_state = random_state
        self.shared_theta = shared_theta
        self.noise = noise
        self.std_calibration = std_calibration
        self.discrepancy_prior = discrepancy_prior
        self.selection = selection

    # ------------------------------------------------------------------
    #: declarative constraints of the scalar hyperparameters (checked in ``fit``)
    _PARAMETER_CONSTRAINTS = {
        "rho": [None, Options(_RHO_MODES)],
        "poly": [None, Interval(int, 0, 3)],
        "poly_diff": [None, Interval(int, 0, 3)],
        "corr": [Options(_gp.CORRS)],
        "nugget": [None, Interval(float, 0, None, closed="left")],
        "n_starts": [Interval(int, 1, None)],
        "random_state": _gp.RANDOM_STATE,
        "shared_theta": ["boolean"],
        "discrepancy_prior": [None, Interval(float, 0, None, closed="neither")],
        "selection": [Options(SELECTIONS)],
    }

    def _settings(self):
        validate_params(self.get_params(deep=False), self._PARAMETER_CONSTRAINTS, owner="CoKriging")
        fast = self.rho == "fast"
        poly = (3 if fast else 0) if self.poly is None else self.poly
        default_diff = {"fast": 3, "ls": 1, "mle": 0, "joint": 0, None: 0}[self.rho]
        poly_diff = default_diff if self.poly_diff is None else self.poly_diff
        poly = _gp.check_poly(poly, "poly", "CoKriging")
        poly_diff = _gp.check_poly(poly_diff, "poly_diff", "CoKriging")
        bounds = (
            ((1.0, 200.0) if fast else (1e-6, 1e2))
            if self.theta_bounds is None
            else (self.theta_bounds)
        )
        return poly, poly_diff, bounds

    def _noise_levels(self):
        noise = self.noise
        if isinstance(noise, tuple):
            if len(noise) != 2:
                raise ValueError(
                    "The `noise` parameter of CoKriging must be None, 'estimate', a variance, "
                    f"or a pair (noise_cheap, noise_exp). Got a tuple of {len(noise)} instead."
                )
            return noise
        return noise, noise

    def _kriging(self, poly, bounds, theta, noise=None):
        return Kriging(
            noise=noise,
            std_calibration=self.std_calibration,
            poly=poly,
            corr=self.corr,
            theta0=theta,
            theta_bounds=bounds,
            optimize=theta is None,
            nugget=self.nugget,
            n_starts=self.n_starts,
            random_state=self.random_state,
        )

    # ------------------------------------------------------------------
    def fit(self, X_cheap, y_cheap, X_exp, y_exp):
        """Fit the cheap level, ``rho`` and the difference level (or all jointly).

        Parameters
        ----------
        X_cheap : array_like of shape (n_cheap, n_features)
        y_cheap : array_like of shape (n_cheap,) or (n_cheap, n_outputs)
        X_exp : array_like of shape (n_exp, n_features)
            Need not be a subset of ``X_cheap`` (non-nested designs are fine).
        y_exp : array_like of shape (n_exp,) or (n_exp, n_outputs)

        Returns
        -------
        self
        """
        return self._fit(X_cheap, y_cheap, X_exp, y_exp)

    def _fit(self, X_cheap, y_cheap, X_exp, y_exp, cheap=None):
        """``fit``; ``cheap``: an already fitted model of the level below (multi-level)."""
        poly, poly_diff, bounds = self._settings()
        Xc = check_array(X_cheap, "X_cheap", ndim=2, min_rows=2)
        Xe = check_array(X_exp, "X_exp", ndim=2, min_rows=2)
        yc = check_array(y_cheap, "y_cheap", ndim=(1, 2))
        ye = check_array(y_exp, "y_exp", ndim=(1, 2))
        if Xc.shape[0] != yc.shape[0]:
            raise ValueError(
                f"`X_cheap` and `y_cheap` must have the same number of rows; got {Xc.shape[0]} "
                f"and {yc.shape[0]}."
            )
        if Xe.shape[0] != ye.shape[0]:
            raise ValueError(
                f"`X_exp` and `y_exp` must have the same number of rows; got {Xe.shape[0]} "
                f"and {ye.shape[0]}."
            )
        if Xc.shape[1] != Xe.shape[1]:
            raise ValueError(
                f"`X_cheap` and `X_exp` must have the same number of columns (inputs); got "
                f"{Xc.shape[1]} and {Xe.shape[1]}."
            )
        d = Xe.shape[1]
        _gp.check_theta_bounds(bounds, d, "CoKriging")
        for name in ("theta_cheap", "theta_diff"):
            if getattr(self, name) is not None:
                _gp.check_theta(getattr(self, name), name, d, "CoKriging")
        # feature_names_in_ (a DataFrame's columns) and n_features_in_, as scikit-learn
        validate_data(self, X_exp, reset=True, skip_check_array=True)
        Yc, Ye = yc.reshape(len(yc), -1), ye.reshape(len(ye), -1)
        if Yc.shape[1] != Ye.shape[1] or yc.ndim != ye.ndim:
            raise ValueError(
                f"`y_cheap` and `y_exp` must have the same output width; got shapes {yc.shape} "
                f"and {ye.shape}."
            )
        if not self.shared_theta and ye.ndim == 2 and cheap is None:
            single = clone(self).set_params(shared_theta=True)
            self.estimators_ = [
                clone(single).fit(Xc, Yc[:, j], Xe, Ye[:, j]) for j in range(Ye.shape[1])
            ]
            self.cheap_model_ = [e.cheap_model_ for e in self.estimators_]
            self.diff_model_ = [e.diff_model_ for e in self.estimators_]
            self.rho_ = np.array([e.rho_ for e in self.estimators_])
            self.rho_raw_ = np.array([e.rho_raw_ for e in self.estimators_])
            self.X_exp_, self.y_exp_ = Xe, ye
            self.n_features_in_, self.n_outputs_ = Xe.shape[1], Ye.shape[1]
            self.selection_ = None
            return self
        self.estimators_ = None
        self.joint_ = None
        self.selection_ = None
        if cheap is None and self._resolved_rho(ye, Xc, Xe) == "joint":
            return self._fit_joint(Xc, yc, Xe, ye, poly, poly_diff, bounds)
        if self.selection == "loo":
            raise ValueError(
                "`selection='loo'` of CoKriging chooses among the optima of the joint fit, "
                f"but this fit is recursive (rho={self.rho!r}: 'joint' needs one output, "
                "no noise, calibration or fixed theta, and rho=None is recursive on a nested "
                "design); use rho='joint' or selection='auto'."
            )
        n_e, d = Xe.shape
        p_d = n_trend_terms(poly_diff, d)
        need = p_d + (0 if self.rho == "fast" else 1)
        if n_e <= need:
            what = "trend terms" if self.rho == "fast" else "trend terms + rho"
            raise ValueError(
                f"`X_exp` has {n_e} points but the difference model (poly_diff={poly_diff}, "
                f"{d} inputs) has {need} {what}; co-Kriging needs more expensive points than "
                "that. Lower `poly_diff` or add expensive samples."
            )
        ptp_e = np.ptp(Ye, axis=0)
        if np.any(ptp_e == 0):
            raise ValueError(
                f"`y_exp` has constant output column(s) {np.flatnonzero(ptp_e == 0).tolist()}; "
                "rho and the difference model are undefined for them."
            )

        single = ye.ndim == 1
        noise_c, noise_e = self._noise_levels()
        if cheap is not None:
            self.cheap_model_ = cheap
        else:
            self.cheap_model_ = _fit_level(
                self._kriging(poly, bounds, self.theta_cheap, noise_c),
                Xc,
                Yc[:, 0] if single else Yc,
                "cheap",
                {"`X`": "`X_cheap`", "`y`": "`y_cheap`"},
            )
        Yc_hat = np.asarray(self.cheap_model_.predict(Xe), dtype=float).reshape(n_e, -1)
        yc_mean, yc_scale = _gp.mean_std(Yc)
        spread = np.ptp(Yc_hat, axis=0)
        flat = np.flatnonzero(spread <= 1e-10 * np.where(yc_scale > 0, yc_scale, 1.0))
        if flat.size:
            raise ValueError(
                f"The cheap prediction at `X_exp` has zero variance for output(s) "
                f"{flat.tolist()[:10]}: rho is undefined (Eq. 2.35/2.36 need a cheap signal that "
                "varies over the expensive points)."
            )

        self._yc_mean, self._yc_std = yc_mean, yc_scale
        self._ye_mean, self._ye_std = _gp.mean_std(Ye)
        if self.rho == "fast":
            # Eq. 2.35 on normalized data, Eq. 2.36 for the differences
            C = (Yc_hat - self._yc_mean) / self._yc_std
            E = (Ye - self._ye_mean) / self._ye_std
            norms = np.linalg.norm(C, axis=0) * np.linalg.norm(E, axis=0)
            rho = np.einsum("ij,ij->j", C, E) / norms
            D = E - C * rho
            rho_raw = rho * self._ye_std / self._yc_std
        else:
            x_mean, x_std = _gp.mean_std(Xe, unit_if_zero=True)  # as the difference Kriging
            F = _gp.trend_matrix((Xe - x_mean) / x_std, trend_powers(poly_diff, d))
            if self.rho == "ls":
                rho = _ls_rho(Ye, Yc_hat, F)
                theta_d = self.theta_diff
            else:
                theta_d, rho, self.theta_diff_log_likelihood_ = self._mle(
                    (Xe - x_mean) / x_std,
                    F,
                    Ye / self._ye_std,
                    Yc_hat / self._ye_std,
                    bounds,
                    noise_e,
                )
            D = Ye - Yc_hat * rho
            rho_raw = rho
        if np.any(np.ptp(D, axis=0) == 0):
            raise ValueError(
                "The differences y_exp - rho * y_cheap_hat(X_exp) are constant for some output; "
                "the difference Kriging is undefined (the cheap model already explains y_exp "
                "exactly). Use the cheap model directly."
            )
        theta_d = self.theta_diff if self.rho == "fast" else theta_d
        self.diff_model_ = _fit_level(
            self._kriging(poly_diff, bounds, theta_d, noise_e),
            Xe,
            D[:, 0] if single else D,
            "difference",
            {"`X`": "`X_exp`", "`y`": "`y` (the differences, Eq. 2.36)", "poly=": "poly_diff="},
        )
        self.X_exp_, self.y_exp_ = Xe, ye
        self._yc_hat_exp = Yc_hat
        self._single = single
        self.rho_ = float(rho[0]) if self._single else rho
        self.rho_raw_ = float(rho_raw[0]) if self._single else rho_raw
        self._rho = rho
        self.n_features_in_ = d
        self.n_outputs_ = Ye.shape[1]
        return self

    def _resolved_rho(self, y_exp, X_cheap, X_exp):
        """``rho=None``: "joint" for one output on non-nested designs, else "mle".

        "joint" needs a single output without noise, calibration or fixed theta. On a
        nested design (every expensive site is a cheap site) the joint likelihood of the
        autoregressive model factorizes into the cheap level's and the difference
        level's (Le Gratiet 2013, Le Gratiet & Garnier 2014), so the recursive
        maximum-likelihood fit is already the joint one and the joint refit would only
        repeat it at 2-4x the cost.
        """
        if self.rho is not None:
            return self.rho
        plain = all(
            getattr(self, name) is None
            for name in ("noise", "std_calibration", "theta_cheap", "theta_diff")
        )
        one = y_exp.ndim == 1 or y_exp.shape[1] == 1
        return "joint" if plain and one and not is_nested(X_cheap, X_exp) else "mle"

    def _fit_joint(self, Xc, yc, Xe, ye, poly, poly_diff, bounds):
        """``rho="joint"``: the recursive ``"mle"`` fit, then the joint likelihood of both."""
        _check_joint_options(self, "CoKriging")
        rec = clone(self).set_params(rho="mle", selection="auto").fit(Xc, yc, Xe, ye)
        for name in (
            "cheap_model_ diff_model_ X_exp_ y_exp_ _yc_hat_exp _single n_features_in_ "
            "n_outputs_ _yc_mean _yc_std _ye_mean _ye_std"
        ).split():
            setattr(self, name, getattr(rec, name))
        models = [rec.cheap_model_, rec.diff_model_]
        self.joint_ = _joint_from_recursive(
            self, [Xc, Xe], [yc, ye], models, [rec.rho_raw_], [poly, poly_diff], bounds
        )
        rho = self.joint_.rho[0] * self.joint_.y_std[1] / self.joint_.y_std[0]
        self._rho = rho
        self.rho_ = self.rho_raw_ = float(rho[0]) if self._single else rho
        self.theta_diff_log_likelihood_ = rec.theta_diff_log_likelihood_
        return self

    def _mle(self, Xn, F, Y, C, bounds, noise_e=None):
        """Maximum likelihood of the difference level with ``rho`` as a trend coefficient.

        ``y_e = rho * c + F beta + z_d`` (Eq. 2.31; Le Gratiet 2013): the
        scaled cheap prediction ``c`` is one more trend column per output of
        the shared Gaussian-process core (:mod:`romkit._gp`), so for each
        ``theta_d`` ``rho`` and ``beta`` are GLS estimates in closed form and
        the concentrated likelihood ``l = -n/2 sum_j log sigma2_j - m/2 log|R|``
        is maximized with the same analytic gradients, starts and nugget ladder
        as :class:`romkit.Kriging`.
        """
        n, d = Xn.shape
        lo, hi = _gp.check_theta_bounds(bounds, d, "CoKriging")
        ladder = _gp.nugget_ladder(n, self.nugget)
        fixed = self.theta_diff is not None
        noise = None
        if isinstance(noise_e, str) and noise_e == "estimate" and not fixed:
            from romkit._kriging import NOISE_RATIO_START, noise_ratio_bounds

            noise = _gp.Noise("ratio", np.ones(n), *noise_ratio_bounds(n), NOISE_RATIO_START)
        eta = None
        with _gp.blas_threads(n):
            if fixed:
                theta = _gp.check_theta(self.theta_diff, "theta_diff", d, "CoKriging")
            else:
                theta, _ = _gp.maximize_likelihood(
                    Xn,
                    F,
                    Y,
                    corr=self.corr,
                    lo=lo,
                    hi=hi,
                    ladder=ladder,
                    pooled=False,
                    theta0=None,
                    n_starts=self.n_starts,
                    random_state=self.random_state,
                    C=C,
                    noise=noise,
                )
                if noise is not None:
                    theta, eta = theta[:d], float(np.log(theta[d]))
            fit = _gp.fit_at(theta, Xn, F, Y, self.corr, ladder, False, C, noise, eta)
        if fit is None:
            where = f"theta_diff={theta}" if fixed else "every theta tried"
            raise ValueError(
                f"rho is undefined at {where}: the cheap prediction at `X_exp` is collinear "
                "with the difference trend (lower `poly_diff`), or the correlation matrix is "
                "singular."
            )
        if fit.nugget > ladder[0] and self.nugget is None:
            warnings.warn(
                f"CoKriging(rho='mle'): difference correlation ill-conditioned at theta={theta}; "
                f"nugget raised to {fit.nugget:.3g}.",
                IllConditionedWarning,
                stacklevel=user_stacklevel(),
            )
        if not fixed:
            _gp.warn_theta_on_bounds(
                "CoKriging(rho='mle') difference level", theta, lo, hi, stacklevel=4
            )
        return theta, fit.rho, fit.loglik

    # ------------------------------------------------------------------
    def _combine(self, yc, yd, sc=None, sd=None):
        if self.rho == "fast":
            c = (yc - self._yc_mean) / self._yc_std
            mean = self._ye_mean + self._ye_std * (self._rho * c + yd)
            std = None
            if sc is not None:
                std = self._ye_std * np.sqrt((self._rho * sc / self._yc_std) ** 2 + sd**2)
        else:
            mean = self._rho * yc + yd
            std = None if sc is None else np.sqrt((self._rho * sc) ** 2 + sd**2)
        if self._single:
            mean = mean[:, 0]
            std = None if std is None else std[:, 0]
        return mean, std

    def predict(self, X, return_std=False):
        """Co-Kriging prediction ``rho * y_c_hat(x) + y_d_hat(x)`` of the expensive function.

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Also return ``sqrt(rho^2 s_c^2(x) + s_d^2(x))`` from the two levels'
            Kriging standard errors (the levels treated as independent, ``rho``
            and the hyperparameters as known).

        Returns
        -------
        mean : ndarray of shape (n,) or (n, n_outputs)
        std : ndarray, same shape, only when ``return_std`` is True
        """
        check_is_fitted(self)
        return_std = check_scalar(return_std, "return_std", "boolean", owner="CoKriging.predict")
        named = X
        X = check_array(X, "X", ndim=2, min_rows=1)
        if X.shape[1] != self.n_features_in_:
            raise ValueError(
                f"`X` must have {self.n_features_in_} columns (as in fit); got shape {X.shape}."
            )
        if hasattr(named, "columns"):
            validate_data(self, named, reset=False, skip_check_array=True)
        n = X.shape[0]
        if getattr(self, "joint_", None) is not None:
            return _joint_output(_mf_joint.predict(self.joint_, X, return_std=return_std), self)
        if self.estimators_ is not None:
            outs = [e.predict(X, return_std=return_std) for e in self.estimators_]
            if return_std:
                return np.column_stack([o[0] for o in outs]), np.column_stack([o[1] for o in outs])
            return np.column_stack(outs)
        if return_std:
            yc, sc = self.cheap_model_.predict(X, return_std=True)
            yd, sd = self.diff_model_.predict(X, return_std=True)
            mean, std = self._combine(
                *(np.asarray(a, dtype=float).reshape(n, -1) for a in (yc, yd, sc, sd))
            )
            return mean, std
        yc = np.asarray(self.cheap_model_.predict(X), dtype=float).reshape(n, -1)
        yd = np.asarray(self.diff_model_.predict(X), dtype=float).reshape(n, -1)
        return self._combine(yc, yd)[0]

    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out predictions at the expensive points.

        Each expensive point is left out of the **difference** level only
        (Dubrule's formula, :meth:`romkit.Kriging.loo_predict`, theta held
        fixed); the cheap model **and rho** are held fixed at their values
        fitted on all data. This matches the dissertation's use (the cheap
        model is an existing surrogate) and costs one fit.

        Parameters
        ----------
        return_std : bool, default False
            Also return ``sqrt(rho^2 s_c^2(x_i) + s_d,-i^2)``: the cheap level's
            standard error at the expensive point and the difference level's
            leave-one-out standard deviation (Dubrule, noise included).

        Returns
        -------
        ndarray, same shape as ``y_exp``
        ndarray, same shape, only with ``return_std``
        """
        check_is_fitted(self)
        if self.estimators_ is not None:
            outs = [e.loo_predict(return_std=return_std) for e in self.estimators_]
            if return_std:
                return np.column_stack([o[0] for o in outs]), np.column_stack([o[1] for o in outs])
            return np.column_stack(outs)
        if getattr(self, "joint_", None) is not None:
            pred, std = _mf_joint.loo(self.joint_)
            return _joint_output((pred, std) if return_std else pred, self)
        n = self._yc_hat_exp.shape[0]
        if not return_std:
            yd = np.asarray(self.diff_model_.loo_predict(), dtype=float).reshape(n, -1)
            return self._combine(self._yc_hat_exp, yd)[0]
        yd, sd = self.diff_model_.loo_predict(return_std=True)
        _, sc = self.cheap_model_.predict(self.X_exp_, return_std=True)
        return self._combine(
            self._yc_hat_exp, *(np.asarray(a, dtype=float).reshape(n, -1) for a in (yd, sc, sd))
        )


def is_nested(X_cheap, X_exp, rtol=1e-10):
    """Whether every row of ``X_exp`` is (to ``rtol`` of each input's range) a row of ``X_cheap``.

    Parameters
    ----------
    X_cheap : numpy.ndarray of shape (n_cheap, d)
    X_exp : numpy.ndarray of shape (n_exp, d)
    rtol : float, default 1e-10
        Tolerance on the largest input difference, relative to that input's range over
        both designs.

    Returns
    -------
    bool
    """
    Xc = np.asarray(X_cheap, dtype=float)
    Xe = np.asarray(X_exp, dtype=float)
    span = np.ptp(np.vstack([Xc, Xe]), axis=0)
    span = np.where(span > 0, span, 1.0)
    for a in range(0, Xe.shape[0], 256):
        gap = cdist(Xe[a : a + 256] / span, Xc / span, "chebyshev").min(axis=1)
        if np.any(gap > rtol):
            return False
    return True


def _check_joint_options(est, owner):
    for name in ("theta_cheap", "theta_diff", "noise", "std_calibration"):
        if getattr(est, name, None) is not None:
            raise ValueError(
                f"`{name}` of {owner} is not supported with rho='joint' (all correlation "
                "parameters are estimated jointly, without a noise model); use rho='mle'."
            )


def _squared_kernel(corr):
    return corr != "exp"


def _joint_from_recursive(est, Xs, ys, models, rhos, polys, bounds):
    """Joint fit of all levels started from the recursive fit (and from tied thetas)."""
    Xall = np.vstack(Xs)
    d = Xall.shape[1]
    _, x_std = _gp.mean_std(Xall, unit_if_zero=True)
    power = 2 if _squared_kernel(est.corr) else 1
    thetas = np.vstack([np.asarray(m.theta_) * (x_std / m._x_std) ** power for m in models])
    var = np.array([float(np.mean(np.atleast_1d(m.sigma2_))) for m in models])
    rho0 = np.array([float(np.mean(np.atleast_1d(r))) for r in rhos])
    lo, hi = _gp.check_theta_bounds(bounds, d, type(est).__name__)
    starts = [(thetas, rho0, var), (np.repeat(thetas[:1], len(models), axis=0), rho0, var)]
    for t in FLAT_STARTS:  # smooth discrepancies: small theta, variance scaled by 1/theta
        flat = thetas.copy()
        flat[1:] = np.clip(t, lo, hi)
        starts.append((flat, rho0, np.concatenate([var[:1], var[1:] / t])))
    Ys = [np.asarray(y, dtype=float).reshape(len(y), -1) for y in ys]
    est.selection_ = resolved_selection(est.selection, len(Xs[-1]), d, polys[-1])
    fit = _mf_joint.fit_joint(
        Xs,
        Ys,
        powers=[trend_powers(p, d) for p in polys],
        corr=est.corr,
        lo=lo,
        hi=hi,
        ladder=_gp.nugget_ladder(len(Xall), est.nugget),
        starts=starts,
        smoothness=est.discrepancy_prior,
        select=est.selection_,
    )
    if fit is None:
        raise ValueError(
            f"{type(est).__name__}(rho='joint'): the joint covariance of the levels is not "
            "positive definite at any start; check the designs for duplicated sites or use "
            "rho='mle'."
        )
    return fit


def resolved_selection(selection, n_top, d, poly_diff):
    """``selection="auto"``: ``"loo"`` when the top level's data cannot identify its model.

    The top level of the joint fit has ``p + 1 + d + 1`` parameters of its own: ``p``
    trend terms (``poly_diff``), ``rho``, ``d`` correlation parameters and the variance
    ratio of its discrepancy. With no more observations ``n_top`` than that, the
    likelihood has no residual degree of freedom left to estimate the discrepancy's
    correlation (5 points in 4 inputs: an affine discrepancy interpolates them), and the
    starts end in optima 0.1-3 log-likelihood units apart whose hold-out errors differ by
    up to 2x (Park 30/5 in ``benchmarks/bench_mf_suite.py``); the closed-form
    leave-one-out error of the top level decides there. With more observations the
    likelihood does (choosing by LOO on 10 points in 2 inputs raised Branin's error
    1.6x).

    Parameters
    ----------
    selection : {"auto", "likelihood", "loo"}
    n_top : int
        Observations of the highest level.
    d : int
        Inputs.
    poly_diff : int
        Trend order of the difference levels.

    Returns
    -------
    str
        ``"likelihood"`` or ``"loo"``.
    """
    if selection != "auto":
        return selection
    n_params = n_trend_terms(poly_diff, d) + d + 2
    return "loo" if n_top <= n_params else "likelihood"


def _joint_output(out, est):
    """Joint predictions (2-D) in the estimator's output shape."""
    if isinstance(out, tuple):
        return tuple(o[:, 0] if est._single else o for o in out)
    return out[:, 0] if est._single else out


def _fit_level(model, X, y, level, names):
    """Fit one level's Kriging; its ValueErrors name CoKriging's arguments, not Kriging's."""
    try:
        return model.fit(X, y)
    except ValueError as exc:
        msg = str(exc)
        for old, new in names.items():
            msg = msg.replace(old, new)
        raise ValueError(f"CoKriging {level} level: {msg}") from exc


def _ls_rho(Ye, Yc_hat, F):
    """Least-squares rho: regress ``y_e`` on ``[y_c_hat, F]`` column by column (closed form)."""
    Q, _ = linalg.qr(F, mode="economic")
    Yp = Ye - Q @ (Q.T @ Ye)
    Cp = Yc_hat - Q @ (Q.T @ Yc_hat)
    cc = np.einsum("ij,ij->j", Cp, Cp)
    bad = np.flatnonzero(cc <= 1e-14 * np.einsum("ij,ij->j", Yc_hat, Yc_hat))
    if bad.size:
        raise ValueError(
            f"rho is undefined for output(s) {bad.tolist()[:10]}: the cheap prediction at "
            "`X_exp` is (numerically) a polynomial of the difference trend order, so it cannot "
            "be separated from the trend. Lower `poly_diff`."
        )
    return np.einsum("ij,ij->j", Cp, Yp) / cc


class MultiLevelCoKriging(RegressorMixin, BaseEstimator):
    """Co-Kriging of more than two fidelity levels (recursive Eq. 2.31, or joint).

    ``Z_0 = D_0`` and ``Z_k = rho_k Z_(k-1) + D_k`` for the levels ``k = 1 .. L-1``,
    lowest fidelity first (Kennedy & O'Hagan 2000; Le Gratiet 2013). The recursive fit
    is a chain of two-level :class:`CoKriging` steps: a Kriging of level 0, then for
    each level ``k`` its ``rho_k`` and the Kriging of its differences on its own sites,
    the level below being the already fitted chain (non-nested designs are fine). With
    ``rho="joint"`` that fit starts a maximization of the likelihood of all levels'
    data at once (every level's theta, ``rho`` and variance ratio), and the predictor
    conditions on all observations.

    Parameters
    ----------
    rho : {"mle", "ls", "fast", "joint"}, default "joint"
        As :class:`CoKriging`'s, for every step (``"joint"``: the ``"mle"`` chain, then
        the joint likelihood).
    poly, poly_diff, corr, theta_bounds, nugget, n_starts, random_state
        As :class:`CoKriging`'s; ``poly`` is the trend of level 0, ``poly_diff`` that of
        every difference level.
    discrepancy_prior : float or None, default 1.0
        As :class:`CoKriging`'s (``rho="joint"``): each difference level's theta
        against the level below it.
    selection : {"auto", "likelihood", "loo"}, default "auto"
        As :class:`CoKriging`'s (``rho="joint"``), for the highest level: ``"auto"``
        chooses the optimum by its leave-one-out error when that level has no more
        sites than parameters of its own.

    Attributes
    ----------
    steps_ : list of CoKriging
        Step ``k - 1`` models level ``k``; its ``cheap_model_`` is the step below (the
        Kriging of level 0 for the first), its ``diff_model_`` the difference Kriging
        of level ``k``. With ``rho="joint"``: the recursive fit that started the joint one.
    rho_ : numpy.ndarray of shape (n_levels - 1,) or (n_levels - 1, n_outputs)
        Scale factors, in the units of the data (``"fast"``: the Eq. 2.35 cosines).
    joint_ : JointFit or None
        The joint fit (``rho="joint"``), else ``None``.
    selection_ : {"likelihood", "loo"} or None
        How the joint fit's optimum was chosen, ``None`` without a joint fit.
    n_levels_ : int
    n_features_in_ : int
    n_outputs_ : int

    Examples
    --------
    >>> import numpy as np
    >>> from romkit import MultiLevelCoKriging
    >>> f = lambda X: np.sin(6 * X[:, 0]) + X[:, 0]
    >>> X0, X1, X2 = (np.linspace(0, 1, n)[:, None] for n in (21, 9, 4))
    >>> levels = [(X0, 0.5 * f(X0) + X0[:, 0]), (X1, 0.8 * f(X1)), (X2, f(X2))]
    >>> m = MultiLevelCoKriging().fit(levels)
    >>> print(f"{m.predict([[0.3]])[0]:.3f} (exact {f(np.array([[0.3]]))[0]:.3f})")
    1.274 (exact 1.274)
    """

    def __init__(
        self,
        rho="joint",
        poly=None,
        poly_diff=None,
        corr="gauss",
        theta_bounds=None,
        nugget=None,
        n_starts=3,
        random_state=0,
        discrepancy_prior=1.0,
        selection="auto",
    ):
        self.rho = rho
        self.poly = poly
        self.poly_diff = poly_diff
        self.corr = corr
        self.theta_bounds = theta_bounds
        self.nugget = nugget
        self.n_starts = n_starts
        self.random_state = random_state
        self.discrepancy_prior = discrepancy_prior
        self.selection = selection

    def _step(self, rho):
        return CoKriging(
            rho=rho,
            poly=self.poly,
            poly_diff=self.poly_diff,
            corr=self.corr,
            theta_bounds=self.theta_bounds,
            nugget=self.nugget,
            n_starts=self.n_starts,
            random_state=self.random_state,
            discrepancy_prior=self.discrepancy_prior,
        )

    def fit(self, levels):
        """Fit all levels.

        Parameters
        ----------
        levels : sequence of (X, y) pairs
            At least two; lowest fidelity first, the last is the level predicted.
            ``X`` of shape (n_k, n_features), ``y`` of shape (n_k,) or (n_k, n_outputs),
            the same width on every level.

        Returns
        -------
        self
        """
        if isinstance(levels, (str, bytes)) or not hasattr(levels, "__len__"):
            raise ValueError(
                "`levels` of MultiLevelCoKriging.fit must be a list of (X, y) pairs, lowest "
                f"fidelity first; got {type(levels).__name__}."
            )
        levels = list(levels)
        if len(levels) < 2 or any(
            not isinstance(lv, (tuple, list)) or len(lv) != 2 for lv in levels
        ):
            raise ValueError(
                "`levels` of MultiLevelCoKriging.fit must hold at least two (X, y) pairs, "
                f"lowest fidelity first; got {len(levels)} item(s)."
            )
        step = self._step(self.rho)
        if self.rho not in _RHO_MODES:
            step._settings()  # names the argument and the options
        validate_params(
            {"selection": self.selection},
            {"selection": [Options(SELECTIONS)]},
            owner="MultiLevelCoKriging",
        )
        if self.selection == "loo" and self.rho != "joint":
            raise ValueError(
                "`selection='loo'` of MultiLevelCoKriging chooses among the optima of the "
                f"joint fit; it needs rho='joint', got rho={self.rho!r}."
            )
        recursive = "mle" if self.rho == "joint" else self.rho
        Xs, ys = [], []
        for k, (X, y) in enumerate(levels):
            Xs.append(check_array(X, f"levels[{k}] X", ndim=2, min_rows=2))
            ys.append(check_array(y, f"levels[{k}] y", ndim=(1, 2)))
        self.steps_ = []
        cheap = None
        for k in range(1, len(levels)):
            try:
                s = self._step(recursive)._fit(Xs[k - 1], ys[k - 1], Xs[k], ys[k], cheap=cheap)
            except ValueError as exc:
                raise ValueError(f"MultiLevelCoKriging level {k}: {exc}") from exc
            self.steps_.append(s)
            cheap = s
        top = self.steps_[-1]
        self._single = top._single
        self.n_levels_ = len(levels)
        self.n_features_in_ = top.n_features_in_
        self.n_outputs_ = top.n_outputs_
        self.joint_ = None
        self.selection_ = None
        if self.rho == "joint":
            poly, poly_diff, bounds = step._settings()
            models = [self.steps_[0].cheap_model_] + [s.diff_model_ for s in self.steps_]
            rhos = [s.rho_raw_ for s in self.steps_]
            polys = [poly] + [poly_diff] * (len(levels) - 1)
            self.joint_ = _joint_from_recursive(self, Xs, ys, models, rhos, polys, bounds)
            J = self.joint_
            rho = J.rho[:, None] * J.y_std[1:] / J.y_std[:-1]
        else:
            rho = np.array([np.atleast_1d(s.rho_raw_) for s in self.steps_])
        self.rho_ = rho[:, 0] if self._single else rho
        return self

    def predict(self, X, return_std=False):
        """Prediction of the highest level (recursive: ``rho_k * level below + d_k(x)``).

        Parameters
        ----------
        X : array_like of shape (n, n_features)
        return_std : bool, default False
            Also return the standard deviation (recursive: the levels as independent,
            ``rho`` and hyperparameters as known; joint: the universal Kriging one).

        Returns
        -------
        mean : ndarray of shape (n,) or (n, n_outputs)
        std : ndarray, same shape, only when ``return_std`` is True
        """
        check_is_fitted(self, "steps_")
        return_std = check_scalar(
            return_std, "return_std", "boolean", owner="MultiLevelCoKriging.predict"
        )
        X = check_array(X, "X", ndim=2, min_rows=1)
        if X.shape[1] != self.n_features_in_:
            raise ValueError(
                f"`X` must have {self.n_features_in_} columns (as in fit); got shape {X.shape}."
            )
        if self.joint_ is not None:
            return _joint_output(_mf_joint.predict(self.joint_, X, return_std=return_std), self)
        return self.steps_[-1].predict(X, return_std=return_std)

    def loo_predict(self, return_std=False):
        """Closed-form leave-one-out predictions at the sites of the highest level.

        Recursive: each site is left out of the top difference level only, the levels
        below (and ``rho``) held at their fit on all data (:meth:`CoKriging.loo_predict`).
        Joint: each top-level observation is left out of the joint data, all
        hyperparameters fixed (Dubrule's formula on the joint covariance).

        Parameters
        ----------
        return_std : bool, default False
            Also return the leave-one-out standard deviations.

        Returns
        -------
        ndarray of shape (n_top,) or (n_top, n_outputs)
        ndarray, same shape, only with ``return_std``
        """
        check_is_fitted(self, "steps_")
        if self.joint_ is not None:
            pred, std = _mf_joint.loo(self.joint_)
            return _joint_output((pred, std) if return_std else pred, self)
        return self.steps_[-1].loo_predict(return_std=return_std)

"""Kriging predictive averaged over the uncertainty of the correlation parameters.

The plug-in Kriging predictive treats the fitted ``theta`` as known. On small
designs ``theta`` is poorly determined by the data, and the plug-in variance
ignores that (Kackar and Harville 1984; Harville and Jeske 1992; Zimmerman
and Cressie 1992). This module implements the Bayesian remedy: the predictive
distribution of a new value is the posterior mixture over ``log(theta)``,

``p(y* | data) = integral p(y* | data, theta) p(theta | data) d log(theta)``,

approximated by self-normalized importance sampling from a Laplace (Gaussian)
approximation of the posterior of ``log(theta)``.

Model and prior. ``y = F beta + z``, ``z ~ N(0, sigma2 R(theta))``, with a flat
prior on ``beta``, the Jeffreys prior ``1 / sigma2`` on the process variance and a
uniform prior on ``log(theta)`` within ``theta_bounds`` (``PRIOR = "flat"``; the
jointly robust prior of :func:`log_prior` is a measured variant, whose log density
is then added to the restricted likelihood below). Integrating ``beta`` and
``sigma2`` out gives (Handcock and Stein 1993; Berger, De Oliveira and Sanso 2001)

* the marginal posterior of theta, ``p(theta | y) ~ |R|^-1/2 |F^T R^-1 F|^-1/2
  S^-(n - p)/2`` with ``S = (y - F beta)^T R^-1 (y - F beta)`` at the GLS
  ``beta``: up to a constant, the restricted likelihood of
  :func:`romkit._gp.fit_at` (``reml=True``), whatever likelihood fitted ``theta_``;
* given theta, the predictive of a new value: Student's t with ``n - p`` degrees
  of freedom, location the Kriging mean (BLUP) and squared scale
  ``S / (n - p) * mse(x)`` (``mse`` the DACE mean squared error of the
  predictor over ``sigma2``), whose variance is ``(n - p) / (n - p - 2)`` times
  that scale.

Algorithm (:func:`build_mixture`):

1. mode ``m`` of the log posterior in ``log(theta)``: the fitted optimum
   when it maximized the restricted likelihood (flat prior), else an L-BFGS-B run of it from the
   fitted ``theta_`` (analytic gradient);
2. precision ``P``: the negative Hessian of the restricted likelihood at ``m``,
   central differences of its analytic gradient (``2 d`` gradient calls,
   one-sided at a bound); its eigenvalues are raised to at least
   ``1 / PROPOSAL_MAX_STD**2`` so that flat directions (a theta the data do not
   determine, e.g. on its lower bound) get a proposal of finite width;
3. ``n_draws`` scrambled Sobol points mapped to a multivariate Student t with
   ``PROPOSAL_DOF`` degrees of freedom, centre ``m`` and scale matrix ``P^-1``
   (the heavier tails keep the weights bounded where the posterior decays slower
   than the Laplace normal); draws outside the bounds have prior density 0 and are
   dropped;
   if a draw's log posterior exceeds the mode's, the mode search restarts from the
   best draw and steps 2-3 are redone (at most ``MAX_RECENTER`` times), so that the
   proposal sits at the posterior mode;
4. weights ``w_j ~ exp(l_R(theta_j) + log pi(theta_j) - log q(theta_j))``, normalized to 1, and
   their effective sample size ``1 / sum w_j^2`` (Kong 1992);
5. the predictive mean ``mu = sum_j w_j mu_j`` and variance
   ``sum_j w_j v_j + sum_j w_j (mu_j - mu)^2`` (law of total variance), ``v_j`` the
   Student-t variance of draw ``j``.

When the likelihood is sharply peaked (many points, a well determined theta)
the draws agree, the weights are near uniform and the mixture reduces to the
plug-in predictive of the restricted-likelihood optimum times the t factor
``sqrt((n - p) / (n - p - 2))``.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg, stats
from scipy.optimize import minimize
from scipy.stats import qmc

from romkit import _gp

#: ``theta_uncertainty`` choices of :class:`romkit.Kriging`
THETA_UNCERTAINTIES = ("mixture",)
#: number of importance draws of ``log(theta)``, half from the Laplace proposal and half
#: from the proposal adapted to the first half's weighted draws (a power of 2, times 2)
THETA_DRAWS = 64
#: largest proposal standard deviation in ``log(theta)`` (a factor ``e**3 = 20`` in theta)
PROPOSAL_MAX_STD = 3.0
#: degrees of freedom of the multivariate-t proposal (heavier tails than the Laplace normal)
PROPOSAL_DOF = 4
#: step in ``log(theta)`` of the finite-difference Hessian
HESSIAN_STEP = 1e-2
#: effective sample size below which the mixture is reported as collapsed
ESS_WARN = 2.0
#: None, or a probability ``a``: restrict the posterior to the ellipsoid of ``log(theta)``
#: holding ``a`` of the Laplace normal's mass (``chi2_d`` quantile; a measured variant,
#: off by default)
TRUNCATION = None
#: relative weight below which a draw is dropped (it cannot change a digit of the result)
WEIGHT_FLOOR = 1e-12
#: prior of ``log(theta)``: "flat" (uniform within the bounds) or "jointly_robust" (Gu
#: 2019, :func:`log_prior`; a measured variant, off by default)
PRIOR = "flat"
#: exponent ``a`` of the jointly robust prior (RobustGaSP's default)
JR_A = 0.2
#: re-centrings allowed when a draw beats the mode (the mode search is restarted from it)
MAX_RECENTER = 2
#: a draw beats the mode when its log posterior exceeds the mode's by more than this
RECENTER_TOL = 1e-6


def _beta_power(corr):
    """``k`` in ``beta = theta**k``, beta the inverse range of the kernel (1/2: gauss, matern52)."""
    return 1.0 if corr == "exp" else 0.5


def log_prior(logt, Xn, corr, kind=None):
    """Log density of the prior of ``log(theta)`` and its gradient.

    ``kind="jointly_robust"``: the jointly robust prior of Gu (2019, "Jointly robust
    prior for Gaussian stochastic process in emulation, calibration and variable
    selection", Bayesian Analysis 14; the default of the R package RobustGaSP, Gu,
    Palomo and Berger 2019) on the inverse range parameters ``beta_l``,

    ``pi(beta) ~ (sum_l C_l beta_l)^a exp(-b sum_l C_l beta_l)``,

    ``C_l = n^(-1/d) (max_i x_il - min_i x_il)`` (the design's spacing along input
    ``l``), ``a = JR_A = 0.2``, ``b = n^(-1/d) (a + d)``. Here ``beta_l = theta_l^k``
    (``k = 1/2`` for "gauss" and "matern52", whose correlation depends on
    ``theta_l (x_l - x'_l)^2``; ``k = 1`` for "exp"), so that in ``u = log(theta)``

    ``log pi(u) = a log(sum_l C_l beta_l) - b sum_l C_l beta_l + sum_l log(k beta_l)``

    (the last term the Jacobian ``d beta / d u``). It decays exponentially for
    short ranges (large theta) and as ``beta^(a + 1)`` for long ones, so that the
    posterior of ``log(theta)`` is proper without the bounds and has light tails
    where the restricted likelihood is flat (Berger, De Oliveira and Sanso 2001
    show that flat priors on the range can give improper posteriors). In one
    dimension it is the Gamma density of shape ``a + 1`` and rate ``b C`` in beta.
    ``kind="flat"``: zero (uniform ``log(theta)`` within the bounds).

    Returns
    -------
    value : float
    gradient : numpy.ndarray of shape (d,)
        With respect to ``log(theta)``.
    """
    kind = PRIOR if kind is None else kind
    logt = np.asarray(logt, dtype=float)
    if kind == "flat":
        return 0.0, np.zeros_like(logt)
    n, d = Xn.shape
    k = _beta_power(corr)
    C = (Xn.max(axis=0) - Xn.min(axis=0)) * n ** (-1.0 / d)
    b = n ** (-1.0 / d) * (JR_A + d)
    beta = np.exp(k * logt)
    S = float(C @ beta)
    value = JR_A * np.log(S) - b * S + float(np.sum(np.log(k) + k * logt))
    grad = k * beta * C * (JR_A / S - b) + k
    return value, grad


def _restricted_fit(logt, Xn, F, Y, corr, ladder, pooled):
    return _gp.fit_at(np.exp(logt), Xn, F, Y, corr, ladder, pooled, reml=True)


def log_posterior(logt, Xn, F, Y, corr, ladder, pooled):
    """Restricted log-likelihood plus :func:`log_prior` at ``log(theta)`` (None if singular)."""
    fit = _restricted_fit(logt, Xn, F, Y, corr, ladder, pooled)
    if fit is None:
        return None, None
    return fit.loglik + log_prior(logt, Xn, corr)[0], fit


def _mode(logt0, Xn, F, Y, corr, ladder, pooled, lo, hi):
    """Maximize the log posterior (:func:`log_posterior`) over ``log(theta)`` from ``logt0``.

    L-BFGS-B with the analytic gradient; returns ``logt0`` when the run found no
    higher value.
    """
    d = logt0.size
    scale = 1.0 / (Xn.shape[0] * Y.shape[1])

    def objective(lt):
        fit = _restricted_fit(lt, Xn, F, Y, corr, ladder, pooled)
        if fit is None:
            return 1e30, np.zeros(d)
        pv, pg = log_prior(lt, Xn, corr)
        grad = _gp.gradient(fit, np.exp(lt), Xn, corr) + pg
        return -(fit.loglik + pv) * scale, -grad * scale

    start, _ = log_posterior(logt0, Xn, F, Y, corr, ladder, pooled)
    res = minimize(
        objective,
        logt0,
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(lo, hi)),
        options={"maxiter": 100},
    )
    if start is not None and -res.fun / scale <= start:
        return logt0
    return np.asarray(res.x, dtype=float)


def laplace_precision(
    logt, Xn, F, Y, corr, ladder, pooled, lo, hi, step=HESSIAN_STEP, prior="flat"
):
    """Negative Hessian of the log posterior in ``log(theta)`` at ``logt``.

    Central differences of the analytic gradient (:func:`romkit._gp.gradient`
    plus that of :func:`log_prior` of kind ``prior``; ``"flat"``: the restricted
    log-likelihood alone), one-sided where a step would leave ``[lo, hi]``;
    symmetrized.

    Returns
    -------
    numpy.ndarray of shape (d, d)
    """
    d = logt.size
    P = np.zeros((d, d))
    for j in range(d):
        up = min(logt[j] + step, hi[j]) - logt[j]
        dn = logt[j] - max(logt[j] - step, lo[j])
        grads = []
        for delta in (up, -dn):
            lt = logt.copy()
            lt[j] += delta
            fit = _restricted_fit(lt, Xn, F, Y, corr, ladder, pooled)
            if fit is None:
                raise ValueError(
                    "Kriging(theta_uncertainty='mixture'): the correlation matrix is not "
                    f"positive definite next to theta={np.exp(logt)}; the Laplace "
                    "approximation needs the likelihood around the optimum."
                )
            prior_grad = log_prior(lt, Xn, corr, prior)[1]
            grads.append(_gp.gradient(fit, np.exp(lt), Xn, corr) + prior_grad)
        P[j] = -(grads[0] - grads[1]) / (up + dn)
    return 0.5 * (P + P.T)


def proposal_covariance(P, max_std=PROPOSAL_MAX_STD):
    """Covariance ``P^-1`` with the eigenvalues of ``P`` raised to at least ``1 / max_std**2``."""
    w, V = np.linalg.eigh(P)
    w = np.maximum(w, 1.0 / max_std**2)
    return (V / w) @ V.T


def build_mixture(
    Xn, F, Y, corr, ladder, pooled, theta, lo, hi, *, fitted_reml, n_draws, seed, varying
):
    """Draws of ``log(theta)``, their weights and the GLS factors of each draw.

    Parameters
    ----------
    Xn, F, Y : numpy.ndarray
        Normalized inputs, trend matrix and normalized varying outputs.
    corr : str
    ladder : list of float
    pooled : bool
    theta : numpy.ndarray of shape (d,)
        The fitted theta.
    lo, hi : numpy.ndarray of shape (d,)
        Bounds of theta.
    fitted_reml : bool
        Whether ``theta`` maximizes the restricted likelihood already.
    n_draws : int
    seed : int
        Seed of the scrambled Sobol sequence.
    varying : numpy.ndarray of bool, shape (m,)
        Output columns that vary (the others are constant: zero variance).

    Returns
    -------
    dict
        Stacked arrays: ``theta`` (k, d), ``weight`` (k,), ``L`` (k, n, n),
        ``Q`` (k, n, p), ``G`` (k, p, p), ``beta`` (k, p, m), ``gamma`` (k, n, m),
        ``sigma2`` (k, m) (restricted, ``S / (n - p)``), ``log_likelihood`` (k,),
        plus ``ess``, ``n_draws``, ``mode`` (d,), ``covariance`` (d, d), ``varying``
        and ``t_factor``.
    """
    n, p = F.shape
    llo, lhi = np.log(lo), np.log(hi)
    logt0 = np.log(theta)
    if fitted_reml and PRIOR == "flat":
        mode = logt0
    else:
        mode = _mode(logt0, Xn, F, Y, corr, ladder, pooled, llo, lhi)
    recentred = 0
    for attempt in range(MAX_RECENTER + 1):
        mode_lp, _ = log_posterior(mode, Xn, F, Y, corr, ladder, pooled)
        mode_lp = np.inf if mode_lp is None else mode_lp
        P = laplace_precision(mode, Xn, F, Y, corr, ladder, pooled, llo, lhi, prior=PRIOR)
        C = proposal_covariance(P)
        draws, logpost, proposals, keep = _sample(
            mode, C, Xn, F, Y, corr, ladder, pooled, llo, lhi, n_draws, seed
        )
        if not logpost or max(logpost) <= mode_lp + RECENTER_TOL or attempt == MAX_RECENTER:
            break
        # a draw beats the mode: the Laplace proposal is not centred on the posterior mode
        best = draws[int(np.argmax(logpost))]
        mode = _mode(best, Xn, F, Y, corr, ladder, pooled, llo, lhi)
        recentred += 1
    if not logpost:
        raise ValueError(
            "Kriging(theta_uncertainty='mixture'): none of the "
            f"{n_draws} draws of theta around {np.exp(mode)} is inside `theta_bounds` with a "
            "positive definite correlation matrix; widen the bounds or use "
            "theta_uncertainty=None."
        )
    w, ess = _weights(np.array(draws), np.array(logpost), proposals)
    sel = np.flatnonzero(w > WEIGHT_FLOOR)
    w = w[sel] / w[sel].sum()
    out = {k: np.stack([v[i] for i in sel]) for k, v in keep.items()}
    out.update(
        weight=w,
        ess=ess,
        n_draws=int(n_draws),
        mode=np.exp(mode),
        mode_log_posterior=float(mode_lp),
        recentred=recentred,
        covariance=C,
        varying=np.asarray(varying, dtype=bool),
        t_factor=(n - p) / (n - p - 2.0),
    )
    return out


def _sample(mode, C, Xn, F, Y, corr, ladder, pooled, llo, lhi, n_draws, seed):
    """Two rounds of importance draws around ``mode`` (the second adapted to the first)."""
    d = mode.size
    keep = {k: [] for k in ("theta", "L", "Q", "G", "beta", "gamma", "sigma2", "log_likelihood")}
    draws, logpost, proposals = [], [], []
    sizes = (n_draws // 2, n_draws - n_draws // 2)  # powers of 2 for Sobol's balance
    center, cov = mode, C
    Cinv = np.linalg.inv(C)
    radius2 = np.inf if TRUNCATION is None else float(stats.chi2.ppf(TRUNCATION, d))
    for r, size in enumerate(sizes):
        dist = stats.multivariate_t(center, cov, df=PROPOSAL_DOF)
        proposals.append((size, dist))
        for lt in _t_draws(center, cov, size, seed + r):
            if np.any(lt < llo) or np.any(lt > lhi):
                continue  # outside the prior's support
            if (lt - mode) @ Cinv @ (lt - mode) > radius2:
                continue  # outside the truncation ellipsoid
            lp, fit = log_posterior(lt, Xn, F, Y, corr, ladder, pooled)
            if fit is None:
                continue
            draws.append(lt)
            logpost.append(lp)
            keep["theta"].append(np.exp(lt))
            keep["L"].append(fit.L)
            keep["Q"].append(fit.Q)
            keep["G"].append(fit.G)
            keep["beta"].append(fit.beta)
            keep["gamma"].append(
                linalg.solve_triangular(fit.L, fit.resid, lower=True, trans="T", check_finite=False)
            )
            keep["sigma2"].append(fit.sigma2)
            keep["log_likelihood"].append(fit.loglik)
        if r == 0 and draws:  # adapt: the weighted moments of the first round
            w, ess1 = _weights(np.array(draws), np.array(logpost), proposals)
            X = np.array(draws)
            center = w @ X
            emp = (X - center).T @ ((X - center) * w[:, None])
            # shrink towards the Laplace covariance when few draws carry the weight
            cov = (ess1 * emp + (d + 2.0) * C) / (ess1 + d + 2.0)
    return draws, logpost, proposals, keep


def _t_draws(center, cov, size, seed):
    """``size`` scrambled-Sobol draws of the multivariate t (``PROPOSAL_DOF``) in ``log(theta)``."""
    d = center.size
    nu = PROPOSAL_DOF
    u = np.clip(qmc.Sobol(d + 1, scramble=True, seed=seed).random(size), 1e-12, 1.0 - 1e-12)
    z = stats.norm.ppf(u[:, :d]) / np.sqrt(stats.chi2.ppf(u[:, d], nu) / nu)[:, None]
    return center + z @ np.linalg.cholesky(cov).T


def _weights(draws, loglik, proposals):
    """Self-normalized importance weights and their effective sample size.

    ``w_j ~ exp(l_R(theta_j)) / q(theta_j)`` with ``q`` the size-weighted mixture of the
    proposals of all rounds (the balance heuristic, Veach and Guibas 1995; Owen and Zhou
    2000): the weight of a draw does not depend on which round drew it.
    """
    total = sum(size for size, _ in proposals)
    logq = np.logaddexp.reduce(
        [np.log(size / total) + np.atleast_1d(dist.logpdf(draws)) for size, dist in proposals],
        axis=0,
    )
    logw = loglik - logq
    w = np.exp(logw - logw.max())
    w /= w.sum()
    return w, float(1.0 / np.sum(w**2))


def _widen(A, varying):
    if varying.all():
        return A
    out = np.zeros((*A.shape[:-1], varying.size))
    out[..., varying] = A
    return out


def mixture_predict(mix, Xtn, Xn, powers, corr, return_var=True, chunk_rows=2**21):
    """Mixture mean, variance and weighted ``mse`` at normalized sites ``Xtn``.

    Returns
    -------
    mean : numpy.ndarray of shape (n_points, m)
        Normalized outputs.
    var : numpy.ndarray of shape (n_points, m) or None
        Predictive variance (normalized units): Student-t variance of each draw,
        plus the spread of the draws' means.
    mse : numpy.ndarray of shape (n_points,) or None
        Weighted mean of the draws' ``mse / sigma2`` (for the rounding check).
    """
    w = mix["weight"]
    varying = mix["varying"]
    n = Xn.shape[0]
    mv = int(varying.sum())
    npt = Xtn.shape[0]
    mean = np.zeros((npt, mv))
    second = np.zeros((npt, mv)) if return_var else None
    mse_w = np.zeros(npt) if return_var else None
    chunk = max(1, chunk_rows // max(n, 1))
    for j in range(w.size):
        theta, L, Q, G = mix["theta"][j], mix["L"][j], mix["Q"][j], mix["G"][j]
        beta, gamma, s2 = mix["beta"][j], mix["gamma"][j], mix["sigma2"][j]
        for a in range(0, npt, chunk):
            xb = Xtn[a : a + chunk]
            r, _ = _gp.correlation(xb, Xn, theta, corr, derivative=False)
            f = _gp.trend_matrix(xb, powers)
            mu = f @ beta + r @ gamma
            mean[a : a + chunk] += w[j] * mu
            if return_var:
                rt = linalg.solve_triangular(L, r.T, lower=True, check_finite=False)
                u = Q.T @ rt - linalg.solve_triangular(
                    G, f.T, lower=False, trans="T", check_finite=False
                )
                mse = np.maximum(1.0 + np.sum(u**2, axis=0) - np.sum(rt**2, axis=0), 0.0)
                mse_w[a : a + chunk] += w[j] * mse
                v = mse[:, None] * s2[None, :] * mix["t_factor"]
                second[a : a + chunk] += w[j] * (v + mu**2)
    if not return_var:
        return _widen(mean, varying), None, None
    var = np.maximum(second - mean**2, 0.0)
    return _widen(mean, varying), _widen(var, varying), mse_w


def mixture_loo(mix):
    """Closed-form leave-one-out errors and variances of the mixture (normalized units).

    Per draw, Dubrule's LOO error ``e_ij`` and variance ``t sigma2_j / Q_ii``
    (:func:`romkit._gp.loo_residuals`, theta of the draw held fixed); mixed with
    the draws' weights (computed from all ``n`` points) as in
    :func:`mixture_predict`.

    Returns
    -------
    e, var : numpy.ndarray of shape (n, m)
    """
    w = mix["weight"]
    e_mix = 0.0
    second = 0.0
    for j in range(w.size):
        e, qii = _gp.loo_residuals(mix["L"][j], mix["Q"][j], mix["gamma"][j], return_q=True)
        v = mix["sigma2"][j][None, :] / qii[:, None] * mix["t_factor"]
        e_mix = e_mix + w[j] * e
        second = second + w[j] * (v + e**2)
    var = np.maximum(second - e_mix**2, 0.0)
    return _widen(e_mix, mix["varying"]), _widen(var, mix["varying"])


def delta_method_variance(Xn, F, Y, corr, ladder, pooled, theta, lo, hi, Xtn, powers):
    """First-order (Kackar-Harville style) extra variance ``g^T C g`` of the plug-in mean.

    ``g = d mean / d log(theta)`` at ``Xtn`` (central differences, step 1e-3) and ``C``
    the Laplace covariance of :func:`proposal_covariance` at ``theta``. Normalized
    units, shape (n_points, m). Used by the calibration benchmark for comparison.
    """
    llo, lhi = np.log(lo), np.log(hi)
    logt = np.log(theta)
    C = proposal_covariance(laplace_precision(logt, Xn, F, Y, corr, ladder, pooled, llo, lhi))
    h = 1e-3
    grads = []
    for j in range(logt.size):
        mus = []
        for s in (h, -h):
            lt = logt.copy()
            lt[j] += s
            fit = _restricted_fit(lt, Xn, F, Y, corr, ladder, pooled)
            gamma = linalg.solve_triangular(fit.L, fit.resid, lower=True, trans="T")
            r, _ = _gp.correlation(Xtn, Xn, np.exp(lt), corr, derivative=False)
            mus.append(_gp.trend_matrix(Xtn, powers) @ fit.beta + r @ gamma)
        grads.append((mus[0] - mus[1]) / (2 * h))
    G = np.stack(grads)  # (d, n_points, m)
    return np.einsum("inm,ij,jnm->nm", G, C, G)


def check_size(n: int, p: int) -> None:
    """Clear error when the Student-t predictive of ``n - p`` dof has no variance."""
    if n - p < 3:
        raise ValueError(
            f"`theta_uncertainty`='mixture' needs at least p + 3 = {p + 3} samples (its "
            f"Student-t predictive has n - p degrees of freedom and a variance only above "
            f"2); got {n}. Use theta_uncertainty=None or a lower `poly`."
        )

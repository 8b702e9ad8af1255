"""Joint likelihood of all fidelity levels of the autoregressive co-Kriging model.

The model of Eq. 2.31 (Kennedy & O'Hagan 2000), for ``L`` levels lowest first:
``Z_0 = D_0``, ``Z_k = rho_k Z_(k-1) + D_k`` with independent Gaussian processes
``D_l`` of variance ``s lam_l`` (``lam_0 = 1``) and correlation ``R_l`` (own theta).
Written as ``Z_k = sum_l A_kl D_l`` with ``A_kl = rho_(l+1) ... rho_k`` (``A_kk = 1``,
``A_kl = 0`` for ``l > k``), the covariance of two observations of levels ``i`` and ``j``
is ``s sum_l A_il A_jl lam_l R_l(x, x')``. The recursive fit of :class:`romkit.CoKriging`
estimates each level from its own data; here theta of every level, ``rho`` and ``lam``
maximize the likelihood of **all** data at once (the common variance ``s`` and the trend
coefficients, one block per level, are concentrated out in closed form), so the
correlation of the expensive level is informed by the cheap data as well, and the
predictor conditions on all observations (non-nested designs need no cheap prediction
at the expensive sites). Analytic gradients; the design holds one ``N x N`` covariance
per likelihood evaluation, ``N`` the total number of samples of all levels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg
from scipy.linalg import lapack
from scipy.optimize import minimize

from romkit import _gp

#: bounds of ``lam`` and of the normalized ``rho``. A smooth discrepancy is the flat limit
#: of its kernel (small theta), whose amplitude is ``lam * theta``: the upper bound of
#: ``lam`` must leave that reachable at the smallest theta (it was 1e3, which capped a
#: discrepancy at theta 1e-6 to a constant).
LAM_BOUNDS = (1e-8, 1e8)
RHO_BOUND = 20.0
#: L-BFGS-B settings of each start. Past 100 iterations the runs crawl along flat ridges of
#: the likelihood (under 0.5 log-units gained); on the twelve benchmark designs of
#: ``benchmarks/bench_mf_suite.py`` the cap at 100 (formerly 300) changed no median error by
#: more than 4 % and cut the fit's CPU time by up to 2.6x.
OPTIONS = {"maxiter": 100}


@dataclass
class JointFit:
    """A fitted joint co-Kriging of ``L`` levels (normalized data; see the module notes).

    Attributes
    ----------
    Xn : numpy.ndarray of shape (N, d)
        All sites, normalized by ``x_mean`` and ``x_std``.
    level : numpy.ndarray of int, shape (N,)
        Level of each row.
    theta : numpy.ndarray of shape (L, d)
        Correlation parameters of each level's process ``D_l``.
    rho : numpy.ndarray of shape (L - 1,)
        Scale factors between normalized levels.
    lam : numpy.ndarray of shape (L,)
        Variance ratios ``var(D_l) / var(D_0)``.
    sigma2 : numpy.ndarray of shape (m,)
        Common variance ``s`` per output.
    """

    Xn: np.ndarray
    level: np.ndarray
    theta: np.ndarray
    rho: np.ndarray
    lam: np.ndarray
    sigma2: np.ndarray
    powers: list
    chol: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    nugget: float
    loglik: float
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray
    corr: str


def weights(rho):
    """``A_kl = rho_(l+1) ... rho_k`` (lower triangular, ones on the diagonal)."""
    L = len(rho) + 1
    A = np.zeros((L, L))
    for k in range(L):
        A[k, k] = 1.0
        for m in range(k - 1, -1, -1):
            A[k, m] = A[k, m + 1] * rho[m]
    return A


def _weight_derivatives(rho):
    """``dA/drho_j`` for each j, a list of ``L x L`` arrays."""
    L = len(rho) + 1
    out = []
    for j in range(L - 1):
        D = np.zeros((L, L))
        for k in range(L):
            for m in range(k):
                if m <= j < k:  # rho_j (factor of level j + 1) is in the product
                    D[k, m] = np.prod([rho[i] for i in range(m, k) if i != j])
        out.append(D)
    return out


def trend(Xn, level, powers):
    """Block trend: level ``l``'s rows get its own columns ``f_l(x)``."""
    blocks = [_gp.trend_matrix(Xn, p) for p in powers]
    F = np.zeros((Xn.shape[0], sum(b.shape[1] for b in blocks)))
    c = 0
    for lv, b in enumerate(blocks):
        rows = level == lv
        F[rows, c : c + b.shape[1]] = b[rows]
        c += b.shape[1]
    return F


class _Problem:
    """Likelihood and gradient of a joint fit over ``p = [log theta (L d), rho, log lam]``."""

    def __init__(self, Xn, level, Y, F, corr, ladder, n_levels):
        self.Xn, self.level, self.Y, self.F = Xn, level, Y, F
        self.corr, self.ladder, self.L = corr, ladder, n_levels
        self.d = Xn.shape[1]
        # D_l enters only the rows of levels >= l: its blocks are computed on those rows
        self.rows = [np.flatnonzero(level >= lv) for lv in range(n_levels)]
        # per-input squared (or absolute, "exp") differences of those rows, for the gradient
        power = 1 if corr == "exp" else 2
        self.diffs = [
            (np.abs(Xn[r][:, None, :] - Xn[r][None, :, :]) ** power).reshape(-1, self.d)
            for r in self.rows
        ]

    def unpack(self, p):
        L, d = self.L, self.d
        theta = np.exp(p[: L * d]).reshape(L, d)
        rho = np.asarray(p[L * d : L * d + L - 1], dtype=float)
        lam = np.concatenate([[1.0], np.exp(p[L * d + L - 1 :])])
        return theta, rho, lam

    def covariance(self, theta, rho, lam, derivative=False):
        A = weights(rho)
        W = A[self.level]  # (N, L)
        N = len(self.level)
        K = np.zeros((N, N))
        Rs, Gs = [], []
        # only matern52 needs its own derivative array: gauss's is -R, exp's is -R too
        deriv = derivative and self.corr == "matern52"
        for lv, r in enumerate(self.rows):
            full = len(r) == N
            R, G = _gp.correlation(
                self.Xn if full else self.Xn[r], None, theta[lv], self.corr, derivative=deriv
            )
            Rs.append(R)
            Gs.append(G)
            w = W[r, lv]
            block = (lam[lv] * w)[:, None] * R * w[None, :]
            if full:
                K += block
            else:
                K[np.ix_(r, r)] += block
        return K, A, W, Rs, Gs

    def fit(self, p, derivative=False):
        theta, rho, lam = self.unpack(p)
        K, A, W, Rs, Gs = self.covariance(theta, rho, lam, derivative)
        scale = np.sqrt(np.diag(K))
        N, m = self.Y.shape
        for nug in self.ladder:
            chol = _gp.cholesky(K, nug * scale**2)
            if chol is None:
                continue
            B = linalg.solve_triangular(chol, np.hstack([self.F, self.Y]), lower=True)
            Ft, Yt = B[:, : self.F.shape[1]], B[:, self.F.shape[1] :]
            Q, G = linalg.qr(Ft, mode="economic")
            dG = np.abs(np.diag(G))
            if dG.min() <= 1e-12 * max(dG.max(), 1e-300):
                return None
            beta = linalg.solve_triangular(G, Q.T @ Yt)
            r = Yt - Ft @ beta
            sigma2 = np.einsum("ij,ij->j", r, r) / N
            if np.any(sigma2 <= 0):
                return None
            logdet = 2.0 * np.sum(np.log(np.diag(chol)))
            loglik = float(-0.5 * N * np.sum(np.log(sigma2)) - 0.5 * m * logdet)
            gamma = linalg.solve_triangular(chol, r, lower=True, trans="T")
            return dict(
                theta=theta, rho=rho, lam=lam, K=K, A=A, W=W, Rs=Rs, Gs=Gs, chol=chol,
                Q=Q, G=G, beta=beta, gamma=gamma, sigma2=sigma2, loglik=loglik, nugget=nug,
            )  # fmt: skip
        return None

    def gradient(self, f):
        """``dl/dp = 1/2 sum(M * dK/dp)``, ``M = sum_j g_j g_j^T / s_j - m K^-1``."""
        N, m = self.Y.shape
        Kinv, info = lapack.dpotri(f["chol"], lower=1)
        Kinv = np.tril(Kinv) + np.tril(Kinv, -1).T
        M = (f["gamma"] / f["sigma2"]) @ f["gamma"].T - m * Kinv
        L, d = self.L, self.d
        g = np.zeros(L * d + 2 * (L - 1))
        W, lam = f["W"], f["lam"]
        dA = _weight_derivatives(f["rho"])
        for lv, r in enumerate(self.rows):
            w = W[r, lv]
            R = f["Rs"][lv]
            Mr = M if len(r) == N else M[np.ix_(r, r)]
            MR = Mr * R
            # lam (w w^T) * M * R: M times the derivative of K's block over log lam_l
            MWR = (lam[lv] * w)[:, None] * MR * w[None, :]
            # dR/dlog theta_k: -theta_k |dx_k| R ("exp", "gauss"), theta_k dx_k^2 G (matern52)
            if self.corr == "matern52":
                H = (lam[lv] * w)[:, None] * Mr * w[None, :] * f["Gs"][lv]
            else:
                H = -MWR
            g[lv * d : (lv + 1) * d] = 0.5 * f["theta"][lv] * (H.ravel() @ self.diffs[lv])
            if lv > 0:  # d/dlog lam_l
                g[L * d + L - 1 + lv - 1] = 0.5 * float(np.sum(MWR))
            for j, D in enumerate(dA):  # d/drho_j: lam (dw w^T + w dw^T) R
                dw = D[self.level[r], lv]
                if np.any(dw):
                    g[L * d + j] += lam[lv] * float(dw @ MR @ w)
        return g


def smoothness_penalty(p, n_levels, d, scale):
    """One-sided prior on each difference level's theta against the level below.

    ``sum_(l >= 1, k) max(0, log theta_lk - log theta_(l-1)k)^2 / (2 scale^2)``: a
    difference process no rougher than the response below it costs nothing, one that is
    ``e`` times rougher along an input costs ``1 / (2 scale^2)`` log-likelihood units
    (a half-Gaussian prior on the log ratio, as Kennedy & O'Hagan's smooth discrepancy).

    Returns
    -------
    value : float
    gradient : numpy.ndarray, same shape as ``p``
    """
    lt = p[: n_levels * d].reshape(n_levels, d)
    u = np.maximum(lt[1:] - lt[:-1], 0.0)
    G = np.zeros((n_levels, d))
    G[1:] += u / scale**2
    G[:-1] -= u / scale**2
    grad = np.zeros_like(p)
    grad[: n_levels * d] = G.ravel()
    return float(np.sum(u**2)) / (2.0 * scale**2), grad


#: how :func:`fit_joint` chooses among the optima of its starts
SELECTIONS = ("likelihood", "loo")


def loo_score(prob, f, top):
    """Mean squared closed-form leave-one-out residual of the rows of level ``top``.

    Dubrule's formula on the joint covariance at the fit's hyperparameters (each top-level
    observation predicted from all the other observations of every level), on the
    normalized outputs, averaged over the rows and outputs.
    """
    e = _gp.loo_residuals(f["chol"], f["Q"], f["gamma"])
    return float(np.mean(e[prob.level == top] ** 2))


def fit_joint(
    levels_X,
    levels_Y,
    *,
    powers,
    corr,
    lo,
    hi,
    ladder,
    starts,
    optimize=True,
    smoothness=None,
    select="likelihood",
):
    """Maximize the joint likelihood from each start; return the selected :class:`JointFit`.

    Parameters
    ----------
    levels_X, levels_Y : list of arrays
        Sites and outputs (2-D) of each level, lowest fidelity first, in the units of the
        data (normalized here).
    powers : list of numpy.ndarray
        Trend powers of each level.
    lo, hi : numpy.ndarray of shape (d,)
        Theta bounds on the normalized inputs.
    ladder : list of float
        Nuggets to try (relative to each row's variance).
    starts : list of tuple (theta (L, d), rho_raw (L - 1,), var_raw (L,))
        Starting points: theta on the normalized inputs of this fit, ``rho`` and the
        process variance of each level's ``D_l`` in the units of the data.
    optimize : bool, default True
        ``False``: the first start is used as given (no likelihood maximization).
    smoothness : float or None, default None
        Scale of :func:`smoothness_penalty` (maximum a posteriori instead of maximum
        likelihood); ``None``: none.
    select : {"likelihood", "loo"}, default "likelihood"
        Which of the starts' optima is returned: the one of highest likelihood (or
        posterior, with ``smoothness``), or the one of smallest closed-form leave-one-out
        error of the highest level (:func:`loo_score`; ties to within 1e-9 relative go to
        the higher posterior).

    Returns
    -------
    JointFit or None
        ``None`` when no start gave a positive definite covariance.
    """
    if select not in SELECTIONS:
        raise ValueError(f"`select` must be one of {SELECTIONS}; got {select!r}.")
    L = len(levels_X)
    Xall = np.vstack(levels_X)
    level = np.concatenate([np.full(len(X), k) for k, X in enumerate(levels_X)])
    x_mean, x_std = _gp.mean_std(Xall, unit_if_zero=True)
    Xn = (Xall - x_mean) / x_std
    stats = [_gp.mean_std(Y) for Y in levels_Y]
    y_mean = np.array([s[0] for s in stats])
    y_std = np.array([s[1] for s in stats])
    Yn = np.vstack([(Y - y_mean[k]) / y_std[k] for k, Y in enumerate(levels_Y)])
    F = trend(Xn, level, powers)
    prob = _Problem(Xn, level, Yn, F, corr, ladder, L)
    bounds = (
        list(zip(np.tile(np.log(lo), L), np.tile(np.log(hi), L)))
        + [(-RHO_BOUND, RHO_BOUND)] * (L - 1)
        + [tuple(np.log(LAM_BOUNDS))] * (L - 1)
    )
    # one rho per level for all outputs: the normalized rho of the first output
    worst = [0.0]
    scale = 1.0 / Yn.size

    def objective(p):
        f = prob.fit(p, derivative=True)
        if f is None:
            return worst[0] + 10.0, np.zeros_like(p)
        val = -f["loglik"] * scale
        grad = -prob.gradient(f) * scale
        if smoothness is not None:
            pv, pg = smoothness_penalty(p, L, Xn.shape[1], smoothness)
            val, grad = val + pv * scale, grad + pg * scale
        worst[0] = max(worst[0], val)
        return val, grad

    best, best_key = None, None
    for theta0, rho_raw0, lam0 in starts:
        rho_n = np.asarray(rho_raw0, dtype=float) * y_std[:-1, 0] / y_std[1:, 0]
        var_n = np.asarray(lam0, dtype=float) / y_std[:, 0] ** 2
        p0 = np.concatenate(
            [
                np.log(np.clip(np.asarray(theta0, dtype=float), lo, hi)).ravel(),
                np.clip(rho_n, -RHO_BOUND, RHO_BOUND),
                np.log(np.clip(var_n[1:] / var_n[0], *LAM_BOUNDS)),
            ]
        )
        if not optimize:
            best = p0 if prob.fit(p0) is not None else None
            break
        res = minimize(objective, p0, jac=True, method="L-BFGS-B", bounds=bounds, options=OPTIONS)
        f = prob.fit(res.x)
        if f is None or not np.isfinite(res.fun):
            continue
        key = (loo_score(prob, f, L - 1), res.fun) if select == "loo" else (res.fun,)
        if best is None or _better(key, best_key):
            best, best_key = res.x, key
    if best is None:
        return None
    f = prob.fit(best)
    return JointFit(
        Xn=Xn, level=level, theta=f["theta"], rho=f["rho"], lam=f["lam"], sigma2=f["sigma2"],
        powers=list(powers), chol=f["chol"], Q=f["Q"], G=f["G"], beta=f["beta"],
        gamma=f["gamma"], nugget=float(f["nugget"]), loglik=f["loglik"], x_mean=x_mean,
        x_std=x_std, y_mean=y_mean, y_std=y_std, corr=corr,
    )  # fmt: skip


def _better(key, ref):
    """``key`` before ``ref``: smaller first entry (to 1e-9 relative), then smaller second."""
    if len(key) == 1:
        return key[0] < ref[0]
    if abs(key[0] - ref[0]) <= 1e-9 * max(abs(key[0]), abs(ref[0])):
        return key[1] < ref[1]
    return key[0] < ref[0]


def cross_covariance(fit: JointFit, Xn, top):
    """``k(x)``: covariance of level ``top`` at ``Xn`` with every observation (over ``s``)."""
    A = weights(fit.rho)
    W = A[fit.level]
    k = np.zeros((Xn.shape[0], fit.Xn.shape[0]))
    for lv in range(len(fit.lam)):
        if A[top, lv] == 0.0:
            continue
        R, _ = _gp.correlation(Xn, fit.Xn, fit.theta[lv], fit.corr, derivative=False)
        k += fit.lam[lv] * A[top, lv] * R * W[:, lv]
    prior = float(np.sum(fit.lam * A[top] ** 2))
    return k, prior


def predict(fit: JointFit, X, top=None, return_std=False):
    """Universal Kriging predictor of level ``top`` (default: the highest), data units."""
    L = len(fit.lam)
    top = L - 1 if top is None else top
    Xn = (X - fit.x_mean) / fit.x_std
    k, prior = cross_covariance(fit, Xn, top)
    f = trend(Xn, np.full(Xn.shape[0], top), fit.powers)
    # universal Kriging (GLS trend): mean = f beta + k K^-1 (y - F beta), gamma = K^-1 (y - F beta)
    mean = (f @ fit.beta + k @ fit.gamma) * fit.y_std[top] + fit.y_mean[top]
    if not return_std:
        return mean
    rt = linalg.solve_triangular(fit.chol, k.T, lower=True)
    u = fit.Q.T @ rt - linalg.solve_triangular(fit.G, f.T, trans="T")
    mse = prior - np.sum(rt**2, axis=0) + np.sum(u**2, axis=0)
    std = np.sqrt(np.maximum(mse, 0.0))[:, None] * np.sqrt(fit.sigma2) * fit.y_std[top]
    return mean, std


def loo(fit: JointFit, top=None):
    """Dubrule's closed-form leave-one-out predictions and std at the rows of level ``top``.

    Each observation of level ``top`` is left out of the joint data (all other levels'
    observations kept), hyperparameters fixed.
    """
    L = len(fit.lam)
    top = L - 1 if top is None else top
    e, qii = _gp.loo_residuals(fit.chol, fit.Q, fit.gamma, return_q=True)
    rows = fit.level == top
    pred = (_observed(fit)[rows] - e[rows]) * fit.y_std[top] + fit.y_mean[top]
    std = np.sqrt(fit.sigma2[None, :] / qii[rows, None]) * fit.y_std[top]
    return pred, std


def _observed(fit: JointFit):
    """Rebuild the normalized observations from the factorization: ``y = F beta + L r``."""
    F = trend(fit.Xn, fit.level, fit.powers)
    # gamma = L^-T r_white, r_white = L^-1 (y - F beta)  =>  y = F beta + L (L^T gamma)
    return F @ fit.beta + fit.chol @ (fit.chol.T @ fit.gamma)

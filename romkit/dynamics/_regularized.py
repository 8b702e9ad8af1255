"""Kernel-regularized (stable-spline) estimation of first- and second-order Volterra kernels.

Time-domain regression ``y[t] = c + sum_a h1[a] u[t-a] + sum_{a<=b} fac h2[a, b] u[t-a] u[t-b]``
with a Gaussian prior on the kernels whose covariance decays with the lag (and,
for TC / DC, is smooth), hyperparameters by maximizing the marginal likelihood
(empirical Bayes), as in Pillonetto & De Nicolao (2010), Chen, Ohlsson & Ljung
(2012) and MATLAB's ``impulseest``; the second-order prior is a symmetrized
product of first-order TC kernels, a simplified form of the decaying, smooth
priors of Birpoutsoukis, Marconato, Lataire & Schoukens (Automatica 2017).
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from scipy import linalg, optimize
from threadpoolctl import threadpool_limits

from romkit.exceptions import OrderWarning
from romkit.utils import Interval, Options, validate_params

from ._base import SignalModel, _past_list
from ._signals import (
    _lti,
    as_signal_list,
    check_pairs,
    pack_output,
    quadratic_factors,
    quadratic_response,
    resolve_dt,
)

_PRIORS = ("tc", "dc", "ridge")
_CHUNK = 4096


def prior_covariance(prior: str, M: int, lam: float, rho: float = 0.0) -> np.ndarray:
    """Unit-scale prior covariance of an ``M``-lag impulse response.

    * ``"tc"`` (tuned-correlated / first-order stable spline):
      ``K[i, j] = lam^max(i, j)``;
    * ``"dc"`` (diagonal-correlated): ``K[i, j] = lam^((i + j) / 2) rho^|i - j|``;
    * ``"ridge"``: ``K = I`` (plain ridge; ``lam`` unused).

    Parameters
    ----------
    prior : {"tc", "dc", "ridge"}
    M : int >= 1
        Number of lags.
    lam : float in (0, 1]
        Decay per lag (a covariance for any value in this range).
    rho : float in [-1, 1], default 0.0
        Correlation between neighbouring lags (``"dc"`` only).

    Returns
    -------
    ndarray, shape (M, M)
        Symmetric positive semi-definite.

    Raises
    ------
    ValueError
        Naming the argument, for an unknown prior, ``M`` not an integer >= 1,
        ``lam`` outside (0, 1] or ``rho`` outside [-1, 1] (outside these ranges
        the matrix is not a covariance).
    """
    v = validate_params(
        {"prior": prior, "M": M, "lam": lam, "rho": rho},
        {
            "prior": [Options(_PRIORS)],
            "M": [Interval(int, 1, None)],
            "lam": [Interval(float, 0, 1, closed="right")],
            "rho": [Interval(float, -1, 1)],
        },
        owner="prior_covariance",
    )
    return _prior_covariance(v["prior"], v["M"], v["lam"], v["rho"])


def _prior_covariance(prior: str, M: int, lam: float, rho: float = 0.0) -> np.ndarray:
    """:func:`prior_covariance` without the checks (the inner loop of the fit)."""
    i = np.arange(M)
    if prior == "tc":
        return lam ** np.maximum.outer(i, i).astype(float)
    if prior == "dc":
        return lam ** (np.add.outer(i, i) / 2.0) * rho ** np.abs(np.subtract.outer(i, i))
    return np.eye(M)


def _max_scale(x: np.ndarray) -> float:
    """Return ``max |x|`` (1 for zero data): the scale the fit normalizes the data by."""
    m = float(np.max(np.abs(x))) if x.size else 0.0
    return m if m > 0 and np.isfinite(m) else 1.0


def _pow2_scale(x: np.ndarray) -> float:
    """Return the power of two at or below ``max |x|`` (1 for zero data): an exact scale."""
    m = float(np.max(np.abs(x))) if x.size else 0.0
    if not m > 0 or not np.isfinite(m):
        return 1.0
    return float(np.ldexp(1.0, int(np.frexp(m)[1]) - 1))


def _pairs(M2: int, n_in: int):
    """Distinct second-order terms: (i, a, j, b) with (i, a) <= (j, b), and their factor."""
    out = []
    for i in range(n_in):
        for j in range(i, n_in):
            for a in range(M2):
                for b in range(M2):
                    if i == j and b < a:
                        continue
                    out.append((i, a, j, b, 1.0 if (i == j and a == b) else 2.0))
    return np.array(out)


def _second_order_covariance(pairs, K2: np.ndarray) -> np.ndarray:
    """Prior covariance of the distinct coefficients ``fac h2[(i,a),(j,b)]``.

    For a symmetric ``h2`` with ``cov(h2[a, b], h2[a', b']) = (K[a, a'] K[b, b'] +
    K[a, b'] K[b, a']) / 2`` (inputs independent, same lag kernel ``K``).
    """
    i, a, j, b = (pairs[:, c].astype(int) for c in range(4))
    fac = pairs[:, 4]
    same = lambda p, q: (p[:, None] == q[None, :]).astype(float)  # noqa: E731
    k1 = same(i, i) * same(j, j) * K2[np.ix_(a, a)] * K2[np.ix_(b, b)]
    k2 = same(i, j) * same(j, i) * K2[np.ix_(a, b)] * K2[np.ix_(b, a)]
    return np.outer(fac, fac) * 0.5 * (k1 + k2)


class _Regression(NamedTuple):
    """Centered normal-equation data of one output: ``Phi^T Phi``, ``Phi^T y``, ``y^T y``."""

    G: np.ndarray
    b: np.ndarray
    yy: float
    n: int
    phi_mean: np.ndarray
    y_mean: float


def _regressors(u: np.ndarray, M: int, M2: int, pairs, M3: int = 0) -> np.ndarray:
    """Rows ``t = L-1 ... n-1`` (``L = max(M, M2, M3)``) of the regression matrix of one record.

    Columns: ``u[t-a]`` (``a < M``, input-major), the distinct products
    ``u_i[t-a] u_j[t-b]`` of ``pairs`` and, with ``M3``, the cubes ``u[t-a]^3``
    (``a < M3``, input-major).
    """
    L = max(M, M2, M3)
    n, n_in = u.shape
    # lagged[t, i, a] = u[t - a, i]
    lagged = np.lib.stride_tricks.sliding_window_view(u, L, axis=0)[:, :, ::-1]
    cols = [lagged[:, :, :M].reshape(n - L + 1, n_in * M)]
    if M2:
        i, a, j, b = (pairs[:, c].astype(int) for c in range(4))
        cols.append(lagged[:, i, a] * lagged[:, j, b])
    if M3:
        cols.append(lagged[:, :, :M3].reshape(n - L + 1, n_in * M3) ** 3)
    return np.concatenate(cols, axis=1)


def _normal_equations(Us, Ys, M, M2, pairs, M3=0) -> list:
    """Accumulate centered normal equations over records and row chunks (one per output)."""
    L = max(M, M2, M3)
    S = S1 = Sy = Sy1 = None
    yy, n_rows = np.zeros(Ys[0].shape[1]), 0
    for u, y in zip(Us, Ys):
        for t0 in range(L - 1, u.shape[0], _CHUNK):
            t1 = min(u.shape[0], t0 + _CHUNK)
            Phi = _regressors(u[t0 - L + 1 : t1], M, M2, pairs, M3)
            yc = y[t0:t1]
            S = Phi.T @ Phi if S is None else S + Phi.T @ Phi
            Sy = Phi.T @ yc if Sy is None else Sy + Phi.T @ yc
            S1 = Phi.sum(axis=0) if S1 is None else S1 + Phi.sum(axis=0)
            Sy1 = yc.sum(axis=0) if Sy1 is None else Sy1 + yc.sum(axis=0)
            yy = yy + (yc**2).sum(axis=0)
            n_rows += t1 - t0
    pm, ym = S1 / n_rows, Sy1 / n_rows
    G = S - n_rows * np.outer(pm, pm)
    out = []
    for o in range(Ys[0].shape[1]):
        b = Sy[:, o] - n_rows * pm * ym[o]
        out.append(_Regression(G, b, float(yy[o] - n_rows * ym[o] ** 2), n_rows, pm, ym[o]))
    return out


def _neg_log_marginal(reg: _Regression, P: np.ndarray, sigma2: float):
    """``-log p(y | hyperparameters)`` (up to a constant) and the posterior mean.

    ``y ~ N(0, Phi P Phi^T + sigma2 I)``: with ``P = L L^T`` and ``Psi = Phi L``,
    ``log det = n log sigma2 + log det(I + Psi^T Psi / sigma2)`` and
    ``y^T C^-1 y = (y^T y - q^T (sigma2 I + Psi^T Psi)^-1 q) / sigma2``, ``q = Psi^T y``;
    only ``p x p`` matrices appear (``p`` regressors), whatever the record length.
    """
    p = P.shape[0]
    Lc = np.linalg.cholesky(P + 1e-10 * max(np.trace(P) / p, 1e-300) * np.eye(p))
    A = Lc.T @ reg.G @ Lc
    q = Lc.T @ reg.b
    Ch = linalg.cho_factor(sigma2 * np.eye(p) + A, lower=True)
    z = linalg.cho_solve(Ch, q)
    logdet = (reg.n - p) * np.log(sigma2) + 2.0 * np.sum(np.log(np.diag(Ch[0])))
    quad = (reg.yy - q @ z) / sigma2
    return 0.5 * (logdet + quad), Lc @ z


def _tc_increments(M: int, lam: float) -> np.ndarray:
    """``d`` with ``K_tc(lam) = T diag(d) T^T``, ``T[i, k] = 1`` for ``k >= i``.

    The TC kernel ``lam^max(i, j)`` is the covariance of ``x_i = sum_{k >= i} e_k``
    with independent ``e_k`` of variance ``lam^k (1 - lam)`` (``lam^(M-1)`` for
    the last), so its factor is a fixed matrix times a diagonal.
    """
    d = lam ** np.arange(M, dtype=float) * (1.0 - lam)
    d[-1] = lam ** (M - 1)
    return d


def _second_order_basis(pairs, M2: int, n_in: int) -> np.ndarray:
    """Hyperparameter-free part ``W0`` of the second-order prior factor.

    With the TC factor ``T diag(s)`` of the lag kernel, the covariance of the
    distinct coefficients (:func:`_second_order_covariance`) is ``W0
    diag(s_g s_d)^2 W0^T`` over the same distinct pairs ``(g, d)``, where
    ``W0[(a, b), (g, d)] = fac_ab (T_ag T_bd + T_ad T_bg) / w_gd``, ``w = 2``
    on the diagonal and ``sqrt(2)`` off it (an orthonormal basis of the
    symmetric kernels).
    """
    Tc = np.kron(np.eye(n_in), np.triu(np.ones((M2, M2))))
    alpha = (pairs[:, 0] * M2 + pairs[:, 1]).astype(int)
    beta = (pairs[:, 2] * M2 + pairs[:, 3]).astype(int)
    w = np.where(alpha == beta, 2.0, np.sqrt(2.0))
    Ta, Tb = Tc[alpha], Tc[beta]
    W0 = Ta[:, alpha] * Tb[:, beta] + Ta[:, beta] * Tb[:, alpha]
    return pairs[:, 4][:, None] * W0 / w[None, :]


class _Factored(NamedTuple):
    """Normal equations in the coordinates of the fixed part of the prior factor.

    The prior covariance is ``P = (W R)(W R)^T`` with ``W`` fixed and ``R``
    (diagonal for the TC and ridge priors) carrying the hyperparameters, so
    ``Gt = W^T G W`` and ``bt = W^T b`` are formed once and each marginal
    likelihood evaluation costs one ``p x p`` Cholesky factorization.
    """

    Gt: np.ndarray
    bt: np.ndarray
    W: np.ndarray
    yy: float
    n: int


def _factored(reg: _Regression, prior: str, M: int, n_in: int, pairs, M3=0) -> _Factored:
    W1 = np.kron(np.eye(n_in), np.triu(np.ones((M, M)))) if prior == "tc" else np.eye(n_in * M)
    blocks = [W1]
    if pairs is not None:
        blocks.append(_second_order_basis(pairs, *_m2_nin(pairs)))
    if M3:  # the decoupled cubic kernel always has a TC prior
        blocks.append(np.kron(np.eye(n_in), np.triu(np.ones((M3, M3)))))
    W = linalg.block_diag(*blocks)
    return _Factored(W.T @ reg.G @ W, W.T @ reg.b, W, reg.yy, reg.n)


def _m2_nin(pairs):
    return int(pairs[:, 1].max()) + 1, int(pairs[:, 2].max()) + 1


def _factored_neg_log_marginal(fr: _Factored, R1, s2vec, sigma2: float, full=False):
    """:func:`_neg_log_marginal` for ``P = (W R)(W R)^T``, ``R = blockdiag(R1, diag(s2vec))``.

    ``R1`` is a vector (diagonal first-order factor) or a square matrix (DC).
    Returns the value and the posterior mean; with ``full`` also the Cholesky
    factor of ``sigma2 I + R^T Gt R`` and ``R`` (for the posterior covariance).
    """
    m1 = R1.shape[0]
    if R1.ndim == 1:
        r = R1 if s2vec is None else np.concatenate([R1, s2vec])
        A = r[:, None] * fr.Gt * r[None, :]
        q = r * fr.bt
    else:
        G11 = fr.Gt[:m1, :m1]
        A11 = R1.T @ G11 @ R1
        q1 = R1.T @ fr.bt[:m1]
        if s2vec is None:
            A, q = A11, q1
        else:
            A12 = (R1.T @ fr.Gt[:m1, m1:]) * s2vec[None, :]
            A22 = s2vec[:, None] * fr.Gt[m1:, m1:] * s2vec[None, :]
            A = np.block([[A11, A12], [A12.T, A22]])
            q = np.concatenate([q1, s2vec * fr.bt[m1:]])
    p = A.shape[0]
    A[np.diag_indices(p)] += sigma2
    Ch = linalg.cho_factor(A, lower=True, check_finite=False)
    z = linalg.cho_solve(Ch, q, check_finite=False)
    logdet = (fr.n - p) * np.log(sigma2) + 2.0 * np.sum(np.log(np.diag(Ch[0])))
    val = 0.5 * (logdet + (fr.yy - q @ z) / sigma2)
    Rz = R1 * z[:m1] if R1.ndim == 1 else R1 @ z[:m1]
    if s2vec is not None:
        Rz = np.concatenate([Rz, s2vec * z[m1:]])
    theta = fr.W @ Rz
    if full:
        return val, theta, Ch
    return val, theta


class RegularizedVolterra(SignalModel):
    """First- (and second-) order Volterra kernels with stable-spline priors (empirical Bayes).

    Identifies ``y[t] = c + sum_{a<M} h1[a] u[t-a] + sum_{a,b<M2} h2[a, b]
    u[t-a] u[t-b]`` from records of any length (one long measured record is
    fine: no segmentation) by regularized least squares with the prior
    ``h1 ~ N(0, c1 K(lam1))``, ``h2 ~ N(0, c2 K2)``, ``K`` the TC or DC kernel
    (:func:`prior_covariance`) and ``K2`` the symmetrized product of a TC kernel
    with its own decay ``lam2``; the hyperparameters ``(c1, lam1[, rho], c2,
    lam2)`` and the noise variance maximize the marginal likelihood (the
    method of MATLAB's ``impulseest``; second order after Birpoutsoukis et al.,
    Automatica 2017, simplified). ``prior="ridge"`` is plain ridge
    (``K = I``) with its one scale tuned the same way: the baseline that treats
    lag 1 and lag ``M`` alike. The constant ``c`` (output offset) is fitted
    with a flat prior.

    Only samples with a full input history inside their record enter the fit
    (the first ``max(M, M2) - 1`` of each record are regressor history only),
    so nothing is assumed about the input before a record.

    Parameters
    ----------
    order : {1, 2, 3}, default 1
        ``3`` adds to order 2 a decoupled (diagonal) cubic kernel,
        ``sum_{a<M3} g[a] u[t-a]^3`` per input, with its own TC prior
        ``g ~ N(0, c3 K_tc(lam3))``: ``M3`` more unknowns, not ``M3^3 / 6``, so
        a memory of 100-200 stays cheap. It is exact for a Hammerstein system
        with a cubic static nonlinearity (``h * (u + k u^3)``) and a
        first-order approximation otherwise.
    memory : int, default 100
        First-order lags ``M``.
    memory2 : int, optional
        Second-order lags ``M2`` (default ``min(memory, 20)``; unknowns grow as
        ``M2^2 / 2``).
    prior : {"tc", "dc", "ridge"}, default "tc"
        Prior of the first-order kernel (the second- and third-order ones
        always use TC).
    dt : float, default 1.0
    holdout : float or None, default 0.2
        For ``order=2``: the last fraction of every record on which order 2 is
        checked against order 1, both fitted on the rest; an
        :class:`OrderWarning` with both RMSEs is issued when order 2 is not
        better (``holdout_rmse_``); for ``order=3`` the full model is checked
        against order 1. The returned model is always fitted on all the data.
        ``None`` or 0 skips the check (about 1.3x the fit time).
    memory3 : int, optional
        Lags ``M3`` of the cubic kernel for ``order=3`` (default ``memory``).

    Attributes
    ----------
    kernel1_ : ndarray, shape (memory, n_outputs, n_inputs)
    kernel2_ : ndarray, shape (memory2, memory2, n_outputs, n_inputs, n_inputs) or None
    kernel3_ : ndarray, shape (memory3, n_outputs, n_inputs) or None
        Decoupled cubic kernel ``g`` (``order=3``).
    output_offset_ : ndarray, shape (n_outputs,)
    hyperparameters_ : list of dict
        Per output: ``c1, lam1, (rho), (c2, lam2), sigma2``.
    neg_log_marginal_ : list of float
    coef_cov_ : list of ndarray
        Per output: posterior covariance of the regression coefficients (the
        ``n_inputs * memory`` first-order ones, input-major, then the distinct
        second-order ones), at the fitted hyperparameters; used by
        ``predict(..., return_std=True)``.
    holdout_rmse_ : dict or None
        ``{"order1": ..., "order2": ...}``: RMSE on the held-out part (see
        ``holdout``); None for order 1, without a check or when a record is too
        short to hold a part out.
    n_fit_rows_ : int
        Regression rows of the fit (samples with a full input history).
    n_inputs_, n_outputs_ : int

    Notes
    -----
    Cost: forming ``Phi^T Phi`` once is ``O(n p^2)`` (``n`` samples, ``p =
    n_inputs memory + (n_inputs memory2)^2 / 2`` unknowns); the TC and ridge
    priors factor as a fixed matrix times a diagonal, so ``Phi^T Phi`` is
    rotated once (``O(p^3)``) and each marginal-likelihood evaluation is one
    ``p x p`` Cholesky factorization (``p^3 / 3``; the DC prior adds two
    ``(n_inputs memory)^2 p`` products). A few hundred evaluations are
    typical; the benchmark ``bench_regularized.py`` gives measured times.

    Examples
    --------
    >>> import numpy as np
    >>> from romkit.dynamics import RegularizedVolterra
    >>> u = np.random.default_rng(0).normal(size=(400, 1))
    >>> y = np.convolve(u[:, 0], 0.5 * 0.8 ** np.arange(30))[:400]  # a first-order lag
    >>> rv = RegularizedVolterra(memory=40).fit(u, y)
    >>> print(f"R^2 {rv.score(u, y):.3f}")
    R^2 1.000
    """

    def __init__(
        self, order=1, memory=100, memory2=None, prior="tc", dt=1.0, holdout=0.2, memory3=None
    ):
        self.order = order
        self.memory3 = memory3
        self.holdout = holdout
        self.memory = memory
        self.memory2 = memory2
        self.prior = prior
        self.dt = dt

    def _check(self):
        if isinstance(self.order, bool) or self.order not in (1, 2, 3):
            raise ValueError(f"`order` must be one of (1, 2, 3); got {self.order!r}.")
        if self.prior not in _PRIORS:
            raise ValueError(f"`prior` must be one of {_PRIORS}; got {self.prior!r}.")
        h = self.holdout
        if h is not None and (
            isinstance(h, bool) or not isinstance(h, int | float) or not 0 <= h < 1
        ):
            raise ValueError(f"`holdout` must be a fraction in [0, 1) or None; got {h!r}.")
        M = self.memory
        if isinstance(M, bool) or not float(M).is_integer() or M < 1:
            raise ValueError(f"`memory` must be an integer >= 1; got {M!r}.")
        M2 = min(int(M), 20) if self.memory2 is None else self.memory2
        if self.order == 1:
            M2 = 0
        elif isinstance(M2, bool) or not float(M2).is_integer() or M2 < 1:
            raise ValueError(f"`memory2` must be an integer >= 1; got {self.memory2!r}.")
        M3 = int(M) if self.memory3 is None else self.memory3
        if self.order < 3:
            M3 = 0
        elif isinstance(M3, bool) or not float(M3).is_integer() or M3 < 1:
            raise ValueError(f"`memory3` must be an integer >= 1; got {self.memory3!r}.")
        return int(M), int(M2), int(M3)

    def _covariance(self, theta, M, n_in, pairs, M3=0):
        """Prior covariance of all regressors from log/logit hyperparameters (dense reference)."""
        c1 = np.exp(theta[0])
        lam1 = 1 / (1 + np.exp(-theta[1]))
        k = 2
        rho = 0.0
        if self.prior == "dc":
            rho = np.tanh(theta[2])
            k = 3
        K1 = np.kron(np.eye(n_in), c1 * _prior_covariance(self.prior, M, lam1, rho))
        if pairs is None:
            return K1, k
        c2 = np.exp(theta[k])
        lam2 = 1 / (1 + np.exp(-theta[k + 1]))
        K2 = _second_order_covariance(
            pairs, _prior_covariance("tc", int(pairs[:, 1].max()) + 1, lam2)
        )
        if not M3:
            return linalg.block_diag(K1, c2 * K2), k + 2
        c3 = np.exp(theta[k + 2])
        lam3 = 1 / (1 + np.exp(-theta[k + 3]))
        K3 = np.kron(np.eye(n_in), c3 * prior_covariance("tc", M3, lam3))
        return linalg.block_diag(K1, c2 * K2, K3), k + 4

    def _scales(self, theta, M, n_in, pairs, M3=0):
        """Hyperparameter part ``R`` of the prior factor ``W R`` (see :class:`_Factored`)."""
        c1 = np.exp(theta[0])
        lam1 = 1 / (1 + np.exp(-theta[1]))
        k = 2
        if self.prior == "tc":
            R1 = np.tile(np.sqrt(c1 * _tc_increments(M, lam1)), n_in)
        elif self.prior == "ridge":
            R1 = np.full(n_in * M, np.sqrt(c1))
        else:  # DC: diag(lam^(i/2)) times the Cholesky factor of the AR(1) matrix rho^|i-j|
            rho = np.tanh(theta[2])
            k = 3
            i = np.arange(M)
            Lr = np.tril(rho ** np.clip(np.subtract.outer(i, i), 0, None))
            Lr[:, 1:] *= np.sqrt(max(1.0 - rho**2, 0.0))
            R1 = np.kron(np.eye(n_in), np.sqrt(c1) * lam1 ** (i / 2.0)[:, None] * Lr)
        if pairs is None:
            return R1, None
        c2 = np.exp(theta[k])
        lam2 = 1 / (1 + np.exp(-theta[k + 1]))
        M2, _ = _m2_nin(pairs)
        s = np.tile(np.sqrt(_tc_increments(M2, lam2)), n_in)
        alpha = (pairs[:, 0] * M2 + pairs[:, 1]).astype(int)
        beta = (pairs[:, 2] * M2 + pairs[:, 3]).astype(int)
        rest = np.sqrt(c2) * s[alpha] * s[beta]
        if not M3:
            return R1, rest
        c3 = np.exp(theta[k + 2])
        lam3 = 1 / (1 + np.exp(-theta[k + 3]))
        return R1, np.concatenate([rest, np.tile(np.sqrt(c3 * _tc_increments(M3, lam3)), n_in)])

    def _fit_output(self, reg: _Regression, M, n_in, pairs, M3=0):
        p = reg.G.shape[0]
        ls = np.linalg.lstsq(reg.G + 1e-8 * np.trace(reg.G) / p * np.eye(p), reg.b, rcond=None)[0]
        s2 = max((reg.yy - ls @ reg.b) / max(reg.n - p, 1), 1e-12 * reg.yy / reg.n, 1e-300)
        scale = max(float(np.mean(ls[: n_in * M] ** 2)), 1e-12)
        start = [np.log(scale), 1.5] + ([0.0] if self.prior == "dc" else [])
        m12 = n_in * M + (0 if pairs is None else len(pairs))
        if pairs is not None:
            start += [np.log(max(float(np.mean(ls[n_in * M : m12] ** 2)), 1e-12)), 1.0]
        if M3:
            start += [np.log(max(float(np.mean(ls[m12:] ** 2)), 1e-12)), 1.5]
        start = np.array(start + [np.log(s2)])
        fr = _factored(reg, self.prior, M, n_in, pairs, M3)

        def nlml(theta):
            R1, s2vec = self._scales(theta, M, n_in, pairs, M3)
            try:
                return _factored_neg_log_marginal(fr, R1, s2vec, np.exp(theta[-1]))[0]
            except np.linalg.LinAlgError:
                return np.inf

        best = None
        for shift in (0.0, -2.0, 2.0):  # a few starts on the decay rate
            x0 = start.copy()
            x0[1] += shift
            res = optimize.minimize(nlml, x0, method="L-BFGS-B", bounds=[(-30, 30)] * x0.size)
            if best is None or res.fun < best.fun:
                best = res
        R1, s2vec = self._scales(best.x, M, n_in, pairs, M3)
        sigma2 = np.exp(best.x[-1])
        val, theta, Ch = _factored_neg_log_marginal(fr, R1, s2vec, sigma2, full=True)
        # posterior covariance sigma2 (W R) (sigma2 I + R^T Gt R)^-1 (W R)^T = B B^T
        m1 = R1.shape[0]
        if R1.ndim == 1:
            WR = fr.W * (R1 if s2vec is None else np.concatenate([R1, s2vec]))[None, :]
        else:
            WR = fr.W[:, :m1] @ R1
            if s2vec is not None:
                WR = np.concatenate([WR, fr.W[:, m1:] * s2vec[None, :]], axis=1)
        B = np.sqrt(sigma2) * linalg.solve_triangular(Ch[0], WR.T, lower=True).T
        return theta, val, self._describe(best.x, pairs, M3), B, best.x

    def _holdout_check(self, Us, Ys, M, M2, pairs, xs, M3=0, sy=None):
        """Order 2 against order 1 on the last ``holdout`` part of every record.

        Both are fitted on the first part: order 2 at the hyperparameters of the
        full fit, order 1 with its own marginal-likelihood search on the
        first-order block of the same normal equations. Warns
        (:class:`OrderWarning`) when order 2 is not better.
        """
        L = max(M, M2, M3)
        cuts = [int(round((1.0 - self.holdout) * u.shape[0])) for u in Us]
        if any(c < L + 1 or c >= u.shape[0] for c, u in zip(cuts, Us)):
            return None  # records too short to hold a part out
        n_in = Us[0].shape[1]
        m1 = n_in * M
        regs = _normal_equations(
            [u[:c] for u, c in zip(Us, cuts)], [y[:c] for y, c in zip(Ys, cuts)], M, M2, pairs, M3
        )
        Phis = [_regressors(u[c - L + 1 :], M, M2, pairs, M3) for u, c in zip(Us, cuts)]
        # squared errors in the scaled units, per output; back to the data's units at the
        # end through the largest output scale (no overflow of sy**2 at 1e160, no
        # underflow at 1e-300)
        sse, count = np.zeros((len(regs), 2)), 0
        for o, (reg, x) in enumerate(zip(regs, xs)):
            with threadpool_limits(limits=1, user_api="blas"):
                R1, s2vec = self._scales(x, M, n_in, pairs, M3)
                fr = _factored(reg, self.prior, M, n_in, pairs, M3)
                th2 = _factored_neg_log_marginal(fr, R1, s2vec, np.exp(x[-1]))[1]
                reg1 = _Regression(
                    reg.G[:m1, :m1], reg.b[:m1], reg.yy, reg.n, reg.phi_mean[:m1], reg.y_mean
                )
                th1 = self._fit_output(reg1, M, n_in, None)[0]
            c1 = reg.y_mean - reg.phi_mean[:m1] @ th1
            c2 = reg.y_mean - reg.phi_mean @ th2
            for Phi, y, c in zip(Phis, Ys, cuts):
                yo = y[c:, o]
                sse[o] += [
                    np.sum((Phi[:, :m1] @ th1 + c1 - yo) ** 2),
                    np.sum((Phi @ th2 + c2 - yo) ** 2),
                ]
                count += yo.size
        scale = np.ones(len(regs)) if sy is None else np.abs(np.asarray(sy, float))
        top = float(scale.max())
        rmse = np.sqrt(((scale / top) ** 2) @ sse / count) * top
        if rmse[1] >= rmse[0]:
            warnings.warn(
                OrderWarning(
                    f"order {self.order} does not predict the held-out last "
                    f"{self.holdout:.0%} of the training records better than order 1 (RMSE "
                    f"{rmse[1]:.4g} vs "
                    f"{rmse[0]:.4g}, both fitted on the rest): the higher-order kernels do "
                    "not help on this data; order=1 is the simpler model."
                ),
                stacklevel=3,
            )
        return {"order1": float(rmse[0]), f"order{self.order}": float(rmse[1])}

    def _describe(self, x, pairs, M3=0):
        d = {"c1": float(np.exp(x[0])), "lam1": float(1 / (1 + np.exp(-x[1])))}
        k = 2
        if self.prior == "dc":
            d["rho"] = float(np.tanh(x[2]))
            k = 3
        if pairs is not None:
            d["c2"] = float(np.exp(x[k]))
            d["lam2"] = float(1 / (1 + np.exp(-x[k + 1])))
        if M3:
            d["c3"] = float(np.exp(x[k + 2]))
            d["lam3"] = float(1 / (1 + np.exp(-x[k + 3])))
        d["sigma2"] = float(np.exp(x[-1]))
        return d

    def fit(self, U, Y):
        """Identify the kernels and hyperparameters from records.

        Parameters
        ----------
        U : array_like (n_steps, n_inputs) or list of them
        Y : array_like (n_steps, n_outputs) or list of them

        Returns
        -------
        self
        """
        M, M2, M3 = self._check()
        Us, Ys = check_pairs(U, Y)
        L = max(M, M2, M3)
        short = min(u.shape[0] for u in Us)
        if short < L + 1:
            raise ValueError(
                f"every record needs more than max(memory, memory2, memory3) = {L} samples; "
                f"the shortest has {short}."
            )
        self.dt_ = resolve_dt(self.dt)
        n_in, n_out = Us[0].shape[1], Ys[0].shape[1]
        pairs = _pairs(M2, n_in) if M2 else None
        # fit on data scaled to unit size, so that the fit of (s u, s y) is s times the
        # fit of (u, y) for any s: the floors of the starting point and the bounds of the
        # hyperparameters would otherwise act at a data-dependent scale
        su = _max_scale(np.concatenate([u.ravel() for u in Us]))
        sy = np.array([_max_scale(np.concatenate([y[:, o] for y in Ys])) for o in range(n_out)])
        Us, Ys = [u / su for u in Us], [y / sy for y in Ys]
        self._data_scales = (su, sy)  # coef_cov_ is in these units (see _std_one)
        regs = _normal_equations(Us, Ys, M, M2, pairs, M3)
        k1 = np.zeros((M, n_out, n_in))
        k3 = np.zeros((M3, n_out, n_in)) if M3 else None
        m12 = n_in * M + (0 if pairs is None else len(pairs))
        k2 = np.zeros((M2, M2, n_out, n_in, n_in)) if M2 else None
        self.output_offset_ = np.zeros(n_out)
        self.hyperparameters_, self.neg_log_marginal_ = [], []
        self._phi_means = []
        self.n_fit_rows_ = regs[0].n
        self.coef_cov_, xs = [], []
        for o, reg in enumerate(regs):
            # p x p work only: one BLAS thread is faster than several on small matrices
            with threadpool_limits(limits=1, user_api="blas"):
                theta, val, hyp, B, x = self._fit_output(reg, M, n_in, pairs, M3)
            xs.append(x)
            self.coef_cov_.append(B @ B.T)
            self._phi_means.append(reg.phi_mean)
            k1[:, o, :] = theta[: n_in * M].reshape(n_in, M).T
            if M2:
                for (i, a, j, b, fac), c in zip(pairs, theta[n_in * M : m12]):
                    i, a, j, b = int(i), int(a), int(j), int(b)
                    k2[a, b, o, i, j] += c / (2.0 if fac == 2.0 else 1.0)
                    if (i, a) != (j, b):
                        k2[b, a, o, j, i] += c / 2.0
            if M3:
                k3[:, o, :] = theta[m12:].reshape(n_in, M3).T
            self.output_offset_[o] = reg.y_mean - reg.phi_mean @ theta
            # back to the units of the data (k1 ~ y / u, k2 ~ y / u^2)
            g1 = sy[o] / su
            k1[:, o, :] *= g1
            if M2:
                k2[:, :, o] *= g1 / su
            if M3:
                k3[:, o, :] *= g1 / su**2  # k3 ~ y / u^3
            self.output_offset_[o] *= sy[o]
            with np.errstate(over="ignore", under="ignore"):  # beyond 1e+-154: inf / 0
                hyp["c1"] = float(hyp["c1"] * g1**2)
                if "c2" in hyp:
                    hyp["c2"] = float(hyp["c2"] * (g1 / su) ** 2)
                if "c3" in hyp:
                    hyp["c3"] = float(hyp["c3"] * (g1 / su**2) ** 2)
                hyp["sigma2"] = float(hyp["sigma2"] * sy[o] ** 2)
            self.hyperparameters_.append(hyp)
            self.neg_log_marginal_.append(float(val) + reg.n * float(np.log(sy[o])))
        self.kernel1_, self.kernel2_, self.kernel3_ = k1, k2, k3
        self.holdout_rmse_ = None
        if M2 and self.holdout:
            self.holdout_rmse_ = self._holdout_check(Us, Ys, M, M2, pairs, xs, M3, sy)
        self._factors = None if k2 is None else quadratic_factors(k2)
        self.n_inputs_, self.n_outputs_ = n_in, n_out
        return self

    def predict(self, u, u_past=None, return_std=False):
        """Output for one input signal or a list / 3-D array of them.

        The model has no output feedback, so the free run and the one-step
        prediction coincide.

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays
        u_past : array_like, shape (n_past, n_inputs), or a list, optional
            Input applied before ``u`` (default: zero before the record).
        return_std : bool, default False
            Also return the predictive standard deviation of a new measurement,
            ``sqrt(phi_c^T Cov phi_c + sigma2 / n + sigma2)``: ``Cov`` the
            posterior covariance of the kernel coefficients (``coef_cov_``),
            ``phi_c`` the regressors centered by their training mean, ``sigma2 /
            n`` the offset's (flat-prior) variance and ``sigma2`` the noise
            variance, all at the marginal-likelihood hyperparameters (their own
            uncertainty is not propagated).

        Returns
        -------
        y : ndarray, shape (n_steps, n_outputs), or a list of them
        y_std : same form, only with ``return_std=True``
        """
        y = self._predict_signals(u, u_past)
        if not return_std:
            return y
        sigs, form = as_signal_list(u, "u", self.n_inputs_)
        pasts = _past_list(u_past, len(sigs), self.n_inputs_)
        return y, pack_output([self._std_one(s, p) for s, p in zip(sigs, pasts)], form)

    def _std_one(self, u, u_past):
        M, M2 = self.kernel1_.shape[0], 0 if self.kernel2_ is None else self.kernel2_.shape[0]
        M3 = 0 if getattr(self, "kernel3_", None) is None else self.kernel3_.shape[0]
        L = max(M, M2, M3)
        n_in = self.n_inputs_
        pairs = _pairs(M2, n_in) if M2 else None
        n_past = 0 if u_past is None else u_past.shape[0]
        su, sy = getattr(self, "_data_scales", (1.0, np.ones(self.n_outputs_)))
        full = (u if u_past is None else np.vstack([u_past, u])) / su
        full = np.vstack([np.zeros((L - 1, n_in)), full])  # rest before the record
        n = u.shape[0]
        var = np.zeros((n, self.n_outputs_))
        with threadpool_limits(limits=1, user_api="blas"):
            for t0 in range(0, n, _CHUNK):
                t1 = min(n, t0 + _CHUNK)
                rows = full[n_past + t0 : n_past + t1 + L - 1]
                Phi = _regressors(rows, M, M2, pairs, M3)
                for o in range(self.n_outputs_):
                    Pc = Phi - self._phi_means[o]
                    v = np.einsum("ij,ij->i", Pc @ self.coef_cov_[o], Pc)
                    var[t0:t1, o] = v * float(sy[o]) ** 2
        s2 = np.array([h["sigma2"] for h in self.hyperparameters_])
        return np.sqrt(var + s2 * (1.0 + 1.0 / self.n_fit_rows_))

    def _predict_one(self, u):
        y = _lti(self.kernel1_, u) + self.output_offset_
        if self.kernel2_ is not None:
            # u u products under- or overflow for |u| near 1e-160 or 1e160: evaluate on u
            # scaled by a power of two (exact, so other results are bit-identical)
            su = _pow2_scale(u)
            q = quadratic_response(self.kernel2_, u / su, factors=self._factors)
            y = y + (q * su) * su
        if getattr(self, "kernel3_", None) is not None:
            su = _pow2_scale(u)
            y = y + ((_lti(self.kernel3_, (u / su) ** 3) * su) * su) * su
        return y

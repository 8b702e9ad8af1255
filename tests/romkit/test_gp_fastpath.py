"""The likelihood's fast path (direct LAPACK, L-BFGS-B's step function) against references."""

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.distance import cdist

from romkit import _gp


def _reference_loglik(theta, Xn, F, Y, corr, nugget, pooled=False, noise_diag=None, reml=False):
    """Textbook concentrated (or restricted) log-likelihood with explicit inverses."""
    n, m = Y.shape
    p = F.shape[1]
    if corr == "gauss":
        Psi = np.exp(-cdist(Xn * np.sqrt(theta), Xn * np.sqrt(theta), "sqeuclidean"))
    elif corr == "exp":
        Psi = np.exp(-cdist(Xn * theta, Xn * theta, "cityblock"))
    else:
        h = np.sqrt(5.0 * cdist(Xn * np.sqrt(theta), Xn * np.sqrt(theta), "sqeuclidean"))
        Psi = (1.0 + h + h**2 / 3.0) * np.exp(-h)
    R = Psi + nugget * np.eye(n)
    if noise_diag is not None:
        R += np.diag(noise_diag)
    Ri = np.linalg.inv(R)
    A = F.T @ Ri @ F
    beta = np.linalg.solve(A, F.T @ Ri @ Y)
    E = Y - F @ beta
    rss = np.einsum("ij,ij->j", E, Ri @ E)
    dof = n - p if reml else n
    sigma2 = rss / dof
    obj = np.full(m, sigma2.mean()) if pooled else sigma2
    logdet = np.linalg.slogdet(R)[1] + (np.linalg.slogdet(A)[1] if reml else 0.0)
    return -0.5 * dof * np.sum(np.log(2 * np.pi * obj) + 1.0) - 0.5 * m * logdet


def _problem(n=18, d=3, m=1, poly=0, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.random((n, d))
    Y = np.column_stack([np.sin(3 * X @ rng.random(d)) + X[:, 0] ** 2 for _ in range(m)])
    Xn = (X - X.mean(0)) / X.std(0, ddof=1)
    Yn = (Y - Y.mean(0)) / Y.std(0, ddof=1)
    return Xn, _gp.trend_matrix(Xn, _gp.trend_powers(poly, d)), Yn, rng


CASES = [
    dict(corr="gauss"),
    dict(corr="gauss", poly=2, n=24),
    dict(corr="gauss", reml=True, poly=1),
    dict(corr="gauss", m=3, pooled=True),
    dict(corr="gauss", m=2, pooled=False, poly=1),
    dict(corr="matern52", poly=1),
    dict(corr="exp"),
    dict(corr="gauss", noise=True),
    dict(corr="matern52", noise=True, reml=True),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(f"{k}={v}" for k, v in c.items()))
def test_likelihood_and_gradient_match_reference(case):
    case = dict(case)
    corr, reml, pooled = case.pop("corr"), case.pop("reml", False), case.pop("pooled", False)
    with_noise = case.pop("noise", False)
    Xn, F, Y, rng = _problem(**case)
    n, d = Xn.shape
    noise = _gp.Noise("ratio", np.ones(n), 1e-8, 1.0, 1e-3) if with_noise else None
    nug = 1e-8
    for _ in range(3):
        theta = np.exp(rng.uniform(np.log(0.05), np.log(3.0), d))
        eta = float(np.log(rng.uniform(1e-3, 0.1))) if with_noise else None
        fit = _gp.fit_at(theta, Xn, F, Y, corr, [nug], pooled, None, noise, eta, reml)
        nd = None if noise is None else noise.diagonal(eta)
        ref = _reference_loglik(theta, Xn, F, Y, corr, nug, pooled, nd, reml)
        assert fit.loglik == pytest.approx(ref, rel=1e-9, abs=1e-9)
        g = _gp.gradient(fit, theta, Xn, corr)

        def ll(lt, le=eta):
            nd = None if noise is None else noise.diagonal(le)
            return _reference_loglik(np.exp(lt), Xn, F, Y, corr, nug, pooled, nd, reml)

        h = 1e-5
        fd = [(ll(np.log(theta) + h * e) - ll(np.log(theta) - h * e)) / (2 * h) for e in np.eye(d)]
        if with_noise:
            fd.append((ll(np.log(theta), eta + h) - ll(np.log(theta), eta - h)) / (2 * h))
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * max(1.0, abs(ref)))


def test_fit_at_with_extra_columns_matches_reference():
    # rho as a GLS coefficient: the extra column is one more trend term per output
    Xn, F, Y, rng = _problem(n=16, d=2, poly=1)
    C = np.sin(2 * Xn[:, :1]) + 0.1 * rng.standard_normal((16, 1))
    theta = np.array([0.4, 1.3])
    fit = _gp.fit_at(theta, Xn, F, Y, "gauss", [1e-8], False, C)
    ref = _reference_loglik(theta, Xn, np.hstack([F, C]), Y, "gauss", 1e-8)
    assert fit.loglik == pytest.approx(ref, rel=1e-9)
    assert fit.rho.shape == (1,)


def _likelihood_objective(seed=0):
    Xn, F, Y, _ = _problem(n=20, d=2, seed=seed)
    lik = _gp._Likelihood(Xn, F, Y, "gauss", _gp.nugget_ladder(20, None))

    def fun(logt):
        theta = np.exp(logt)
        fit = lik.fit(theta)
        return -fit.loglik / 20, -_gp.gradient(fit, theta, Xn, "gauss", X2=lik.X2) / 20

    return fun


def test_lbfgsb_equals_scipy_minimize():
    fun = _likelihood_objective()
    bounds = [(np.log(1e-6), np.log(1e2))] * 2
    for x0 in ([-3.0, 1.0], [0.5, -0.5], [-10.0, -10.0]):
        ref = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                       options={"maxiter": 200})  # fmt: skip
        res = _gp.lbfgsb(fun, np.array(x0), bounds, maxiter=200)
        np.testing.assert_array_equal(res.x, ref.x)
        assert (res.fun, res.nfev, res.success, res.message) == (
            ref.fun,
            ref.nfev,
            ref.success,
            ref.message,
        )
    assert _gp._setulb() is not None  # the step function passed its check in this process


def _noisy(x):
    # a smooth bowl plus rounding-like noise of relative size 1e-3 (deterministic in x)
    noise = 1e-3 * np.sin(1e12 * x).sum()
    return float(np.sum((x - 0.3) ** 2) - 2.0 + noise), 2.0 * (x - 0.3) + 1e-3 * np.cos(1e9 * x)


def test_xtol_stops_in_noise_and_both_paths_agree(monkeypatch):
    bounds = [(-3.0, 3.0)] * 2
    x0 = np.array([2.0, -1.5])
    full = _gp.lbfgsb(_noisy, x0, bounds, maxiter=200)
    cut = _gp.lbfgsb(_noisy, x0, bounds, maxiter=200, xtol=1e-8)
    assert cut.nfev < full.nfev / 3 and cut.message == _gp._XTOL_MESSAGE  # 5 against 59
    assert cut.success and np.all(np.abs(cut.x - 0.3) < 1e-2)
    assert cut.fun == _noisy(cut.x)[0]  # the iterate returned is one evaluated
    monkeypatch.setattr(_gp, "_SETULB", [None])  # scipy.optimize.minimize with a callback
    slow = _gp.lbfgsb(_noisy, x0, bounds, maxiter=200, xtol=1e-8)
    np.testing.assert_array_equal(slow.x, cut.x)
    assert (slow.fun, slow.nfev, slow.message) == (cut.fun, cut.nfev, cut.message)
    # without xtol the fallback is minimize itself
    plain = _gp.lbfgsb(_noisy, x0, bounds, maxiter=200)
    np.testing.assert_array_equal(plain.x, full.x)


def test_xtol_keeps_smooth_optimum():
    # away from rounding noise the step test never fires: the same run as without it
    fun = _likelihood_objective(seed=3)
    bounds = [(np.log(1e-6), np.log(1e2))] * 2
    a = _gp.lbfgsb(fun, np.array([-1.0, 0.5]), bounds, maxiter=200)
    b = _gp.lbfgsb(fun, np.array([-1.0, 0.5]), bounds, maxiter=200, xtol=_gp.XTOL)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.nfev == b.nfev


def test_plain_input_path_matches_validation():
    from romkit import Kriging

    rng = np.random.default_rng(0)
    X = rng.random((15, 2))
    y = np.cos(3 * X[:, 0]) * X[:, 1]
    a = Kriging().fit(X, y)
    b = Kriging().fit(X.tolist(), y.tolist())  # lists go through scikit-learn's validation
    assert a.n_features_in_ == b.n_features_in_ == 2
    assert a.theta_.tobytes() == b.theta_.tobytes()
    assert a.X_train_ is X
    # a refit on an array drops the column names of an earlier DataFrame fit, as sklearn's does
    import pandas as pd

    a.fit(pd.DataFrame(X, columns=["u", "v"]), y)
    assert list(a.feature_names_in_) == ["u", "v"]
    a.fit(X, y)
    assert not hasattr(a, "feature_names_in_")
    with pytest.raises(ValueError, match="NaN"):
        Kriging().fit(np.where(X == X[0, 0], np.nan, X), y)
    with pytest.raises(ValueError, match="duplicated sites"):
        Kriging().fit(np.vstack([X, X[3:4]]), np.append(y, y[3]))

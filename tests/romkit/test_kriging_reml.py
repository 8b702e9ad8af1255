"""Restricted (REML) likelihood of Kriging: formula, gradient and estimator behaviour."""

import warnings

import numpy as np
import pytest
from scipy import linalg
from scipy.stats import qmc

from romkit import Kriging, _gp


def _problem(poly=2, n=30, d=2, m=1, seed=3):
    rng = np.random.default_rng(seed)
    Xn = rng.normal(size=(n, d))
    cols = [np.sin(Xn @ np.linspace(1.0, -0.6, d)) + 0.1 * rng.normal(size=n), np.cos(Xn[:, 0])]
    Y = np.column_stack(cols[:m])
    Y = (Y - Y.mean(0)) / Y.std(0)
    F = _gp.trend_matrix(Xn, _gp.trend_powers(poly, d))
    return Xn, F, Y


def _contrast_loglik(theta, Xn, F, y, corr, nugget):
    """Profile log-likelihood of the n - p error contrasts A^T y, A orthonormal, A^T F = 0."""
    n, p = F.shape
    A = linalg.null_space(F.T)
    Psi, _ = _gp.correlation(Xn, None, theta, corr, derivative=False)
    S = A.T @ (Psi + nugget * np.eye(n)) @ A
    w = A.T @ y
    c = linalg.cho_factor(S)
    s2 = float(w @ linalg.cho_solve(c, w)) / (n - p)
    logdet = 2.0 * np.sum(np.log(np.diag(c[0])))
    return -0.5 * (n - p) * (np.log(2 * np.pi * s2) + 1.0) - 0.5 * logdet


@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
def test_reml_is_the_likelihood_of_the_error_contrasts(corr):
    Xn, F, Y = _problem()
    nug = 1e-8
    t1, t2 = np.array([0.3, 0.5]), np.array([0.8, 0.2])
    ours = [_gp.fit_at(t, Xn, F, Y, corr, [nug], reml=True).loglik for t in (t1, t2)]
    ref = [_contrast_loglik(t, Xn, F, Y[:, 0], corr, nug) for t in (t1, t2)]
    # equal up to the theta-independent constant log|F^T F| / 2
    assert ours[0] - ours[1] == pytest.approx(ref[0] - ref[1], rel=1e-8, abs=1e-8)
    const = 0.5 * np.linalg.slogdet(F.T @ F)[1]
    assert ours[0] == pytest.approx(ref[0] - const, rel=1e-8)
    ml = _gp.fit_at(t1, Xn, F, Y, corr, [nug])
    reml = _gp.fit_at(t1, Xn, F, Y, corr, [nug], reml=True)
    n, p = F.shape
    np.testing.assert_allclose(reml.sigma2 * (n - p), ml.sigma2 * n, rtol=1e-12)
    np.testing.assert_allclose(reml.beta, ml.beta, rtol=1e-12)


@pytest.mark.parametrize("mode", [None, "ratio", "known"])
@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
@pytest.mark.parametrize("pooled", [False, True])
def test_reml_gradient_matches_finite_differences(mode, corr, pooled):
    Xn, F, Y = _problem(m=1 if mode == "known" else 2)
    n, d = Xn.shape
    rng = np.random.default_rng(1)
    noise, eta = None, None
    if mode is not None:
        base = np.ones(n) if mode == "ratio" else 0.02 * (1 + rng.uniform(size=n))
        noise = _gp.Noise(mode, base, 1e-8, 1e3, 0.1)
        eta = np.log(0.05 if mode == "ratio" else 0.8)
    nug = [1e-4]  # gauss with a quadratic trend: keep R well conditioned for the differences
    theta = np.array([0.4, 0.7])
    fit = _gp.fit_at(theta, Xn, F, Y, corr, nug, pooled, None, noise, eta, True)
    g = _gp.gradient(fit, theta, Xn, corr)

    def ll(lt, le):
        return _gp.fit_at(np.exp(lt), Xn, F, Y, corr, nug, pooled, None, noise, le, True).loglik

    h = 1e-6
    fd = [
        (ll(np.log(theta) + h * e, eta) - ll(np.log(theta) - h * e, eta)) / (2 * h)
        for e in np.eye(d)
    ]
    if noise is not None:
        fd.append((ll(np.log(theta), eta + h) - ll(np.log(theta), eta - h)) / (2 * h))
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_reml_process_variance_is_unbiased_for_the_trend_terms():
    # Kriging(likelihood="reml") at a fixed theta: sigma2 = |r|^2 / (n - p) against ML's / n
    X = qmc.LatinHypercube(d=2, seed=0).random(25)
    y = np.sin(4 * X[:, 0]) + X[:, 1] ** 2
    kw = {"poly": 2, "theta0": [2.0, 1.0], "optimize": False}
    ml = Kriging(**kw).fit(X, y)
    reml = Kriging(likelihood="reml", **kw).fit(X, y)
    p = ml.n_trend_terms_
    assert reml.sigma2_ == pytest.approx(ml.sigma2_ * 25 / (25 - p), rel=1e-10)
    np.testing.assert_allclose(reml.predict(X[:5]), ml.predict(X[:5]), rtol=1e-10)
    _, s_ml = ml.predict(X[:5] + 0.01, return_std=True)
    _, s_reml = reml.predict(X[:5] + 0.01, return_std=True)
    np.testing.assert_allclose(s_reml, s_ml * np.sqrt(25 / (25 - p)), rtol=1e-8)


def test_reml_fit_maximizes_its_own_likelihood():
    X = qmc.LatinHypercube(d=3, seed=2).random(40)
    y = np.sin(3 * X[:, 0]) + np.cos(2 * X[:, 1]) * X[:, 2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", _gp.ThetaBoundWarning)
        k = Kriging(poly=1, likelihood="reml").fit(X, y)
    best = k.log_likelihood_
    for factor in (0.7, 1.4):
        kf = Kriging(poly=1, likelihood="reml", theta0=k.theta_ * factor, optimize=False)
        assert kf.fit(X, y).log_likelihood_ < best


def test_bad_likelihood_names_the_argument():
    X = qmc.LatinHypercube(d=2, seed=0).random(10)
    with pytest.raises(ValueError, match="likelihood"):
        Kriging(likelihood="map").fit(X, X[:, 0])


def test_reml_keeps_the_noise_estimate_with_a_quadratic_trend():
    # 21 trend terms of 60 points: the full likelihood interpolates the noise (estimate ~0),
    # the restricted one does not (benchmarks/bench_calibration.py --noise-seeds)
    def friedman(X):
        return (
            10 * np.sin(np.pi * X[:, 0] * X[:, 1])
            + 20 * (X[:, 2] - 0.5) ** 2
            + 10 * X[:, 3]
            + 5 * X[:, 4]
        )

    est = {"ml": [], "reml": []}
    for seed in range(3):
        X = qmc.LatinHypercube(d=5, seed=seed).random(60)
        y = friedman(X) + np.random.default_rng(seed).normal(0.0, 1.0, 60)
        for lik in est:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", _gp.ThetaBoundWarning)
                k = Kriging(poly=2, noise="estimate", likelihood=lik).fit(X, y)
            est[lik].append(k.noise_)
    assert max(est["ml"]) < 0.05
    assert min(est["reml"]) > 0.3


def _camel(X):
    x, y = 6 * X[:, 0] - 3, 4 * X[:, 1] - 2
    return (4 - 2.1 * x**2 + x**4 / 3) * x**2 + x * y + (-4 + 4 * y**2) * y**2


def _loo_density_by_refits(X, y, theta, poly=0):
    """LOO log predictive density, scale profiled, from n refits at a fixed theta."""
    n = len(y)
    e, q = np.empty(n), np.empty(n)
    full = Kriging(poly=poly, theta0=theta, optimize=False).fit(X, y)
    for i in range(n):
        keep = np.arange(n) != i
        # the refit keeps the full fit's normalization and theta: predict on normalized data
        sub = Kriging(poly=poly, theta0=theta, optimize=False, normalize=False)
        Xn = (X - full._x_mean) / full._x_std
        yn = (y - full._y_mean[0]) / full._y_std[0]
        sub.set_params(nugget=full.nugget_).fit(Xn[keep], yn[keep])
        mean, std = sub.predict(Xn[i : i + 1], return_std=True)
        e[i] = yn[i] - mean[0]
        # variance of the LOO error over the process variance: 1 / Q_ii
        q[i] = sub.sigma2_ / std[0] ** 2
    s = np.mean(e**2 * q)
    return 0.5 * np.sum(np.log(q)) - 0.5 * n * np.log(2 * np.pi * s) - 0.5 * n


def test_loo_log_density_matches_refits():
    # closed form (Dubrule's LOO inside Sundararajan-Keerthi's criterion) against n refits
    from romkit._kriging import loo_log_density

    X = qmc.LatinHypercube(d=2, seed=4).random(14)
    y = _camel(X)
    theta = np.array([0.8, 0.3])
    for poly in (0, 1):
        k = Kriging(poly=poly, theta0=theta, optimize=False).fit(X, y)
        Xn = (X - k._x_mean) / k._x_std
        F = _gp.trend_matrix(Xn, k._powers)
        yn = ((y - k._y_mean[0]) / k._y_std[0])[:, None]
        fit = _gp.fit_at(theta, Xn, F, yn, "gauss", [k.nugget_])
        ref = _loo_density_by_refits(X, y, theta, poly)
        assert loo_log_density(fit) == pytest.approx(ref, rel=1e-6, abs=1e-6)
        # independent of the process variance: ML's and REML's sigma2 give the same value
        fit_r = _gp.fit_at(theta, Xn, F, yn, "gauss", [k.nugget_], reml=True)
        assert loo_log_density(fit_r) == pytest.approx(loo_log_density(fit), rel=1e-12)
    assert loo_log_density(None) == -np.inf


def test_likelihood_loo_keeps_the_optimum_with_the_higher_loo_density():
    # six-hump camel, 40 points: the ML optimum predicts ~15x worse than REML's
    # (benchmarks/bench_calibration.py); the LOO predictive density tells them apart
    X = qmc.LatinHypercube(d=2, seed=0).random(40)
    y = _camel(X)
    Xt = np.random.default_rng(123).uniform(size=(2000, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", _gp.ThetaBoundWarning)
        fits = {lik: Kriging(likelihood=lik).fit(X, y) for lik in ("ml", "reml", "loo")}
    rmse = {k: np.sqrt(np.mean((m.predict(Xt) - _camel(Xt)) ** 2)) for k, m in fits.items()}
    sel = fits["loo"]
    dens = sel.loo_log_density_
    assert set(dens) == {"ml", "reml"} and dens["reml"] > dens["ml"]
    assert sel.likelihood_ == "reml"
    np.testing.assert_allclose(sel.theta_, fits["reml"].theta_, rtol=1e-12)
    assert sel.log_likelihood_ == pytest.approx(fits["reml"].log_likelihood_, rel=1e-12)
    assert rmse["loo"] < 0.2 * rmse["ml"]
    # the other choices do not compute it
    assert fits["ml"].loo_log_density_ is None


def test_likelihood_loo_keeps_ml_when_its_loo_density_is_higher():
    X = qmc.LatinHypercube(d=2, seed=1).random(12)
    y = np.sin(5 * X[:, 0]) + X[:, 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", _gp.ThetaBoundWarning)
        sel = Kriging(likelihood="loo", poly=1).fit(X, y)
        pick = max(sel.loo_log_density_, key=sel.loo_log_density_.get)
        ref = Kriging(likelihood=pick, poly=1).fit(X, y)
    assert sel.likelihood_ == pick
    np.testing.assert_allclose(sel.predict(X + 0.01), ref.predict(X + 0.01), rtol=1e-12)


def test_calibration_z_are_the_held_out_z_scores():
    X = qmc.LatinHypercube(d=2, seed=2).random(16)
    y = _camel(X)
    plain = Kriging().fit(X, y)
    assert plain.calibration_z_ is None
    pred, std = plain.loo_predict(return_std=True)
    k = Kriging(std_calibration="loo").fit(X, y)
    np.testing.assert_allclose(k.calibration_z_, (y - pred) / std, rtol=1e-10)
    kc = Kriging(std_calibration="cv").fit(X, np.column_stack([y, y**2]))
    assert kc.calibration_z_.shape == (16, 2)
    rms = np.sqrt(np.mean(kc.calibration_z_**2, axis=0))
    np.testing.assert_allclose(kc.std_scale_, np.maximum(1.0, rms) * np.sqrt(16 / 14))


def test_likelihood_loo_with_estimated_noise_is_the_picked_fit():
    X = qmc.LatinHypercube(d=2, seed=0).random(40)
    y = np.sin(6 * X[:, 0]) + X[:, 1] ** 2 + np.random.default_rng(0).normal(0.0, 0.1, 40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", _gp.ThetaBoundWarning)
        sel = Kriging(likelihood="loo", noise="estimate").fit(X, y)
        ref = Kriging(likelihood=sel.likelihood_, noise="estimate").fit(X, y)
    assert set(sel.loo_log_density_) == {"ml", "reml"}
    assert sel.noise_ == pytest.approx(ref.noise_, rel=1e-12)
    np.testing.assert_allclose(sel.theta_, ref.theta_, rtol=1e-12)
    # the estimated noise std is near the truth (0.1) whichever optimum is kept
    assert 0.05 < np.sqrt(sel.noise_) < 0.2

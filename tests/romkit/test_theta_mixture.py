"""Kriging(theta_uncertainty="mixture"): the predictive averaged over theta's posterior."""

import warnings

import numpy as np
import pytest
from scipy import stats
from scipy.stats import qmc

import romkit
from romkit import Kriging, _gp, _theta_mixture
from romkit._theta_mixture import THETA_DRAWS, log_prior, mixture_predict


def _design_1d(n=10):
    X = np.linspace(0.0, 1.0, n)[:, None] ** 1.3
    return X, np.sin(6.0 * X[:, 0]) + X[:, 0]


def _one_draw(fit, theta, t_factor):
    """A mixture of the single GLS fit ``fit`` at ``theta`` (for the brute-force checks)."""
    from scipy import linalg

    return {
        "weight": np.ones(1),
        "varying": np.ones(fit.beta.shape[1], dtype=bool),
        "theta": theta[None],
        "L": fit.L[None],
        "Q": fit.Q[None],
        "G": fit.G[None],
        "beta": fit.beta[None],
        "gamma": linalg.solve_triangular(fit.L, fit.resid, lower=True, trans="T")[None],
        "sigma2": fit.sigma2[None],
        "t_factor": t_factor,
    }


def test_mixture_matches_brute_force_quadrature_in_1d():
    """Mean and std against the posterior predictive integrated on a fine grid of log(theta).

    The target (flat prior on beta, 1/sigma2 on the variance, uniform log(theta) within the
    bounds) has the restricted likelihood as the marginal posterior of theta and a Student-t
    predictive with n - p dof given theta; the grid integrates it over the whole box.
    """
    X, y = _design_1d()
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    Xt = np.linspace(0.0, 1.0, 23)[:, None]
    mean, std = k.predict(Xt, return_std=True)

    Xn, Xtn = k._Xn, (Xt - k._x_mean) / k._x_std
    F = _gp.trend_matrix(Xn, k._powers)
    Y = ((y - k._y_mean) / k._y_std)[:, None]
    n, p = F.shape
    ladder = _gp.nugget_ladder(n, None)
    grid = np.linspace(np.log(1e-12), np.log(1e2), 1501)
    logp, means, variances = [], [], []
    for g in grid:
        theta = np.exp([g])
        fit = _gp.fit_at(theta, Xn, F, Y, "gauss", ladder, True, reml=True)
        mu, var, _ = mixture_predict(
            _one_draw(fit, theta, (n - p) / (n - p - 2.0)), Xtn, Xn, k._powers, "gauss"
        )
        logp.append(fit.loglik + log_prior(np.array([g]), Xn, "gauss")[0])
        means.append(mu[:, 0])
        variances.append(var[:, 0])
    w = np.exp(np.array(logp) - max(logp))
    w /= w.sum()
    M, V = np.array(means), np.array(variances)
    q_mean = w @ M
    q_std = np.sqrt(w @ V + w @ (M - q_mean) ** 2) * k._y_std[0]
    q_mean = q_mean * k._y_std[0] + k._y_mean[0]

    np.testing.assert_allclose(mean, q_mean, atol=1e-3 * np.std(y))
    inside = q_std > 1e-2 * q_std.max()  # away from the training sites (std ~ 0 there)
    ratio = std[inside] / q_std[inside]
    assert np.all(np.abs(ratio - 1.0) < 0.2), ratio
    assert abs(np.median(ratio) - 1.0) < 0.1


@pytest.mark.parametrize("corr, k", [("gauss", 0.5), ("matern52", 0.5), ("exp", 1.0)])
def test_jointly_robust_prior_is_the_gamma_density_in_1d(corr, k):
    """In one input the prior of beta = theta**k is Gamma(a + 1, rate b C) (Gu 2019)."""
    Xn = np.linspace(-1.3, 2.1, 9)[:, None]
    n, d = Xn.shape
    C = 3.4 * n ** (-1.0 / d)
    b = n ** (-1.0 / d) * (_theta_mixture.JR_A + d)
    u = np.linspace(-6.0, 4.0, 41)
    beta = np.exp(k * u)
    got = np.array([log_prior(np.array([ui]), Xn, corr, "jointly_robust")[0] for ui in u])
    # density in u = log(theta): Gamma density of beta times |d beta / d u| = k beta
    ref = stats.gamma.logpdf(beta, _theta_mixture.JR_A + 1.0, scale=1.0 / (b * C)) + np.log(
        k * beta
    )
    diff = got - ref
    np.testing.assert_allclose(diff, diff[0], atol=1e-10)  # equal up to the normalization


def test_jointly_robust_prior_gradient_and_multi_d_formula():
    rng = np.random.default_rng(0)
    Xn = rng.normal(size=(12, 3))
    u = np.array([-1.0, 0.3, 2.0])
    val, grad = log_prior(u, Xn, "gauss", "jointly_robust")
    n, d = Xn.shape
    C = np.ptp(Xn, axis=0) / n ** (1.0 / d)
    beta = np.sqrt(np.exp(u))
    S = C @ beta
    a = _theta_mixture.JR_A
    direct = a * np.log(S) - n ** (-1.0 / d) * (a + d) * S + np.sum(np.log(0.5 * beta))
    assert np.isclose(val, direct, rtol=1e-12)
    h = 1e-6
    fd = [
        (
            log_prior(u + h * e, Xn, "gauss", "jointly_robust")[0]
            - log_prior(u - h * e, Xn, "gauss", "jointly_robust")[0]
        )
        / (2 * h)
        for e in np.eye(3)
    ]
    np.testing.assert_allclose(grad, fd, rtol=1e-6)
    assert log_prior(u, Xn, "gauss", "flat") == (0.0, pytest.approx(np.zeros(3)))


@pytest.mark.parametrize("prior", ["flat", "jointly_robust"])
def test_the_proposal_is_centred_on_the_posterior_mode(prior, monkeypatch):
    """No draw beats the centre: the Laplace proposal sits at the posterior mode."""
    monkeypatch.setattr(_theta_mixture, "PRIOR", prior)
    X = qmc.LatinHypercube(d=2, seed=0).random(10)
    y = np.sin(5 * X[:, 0]) * np.cos(3 * X[:, 1])
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    mix = k._mixture
    F = _gp.trend_matrix(k._Xn, k._powers)
    Y = ((y - k._y_mean) / k._y_std)[:, None]
    ladder = _gp.nugget_ladder(10, None)
    lps = [
        _theta_mixture.log_posterior(np.log(t), k._Xn, F, Y, k.corr, ladder, True)[0]
        for t in k.theta_draws_
    ]
    assert max(lps) <= mix["mode_log_posterior"] + _theta_mixture.RECENTER_TOL
    # interior mode: the gradient of the log posterior vanishes there
    lt = np.log(mix["mode"])
    fit = _theta_mixture._restricted_fit(lt, k._Xn, F, Y, k.corr, ladder, True)
    g = _gp.gradient(fit, mix["mode"], k._Xn, k.corr) + log_prior(lt, k._Xn, k.corr)[1]
    lo, hi = np.log(1e-12) + 1e-3, np.log(1e2) - 1e-3
    inside = (lt > lo) & (lt < hi)
    assert np.all(np.abs(g[inside]) < 1e-3 * 10), g


def test_poorly_determined_theta_widens_the_std():
    X, y = _design_1d(8)
    plain = Kriging(likelihood="reml").fit(X, y)
    mix = Kriging(theta_uncertainty="mixture").fit(X, y)
    Xt = np.linspace(0.03, 0.97, 30)[:, None]
    s0 = plain.predict(Xt, return_std=True)[1]
    s1 = mix.predict(Xt, return_std=True)[1]
    n, p = 8, 1
    t = np.sqrt((n - p) / (n - p - 2.0))
    # more than the Student-t factor alone: the spread of theta adds variance
    assert np.median(s1 / s0) > 1.2 * t
    assert mix.theta_ess_ > 4


def test_sharply_determined_theta_reduces_to_the_plug_in():
    """Many points of a smooth 1-D function: the draws agree, the mixture is the REML plug-in."""
    X = qmc.LatinHypercube(d=1, seed=2).random(20)
    y = np.sin(6.0 * X[:, 0])
    Xt = np.linspace(0.02, 0.98, 25)[:, None]
    plain = Kriging(likelihood="reml").fit(X, y)
    mix = Kriging(likelihood="reml", theta_uncertainty="mixture").fit(X, y)
    m0, s0 = plain.predict(Xt, return_std=True)
    m1, s1 = mix.predict(Xt, return_std=True)
    n, p = 20, 1
    t = np.sqrt((n - p) / (n - p - 2.0))
    np.testing.assert_allclose(m1, m0, atol=1e-4 * np.std(y))
    # the posterior sd of log(theta) is small: the std is the plug-in's times the t factor
    assert np.sqrt(mix._mixture["covariance"][0, 0]) < 0.3
    np.testing.assert_allclose(np.median(s1 / s0), t, rtol=0.1)
    assert mix.theta_ess_ > 0.5 * THETA_DRAWS


def test_weights_draws_and_ess_are_sane():
    X = qmc.LatinHypercube(d=2, seed=0).random(14)
    y = np.sin(4 * X[:, 0]) + X[:, 1] ** 2
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    w = k.theta_weights_
    assert w.ndim == 1 and w.size == k.theta_draws_.shape[0] <= THETA_DRAWS
    assert np.all(w > 0) and np.isclose(w.sum(), 1.0)
    assert 1.0 <= k.theta_ess_ <= THETA_DRAWS
    assert np.all(k.theta_draws_ >= 1e-12) and np.all(k.theta_draws_ <= 1e2)
    # the same seed gives the same draws; the mean stays near the plug-in's
    k2 = Kriging(theta_uncertainty="mixture").fit(X, y)
    np.testing.assert_array_equal(k2.theta_draws_, k.theta_draws_)
    Xt = qmc.LatinHypercube(d=2, seed=5).random(50)
    plug = Kriging().fit(X, y).predict(Xt)
    assert np.sqrt(np.mean((k.predict(Xt) - plug) ** 2)) < 0.2 * np.std(y)


def test_predict_and_loo_are_the_weighted_mixture_of_fixed_theta_models():
    """Against one fixed-theta REML Kriging per draw (Dubrule's LOO for each)."""
    X = qmc.LatinHypercube(d=2, seed=1).random(12)
    y = np.cos(3 * X[:, 0]) * X[:, 1]
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    Xt = qmc.LatinHypercube(d=2, seed=4).random(9)
    n, p = 12, 1
    t2 = (n - p) / (n - p - 2.0)
    mus, vs, loo_e, loo_v = [], [], [], []
    for theta in k.theta_draws_:
        kj = Kriging(theta0=theta, optimize=False, likelihood="reml").fit(X, y)
        mu, sd = kj.predict(Xt, return_std=True)
        mus.append(mu)
        vs.append(t2 * sd**2)
        lp, ls = kj.loo_predict(return_std=True)
        loo_e.append(lp)
        loo_v.append(t2 * ls**2)
    w = k.theta_weights_
    for (mu_j, v_j), got in (
        ((np.array(mus), np.array(vs)), k.predict(Xt, return_std=True)),
        ((np.array(loo_e), np.array(loo_v)), k.loo_predict(return_std=True)),
    ):
        mean = w @ mu_j
        std = np.sqrt(w @ v_j + w @ (mu_j - mean) ** 2)
        np.testing.assert_allclose(got[0], mean, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(got[1], std, rtol=1e-6, atol=1e-10)


def test_multi_output_with_a_constant_column():
    X = qmc.LatinHypercube(d=2, seed=3).random(15)
    Y = np.column_stack([np.sin(3 * X[:, 0]), np.full(15, 2.5), X[:, 1] ** 2])
    k = Kriging(theta_uncertainty="mixture").fit(X, Y)
    Xt = qmc.LatinHypercube(d=2, seed=6).random(7)
    mean, std = k.predict(Xt, return_std=True)
    assert mean.shape == std.shape == (7, 3)
    np.testing.assert_array_equal(mean[:, 1], 2.5)
    np.testing.assert_array_equal(std[:, 1], 0.0)
    assert np.all(std[:, [0, 2]] > 0)


def test_combines_with_std_calibration():
    X, y = _design_1d(12)
    k = Kriging(theta_uncertainty="mixture", std_calibration="cv").fit(X, y)
    assert k.calibration_z_.shape == (12,) and k.std_scale_ >= 1.0
    base = Kriging(theta_uncertainty="mixture").fit(X, y)
    Xt = np.linspace(0.0, 1.0, 5)[:, None]
    np.testing.assert_allclose(
        k.predict(Xt, return_std=True)[1], base.predict(Xt, return_std=True)[1] * k.std_scale_
    )


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"theta_uncertainty": "laplace"}, "theta_uncertainty"),
        ({"theta_uncertainty": "mixture", "optimize": False, "theta0": 1.0}, "optimize=False"),
        ({"theta_uncertainty": "mixture", "noise": "estimate"}, "noise=None"),
        ({"theta_uncertainty": "mixture", "poly": 2}, "at least p \\+ 3"),
    ],
)
def test_bad_combinations_are_refused_with_a_clear_error(kwargs, match):
    X = np.linspace(0.0, 1.0, 5)[:, None]
    with pytest.raises(ValueError, match=match):
        Kriging(**kwargs).fit(X, np.sin(X[:, 0]) + 0.1 * X[:, 0] ** 3)


def test_save_load_round_trip(tmp_path):
    X = qmc.LatinHypercube(d=2, seed=0).random(12)
    y = np.sin(4 * X[:, 0]) + X[:, 1]
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    Xt = qmc.LatinHypercube(d=2, seed=9).random(6)
    expected = k.predict(Xt, return_std=True)
    loaded = romkit.load(romkit.save(k, tmp_path / "mix.romkit"))
    got = loaded.predict(Xt, return_std=True)
    np.testing.assert_array_equal(got[0], expected[0])
    np.testing.assert_array_equal(got[1], expected[1])
    assert loaded.theta_ess_ == k.theta_ess_
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(loaded.loo_predict(), k.loo_predict())


def test_a_draw_above_the_fitted_optimum_recentres_the_proposal():
    """Rosenbrock, 40 points: a draw's restricted likelihood beats the fitted optimum.

    The mode search restarts from that draw, and the weights no longer collapse on it.
    """
    X = qmc.LatinHypercube(d=2, seed=0).random(40)
    x1, x2 = 4 * X[:, 0] - 2, 4 * X[:, 1] - 1
    y = 100 * (x2 - x1**2) ** 2 + (1 - x1) ** 2
    k = Kriging(theta_uncertainty="mixture").fit(X, y)
    mix = k._mixture
    F = _gp.trend_matrix(k._Xn, k._powers)
    Y = ((y - k._y_mean) / k._y_std)[:, None]
    ladder = _gp.nugget_ladder(40, None)
    at_fit = _theta_mixture.log_posterior(np.log(k.theta_), k._Xn, F, Y, k.corr, ladder, True)[0]
    assert mix["recentred"] >= 1
    assert mix["mode_log_posterior"] > at_fit + 1.0
    assert k.theta_ess_ > 10  # 1.1 when the proposal stayed at the fitted optimum

"""Kriging with observation noise, leave-one-out variances and calibrated standard deviations."""

import warnings

import numpy as np
import pytest
from scipy.stats import qmc

import romkit._kriging as K
from romkit import Kriging


def branin(X):
    x1, x2 = 15 * X[:, 0] - 5, 15 * X[:, 1]
    return (
        (x2 - 5.1 / (4 * np.pi**2) * x1**2 + 5 / np.pi * x1 - 6) ** 2
        + 10 * (1 - 1 / (8 * np.pi)) * np.cos(x1)
        + 10
    )


def smooth3(X):
    return np.sin(3 * X[:, 0]) + np.cos(2 * X[:, 1]) * X[:, 2] + X[:, 2] ** 2


def _rescaled(k, X, keep):
    # predictions are invariant to the input normalization once theta is rescaled
    return k.theta_ * (X[keep].std(axis=0, ddof=1) / X.std(axis=0, ddof=1)) ** 2


def _design(d, n, seed):
    return qmc.LatinHypercube(d=d, seed=seed).random(n)


@pytest.mark.parametrize(("f", "d", "sd"), [(branin, 2, 5.0), (smooth3, 3, 0.1)])
def test_noise_estimate_within_25_percent_at_n60(f, d, sd):
    est = []
    for seed in range(5):
        X = _design(d, 60, seed)
        y = f(X) + np.random.default_rng(seed).normal(0.0, sd, 60)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", K.ThetaBoundWarning)
            k = Kriging(noise="estimate").fit(X, y)
        est.append(k.noise_)
        assert k.noise_ == pytest.approx(k.noise_ratio_ * k.sigma2_)
    # the median over five designs; single designs scatter by ~ sqrt(2 / n) ~ 20 %
    assert abs(np.median(est) / sd**2 - 1.0) < 0.25
    assert all(0.4 < e / sd**2 < 1.6 for e in est)
    # per design, the noise standard deviation is within 25 % of the truth (the variance
    # cannot be: even the sample variance of the 60 noise draws themselves misses 25 % in
    # about one design in six)
    assert all(abs(np.sqrt(e) / sd - 1.0) < 0.25 for e in est)


def test_default_still_interpolates_noiseless_data():
    X = _design(2, 30, 0)
    y = branin(X)
    k = Kriging().fit(X, y)
    assert k.noise_ == 0.0 and k.nugget_ < 1e-12
    np.testing.assert_allclose(k.predict(X), y, atol=1e-6 * np.ptp(y))


def test_include_noise_adds_the_noise_variance():
    X = _design(2, 40, 1)
    y = branin(X) + np.random.default_rng(1).normal(0, 5, 40)
    k = Kriging(noise="estimate").fit(X, y)
    Xt = np.random.default_rng(2).uniform(size=(30, 2))
    m0, s0 = k.predict(Xt, return_std=True)
    m1, s1 = k.predict(Xt, return_std=True, include_noise=True)
    np.testing.assert_array_equal(m0, m1)
    np.testing.assert_allclose(s1**2, s0**2 + k.noise_, rtol=1e-10)
    _, s2 = k.predict(Xt, return_std=True, include_noise=np.full(30, 4.0))
    np.testing.assert_allclose(s2**2, s0**2 + 4.0, rtol=1e-10)
    # noise smooths: the fit no longer passes through the data
    assert np.sqrt(np.mean((k.predict(X) - y) ** 2)) > 1.0


def test_closed_form_loo_with_noise_matches_refits():
    X = _design(2, 25, 3)
    y = branin(X) + np.random.default_rng(3).normal(0, 5, 25)
    k = Kriging(noise="estimate").fit(X, y)
    pred, std = k.loo_predict(return_std=True)
    nug = k.noise_ratio_ + k.nugget_  # the same R = Psi + (lambda + nugget) I, held fixed
    for i in range(25):
        keep = np.arange(25) != i
        ki = Kriging(theta0=_rescaled(k, X, keep), optimize=False, nugget=nug)
        ki.fit(X[keep], y[keep])
        mi, si = ki.predict(X[i : i + 1], return_std=True)
        assert mi[0] == pytest.approx(pred[i], rel=1e-7, abs=1e-7 * np.ptp(y))
        # Dubrule's variance holds sigma2 at the full fit's value; the refit re-estimates it
        var_obs = (si[0] ** 2 + ki.sigma2_ * nug) * k.sigma2_ / ki.sigma2_
        assert std[i] ** 2 == pytest.approx(var_obs, rel=1e-6)


def test_loo_std_noiseless_matches_refits():
    X = _design(3, 20, 4)
    y = smooth3(X)
    k = Kriging(poly=1).fit(X, y)
    pred, std = k.loo_predict(return_std=True)
    for i in (0, 7, 19):
        keep = np.arange(20) != i
        ki = Kriging(poly=1, theta0=_rescaled(k, X, keep), optimize=False, nugget=k.nugget_)
        ki.fit(X[keep], y[keep])
        mi, si = ki.predict(X[i : i + 1], return_std=True)
        assert mi[0] == pytest.approx(pred[i], rel=1e-6, abs=1e-8)
        assert std[i] ** 2 == pytest.approx(si[0] ** 2 * k.sigma2_ / ki.sigma2_, rel=1e-5)


@pytest.mark.parametrize("mode", ["ratio", "known"])
@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
def test_noise_gradient_matches_finite_differences(mode, corr):
    rng = np.random.default_rng(7)
    n, d = 35, 2
    Xn = rng.normal(size=(n, d))
    Y = (np.sin(Xn @ [1.0, -0.6]) + 0.1 * rng.normal(size=n))[:, None]
    Y = (Y - Y.mean()) / Y.std()
    F = K._gp.trend_matrix(Xn, K.trend_powers(1, d))
    base = np.ones(n) if mode == "ratio" else 0.02 * (1 + rng.uniform(size=n))
    noise = K._gp.Noise(mode, base, 1e-8, 1e3, 0.1)
    theta, eta = np.array([0.4, 0.7]), np.log(0.05 if mode == "ratio" else 0.8)
    fit = K._gp.fit_at(theta, Xn, F, Y, corr, [1e-10], False, None, noise, eta)
    g = K._gp.gradient(fit, theta, Xn, corr)
    h = 1e-6

    def ll(lt, le):
        return K._gp.fit_at(np.exp(lt), Xn, F, Y, corr, [1e-10], False, None, noise, le).loglik

    fd = []
    for k in range(d):
        e = np.zeros(d)
        e[k] = h
        fd.append((ll(np.log(theta) + e, eta) - ll(np.log(theta) - e, eta)) / (2 * h))
    fd.append((ll(np.log(theta), eta + h) - ll(np.log(theta), eta - h)) / (2 * h))
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_known_heteroscedastic_noise():
    X = _design(2, 50, 5)
    rng = np.random.default_rng(5)
    var = np.where(X[:, 0] < 0.5, 1.0, 100.0)
    y = branin(X) + rng.normal(0, np.sqrt(var))
    k = Kriging(noise=var).fit(X, y)
    np.testing.assert_array_equal(k.noise_, var)
    # the quiet half is followed closely, the noisy half smoothed
    res = np.abs(k.predict(X) - y)
    assert np.median(res[var == 1.0]) < np.median(res[var == 100.0])
    Xt = np.random.default_rng(6).uniform(size=(5, 2))
    with pytest.raises(ValueError, match="include_noise"):
        k.predict(Xt, return_std=True, include_noise=True)
    _, s = k.predict(Xt, return_std=True, include_noise=np.full(5, 2.0))
    assert np.all(np.isfinite(s))
    # a known homoscedastic variance equal to the estimate reproduces the estimated model
    # (with either likelihood; the default "auto" is the restricted one with an estimate)
    y2 = branin(X) + rng.normal(0, 5, 50)
    for lik, used in (("auto", "reml"), ("ml", "ml")):
        ke = Kriging(noise="estimate", likelihood=lik).fit(X, y2)
        assert ke.likelihood_ == used
        kk = Kriging(noise=ke.noise_, theta0=ke.theta_, optimize=False, likelihood=used)
        kk.fit(X, y2)
        assert kk.sigma2_ == pytest.approx(ke.sigma2_, rel=1e-3)
        np.testing.assert_allclose(kk.predict(Xt), ke.predict(Xt), rtol=1e-4, atol=1e-3)


def test_duplicated_sites_allowed_with_noise():
    X = _design(2, 30, 8)
    X = np.vstack([X, X[:5]])
    y = branin(X) + np.random.default_rng(8).normal(0, 5, 35)
    with pytest.raises(ValueError, match="duplicated"):
        Kriging().fit(X, y)
    k = Kriging(noise="estimate").fit(X, y)
    assert np.all(np.isfinite(k.loo_predict()))


def test_std_calibration_scales_std_only():
    X = _design(2, 15, 1)
    y = branin(X)
    Xt = np.random.default_rng(0).uniform(size=(500, 2))
    k0 = Kriging().fit(X, y)
    for how in ("loo", "cv"):
        k = Kriging(std_calibration=how).fit(X, y)
        assert k.std_scale_ >= 1.0 and k0.std_scale_ == 1.0
        m0, s0 = k0.predict(Xt, return_std=True)
        m, s = k.predict(Xt, return_std=True)
        np.testing.assert_array_equal(m, m0)
        np.testing.assert_allclose(s, s0 * k.std_scale_, rtol=1e-12)
    # on this small design the plain 95 % interval covers too little; cv widens it
    kc = Kriging(std_calibration="cv").fit(X, y)
    err = np.abs(branin(Xt) - m0)
    cover0 = np.mean(err <= 1.96 * s0)
    cover = np.mean(err <= 1.96 * kc.predict(Xt, return_std=True)[1])
    assert cover > cover0 and kc.std_scale_ > 1.2


def test_std_scale_is_the_rms_of_held_out_z_times_the_t_factor():
    # "loo": the scale is computed from the closed-form LOO residuals of the same fit,
    # so it can be checked exactly against the uncalibrated model's LOO z-scores
    X = _design(2, 12, 3)
    y = branin(X)
    plain = Kriging().fit(X, y)
    pred, std = plain.loo_predict(return_std=True)
    rms = np.sqrt(np.mean(((y - pred) / std) ** 2))
    k = Kriging(std_calibration="loo").fit(X, y)
    assert k.std_scale_ == pytest.approx(max(1.0, rms) * np.sqrt(12 / 10), rel=1e-10)
    # the factor is the std of Student's t with n degrees of freedom
    from scipy.stats import t

    for n in (3, 10, 40):
        assert K.student_t_factor(n) == pytest.approx(t(n).std(), rel=1e-12)
    assert 1.0 < K.student_t_factor(1000) < 1.0011


@pytest.mark.parametrize(
    ("how", "n", "poly", "match"),
    [("loo", 2, 0, "at least 3 samples"), ("cv", 7, 2, "trend terms of poly=2")],
)
def test_std_calibration_needs_enough_samples(how, n, poly, match):
    X = _design(2, n, 0)
    with pytest.raises(ValueError, match=match):
        Kriging(std_calibration=how, poly=poly).fit(X, branin(X))


@pytest.mark.parametrize(
    ("noise", "match"),
    [("guess", "'estimate'"), (-1.0, ">= 0"), (np.ones(3), "one variance per sample")],
)
def test_bad_noise(noise, match):
    X = _design(2, 10, 0)
    with pytest.raises(ValueError, match=match):
        Kriging(noise=noise).fit(X, branin(X))


def test_known_noise_needs_one_output():
    X = _design(2, 10, 0)
    Y = np.column_stack([branin(X), X[:, 0]])
    with pytest.raises(ValueError, match="one output"):
        Kriging(noise=1.0).fit(X, Y)
    k = Kriging(noise="estimate").fit(X, Y)
    assert k.noise_.shape == (2,)


# ---------------------------------------------------------------- co-Kriging, POD, report
def _forrester(x):
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def test_cokriging_loo_std_and_noise():
    from romkit import CoKriging

    rng = np.random.default_rng(0)
    Xc, Xe = rng.uniform(0, 1, (30, 1)), rng.uniform(0, 1, (9, 1))
    yc = 0.5 * _forrester(Xc[:, 0]) + 10 * (Xc[:, 0] - 0.5) - 5
    ye = _forrester(Xe[:, 0])
    ck = CoKriging(rho="mle").fit(Xc, yc, Xe, ye)  # the recursive composition
    pred, std = ck.loo_predict(return_std=True)
    np.testing.assert_array_equal(pred, ck.loo_predict())
    # the difference level's LOO std combined with the cheap level's std at X_exp
    _, sd = ck.diff_model_.loo_predict(return_std=True)
    _, sc = ck.cheap_model_.predict(Xe, return_std=True)
    np.testing.assert_allclose(std, np.sqrt((ck.rho_ * sc) ** 2 + sd**2), rtol=1e-12)
    # noise on both levels: the cheap level (30 points) estimates its variance
    ckn = CoKriging(noise="estimate").fit(
        Xc, yc + rng.normal(0, 0.3, 30), Xe, ye + rng.normal(0, 0.3, 9)
    )
    assert 0.5 < ckn.cheap_model_.noise_ / 0.09 < 1.5
    assert ckn.diff_model_.noise_ > 0
    with pytest.raises(ValueError, match="pair"):
        CoKriging(noise=("estimate", None, None)).fit(Xc, yc, Xe, ye)


def test_pod_field_std_from_modal_std():
    from romkit import PODSurrogate

    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (25, 2))
    a = np.linspace(0.2, 2.0, 12)
    P = np.sin(X[:, :1] * a) + X[:, 1:] * a
    ps = PODSurrogate(mode_groups=1).fit(X, P)
    Xt = rng.uniform(-1, 1, (7, 2))
    fields, std = ps.predict(Xt, return_std=True)
    np.testing.assert_allclose(fields, ps.predict(Xt), rtol=1e-12, atol=1e-12)
    # independent modes: var = sum_k phi_k^2 s_k^2, checked against the explicit basis
    A, S = ps.regressor_.predict(Xt, return_std=True)
    k = ps.n_modes_regressed_
    Phi = ps.basis_.inverse_transform(np.eye(ps.basis_.n_components_)[:k]) - (
        ps.basis_.inverse_transform(np.zeros((1, ps.basis_.n_components_)))
    )
    np.testing.assert_allclose(std**2, (S**2) @ (Phi**2), rtol=1e-10)
    loo, loo_std = ps.loo_predict(return_std=True)
    np.testing.assert_allclose(loo, ps.loo_predict(), rtol=1e-12, atol=1e-12)
    assert loo_std.shape == P.shape and np.all(loo_std > 0)


def test_calibration_report():
    from romkit.validation import calibration_report, interval_coverage

    cov = interval_coverage([0.0, 1.0, 3.0, -0.5], [0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0])
    assert cov["coverage_50"] == 0.5  # |z| <= 0.674: 0 and 0.5
    assert cov["coverage_95"] == 0.75 and cov["n"] == 4
    assert cov["rms_z"] == pytest.approx(np.sqrt((1 + 9 + 0.25) / 4))
    X = _design(2, 20, 2)
    k = Kriging().fit(X, branin(X))
    Xt = np.random.default_rng(3).uniform(size=(300, 2))
    rep = calibration_report(k, Xt, branin(Xt))
    assert list(rep.index) == ["loo", "test"]
    pred, std = k.loo_predict(return_std=True)
    z = np.abs(branin(X) - pred) / std
    assert rep.loc["loo", "coverage_90"] == pytest.approx(np.mean(z <= 1.6448536269514722))
    with pytest.raises(ValueError, match="same shape"):
        interval_coverage([1.0, 2.0], [1.0], [1.0])
    with pytest.raises(ValueError, match="together"):
        calibration_report(k, Xt)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_pod_noise_per_mode_group():
    from romkit import PODSurrogate

    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (30, 2))
    a = np.linspace(0.2, 2.0, 8)
    P = np.sin(X[:, :1] * a) + X[:, 1:] * a + 0.5 * np.cos(2 * X[:, :1]) * a**2
    ps0 = PODSurrogate().fit(X, P)
    assert np.all(ps0.regressor_.noise_ == 0.0)
    ps = PODSurrogate(regressor=Kriging(noise="estimate"), mode_groups=3)
    ps.fit(X, P + rng.normal(0, 0.05, P.shape))
    groups = ps.mode_groups_
    assert len(groups) > 1
    noise = ps.regressor_.noise_
    assert noise.shape == (ps.n_modes_regressed_,) and np.all(noise > 0)
    # each group has its own estimate (one noise ratio per group's Kriging)
    ratios = [e.noise_ratio_ for e in ps.regressor_.estimators_]
    assert len(set(np.round(np.log10(ratios), 3))) == len(ratios)


@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
def test_likelihood_step_holds_at_most_three_nxn_arrays(corr, monkeypatch):
    import tracemalloc

    # row blocks of 32 keep matern52's and exp's block temporaries small beside n x n at n = 600
    monkeypatch.setattr(K._gp, "_ROWS", 32)
    n, d = 600, 3
    rng = np.random.default_rng(0)
    Xn = rng.normal(size=(n, d))
    Y = np.sin(Xn).sum(axis=1, keepdims=True)
    F = K._gp.trend_matrix(Xn, K.trend_powers(2, d))
    theta = np.full(d, 0.3)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    fit = K._gp.fit_at(theta, Xn, F, Y, corr, K._gp.nugget_ladder(n, None))
    K._gp.gradient(fit, theta, Xn, corr, overwrite=True)
    del fit
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    assert peak <= 3.3 * 8 * n * n  # three n x n arrays plus row blocks and n x p work

import warnings

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import romkit._kriging as K
from romkit import Kriging


def _smooth(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


@pytest.fixture(scope="module")
def data2d():
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (30, 2))
    Y = np.column_stack([_smooth(X), X[:, 0] ** 2 - np.sin(2 * X[:, 1]), np.exp(0.3 * X[:, 1])])
    return X, Y


# ---------------------------------------------------------------- accuracy
def test_cubic_trend_reproduces_cubic_exactly():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 3, (25, 2)) * [1.0, 10.0]

    def cubic(X):
        a, b = X[:, 0], X[:, 1] / 10
        return 1 + 2 * a - b + 0.5 * a * b + a**3 - 2 * a * a * b + 0.7 * b**3

    k = Kriging(poly=3).fit(X, cubic(X))
    assert k.n_trend_terms_ == K.n_trend_terms(3, 2) == 10
    Xt = rng.uniform(-2, 4, (200, 2)) * [1.0, 10.0]  # includes extrapolation
    np.testing.assert_allclose(k.predict(Xt), cubic(Xt), rtol=1e-8, atol=1e-8)
    # a quadratic trend cannot reproduce it away from the data
    k2 = Kriging(poly=2).fit(X, cubic(X))
    assert np.max(np.abs(k2.predict(Xt) - cubic(Xt))) > 1e-3


def test_trend_powers_are_all_monomials():
    P = K.trend_powers(3, 3)
    assert P.shape == (20, 3)
    assert len({tuple(r) for r in P}) == 20
    assert P.sum(axis=1).max() == 3 and P.sum(axis=1).min() == 0


@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
@pytest.mark.parametrize("poly", [0, 2])
def test_closed_form_loo_equals_refit(data2d, corr, poly):
    X, Y = data2d
    y = Y[:, 1]
    theta = np.array([0.8, 1.7])
    kw = dict(poly=poly, corr=corr, theta0=theta, optimize=False, normalize=False, nugget=1e-10)
    loo = Kriging(**kw).fit(X, y).loo_predict()
    brute = np.empty(len(y))
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        brute[i] = Kriging(**kw).fit(X[keep], y[keep]).predict(X[i : i + 1])[0]
    np.testing.assert_allclose(loo, brute, rtol=1e-8, atol=1e-8 * np.ptp(y))


def test_closed_form_loo_with_normalization_and_multi_output(data2d):
    X, Y = data2d
    theta = np.array([0.5, 1.1])
    k = Kriging(poly=1, theta0=theta, optimize=False, nugget=1e-10).fit(X, Y)
    loo = k.loo_predict()
    assert loo.shape == Y.shape
    sd = X.std(axis=0, ddof=1)
    for i in [0, 7, 29]:
        keep = np.arange(len(X)) != i
        # predictions are invariant to the affine normalization once theta is rescaled
        th_i = theta * (X[keep].std(axis=0, ddof=1) / sd) ** 2
        ki = Kriging(poly=1, theta0=th_i, optimize=False, nugget=1e-10).fit(X[keep], Y[keep])
        np.testing.assert_allclose(loo[i], ki.predict(X[i : i + 1])[0], rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("output_variance", ["pooled", "separate"])
def test_multi_output_equals_separate_fits(data2d, output_variance):
    X, Y = data2d
    kw = dict(poly=2, theta0=[0.6, 1.4], optimize=False)
    km = Kriging(output_variance=output_variance, **kw).fit(X, Y)
    Xt = np.random.default_rng(2).uniform(-2, 2, (40, 2))
    mean, std = km.predict(Xt, return_std=True)
    loo = km.loo_predict()
    assert mean.shape == std.shape == (40, 3)
    assert km.beta_.shape == (6, 3) and km.sigma2_.shape == (3,)
    total, s2n = 0.0, []
    for j in range(Y.shape[1]):
        kj = Kriging(**kw).fit(X, Y[:, j])
        mj, sj = kj.predict(Xt, return_std=True)
        np.testing.assert_allclose(mean[:, j], mj, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(std[:, j], sj, rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(loo[:, j], kj.loo_predict(), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(km.beta_[:, j], kj.beta_, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(km.sigma2_[j], kj.sigma2_, rtol=1e-10)
        assert np.ndim(kj.sigma2_) == 0 and kj.beta_.shape == (6,)
        total += kj.log_likelihood_
        s2n.append(kj.sigma2_ / Y[:, j].var(ddof=1))
    n, m = Y.shape
    if output_variance == "separate":
        # the joint objective is the sum of the per-output concentrated log-likelihoods
        np.testing.assert_allclose(km.log_likelihood_, total, rtol=1e-10)
    else:
        # one common variance (the mean of the normalized ones), as DACE
        s2n = np.array(s2n)
        pooled = total + 0.5 * n * np.sum(np.log(s2n)) - 0.5 * n * m * np.log(s2n.mean())
        np.testing.assert_allclose(km.log_likelihood_, pooled, rtol=1e-10)
        assert km.log_likelihood_ < total  # pooling is a restriction of the separate model


@pytest.mark.parametrize("pooled", [False, True])
@pytest.mark.parametrize("corr", ["gauss", "matern52", "exp"])
def test_gradient_matches_finite_differences(corr, pooled):
    rng = np.random.default_rng(3)
    n, d = 40, 3
    Xn = rng.normal(size=(n, d))
    Y = np.column_stack([np.sin(Xn @ [1.0, 0.5, -0.3]), Xn[:, 0] * Xn[:, 2]])
    Y = (Y - Y.mean(0)) / Y.std(0)
    F = K._gp.trend_matrix(Xn, K.trend_powers(1, d))
    ladder = [1e-10]
    theta = np.array([0.3, 0.9, 0.1]) if corr != "exp" else np.array([0.2, 0.5, 0.1])
    Y = Y * [1.0, 0.2]  # unequal variances, so pooled and separate differ
    fit = K._gp.fit_at(theta, Xn, F, Y, corr, ladder, pooled)
    g = K._gp.gradient(fit, theta, Xn, corr)
    h = 1e-6
    fd = np.empty(d)
    for k in range(d):
        e = np.zeros(d)
        e[k] = h
        lp = K._gp.fit_at(theta * np.exp(e), Xn, F, Y, corr, ladder, pooled).loglik
        lm = K._gp.fit_at(theta * np.exp(-e), Xn, F, Y, corr, ladder, pooled).loglik
        fd[k] = (lp - lm) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_optimization_improves_likelihood_and_is_deterministic(data2d):
    X, Y = data2d
    y = Y[:, 0]
    k = Kriging(poly=1, theta0=0.05, n_starts=3).fit(X, y)
    k0 = Kriging(poly=1, theta0=0.05, optimize=False).fit(X, y)
    assert k.log_likelihood_ > k0.log_likelihood_ + 1.0
    assert len(k.optimization_runs_) == 3
    best = max(r.log_likelihood for r in k.optimization_runs_)
    np.testing.assert_allclose(k.log_likelihood_, best, rtol=1e-10)
    k2 = Kriging(poly=1, theta0=0.05, n_starts=3).fit(X, y)
    np.testing.assert_array_equal(k.theta_, k2.theta_)
    # the optimum is a stationary point of the likelihood (interior) or on the bounds
    lo, hi = 1e-3, 1e2
    inside = (k.theta_ > lo * 1.01) & (k.theta_ < hi / 0.99)
    assert inside.any()


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IllConditionedWarning")  # start scan
def test_default_start_scan_beats_every_isotropic_theta():
    rng = np.random.default_rng(9)
    X = rng.uniform(-2, 2, (60, 4))
    y = _smooth(X)
    k = Kriging(poly=2, n_starts=1).fit(X, y)
    lo, hi = Kriging().theta_bounds
    for g in np.exp(np.linspace(np.log(lo), np.log(hi), K._gp.n_scan(lo, hi))):
        kg = Kriging(poly=2, theta0=g, optimize=False).fit(X, y)
        assert k.log_likelihood_ >= kg.log_likelihood_ - 1e-9


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_theta_bounds_are_respected(data2d):
    X, Y = data2d
    k = Kriging(theta_bounds=(1.0, 200.0)).fit(X, Y[:, 2])
    assert np.all(k.theta_ >= 1.0 - 1e-12) and np.all(k.theta_ <= 200.0 + 1e-9)
    k = Kriging(theta_bounds=([0.1, 2.0], [0.2, 3.0])).fit(X, Y[:, 0])
    assert 0.1 - 1e-12 <= k.theta_[0] <= 0.2 + 1e-12 and 2.0 - 1e-12 <= k.theta_[1] <= 3.0 + 1e-9


def test_std_vanishes_at_training_points_and_grows_away(data2d):
    X, Y = data2d
    k = Kriging(poly=1, corr="matern52").fit(X, Y[:, 0])
    mean, std = k.predict(X, return_std=True)
    np.testing.assert_allclose(mean, Y[:, 0], atol=1e-6 * np.ptp(Y[:, 0]))
    assert std.max() < 1e-4 * np.sqrt(k.sigma2_)
    _, far = k.predict(np.array([[6.0, 6.0]]), return_std=True)
    assert far[0] > 0.5 * np.sqrt(k.sigma2_)


def test_beats_or_matches_smt_krg_on_small_case():
    smt_krg = pytest.importorskip("smt.surrogate_models").KRG
    rng = np.random.default_rng(4)
    X = rng.uniform(-2, 2, (40, 3))
    Xt = rng.uniform(-2, 2, (500, 3))
    y, yt = _smooth(X), _smooth(Xt)
    ours = np.sqrt(np.mean((Kriging(poly=2).fit(X, y).predict(Xt) - yt) ** 2))
    sm = smt_krg(poly="quadratic", corr="squar_exp", print_global=False, n_start=4)
    sm.set_training_values(X, y)
    sm.train()
    theirs = np.sqrt(np.mean((sm.predict_values(Xt).ravel() - yt) ** 2))
    assert ours <= 1.25 * theirs, (ours, theirs)
    assert ours < 0.15 * np.std(yt)


# ---------------------------------------------------------------- nugget
def test_nugget_escalation_warns_and_stays_finite(monkeypatch):
    # DACE's (10 + n) eps nugget already covers the rounding of a Gauss matrix, so simulate
    # a failed factorization below a threshold to exercise the escalation ladder
    rng = np.random.default_rng(5)
    X = rng.uniform(0, 1, (60, 2))
    y = np.sin(3 * X[:, 0]) + X[:, 1]
    real = K._gp.cholesky
    monkeypatch.setattr(K._gp, "cholesky", lambda P, nug: None if nug < 1e-9 else real(P, nug))
    with pytest.warns(K.IllConditionedWarning, match="nugget raised"):
        k = Kriging(theta0=0.5, optimize=False).fit(X, y)
    base = (10 + 60) * np.finfo(float).eps
    steps = np.log10(k.nugget_ / base)
    assert 1e-9 <= k.nugget_ < 1e-8 and np.isclose(steps, round(steps))
    pred, std = k.predict(X, return_std=True)
    assert np.all(np.isfinite(pred)) and np.all(np.isfinite(std))
    np.testing.assert_allclose(pred, y, atol=1e-5)
    assert np.all(np.isfinite(k.loo_predict()))
    # the optimizer sees the same escalated likelihood and still converges
    with pytest.warns(K.IllConditionedWarning):
        ko = Kriging().fit(X, y)
    assert ko.log_likelihood_ >= k.log_likelihood_


def test_too_small_fixed_nugget_raises():
    X = np.linspace(0, 1, 60)[:, None]
    y = np.sin(3 * X[:, 0])
    with pytest.raises(ValueError, match="`nugget`=0.0 is too small"):
        Kriging(theta0=1.0, optimize=False, nugget=0.0).fit(X, y)
    k = Kriging(theta0=1.0, optimize=False).fit(X, y)  # the default nugget is enough
    assert k.nugget_ == (10 + 60) * np.finfo(float).eps


def test_optimization_from_ill_conditioned_region_does_not_crash():
    rng = np.random.default_rng(6)
    X = rng.uniform(0, 1, (50, 2))
    y = X[:, 0] + 0.5 * X[:, 1]  # very smooth: the likelihood pushes theta to the lower bound
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", K.IllConditionedWarning)
        k = Kriging(poly=0, theta_bounds=(1e-6, 10.0)).fit(X, y)
    assert np.all(np.isfinite(k.predict(X)))
    np.testing.assert_allclose(k.predict(X), y, atol=1e-3)


def test_fixed_nugget_allows_duplicates():
    rng = np.random.default_rng(7)
    X = rng.uniform(0, 1, (20, 2))
    X = np.vstack([X, X[:3]])
    y = np.sin(3 * X[:, 0]) + X[:, 1] + 0.01 * rng.normal(size=len(X))
    k = Kriging(nugget=1e-3).fit(X, y)
    assert k.nugget_ == 1e-3
    assert np.all(np.isfinite(k.predict(X)))


# ---------------------------------------------------------------- bad input
def _ok():
    rng = np.random.default_rng(8)
    X = rng.uniform(size=(12, 2))
    return X, X[:, 0] + np.sin(X[:, 1])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_input_raises(bad):
    X, y = _ok()
    Xb = X.copy()
    Xb[3, 1] = bad
    with pytest.raises(ValueError, match="X"):
        Kriging().fit(Xb, y)
    yb = y.copy()
    yb[2] = bad
    with pytest.raises(ValueError, match="y"):
        Kriging().fit(X, yb)
    k = Kriging().fit(X, y)
    with pytest.raises(ValueError, match="X"):
        k.predict(Xb)


def test_bad_shapes_raise():
    X, y = _ok()
    with pytest.raises(ValueError, match=r"`y` must have one row per row of `X`; got 11 rows"):
        Kriging().fit(X, y[:-1])
    with pytest.raises(ValueError, match=r"`y` must have one row per row of `X`; got 12 rows"):
        Kriging().fit(X[:-1], y.reshape(-1, 1))
    with pytest.raises(ValueError, match="`X` must be 2-D"):
        Kriging().fit(X[:, :, None], y)
    with pytest.raises(ValueError, match="2D array"):
        Kriging().fit(X[:, 0], y)
    with pytest.raises(ValueError, match="X has 3 features"):
        Kriging().fit(X, y).predict(np.ones((2, 3)))


def test_strings_in_inputs_name_the_argument():
    # issue 14 sec. 3: numpy's "could not convert string to float" named no argument
    X, y = _ok()
    Xs = X.astype(object)
    Xs[3, 1] = "a"
    with pytest.raises(ValueError, match=r"`X` must be a numeric array; could not convert.*'a'"):
        Kriging().fit(Xs, y)
    ys = y.astype(object)
    ys[2] = "b"
    with pytest.raises(ValueError, match=r"`y` must be a numeric array; could not convert.*'b'"):
        Kriging().fit(X, ys)
    k = Kriging().fit(X, y)
    with pytest.raises(ValueError, match="`X` must be a numeric array"):
        k.predict([["0.1", "x"]])
    # numeric strings and object arrays of numbers still convert, as in scikit-learn
    np.testing.assert_allclose(k.predict(X.astype(str)[:3]), k.predict(X[:3]))


def test_random_state_seed_generator_and_randomstate_are_accepted():
    X, y = _ok()
    a = Kriging(random_state=5).fit(X, y)
    b = Kriging(random_state=np.random.RandomState(5)).fit(X, y)
    np.testing.assert_array_equal(a.theta_, b.theta_)  # a seed is a RandomState seed
    c = Kriging(random_state=np.random.default_rng(5)).fit(X, y)
    assert len(c.optimization_runs_) == 3
    assert np.all(np.isfinite(c.predict(X)))


def test_too_few_samples_duplicates_constant_output_raise():
    X, y = _ok()
    with pytest.raises(ValueError, match=r"`X` has 10 samples but poly=3 with 2 features has 10"):
        Kriging(poly=3).fit(X[:10], y[:10])
    Xd = X.copy()
    Xd[5] = Xd[1]
    with pytest.raises(ValueError, match=r"`X` has duplicated sites \(first occ.* rows \[1\]"):
        Kriging().fit(Xd, y)
    # a constant output column is predicted as that constant (see test_bad_inputs.py)
    Y = np.column_stack([y, np.full(12, 3.0)])
    assert np.all(Kriging().fit(X, Y).predict(X[:3])[:, 1] == 3.0)
    Xc = np.column_stack([X, np.ones(12)])
    with pytest.raises(ValueError, match="`X` makes the poly=1 trend matrix rank deficient"):
        Kriging(poly=1).fit(Xc, y)
    # ordinary Kriging ignores a constant input column
    assert np.all(np.isfinite(Kriging().fit(Xc, y).predict(Xc)))


@pytest.mark.parametrize("scale", [1e-300, 1e-160, 1e150])
def test_normalization_is_scale_free_at_extreme_magnitudes(data2d, scale):
    # X.std()/y.std() underflow to 0 or overflow to inf at these magnitudes; the fit
    # then gave constant or NaN predictions (or a bogus singular-matrix error)
    X, Y = data2d
    kw = dict(poly=1, theta0=[0.5, 1.1], optimize=False)
    ref = Kriging(**kw).fit(X, Y).predict(X[:5] + 0.1)
    k = Kriging(**kw).fit(X * scale, Y * scale)
    np.testing.assert_allclose(k.predict((X[:5] + 0.1) * scale) / scale, ref, rtol=1e-9)
    np.testing.assert_allclose(
        k.loo_predict() / scale, Kriging(**kw).fit(X, Y).loo_predict(), rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize(
    ("params", "match"),
    [
        (dict(poly=4), "`poly` parameter of Kriging must be an int in the range"),
        (dict(poly=1.0), "`poly`"),
        (dict(corr="cubic"), "`corr` parameter of Kriging must be a str among"),
        (dict(n_starts=0), "`n_starts`"),
        (dict(theta_bounds=(2.0, 1.0)), "`theta_bounds`"),
        (dict(theta_bounds=1.0), "`theta_bounds`"),
        (dict(theta0=[1.0, 2.0, 3.0]), "`theta0`"),
        (dict(theta0=-1.0), "`theta0`"),
        (dict(optimize=False), "`theta0`"),
        (dict(optimize="no", theta0=1.0), "`optimize`"),
        (dict(normalize=None), "`normalize`"),
        (dict(nugget=-1.0), "`nugget`"),
        (dict(nugget="1e-6"), "`nugget`"),
        (dict(output_variance="mean"), "`output_variance`"),
        # issue 14 sec. 3: numpy's SeedSequence error named no argument
        (dict(random_state=1.5), r"`random_state` parameter of Kriging .*got 1\.5"),
        (dict(random_state=-1), "`random_state`"),
        (dict(random_state="0"), "`random_state`"),
    ],
)
def test_bad_parameters_raise(params, match):
    X, y = _ok()
    with pytest.raises(ValueError, match=match):
        Kriging(**params).fit(X, y)


def test_unfitted_raises():
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        Kriging().predict(np.ones((2, 2)))
    with pytest.raises(NotFittedError):
        Kriging().loo_predict()


# ---------------------------------------------------------------- sklearn
@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
@parametrize_with_checks([Kriging()], expected_failed_checks=lambda est: K.EXPECTED_FAILED_CHECKS)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


# ---------------------------------------------------------------- GP core
@pytest.mark.parametrize("corr", ["gauss", "exp"])
def test_gradient_with_extra_trend_column_matches_finite_differences(corr):
    # rho as a per-output GLS trend column (co-Kriging "mle"): the envelope theorem keeps the
    # analytic gradient exact although rho and beta move with theta
    rng = np.random.default_rng(11)
    n, d = 35, 2
    Xn = rng.normal(size=(n, d))
    C = np.column_stack([np.sin(Xn[:, 0]), np.cos(Xn @ [0.5, 1.0])])
    Y = 1.7 * C + 0.3 * np.column_stack([Xn[:, 1] ** 2, np.sin(2 * Xn[:, 0])])
    F = K._gp.trend_matrix(Xn, K.trend_powers(1, d))
    theta = np.array([0.4, 0.8])
    fit = K._gp.fit_at(theta, Xn, F, Y, corr, [1e-10], False, C)
    g = K._gp.gradient(fit, theta, Xn, corr)
    h = 1e-4  # the Gaussian matrix here is ill-conditioned: smaller steps are rounding noise
    fd = np.empty(d)
    for k in range(d):
        e = np.zeros(d)
        e[k] = h
        lp = K._gp.fit_at(theta * np.exp(e), Xn, F, Y, corr, [1e-10], False, C).loglik
        lm = K._gp.fit_at(theta * np.exp(-e), Xn, F, Y, corr, [1e-10], False, C).loglik
        fd[k] = (lp - lm) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())
    # rho is the GLS coefficient: refitting y - rho c with rho moved away lowers the likelihood
    for j in range(2):
        for step in (-0.05, 0.05):
            Yj = Y[:, [j]] - (fit.rho[j] + step) * C[:, [j]]
            ll = K._gp.fit_at(theta, Xn, F, Yj, corr, [1e-10]).loglik
            ll0 = K._gp.fit_at(theta, Xn, F, Y[:, [j]] - fit.rho[j] * C[:, [j]], corr, [1e-10])
            assert ll < ll0.loglik


def test_default_bounds_reach_very_smooth_functions_as_smt():
    # issue 15 sec. 5: with a 1e-3 lower bound theta ended on it for very smooth functions
    # (Sphere of smt.problems) and the hold-out error was ~10x SMT KRG's; at the new default
    # (1e-6, SMT's own bound) it matches SMT, and the old bound warns that theta is pinned
    problems = pytest.importorskip("smt.problems")
    smt_krg = pytest.importorskip("smt.surrogate_models").KRG
    from smt.sampling_methods import LHS

    prob = problems.Sphere(ndim=3)
    X = LHS(xlimits=prob.xlimits, seed=1)(36)
    Xt = LHS(xlimits=prob.xlimits, seed=2)(400)
    y, yt = prob(X)[:, 0], prob(Xt)[:, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", K.ThetaBoundWarning)
        ours = np.sqrt(np.mean((Kriging().fit(X, y).predict(Xt) - yt) ** 2))
    sm = smt_krg(poly="constant", corr="squar_exp", print_global=False)
    sm.set_training_values(X, y)
    sm.train()
    theirs = np.sqrt(np.mean((sm.predict_values(Xt)[:, 0] - yt) ** 2))
    assert ours <= 1.1 * theirs, (ours, theirs)
    with pytest.warns(K.ThetaBoundWarning, match="lower bound 0.001"):
        old = Kriging(theta_bounds=(1e-3, 1e2)).fit(X, y)
    assert np.sqrt(np.mean((old.predict(Xt) - yt) ** 2)) > 1.3 * ours


def test_theta_on_upper_bound_warns():
    rng = np.random.default_rng(12)
    X = rng.uniform(0, 1, (30, 1))
    y = np.sin(20 * X[:, 0])  # the default bounds give theta ~ 2.2
    with pytest.warns(K.ThetaBoundWarning, match="upper bound 0.5"):
        k = Kriging(theta_bounds=(1e-2, 0.5)).fit(X, y)
    assert k.theta_[0] == pytest.approx(0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", K.ThetaBoundWarning)
        Kriging().fit(X, y)  # interior optimum: silent


def test_unnormalized_inputs_of_large_units_warn():
    # issue 14 sec. 3: normalize=False with inputs in units of 1e6 gave a constant prediction
    # with every optimizer run "converged" and no warning (1e9 here: the lower theta bound
    # 1e-12 still correlates sites 1e6 apart)
    rng = np.random.default_rng(13)
    X = rng.uniform(0, 1, (40, 2)) * 1e9
    y = np.sin(3 * X[:, 0] / 1e9) + X[:, 1] / 1e9
    with pytest.warns(K.ThetaBoundWarning, match="no two training sites are correlated") as rec:
        Kriging(normalize=False).fit(X, y)
    assert "normalize=False" in str(rec[0].message) and "std per feature" in str(rec[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error", K.ThetaBoundWarning)
        k = Kriging().fit(X, y)  # normalized: fine, and no warning
    assert np.ptp(k.predict(X + 1e7)) > 0.5


def test_rounding_dominated_variance_warns_only_when_std_is_asked():
    # issue 14 sec. 3: n = 2000, d = 2, fixed small theta gave std exactly 0 at 14 % of new
    # sites without a word; n = 800 shows the same at lower cost
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (800, 2))
    y = np.sin(3 * X[:, 0]) + np.cos(2 * X[:, 1])
    Xt = rng.uniform(0, 1, (300, 2))
    k = Kriging(theta0=1e-3, optimize=False).fit(X, y)
    assert k.condition_number_ * np.finfo(float).eps > 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        k.predict(Xt)  # the mean is fine: no warning
    with pytest.warns(K.IllConditionedWarning, match="dominated by rounding") as rec:
        _, std = k.predict(Xt, return_std=True)
    assert np.any(std == 0) and "not training sites" in str(rec[0].message)
    # a well-conditioned model stays silent, also at its own training sites (std 0 is right)
    good = Kriging(theta0=30.0, optimize=False).fit(X[:200], y[:200])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        good.predict(np.vstack([Xt, X[:5]]), return_std=True)


def test_blas_threads_single_below_the_threshold():
    threadpoolctl = pytest.importorskip("threadpoolctl")

    def blas_threads_now():
        return [
            i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"
        ]

    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        if not blas_threads_now() or max(blas_threads_now()) < 2:
            pytest.skip("BLAS cannot run two threads here")
        with K._gp.blas_threads(K._gp.THREADED_MIN_SAMPLES - 1):
            assert max(blas_threads_now()) == 1
        with K._gp.blas_threads(K._gp.THREADED_MIN_SAMPLES):
            assert max(blas_threads_now()) == 2
        assert max(blas_threads_now()) == 2  # restored

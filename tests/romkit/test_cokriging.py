import warnings

import numpy as np
import pytest

from romkit import CoKriging, Kriging, MultiFidelityPOD, PODBasis, PODSurrogate
from romkit.exceptions import ThetaBoundWarning
from romkit.sampling import latin_hypercube
from romkit.validation import normalized_l2_error


def f_exp(x):
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def f_cheap(x):
    return 0.5 * f_exp(x) + 10 * (x - 0.5) - 5


XE = np.array([0.0, 0.4, 0.6, 1.0])[:, None]
XC = np.linspace(0, 1, 11)[:, None]
XT = np.linspace(0, 1, 101)[:, None]


def _fit_forrester(**kw):
    return CoKriging(**kw).fit(XC, f_cheap(XC[:, 0]), XE, f_exp(XE[:, 0]))


@pytest.mark.parametrize("mode", ["mle", "ls"])
def test_forrester_rho_and_rmse(mode):
    m = _fit_forrester(rho=mode)
    assert abs(m.rho_ - 2.0) < 0.1
    rmse = np.sqrt(np.mean((m.predict(XT) - f_exp(XT[:, 0])) ** 2))
    assert rmse <= 0.1, rmse
    # far better than Kriging of the 4 expensive points alone
    alone = Kriging().fit(XE, f_exp(XE[:, 0]))
    assert rmse < 0.1 * np.sqrt(np.mean((alone.predict(XT) - f_exp(XT[:, 0])) ** 2))
    assert isinstance(m.cheap_model_, Kriging) and isinstance(m.diff_model_, Kriging)


def test_fast_is_eq_2_35_and_2_36():
    m = _fit_forrester(rho="fast", poly_diff=1)
    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    # Eq. 2.35: cosine of the normalized cheap prediction at X_e and normalized y_e
    c = (m.cheap_model_.predict(XE) - yc.mean()) / yc.std(ddof=1)
    e = (ye - ye.mean()) / ye.std(ddof=1)
    rho = c @ e / (np.linalg.norm(c) * np.linalg.norm(e))
    assert m.rho_ == pytest.approx(rho, rel=1e-12)
    assert -1.0 <= m.rho_ <= 1.0  # a cosine: it cannot reach the true scale 2
    assert m.rho_raw_ == pytest.approx(rho * ye.std(ddof=1) / yc.std(ddof=1))
    # Eq. 2.36: the difference model is trained on e - rho c
    np.testing.assert_allclose(m.diff_model_.y_train_, e - rho * c, atol=1e-12)
    # dissertation settings: order-3 cheap trend, Gaussian, theta in [1, 200]
    assert m.cheap_model_.poly == 3 and m.cheap_model_.corr == "gauss"
    assert np.all((m.cheap_model_.theta_ >= 1) & (m.cheap_model_.theta_ <= 200))
    # predictions interpolate the expensive data
    np.testing.assert_allclose(m.predict(XE), ye, atol=1e-6)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_predict_std_and_loo_composition():
    m = _fit_forrester(rho="mle")
    mean, std = m.predict(XT, return_std=True)
    np.testing.assert_allclose(mean, m.predict(XT))
    assert std.shape == mean.shape and np.all(std >= 0)
    assert np.all(std[[0, 40, 60, 100]] < 1e-3)  # zero at the expensive sites
    loo = m.loo_predict()
    manual = m.rho_ * m.cheap_model_.predict(XE) + m.diff_model_.loo_predict()
    np.testing.assert_allclose(loo, manual)
    fast = _fit_forrester(rho="fast", poly_diff=0)
    yc = f_cheap(XC[:, 0])
    ye = f_exp(XE[:, 0])
    c = (fast.cheap_model_.predict(XE) - yc.mean()) / yc.std(ddof=1)
    manual = ye.mean() + ye.std(ddof=1) * (fast.rho_ * c + fast.diff_model_.loo_predict())
    np.testing.assert_allclose(fast.loo_predict(), manual)


def test_fixed_thetas_as_in_chapter_4():
    # the dissertation's Ch. 4 model fixed theta to 10 (cheap) and 20 (expensive layer)
    m = _fit_forrester(rho="fast", poly_diff=0, theta_cheap=10.0, theta_diff=20.0)
    np.testing.assert_allclose(m.cheap_model_.theta_, 10.0)
    np.testing.assert_allclose(m.diff_model_.theta_, 20.0)
    assert m.cheap_model_.optimization_runs_ == [] and m.diff_model_.optimization_runs_ == []
    # a fixed short correlation (theta 5) cannot carry the linear discrepancy: linear trend
    mle = _fit_forrester(rho="mle", theta_diff=5.0, poly_diff=1)
    np.testing.assert_allclose(mle.diff_model_.theta_, 5.0)
    assert abs(mle.rho_ - 2.0) < 0.1


def test_per_output_theta_equals_separate_fits():
    yc = np.column_stack([f_cheap(XC[:, 0]), np.sin(6 * XC[:, 0])])
    ye = np.column_stack([f_exp(XE[:, 0]), 2 * np.sin(6 * XE[:, 0]) + XE[:, 0]])
    both = CoKriging(rho="ls", shared_theta=False).fit(XC, yc, XE, ye)
    assert len(both.estimators_) == 2 and len(both.cheap_model_) == 2
    for j in range(2):
        one = CoKriging(rho="ls").fit(XC, yc[:, j], XE, ye[:, j])
        assert both.rho_[j] == pytest.approx(one.rho_)
        np.testing.assert_allclose(both.predict(XT)[:, j], one.predict(XT))
        np.testing.assert_allclose(both.loo_predict()[:, j], one.loo_predict())
    mean, std = both.predict(XT, return_std=True)
    assert mean.shape == std.shape == (101, 2)
    # f_e - 2 f_c and the second pair's difference are linear: the shared difference level
    # fits rounding residuals, its theta is decided by rounding and may end on a bound
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ThetaBoundWarning)
        assert CoKriging(rho="ls").fit(XC, yc, XE, ye).estimators_ is None
    with pytest.raises(ValueError, match="shared_theta"):
        CoKriging(rho="ls", shared_theta="no").fit(XC, yc, XE, ye)


def _field_problem():
    s = np.linspace(0, 1, 40)

    def fc(X):
        return np.sin(2 * np.pi * s + 5 * X[:, :1]) * (1 + X[:, 1:]) + np.sin(4 * X[:, 1:])

    def fe(X):
        return 1.8 * fc(X) + 0.5 * X[:, 1:] * np.cos(np.pi * s) + 0.3

    b = [[0, 1], [0, 1]]
    Xc = latin_hypercube(30, b, random_state=1)
    Xe = latin_hypercube(8, b, random_state=2)  # not nested in Xc
    Xt = latin_hypercube(60, b, random_state=3)
    return Xc, fc(Xc), Xe, fe(Xe), Xt, fe(Xt)


@pytest.mark.parametrize(
    ("mode", "kw", "factor"),
    [
        ("mle", {}, 0.1),
        ("ls", {}, 0.1),
        ("ls", {"shared_theta": False}, 0.1),
        ("fast", {"poly_diff": 1}, 0.7),
    ],
)
@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_multifidelity_field_beats_single_fidelity(mode, kw, factor):
    Xc, Pc, Xe, Pe, Xt, Pt = _field_problem()
    basis = PODBasis(energy=1 - 1e-10)
    L = np.vstack([np.full(Pe.shape[1], 1.0 / Pe.shape[1]), np.linspace(-1, 1, Pe.shape[1])])
    mf = MultiFidelityPOD(basis=basis, cokriging=CoKriging(rho=mode, **kw), functionals=L)
    mf.fit(Xc, Pc, Xe, Pe)
    err_mf = np.median(normalized_l2_error(Pt, mf.predict(Xt)))
    exp_only = PODSurrogate(basis=basis, regressor=Kriging(poly=1)).fit(Xe, Pe)
    cheap_only = PODSurrogate(basis=basis, regressor=Kriging(poly=1)).fit(Xc, Pc)
    err_e = np.median(normalized_l2_error(Pt, exp_only.predict(Xt)))
    err_c = np.median(normalized_l2_error(Pt, cheap_only.predict(Xt)))
    # the exact linear discrepancy makes mle/ls nearly exact; the cosine rho of "fast" is not a
    # scale factor, so it gains less (docs/reproduction.md, "What `"fast"` gets on Forrester")
    assert err_mf < factor * err_e and err_mf < factor * err_c, (err_mf, err_e, err_c)
    assert mf.cokriging_.n_outputs_ == mf.basis_.n_components_
    np.testing.assert_allclose(mf.predict_integrated(Xt), mf.predict(Xt) @ L.T)
    assert mf.loo_predict().shape == Pe.shape
    if mode != "fast":
        np.testing.assert_allclose(mf.cokriging_.rho_, 1.8, atol=0.01)


def test_bad_input():
    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    with pytest.raises(ValueError, match="output width"):
        CoKriging(rho="ls").fit(XC, np.column_stack([yc, yc]), XE, ye)
    with pytest.raises(ValueError, match="expensive points"):
        CoKriging(rho="fast").fit(XC, yc, XE, ye)  # poly_diff=3: 4 terms, 4 points
    with pytest.raises(ValueError, match="expensive points"):
        CoKriging(rho="mle", poly_diff=3).fit(XC, yc, XE, ye)
    with pytest.raises(ValueError, match="zero variance"):
        # symmetric cheap data: the cheap prediction is equal at 0.2 and 0.8
        CoKriging(rho="fast", poly_diff=0).fit(
            XC, (XC[:, 0] - 0.5) ** 2, np.array([[0.2], [0.8]]), np.array([1.0, 2.0])
        )
    with pytest.raises(ValueError, match="`rho` parameter of CoKriging"):
        CoKriging(rho="cosine").fit(XC, yc, XE, ye)
    with pytest.raises(ValueError, match="same number of columns"):
        CoKriging(rho="ls").fit(XC, yc, np.column_stack([XE, XE]), ye)
    with pytest.raises(ValueError, match="same number of rows"):
        CoKriging(rho="ls").fit(XC, yc, XE, ye[:-1])
    with pytest.raises(ValueError, match="`y_exp`"):
        CoKriging(rho="ls").fit(XC, yc, XE, np.full(4, np.nan))
    with pytest.raises(ValueError, match="constant"):
        CoKriging(rho="ls").fit(XC, yc, XE, np.ones(4))
    with pytest.raises(ValueError, match="same number of points"):
        MultiFidelityPOD().fit(XC, np.ones((11, 5)), XE, np.ones((4, 6)))
    m = _fit_forrester(rho="ls")
    with pytest.raises(ValueError, match="columns"):
        m.predict(np.zeros((3, 2)))


@pytest.mark.parametrize(
    ("params", "match"),
    [
        # issue 14 sec. 3: numpy's SeedSequence error named no argument
        (dict(random_state=1.5), r"`random_state` parameter of CoKriging .*got 1\.5"),
        (dict(random_state="1"), "`random_state` parameter of CoKriging"),
        (dict(n_starts=0), "`n_starts` parameter of CoKriging"),
        (dict(corr="cubic"), "`corr` parameter of CoKriging"),
        (dict(nugget=-1.0), "`nugget` parameter of CoKriging"),
        (dict(shared_theta="no"), "`shared_theta` parameter of CoKriging"),
    ],
)
def test_bad_hyperparameters_name_the_parameter(params, match):
    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    with pytest.raises(ValueError, match=match):
        CoKriging(**params).fit(XC, yc, XE, ye)


def test_strings_in_inputs_name_the_argument():
    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    args = {"X_cheap": XC, "y_cheap": yc, "X_exp": XE, "y_exp": ye}
    for name in args:
        bad = dict(args)
        bad[name] = np.asarray(args[name], dtype=object).copy()
        bad[name].flat[1] = "a"
        with pytest.raises(ValueError, match=rf"`{name}` must be numeric.*'a'"):
            CoKriging(rho="ls").fit(**bad)
    m = CoKriging(rho="ls").fit(**args)
    with pytest.raises(ValueError, match="`X` must be numeric"):
        m.predict([["a"]])
    P = np.column_stack([XE[:, 0], XE[:, 0] ** 2, np.sin(XE[:, 0])])
    Pc = np.column_stack([XC[:, 0], XC[:, 0] ** 2, np.sin(XC[:, 0])]).astype(object)
    Pc[2, 1] = "a"
    with pytest.raises(ValueError, match=r"`P_cheap` must be numeric.*'a'"):
        MultiFidelityPOD(cokriging=CoKriging(rho="ls")).fit(XC, Pc, XE, P)


def test_bad_trend_orders_and_unfitted_raise():
    from sklearn.exceptions import NotFittedError

    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    with pytest.raises(ValueError, match="`poly_diff` parameter of CoKriging"):
        CoKriging(rho="ls", poly_diff=4).fit(XC, yc, XE, ye)
    with pytest.raises(ValueError, match="`poly` parameter of CoKriging"):
        CoKriging(rho="ls", poly=True).fit(XC, yc, XE, ye)
    for est, calls in (
        (CoKriging(), ("predict", "loo_predict")),
        (MultiFidelityPOD(), ("predict", "predict_coefficients", "predict_integrated")),
    ):
        for name in calls:
            with pytest.raises(NotFittedError):
                getattr(est, name)(*([XT] if name != "loo_predict" else []))


def test_level_errors_name_cokriging_arguments():
    yc, ye = f_cheap(XC[:, 0]), f_exp(XE[:, 0])
    with pytest.raises(ValueError, match=r"cheap level: `X_cheap` has 3 samples but poly=3"):
        CoKriging(rho="fast", poly_diff=1).fit(XC[:3], yc[:3], XE, ye)
    # a constant cheap function is modelled (as a constant), but then rho is undefined
    with pytest.raises(ValueError, match=r"cheap prediction at `X_exp` has zero variance"):
        CoKriging(rho="ls").fit(XC, np.ones(11), XE, ye)
    with pytest.raises(ValueError, match=r"difference level: `X_exp` has duplicated"):
        CoKriging(rho="ls", poly_diff=0).fit(XC, yc, np.r_[XE, XE[:1]], np.r_[ye, ye[:1]])


def test_mle_rho_is_the_likelihood_optimum_of_the_difference_level():
    # rho enters the difference level of the shared GP core as a trend column: at the fitted
    # theta_d, refitting the difference Kriging on y_e - rho c for other rho lowers the likelihood
    m = _fit_forrester(rho="mle")
    c = m.cheap_model_.predict(XE)
    ye = f_exp(XE[:, 0])
    theta_d = m.diff_model_.theta_

    def loglik(rho):
        k = Kriging(poly=m.diff_model_.poly, theta0=theta_d, optimize=False)
        k.fit(XE, ye - rho * c)
        # the normalization by the std of the differences shifts the log-likelihood by
        # n log(std): undo it to compare different rho
        return k.log_likelihood_ - len(ye) * np.log(np.std(ye - rho * c, ddof=1))

    best = loglik(m.rho_)
    for step in (-1e-3, 1e-3, -0.1, 0.1):
        assert loglik(m.rho_ + step) < best

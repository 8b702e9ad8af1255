"""Multi-level co-Kriging and the joint likelihood of all levels (rho="joint")."""

import numpy as np
import pytest

import romkit
from romkit import CoKriging, MultiLevelCoKriging, _gp
from romkit import _mf_joint as J


def f_exp(x):
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def f_cheap(x):
    return 0.5 * f_exp(x) + 10 * (x - 0.5) - 5


def _three_levels(scale=2.0):
    """Level 1: Forrester's expensive function, level 0 its cheap form, level 2 scale x level 1."""
    X0 = np.linspace(0, 1, 21)[:, None]
    X1 = np.linspace(0.02, 0.98, 9)[:, None]  # not nested in X0
    X2 = np.array([[0.1], [0.45], [0.7], [0.9]])
    return [
        (X0, f_cheap(X0[:, 0])),
        (X1, f_exp(X1[:, 0])),
        (X2, scale * f_exp(X2[:, 0])),
    ]


XT = np.linspace(0, 1, 101)[:, None]


@pytest.mark.parametrize("rho", ["mle", "joint"])
def test_top_level_a_scaled_copy(rho):
    levels = _three_levels(2.0)
    m = MultiLevelCoKriging(rho=rho).fit(levels)
    assert m.n_levels_ == 3 and m.rho_.shape == (2,)
    assert m.rho_[1] == pytest.approx(2.0, abs=0.02)
    assert m.rho_[0] == pytest.approx(2.0, abs=0.1)  # f_e = 2 f_c + linear
    pred = m.predict(XT)
    truth = 2.0 * f_exp(XT[:, 0])
    rmse = np.sqrt(np.mean((pred - truth) ** 2)) / truth.std()
    assert rmse < 0.02, rmse
    # far better than a two-level model of the top level over level 0 alone
    two = CoKriging(rho="mle").fit(*levels[0], *levels[2])
    assert rmse < 0.5 * np.sqrt(np.mean((two.predict(XT) - truth) ** 2)) / truth.std()
    np.testing.assert_allclose(m.predict(levels[2][0]), levels[2][1], atol=1e-4 * truth.std())


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # small designs
def test_two_levels_recursive_is_cokriging():
    levels = _three_levels()[:2]
    for rho in ("mle", "ls", "fast"):
        kw = {"poly_diff": 1} if rho == "fast" else {}
        m = MultiLevelCoKriging(rho=rho, **kw).fit(levels)
        c = CoKriging(rho=rho, **kw).fit(*levels[0], *levels[1])
        np.testing.assert_allclose(m.predict(XT), c.predict(XT), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(m.rho_, [c.rho_raw_])
    mj = MultiLevelCoKriging(rho="joint").fit(levels)
    cj = CoKriging(rho="joint").fit(*levels[0], *levels[1])
    np.testing.assert_allclose(mj.predict(XT), cj.predict(XT), rtol=1e-10, atol=1e-10)


def test_recursive_loo_is_the_top_difference_level():
    levels = _three_levels()
    m = MultiLevelCoKriging(rho="mle").fit(levels)
    top, below = m.steps_[-1], m.steps_[-2]
    X2 = levels[2][0]
    manual = top.rho_ * below.predict(X2) + top.diff_model_.loo_predict()
    np.testing.assert_allclose(m.loo_predict(), manual, rtol=1e-12)
    loo, std = m.loo_predict(return_std=True)
    assert std.shape == loo.shape and np.all(std > 0)


def _refit_without(fit, levels, top_row):
    """The joint model refitted at fixed hyperparameters without one top-level site."""
    Xs = [X for X, _ in levels]
    Ys = [np.asarray(y, float).reshape(len(y), -1) for _, y in levels]
    keep = np.ones(len(Xs[-1]), bool)
    keep[top_row] = False
    Xs[-1], Ys[-1] = Xs[-1][keep], Ys[-1][keep]
    Xall = np.vstack(Xs)
    _, x_std = _gp.mean_std(Xall, unit_if_zero=True)
    theta = fit.theta * (x_std / fit.x_std) ** 2  # the same correlation in the new units
    rho_raw = fit.rho * fit.y_std[1:, 0] / fit.y_std[:-1, 0]
    var_raw = fit.lam * fit.y_std[:, 0] ** 2 / fit.y_std[0, 0] ** 2
    lo, hi = np.full(Xall.shape[1], 1e-12), np.full(Xall.shape[1], 1e6)
    return J.fit_joint(
        Xs, Ys, powers=fit.powers, corr=fit.corr, lo=lo, hi=hi, ladder=[fit.nugget],
        starts=[(theta, rho_raw, var_raw)], optimize=False,
    )  # fmt: skip


@pytest.mark.parametrize("n_levels", [2, 3])
def test_joint_loo_equals_refits(n_levels):
    levels = _three_levels()[-n_levels:] if n_levels == 2 else _three_levels()
    m = MultiLevelCoKriging(rho="joint").fit(levels)
    loo = m.loo_predict()
    X2 = levels[-1][0]
    for i in range(len(X2)):
        refit = _refit_without(m.joint_, levels, i)
        assert refit is not None
        np.testing.assert_allclose(
            J.predict(refit, X2[i : i + 1])[0, 0], loo[i], rtol=1e-6, atol=1e-6 * np.ptp(loo)
        )
    _, std = m.loo_predict(return_std=True)
    assert np.all(std > 0)


def test_joint_likelihood_gradient_and_improvement():
    levels = _three_levels()
    Xs = [X for X, _ in levels]
    Xall = np.vstack(Xs)
    x_mean, x_std = _gp.mean_std(Xall, unit_if_zero=True)
    Xn = (Xall - x_mean) / x_std
    level = np.concatenate([np.full(len(X), k) for k, X in enumerate(Xs)])
    Y = np.concatenate([(y - y.mean()) / y.std(ddof=1) for _, y in levels])[:, None]
    powers = [_gp.trend_powers(0, 1)] * 3
    I7 = np.eye(7)
    for corr in ("gauss", "matern52", "exp"):
        prob = J._Problem(Xn, level, Y, J.trend(Xn, level, powers), corr, [1e-10], 3)
        p = np.array([np.log(3.0), np.log(1.0), np.log(8.0), 1.7, 1.9, np.log(0.3), np.log(0.05)])
        g = prob.gradient(prob.fit(p, derivative=True))
        # central differences (the Gaussian correlation is ill-conditioned here)
        num = [(prob.fit(p + e)["loglik"] - prob.fit(p - e)["loglik"]) / 2e-5 for e in 1e-5 * I7]
        np.testing.assert_allclose(g, num, rtol=1e-3, atol=1e-4 * np.abs(num).max())
    # the joint optimum is at least as likely (a posteriori, with the discrepancy prior) as
    # the recursive fit it starts from
    rec = MultiLevelCoKriging(rho="mle").fit(levels)
    models = [rec.steps_[0].cheap_model_] + [s.diff_model_ for s in rec.steps_]
    theta = np.vstack([mm.theta_ * (x_std / mm._x_std) ** 2 for mm in models])
    var = np.array([float(mm.sigma2_) for mm in models])
    start = J.fit_joint(
        Xs, [y[:, None] for _, y in levels], powers=powers, corr="gauss",
        lo=np.full(1, 1e-6), hi=np.full(1, 1e2), ladder=_gp.nugget_ladder(len(Xall), None),
        starts=[(theta, rec.rho_, var)], optimize=False,
    )  # fmt: skip
    for prior in (None, 1.0):
        m = MultiLevelCoKriging(rho="joint", discrepancy_prior=prior).fit(levels)
        assert _log_posterior(m.joint_, prior) >= _log_posterior(start, prior) - 1e-8


def _log_posterior(fit, prior):
    p = np.concatenate([np.log(fit.theta).ravel(), fit.rho, np.log(fit.lam[1:])])
    return fit.loglik - (
        0.0 if prior is None else J.smoothness_penalty(p, *fit.theta.shape, prior)[0]
    )


def test_smoothness_penalty_value_and_gradient():
    rng = np.random.default_rng(3)
    L, d = 3, 2
    p = np.concatenate([rng.normal(size=L * d), [0.8, 1.1], [-1.0, -2.0]])
    val, g = J.smoothness_penalty(p, L, d, 0.7)
    lt = p[: L * d].reshape(L, d)
    expect = sum(max(0.0, lt[k, j] - lt[k - 1, j]) ** 2 for k in (1, 2) for j in range(d))
    assert val == pytest.approx(expect / (2 * 0.7**2))
    num = [
        (J.smoothness_penalty(p + e, L, d, 0.7)[0] - J.smoothness_penalty(p - e, L, d, 0.7)[0])
        / 2e-6
        for e in 1e-6 * np.eye(len(p))
    ]
    np.testing.assert_allclose(g, num, atol=1e-6)
    assert np.all(g[L * d :] == 0)
    smooth = np.concatenate([[0.0, 0.0, -1.0, -3.0, -2.0, -5.0], [1.0, 1.0], [0.0, 0.0]])
    assert J.smoothness_penalty(smooth, L, d, 1.0)[0] == 0.0  # smoother levels cost nothing


def _park(X, cheap=False):
    x1, x2, x3, x4 = X.T
    f = x1 / 2 * (np.sqrt(1 + (x2 + x3**2) * x4 / x1**2) - 1) + (x1 + 3 * x4) * np.exp(
        1 + np.sin(x3)
    )
    return (1 + np.sin(x1) / 10) * f - 2 * x1 + x2**2 + x3**2 + 0.5 if cheap else f


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # small designs
@pytest.mark.filterwarnings("ignore::romkit.exceptions.IllConditionedWarning")  # 5 points
def test_discrepancy_prior_keeps_the_discrepancy_smooth():
    """Park (4 inputs), 30 cheap / 5 expensive points, non-nested: the likelihood alone gives
    the difference level a correlation far shorter than the cheap level's along one input;
    the prior keeps it within a few e-folds, and is inactive where the data agree."""
    from romkit.sampling import latin_hypercube

    bounds = [[0.01, 1.0]] * 4
    Xc = latin_hypercube(30, bounds, random_state=200)
    Xe = latin_hypercube(5, bounds, random_state=100)
    yc, ye = _park(Xc, cheap=True), _park(Xe)
    ml = CoKriging(discrepancy_prior=None).fit(Xc, yc, Xe, ye).joint_
    mp = CoKriging().fit(Xc, yc, Xe, ye).joint_
    ratio = lambda f: np.max(np.log(f.theta[1] / f.theta[0]))  # noqa: E731
    assert ratio(ml) > 3.0
    assert ratio(mp) < ratio(ml) - 1.0
    assert ml.loglik >= mp.loglik - 1e-8  # the prior costs likelihood, never gains it
    with pytest.raises(ValueError, match="discrepancy_prior"):
        CoKriging(discrepancy_prior=-1.0).fit(Xc, yc, Xe, ye)


def test_joint_cokriging_forrester_and_std():
    Xc = np.linspace(0, 1, 11)[:, None]
    Xe = np.array([0.0, 0.4, 0.6, 1.0])[:, None]
    m = CoKriging(rho="joint").fit(Xc, f_cheap(Xc[:, 0]), Xe, f_exp(Xe[:, 0]))
    assert m.rho_ == pytest.approx(2.0, abs=0.01)
    mean, std = m.predict(XT, return_std=True)
    rmse = np.sqrt(np.mean((mean - f_exp(XT[:, 0])) ** 2))
    assert rmse < 0.1
    assert np.all(std >= 0) and np.all(std[[0, 40, 60, 100]] < 1e-3)
    # multi-output: two copies of the data give the same prediction per column
    Y = np.column_stack([f_cheap(Xc[:, 0]), 3 * f_cheap(Xc[:, 0])])
    Ye = np.column_stack([f_exp(Xe[:, 0]), 3 * f_exp(Xe[:, 0])])
    mm = CoKriging(rho="joint").fit(Xc, Y, Xe, Ye)
    P = mm.predict(XT)
    np.testing.assert_allclose(P[:, 1], 3 * P[:, 0], rtol=1e-6, atol=1e-6)


def test_bad_levels_name_the_argument():
    levels = _three_levels()
    with pytest.raises(ValueError, match="`levels`.*at least two"):
        MultiLevelCoKriging().fit(levels[:1])
    with pytest.raises(ValueError, match="`levels`.*list of \\(X, y\\)"):
        MultiLevelCoKriging().fit("abc")
    with pytest.raises(ValueError, match="`levels`"):
        MultiLevelCoKriging().fit([levels[0], levels[1][0]])
    bad = [levels[0], (np.hstack([levels[1][0]] * 2), levels[1][1])]
    with pytest.raises(ValueError, match="level 1.*columns"):
        MultiLevelCoKriging().fit(bad)
    with pytest.raises(ValueError, match="rho"):
        MultiLevelCoKriging(rho="nope").fit(levels)
    with pytest.raises(ValueError, match="`noise`.*rho='joint'"):
        CoKriging(rho="joint", noise="estimate").fit(*levels[0], *levels[1])
    with pytest.raises(ValueError, match="levels\\[2\\] X"):
        MultiLevelCoKriging().fit(levels[:2] + [(np.array([1.0, 2.0]), np.array([1.0, 2.0]))])


@pytest.mark.parametrize("rho", ["mle", "joint"])
def test_save_load_round_trip(tmp_path, rho):
    m = MultiLevelCoKriging(rho=rho).fit(_three_levels())
    path = tmp_path / "ml.romkit"
    romkit.save(m, path)
    back = romkit.load(path)
    np.testing.assert_array_equal(back.predict(XT), m.predict(XT))
    c = CoKriging(rho="joint").fit(*_three_levels()[0], *_three_levels()[1])
    romkit.save(c, tmp_path / "c.romkit")
    np.testing.assert_array_equal(romkit.load(tmp_path / "c.romkit").predict(XT), c.predict(XT))


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # small designs
def test_default_rho_resolution():
    (Xc, yc), (Xe, ye) = _three_levels()[:2]
    assert CoKriging().fit(Xc, yc, Xe, ye).joint_ is not None  # one output: joint
    Yc, Ye = np.column_stack([yc, -yc]), np.column_stack([ye, -ye])
    multi = CoKriging().fit(Xc, Yc, Xe, Ye)  # several outputs: one rho each (mle)
    assert multi.joint_ is None
    np.testing.assert_allclose(multi.rho_, CoKriging(rho="mle").fit(Xc, Yc, Xe, Ye).rho_)
    fixed = CoKriging(theta_cheap=5.0).fit(Xc, yc, Xe, ye)  # fixed theta: mle
    assert fixed.joint_ is None and fixed.cheap_model_.theta_[0] == 5.0


def test_is_nested():
    from romkit._cokriging import is_nested

    Xc = np.linspace(0, 1, 11)[:, None]
    assert is_nested(Xc, Xc[[0, 4, 10]])
    assert is_nested(Xc, Xc[[2, 5]] + 1e-13)  # within the tolerance of the input range
    assert not is_nested(Xc, np.array([[0.0], [0.45]]))  # one site is not a cheap site
    X2 = np.column_stack([Xc[:, 0], Xc[::-1, 0]])
    assert not is_nested(X2, np.array([[0.0, 0.0]]))  # matching coordinates, not a row


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # small designs
def test_default_is_the_recursive_fit_on_nested_designs():
    """Nested designs: the joint likelihood factorizes, so the default is the recursive fit."""
    Xc = np.linspace(0, 1, 11)[:, None]
    Xe = Xc[[0, 4, 6, 10]]
    yc, ye = f_cheap(Xc[:, 0]), f_exp(Xe[:, 0])
    default = CoKriging().fit(Xc, yc, Xe, ye)
    assert default.joint_ is None
    np.testing.assert_array_equal(
        default.predict(XT), CoKriging(rho="mle").fit(Xc, yc, Xe, ye).predict(XT)
    )
    # the same expensive sites moved off the cheap grid: the joint fit
    assert CoKriging().fit(Xc, yc, Xe + 0.01, f_exp(Xe[:, 0] + 0.01)).joint_ is not None

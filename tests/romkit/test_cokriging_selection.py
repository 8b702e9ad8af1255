"""How the joint co-Kriging fit chooses among its starts' optima (``selection``)."""

import numpy as np
import pytest
from scipy.stats import qmc

from romkit import CoKriging, MultiLevelCoKriging, _gp
from romkit import _cokriging as CK
from romkit import _mf_joint as J

pytestmark = [
    pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning"),  # 5 points
    pytest.mark.filterwarnings("ignore::romkit.exceptions.IllConditionedWarning"),
]


def _park(X, cheap=False):
    """Park (1991) and the low-fidelity form of Xiong, Qian & Wu (2013)."""
    x1, x2, x3, x4 = X.T
    f = x1 / 2 * (np.sqrt(1 + (x2 + x3**2) * x4 / x1**2) - 1) + (x1 + 3 * x4) * np.exp(
        1 + np.sin(x3)
    )
    return (1 + np.sin(x1) / 10) * f - 2 * x1 + x2**2 + x3**2 + 0.5 if cheap else f


def _park_design(n_c=30, n_e=5, seed=0):
    """The non-nested designs of ``benchmarks/bench_mf_suite.py`` (one LHS per level)."""
    Xc = qmc.scale(qmc.LatinHypercube(d=4, seed=200 + seed).random(n_c), 0.01, 1.0)
    Xe = qmc.scale(qmc.LatinHypercube(d=4, seed=100 + seed).random(n_e), 0.01, 1.0)
    return Xc, _park(Xc, cheap=True), Xe, _park(Xe)


@pytest.mark.parametrize(
    ("n_top", "d", "poly_diff", "expected"),
    [
        (5, 4, 0, "loo"),  # Park 30/5: 1 trend term + rho + 4 theta + lam = 7 >= 5
        (7, 4, 0, "loo"),  # as many points as parameters
        (8, 4, 0, "likelihood"),
        (10, 2, 0, "likelihood"),  # Branin 30/10
        (7, 2, 1, "loo"),  # a linear trend: 3 terms + rho + 2 theta + lam = 7
        (9, 2, 1, "likelihood"),
    ],
)
def test_auto_counts_the_top_level_parameters(n_top, d, poly_diff, expected):
    assert CK.resolved_selection("auto", n_top, d, poly_diff) == expected
    for fixed in ("likelihood", "loo"):
        assert CK.resolved_selection(fixed, n_top, d, poly_diff) == fixed


def _starts(Xc, yc, Xe, ye):
    """The starts of the default joint fit, taken from its recursive fit."""
    seen = {}
    orig = J.fit_joint

    def spy(*args, **kw):
        seen.update(kw, args=args)
        return orig(*args, **kw)

    J.fit_joint = spy
    try:
        CoKriging().fit(Xc, yc, Xe, ye)
    finally:
        J.fit_joint = orig
    return seen


def _check_loo_selection(Xc, yc, Xe, ye):
    """The "loo" fit keeps the start whose optimum has the smallest LOO error; returns
    the single-start fits, their LOO scores and log posteriors, and the chosen fit."""
    kw = _starts(Xc, yc, Xe, ye)
    args, starts = kw.pop("args"), kw.pop("starts")
    kw.pop("select")
    singles = [J.fit_joint(*args, starts=[s], select="loo", **kw) for s in starts]
    scores = []
    for f in singles:
        pred, _ = J.loo(f)
        scores.append(np.mean(((pred[:, 0] - ye) / f.y_std[1, 0]) ** 2))
    chosen = J.fit_joint(*args, starts=starts, select="loo", **kw)
    pred, _ = J.loo(chosen)
    assert np.mean(((pred[:, 0] - ye) / chosen.y_std[1, 0]) ** 2) == pytest.approx(min(scores))
    post = [_log_posterior(f, kw["smoothness"]) for f in singles]
    return scores, post, _log_posterior(chosen, kw["smoothness"])


def _forrester_design(n_e=4):
    f_e = lambda x: (6 * x - 2) ** 2 * np.sin(12 * x - 4)  # noqa: E731
    Xc = np.linspace(0.0, 1.0, 11)[:, None]
    Xe = np.linspace(0.05, 0.95, n_e)[:, None]  # not nested
    return Xc, 0.5 * f_e(Xc[:, 0]) + 10 * (Xc[:, 0] - 0.5) - 5, Xe, f_e(Xe[:, 0])


def test_loo_selection_keeps_the_smallest_loo_error_forrester():
    scores, post, _ = _check_loo_selection(*_forrester_design())
    assert len(scores) == len(post) == 4


@pytest.mark.slow
def test_loo_selection_keeps_the_optimum_of_smallest_loo_error_park():
    scores, post, chosen = _check_loo_selection(*_park_design())
    # the starts end in distinct optima whose LOO errors differ by more than 2x, and the
    # likelihood ("likelihood": the most probable, with the discrepancy prior) would keep
    # another one
    assert max(scores) > 2 * min(scores)
    assert chosen < max(post) - 0.1


def _log_posterior(fit, prior):
    p = np.concatenate([np.log(fit.theta).ravel(), fit.rho, np.log(fit.lam[1:])])
    return fit.loglik - J.smoothness_penalty(p, *fit.theta.shape, prior)[0]


@pytest.mark.slow
def test_auto_on_five_expensive_points_predicts_better_than_the_likelihood_choice():
    """Park, 30 cheap / 5 expensive points in 4 inputs (the benchmark's first design): the
    likelihood's optimum is 2-3 log units more probable and its hold-out error 2x larger."""
    Xc, yc, Xe, ye = _park_design()
    auto = CoKriging().fit(Xc, yc, Xe, ye)
    like = CoKriging(selection="likelihood").fit(Xc, yc, Xe, ye)
    assert auto.selection_ == "loo" and like.selection_ == "likelihood"
    Xt = np.random.default_rng(7).uniform(0.01, 1.0, (500, 4))
    yt = _park(Xt)
    err = {k: np.sqrt(np.mean((m.predict(Xt) - yt) ** 2)) / yt.std() for k, m in
           (("auto", auto), ("likelihood", like))}  # fmt: skip
    assert err["auto"] < 0.7 * err["likelihood"], err
    # the LOO it chose by is the estimator's own closed-form LOO
    loo_auto = np.mean((auto.loo_predict() - ye) ** 2)
    loo_like = np.mean((like.loo_predict() - ye) ** 2)
    assert loo_auto < loo_like


def test_selection_resolved_and_reported():
    Xc, yc, Xe, ye = _forrester_design(4)  # 4 points, 4 parameters: LOO decides
    assert CoKriging().fit(Xc, yc, Xe, ye).selection_ == "loo"
    Xc, yc, Xe, ye = _forrester_design(6)
    assert CoKriging().fit(Xc, yc, Xe, ye).selection_ == "likelihood"
    assert CoKriging(selection="loo").fit(Xc, yc, Xe, ye).selection_ == "loo"
    assert CoKriging(rho="mle").fit(Xc, yc, Xe, ye).selection_ is None  # no joint fit
    nested = np.vstack([Xe, Xc])
    m = CoKriging().fit(nested, np.interp(nested[:, 0], Xc[:, 0], yc), Xe, ye)
    assert m.joint_ is None and m.selection_ is None
    Xc, yc, X8, y8 = _forrester_design(8)
    levels = [(Xc, yc), (X8[::2], 0.9 * y8[::2]), (X8[1::2][:3], y8[1::2][:3])]
    assert MultiLevelCoKriging().fit(levels).selection_ == "loo"  # 3 top-level points
    assert MultiLevelCoKriging(rho="mle").fit(levels).selection_ is None


def test_selection_bad_input():
    Xc, yc, Xe, ye = _forrester_design()
    with pytest.raises(ValueError, match="selection"):
        CoKriging(selection="cv").fit(Xc, yc, Xe, ye)
    with pytest.raises(ValueError, match="selection='loo'.*rho='joint'"):
        CoKriging(rho="mle", selection="loo").fit(Xc, yc, Xe, ye)
    with pytest.raises(ValueError, match="selection"):
        MultiLevelCoKriging(selection="cv").fit([(Xc, yc), (Xe, ye)])
    with pytest.raises(ValueError, match="selection='loo'.*rho='joint'"):
        MultiLevelCoKriging(rho="mle", selection="loo").fit([(Xc, yc), (Xe, ye)])
    with pytest.raises(ValueError, match="`select`"):
        J.fit_joint(
            [Xc, Xe], [yc[:, None], ye[:, None]], powers=[_gp.trend_powers(0, 1)] * 2,
            corr="gauss", lo=np.full(1, 1e-6), hi=np.full(1, 1e2), ladder=[1e-10], starts=[],
            select="cv",
        )  # fmt: skip

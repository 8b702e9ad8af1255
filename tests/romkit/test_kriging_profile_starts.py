"""Kriging's runs started from the 1-D likelihood profiles through the optimum."""

import numpy as np
import pytest
from scipy.stats import qmc

from romkit import Kriging
from romkit._kriging import PROFILE_FACTORS
from romkit.exceptions import ThetaBoundWarning


def sines(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


@pytest.fixture(scope="module")
def sines_200():
    X = qmc.scale(qmc.LatinHypercube(d=5, seed=0).random(200), [-2.0] * 5, [2.0] * 5)
    Xt = -2.0 + 4.0 * np.random.default_rng(1).random((500, 5))
    return X, sines(X), Xt, sines(Xt)


def rel_rmse(k, Xt, yt):
    return float(np.sqrt(np.mean((k.predict(Xt) - yt) ** 2)) / np.std(yt))


def test_profile_starts_leave_the_isotropic_reml_maximum(sines_200):
    """The anisotropic REML maximum of the 5-D sum of sines is reached, and predicts better."""
    X, y, Xt, yt = sines_200
    plain = Kriging(poly=2, likelihood="reml").fit(X, y)  # default: no profile runs
    prof = Kriging(poly=2, likelihood="reml", profile_starts=2).fit(X, y)
    assert len(plain.optimization_runs_) == 3
    assert len(prof.optimization_runs_) == 5
    assert prof.log_likelihood_ > plain.log_likelihood_ + 5.0
    # the better maximum has the larger theta along x1 and x5 (the inputs of cos(x1 x5))
    t = prof.theta_
    assert min(t[0], t[4]) > 1.5 * max(t[1:4])
    assert rel_rmse(prof, Xt, yt) < 0.9 * rel_rmse(plain, Xt, yt)


@pytest.mark.slow
def test_loo_selection_keeps_the_anisotropic_reml_maximum(sines_200):
    """``likelihood="loo"`` (profile runs by default) selects that optimum over ML's."""
    X, y, Xt, yt = sines_200
    default = Kriging(poly=2).fit(X, y)
    sel = Kriging(poly=2, likelihood="loo").fit(X, y)
    assert sel.likelihood_ == "reml"
    assert len(sel.optimization_runs_) == 5
    assert sel.loo_log_density_["reml"] > sel.loo_log_density_["ml"] + 10.0
    assert rel_rmse(sel, Xt, yt) < 0.85 * rel_rmse(default, Xt, yt)


def test_profile_starts_never_lower_the_likelihood():
    X = qmc.LatinHypercube(d=3, seed=2).random(30)
    y = np.sin(4 * X[:, 0]) + X[:, 1] ** 2 + 0.1 * X[:, 2]
    for lik in ("ml", "reml"):
        base = Kriging(likelihood=lik, profile_starts=0).fit(X, y)
        more = Kriging(likelihood=lik, profile_starts=3).fit(X, y)
        assert len(more.optimization_runs_) == 3 + 3
        assert more.log_likelihood_ >= base.log_likelihood_ - 1e-9
        # the first runs are the same; the best of all is kept
        best = max(r.log_likelihood for r in more.optimization_runs_)
        assert more.log_likelihood_ == pytest.approx(best, abs=1e-6)


def test_default_profile_runs_only_with_the_loo_selection():
    X = qmc.LatinHypercube(d=2, seed=0).random(15)
    y = np.sin(3 * X[:, 0]) * X[:, 1]
    k = Kriging().fit(X, y)
    assert k.likelihood_ == "ml"
    assert len(k.optimization_runs_) == 3
    assert len(Kriging(likelihood="reml").fit(X, y).optimization_runs_) == 3
    assert len(Kriging(noise="estimate").fit(X, y).optimization_runs_) == 3
    # "loo": 2 profile runs for its REML candidate, none for its ML candidate
    for noise in (None, "estimate"):
        sel = Kriging(likelihood="loo", noise=noise).fit(X, y)
        assert len(sel.optimization_runs_) == (5 if sel.likelihood_ == "reml" else 3)
    assert Kriging(likelihood="loo")._n_profile_starts(True) == 2
    assert Kriging(likelihood="loo")._n_profile_starts(False) == 0
    assert Kriging(likelihood="loo", profile_starts=1)._n_profile_starts(False) == 1
    assert len(Kriging(profile_starts=1).fit(X, y).optimization_runs_) == 4


def test_profile_restarts_start_from_the_best_profile_points():
    """The extra runs start where one theta of the optimum is scaled by a profile factor."""
    X = qmc.LatinHypercube(d=2, seed=1).random(20)
    y = np.cos(3 * X[:, 0]) + X[:, 1]
    base = Kriging(profile_starts=0).fit(X, y)
    k = Kriging(profile_starts=2).fit(X, y)
    for run in k.optimization_runs_[3:]:
        ratio = run.theta_start / base.theta_
        changed = ~np.isclose(ratio, 1.0)
        assert changed.sum() == 1  # one input at a time
        assert np.any(np.isclose(ratio[changed][0], PROFILE_FACTORS))


def test_profile_starts_with_estimated_noise():
    rng = np.random.default_rng(0)
    X = qmc.LatinHypercube(d=2, seed=3).random(40)
    y = np.sin(5 * X[:, 0]) + X[:, 1] + 0.05 * rng.standard_normal(40)
    k = Kriging(noise="estimate", profile_starts=2).fit(X, y)
    assert k.likelihood_ == "reml"
    assert len(k.optimization_runs_) == 5
    assert k.noise_ratio_ > 0
    assert np.all(np.isfinite(k.predict(X)))


def test_profile_restarts_without_candidates_returns_the_optimum():
    """Every profile point clipped onto the optimum (theta on both bounds): no extra run."""
    X = qmc.LatinHypercube(d=1, seed=0).random(8)
    y = np.sin(6 * X[:, 0])
    with pytest.warns(ThetaBoundWarning):
        k = Kriging(theta_bounds=(1.0, 1.0), profile_starts=2).fit(X, y)
    assert len(k.optimization_runs_) == 3


@pytest.mark.parametrize("bad", [-1, 1.5, "two"])
def test_profile_starts_is_validated(bad):
    X = np.linspace(0, 1, 6)[:, None]
    with pytest.raises(ValueError, match="profile_starts"):
        Kriging(profile_starts=bad).fit(X, np.sin(X[:, 0]))

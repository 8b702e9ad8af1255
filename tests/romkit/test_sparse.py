"""LocalKriging: the approximate path for large designs."""

import warnings

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

import romkit
import romkit._sparse as S
from romkit import Kriging, LocalKriging


def _smooth(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


def _design(n, d, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2, 2, (n, d))


@pytest.mark.parametrize("poly,corr", [(0, "gauss"), (1, "matern52"), (2, "gauss"), (0, "exp")])
def test_one_neighbourhood_is_the_exact_kriging(poly, corr):
    # n_neighbors >= n and n_fit >= n: one neighbourhood with all sites = the exact model
    X = _design(45, 2)
    y = _smooth(X)
    Xt = _design(60, 2, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = Kriging(poly=poly, corr=corr, theta_bounds=(1e-12, 1e2)).fit(X, y)
        local = LocalKriging(poly=poly, corr=corr).fit(X, y)
    assert len(local.centers_) == 1
    np.testing.assert_allclose(local.theta_, exact.theta_)
    m_e, s_e = exact.predict(Xt, return_std=True)
    m_l, s_l = local.predict(Xt, return_std=True)
    np.testing.assert_allclose(m_l, m_e, rtol=1e-9, atol=1e-9 * np.ptp(y))
    np.testing.assert_allclose(s_l, s_e, rtol=1e-6, atol=1e-9 * np.ptp(y))


def test_multi_output_matches_exact():
    X = _design(40, 3, seed=2)
    Y = np.column_stack([_smooth(X), X[:, 0] ** 2 - X[:, 1]])
    Xt = _design(20, 3, seed=3)
    local = LocalKriging().fit(X, Y)
    exact = Kriging(theta_bounds=local.theta_bounds).fit(X, Y)
    m_l, s_l = local.predict(Xt, return_std=True)
    assert m_l.shape == (20, 2) and s_l.shape == (20, 2)
    np.testing.assert_allclose(m_l, exact.predict(Xt), rtol=1e-9, atol=1e-9)


def test_local_neighbourhoods_are_accurate_and_interpolate():
    # a subset fit and several neighbourhoods: close to the exact fit, exact at the data
    X = _design(600, 3, seed=4)
    y = _smooth(X)
    Xt = _design(300, 3, seed=6)
    yt = _smooth(Xt)
    local = LocalKriging(n_neighbors=200, n_fit=200, poly=1, exact_max_n=599).fit(X, y)
    assert len(local.centers_) == 6  # ceil(2 * 600 / 200)
    assert local.n_neighbors_ == 200
    assert local.fit_indices_.size == 200
    exact = Kriging(poly=1, theta_bounds=local.theta_bounds).fit(X, y)
    err_l = np.sqrt(np.mean((local.predict(Xt) - yt) ** 2))
    err_e = np.sqrt(np.mean((exact.predict(Xt) - yt) ** 2))
    # the subset theta and the neighbourhoods each cost a factor 2-4 at this tiny error level
    assert err_l < 10.0 * err_e
    assert err_l < 2e-3 * np.std(yt)
    # every training site is in some neighbourhood; the predictor interpolates there
    # when that neighbourhood is its nearest centre's
    np.testing.assert_allclose(local.predict(X[:50]), y[:50], atol=1e-5 * np.ptp(y))
    mean, std = local.predict(Xt, return_std=True)
    assert np.all(std >= 0) and np.all(np.isfinite(std))
    assert local.score(Xt, yt) > 0.999


def _subset_theta_on_full_scaling(local, X):
    """The subset fit's theta (gauss) for inputs normalized by the std of all of ``X``."""
    return local.theta_ * (X.std(axis=0, ddof=1) / local.kriging_._x_std) ** 2


@pytest.mark.parametrize("poly", [0, 1])
def test_exact_predictor_up_to_exact_max_n(poly):
    # n > n_fit but n <= exact_max_n: the exact predictor of all n sites at the subset's theta
    X = _design(400, 3, seed=7)
    y = _smooth(X)
    Xt = _design(200, 3, seed=8)
    local = LocalKriging(n_fit=120, poly=poly).fit(X, y)
    assert local.fit_indices_.size == 120 and local.n_neighbors_ == 400
    assert len(local.centers_) == 1
    theta = _subset_theta_on_full_scaling(local, X)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = Kriging(poly=poly, theta0=theta, optimize=False).fit(X, y)
    assert exact.nugget_ == pytest.approx(local.neighbourhood_nuggets_[0])
    m_l, s_l = local.predict(Xt, return_std=True)
    m_e, s_e = exact.predict(Xt, return_std=True)
    # equal up to the rounding of the two input scalings, amplified by the conditioning
    np.testing.assert_allclose(m_l, m_e, rtol=0, atol=1e-5 * np.ptp(y))
    # the std differs only by the process variance (the subset's against all sites')
    ratio = s_l / s_e
    np.testing.assert_allclose(ratio, np.median(ratio), rtol=1e-2)
    # it beats neighbourhoods of a quarter of the sites with the same hyperparameters
    hoods = LocalKriging(n_fit=120, poly=poly, n_neighbors=100, exact_max_n=0).fit(X, y)
    np.testing.assert_allclose(hoods.theta_, local.theta_)
    yt = _smooth(Xt)
    assert np.mean((m_l - yt) ** 2) < np.mean((hoods.predict(Xt) - yt) ** 2)


def test_exact_path_holds_one_square_array():
    # the correlation matrix is built and factorized in place: peak ~ one n x n float64
    import tracemalloc

    X = _design(1200, 4, seed=9)
    y = _smooth(X)
    tracemalloc.start()
    try:
        LocalKriging(n_fit=150, n_starts=1).fit(X, y)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    square = 8 * X.shape[0] ** 2
    assert square < peak < 1.3 * square


def test_exact_path_keeps_its_factor_for_the_std(monkeypatch, tmp_path):
    # the exact predictor's factor stays in memory (not in the model's attributes): the
    # standard deviation does not refactorize; a copy or a loaded model refactorizes once
    import copy

    X = _design(300, 3, seed=3)
    y = _smooth(X)
    Xt = _design(50, 3, seed=4)
    calls = []
    factor = LocalKriging._factor

    def counting(self, J):
        calls.append(J.size)
        return factor(self, J)

    monkeypatch.setattr(LocalKriging, "_factor", counting)
    model = LocalKriging(n_fit=100, n_starts=1).fit(X, y)
    assert calls == [300] and model in S._FACTORS
    assert all(v.size < 300 * 300 for v in vars(model).values() if isinstance(v, np.ndarray))
    mean, std = model.predict(Xt, return_std=True)
    assert calls == [300]
    for other in (copy.deepcopy(model), romkit.load(romkit.save(model, tmp_path / "m.npz"))):
        assert other not in S._FACTORS
        m2, s2 = other.predict(Xt, return_std=True)
        assert calls[-1] == 300 and other in S._FACTORS
        np.testing.assert_array_equal(m2, mean)
        np.testing.assert_allclose(s2, std, rtol=1e-10, atol=0)
        other.predict(Xt[:5], return_std=True)
    assert calls == [300] * 3
    assert (tmp_path / "m.npz").stat().st_size < 8 * 300 * 300 / 4  # no factor in the file
    # a refit replaces it; neighbourhood factors are not kept
    model.fit(X[:200], y[:200])
    assert S._FACTORS[model][1][0].shape == (200, 200)
    hoods = LocalKriging(n_fit=100, n_neighbors=100, exact_max_n=0, n_starts=1).fit(X, y)
    assert hoods not in S._FACTORS
    n_calls = len(calls)
    hoods.predict(Xt, return_std=True)
    assert len(calls) > n_calls


def test_bad_inputs_raise_clear_errors():
    X = _design(30, 2)
    y = _smooth(X)
    with pytest.raises(ValueError, match="n_neighbors"):
        LocalKriging(n_neighbors=5, poly=2).fit(X, y)  # 6 trend terms
    with pytest.raises(ValueError, match="n_neighbors"):
        LocalKriging(n_neighbors=0).fit(X, y)
    with pytest.raises(ValueError, match="overlap"):
        LocalKriging(overlap=0.5).fit(X, y)
    with pytest.raises(ValueError, match="n_fit"):
        LocalKriging(n_fit=1).fit(X, y)
    with pytest.raises(ValueError, match="exact_max_n"):
        LocalKriging(exact_max_n=-1).fit(X, y)
    with pytest.raises(ValueError, match="X contains NaN"):
        LocalKriging().fit(np.where(np.arange(60).reshape(30, 2) == 3, np.nan, X), y)
    with pytest.raises(ValueError, match="`X` must be a numeric"):
        LocalKriging().fit([["a", 1.0]] * 30, y)
    with pytest.raises(ValueError, match="rows"):
        LocalKriging().fit(X, y[:-1])
    Xd = np.vstack([X, X[:1]])
    with pytest.raises(ValueError, match="duplicated"):
        LocalKriging(n_fit=10, n_neighbors=10).fit(Xd, np.append(y, y[0]))
    with pytest.raises(ValueError, match="duplicated"):
        LocalKriging(n_fit=10).fit(Xd, np.append(y, y[0]))  # the exact path too
    model = LocalKriging().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        model.predict(np.ones((3, 3)))


def test_public_name():
    assert "LocalKriging" in romkit.__all__
    assert romkit.LocalKriging is S.LocalKriging


@parametrize_with_checks(
    [LocalKriging(), LocalKriging(n_neighbors=60, n_fit=50, exact_max_n=0)],
    expected_failed_checks=lambda est: S.EXPECTED_FAILED_CHECKS,
)
@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)

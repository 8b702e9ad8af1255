import numpy as np
import pytest
from sklearn.base import clone
from sklearn.linear_model import LinearRegression
from sklearn.utils.estimator_checks import parametrize_with_checks

from romkit import PODBasis, PODSurrogate


# PODSurrogate is checked with a fast regressor; with romkit.Kriging the only failing check
# is check_positive_only_tag_during_fit, whose data has duplicated sites (Kriging refuses them)
@parametrize_with_checks(
    [
        PODBasis(),
        PODBasis(n_components=1, center=True),
        PODSurrogate(regressor=LinearRegression()),
    ]
)
def test_sklearn_contract(estimator, check):
    check(estimator)


def _snapshots(n=12, N=80, rank=5, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, rank)) @ rng.normal(size=(rank, N))


def test_round_trip_all_modes():
    P = np.random.default_rng(1).normal(size=(10, 40))
    b = PODBasis().fit(P)
    assert b.n_components_ == 10
    np.testing.assert_allclose(b.inverse_transform(b.transform(P)), P, atol=1e-10)
    np.testing.assert_allclose(b.reconstruct(b.project(P)), P, atol=1e-10)
    np.testing.assert_allclose(b.components_ @ b.components_.T, np.eye(10), atol=1e-12)
    assert np.all(np.diff(b.singular_values_) <= 0)
    assert b.energy_ratio_[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(b.mean_, 0.0)


def test_project_is_eq_2_30_and_gives_rows_of_v():
    P = np.random.default_rng(2).normal(size=(8, 30))
    b = PODBasis().fit(P)
    # dissertation: A = P^T = U S V^T; V_c^T = S^-1 U^T p_c
    U, s, Vt = np.linalg.svd(P.T, full_matrices=False)
    V = b.project(P)
    # columns may differ by sign
    signs = np.sign(np.sum(V * Vt.T, axis=0))
    np.testing.assert_allclose(V * signs, Vt.T, atol=1e-10)
    np.testing.assert_allclose(b.singular_values_, s)
    np.testing.assert_allclose(b.basis_vectors_ @ V.T, P.T, atol=1e-10)  # p = Xi v
    # a second snapshot set in the span projects exactly
    Pc = np.array([[2.0], [-1.0]]) * P[:1] + P[3]
    np.testing.assert_allclose(b.reconstruct(b.project(Pc)), Pc, atol=1e-10)


def test_energy_truncation_low_rank():
    P = _snapshots(rank=4)
    b = PODBasis(energy=0.999999).fit(P)
    assert b.n_components_ == 4
    np.testing.assert_allclose(b.inverse_transform(b.transform(P)), P, atol=1e-8)
    b2 = PODBasis(energy=0.5).fit(P)
    k = b2.n_components_
    assert b2.energy_ratio_[k - 1] >= 0.5 > (b2.energy_ratio_[k - 2] if k > 1 else 0.0)
    b3 = PODBasis(n_components=2).fit(P)
    assert b3.components_.shape == (2, P.shape[1])
    # truncation error equals the discarded energy
    err = np.sum((b3.inverse_transform(b3.transform(P)) - P) ** 2)
    assert err == pytest.approx(np.sum(b3.all_singular_values_[2:] ** 2), rel=1e-8)


def test_centering_option():
    P = _snapshots(rank=3) + 5.0
    b = PODBasis(center=True).fit(P)
    np.testing.assert_allclose(b.mean_, P.mean(axis=0))
    np.testing.assert_allclose(b.inverse_transform(b.transform(P)), P, atol=1e-9)
    # centered data of rank 3 + mean: 3 modes suffice only with centering
    assert PODBasis(center=True, energy=1 - 1e-12).fit(P).n_components_ <= 4


def test_project_zero_singular_value_raises():
    P = _snapshots(rank=3)
    b = PODBasis().fit(P)  # keeps all 12 modes, 9 with zero singular value
    with pytest.raises(ValueError, match="singular value"):
        b.project(P)
    assert PODBasis(n_components=3).fit(P).project(P).shape == (12, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_components": 0}, "n_components"),
        ({"n_components": 99}, "n_components"),
        ({"energy": 1.5}, "energy"),
        ({"energy": 0.9, "n_components": 2}, "at most one"),
        ({"center": "yes"}, "center"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PODBasis(**kwargs).fit(_snapshots())


def test_bad_inputs():
    b = PODBasis().fit(_snapshots())
    # PODBasis validates like scikit-learn transformers (validate_data)
    with pytest.raises(ValueError, match="NaN"):
        PODBasis().fit(np.full((3, 4), np.nan))
    with pytest.raises(ValueError, match="dim 3"):
        PODBasis().fit(np.zeros((2, 3, 4)))
    with pytest.raises(ValueError, match="features"):
        b.transform(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="features"):
        b.project(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="`A`"):
        b.inverse_transform(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="all zeros"):
        PODBasis().fit(np.zeros((3, 4)))


def _linear_field_problem(n=15, N=50, seed=3):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2))
    s = np.linspace(0, 1, N)
    modes = np.stack([np.ones(N), np.sin(np.pi * s), np.cos(2 * np.pi * s)])
    Y = np.column_stack([1 + 0 * X[:, 0], X[:, 0], 2 * X[:, 1] - X[:, 0]]) @ modes
    return X, Y


def test_surrogate_predicts_fields_and_integrals():
    X, Y = _linear_field_problem()
    L = np.vstack([np.full(Y.shape[1], 1.0 / Y.shape[1]), np.linspace(0, 1, Y.shape[1])])
    sur = PODSurrogate(
        basis=PODBasis(energy=1 - 1e-12), regressor=LinearRegression(), functionals=L
    ).fit(X, Y)
    assert sur.basis_.n_components_ == 3
    Xt, Yt = _linear_field_problem(n=5, seed=9)
    np.testing.assert_allclose(sur.predict(Xt), Yt, atol=1e-9)
    np.testing.assert_allclose(sur.predict_integrated(Xt), Yt @ L.T, atol=1e-9)
    assert sur.predict_amplitudes(Xt).shape == (5, 3)
    # LinearRegression has no loo_predict, so neither does the surrogate
    assert not hasattr(sur, "loo_predict")
    clone(sur)  # sklearn contract


def test_surrogate_bad_input():
    X, Y = _linear_field_problem()
    with pytest.raises(ValueError, match="`Y` must have one row per row of `X`; got 15 rows"):
        PODSurrogate(regressor=LinearRegression()).fit(X[:-1], Y)
    with pytest.raises(ValueError, match="functionals"):
        PODSurrogate(regressor=LinearRegression(), functionals=np.ones((2, 3))).fit(X, Y)
    sur = PODSurrogate(regressor=LinearRegression()).fit(X, Y)
    with pytest.raises(ValueError, match="functionals"):
        sur.predict_integrated(X)
    with pytest.raises(ValueError, match="features"):
        sur.predict(np.zeros((2, 5)))


def test_strings_in_inputs_name_the_argument():
    # issue 14 sec. 3: numpy's "could not convert string to float" named no argument
    X, Y = _linear_field_problem()
    Xs, Ys = X.astype(object), Y.astype(object)
    Xs[0, 1], Ys[4, 7] = "a", "b"
    with pytest.raises(ValueError, match=r"`X` must be a numeric array; could not.*'a'"):
        PODSurrogate(regressor=LinearRegression()).fit(Xs, Y)
    with pytest.raises(ValueError, match=r"`Y` must be a numeric array; could not.*'b'"):
        PODSurrogate(regressor=LinearRegression()).fit(X, Ys)
    sur = PODSurrogate(regressor=LinearRegression()).fit(X, Y)
    with pytest.raises(ValueError, match="`X` must be a numeric array"):
        sur.predict(Xs[:2])
    with pytest.raises(ValueError, match=r"`P` must be a numeric array; could not.*'b'"):
        PODBasis().fit(Ys)
    b = PODBasis().fit(Y)
    with pytest.raises(ValueError, match="`P` must be a numeric array"):
        b.transform(Ys)
    with pytest.raises(ValueError, match="`P` must be a numeric array"):
        b.project(Ys)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_components": 2.5}, "`n_components` parameter of PODBasis"),
        ({"n_components": "3"}, "`n_components`"),
        ({"energy": "0.9"}, r"`energy` parameter of PODBasis must be None or a float.*\(0, 1\]"),
        ({"energy": 0.0}, "`energy`"),
        ({"center": 1}, "`center` parameter of PODBasis must be a bool"),
    ],
)
def test_bad_basis_parameters_name_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PODBasis(**kwargs).fit(_snapshots())


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_surrogate_closed_form_loo_matches_refit_at_fixed_theta():
    pytest.importorskip("romkit._kriging")
    from romkit import Kriging
    from romkit.validation import leave_one_out

    rng = np.random.default_rng(4)
    X = rng.uniform(0, 1, size=(14, 2))
    s = np.linspace(0, 1, 30)
    Y = np.sin(3 * X[:, :1] + 2 * s) + X[:, 1:] * s**2
    # Kriging's closed form holds theta AND the input normalization fixed, so
    # compare on unnormalized data where a refit at fixed theta is the same model
    # a moderate fixed theta keeps R well conditioned (no nugget escalation in either fit)
    fitted = PODSurrogate(regressor=Kriging(poly=1, normalize=False)).fit(X, Y)
    fixed = PODSurrogate(regressor=Kriging(poly=1, theta0=8.0, optimize=False, normalize=False))
    closed = leave_one_out(fixed, X, Y)
    refit = leave_one_out(fixed, X, Y, method="refit")
    assert closed.method == "closed_form" and refit.method == "refit"
    assert hasattr(fitted, "loo_predict")
    # the default regressor: Kriging, one per dominant mode plus one for the rest
    default = PODSurrogate().fit(X, Y)
    assert all(isinstance(e, Kriging) for e in default.regressor_.estimators_)
    assert isinstance(PODSurrogate(mode_groups=1).fit(X, Y).regressor_, Kriging)
    np.testing.assert_allclose(closed.predictions, refit.predictions, rtol=1e-8, atol=1e-9)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_surrogate_rank_deficient_fields_all_modes_kept():
    # 20 fields of rank 3 with the default basis (all 20 modes): the 17 round-off modes
    # must not reach the Kriging (its per-output normalization would blow them up to
    # unit variance and the shared theta would be fitted to noise; with the default
    # Kriging() the hold-out RMSE on this problem was 0.48 before the fix, 1.4e-4 after)
    from romkit import Kriging

    rng = np.random.default_rng(4)
    s = np.linspace(0, 1, 30)

    def f(X):
        return np.sin(3 * X[:, :1] + 2 * s) + X[:, 1:] * s**2

    X, Xt = rng.uniform(0, 1, (20, 2)), rng.uniform(0, 1, (50, 2))
    sur = PODSurrogate(regressor=Kriging(poly=1)).fit(X, f(X))
    assert sur.basis_.n_components_ == 20 and sur.n_modes_regressed_ == 3
    A = sur.predict_amplitudes(Xt)
    assert A.shape == (50, 20) and np.all(A[:, 3:] == 0.0)
    assert np.sqrt(np.mean((sur.predict(Xt) - f(Xt)) ** 2)) < 1e-2
    assert sur.loo_predict().shape == (20, 30)


def test_energy_ratio_is_scale_free():
    # sum(s**2) overflowed to inf for fields of order 1e200: energy_ratio_ was all NaN
    P = np.random.default_rng(2).normal(size=(6, 9))
    ref = PODBasis().fit(P).energy_ratio_
    for scale in (1e-200, 1e200):
        b = PODBasis(energy=0.9).fit(P * scale)
        np.testing.assert_allclose(b.energy_ratio_, ref, rtol=1e-12)
        assert b.n_components_ == PODBasis(energy=0.9).fit(P).n_components_


def test_group_modes_by_energy():
    from romkit._pod import GROUP_VARIANCE_RATIO, group_modes

    rng = np.random.default_rng(7)
    # amplitude stds 10, 9 (one group: variances within 3x), 3, 1, 0.5, 0.1 x 20
    scales = np.array([10.0, 9.0, 3.0, 1.0, 0.5] + [0.1] * 20)
    A = rng.normal(size=(40, scales.size)) * scales
    groups = group_modes(A)
    assert sorted(np.concatenate(groups).tolist()) == list(range(scales.size))
    var = A.var(axis=0)
    for g in groups[:-1]:
        assert var[g].max() / var[g].min() <= GROUP_VARIANCE_RATIO
    assert groups[0].tolist() == [0, 1] and len(groups[-1]) >= 20
    assert [g.tolist() for g in group_modes(A, 1)] == [list(range(scales.size))]
    assert len(group_modes(A, 2)) == 2 and len(group_modes(A, "separate")) == scales.size


def test_default_mode_groups_beat_one_shared_theta_on_modes_of_different_energy():
    # issue 15 sec. 3: POD amplitudes of very different energy under one shared Kriging theta
    from romkit import Kriging

    rng = np.random.default_rng(8)
    X = rng.uniform(0, 1, (60, 2))
    Xt = rng.uniform(0, 1, (200, 2))
    s = np.linspace(0, 1, 80)

    def field(X):
        smooth = np.sin(2 * np.pi * s + 2 * X[:, :1]) * (1 + X[:, 1:])
        rough = 0.01 * np.sin(25 * X[:, :1] * X[:, 1:] + 10 * s)
        return smooth + rough

    P, Pt = field(X), field(Xt)
    errs = {}
    for groups in (1, "auto", "separate"):
        sur = PODSurrogate(regressor=Kriging(), mode_groups=groups).fit(X, P)
        errs[groups] = np.median(
            np.linalg.norm(sur.predict(Xt) - Pt, axis=1) / np.linalg.norm(Pt, axis=1)
        )
        if groups == "auto":
            assert 1 < len(sur.mode_groups_) <= 8
            # closed-form LOO is still available and per group
            assert sur.loo_predict().shape == P.shape
    assert errs["auto"] < 0.5 * errs[1], errs
    assert errs["auto"] < 1.5 * errs["separate"], errs


def test_bad_mode_groups_raise():
    from romkit import CoKriging, MultiFidelityPOD

    X = np.random.default_rng(0).uniform(size=(6, 2))
    P = np.column_stack([X.sum(axis=1), X[:, 0] ** 2, np.sin(X[:, 1])])
    for bad in (0, -1, "all", 1.5, True):
        with pytest.raises(ValueError, match="`mode_groups` parameter of PODSurrogate"):
            PODSurrogate(mode_groups=bad).fit(X, P)
    with pytest.raises(ValueError, match="`mode_groups` parameter of MultiFidelityPOD"):
        MultiFidelityPOD(cokriging=CoKriging(rho="ls"), mode_groups=0).fit(X, P, X, P)

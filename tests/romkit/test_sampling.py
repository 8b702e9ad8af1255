import numpy as np
import pytest
from scipy.spatial.distance import pdist

from romkit import sampling as S

BOUNDS = np.array([[0.0, 1.0], [-5.0, 5.0], [100.0, 200.0]])


def _is_latin(X, bounds):
    U = S.scale_from_bounds(X, bounds)
    n = len(U)
    cells = np.sort(np.floor(U * n), axis=0)
    return all(np.array_equal(cells[:, j], np.arange(n)) for j in range(U.shape[1]))


def test_lhs_in_bounds_latin_and_seeded():
    X = S.latin_hypercube(25, BOUNDS, random_state=3)
    assert X.shape == (25, 3)
    assert np.all(X >= BOUNDS[:, 0]) and np.all(X <= BOUNDS[:, 1])
    assert _is_latin(X, BOUNDS)
    np.testing.assert_array_equal(X, S.latin_hypercube(25, BOUNDS, random_state=3))
    assert not np.array_equal(X, S.latin_hypercube(25, BOUNDS, random_state=4))


def test_maximin_improves_min_distance():
    plain = [
        S.scale_from_bounds(S.latin_hypercube(20, BOUNDS, random_state=s), BOUNDS)
        for s in range(10)
    ]
    mm = [
        S.scale_from_bounds(
            S.latin_hypercube(20, BOUNDS, optimization="maximin", random_state=s), BOUNDS
        )
        for s in range(10)
    ]
    assert np.mean([pdist(u).min() for u in mm]) > np.mean([pdist(u).min() for u in plain])
    assert all(_is_latin(S.scale_to_bounds(u, BOUNDS), BOUNDS) for u in mm)
    cd = S.latin_hypercube(20, BOUNDS, optimization="random-cd")
    assert _is_latin(cd, BOUNDS)


def test_halton_and_scaling_round_trip():
    X = S.halton(16, BOUNDS, scramble=False)
    np.testing.assert_allclose(X[0], BOUNDS[:, 0])  # unscrambled Halton starts at the origin
    np.testing.assert_allclose(S.halton(16, BOUNDS)[:, 0].mean(), 0.5, atol=0.1)
    U = np.random.default_rng(0).uniform(size=(7, 3))
    np.testing.assert_allclose(S.scale_from_bounds(S.scale_to_bounds(U, BOUNDS), BOUNDS), U)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: S.latin_hypercube(0, BOUNDS), "`n`"),
        (lambda: S.latin_hypercube(5, [[1.0, 0.0]]), "lower < upper"),
        (lambda: S.latin_hypercube(5, [[0.0, 1.0, 2.0]]), "`bounds`"),
        (lambda: S.latin_hypercube(5, BOUNDS, optimization="best"), "`optimization`"),
        (lambda: S.latin_hypercube(5, [[0.0, 1.0]], optimization="lloyd"), "lloyd"),
        (lambda: S.halton(5, [[0.0, np.inf]]), "`bounds`"),
        (lambda: S.scale_to_bounds(np.zeros((2, 2)), BOUNDS), "`U`"),
        (lambda: S.polar_to_cartesian(-1.0, 0.0), "`radius`"),
        (lambda: S.spherical_to_cartesian(1.0, 0.0, 190.0), "`phi`"),
        (lambda: S.polar_to_cartesian(np.ones(3), np.ones(2)), "`angle` \\(2,\\)"),
        (lambda: S.cartesian_to_spherical(np.ones(3), np.ones(3), np.ones(4)), "`z` \\(4,\\)"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_polar_spherical_known_values():
    x, y = S.polar_to_cartesian(2.0, 90.0)
    assert (x, y) == pytest.approx((0.0, 2.0), abs=1e-12)
    x, y, z = S.spherical_to_cartesian(3.0, 0.0, 0.0)
    assert (x, y, z) == pytest.approx((0.0, 0.0, 3.0), abs=1e-12)
    x, y, z = S.spherical_to_cartesian(3.0, 90.0, 90.0)
    assert (x, y, z) == pytest.approx((0.0, 3.0, 0.0), abs=1e-12)
    r, t, p = S.cartesian_to_spherical(0.0, 0.0, 0.0)
    assert (r, t, p) == (0.0, 0.0, 0.0)


def test_no_fsji_names_in_romkit_sampling():
    # the dissertation's 9-parameter table lives in fsji_cases.envelope (issue 16 sec. 1)
    assert not [n for n in dir(S) if "fsji" in n.lower() or n == "ClusteredSample"]

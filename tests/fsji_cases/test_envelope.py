import numpy as np
import pytest

from fsji_cases import envelope as E


def test_bad_table_width_names_the_argument():
    with pytest.raises(ValueError, match="`parameters`"):
        E.fsji_inputs_from_parameters(np.zeros((2, 8)))
    with pytest.raises(ValueError, match="`inputs`"):
        E.fsji_parameters_from_inputs(np.zeros((2, 10)))


def _angle_diff(a, b):
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def test_fsji_clustered_sample_ranges_and_round_trip():
    cs = E.fsji_clustered_sample(400, random_state=7)
    P, Z = cs.parameters, cs.inputs
    plo = np.array([lo for _, lo, _, _ in E.FSJI_PARAMETERS])
    phi = np.array([hi for _, _, hi, _ in E.FSJI_PARAMETERS])
    zlo = np.array([lo for _, lo, _, _ in E.FSJI_INPUTS])
    zhi = np.array([hi for _, _, hi, _ in E.FSJI_INPUTS])
    assert np.all((P >= plo) & (P <= phi))
    assert np.all((Z >= zlo) & (Z <= zhi))  # Table 6.2 ranges
    # the ranges are nearly attained (radius max along each axis)
    assert np.all(Z[:, 2:].max(axis=0) > 0.6 * zhi[2:])
    np.testing.assert_array_equal(Z[:, :2], P[:, :2])
    # norms: total incidence, total deformation, jet throttle
    np.testing.assert_allclose(np.hypot(Z[:, 2], Z[:, 3]), P[:, 2])
    np.testing.assert_allclose(np.hypot(Z[:, 4], Z[:, 5]), P[:, 4])
    np.testing.assert_allclose(np.linalg.norm(Z[:, 6:9], axis=1), P[:, 6])
    back = E.fsji_parameters_from_inputs(Z)
    np.testing.assert_allclose(back[:, [0, 1, 2, 4, 6, 8]], P[:, [0, 1, 2, 4, 6, 8]], atol=1e-9)
    assert np.all(_angle_diff(back[:, [3, 5, 7]], P[:, [3, 5, 7]]) < 1e-9)
    np.testing.assert_allclose(E.fsji_inputs_from_parameters(back), Z, atol=1e-9)


def test_polar_map_clusters_near_origin():
    # uniform radius and angle: the density near the origin is higher than uniform in the disc
    Z = E.fsji_clustered_sample(2000, random_state=0).inputs
    r = np.hypot(Z[:, 2], Z[:, 3]) / 120.0
    # a uniform disc has P(r < 0.25) = 1/16; the polar sample has 1/4
    assert np.mean(r < 0.25) == pytest.approx(0.25, abs=0.03)

"""Vehicle geometry, panel mesh, nozzles and the atmosphere wrapper."""

import math

import numpy as np
import pytest

from fsji_cases.vehicle import DESIGN, Vehicle, atmosphere


def test_table_3_1_properties():
    v = Vehicle.baseline()
    assert (v.length, v.diameter, v.mass, v.x_cg, v.x_ref_moment) == (3.0, 0.13, 85.0, 1.5, 1.5)
    assert v.s_ref == pytest.approx(v.length * v.diameter)
    assert 2 * float(v.radius(1.5)) == pytest.approx(0.13)
    assert v.jets["attitude"].x == pytest.approx(0.25 * v.length)
    assert v.jets["divert"].x == pytest.approx(0.5 * v.length)
    att = v.jets["attitude"]
    # attitude jet on the bottom ray exhausting along -z: thrust up, ahead of the c.g.
    np.testing.assert_allclose(att.position, [0.75, 0.0, -0.065], atol=1e-12)
    np.testing.assert_allclose(att.thrust_direction, [0, 0, 1])
    assert att.side == "bottom" and att.exit_area == pytest.approx(math.pi * 0.02**2 / 4)
    # divert jets off the centerline, symmetric
    assert v.jets["divert"].position[1] == pytest.approx(-v.jets["divert_2"].position[1])
    assert abs(v.jets["divert"].position[1]) > 0.03


def test_profile_is_continuous_tangent_ogive_cylinder_flare():
    v = Vehicle.baseline()
    ln, xf = v.nose_length, v.flare_start
    assert float(v.radius(0.0)) == 0.0
    for xj in (ln, xf):
        assert float(v.radius(xj - 1e-9)) == pytest.approx(float(v.radius(xj + 1e-9)), abs=1e-7)
    # tangent ogive: zero slope at the shoulder, tip half-angle from the ogive radius
    assert float(v.radius_slope(ln - 1e-9)) == pytest.approx(0.0, abs=1e-6)
    rho = (0.065**2 + ln**2) / (2 * 0.065)
    assert v.nose_half_angle == pytest.approx(math.asin(ln / rho), rel=1e-9)
    assert 2 * float(v.radius(3.0)) == pytest.approx(DESIGN["base_diameter"])
    x = np.linspace(0, 3, 301)
    num = np.gradient(v.radius(x), x)
    ok = (np.abs(x - ln) > 0.02) & (np.abs(x - xf) > 0.02) & (x > 0.02)
    np.testing.assert_allclose(v.radius_slope(x)[ok], num[ok], atol=2e-3)


@pytest.mark.parametrize("factory", [Vehicle.baseline, Vehicle.finned])
def test_panel_mesh_geometry(factory):
    v = factory()
    mesh = v.panel_mesh(60, 16)
    nb = 60 * 16
    body = mesh.component == "body"
    assert body.sum() == nb and np.all(body[:nb])
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    # open base: sum of A n over the body = -(base area) along x, nothing across
    s = (mesh.areas[body, None] * mesh.normals[body]).sum(axis=0)
    base = math.pi * float(v.radius(3.0)) ** 2
    np.testing.assert_allclose(s, [-base, 0, 0], atol=1e-12)
    # wetted area of the body of revolution, 2 pi int r sqrt(1 + r'^2) dx
    x = np.linspace(0, 3, 200001)
    r = v.radius(x)
    wet = np.trapezoid(2 * np.pi * r * np.sqrt(1 + v.radius_slope(x) ** 2), x)
    # chordal (flat-quad) areas: sin(h)/h = 0.9936 of the curved area at n_phi = 16
    chord = np.sin(np.pi / 16) / (np.pi / 16)
    assert mesh.areas[body].sum() == pytest.approx(wet * chord, rel=2e-3)
    # outward normals: point away from the axis on the body
    radial = mesh.centroids[body, 1:] / np.linalg.norm(mesh.centroids[body, 1:], axis=1)[:, None]
    assert np.all((radial * mesh.normals[body, 1:]).sum(axis=1) > 0)
    # phi = 0 is the bottom (z < 0) ray
    first = mesh.phi[:16]
    assert np.all(mesh.centroids[:16, 2][np.cos(first) > 0.5] < 0)


def test_finned_mesh_has_fins_and_no_flare():
    v = Vehicle.finned()
    mesh = v.panel_mesh(40, 8)
    assert set(np.unique(mesh.component)) == {"body", "canard", "tail"}
    assert float(v.radius(2.99)) == pytest.approx(0.065)
    fins = mesh.component != "body"
    # flat plates: the two faces cancel for uniform pressure
    np.testing.assert_allclose((mesh.areas[fins, None] * mesh.normals[fins]).sum(0), 0, atol=1e-12)


def test_mesh_bad_input():
    v = Vehicle.baseline()
    with pytest.raises(ValueError, match="n_phi"):
        v.panel_mesh(20, 5)
    with pytest.raises(ValueError, match="n_x"):
        v.panel_mesh(2, 8)
    with pytest.raises(ValueError, match="diameter"):
        Vehicle.baseline(diameter=-0.1)
    with pytest.raises(ValueError, match="flare_start"):
        Vehicle.baseline(flare_start=0.1)


def test_atmosphere_matches_ambiance_and_rejects_out_of_range():
    from ambiance import Atmosphere

    st = atmosphere(21300.0)
    ref = Atmosphere(21300.0)
    assert st.pressure == pytest.approx(float(ref.pressure[0]))
    assert st.temperature == pytest.approx(float(ref.temperature[0]))
    assert st.density == pytest.approx(float(ref.density[0]))
    assert st.speed_of_sound == pytest.approx(float(ref.speed_of_sound[0]))
    arr = atmosphere([0.0, 12192.0])
    assert arr.pressure.shape == (2,) and arr.pressure[0] == pytest.approx(101325.0)
    with pytest.raises(ValueError, match="h_m.*range"):
        atmosphere(90000.0)
    with pytest.raises(ValueError, match="h_m"):
        atmosphere(float("nan"))


def test_public_surface_and_modal_values():
    import fsji_cases.vehicle as fv

    for name in fv.__all__:
        assert getattr(fv, name) is not None
    from fsji_cases.vehicle import BeamStructure

    v = Vehicle.baseline()
    mesh = v.panel_mesh(30, 8)
    modes = BeamStructure(v).modes(2)
    phi, dphi = mesh.modal(modes)
    assert phi.shape == (mesh.n_panels, 2) and dphi.shape == (mesh.n_panels, 2)
    ref, dref = modes.at(mesh.x)
    np.testing.assert_allclose(phi, ref)
    np.testing.assert_allclose(dphi, dref)


def test_vehicle_and_aero_model_pickle_for_process_executors():
    import pickle

    from fsji_cases.vehicle import AeroModel, BeamStructure

    v = Vehicle.baseline()
    v2 = pickle.loads(pickle.dumps(v))
    assert v2 == v and hash(v2) == hash(v)
    with pytest.raises(TypeError):
        v.jets["extra"] = None
    aero = AeroModel(v, BeamStructure(v).modes(2), n_x=20, n_phi=8)
    a2 = pickle.loads(pickle.dumps(aero))
    ref = aero.loads(3.0, 5000.0, 220.0, 0.1).CN
    assert a2.loads(3.0, 5000.0, 220.0, 0.1).CN == pytest.approx(ref)

"""Viscous crossflow (Allen & Perkins; Jorgensen NASA TR R-474) on the panel model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsji_cases.vehicle.aero import AeroModel
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.crossflow import (
    ViscousCrossflow,
    crossflow_drag_coefficient,
    crossflow_efficiency,
    jorgensen_normal_force,
)
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.structure import BeamStructure

P, T = 4500.0, 217.0


@pytest.fixture(scope="module")
def ogive():
    """The project's ogive-cylinder (3-caliber tangent ogive, L/D 23, no flare, no fins)."""
    return Vehicle._make("ogive", flare=False, fins=())


def _planform(model):
    nb = model._n_body
    return float(
        np.sum(model.mesh.areas[:nb] * np.abs(np.repeat(model._ring_b, model.n_phi))) / math.pi
    )


def test_jorgensen_small_incidence_slope_is_slender_body(ogive):
    ab = math.pi * ogive.radius_body**2
    da = 1e-8  # the viscous term is O(alpha^2): its share of the difference slope is O(da)
    cn = jorgensen_normal_force(np.array([-da, da]), 3.0, ab, 0.37, ogive.s_ref, 23.0)
    slope = (cn[1] - cn[0]) / (2 * da)
    assert slope == pytest.approx(2.0 * ab / ogive.s_ref, rel=1e-5)  # C_N_alpha = 2 A_b/A_ref
    assert jorgensen_normal_force(0.0, 3.0, ab, 0.37, ogive.s_ref, 23.0) == 0.0


def test_tables_are_the_published_shapes():
    assert crossflow_drag_coefficient(0.2) == pytest.approx(1.2)  # subcritical cylinder
    assert crossflow_drag_coefficient([1.0]).item() == pytest.approx(1.7)  # transonic peak
    assert crossflow_drag_coefficient(3.0) < crossflow_drag_coefficient(1.0)
    assert 0.6 < crossflow_efficiency(23.0) < 0.75
    with pytest.raises(ValueError, match="eta"):
        ViscousCrossflow(eta=1.5).efficiency(Vehicle.baseline())


@pytest.mark.parametrize("mach", [2.0, 3.0])
@pytest.mark.parametrize("windward", ["tangent-cone", "shock-expansion"])
def test_crossflow_normal_force_is_jorgensens_viscous_term(ogive, mach, windward):
    """The added normal force of the panel model equals the viscous term of Jorgensen's
    body-alone correlation (NASA TR R-474, Eq. 1) for the ogive-cylinder at Mach 2 and 3,
    5-20 deg, within 1 % (the panel planform is the body's; the pitot cap and the
    leeward base-pressure floor move or clip a little force at the larger angles)."""
    on = AeroModel(ogive, windward=windward, crossflow=True)
    off = AeroModel(ogive, windward=windward)
    ap = _planform(on)
    assert ap == pytest.approx(ogive.length * ogive.diameter, rel=0.06)  # ogive nose
    for deg in (5.0, 10.0, 20.0):
        a = math.radians(deg)
        added = on.loads(mach, P, T, a).CN - off.loads(mach, P, T, a).CN
        jg = jorgensen_normal_force(a, mach, 0.0, ap, ogive.s_ref, ogive.length / ogive.diameter)
        # CN is along the body normal; the crossflow force is normal to the axis too
        assert added == pytest.approx(float(jg), rel=1e-2)


def test_crossflow_vanishes_at_zero_incidence_and_is_odd():
    veh = Vehicle.baseline()
    modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(1)
    for inc in ("newtonian-increment", "slender-body"):  # the default and the linear option
        a0 = AeroModel3D(veh, modes, n_x=40, n_phi=16, incidence=inc)
        b0 = AeroModel3D(veh, modes, n_x=40, n_phi=16, crossflow=False, incidence=inc)
        np.testing.assert_array_equal(
            a0.loads(3.0, P, T, 0.0).panel_pressure, b0.loads(3.0, P, T, 0.0).panel_pressure
        )
    # the pure viscous term (on the local-inclination kernels it is added in full)
    kw = dict(n_x=40, n_phi=16, incidence="local-inclination")
    on = AeroModel3D(veh, modes, **kw)
    off = AeroModel3D(veh, modes, crossflow=False, **kw)
    np.testing.assert_array_equal(
        on.loads(3.0, P, T, 0.0).panel_pressure, off.loads(3.0, P, T, 0.0).panel_pressure
    )
    a, b = math.radians(12.0), math.radians(7.0)
    c = on.loads(3.0, P, T, a, beta=b).coefficients
    m = on.loads(3.0, P, T, a, beta=-b).coefficients
    n = on.loads(3.0, P, T, -a, beta=b).coefficients
    for k in ("C_X", "C_Z", "C_MY"):
        assert c[k] == pytest.approx(m[k], rel=1e-10)
    for k in ("C_Y", "C_MZ"):
        assert c[k] == pytest.approx(-m[k], rel=1e-10)
        assert c[k] == pytest.approx(n[k], rel=1e-10)
    for k in ("C_Z", "C_MY"):
        assert c[k] == pytest.approx(-n[k], rel=1e-10)
    # the crossflow force grows like sin^2: a nonlinear normal force
    cn = [on.loads(3.0, P, T, math.radians(d)).CN - off.loads(3.0, P, T, math.radians(d)).CN
          for d in (5.0, 10.0)]  # fmt: skip
    a5, a10 = math.radians(5.0), math.radians(10.0)
    cdc = crossflow_drag_coefficient(3.0 * math.sin(a10)) / crossflow_drag_coefficient(
        3.0 * math.sin(a5)
    )
    assert cn[1] / cn[0] == pytest.approx(cdc * (math.sin(a10) / math.sin(a5)) ** 2, rel=0.02)


def test_crossflow_reaches_the_generalized_forces():
    veh = Vehicle.baseline()
    modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(1)
    on = AeroModel3D(veh, modes, n_x=40, n_phi=16)
    off = AeroModel3D(veh, modes, n_x=40, n_phi=16, crossflow=False)
    a = math.radians(15.0)
    q_on, q_off = on.loads(3.0, P, T, a).generalized_forces, off.loads(3.0, P, T, a)
    assert abs(q_on[0] - q_off.generalized_forces[0]) > 1e-3 * abs(q_off.generalized_forces[0])


def test_bad_crossflow_option():
    with pytest.raises(ValueError, match="crossflow"):
        AeroModel(Vehicle.baseline(), crossflow="yes")

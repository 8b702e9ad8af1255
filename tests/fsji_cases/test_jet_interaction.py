"""Tests of the semi-empirical jet-interaction model (dissertation Sec. 2.3.1, 4.1)."""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from fsji_cases.jet_interaction import (
    FlowStraighteningProfile,
    ForwardStepProfile,
    FreeStream,
    JetConditions,
    JetInteractionModifier,
    SemiEmpiricalJI,
    ThrustEnergy,
    deflection_for_pressure_ratio,
    flat_plate_case,
    flat_plate_distributions,
    flat_plate_summary,
    prandtl_meyer,
    prandtl_meyer_expansion_ratio,
)


def _fixed_energy(value):
    return lambda flow, jet: value


# --------------------------------------------------------------- gas dynamics
def test_sonic_nozzle_relations_hand_computed():
    jet = JetConditions(1.0e6, 300.0, 0.01)
    assert jet.exit_pressure == pytest.approx(0.528281788e6, rel=1e-8)
    assert jet.exit_temperature == pytest.approx(250.0)
    area = math.pi * 0.01**2 / 4
    mdot = 1.0e6 * area * math.sqrt(1.4 / (287.05 * 300.0)) * (2 / 2.4) ** 3.0
    assert jet.mass_flow == pytest.approx(mdot, rel=1e-10)
    ue = math.sqrt(1.4 * 287.05 * 250.0)
    assert jet.thrust(2.0e4) == pytest.approx(
        mdot * ue + (jet.exit_pressure - 2.0e4) * area, rel=1e-12
    )


def test_separation_angle_against_pygasflow_and_notes():
    # physics notes: alpha_s for p_p1/p_inf = 1 + M/2 is 13.14 deg (M 2), 13.04 (M 3), 12.24 (M 4)
    for m, want in [(2.0, 13.14), (3.0, 13.04), (4.0, 12.24)]:
        got = math.degrees(deflection_for_pressure_ratio(m, 1 + m / 2))
        assert got == pytest.approx(want, abs=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        shockwave_solver = pytest.importorskip("pygasflow").shockwave_solver

        beta = math.degrees(math.asin(math.sqrt(1 + 2.4 / 2.8 * 1.0) / 2.0))
        ref = shockwave_solver("mu", 2.0, "beta", beta, to_dict=True)
    assert math.degrees(deflection_for_pressure_ratio(2.0, 2.0)) == pytest.approx(
        float(ref["theta"]), abs=1e-9
    )


def test_prandtl_meyer_hand_values():
    assert math.degrees(float(prandtl_meyer(2.0))) == pytest.approx(26.37976, abs=1e-4)
    for bad in (0.5, float("nan")):
        with pytest.raises(ValueError, match="mach"):
            prandtl_meyer(bad)
    # expansion M 2 by 10 deg: nu = 36.38 deg -> M2 = 2.3848; p2/p1 from isentropic relation
    m2 = 2.38478
    want = ((1 + 0.2 * 4) / (1 + 0.2 * m2**2)) ** 3.5
    assert prandtl_meyer_expansion_ratio(2.0, math.radians(10)) == pytest.approx(want, rel=2e-4)


# --------------------------------------------------------------- equations
def test_plateau_pressures_eq_2_20_2_21():
    p1, p2 = SemiEmpiricalJI.plateau_pressures(FreeStream(2.0, 1.0e4, 200.0))
    assert p1 == pytest.approx(2.0e4)  # (M/2 + 1) p
    assert p2 == pytest.approx(2.3e4)  # 1.3 (p1 - p) + p


def test_shock_height_step_and_separation_eq_2_22_to_2_24():
    flow = FreeStream(2.0, 1.0e4, 200.0)
    jet = JetConditions(1.0e6, 300.0, 0.01)
    prm = SemiEmpiricalJI().parameters(flow, jet)
    h_s = 0.7 * 0.01 * math.sqrt(1.4 * 1.0 * 0.528281788e6 / 2.3e4)  # Eq. 2.22, p_b = p_p2
    assert prm.shock_height == pytest.approx(h_s, rel=1e-8)
    assert prm.step_height == pytest.approx(1.36 * prm.shock_height, rel=1e-14)  # Eq. 2.23
    a_s = math.radians(13.143932312541128)
    assert prm.separation_distance == pytest.approx(
        1.36 * h_s / math.tan(a_s), rel=1e-9
    )  # Eq. 2.24


def test_blast_front_eq_2_25_to_2_27_hand_computed():
    flow = FreeStream(2.0, 1.0e4, 200.0)
    jet = JetConditions(1.0e6, 300.0, 0.01)
    c = math.sqrt(1.4 * 287.05 * 200.0)
    u = 2.0 * c
    r0 = math.sqrt(100.0 / (2 * math.pi * 1.0e4))  # Eq. 2.27 with E = 100 J/m
    x = 0.3
    cyl = SemiEmpiricalJI(energy=_fixed_energy(100.0), front_origin="jet").parameters(flow, jet)
    assert cyl.blast_length == pytest.approx(r0, rel=1e-12)
    want = (c**2 * r0**2 / 0.596) ** 0.25 * math.sqrt(2 * x / u)
    assert float(cyl.front_radius(x)) == pytest.approx(want, rel=1e-12)
    # Eq. 2.25 is satisfied by the cylindrical solution: (C/U)^2 (R0/R)^2 = J0 with U = dR/dt
    t = x / u
    dRdt = want / (2 * t)
    assert (c / dRdt) ** 2 * (r0 / want) ** 2 == pytest.approx(0.596, rel=1e-10)
    printed = SemiEmpiricalJI(
        energy=_fixed_energy(100.0), front_origin="jet", front_form="as-printed"
    )
    want_p = (c**2 * r0**3 / 0.596) ** (1 / 6) * math.sqrt(2 * x / u)  # Eq. 2.26 verbatim (SI)
    assert float(printed.parameters(flow, jet).front_radius(x)) == pytest.approx(want_p, rel=1e-12)


def test_lateral_front_grows_as_sqrt_x():
    flow, jet = flat_plate_case(1)
    prm = SemiEmpiricalJI().parameters(flow, jet)
    d = np.array([0.01, 0.04, 0.09, 0.16])
    r = prm.front_radius(prm.front_origin + d)
    np.testing.assert_allclose(r / r[0], [1, 2, 3, 4], rtol=1e-12)
    assert float(prm.front_radius(prm.front_origin - 0.01)) == 0.0


def test_broadwell_energy_definition():
    flow, jet = flat_plate_case(1)
    prm = SemiEmpiricalJI().parameters(flow, jet)
    u = flow.velocity
    assert prm.energy == pytest.approx(
        2 * jet.mass_flow * (1004.675 * 296.0 + 0.5 * u * u) / u, rel=1e-6
    )
    other = SemiEmpiricalJI(energy=ThrustEnergy()).parameters(flow, jet)
    assert other.energy == pytest.approx(jet.thrust(flow.pressure))
    assert other.front_coefficient < prm.front_coefficient  # swappable, and it matters


# --------------------------------------------------------------- profiles
def test_streamwise_profile_plateaus_and_wake():
    flow, jet = flat_plate_case(2)
    model = SemiEmpiricalJI()
    prm = model.parameters(flow, jet)
    xs, hs = prm.separation_distance, prm.shock_height
    r = model.pressure_ratio(
        prm, np.array([-2.0 * xs, -0.7 * xs, -0.1 * xs, 0.5 * hs, 20 * hs]), 0.0
    )
    np.testing.assert_allclose(
        r, [1.0, prm.plateau1_ratio, prm.plateau2_ratio, prm.wake_ratio, 1.0], rtol=1e-12
    )
    # wake = Prandtl-Meyer expansion of the free stream by alpha_s
    assert prm.wake_ratio == pytest.approx(
        prandtl_meyer_expansion_ratio(flow.mach, prm.separation_angle)
    )
    assert 0 < prm.wake_ratio < 1
    fixed = SemiEmpiricalJI(downstream=FlowStraighteningProfile(wake_ratio=0.3)).parameters(
        flow, jet
    )
    assert fixed.wake_ratio == 0.3


def test_lateral_plateau_is_ten_thirteenths_of_inside_pressure():
    flow, jet = flat_plate_case(1)
    model = SemiEmpiricalJI()
    prm = model.parameters(flow, jet)
    x = -0.1 * prm.separation_distance  # inside: second plateau
    r_in = float(model.pressure_ratio(prm, x, 0.0))
    big_r = float(prm.front_radius(x))
    y_out = big_r + 0.7 * prm.separation_distance  # on the lateral first plateau
    assert float(model.pressure_ratio(prm, x, y_out)) == pytest.approx(10 / 13 * r_in, rel=1e-12)
    assert float(model.pressure_ratio(prm, x, 0.999 * big_r)) == pytest.approx(r_in)
    # continuous across the front for compressions
    assert float(model.pressure_ratio(prm, x, 1.001 * big_r)) == pytest.approx(r_in)


def test_far_field_tends_to_one_and_shapes_broadcast():
    flow, jet = flat_plate_case(2)
    model = SemiEmpiricalJI()
    prm = model.parameters(flow, jet)
    L = 100 * prm.separation_distance
    x = np.array([[-L], [L], [0.0], [L]])
    y = np.array([0.0, 0.3 * L, L])
    r = model.pressure_ratio(prm, x, y)
    assert r.shape == (4, 3)
    np.testing.assert_allclose(r[[0, 1, 3]], 1.0, atol=1e-12)
    np.testing.assert_allclose(r[2, 1:], 1.0, atol=1e-12)


def test_bad_profile_and_options_raise():
    flow, jet = flat_plate_case(1)
    with pytest.raises(ValueError, match="break points"):
        SemiEmpiricalJI(upstream=ForwardStepProfile(rise_end=1.5)).parameters(flow, jet)
    with pytest.raises(ValueError, match="front_form"):
        SemiEmpiricalJI(front_form="spherical").parameters(flow, jet)
    with pytest.raises(ValueError, match="lateral_plateau"):
        SemiEmpiricalJI(lateral_plateau=1.3).parameters(flow, jet)


# --------------------------------------------------------------- bad input
def test_nonpositive_pressure_ratio_raises():
    with pytest.raises(ValueError, match="pressure_ratio"):
        JetConditions.from_pressure_ratio(0.0, 1e4, 300.0, 0.01)
    with pytest.raises(ValueError, match="total_pressure"):
        JetConditions(-5.0, 300.0, 0.01)


def test_subsonic_free_stream_raises():
    with pytest.raises(ValueError, match="mach.*supersonic"):
        FreeStream(0.8, 1e4, 200.0)
    with pytest.raises(ValueError, match="mach"):
        FreeStream(1.0, 1e4, 200.0)


# --------------------------------------------------------------- flat plate
def test_flat_plate_tables():
    s = flat_plate_summary()
    assert list(s["test"]) == [1, 2]
    np.testing.assert_allclose(s["plateau1_ratio"], [1 + 2.01 / 2, 1 + 2.61 / 2])
    # higher PR -> taller terminal shock and longer separation
    assert s["h_s_over_b"].iloc[1] > s["h_s_over_b"].iloc[0]
    assert s["x_s_over_b"].iloc[1] > s["x_s_over_b"].iloc[0]
    d = flat_plate_distributions(n=41)
    assert set(d["direction"]) == {"streamwise", "spanwise"}
    sw = d[(d.test == 1) & (d.direction == "streamwise")]
    assert sw["p_ratio"].max() == pytest.approx(s["plateau2_ratio"].iloc[0])
    assert sw["p_ratio"].min() == pytest.approx(s["wake_ratio"].iloc[0], rel=1e-6)


# --------------------------------------------------------------- on a body
def _cylinder_mesh(n_x=60, n_phi=48, length=3.0, radius=0.065):
    xe = np.linspace(0, length, n_x + 1)
    pe = np.linspace(-np.pi, np.pi, n_phi + 1)
    xc = 0.5 * (xe[1:] + xe[:-1])
    pc = 0.5 * (pe[1:] + pe[:-1])
    X, P = np.meshgrid(xc, pc, indexing="ij")
    x, phi = X.ravel(), P.ravel()
    # body axes: x aft, y, z up; phi = 0 on the bottom (windward) ray
    normals = np.column_stack([np.zeros_like(x), np.sin(phi), -np.cos(phi)])
    centroids = np.column_stack([x, radius * np.sin(phi), -radius * np.cos(phi)])
    areas = np.full(x.shape, (length / n_x) * radius * 2 * np.pi / n_phi)
    return SimpleNamespace(
        x=x,
        phi=phi,
        normals=normals,
        centroids=centroids,
        areas=areas,
        component=np.array(["body"] * x.size),
    )


def _jet(x=0.75, direction=(0.0, 0.0, -1.0), p0=2.0e6, on=True):
    nozzle = SimpleNamespace(x=x, direction=direction, exit_diameter=0.01)
    return SimpleNamespace(nozzle=nozzle, p0=p0, T0=300.0, gamma=1.4, on=on)


def _flow(mach=3.0, alpha=0.0):
    return SimpleNamespace(
        mach=mach, p_inf=4500.0, T_inf=217.0, gamma=1.4, alpha=alpha, velocity=mach * 295.0
    )


def test_modifier_jet_off_returns_exact_jet_off_pressures():
    mesh = _cylinder_mesh(20, 16)
    p = np.linspace(3000.0, 9000.0, mesh.x.size)
    mod = JetInteractionModifier()
    for jets in (None, [], [_jet(on=False)]):
        out = mod(mesh, _flow(), p, jets)
        assert out is not p
        np.testing.assert_array_equal(out, p)


def test_modifier_on_cylinder_symmetric_and_bounded():
    mesh = _cylinder_mesh()
    p = np.full(mesh.x.size, 4500.0)
    mod = JetInteractionModifier(local_conditions=False)
    out = mod(mesh, _flow(), p, [_jet()])
    ratio = out / p
    prm = mod.model.parameters(FreeStream(3.0, 4500.0, 217.0), JetConditions(2.0e6, 300.0, 0.01))
    assert ratio.max() == pytest.approx(prm.plateau2_ratio)
    assert ratio.min() == pytest.approx(prm.wake_ratio, rel=1e-6)
    # mirror symmetry about the jet ray (phi -> -phi)
    R = ratio.reshape(60, 48)
    np.testing.assert_allclose(R, R[:, ::-1], rtol=1e-12)
    # far upstream and on the far side of the body: unchanged
    assert np.all(R[0] == 1.0)
    # a top jet sees the mirrored pattern
    top = mod(mesh, _flow(), p, [_jet(direction=(0.0, 0.0, 1.0))]) / p
    np.testing.assert_allclose(top.reshape(60, 48)[:, 24:], R[:, :24][:, ::-1][:, ::-1], rtol=1e-12)


def test_modifier_bad_input_raises():
    mesh = _cylinder_mesh(20, 16)
    p = np.full(mesh.x.size, 4500.0)
    mod = JetInteractionModifier()
    with pytest.raises(ValueError, match="off the surface"):
        mod(mesh, _flow(), p, [_jet(x=5.0)])
    with pytest.raises(ValueError, match="off the surface"):
        mod(mesh, _flow(), p, [_jet(direction=(1.0, 0.0, 0.0))])  # along the body, not out of it
    with pytest.raises(ValueError, match="total_pressure"):
        mod(mesh, _flow(), p, [_jet(p0=0.0)])
    with pytest.raises(ValueError, match="supersonic"):
        mod(mesh, _flow(mach=0.9), p, [_jet()])
    with pytest.raises(ValueError, match="p_local"):
        mod(mesh, _flow(), p[:-1], [_jet()])


def test_modifier_local_conditions_windward_vs_leeward():
    mesh = _cylinder_mesh(40, 32)
    # windward bottom panels at higher pressure than leeward top ones
    p = 4500.0 * (1.0 + 2.0 * np.clip(np.cos(mesh.phi), 0, None))
    mod = JetInteractionModifier()
    bottom = mod.locate(mesh, _flow(alpha=0.3), p, _jet())
    top = mod.locate(mesh, _flow(alpha=0.3), p, _jet(direction=(0.0, 0.0, 1.0)))
    assert bottom.local_flow.mach < top.local_flow.mach  # compressed windward flow is slower
    assert bottom.local_flow.pressure > top.local_flow.pressure
    assert abs(bottom.phi) < 0.1 and abs(abs(top.phi) - np.pi) < 0.1
    assert bottom.flow_angle == pytest.approx(0.0, abs=0.1)


def test_modifier_keeps_far_side_of_body_untouched():
    mesh = _cylinder_mesh(40, 32)
    p = np.full(mesh.x.size, 4500.0)
    ratio = JetInteractionModifier()(mesh, _flow(), p, [_jet(p0=5e6)]) / p
    far = np.cos(mesh.phi) < -1e-6  # top half, facing away from a bottom jet
    assert np.all(ratio[far] == 1.0)
    assert np.any(ratio[~far] != 1.0)
    wrap = JetInteractionModifier(jet_side_only=False)(mesh, _flow(), p, [_jet(p0=5e6)]) / p
    assert np.any(wrap[far] != 1.0)  # the flat-plate footprint alone wraps around


def test_amplification_on_the_vehicles_and_svm():
    import pandas as pd

    from fsji_cases.jet_interaction import amplification_factors, fit_linear_svm
    from fsji_cases.vehicle.aero import AeroModel
    from fsji_cases.vehicle.geometry import Vehicle

    res = {}
    for name in ("baseline", "finned"):
        veh = getattr(Vehicle, name)()
        aero = AeroModel(veh, None, n_x=40, n_phi=16, pressure_modifier=JetInteractionModifier())
        noz = veh.jets["attitude"]
        r = amplification_factors(
            aero, noz, mach=3.0, p_inf=4500.0, T_inf=217.0, alpha=0.0, p0=1.0e6
        )
        jet = JetConditions(1.0e6, 300.0, noz.exit_diameter)
        assert r.thrust_normal == pytest.approx(jet.thrust(4500.0))  # bottom jet pushes up
        assert r.thrust_moment == pytest.approx(r.thrust_normal * (veh.x_cg - noz.x))
        assert r.k_normal == pytest.approx(1 + r.ji_normal / r.thrust_normal)
        assert r.k_normal > 1.0  # separation ahead of the jet amplifies at alpha = 0
        res[name] = r
        if name == "finned":
            # the lower face of the horizontal canards (phi = 90 deg) sees the interaction
            on = aero.loads(3.0, 4500.0, 217.0, 0.0, jets=[_state(noz)])
            off = aero.loads(3.0, 4500.0, 217.0, 0.0)
            m = aero.mesh
            canard = (m.component == "canard") & np.isclose(np.cos(m.phi), 0.0, atol=1e-9)
            low = canard & (m.normals[:, 2] < -0.5)
            up = canard & (m.normals[:, 2] > 0.5)
            ratio = on.panel_pressure / off.panel_pressure
            assert np.all(ratio[up] == 1.0) and np.any(ratio[low] > 1.0)
    assert res["finned"].k_normal > res["baseline"].k_normal  # jet-fin amplification
    # a divert jet at the c.g. has no ideal-jet moment: K_moment undefined, not a crash
    veh = Vehicle.baseline()
    noz = veh.jets["attitude"]
    import dataclasses

    at_cg = dataclasses.replace(noz, x=veh.x_cg)
    aero = AeroModel(veh, None, n_x=40, n_phi=16, pressure_modifier=JetInteractionModifier())
    r = amplification_factors(aero, at_cg, mach=3.0, p_inf=4500.0, T_inf=217.0, alpha=0.0, p0=1e6)
    assert r.thrust_moment == 0.0 and np.isnan(r.k_moment) and np.isfinite(r.k_normal)
    with pytest.raises(ValueError, match="direction"):
        amplification_factors(
            aero,
            dataclasses.replace(noz, direction=(0.0, 0.0, 0.0)),
            mach=3.0,
            p_inf=4500.0,
            T_inf=217.0,
            alpha=0.0,
            p0=1e6,
        )
    df = pd.DataFrame(
        {"a": [-2.0, -1.0, 1.0, 2.0], "b": [0.0, 1.0, 0.0, 1.0], "K": [0.5, 0.8, 1.2, 1.5]}
    )
    fit = fit_linear_svm(df, ("a", "b"), "K")
    assert fit.accuracy == 1.0 and fit.n_gain == 2
    assert np.all(np.sign(fit.decision(df[["a", "b"]])) == [-1, -1, 1, 1])
    assert fit_linear_svm(df.assign(K=2.0), ("a", "b"), "K") is None


def _state(nozzle, p0=1.0e6):
    from fsji_cases.vehicle.aero import JetState

    return JetState(nozzle, p0, 300.0)


def test_modifier_crossflow_rotation_for_off_ray_jet():
    mesh = _cylinder_mesh(60, 48)
    p = np.full(mesh.x.size, 4500.0)
    phi_j = np.radians(30.0)
    side = _jet(direction=(0.0, np.sin(phi_j), -np.cos(phi_j)))
    mod = JetInteractionModifier(local_conditions=False)
    at_zero = mod.locate(mesh, _flow(alpha=0.0), p, side)
    tilted = mod.locate(mesh, _flow(alpha=0.4), p, side)
    assert at_zero.flow_angle == 0.0
    want = math.atan2(math.sin(0.4) * math.sin(at_zero.phi), math.cos(0.4))
    assert tilted.flow_angle == pytest.approx(want) and tilted.flow_angle > 0
    assert at_zero.phi == pytest.approx(phi_j, abs=np.radians(4))
    # the rotated pattern is no longer mirror-symmetric about the jet ray
    r0 = mod.jet_ratio(mesh, _flow(alpha=0.0), p, side).reshape(60, 48)
    r1 = mod.jet_ratio(mesh, _flow(alpha=0.4), p, side).reshape(60, 48)
    assert not np.allclose(r0, r1)


def test_modifier_bad_options_raise():
    mesh = _cylinder_mesh(20, 16)
    p = np.full(mesh.x.size, 4500.0)
    with pytest.raises(ValueError, match="min_local_mach"):
        JetInteractionModifier(min_local_mach=1.1)(mesh, _flow(), p, [_jet()])
    bad = SimpleNamespace(nozzle=_jet().nozzle, p0=None, T0=300.0, on=True)
    with pytest.raises(ValueError, match="p0"):
        JetInteractionModifier()(mesh, _flow(), p, [bad])

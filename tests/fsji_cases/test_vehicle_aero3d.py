"""3-D steady loads (issue 11 sec. 1): alpha and beta, bending in two planes, three jets."""

import math

import numpy as np
import pandas as pd
import pytest

from fsji_cases.jet_interaction import JetInteractionModifier
from fsji_cases.vehicle import AeroModel, BeamStructure, JetState, Vehicle, atmosphere
from fsji_cases.vehicle.aero3d import (
    COEFFICIENTS,
    AeroModel3D,
    alpha_beta_from_incidence,
    flow_direction,
    incidence_roll,
    jet_thrust_loads,
    roll_matrix,
)

ATM = atmosphere(21300.0)
P, T = ATM.pressure, ATM.temperature


@pytest.fixture(scope="module")
def modes(veh):
    return BeamStructure(veh).modes(2)


@pytest.fixture(scope="module")
def model(veh, modes):
    return AeroModel3D(veh, modes)


@pytest.mark.parametrize(
    "tabulated, windward, crossflow",
    [(True, "tangent-cone", True), (False, "tangent-cone", True), (True, "shock-expansion", False)],
)
def test_beta_zero_reproduces_the_longitudinal_model(veh, modes, tabulated, windward, crossflow):
    kw = dict(tabulated=tabulated, windward=windward, crossflow=crossflow)
    old = AeroModel(veh, modes, pressure_modifier=JetInteractionModifier(), **kw)
    # the 2-D model's incidence treatment (every panel at its local inclination)
    new = AeroModel3D(veh, modes, incidence="local-inclination", **kw)
    eta = modes.eta_for_tip_deflection(0.01, veh.length)
    for alpha, q, eta_dot, p0 in [(0.1, 0.2, [0.1, 0.0], 1e6), (-0.3, 0.0, None, None)]:
        jets_old = [JetState(veh.jets["attitude"], p0, 300.0)] if p0 else None
        a = old.loads(3.0, P, T, alpha, q, eta, eta_dot, jets=jets_old)
        b = new.loads_at(
            3.0,
            P,
            T,
            alpha,
            0.0,
            eta=eta,
            eta_dot=eta_dot,
            rates=(0.0, q, 0.0),
            jets={"attitude": p0} if p0 else None,
        )
        np.testing.assert_allclose(b.panel_pressure, a.panel_pressure, rtol=1e-11)
        for name in ("CN", "CA", "Cm", "CL", "CD"):
            assert b.coefficients[name] == pytest.approx(getattr(a, name), rel=1e-11, abs=1e-14)
        np.testing.assert_allclose(b.generalized_forces[:2], a.generalized_forces, rtol=1e-10)
        # the pitch-plane condition has no lateral loads
        for name in ("C_Y", "C_MX", "C_MZ"):
            assert abs(b.coefficients[name]) < 1e-12
        np.testing.assert_allclose(b.generalized_forces[2:], 0.0, atol=1e-9)


def test_frames_and_names(model):
    ld = model.loads_altitude(21300.0, 3.0, 0.1, 0.0)
    c = ld.coefficients
    assert set(COEFFICIENTS) <= set(c)
    assert c["C_Z"] == -c["CN"] and c["C_X"] == -c["CA"] and c["C_MY"] == c["Cm"]
    assert c["C_Z"] < 0 and c["C_MY"] < 0  # lift up = -z (dissertation frame); stable
    # positive sideslip = wind from starboard -> side force to port (C_Y < 0), weathercock
    # stability (the nose turns into the wind: C_MZ > 0 for beta > 0)
    ld = model.loads_altitude(21300.0, 3.0, 0.0, 0.1)
    assert ld.C_Y < 0 and ld.C_MZ > 0
    np.testing.assert_allclose(ld.p_over_q, ld.panel_pressure / ld.dynamic_pressure)
    # cp = (p - p_inf)/q: exactly zero on shadowed cylinder panels, round-off in p/q - p_inf/q
    np.testing.assert_allclose(
        ld.cp, ld.p_over_q - ld.p_inf / ld.dynamic_pressure, rtol=1e-7, atol=1e-12
    )


@pytest.mark.parametrize("angles", ["polar", "aircraft"])
def test_angle_conventions(angles):
    assert np.array_equal(flow_direction(0.3, 0.0, angles), [math.cos(0.3), 0, math.sin(0.3)])
    for a, b in [(0.2, 0.3), (-1.0, 0.5), (1.9, -0.4)]:
        v = flow_direction(a, b, angles)
        assert np.linalg.norm(v) == pytest.approx(1.0)
        s, r = incidence_roll(a, b, angles)
        a2, b2 = alpha_beta_from_incidence(s, r, angles)
        np.testing.assert_allclose(flow_direction(a2, b2, angles), v, atol=1e-12)
        # the flow at (sigma, roll) is the (sigma, 0) flow rolled by the roll angle
        np.testing.assert_allclose(roll_matrix(r) @ flow_direction(s, 0.0, angles), v, atol=1e-12)
    # the two conventions agree to first order
    np.testing.assert_allclose(
        flow_direction(1e-4, 2e-4, "polar"), flow_direction(1e-4, 2e-4, "aircraft"), atol=1e-7
    )
    assert incidence_roll(0.0, 0.4, "polar")[0] == pytest.approx(0.4)


def _rotated(model, sigma, roll, **kw):
    a, b = alpha_beta_from_incidence(sigma, roll)
    return model.loads_altitude(21300.0, 3.0, a, b, **kw)


def test_finless_body_rotation_equivalence(veh, modes):
    model = AeroModel3D(veh, modes, n_x=40, n_phi=16)
    sigma = 0.25
    ref = model.loads_altitude(21300.0, 3.0, sigma, 0.0)
    # roll angles that map the 16-sector mesh onto itself: equal to round-off
    for k in (1, 3, 4, 8, -5):
        roll = k * 2.0 * math.pi / 16
        ld = _rotated(model, sigma, roll)
        R = roll_matrix(roll)
        scale = np.abs(ref.force).max()
        np.testing.assert_allclose(ld.force, R @ ref.force, atol=1e-10 * scale)
        np.testing.assert_allclose(ld.moment, R @ ref.moment, atol=1e-10 * scale * 3)
        assert math.hypot(ld.C_Y, ld.C_Z) == pytest.approx(ref.CN, rel=1e-10)
    # any roll angle: equal to the azimuthal discretization error
    for roll in (0.3, 1.0, -2.5):
        ld = _rotated(model, sigma, roll)
        R = roll_matrix(roll)
        np.testing.assert_allclose(ld.force, R @ ref.force, atol=3e-3 * np.abs(ref.force).max())
    # a deformed body rolled by 90 deg: longitudinal bending becomes lateral bending
    eta = modes.eta_for_tip_deflection(0.02, veh.length)
    ref = model.loads_altitude(21300.0, 3.0, sigma, 0.0, eta=eta)
    ld = _rotated(model, sigma, 0.5 * math.pi, eta_lat=-eta)
    R = roll_matrix(0.5 * math.pi)
    scale = np.abs(ref.force).max()
    np.testing.assert_allclose(ld.force, R @ ref.force, atol=1e-9 * scale)
    np.testing.assert_allclose(ld.moment, R @ ref.moment, atol=3e-9 * scale)
    k = modes.n_modes
    np.testing.assert_allclose(
        ld.generalized_forces[k:], -ref.generalized_forces[:k], rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(ld.generalized_forces[:k], 0.0, atol=1e-8 * scale)


def test_finned_body_keeps_cruciform_symmetry():
    model = AeroModel3D(Vehicle.finned())
    sigma = 0.2
    ref = model.loads_altitude(21300.0, 3.0, sigma, 0.0)
    for k in (1, 2, 3):  # 90, 180, 270 deg: the + fin set maps onto itself
        roll = k * 0.5 * math.pi
        ld = _rotated(model, sigma, roll)
        R = roll_matrix(roll)
        scale = np.abs(ref.force).max()
        np.testing.assert_allclose(ld.force, R @ ref.force, atol=1e-9 * scale)
        np.testing.assert_allclose(ld.moment, R @ ref.moment, atol=3e-9 * scale)
    # port/starboard mirror: beta -> -beta flips the lateral components only
    a, b = 0.1, 0.15
    p, m = model.loads_altitude(21300.0, 3.0, a, b), model.loads_altitude(21300.0, 3.0, a, -b)
    for name in ("C_X", "C_Z", "C_MY"):
        assert p.coefficients[name] == pytest.approx(m.coefficients[name], rel=1e-9)
    for name in ("C_Y", "C_MX", "C_MZ"):
        assert p.coefficients[name] == pytest.approx(-m.coefficients[name], rel=1e-9, abs=1e-13)
    # pure pitch and pure yaw of the same incidence: same force magnitude (fins at 0/90 deg)
    y = model.loads_altitude(21300.0, 3.0, 0.0, sigma)
    assert -y.C_Y == pytest.approx(ref.CN, rel=1e-9)
    assert y.C_MZ == pytest.approx(-ref.Cm, rel=1e-9)


def test_three_jets_and_opposite_side(model, veh):
    off = model.loads_altitude(21300.0, 3.0, 0.0, 0.0)
    att = model.loads_altitude(21300.0, 3.0, 0.0, 0.0, jets={"attitude": 1e6})
    opp = model.loads_altitude(21300.0, 3.0, 0.0, 0.0, jets={"attitude": -1e6})
    assert abs(att.C_Z - off.C_Z) > 1e-4
    # at zero incidence the top/bottom mirror: opposite side = opposite vertical loads
    assert opp.C_Z - off.C_Z == pytest.approx(-(att.C_Z - off.C_Z), rel=1e-6)
    assert opp.C_MY - off.C_MY == pytest.approx(-(att.C_MY - off.C_MY), rel=1e-6)
    # divert 1 and 2 are port/starboard mirrors: with sideslip of opposite sign they give
    # equal vertical and opposite lateral loads; with the same sideslip they differ
    b = 0.1
    d1 = model.loads_altitude(21300.0, 3.0, 0.05, b, jets={"divert": 2e6})
    d2 = model.loads_altitude(21300.0, 3.0, 0.05, -b, jets=[0.0, 0.0, 2e6])
    d2_same = model.loads_altitude(21300.0, 3.0, 0.05, b, jets=[0.0, 0.0, 2e6])
    assert d1.C_Z == pytest.approx(d2.C_Z, rel=1e-6)
    assert d1.C_Y == pytest.approx(-d2.C_Y, rel=1e-6)
    assert d1.C_MZ == pytest.approx(-d2.C_MZ, rel=1e-6)
    assert abs(d1.C_Y - d2_same.C_Y) > 1e-5
    # surface pressure on a body of revolution has no roll moment (normals meet the axis)
    assert abs(d1.C_MX) < 1e-12
    # ideal thrust: attitude -> positive y-rotation (nose up), divert 1 -> negative
    # x-rotation, divert 2 -> positive x-rotation (Sec. 6.1)
    for jets, axis, sign in [({"attitude": 1e6}, 1, 1), ({"divert": 1e6}, 0, -1)]:
        _, mom = jet_thrust_loads(model, jets, P)
        assert np.sign(mom[axis] * [-1.0, 1.0, -1.0][axis]) == sign
    _, mom = jet_thrust_loads(model, {"divert_2": 1e6}, P)
    assert -mom[0] > 0


def test_table_matches_loads(model, modes, veh):
    conds = pd.DataFrame(
        {
            "altitude": [21300.0, 15000.0],
            "mach": [3.0, 2.5],
            "alpha": [0.1, -0.2],
            "beta": [0.05, 0.0],
            "tip_long": [0.01, 0.0],
            "tip_lat": [0.0, -0.02],
            "attitude": [0.0, 5e5],
            "divert": [1e6, 0.0],
            "divert_2": [0.0, -1e6],
        }
    )
    out, pq = model.table(conds, pressures=True)
    assert pq.shape == (2, model.mesh.n_panels)
    ld = model.loads_altitude(
        15000.0,
        2.5,
        -0.2,
        0.0,
        eta_lat=modes.eta_for_tip_deflection(-0.02, veh.length),
        jets={"attitude": 5e5, "divert_2": -1e6},
    )
    assert out.loc[1, "C_MZ"] == pytest.approx(ld.C_MZ, rel=1e-12)
    assert out.loc[1, "Q_lat_0"] == pytest.approx(ld.generalized_forces[2], rel=1e-12)
    np.testing.assert_allclose(pq[1], ld.p_over_q)


def test_bad_inputs_are_rejected(model):
    with pytest.raises(ValueError, match="beta"):
        model.loads_altitude(21300.0, 3.0, 0.1, float("nan"))
    with pytest.raises(ValueError, match="eta_lat"):
        model.loads_altitude(21300.0, 3.0, 0.1, 0.0, eta_lat=[1.0])
    with pytest.raises(ValueError, match="Unknown jet"):
        model.loads_altitude(21300.0, 3.0, 0.1, 0.0, jets={"canard": 1e6})
    with pytest.raises(ValueError, match="jets"):
        model.loads_altitude(21300.0, 3.0, 0.1, 0.0, jets=[1e6, 0.0])
    with pytest.raises(ValueError, match="angles"):
        AeroModel3D(Vehicle.baseline(), angles="euler")
    with pytest.raises(ValueError, match="mach"):
        model.loads_altitude(21300.0, 0.8, 0.1, 0.0)


def test_loads_has_one_meaning_in_2d_and_3d(veh, modes):
    """The same positional call on AeroModel and AeroModel3D means the same flight state."""
    old = AeroModel(
        veh, modes, pressure_modifier=JetInteractionModifier(), windward="tangent-cone",
        crossflow=True,
    )  # fmt: skip
    new = AeroModel3D(veh, modes, incidence="local-inclination")  # the 2-D model's kernels
    eta = modes.eta_for_tip_deflection(0.02, veh.length)
    jet = [JetState(veh.jets["attitude"], 1e6, 300.0)]
    for args in [(3.0, P, T, 0.05), (2.5, P, T, -0.2, 0.3, eta, [0.2, -0.1])]:
        a = old.loads(*args, jets=jet)
        b = new.loads(*args, jets={"attitude": 1e6})
        for name in ("CN", "CA", "Cm"):
            assert b.coefficients[name] == pytest.approx(getattr(a, name), rel=1e-11, abs=1e-14)
    # the altitude form has its own name and agrees with the (p, T) form
    from fsji_cases.vehicle.atmosphere import atmosphere

    atm = atmosphere(21300.0)
    by_alt = new.loads_altitude(21300.0, 3.0, 0.05, 0.02)
    by_pt = new.loads(3.0, float(atm.pressure), float(atm.temperature), 0.05, beta=0.02)
    np.testing.assert_allclose(by_alt.panel_pressure, by_pt.panel_pressure, rtol=1e-14)
    with pytest.raises(ValueError, match="not both"):
        new.loads(3.0, P, T, 0.05, 0.1, rates=(0.0, 0.1, 0.0))

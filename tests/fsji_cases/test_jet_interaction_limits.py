"""Physical limits of the jet interaction on the 3-D vehicle over the Table 6.1/6.2 envelope."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from fsji_cases.envelope import fsji_clustered_sample
from fsji_cases.jet_interaction import (
    JetInteractionModifier,
    combine_increments,
    pitot_pressure,
    prandtl_meyer_expansion_ratio,
)
from fsji_cases.vehicle.aero3d import JET_NAMES, AeroModel3D, FlowState3D
from fsji_cases.vehicle.atmosphere import atmosphere
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.structure import BeamStructure


@pytest.fixture(scope="module")
def truth():
    veh = Vehicle.baseline()
    modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(1)
    return veh, modes, AeroModel3D(veh, modes, n_x=40, n_phi=16)


def _near_nozzles(model, veh):
    """Panels within one exit diameter of a nozzle centre (either side of the body)."""
    c = model.mesh.centroids
    near = np.zeros(c.shape[0], dtype=bool)
    for z in veh.jets.values():
        for sgn in (1.0, -1.0):
            pos = np.asarray(z.position, float) * np.array([1.0, sgn, sgn])
            near |= np.linalg.norm(c - pos, axis=1) <= z.exit_diameter
    return near


def _flow(model, alt, mach, alpha, beta, st):
    atm = atmosphere(alt)
    T = float(atm.temperature)
    return FlowState3D(
        mach, st.p_inf, T, 1.4, alpha, mach * st.a_inf, st.p_inf / (287.05 * T), st.a_inf,
        0.5 * 1.4 * st.p_inf * mach**2, beta=beta, direction=tuple(st.direction),
    )  # fmt: skip


def _envelope_check(truth, n, seed):
    veh, modes, model = truth
    mod = model.pressure_modifier
    near = _near_nozzles(model, veh)
    Z = fsji_clustered_sample(n, optimization="maximin", random_state=seed).inputs
    worst = 0.0
    for alt_km, mach, aoa, aos, tl, tt, *jets in Z:
        alpha, beta = math.radians(aoa), math.radians(aos)
        eta = modes.eta_for_tip_deflection(tl / 100.0, veh.length)
        eta_lat = modes.eta_for_tip_deflection(tt / 100.0, veh.length)
        st = model.panel_state(mach, *_pt(alt_km), alpha, beta, eta, eta_lat)
        js = model.jet_states(dict(zip(JET_NAMES, np.asarray(jets) * 1e6, strict=True)))
        flow = _flow(model, alt_km * 1e3, mach, alpha, beta, st)
        p_on = mod(model.mesh, flow, st.p, js)  # no sample may raise (vacuum cap)
        assert np.all(np.isfinite(p_on)) and np.all(p_on > 0)
        pitots = [mod.locate(model.mesh, flow, st.p, j).local_pitot for j in js]
        bound = np.maximum(st.p, max(pitots)) if pitots else st.p
        far = ~near
        ratio = float(np.max(p_on[far] / bound[far]))
        worst = max(worst, ratio)
        # the full 3-D loads path runs too
        jd = dict(zip(JET_NAMES, np.asarray(jets) * 1e6, strict=True))
        ld = model.loads_altitude(alt_km * 1e3, mach, alpha, beta, eta=eta, eta_lat=eta_lat,
                                  jets=jd)  # fmt: skip
        assert np.all(np.isfinite(ld.p_over_q))
        # jets off (crossflow included), no panel exceeds the free-stream pitot pressure (up
        # to the kernel table's linear interpolation in Mach, step 0.01: ~1e-6 relative)
        off = model.loads_altitude(alt_km * 1e3, mach, alpha, beta, eta=eta, eta_lat=eta_lat)
        assert off.panel_pressure.max() <= pitot_pressure(mach, off.p_inf) * (1 + 1e-5)
    return worst


def _pt(alt_km):
    atm = atmosphere(alt_km * 1e3)
    return float(atm.pressure), float(atm.temperature)


def test_no_panel_exceeds_local_pitot_over_the_envelope(truth):
    """300-sample design: away from the nozzles no panel exceeds the pitot pressure of the
    flow approaching a jet (or its own jet-off pressure, which a jet never raises past
    that), and no sample fails (the Prandtl-Meyer wake is capped at vacuum)."""
    assert _envelope_check(truth, 300, 7) <= 1.0 + 1e-9


@pytest.mark.slow
def test_no_panel_exceeds_local_pitot_over_a_large_envelope_design(truth):
    assert _envelope_check(truth, 2000, 11) <= 1.0 + 1e-9


def test_pitot_pressure_formula():
    # Rayleigh pitot at Mach 3: p02/p1 = 12.06; subsonic: total pressure
    assert pitot_pressure(3.0, 1.0) == pytest.approx(12.0610, rel=1e-4)
    assert pitot_pressure(0.5, 1.0) == pytest.approx(1.18621, rel=1e-5)
    assert pitot_pressure(1.0, 1.0) == pytest.approx(1.89293, rel=1e-5)


def test_prandtl_meyer_vacuum_cap():
    with pytest.raises(ValueError, match="nu_max"):
        prandtl_meyer_expansion_ratio(40.0, 0.3)
    assert prandtl_meyer_expansion_ratio(40.0, 0.3, vacuum_cap=True) == 0.0
    assert prandtl_meyer_expansion_ratio(3.0, 0.1, vacuum_cap=True) == pytest.approx(
        prandtl_meyer_expansion_ratio(3.0, 0.1), rel=1e-15
    )


def _cylinder(n_x=120, n_phi=32, length=6.0, radius=0.065):
    xe = np.linspace(0, length, n_x + 1)
    pe = np.linspace(-np.pi, np.pi, n_phi + 1)
    X, P = np.meshgrid(0.5 * (xe[1:] + xe[:-1]), 0.5 * (pe[1:] + pe[:-1]), indexing="ij")
    x, phi = X.ravel(), P.ravel()
    return SimpleNamespace(
        x=x,
        phi=phi,
        normals=np.column_stack([np.zeros_like(x), np.sin(phi), -np.cos(phi)]),
        centroids=np.column_stack([x, radius * np.sin(phi), -radius * np.cos(phi)]),
        areas=np.full(x.shape, (length / n_x) * radius * 2 * np.pi / n_phi),
    )


def _jet(x, p0=3e5):
    nozzle = SimpleNamespace(x=x, direction=(0.0, 0.0, -1.0), exit_diameter=0.01)
    return SimpleNamespace(nozzle=nozzle, p0=p0, T0=300.0, gamma=1.4, on=True)


def test_two_far_apart_jets_add_their_increments():
    mesh = _cylinder()
    flow = SimpleNamespace(mach=3.0, p_inf=4500.0, T_inf=217.0, gamma=1.4, alpha=0.0)
    p = np.full(mesh.x.size, 4500.0)
    mod = JetInteractionModifier()
    a, b = _jet(1.0), _jet(4.5)
    da = mod.jet_increment(mesh, flow, p, a)[0]
    db = mod.jet_increment(mesh, flow, p, b)[0]
    assert np.any(da > 0) and np.any(da < 0) and np.any(db > 0)
    assert not np.any((da != 0) & (db != 0)), "footprints must not overlap for this check"
    both = mod(mesh, flow, p, [a, b])
    np.testing.assert_allclose(both - p, da + db, rtol=0, atol=1e-9)
    # identical jets at the same place do not stack a second plateau
    np.testing.assert_allclose(mod(mesh, flow, p, [a, a]).max(), mod(mesh, flow, p, [a]).max())


def test_combine_increments_law():
    p = np.array([100.0, 100.0, 100.0, 1.0])
    incs = [np.array([50.0, -30.0, 20.0, -5.0]), np.array([20.0, -30.0, -10.0, 0.0])]
    out = combine_increments(p, incs)
    np.testing.assert_allclose(out[:3], [150.0, 40.0, 110.0])
    assert 0 < out[3] <= 1e-9  # vacuum floor, never negative


def test_leeward_weak_jet_stays_in_its_footprint(truth):
    """A 0.05 MPa attitude jet on the leeward side (alpha = -20 deg: bottom is leeward) at
    30 km used to multiply the nose-tip pressure by its plateau ratio (~51). Now nothing
    ahead of its separation footprint changes, and no panel is raised by more than the
    jet's peak plateau ratio (the jet-off pressure of its approaching flow is the lowest
    on the body, so the ratio bounds every panel's)."""
    veh, modes, model = truth
    alpha = math.radians(-20.0)
    on = model.loads_altitude(30000.0, 3.0, alpha, jets={"attitude": 5e4})
    off = model.loads_altitude(30000.0, 3.0, alpha)
    st = model.panel_state(3.0, *_pt(30.0), alpha)
    js = model.jet_states({"attitude": 5e4})[0]
    flow = _flow(model, 30000.0, 3.0, alpha, 0.0, st)
    # the jet-off field the modifier reads (with the viscous crossflow), not st.p
    p_off = off.panel_pressure
    _, xi, params, where = model.pressure_modifier.jet_increment(model.mesh, flow, p_off, js)
    ahead = xi < -1.1 * params.separation_distance
    assert np.any(ahead) and model.mesh.x[ahead].min() < 0.05  # the nose tip is ahead
    np.testing.assert_array_equal(on.panel_pressure[ahead], off.panel_pressure[ahead])
    ratio = on.panel_pressure / off.panel_pressure
    assert ratio.max() <= params.plateau2_ratio * (1 + 1e-12)
    assert ratio.max() < 4.0


def test_mirrored_flow_and_jets_give_mirrored_loads(truth):
    _, _, model = truth
    a, b = math.radians(8.0), math.radians(5.0)
    one = model.loads_altitude(21000.0, 3.0, a, b, jets={"divert": 2e6, "attitude": 1e6})
    two = model.loads_altitude(21000.0, 3.0, a, -b, jets={"divert_2": 2e6, "attitude": 1e6})
    c1, c2 = one.coefficients, two.coefficients
    for k in ("C_X", "C_Z", "C_MY"):
        assert c1[k] == pytest.approx(c2[k], rel=1e-9, abs=1e-12)
    for k in ("C_Y", "C_MX", "C_MZ"):
        assert c1[k] == pytest.approx(-c2[k], rel=1e-9, abs=1e-12)

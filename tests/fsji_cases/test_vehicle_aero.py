"""Shock-expansion + local piston-theory panel loads, static margin and the Sec. 7.2.1 sweep."""

import dataclasses
import math

import numpy as np
import pytest
from _vehicle_modes import prescribed_mode

from fsji_cases import gasdynamics as gd
from fsji_cases.vehicle import (
    AeroModel,
    BeamStructure,
    JetState,
    Vehicle,
    atmosphere,
    static_margin,
    static_sweep,
)

ATM = atmosphere(21300.0)
P, T = ATM.pressure, ATM.temperature


@pytest.fixture(scope="module")
def modes(veh):
    return BeamStructure(veh).modes(3)


@pytest.fixture(scope="module")
def aero(veh, modes):
    return AeroModel(veh, modes)


def test_design_static_margin_is_7_percent():
    # Sec. 3.1: about 7 % at Mach 3, 21.3 km by shock-expansion (our flare is solved for it)
    for v in (Vehicle.baseline(), Vehicle.finned()):
        sm = static_margin(AeroModel(v), 3.0, P, T, 0.0)
        assert sm["static_margin"] == pytest.approx(0.07, abs=2e-3)
        assert sm["x_cp"] > v.x_cg


def test_symmetry_and_sign_conventions(aero):
    z = aero.loads(3.0, P, T, 0.0)
    assert abs(z.CN) < 1e-12 and abs(z.Cm) < 1e-12 and z.CA > 0
    up = aero.loads(3.0, P, T, math.radians(8))
    dn = aero.loads(3.0, P, T, math.radians(-8))
    assert up.CN > 0 and up.CL > 0 and up.Cm < 0  # stable: nose-down restoring moment
    assert dn.CN == pytest.approx(-up.CN) and dn.Cm == pytest.approx(-up.Cm)
    assert dn.CA == pytest.approx(up.CA)
    a = math.radians(8)
    assert up.CL == pytest.approx(up.CN * math.cos(a) - up.CA * math.sin(a))
    assert up.CD == pytest.approx(up.CN * math.sin(a) + up.CA * math.cos(a))
    assert up.normal_force == pytest.approx(up.CN * up.dynamic_pressure * 0.39)
    assert up.pitch_moment == pytest.approx(up.Cm * up.dynamic_pressure * 0.39 * 3.0)
    # coefficients do not depend on the pressure level (inviscid, perfect gas)
    hi = aero.loads(3.0, 10 * P, T, a)
    assert hi.CN == pytest.approx(up.CN) and hi.normal_force == pytest.approx(10 * up.normal_force)


def test_slender_body_limit_newtonian():
    """Pointed ogive-cylinder: slender-body theory gives C_N_alpha = 2 on base area.

    Newtonian Cp = Cp_max sin^2(delta) reproduces slender-body theory exactly in the
    thin limit when Cp_max = 2 (dCp/dalpha = 4 r' cos(phi), the slender-body linear
    pressure, and zero on the cylinder); we check C_N_alpha / (Cp_max / 2) = 2 within
    3 %, the O(tan^2 delta_tip) thickness effect of the 19 deg tangent-ogive tip.
    """
    v = Vehicle.baseline(flare_start=3.0, base_diameter=0.13)
    for mach in (3.0, 6.0):
        a = AeroModel(v, windward="newtonian", leeward="newtonian", s_ref=v.base_area)
        da = math.radians(0.1)
        cna = (a.loads(mach, P, T, da).CN - a.loads(mach, P, T, -da).CN) / (2 * da)
        cp_max = (a.steady_pressure_ratio(mach, np.array([np.pi / 2]))[0] - 1) / (0.7 * mach**2)
        assert cna / (cp_max / 2.0) == pytest.approx(2.0, rel=0.03)


def test_shock_expansion_is_strip_theory_on_the_cylinder():
    """The default (2-D, panel-wise) shock-expansion: linear strip theory, not slender-body.

    Linearized (Ackeret) strip theory gives C_N_alpha = 2 int r dx / (beta r_b^2) on base
    area (31.2 for the 3 m ogive-cylinder at Mach 3): the cylinder carries lift, which
    slender-body theory says it should not. The exact oblique shock on the windward side is
    stiffer than Ackeret (dp/ddelta grows with delta), so we accept 0 to +8 %.
    """
    v = Vehicle.baseline(flare_start=3.0, base_diameter=0.13)
    x = np.linspace(0, 3, 200001)
    strip = 2 * np.trapezoid(v.radius(x), x) / (math.sqrt(8.0) * 0.065**2)
    a = AeroModel(v, s_ref=v.base_area)
    da = math.radians(0.1)
    cna = (a.loads(3.0, P, T, da).CN - a.loads(3.0, P, T, -da).CN) / (2 * da)
    assert 1.0 <= cna / strip <= 1.08


def test_elastic_slope_acts_like_local_incidence(veh):
    """A rigid nose-up 'mode' of angle th equals flying at alpha + th, seen in rotated axes."""
    c = 0.1
    m = prescribed_mode(lambda x: -c * (x - 1.5), lambda x: -c + 0 * x)
    a = AeroModel(veh, m, n_x=40, n_phi=12)
    th = 0.05
    eta = np.array([th / c])
    alpha = math.radians(4)
    de = a.loads(3.0, P, T, alpha, 0.0, eta)
    rot = a.loads(3.0, P, T, alpha + th)
    fx = rot.axial_force * math.cos(th) + rot.normal_force * math.sin(th)
    fz = rot.normal_force * math.cos(th) - rot.axial_force * math.sin(th)
    assert de.axial_force == pytest.approx(fx, rel=1e-9)
    assert de.normal_force == pytest.approx(fz, rel=1e-9)
    # small-displacement kinematics (w, u = -z w'): moment equal to O(th^2)
    assert de.pitch_moment == pytest.approx(rot.pitch_moment, rel=3 * th**2)
    # generalized force of a heave-like mode = phi * normal force
    mh = prescribed_mode(lambda x: 0.2 + 0 * x, lambda x: 0 * x)
    ah = AeroModel(veh, mh, n_x=40, n_phi=12)
    ld = ah.loads(3.0, P, T, alpha, 0.0, np.zeros(1))
    assert ld.generalized_forces[0] == pytest.approx(0.2 * ld.normal_force, rel=1e-12)


def test_local_piston_theory(veh, modes):
    a3 = AeroModel(veh, modes, piston_order=3)
    a1 = AeroModel(veh, modes, piston_order=1)
    a0 = AeroModel(veh, modes, piston_order=0)
    steady = a3.loads(3.0, P, T, 0.0)
    # heave-like elastic velocity: on alpha = 0 cylinder panels (delta = 0) p_l = p_inf
    ed = np.array([5.0, 0.0, 0.0])
    ld = a3.loads(3.0, P, T, 0.0, 0.0, np.zeros(3), ed)
    mesh = a3.mesh
    cyl = (mesh.component == "body") & (mesh.x > 0.6) & (mesh.x < 2.3)
    wn = (a3.phi_panels_ @ ed) * mesh.normals[:, 2]
    u = wn[cyl] / math.sqrt(1.4 * 287.05 * T)
    g = 1.4
    expect = 1 + g * u + g * (g + 1) / 4 * u**2 + g * (g + 1) / 12 * u**3
    np.testing.assert_allclose(ld.panel_pressure[cyl] / P, expect, rtol=1e-9)
    lin = a1.loads(3.0, P, T, 0.0, 0.0, np.zeros(3), ed).panel_pressure[cyl] / P
    np.testing.assert_allclose(lin, 1 + g * u, rtol=1e-9)
    np.testing.assert_allclose(
        a0.loads(3.0, P, T, 0.0, 0.0, np.zeros(3), ed).panel_pressure, steady.panel_pressure
    )
    # pitch damping: nose-up rate gives a nose-down moment (Cm_q < 0)
    qd = a3.loads(3.0, P, T, 0.0, 0.5)
    assert qd.Cm < 0
    # local piston theory: leeward/expanded panels use the local (lower) a_l, p_l
    at = a3.loads(3.0, P, T, math.radians(20), 0.5)
    assert np.all(at.panel_pressure >= 0)
    # first-order local piston theory is rho_l a_l w
    ratio = a1.steady_pressure_ratio(3.0, np.array([0.2]))[0]
    a_l = math.sqrt(1.4 * 287.05 * T * gd.rankine_hugoniot_temperature_ratio(ratio))
    rho_l = ratio * P / (287.05 * T * gd.rankine_hugoniot_temperature_ratio(ratio))
    assert ratio * P * 1.4 / a_l == pytest.approx(rho_l * a_l, rel=1e-12)


def test_pressure_modifier_plug_in(veh):
    calls = {}

    def doubler(mesh, flow, p_local, jets):
        calls["args"] = (mesh, flow, jets)
        return flow.p_inf + 2.0 * (p_local - flow.p_inf)

    a = AeroModel(veh, pressure_modifier=doubler)
    base = a.loads(3.0, P, T, 0.1)
    assert "args" not in calls  # no jets, no call
    jet = JetState(veh.jets["attitude"], p0=2e6, T0=300.0)
    ld = a.loads(3.0, P, T, 0.1, jets=[jet])
    mesh, flow, jets = calls["args"]
    assert mesh is a.mesh and jets == [jet]
    assert (
        flow.mach == 3.0
        and flow.alpha == 0.1
        and flow.velocity == pytest.approx(3.0 * math.sqrt(1.4 * 287.05 * T))
    )
    assert ld.normal_force == pytest.approx(2 * base.normal_force)
    bad = AeroModel(veh, pressure_modifier=lambda m, f, p, j: p[:10])
    with pytest.raises(ValueError, match="pressure_modifier"):
        bad.loads(3.0, P, T, 0.1, jets=[jet])
    with pytest.raises(ValueError, match="pressure_modifier"):
        AeroModel(veh, pressure_modifier=3.0)


def test_windward_options_and_detachment(veh):
    a = AeroModel(veh)
    tmax = float(gd.max_deflection(3.0)[0])
    r = a.steady_pressure_ratio(3.0, np.array([tmax - 1e-3, tmax + 1e-3, -0.2]))
    assert r[1] == pytest.approx(float(gd.normal_shock_pressure_ratio(3.0)))
    assert r[0] < r[1] and 0 < r[2] < 1
    tc = AeroModel(veh, windward="tangent-cone")
    assert tc.loads(3.0, P, T, 0.1).CN < a.loads(3.0, P, T, 0.1).CN
    with pytest.raises(ValueError, match="windward"):
        AeroModel(veh, windward="bogus")


def test_bad_state_is_rejected(aero):
    with pytest.raises(ValueError, match="mach"):
        aero.loads(1.0, P, T, 0.0)
    with pytest.raises(ValueError, match="alpha"):
        aero.loads(3.0, P, T, float("nan"))
    with pytest.raises(ValueError, match="p_inf"):
        aero.loads(3.0, -1.0, T, 0.0)
    with pytest.raises(ValueError, match="eta"):
        aero.loads(3.0, P, T, 0.0, 0.0, [0.0, 0.0])
    with pytest.raises(ValueError, match="eta_dot"):
        aero.loads(3.0, P, T, 0.0, 0.0, None, [np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="modes"):
        AeroModel(dataclasses.replace(Vehicle.baseline())).loads(3.0, P, T, 0.0, 0.0, [0.1])
    with pytest.raises(ValueError, match="q"):
        aero.loads(3.0, P, T, 0.0, float("inf"))


def test_static_sweep_reproduces_fig_7_3_and_7_4_trends():
    df = static_sweep(
        alphas_deg=[0.0, 10.0, 40.0],
        tip_deflections=(0.0, 0.05),
        sigmas=(0.0, 1.0),
        sigma_tip_deflections=(0.05,),
        n_x=40,
        n_phi=12,
    )
    assert set(df.study) == {"deflection", "sigma"} and np.all(df.s_ref == 1.0)
    d = df[df.study == "deflection"].set_index(["tip_deflection_sigma0", "alpha_deg"])
    np.testing.assert_allclose(d.loc[(0.05, 0.0), "tip_deflection"], 0.05, rtol=1e-9)
    # Fig. 7.3: more deformation -> lower lift, higher drag, higher moment (low alpha) ...
    assert d.loc[(0.05, 10.0), "CL"] < d.loc[(0.0, 10.0), "CL"]
    assert d.loc[(0.05, 10.0), "CD"] > d.loc[(0.0, 10.0), "CD"]
    assert d.loc[(0.05, 10.0), "Cm"] > d.loc[(0.0, 10.0), "Cm"]
    # ... drag trend flips beyond ~35 deg; static margin falls with deformation at incidence
    assert d.loc[(0.05, 40.0), "CD"] < d.loc[(0.0, 40.0), "CD"]
    assert d.loc[(0.05, 10.0), "static_margin"] < d.loc[(0.0, 10.0), "static_margin"]
    s = df[df.study == "sigma"].set_index(["sigma", "alpha_deg"])
    # Fig. 7.4: Configuration 2 -> lower lift, higher moment at low alpha
    assert s.loc[(1.0, 10.0), "CL"] < s.loc[(0.0, 10.0), "CL"]
    assert s.loc[(1.0, 10.0), "Cm"] > s.loc[(0.0, 10.0), "Cm"]
    with pytest.raises(ValueError, match="alphas_deg"):
        static_sweep(alphas_deg=[95.0])


@pytest.mark.parametrize("factory", [Vehicle.baseline, Vehicle.finned])
def test_fast_ring_path_matches_generic_exact_path(factory, modes):
    """tabulated=True (ring algebra + table) against the per-panel exact reference."""
    veh = factory()
    fast = AeroModel(veh, modes, n_x=30, n_phi=12)
    exact = AeroModel(veh, modes, n_x=30, n_phi=12, tabulated=False)
    eta, ed = np.array([0.02, -0.005, 0.003]), np.array([0.3, 0.1, 0.0])
    for mach in (1.3, 2.345, 3.0, 6.1):
        for alpha in np.radians([-50.0, -12.0, 0.0, 7.0, 33.0, 60.0]):
            lf = fast.loads(mach, P, T, alpha, 0.4, eta, ed)
            le = exact.loads(mach, P, T, alpha, 0.4, eta, ed)
            scale = abs(le.normal_force) + abs(le.axial_force)
            assert abs(lf.normal_force - le.normal_force) < 5e-4 * scale
            assert abs(lf.axial_force - le.axial_force) < 5e-4 * scale
            assert abs(lf.pitch_moment - le.pitch_moment) < 5e-4 * scale * veh.length
            np.testing.assert_allclose(
                lf.generalized_forces, le.generalized_forces, atol=5e-4 * scale
            )


def test_piston_theory_damps_the_bending_modes(veh, modes):
    """Aero damping dQ/d(eta_dot): symmetric, negative definite, local > free stream."""
    a = AeroModel(veh, modes, piston_order=1)
    zero = np.zeros(3)
    base = a.loads(3.0, P, T, 0.0, 0.0, zero, zero).generalized_forces
    cols = []
    for i in range(3):
        ed = np.zeros(3)
        ed[i] = 1e-3
        cols.append((a.loads(3.0, P, T, 0.0, 0.0, zero, ed).generalized_forces - base) / 1e-3)
    C = np.array(cols).T
    np.testing.assert_allclose(C, C.T, rtol=1e-6, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) < 0)
    # free-stream piston theory: -rho a sum A n_z^2 phi_i phi_j (nose, flare: rho_l a_l > rho a)
    rho, aa = P / (287.05 * T), math.sqrt(1.4 * 287.05 * T)
    Pm = a.phi_panels_
    C0 = -(rho * aa) * (Pm * (a.mesh.areas * a.mesh.normals[:, 2] ** 2)[:, None]).T @ Pm
    ratio = np.diag(C) / np.diag(C0)
    assert np.all(ratio > 1.0) and np.all(ratio < 1.5)


@pytest.mark.parametrize("alpha_deg", [6.0, 40.0])
def test_panel_pressures_match_a_pygasflow_panel_loop(alpha_deg):
    """Whole assembly (inclination, windward shock / detachment, leeward expansion)."""
    pg = pytest.importorskip("pygasflow")
    import warnings

    from pygasflow import isentropic as ise

    def pygasflow_panel_pressures(mesh, mach, alpha):
        v = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
        nu_inf = float(ise.prandtl_meyer_angle(mach))
        out = np.ones(mesh.n_panels)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i, n in enumerate(mesh.normals):
                d = math.degrees(math.asin(max(-1.0, min(1.0, -float(v @ n)))))
                if d > 1e-9:
                    try:
                        out[i] = pg.shockwave_solver("mu", mach, "theta", d, to_dict=True)["pr"]
                    except ValueError:  # detached: normal shock
                        out[i] = pg.shockwave_solver("mu", mach, to_dict=True)["pr"]
                elif d < -1e-9:
                    m2 = float(ise.m_from_prandtl_meyer_angle(nu_inf - d))
                    out[i] = float(ise.pressure_ratio(m2) / ise.pressure_ratio(mach))
        return out

    v = Vehicle.baseline()
    a = AeroModel(v, n_x=12, n_phi=8)
    alpha = math.radians(alpha_deg)
    ref = pygasflow_panel_pressures(a.mesh, 3.0, alpha)
    ours = a.loads(3.0, P, T, alpha).panel_pressure / P
    np.testing.assert_allclose(ours, ref, rtol=2e-3, atol=1e-6)


def test_top_bottom_mirror_symmetry_property(veh, modes):
    """Flipping alpha, q, eta and eta_dot mirrors the loads (hypothesis over the flight range)."""
    hyp = pytest.importorskip("hypothesis")
    st = hyp.strategies
    a = AeroModel(veh, modes, n_x=24, n_phi=8)

    @hyp.settings(max_examples=25, deadline=None)
    @hyp.given(
        mach=st.floats(1.3, 8.0),
        alpha=st.floats(-1.3, 1.3),
        q=st.floats(-2.0, 2.0),
        tip=st.floats(-0.05, 0.05),
        rate=st.floats(-5.0, 5.0),
    )
    def check(mach, alpha, q, tip, rate):
        eta = modes.eta_for_tip_deflection(tip, veh.length) + np.array([0.0, 0.01, -0.005])
        ed = np.array([rate, 0.3, -0.1])
        up = a.loads(mach, P, T, alpha, q, eta, ed)
        dn = a.loads(mach, P, T, -alpha, -q, -eta, -ed)
        scale = abs(up.normal_force) + abs(up.axial_force) + 1e-9
        assert np.all(np.isfinite(up.panel_pressure)) and np.all(up.panel_pressure > 0)
        assert abs(up.normal_force + dn.normal_force) < 1e-9 * scale
        assert abs(up.axial_force - dn.axial_force) < 1e-9 * scale
        assert abs(up.pitch_moment + dn.pitch_moment) < 1e-9 * scale * veh.length
        np.testing.assert_allclose(up.generalized_forces, -dn.generalized_forces, atol=1e-9 * scale)

    check()


def test_out_of_range_states_raise_the_typed_error(aero):
    from fsji_cases.errors import ModelRangeError

    with pytest.raises(ModelRangeError) as err:
        aero.loads(1.0, P, T, 0.0)
    assert (err.value.model, err.value.quantity, err.value.value) == ("aero", "mach", 1.0)
    with pytest.raises(ModelRangeError) as err:
        aero.loads(3.0, P, T, 2.0)
    assert (err.value.quantity, err.value.value) == ("alpha", 2.0)
    # a non-finite value is a bad argument, not a state outside the model's range
    with pytest.raises(ValueError) as err:
        aero.loads(3.0, P, T, float("nan"))
    assert not isinstance(err.value, ModelRangeError)

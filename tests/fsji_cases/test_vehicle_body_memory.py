"""Unsteady body of revolution: slender-body apparent mass and the crossflow's convective lag.

The apparent mass is the d/dt part of slender-body theory (f = rho S dv_c/dt per unit
length) with its acoustic relief over r/a; the viscous crossflow of each ring follows the
incidence with Ericsson & Reding's convective delay (x - x_s)/U.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

from fsji_cases.vehicle import BeamStructure, Vehicle, atmosphere
from fsji_cases.vehicle.aero import R_AIR
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.crossflow import CrossflowLag
from fsji_cases.vehicle.slender import (
    acoustic_relief_time,
    relieved_rate,
    slender_body_derivatives,
)
from fsji_cases.vehicle.unsteady import UnsteadyLoads

H = 21336.0
T = float(atmosphere(H).temperature)
RHO = float(atmosphere(H).pressure) / (R_AIR * T)
A_INF = math.sqrt(1.4 * R_AIR * T)
U = 3.0 * A_INF


def _cols(n, dt, **kw):
    return {"time": np.arange(n) * dt, "altitude": H, "mach": 3.0, **kw}


# -- the one-pole relief -----------------------------------------------------------------
@pytest.mark.parametrize("dt", [1e-5, 1e-4, 1e-3])
def test_relieved_rate_keeps_the_piston_start_and_the_apparent_mass_impulse(dt):
    tau, n, k = 2e-4, 4000, 3
    v = np.where(np.arange(n) >= k, 2.0, 0.0)[:, None]
    r = relieved_rate(v, [tau], dt)[:, 0]
    assert np.all(r[:k] == 0.0)
    # impulse of f/(rho S) = int (v - y)/tau dt equals the step, for any dt
    assert r.sum() * dt / tau == pytest.approx(2.0, rel=1e-9)
    if dt < tau / 5:  # resolved: t = 0+ is the piston value dv/tau (ramp over one dt)
        assert r[k] / tau == pytest.approx(2.0 / tau * (1 - math.exp(-dt / tau)) * tau / dt)
        assert r[k] == pytest.approx(2.0, rel=0.03)
    assert np.all(r >= 0.0) and r[-1] < 1e-12


def test_relieved_rate_is_the_derivative_of_a_slow_input_and_zero_when_steady():
    tau, dt = 2e-4, 1e-5
    t = np.arange(3000) * dt
    v = np.stack([3.0 * t, np.full(t.size, 5.0)], axis=1)
    r = relieved_rate(v, [tau, tau], dt)
    assert r[-1, 0] / tau == pytest.approx(3.0, rel=1e-9)  # dv/dt after the start
    assert np.all(r[:, 1] == 0.0)
    with pytest.raises(ValueError, match="tau"):
        relieved_rate(v, [0.0, tau], dt)
    with pytest.raises(ValueError, match="sound_speed"):
        acoustic_relief_time(0.1, -1.0)


# -- apparent mass against slender-body theory ---------------------------------------------
@pytest.mark.parametrize("name", ["baseline", "finned"])
def test_alpha_dot_and_q_dot_loads_equal_slender_body_theory(name):
    v = Vehicle.baseline() if name == "baseline" else Vehicle.finned()
    m = AeroModel3D(v, n_x=60, n_phi=16, crossflow=False)
    cf = slender_body_derivatives(v, m.x_cg_, m.s_ref_, m.l_ref_)
    n, dt = 200, 1e-4
    t = np.arange(n) * dt
    on = UnsteadyLoads(m, jet_transient=None)
    off = UnsteadyLoads(m, jet_transient=None, apparent_mass=False)
    ad = 0.2  # alpha ramp, rad/s (no rotation): C_N_alpha_dot, C_m_alpha_dot
    a, b = on.simulate(_cols(n, dt, alpha=ad * t)), off.simulate(_cols(n, dt, alpha=ad * t))
    sc = ad * m.l_ref_ / U
    assert (a.CN - b.CN).iloc[-1] / sc == pytest.approx(cf["CN_alpha_dot"], rel=0.02)
    assert (a.Cm - b.Cm).iloc[-1] / sc == pytest.approx(cf["Cm_alpha_dot"], rel=0.02)
    # a steady rotation has no apparent-mass load; a pitch acceleration does (added inertia)
    a, b = on.simulate(_cols(n, dt, q=0.7)), off.simulate(_cols(n, dt, q=0.7))
    np.testing.assert_allclose(a.Cm, b.Cm, rtol=1e-13, atol=1e-16)
    qd = 50.0
    a, b = on.simulate(_cols(n, dt, q=qd * t)), off.simulate(_cols(n, dt, q=qd * t))
    cmqd = (a.Cm - b.Cm).iloc[-1] / (qd * (m.l_ref_ / U) ** 2)
    assert cmqd < 0.0 and cmqd == pytest.approx(cf["Cm_q_dot"], rel=0.02)


def test_pitch_damping_with_apparent_mass_against_slender_body_theory():
    # baseline body, Mach 3, about the c.g.: impact theory C_mq (-0.0370) + the apparent
    # mass's C_m_alpha_dot (-0.0087) = -0.0457, damping, against slender-body theory's
    # -2 S_b (L - x_cg)^2 / (S_ref l^2) = -0.0599 (Newtonian's Cp_max / 2 = 0.88 of the
    # slope term and no U S dw/dx term on the cylinder: 0.76 of it)
    v = Vehicle.baseline()
    m = AeroModel3D(v, n_x=60, n_phi=16, crossflow=False)
    cf = slender_body_derivatives(v, m.x_cg_, m.s_ref_, m.l_ref_)
    p_inf = float(atmosphere(H).pressure)
    q = 1e-3 * U / m.l_ref_
    cmq = (m.loads(3.0, p_inf, T, 0.0, q=q).Cm - m.loads(3.0, p_inf, T, 0.0, q=-q).Cm) / (
        2 * q * m.l_ref_ / U
    )
    total = cmq + cf["Cm_alpha_dot"]
    assert total < cmq < 0.0
    assert 0.6 < total / cf["Cm_q_plus_alpha_dot"] < 0.9
    # a pitching oscillation about the c.g. damps: the moment's work over a cycle is < 0
    k, n_c, spc = 0.1, 2, 400
    om = 2.0 * U * k / m.l_ref_
    dt = 2 * math.pi / om / spc
    t = np.arange(n_c * spc + 1) * dt
    th = math.radians(1.0)
    y = UnsteadyLoads(m, jet_transient=None).simulate(
        _cols(t.size, dt, alpha=th * np.sin(om * t), q=th * om * np.cos(om * t))
    )
    last = slice(spc, None)
    work = np.sum(y.Cm.to_numpy()[last] * th * om * np.cos(om * t[last])) * dt
    assert work < 0.0


def test_modal_added_mass_is_the_generalized_apparent_mass():
    v = Vehicle.baseline()
    modes = BeamStructure(v).modes(1)
    m = AeroModel3D(v, modes, n_x=60, n_phi=16, crossflow=False)
    n, dt, acc = 200, 1e-4, 40.0
    t = np.arange(n) * dt
    cols = _cols(n, dt, eta_dot_0=acc * t)
    a = UnsteadyLoads(m, jet_transient=None).simulate(cols)
    b = UnsteadyLoads(m, jet_transient=None, apparent_mass=False).simulate(cols)

    def f(x):
        return math.pi * float(v.radius(x)) ** 2 * float(modes.at(np.array([x]))[0][0, 0]) ** 2

    ref = -RHO * acc * quad(f, 0.0, v.length, limit=200, points=[v.nose_length, v.flare_start])[0]
    assert (a.Q_long_0 - b.Q_long_0).iloc[-1] == pytest.approx(ref, rel=0.02)


def test_apparent_mass_step_starts_at_the_piston_force_and_relieves():
    m = AeroModel3D(Vehicle.baseline(), n_x=40, n_phi=16, crossflow=False)
    n, dt, k = 1000, 1e-5, 5
    da = math.radians(2.0)
    u = _cols(n, dt, alpha=np.where(np.arange(n) >= k, da, 0.0))
    sim = UnsteadyLoads(m, jet_transient=None)
    a = sim.simulate(u)
    b = UnsteadyLoads(m, jet_transient=None, apparent_mass=False).simulate(u)
    dcn = (a.CN - b.CN).to_numpy()
    assert np.all(dcn[:k] == 0.0)
    # t = 0+: the 2-D piston force pi r rho a dv per unit length, summed over the rings
    # (ramp over one dt: factor tau/dt (1 - exp(-dt/tau)) per ring)
    tau = sim._ring_r / A_INF
    fac = tau / dt * (1.0 - np.exp(-dt / tau))
    piston = np.sum(
        math.pi
        * sim._ring_r
        * RHO
        * A_INF
        * U
        * math.sin(da)
        * fac
        * (sim._ring_volume / (math.pi * sim._ring_r**2))
    )
    qs = 0.5 * RHO * U**2 * m.s_ref_
    assert dcn[k] == pytest.approx(piston / qs, rel=0.02)
    assert dcn[k] > 2.0 * b.CN.iloc[-1]  # the acoustic spike is larger than the steady load
    assert abs(dcn[k + 100]) < 0.05 * dcn[k]  # relieved within a few r/a (0.2-0.4 ms)
    assert abs(dcn[-1]) < 1e-6 * dcn[k]
    # its impulse is the apparent mass's rho U Vol d(alpha)
    vol = slender_body_derivatives(m.vehicle)["volume"]
    assert dcn.sum() * dt * qs == pytest.approx(RHO * vol * U * math.sin(da), rel=0.02)


def test_rigid_rotation_mode_equals_alpha_plus_theta_with_the_new_terms():
    v = Vehicle.baseline()
    c, th, n, k = 0.1, 0.05, 60, 5
    x = np.linspace(0.0, 3.0, 41)
    from fsji_cases.vehicle.structure import Modes

    modes = Modes(
        freqs_hz=np.array([10.0]), x_nodes=x, shapes=(-c * (x - 1.5))[:, None],
        slopes=np.full((x.size, 1), -c), damping_ratio=np.array([0.0]), config=1,
        sigma=0.0, stiffness_percent=100.0, ei_max=1.0, mass_per_length=85 / 3,
    )  # fmt: skip
    m = AeroModel3D(v, modes, n_x=40, n_phi=12)
    step = np.where(np.arange(n) >= k, 1.0, 0.0)
    alpha = math.radians(4.0)
    sim = UnsteadyLoads(m, jet_transient=None)
    assert sim.apparent_mass and sim.crossflow_lag is not None
    de = sim.simulate(_cols(n, 1e-4, alpha=alpha, eta_0=th / c * step))
    rot = sim.simulate(_cols(n, 1e-4, alpha=alpha + th * step))
    ang = th * step
    fx = rot.C_X * np.cos(ang) + rot.C_Z * np.sin(ang)
    fz = rot.C_Z * np.cos(ang) - rot.C_X * np.sin(ang)
    np.testing.assert_allclose(de.C_X, fx, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(de.C_Z, fz, rtol=1e-9, atol=1e-13)
    # and the step is not instantaneous any more
    assert abs(rot.C_Z.iloc[k] - rot.C_Z.iloc[-1]) > 0.1 * abs(rot.C_Z.iloc[-1])


def test_sideslip_step_is_the_alpha_step_rolled_by_90_degrees():
    m = AeroModel3D(Vehicle.baseline(), n_x=40, n_phi=16)
    n, k = 60, 5
    s = np.where(np.arange(n) >= k, math.radians(6.0), 0.0)
    sim = UnsteadyLoads(m, jet_transient=None)
    a = sim.simulate(_cols(n, 1e-4, alpha=s))
    b = sim.simulate(_cols(n, 1e-4, beta=s))
    np.testing.assert_allclose(np.abs(b.C_Y), np.abs(a.C_Z), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(np.abs(b.C_MZ), np.abs(a.C_MY), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(b.C_Z, 0.0, atol=1e-13)


# -- convective lag of the viscous crossflow -----------------------------------------------
@pytest.mark.parametrize("form", ["delay", "first-order"])
def test_crossflow_lag_is_causal_and_steady_at_the_end(form):
    m = AeroModel3D(Vehicle.baseline(), n_x=40, n_phi=16)
    n, dt, k = (80 if form == "delay" else 600), 1e-4, 5  # first order: 15 x L/U
    a = np.where(np.arange(n) >= k, math.radians(10.0), 0.0)
    lag = CrossflowLag(form=form)
    sim = UnsteadyLoads(m, jet_transient=None, apparent_mass=False, crossflow_lag=lag)
    qs = UnsteadyLoads(m, jet_transient=None, apparent_mass=False, crossflow_lag=None)
    y, p = sim.simulate(_cols(n, dt, alpha=a), return_pressures=True)
    y0, p0 = qs.simulate(_cols(n, dt, alpha=a), return_pressures=True)
    ss = m.loads_altitude(H, 3.0, math.radians(10.0))
    if form == "delay":  # settled after L/U (3.4 ms): exactly the quasi-steady crossflow
        np.testing.assert_allclose(p[k + 40 :], p0[k + 40 :], rtol=1e-12)
        np.testing.assert_allclose(p[-1], ss.p_over_q, rtol=1e-12)
    else:
        np.testing.assert_allclose(p[-1], ss.p_over_q, rtol=1e-5)
    # t = 0+: the viscous increment has not arrived aft of the nose; the crossflow-free
    # model is the t = 0+ state of the aft rings
    nb, nphi = m._n_body, 16
    free = AeroModel3D(Vehicle.baseline(), n_x=40, n_phi=16, crossflow=False)
    pf = UnsteadyLoads(free, jet_transient=None, apparent_mass=False).simulate(
        _cols(n, dt, alpha=a), return_pressures=True
    )[1]
    aft = sim._ring_x > U * dt * 1.01  # rings whose delay exceeds one step
    rows = np.repeat(aft, nphi)
    if form == "delay":
        np.testing.assert_allclose(p[k, :nb][rows], pf[k, :nb][rows], rtol=1e-12)
    assert abs(y.CN.iloc[k] - y0.CN.iloc[k]) > 1e-4
    # causal: a change at sample j leaves the earlier samples alone
    a2 = a.copy()
    a2[30:] += math.radians(3.0)
    y2 = sim.simulate(_cols(n, dt, alpha=a2))
    np.testing.assert_array_equal(y2.CN.iloc[:30], y.CN.iloc[:30])


def test_crossflow_lag_vanishes_at_zero_incidence_and_delays_exactly():
    m = AeroModel3D(Vehicle.baseline(), BeamStructure(Vehicle.baseline()).modes(1), n_x=30,
                    n_phi=12)  # fmt: skip
    n, dt = 50, 1e-4
    q = np.where(np.arange(n) >= 5, 0.4, 0.0)  # a rate at zero incidence: no crossflow state
    a = UnsteadyLoads(m, jet_transient=None, apparent_mass=False).simulate(_cols(n, dt, q=q))
    b = UnsteadyLoads(m, jet_transient=None, apparent_mass=False, crossflow_lag=None).simulate(
        _cols(n, dt, q=q)
    )
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())
    # the delay form returns each ring's state of (x - onset)/U ago (linear in between)
    lag = CrossflowLag(onset=0.5)
    x = np.array([0.2, 0.5, 1.1, 2.9])
    g = np.arange(100.0)[:, None, None] * np.array([1.0, -2.0, 0.5])[None, None, :]
    g = np.broadcast_to(g, (100, 4, 3))
    out = lag.apply(g, x, 300.0, 1e-3)
    d = np.maximum(x - 0.5, 0.0) / 300.0 / 1e-3  # samples
    want = np.maximum(np.arange(100.0)[:, None] - d[None, :], 0.0)
    np.testing.assert_allclose(out[..., 0], want, rtol=1e-12)
    np.testing.assert_allclose(out[..., 1], -2.0 * want, rtol=1e-12)
    with pytest.raises(ValueError, match="form"):
        CrossflowLag(form="pade").validate()


def test_switches_and_errors():
    m = AeroModel3D(Vehicle.baseline(), n_x=30, n_phi=12)
    assert UnsteadyLoads(m).apparent_mass
    assert not UnsteadyLoads(m, memory=False).apparent_mass
    assert UnsteadyLoads(m, memory=False).crossflow_lag is None
    li = AeroModel3D(Vehicle.baseline(), n_x=30, n_phi=12, incidence="local-inclination")
    assert not UnsteadyLoads(li).apparent_mass
    assert UnsteadyLoads(li).crossflow_lag is None  # the local-inclination path is kept
    assert UnsteadyLoads(li, crossflow_lag=CrossflowLag()).crossflow_lag is not None
    with pytest.raises(ValueError, match="apparent_mass"):
        UnsteadyLoads(li, apparent_mass=True)
    with pytest.raises(ValueError, match="crossflow_lag.*CrossflowLag, None or False; got str"):
        UnsteadyLoads(m, crossflow_lag="delay")
    with pytest.raises(ValueError, match="jet_transient.*TransientJI or None; got CrossflowLag"):
        UnsteadyLoads(m, jet_transient=CrossflowLag())
    mm = AeroModel3D(Vehicle.baseline(), BeamStructure(Vehicle.baseline()).modes(1), n_x=30,
                     n_phi=12)  # fmt: skip
    u = pd.DataFrame(_cols(5, 1e-4, tip_long_dot=0.1, eta_dot_0=1.0))
    with pytest.raises(ValueError, match="tip_long_dot"):
        UnsteadyLoads(mm).simulate(u)
    # tip_long_dot is the modal rate of the tip deflection
    unit = mm.modes.eta_for_tip_deflection(1.0, mm.vehicle.length)
    a = UnsteadyLoads(mm).simulate(pd.DataFrame(_cols(5, 1e-4, tip_long_dot=0.1)))
    b = UnsteadyLoads(mm).simulate(pd.DataFrame(_cols(5, 1e-4, eta_dot_0=0.1 * unit[0])))
    np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=1e-12)

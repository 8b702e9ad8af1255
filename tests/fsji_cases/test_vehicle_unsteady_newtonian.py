"""Rate terms and memory of the body under the Newtonian / slender-body incidence treatments.

Unsteady impact theory: the surface's normal velocity w changes the local inclination of
the relative flow, sin(delta) -> sin(delta) + w/V, in the same increment as the steady
model; the body panels carry no indicial memory; the fins keep local piston theory and the
2-D kernel.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from _vehicle_modes import rigid_rotation_mode
from scipy.integrate import quad

from fsji_cases.vehicle.aero import R_AIR, _pitot_ratio
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.unsteady import UnsteadyLoads

P, T = 4500.0, 217.0
V = 3.0 * math.sqrt(1.4 * R_AIR * T)


@pytest.mark.parametrize("incidence", ["newtonian-increment", "slender-body"])
def test_body_rate_pressure_is_the_steady_increment_at_sin_delta_plus_w_over_v(incidence):
    m = AeroModel3D(Vehicle.finned(), n_x=30, n_phi=12, incidence=incidence, crossflow=False)
    alpha, q = math.radians(3.0), 0.8
    ld = m.loads(3.0, P, T, alpha, q=q)
    st = m.panel_state(3.0, P, T, alpha, 0.0)
    w = m.rate_velocity((0.0, q, 0.0))
    nb = m._n_body
    want, _ = m._pressure_at(3.0, 1.4, st.sin_d + w / V, P, 1.0, False)
    np.testing.assert_allclose(ld.panel_pressure[:nb], want[:nb], rtol=1e-12)
    fins = m._piston(st.p[nb:], st.a_l[nb:], w[nb:], 1.4)
    np.testing.assert_allclose(ld.panel_pressure[nb:], fins, rtol=1e-12)
    # through UnsteadyLoads (memoryless rows) the same
    u = {"altitude": np.full(2, 0.0), "mach": 3.0, "alpha": alpha, "q": q}
    sim = UnsteadyLoads(m, memory=False, jet_transient=None)
    ref = m.loads_altitude(0.0, 3.0, alpha, 0.0, rates=(0.0, q, 0.0))
    y = sim.simulate(u, dt=1e-4)
    assert y.Cm.iloc[-1] == pytest.approx(ref.coefficients["C_MY"], rel=1e-10)


def _cmq_quadrature(v, s_ref, l_ref, k):
    """C_mq of the body from the profile r(x): dCp = k sin(delta_0) w/V on windward-facing
    rings (k = 2 Cp_max Newtonian, 4 slender-body), w = cos(phi) [(x_cg - x) cos(delta_0)
    - r sin(delta_0)] per unit pitch rate, moment arm x_cg - x (axial-force arm neglected)."""

    def f(x):
        r, rp = float(v.radius(x)), float(v.radius_slope(x))
        if rp <= 0.0:
            return 0.0
        c = 1.0 / math.sqrt(1.0 + rp * rp)
        s = rp * c
        return r * s * ((v.x_cg - x) * c - r * s) * (v.x_cg - x)

    val = quad(f, 0.0, v.length, limit=400, points=[0.39])[0]
    return -k * math.pi * val / (s_ref * l_ref**2)


@pytest.mark.parametrize("incidence", ["newtonian-increment", "slender-body"])
def test_pitch_damping_is_restoring_and_equals_the_theory_of_the_profile(incidence):
    v = Vehicle.baseline()
    m = AeroModel3D(v, n_x=60, n_phi=16, incidence=incidence, crossflow=False)
    q = 1e-3 * V / m.l_ref_
    up, dn = m.loads(3.0, P, T, 0.0, q=q), m.loads(3.0, P, T, 0.0, q=-q)
    cmq = (up.Cm - dn.Cm) / (2 * q * m.l_ref_ / V)
    k = 2.0 * (_pitot_ratio(3.0, 1.4) - 1.0) / (0.7 * 9.0) if incidence[0] == "n" else 4.0
    ref = _cmq_quadrature(v, m.s_ref_, m.l_ref_, k)
    assert cmq < 0.0 and ref < 0.0
    assert cmq == pytest.approx(ref, rel=0.02)  # -0.0370 vs -0.0369 (Newtonian)
    assert up.Cm == pytest.approx(-dn.Cm, rel=1e-9)  # antisymmetric in q at alpha = 0
    assert abs(up.coefficients["C_Y"]) < 1e-12
    # piston theory on the same body (local inclination) damps ~3x more: strip-like
    li = AeroModel3D(v, n_x=60, n_phi=16, incidence="local-inclination", crossflow=False)
    cmq_li = (li.loads(3.0, P, T, 0.0, q=q).Cm - li.loads(3.0, P, T, 0.0, q=-q).Cm) / (
        2 * q * li.l_ref_ / V
    )
    assert cmq_li < 2.0 * cmq


def test_rigid_rotation_step_is_an_alpha_step_at_every_time():
    v = Vehicle.baseline()
    c, th = 0.1, 0.05
    m = AeroModel3D(v, rigid_rotation_mode(c), n_x=40, n_phi=12)
    n, k = 30, 5
    step = np.where(np.arange(n) >= k, 1.0, 0.0)
    alpha = math.radians(4.0)
    base = {"altitude": np.full(n, 21300.0), "mach": 3.0}
    sim = UnsteadyLoads(m, jet_transient=None)
    de = sim.simulate({**base, "alpha": alpha, "eta_0": th / c * step}, dt=1e-4)
    rot = sim.simulate({**base, "alpha": alpha + th * step}, dt=1e-4)
    ang = th * step
    # forces in the rotated axes (C_X, C_Z are -F_x, -F_z of the vehicle axes, scaled)
    fx = rot.C_X * np.cos(ang) + rot.C_Z * np.sin(ang)
    fz = rot.C_Z * np.cos(ang) - rot.C_X * np.sin(ang)
    np.testing.assert_allclose(de.C_X, fx, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(de.C_Z, fz, rtol=1e-9, atol=1e-14)


def test_finless_step_has_no_memory_and_finned_step_keeps_the_fin_kernel():
    n, dt, k = 80, 1e-4, 5
    a = np.where(np.arange(n) >= k, math.radians(10.0), 0.0)
    u = pd.DataFrame({"time": np.arange(n) * dt, "altitude": 21336.0, "mach": 3.0, "alpha": a})
    steady = {}
    for name in ("baseline", "finned"):
        m = AeroModel3D(getattr(Vehicle, name)(), n_x=30, n_phi=12)
        # impact theory alone (the apparent mass and the crossflow lag are other tests')
        sim = UnsteadyLoads(m, jet_transient=None, apparent_mass=False, crossflow_lag=None)
        y = sim.simulate(u)
        steady[name] = m.loads_altitude(21336.0, 3.0, math.radians(10.0)).coefficients
        cn = steady[name]["C_Z"]
        assert y.C_Z.iloc[-1] == pytest.approx(cn, rel=1e-9)
        if name == "baseline":  # t = 0+ is the steady state already
            np.testing.assert_allclose(y.C_Z.iloc[k:], cn, rtol=1e-12)
        else:  # the fins start at piston theory: t = 0+ above the steady value, < 1.5x
            assert abs(y.C_Z.iloc[k]) > abs(cn) * 1.01
            assert np.abs(y.C_Z.iloc[k:]).max() < 1.5 * abs(cn)


def test_large_rates_stay_positive_and_below_pitot():
    m = AeroModel3D(Vehicle.finned(), n_x=30, n_phi=12)
    pitot = _pitot_ratio(3.0, 1.4) * P
    for q in (-40.0, 40.0):
        ld = m.loads(3.0, P, T, math.radians(15.0), q=q)
        pb = ld.panel_pressure[: m._n_body]
        assert np.all(pb > 0.0) and np.all(pb <= pitot * (1 + 1e-12))


def test_yaw_rate_is_the_pitch_rate_rolled_by_90_degrees():
    m = AeroModel3D(Vehicle.baseline(), n_x=30, n_phi=16, crossflow=False)
    a = m.loads(3.0, P, T, 0.0, q=2.0).coefficients
    b = m.loads(3.0, P, T, 0.0, rates=(0.0, 0.0, 2.0)).coefficients
    assert b["C_X"] == pytest.approx(a["C_X"], rel=1e-10)
    assert abs(b["C_Y"]) == pytest.approx(abs(a["C_Z"]), rel=1e-9)
    assert abs(b["C_MZ"]) == pytest.approx(abs(a["C_MY"]), rel=1e-9)
    assert abs(b["C_Z"]) < 1e-12 and abs(a["C_Y"]) < 1e-12

"""Incidence treatment of the body of revolution in the 3-D stand-in (AeroModel3D).

The default treatment is the axisymmetric kernel at the body slope plus the modified-
Newtonian incidence increment; these tests hold it to slender-body theory, Jorgensen's
body-alone correlation, the shipped 3-D Euler solutions and the physical bounds.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from _vehicle_modes import rigid_rotation_mode

from fsji_cases.vehicle.aero import _pitot_ratio
from fsji_cases.vehicle.aero3d import INCIDENCE_TREATMENTS, AeroModel3D
from fsji_cases.vehicle.crossflow import ViscousCrossflow, jorgensen_normal_force
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.unsteady import UnsteadyLoads

P, T = 4500.0, 217.0


def _ogive(nose_length=0.39):
    """Pointed tangent-ogive cylinder (L/D 23, no flare, no fins)."""
    return Vehicle._make("ogive", flare=False, fins=(), nose_length=nose_length)


def _slope(model, mach, da=1e-4):
    return (model.loads(mach, P, T, da).CN - model.loads(mach, P, T, -da).CN) / (2 * da)


def _cp_max(mach):
    return (_pitot_ratio(mach, 1.4) - 1.0) / (0.7 * mach * mach)


@pytest.mark.parametrize("mach", [2.0, 3.0, 6.0])
def test_small_incidence_slope_is_slender_body_theory(mach):
    """C_N_alpha of the default on a pointed ogive-cylinder against 2 A_b / S_ref per rad.

    Modified Newtonian theory has slender-body theory's linear pressure 4 alpha r' cos(phi)
    times Cp_max / 2 (0.83 / 0.88 / 0.91 at Mach 2 / 3 / 6), and a nose of finite slope
    weights it by cos^2(delta_0): so the slope is (Cp_max / 2) x slender-body theory within
    0.5 % on a thin (10-calibre) ogive and 4 % on the vehicle's 3-calibre ogive (19-deg
    tip), i.e. slender-body theory within 20 % at Mach >= 2.
    """
    for nose, tol in ((1.3, 5e-3), (0.39, 4e-2)):
        og = _ogive(nose)
        sbt = 2.0 * math.pi * og.radius_body**2 / og.s_ref
        slope = _slope(AeroModel3D(og, n_x=120, n_phi=32), mach)
        assert slope / sbt == pytest.approx(0.5 * _cp_max(mach), rel=tol)
        assert slope / sbt == pytest.approx(1.0, abs=0.2)
    # the former local-inclination default had 8-13x slender-body theory (strip theory)
    old = AeroModel3D(_ogive(), incidence="local-inclination", crossflow=False)
    assert _slope(old, 3.0) / sbt > 5.0


@pytest.mark.parametrize("mach", [2.0, 3.0])
def test_normal_force_follows_jorgensens_body_alone_correlation(mach):
    """C_N(alpha) of the default (viscous crossflow on) against Jorgensen (NASA TR R-474).

    Band 0.85-1.2 of the correlation at 5, 10, 20 deg (measured 0.99-1.13 on the 60 x 16
    mesh): the model is not Jorgensen's formula. Its potential part is slender-body theory
    times Cp_max / 2 (0.83-0.88 here, previous test) and its crossflow part is the Newtonian
    sin^2 load plus the excess of Allen & Perkins' term over it, so the band allows the
    15-20 % these two can differ from the correlation's terms; the former local-inclination
    treatment is 2.9-8x the correlation.
    """
    og = _ogive()
    model = AeroModel3D(og)
    old = AeroModel3D(og, incidence="local-inclination")
    nb = model._n_body
    ap = float(np.sum(model.mesh.areas[:nb] * np.abs(np.repeat(model._ring_b, model.n_phi))))
    ap /= math.pi
    ab = math.pi * og.radius_body**2
    for deg in (5.0, 10.0, 20.0):
        a = math.radians(deg)
        jg = float(jorgensen_normal_force(a, mach, ab, ap, og.s_ref, og.length / og.diameter))
        assert 0.85 < model.loads(mach, P, T, a).CN / jg < 1.2
        assert old.loads(mach, P, T, a).CN / jg > 2.5


def test_crossflow_drag_is_counted_once():
    """The viscous term adds only what Allen & Perkins' ring force exceeds the Newtonian
    crossflow force by; on a cylinder the latter is (2/3) Cp_max q D sin^2(sigma) per unit
    length (the Newtonian drag coefficient of a circular cylinder)."""
    og = _ogive()
    model = AeroModel3D(og, n_x=60, n_phi=64, crossflow=False)
    a, mach = math.radians(12.0), 3.0
    geo = model.crossflow_geometry(np.array([math.cos(a), 0.0, math.sin(a)]), None, None)
    ndot, area, sn, _, cs = geo
    q = 0.7 * P * mach**2
    f = model.newtonian_crossflow_force(ndot, area, sn, cs, mach, q)
    x = np.unique(model.mesh.x[: model._n_body])
    dx = np.diff(model.vehicle._x_stations(model.n_x))
    cyl = (x > 0.5) & (x < 2.9)
    want = 2.0 / 3.0 * _cp_max(mach) * q * og.diameter * math.sin(a) ** 2 * dx[cyl]
    np.testing.assert_allclose(f[cyl], want, rtol=2e-3)  # 64 sectors
    # it is the crossflow part of the Newtonian increment: the cylinder's whole normal force
    ld = model.loads(mach, P, T, a)
    fz = -(ld.panel_pressure - P) * model.mesh.areas * model.mesh.normals[:, 2]
    ring_fz = fz[: model._n_body].reshape(model.n_x, -1).sum(axis=1)
    np.testing.assert_allclose(ring_fz[cyl], f[cyl] * math.cos(0.0), rtol=1e-9)
    # the viscous increment subtracts it, and never goes negative
    xf = ViscousCrossflow()
    eta = xf.efficiency(og)
    nr = np.broadcast_to(model._xf_nr, ndot.shape)
    p = np.full(ndot.shape, P)
    full = xf.ring_increment(ndot, area, sn, mach, q, eta, nr, p, 0.3 * P)
    part = xf.ring_increment(ndot, area, sn, mach, q, eta, nr, p, 0.3 * P, inviscid=0.5 * f)
    none = xf.ring_increment(ndot, area, sn, mach, q, eta, nr, p, 0.3 * P, inviscid=10 * f)

    def ring_force(dp):
        return np.sum(-dp * area * ndot, axis=-1)

    np.testing.assert_allclose(
        ring_force(part)[cyl], np.maximum(ring_force(full) - 0.5 * f, 0.0)[cyl], rtol=1e-9
    )
    assert np.all(none[cyl] == 0.0)


def test_shipped_euler_comparison_prefers_the_default():
    """Regenerated from the shipped 3-D Euler data (not hard-coded): the default's inviscid
    part (crossflow off) is within 5 % of the Euler C_N at 5 and 10 deg and closer to it
    than the local-inclination kernels at 5, 10 and 20 deg, in C_N, C_m and the cylinder's
    share of the normal force."""
    from fsji_cases.cfd._body3d import load_body3d, model_comparison

    raw = load_body3d()
    cases = raw["body3d_cases"]
    coarse = cases.sort_values("n_cells").groupby("alpha_deg").head(1)
    v = Vehicle.baseline()
    models = {
        "new": AeroModel3D(v, crossflow=False),
        "old": AeroModel3D(v, crossflow=False, incidence="local-inclination"),
    }
    out = model_comparison(raw["body3d_surface"], coarse, models)
    loads = out["body3d_loads"].set_index("alpha_deg")
    for alpha, r in loads.iterrows():
        for k in ("CN", "Cm"):
            assert abs(r[f"{k}_new"] - r[f"{k}_cfd"]) < abs(r[f"{k}_old"] - r[f"{k}_cfd"])
        if alpha <= 10.0:
            assert r["CN_new"] == pytest.approx(r["CN_cfd"], rel=0.05)
    sec = out["body3d_sections"]
    for _alpha, g in sec.groupby("alpha_deg"):
        cyl = {}
        for src, h in g.groupby("source"):
            h = h.sort_values("x")
            cum = np.interp([0.39, 2.40], h["x"], h["CN_cum"])
            cyl[src] = cum[1] - cum[0]
        assert abs(cyl["new"] - cyl["cfd"]) < abs(cyl["old"] - cyl["cfd"])


@pytest.mark.parametrize("incidence", INCIDENCE_TREATMENTS)
def test_physical_bounds_of_every_treatment(incidence):
    """Jets off: no panel above the free-stream pitot pressure or at or below vacuum, at
    any total incidence to 90 deg and any roll; mirror-symmetric in beta, odd in alpha."""
    v = Vehicle.finned()
    model = AeroModel3D(v, n_x=30, n_phi=16, incidence=incidence)
    pitot = _pitot_ratio(3.0, 1.4) * P
    for sigma in np.radians([0.0, 5.0, 30.0, 60.0, 89.0]):
        for roll in (0.0, 0.7, 2.0):
            a, b = sigma * math.cos(roll), sigma * math.sin(roll)
            p = model.loads(3.0, P, T, a, beta=b).panel_pressure
            assert p.max() <= pitot * (1 + 1e-12) and p.min() > 0.0
    c = model.loads(3.0, P, T, 0.2, beta=0.1).coefficients
    m = model.loads(3.0, P, T, 0.2, beta=-0.1).coefficients
    n = model.loads(3.0, P, T, -0.2, beta=0.1).coefficients
    for k in ("C_X", "C_Z", "C_MY"):
        assert c[k] == pytest.approx(m[k], rel=1e-10)
    for k in ("C_Z", "C_MY"):
        assert c[k] == pytest.approx(-n[k], rel=1e-10)
    for k in ("C_Y", "C_MZ"):
        assert c[k] == pytest.approx(-m[k], rel=1e-10)


def test_rigid_rotation_mode_is_flight_at_alpha_plus_theta():
    """A rigid nose-up 'mode' of angle theta equals flying at alpha + theta (forces in
    rotated axes), steady and through UnsteadyLoads, with the viscous crossflow on."""
    v = Vehicle.baseline()
    c, th = 0.1, 0.05
    m = AeroModel3D(v, rigid_rotation_mode(c), n_x=40, n_phi=12)
    alpha = math.radians(4.0)
    de = m.loads(3.0, P, T, alpha, eta=[th / c])
    rot = m.loads(3.0, P, T, alpha + th)
    # vehicle axes x aft, z up; the deformed body is the rotated body (nose up by th)
    cth, sth = math.cos(th), math.sin(th)
    fx = rot.force[0] * cth + rot.force[2] * sth
    fz = rot.force[2] * cth - rot.force[0] * sth
    assert de.force[0] == pytest.approx(fx, rel=1e-9)
    assert de.force[2] == pytest.approx(fz, rel=1e-9)
    u = pd.DataFrame({"altitude": [21300.0] * 2, "mach": 3.0, "alpha": alpha, "eta_0": th / c})
    sim = UnsteadyLoads(m, memory=False, jet_transient=None).simulate(u, dt=1e-4)
    ld = m.loads_altitude(21300.0, 3.0, alpha, 0.0, eta=[th / c])
    assert sim["C_Z"].iloc[-1] == pytest.approx(ld.coefficients["C_Z"], rel=1e-9)
    assert sim["C_X"].iloc[-1] == pytest.approx(ld.coefficients["C_X"], rel=1e-9)


def test_bad_incidence_option():
    with pytest.raises(ValueError, match="incidence"):
        AeroModel3D(Vehicle.baseline(), incidence="strip")

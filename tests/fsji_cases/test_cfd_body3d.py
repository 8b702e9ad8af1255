"""3-D Euler of the baseline body at incidence: mesh mapping, shipped data, study, tiny live case.

The shipped tables are read with pandas alone; the tiny solver case runs only when
OpenFOAM and foamlib are installed (skipped with the reason otherwise).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsji_cases.cfd import Body3DCase, body3d_study, load_body3d, run_body3d
from fsji_cases.cfd._body3d import (
    _coefficients,
    body3d_tables,
    model_comparison,
    sectional_normal_force,
)
from fsji_cases.cfd._foam import foam_available
from fsji_cases.vehicle import Vehicle

NEED_FOAM = pytest.mark.skipif(
    not foam_available(),
    reason="OpenFOAM (rhoCentralFoam, blockMesh) and foamlib not installed: "
    "apt-get install openfoam; pip install 'fsji-romkit[cfd]'",
)


def _unit_grid(n):
    a, b, c = np.meshgrid(*(np.linspace(0, 1, k + 1) for k in n), indexing="ij")
    return np.column_stack([a.ravel(), b.ravel(), c.ravel()]), (a, b, c)


# ------------------------------------------------------------------ case definition, mesh
def test_body3d_case_rejects_bad_input():
    with pytest.raises(ValueError, match="mach"):
        Body3DCase("a", 0.8, 5.0)
    with pytest.raises(ValueError, match="alpha_deg"):
        Body3DCase("a", 3.0, 45.0)
    with pytest.raises(ValueError, match="n_phi"):
        Body3DCase("a", 3.0, 5.0, n_phi=3)
    with pytest.raises(ValueError, match="flow_throughs"):
        Body3DCase("a", 3.0, 5.0, flow_throughs=1.5)
    with pytest.raises(ValueError, match="x_tip"):
        Body3DCase("a", 3.0, 5.0, x_tip=0.3)
    with pytest.raises(ValueError, match="zone_breaks"):
        Body3DCase("a", 3.0, 5.0, zone_breaks=(3.5,))


def test_mapped_mesh_puts_the_wall_on_the_body_and_the_symmetry_plane_at_y0():
    case = Body3DCase("m", 3.0, 10.0, n_x=24, n_r=10, n_phi=10)
    v = Vehicle.baseline()
    for zone, nx in enumerate(case.zone_cells()):
        unit, (a, b, c) = _unit_grid((nx, case.n_r, case.n_phi))
        pts = case.map_points(zone, unit)
        r = np.hypot(pts[:, 1], pts[:, 2])
        wall = np.isclose(unit[:, 1], 0.0)
        np.testing.assert_allclose(r[wall], v.radius(pts[wall, 0]), rtol=1e-12, atol=1e-12)
        assert np.all(r[~wall] > v.radius(pts[~wall, 0]))  # fluid outside the body
        sym = np.isclose(unit[:, 2], 0.0) | np.isclose(unit[:, 2], 1.0)
        np.testing.assert_allclose(pts[sym, 1], 0.0, atol=1e-12)
        assert np.all(pts[~sym, 1] > 0.0)  # half domain y > 0
        # phi = 0 is the bottom (windward) ray: z < 0 there
        assert np.all(pts[np.isclose(unit[:, 2], 0.0), 2] < 0)
        # zones abut: zone 0 ends where zone 1 starts, with the same cross-section
        if zone == 0:
            out0 = pts[np.isclose(unit[:, 0], 1.0)]
        else:
            np.testing.assert_allclose(pts[np.isclose(unit[:, 0], 0.0)], out0, atol=1e-12)
    # radial spacing grows monotonically away from the wall
    s = case.radial_fraction(np.full(11, 1.5), np.linspace(0, 1, 11))
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0)
    assert np.all(np.diff(np.diff(s)) > -1e-12)


def test_outer_boundary_contains_the_nose_shock_and_the_leeward_mach_cone():
    for alpha in (5.0, 10.0, 20.0):
        case = Body3DCase("o", 3.0, alpha)
        x = 2.0
        a = math.radians(alpha)
        mu = math.asin(1 / 3.0)
        # leeward: the free-stream Mach cone from the tip, seen from the body axis
        lee = x * math.tan(mu + a)
        assert case.outer_radius(x, math.pi) > lee
        # windward: beyond the Mach line on that side too
        assert case.outer_radius(x, 0.0) > x * math.tan(max(mu - a, 0.0))


def test_slender_body_potential_has_the_slender_body_slope_and_moment():
    from fsji_cases.cfd._body3d import slender_body_potential

    v = Vehicle.baseline()
    a = 1e-4
    sb = slender_body_potential(a)
    a_b = math.pi * v.radius(v.length) ** 2
    assert sb["CN"] / a == pytest.approx(2 * a_b / v.s_ref, rel=1e-6)
    # moment: nose-up from the nose, nose-down from the flare; the volume by quadrature
    x = np.linspace(0, v.length, 200001)
    vol = np.trapezoid(math.pi * v.radius(x) ** 2, x)
    want = 2 * (vol - a_b * (v.length - v.x_ref_moment)) / (v.s_ref * v.length)
    assert sb["Cm"] / a == pytest.approx(want, rel=1e-5)
    assert slender_body_potential(0.0)["CN"] == 0.0


def test_settings_key_follows_the_settings():
    a = Body3DCase("k", 3.0, 5.0)
    assert a.key() == Body3DCase("k", 3.0, 5.0).key()
    assert a.key() != Body3DCase("k", 3.0, 5.0, n_phi=30).key()
    assert a.key() != Body3DCase("k", 3.0, 10.0).key()


def test_coefficients_of_a_uniform_pressure_on_a_closed_ring_vanish():
    # a uniform overpressure on a cylinder ring (no end faces) gives no normal force
    # and no axial force; a pressure on the windward half pushes the body up (+C_N)
    import pandas as pd

    case = Body3DCase("c", 3.0, 5.0)
    phi = np.linspace(0, math.pi, 41)
    pc = 0.5 * (phi[1:] + phi[:-1])
    dphi = np.diff(phi)
    r, dx, x = 0.065, 0.1, 1.0
    # area vectors point into the body (out of the fluid): -e_r
    area = np.column_stack([np.zeros_like(pc), -np.sin(pc), np.cos(pc)]) * (r * dphi * dx)[:, None]
    wall = pd.DataFrame(
        {
            "x": x,
            "y": r * np.sin(pc),
            "z": -r * np.cos(pc),
            "Ax": area[:, 0],
            "Ay": area[:, 1],
            "Az": area[:, 2],
            "p_ratio": 2.0,
        }
    )
    c = _coefficients(wall, case)
    assert abs(c["CN"]) < 1e-3 * 2.0 * r * dx / 0.39 and c["CA"] == 0.0
    wall["p_ratio"] = np.where(pc < 0.5 * math.pi, 2.0, 1.0)
    c = _coefficients(wall, case)
    q = 0.5 * 1.4 * 9.0
    # windward half at dp = p_inf over the projected area 2 r dx, both halves of the body
    want = 1.0 * (2 * r * dx) / (q * 0.39)
    assert c["CN"] == pytest.approx(want, rel=2e-3)
    assert c["Cm"] == pytest.approx(-want * (x - 1.5) / 3.0, rel=2e-3)  # aft of x_ref: nose down


# ------------------------------------------------------------------ shipped data
@pytest.fixture(scope="module")
def shipped():
    return load_body3d()


def test_shipped_cases_are_converged_and_record_their_cost(shipped):
    cases = shipped["body3d_cases"]
    assert set(cases["alpha_deg"]) >= {5.0, 10.0}
    assert cases["converged"].all()  # nothing unconverged is shipped
    assert (cases["force_drift"] < 0.005).all()
    assert cases["zone_outlets_supersonic"].all()
    assert (cases["min_axial_mach_zone_outlet"] > 1.0).all()
    assert (cases["cpu_seconds"] > 0).all() and (cases["solver"] == "rhoCentralFoam").all()


def test_shipped_coefficients_are_the_integral_of_the_shipped_surface(shipped):
    cases, surf = shipped["body3d_cases"], shipped["body3d_surface"]
    for _, row in cases.iterrows():
        s = surf[surf["case"] == row["name"]]
        c = _coefficients(s, Body3DCase("x", row["mach"], row["alpha_deg"]))
        for k in ("CN", "CA", "Cm"):
            assert c[k] == pytest.approx(row[k], rel=1e-4, abs=1e-7)
        sec = sectional_normal_force(s, row["mach"], x0=row["x_tip"])
        # the sectional distribution integrates to C_N
        from fsji_cases.cfd._body3d import _ring_widths

        total = float(np.sum(sec["dCN_dxi"] * _ring_widths(sec["x"], 3.0, row["x_tip"])))
        assert total == pytest.approx(row["CN"], rel=1e-4)
        assert sec["CN_cum"].iloc[-1] == pytest.approx(row["CN"], rel=1e-4)
        # the last ring ends at the base
        edges_end = row["x_tip"] + 3.0 * _ring_widths(sec["x"], 3.0, row["x_tip"]).sum()
        assert edges_end == pytest.approx(3.0, abs=1e-4)  # x shipped to 6 digits


def test_shipped_surface_is_physical(shipped):
    from fsji_cases import gasdynamics as gd

    cases, surf = shipped["body3d_cases"], shipped["body3d_surface"]
    pitot = float(gd.normal_shock_pressure_ratio(3.0))  # static behind the normal shock
    g = 1.4
    m2sq = (1 + 0.5 * (g - 1) * 9.0) / (g * 9.0 - 0.5 * (g - 1))
    pitot *= (1 + 0.5 * (g - 1) * m2sq) ** (g / (g - 1))  # pitot pressure / p_inf
    assert surf["p_ratio"].max() < pitot
    assert surf["p_ratio"].min() > 0.0
    assert (surf["y"] >= -1e-12).all()  # half domain
    # the normal force grows with incidence, faster than linearly (body of revolution)
    coarse = cases.loc[cases.groupby("alpha_deg")["n_cells"].idxmin()].sort_values("alpha_deg")
    cn = coarse["CN"].to_numpy()
    assert np.all(np.diff(cn) > 0) and np.all(cn > 0)
    # on every ring the windward ray carries more pressure than the leeward one
    s = surf[surf["case"] == coarse["name"].iloc[-1]]
    for _, ring in s.groupby(s["x"].round(6)):
        ring = ring.sort_values("phi_deg")
        assert ring["p_ratio"].iloc[0] > ring["p_ratio"].iloc[-1]


def test_shipped_grid_check_changes_the_loads_little(shipped):
    cases = shipped["body3d_cases"]
    multi = cases.groupby("alpha_deg").filter(lambda g: len(g) > 1)
    assert not multi.empty  # a grid check is shipped
    for _, g in multi.groupby("alpha_deg"):
        g = g.sort_values("n_cells")
        assert abs(g["CN"].iloc[0] / g["CN"].iloc[-1] - 1) < 0.05


def test_body3d_study_compares_the_shipped_cfd_with_the_current_model(shipped):
    from fsji_cases.vehicle.aero3d import AeroModel3D

    v = Vehicle.baseline()
    models = {"tangent_cone": AeroModel3D(v, windward="tangent-cone", n_x=30, n_phi=8)}
    out = body3d_study(shipped, models)
    loads = out["cfd_body3d_loads"]
    assert len(loads) == int(shipped["body3d_cases"]["converged"].sum())
    row = loads.iloc[0]
    want = models["tangent_cone"].loads_at(3.0, 4513.0, 217.9, math.radians(row["alpha_deg"]))
    assert row["CN_tangent_cone"] == pytest.approx(want.CN)
    st = out["cfd_body3d_stations"]
    assert set(st["station"]) == {0.065, 0.5, 0.9}
    assert np.isfinite(st[["cp_cfd", "cp_tangent_cone"]].to_numpy()).all()
    assert not out["cfd_body3d_grid"].empty


def test_model_comparison_skips_unconverged_cases(shipped):
    cases = shipped["body3d_cases"].copy()
    cases["converged"] = False
    out = model_comparison(shipped["body3d_surface"], cases, {})
    assert out["body3d_loads"].empty


# ------------------------------------------------------------------ live
@NEED_FOAM
def test_tiny_3d_case_runs_zone_by_zone_and_is_not_rerun(tmp_path, monkeypatch):
    case = Body3DCase("tiny3d", 3.0, 10.0, n_x=12, n_r=5, n_phi=6, flow_throughs=2.0)
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    res = run_body3d(case, tmp_path, nice=0)
    m = res.meta
    assert m["n_cells"] == case.n_cells and len(m["zones"]) == 2
    assert m["zone_outlets_supersonic"] and m["zones"][0]["min_axial_mach_outlet"] > 1.0
    assert m["cpu_seconds"] > 0 and m["n_steps"] > 0
    assert (res.wall["y"] > 0).all() and len(res.wall) == sum(case.zone_cells()) * case.n_phi
    t = body3d_tables([res])
    assert t["body3d_cases"]["CN"].iloc[0] > 0  # lift up at positive incidence
    # windward (bottom) faces carry the higher pressure
    w = t["body3d_surface"]
    assert w.loc[w["phi_deg"] < 45, "p_ratio"].mean() > w.loc[w["phi_deg"] > 135, "p_ratio"].mean()
    # a finished case is read back, the solver is not called again
    from fsji_cases.cfd import _foam

    monkeypatch.setattr(_foam, "run_tool", lambda *a, **k: pytest.fail("reran a finished case"))
    again = run_body3d(case, tmp_path)
    assert again.meta["key"] == m["key"]


def test_study_block_writes_the_body3d_tables_and_figure(cfd_study, cfd_study_figures):
    # the cfd study run of this test run (conftest.py): its body3d block and figure
    out, drawn = cfd_study_figures
    for name in ("cfd_body3d_loads", "cfd_body3d_stations", "cfd_body3d_grid"):
        assert name in cfd_study.tables and (out / f"{name}.csv").exists()
    assert "fig_cfd_body3d.png" in {p.name for p in drawn}
    assert (out / "fig_cfd_body3d.png").stat().st_size > 10_000

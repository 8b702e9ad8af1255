"""CFD level (issue 18): driver, references, shipped database, the `cfd` study.

The shipped tables are read with pandas alone; the one tiny solver case runs only
when OpenFOAM and foamlib are installed (skipped with the reason otherwise).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsji_cases import gasdynamics as gd
from fsji_cases.cfd import (
    WallCase,
    observed_order,
    panel_axial_coefficient,
    planar_profile_case,
    shock_expansion_2d,
    vehicle_axisymmetric_case,
)
from fsji_cases.cfd._foam import foam_available

HAVE_FOAM = foam_available()
NEED_FOAM = pytest.mark.skipif(
    not HAVE_FOAM,
    reason="OpenFOAM (rhoCentralFoam, blockMesh) and foamlib not installed: "
    "apt-get install openfoam; pip install 'fsji-romkit[cfd]'",
)


# ------------------------------------------------------------------ references
def test_shock_expansion_wedge_is_the_oblique_shock():
    th = np.radians(np.full(5, 12.0))
    p = shock_expansion_2d(3.0, th)
    np.testing.assert_allclose(p, gd.oblique_shock_pressure_ratio(3.0, th[0]), rtol=1e-12)


def test_shock_expansion_turns_from_the_post_shock_state():
    from fsji_cases.cfd._validation import oblique_shock_mach

    th = np.radians([15.0, 5.0, -5.0])
    p = shock_expansion_2d(2.5, th)
    p2 = gd.oblique_shock_pressure_ratio(2.5, th[0])
    m2 = oblique_shock_mach(2.5, th[0])
    want = p2 * gd.expansion_pressure_ratio(m2, th[0] - th, 1.4)[0]
    np.testing.assert_allclose(p, want, rtol=1e-12)
    # M2 from the normal-shock relations (Anderson Table: M 2.5, theta 15 deg -> M2 ~ 1.87)
    assert abs(float(m2) - 1.87) < 0.01


def test_shock_expansion_leading_edge_expansion_and_detachment():
    p = shock_expansion_2d(3.0, np.radians([-10.0, -10.0]))
    np.testing.assert_allclose(p, gd.expansion_pressure_ratio(3.0, np.radians(10.0))[0])
    assert np.all(np.isnan(shock_expansion_2d(2.0, np.radians([40.0, 30.0]))))


def test_observed_order_and_richardson_recover_a_known_series():
    f = [1.0 + 0.3 * h**2 for h in (0.25, 0.5, 1.0)]  # finest first
    est = observed_order(*f)
    assert est["observed_order"] == pytest.approx(2.0, abs=1e-12)
    assert est["richardson"] == pytest.approx(1.0, abs=1e-12)
    assert math.isnan(observed_order(1.0, 1.1, 1.0)["observed_order"])  # oscillatory


# ------------------------------------------------------------------ case definitions
def test_wallcase_rejects_bad_input():
    x, y = (0.0, 0.5, 1.0), (0.0, 0.1, 0.2)
    with pytest.raises(ValueError, match="breaks"):
        WallCase("a", x, y, 3.0, 1e4, 220.0, breaks=(0.3,))
    with pytest.raises(ValueError, match="radius"):
        WallCase("a", x, y, 3.0, 1e4, 220.0, axisymmetric=True)
    with pytest.raises(ValueError, match="mach"):
        WallCase("a", x, y, 0.9, 1e4, 220.0)
    with pytest.raises(ValueError, match="increasing"):
        WallCase("a", (0.0, 1.0, 0.5), y, 3.0, 1e4, 220.0)
    with pytest.raises(ValueError, match="together"):
        from fsji_cases.cfd import JetSlot

        WallCase("a", x, y, 3.0, 1e4, 220.0, jet=JetSlot(1e5, 300.0))


def test_planar_case_turns_the_profile_by_alpha():
    ww = planar_profile_case("wedge", 10.0, "windward", 3.0, n_x=20, n_y=10)
    lw = planar_profile_case("wedge", 10.0, "leeward", 3.0, n_x=20, n_y=10)
    slope = lambda c: math.degrees(math.atan2(c.y[-1] - c.y[0], c.x[-1] - c.x[0]))  # noqa: E731
    assert slope(ww) == pytest.approx(20.0)
    assert slope(lw) == pytest.approx(0.0, abs=1e-12)
    assert ww.key() != lw.key()
    ax = vehicle_axisymmetric_case(3.0, n_x=30, n_y=10)
    assert ax.axisymmetric and min(ax.y) > 0 and ax.n_cells == sum(ax.block_cells()) * 10


def test_write_case_blockmesh_layout(tmp_path):
    pytest.importorskip("foamlib", reason="foamlib (the cfd extra) not installed")
    from foamlib import FoamFile

    from fsji_cases.cfd import slot_jet_case, write_case

    case = slot_jet_case(3.0, 5.0, 1e-3, n_x=40, n_y=10)
    d = write_case(case, tmp_path / "c")
    bmd = FoamFile(d / "system" / "blockMeshDict")
    names = [b[0] for b in bmd["boundary"]]
    assert set(names) == {"inlet", "outlet", "top", "wall", "jet", "front", "back"}
    assert len(bmd["vertices"]) == 2 * 2 * 4  # 4 stations x (wall, top) x 2 planes
    p = FoamFile(d / "0" / "p")
    g = 1.4
    pe = 5.0 * case.p_inf * (2 / (g + 1)) ** (g / (g - 1))
    assert float(p["boundaryField"]["jet"]["value"]) == pytest.approx(pe)


# ------------------------------------------------------------------ shipped data
def test_shipped_cases_record_solver_and_settings(shipped):
    cases = shipped["cases"]
    assert set(cases["solver"]) == {"rhoCentralFoam"}
    assert cases["openfoam_version"].str.startswith("v").all()
    assert (cases["n_cells"] > 0).all() and (cases["cpu_seconds"] > 0).all()
    assert cases["settings"].str.contains('"mach"').all()


def test_shipped_planar_wedge_matches_the_exact_oblique_shock(shipped):
    s = shipped["planar_surface"]
    w = s[(s["profile"] == "wedge") & (s["group"] == "planar")]
    checked = 0
    for _, d in w.groupby("case"):
        core = d[d["x"] > 0.1]
        theta = np.radians(core["theta_deg"].iloc[0])
        checked += 1
        exact = (
            gd.oblique_shock_pressure_ratio(3.0, theta)
            if theta > 0
            else gd.expansion_pressure_ratio(3.0, -theta)[0]
        )
        assert core["p_ratio"].mean() == pytest.approx(float(exact), rel=0.005)
        # the aft half too: the 30-deg case (4 deg below detachment) needed 6 passages
        aft = core[core["x"] > 0.5 * d["x"].max()]
        assert aft["p_ratio"].mean() == pytest.approx(float(exact), rel=0.005)
    assert checked == 6


def test_shipped_axial_force_is_the_panel_integral_of_the_shipped_surface(shipped):
    from fsji_cases.vehicle import AeroModel, Vehicle

    model = AeroModel(Vehicle.baseline())
    for _, row in shipped["axisym_loads"].iterrows():
        s = shipped["axisym_surface"]
        s = s[s["mach"] == row["mach"]]
        ca = panel_axial_coefficient(model, s["x"], s["p_ratio"], row["mach"])
        assert ca == pytest.approx(row["CA_cfd"], rel=1e-4)
        assert row["CA_tangent_wedge"] == pytest.approx(
            model.loads(row["mach"], 4513.0, 217.9, 0.0).CA, rel=1e-5
        )


def test_shipped_grid_study_has_three_grids(shipped):
    g = shipped["grid_convergence"]
    assert len(g) == 3 and g["n_cells"].is_monotonic_decreasing


# ------------------------------------------------------------------ study and CLI
def test_cfd_study_draws_from_the_shipped_data(cfd_study):
    report, tmp_path = cfd_study, cfd_study.out_dir
    tables = report.tables
    assert {"cfd_planar_errors", "cfd_axisym_loads", "cfd_grid_convergence"} <= set(tables)
    err = tables["cfd_planar_errors"]
    assert (err["rms_shock_expansion"] >= 0).all()
    for name in ("fig_cfd_planar_wedge", "fig_cfd_axisymmetric_vehicle"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


def test_cli_rerun_without_openfoam_says_how_to_install(tmp_path, monkeypatch, capsys):
    from fsji_cases.cli import main
    from fsji_cases.studies import cfd as study

    monkeypatch.setattr(study, "foam_available", lambda: False)
    rc = main(["reproduce", "cfd", "--rerun", "--out", str(tmp_path)])
    assert rc == 2
    assert "apt-get install openfoam" in capsys.readouterr().err


# ------------------------------------------------------------------ one tiny solver run
@NEED_FOAM
def test_tiny_wedge_case_runs_and_is_not_rerun(tmp_path):
    from fsji_cases.cfd import run_case

    case = planar_profile_case("wedge", 0.0, "windward", 3.0, n_x=24, n_y=12, flow_throughs=2.0)
    assert case.n_cells == 288
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    res = run_case(case, tmp_path, nice=0)
    core = res.wall[res.wall["x"] > 0.3]
    exact = float(gd.oblique_shock_pressure_ratio(3.0, math.radians(10.0)))
    assert core["p_ratio"].mean() == pytest.approx(exact, rel=0.03)
    assert res.meta["n_steps"] > 0 and res.meta["openfoam_version"].startswith("v")
    again = run_case(case, tmp_path)  # finished: read back, not rerun
    for k in ("key", "n_steps", "cpu_seconds", "max_abs_dp_last"):
        assert again.meta[k] == res.meta[k]
    assert not (tmp_path / case.name).exists()  # fields removed, compact result kept


def test_shipped_case_settings_are_those_of_the_database_cases(shipped):
    """Options added to WallCase later stay out of the key at their defaults."""
    import json

    from fsji_cases.cfd import database_cases

    settings = dict(zip(shipped["cases"]["name"], shipped["cases"]["settings"], strict=True))
    checked = 0
    for group in ("planar", "grid", "axisym", "slotjet", "slotjet_grid"):
        for case in database_cases()[group]:
            want = json.loads(json.dumps(case.settings(), default=repr))
            assert json.loads(settings[case.name]) == want, case.name
            checked += 1
    assert checked >= 27


def test_flow_angle_turns_the_free_stream_towards_the_wall_and_enters_the_key():
    x, y = (0.0, 0.1), (0.0, 0.0)
    plain = WallCase("p", x, y, 2.0, 1e4, 220.0)
    turned = WallCase("p", x, y, 2.0, 1e4, 220.0, flow_angle=5.0, sample_interval=1e-6)
    u, v, w = turned.free_stream_velocity
    assert math.hypot(u, v) == pytest.approx(turned.velocity, rel=1e-12) and w == 0.0
    assert v < 0 and math.degrees(math.atan2(-v, u)) == pytest.approx(5.0, rel=1e-12)
    assert plain.free_stream_velocity == [plain.velocity, 0.0, 0.0]
    assert "flow_angle" not in plain.settings() and "sample_interval" not in plain.settings()
    assert turned.settings()["flow_angle"] == 5.0 and turned.key() != plain.key()
    with pytest.raises(ValueError, match="flow_angle"):
        WallCase("p", x, y, 2.0, 1e4, 220.0, flow_angle=75.0)
    with pytest.raises(ValueError, match="sample_interval"):
        WallCase("p", x, y, 2.0, 1e4, 220.0, sample_interval=0.0)


@NEED_FOAM
def test_tiny_incidence_step_records_a_wall_history(tmp_path):
    """Flat plate, free stream turned 5 deg at t = 0: compressed at once, oblique shock last."""
    from fsji_cases.cfd import run_case

    mach, t_inf = 3.0, 217.9
    case = WallCase(
        "step",
        (0.0, 0.1),
        (0.0, 0.0),
        mach,
        4513.0,
        t_inf,
        n_x=48,  # 24 x 16 smears the leading-edge shock over the first half
        n_y=24,
        height=0.12,
        y_grading=2.0,
        flow_angle=5.0,
        flow_throughs=2.0,
        sample_interval=1e-5,
    )
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    res = run_case(case, tmp_path, nice=0)
    h = res.history
    times = np.sort(h["time"].unique())
    assert len(times) >= 15 and set(h.columns) >= {"time", "x", "p", "T", "p_ratio"}
    first, last = h[h["time"] == times[0]], h[h["time"] == times[-1]]
    mid = lambda d: float(np.interp(0.06, d["x"], d["p_ratio"]))  # noqa: E731
    exact = float(gd.oblique_shock_pressure_ratio(mach, math.radians(5.0)))
    # compressed at once (on this coarse grid the piston jump is smeared over the
    # first wall cell's crossing time), not yet steady
    assert 1.05 < mid(first) < exact - 0.1
    assert mid(last) == pytest.approx(exact, rel=0.03)
    again = run_case(case, tmp_path)  # the history is part of the stored result
    assert again.history is not None and len(again.history) == len(h)


# ------------------------------------------------------------------ multi-fidelity slot jet
def test_fusion_recovers_a_scaled_cheap_model_that_expensive_only_kriging_misses():
    from fsji_cases.cfd._multifidelity import ci_table, loo_study
    from fsji_cases.cfd._slotjet import design, model_profile

    X = design(8, 3)
    # an "expensive" level that is exactly 1.5 x the cheap model's interaction
    P = np.array([1.0 + 1.5 * (model_profile(*x) - 1.0) for x in X])
    errors, preds = loo_study(X, P, n_cheap=40)
    med = errors.groupby("method")["l2"].median()
    assert med["fused"] < 0.5 * med["kriging"]
    assert set(preds["method"]) == {"cfd", "cheap", "kriging", "fused"}
    ci = ci_table(errors)
    assert (ci["lower"] <= ci["median"]).all() and (ci["median"] <= ci["upper"]).all()


def test_slot_jet_case_resolves_the_slot():
    from fsji_cases.cfd import slot_jet_case

    case = slot_jet_case(3.0, 5.0, 0.5e-3, n_x=100, n_y=44)
    assert case.block_cells()[1] >= 6 and case.jet_block == 1 and case.mu > 0


def test_shipped_slot_jet_grid_study_shows_the_separation_is_not_grid_converged(shipped):
    """Three grids of one slot jet: the separation grows with every refinement (documented)."""
    from fsji_cases.cfd._jetswitch_tables import separation_onset
    from fsji_cases.studies.cfd import slotjet_grid_summary

    grid = shipped["slotjet_grid"]
    s = slotjet_grid_summary(grid)
    assert list(s["n_x"]) == [200, 140, 100]  # finest first
    fine = grid[grid["n_x"] == 200]
    assert s["x_s_mm"].iloc[0] == pytest.approx(
        1e3 * separation_onset(fine["x_rel"], fine["p_cfd"]), rel=1e-12
    )
    # finer grid -> longer separation, more upstream force, deeper wake: no convergence yet
    assert np.all(np.diff(s["x_s_mm"].to_numpy()) < -3.0)
    assert np.all(np.diff(s["F_up"].to_numpy()) < 0) and np.all(np.diff(s["F_down"]) > 0)
    assert s["x_s_mm_order"].iloc[0] < 0.5 and np.isnan(s["x_s_mm_richardson"].iloc[0])
    assert (s["max_abs_dp_last"] < 0.1).all()  # each grid itself is steady

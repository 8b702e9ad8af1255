"""`fsji reproduce sensitivity` (Ch. 5, Sec. 8.2) on the engineering-level unsteady model."""

import math

import numpy as np
import pandas as pd
import pytest

from fsji_cases.studies import available_studies, sensitivity
from fsji_cases.studies.sensitivity import (
    SensitivitySettings,
    amplification_history,
    relative_error,
    simulate_case,
    spacing,
    step_case,
    table_5_4,
)

TINY = SensitivitySettings(
    dt=2e-4,
    t_end=4e-3,
    n_x=12,
    n_phi=8,
    n_sweep=2,
    sweep_dt=5e-4,
    sweep_t_end=3e-3,
    reduced_frequencies=(0.01, 0.1, 1.0),
    n_cycles=1,
    samples_per_cycle=16,
)


def test_registered_and_spacing():
    assert "sensitivity" in available_studies()
    u = spacing(2.0, 4.0, 21, "uniform")
    c = spacing(0.0, 60.0, 21, "cosine")
    assert u[0] == 2.0 and u[-1] == 4.0 and np.allclose(np.diff(u), 0.1)
    assert c[0] == 0.0 and c[-1] == pytest.approx(60.0) and c[10] == pytest.approx(30.0)
    assert np.diff(c)[0] < np.diff(c)[10]  # clustered at the ends
    assert relative_error([1.0, 2.0], [1.0, 1.0]) == pytest.approx(100.0 / math.sqrt(2.0))


def test_step_case_ends_at_the_steady_loads_plus_thrust():
    from fsji_cases.vehicle.aero3d import jet_thrust_loads

    spec = step_case("t", alpha=5.0, jet=1e6, t_end=2e-2)
    df = simulate_case(spec, TINY)
    model = sensitivity._model("baseline", TINY)
    ss = model.loads(sensitivity.ALTITUDE, 3.0, math.radians(5.0), jets={"attitude": 1e6})
    assert df["CL"].iloc[-1] == pytest.approx(ss.CL, rel=1e-9)
    assert df["Cm"].iloc[-1] == pytest.approx(ss.Cm, rel=1e-9)
    f, m = jet_thrust_loads(model, {"attitude": 1e6}, ss.p_inf)
    qs = ss.dynamic_pressure * model.s_ref_
    assert df["Cm_thrust"].iloc[-1] == pytest.approx(m[1] / (qs * 3.0), rel=1e-12)
    assert df["CL_total"].iloc[0] == pytest.approx(0.0, abs=1e-12)
    assert df["t_star"].iloc[-1] == pytest.approx(2e-2 * 296.5 / 3.0, rel=2e-3)


def _fake(values):
    t = np.arange(len(values)) * 1e-3
    v = np.asarray(values, float)
    return pd.DataFrame(
        {
            "time": t,
            "t_star": t,
            "CL": v,
            "Cm": v,
            "CL_thrust": 0.0,
            "Cm_thrust": 0.0,
            "CL_total": v,
            "Cm_total": -v,
        }
    )


def test_linearity_table_from_responses():
    one = [0.0, 1.0, 2.0, 2.0]
    res = {}
    for key in ("structure", "jet", "alpha"):
        res[f"ch5_{key}_x1"] = _fake(one)
    res["ch5_structure_x2"] = _fake(2 * np.array(one))  # exactly linear
    res["ch5_jet_x2"] = _fake([0.0, 2.0, 4.0, 3.0])
    res["ch5_alpha_x2"] = _fake([0.0, 1.0, 2.0, 2.0])  # saturated: 2 x one is 100 % off
    t = table_5_4(res).set_index("step_input")
    assert t.loc["Structural Deformation", "lift_RE_pct"] == 0.0
    assert t.loc["Jet Total Pressure", "moment_RE_pct"] == pytest.approx(
        relative_error([0, 2, 4, 4], [0, 2, 4, 3])
    )
    assert t.loc["Angle of Attack", "lift_RE_pct"] == pytest.approx(100.0)
    assert t["dissertation_lift_RE_pct"].tolist() == [0.5, 4.7, 37.0]
    assert t["source"].str.contains("stand-in").all()


def test_amplification_factor_over_time():
    on = _fake([0.0, 0.5, 1.0, 1.5])
    on["CL_thrust"] = [0.0, 1.0, 1.0, 1.0]
    off = _fake([0.0, 0.2, 0.4, 0.5])
    res = {"ch8_baseline_fluid-jet": on, "ch8_baseline_fluid": off}
    k = amplification_history(res, "baseline", "fluid-jet")
    np.testing.assert_allclose(k["K_CL"].iloc[1:], 1.0 + np.array([0.3, 0.6, 1.0]))
    assert np.isnan(k["K_CL"].iloc[0])


def test_run_writes_tables_and_figures_and_resumes(tmp_path, monkeypatch):
    monkeypatch.setattr(sensitivity, "settings", lambda quick: TINY)
    monkeypatch.setattr(
        sensitivity,
        "TABLE_5_6",
        {"mach": (2.5, 3.5, "uniform"), "alpha0": (0.0, 20.0, "cosine")},
    )
    orig = sensitivity._frequency_cases
    monkeypatch.setattr(
        sensitivity, "_frequency_cases", lambda: [s for s in orig() if s["k"] == 1.0]
    )
    from fsji_cases.studies import reproduce

    report = reproduce("sensitivity", tmp_path, quick=True)
    tables = report.tables
    names = ("table_5_4_linearity", "table_5_5_coupled_linearity", "table_8_2_amplification")
    for name in (*names, "sweep_summary", "frequency_summary"):
        assert (tmp_path / f"{name}.csv").exists()
        assert len(tables[name]) > 0
    assert len(report.figures) == 5
    for png in report.figures:
        assert png.name.startswith("fig_") and png.stat().st_size > 1000
    t54 = tables["table_5_4_linearity"].set_index("step_input")
    # a structural step is nearly linear on this model too
    assert t54.loc["Structural Deformation", "lift_RE_pct"] < 2.0
    # resume: the pieces are reused (same tables)
    pieces = sorted((tmp_path / "cache").rglob("steps/*.csv"))
    assert len(pieces) == 24 + 4 * 2 + 6
    mtimes = [p.stat().st_mtime_ns for p in pieces]
    again = sensitivity.run(tmp_path, quick=True)
    assert [p.stat().st_mtime_ns for p in pieces] == mtimes
    key = "table_5_5_coupled_linearity"
    pd.testing.assert_frame_equal(again[key], tables[key])

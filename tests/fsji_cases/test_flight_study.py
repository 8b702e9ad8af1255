"""Flight simulator with the vehicle's aero model, and the Sec. 7.2 study (tiny settings)."""

from __future__ import annotations

import math
import pickle
import warnings

import numpy as np
import pandas as pd
import pytest

from fsji_cases.vehicle.flight import (
    DACSPulse,
    FlightCase,
    FlightLimitWarning,
    FlightSimulator,
    JetPressureSchedule,
    ideal_jet_thrust,
    simulate_case,
)

H0 = 12192.0


@pytest.fixture(scope="module")
def vehicle_parts():
    from fsji_cases.vehicle.aero import AeroModel
    from fsji_cases.vehicle.geometry import Vehicle
    from fsji_cases.vehicle.structure import BeamStructure

    veh = Vehicle.baseline()
    modes = BeamStructure(veh, config=1, f1_hz=25.0).modes(3)
    aero = AeroModel(veh, modes, n_x=24, n_phi=12)
    return veh, modes, aero


def _atm(h):
    from fsji_cases.vehicle.atmosphere import atmosphere

    a = atmosphere(h)
    return float(a.pressure), float(a.temperature)


def test_table_4_4_jet_schedule_thrust_and_amplification(vehicle_parts):
    from fsji_cases.vehicle.aero import AeroModel

    veh, modes, _ = vehicle_parts
    nozzle = veh.jets["attitude"]
    imp = JetPressureSchedule.table_4_4("impulse", nozzle)
    step = JetPressureSchedule.table_4_4("step", nozzle)
    p15, _ = _atm(15000.0)
    assert imp(0.99) == [] and imp(1.041) == []
    (js,) = imp(1.02)
    assert js.p0 == pytest.approx(3000 * p15)
    assert step(50.0)[0].p0 == pytest.approx(500 * p15)
    fn, fa = ideal_jet_thrust(js, p15)
    assert fn > 0 and abs(fa) < 1e-9 * fn  # bottom nozzle, exhaust down: force up
    with pytest.raises(ValueError, match="kind"):
        JetPressureSchedule.table_4_4("ramp", nozzle)

    def halve(mesh, flow, p_local, jets):  # a made-up interaction: suction behind the jet
        x0 = jets[0].nozzle.x
        return np.where(
            (mesh.x > x0) & (mesh.x < x0 + 0.3) & (np.cos(mesh.phi) > 0), 0.5 * p_local, p_local
        )

    aero = AeroModel(veh, modes, n_x=24, n_phi=12, pressure_modifier=halve)
    early = JetPressureSchedule(nozzle, 500.0, p15, t_start=0.01)
    sim = FlightSimulator(veh, aero, modes, jet_schedule=early)
    df = sim.simulate(0.03, 2e-3, {"mach": 3.0, "altitude": 15000.0}, integrator="rk4-if")
    on = df["t"] >= 0.01
    assert df.loc[~on, "jet_amp_normal"].isna().all()
    k = df.loc[on, "jet_amp_normal"].to_numpy()
    assert np.all(np.isfinite(k)) and np.all(np.abs(k - 1.0) > 1e-3)


def test_rk4_if_agrees_with_classical_rk4(vehicle_parts):
    veh, modes, aero = vehicle_parts
    sim = FlightSimulator(veh, aero, modes, jet_schedule=DACSPulse.table_7_1())
    tr = sim.trim(3.0, H0)
    a = sim.simulate(0.2, 5e-4, tr, integrator="rk4")
    b = sim.simulate(0.2, 2e-3, tr, integrator="rk4-if")
    ta = a["t"].to_numpy()
    for col in ("alpha", "q", "eta_1"):
        ref = np.interp(b["t"], ta, a[col])
        assert np.max(np.abs(b[col] - ref)) < 2e-3 * np.max(np.abs(a[col]))
    with pytest.raises(ValueError, match="integrator"):
        sim.simulate(0.1, 1e-3, tr, integrator="euler")
    # the classical scheme refuses a step beyond its modal stability limit, rk4-if does not
    with pytest.raises(ValueError, match="dt"):
        sim.simulate(0.02, 5e-3, tr, integrator="rk4")
    assert len(sim.simulate(0.02, 5e-3, tr, integrator="rk4-if")) == 5


def test_flexible_vehicle_is_more_maneuverable_and_slower(vehicle_parts):
    """Sec. 7.2.2 claims with the engineering-level aero: 25 Hz > 40 Hz > rigid peaks."""
    base = FlightCase(schedule=DACSPulse.table_7_1("short"), t_end=0.5, dt=2e-3, n_x=24, n_phi=12)
    runs = {
        "25": simulate_case(base),
        "40": simulate_case(base.with_(f1_hz=40.0)),
        "rigid": simulate_case(base.with_(elastic=False)),
    }
    pk = {k: v["normal_accel"].max() for k, v in runs.items()}
    gd = {k: v["gamma_dot"].max() for k, v in runs.items()}
    assert pk["25"] > pk["40"] > pk["rigid"]
    assert gd["25"] > gd["40"] > gd["rigid"]
    assert runs["25"]["V"].iloc[-1] < runs["rigid"]["V"].iloc[-1]
    assert runs["25"]["tip_deflection"].abs().max() > runs["40"]["tip_deflection"].abs().max()
    assert "eta_3" in runs["25"] and "eta_1" not in runs["rigid"]


def test_simulate_case_is_picklable_and_validates():
    case = FlightCase(schedule=DACSPulse.table_7_1("long"), t_end=0.01, dt=2e-3, n_x=24, n_phi=12)
    assert pickle.loads(pickle.dumps(case)) == case
    assert pickle.loads(pickle.dumps(simulate_case)) is simulate_case
    df = simulate_case(dict(t_end=0.01, dt=2e-3, n_x=24, n_phi=12))
    assert df.attrs["case"]["n_x"] == 24 and len(df) == 6
    with pytest.raises(ValueError, match="start"):
        simulate_case(case.with_(start="cruise"))
    with pytest.raises(ValueError, match="vehicle"):
        simulate_case(case.with_(vehicle_name="glider"))


def test_alpha_limit_with_real_aero_stops_cleanly(vehicle_parts):
    veh, modes, aero = vehicle_parts
    big = DACSPulse(impulse=2.0e4, duration=0.5, x=0.75)
    sim = FlightSimulator(veh, aero, modes, jet_schedule=big)
    with pytest.warns(FlightLimitWarning, match="60 deg"):
        df = sim.simulate(1.0, 2e-3, sim.trim(3.0, H0), integrator="rk4-if")
    assert df["alpha_deg"].iloc[-1] > 60.0 and df["t"].iloc[-1] < 1.0


def test_study_runs_caches_and_draws(tmp_path, monkeypatch):
    from fsji_cases.studies import flight as study
    from fsji_cases.studies import reproduce

    tiny = study.FlightSettings(
        alphas_deg=(0.0, 10.0),
        deflections_pct=(0.0, 5.0),
        sigmas=(0.0, 1.0),
        freqs=(25.0, 40.0),
        sigmas_dyn=(0.0, 1.0),
        t_end=0.3,
        dt=2e-3,
        n_x=24,
        n_phi=12,
        output_every=2,
        gap_parameters=(("stiffness_scale", (1.0, 0.5)),),
        gap_durations=("short",),
    )
    monkeypatch.setattr(study, "settings", lambda quick: tiny)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FlightLimitWarning)
        report = reproduce("flight", tmp_path, quick=True)
    tables = report.tables
    for name in (
        "static_deflection",
        "static_sigma",
        "flight_peaks",
        "table_7_2_flight_percent",
        "table_7_3_flight_percent",
        "flight_gap_sensitivity",
    ):
        assert (tmp_path / f"{name}.csv").exists()
        pd.testing.assert_frame_equal(
            pd.read_csv(tmp_path / f"{name}.csv"), tables[name], check_dtype=False
        )
    t72 = tables["table_7_2_flight_percent"]
    assert len(t72) == 6 and set(t72["impulse"]) == {"short", "long"}
    assert t72["dissertation_pct"].tolist()[:3] == [13.08, 11.92, 7.10]
    assert np.all(np.isfinite(t72["ours_pct"]))
    assert len(list((tmp_path / "responses").glob("*.csv"))) == 8
    assert len(list(tmp_path.glob("fig_7_*.png"))) == 10
    assert (tmp_path / "fig_flight_gap_sensitivity.png").exists() and len(report.figures) == 11
    # the gap table at our defaults is Tables 7.2 / 7.3 (the same simulations, run again)
    gap = tables["flight_gap_sensitivity"]
    assert len(gap) == 2 * 2 * 3  # 2 values x 2 tables x 3 metrics (short pulse only)
    base = gap[gap["is_default"]]
    for tab, ref in (("Table 7.2", t72), ("Table 7.3", tables["table_7_3_flight_percent"])):
        got = base[base["table"] == tab].set_index("metric")["ours_pct"]
        want = ref[ref["impulse"] == "short"].set_index("metric")["ours_pct"]
        pd.testing.assert_series_equal(got.sort_index(), want.sort_index(), check_names=False)
    soft = gap[~gap["is_default"]]
    assert np.all(soft["f1_soft_hz"] == 12.5) and np.all(np.isfinite(soft["ours_pct"]))
    # rerun: everything comes from the cache, no simulation is repeated
    monkeypatch.setattr(study, "_run_response", lambda item: pytest.fail("re-simulated"))
    monkeypatch.setattr(study, "_static_task", lambda item: pytest.fail("re-swept"))
    monkeypatch.setattr(study, "_run_gap_case", lambda item: pytest.fail("re-simulated gap"))
    again = study.run(tmp_path, quick=True)
    pd.testing.assert_frame_equal(
        again["table_7_3_flight_percent"], tables["table_7_3_flight_percent"]
    )
    # a resumed run gives the same tables as the fresh one, column order included
    pd.testing.assert_frame_equal(again["flight_peaks"], tables["flight_peaks"])
    assert math.isclose(
        again["flight_peaks"]["peak_normal_accel"].sum(),
        tables["flight_peaks"]["peak_normal_accel"].sum(),
    )
    # other settings (e.g. a full run after --quick into the same folder): nothing is reused
    from dataclasses import replace

    monkeypatch.setattr(study, "settings", lambda quick: replace(tiny, t_end=0.2))
    with pytest.raises(pytest.fail.Exception, match="re-swept"):
        study.run(tmp_path, quick=False)
    # ... and the pieces of the first settings are kept in their own folder
    kept = {p.parents[1] for p in (tmp_path / "cache").glob("pieces-*/static/sigma_*.csv")}
    assert len(kept) == 1


def test_piece_dir_drops_pieces_of_other_settings(tmp_path):
    from fsji_cases.studies._resume import cached_csv, piece_dir, settings_key

    assert settings_key({"a": 1, "b": (2.0,)}) == settings_key({"b": (2.0,), "a": 1})
    assert settings_key({"a": 1}) != settings_key({"a": 2})
    d = piece_dir(tmp_path / "p", {"a": 1})
    calls = []
    make = lambda: calls.append(1) or pd.DataFrame({"x": [1.0]})  # noqa: E731
    cached_csv(d / "t.csv", make)
    (d / "keep.txt").write_text("not a piece")
    assert cached_csv(piece_dir(tmp_path / "p", {"a": 1}) / "t.csv", make)["x"].tolist() == [1.0]
    assert calls == [1]  # same settings: reused
    cached_csv(piece_dir(tmp_path / "p", {"a": 2}) / "t.csv", make)
    assert calls == [1, 1]  # new settings: rebuilt
    assert (d / "keep.txt").exists()

"""Slot jet switched on and off (issue 18 sec. 2): cases, memory-law comparison, shipped data.

The shipped tables are read with pandas alone; the tiny solver cases run only when
OpenFOAM and foamlib are installed (skipped with the reason otherwise).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from fsji_cases.cfd import _jetswitch as js
from fsji_cases.cfd import _jetswitch_tables as jst
from fsji_cases.cfd import load_shipped, slot_jet_case
from fsji_cases.cfd._foam import foam_available
from fsji_cases.cfd._slotjet import X_REL

NEED_FOAM = pytest.mark.skipif(
    not foam_available(),
    reason="OpenFOAM (rhoCentralFoam, blockMesh) and foamlib not installed: "
    "apt-get install openfoam; pip install 'fsji-romkit[cfd]'",
)


def _base(**kw):
    return slot_jet_case(3.0, 5.0, 1e-3, n_x=30, n_y=12, flow_throughs=1.0, **kw)


# ------------------------------------------------------------------ case definitions
def test_switch_case_rejects_bad_input():
    base = _base()
    with pytest.raises(ValueError, match="`switch`"):
        js.JetSwitchCase(base, "pulse")
    with pytest.raises(ValueError, match="`base` must be a WallCase"):
        js.JetSwitchCase("case", "on")
    with pytest.raises(ValueError, match="jet patch"):
        js.JetSwitchCase(dataclasses.replace(base, jet=None, jet_block=None), "on")
    with pytest.raises(ValueError, match="sample_interval"):
        js.JetSwitchCase(dataclasses.replace(base, sample_interval=1e-6), "on")
    with pytest.raises(ValueError, match="transient_flow_throughs"):
        js.JetSwitchCase(base, "on", transient_flow_throughs=0.0)
    with pytest.raises(ValueError, match="shorter"):
        js.JetSwitchCase(base, "on", transient_flow_throughs=1.0, sample_interval=2.0)
    with pytest.raises(ValueError, match="JetSwitchCase"):
        js.run_jetswitch(base, "unused")


def test_switch_case_key_name_and_times():
    base = _base()
    on, off = js.JetSwitchCase(base, "on"), js.JetSwitchCase(base, "off")
    assert on.key() != off.key() and on.name.endswith("_switch_on")
    assert on.switch_time == pytest.approx(base.end_time)
    assert on.transient_time == pytest.approx(10.0 * 0.1 / base.velocity)
    assert json.loads(json.dumps(on.settings()))["base"]["mach"] == 3.0


def test_shipped_case_set_definition():
    groups = js.jetswitch_cases()
    sw = groups["switch"]
    assert [c.switch for c in sw] == ["on", "off", "on", "off", "on"]
    assert {(c.base.n_x, c.base.n_y) for c in sw} == {js.SWITCH_GRID, js.FINE_GRID}
    (total,) = groups["total"]
    assert total.jet_bc == "total"
    # the total-BC design point is one of the shipped multi-fidelity cases
    prof = load_shipped()["slotjet_profiles"]
    assert np.isclose(prof["mach"], total.mach).any()
    assert np.isclose(prof["pr"], total.tags["pr"]).any()


# ------------------------------------------------------------------ memory law and metrics
def test_memory_law_limits_and_built_in_symmetry():
    x = X_REL
    pb = np.ones_like(x)
    pa = 1.0 + np.exp(-(((x + 0.01) / 0.005) ** 2))
    t = np.linspace(0.0, 2e-4, 21)
    on = jst.model_fields(t, x, pb, pa, 0.02, 890.0)
    off = jst.model_fields(t, x, pa, pb, 0.02, 890.0)
    np.testing.assert_allclose(on[-1], pa)  # settled: the end state exactly
    np.testing.assert_allclose(on + off, np.broadcast_to(pb + pa, on.shape))  # off = -on
    far = x < -0.01
    np.testing.assert_allclose(on[0, far], pb[far])  # nothing ahead at the switch
    # a slower upstream law (larger factor) is less established at the same time
    slow = jst.model_fields(t, x, pb, pa, 0.02, 890.0, upstream_time_factor=20.0)
    up = jst.jet_force(x, slow, 1.0, "up")
    assert np.all(up <= jst.jet_force(x, on, 1.0, "up") + 1e-12)


def test_separation_onset_and_force():
    x = np.linspace(-0.05, 0.03, 81)
    p = np.where(x < -0.02, 1.0, 2.0)
    assert jst.separation_onset(x, p) == pytest.approx(0.02, abs=1e-3)
    assert np.isnan(jst.separation_onset(x, np.ones_like(x)))
    f = jst.jet_force(x, p, 5000.0, "up")
    # stations x < 0 end 1 mm ahead of the slot centre, those x > 0 start 1 mm behind it
    assert f == pytest.approx(5000.0 * 0.019, abs=5000.0 * 0.0011)
    assert jst.jet_force(x, p, 5000.0, "down") == pytest.approx(5000.0 * 0.029, rel=1e-9)
    with pytest.raises(ValueError, match="side"):
        jst.jet_force(x, p, 1.0, "left")


# ------------------------------------------------------------------ one tiny solver run
@NEED_FOAM
def test_tiny_switch_on_runs_flips_the_jet_and_is_not_rerun(tmp_path):
    case = js.JetSwitchCase(_base(), "on", transient_flow_throughs=1.0, sample_interval=0.1)
    assert case.base.n_cells == 360
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    res = js.run_jetswitch(case, tmp_path, nice=0)
    h = res.history
    times = np.sort(h["time"].unique())
    assert times[0] == 0.0 and times.size >= 10
    assert times[-1] == pytest.approx(case.transient_time, rel=0.02)
    first, last = (h[h["time"] == t] for t in (times[0], times[-1]))
    # the jet patch was a wall before the switch (plain plate) and blows after it
    assert first["p_ratio"].max() < 1.3 < last["p_ratio"].max()
    again = js.run_jetswitch(case, tmp_path)
    for k in ("key", "phase1_n_steps", "phase2_n_steps", "phase2_cpu_seconds", "switch_time"):
        assert again.meta[k] == res.meta[k]
    assert not (tmp_path / case.name).exists()
    tabs = jst.switch_tables([res])
    np.testing.assert_allclose(
        np.sort(tabs["jetswitch_history"]["x_rel"].unique()), jst.HISTORY_X_REL
    )
    f = tabs["jetswitch_forces"]
    assert f["F_up"].iloc[-1] > f["F_up"].iloc[0] + 1.0  # N/m: the upstream JI force built up


@NEED_FOAM
def test_tiny_sonic_jet_mass_flow_is_the_isentropic_value(tmp_path):
    case = _base(name="tiny_sonic")
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    _, flow = js.run_jet_flow_case(case, tmp_path, nice=0)
    assert flow["mdot_per_depth"] == pytest.approx(js.sonic_mass_flow(case), rel=1e-6)
    assert flow["exit_mach_mean"] == pytest.approx(1.0, abs=1e-6)


# ------------------------------------------------------------------ shipped data
@pytest.fixture(scope="module")
def study(cfd_study):
    """The ``cfd_jetswitch_*`` tables (`jetswitch_study_tables` of the shipped data).

    Those of the cfd study run of this test run (``conftest.py``), which also drew them.
    """
    return {k: v for k, v in cfd_study.tables.items() if k.startswith("cfd_jetswitch_")}


def test_shipped_switch_cases_are_the_defined_set(shipped):
    cases = shipped["jetswitch_cases"]
    want = {jst.case_label(c) for c in js.jetswitch_cases()["switch"]}
    assert set(cases["case"]) == want
    assert set(cases["openfoam_version"].str[:1]) == {"v"}
    assert (cases["phase1_cpu_seconds"] > 0).all() and (cases["phase2_cpu_seconds"] > 0).all()
    # compact: every shipped history has the documented stations and starts at the switch
    h = shipped["jetswitch_history"]
    np.testing.assert_allclose(np.sort(h["x_rel"].unique()), jst.HISTORY_X_REL, atol=1e-12)
    assert (h.groupby("case")["time"].min() == 0.0).all()


def test_shipped_histories_are_consistent_with_the_states_and_forces(shipped):
    for lab, st in shipped["jetswitch_states"].groupby("case"):
        h = shipped["jetswitch_history"]
        h = h[h["case"] == lab]
        first = h[h["time"] == 0.0].sort_values("x_rel")
        last = h[h["time"] == h["time"].max()].sort_values("x_rel")
        x = st["x_rel"].to_numpy()
        for d, col in ((first, "p_before"), (last, "p_after")):
            want = np.interp(d["x_rel"], x, st[col])
            np.testing.assert_allclose(d["p_ratio"], want, rtol=1e-5)
        f = shipped["jetswitch_forces"]
        f = f[f["case"] == lab]
        for side in ("up", "down"):
            for i, col in ((0, "p_before"), (-1, "p_after")):
                want = jst.jet_force(x, st[col].to_numpy(), 5000.0, side)
                assert f[f"F_{side}"].iloc[i] == pytest.approx(want, rel=1e-4, abs=1e-3)


def test_shipped_cfd_memory_is_longer_than_the_model_and_symmetric_upstream(study):
    m = study["cfd_jetswitch_metrics"].set_index(["case", "source"])
    for lab in m.index.get_level_values(0).unique():
        cfd, a = m.loc[(lab, "cfd")], m.loc[(lab, "a")]
        # the finding of docs/reproduction.md: the CFD's upstream region builds / decays
        # several times slower than the memory law with upstream_time_factor 2 ...
        assert cfd["t63_up"] > 3.0 * a["t63_up"] and cfd["t90_up"] > 4.0 * a["t90_up"]
        assert 5.0 < cfd["fit_factor"] < 30.0
        # ... while the memory law on the CFD's own end states ends on them exactly
        assert a["dF_up"] == pytest.approx(cfd["dF_up"], rel=1e-3)
        assert abs(cfd["drift_up"]) < 0.02  # steady at the end of the record
    sym = study["cfd_jetswitch_symmetry"]
    assert len(sym) == len(js.SWITCH_POINTS)
    assert (sym["rms_diff_up"] < 0.1).all()  # inverted off ~ on, ahead of the slot
    assert (sym["rms_diff_down"] > 0.2).all()  # ... but not behind it
    assert (sym["rms_on_state_diff"] < 0.02).all()  # both paths reach one jet-on state


def test_shipped_total_pressure_jet_bc(shipped):
    t = shipped["jetswitch_total"]
    (total,) = js.jetswitch_cases()["total"]
    assert set(t["case"]) == {total.name} and len(t) == X_REL.size
    r = t.iloc[0]
    assert r["mdot_sonic"] == pytest.approx(js.sonic_mass_flow(total), rel=1e-5)
    # documented: the total-pressure BC lets the exit face go supersonic, so the slot
    # passes less than the choked (sonic) mass flow and separates later
    assert r["exit_mach_total"] > 1.2 and 0.7 < r["mdot_total"] / r["mdot_sonic"] < 0.95
    assert r["x_s_total"] < r["x_s_sonic"]
    assert np.isfinite(t["p_sonic"]).all()


def test_study_tables_and_figures_from_the_shipped_data(study, cfd_study_figures):
    assert {"cfd_jetswitch_metrics", "cfd_jetswitch_forces", "cfd_jetswitch_xt"} <= set(study)
    f = study["cfd_jetswitch_forces"]
    assert set(f["source"]) == {"cfd", "a", "b"}
    # the cfd study wrote these tables and drew the jet-switch figures from them
    out, drawn = cfd_study_figures
    assert all((out / f"{name}.csv").exists() for name in study)
    names = {"fig_cfd_jetswitch_xt.png", "fig_cfd_jetswitch_forces.png", "fig_cfd_jet_total.png"}
    assert names <= {p.name for p in drawn}
    assert all((out / name).stat().st_size > 10_000 for name in names)


def test_without_switch_results_the_tables_are_empty_and_the_study_skips():
    tabs = jst.build_jetswitch_tables({})
    assert set(tabs) == set(jst.TABLES) and all(df.empty for df in tabs.values())
    assert jst.jetswitch_study_tables(tabs) == {}
    quick = js.jetswitch_cases(quick=True)
    assert {c.base.n_x for c in quick["switch"]} == {60, 80}
    assert quick["total"][0].name != js.jetswitch_cases()["total"][0].name

"""Transient 1 of issue 18: flat plate given a step in incidence, CFD vs the local indicial model.

The shipped tables are read with pandas alone; the one tiny solver case runs only
when OpenFOAM and foamlib are installed (skipped with the reason otherwise).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsji_cases import gasdynamics as gd
from fsji_cases.cfd import _indicial as ind
from fsji_cases.cfd._foam import foam_available
from fsji_cases.vehicle.unsteady import flat_plate_indicial_lift, indicial_pressure_ratio

NEED_FOAM = pytest.mark.skipif(
    not foam_available(),
    reason="OpenFOAM (rhoCentralFoam, blockMesh) and foamlib not installed: "
    "apt-get install openfoam; pip install 'fsji-romkit[cfd]'",
)
A_INF = math.sqrt(1.4 * 287.05 * ind.T_INF)
#: Tolerances on the shipped CFD, set from the measured values (docs/reproduction.md):
#: final values within 0.06 % of the oblique shock / Prandtl-Meyer, the piston
#: plateau within 0.3 % of the step of the exact piston, the two grids within 0.03 %.
FINAL_TOL, PISTON_TOL, GRID_TOL = 0.002, 0.02, 0.002
#: Measured: CFD / model time to 90 % of the change 0.87 (leeward 10 deg) to 1.28
#: (Mach 1.5, 5 deg windward); within 3 % for the 1-deg steps.
S90_RATIO, S90_LINEAR_TOL = (0.8, 1.35), 0.05


# ------------------------------------------------------------------ model side
@pytest.mark.parametrize("mach", [1.5, 2.0, 3.0])
def test_model_reduces_to_the_linear_solution_for_a_tiny_step(mach):
    da = 1e-3  # deg
    x = np.linspace(0.001, 0.1, 23)[:, None]
    t = np.linspace(0.0, 1.5 * 0.1 / (A_INF * (mach - 1.0)), 41)[None, :]
    lin = ind.linear_pressure(x, t, mach, da) - 1.0
    mod = ind.model_pressure(x, t, mach, da) - 1.0
    scale = 1.4 * mach * math.sin(math.radians(da))
    np.testing.assert_allclose(mod / scale, lin / scale, atol=2e-4)
    # and the linear solution is rho a w0 R
    np.testing.assert_allclose(lin / scale, indicial_pressure_ratio(x, t, mach, A_INF), rtol=1e-9)


@pytest.mark.parametrize(("mach", "da"), [(2.0, 5.0), (2.0, 10.0), (3.0, 5.0), (2.0, -10.0)])
def test_model_ends_at_the_steady_kernel_and_starts_at_piston_theory(mach, da):
    x = np.array([0.01, 0.05, 0.1])
    late = ind.model_pressure(x, 1.01 * x / (A_INF * (mach - 1.0)), mach, da)
    np.testing.assert_allclose(late, ind.final_pressure(mach, da), rtol=1e-12)
    # t = 0+: third-order piston theory about the free stream, w = U sin(dalpha)
    mp = mach * math.sin(math.radians(da))
    p3 = 1.0 + 1.4 * mp + 0.25 * 1.4 * 2.4 * mp**2 + 1.4 * 2.4 / 12.0 * mp**3
    np.testing.assert_allclose(ind.model_pressure(x, 0.0, mach, da), p3, rtol=1e-12)
    # the exact 1-D piston: isentropic simple wave (expansion) = piston theory to
    # third order; shock (compression): to second order (the shock's entropy rise
    # changes the cubic coefficient from g(g+1)/12 to g(g+1)^2/32)
    tol = (0.03 * mp**3 if mp > 0 else 0.0) + 0.1 * mp**4
    assert ind.piston_exact(mach, da) == pytest.approx(p3, abs=tol)


def test_piston_exact_is_the_moving_shock_and_the_simple_wave():
    # shock ahead of a piston: the normal-shock relations at the shock Mach number
    for mp in (0.05, 0.3, 0.8):
        p = ind.piston_exact(1.0 / math.sin(math.radians(30.0)), math.degrees(math.asin(mp / 2.0)))
        ms = math.sqrt(1.0 + 1.2 * (p - 1.0) / 1.4)  # shock Mach number from p2/p1
        up = 2.0 / 2.4 * (ms - 1.0 / ms)  # piston speed / a behind a moving shock
        assert up == pytest.approx(mp, rel=1e-10)
    assert ind.piston_exact(2.0, -10.0) == pytest.approx(
        (1.0 - 0.2 * 2.0 * math.sin(math.radians(10.0))) ** 7, rel=1e-12
    )


@pytest.mark.parametrize("state", ["blend", "effective"])
def test_model_panel_matches_unsteady_loads_simulate_for_a_vehicle_panel(state):
    import pandas as pd

    from fsji_cases.vehicle import Vehicle
    from fsji_cases.vehicle.aero3d import AeroModel3D, flow_direction
    from fsji_cases.vehicle.atmosphere import atmosphere
    from fsji_cases.vehicle.unsteady import UnsteadyLoads

    # the inviscid indicial path with the kernel model_panel uses (tangent wedge)
    # the panel-independent kernels (every panel at its local inclination): the single-panel
    # function has no body slope to take the default incidence treatment's increment from
    model = AeroModel3D(
        Vehicle.baseline(), n_x=30, n_phi=8, windward="shock-expansion", crossflow=False,
        incidence="local-inclination",
    )  # fmt: skip
    sim = UnsteadyLoads(model, jet_transient=None, indicial_state=state)
    n, k, dt, alt, mach = 200, 10, 2e-5, 21300.0, 3.0
    u = pd.DataFrame(
        {
            "time": np.arange(n) * dt,
            "altitude": alt,
            "mach": mach,
            "alpha": np.where(np.arange(n) >= k, 0.05, 0.0),
        }
    )
    _, p_over_q = sim.simulate(u, return_pressures=True)
    atm = atmosphere(alt)
    a_inf = math.sqrt(1.4 * 287.05 * float(atm.temperature))
    q_over_p = 0.5 * 1.4 * mach**2
    n0 = model.mesh_.normals
    s0 = -(flow_direction(0.0, 0.0, model.angles) @ n0.T)
    s1 = -(flow_direction(0.05, 0.0, model.angles) @ n0.T)
    body = np.flatnonzero(model.mesh_.component == "body")
    # a windward mid-body panel, a leeward one and one on the nose
    picks = [
        body[np.argmax(np.where(model.mesh_.x[body] > 4.0, s1[body] - s0[body], -1))],
        body[np.argmin(np.where(model.mesh_.x[body] > 4.0, s1[body] - s0[body], 1))],
        body[np.argmax(np.where(model.mesh_.x[body] < 0.8, s1[body] - s0[body], -1))],
    ]
    t = (np.arange(n - k)) * dt
    for i in picks:
        mine = ind.panel_step_pressure(
            sim._x[i], t, mach, float(s0[i]), float(s1[i]), model=model, a_inf=a_inf,
            indicial_state=state,
        )  # fmt: skip
        assert np.ptp(mine) > 1e-3  # a real transient on this panel
        np.testing.assert_allclose(p_over_q[k:, i] * q_over_p, mine, rtol=1e-9)
        # before the step: the steady kernel at s0 (the model's own steady state)
        p0, _ = model._pressure_at(mach, 1.4, np.array([s0[i]]), 1.0, a_inf, True)
        np.testing.assert_allclose(p_over_q[:k, i] * q_over_p, p0[0], rtol=1e-12)


@pytest.mark.parametrize(("mach", "da"), [(2.0, 5.0), (2.0, -10.0), (3.0, 5.0)])
def test_blend_state_is_the_end_values_blended_by_the_linear_weight(mach, da):
    x = np.linspace(0.005, 0.1, 11)[:, None]
    t = np.linspace(0.0, 1.2 * 0.1 / (A_INF * (mach - 1.0)), 37)[None, :]
    blend = ind.model_pressure(x, t, mach, da, indicial_state="blend")
    # (to 1e-8 on a front sample, where the weight is steep and a_l0 is round-off off a_inf)
    np.testing.assert_allclose(blend, ind.weighted_pressure(x, t, mach, da), atol=1e-8)
    eff = ind.model_pressure(x, t, mach, da, indicial_state="effective")
    # same two limits, different path in between (the finite-amplitude composition)
    np.testing.assert_allclose(blend[:, 0], eff[:, 0], rtol=1e-12)
    np.testing.assert_allclose(blend[:, -1], eff[:, -1], rtol=1e-12)
    assert np.max(np.abs(blend - eff)) > 1e-3
    # for a tiny step both are the linear solution
    tiny = [ind.model_pressure(x, t, mach, 1e-3, indicial_state=k) for k in ("blend", "effective")]
    scale = 1.4 * mach * math.sin(math.radians(1e-3))
    np.testing.assert_allclose((tiny[0] - 1) / scale, (tiny[1] - 1) / scale, atol=2e-4)
    with pytest.raises(ValueError, match="indicial_state"):
        ind.model_pressure(x, t, mach, da, indicial_state="final")


def test_linear_lift_on_the_faces_is_the_flat_plate_indicial_lift():
    mach, da = 2.0, 1.0
    xs = (np.arange(400) + 0.5) * 0.1 / 400
    s = np.linspace(0.0, 3.0, 31)
    t = s * 0.1 / (mach * A_INF)
    p = ind.linear_pressure(xs[None, :], t[:, None], mach, da)
    cn = ind._cn(xs, p - 1.0, 0.1, mach)
    # one surface of the two-surface C_L / alpha, with sin(dalpha) for alpha
    want = math.sin(math.radians(da)) * flat_plate_indicial_lift(s, mach, n=400) / 2.0
    np.testing.assert_allclose(cn, want, rtol=1e-10)


# ------------------------------------------------------------------ case builder
def test_indicial_case_is_the_turned_free_stream_over_a_flat_plate():
    c = ind.indicial_case(2.0, 5.0, n_x=40, n_y=12)
    assert c.flow_angle == 5.0 and c.y == (0.0, 0.0) and c.x == (0.0, ind.CHORD)
    assert c.free_stream_velocity[1] < 0  # towards the wall: windward
    top = math.degrees(math.atan(c.top_slope))
    beta = math.degrees(float(gd.oblique_shock_beta(2.0, math.radians(5.0))))
    assert top == pytest.approx(beta - 5.0 + ind.TOP_MARGIN_DEG)
    assert c.end_time >= 2.0 * ind.CHORD / (c.velocity - c.speed_of_sound) * (1 - 1e-12)
    assert c.end_time / c.sample_interval == pytest.approx(ind.N_SAMPLES)
    lee = ind.indicial_case(2.0, -5.0, n_x=40, n_y=12)
    assert lee.tags["side"] == "leeward" and lee.free_stream_velocity[1] > 0
    assert math.degrees(math.atan(lee.top_slope)) == pytest.approx(30.0 + 5.0 + 8.0)
    assert c.key() != lee.key()
    names = [k.name for k in ind.indicial_cases()]
    assert len(names) == len(set(names)) == len(ind.INDICIAL_SET) + 1


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((0.9, 5.0), {}, "mach"),
        ((2.0, 0.0), {}, "dalpha_deg"),
        ((2.0, 25.0), {}, "dalpha_deg"),
        ((1.5, 15.0), {}, "detaches"),
        ((2.0, 5.0), {"record": 0.5}, "record"),
        ((2.0, 5.0), {"n_samples": 3}, "n_samples"),
    ],
)
def test_indicial_case_rejects_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        ind.indicial_case(*args, **kwargs)


def test_panel_step_pressure_rejects_bad_input():
    with pytest.raises(ValueError, match="s1"):
        ind.panel_step_pressure(0.1, 0.0, 2.0, 0.0, 1.5)
    with pytest.raises(ValueError, match="`t`"):
        ind.panel_step_pressure(0.1, -1e-6, 2.0, 0.0, 0.1)


# ------------------------------------------------------------------ shipped data
@pytest.fixture(scope="module")
def shipped(shipped):  # the session's shipped tables, as the study's indicial tables
    from fsji_cases.studies.cfd import indicial_tables

    return indicial_tables(shipped)


def test_shipped_indicial_tables_hold_every_case_and_station(shipped):
    cases = shipped["cfd_indicial_cases"]
    assert len(cases) == len(ind.INDICIAL_SET) + 1
    assert set(cases["solver"]) == {"rhoCentralFoam"}
    assert (cases["cpu_seconds"] > 0).all() and (cases["n_steps"] > 0).all()
    want = {c.name: c.key() for c in ind.indicial_cases()}
    assert dict(zip(cases["case"], cases["key"], strict=True)) == want  # data of today's cases
    hist, lift = shipped["cfd_indicial_history"], shipped["cfd_indicial_lift"]
    for name, h in hist.groupby("case"):
        assert sorted(h["station"].unique()) == list(ind.STATIONS)
        n = len(lift[lift["case"] == name])
        assert n == pytest.approx(ind.N_SAMPLES, abs=2) and len(h) == n * len(ind.STATIONS)


def test_shipped_theory_columns_are_todays_functions(shipped):
    from fsji_cases.cfd import load_shipped

    raw = load_shipped()["indicial_history"]  # as written when the CFD ran
    h = shipped["cfd_indicial_history"]  # times stored to 6 digits: steep fronts move a bit
    for (m, da), d in h.groupby(["mach", "dalpha_deg"]):
        x, t = d["x"].to_numpy(), d["time"].to_numpy()
        np.testing.assert_allclose(d["p_linear"], ind.linear_pressure(x, t, m, da), rtol=1e-4)
        # (the cases' a_inf is stored to a few digits: 1e-6 here)
        np.testing.assert_allclose(d["p_model"], ind.model_pressure(x, t, m, da), rtol=1e-6)
        for k in ("blend", "effective"):
            want = ind.model_pressure(x, t, m, da, indicial_state=k)
            np.testing.assert_allclose(d[f"p_{k}"], want, rtol=1e-6)
        # the shipped column is the effective-state model of the day, to the stored digits
        r = raw[(raw["mach"] == m) & (raw["dalpha_deg"] == da)]
        np.testing.assert_allclose(r["p_model"], d["p_effective"], rtol=1e-4)
    # the study's surface c_n on uniform faces is the shipped one (all faces) of that model
    lift = shipped["cfd_indicial_lift"]
    raw_l = load_shipped()["indicial_lift"]
    scale = np.abs(lift["cn_cfd"]).max()
    np.testing.assert_allclose(raw_l["cn_model"], lift["cn_effective"], atol=1e-4 * scale)


def test_shipped_transients_choose_the_blend_state(shipped):
    """The default composition of the indicial model, chosen on Transient 1."""
    from fsji_cases.vehicle.unsteady import DEFAULT_INDICIAL_STATE

    assert DEFAULT_INDICIAL_STATE == "blend"
    s = shipped["cfd_indicial_summary"]
    s = s[s["n_x"] == s["n_x"].mode().iloc[0]]
    big = s[s["dalpha_deg"].abs() >= 5.0]
    err = {k: (big[f"lobe_{k}"] / big["lobe_cfd"] - 1.0).abs() for k in ("blend", "effective")}
    # measured: blend 4-17 % off the CFD's undershoot lobe, effective 26-85 %
    assert err["blend"].max() < 0.2, err["blend"].tolist()
    assert err["effective"].min() > 0.25, err["effective"].tolist()
    assert np.all(err["blend"] < err["effective"])
    # the surface load history is closer in every case, the wall pressure in all but Mach 1.5
    assert np.all(s["rms_cn_blend"] <= s["rms_cn_effective"])
    fast = s["mach"] > 1.5
    assert np.all(s.loc[fast, "rms_p_blend"] < s.loc[fast, "rms_p_effective"])
    assert np.all(s["rms_p_blend"] < 1.05 * s["rms_p_effective"])


def test_shipped_final_values_are_the_oblique_shock_and_prandtl_meyer(shipped):
    s = shipped["cfd_indicial_summary"]
    for _, r in s.iterrows():
        assert r["p_final_exact"] == pytest.approx(ind.final_pressure(r["mach"], r["dalpha_deg"]))
        assert abs(r["final_dev"]) < FINAL_TOL, r["case"]
        # and the model ends there (its steady kernel), linear theory at Ackeret
        assert r["cn_final_model"] == pytest.approx(
            (r["p_final_exact"] - 1.0) / (0.7 * r["mach"] ** 2), rel=1e-4
        )


def test_shipped_piston_plateau_is_the_exact_piston(shipped):
    s = shipped["cfd_indicial_summary"]
    rel = (s["p0_cfd"] - s["p0_exact_piston"]) / (s["p0_exact_piston"] - 1.0)
    assert np.all(np.abs(rel) < PISTON_TOL), s.loc[np.abs(rel) >= PISTON_TOL, "case"].tolist()
    # third-order piston theory (the model at 0+) is within 1 % of the step of the exact piston
    assert np.all(
        np.abs(s["p0_model"] - s["p0_exact_piston"]) < 0.01 * np.abs(s["p0_exact_piston"] - 1)
    )


def test_shipped_transients_settle_when_theory_says(shipped):
    s = shipped["cfd_indicial_summary"]
    base = s[s["n_x"] == s["n_x"].mode().iloc[0]]
    # the linear model's memory ends at M/(M-1) chords; the CFD's 90 % of the change
    # comes within the measured bounds of the model's (later behind a strong shock)
    ratio = base["s90_change_cfd"] / base["s90_change_model"]
    assert np.all((ratio > S90_RATIO[0]) & (ratio < S90_RATIO[1])), ratio.tolist()
    small = base["dalpha_deg"].abs() <= 1.0
    assert small.sum() == 3 and np.all(np.abs(ratio[small] - 1.0) < S90_LINEAR_TOL)
    # the nonlinear shift: behind a shock the memory lasts longer, behind an expansion less
    big = base["dalpha_deg"].abs() >= 5.0
    assert np.all(ratio[big & (base["dalpha_deg"] > 0)] > 1.0)
    assert np.all(ratio[big & (base["dalpha_deg"] < 0)] < 1.0)
    assert np.all(base["s90_change_linear"] < base["s100_theory"])
    # the model's c_n history is closer to the CFD than linear theory's
    assert np.all(base["rms_cn_model"] <= base["rms_cn_linear"] + 0.01)


def test_shipped_grid_check_agrees(shipped):
    s = shipped["cfd_indicial_summary"]
    m, da = ind.GRID_CHECK
    g = s[(s["mach"] == m) & (s["dalpha_deg"] == da)].sort_values("n_x")
    assert len(g) == 2
    for col in ("p_final_cfd", "p0_cfd", "cn_final_cfd"):
        assert g[col].iloc[1] == pytest.approx(g[col].iloc[0], rel=GRID_TOL), col


def test_indicial_figures_are_drawn(cfd_study_figures):
    # drawn by the cfd study run of this test run (conftest.py) from its indicial tables
    out, drawn = cfd_study_figures
    names = {"fig_cfd_indicial_lift.png", "fig_cfd_indicial_stations.png"}
    assert names <= {p.name for p in drawn}
    assert all((out / name).stat().st_size > 10_000 for name in names)
    assert (out / "cfd_indicial_lift.csv").exists() and (out / "cfd_indicial_history.csv").exists()


# ------------------------------------------------------------------ one tiny solver run
@NEED_FOAM
def test_tiny_indicial_case_runs(tmp_path):
    from fsji_cases.cfd import run_case

    case = ind.indicial_case(3.0, 5.0, n_x=24, n_y=12, n_samples=20)
    assert case.n_cells == 288
    # nice=0: a tiny run, not starved on a loaded machine (19: for database runs)
    res = run_case(case, tmp_path, keep_fields=True, nice=0)
    tab = ind.case_tables(case, res.history, res.meta)
    h = tab["history"]
    assert h["time"].nunique() == pytest.approx(20, abs=1)
    last = h[h["time"] == h["time"].max()]
    # coarse grid: the final value within 3 % of the oblique shock
    assert last["p_cfd"].mean() == pytest.approx(ind.final_pressure(3.0, 5.0), rel=0.03)
    # the compression reached the wall at the first samples (frame change = step)
    first = h[h["time"] == h["time"].min()]
    assert first["p_cfd"].mean() > 1.2
    # the domain design: no wave reaches the top boundary, whose cell rows keep the
    # exact free stream to the end of the record (cells are numbered row by row)
    import foamlib

    last = foamlib.FoamCase(tmp_path / case.name)[-1]
    p = np.asarray(last["p"].internal_field).reshape(case.n_y, -1) / case.p_inf
    assert np.abs(p[-2:] - 1.0).max() < 1e-9
    assert np.abs(p[0] - 1.0).min() > 0.1  # while the wall row is compressed

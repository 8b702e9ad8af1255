import math

import numpy as np
import pandas as pd
import pytest

from fsji_cases import loads_rom
from fsji_cases.studies import rom
from romkit import Kriging, PODBasis, PODSurrogate


def _data(n=30, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, size=(n, 2))
    Y = np.column_stack([np.sin(2 * X[:, 0]), X[:, 1] ** 2, np.cos(X[:, 0] * X[:, 1])])
    return X, Y


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_per_output_kriging_equals_independent_fits():
    X, Y = _data()
    per = loads_rom.PerOutputKriging(Kriging(poly=1)).fit(X, Y)
    for j in range(Y.shape[1]):
        single = Kriging(poly=1).fit(X, Y[:, j])
        np.testing.assert_allclose(per.predict(X[:5])[:, j], single.predict(X[:5]), rtol=1e-10)
        np.testing.assert_allclose(per.loo_predict()[:, j], single.loo_predict(), rtol=1e-10)
    # a shared theta is not the same model
    shared = Kriging(poly=1).fit(X, Y)
    assert not np.allclose(shared.loo_predict(), per.loo_predict())


def test_varying_outputs_keeps_constant_columns_and_matches_kriging():
    X, Y = _data()
    Yc = np.column_stack([Y[:, 0], np.full(len(Y), 3.5), Y[:, 1]])
    # romkit's Kriging predicts an exactly constant column as that constant too
    assert np.all(Kriging().fit(X, Yc).predict(X[:2])[:, 1] == 3.5)
    m = loads_rom.VaryingOutputs(Kriging(poly=1)).fit(X, Yc)
    np.testing.assert_array_equal(m.varying_, [True, False, True])
    ref = Kriging(poly=1).fit(X, Yc[:, [0, 2]])
    Xt = X[:4] + 0.01
    np.testing.assert_allclose(m.predict(Xt)[:, [0, 2]], ref.predict(Xt), rtol=1e-10)
    np.testing.assert_array_equal(m.predict(Xt)[:, 1], 3.5)
    np.testing.assert_allclose(m.loo_predict()[:, [0, 2]], ref.loo_predict(), rtol=1e-10)


def test_steady_loads_rom_integrated_and_direct_choice():
    X, Y = _data(40)
    L = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, -1.0]])
    loads = Y @ L.T + np.column_stack([np.zeros(len(X)), 0.3 * X[:, 0]])
    field = PODSurrogate(basis=PODBasis(n_components=3), regressor=Kriging(poly=1), functionals=L)
    models = {"direct": Kriging(poly=1)}
    m = loads_rom.SteadyLoadsROM(field, models, ["integrated", "direct"]).fit(X, Y, loads)
    Xt = X[:3] + 0.02
    fields = m.predict_fields(Xt)
    q = m.predict_loads(Xt)
    np.testing.assert_allclose(q[:, 0], (fields @ L.T)[:, 0])
    np.testing.assert_allclose(q[:, 1], Kriging(poly=1).fit(X, loads).predict(Xt)[:, 1])
    with pytest.raises(ValueError, match="`choice`"):
        loads_rom.SteadyLoadsROM(field, models, ["integrated", "other"]).fit(X, Y, loads)
    with pytest.raises(ValueError, match="`loads`"):
        loads_rom.SteadyLoadsROM(field, models, ["direct", "direct"]).fit(X, Y)


def test_step_responses_of_a_first_order_lag():
    # y' = (u - y) / tau from rest at u[0]: the unit step response is 1 - exp(-t/tau)
    dt, tau = 0.01, 0.05
    a = math.exp(-dt / tau)

    def simulate(u):
        y = np.empty((len(u), 2))
        state = u[0, 0]
        for k in range(len(u)):
            state = a * state + (1 - a) * u[k, 0]
            y[k] = (state, 2.0 * u[k, 1])
        return y

    H, y_ref = loads_rom.step_responses(simulate, np.array([1.0, 0.0]), [0.1, 0.5], 50)
    n = np.arange(1, 51)
    np.testing.assert_allclose(H[:, 0, 0], 1 - a**n, atol=1e-12)
    np.testing.assert_allclose(H[:, 1, 1], 2.0, atol=1e-12)
    np.testing.assert_allclose(H[:, 1, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(y_ref[:, 0], 1.0)


def test_truth_functionals_integrate_the_truth_loads_on_the_undeformed_body():
    s = rom.Settings(n_x=20, n_phi=12)
    truth = rom.steady_truth(s)
    Z = np.array(
        [
            [21.3, 3.0, 12.0, -7.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [15.0, 2.5, -30.0, 20.0, 0.0, 0.0, 3.0, -1.0, 2.0],
        ]
    )
    cp, loads, failures = rom.truth.steady_task((s.n_x, s.n_phi, Z))
    assert not failures
    np.testing.assert_allclose(cp @ truth.functionals.T, loads, rtol=1e-9, atol=1e-12)
    # with bending the truth integrates on the deformed surface: no longer exact
    Zd = Z.copy()
    Zd[:, 4] = 4.0
    cpd, loads_d, _ = rom.truth.steady_task((s.n_x, s.n_phi, Zd))
    assert not np.allclose(cpd @ truth.functionals.T, loads_d, rtol=1e-6)


def test_load_errors_leave_out_identically_zero_truth():
    q_true = np.array([[1.0, 0.0], [2.0, 0.0], [-1.0, 0.0]])
    q_pred = q_true + np.array([[0.1, 1e-20], [0.0, 0.0], [0.2, 0.0]])
    scale = np.array([np.sqrt(2.0), 0.0])
    e = rom.load_errors(q_true, q_pred, ["A", "B"], scale)
    assert list(e.columns) == ["rel_A", "scaled_A", "scaled_B"]
    np.testing.assert_allclose(e.rel_A, [0.1, 0.0, 0.2])
    np.testing.assert_allclose(e.scaled_A, np.array([0.1, 0.0, 0.2]) / np.sqrt(2.0))


def test_verification_errors_and_table_6_7():
    t = np.linspace(0, 1, 50)
    rows = []
    for out, amp in (("C_Z", 1.0), ("C_MY", 100.0)):
        truth = amp * np.sin(2 * np.pi * t)
        rows.append(
            pd.DataFrame(
                {
                    "case": "alpha k=0.1",
                    "output": out,
                    "t": t,
                    "truth": truth,
                    "steady": 1.1 * truth,
                    "linear": truth,
                    "unsteady": 0.9 * truth,
                }
            )
        )
    err = rom.verification_errors(pd.concat(rows))
    # outputs normalized by their own maxima: the moment's scale does not dominate
    assert err.re_steady_pct.iloc[0] == pytest.approx(10.0)
    assert err.re_unsteady_pct.iloc[0] == pytest.approx(10.0)
    assert err.re_linear_pct.iloc[0] == pytest.approx(0.0)
    t67 = rom.table_6_7(err)
    assert t67.loc[0, "dissertation_pct"] == 35.0 and t67.loc[0, "k_bar"] == 0.1


@pytest.mark.filterwarnings("ignore::romkit.exceptions.ThetaBoundWarning")  # expected on tiny data
def test_steady_study_end_to_end_small(tmp_path):
    s = rom.Settings(sizes=(20, 24), modes=(3, 6), n_x=16, n_phi=8, n_starts=1, select_max_n=20)
    tables, model = rom.run_steady(tmp_path, s)
    # the larger design cross-validates only the configuration selected at n = 20
    sel = tables["steady_field_selection"]
    assert len(sel[sel.n == 24]) == 1
    assert (
        sel[sel.n == 24].iloc[0, 1:4].tolist()
        == sel[(sel.n == 20) & sel.selected].iloc[0, 1:4].tolist()
    )
    t4 = tables["table_6_4_steady_loo"]
    assert {"p/q", "C_X", "C_Z", "C_MY"} <= set(t4.quantity)
    pq = t4[(t4.quantity == "p/q") & (t4.metric == "relative")].iloc[0]
    assert pq.lower <= pq["median"] <= pq.upper and pq.dissertation_median == 0.051
    sel = tables["steady_field_selection"]
    assert sel.selected.sum() == 2
    small = sel[sel.n == 20]
    assert bool(small.loc[small.median_pq_mae.idxmin()].selected)
    # direct loads interpolate their training data (Kriging); integrated loads are the
    # functionals applied to the predicted field
    X = rom.design(24, s.seed).inputs
    cp, loads, failures = rom.truth.steady_task((s.n_x, s.n_phi, X))
    X = X[[i for i in range(24) if i not in failures]]
    pred = model.predict_loads(X)
    L = rom.steady_truth(s).functionals
    for j, c in enumerate(model.choice_):
        if c == "integrated":
            np.testing.assert_allclose(pred[:, j], (model.predict_fields(X) @ L.T)[:, j])
        else:
            np.testing.assert_allclose(
                pred[:, j], loads[:, j], atol=1e-6 * np.abs(loads[:, j]).max()
            )
    # a rerun reads the verified pieces instead of recomputing
    from fsji_cases.studies._resume import reused_count

    before = reused_count()
    tables2, _ = rom.run_steady(tmp_path, s)
    # the tables of both design sizes and the fitted model of the largest
    assert reused_count() - before == 2 * len(rom.steady._STEADY_PARTS) + 1
    pd.testing.assert_frame_equal(tables2["table_6_4_steady_loo"], t4)


def test_truncated_separate_surrogate_equals_a_refit():
    X, Y = _data(40)
    Y = np.column_stack([Y, Y[:, :2] ** 2, np.sin(3 * X[:, 1])])
    s = rom.Settings()
    big = rom.steady._field_model("separate", 5, s).fit(X, Y)
    cut = rom.truncate_separate(big, 3)
    ref = rom.steady._field_model("separate", 3, s).fit(X, Y)
    Xt = X[:6] + 0.03
    np.testing.assert_allclose(cut.predict(Xt), ref.predict(Xt), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(cut.loo_predict(), ref.loo_predict(), rtol=1e-8, atol=1e-10)
    assert big.basis_.n_components_ == 5  # the original is untouched
    with pytest.raises(ValueError, match="separate"):
        rom.truncate_separate(rom.steady._field_model("shared", 3, s).fit(X, Y), 2)


def test_log_pq_transform_round_trip_and_rom_with_transform():
    X = np.array([[20.0, 2.0] + [0.0] * 7, [20.0, 4.0] + [0.0] * 7])
    cp = np.array([[-0.35, 0.0, 1.2], [-0.08, 0.5, 2.0]])  # p/q >= 0 (vacuum: -p_inf/q)
    np.testing.assert_allclose(rom.from_log_pq(X, rom.to_log_pq(X, cp)), cp, atol=1e-12)
    Xd, Y = _data(30)
    L = np.array([[1.0, 0.5, 0.0]])
    fwd, inv = (lambda X, F: np.log(F + 2.0)), (lambda X, G: np.exp(G) - 2.0)
    field = PODSurrogate(basis=PODBasis(n_components=3), regressor=Kriging(poly=1), functionals=L)
    m = loads_rom.SteadyLoadsROM(field, field_transform=(fwd, inv)).fit(Xd, Y)
    np.testing.assert_allclose(m.predict_fields(Xd), Y, atol=1e-6)  # interpolates
    np.testing.assert_allclose(m.predict_loads(Xd[:4]), m.predict_fields(Xd[:4]) @ L.T)


def test_held_loads_map_truth_coefficients_to_the_flight_simulator_loads():
    # the coupled flight turns the truth's coefficients into the simulator's loads;
    # the 2-D AeroModel (the simulator's own loads model) gives them directly
    from fsji_cases.vehicle.aero import AeroModel
    from fsji_cases.vehicle.aero3d import AeroModel3D
    from fsji_cases.vehicle.atmosphere import atmosphere

    veh, modes, _ = rom.truth.truth_model(20, 8)
    # the truth's kernels with the 2-D model's incidence treatment, so that both give the
    # same pressures and the test checks the mapping only
    aero = AeroModel3D(veh, modes, n_x=20, n_phi=8, incidence="local-inclination")
    a2 = AeroModel(veh, modes, n_x=20, n_phi=8, windward="tangent-cone", crossflow=True)
    atm = atmosphere(21300.0)
    for alpha, eta in ((0.03, 0.0), (0.0, 1e-3)):
        ref = a2.loads(3.0, float(atm.pressure), float(atm.temperature), alpha, 0.0, [eta], [0.0])
        ld = aero.loads_altitude(21300.0, 3.0, alpha, 0.0, eta=np.array([eta]))
        held = rom.coupled._HeldLoads()
        held.set(
            rom.truth.truth_loads(ld, aero.s_ref_), ld.dynamic_pressure * aero.s_ref_, aero.l_ref_
        )
        assert held.loads() is held
        for name in ("normal_force", "axial_force", "pitch_moment"):
            assert getattr(held, name) == pytest.approx(getattr(ref, name), rel=1e-9)
        np.testing.assert_allclose(held.generalized_forces, ref.generalized_forces, rtol=1e-9)


def test_step_response_model_on_a_window_longer_than_its_kernel_is_exact():
    # the coupled flight evaluates the ROMs on the last n_kernel + 1 samples only
    from romkit.dynamics import StepResponseModel

    rng = np.random.default_rng(3)
    H = np.cumsum(rng.normal(size=(12, 2, 3)), axis=0)
    m = StepResponseModel(H, dt=1e-4, y0=np.array([0.5, -1.0]), input_ref=np.zeros(3)).fit()
    u = rng.normal(size=(80, 3))
    full = m.predict(u)
    for k in (20, 50, 79):
        np.testing.assert_allclose(m.predict(u[k - 12 : k + 1])[-1], full[k], rtol=1e-10)
    assert not np.allclose(m.predict(u[79 - 5 : 80])[-1], full[79])  # a shorter one is not


def test_coupled_jet_step_flies_the_truth_loads():
    from dataclasses import replace

    s = replace(rom.settings(True), n_x=20, n_phi=8, jet_step_time=0.002)
    df = rom.coupled_jet_step("truth", s)
    assert len(df) == 21 and df.t.iloc[-1] == pytest.approx(0.002)
    np.testing.assert_array_equal(df.jet_MPa.to_numpy(), [0.0] + [rom.JET_STEP_MPA] * 20)
    assert df.C_Z.iloc[0] == pytest.approx(0.0, abs=1e-12)  # at rest before the step
    veh, _, aero = rom.truth.truth_model(20, 8)
    # no gravity, alpha ~ 0: the normal acceleration is the (held) normal force over the mass
    q_s = 0.7 * rom.truth.pressure(21.3) * 3.0**2 * aero.s_ref_
    late = df.iloc[5:]
    np.testing.assert_allclose(late.normal_accel, -late.C_Z * q_s / veh.mass, rtol=1e-3)
    assert np.all(np.abs(late.normal_accel) > 0)
    # the first mode is driven by its generalized force
    assert np.sign(df.eta_1.iloc[-1]) == np.sign(df.Q_1.iloc[-1]) != 0
    np.testing.assert_allclose(df.tip_pct, 100.0 * df.tip_deflection / veh.length)
    with pytest.raises(ValueError, match="`model`"):
        rom.coupled_jet_step("cfd", s)


def test_coupled_errors_and_jet_step_claim():
    t = np.linspace(0.0, 0.1, 11)
    r = {"tip_deflection_mm": np.sin(t), "eta_1": 2 * np.sin(t), "normal_accel": 1.0 + t}

    def frame(model, scale):
        return pd.DataFrame(
            {"model": model, "t": t} | {k: scale.get(k, 1.0) * v for k, v in r.items()}
        )

    sig = pd.concat(
        [frame("truth", {}), frame("linear", {"tip_deflection_mm": 2.0, "eta_1": 2.0}),
         frame("unsteady", {"normal_accel": 1.1})],
        ignore_index=True,
    )  # fmt: skip
    e = rom.coupled_errors(sig).set_index(["model", "response"]).re_pct
    assert e[("linear", "tip_deflection_mm")] == pytest.approx(100.0)
    assert e[("linear", "normal_accel")] == pytest.approx(0.0, abs=1e-12)
    assert e[("unsteady", "normal_accel")] == pytest.approx(10.0)
    claim = rom.jet_step_claim(rom.coupled_errors(sig))
    assert claim["holds"] is False and "normal_accel 10 %" in claim["ours"]
    sig.loc[sig.model == "unsteady", "normal_accel"] *= 2.0
    assert rom.jet_step_claim(rom.coupled_errors(sig))["holds"] is True


def test_coupled_jet_step_figure_is_drawn_from_the_saved_tables(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from paper_figures import rom as fig

    assert fig.draw_coupled_jet_step(tmp_path) is None  # nothing to draw yet
    t = np.linspace(0.0, 0.01, 11)
    sig = pd.concat(
        [
            pd.DataFrame(
                {"model": m, "t": t, "jet_MPa": 0.1, "tip_deflection_mm": k * t**2, "eta_1": k * t}
                | {"normal_accel": k + t, "Q_1": 1e-4 * k}
            )
            for m, k in (("truth", 1.0), ("linear", 2.0), ("unsteady", 1.1))
        ],
        ignore_index=True,
    )
    sig.to_csv(tmp_path / "coupled_jet_step_signals.csv", index=False)
    rom.coupled_errors(sig).to_csv(tmp_path / "coupled_jet_step_errors.csv", index=False)
    path = fig.draw_coupled_jet_step(tmp_path)
    assert path.name == "fig_6_9ef_coupled_jet_step.png" and path.stat().st_size > 10_000

"""Unsteady loads with memory (issue 11 sec. 2-4): indicial aerodynamics, transient JI, API."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

from fsji_cases.jet_interaction import TransientJI
from fsji_cases.vehicle import BeamStructure, Vehicle, atmosphere
from fsji_cases.vehicle.aero import R_AIR
from fsji_cases.vehicle.aero3d import AeroModel3D
from fsji_cases.vehicle.unsteady import (
    UnsteadyLoads,
    flat_plate_indicial_lift,
    indicial_pressure_ratio,
    indicial_weight,
)

H = 21336.0  # 70 kft, the Sec. 8.2 reference condition
ATM = atmosphere(H)
A_INF = math.sqrt(1.4 * R_AIR * ATM.temperature)
U_INF = 3.0 * A_INF


@pytest.fixture(scope="module")
def modes(veh):
    return BeamStructure(veh).modes(1)


@pytest.fixture(scope="module")
def model(veh, modes):
    return AeroModel3D(veh, modes, n_x=40, n_phi=12)


def _inputs(n, dt, **cols):
    t = np.arange(n) * dt
    base = {"time": t, "altitude": H, "mach": 3.0}
    base.update({k: (v(t) if callable(v) else v) for k, v in cols.items()})
    return pd.DataFrame(base)


# -- 2-D exact indicial solution ------------------------------------------------------------
def _direct_pressure(x, t, mach, a=1.0):
    """p'/(rho a w0) by the retarded-potential solution of the 2-D convected wave equation.

    Surface potential of a half-plane (x > 0) whose normal velocity steps to w0 = 1:
    phi(X, t) = -(a/pi) int_0^t [pi/2 + asin(clip((X + U tau)/(a (t - tau))))] dtau in the
    fluid frame (X = x - U t); p' = -rho phi_t at fixed X, here by central differences.
    """
    u = mach * a

    def phi(xf, tt):
        def inner(tau):
            T = tt - tau
            if T <= 0:
                return math.pi
            arg = (xf + u * tau) / (a * T)
            return 0.5 * math.pi + math.asin(max(-1.0, min(1.0, arg)))

        pts = [tt - (xf + u * tt) / (u + a), tt - (xf + u * tt) / (u - a)]
        pts = [p for p in pts if 0 < p < tt]
        val, _ = quad(inner, 0.0, tt, points=pts or None, limit=200, epsabs=1e-12)
        return -(a / math.pi) * val

    h = 1e-5 * t
    xf = x - u * t  # fluid-frame position of the body point at time t
    return -(phi(xf, t + h) - phi(xf, t - h)) / (2 * h) / a


@pytest.mark.parametrize("mach", [1.5, 3.0])
def test_indicial_closed_form_equals_direct_solution(mach):
    x = 1.0
    t1, t2 = x / (mach + 1.0), x / (mach - 1.0)
    for t in np.linspace(t1, t2, 7)[1:-1]:
        assert indicial_pressure_ratio(x, t, mach) == pytest.approx(
            _direct_pressure(x, t, mach), abs=2e-5
        )
    # piston theory before the first arrival, Ackeret after the last
    assert indicial_pressure_ratio(x, 0.9 * t1, mach) == pytest.approx(1.0, abs=1e-14)
    beta = math.sqrt(mach**2 - 1.0)
    assert indicial_pressure_ratio(x, 1.1 * t2, mach) == pytest.approx(mach / beta, rel=1e-13)
    w = indicial_weight(x, np.array([0.0, t1, t2, 2 * t2]), mach)
    np.testing.assert_allclose(w, [0.0, 0.0, 1.0, 1.0], atol=1e-13)


def test_flat_plate_indicial_lift_limits():
    for mach in (1.5, 2.0, 3.0):
        beta = math.sqrt(mach**2 - 1.0)
        s_end = mach / (mach - 1.0)  # chord lengths travelled until the trailing edge settles
        cl = flat_plate_indicial_lift([1e-9, 0.5 * s_end, s_end, 2 * s_end], mach)
        assert cl[0] == pytest.approx(4.0 / mach, rel=1e-6)  # piston theory, 4 alpha / M
        assert cl[2] == pytest.approx(4.0 / beta, rel=1e-9)  # Ackeret, 4 alpha / B
        assert cl[3] == pytest.approx(4.0 / beta, rel=1e-12)
        assert 4.0 / mach - 0.05 < cl[1] < 4.0 / beta


# -- vehicle: limits of the indicial model ---------------------------------------------------
def test_kernel_is_the_2d_indicial_weight_at_the_local_state(veh, modes, model):
    # the default's body panels have no kernel (impact theory); the fins keep theirs
    kd = UnsteadyLoads(model).kernel(
        model.panel_state(3.0, ATM.pressure, ATM.temperature, 0.0).a_l, A_INF, U_INF, 2e-5
    )
    assert kd.shape[1] == model.mesh_.n_panels and not np.any(kd[:, : model._n_body])
    fin = AeroModel3D(Vehicle.finned(), n_x=20, n_phi=8)
    kf = UnsteadyLoads(fin).kernel(
        fin.panel_state(3.0, ATM.pressure, ATM.temperature, 0.0).a_l, A_INF, U_INF, 2e-5
    )
    assert not np.any(kf[:, : fin._n_body]) and np.any(kf[:-1, fin._n_body :])
    model = AeroModel3D(veh, modes, n_x=40, n_phi=12, incidence="local-inclination")
    sim = UnsteadyLoads(model)
    st = model.panel_state(3.0, ATM.pressure, ATM.temperature, 0.0, 0.0)
    dt = 2e-5
    kern = sim.kernel(st.a_l, A_INF, U_INF, dt)
    u_l = np.sqrt(U_INF**2 + 5.0 * (A_INF**2 - st.a_l**2))
    for i in (5, 200, 470):
        m_l = max(u_l[i] / st.a_l[i], sim.min_local_mach)
        t = np.arange(kern.shape[0] - 1) * dt
        ref = 1.0 - indicial_weight(model.mesh.x[i], t, m_l, st.a_l[i])
        np.testing.assert_allclose(kern[:-1, i], ref, atol=1e-12)


def test_step_starts_at_local_piston_theory(veh, modes):
    # the indicial part alone: the viscous crossflow is added quasi-steadily on top
    model = AeroModel3D(
        veh, modes, n_x=40, n_phi=12, crossflow=False, incidence="local-inclination"
    )
    dt, k = 1e-5, 10
    a1 = math.radians(5.0)
    sim = UnsteadyLoads(model)
    u = _inputs(40, dt, alpha=lambda t: np.where(np.arange(t.size) >= k, a1, 0.0))
    _, pq = sim.simulate(u, return_pressures=True)
    old = model.panel_state(3.0, ATM.pressure, ATM.temperature, 0.0)
    new = model.panel_state(3.0, ATM.pressure, ATM.temperature, a1)
    u_l = np.sqrt(U_INF**2 + 5.0 * (A_INF**2 - old.a_l**2))
    w = u_l * np.sin(np.arcsin(new.sin_d) - np.arcsin(old.sin_d))
    piston = model._piston(old.p, old.a_l, w, 1.4)
    qd = 0.5 * 1.4 * ATM.pressure * 9.0
    np.testing.assert_allclose(pq[k] * qd, piston, rtol=1e-12)
    np.testing.assert_allclose(pq[k - 1] * qd, old.p, rtol=1e-12)


def test_blend_state_superposes_the_memory_parts_of_each_step(veh, modes):
    model = AeroModel3D(
        veh, modes, n_x=40, n_phi=12, crossflow=False, incidence="local-inclination"
    )
    dt, n, k1, k2 = 2e-5, 340, 10, 60  # settled 5.2 ms (L/(U - a)) after the second step
    a1, a2 = math.radians(4.0), math.radians(9.0)
    idx = np.arange(n)
    u = _inputs(n, dt, alpha=np.where(idx >= k2, a2, np.where(idx >= k1, a1, 0.0)))
    sim = UnsteadyLoads(model, jet_transient=None, indicial_state="blend")
    y, pq = sim.simulate(u, return_pressures=True)
    qd = 0.5 * 1.4 * ATM.pressure * 9.0
    st = [model.panel_state(3.0, ATM.pressure, ATM.temperature, a) for a in (0.0, a1, a2)]
    kern = sim.kernel(st[0].a_l, A_INF, U_INF, dt)  # the kernel of the initial state

    def memory_part(old, new):
        u_l = np.sqrt(U_INF**2 + 5.0 * (A_INF**2 - old.a_l**2))
        w = u_l * np.sin(np.arcsin(new.sin_d) - np.arcsin(old.sin_d))
        return (new.p - old.p) - (model._piston(old.p, old.a_l, w, 1.4) - old.p)

    def lag(j):
        return kern[min(j, kern.shape[0] - 1)]

    dm1, dm2 = memory_part(st[0], st[1]), memory_part(st[1], st[2])
    for i in (k1, k1 + 20, k2 - 1, k2, k2 + 30, n - 1):
        want = st[1].p - lag(i - k1) * dm1 if i < k2 else st[2].p - lag(i - k1) * dm1
        if i >= k2:
            want = want - lag(i - k2) * dm2
        np.testing.assert_allclose(pq[i] * qd, want, rtol=1e-10)
    # the effective state has the same limits and another path
    eff = UnsteadyLoads(model, jet_transient=None, indicial_state="effective")
    y2, pq2 = eff.simulate(u, return_pressures=True)
    np.testing.assert_allclose(pq2[k1], pq[k1], rtol=1e-12)
    np.testing.assert_allclose(pq2[-1], pq[-1], rtol=1e-12)
    assert np.abs(pq2[k1 + 20] - pq[k1 + 20]).max() > 1e-4 * np.abs(pq[k1 + 20]).max()
    assert np.all(pq > 0.0)
    with pytest.raises(ValueError, match="indicial_state"):
        UnsteadyLoads(model, indicial_state="final")


@pytest.mark.parametrize(
    "cols, kw",
    [
        ({"alpha": math.radians(30.0)}, {}),  # large incidence: nonlinear steady state
        ({"alpha": 0.1, "beta": -0.2, "tip_lat": 0.01}, {}),
        ({"tip_long": -0.02}, {}),
    ],
)
def test_long_time_is_the_steady_state_at_any_amplitude(model, modes, veh, cols, kw):
    dt, n, k = 1e-4, 250, 5
    sim = UnsteadyLoads(model)
    u = _inputs(n, dt, **{c: np.where(np.arange(n) >= k, v, 0.0) for c, v in cols.items()})
    y, pq = sim.simulate(u, return_pressures=True)
    unit = modes.eta_for_tip_deflection(1.0, veh.length)
    eta = unit * cols["tip_long"] if "tip_long" in cols else None
    eta_lat = unit * cols["tip_lat"] if "tip_lat" in cols else None
    ss = model.loads_altitude(
        H, 3.0, cols.get("alpha", 0.0), cols.get("beta", 0.0), eta=eta, eta_lat=eta_lat
    )
    np.testing.assert_allclose(pq[-1], ss.p_over_q, rtol=1e-12)
    for c in ("C_X", "C_Y", "C_Z", "C_MX", "C_MY", "C_MZ"):
        assert y[c].iloc[-1] == pytest.approx(ss.coefficients[c], rel=1e-9, abs=1e-13)
    np.testing.assert_allclose(
        y[["Q_long_0", "Q_lat_0"]].iloc[-1], ss.generalized_forces, rtol=1e-9, atol=1e-10
    )
    # the default (Newtonian increment, finless): impact theory has no memory, so without
    # the apparent mass and the crossflow lag t = 0+ is already the steady state; with them
    # (the default) it is not; local inclination: the transient differs right after it
    bare = UnsteadyLoads(model, apparent_mass=False, crossflow_lag=None)
    np.testing.assert_allclose(
        bare.simulate(u, return_pressures=True)[1][k], ss.p_over_q, rtol=1e-12
    )
    assert np.abs(pq[k] - ss.p_over_q).max() > 1e-4
    li = AeroModel3D(veh, modes, n_x=40, n_phi=12, incidence="local-inclination")
    y = UnsteadyLoads(li).simulate(u)
    ss = li.loads_altitude(
        H, 3.0, cols.get("alpha", 0.0), cols.get("beta", 0.0), eta=eta, eta_lat=eta_lat
    )
    assert (
        abs(y["C_Z"].iloc[k] - ss.coefficients["C_Z"])
        + abs(y["C_MY"].iloc[k] - ss.coefficients["C_MY"])
        > 1e-5
    )


@pytest.mark.parametrize(
    "windward, incidence, tol",
    [
        ("shock-expansion", "local-inclination", 2e-3),
        ("tangent-cone", "local-inclination", 1e-2),
        # finned, default body terms: the fins' kernel and the crossflow's convective delay
        # (up to L/U = 3.4 ms behind the incidence) lag; both fall with the rate (below)
        ("tangent-cone", "newtonian-increment", 1e-2),
    ],
)
def test_slow_input_is_quasi_steady(veh, modes, windward, incidence, tol):
    # the tangent cone's Cp has zero slope at delta = 0+ (slender-cone behaviour), so the
    # cylinder's windward panels near delta = 0 lag more at the same rate; with the Newtonian
    # increment (the 3-D default) only the fins carry memory: the finned vehicle here
    if incidence == "newtonian-increment":
        veh = Vehicle.finned()
        modes = BeamStructure(veh).modes(1)
    model = AeroModel3D(veh, modes, n_x=40, n_phi=12, windward=windward, incidence=incidence)
    errs = []
    for duration in (0.05, 0.5):
        dt = duration / 400
        u = _inputs(400, dt, alpha=lambda t, d=duration: math.radians(5.0) * t / d)
        mem = UnsteadyLoads(model).simulate(u)
        inst = UnsteadyLoads(model, memory=False).simulate(u)
        errs.append(np.abs(mem.CN - inst.CN).max() / np.abs(inst.CN).max())
    assert errs[1] < tol
    assert errs[1] < 0.2 * errs[0]  # the lag error falls with the rate of change


def test_tail_transient_ends_near_length_over_u_minus_a(veh):
    model = AeroModel3D(veh, incidence="local-inclination")  # the default 60 x 16 mesh
    dt, n, k = 2e-5, 500, 5
    u = _inputs(n, dt, alpha=np.where(np.arange(n) >= k, 1e-3, 0.0))
    y = UnsteadyLoads(model).simulate(u)
    final = y.CN.iloc[-1]
    moving = np.flatnonzero(np.abs(y.CN - final) > 1e-6 * abs(final))
    t_end = (moving.max() - k) * dt
    t_ref = veh.length / (U_INF - A_INF)  # about 5 ms at Mach 3, 21 km
    assert 4.5e-3 < t_ref < 5.5e-3
    assert 0.95 * t_ref < t_end < 1.3 * t_ref


# -- transient jet interaction ----------------------------------------------------------------
def test_transient_ji_builds_up_and_convects(model):
    dt, n, k_on, k_off = 5e-5, 400, 10, 210
    p0 = 1e6
    jet = np.where((np.arange(n) >= k_on) & (np.arange(n) < k_off), p0, 0.0)
    sim = UnsteadyLoads(model)
    y, pq = sim.simulate(_inputs(n, dt, attitude=jet), return_pressures=True)
    off = model.loads_altitude(H, 3.0, 0.0)
    on = model.loads_altitude(H, 3.0, 0.0, jets={"attitude": p0})
    # steady limits: today's JI model when on long enough, jet-off after it
    np.testing.assert_allclose(pq[k_off - 1], on.p_over_q, rtol=1e-12)
    np.testing.assert_allclose(pq[-1], off.p_over_q, rtol=1e-12)
    assert y.C_Z.iloc[k_off - 1] == pytest.approx(on.C_Z, rel=1e-10)
    # geometry of the field on the jet's side
    mod = model.pressure_modifier
    st = model.panel_state(3.0, ATM.pressure, ATM.temperature, 0.0)
    js = model.jet_states({"attitude": p0})[0]
    from fsji_cases.vehicle.aero3d import FlowState3D

    flow = FlowState3D(3.0, ATM.pressure, ATM.temperature, 1.4, 0.0, U_INF, 0.1, A_INF, 1.0)
    _, xi, params, where = mod.jet_increment(model.mesh, flow, st.p, js)
    r_ss = on.p_over_q / off.p_over_q  # the steady jet-on field (increments combined)
    tji = TransientJI()
    u_j = where.local_flow.velocity
    t_up = tji.upstream_time(params.separation_distance, u_j)
    changed = np.abs(r_ss - 1.0) > 1e-3
    up, down = changed & (xi < -0.05), changed & (xi > 0.05)
    # 0.3 ms after switch-on: the downstream region exists only where the flow that passed
    # the jet has arrived; the upstream region is established out to its growing reach
    i = k_on + 6
    tau = 6 * dt
    ratio = pq[i] / off.p_over_q
    w = tji.front_width
    beyond = down & (xi > u_j * tau + w)
    assert np.any(beyond)
    np.testing.assert_allclose(ratio[beyond], 1.0, atol=1e-12)
    g = 1.0 - (1.0 - tau / t_up) ** 2
    reach = (tji.rise_start * params.separation_distance + w) * g
    inside, outside = up & (-xi < reach - w), up & (-xi > reach + w)
    assert np.any(inside) and np.any(outside)
    np.testing.assert_allclose(ratio[inside], r_ss[inside], rtol=1e-12)
    np.testing.assert_allclose(ratio[outside], 1.0, atol=1e-12)
    # at T_up the upstream (separation) region is complete
    i = k_on + int(math.ceil(t_up / dt))
    ratio = pq[i] / off.p_over_q
    np.testing.assert_allclose(ratio[up], r_ss[up], rtol=1e-12)
    # 0.3 ms after cut-off: near the jet back to jet-off, the far downstream part still
    # carries the jet-on field (swept downstream at U_j), the upstream region decays
    i = k_off + 6
    ratio = pq[i] / off.p_over_q
    tau = (i - k_off) * dt
    near = down & (xi < u_j * tau - tji.front_width)
    far = down & (xi > u_j * tau + tji.front_width)
    np.testing.assert_allclose(ratio[near], 1.0, atol=1e-12)
    np.testing.assert_allclose(ratio[far], r_ss[far], rtol=1e-12)
    assert np.any(near) and np.any(far)
    # the jet response lasts longer than the aerodynamic one (Sec. 5.5)
    settle = tji.settle_time(xi, params.separation_distance, u_j)
    assert settle > 1e-3


def test_valve_lag_option():
    tji = TransientJI(valve_time_constant=2e-3)
    p = np.where(np.arange(200) >= 10, 1e6, 0.0)
    out = tji.lag(p, 1e-4)
    assert out[9] == 0.0
    assert out[10 + 20] == pytest.approx(1e6 * (1 - math.exp(-21 * 1e-4 / 2e-3)), rel=1e-12)
    np.testing.assert_array_equal(TransientJI().lag(p, 1e-4), p)  # default off
    with pytest.raises(ValueError, match="valve_time_constant"):
        TransientJI(valve_time_constant=-1.0).validate()
    with pytest.raises(ValueError, match="convection"):
        TransientJI(convection="sideways").validate()


# -- simulation API ---------------------------------------------------------------------------
def test_simulate_api_and_romkit_simulator(model):
    from romkit.dynamics import StepResponseModel

    sim = UnsteadyLoads(model)
    n, dt = 60, 1e-4
    u = {"altitude": H, "mach": np.full(n, 3.0), "alpha": np.full(n, 0.02)}
    y = sim.simulate(u, dt=dt)
    assert list(y.columns[:3]) == ["time", "C_X", "C_Y"] and len(y) == n
    assert y.time.iloc[-1] == pytest.approx((n - 1) * dt)
    # constant inputs: the steady state everywhere
    np.testing.assert_allclose(y.CN, model.loads_altitude(H, 3.0, 0.02).CN, rtol=1e-12)
    f = sim.simulator(("alpha", "attitude"), ("CL", "Cm"), dt=dt)
    rom = StepResponseModel.from_simulator(f, [0.0, 0.0], [math.radians(1.0), 1e5], n, dt)
    out = rom.predict(np.column_stack([np.full(n, math.radians(1.0)), np.zeros(n)]))
    direct = f(np.column_stack([np.full(n, math.radians(1.0)), np.zeros(n)]))
    np.testing.assert_allclose(out[-1], direct[-1], rtol=1e-6, atol=1e-12)
    with pytest.raises(ValueError, match="Unknown input columns"):
        sim.simulate({"altitude": H, "mach": 3.0, "alfa": 0.1}, dt=dt)
    with pytest.raises(ValueError, match="uniformly"):
        sim.simulate(pd.DataFrame({"time": [0.0, 1.0, 3.0], "altitude": H, "mach": 3.0}))
    with pytest.raises(ValueError, match="mach"):
        sim.simulate({"altitude": H, "mach": np.full(3, 0.9)}, dt=dt)
    with pytest.raises(ValueError, match="u"):
        f(np.zeros((5, 3)))


def test_memoryless_simulate_is_a_batch_of_steady_loads(model, modes, veh):
    rng = np.random.default_rng(0)
    n = 6
    u = {
        "altitude": rng.uniform(12e3, 30e3, n),
        "mach": rng.uniform(2.0, 4.0, n),
        "alpha": rng.uniform(-1.0, 1.0, n),
        "beta": rng.uniform(-0.5, 0.5, n),
        "tip_long": rng.uniform(-0.05, 0.05, n),
        "tip_lat": rng.uniform(-0.05, 0.05, n),
        "divert": rng.uniform(-5e6, 5e6, n),
    }
    y = UnsteadyLoads(model, memory=False, jet_transient=None).simulate(u, dt=1.0)
    unit = modes.eta_for_tip_deflection(1.0, veh.length)
    for i in range(n):
        ld = model.loads_altitude(
            u["altitude"][i],
            u["mach"][i],
            u["alpha"][i],
            u["beta"][i],
            eta=unit * u["tip_long"][i],
            eta_lat=unit * u["tip_lat"][i],
            jets={"divert": u["divert"][i]},
        )
        for c in ("C_X", "C_Y", "C_Z", "C_MX", "C_MY", "C_MZ"):
            assert y[c].iloc[i] == pytest.approx(ld.coefficients[c], rel=1e-9, abs=1e-12)
        assert y["Q_lat_0"].iloc[i] == pytest.approx(ld.generalized_forces[1], rel=1e-9)


def test_mask_history_is_the_mask_at_every_time():
    """The vectorized history is the mask per time: zero at switch-on away from the jet,
    the downstream front at U_j tau, monotone in time, one once settled."""
    w, x_s, u_j = 0.01, 0.05, 800.0
    tji = TransientJI(front_width=w)
    xi = np.linspace(-0.2, 0.4, 61)
    t_settle = tji.settle_time(xi, x_s, u_j)
    taus = np.concatenate([[0.0], np.linspace(1e-6, 1.2 * t_settle, 40), [t_settle]])
    hist = tji.mask_history(xi, taus, x_s, u_j)
    assert hist.shape == (taus.size, xi.size)
    for k in (0, 5, 20, taus.size - 1):  # one row of the history = the per-time mask
        np.testing.assert_array_equal(hist[k], tji.mask(xi, float(taus[k]), x_s, u_j))
    far = np.abs(xi) > tji.rise_start * x_s + w
    assert np.all(hist[0, far] == 0.0)  # nothing established at switch-on
    tau = taus[5]  # the downstream front convects at U_j: half-established at U_j tau
    front = tji.mask_history([u_j * tau - w / 4, u_j * tau, u_j * tau + w / 4], [tau], x_s, u_j)
    np.testing.assert_allclose(front[0], [0.75, 0.5, 0.25], atol=1e-12)
    assert np.all(np.diff(hist, axis=0) >= 0.0)  # established fraction never falls
    assert np.all((hist >= 0.0) & (hist <= 1.0)) and np.all(hist[-1] == 1.0)

"""The mass-spring-damper system, its steady state and the Eq. 6.4 forces."""

import math

import numpy as np
import pytest

import fsji_cases.msd as msd_module
from fsji_cases.msd import MSDStudyConfig, MSDSystem, force_signals, record_mae_peak_to_peak


def _linear_step(t, sys, f0):
    wn = math.sqrt(sys.k0 / sys.mass)
    z = sys.beta * sys.k0 / (2 * math.sqrt(sys.k0 * sys.mass))
    wd = wn * math.sqrt(1 - z * z)
    return (
        f0
        / sys.k0
        * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))
    )


def _linear_free(t, sys, x0, v0):
    wn = math.sqrt(sys.k0 / sys.mass)
    z = sys.beta * sys.k0 / (2 * math.sqrt(sys.k0 * sys.mass))
    wd = wn * math.sqrt(1 - z * z)
    return np.exp(-z * wn * t) * (x0 * np.cos(wd * t) + (v0 + z * wn * x0) / wd * np.sin(wd * t))


def test_table_6_10_defaults():
    s = MSDSystem()
    assert s.k0 == pytest.approx((2 * math.pi * 5) ** 2)
    assert s.k2 == pytest.approx(s.k0**3 / 8)
    assert s.dt == pytest.approx(1e-3)
    assert s.damping(0.0) == pytest.approx(0.01 * s.k0)
    # dimensionless static law x + x^3/8 = F with x = k0 eta
    F = np.array([0.3, 1.0, 2.5])
    x = s.k0 * s.steady_state(F)
    np.testing.assert_allclose(x + x**3 / 8, F, rtol=1e-12)


@pytest.mark.parametrize("method,dt,tol", [("rk4", 1e-3, 1e-7), ("euler", 1e-5, 2e-3)])
def test_integrator_matches_closed_form_linear_oscillator(method, dt, tol):
    s = MSDSystem(k2=0.0)
    n = int(round(1.0 / dt))
    t = np.arange(n) * dt
    eta = s.simulate(np.full(n, 0.7), dt, method=method)
    ref = _linear_step(t, s, 0.7)
    assert np.max(np.abs(eta - ref)) / np.ptp(ref) < tol
    free = s.simulate(np.zeros(n), dt, method=method, eta0=1e-3, v0=-0.02)
    ref = _linear_free(t, s, 1e-3, -0.02)
    assert np.max(np.abs(free - ref)) / np.ptp(ref) < tol


def test_euler_is_first_order_rk4_fourth_order():
    s = MSDSystem(k2=0.0)
    errs = {}
    for method in ("euler", "rk4"):
        for dt in (2e-3, 1e-3):
            n = int(round(0.5 / dt))
            eta = s.simulate(np.ones(n), dt, method=method)
            errs[method, dt] = np.max(np.abs(eta - _linear_step(np.arange(n) * dt, s, 1.0)))
    assert 1.7 < errs["euler", 2e-3] / errs["euler", 1e-3] < 2.3
    assert 12 < errs["rk4", 2e-3] / errs["rk4", 1e-3] < 20


def test_batch_equals_one_by_one_and_long_run_reaches_steady_state():
    s = MSDSystem()
    U = force_signals(3, 300, s.dt, A0=1.0, A1=2.0, rng=0)
    Y = s.simulate(U)
    for i in range(3):
        np.testing.assert_array_equal(Y[i], s.simulate(U[i]))
    # nonlinear: a step of 2.0 settles on the cubic's root, not on 2/k0
    H = s.step_response(6000, step=2.0)
    assert H[-1] * 2.0 == pytest.approx(float(s.steady_state(2.0)), rel=1e-6)
    assert H[-1] * 2.0 < 0.85 * 2.0 / s.k0


def test_linearity_limit_ten_percent_rule():
    s = MSDSystem()
    F = s.linearity_limit(0.1)
    assert 1.0 < F < 1.1  # "inputs greater than 1 lead to nonlinear response"
    lin, nl = s.linear_steady_state(F), s.steady_state(F)
    assert (lin - nl) / lin == pytest.approx(0.1, rel=1e-10)
    assert MSDSystem(k2=0.0).linearity_limit() == math.inf


def test_response_changes_with_step_size_and_initial_condition():
    s = MSDSystem()
    small = s.step_response(3000, step=0.001)
    large = s.step_response(3000, step=2.0)
    offset = s.step_response(3000, step=0.001, eta0=1.5e-3)
    assert small[-1] == pytest.approx(1 / s.k0, rel=1e-3)
    assert large[-1] < 0.85 * small[-1]  # stiffening
    assert offset[-1] < 0.6 * small[-1]  # linearized stiffness k0 + 3 k2 eta0^2
    k_tan = s.k0 + 3 * s.k2 * 1.5e-3**2
    assert offset[-1] == pytest.approx(1 / k_tan, rel=2e-2)


def test_force_signals_eq_6_4_properties():
    dt = 2e-3
    U = force_signals(4, 200, dt, A0=0.5, A1=0.0, rng=7)
    np.testing.assert_allclose(U[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.ptp(U, axis=1), 0.5, rtol=1e-12)
    # all energy on the FFT bins 1..20 of the 0.4 s record (2.5 ... 50 Hz)
    spec = np.abs(np.fft.rfft(U - U.mean(axis=1, keepdims=True), axis=1))
    assert np.all(spec[:, 21:].max(axis=1) < 1e-10 * spec[:, 1:21].max(axis=1))
    np.testing.assert_array_equal(U, force_signals(4, 200, dt, A0=0.5, A1=0.0, rng=7))
    assert not np.array_equal(U, force_signals(4, 200, dt, A0=0.5, A1=0.0, rng=8))
    drift = force_signals(2, 200, dt, A0=0.0, A1=2.0, rng=1)
    np.testing.assert_allclose(drift[0], 2.0 * np.sin(np.pi * np.arange(200) * dt))


def test_record_mae_peak_to_peak():
    ref = np.array([0.0, 2.0, 0.0, -2.0])
    assert record_mae_peak_to_peak(ref, ref + 0.4) == pytest.approx(0.1)
    # reference first, as romkit.validation.mae_peak_to_peak: swapping the
    # arguments normalizes by the other record's peak-to-peak
    pred = 2.0 * ref
    assert record_mae_peak_to_peak(ref, pred) == pytest.approx(0.25)  # mean 1 / ptp 4
    assert record_mae_peak_to_peak(pred, ref) == pytest.approx(
        0.5 * record_mae_peak_to_peak(ref, pred)
    )
    with pytest.raises(ValueError, match="same shape"):
        record_mae_peak_to_peak(ref, ref[:3])
    with pytest.raises(ValueError, match="zero peak-to-peak"):
        record_mae_peak_to_peak(np.ones(3), np.zeros(3))
    assert "relative_error" not in dir(msd_module)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"mass": 0.0}, r"`mass` must be a float in the range \(0, inf\); got 0.0"),
        ({"mass": -1.0}, "`mass`"),
        ({"k0": float("nan")}, "`k0`"),
        ({"k2": -1.0}, r"`k2` must be a float in the range \[0, inf\)"),
        ({"frequency": 0}, "`frequency`"),
    ],
)
def test_bad_system_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MSDSystem(**kwargs)


def test_bad_simulation_and_signal_arguments():
    s = MSDSystem()
    with pytest.raises(ValueError, match=r"`dt` must be a float in the range \(0, inf\); got 0"):
        s.simulate(np.zeros(5), 0)
    with pytest.raises(ValueError, match="`dt`"):
        s.simulate(np.zeros(5), -1e-3)
    with pytest.raises(ValueError, match="`method`"):
        s.simulate(np.zeros(5), method="leapfrog")
    with pytest.raises(ValueError, match="`force` must be finite"):
        s.simulate([0.0, np.nan])
    with pytest.raises(ValueError, match="diverged"):
        s.simulate(np.ones(2000), 0.2)
    with pytest.raises(ValueError, match=r"`A0` must be a float in the range \[0, inf\); got -0.1"):
        force_signals(2, 10, 1e-3, A0=-0.1, A1=0.0)
    with pytest.raises(ValueError, match="`n_signals`"):
        force_signals(0, 10, 1e-3, A0=0.1, A1=0.0)
    with pytest.raises(ValueError, match="`dt`"):
        force_signals(1, 10, 0.0, A0=0.1, A1=0.0)
    with pytest.raises(ValueError, match="`A0`"):
        MSDStudyConfig(cases=((-1.0, 0.0),))


def test_study_config_reading_and_quick_variant():
    cfg = MSDStudyConfig()
    assert cfg.dt == pytest.approx(1e-3) and cfg.sample_dt == pytest.approx(2e-3)
    assert cfg.n_samples * cfg.sample_dt == pytest.approx(0.4)  # 1 / (f / 2)
    assert cfg.n_steps == 400 and cfg.n_train == 200 and cfg.n_test == 20
    q = cfg.quick()
    assert (q.n_train, q.n_test, q.ed_n_freq) == (100, 5, 98)
    assert (q.n_samples, q.dt, q.cases) == (cfg.n_samples, cfg.dt, cfg.cases)
    with pytest.raises(ValueError, match="`ed_tail`"):
        MSDStudyConfig(ed_tail="guess")

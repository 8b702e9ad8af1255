"""Known-truth tests for romkit.dynamics (Sec. 2.2, Eq. 2.3-2.19, Eq. 6.1)."""

import warnings

import numpy as np
import pytest
from scipy import signal
from sklearn.base import clone
from sklearn.linear_model import LinearRegression

from romkit.dynamics import (
    EffectiveDynamics,
    IdentifiabilityWarning,
    KernelLOOResult,
    KernelSurrogate,
    NonlinearCorrection,
    RegularizedVolterra,
    StepResponseModel,
    TimeVolterra,
)
from romkit.dynamics._perbin import term_table

RNG = np.random.default_rng(20261214)

# --------------------------------------------------------------------------- truths
A_D = np.array([[0.9, 0.2], [-0.2, 0.8]])
B_D = np.array([[1.0, 0.5], [0.0, 1.0]])
C_D = np.array([[1.0, 0.0], [0.3, 1.0], [0.5, -0.5]])
D_D = np.array([[0.1, 0.0], [0.0, 0.0], [0.0, 0.2]])
DT = 0.01
DSYS = (A_D, B_D, C_D, D_D, DT)


def dsim(u):
    return signal.dlsim(DSYS, np.asarray(u))[1]


def volterra_truth(h1, h2):
    """Exact discrete 2nd-order Volterra system: h1 (L, no, ni), h2 (L, L, no, ni, ni)."""
    L = h1.shape[0]

    def simulate(u):
        u = np.asarray(u, float).reshape(len(u), -1)
        n = u.shape[0]
        xp = np.vstack([np.zeros((L - 1, u.shape[1])), u])
        y = np.zeros((n, h1.shape[1]))
        for t in range(n):
            w = xp[t : t + L][::-1]  # w[a, i] = u[t - a, i]
            y[t] = np.einsum("aoi,ai->o", h1, w) + np.einsum("aboij,ai,bj->o", h2, w, w)
        return y

    return simulate


def random_kernels(L, n_out, n_in, scale2=0.3):
    decay = np.exp(-np.arange(L) / 2.0)
    h1 = RNG.standard_normal((L, n_out, n_in)) * decay[:, None, None]
    h2 = RNG.standard_normal((L, L, n_out, n_in, n_in)) * scale2
    h2 = 0.5 * (h2 + np.transpose(h2, (1, 0, 2, 4, 3)))  # symmetric over (a,i)<->(b,j)
    return h1, h2


def resting_maneuvers(n_man, n, L, n_in):
    """Random inputs that stop L samples before the end (the record holds the ringdown)."""
    U = []
    for _ in range(n_man):
        u = np.zeros((n, n_in))
        u[: n - L] = RNG.standard_normal((n - L, n_in))
        U.append(u)
    return U


# --------------------------------------------------------------- StepResponseModel
@pytest.mark.parametrize("method", ["fft", "direct"])
def test_step_convolution_matches_dlsim_mimo(method):
    n = 400
    H = np.zeros((n, 3, 2))
    for i in range(2):
        u = np.zeros((n, 2))
        u[:, i] = 1.0
        H[:, :, i] = dsim(u)
    u = RNG.standard_normal((n, 2)).cumsum(axis=0) * 0.1
    model = StepResponseModel(H, dt=DT, method=method).fit()
    np.testing.assert_allclose(model.predict(u), dsim(u), atol=1e-10, rtol=0)
    # impulse kernels give the same result
    imp = StepResponseModel(model.impulse_responses_, dt=DT, kind="impulse", method=method).fit()
    np.testing.assert_allclose(imp.predict(u), dsim(u), atol=1e-10, rtol=0)
    np.testing.assert_allclose(model.dc_gain_, H[-1])


def test_step_convolution_matches_lsim_continuous_zoh():
    sys = signal.lti([4.0], [1.0, 0.4, 4.0])
    t = np.arange(800) * 0.02
    H = signal.lsim(sys, np.ones_like(t), t, interp=False)[1]
    u = np.sin(1.3 * t) + 0.5 * np.sign(np.sin(0.4 * t))
    y = StepResponseModel(H, dt=t).fit().predict(u)
    np.testing.assert_allclose(y[:, 0], signal.lsim(sys, u, t, interp=False)[1], atol=1e-10)


def test_from_simulator_eq61_about_trim_and_list_io():
    u_ref = np.array([0.3, -0.2])
    n = 300
    model = StepResponseModel.from_simulator(lambda u: dsim(u) + 5.0, u_ref, [0.01, 0.02], n, DT)
    # the reference run is not at equilibrium: its trajectory is the baseline
    assert model.reference_response_.shape == (n, 3)
    u = u_ref + 0.05 * RNG.standard_normal((n, 2))
    np.testing.assert_allclose(model.predict(u), dsim(u) + 5.0, atol=1e-9)
    outs = model.predict([u, u[:100]])
    assert isinstance(outs, list) and outs[1].shape == (100, 3)
    # Eq. 6.1: steady term y[0] plus increments from u[0]
    H = model.step_responses_
    u2 = np.linspace(0, 1, 50)[:, None] * np.array([1.0, -1.0]) + 2.0
    y0 = np.array([1.0, 2.0, 3.0])
    m61 = StepResponseModel(H, dt=DT, y0=y0, input_ref="initial").fit()
    direct = np.array(
        [y0 + sum(H[nn - k] @ (u2[k] - u2[k - 1]) for k in range(1, nn + 1)) for nn in range(50)]
    )
    np.testing.assert_allclose(m61.predict(u2), direct, atol=1e-12)


def test_step_model_bad_input_messages():
    H = np.ones((10, 1, 2))
    model = StepResponseModel(H, dt=0.1).fit()
    with pytest.raises(ValueError, match="`u` must have 2 column"):
        model.predict(np.ones((5, 3)))
    bad = np.ones((5, 2))
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        model.predict(bad)
    with pytest.raises(ValueError, match="uniformly spaced"):
        StepResponseModel(H, dt=[0.0, 0.1, 0.25, 0.3]).fit()
    with pytest.raises(ValueError, match="`kind` must be one of"):
        StepResponseModel(H, kind="ramp").fit()
    with pytest.raises(ValueError, match="`step_sizes` must be nonzero"):
        StepResponseModel.from_simulator(dsim, [0.0, 0.0], [0.0, 1.0], 10, DT)
    # sklearn contract: params round-trip through clone
    assert clone(model).get_params()["dt"] == 0.1


# ------------------------------------------------------------- NonlinearCorrection
def test_ncf_reduces_to_linear_with_linear_steady_model():
    n = 200
    lin = StepResponseModel.from_simulator(dsim, np.zeros(2), [1.0, 1.0], n, DT)
    u = RNG.standard_normal((n, 2))
    ncf = NonlinearCorrection(lin, lambda s: lin.steady_state(s)).fit()
    np.testing.assert_allclose(ncf.predict(u), lin.predict(u), rtol=1e-13, atol=1e-13)
    # with a regressor that learned the same linear steady map
    X = RNG.standard_normal((50, 2))
    reg = LinearRegression().fit(X, lin.steady_state(X))
    ncf2 = NonlinearCorrection(lin, reg).fit()
    np.testing.assert_allclose(ncf2.predict(u), lin.predict(u), rtol=1e-9, atol=1e-9)


def test_ncf_factor_formula_and_no_blowup():
    H = np.ones((5, 1, 1))  # unit gain, instantaneous
    lin = StepResponseModel(H).fit()
    u = np.linspace(-1, 1, 41)[:, None]  # crosses zero
    ncf = NonlinearCorrection(lin, lambda s: s + s**3, delta=0.1).fit()
    fc = ncf.correction_factor(u)[:, 0]
    yl = u[:, 0]
    d = np.where(yl < 0, -0.1, 0.1)
    np.testing.assert_allclose(fc, (yl + yl**3 + d) / (yl + d))  # Eq. 2.6
    assert np.all(np.abs(yl + d) >= 0.1 - 1e-15)
    np.testing.assert_allclose(ncf.predict(u)[:, 0], fc * yl, atol=1e-14)
    # default delta stays finite where the linear steady state is exactly zero
    assert np.all(np.isfinite(NonlinearCorrection(lin, lambda s: s**3).fit().predict(u)))
    with pytest.raises(ValueError, match="`delta` must be > 0"):
        NonlinearCorrection(lin, np.sin, delta=-1.0).fit()
    with pytest.raises(ValueError, match="`steady_model` must be"):
        NonlinearCorrection(lin, "nope").fit()


# -------------------------------------------------------------------- TimeVolterra
def test_time_volterra_recovers_exact_siso_system():
    h1, h2 = random_kernels(5, 1, 1)
    sim = volterra_truth(h1, h2)
    tv = TimeVolterra.from_simulator(sim, n_steps=12, dt=DT, amplitude=0.7, memory=8)
    np.testing.assert_allclose(tv.kernel1_[:5], h1, atol=1e-12)
    np.testing.assert_allclose(tv.kernel2_[:5, :5], h2, atol=1e-12)
    assert np.abs(tv.kernel2_[5:]).max() < 1e-12
    u = RNG.standard_normal((150, 1))
    np.testing.assert_allclose(tv.predict(u), sim(u), atol=1e-11)
    # construction from the (M, M) kernel (fit validates), and Eq. 2.8 with unit pulses
    tv2 = TimeVolterra(h1[:, 0, 0], h2[:, :, 0, 0, 0], dt=DT).fit()
    np.testing.assert_allclose(tv2.predict(u), sim(u), atol=1e-11)


def test_time_volterra_mimo_cross_kernels():
    h1, h2 = random_kernels(4, 2, 2)
    sim = volterra_truth(h1, h2)
    tv = TimeVolterra.from_simulator(sim, n_steps=9, dt=DT, memory=5, u_ref=[0.0, 0.0])
    np.testing.assert_allclose(tv.kernel2_[:4, :4], h2, atol=1e-12)  # includes h2_12, h2_21
    u = RNG.standard_normal((80, 2))
    np.testing.assert_allclose(tv.predict(u), sim(u), atol=1e-11)
    with pytest.raises(ValueError, match="`memory` must be an integer"):
        TimeVolterra.from_simulator(sim, n_steps=9, dt=DT, memory=20, u_ref=[0.0, 0.0])


# --------------------------------------------------------------- EffectiveDynamics
@pytest.mark.filterwarnings("ignore::romkit.exceptions.IdentifiabilityWarning")  # short records
@pytest.mark.parametrize("kind", ["impulse", "step"])
def test_edv_recovers_exact_second_order_volterra_siso(kind):
    L, n = 5, 24
    h1, h2 = random_kernels(L, 1, 1)
    sim = volterra_truth(h1, h2)
    U = resting_maneuvers(60, n, L, 1)
    ed = EffectiveDynamics(order=2, kernel=kind, tail="zero", dt=DT).fit(U, [sim(u) for u in U])
    assert ed.solver_ == "primal" and ed.n_unknowns_ == 26
    if kind == "step":  # effective step kernels: sums over lags of the impulse kernels
        h1 = np.cumsum(h1, axis=0)
        h2 = np.cumsum(np.cumsum(h2, axis=0), axis=1)
    np.testing.assert_allclose(ed.kernel1_[:L], h1, atol=1e-10)
    np.testing.assert_allclose(ed.kernel2_[:L, :L], h2, atol=1e-10)
    u_new = resting_maneuvers(1, n, L, 1)[0]
    np.testing.assert_allclose(ed.predict(u_new), sim(u_new), atol=1e-10)
    np.testing.assert_allclose(ed.predict_frequency(u_new), sim(u_new), atol=1e-10)
    u_long = RNG.standard_normal((300, 1))  # unseen, longer, never at rest
    np.testing.assert_allclose(ed.predict(u_long), sim(u_long), atol=1e-9)
    assert ed.kernel1_freq_.shape == (n + 1, 1, 1)
    assert ed.kernel2_freq_.shape == (2 * n, 2 * n, 1, 1, 1)
    np.testing.assert_allclose(ed.frequencies_[1], 1 / (2 * n * DT))


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IdentifiabilityWarning")  # short records
def test_edv_mimo_cross_terms_exact():
    L, n = 3, 12
    h1, h2 = random_kernels(L, 2, 2)
    sim = volterra_truth(h1, h2)
    U = resting_maneuvers(70, n, L, 2)
    ed = EffectiveDynamics(order=2, tail="zero").fit(np.stack(U), np.stack([sim(u) for u in U]))
    # unknowns per bin: 2 first-order + 2 x 13 self pairs + 24 cross (Eq. 2.13-2.17)
    assert ed.n_unknowns_ == 2 + 2 * 13 + 24
    np.testing.assert_allclose(ed.kernel2_[:L, :L], h2, atol=1e-9)
    u = RNG.standard_normal((100, 2))
    np.testing.assert_allclose(ed.predict(u), sim(u), atol=1e-9)
    out = ed.predict(np.stack([u, u]))
    assert out.shape == (2, 100, 2)


def test_ed_tail_processing_on_records_not_at_rest():
    """Fig. 2.2 tails are approximate when records end mid-motion; tail='fit' removes the bias."""
    n = 64
    e = np.zeros((n, 2))
    e[0] = [1.0, 0.0]
    h_true = dsim(e)
    U = [RNG.standard_normal((n, 2)) for _ in range(16)]
    Y = [dsim(u) for u in U]
    errs = {}
    for tail in ("mirror", "zero", "fit"):
        ed = EffectiveDynamics(order=1, tail=tail, n_iter=30).fit(U, Y)
        errs[tail] = np.abs(ed.kernel1_[:20, :, 0] - h_true[:20]).max() / np.abs(h_true).max()
    assert errs["mirror"] > 0.05 and errs["zero"] > 0.02  # transient leakage bias
    assert errs["fit"] < errs["zero"] / 20
    assert ed.tail_change_[-1] < ed.tail_change_[0] / 10


def test_ed_step_kernel_exact_for_resting_records():
    # records whose input stops early and whose output has decayed: zero tail is exact
    U = []
    for _ in range(3):
        u = np.zeros((400, 2))
        u[:100] = RNG.standard_normal((100, 2))
        U.append(u)
    ed = EffectiveDynamics(order=1, kernel="step", tail="zero", dt=DT).fit(U, [dsim(u) for u in U])
    assert ed.solver_ == "primal" and ed.kernel2_ is None
    H_true = StepResponseModel.from_simulator(dsim, [0, 0], [1, 1], 100, DT).step_responses_
    np.testing.assert_allclose(ed.kernel1_[:100], H_true, atol=1e-8)
    u_new = RNG.standard_normal((500, 2)) + 1.0  # longer, never at rest: held step kernel
    np.testing.assert_allclose(ed.predict(u_new), dsim(u_new), atol=1e-8)
    imp = EffectiveDynamics(order=1, kernel="impulse", tail="zero").fit(U, [dsim(u) for u in U])
    np.testing.assert_allclose(np.cumsum(imp.kernel1_, axis=0), ed.kernel1_, atol=1e-12)


def test_dual_and_primal_agree_with_ridge():
    L, n = 3, 10
    h1, h2 = random_kernels(L, 1, 1)
    sim = volterra_truth(h1, h2)
    U = [RNG.standard_normal((n, 1)) for _ in range(30)]
    Y = [sim(u) for u in U]
    kw = dict(order=2, ridge=1e-3, tail="mirror", offset=None, holdout=None)
    primal = EffectiveDynamics(**kw).fit(U, Y)  # 12 unknowns < 30
    assert primal.solver_ == "primal"
    with pytest.warns(IdentifiabilityWarning, match="12 unknown kernel coefficients.*only 8"):
        few = EffectiveDynamics(**kw).fit(U[:8], Y[:8])
    assert few.solver_ == "dual"
    # dual solution of the 8-maneuver problem == primal ridge formula on the same data
    table = term_table(2, None, 2 * n, n + 1, 1)._asdict()
    from scipy import fft as sfft

    X = sfft.fft(np.stack(U[:8])[:, :, 0], 2 * n, axis=1)
    Xe = np.concatenate([X, np.ones((8, 1)), np.zeros((8, 1))], axis=1)
    y8 = np.stack(Y[:8])[:, :, 0]
    Yh = sfft.fft(np.concatenate([y8, y8[:, ::-1]], axis=1), axis=1)[:, : n + 1]
    for k in (0, 3, n):
        cols = table["k"] == k
        w = np.sqrt(table["fac"][cols])  # columns scaled so the ridge is Frobenius on H2
        Ak = Xe[:, table["I"][cols]] * Xe[:, table["J"][cols]] * w
        G = Ak.conj().T @ Ak
        pen = np.ones(G.shape[0])
        pen[0] = 0.0  # only the second-order coefficients are penalized
        lam = 1e-3 * np.diag(G).real[1:].mean()
        c = w * np.linalg.solve(G + lam * np.diag(pen), Ak.conj().T @ Yh[:, k])
        lin = cols & (table["typ"] == 0)
        np.testing.assert_allclose(few.kernel1_freq_[k, 0, 0], c[lin[cols]][0], rtol=1e-6)
        m_, l_ = table["m"][cols][1], table["l"][cols][1]
        fac = table["fac"][cols][1]
        np.testing.assert_allclose(
            few.kernel2_freq_[m_, l_, 0, 0, 0], 2 * n * c[1] / fac, rtol=1e-6
        )


def test_edc_steady_state_correction_sets_the_mean():
    n = 32
    U = [RNG.standard_normal((n, 1)) for _ in range(5)]
    Y = [np.convolve(u[:, 0], [0.5, 0.3, 0.1])[:n, None] for u in U]

    def steady(u):
        return 0.9 * u + 0.2

    edc = EffectiveDynamics(order=1, steady_model=steady).fit(U, Y)
    u = RNG.standard_normal((50, 1))
    y = edc.predict(u)
    np.testing.assert_allclose(y.mean(), steady(u).mean(), atol=1e-12)
    plain = EffectiveDynamics(order=1).fit(U, Y).predict(u)
    np.testing.assert_allclose(y - y.mean(), plain - plain.mean(), atol=1e-12)


def test_effective_dynamics_errors():
    U = [RNG.standard_normal((20, 1)) for _ in range(5)]
    Y = [u * 2 for u in U]
    with pytest.raises(ValueError, match=r"under-determined.*only 5 maneuver.*at least 22"):
        EffectiveDynamics(order=2).fit(U, Y)
    with pytest.raises(ValueError, match="n_freq"):
        EffectiveDynamics(order=2).fit(U, Y)
    # the band limit makes it determined
    ed = EffectiveDynamics(order=2, n_freq=1).fit(U, Y)
    assert ed.n_unknowns_ <= 5
    with pytest.raises(ValueError, match="same number of steps"):
        EffectiveDynamics().fit(U[:2] + [np.ones((21, 1))], Y[:2] + [np.ones((21, 1))])
    with pytest.raises(ValueError, match=r"`U\[1\]` and `Y\[1\]` must have the same number"):
        EffectiveDynamics().fit(U[:2], [Y[0], Y[1][:-1]])
    bad = [u.copy() for u in U]
    bad[3][4] = np.nan
    with pytest.raises(ValueError, match=r"`U\[3\]` must be finite"):
        EffectiveDynamics().fit(bad, Y)
    with pytest.raises(ValueError, match="uniformly spaced"):
        EffectiveDynamics(dt=np.array([0, 1, 2, 4.0])).fit(U, Y)
    with pytest.raises(ValueError, match=r"`order` parameter of EffectiveDynamics must be"):
        EffectiveDynamics(order=3).fit(U, Y)
    with pytest.raises(ValueError, match="`ridge` parameter of EffectiveDynamics must be"):
        EffectiveDynamics(ridge=-1).fit(U, Y)
    with pytest.raises(ValueError, match="same number of maneuvers"):
        EffectiveDynamics().fit(U, Y[:3])
    fitted = EffectiveDynamics().fit(U, Y)
    with pytest.raises(ValueError, match="`u` must have 1 column"):
        fitted.predict(np.ones((5, 2)))
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        EffectiveDynamics().predict(U[0])


# ----------------------------------------------------------------- KernelSurrogate
def _conditions_and_kernels(n_cond=8, L=40):
    """Step responses of a first-order lag whose gain and time constant vary linearly."""
    C = np.column_stack([np.linspace(0, 1, n_cond), RNG.uniform(0, 1, n_cond)])
    t = np.arange(L)
    K = np.stack([(1 + c[0] + 0.5 * c[1]) * (1 - 0.8 ** (t + 1)) for c in C])
    return C, K


def test_kernel_surrogate_trajectory_and_constant_condition():
    C, K = _conditions_and_kernels()
    # kernels linear in the gain only when the decay is fixed: a linear regressor is exact
    sur = KernelSurrogate(regressor=LinearRegression(), dt=DT).fit(C, K)
    np.testing.assert_allclose(sur.predict_kernels(C)[:, :, 0, 0], K, atol=1e-12)
    n = 120
    u = np.concatenate([[0.0], RNG.standard_normal(n - 1)]).cumsum()[:, None] * 0.1
    c0 = np.array([0.3, 0.6])
    traj = sur.predict_trajectory(u, np.tile(c0, (n, 1)), y0=[2.0])
    ref = sur.model_at(c0, y0=[2.0], input_ref="initial").predict(u)
    np.testing.assert_allclose(traj, ref, atol=1e-12)
    # varying condition, "input" anchor: superposition of each increment's own response
    Cn = np.column_stack([np.linspace(0, 1, n), np.zeros(n)])
    y_in = sur.predict_trajectory(u, Cn, anchor="input")
    Hn = sur.predict_kernels(Cn)[:, :, 0, 0]
    du = np.diff(u[:, 0] - u[0, 0], prepend=0.0)
    direct = [sum(Hn[k, min(m - k, 39)] * du[k] for k in range(m + 1)) for m in range(n)]
    np.testing.assert_allclose(y_in[:, 0], direct, atol=1e-12)
    y_cur = sur.predict_trajectory(u, Cn, anchor="current")
    direct_c = [sum(Hn[m, min(m - k, 39)] * du[k] for k in range(m + 1)) for m in range(n)]
    np.testing.assert_allclose(y_cur[:, 0], direct_c, atol=1e-12)
    with pytest.raises(ValueError, match="one row per sample"):
        sur.predict_trajectory(u, Cn[:-1])


def test_kernel_surrogate_loo_with_validation_module():
    C, K = _conditions_and_kernels(n_cond=10)
    res = KernelSurrogate(regressor=LinearRegression()).fit(C, K).loo()
    assert isinstance(res, KernelLOOResult) and res.method == "refit"
    assert res.predictions.shape == (10, 40, 1, 1)
    assert res.median_relative_error < 1e-10  # exact model: LOO is exact too
    # a constant model cannot follow the gain: LOO error is clearly nonzero
    from sklearn.dummy import DummyRegressor

    res2 = KernelSurrogate(regressor=DummyRegressor()).fit(C, K).loo()
    assert res2.median_relative_error > 0.05


def test_kernel_surrogate_default_kriging():
    C, K = _conditions_and_kernels(n_cond=12, L=10)
    sur = KernelSurrogate().fit(C, K)
    pred = sur.predict_kernels(C[:3])
    np.testing.assert_allclose(pred[:, :, 0, 0], K[:3], rtol=1e-3, atol=1e-3)


def test_edv_tail_fit_on_records_cut_mid_motion():
    """EDV with imputed tail and warm-up beats the zero tail on segments of a long record."""
    L, n, n_man = 3, 16, 40
    h1, h2 = random_kernels(L, 1, 1)
    sim = volterra_truth(h1, h2)
    long_u = RNG.standard_normal((n * n_man + 10, 1))
    long_y = sim(long_u)
    U = [long_u[10 + i * n : 10 + (i + 1) * n] for i in range(n_man)]
    Y = [long_y[10 + i * n : 10 + (i + 1) * n] for i in range(n_man)]
    u_test = RNG.standard_normal((200, 1))
    y_test = sim(u_test)
    err = {}
    for tail in ("zero", "fit"):
        # free run of a long record: the causal part of the kernels (see `causal`)
        ed = EffectiveDynamics(
            order=2, tail=tail, warmup=L if tail == "fit" else 0, n_iter=40, offset=None
        ).fit(U, Y)
        err[tail] = np.linalg.norm(ed.predict(u_test) - y_test) / np.linalg.norm(y_test)
    assert err["fit"] < err["zero"] / 5
    with pytest.raises(ValueError, match="`warmup` > 0 needs tail='fit'"):
        EffectiveDynamics(order=2, warmup=2, tail="zero").fit(U, Y)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IdentifiabilityWarning")  # short records
@pytest.mark.parametrize("n_man, ridge", [(30, 0.0), (8, 1e-3)])
def test_tail_fit_operator_cache_matches_recomputation(monkeypatch, n_man, ridge):
    import romkit.dynamics._perbin as perbin

    sim = volterra_truth(*random_kernels(3, 1, 1))
    U = [RNG.standard_normal((10, 1)) for _ in range(n_man)]
    Y = [sim(u) for u in U]
    model = EffectiveDynamics(order=2, tail="fit", n_iter=4, ridge=ridge)
    cached = clone(model).fit(U, Y)
    monkeypatch.setattr(perbin, "CHUNK_BYTES", 1)  # no room for caches: recompute each pass
    fresh = clone(model).fit(U, Y)
    assert cached.solver_ == fresh.solver_ == ("primal" if ridge == 0 else "dual")
    np.testing.assert_allclose(cached.kernel2_, fresh.kernel2_, atol=1e-9)
    assert len(cached.tail_change_) == 3


def test_quadratic_response_fft_matches_direct_double_sum():
    from romkit.dynamics._signals import quadratic_response, quadratic_response_direct

    _, h2 = random_kernels(7, 2, 3)
    for n in (5, 40):  # shorter and longer than the kernel memory
        x = RNG.standard_normal((n, 3))
        np.testing.assert_allclose(
            quadratic_response(h2, x, chunk=4), quadratic_response_direct(h2, x), atol=1e-12
        )


def test_all_models_follow_the_estimator_contract():
    models = [
        StepResponseModel(
            np.ones(4), dt=0.5, y0=[2.0], input_ref="initial", kind="impulse", method="direct"
        ),
        NonlinearCorrection(delta=0.1),
        TimeVolterra(np.ones(3), np.eye(3), dt=0.2, y0=[1.0], input_ref=[0.5]),
        EffectiveDynamics(
            order=2,
            kernel="step",
            ridge=1e-3,
            n_freq=4,
            memory=6,
            tail="fit",
            input_ref=[1.0],
            dt=0.1,
            n_iter=7,
            warmup=2,
            causal=True,
        ),
        KernelSurrogate(regressor=LinearRegression(), kind="impulse", dt=0.3),
        RegularizedVolterra(order=2, memory=7, memory2=3, prior="dc", dt=0.2),
    ]
    for m in models:
        c = clone(m)
        assert type(c) is type(m) and c.get_params().keys() == m.get_params().keys()
        # every non-default hyperparameter survives get_params / clone
        for key, val in m.get_params(deep=False).items():
            got = c.get_params(deep=False)[key]
            if hasattr(val, "get_params"):
                assert type(got) is type(val) and got.get_params() == val.get_params()
            else:
                np.testing.assert_array_equal(got, val, err_msg=f"{type(m).__name__}.{key}")
    U = [RNG.standard_normal((8, 1)) + 3.0 for _ in range(12)]
    Y = [np.convolve(u[:, 0] - 3.0, [1.0, 0.5])[:8, None] for u in U]
    ed = EffectiveDynamics(order=1, tail="fit", input_ref=[3.0], n_iter=300)
    assert ed.fit(U, Y) is ed and not hasattr(EffectiveDynamics(), "kernel1_")
    u = RNG.standard_normal((30, 1)) + 3.0
    np.testing.assert_allclose(
        ed.predict(u)[:, 0], np.convolve(u[:, 0] - 3.0, [1.0, 0.5])[:30], atol=1e-9
    )


# ------------------------------------------- predict (time) == predict_frequency (regression)
def cubic_oscillator(U, dt=0.02, substeps=10, omega=2 * np.pi, zeta=0.05, k3=4.0):
    """Hardening (Duffing) oscillator x'' + 2 zeta omega x' + omega^2 x + k3 x^3 = u, from rest.

    Semi-implicit Euler on ``substeps`` sub-steps per sample (input held); ``U`` is
    ``(n_maneuvers, n_steps)``, returns the displacement sampled like ``U``.
    """
    U = np.asarray(U, float)
    h = dt / substeps
    x = np.zeros(U.shape[0])
    v = np.zeros(U.shape[0])
    out = np.empty_like(U)
    for t in range(U.shape[1]):
        for _ in range(substeps):
            v += h * (U[:, t] - 2 * zeta * omega * v - omega**2 * x - k3 * x**3)
            x += h * v
        out[:, t] = x
    return out


def drifting_multisines(n_man, n, amplitude=20.0):
    t = np.arange(n) / n
    f = np.arange(1, 7)
    phase = RNG.uniform(0, 2 * np.pi, (n_man, 1, f.size))
    ms = np.cos(2 * np.pi * f * t[None, :, None] + phase).sum(axis=2) / np.sqrt(f.size)
    drift = RNG.uniform(-1, 1, (n_man, 1)) * t
    return amplitude * (ms + drift)  # nonzero at the record's end: not at rest


@pytest.mark.parametrize("tail", ["mirror", "zero"])
def test_ed_time_prediction_equals_frequency_product_on_nonlinear_system(tail):
    """Regression: predict used only the causal half of the identified circular kernel.

    On records that do not end at rest, and on a nonlinear system, the per-bin
    least-squares kernel has a large negative-lag (acausal) part; dropping it
    made predict differ from predict_frequency by tens of percent.
    """
    n = 48
    U = drifting_multisines(30, n)
    Y = cubic_oscillator(U)
    ed = EffectiveDynamics(order=1, kernel="step", tail=tail, causal=False)
    ed.fit(U[:, :, None], Y[:, :, None])
    assert ed.acausal_fraction_ > 1e-3  # the acausal part is not negligible here
    u_test = drifting_multisines(3, n)
    ptp = np.ptp(cubic_oscillator(u_test))
    for u in u_test:
        np.testing.assert_allclose(ed.predict(u), ed.predict_frequency(u), rtol=0, atol=1e-10 * ptp)
    # shorter input: the same model with the input taken zero after its end
    short = u_test[0, :30]
    padded = np.r_[short, np.zeros(n - 30)]
    np.testing.assert_allclose(
        ed.predict(short), ed.predict_frequency(padded)[:30], rtol=0, atol=1e-10 * ptp
    )
    assert ed.kernel1_two_sided_.shape == (2 * n - 1, 1, 1)
    np.testing.assert_array_equal(ed.lags_, np.arange(-(n - 1), n))
    ed.set_params(causal="yes")
    with pytest.raises(ValueError, match="`causal` must be True or False"):
        ed.predict(short)


def test_edv_time_prediction_bounded_and_equal_to_frequency_product():
    """Regression: order=2, tail='fit' predict diverged (causal quadrant of h2 only)."""
    n = 32
    U = drifting_multisines(60, n)
    Y = cubic_oscillator(U)
    ed = EffectiveDynamics(
        order=2, kernel="step", tail="fit", n_iter=10, ridge=1e-12, causal=False, holdout=None
    )
    ed.fit(U[:, :, None], Y[:, :, None])
    u_test = drifting_multisines(3, n)
    y_test = cubic_oscillator(u_test)
    ptp = np.ptp(y_test)
    for u, y in zip(u_test, y_test):
        yt, yf = ed.predict(u)[:, 0], ed.predict_frequency(u)[:, 0]
        np.testing.assert_allclose(yt, yf, rtol=0, atol=1e-8 * ptp)
        assert np.abs(yt - y).max() < 0.5 * ptp  # bounded, and a usable prediction


def test_steady_model_output_is_validated_not_propagated_as_nan():
    rng = np.random.default_rng(7)
    n = 24
    U = [rng.standard_normal((n, 1)) for _ in range(4)]
    Y = [np.convolve(u[:, 0], [0.5, 0.3])[:n, None] for u in U]
    u = 0.3 * rng.uniform(-1, 1, (n, 1))

    def nan_steady(s):
        return np.where(s > 1.0, np.nan, 0.9 * s)

    for method in ("predict", "predict_frequency"):
        ed = EffectiveDynamics(steady_model=nan_steady).fit(U, Y)
        with pytest.raises(ValueError, match="`steady_model` returned .* NaN or infinite"):
            getattr(ed, method)(np.full((n, 1), 2.0))
        # wrong number of outputs is an error on both paths (was broadcast on the padded one)
        ed3 = EffectiveDynamics(steady_model=lambda s: np.zeros((len(s), 3))).fit(U, Y)
        with pytest.raises(ValueError, match="must return 1 output"):
            getattr(ed3, method)(u)
    lin = StepResponseModel(np.ones(5)).fit()
    ncf = NonlinearCorrection(lin, nan_steady).fit()
    with pytest.raises(ValueError, match="`steady_model` returned .* NaN or infinite"):
        ncf.predict(np.full((n, 1), 2.0))
    # finite steady states still pass through unchanged
    np.testing.assert_allclose(ncf.steady_nonlinear(u)[:, 0], 0.9 * u[:, 0])


@pytest.mark.parametrize(
    ("param", "value"),
    [
        ("memory", "a"),
        ("memory", 0),
        ("n_freq", "a"),
        ("n_freq", -1),
        ("n_iter", "x"),
        ("n_iter", 0),
        ("warmup", None),
        ("warmup", 2.5),
        ("warmup", 24),
    ],
)
def test_effective_dynamics_integer_parameters_name_the_argument(param, value):
    rng = np.random.default_rng(8)
    U = [rng.standard_normal((24, 1)) for _ in range(3)]
    Y = [2.0 * u for u in U]
    kw = {"tail": "fit", param: value}
    with pytest.raises(ValueError, match=f"`{param}` (parameter of EffectiveDynamics )?must be"):
        EffectiveDynamics(**kw).fit(U, Y)


def test_reference_and_step_size_lengths_are_checked_by_name():
    rng = np.random.default_rng(9)
    U = [rng.standard_normal((20, 1)) for _ in range(4)]
    Y = [2.0 * u for u in U]
    with pytest.raises(ValueError, match=r"`input_ref` must be a scalar or have 1 value"):
        EffectiveDynamics(input_ref=[1.0, 2.0]).fit(U, Y)
    with pytest.raises(ValueError, match=r"`input_ref` must be None or an array"):
        EffectiveDynamics(input_ref="initial").fit(U, Y)
    with pytest.raises(ValueError, match=r"`input_ref` must be None or an array"):
        TimeVolterra(np.ones(3), input_ref="initial").fit()
    with pytest.raises(ValueError, match=r"`step_sizes` must be a scalar or have 2 value"):
        StepResponseModel.from_simulator(lambda u: u, [0.0, 0.0], [1.0, 2.0, 3.0], 10, 0.1)
    # a scalar reference is broadcast to every input
    ed = EffectiveDynamics(input_ref=0.5, tail="zero").fit([u + 0.5 for u in U], Y)
    np.testing.assert_allclose(ed.predict(U[0] + 0.5), Y[0], atol=1e-9)


def _maneuvers(simulate, amplitude, n_maneuvers, rng, n=128, active=64):
    """Maneuvers from rest: random input for ``active`` samples, then rest until the end."""
    U, Y = [], []
    for _ in range(n_maneuvers):
        u = np.zeros((n, 1))
        u[:active, 0] = amplitude * rng.standard_normal(active)
        U.append(u)
        Y.append(simulate(u) + 0.01 * rng.standard_normal((n, 1)))
    return U, Y


def _duffing(u, dt=0.1, c=0.5, k3=1.0):
    """``x'' + c x' + x + k3 x^3 = u`` from rest, RK4 with the input held over a sample."""
    x = v = 0.0
    out = np.empty(len(u))
    for i, F in enumerate(np.asarray(u, float).reshape(-1)):
        out[i] = x
        for _ in range(4):
            h = dt / 4

            def f(x_, v_, F_=F):
                return v_, F_ - c * v_ - x_ - k3 * x_**3

            a1, b1 = f(x, v)
            a2, b2 = f(x + h / 2 * a1, v + h / 2 * b1)
            a3, b3 = f(x + h / 2 * a2, v + h / 2 * b2)
            a4, b4 = f(x + h * a3, v + h * b3)
            x += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            v += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
    return out[:, None]


def test_effective_dynamics_order_warning_from_its_own_holdout():
    from romkit.datasets._core import _wh_simulate
    from romkit.dynamics import OrderWarning

    rng = np.random.default_rng(4)
    kw = dict(order=2, tail="zero", ridge=1e-6, n_freq=12)
    # a cubic spring in a feedback loop: no quadratic kernel carries it
    U, Y = _maneuvers(_duffing, 3.0, 300, rng)
    with pytest.warns(OrderWarning, match=r"order 2 does not predict the 60 held-out maneuvers"):
        m = EffectiveDynamics(**kw).fit(U, Y)
    r = m.holdout_rmse_
    assert r["order2"] >= r["order1"] > 0
    # on fresh maneuvers order 2 is no better either (what the warning is for)
    Ut, Yt = _maneuvers(_duffing, 3.0, 40, rng)
    m1 = EffectiveDynamics(**{**kw, "order": 1}).fit(U, Y)
    assert m1.holdout_rmse_ is None
    assert m.rmse(Ut, Yt) >= 0.98 * m1.rmse(Ut, Yt)

    # a quadratic between two filters: order 2 helps, no warning
    U, Y = _maneuvers(lambda u: _wh_simulate(u, 0.5), 1.0, 300, rng)
    with warnings.catch_warnings():
        warnings.simplefilter("error", OrderWarning)
        wh = EffectiveDynamics(**kw).fit(U, Y)
    assert wh.holdout_rmse_["order2"] < 0.9 * wh.holdout_rmse_["order1"]
    # the check can be switched off and the fitted model does not depend on it
    off = EffectiveDynamics(**kw, holdout=None).fit(U, Y)
    assert off.holdout_rmse_ is None
    np.testing.assert_array_equal(off.kernel2_, wh.kernel2_)
    # fewer maneuvers than the hold-out step: nothing to hold out, no check
    with pytest.warns(IdentifiabilityWarning):  # 4 maneuvers, 14 unknowns per bin
        few = EffectiveDynamics(**{**kw, "ridge": 1e-3}).fit(U[:4], Y[:4])
    assert few.holdout_rmse_ is None
    with pytest.raises(ValueError, match="holdout"):
        EffectiveDynamics(order=2, holdout=1.5).fit(U, Y)

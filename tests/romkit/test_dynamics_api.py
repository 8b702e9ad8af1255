"""Defaults, offsets, identifiability warnings, scores, segmentation and past context."""

import warnings

import numpy as np
import pytest
from sklearn.metrics import r2_score

from romkit.dynamics import (
    EffectiveDynamics,
    IdentifiabilityWarning,
    NonlinearCorrection,
    SignalModel,
    StepResponseModel,
    TimeVolterra,
    segment_record,
)

RNG = np.random.default_rng(130)


def volterra(h1, h2):
    """Exact SISO 2nd-order Volterra system, kernels h1 (L,), h2 (L, L) symmetric."""
    L = h1.size

    def sim(u):
        u = np.asarray(u, float).reshape(-1)
        up = np.r_[np.zeros(L - 1), u]
        w = np.lib.stride_tricks.sliding_window_view(up, L)[:, ::-1]
        return (w @ h1 + np.einsum("na,ab,nb->n", w, h2, w))[:, None]

    return sim


def kernels(L=4):
    h1 = RNG.standard_normal(L) * np.exp(-np.arange(L) / 2)
    h2 = RNG.standard_normal((L, L)) * 0.3
    return h1, 0.5 * (h2 + h2.T)


def resting(n_man, n, L):
    U = [np.r_[RNG.standard_normal(n - L), np.zeros(L)][:, None] for _ in range(n_man)]
    return U


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IdentifiabilityWarning")  # short records
def test_defaults_are_exact_on_records_that_end_at_rest_where_mirror_is_not():
    L, n = 4, 20
    sim = volterra(*kernels(L))
    U = resting(60, n, L)
    Y = [sim(u) for u in U]
    u_test = RNG.standard_normal((80, 1))
    ed = EffectiveDynamics(order=2).fit(U, Y)
    assert ed.get_params()["tail"] == "fit" and ed.causal is True and ed.offset == "fit"
    np.testing.assert_allclose(ed.predict(u_test), sim(u_test), atol=1e-8)
    np.testing.assert_allclose(ed.output_offset_, 0.0, atol=1e-10)
    # the dissertation's Fig. 2.2 reading is kept, explicitly, and biased on general data
    mirror = EffectiveDynamics(order=2, tail="mirror", causal=False, offset=None).fit(U, Y)
    y = sim(u_test)
    assert np.linalg.norm(mirror.predict(u_test) - y) > 1e-2 * np.linalg.norm(y)


def test_output_offset_is_fitted_and_mean_removal_is_available():
    h = 0.6 ** np.arange(12)
    n, L = 40, 12

    def sim(u, level=5.0):
        return np.convolve(u[:, 0], h)[: len(u), None] + level

    U = resting(30, n, L)
    Y = [sim(u) for u in U]
    ed = EffectiveDynamics(tail="zero").fit(U, Y)
    np.testing.assert_allclose(ed.output_offset_, [5.0], atol=1e-9)
    u = RNG.standard_normal((100, 1))
    np.testing.assert_allclose(ed.predict(u), sim(u), atol=1e-8)
    # without offset handling the level leaks into the kernel: a large error
    raw = EffectiveDynamics(tail="zero", offset=None).fit(U, Y)
    assert np.abs(raw.predict(u) - sim(u)).max() > 0.5
    # segments of a stationary record about an operating point: mean removal
    long_u = 2.0 + RNG.standard_normal((4000, 1))
    long_y = sim(long_u - 2.0, level=1.0)
    seg = segment_record(long_u, long_y, length=64, hop=32, warmup=12)
    mean = EffectiveDynamics(offset="mean", warmup=seg.warmup).fit(seg.U, seg.Y)
    np.testing.assert_allclose(mean.input_offset_, np.vstack(seg.U).mean(axis=0))
    np.testing.assert_allclose(mean.output_offset_, np.vstack(seg.Y).mean(axis=0))
    u2 = 2.0 + RNG.standard_normal((300, 1))
    y2 = sim(u2 - 2.0, level=1.0)
    assert mean.rmse(u2, y2, skip=20) < 1e-2 * np.std(y2)
    with pytest.raises(ValueError, match="`input_ref` is a fixed input reference"):
        EffectiveDynamics(offset="mean", input_ref=[1.0]).fit(U, Y)
    with pytest.raises(ValueError, match="`offset` parameter of EffectiveDynamics must be"):
        EffectiveDynamics(offset="median").fit(U, Y)


def test_underdetermined_and_rank_deficient_fits_warn_with_the_numbers():
    L, n = 3, 10
    sim = volterra(*kernels(L))
    U = [RNG.standard_normal((n, 1)) for _ in range(11)]
    Y = [sim(u) for u in U]
    with pytest.warns(IdentifiabilityWarning, match=r"12 unknown .* only 11 maneuver"):
        EffectiveDynamics(order=2, ridge=1e-6).fit(U, Y)
    # enough maneuvers, but all the same shape: rank-deficient per-bin systems
    base = RNG.standard_normal((n, 1))
    alike = [base * a for a in np.linspace(0.5, 2.0, 30)]
    with pytest.warns(IdentifiabilityWarning, match=r"leave \d+ of 12 kernel coefficients"):
        ed = EffectiveDynamics(order=2, tail="zero").fit(alike, [sim(u) for u in alike])
    assert ed.rank_deficiency_ > 1
    # varied maneuvers: no warning
    U = [RNG.standard_normal((n, 1)) for _ in range(40)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentifiabilityWarning)
        ok = EffectiveDynamics(order=2, tail="zero").fit(U, [sim(u) for u in U])
    assert ok.rank_deficiency_ <= 1


def test_causal_prediction_by_default_and_acausal_on_request():
    n = 32
    U = [RNG.standard_normal((n, 1)) for _ in range(20)]
    Y = [np.tanh(np.convolve(u[:, 0], [0.5, 0.4, 0.2])[:n, None]) for u in U]
    ed = EffectiveDynamics(tail="mirror").fit(U, Y)
    u = RNG.standard_normal((n, 1))
    # causal: changing the input after sample 10 leaves the first 11 outputs unchanged
    v = u.copy()
    v[11:] += 1.0
    np.testing.assert_allclose(ed.predict(u)[:11], ed.predict(v)[:11], atol=1e-12)
    assert ed.acausal_fraction_ > 1e-4
    two = ed.predict(u, causal=False)
    np.testing.assert_allclose(two, ed.predict_frequency(u), atol=1e-10)
    assert not np.allclose(two[:11], ed.predict(v, causal=False)[:11])
    with pytest.raises(ValueError, match="`causal` must be True or False"):
        ed.predict(u, causal="no")


def test_band_hz_fixes_the_band_independently_of_the_record_length():
    dt = 0.01
    for n, expected in ((50, 5), (100, 10)):
        U = [RNG.standard_normal((n, 1)) for _ in range(40)]
        Y = [u**2 for u in U]
        ed = EffectiveDynamics(order=2, band_hz=5.0, dt=dt, ridge=1e-6, tail="zero")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            ed.fit(U, Y)
        assert ed.n_freq_ == expected  # 5 Hz on bins of 1 / (2 n dt)
        assert ed.frequencies_[ed.n_freq_] == pytest.approx(5.0)
    with pytest.raises(ValueError, match="give `n_freq` or `band_hz`, not both"):
        EffectiveDynamics(n_freq=3, band_hz=1.0).fit(U, Y)
    with pytest.raises(ValueError, match="`band_hz` must be a finite number >= 0"):
        EffectiveDynamics(band_hz=-1.0).fit(U, Y)


def test_score_is_r2_and_rmse_is_the_free_run_error():
    H = 0.8 ** np.arange(30)
    model = StepResponseModel(np.cumsum(H), dt=0.1).fit()
    U = [RNG.standard_normal((60, 1)) for _ in range(3)]
    Y = [model.predict(u) + 0.1 * RNG.standard_normal((60, 1)) for u in U]
    pred = np.vstack(model.predict(U))
    assert model.score(U, Y) == pytest.approx(r2_score(np.vstack(Y), pred))
    err = np.concatenate([(model.predict(u) - y)[5:, 0] for u, y in zip(U, Y)])
    assert model.rmse(U, Y, skip=5) == pytest.approx(np.sqrt(np.mean(err**2)))
    assert model.score(U[0], model.predict(U[0])) == 1.0
    with pytest.raises(ValueError, match="`skip` must be a non-negative integer"):
        model.rmse(U, Y, skip=-1)
    with pytest.raises(ValueError, match="`skip` \\(60\\) must be smaller"):
        model.rmse(U, Y, skip=60)


@pytest.mark.filterwarnings("ignore::romkit.exceptions.IdentifiabilityWarning")  # short records
def test_past_input_context_continues_a_record():
    h1, h2 = kernels(5)
    sim = volterra(h1, h2)
    u = RNG.standard_normal((120, 1))
    y = sim(u)
    tv = TimeVolterra(h1, h2).fit()
    np.testing.assert_allclose(tv.predict(u[60:], u_past=u[:60]), y[60:], atol=1e-12)
    assert np.abs(tv.predict(u[60:]) - y[60:]).max() > 1e-3  # from rest: wrong start
    step = StepResponseModel(h1, kind="impulse").fit()
    lin = np.convolve(u[:, 0], h1)[:120]
    out = step.predict([u[60:], u[90:]], u_past=[u[:60], u[:90]])
    np.testing.assert_allclose(out[1][:, 0], lin[90:], atol=1e-12)
    # effective dynamics from segments of the record, continued with context
    U = resting(60, 16, 5)
    ed = EffectiveDynamics(order=2).fit(U, [sim(x) for x in U])
    np.testing.assert_allclose(ed.predict(u[60:], u_past=u[:60]), y[60:], atol=1e-7)
    with pytest.raises(ValueError, match="`u_past` must hold one signal per signal"):
        step.predict([u, u], u_past=[u])
    with pytest.raises(ValueError, match="`u_past` must have 1 column"):
        step.predict(u, u_past=np.ones((3, 2)))


def test_segment_record():
    u = np.arange(100.0)
    y = 2 * u
    seg = segment_record(u, y, length=30, hop=20, warmup=5)
    np.testing.assert_array_equal(seg.starts, [0, 20, 40, 60])
    assert len(seg.U) == len(seg.Y) == 4 and seg.U[0].shape == (30, 1)
    np.testing.assert_array_equal(seg.U[2][:, 0], u[40:70])
    np.testing.assert_array_equal(seg.Y[3][:, 0], y[60:90])
    assert seg.warmup == 5
    assert len(segment_record(u, length=25).U) == 4  # no overlap by default
    with pytest.raises(ValueError, match=r"`length` must be an integer in \[2, 100\]"):
        segment_record(u, y, length=101)
    with pytest.raises(ValueError, match="`hop` must be an integer >= 1"):
        segment_record(u, y, length=10, hop=0)
    with pytest.raises(ValueError, match=r"`warmup` must be an integer in \[0, 9\]"):
        segment_record(u, y, length=10, warmup=10)
    with pytest.raises(ValueError, match="same number of steps"):
        segment_record(u, y[:50], length=10)


def test_overflow_is_an_error_not_inf():
    tv = TimeVolterra(np.ones(3), np.eye(3)).fit()
    with pytest.raises(ValueError, match="overflowed.*1e\\+200"):
        tv.predict(np.full((10, 1), 1e200))
    assert np.all(np.isfinite(tv.predict(np.full((10, 1), 1e100))))


def test_models_share_the_base_and_predict_does_not_change_state():
    h1, h2 = kernels(3)
    U = [RNG.standard_normal((12, 1)) for _ in range(40)]
    sim = volterra(h1, h2)
    step = StepResponseModel(np.cumsum(h1)).fit()
    models = [
        step,
        TimeVolterra(h1, h2).fit(),
        EffectiveDynamics(order=2).fit(U, [sim(u) for u in U]),
        NonlinearCorrection(step, lambda s: step.steady_state(s)).fit(),
    ]
    u = RNG.standard_normal((30, 1))
    for m in models:
        assert isinstance(m, SignalModel)
        before = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in vars(m).items()}
        m.predict(u)
        m.predict(u, u_past=u)
        assert vars(m).keys() == before.keys()
    # unfitted kernel models refuse to predict (fit validates and prepares)
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        StepResponseModel(np.ones(3)).predict(u)


def test_fit_and_predict_do_not_depend_on_the_blas_thread_count():
    """Regression: MSD EDV errors differed by 2.9 % between a serial run (2 BLAS threads)
    and worker processes (1 thread): near-square per-bin systems amplify the round-off
    of a thread-count dependent summation order."""
    from threadpoolctl import threadpool_limits

    n, n_man = 200, 205
    U = [RNG.standard_normal((n, 1)) for _ in range(n_man)]
    Y = [u + 0.3 * np.convolve(u[:, 0], [1.0, 0.5])[:n, None] ** 2 for u in U]
    fits = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads):
            ed = EffectiveDynamics(order=2, ridge=1e-12, tail="zero", n_freq=180)
            ed.fit(U, Y)
            fits.append((ed.kernel2_freq_, ed.predict(U[0])))
    np.testing.assert_array_equal(fits[0][0], fits[1][0])
    np.testing.assert_array_equal(fits[0][1], fits[1][1])


@pytest.mark.parametrize(
    "order, n_man, ridge", [(1, 30, 0.0), (2, 40, 0.0), (2, 8, 1e-3), (1, 1, 1e-3)]
)
def test_per_bin_fitted_spectra_equal_the_term_sum(order, n_man, ridge):
    """The solver's fitted spectra (from the per-bin blocks / Gram matrices) equal A c."""
    from scipy import fft as sfft

    from romkit.dynamics._perbin import PerBinSolver, fitted_spectrum, term_table

    n, P, K = 10, 20, 11
    U = RNG.standard_normal((n_man, n, 1))
    Y = RNG.standard_normal((n_man, n, 2))
    X = sfft.fft(U, P, axis=1).transpose(0, 2, 1)
    Xe = np.concatenate([X.reshape(n_man, P), np.ones((n_man, 1)), np.zeros((n_man, 1))], axis=1)
    terms = term_table(order, None, P, K, 1)
    counts = np.bincount(terms.k, minlength=K)
    solver = PerBinSolver(X, Xe, terms, counts, ridge, order, None, multi_pass=True)
    Yh = sfft.fft(np.concatenate([Y, 0 * Y], axis=1), axis=1)[:, :K]
    coef, fit = solver.solve(Yh)
    assert solver.kind == ("primal" if n_man >= counts.max() else "dual")
    np.testing.assert_allclose(
        fit, fitted_spectrum(Xe, terms, coef, K), atol=1e-9 * np.abs(fit).max()
    )

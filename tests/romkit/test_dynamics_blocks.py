"""Block-structured Hammerstein and Wiener models against systems with known blocks."""

import numpy as np
import pytest
from scipy import signal

from romkit.datasets import make_wiener_hammerstein
from romkit.datasets._core import wiener_hammerstein_kernels
from romkit.dynamics import Hammerstein, RegularizedVolterra, Wiener, WienerHammerstein

M = 30
H = 0.8 ** np.arange(M) * np.cos(0.5 * np.arange(M))


def _record(n, seed):
    rng = np.random.default_rng(seed)
    return rng.standard_normal(n), rng


def test_hammerstein_recovers_its_blocks():
    a = np.array([1.0, 0.3, -0.2])

    def system(u):
        return signal.lfilter(H, [1.0], u + a[1] * u**2 + a[2] * u**3) + 0.5

    u, rng = _record(4000, 1)
    y = system(u) + 0.05 * rng.standard_normal(u.size)
    m = Hammerstein(degree=3, memory=M).fit(u[:, None], y[:, None])
    np.testing.assert_allclose(m.poly_, a, atol=0.01)
    assert np.linalg.norm(m.kernel_[:, 0, 0] - H) / np.linalg.norm(H) < 0.01
    assert m.output_offset_[0] == pytest.approx(0.5, abs=0.02)
    ut, _ = _record(2000, 2)
    assert m.rmse(ut[:, None], system(ut)[:, None], skip=M) < 0.02
    # the refinement is what removes the bias of the rank-one start
    raw = Hammerstein(degree=3, memory=M, refine=False).fit(u[:, None], y[:, None])
    assert raw.rmse(ut[:, None], system(ut)[:, None], skip=M) >= m.rmse(
        ut[:, None], system(ut)[:, None], skip=M
    )


def test_wiener_recovers_its_blocks_and_beats_the_bla():
    c = np.array([0.2, 1.0, 0.0, -0.15])

    def system(u):
        return np.polynomial.polynomial.polyval(signal.lfilter(H, [1.0], u), c)

    u, rng = _record(4000, 3)
    y = system(u) + 0.05 * rng.standard_normal(u.size)
    m = Wiener(degree=3, memory=M).fit(u[:, None], y[:, None])
    np.testing.assert_allclose(m.poly_, c, atol=0.01)
    assert np.linalg.norm(m.kernel_[:, 0, 0] - H) / np.linalg.norm(H) < 0.01
    ut, _ = _record(2000, 4)
    yt = system(ut)[:, None]
    r = m.rmse(ut[:, None], yt, skip=M)
    assert r < 0.02 and r < 0.3 * m.bla_.rmse(ut[:, None], yt, skip=M)


def test_block_models_on_the_wiener_hammerstein_system_and_errors():
    bench = make_wiener_hammerstein(n_train=5000, n_test=2000, noise=0.02, seed=1)
    u, y = bench.train.U[0], bench.train.Y[0]
    ut = bench.tests["test"].U[0]
    lin = bench.score(RegularizedVolterra(memory=49).fit(u, y).predict(ut), "test")
    for model in (Hammerstein(degree=2, memory=49), Wiener(degree=2, memory=49)):
        # neither structure is exact for a filter on both sides, both beat the BLA
        assert bench.score(model.fit(u, y).predict(ut), "test") < 0.9 * lin
    with pytest.raises(ValueError, match="single-input single-output"):
        Wiener(memory=5).fit(np.ones((50, 2)), np.ones((50, 1)))
    with pytest.raises(ValueError, match="`degree` must be an integer >= 1"):
        Hammerstein(degree=0).fit(u, y)
    with pytest.raises(ValueError, match="more than `memory` = 60"):
        Hammerstein(memory=60).fit(u[:40], y[:40])


def test_long_memory_on_a_low_pass_input_stays_well_posed():
    # a band-limited input makes 100 lags of plain least squares ill-conditioned; the TC
    # prior carried through the refinement keeps both models near the truth
    b, a = signal.butter(4, 0.2)
    rng = np.random.default_rng(6)
    u = signal.lfilter(b, a, rng.standard_normal(5200))[200:]
    u = u / u.std()
    ut = signal.lfilter(b, a, rng.standard_normal(2200))[200:]
    ut = ut / ut.std()
    c = np.array([0.0, 1.0, 0.0, -0.15])

    def wiener(x):
        return np.polynomial.polynomial.polyval(signal.lfilter(H, [1.0], x), c)

    def hammerstein(x):
        return signal.lfilter(H, [1.0], x - 0.15 * x**3)

    for model, system in ((Wiener(memory=100), wiener), (Hammerstein(memory=100), hammerstein)):
        y = system(u) + 0.05 * rng.standard_normal(u.size)
        model.fit(u[:, None], y[:, None])
        yt = system(ut)[:, None]
        lin = RegularizedVolterra(memory=100).fit(u[:, None], y[:, None])
        r = model.rmse(ut[:, None], yt, skip=100)
        assert r < 0.05 and r < 0.5 * lin.rmse(ut[:, None], yt, skip=100), type(model).__name__


def test_wiener_hammerstein_recovers_the_known_kernels_at_the_noise_floor():
    # make_wiener_hammerstein: 30-tap FIR, x + 0.5 x^2, 20-tap FIR; kernels known exactly
    bench = make_wiener_hammerstein(n_train=3000, n_test=2000, noise=0.02, seed=3)
    u, y = bench.train.U[0], bench.train.Y[0]
    m = WienerHammerstein(degree=2, memory=(30, 20)).fit(u, y)
    h1, h2 = m.volterra_kernels()
    t1, t2 = wiener_hammerstein_kernels()
    assert h1.shape == t1.shape and h2.shape == t2.shape
    assert np.linalg.norm(h1 - t1) / np.linalg.norm(t1) < 0.01
    assert np.linalg.norm(h2 - t2) / np.linalg.norm(t2) < 0.05
    # the reported gauge: |g1| = 1, largest tap positive, linear coefficient 1
    g1 = m.kernel_in_[:, 0, 0]
    assert np.linalg.norm(g1) == pytest.approx(1.0) and g1[np.argmax(np.abs(g1))] > 0
    assert m.poly_[0] == 1.0 and m.start_ in m.cost_
    # the filters themselves, once scaled like the truth's (gauge-free check)
    from romkit.datasets._core import _wh_filters

    tg1, tg2 = _wh_filters()
    s = np.linalg.norm(tg1)
    assert np.linalg.norm(g1 * s - tg1) / s < 0.02
    assert m.poly_[1] / s == pytest.approx(0.5, rel=0.02)
    # free run on the test record at the noise floor; the one-sided block models are not
    ut = bench.tests["test"].U[0]
    r = bench.score(m.predict(ut), "test")
    assert r < 1.1 * 0.02
    wie = bench.score(Wiener(degree=2, memory=49).fit(u, y).predict(ut), "test")
    assert r < 0.8 * wie
    # a longer memory than the truth's: the extra taps stay near zero, same error
    m2 = WienerHammerstein(degree=2, memory=(36, 24)).fit(u, y)
    assert bench.score(m2.predict(ut), "test") < 1.1 * 0.02


def test_wiener_hammerstein_on_several_records_and_errors():
    rng = np.random.default_rng(8)
    g1 = 0.7 ** np.arange(8)
    g2 = np.array([1.0, -0.5, 0.25])

    def system(u):
        x = np.convolve(u, g1)[: u.size]
        return np.convolve(x - 0.2 * x**3, g2)[: u.size] + 0.1

    U = [rng.standard_normal(600) for _ in range(3)]
    Y = [system(u)[:, None] + 0.01 * rng.standard_normal((600, 1)) for u in U]
    m = WienerHammerstein(degree=3, memory=(8, 3)).fit([u[:, None] for u in U], Y)
    ut = rng.standard_normal(800)
    assert m.rmse(ut[:, None], system(ut)[:, None], skip=10) < 0.01
    assert m.output_offset_[0] == pytest.approx(0.1, abs=0.01)
    raw = WienerHammerstein(degree=3, memory=(8, 3), refine=False).fit([u[:, None] for u in U], Y)
    assert raw.rmse(ut[:, None], system(ut)[:, None], skip=10) > m.rmse(
        ut[:, None], system(ut)[:, None], skip=10
    )
    with pytest.raises(ValueError, match="`memory` must be an integer >= 1 or a pair"):
        WienerHammerstein(memory=(3, 0)).fit(U[0], Y[0])
    with pytest.raises(ValueError, match="`memory` must be an integer >= 1 or a pair"):
        WienerHammerstein(memory=(3, 2, 1)).fit(U[0], Y[0])
    with pytest.raises(ValueError, match="more than `memory` = 699"):
        WienerHammerstein(memory=350).fit(U[0], Y[0])
    with pytest.raises(ValueError, match="single-input single-output"):
        WienerHammerstein(memory=3).fit(np.ones((50, 2)), np.ones((50, 1)))

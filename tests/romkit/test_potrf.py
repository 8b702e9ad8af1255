"""romkit._gp.potrf_lower: the Cholesky factorization every Kriging model uses.

Above ``POTRF_THREADED_MAX`` rows it is a recursive Cholesky of threaded BLAS-3 calls
whose threaded ``dpotrf``/``dsyrk`` calls stay at or below that order (OpenBLAS's
threaded ``dpotrf``/``dsyrk`` crash the process on large matrices). The tests lower the
threshold so that the recursive path runs on small matrices.
"""

import multiprocessing as mp

import numpy as np
import pytest
from scipy.linalg import lapack

from romkit import LocalKriging, _gp


def _spd(n, seed=0):
    rng = np.random.default_rng(seed)
    B = rng.standard_normal((n, n))
    return np.asfortranarray(B @ B.T / n + 0.5 * np.eye(n))


def _gauss(n, d=3, seed=0, nugget=1e-8):
    X = np.random.default_rng(seed).uniform(-1, 1, (n, d))
    C = np.exp(-2.0 * ((X[:, None] - X[None]) ** 2).sum(-1)) + nugget * np.eye(n)
    return np.asfortranarray(C)


def _orders(monkeypatch):
    """Record the order of every dpotrf/dsyrk call of the recursive path."""
    fns = dict(_gp._raw_lapack())
    seen = {"dpotrf": [], "dsyrk": [], "dgemm": 0, "dtrsm": 0}
    where = {"dpotrf": 1, "dsyrk": 2}  # argument holding the order of the matrix

    def wrap(name, fn):
        def call(*args):
            if name in where:
                seen[name].append(args[where[name]]._obj.value)
            else:
                seen[name] += 1
            return fn(*args)

        return call

    monkeypatch.setitem(_gp._RAW, "fns", {k: wrap(k, f) for k, f in fns.items()})
    return seen


@pytest.mark.parametrize("n", [301, 640, 1000])
def test_recursive_factor_equals_dpotrf(monkeypatch, n):
    assert _gp._raw_lapack() is not None  # scipy exports its BLAS function pointers
    limit = 150
    monkeypatch.setattr(_gp, "POTRF_THREADED_MAX", limit)
    seen = _orders(monkeypatch)
    # a well-conditioned matrix: the factor equals LAPACK's to rounding; an
    # ill-conditioned correlation matrix (Kriging's): its factorization is as exact
    for A, forward in ((_spd(n, seed=n), 1e-12), (_gauss(n, seed=n), 1e-6)):
        ref, info_ref = lapack.dpotrf(A, lower=1, clean=1)
        R = A.copy(order="F")
        L, info = _gp.potrf_lower(R)
        assert info == info_ref == 0
        assert L is R  # in place, no copy
        assert np.all(np.triu(L, 1) == 0.0)
        np.testing.assert_allclose(L, ref, rtol=0, atol=forward)
        backward = np.abs(L @ L.T - A).max()
        assert backward < 1e-15 * n and backward < 4 * max(np.abs(ref @ ref.T - A).max(), 1e-16)
    # every threaded dpotrf / dsyrk call is of order <= the limit, the work is BLAS-3
    assert seen["dpotrf"] and max(seen["dpotrf"]) <= limit and sum(seen["dpotrf"]) == 2 * n
    assert seen["dsyrk"] and max(seen["dsyrk"]) <= limit
    assert seen["dtrsm"] > 0 and seen["dgemm"] > 0  # n > 2 * limit: the update is split


def test_recursive_path_reports_the_failing_minor(monkeypatch):
    monkeypatch.setattr(_gp, "POTRF_THREADED_MAX", 100)
    for bad in (5, 150, 420):
        A = _spd(500, seed=2)
        A[bad, bad] = -1.0
        _, info_ref = lapack.dpotrf(A, lower=1)
        assert _gp.potrf_lower(A.copy(order="F"))[1] == info_ref == bad + 1
    # a C-ordered matrix is copied, not overwritten
    A = np.ascontiguousarray(_spd(400, seed=3))
    before = A.copy()
    L, info = _gp.potrf_lower(A)
    assert info == 0 and L is not A and np.array_equal(A, before)
    np.testing.assert_allclose(L, lapack.dpotrf(before, lower=1, clean=1)[0], atol=1e-12)
    with pytest.raises(ValueError, match="`R` must be a square matrix"):
        _gp.potrf_lower(np.ones((5, 4)))


def test_without_blas_pointers_one_thread_dpotrf(monkeypatch):
    # fallback: one dpotrf call with one BLAS thread
    from threadpoolctl import threadpool_info, threadpool_limits

    monkeypatch.setattr(_gp, "POTRF_THREADED_MAX", 150)
    monkeypatch.setitem(_gp._RAW, "fns", None)
    seen = []
    potrf = _gp.lapack.dpotrf

    def recording(R, **kw):
        blas = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
        seen.append((R.shape[0], max(blas)))
        return potrf(R, **kw)

    monkeypatch.setattr(_gp.lapack, "dpotrf", recording)
    A = _spd(300)
    with threadpool_limits(limits=2, user_api="blas"):
        L, info = _gp.potrf_lower(A.copy(order="F"))
    assert info == 0 and seen == [(300, 1)]
    np.testing.assert_allclose(L @ L.T, A, atol=1e-12)


def test_kriging_models_use_it(monkeypatch):
    # the exact Kriging path (romkit._gp.cholesky) and LocalKriging factorize through it
    monkeypatch.setattr(_gp, "POTRF_THREADED_MAX", 150)
    seen = _orders(monkeypatch)
    X = np.random.default_rng(3).uniform(-2, 2, (300, 3))
    y = np.sin(X).sum(axis=1)
    C = np.exp(-((X[:, None] - X[None]) ** 2).sum(-1))
    L = _gp.cholesky(C, 1e-8)
    np.testing.assert_allclose(L @ L.T, C + 1e-8 * np.eye(300), rtol=0, atol=1e-12)
    assert sum(seen["dpotrf"]) == 300
    LocalKriging(n_fit=100, n_starts=1).fit(X, y)
    assert sum(seen["dpotrf"]) == 600  # the 300-site exact predictor; the subset fit is small


def _factor_in_child(n, queue):
    # a Gaussian correlation matrix of n sites, factorized by potrf_lower with the
    # library's default BLAS threads; the residual on 50 rows
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (n, 5))
    R = np.empty((n, n), order="F")
    for a in range(0, n, 256):
        R[a:, a : a + 256] = np.exp(-0.5 * ((X[a:, None] - X[None, a : a + 256]) ** 2).sum(-1))
    R.flat[:: n + 1] += 1e-6
    rows = rng.choice(n, 50, replace=False)
    A = np.exp(-0.5 * ((X[rows, None] - X[None]) ** 2).sum(-1))
    A[np.arange(50), rows] += 1e-6
    L, info = _gp.potrf_lower(R)
    queue.put((info, float(np.abs(L[rows] @ L.T - A).max())))


@pytest.mark.slow
def test_threaded_factorization_of_16000_rows_does_not_crash():
    # OpenBLAS's threaded dpotrf segfaulted at this size with 2 threads; in a forked child
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_factor_in_child, args=(16000, queue))
    proc.start()
    proc.join()
    assert proc.exitcode == 0
    info, resid = queue.get()
    assert info == 0 and resid < 1e-12

"""Peak memory of an exact Kriging fit and the cost of a quadratic trend.

1. Peak traced memory (``tracemalloc``; numpy reports its buffers to it) of one
   likelihood-and-gradient evaluation as the optimizer runs it, of the final fit at the
   optimum (``Kriging(optimize=False)``, which adds the diagnostics), of ``predict`` with
   ``return_std`` and of ``loo_predict(return_std=True)``, at n = 5000, d = 5, in units
   of one n x n float64 array (8 n^2 bytes). Beside it scikit-learn's
   ``GaussianProcessRegressor.log_marginal_likelihood(eval_gradient=True)`` at the same
   point (its gradient holds an n x n x d array). Then the whole optimized fit (scan,
   L-BFGS-B, final fit) at a smaller n (default 1500). Then ``LocalKriging().fit`` at
   the same n (its exact-predictor path: a subset fit on 1000 samples, then one n x n
   correlation matrix built and factorized in place) and its ``predict(return_std=True)``
   (which refactorizes it).
2. CPU time of one likelihood-and-gradient evaluation with ``poly=2`` (21 trend terms)
   against ``poly=0`` at n = 2000, d = 5 (best of repeats, romkit's BLAS thread choice).

Run:  python benchmarks/bench_kriging_memory.py [--n 5000] [--n-cost 2000] [--no-sklearn]
      [--only-local]
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from romkit import Kriging, LocalKriging, _gp


def data(n, d, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (n, d))
    y = np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])
    Xn = (X - X.mean(0)) / X.std(0, ddof=1)
    return X, y, Xn, ((y - y.mean()) / y.std(ddof=1))[:, None]


def peak(fn, held=None):
    """Peak traced bytes above the start while ``fn()`` runs, and its result.

    With a list ``held``, the bytes still allocated when ``fn()`` returns (above the
    start, its result and everything it keeps alive) are appended to it.
    """
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    out = fn()
    now, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    if held is not None:
        held.append(now - base)
    return top - base, out


def evaluation(Xn, F, Y, theta):
    fit = _gp.fit_at(theta, Xn, F, Y, "gauss", _gp.nugget_ladder(len(Xn), None))
    g = _gp.gradient(fit, theta, Xn, "gauss", overwrite=True)
    return fit.loglik, g


def print_rows(n, d, rows):
    unit = 8.0 * n * n
    print(f"\nPeak traced memory at n = {n}, d = {d} (one n x n array = {unit / 2**20:.0f} MiB):")
    print("| step | peak MiB | n x n arrays |\n|---|---|---|")
    for name, b in rows:
        print(f"| {name} | {b / 2**20:.0f} | {b / unit:.2f} |")


def local(n):
    """Peak of ``LocalKriging().fit`` and of its ``predict(return_std=True)`` at ``n``."""
    d = 5
    X, y, _, _ = data(n, d)
    rows, held = [], []
    b, lk = peak(lambda: LocalKriging().fit(X, y), held)
    rows.append((f"romkit LocalKriging().fit ({lk.fit_indices_.size}-sample subset)", b))
    rows.append(("romkit LocalKriging: held by the fitted model (its factor kept)", held[0]))
    Xt = np.random.default_rng(1).uniform(-2, 2, (2000, d))
    b, _ = peak(lambda: lk.predict(Xt, return_std=True))
    rows.append(("romkit LocalKriging predict(return_std=True), 2000 points (above that)", b))
    print_rows(n, d, rows)


def memory(n, use_sklearn):
    d = 5
    X, y, Xn, Y = data(n, d)
    theta = np.full(d, 0.3)
    F = _gp.trend_matrix(Xn, _gp.trend_powers(0, d))
    rows = []
    b, _ = peak(lambda: evaluation(Xn, F, Y, theta))
    rows.append(("romkit likelihood + gradient (optimizer step)", b))
    km = Kriging(theta0=theta, optimize=False)
    b, _ = peak(lambda: km.fit(X, y))
    rows.append(("romkit final fit (optimize=False)", b))
    Xt = np.random.default_rng(1).uniform(-2, 2, (2000, d))
    b, _ = peak(lambda: km.predict(Xt, return_std=True))
    rows.append(("romkit predict(return_std=True), 2000 points", b))
    b, _ = peak(lambda: km.loo_predict(return_std=True))
    rows.append(("romkit loo_predict(return_std=True)", b))
    if use_sklearn:
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel

        kern = ConstantKernel(1.0) * RBF(np.full(d, 1.0 / np.sqrt(2 * 0.3)))
        gpr = GaussianProcessRegressor(kern, optimizer=None, normalize_y=True).fit(Xn, Y[:, 0])
        b, _ = peak(lambda: gpr.log_marginal_likelihood(gpr.kernel_.theta, eval_gradient=True))
        rows.append(("sklearn log_marginal_likelihood(eval_gradient=True)", b))
    print_rows(n, d, rows)


def full_fit(n):
    """Peak of a whole optimized ``Kriging().fit`` (scan, L-BFGS-B, final fit) at ``n``."""
    d = 5
    X, y, _, _ = data(n, d)
    b, k = peak(lambda: Kriging(n_starts=1).fit(X, y))
    nfev = sum(r.n_evaluations for r in k.optimization_runs_)
    print(
        f"\nWhole optimized Kriging(n_starts=1).fit at n = {n}, d = {d} ({nfev} evaluations): "
        f"peak {b / 2**20:.0f} MiB = {b / (8.0 * n * n):.2f} n x n arrays"
    )


def cost(n, repeats):
    d = 5
    _, _, Xn, Y = data(n, d)
    theta = np.full(d, 0.3)
    out = {}
    for poly in (0, 2):
        F = _gp.trend_matrix(Xn, _gp.trend_powers(poly, d))
        best = np.inf
        with _gp.blas_threads(n):
            for _ in range(repeats):
                t = time.process_time()
                evaluation(Xn, F, Y, theta)
                best = min(best, time.process_time() - t)
        out[poly] = best
    print(f"\nOne likelihood + gradient evaluation at n = {n}, d = {d} (CPU s, best of {repeats}):")
    print("| trend | terms | CPU s |\n|---|---|---|")
    for poly, t in out.items():
        print(f"| poly={poly} | {_gp.n_trend_terms(poly, d)} | {t:.3f} |")
    print(f"poly=2 / poly=0: {out[2] / out[0]:.2f}x")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--n-cost", type=int, default=2000)
    ap.add_argument("--n-full", type=int, default=1500, help="size of the whole optimized fit")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-sklearn", action="store_true")
    ap.add_argument("--only-local", action="store_true", help="the LocalKriging rows only")
    args = ap.parse_args()
    if args.only_local:
        local(args.n)
        return
    memory(args.n, not args.no_sklearn)
    local(args.n)
    full_fit(args.n_full)
    cost(args.n_cost, args.repeats)


if __name__ == "__main__":
    main()

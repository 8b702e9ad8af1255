"""Benchmark romkit.Kriging against SMT KRG and scikit-learn GaussianProcessRegressor.

All three run side by side in one process on the same data (Latin hypercube
training sites, 1000 uniform hold-out points, a smooth sum-of-sines test
function; 200 outputs are smooth ridge functions with decaying amplitude, like
POD modal amplitudes). Quadratic trend for romkit and SMT (sklearn's GPR has
no trend). Prints fit time, hold-out RMSE (of the standardized outputs) and
ratios, then the LOO timing: romkit's closed form against refitting at fixed
theta (the same quantity; timed on a subset of folds and extrapolated) and
against refitting with re-optimized theta (extrapolated from a few folds).

Usage::

    python benchmarks/bench_kriging.py            # full grid (~15-30 min on 2 shared cores)
    python benchmarks/bench_kriging.py --quick    # n = 200 and the n = 500, d = 5 target
    python benchmarks/bench_kriging.py --threads-scan   # default call vs 1 / 2 BLAS threads

Run it without ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` in the environment: the table
times the default call (romkit picks the BLAS threads by problem size), and ``--threads N``
pins all libraries to N threads instead.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np
from scipy.stats import qmc

from romkit import Kriging


def make_data(n, d, m, seed=0, n_test=1000):
    rng = np.random.default_rng(seed)
    X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), [-2.0] * d, [2.0] * d)
    Xt = rng.uniform(-2.0, 2.0, (n_test, d))
    if m == 1:

        def f(Z):
            return (np.sin(1.3 * Z).sum(axis=1) + 0.3 * np.cos(Z[:, 0] * Z[:, -1]))[:, None]

    else:
        W = rng.normal(scale=0.9 / np.sqrt(d), size=(d, m))
        c = rng.uniform(0, 2 * np.pi, m)
        amp = 1.0 / (1.0 + np.arange(m)) ** 0.5

        def f(Z):
            return amp * np.sin(Z @ W + c) + 0.1 * (Z @ W) ** 2 * amp

    return X, f(X), Xt, f(Xt)


def rmse(pred, truth):
    pred = pred.reshape(truth.shape)
    return float(np.sqrt(np.mean(((pred - truth) / truth.std(axis=0)) ** 2)))


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def timed_cpu(fn):
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t, time.process_time() - c


def run_romkit(X, Y, Xt, Yt):
    y = Y[:, 0] if Y.shape[1] == 1 else Y
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model, t, cpu = timed_cpu(lambda: Kriging(poly=2).fit(X, y))
    return model, t, cpu, rmse(model.predict(Xt), Yt)


def run_smt(X, Y, Xt, Yt):
    from smt.surrogate_models import KRG

    def fit():
        sm = KRG(poly="quadratic", corr="squar_exp", print_global=False)
        sm.set_training_values(X, Y)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sm.train()
        return sm

    sm, t = timed(fit)
    return t, rmse(sm.predict_values(Xt), Yt)


def run_sklearn(X, Y, Xt, Yt):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    d = X.shape[1]
    kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(d), (1e-2, 1e3))
    gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=2, random_state=0)
    y = Y[:, 0] if Y.shape[1] == 1 else Y
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, t = timed(lambda: gp.fit(X, y))
    return t, rmse(gp.predict(Xt), Yt)


def threads_scan(sizes=(200, 500, 1000, 2000), d=5, repeats=3):
    """Time ``Kriging(poly=2).fit`` as called by default and pinned to 1 and to all BLAS threads."""
    from threadpoolctl import threadpool_info, threadpool_limits

    n_max = max(i.get("num_threads", 1) for i in threadpool_info() if i["user_api"] == "blas")
    print(f"BLAS threads available: {n_max}")
    print(f"| n | d | default s | 1 thread s | {n_max} threads s | default / best |")
    print("|---" * 6 + "|")
    for n in sizes:
        X, Y, _, _ = make_data(n, d, 1)
        y = Y[:, 0]

        def fit(X=X, y=y):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                Kriging(poly=2).fit(X, y)

        times = {}
        for label in ("default", 1, n_max) * repeats:  # interleaved: load drifts alike
            if label == "default":
                _, t = timed(fit)
            else:
                with threadpool_limits(limits=label, user_api="blas"):
                    _, t = timed(fit)
            times[label] = min(times.get(label, np.inf), t)
            # each timing as it comes: a run cut off by a time limit still reports them
            print(
                f"  n = {n}: {label} {'' if label == 'default' else 'thread(s) '}{t:.2f} s",
                flush=True,
            )
        best = min(times[1], times[n_max])
        print(
            f"| {n} | {d} | {times['default']:.2f} | {times[1]:.2f} | {times[n_max]:.2f} "
            f"| {times['default'] / best:.2f} |",
            flush=True,
        )


def loo_timing(n, d, n_folds_fixed, n_folds_opt):
    X, Y, _, _ = make_data(n, d, 1)
    y = Y[:, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = Kriging(poly=2).fit(X, y)
    loo, t_closed = timed(model.loo_predict)
    kw = dict(poly=2, theta0=model.theta_, optimize=False, nugget=model.nugget_, normalize=False)
    # refitting with normalize=False and the fitted theta (rescaled to raw inputs) is exactly the
    # quantity the closed form computes
    sd = X.std(axis=0, ddof=1)
    kw["theta0"] = model.theta_ / sd**2
    folds = np.linspace(0, n - 1, n_folds_fixed).astype(int)
    t0 = time.perf_counter()
    err = 0.0
    for i in folds:
        keep = np.arange(n) != i
        k = Kriging(**kw).fit(X[keep], y[keep])
        err = max(err, abs(k.predict(X[i : i + 1])[0] - loo[i]))
    t_fixed = (time.perf_counter() - t0) / len(folds) * n
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in folds[:n_folds_opt]:
            keep = np.arange(n) != i
            Kriging(poly=2).fit(X[keep], y[keep])
    t_opt = (time.perf_counter() - t0) / n_folds_opt * n
    return dict(
        n=n,
        d=d,
        closed=t_closed,
        refit_fixed=t_fixed,
        refit_opt=t_opt,
        folds_fixed=len(folds),
        folds_opt=n_folds_opt,
        max_abs_diff=err,
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grid (n=200, plus n=500 d=5 m=1)")
    ap.add_argument(
        "--smt-max-n",
        type=int,
        default=500,
        help="skip SMT KRG above this n (very slow at n=1030); default 500",
    )
    ap.add_argument("--no-sklearn", action="store_true")
    ap.add_argument(
        "--sklearn-max-work",
        type=float,
        default=6e7,
        help="skip sklearn GPR when n^2 m exceeds this: its multi-output gradient "
        "builds an (n, n, m) array (1.7 GB and minutes per fit at n=1030, m=200)",
    )
    ap.add_argument(
        "--threads",
        type=int,
        default=0,
        help="pin the BLAS threads of all three libraries (0, the default: each library's "
        "own default; romkit then chooses by problem size)",
    )
    ap.add_argument(
        "--threads-scan",
        action="store_true",
        help="only time the default call against 1 and all BLAS threads (n = 200 .. 2000)",
    )
    ap.add_argument("--sizes", type=int, nargs="*", default=[200, 500, 1000, 2000])
    ap.add_argument("--repeats", type=int, default=3, help="--threads-scan: best of N")
    args = ap.parse_args(argv)
    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}")
    if args.threads_scan:
        threads_scan(sizes=args.sizes, repeats=args.repeats)
        return
    if args.threads > 0:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=args.threads)
    print(f"BLAS threads: {args.threads or 'default'}\n")

    if args.quick:
        grid = [(200, 5, 1), (200, 9, 1), (200, 5, 200), (500, 5, 1)]
    else:
        grid = [(n, d, m) for n in (200, 500, 1030) for d in (5, 9) for m in (1, 200)]

    print(
        "| n | d | m | romkit fit s (CPU s) | romkit RMSE | SMT fit s | SMT RMSE "
        "| SMT/romkit time | romkit/SMT RMSE | sklearn fit s | sklearn RMSE "
        "| sklearn/romkit time |"
    )
    print("|---" * 13 + "|")
    for n, d, m in grid:
        X, Y, Xt, Yt = make_data(n, d, m)
        _, t_r, c_r, e_r = run_romkit(X, Y, Xt, Yt)
        if n <= args.smt_max_n:
            t_s, e_s = run_smt(X, Y, Xt, Yt)
            smt_cols = f"{t_s:.2f} | {e_s:.4f} | {t_s / t_r:.1f}x | {e_r / e_s:.3f}"
        else:
            smt_cols = "skipped | - | - | -"
        if args.no_sklearn or n * n * m > args.sklearn_max_work:
            sk_cols = "skipped | - | -"
        else:
            t_k, e_k = run_sklearn(X, Y, Xt, Yt)
            sk_cols = f"{t_k:.2f} | {e_k:.4f} | {t_k / t_r:.1f}x"
        print(
            f"| {n} | {d} | {m} | {t_r:.2f} ({c_r:.2f}) | {e_r:.4f} | {smt_cols} | {sk_cols} |",
            flush=True,
        )

    print()
    print(
        "| n | d | closed-form LOO s | refit fixed theta s (extrap.) | ratio "
        "| refit re-optimized s (extrap.) | ratio | max abs diff |"
    )
    print("|---" * 8 + "|")
    for n, d in [(500, 5)] if args.quick else [(200, 5), (500, 5), (1030, 9)]:
        r = loo_timing(n, d, n_folds_fixed=50, n_folds_opt=3)
        print(
            f"| {n} | {d} | {r['closed']:.4f} | {r['refit_fixed']:.2f} ({r['folds_fixed']} "
            f"folds) | {r['refit_fixed'] / r['closed']:.0f}x | {r['refit_opt']:.1f} "
            f"({r['folds_opt']} folds) | {r['refit_opt'] / r['closed']:.0f}x "
            f"| {r['max_abs_diff']:.2e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()

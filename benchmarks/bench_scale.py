"""Kriging past a few thousand samples: romkit.LocalKriging vs the exact fit vs SMT SGP.

One run, one process, the same data: the smooth 5-D sum of sines of ``bench_kriging.py``
(``sum_k sin(1.3 x_k) + 0.3 cos(x1 x5)`` on [-2, 2]^5, a Latin hypercube of n sites,
1000 uniform hold-out points), constant trend. Models:

* ``romkit.Kriging()``, the exact fit (maximum likelihood), up to ``--exact-max-n``
  samples;
* the exact Kriging predictor of all n samples at ``LocalKriging``'s hyperparameters (one
  factorization, no optimization), up to ``--exact-fixed-max-n``: it separates the error
  of the neighbourhoods from that of the subset's theta where the exact maximum-likelihood
  fit is too slow to run;
* ``romkit.LocalKriging()`` at its defaults (hyperparameters from an exact fit on 1000
  random samples, neighbourhoods of 1500 sites);
* SMT ``SGP`` (inducing points, noise estimated; the inducing-point family): FITC with
  its default number of inducing points (10, ``inducing_method="random"``), and FITC and
  VFE with ``--n-inducing`` random inducing points, up to ``--sgp-max-n`` samples.

Error: hold-out RMSE divided by the standard deviation of the function there. Fit and
predict times (1000 points, mean only) in seconds, the fit's CPU time (all threads of the
process; robust to a shared machine's load) and the load average.

Run:  python benchmarks/bench_scale.py [--sizes 2000 5000 20000] [--exact-max-n 2000]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np
from scipy.stats import qmc

from romkit import Kriging, LocalKriging


def sines(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


def data(n, d=5, seed=0):
    X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), [-2.0] * d, [2.0] * d)
    Xt = np.random.default_rng(1).uniform(-2.0, 2.0, (1000, d))
    return X, sines(X), Xt, sines(Xt)


def fit_sgp(X, y, n_inducing=None, method="FITC"):
    from smt.surrogate_models import SGP

    kw = {} if n_inducing is None else {"n_inducing": n_inducing}
    sm = SGP(method=method, inducing_method="random", seed=0, print_global=False, **kw)
    sm.set_training_values(X, y[:, None])
    sm.set_inducing_inputs()
    sm.train()
    return lambda Z: sm.predict_values(Z)[:, 0]


def timed(fn):
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t, time.process_time() - c


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[2000, 5000, 20000])
    ap.add_argument("--exact-max-n", type=int, default=2000)
    ap.add_argument("--exact-fixed-max-n", type=int, default=5000)
    ap.add_argument("--sgp-max-n", type=int, default=20000)
    ap.add_argument("--n-inducing", type=int, default=200)
    args = ap.parse_args(argv)
    import smt

    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}")
    print(
        "\n| n | model | rel. RMSE | fit s | fit CPU s | predict s | RMSE / exact | load |\n"
        "|---|---|---|---|---|---|---|---|",
        flush=True,
    )
    for n in args.sizes:
        X, y, Xt, yt = data(n)
        models = {}
        if n <= args.exact_max_n:
            models["romkit Kriging (exact)"] = lambda X=X, y=y: Kriging().fit(X, y).predict
        local = {}

        def fit_local(X=X, y=y, local=local):
            local["model"] = LocalKriging().fit(X, y)
            return local["model"].predict

        models["romkit LocalKriging"] = fit_local
        if n <= args.exact_fixed_max_n:

            def fit_fixed(X=X, y=y, local=local):
                theta = local["model"].theta_
                return Kriging(theta0=theta, optimize=False).fit(X, y).predict

            models["romkit Kriging (exact, LocalKriging's theta)"] = fit_fixed
        if n <= args.sgp_max_n:
            models["SMT SGP FITC, default inducing (10)"] = lambda X=X, y=y: fit_sgp(X, y)
            for method in ("FITC", "VFE"):
                models[f"SMT SGP {method} ({args.n_inducing} inducing)"] = (
                    lambda X=X, y=y, method=method: fit_sgp(X, y, args.n_inducing, method)
                )
        rows = []
        for name, fit in models.items():
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    pred, t_fit, c_fit = timed(fit)
                    p, t_pred, _ = timed(lambda pred=pred, Xt=Xt: pred(Xt))
                err = float(np.sqrt(np.mean((p - yt) ** 2)) / np.std(yt))
            except Exception as exc:  # a failing peer is a result
                print(f"| {n} | {name} | failed: {type(exc).__name__} {str(exc)[:60]} |")
                continue
            rows.append((name, err, t_fit, c_fit, t_pred, os.getloadavg()[0]))
            print(f"  n={n} {name}: RMSE {err:.4g}, fit {t_fit:.1f} s", flush=True)
        # the reference: the exact maximum-likelihood fit, else the exact predictor
        refs = [r[1] for r in rows if r[0].startswith("romkit Kriging (exact")]
        ref = refs[0] if refs else None
        for name, err, t_fit, c_fit, t_pred, load in rows:
            ratio = f"{err / ref:.2f}" if ref else "-"
            print(
                f"| {n} | {name} | {err:.4g} | {t_fit:.1f} | {c_fit:.1f} | {t_pred:.2f} | {ratio} "
                f"| {load:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()

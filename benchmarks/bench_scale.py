"""Kriging past a few thousand samples: romkit.LocalKriging vs the exact fit vs SMT SGP.

One run, the same data: the smooth 5-D sum of sines of ``bench_kriging.py``
(``sum_k sin(1.3 x_k) + 0.3 cos(x1 x5)`` on [-2, 2]^5, a Latin hypercube of n sites,
1000 uniform hold-out points), constant trend. Models:

* ``romkit.Kriging()``, the exact fit (maximum likelihood), up to ``--exact-max-n``
  samples;
* ``romkit.LocalKriging()`` at its defaults (hyperparameters from an exact fit on 1000
  random samples; the exact predictor of all samples up to ``exact_max_n`` = 20,000,
  neighbourhoods of 1500 sites beyond), and with ``--local-variants`` also
  ``LocalKriging(exact_max_n=0)`` (neighbourhoods at every n);
* the exact Kriging predictor of all n samples at ``LocalKriging``'s hyperparameters
  (``Kriging(theta0=..., optimize=False)``: one factorization), up to
  ``--exact-fixed-max-n``: the reference where the maximum-likelihood fit is too slow;
* SMT ``SGP`` (inducing points, noise estimated; the inducing-point family): FITC with
  its default number of inducing points (10, ``inducing_method="random"``), and FITC and
  VFE with ``--n-inducing`` random inducing points, up to ``--sgp-max-n`` samples. With
  ``--sgp-max-evals N`` each SGP fit stops evaluating its likelihood after N
  evaluations (the best point so far is kept; the table says how many it used and
  whether it was capped).

Each model is fitted in a forked child process (the same data, one at a time), so that
its peak resident memory is its own: the "peak RSS" column is the child's maximum
resident set size (it includes the interpreter and libraries, about 0.2 GB). Error:
hold-out RMSE divided by the standard deviation of the function there. Fit and predict
times (1000 points, mean only) in seconds, the fit's CPU time (all threads of the
child; on a loaded machine spinning BLAS threads add to it, so compare it at equal
threading) and the load average at the end of the fit. "RMSE / exact" is against the
exact maximum-likelihood fit where it ran, else the exact predictor at LocalKriging's
hyperparameters.

Run:  python benchmarks/bench_scale.py [--sizes 2000 5000 20000] [--exact-max-n 2000]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import resource
import time
import traceback
import warnings

import numpy as np
from scipy.stats import qmc


def sines(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


def data(n, d=5, seed=0):
    X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), [-2.0] * d, [2.0] * d)
    Xt = np.random.default_rng(1).uniform(-2.0, 2.0, (1000, d))
    return X, sines(X), Xt, sines(Xt)


class _Capped:
    """SGP likelihood with an evaluation budget: past it, only the best point is computed."""

    def __init__(self, sm, max_evals):
        self.f, self.max_evals = sm._reduced_likelihood_function, max_evals
        self.n, self.best, self.best_theta = 0, -np.inf, None
        self.capped = False

    def __call__(self, theta):
        theta = np.asarray(theta, dtype=float)
        if self.max_evals is not None and self.n >= self.max_evals:
            self.capped = True
            if self.best_theta is None or not np.array_equal(theta, self.best_theta):
                return -np.inf, {}  # SMT's own value for a failed evaluation
        value, par = self.f(theta)
        if not self.capped:
            self.n += 1
        if value > self.best:
            self.best, self.best_theta = value, theta.copy()
        return value, par


def fit_sgp(X, y, n_inducing=None, method="FITC", max_evals=None, info=None):
    from smt.surrogate_models import SGP

    kw = {} if n_inducing is None else {"n_inducing": n_inducing}
    sm = SGP(method=method, inducing_method="random", seed=0, print_global=False, **kw)
    sm.set_training_values(X, y[:, None])
    sm.set_inducing_inputs()
    cap = _Capped(sm, max_evals)
    sm._reduced_likelihood_function = cap
    sm.train()
    if info is not None:
        info["evals"] = f"{cap.n}{' (capped)' if cap.capped else ''}"
    return lambda Z: sm.predict_values(Z)[:, 0]


def _child(fit, X, y, Xt, yt, queue):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            info = {}
            t, c = time.perf_counter(), time.process_time()
            pred = fit(X, y, info)
            t_fit, c_fit = time.perf_counter() - t, time.process_time() - c
            load = os.getloadavg()[0]
            t = time.perf_counter()
            p = pred(Xt)
            t_pred = time.perf_counter() - t
        err = float(np.sqrt(np.mean((p - yt) ** 2)) / np.std(yt))
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        res = dict(err=err, t_fit=t_fit, c_fit=c_fit, t_pred=t_pred, load=load, rss=rss)
        queue.put({**res, **info})
    except Exception as exc:  # a failing model is a result
        queue.put(dict(failed=f"{type(exc).__name__} {str(exc)[:80]}", tb=traceback.format_exc()))


def run(fit, X, y, Xt, yt):
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(fit, X, y, Xt, yt, queue))
    proc.start()
    out = queue.get()
    proc.join()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[2000, 5000, 20000])
    ap.add_argument("--exact-max-n", type=int, default=2000)
    ap.add_argument("--exact-fixed-max-n", type=int, default=5000)
    ap.add_argument("--sgp-max-n", type=int, default=20000)
    ap.add_argument("--n-inducing", type=int, default=200)
    ap.add_argument("--sgp-max-evals", type=int, default=None)
    ap.add_argument("--local-variants", action="store_true")
    ap.add_argument("--skip-local", action="store_true", help="SGP rows only (needs no theta)")
    args = ap.parse_args(argv)
    import smt

    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}")
    header = (
        "\n| n | model | rel. RMSE | fit s | fit CPU s | predict s | peak RSS MiB "
        "| RMSE / exact | load |\n|---|---|---|---|---|---|---|---|---|"
    )
    print(header, flush=True)
    for n in args.sizes:
        bench_one(n, args, header)


def bench_one(n, args, header):
    """All models at one design size; prints their rows."""
    from romkit import Kriging, LocalKriging

    X, y, Xt, yt = data(n)
    rows = []

    def add(name, fit):
        res = run(fit, X, y, Xt, yt)
        if "failed" in res:
            print(f"  n={n} {name}: failed: {res['failed']}\n{res['tb']}", flush=True)
        else:
            extra = f", {res['evals']} likelihood evaluations" if "evals" in res else ""
            extra += f", nugget {res['nugget']:.3g}" if "nugget" in res else ""
            print(
                f"  n={n} {name}: RMSE {res['err']:.4g}, fit {res['t_fit']:.1f} s "
                f"(CPU {res['c_fit']:.1f} s){extra}",
                flush=True,
            )
        rows.append((name, res))
        return res

    if n <= args.exact_max_n:
        add("romkit Kriging (exact)", lambda X, y, info: Kriging().fit(X, y).predict)
    theta = None
    if not args.skip_local:

        def fit_local(X, y, info, **kw):
            model = LocalKriging(**kw).fit(X, y)
            info["theta"] = model.theta_
            info["x_std"] = model.kriging_._x_std
            info["hoods"] = len(model.centers_)
            info["nugget"] = float(model.neighbourhood_nuggets_.max())
            return model.predict

        res = add("romkit LocalKriging", fit_local)
        if "theta" in res:
            # the subset's theta, for inputs normalized by the std of all n sites
            theta = res["theta"] * (X.std(axis=0, ddof=1) / res["x_std"]) ** 2
        if args.local_variants and n > 1500:
            add(
                "romkit LocalKriging(exact_max_n=0)",
                lambda X, y, info: fit_local(X, y, info, exact_max_n=0),
            )
    if theta is not None and n <= args.exact_fixed_max_n:
        add(
            "romkit Kriging (exact, LocalKriging's theta)",
            lambda X, y, info: Kriging(theta0=theta, optimize=False).fit(X, y).predict,
        )
    if n <= args.sgp_max_n:
        cap = args.sgp_max_evals
        add(
            "SMT SGP FITC, default inducing (10)",
            lambda X, y, info: fit_sgp(X, y, max_evals=cap, info=info),
        )
        for method in ("FITC", "VFE"):
            add(
                f"SMT SGP {method} ({args.n_inducing} inducing)",
                lambda X, y, info, method=method: fit_sgp(X, y, args.n_inducing, method, cap, info),
            )
    refs = [r.get("err") for name, r in rows if name.startswith("romkit Kriging (exact")]
    refs = [e for e in refs if e is not None]
    ref = refs[0] if refs else None
    print(header, flush=True)
    for name, r in rows:
        if "failed" in r:
            print(f"| {n} | {name} | failed: {r['failed']} |||||||")
            continue
        label = name
        if "hoods" in r:
            label += f" ({r['hoods']} neighbourhood{'s' if r['hoods'] > 1 else ''})"
        if "evals" in r:
            label += f", {r['evals']} evaluations"
        ratio = f"{r['err'] / ref:.2f}" if ref else "-"
        print(
            f"| {n} | {label} | {r['err']:.4g} | {r['t_fit']:.1f} | {r['c_fit']:.1f} "
            f"| {r['t_pred']:.2f} | {r['rss']:.0f} | {ratio} | {r['load']:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()

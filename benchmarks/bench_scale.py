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

With ``--std`` each LocalKriging row also times ``predict(return_std=True)`` of 200
points after the fit (the exact predictor keeps its factor in memory).

``--factorizations`` instead compares ways of computing the Cholesky factor of the
n x n correlation matrix ``LocalKriging`` factorizes (the subset fit's theta and
nugget on the same data, sizes from ``--sizes``), each in a forked child so that a
crash (OpenBLAS's threaded ``dpotrf`` segfaults on large matrices) is a result:
scipy's ``dpotrf`` with one BLAS thread (the reference) and with the library's
threads on either triangle, ``numpy.linalg.cholesky`` (numpy's own OpenBLAS; it
copies), a blocked right-looking Cholesky with diagonal blocks of ``--blocks`` rows
(romkit's ``_gp._potrf_blocked``), a recursive one (halving) and romkit's
``_gp.potrf_lower`` (the blocked one with ``POTRF_BLOCK`` rows). Columns: wall and
CPU seconds (all threads), peak RSS, the largest difference of 200 sampled rows of
the factor from the reference's, the backward error ``max |(L L^T - R)|`` on those
rows, and the load average.

Run:  python benchmarks/bench_scale.py [--sizes 2000 5000 20000] [--exact-max-n 2000]
      python benchmarks/bench_scale.py --factorizations --sizes 12000 16000 20000
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import resource
import time
import traceback
import warnings
from queue import Empty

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
            if "std" in info:
                t, c = time.perf_counter(), time.process_time()
                info["std"](Xt[:200])
                info["std"] = (time.perf_counter() - t, time.process_time() - c)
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
    ap.add_argument("--std", action="store_true", help="time LocalKriging's predict(return_std)")
    ap.add_argument("--factorizations", action="store_true", help="compare Cholesky variants")
    ap.add_argument("--blocks", type=int, nargs="*", default=[2048, 4096])
    ap.add_argument(
        "--variants", nargs="*", default=None, help=f"factorizations to run (of {list(VARIANTS)})"
    )
    args = ap.parse_args(argv)
    if args.factorizations:
        return bench_factorizations(args)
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
            if args.std:
                info["std"] = lambda Z: model.predict(Z, return_std=True)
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
        if isinstance(r.get("std"), tuple):
            print(f"  {label}: predict(return_std=True) of 200 points: "
                  f"{r['std'][0]:.2f} s wall, {r['std'][1]:.2f} s CPU")  # fmt: skip


# --------------------------------------------------------------------------
# Cholesky factorizations of LocalKriging's n x n correlation matrix
# --------------------------------------------------------------------------
def _correlation_problem(n):
    """Sites, theta, nugget and sampled rows of LocalKriging's matrix at n samples."""
    from romkit import Kriging, _gp

    X, y, _, _ = data(n)
    sub = np.sort(np.random.default_rng(0).choice(n, 1000, replace=False))
    km = Kriging(random_state=0).fit(X[sub], y[sub])
    Xn = (X - km._x_mean) / km._x_std
    nugget = max(km.nugget_, _gp.nugget_ladder(n, None)[0])
    rows = np.sort(np.random.default_rng(5).choice(n, 200, replace=False))
    return Xn, km.theta_, nugget, rows


def _matrix(Xn, theta, nugget):
    """The correlation matrix, Fortran order, lower triangle (as LocalKriging builds it)."""
    from romkit import _gp

    n = Xn.shape[0]
    Psi = np.empty((n, n))
    for a in range(0, n, 512):
        Psi[a : a + 512, a:], _ = _gp.correlation(
            Xn[a : a + 512], Xn[a:], theta, "gauss", derivative=False
        )
    R = Psi.T
    R.flat[:: n + 1] += nugget
    return R


def _recursive(R):
    """Recursive Cholesky in place (the variant not kept): factor the leading half,
    ``dtrsm`` the block below it, update the trailing half (romkit's split
    ``dsyrk``/``dgemm``, as in its blocked one), factor it; ``dpotrf`` at or below
    ``POTRF_THREADED_MAX`` rows."""
    import ctypes

    from romkit import _gp

    fns = _gp._raw_lapack()
    n, limit = R.shape[0], _gp.POTRF_THREADED_MAX
    base, ld, ref = R.ctypes.data, ctypes.c_int(n), ctypes.byref
    at = lambda i, j: ctypes.c_void_p(base + 8 * (i + j * n))  # noqa: E731
    num = lambda v: ref(ctypes.c_int(v))  # noqa: E731
    one = ref(ctypes.c_double(1.0))
    info = ctypes.c_int(0)

    def factor(o, k):
        if k <= limit:
            fns["dpotrf"](b"L", num(k), at(o, o), ref(ld), ref(info))
            return o + info.value if info.value else 0
        h = k // 2
        bad = factor(o, h)
        if bad:
            return bad
        fns["dtrsm"](b"R", b"L", b"T", b"N", num(k - h), num(h), one, at(o, o), ref(ld),
                     at(o + h, o), ref(ld))  # fmt: skip
        _update(fns, at, ld, o + h, k - h, o, h, limit)
        return factor(o + h, k - h)

    return R, factor(0, n)


def _update(fns, at, ld, o, m, c, k, limit):
    """A[o:o+m, o:o+m] -= A[o:o+m, c:c+k] A[o:o+m, c:c+k]^T, lower (romkit's split)."""
    import ctypes

    ref = ctypes.byref
    num = lambda v: ref(ctypes.c_int(v))  # noqa: E731
    one, minus = ref(ctypes.c_double(1.0)), ref(ctypes.c_double(-1.0))
    if m <= limit:
        fns["dsyrk"](b"L", b"N", num(m), num(k), minus, at(o, c), ref(ld), one, at(o, o), ref(ld))
        return
    h = m // 2
    _update(fns, at, ld, o, h, c, k, limit)
    fns["dgemm"](b"N", b"T", num(m - h), num(h), num(k), minus, at(o + h, c), ref(ld),
                 at(o, c), ref(ld), one, at(o + h, o), ref(ld))  # fmt: skip
    _update(fns, at, ld, o + h, m - h, c, k, limit)


def _factorize(variant, R):
    from scipy.linalg import lapack
    from threadpoolctl import threadpool_limits

    from romkit import _gp

    if variant == "scipy dpotrf, 1 thread":
        with threadpool_limits(1, user_api="blas"):
            return lapack.dpotrf(R, lower=1, clean=0, overwrite_a=1)
    if variant == "scipy dpotrf lower, threaded":
        return lapack.dpotrf(R, lower=1, clean=0, overwrite_a=1)
    if variant == "scipy dpotrf upper (transposed), threaded":
        # R's lower triangle (Fortran order) is the upper triangle of its C-ordered
        # transpose: copy it into the upper triangle, then factorize that one in place
        n = R.shape[0]
        for a in range(0, n, 1024):
            R[a : a + 1024, a:] = R[a:, a : a + 1024].T
        U, info = lapack.dpotrf(R, lower=0, clean=0, overwrite_a=1)
        return U.T, info
    if variant == "numpy.linalg.cholesky, threaded":
        return np.linalg.cholesky(R), 0
    if variant.startswith("blocked right-looking"):
        nb = int(variant.rsplit(" ", 1)[1])
        return R, _gp._potrf_blocked(R, _gp._raw_lapack(), _gp.POTRF_THREADED_MAX, nb)
    if variant == "recursive halving, threaded":
        return _recursive(R)
    if variant == "romkit potrf_lower (default), threaded":
        return _gp.potrf_lower(R)
    raise ValueError(variant)


VARIANTS = (
    "scipy dpotrf, 1 thread",
    "scipy dpotrf lower, threaded",
    "scipy dpotrf upper (transposed), threaded",
    "numpy.linalg.cholesky, threaded",
    "blocked right-looking, nb",
    "recursive halving, threaded",
    "romkit potrf_lower (default), threaded",
)


def _factor_child(variant, problem, reference, queue):
    from romkit import _gp

    Xn, theta, nugget, rows = problem
    R = _matrix(Xn, theta, nugget)
    t, c = time.perf_counter(), time.process_time()
    L, info = _factorize(variant, R)
    t, c = time.perf_counter() - t, time.process_time() - c
    load = os.getloadavg()[0]
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    n = R.shape[0]
    Lr = np.array(L[rows])
    for i, r in enumerate(rows):  # the rows of the lower factor (upper part not cleaned)
        Lr[i, r + 1 :] = 0.0
    P = np.empty((rows.size, n))
    for a in range(0, n, 2048):
        P[:, a : a + 2048] = Lr @ np.tril(L[a : a + 2048], a).T
    A, _ = _gp.correlation(Xn[rows], Xn, theta, "gauss", derivative=False)
    A[np.arange(rows.size), rows] += nugget
    res = dict(wall=t, cpu=c, info=int(info), rss=rss, load=load, backward=np.abs(P - A).max())
    if reference is not None:
        res["diff"] = float(np.abs(Lr - reference).max())
    else:
        res["rows"] = Lr
    queue.put(res)


def bench_factorizations(args):
    """Time the Cholesky variants on LocalKriging's correlation matrix, in forked children."""
    from threadpoolctl import threadpool_info

    threads = max(i.get("num_threads", 1) for i in threadpool_info() if i["user_api"] == "blas")
    print(f"cpus: {os.cpu_count()}, BLAS threads: {threads}, load average: {os.getloadavg()}")
    for i in threadpool_info():
        print(f"  {i['filepath'].rsplit('/', 1)[-1]}: OpenBLAS {i.get('version')}, "
              f"{i.get('num_threads')} threads, {i.get('architecture')}")  # fmt: skip
    header = (
        "\n| n | factorization | wall s | CPU s | peak RSS MiB | max diff from 1 thread "
        "| backward error | load |\n|---|---|---|---|---|---|---|---|"
    )
    names = ["scipy dpotrf, 1 thread"]  # the reference, first
    for v in args.variants or VARIANTS:
        if v.endswith("nb"):
            names += [f"blocked right-looking, nb {b}" for b in args.blocks]
        elif v not in names:
            names.append(v)
    ctx = mp.get_context("fork")
    for n in args.sizes:
        problem = _correlation_problem(n)
        reference, lines = None, []
        for name in names:
            queue = ctx.Queue()
            proc = ctx.Process(target=_factor_child, args=(name, problem, reference, queue))
            proc.start()
            r = None
            while r is None and (proc.is_alive() or not queue.empty()):
                try:
                    r = queue.get(timeout=1.0)  # before join: the child may send 30 MB
                except Empty:
                    pass
            proc.join()
            if r is None:
                load = os.getloadavg()[0]
                line = f"| {n} | {name} | crashed (exit code {proc.exitcode}) |||||{load:.1f} |"
            else:
                if reference is None:
                    reference = r.pop("rows")
                diff = f"{r['diff']:.2g}" if "diff" in r else "(reference)"
                status = "" if r["info"] == 0 else f" (info {r['info']})"
                line = (
                    f"| {n} | {name}{status} | {r['wall']:.1f} | {r['cpu']:.1f} | {r['rss']:.0f} "
                    f"| {diff} | {r['backward']:.2g} | {r['load']:.1f} |"
                )
            print("  " + line, flush=True)
            lines.append(line)
        print(header)
        print("\n".join(lines), flush=True)


if __name__ == "__main__":
    main()

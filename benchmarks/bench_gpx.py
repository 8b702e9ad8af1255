"""Kriging accuracy and fit time: romkit.Kriging against SMT GPX (egobox) in one run.

Both at their defaults with the same trend, side by side in one process on the same data:

* the single-fidelity suite of ``bench_kriging_problems.py`` (the 10 ``smt.problems`` and the
  expensive functions of ``bench_mf_suite.py``; a Latin hypercube of 12 d points, 1000 uniform
  hold-out points, constant trend: ``Kriging()`` and ``GPX(poly="constant")``), median over
  the seeds;
* two smooth 5-D functions at n = 200, 500, 1000 with a quadratic trend (``Kriging(poly=2)``,
  ``GPX(poly="quadratic")``): Friedman's (1991) ``10 sin(pi x1 x2) + 20 (x3 - 0.5)^2 + 10 x4
  + 5 x5`` on [0, 1]^5, and the sum of sines of ``bench_kriging.py``
  (``sum_k sin(1.3 x_k) + 0.3 cos(x1 x5)`` on [-2, 2]^5), one design each.

Error: hold-out RMSE divided by the standard deviation of the function there. ``--variants``
adds romkit with other lower theta bounds beside the default call (the measurement behind the
default lower bound); ``--reml`` adds romkit with the restricted likelihood
(``Kriging(likelihood="reml")``, 3 and 6 starts); ``--loo`` adds ``Kriging(likelihood="loo")``
(the ML or the REML optimum, whichever has the higher leave-one-out predictive density);
``--orders K`` refits the 5-D rows on K random row orders of the same
design (the models are order-invariant in exact arithmetic); ``--starts N`` adds romkit with N
optimizer starts (ML and REML), to tell a worse optimum from a worse likelihood;
``--design-seeds K`` fits each 5-D row on K independent designs (the same hold-out set) and
prints the per-design ratios and their median; ``--ladders 10 dace`` adds romkit with its
nugget ladder started at other multiples of eps (``bench_nugget_ladder.py`` runs the same
comparison over every estimator); ``--profile`` adds the likelihoods with and without the
runs started from the 1-D profiles through the optimum (``Kriging(profile_starts=...)``),
and ``--calibration`` runs those variants on the 48 small designs of
``bench_calibration.py`` (test RMSE and plain 95 % coverage).

GPX needs ``egobox`` (SMT 2.15's GPX needs egobox 0.38): ``pip install "egobox==0.38.*"``.

Run:  python benchmarks/bench_gpx.py [--seeds 3] [--sizes 200 500 1000] [--variants]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
import warnings

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from romkit import Kriging  # noqa: E402


def friedman(X):
    return (
        10 * np.sin(np.pi * X[:, 0] * X[:, 1])
        + 20 * (X[:, 2] - 0.5) ** 2
        + 10 * X[:, 3]
        + 5 * X[:, 4]
    )


def sines(X):
    return np.sin(1.3 * X).sum(axis=1) + 0.3 * np.cos(X[:, 0] * X[:, -1])


SMOOTH_5D = {
    "Friedman 5-D": (friedman, np.array([[0.0, 1.0]] * 5)),
    "sum of sines 5-D": (sines, np.array([[-2.0, 2.0]] * 5)),
}
POLY_NAMES = {0: "constant", 1: "linear", 2: "quadratic"}


def fit_romkit(X, y, poly, **kw):
    return Kriging(poly=poly, **kw).fit(X, y).predict


def ladder_start(n, start):
    """First nugget of a ladder: ``start`` eps, or DACE's ``(10 + n) eps`` for ``"dace"``."""
    from romkit import _gp

    return (10 + n) * _gp.EPS if start == "dace" else float(start) * _gp.EPS


@contextlib.contextmanager
def nugget_ladder_from(start):
    """romkit's nugget ladder started at ``start`` (see :func:`ladder_start`) for the block.

    Replaces ``romkit._gp.nugget_ladder`` (every estimator calls it through the module), so
    a default call and a variant run side by side in one process on the same data.
    """
    from romkit import _gp

    orig = _gp.nugget_ladder

    def ladder(n, nugget):
        if nugget is not None:
            return [float(nugget)]
        base = ladder_start(n, start)
        k = int(np.ceil(np.log10(_gp.MAX_NUGGET / base)))
        return [base * 10.0**i for i in range(k + 1)]

    _gp.nugget_ladder = ladder
    try:
        yield
    finally:
        _gp.nugget_ladder = orig


def fit_romkit_ladder(X, y, poly, start):
    with nugget_ladder_from(start):
        return fit_romkit(X, y, poly)


def fit_gpx(X, y, poly):
    from smt.surrogate_models import GPX

    sm = GPX(poly=POLY_NAMES[poly], print_global=False)
    sm.set_training_values(X, y[:, None])
    sm.train()
    return lambda Z: sm.predict_values(Z)[:, 0]


#: Kriging keywords of the romkit variants of ``--profile`` (also run by ``--calibration``)
PROFILE_VARIANTS = {
    "romkit ml, profile_starts=2": {"profile_starts": 2},
    "romkit reml": {"likelihood": "reml"},
    "romkit reml, profile_starts=2": {"likelihood": "reml", "profile_starts": 2},
    "romkit loo, profile_starts=0": {"likelihood": "loo", "profile_starts": 0},
    "romkit loo": {"likelihood": "loo"},
}


def models(variants, reml=False, starts=0, loo=False, ladders=(), gpx=True, profile=False):
    out = {"romkit": lambda X, y, p: fit_romkit(X, y, p)}
    if gpx:
        out["SMT GPX"] = fit_gpx
    if profile:
        for m, kw in PROFILE_VARIANTS.items():
            out[m] = lambda X, y, p, kw=kw: fit_romkit(X, y, p, **kw)
    for start in ladders:
        label = "(10 + n) eps" if start == "dace" else f"{float(start):g} eps"
        out[f"romkit ladder {label}"] = lambda X, y, p, s=start: fit_romkit_ladder(X, y, p, s)
    if loo:
        out["romkit loo"] = lambda X, y, p: fit_romkit(X, y, p, likelihood="loo")
    if starts:
        out[f"romkit {starts} starts"] = lambda X, y, p: fit_romkit(X, y, p, n_starts=starts)
        out[f"romkit reml {starts} starts"] = lambda X, y, p: fit_romkit(
            X, y, p, likelihood="reml", n_starts=starts
        )
    if reml:
        out["romkit reml"] = lambda X, y, p: fit_romkit(X, y, p, likelihood="reml")
        out["romkit reml 6 starts"] = lambda X, y, p: fit_romkit(
            X, y, p, likelihood="reml", n_starts=6
        )
    for lo in variants:
        out[f"romkit lo={lo:g}"] = lambda X, y, p, lo=lo: fit_romkit(
            X, y, p, theta_bounds=(lo, 1e2)
        )
    return out


def evaluate(fits, X, y, Xt, yt, poly):
    res = {}
    for m, fit in fits.items():
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                pred = fit(X, y, poly)
            t = time.perf_counter() - t0
            err = float(np.sqrt(np.mean((pred(Xt) - yt) ** 2)) / np.std(yt))
        except Exception as exc:  # a peer failing on a case is a result, not a crash
            print(f"    {m} failed: {type(exc).__name__}: {str(exc)[:80]}", flush=True)
            t, err = np.nan, np.nan
        res[m] = (err, t)
    return res


def orders(fits, X, y, Xt, yt, k, label):
    """The same design in ``k`` random row orders: how much of a row is the sample order."""
    errs = {m: [] for m in fits}
    for p in range(1, k + 1):
        idx = np.random.default_rng(p).permutation(len(y))
        for m, (e, _) in evaluate(fits, X[idx], y[idx], Xt, yt, 2).items():
            errs[m].append(e)
    for m, e in errs.items():
        e = np.array(e)
        print(
            f"    {label}, {m} over {k} row orders: median {np.nanmedian(e):.4g}, "
            f"min {np.nanmin(e):.4g}, max {np.nanmax(e):.4g}",
            flush=True,
        )


def header(fits):
    names = list(fits)
    cols = " | ".join(f"{m} RMSE | {m} fit s" for m in names)
    print(f"\n| problem | d | n | trend | {cols} | romkit / GPX RMSE | GPX / romkit time |")
    print("|---" * (4 + 2 * len(names) + 2) + "|", flush=True)


def row(name, d, n, poly, med):
    cols = " | ".join(f"{e:.4g} | {t:.2f}" for e, t in med.values())
    ref = med.get("SMT GPX", (np.nan, np.nan))
    r_e = med["romkit"][0] / ref[0]
    r_t = ref[1] / med["romkit"][1]
    print(f"| {name} | {d} | {n} | {POLY_NAMES[poly]} | {cols} | {r_e:.2f} | {r_t:.1f}x |")
    return r_e, r_t


def calibration_designs(variants):
    """The 48 small designs of ``bench_calibration.py``: RMSE and plain 95 % coverage.

    ``Kriging()`` (constant trend) and each variant's keywords on the same designs; per
    variant the geometric mean and the range of its RMSE over the default's, the cases
    worse than 1.1x, and the median and minimum 95 % coverage.
    """
    import bench_calibration as bc

    from romkit.validation import interval_coverage

    kws = {"romkit": {}, **variants}
    res = {m: [] for m in kws}
    t = {m: 0.0 for m in kws}
    for name, (f, d) in bc.FUNCTIONS.items():
        Xt = np.random.default_rng(123).uniform(size=(2000, d))
        yt = f(Xt)
        for per in bc.POINTS_PER_INPUT:
            for seed in range(2):
                X = qmc.LatinHypercube(d=d, seed=seed).random(per * d)
                y = f(X)
                for m, kw in kws.items():
                    c0 = time.process_time()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        k = Kriging(**kw).fit(X, y)
                        t[m] += time.process_time() - c0
                        mean, std = k.predict(Xt, return_std=True)
                    err = float(np.sqrt(np.mean((mean - yt) ** 2)) / np.std(yt))
                    cov = interval_coverage(yt, mean, std)["coverage_95"]
                    res[m].append((f"{name} n={per * d} s{seed}", err, cov))
    print("\n48 calibration designs (constant trend), against Kriging():")
    print(
        "| model | RMSE / default: geo. mean | best | worst | worse than 1.1x | "
        "95 % coverage median | min | CPU s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    base = np.array([e for _, e, _ in res["romkit"]])
    for m, rows in res.items():
        e = np.array([r[1] for r in rows])
        c = np.array([r[2] for r in rows])
        r = e / base
        worse = [f"{rows[i][0]} {r[i]:.2f}" for i in np.flatnonzero(r > 1.1)]
        print(
            f"| {m} | {np.exp(np.mean(np.log(r))):.3f} | {r.min():.3f} | {r.max():.3f} | "
            f"{len(worse)} {'; '.join(worse)} | {np.median(c):.3f} | {c.min():.3f} | "
            f"{t[m]:.1f} |",
            flush=True,
        )


def design_summary(per_design, fits, k):
    """Per-design error ratios against GPX (or the default) and their median over designs."""
    ref = "SMT GPX" if "SMT GPX" in fits else "romkit"
    others = [m for m in fits if m != ref]
    print(
        f"\nOver {k} independent designs (LHS seeds 0-{k - 1}, same hold-out set): "
        f"RMSE / {ref} RMSE per design, median; fit time {ref} / model, median"
    )
    print(f"| problem | n | {' | '.join(others)} | {' | '.join(f'{m} time' for m in others)} |")
    print("|---" * (2 + 2 * len(others)) + "|")
    for (name, n), meds in per_design.items():
        cells, times = [], []
        for m in others:
            r = np.array([md[m][0] / md[ref][0] for md in meds])
            t = np.array([md[ref][1] / md[m][1] for md in meds])
            per = ", ".join(f"{v:.2f}" for v in r)
            cells.append(f"{np.nanmedian(r):.2f} ({per})")
            times.append(f"{np.nanmedian(t):.1f}x")
        print(f"| {name} | {n} | {' | '.join(cells)} | {' | '.join(times)} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="designs per suite problem")
    ap.add_argument("--sizes", type=int, nargs="*", default=[200, 500, 1000])
    ap.add_argument("--no-suite", action="store_true", help="only the 5-D functions")
    ap.add_argument("--no-5d", action="store_true", help="only the suite")
    ap.add_argument("--problems", nargs="*", default=None, help="subset of the suite")
    ap.add_argument(
        "--variants",
        type=float,
        nargs="*",
        default=None,
        help="also romkit with these lower theta bounds (e.g. --variants 1e-6 1e-9)",
    )
    ap.add_argument(
        "--reml",
        action="store_true",
        help="also romkit with likelihood='reml' (3 and 6 starts) beside the default call",
    )
    ap.add_argument(
        "--starts",
        type=int,
        default=0,
        help="also romkit (ML and REML) with this many optimizer starts (e.g. 25): is the "
        "default's optimum the best the likelihood has?",
    )
    ap.add_argument(
        "--loo",
        action="store_true",
        help="also romkit with likelihood='loo' (the ML or REML optimum with the higher "
        "leave-one-out predictive density)",
    )
    ap.add_argument(
        "--orders",
        type=int,
        default=0,
        help="also refit each 5-D row on this many random row orders of the same design",
    )
    ap.add_argument(
        "--design-seeds",
        type=int,
        default=1,
        help="fit each 5-D row on this many independent Latin-hypercube designs (seeds 0, "
        "1, ...; the same hold-out set) and print per-design ratios and their median",
    )
    ap.add_argument(
        "--ladders",
        nargs="*",
        default=(),
        help="also romkit with its nugget ladder started at these multiples of eps "
        "('dace': (10 + n) eps), e.g. --ladders 10 dace",
    )
    ap.add_argument("--no-gpx", action="store_true", help="romkit variants only")
    ap.add_argument(
        "--profile",
        action="store_true",
        help="also romkit with likelihood='ml', 'reml' and 'loo', with and without the "
        "runs started from the profiles through the optimum (profile_starts)",
    )
    ap.add_argument(
        "--calibration",
        action="store_true",
        help="also the --profile variants on the 48 designs of bench_calibration.py",
    )
    args = ap.parse_args(argv)
    wall0 = time.perf_counter()
    import egobox
    import smt

    print(
        f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}, "
        f"egobox {egobox.__version__}"
    )
    fits = models(
        args.variants or [],
        args.reml,
        args.starts,
        args.loo,
        args.ladders,
        not args.no_gpx,
        args.profile,
    )
    ratios = []
    if not args.no_suite:
        import bench_kriging_problems as kp

        header(fits)
        for name, (f, xlim) in kp.problems().items():
            if args.problems and name not in args.problems:
                continue
            d = xlim.shape[0]
            n = 12 * d
            runs = []
            for seed in range(args.seeds):
                X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), xlim[:, 0], xlim[:, 1])
                rng = np.random.default_rng(1000 + seed)
                Xt = xlim[:, 0] + (xlim[:, 1] - xlim[:, 0]) * rng.random((1000, d))
                runs.append(evaluate(fits, X, f(X), Xt, f(Xt), 0))
            med = {m: tuple(np.nanmedian([r[m] for r in runs], axis=0)) for m in fits}
            ratios.append(row(name, d, n, 0, med))
    if not args.no_5d:
        header(fits)
        per_design = {}
        for name, (f, xlim) in SMOOTH_5D.items():
            for n in args.sizes:
                rng = np.random.default_rng(1)
                Xt = xlim[:, 0] + (xlim[:, 1] - xlim[:, 0]) * rng.random((1000, 5))
                for seed in range(args.design_seeds):
                    X = qmc.scale(
                        qmc.LatinHypercube(d=5, seed=seed).random(n), xlim[:, 0], xlim[:, 1]
                    )
                    med = evaluate(fits, X, f(X), Xt, f(Xt), 2)
                    label = name if args.design_seeds == 1 else f"{name}, design {seed}"
                    r = row(label, 5, n, 2, med)
                    if seed == 0:
                        ratios.append(r)
                    per_design.setdefault((name, n), []).append(med)
                    if args.orders and seed == 0:
                        orders(fits, X, f(X), Xt, f(Xt), args.orders, f"{name} n = {n}")
        if args.design_seeds > 1:
            design_summary(per_design, fits, args.design_seeds)
    if args.calibration:
        calibration_designs(PROFILE_VARIANTS)
    print(
        f"\nprocess CPU time {time.process_time():.0f} s, "
        f"wall {time.perf_counter() - wall0:.0f} s, "
        f"load average at the end: {os.getloadavg()}"
    )
    if not ratios:
        return
    r = np.array(ratios)
    print(
        f"\nromkit / GPX RMSE: median {np.nanmedian(r[:, 0]):.2f}, worst {np.nanmax(r[:, 0]):.2f}, "
        f"cases above 1.05: {int(np.sum(r[:, 0] > 1.05))} of {len(r)}; "
        f"GPX / romkit fit time: median {np.nanmedian(r[:, 1]):.1f}x, "
        f"smallest {np.nanmin(r[:, 1]):.1f}x"
    )


if __name__ == "__main__":
    main()

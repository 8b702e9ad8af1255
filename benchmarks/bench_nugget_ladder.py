"""Where the first nugget of the ladder matters: every estimator that uses it, two starts.

romkit factorizes ``R + nugget I`` with the first nugget of a ladder (``romkit._gp.
nugget_ladder``) that is raised by factors of 10 while the Cholesky fails. This script fits
the same data with the ladder started at DACE's ``(10 + n) eps`` and at ``10 eps``
(``--starts``), interleaved in one process (``bench_gpx.nugget_ladder_from`` replaces the
ladder for one call), and prints for each case the ratio of the two hold-out errors:

* ``Kriging()`` on the suite of ``bench_kriging_problems.py`` (constant trend, a Latin
  hypercube of 12 d points, ``--seeds`` designs, 1000 uniform hold-out points);
* ``Kriging()`` on the 48 small designs of ``bench_calibration.py`` (8 functions, 5, 10 and
  20 points per input, 2 seeds): hold-out RMSE and the plain coverage of the 95 % interval;
* ``Kriging(noise="estimate")`` on the same designs (the ladder's first nugget is the lower
  bound of the estimated noise ratio);
* ``CoKriging()`` / ``MultiLevelCoKriging()`` at their defaults on the designs of
  ``bench_mf_suite.py`` (the suite and the emukit designs, non-nested, ``--seeds`` seeds);
* ``LocalKriging()`` on a 5-D function at n = ``--local-n``.

Error: hold-out RMSE over the standard deviation of the function there.

Run:  python benchmarks/bench_nugget_ladder.py [--seeds 2] [--starts dace 10] [--only suite]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_gpx import friedman, nugget_ladder_from  # noqa: E402

from romkit import CoKriging, Kriging, LocalKriging, MultiLevelCoKriging  # noqa: E402
from romkit.validation import interval_coverage  # noqa: E402


def rel_rmse(pred, yt):
    return float(np.sqrt(np.mean((pred - yt) ** 2)) / np.std(yt))


def each_start(starts, fit):
    """``fit()`` under each ladder start, interleaved; ``(result, wall s)`` per start."""
    out = {}
    for s in starts:
        t0 = time.perf_counter()
        with nugget_ladder_from(s), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                res = fit()
            except Exception as exc:  # a failing fit is a result
                print(f"    start {s}: {type(exc).__name__}: {str(exc)[:80]}", flush=True)
                res = None
        out[s] = (res, time.perf_counter() - t0)
    return out


def suite_cases(seeds):
    import bench_kriging_problems as kp

    for name, (f, xlim) in kp.problems().items():
        d = xlim.shape[0]
        for seed in range(seeds):
            X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(12 * d), xlim[:, 0], xlim[:, 1])
            rng = np.random.default_rng(1000 + seed)
            Xt = xlim[:, 0] + (xlim[:, 1] - xlim[:, 0]) * rng.random((1000, d))
            yield f"{name} s{seed}", X, f(X), Xt, f(Xt)


def calibration_cases(seeds):
    import bench_calibration as bc

    for name, (f, d) in bc.FUNCTIONS.items():
        Xt = np.random.default_rng(123).uniform(size=(2000, d))
        for per in bc.POINTS_PER_INPUT:
            for seed in range(seeds):
                X = qmc.LatinHypercube(d=d, seed=seed).random(per * d)
                yield f"{name} n={per * d} s{seed}", X, f(X), Xt, f(Xt)


def kriging_rows(cases, starts, **kw):
    rows = []
    for label, X, y, Xt, yt in cases:

        def fit(X=X, y=y, Xt=Xt, yt=yt):
            k = Kriging(**kw).fit(X, y)
            mean, std = k.predict(Xt, return_std=True)
            return rel_rmse(mean, yt), interval_coverage(yt, mean, std)["coverage_95"], k.nugget_

        res = each_start(starts, fit)
        rows.append((label, res))
        cells = "  ".join(
            f"{s}: {r[0]:.4g} cov {r[1]:.2f} nug {r[2]:.1e} {t:.2f}s"
            for s, (r, t) in res.items()
            if r is not None
        )
        print(f"  {label}: {cells}", flush=True)
    return rows


def cokriging_rows(seeds, starts):
    import bench_mf_suite as mf

    rows = []
    for name in mf.ALL:
        for seed in range(seeds):
            levels, Xt, yt = mf.design(name, seed)

            def fit(levels=levels, Xt=Xt, yt=yt):
                if len(levels) == 2:
                    (Xc, yc), (Xe, ye) = levels
                    m = CoKriging().fit(Xc, yc, Xe, ye)
                else:
                    m = MultiLevelCoKriging().fit(levels)
                return rel_rmse(m.predict(Xt), yt), np.nan, np.nan

            res = each_start(starts, fit)
            rows.append((f"{name} s{seed}", res))
            cells = "  ".join(
                f"{s}: {r[0]:.4g} {t:.2f}s" for s, (r, t) in res.items() if r is not None
            )
            print(f"  {name} s{seed}: {cells}", flush=True)
    return rows


def local_rows(n, starts):
    X = qmc.LatinHypercube(d=5, seed=0).random(n)
    Xt = np.random.default_rng(1).random((2000, 5))
    y, yt = friedman(X), friedman(Xt)

    def fit():
        m = LocalKriging().fit(X, y)
        mean, std = m.predict(Xt, return_std=True)
        return rel_rmse(mean, yt), interval_coverage(yt, mean, std)["coverage_95"], np.nan

    res = each_start(starts, fit)
    cells = "  ".join(f"{s}: {r[0]:.4g} {t:.2f}s" for s, (r, t) in res.items() if r is not None)
    print(f"  Friedman 5-D n={n}: {cells}", flush=True)
    return [(f"Friedman 5-D n={n}", res)]


def summarize(title, rows, starts, coverage=False):
    ref, new = starts[0], starts[-1]
    r, dc, lines = [], [], []
    for label, res in rows:
        a, b = res[ref][0], res[new][0]
        if a is None or b is None:
            lines.append(f"| {label} | failed | | |")
            continue
        r.append(b[0] / a[0])
        dc.append(b[1] - a[1])
        if abs(b[0] / a[0] - 1) > 0.01 or (coverage and abs(b[1] - a[1]) > 0.005):
            cov = f" | {a[1]:.3f} -> {b[1]:.3f}" if coverage else ""
            lines.append(f"| {label} | {a[0]:.4g} | {b[0]:.4g} | {b[0] / a[0]:.3f}{cov} |")
    r = np.array(r)
    print(f"\n{title}: RMSE ladder {new} / ladder {ref} over {len(r)} cases")
    print(
        f"  median {np.median(r):.3f}, geometric mean {np.exp(np.mean(np.log(r))):.3f}, "
        f"best {r.min():.3f}, worst {r.max():.3f}; lower by > 1 %: {int(np.sum(r < 0.99))}, "
        f"higher by > 1 %: {int(np.sum(r > 1.01))}, within 1 %: {int(np.sum(abs(r - 1) <= 0.01))}"
    )
    if coverage:
        dc = np.array(dc)
        print(
            f"  95 % coverage change: median {np.median(dc):+.3f}, min {dc.min():+.3f}, "
            f"max {dc.max():+.3f}"
        )
    if lines:
        cov = " | 95 % coverage" if coverage else ""
        print(f"| case | ladder {ref} | ladder {new} | ratio{cov} |")
        print("|---|---|---|---|" + ("---|" if coverage else ""))
        print("\n".join(lines), flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2, help="designs per problem")
    ap.add_argument(
        "--starts",
        nargs=2,
        default=["dace", "10"],
        help="two ladder starts, reference first: multiples of eps or 'dace' ((10 + n) eps)",
    )
    ap.add_argument(
        "--only",
        nargs="*",
        default=None,
        choices=["suite", "calibration", "noise", "cokriging", "local"],
    )
    ap.add_argument("--local-n", type=int, default=3000)
    args = ap.parse_args(argv)
    wall0 = time.perf_counter()
    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}", flush=True)
    parts = args.only or ["suite", "calibration", "noise", "cokriging", "local"]
    out = {}
    if "suite" in parts:
        out["Kriging(), suite"] = (kriging_rows(suite_cases(args.seeds), args.starts), True)
    if "calibration" in parts:
        out["Kriging(), 48 calibration designs"] = (
            kriging_rows(calibration_cases(2), args.starts),
            True,
        )
    if "noise" in parts:
        out["Kriging(noise='estimate'), 48 calibration designs"] = (
            kriging_rows(calibration_cases(2), args.starts, noise="estimate"),
            True,
        )
    if "cokriging" in parts:
        out["CoKriging defaults, bench_mf_suite designs"] = (
            cokriging_rows(args.seeds, args.starts),
            False,
        )
    if "local" in parts:
        out["LocalKriging()"] = (local_rows(args.local_n, args.starts), True)
    for title, (rows, cov) in out.items():
        summarize(title, rows, args.starts, cov)
    print(
        f"\nprocess CPU time {time.process_time():.0f} s, wall {time.perf_counter() - wall0:.0f} "
        f"s, load average at the end: {os.getloadavg()}"
    )


if __name__ == "__main__":
    main()

"""Single-fidelity Kriging on SMT's problem library and the MF suite's expensive functions.

romkit.Kriging, SMT GPX (egobox), SMT KRG and scikit-learn's GaussianProcessRegressor, all at
their defaults with a constant trend (romkit ``Kriging()``: ``poly=0``; SMT ``GPX(poly=
"constant")`` and ``KRG()``: constant trend, squared-exponential correlation; sklearn:
``ConstantKernel * RBF`` with one length scale per input, ``normalize_y=True``, its default
single optimizer start), side by side in one run on the same data: a Latin hypercube of 12 d
training points (scipy.stats.qmc, seeded) and 1000 uniform hold-out points. Error: hold-out
RMSE divided by the standard deviation of the function there, median over the seeds.
Problems: the 10 of ``smt.problems`` at their default dimension (Rosenbrock: 2-D, its
default 1-D form is constant; TensorProduct: 2-D cos; Branin, CantileverBeam, RobotArm,
Rosenbrock, Sphere, TensorProduct, TorsionVibration, WaterFlow, WeldedBeam, WingWeight) and
the expensive functions of ``bench_mf_suite.py`` (Park, Borehole, Hartmann-3).

Fit times: romkit, GPX and sklearn are fitted ``--repeats`` times per design, interleaved
(romkit, GPX, sklearn, romkit, ...), so that the load of a shared machine hits them alike;
the table gives the median over designs of the per-design median, as wall time and as the
process CPU time of the fit (all threads; GPX may run several). SMT KRG (seconds per fit) is
fitted once per design. The first romkit and GPX fits of the run (imports, caches) are
timed apart and reported above the table.

GPX needs ``egobox`` (SMT 2.15's GPX needs egobox 0.38): ``pip install "egobox==0.38.*"``.

Run:  python benchmarks/bench_kriging_problems.py [--seeds 3] [--repeats 7] [--no-sklearn]
      [--no-krg] [--problems Branin Sphere]
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np
from scipy.stats import qmc

from romkit import Kriging


def problems():
    import smt.problems as sp

    out = {}
    for name in (
        "Branin",
        "CantileverBeam",
        "RobotArm",
        "Rosenbrock",
        "Sphere",
        "TensorProduct",
        "TorsionVibration",
        "WaterFlow",
        "WeldedBeam",
        "WingWeight",
    ):
        # Rosenbrock's default ndim=1 is a constant function: its 2-D form; TensorProduct
        # needs a `func`: cos in 2-D
        kw = {"Rosenbrock": {"ndim": 2}, "TensorProduct": {"ndim": 2, "func": "cos"}}
        prob = getattr(sp, name)(**kw.get(name, {}))
        out[name] = (lambda X, prob=prob: prob(X)[:, 0], np.asarray(prob.xlimits, dtype=float))
    import bench_mf_suite as mf

    for name in ("Park", "Borehole", "Hartmann-3"):
        levels, bounds, _ = mf.PROBLEMS[name]
        fe = levels[-1]
        out[name + " (f_e)"] = (fe, np.asarray(bounds, dtype=float))
    return out


def fit_romkit(X, y):
    return Kriging().fit(X, y).predict


def fit_gpx(X, y):
    from smt.surrogate_models import GPX

    sm = GPX(poly="constant", print_global=False)
    sm.set_training_values(X, y[:, None])
    sm.train()
    return lambda Z: sm.predict_values(Z)[:, 0]


def fit_smt(X, y):
    from smt.surrogate_models import KRG

    sm = KRG(print_global=False)
    sm.set_training_values(X, y[:, None])
    sm.train()
    return lambda Z: sm.predict_values(Z)[:, 0]


def fit_sklearn(X, y):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    sd = X.std(axis=0)
    gp = GaussianProcessRegressor(
        ConstantKernel() * RBF(sd, np.column_stack([1e-3 * sd, 1e3 * sd])),
        normalize_y=True,
        random_state=0,
    )
    return gp.fit(X, y).predict


def timed(fit, X, y):
    """``(predict, wall s, process CPU s)`` of one fit, warnings silenced."""
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = fit(X, y)
    return pred, time.perf_counter() - t0, time.process_time() - c0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=7, help="timed fits per design (not KRG)")
    ap.add_argument("--no-sklearn", action="store_true")
    ap.add_argument("--no-krg", action="store_true", help="leave out SMT KRG (slow)")
    ap.add_argument("--problems", nargs="*", default=None, help="subset of the problem names")
    args = ap.parse_args(argv)
    import egobox
    import smt

    print(
        f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}, "
        f"egobox {egobox.__version__}"
    )
    fast = {"romkit": fit_romkit, "SMT GPX": fit_gpx}
    if not args.no_sklearn:
        fast["sklearn GPR"] = fit_sklearn
    slow = {} if args.no_krg else {"SMT KRG": fit_smt}
    names = list(fast) + list(slow)
    Xw = qmc.LatinHypercube(d=2, seed=99).random(24)
    first = {m: timed(fast[m], Xw, np.sin(6 * Xw).sum(axis=1))[1] for m in ("romkit", "SMT GPX")}
    print(
        "first fit of the run (Branin-sized, 24 points): "
        + ", ".join(f"{m} {t * 1e3:.0f} ms" for m, t in first.items())
    )
    print(
        "| problem | d | n | "
        + " | ".join(f"{m} RMSE" for m in names)
        + " | romkit ms (CPU) | GPX ms (CPU) | "
        + ("KRG s | " if slow else "")
        + "romkit / GPX RMSE | GPX / romkit time (CPU) |"
        + (" KRG / romkit time |" if slow else "")
    )
    print("|---" * (7 + len(names) + 2 * bool(slow)) + "|")
    for name, (f, xlim) in problems().items():
        if args.problems and name not in args.problems:
            continue
        d = xlim.shape[0]
        n = 12 * d
        err = {m: [] for m in names}
        tim = {m: [] for m in names}
        for seed in range(args.seeds):
            X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), xlim[:, 0], xlim[:, 1])
            rng = np.random.default_rng(1000 + seed)
            Xt = xlim[:, 0] + (xlim[:, 1] - xlim[:, 0]) * rng.random((1000, d))
            y, yt = f(X), f(Xt)
            reps = {m: [] for m in names}
            for r in range(args.repeats):
                for m, fit in fast.items():
                    pred, t, c = timed(fit, X, y)
                    reps[m].append((t, c))
                    if r == 0:
                        err[m].append(np.sqrt(np.mean((pred(Xt) - yt) ** 2)) / np.std(yt))
            for m, fit in slow.items():
                pred, t, c = timed(fit, X, y)
                reps[m].append((t, c))
                err[m].append(np.sqrt(np.mean((pred(Xt) - yt) ** 2)) / np.std(yt))
            for m in names:
                tim[m].append(np.median(np.array(reps[m]), axis=0))
        e = {m: float(np.median(v)) for m, v in err.items()}
        t = {m: np.median(np.array(v), axis=0) for m, v in tim.items()}
        cols = " | ".join(f"{e[m]:.4g}" for m in names)
        rk, gp = t["romkit"], t["SMT GPX"]
        times = f"{rk[0] * 1e3:.1f} ({rk[1] * 1e3:.1f}) | {gp[0] * 1e3:.1f} ({gp[1] * 1e3:.1f})"
        ratio = f"{e['romkit'] / e['SMT GPX']:.2f} | {gp[0] / rk[0]:.2f}x ({gp[1] / rk[1]:.2f}x)"
        krg = ""
        if slow:
            times += f" | {t['SMT KRG'][0]:.2f}"
            krg = f" {t['SMT KRG'][0] / rk[0]:.0f}x |"
        print(f"| {name} | {d} | {n} | {cols} | {times} | {ratio} |{krg}", flush=True)
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()

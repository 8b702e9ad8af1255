"""Single-fidelity Kriging on SMT's problem library and the MF suite's expensive functions.

romkit.Kriging, SMT KRG and scikit-learn's GaussianProcessRegressor, all at their defaults
with a constant trend (romkit ``Kriging()``: ``poly=0``; SMT ``KRG()``: constant trend,
squared-exponential correlation; sklearn: ``ConstantKernel * RBF`` with one length scale
per input, ``normalize_y=True``, its default single optimizer start), side by side in one
run on the same data: a Latin hypercube of 12 d training points (scipy.stats.qmc, seeded) and 1000
uniform hold-out points. Error: hold-out RMSE divided by the standard deviation of the
function there, median over the seeds. Problems: the 10 of ``smt.problems`` at their
default dimension (Rosenbrock: 2-D, its default 1-D form is constant; TensorProduct:
2-D cos; Branin,
CantileverBeam, RobotArm, Rosenbrock, Sphere, TensorProduct, TorsionVibration, WaterFlow,
WeldedBeam, WingWeight) and the expensive functions of
``bench_mf_suite.py`` (Park, Borehole, Hartmann-3).

Run:  python benchmarks/bench_kriging_problems.py [--seeds 3] [--no-sklearn]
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--no-sklearn", action="store_true")
    ap.add_argument("--problems", nargs="*", default=None, help="subset of the problem names")
    args = ap.parse_args(argv)
    import smt

    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}")
    models = {"romkit": fit_romkit, "SMT KRG": fit_smt}
    if not args.no_sklearn:
        models["sklearn GPR"] = fit_sklearn
    print(
        "| problem | d | n | "
        + " | ".join(f"{m} RMSE | {m} fit s" for m in models)
        + " | romkit / SMT RMSE | SMT / romkit time |"
        + (" romkit / sklearn RMSE |" if "sklearn GPR" in models else "")
    )
    print("|---" * (3 + 2 * len(models) + 2 + ("sklearn GPR" in models)) + "|")
    for name, (f, xlim) in problems().items():
        if args.problems and name not in args.problems:
            continue
        d = xlim.shape[0]
        n = 12 * d
        res = {m: [] for m in models}
        for seed in range(args.seeds):
            X = qmc.scale(qmc.LatinHypercube(d=d, seed=seed).random(n), xlim[:, 0], xlim[:, 1])
            rng = np.random.default_rng(1000 + seed)
            Xt = xlim[:, 0] + (xlim[:, 1] - xlim[:, 0]) * rng.random((1000, d))
            y, yt = f(X), f(Xt)
            for m, fit in models.items():
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    pred = fit(X, y)
                t = time.perf_counter() - t0
                res[m].append((np.sqrt(np.mean((pred(Xt) - yt) ** 2)) / np.std(yt), t))
        med = {m: np.median(np.array(v), axis=0) for m, v in res.items()}
        cols = " | ".join(f"{med[m][0]:.4g} | {med[m][1]:.2f}" for m in models)
        r_err = med["romkit"][0] / med["SMT KRG"][0]
        r_time = med["SMT KRG"][1] / med["romkit"][1]
        ratio = f"{r_err:.2f} | {r_time:.0f}x"
        sk = f" {med['romkit'][0] / med['sklearn GPR'][0]:.2f} |" if "sklearn GPR" in models else ""
        print(f"| {name} | {d} | {n} | {cols} | {ratio} |{sk}", flush=True)


if __name__ == "__main__":
    main()

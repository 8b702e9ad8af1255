"""Calibration of Kriging's predictive standard deviation on small designs.

Coverage of the central 50 / 90 / 95 % Gaussian intervals ``mean +- z std`` on 2000
uniform test points, for romkit ``Kriging()`` (default), ``Kriging(std_calibration="loo")``
(closed-form leave-one-out scale), ``Kriging(std_calibration="cv")`` (10-fold refits rescale
the std; ``cv_rms``: the same fit without its Student-t factor ``sqrt(n / (n - 2))``), the
default and ``cv`` with ``likelihood="reml"`` and with ``likelihood="loo"`` (``sel``,
``sel_cv``: the ML or REML optimum with the higher leave-one-out predictive density), the
per-level conformal scales from the same held-out z-scores (``loo_conf``, ``cv_conf``,
``sel_cv_conf``; :func:`conformal_scales`), ``Kriging(theta_uncertainty="mixture")``
(``mix``: the predictive averaged over importance draws of theta's posterior; ``mix_loo``,
``mix_cv``, ``sel_mix``, ``sel_mix_cv`` with the scales and ``likelihood="loo"``), the
first-order correction of the plug-in variance for estimated theta (``delta``,
``delta_loo``: ``g^T C g`` with ``g`` the gradient of the mean in ``log(theta)`` and ``C``
the Laplace covariance; :func:`delta_std`), SMT ``KRG()`` and SMT ``GPX()`` (their
defaults: constant trend, squared-exponential correlation), side by side in one run
on the same Latin-hypercube designs of 5, 10 and 20 points per input (scipy.stats.qmc,
seeded), over 8 test functions (Branin, six-hump camel, Rosenbrock, Ishigami,
Hartmann-3, Park, Friedman, Borehole). romkit's leave-one-out coverage (Dubrule's closed
form, ``romkit.validation.calibration_report``) is printed beside it, and the hold-out
RMSE of ``Kriging(noise="estimate")`` relative to the default on these noiseless data
(the measurement behind the interpolating default).

All libraries run with one BLAS thread (``--threads``): on the shared 2-core machine a
second thread made small SMT fits many times slower.

``--noise-seeds N`` instead measures ``Kriging(noise="estimate")`` on functions with known
Gaussian noise at n = 60 over N designs (Latin hypercube and noise draws seeded together):
the estimated variance over the truth per design, and beside it the sample variance of the
60 noise draws themselves (what an estimator that saw the noise could reach), with the
maximum and the restricted likelihood (``likelihood="ml"`` / ``"reml"``), and the hold-out
RMSE and 95 % coverage of the latent mean on 1000 uniform points.

The cost column is the fit plus one ``predict(return_std=True)`` at the test points, wall
and CPU time, as a median ratio to the default's.

Run:  python benchmarks/bench_calibration.py [--seeds 2] [--no-smt] [--csv out.csv]
      [--functions Branin Park] [--methods mix mix_cv] [--theta-draws 256]
      python benchmarks/bench_calibration.py --noise-seeds 20
"""

from __future__ import annotations

import argparse
import itertools
import time
import warnings

import numpy as np
import pandas as pd
from scipy.stats import qmc

from romkit import Kriging
from romkit._kriging import student_t_factor
from romkit.validation import calibration_report, interval_coverage


# ----------------------------------------------------------------------------- functions
def branin(X):
    x1, x2 = 15 * X[:, 0] - 5, 15 * X[:, 1]
    return (
        (x2 - 5.1 / (4 * np.pi**2) * x1**2 + 5 / np.pi * x1 - 6) ** 2
        + 10 * (1 - 1 / (8 * np.pi)) * np.cos(x1)
        + 10
    )


def camel(X):
    x, y = 6 * X[:, 0] - 3, 4 * X[:, 1] - 2
    return (4 - 2.1 * x**2 + x**4 / 3) * x**2 + x * y + (-4 + 4 * y**2) * y**2


def rosenbrock(X):
    x, y = 4 * X[:, 0] - 2, 4 * X[:, 1] - 1
    return 100 * (y - x**2) ** 2 + (1 - x) ** 2


def ishigami(X):
    x = 2 * np.pi * X - np.pi
    return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


_A3 = np.array([[3, 10, 30], [0.1, 10, 35], [3, 10, 30], [0.1, 10, 35]])
_P3 = 1e-4 * np.array(
    [[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]]
)
_C3 = np.array([1, 1.2, 3, 3.2])


def hartmann3(X):
    return -np.sum(_C3 * np.exp(-np.sum(_A3[None] * (X[:, None, :] - _P3[None]) ** 2, axis=2)), 1)


def park(X):
    x1, x2, x3, x4 = X.T
    x1 = np.maximum(x1, 1e-3)
    return x1 / 2 * (np.sqrt(1 + (x2 + x3**2) * x4 / x1**2) - 1) + (x1 + 3 * x4) * np.exp(
        1 + np.sin(x3)
    )


def friedman(X):
    return (
        10 * np.sin(np.pi * X[:, 0] * X[:, 1])
        + 20 * (X[:, 2] - 0.5) ** 2
        + 10 * X[:, 3]
        + (5 * X[:, 4])
    )


def borehole(X):
    lo = np.array([0.05, 100, 63070, 990, 63.1, 700, 1120, 9855])
    hi = np.array([0.15, 50000, 115600, 1110, 116, 820, 1680, 12045])
    rw, r, Tu, Hu, Tl, Hl, L, Kw = (lo + X * (hi - lo)).T
    lr = np.log(r / rw)
    return 2 * np.pi * Tu * (Hu - Hl) / (lr * (1 + 2 * L * Tu / (lr * rw**2 * Kw) + Tu / Tl))


FUNCTIONS = {
    "Branin": (branin, 2),
    "SixHumpCamel": (camel, 2),
    "Rosenbrock": (rosenbrock, 2),
    "Ishigami": (ishigami, 3),
    "Hartmann-3": (hartmann3, 3),
    "Park": (park, 4),
    "Friedman": (friedman, 5),
    "Borehole": (borehole, 8),
}
POINTS_PER_INPUT = (5, 10, 20)


# ----------------------------------------------------------------------------- models
def smt_krg(X, y, Xt):
    from smt.surrogate_models import KRG

    sm = KRG(print_global=False)
    sm.set_training_values(X, y)
    sm.train()
    mean = sm.predict_values(Xt)[:, 0]
    std = np.sqrt(np.maximum(sm.predict_variances(Xt)[:, 0], 0.0))
    return mean, std


def smt_gpx(X, y, Xt):
    from smt.surrogate_models import GPX

    sm = GPX(print_global=False)
    sm.set_training_values(X, y[:, None])
    sm.train()
    mean = sm.predict_values(Xt)[:, 0]
    std = np.sqrt(np.maximum(sm.predict_variances(Xt)[:, 0], 0.0))
    return mean, std


#: romkit variants of the table: label -> Kriging keywords
ROMKIT = {
    "default": {},
    "loo": {"std_calibration": "loo"},
    "cv": {"std_calibration": "cv"},
    "reml": {"likelihood": "reml"},
    "reml_cv": {"likelihood": "reml", "std_calibration": "cv"},
    "sel": {"likelihood": "loo"},
    "sel_cv": {"likelihood": "loo", "std_calibration": "cv"},
    "mix": {"theta_uncertainty": "mixture"},
    "mix_loo": {"theta_uncertainty": "mixture", "std_calibration": "loo"},
    "mix_cv": {"theta_uncertainty": "mixture", "std_calibration": "cv"},
    "sel_mix": {"likelihood": "loo", "theta_uncertainty": "mixture"},
    "sel_mix_cv": {"likelihood": "loo", "theta_uncertainty": "mixture", "std_calibration": "cv"},
}
#: columns derived from a fitted variant without refitting: label -> the variant it needs
DERIVED = {
    "cv_rms": "cv",
    "loo_conf": "loo",
    "cv_conf": "cv",
    "sel_cv_conf": "sel_cv",
    "delta": "default",
    "delta_loo": "default",
}
#: coverage levels of the table and their Gaussian quantiles
LEVELS = {"50": 0.5, "90": 0.9, "95": 0.95}


def conformal_scales(z, n):
    """Per-level scales of the studentized (split-free) conformal rule from held-out z-scores.

    For the central ``1 - a`` interval: the ``ceil((1 - a)(n + 1))``-th smallest ``|z_i|``
    (the largest when that rank exceeds ``n``) over the Gaussian quantile ``z_{1 - a/2}``,
    i.e. one scale per level instead of one for all (Barber et al. 2021, jackknife+ with
    the errors studentized by the predictive std).
    """
    from scipy.stats import norm

    a = np.sort(np.abs(np.asarray(z, dtype=float)))
    out = {}
    for lv, level in LEVELS.items():
        k = min(int(np.ceil(level * (n + 1))), n)
        out[lv] = a[k - 1] / norm.ppf(0.5 + level / 2)
    return out


def delta_std(k, Xt):
    """Plug-in std with the first-order (Kackar-Harville style) term ``g^T C g`` added.

    ``g`` is the derivative of the plug-in mean in ``log(theta)`` and ``C`` the Laplace
    covariance of the restricted likelihood at the fitted theta
    (:func:`romkit._theta_mixture.delta_method_variance`); no scale.
    """
    from romkit import _gp
    from romkit._theta_mixture import delta_method_variance

    Xn = k._Xn
    F = _gp.trend_matrix(Xn, k._powers)
    Y = (k.y_train_.reshape(len(Xn), -1) - k._y_mean) / k._y_std
    lo, hi = _gp.check_theta_bounds(k.theta_bounds, Xn.shape[1], "Kriging")
    ladder = _gp.nugget_ladder(len(Xn), None)
    Xtn = (Xt - k._x_mean) / k._x_std
    extra = delta_method_variance(Xn, F, Y, k.corr, ladder, True, k.theta_, lo, hi, Xtn, k._powers)
    mean, std = k.predict(Xt, return_std=True)
    return mean, np.sqrt(std**2 + extra[:, 0] * k._y_std[0] ** 2)


def _copy_times(row, src, dst):
    for key in ("fit_s", "fit_cpu_s", "pred_s", "pred_cpu_s"):
        row[f"{dst}_{key}"] = row[f"{src}_{key}"]


def run(seeds: int, use_smt: bool, functions=None, methods=None) -> pd.DataFrame:
    rows = []
    variants = {m: kw for m, kw in ROMKIT.items() if not methods or m in methods}
    if methods:  # a derived column needs its base variant
        for m in methods:
            if m in DERIVED:
                variants.setdefault(DERIVED[m], ROMKIT[DERIVED[m]])
    variants.setdefault("default", {})
    for name, (f, d) in FUNCTIONS.items():
        if functions and name not in functions:
            continue
        Xt = np.random.default_rng(123).uniform(size=(2000, d))
        yt = f(Xt)
        for per in POINTS_PER_INPUT:
            n = per * d
            for seed in range(seeds):
                X = qmc.LatinHypercube(d=d, seed=seed).random(n)
                y = f(X)
                row = {"function": name, "d": d, "n": n, "seed": seed}
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    for label, kw in variants.items():
                        t, c = time.perf_counter(), time.process_time()
                        k = Kriging(**kw).fit(X, y)
                        row[f"{label}_fit_s"] = time.perf_counter() - t
                        row[f"{label}_fit_cpu_s"] = time.process_time() - c
                        t, c = time.perf_counter(), time.process_time()
                        k.predict(Xt, return_std=True)
                        row[f"{label}_pred_s"] = time.perf_counter() - t
                        row[f"{label}_pred_cpu_s"] = time.process_time() - c
                        rep = calibration_report(k, Xt, yt)
                        if "theta_uncertainty" in kw:
                            row[f"{label}_ess"] = k.theta_ess_
                        for lv in ("50", "90", "95"):
                            row[f"{label}_test_{lv}"] = rep.loc["test", f"coverage_{lv}"]
                            row[f"{label}_loo_{lv}"] = rep.loc["loo", f"coverage_{lv}"]
                        row[f"{label}_rmse"] = float(np.sqrt(np.mean((k.predict(Xt) - yt) ** 2)))
                        if label == "cv":  # the same fit without the Student-t factor
                            mean, std = k.predict(Xt, return_std=True)
                            cov = interval_coverage(yt, mean, std / student_t_factor(n))
                            for lv in ("50", "90", "95"):
                                row[f"cv_rms_test_{lv}"] = cov[f"coverage_{lv}"]
                            row["cv_rms_rmse"] = row["cv_rmse"]
                            _copy_times(row, "cv", "cv_rms")
                        if label in ("cv", "loo", "sel_cv"):
                            # per-level conformal scales from the same held-out z-scores
                            mean, std = k.predict(Xt, return_std=True)
                            plain = std / k.std_scale_
                            conf = conformal_scales(k.calibration_z_, n)
                            for lv, level in LEVELS.items():
                                cov = interval_coverage(yt, mean, plain * conf[lv], levels=(level,))
                                row[f"{label}_conf_test_{lv}"] = cov[f"coverage_{lv}"]
                            row[f"{label}_conf_rmse"] = row[f"{label}_rmse"]
                            _copy_times(row, label, f"{label}_conf")
                        if label == "sel":
                            row["sel_pick"] = k.likelihood_
                        if label == "default":  # the first-order theta term, no refit
                            t, c = time.perf_counter(), time.process_time()
                            mean, std = delta_std(k, Xt)
                            dt, dc = time.perf_counter() - t, time.process_time() - c
                            z = k._loo_standardized()
                            s_loo = max(1.0, float(np.sqrt(np.mean(z**2)))) * student_t_factor(n)
                            for lab, sd in (("delta", std), ("delta_loo", std * s_loo)):
                                cov = interval_coverage(yt, mean, sd)
                                for lv in ("50", "90", "95"):
                                    row[f"{lab}_test_{lv}"] = cov[f"coverage_{lv}"]
                                row[f"{lab}_rmse"] = row["default_rmse"]
                                _copy_times(row, "default", lab)
                                row[f"{lab}_pred_s"] += dt
                                row[f"{lab}_pred_cpu_s"] += dc
                    for lik in ("auto", "ml")[: 2 * (not methods)]:  # REML with an estimate, ML
                        ke = Kriging(noise="estimate", likelihood=lik).fit(X, y)
                        row[f"estimate_{lik}_rmse_ratio"] = (
                            float(np.sqrt(np.mean((ke.predict(Xt) - yt) ** 2)))
                            / row["default_rmse"]
                        )
                    for label, peer in (("smt", smt_krg), ("gpx", smt_gpx))[: 2 * use_smt]:
                        t, c = time.perf_counter(), time.process_time()
                        mean, std = peer(X, y, Xt)  # fit and predict
                        row[f"{label}_fit_s"] = time.perf_counter() - t
                        row[f"{label}_fit_cpu_s"] = time.process_time() - c
                        row[f"{label}_pred_s"] = row[f"{label}_pred_cpu_s"] = 0.0
                        cov = interval_coverage(yt, mean, std)
                        for lv in ("50", "90", "95"):
                            row[f"{label}_test_{lv}"] = cov[f"coverage_{lv}"]
                        row[f"{label}_rmse"] = float(np.sqrt(np.mean((mean - yt) ** 2)))
                rows.append(row)
                shown = [m for m in (*variants, *DERIVED, "smt", "gpx") if f"{m}_test_95" in row]
                print(
                    f"{name:13s} n={n:4d} seed {seed}: 95% coverage "
                    + " ".join(f"{m} {row[f'{m}_test_95']:.2f}" for m in shown),
                    flush=True,
                )
    return pd.DataFrame(rows)


def markdown(df: pd.DataFrame, index: bool = True) -> str:
    """A DataFrame as a markdown table (floats with 3 significant decimals)."""
    d = df.reset_index() if index else df
    fmt = [
        [f"{v:.3f}" if isinstance(v, float) else str(v) for v in row]
        for row in d.itertuples(index=False)
    ]
    lines = ["| " + " | ".join(map(str, d.columns)) + " |", "|" + "---|" * len(d.columns)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in fmt])


def summarize(df: pd.DataFrame, use_smt: bool) -> None:
    methods = [
        m for m in (*ROMKIT, *DERIVED, *(("smt", "gpx") if use_smt else ())) if f"{m}_test_95" in df
    ]
    cols = {f"{m}_test_95": m for m in methods}
    table = df.groupby(["function", "n"], sort=False)[list(cols)].median().rename(columns=cols)
    print("\nTest coverage of the 95 % interval (median over seeds), per function and n:")
    print(markdown(table))
    print("\nSummary over all cases (function x n x seed):")
    out = []
    for m in methods:
        r = {"method": m}
        for lv in ("50", "90", "95"):
            c = df[f"{m}_test_{lv}"]
            r[f"median {lv}%"] = c.median()
        r["min 95%"] = df[f"{m}_test_95"].min()
        r["cases 95% >= 0.80"] = f"{int((df[f'{m}_test_95'] >= 0.8).sum())}/{len(df)}"
        r["median fit+predict s"] = _cost(df, m).median()
        r["cost / default's (wall, CPU)"] = (
            f"{(_cost(df, m) / _cost(df, 'default')).median():.1f}x, "
            f"{(_cost(df, m, 'cpu_') / _cost(df, 'default', 'cpu_')).median():.1f}x"
        )
        ratio = df[f"{m}_rmse"] / df["default_rmse"]
        r["RMSE / default's (median, geo. mean, max)"] = (
            f"{ratio.median():.3f}, {np.exp(np.log(ratio).mean()):.3f}, {ratio.max():.2f}"
        )
        r["LOO median 95%"] = df[f"{m}_loo_95"].median() if f"{m}_loo_95" in df else "-"
        r["median ESS (min)"] = (
            f"{df[f'{m}_ess'].median():.1f} ({df[f'{m}_ess'].min():.1f})"
            if f"{m}_ess" in df
            else "-"
        )
        out.append(r)
    print(markdown(pd.DataFrame(out), index=False))
    if "sel_pick" in df:
        print(f"likelihood='loo' picked: {df['sel_pick'].value_counts().to_dict()}")
    for lik in ("auto", "ml")[: 2 * ("estimate_ml_rmse_ratio" in df)]:
        r = df[f"estimate_{lik}_rmse_ratio"]
        print(
            f"noise='estimate', likelihood={lik!r} on noiseless data: test RMSE / default's "
            f"median {r.median():.2f}, max {r.max():.2f}, worse than 1.1x in "
            f"{int((r > 1.1).sum())}/{len(r)} cases"
        )


def _cost(df, m, kind=""):
    """Fit plus one predict (with std at the test points) of method ``m``, wall or CPU."""
    return df[f"{m}_fit_{kind}s"] + df[f"{m}_pred_{kind}s"]


def smooth3(X):
    return np.sin(3 * X[:, 0]) + np.cos(2 * X[:, 1]) * X[:, 2] + X[:, 2] ** 2


#: functions with known noise for ``--noise-seeds``: (function, d, noise std, Kriging keywords)
NOISY = {
    "Branin + N(0, 5^2)": (branin, 2, 5.0, {}),
    "Branin + N(0, 1)": (branin, 2, 1.0, {}),
    "smooth 3-D + N(0, 0.1^2)": (smooth3, 3, 0.1, {}),
    "Friedman + N(0, 1)": (friedman, 5, 1.0, {}),
    "Friedman + N(0, 0.3^2)": (friedman, 5, 0.3, {}),
    "Friedman + N(0, 1), poly=2": (friedman, 5, 1.0, {"poly": 2}),
}
#: likelihoods compared in ``--noise-seeds`` (each function row is run with both)
NOISE_LIKELIHOODS = ("ml", "reml")


def noise_seeds(seeds: int, n: int = 60) -> None:
    """Noise variance estimated by ``Kriging(noise="estimate")`` over ``seeds`` designs."""
    rows = []
    for (name, (f, d, sd, kw)), lik in itertools.product(NOISY.items(), NOISE_LIKELIHOODS):
        Xt = np.random.default_rng(123).uniform(size=(1000, d))
        ft = f(Xt)
        est, draws, rmse, cover = [], [], [], []
        for seed in range(seeds):
            X = qmc.LatinHypercube(d=d, seed=seed).random(n)
            e = np.random.default_rng(seed).normal(0.0, sd, n)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                k = Kriging(noise="estimate", likelihood=lik, **kw).fit(X, f(X) + e)
                mean, std = k.predict(Xt, return_std=True)
            est.append(k.noise_ / sd**2)
            draws.append(np.var(e) / sd**2)
            rmse.append(np.sqrt(np.mean((mean - ft) ** 2)) / sd)
            cover.append(interval_coverage(ft, mean, std)["coverage_95"])
        est, draws = np.array(est), np.array(draws)
        rows.append(
            {
                "function": name,
                "likelihood": lik,
                "median var / truth": np.median(est),
                "min": est.min(),
                "max": est.max(),
                "var outside 25 %": f"{int(np.sum(np.abs(est - 1) > 0.25))}/{seeds}",
                "std outside 25 %": f"{int(np.sum(np.abs(np.sqrt(est) - 1) > 0.25))}/{seeds}",
                "noise draws' var outside 25 %": (
                    f"{int(np.sum(np.abs(draws - 1) > 0.25))}/{seeds}"
                ),
                "median latent RMSE / noise std": np.median(rmse),
                "median latent 95% coverage": np.median(cover),
            }
        )
        print(f"{name} {lik}: done", flush=True)
    print(f"\nKriging(noise='estimate') at n = {n}, {seeds} designs per function:")
    print(markdown(pd.DataFrame(rows), index=False))


def main():
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument(
        "--threads", type=int, default=1, help="BLAS threads for all libraries (default 1)"
    )
    ap.add_argument("--no-smt", action="store_true")
    ap.add_argument("--csv", help="write the per-case table here")
    ap.add_argument("--functions", nargs="*", default=None, help="subset of the functions")
    ap.add_argument(
        "--methods",
        nargs="*",
        default=None,
        help=f"subset of the romkit variants ({', '.join([*ROMKIT, *DERIVED])}); the "
        "default is always run (the reference of the ratios)",
    )
    ap.add_argument(
        "--theta-draws",
        type=int,
        default=None,
        help="importance draws of theta_uncertainty='mixture' (default: the library's)",
    )
    ap.add_argument(
        "--noise-seeds",
        type=int,
        default=0,
        help="only measure the noise estimate at n = 60 over this many designs",
    )
    ap.add_argument(
        "--theta-truncate",
        type=float,
        default=None,
        help="restrict the mixture's posterior to the Laplace ellipsoid of this mass",
    )
    ap.add_argument(
        "--theta-prior",
        choices=("jointly_robust", "flat"),
        default=None,
        help="prior of log(theta) in the mixture (default: the library's)",
    )
    ap.add_argument(
        "--sobol-shift",
        type=int,
        default=0,
        help="add this to the seed of the mixture's scrambled Sobol draws (the fits are unchanged)",
    )
    args = ap.parse_args()
    if args.noise_seeds:
        with threadpool_limits(args.threads, user_api="blas"):
            noise_seeds(args.noise_seeds)
        return
    if args.theta_draws:
        from romkit import _theta_mixture

        _theta_mixture.THETA_DRAWS = args.theta_draws
    if args.theta_truncate:
        from romkit import _theta_mixture

        _theta_mixture.TRUNCATION = args.theta_truncate
    if args.theta_prior:
        from romkit import _theta_mixture

        _theta_mixture.PRIOR = args.theta_prior
    if args.sobol_shift:
        from romkit import _theta_mixture

        build = _theta_mixture.build_mixture

        def shifted(*a, seed, **kw):
            return build(*a, seed=seed + args.sobol_shift, **kw)

        _theta_mixture.build_mixture = shifted
    with threadpool_limits(args.threads, user_api="blas"):
        df = run(args.seeds, not args.no_smt, args.functions, args.methods)
    if args.csv:
        df.to_csv(args.csv, index=False)
    summarize(df, not args.no_smt)


if __name__ == "__main__":
    main()

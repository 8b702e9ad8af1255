"""Multi-fidelity problem suite: romkit (Multi-Level) CoKriging vs SMT MFK and MFCK vs Kriging.

Published two-fidelity test functions with known formulas, several designs (seeds) each,
all models side by side in one run on the same designs:

* Forrester 1-D (Forrester, Sobester & Keane 2007, Proc. R. Soc. A 463, 3251-3269):
  ``f_e = (6x - 2)^2 sin(12x - 4)``, ``f_c = 0.5 f_e + 10 (x - 0.5) - 5`` on [0, 1].
* Branin 2-D, two of the three levels of Perdikaris et al. (2017, Proc. R. Soc. A 473,
  20160751), as in emukit's ``multi_fidelity_branin_function``: ``f_e = branin(x) / 100``,
  ``f_c = (10 sqrt(branin(x - 2)) + 2 (x1 - 0.5) - 3 (3 x2 - 1) - 1) / 100`` on
  [-5, 10] x [0, 15].
* Park (1991) 4-D with the low-fidelity form of Xiong, Qian & Wu (2013, Technometrics 55,
  37-46): ``f_e = x1/2 [sqrt(1 + (x2 + x3^2) x4 / x1^2) - 1] + (x1 + 3 x4) exp(1 + sin x3)``,
  ``f_c = (1 + sin(x1) / 10) f_e - 2 x1 + x2^2 + x3^2 + 0.5`` on [0, 1]^4 (x1 >= 0.01).
* Borehole 8-D (Morris, Mitchell & Ylvisaker 1993) with the low-fidelity form of Xiong et
  al. (2013): ``f_e = 2 pi Tu (Hu - Hl) / (ln(r/rw) (1 + 2 L Tu / (ln(r/rw) rw^2 Kw) + Tu/Tl))``,
  ``f_c = 5 Tu (Hu - Hl) / (ln(r/rw) (1.5 + 2 L Tu / (ln(r/rw) rw^2 Kw) + Tu/Tl))``.
* Hartmann-3 (Dixon & Szego 1978), two-fidelity form of emukit's
  ``multi_fidelity_hartmann_3d`` (high and low levels): ``f = sum_i a_i exp(-sum_j A_ij
  (x_j - P_ij)^2)`` with ``a_e = (1, 1.2, 3, 3.2)`` and ``a_c = a_e + 2 (0.01, -0.01, -0.1,
  0.1)`` on [0, 1]^3.

* Currin 2-D (Currin et al. 1991) with the averaged low-fidelity form of Xiong et al. (2013),
  one of the emukit benchmark designs below.
* Three levels (emukit): Branin's lowest level ``f_l(x) = f_m(1.2 (x + 2)) - 3 x2 + 1``
  (in the units of ``branin / 100``) below ``f_c`` (the medium level) and ``f_e``;
  Hartmann-3 with ``a_e + 2 delta``, ``a_e + delta`` and ``a_e``.

Designs: by default non-nested, a Latin hypercube of ``n_e`` expensive sites and an
independent one of ``n_c`` cheap sites; ``--nested``: a Latin hypercube of ``n_e`` expensive
sites and one of ``n_c - n_e`` further cheap sites, the cheap function also evaluated at the
expensive sites (as MFK wants); with three levels each level is its own Latin hypercube.
Besides the suite's own sizes, the emukit benchmark designs: Currin 12/5, Park 30/5,
Borehole 60/5, Branin 80/30/10 and Hartmann-3 80/40/20 (three levels), and Branin 30/10
(its medium and high levels) and Hartmann-3 80/20 (its low and high levels). Models: SMT
MFK and MFCK (both at their defaults, ``theta0 = 1``, given every level), romkit
``CoKriging`` (two levels) or ``MultiLevelCoKriging`` (three) at their defaults and in the
other rho modes, and single-fidelity Kriging of the expensive data. The SMT results are
cached in ``bench_mf_suite_peers.csv`` beside this script (one row per problem, seed,
design kind, model and SMT version), so a rerun refits only romkit (``--no-cache``: all).
Forrester uses its classic fixed design (X_e = {0, 0.4, 0.6, 1}, 11 cheap points) for seed 0
and random designs of the same sizes otherwise. Error: hold-out RMSE over 1000 uniform points
divided by the standard deviation of f_e there. Table: median over seeds (and min-max), median
fit wall time and process CPU time (cached peer results: wall time only), and the ratio of the
median RMSE to the better of MFK's and MFCK's.

Run:  python benchmarks/bench_mf_suite.py [--quick] [--seeds 5] [--emukit | --suite] [--nested]
      [--peers-only | --cached-peers-only] [--no-cache] [--cheap-level]
"""

from __future__ import annotations

import argparse
import csv
import functools
import os
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from romkit import CoKriging, Kriging, MultiLevelCoKriging


# ------------------------------------------------------------------ problems
def forrester_e(X):
    x = X[:, 0]
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def forrester_c(X):
    return 0.5 * forrester_e(X) + 10 * (X[:, 0] - 0.5) - 5


def _branin(X):
    x1, x2 = X[:, 0], X[:, 1]
    b, c, r, s, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 6.0, 10.0, 1 / (8 * np.pi)
    return (x2 - b * x1**2 + c * x1 - r) ** 2 + s * (1 - t) * np.cos(x1) + s


def branin_e(X):
    return _branin(X) / 100.0


def branin_c(X):
    x1, x2 = X[:, 0], X[:, 1]
    return (10.0 * np.sqrt(_branin(X - 2.0)) + 2 * (x1 - 0.5) - 3 * (3 * x2 - 1) - 1) / 100.0


def park_e(X):
    x1, x2, x3, x4 = X.T
    return x1 / 2 * (np.sqrt(1 + (x2 + x3**2) * x4 / x1**2) - 1) + (x1 + 3 * x4) * np.exp(
        1 + np.sin(x3)
    )


def park_c(X):
    x1, x2, x3, _ = X.T
    return (1 + np.sin(x1) / 10) * park_e(X) - 2 * x1 + x2**2 + x3**2 + 0.5


def _borehole(X, a, b):
    rw, r, tu, hu, tl, hl, L, kw = X.T
    lg = np.log(r / rw)
    return a * tu * (hu - hl) / (lg * (b + 2 * L * tu / (lg * rw**2 * kw) + tu / tl))


def borehole_e(X):
    return _borehole(X, 2 * np.pi, 1.0)


def borehole_c(X):
    return _borehole(X, 5.0, 1.5)


def currin_e(X):
    x1, x2 = X[:, 0], np.maximum(X[:, 1], 1e-12)
    num = 2300 * x1**3 + 1900 * x1**2 + 2092 * x1 + 60
    return (1 - np.exp(-1 / (2 * x2))) * num / (100 * x1**3 + 500 * x1**2 + 4 * x1 + 20)


def currin_c(X):
    out = 0.0
    for s1, s2 in ((0.05, 0.05), (0.05, -0.05), (-0.05, 0.05), (-0.05, -0.05)):
        Z = np.column_stack([X[:, 0] + s1, np.maximum(0.0, X[:, 1] + s2)])
        out = out + currin_e(Z)
    return out / 4


_HA = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
_HP = 1e-4 * np.array(
    [[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]]
)
_HALPHA = np.array([1.0, 1.2, 3.0, 3.2])
_HDELTA = np.array([0.01, -0.01, -0.1, 0.1])


def _hartmann3(X, alpha):
    d2 = np.einsum("ij,nij->ni", _HA, (X[:, None, :] - _HP[None]) ** 2)
    return np.exp(-d2) @ alpha


def hartmann_e(X):
    return _hartmann3(X, _HALPHA)


def hartmann_c(X):
    return _hartmann3(X, _HALPHA + 2 * _HDELTA)


def branin_low(X):
    """Lowest level of emukit's three-level Branin: ``f_m(1.2 (x + 2)) - 3 x2 + 1``."""
    return branin_c(1.2 * (X + 2.0)) - 3.0 * X[:, 1] / 100.0 + 1.0 / 100.0


def hartmann_mid(X):
    return _hartmann3(X, _HALPHA + _HDELTA)


#: name -> (level functions lowest fidelity first, bounds, level sizes)
PROBLEMS = {
    "Forrester": ((forrester_c, forrester_e), [[0.0, 1.0]], (11, 4)),
    "Branin": ((branin_c, branin_e), [[-5.0, 10.0], [0.0, 15.0]], (30, 8)),
    "Park": ((park_c, park_e), [[0.01, 1.0]] * 4, (60, 15)),
    "Borehole": (
        (borehole_c, borehole_e),
        [
            [0.05, 0.15],
            [100, 50000],
            [63070, 115600],
            [990, 1110],
            [63.1, 116],
            [700, 820],
            [1120, 1680],
            [9855, 12045],
        ],
        (80, 20),
    ),
    "Hartmann-3": ((hartmann_c, hartmann_e), [[0.0, 1.0]] * 3, (40, 12)),
}


#: the emukit benchmark designs; Branin and Hartmann-3 as two levels (the upper two of
#: Branin's three, the lowest and highest of Hartmann's) and as all three
EMUKIT = {
    "Currin 12/5": ((currin_c, currin_e), [[0.0, 1.0]] * 2, (12, 5)),
    "Park 30/5": PROBLEMS["Park"][:2] + ((30, 5),),
    "Borehole 60/5": PROBLEMS["Borehole"][:2] + ((60, 5),),
    "Branin 30/10": PROBLEMS["Branin"][:2] + ((30, 10),),
    "Branin 80/30/10": ((branin_low, branin_c, branin_e), PROBLEMS["Branin"][1], (80, 30, 10)),
    "Hartmann-3 80/20": PROBLEMS["Hartmann-3"][:2] + ((80, 20),),
    "Hartmann-3 80/40/20": (
        (hartmann_c, hartmann_mid, hartmann_e),
        PROBLEMS["Hartmann-3"][1],
        (80, 40, 20),
    ),
}
ALL = {**PROBLEMS, **EMUKIT}


def design(name, seed, nested=False):
    """Training levels (lowest fidelity first) and test data.

    Non-nested: each level is its own Latin hypercube (seeds ``100 + seed`` for the top
    level, ``200 + seed`` for the one below, ...); nested: each lower level holds the
    sites of the level above plus a Latin hypercube of further sites.
    """
    fs, bounds, ns = ALL[name]
    b = np.asarray(bounds, dtype=float)
    d = b.shape[0]
    L = len(ns)
    if name == "Forrester" and seed == 0:
        sites = [np.linspace(0, 1, 11)[:, None], np.array([0.0, 0.4, 0.6, 1.0])[:, None]]
    else:
        sites = [None] * L
        for k in range(L - 1, -1, -1):  # top level first
            s = 100 * (L - k) + seed
            if nested and k < L - 1:
                extra = qmc.LatinHypercube(d=d, seed=s).random(ns[k] - ns[k + 1])
                sites[k] = np.vstack([sites[k + 1], qmc.scale(extra, b[:, 0], b[:, 1])])
            else:
                u = qmc.LatinHypercube(d=d, seed=s).random(ns[k])
                sites[k] = qmc.scale(u, b[:, 0], b[:, 1])
    levels = [(X, f(X)) for X, f in zip(sites, fs)]
    rng = np.random.default_rng(999)
    Xt = b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((1000, d))
    return levels, Xt, fs[-1](Xt)


# ------------------------------------------------------------------ models
def _smt_levels(sm, levels):
    for k, (X, y) in enumerate(levels[:-1]):
        sm.set_training_values(X, y[:, None], name=k)
    sm.set_training_values(levels[-1][0], levels[-1][1][:, None])
    sm.train()
    return lambda X: sm.predict_values(X)[:, 0]


def smt_mfk(levels):
    from smt.applications.mfk import MFK

    return _smt_levels(MFK(theta0=[1.0] * levels[0][0].shape[1], print_global=False), levels)


def smt_mfck(levels):
    from smt.applications.mfck import MFCK

    return _smt_levels(MFCK(theta0=[1.0] * levels[0][0].shape[1], print_global=False), levels)


def smt_krg(levels):
    from smt.surrogate_models import KRG

    Xe, ye = levels[-1]
    sm = KRG(print_global=False)
    sm.set_training_values(Xe, ye[:, None])
    sm.train()
    return lambda X: sm.predict_values(X)[:, 0]


def romkit_ck(rho=None, **kw):
    """romkit's co-Kriging of all levels (two: ``CoKriging``, more: ``MultiLevelCoKriging``)."""
    if rho is not None:
        kw["rho"] = rho

    def fit(levels):
        if len(levels) == 2:
            (Xc, yc), (Xe, ye) = levels
            return CoKriging(**kw).fit(Xc, yc, Xe, ye).predict
        return MultiLevelCoKriging(**kw).fit(levels).predict

    return fit


def romkit_kriging(levels):
    return Kriging().fit(*levels[-1]).predict


#: peers whose results are cached in ``PEER_CACHE`` (they are the slow ones)
PEERS = {"SMT MFK": smt_mfk, "SMT MFCK": smt_mfck, "KRG of f_e (SMT)": smt_krg}
MODELS = {
    **{k: PEERS[k] for k in ("SMT MFK", "SMT MFCK")},
    "romkit CoKriging() (default)": romkit_ck(),
    "romkit joint": romkit_ck("joint"),
    "romkit joint, no discrepancy prior": romkit_ck(discrepancy_prior=None),
    "romkit joint, selection='likelihood'": romkit_ck(selection="likelihood"),
    "romkit joint, selection='loo'": romkit_ck("joint", selection="loo"),
    "romkit joint, poly_diff=1": romkit_ck(poly_diff=1),
    "romkit mle (recursive)": romkit_ck("mle"),
    "romkit ls": romkit_ck("ls"),
    "romkit fast, poly_diff=1": romkit_ck("fast", poly_diff=1),
    "Kriging of f_e (romkit)": romkit_kriging,
    "KRG of f_e (SMT)": smt_krg,
}

#: the peers' results, one row per problem, seed, design kind and model
PEER_CACHE = Path(__file__).with_name("bench_mf_suite_peers.csv")
_CACHE_FIELDS = ("problem", "seed", "nested", "model", "rmse", "fit_s", "smt")


def load_cache(path=PEER_CACHE):
    if not path.exists():
        return {}
    with path.open(newline="") as fh:
        return {
            (r["problem"], int(r["seed"]), r["nested"] == "True", r["model"], r["smt"]): (
                float(r["rmse"]),
                float(r["fit_s"]),
            )
            for r in csv.DictReader(fh)
        }


def append_cache(row, path=PEER_CACHE):
    new = not path.exists()
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=_CACHE_FIELDS)
        if new:
            w.writeheader()
        w.writerow(dict(zip(_CACHE_FIELDS, row)))
        fh.flush()
        os.fsync(fh.fileno())


def run(seeds, problems, nested=False, models=None, cache=True, cached_only=False):
    import smt

    cached = load_cache() if cache else {}
    rows = []
    for name in problems:
        for seed in range(seeds):
            levels, Xt, yt = design(name, seed, nested)
            for model, fit in MODELS.items():
                if models and model not in models:
                    continue
                key = (name, seed, nested, model, smt.__version__)
                if model in PEERS and key in cached:
                    err, t = cached[key]
                    rows.append((name, seed, model, err, t, np.nan))  # CPU time not cached
                    continue
                if model in PEERS and cached_only:
                    continue
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        pred = fit(levels)
                    t, cpu = time.perf_counter() - t0, time.process_time() - c0
                    err = float(np.sqrt(np.mean((pred(Xt) - yt) ** 2)) / np.std(yt))
                except Exception as exc:  # a failing model is a result
                    t, cpu, err = np.nan, np.nan, np.nan
                    print(f"  {name} seed {seed} {model}: {type(exc).__name__} {str(exc)[:70]}")
                rows.append((name, seed, model, err, t, cpu))
                if model in PEERS and cache:
                    append_cache(key[:4] + (err, t, smt.__version__))
                print(
                    f"    {name} seed {seed} {model}: RMSE {err:.4g}, {t:.2f} s ({cpu:.2f} s CPU)",
                    flush=True,
                )
            print(f"  {name} seed {seed} done", flush=True)
    return rows


def table(rows, problems):
    print(
        "\n| problem | model | median rel. RMSE | min - max | median fit s | median CPU s "
        "| RMSE / best of MFK, MFCK |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in problems:
        res = {
            m: np.array([r[3:] for r in rows if r[0] == name and r[2] == m])
            for m in MODELS
            if any(r[0] == name and r[2] == m for r in rows)
        }
        refs = [np.nanmedian(res[m][:, 0]) for m in ("SMT MFK", "SMT MFCK") if m in res]
        ref = np.nanmin(refs) if refs else np.nan
        for m, a in res.items():
            e, t, c = a[:, 0], a[:, 1], a[:, 2]
            if np.all(np.isnan(e)):
                print(f"| {name} | {m} | failed | - | - | - | - |")
                continue
            cpu = "-" if np.all(np.isnan(c)) else f"{np.nanmedian(c):.2f}"
            print(
                f"| {name} | {m} | {np.nanmedian(e):.4f} | {np.nanmin(e):.4f} - "
                f"{np.nanmax(e):.4f} | {np.nanmedian(t):.2f} | {cpu} "
                f"| {np.nanmedian(e) / ref:.2f} |"
            )


def paired(rows, problems, n_boot=10000):
    """Paired by design: each romkit model against the better peer (by median) on the same seeds.

    Wins (designs where the model's error is below the peer's), the two-sided sign test's
    p-value, the geometric mean of the per-design error ratios with its bootstrap 95 %
    interval, and the ratio of the medians with its bootstrap 95 % interval (the designs
    resampled with replacement, pairs kept; ``n_boot`` draws, fixed seed).
    """
    from scipy.stats import binomtest

    print(
        "\n| problem | model | vs | designs | wins | sign test p | geo. mean ratio (95 % CI) "
        "| median ratio (95 % CI) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for name in problems:
        by = {}
        for r in rows:
            if r[0] == name and np.isfinite(r[3]):
                by.setdefault(r[2], {})[r[1]] = r[3]
        peers = [m for m in ("SMT MFK", "SMT MFCK") if m in by]
        if not peers:
            continue
        ref = min(peers, key=lambda m: np.median(list(by[m].values())))
        for m, errs in by.items():
            if m in PEERS:
                continue
            seeds = sorted(set(errs) & set(by[ref]))
            if len(seeds) < 2:
                continue
            a = np.array([errs[s] for s in seeds])
            b = np.array([by[ref][s] for s in seeds])
            wins = int(np.sum(a < b))
            p = binomtest(wins, len(seeds), 0.5).pvalue
            idx = rng.integers(0, len(seeds), (n_boot, len(seeds)))
            lr = np.log(a / b)
            gm = np.exp(np.percentile(lr[idx].mean(axis=1), [2.5, 97.5]))
            mr = np.percentile(np.median(a[idx], axis=1) / np.median(b[idx], axis=1), [2.5, 97.5])
            print(
                f"| {name} | {m} | {ref} | {len(seeds)} | {wins} | {p:.2f} "
                f"| {np.exp(lr.mean()):.2f} ({gm[0]:.2f} - {gm[1]:.2f}) "
                f"| {np.median(a) / np.median(b):.2f} ({mr[0]:.2f} - {mr[1]:.2f}) |"
            )


def _log_posterior(fit, scale):
    """Log-likelihood of a joint fit minus its discrepancy prior (the objective maximized)."""
    from romkit import _mf_joint

    if scale is None:
        return fit.loglik
    L, d = fit.theta.shape
    p = np.concatenate([np.log(fit.theta).ravel(), fit.rho, np.log(fit.lam[1:])])
    return fit.loglik - _mf_joint.smoothness_penalty(p, L, d, scale)[0]


def peer_point(problems, seeds, n_rho=33):
    """SMT MFK's hyperparameters inside romkit's joint model, two-level designs.

    Per design: the default's error, MFK's, Kriging of the expensive points'; MFK's
    correlation parameters and ``rho`` put into romkit's joint model (the variance ratio
    maximizing the posterior on a grid, no other optimization): their log posterior minus
    the default's optimum and the hold-out error of romkit's predictor there; the default
    objective maximized from MFK's point (the error of the optimum it reaches); and the
    cheap function known exactly: the error of a Kriging of ``y_e - rho f_c(X_e)`` at the
    default's ``rho`` and its range over ``n_rho`` values of ``rho`` in [0.6, 1.4] (how much
    the error of the discrepancy fit moves with ``rho`` alone).
    """
    from smt.applications.mfk import MFK

    from romkit import _gp, _mf_joint

    print(
        "\n| design | seed | default | SMT MFK | Kriging of f_e | MFK's point: log lik. / log "
        "post. - default's | romkit predictor at MFK's point | refit from MFK's point (log post. "
        "- default's) | exact f_c, default's rho | exact f_c, rho in [0.6, 1.4] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in problems:
        for seed in range(seeds):
            levels, Xt, yt = design(name, seed)
            if len(levels) != 2:
                continue
            (Xc, yc), (Xe, ye) = levels

            def err(p, yt=yt):
                return float(np.sqrt(np.mean((p - yt) ** 2)) / np.std(yt))

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ck = CoKriging().fit(Xc, yc, Xe, ye)
                J = ck.joint_
                if J is None:
                    continue
                d = Xc.shape[1]
                mfk = MFK(theta0=[1.0] * d, print_global=False)
                mfk.set_training_values(Xc, yc[:, None], name=0)
                mfk.set_training_values(Xe, ye[:, None])
                mfk.train()
                # SMT's theta is on its own input scaling; all its levels share one y scaling,
                # so the first coefficient of its level-1 trend is rho in the units of the data
                scale = (J.x_std / mfk.X_scale) ** 2
                theta = np.vstack([np.asarray(mfk.optimal_theta[k]) * scale for k in (0, 1)])
                rho = np.array([float(np.ravel(mfk.optimal_par[1]["beta"])[0])])
                lo, hi = _gp.check_theta_bounds((1e-6, 1e2), d, "bench")

                # the joint model from MFK's theta and rho, process variances (var, lam var)
                joint = functools.partial(
                    _mf_joint.fit_joint,
                    [Xc, Xe],
                    [yc[:, None], ye[:, None]],
                    powers=J.powers,
                    corr=J.corr,
                    lo=lo,
                    hi=hi,
                    ladder=_gp.nugget_ladder(len(J.level), None),
                )
                best = None
                for lam in np.geomspace(1e-4, 1e2, 61):
                    start = (theta, rho, np.var(yc) * np.array([1.0, lam]))
                    f = joint(starts=[start], optimize=False)
                    if f is not None:
                        lp = _log_posterior(f, ck.discrepancy_prior)
                        if best is None or lp > best[0]:
                            best = (lp, f, lam)
                gap = best[0] - _log_posterior(J, ck.discrepancy_prior)
                gap_lik = best[1].loglik - J.loglik
                at_mfk = err(_mf_joint.predict(best[1], Xt)[:, 0])
                # the default's objective maximized from MFK's point as its only start
                refit = joint(
                    starts=[(theta, rho, np.var(yc) * np.array([1.0, best[2]]))],
                    smoothness=ck.discrepancy_prior,
                )
                at_refit = err(_mf_joint.predict(refit, Xt)[:, 0])
                gap_refit = _log_posterior(refit, ck.discrepancy_prior) - _log_posterior(
                    J, ck.discrepancy_prior
                )
                # the cheap function known exactly: Kriging of y_e - rho f_c(X_e), rho = the
                # default's, and the spread of that error over rho in [0.6, 1.4]
                fc = ALL[name][0][0]

                def exact(r, fc=fc, Xe=Xe, ye=ye, Xt=Xt):
                    return err(r * fc(Xt) + Kriging().fit(Xe, ye - r * fc(Xe)).predict(Xt))

                at_rho = exact(ck.rho_)
                spread = [exact(r) for r in np.linspace(0.6, 1.4, n_rho)]
                own = err(Kriging().fit(Xe, ye).predict(Xt))
            print(
                f"| {name} | {seed} | {err(ck.predict(Xt)):.4f} | "
                f"{err(mfk.predict_values(Xt)[:, 0]):.4f} | {own:.4f} | "
                f"{gap_lik:+.2f} / {gap:+.2f} | {at_mfk:.4f} | {at_refit:.4f} ({gap_refit:+.2f}) | "
                f"{at_rho:.4f} | {min(spread):.4f} - {max(spread):.4f} |",
                flush=True,
            )


def cheap_level(problems, seeds):
    """The cheap level alone: hold-out RMSE on ``f_c`` (over its std) of romkit's Kriging of
    the cheap data, of the joint default's level-0 predictor and of SMT MFK's level 0."""
    from smt.applications.mfk import MFK

    from romkit import _mf_joint

    print("\n| design | seed | romkit Kriging of f_c | joint default, level 0 | SMT MFK level 0 |")
    print("|---|---|---|---|---|")
    for name in problems:
        for seed in range(seeds):
            levels, Xt, _ = design(name, seed)
            if len(levels) != 2:
                continue
            (Xc, yc), (Xe, ye) = levels
            fc = ALL[name][0][0](Xt)

            def err(p, fc=fc):
                return float(np.sqrt(np.mean((p - fc) ** 2)) / np.std(fc))

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                own = err(Kriging().fit(Xc, yc).predict(Xt))
                ck = CoKriging().fit(Xc, yc, Xe, ye)
                joint = err(_mf_joint.predict(ck.joint_, Xt, top=0)[:, 0]) if ck.joint_ else np.nan
                mfk = MFK(theta0=[1.0] * Xc.shape[1], print_global=False)
                mfk.set_training_values(Xc, yc[:, None], name=0)
                mfk.set_training_values(Xe, ye[:, None])
                mfk.train()
                # SMT's (private) per-level predictor: level 0 is the cheap Kriging
                lvl0 = err(mfk._predict_intermediate_values(Xt, 1)[:, 0])
            print(f"| {name} | {seed} | {own:.4f} | {joint:.4f} | {lvl0:.4f} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="designs per problem (default 5)")
    ap.add_argument("--quick", action="store_true", help="3 designs per problem")
    ap.add_argument("--problems", nargs="*", default=None, help="default: all (suite + emukit)")
    ap.add_argument("--suite", action="store_true", help="only the suite's own designs")
    ap.add_argument("--emukit", action="store_true", help="only the emukit designs")
    ap.add_argument("--nested", action="store_true", help="cheap design contains X_e")
    ap.add_argument("--models", nargs="*", default=None, help="subset of the model names")
    ap.add_argument("--peers-only", action="store_true", help="only the (cached) SMT peers")
    ap.add_argument("--no-cache", action="store_true", help="refit the peers, write no cache")
    ap.add_argument(
        "--cached-peers-only", action="store_true", help="peers: only their cached results"
    )
    ap.add_argument(
        "--paired",
        action="store_true",
        help="also the paired statistics of each romkit model against the better peer",
    )
    ap.add_argument(
        "--peer-point",
        action="store_true",
        help="only SMT MFK's hyperparameters inside romkit's joint model, two-level designs",
    )
    ap.add_argument(
        "--cheap-level",
        action="store_true",
        help="only the cheap level's accuracy (romkit vs MFK's level 0), two-level designs",
    )
    args = ap.parse_args(argv)
    if args.peers_only:
        args.models = list(PEERS)
    seeds = 3 if args.quick else args.seeds
    if args.problems is None:
        args.problems = list(PROBLEMS) if args.suite else list(EMUKIT) if args.emukit else list(ALL)
    import smt

    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}, SMT {smt.__version__}")
    print("designs:", "nested" if args.nested else "non-nested")
    if args.cheap_level:
        cheap_level(args.problems, seeds)
        return
    if args.peer_point:
        peer_point(args.problems, seeds)
        return
    rows = run(
        seeds,
        args.problems,
        args.nested,
        args.models,
        cache=not args.no_cache,
        cached_only=args.cached_peers_only,
    )
    table(rows, args.problems)
    if args.paired:
        paired(rows, args.problems)


if __name__ == "__main__":
    main()

"""Dynamics harness: every romkit dynamic model and the baselines on every data set.

Usage:
    python benchmarks/bench_dynamics_harness.py [--out DIR] [--quick] [--no-sysidentpy]

Data sets (romkit.datasets, same split and score for every method): Silverbox (real
measurements), the Sec. 6.3 nonlinear mass-spring-damper (cases 1 and 2), and a
Wiener-Hammerstein system (exact second-order Volterra, output noise 0.02).

Methods (each with its documented settings, the same on every data set except the
record-length dependent ones listed in ``SETTINGS``):
  ARX       linear ARX(4,4) by least squares, free-run (the baseline);
  CV / Vol  StepResponseModel / TimeVolterra from a simulator (only where one exists:
            the Wiener-Hammerstein system and the MSD, whose 500 Hz input is held over
            the two 1 ms Euler steps of a sample);
  ED / EDV  EffectiveDynamics(order=1 / 2) with the library defaults (tail="fit",
            causal, output offset fitted), long records cut by segment_record; on
            the MSD maneuvers (test records of the training length) causal=False;
  TC / TC2  RegularizedVolterra(order=1 / 2), TC prior, marginal likelihood;
  NARX      SysIdentPy FROLS polynomial NARX, when installed (the peer).

Writes ``leaderboard.csv`` (free-run RMSE in the data set's unit, fit time in s) and
``leaderboard.png`` (RMSE relative to ARX, per data set and test) into ``--out``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from romkit.datasets import load_msd, load_silverbox, make_wiener_hammerstein
from romkit.dynamics import (
    EffectiveDynamics,
    IdentifiabilityWarning,
    RegularizedVolterra,
    StepResponseModel,
    TimeVolterra,
    segment_record,
)

# record-length dependent settings per data set: segment length / hop / warm-up for ED and
# EDV on long records, the EDV band (Hz; cycles per sample where dt = 1), the kernel
# memories of the TC models; causal=False (the documented choice for test records of the
# training length, i.e. maneuvers) for the MSD, the causal default on long records
SETTINGS = {
    "silverbox": dict(length=256, hop=64, warmup=128, band_hz=48.0, ridge=1e-3, memory=200, m2=10),
    "msd_case1": dict(length=None, band_hz=50.0, ridge=1e-6, memory=100, m2=15, causal=False),
    "msd_case2": dict(length=None, band_hz=50.0, ridge=1e-6, memory=100, m2=15, causal=False),
    "wiener_hammerstein": dict(
        length=128, hop=32, warmup=49, band_hz=0.15, ridge=0.0, memory=49, m2=12
    ),
}


# ------------------------------------------------------------------------ baselines
def fit_arx(Us, Ys, na=4, nb=4):
    """Least-squares ARX(na, nb) over all records; returns (b, a) of the free-run filter."""
    rows, rhs = [], []
    p = max(na, nb)
    for u, y in zip(Us, Ys):
        u, y = u[:, 0], y[:, 0]
        cols = [-y[p - 1 - i : len(y) - 1 - i] for i in range(na)]
        cols += [u[p - i : len(u) - i] for i in range(nb)]
        cols.append(np.ones(len(y) - p))
        rows.append(np.column_stack(cols))
        rhs.append(y[p:])
    theta = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    a = np.r_[1.0, theta[:na]]
    return theta[na : na + nb], a, theta[-1]


def arx_predict(model, u):
    b, a, c = model
    return (signal.lfilter(b, a, u[:, 0]) + c / a.sum())[:, None]


def sysidentpy_narx(Us, Ys):
    from sysidentpy.basis_function import Polynomial
    from sysidentpy.model_structure_selection import FROLS
    from sysidentpy.parameter_estimation import LeastSquares

    m = FROLS(
        ylag=2,
        xlag=2,
        basis_function=Polynomial(degree=3),
        estimator=LeastSquares(),
        order_selection=False,
        n_terms=15,
    )
    m.fit(X=np.vstack(Us), y=np.vstack(Ys))
    return m


def narx_predict(m, u, y_init):
    return m.predict(X=u, y=y_init[: m.max_lag])[-u.shape[0] :]


# ---------------------------------------------------------------------- simulators
def simulator(bench):
    """A simulator ``u (n, 1) -> y (n, 1)`` at the data set's sample rate, or None."""
    if bench.name == "wiener_hammerstein":
        from romkit.datasets._core import _wh_simulate

        return lambda u: _wh_simulate(np.asarray(u, float).reshape(-1, 1), 0.5)
    if bench.name.startswith("msd"):
        from fsji_cases.msd import MSDSystem

        system = MSDSystem()

        def sim(u):
            force = np.repeat(np.asarray(u, float).reshape(-1), 2)
            return system.simulate(force, system.dt)[::2, None]

        return sim
    return None


# -------------------------------------------------------------------------- methods
def ed_records(bench, s):
    """Training maneuvers for ED / EDV: the records, or segments of a long record."""
    if s["length"] is None:
        return bench.train.U, bench.train.Y, 0
    seg = segment_record(
        bench.train.U[0], bench.train.Y[0], length=s["length"], hop=s["hop"], warmup=s["warmup"]
    )
    return seg.U, seg.Y, seg.warmup


def methods(bench, quick, with_sysidentpy):
    s = SETTINGS[bench.name]
    n_iter = 5 if quick else 50
    sim = simulator(bench)
    out = {"ARX": (lambda: fit_arx(bench.train.U, bench.train.Y), arx_predict)}
    if sim is not None:
        out["CV"] = (
            lambda: StepResponseModel.from_simulator(sim, [0.0], [0.1], 400, bench.dt),
            lambda m, u: m.predict(u),
        )
        out["Vol"] = (
            lambda: TimeVolterra.from_simulator(sim, 100 if quick else 200, bench.dt),
            lambda m, u: m.predict(u),
        )

    def ed(order):
        def fit():
            U, Y, warmup = ed_records(bench, s)
            kw = dict(order=order, warmup=warmup, n_iter=n_iter, dt=bench.dt)
            kw["causal"] = s.get("causal", True)
            if order == 2:
                kw.update(band_hz=s["band_hz"], ridge=s["ridge"])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", IdentifiabilityWarning)
                return EffectiveDynamics(**kw).fit(U, Y)

        return fit

    out["ED"] = (ed(1), lambda m, u: m.predict(u))
    out["EDV"] = (ed(2), lambda m, u: m.predict(u))
    out["TC"] = (
        lambda: RegularizedVolterra(memory=s["memory"]).fit(bench.train.U, bench.train.Y),
        lambda m, u: m.predict(u),
    )
    out["TC2"] = (
        lambda: RegularizedVolterra(order=2, memory=s["memory"], memory2=s["m2"]).fit(
            bench.train.U, bench.train.Y
        ),
        lambda m, u: m.predict(u),
    )
    if with_sysidentpy:
        out["NARX (SysIdentPy)"] = (
            lambda: sysidentpy_narx(bench.train.U, bench.train.Y),
            None,  # needs the initial outputs: handled in run()
        )
    return out


def run(benches, quick, with_sysidentpy):
    rows = []
    for bench in benches:
        for name, (fit, predict) in methods(bench, quick, with_sysidentpy).items():
            t0 = time.perf_counter()
            try:
                with np.errstate(all="ignore"):
                    model = fit()
            except Exception as exc:  # a failing method is a row, not a crash
                rows.append(dict(dataset=bench.name, method=name, test="-", error=str(exc)[:80]))
                continue
            fit_s = time.perf_counter() - t0
            for test, rec in bench.tests.items():
                if predict is None:
                    preds = [narx_predict(model, u, y) for u, y in zip(rec.U, rec.Y)]
                else:
                    preds = [predict(model, u) for u in rec.U]
                finite = all(np.all(np.isfinite(p)) for p in preds)
                rmse = bench.score(preds, test) if finite else np.inf
                rows.append(
                    dict(
                        dataset=bench.name,
                        method=name,
                        test=test,
                        rmse=rmse,
                        unit=bench.unit,
                        fit_s=round(fit_s, 2),
                    )
                )
            print(f"{bench.name:20s} {name:18s} fit {fit_s:7.1f} s", flush=True)
    return pd.DataFrame(rows)


def figure(table, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = table.dropna(subset=["rmse"]).copy()
    t["case"] = t["dataset"] + "\n" + t["test"]
    arx = t[t.method == "ARX"].set_index("case")["rmse"]
    t["ratio"] = t["rmse"] / t["case"].map(arx)
    piv = t.pivot_table(index="case", columns="method", values="ratio")
    names = ("ARX", "CV", "Vol", "ED", "EDV", "TC", "TC2", "NARX (SysIdentPy)")
    piv = piv[[m for m in names if m in piv]]
    diverged = np.isinf(piv)
    fig, ax = plt.subplots(figsize=(11, 6.2))
    piv.where(~diverged).plot.bar(ax=ax, width=0.85)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylabel("free-run RMSE / ARX(4,4) RMSE (log scale)")
    ax.set_xlabel("data set and test record")
    ax.set_title("romkit.dynamics harness: free-run test error relative to linear ARX (same run)")
    ax.tick_params(axis="x", rotation=0, labelsize=7)
    width = 0.85 / piv.shape[1]
    for r, case in enumerate(piv.index):
        for c, method in enumerate(piv.columns):
            x = r - 0.425 + (c + 0.5) * width
            if diverged.loc[case, method]:
                ax.text(x, 1.0, "diverged", rotation=90, ha="center", va="bottom", fontsize=6)
            elif np.isnan(piv.loc[case, method]):
                ax.text(x, 1.0, "no simulator", rotation=90, ha="center", va="bottom", fontsize=6)
    finite = piv.where(~diverged).stack()
    ax.set_ylim(0.5 * finite.min(), 2.5 * max(finite.max(), 1.0))
    ax.legend(ncol=8, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("results") / "dynamics_harness")
    ap.add_argument("--quick", action="store_true", help="5 imputation passes, shorter Vol")
    ap.add_argument("--no-sysidentpy", action="store_true")
    args = ap.parse_args(argv)
    try:
        import sysidentpy  # noqa: F401

        with_sip = not args.no_sysidentpy
    except ImportError:
        print("SysIdentPy not installed (pip install sysidentpy): NARX row skipped")
        with_sip = False
    benches = [
        load_silverbox(),
        load_msd(1),
        load_msd(2),
        make_wiener_hammerstein(n_train=20000, n_test=5000, noise=0.02, seed=0),
    ]
    table = run(benches, args.quick, with_sip)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "leaderboard.csv", index=False)
    figure(table, args.out / "leaderboard.png")
    piv = table.pivot_table(index=["dataset", "test"], columns="method", values="rmse")
    with pd.option_context("display.width", 200, "display.float_format", "{:.4g}".format):
        print(piv)
        print(table.groupby(["dataset", "method"])["fit_s"].first().unstack())
    print(f"written: {args.out / 'leaderboard.csv'}, {args.out / 'leaderboard.png'}")


if __name__ == "__main__":
    main()

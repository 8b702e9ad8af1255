"""Dynamics harness: every romkit dynamic model and the baselines on every data set.

Usage:
    python benchmarks/bench_dynamics_harness.py [--out DIR] [--quick] [--no-sysidentpy]
        [--methods ARX,NARX,...] [--datasets silverbox,duffing,...]

SysIdentPy pins numpy <= 2.3.5, so it lives in its own virtual environment; run the whole
harness there with this repository on PYTHONPATH (see benchmarks/README.md).

Data sets (same split and score for every method): Silverbox (real measurements,
romkit.datasets.load_silverbox), the Sec. 6.3 nonlinear mass-spring-damper (cases 1 and
2), a Wiener-Hammerstein system (exact second-order Volterra, output noise 0.02) at input
standard deviations 0.5, 1 and 2, and a Duffing oscillator
``x'' + 0.5 x' + x + x^3 = u`` (RK4, zero-order-hold input, dt = 0.1 s, low-pass random
input of standard deviation 0.3, 1 and 3, output noise 0.01) generated here.

Methods (each with its documented settings, the same on every data set except the
record-length dependent ones listed in ``SETTINGS``):
  ARX       linear ARX(4,4) by least squares, free-run (the baseline);
  CV / Vol  StepResponseModel / TimeVolterra from a simulator (only where one exists:
            the Wiener-Hammerstein system and the MSD, whose 500 Hz input is held over
            the two 1 ms Euler steps of a sample; not the Duffing oscillator, whose
            pure-Python RK4 would make the lagged-impulse identification take hours);
  ED / EDV  EffectiveDynamics(order=1 / 2) with the library defaults (tail="fit",
            causal, output offset fitted), long records cut by segment_record; on
            the MSD maneuvers (test records of the training length) causal=False;
  TC / TC2 / TC3  RegularizedVolterra(order=1 / 2 / 3), TC prior, marginal likelihood
            (order 3: decoupled cubic kernel of the first-order memory);
  Ham / Wie Hammerstein / Wiener, cubic polynomial, FIR of the TC memory, Gauss-Newton
            refinement (single-input single-output data sets only);
  WH        WienerHammerstein(degree=3), both FIR filters of ``wh`` lags (WH: the TC
            memory 49, a user's upper bound, not the true 30 / 20 taps; Silverbox 100,
            Duffing 60, so that the fit stays within minutes), Wiener and Hammerstein
            starts refined jointly;
  NARX      romkit.dynamics.NARX() with its defaults (ylag = ulag = 2, degree 2, BIC,
            simulation-error refinement);
  NARX3     romkit.dynamics.NARX(ylag=3, ulag=3, degree=3): the recommended setting for
            a cubic restoring force;
  SysIdentPy  SysIdentPy FROLS polynomial NARX (ylag = xlag = 2, degree 3, 15 terms),
            when installed (the peer).
NARX models are simulated from the first ``max_lag`` measured outputs of every test
record (inside the initialization window that the score skips), as SysIdentPy does.

Writes ``leaderboard.csv`` (free-run RMSE in the data set's unit, RMSE over the output noise
std for the synthetic sets, fit and free-run times in s) and ``leaderboard.png`` (RMSE
relative to ARX, per data set and test) into ``--out``, and prints the table.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from romkit.datasets import load_msd, load_silverbox
from romkit.datasets._core import DynamicsBenchmark, Records, _wh_simulate
from romkit.dynamics import (
    NARX,
    EffectiveDynamics,
    Hammerstein,
    IdentifiabilityWarning,
    RegularizedVolterra,
    StepResponseModel,
    TimeVolterra,
    Wiener,
    WienerHammerstein,
    segment_record,
)

METHODS = (
    "ARX",
    "CV",
    "Vol",
    "ED",
    "EDV",
    "TC",
    "TC2",
    "TC3",
    "Ham",
    "Wie",
    "WH",
    "NARX",
    "NARX3",
    "SysIdentPy",
)

# record-length dependent settings per data set: segment length / hop / warm-up for ED and
# EDV on long records, the EDV band (Hz; cycles per sample where dt = 1), the kernel
# memories of the TC models; causal=False (the documented choice for test records of the
# training length, i.e. maneuvers) for the MSD, the causal default on long records
SETTINGS = {
    "silverbox": dict(
        length=256, hop=64, warmup=128, band_hz=48.0, ridge=1e-3, memory=200, m2=10, wh=100
    ),
    "msd_case1": dict(length=None, band_hz=50.0, ridge=1e-6, memory=100, m2=15, causal=False),
    "msd_case2": dict(length=None, band_hz=50.0, ridge=1e-6, memory=100, m2=15, causal=False),
    "wiener_hammerstein": dict(
        length=128, hop=32, warmup=49, band_hz=0.15, ridge=0.0, memory=49, m2=12, wh=49
    ),
    "duffing": dict(
        length=256, hop=64, warmup=128, band_hz=1.0, ridge=1e-3, memory=150, m2=10, wh=60
    ),
}


def settings(bench):
    return SETTINGS[bench.name.split("_a")[0] if "_a" in bench.name else bench.name]


# --------------------------------------------------------------------- synthetic sets
def duffing_simulate(u, dt=0.1, c=0.5, k=1.0, k3=1.0, substeps=4):
    """``x'' + c x' + k x + k3 x^3 = u`` from rest, RK4 with the input held over a sample."""
    u = np.asarray(u, float).reshape(-1)
    x = v = 0.0
    h = dt / substeps
    out = np.empty(u.size)

    def f(x, v, F):
        return v, F - c * v - k * x - k3 * x**3

    for n, F in enumerate(u):
        out[n] = x
        for _ in range(substeps):
            a1, b1 = f(x, v, F)
            a2, b2 = f(x + h / 2 * a1, v + h / 2 * b1, F)
            a3, b3 = f(x + h / 2 * a2, v + h / 2 * b2, F)
            a4, b4 = f(x + h * a3, v + h * b3, F)
            x += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            v += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
    return out[:, None]


def make_duffing(amplitude, noise=0.01, n_train=20000, n_test=5000, seed=0):
    """Duffing oscillator driven by low-pass Gaussian noise of std ``amplitude``."""
    rng = np.random.default_rng(seed)
    b, a = signal.butter(4, 0.1)
    recs = []
    for n in (n_train, n_test):
        u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
        u = (amplitude / u.std() * u)[:, None]
        y = duffing_simulate(u) + noise * rng.standard_normal((n, 1))
        recs.append(Records([u], [y]))
    return DynamicsBenchmark(
        name=f"duffing_a{amplitude:g}",
        dt=0.1,
        train=recs[0],
        tests={"test": recs[1]},
        skip=50,
        unit="",
        scale=1.0,
        published={"true system (noise floor)": {"test": noise}},
        description=f"Duffing oscillator, input std {amplitude}, output noise {noise}",
        truth={"noise": noise},
    )


def make_wh(amplitude, noise=0.02, n_train=20000, n_test=5000, seed=0):
    """The romkit Wiener-Hammerstein system with white input of std ``amplitude``."""
    rng = np.random.default_rng(seed)
    recs = []
    for n in (n_train, n_test):
        u = amplitude * rng.standard_normal((n, 1))
        y = _wh_simulate(u, 0.5) + noise * rng.standard_normal((n, 1))
        recs.append(Records([u], [y]))
    return DynamicsBenchmark(
        name=f"wiener_hammerstein_a{amplitude:g}",
        dt=1.0,
        train=recs[0],
        tests={"test": recs[1]},
        skip=49,
        unit="",
        scale=1.0,
        published={"true system (noise floor)": {"test": noise}},
        description=f"Wiener-Hammerstein, input std {amplitude}, output noise {noise}",
        truth={"noise": noise},
    )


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


def sysidentpy_predict(m, u, y):
    return m.predict(X=u, y=y[: m.max_lag])[-u.shape[0] :]


def narx_predict(m, u, y):
    """Free run from the record's first ``max_lag`` measured outputs (kept as they are)."""
    p = m.max_lag_
    return np.vstack([y[:p], m.predict(u[p:], u_past=u[:p], y_past=y[:p])])


# ---------------------------------------------------------------------- simulators
def simulator(bench):
    """A simulator ``u (n, 1) -> y (n, 1)`` at the data set's sample rate, or None."""
    if bench.name.startswith("wiener_hammerstein"):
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
    s = settings(bench)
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
    out["TC3"] = (
        lambda: RegularizedVolterra(order=3, memory=s["memory"], memory2=s["m2"]).fit(
            bench.train.U, bench.train.Y
        ),
        lambda m, u: m.predict(u),
    )
    out["Ham"] = (
        lambda: Hammerstein(degree=3, memory=s["memory"]).fit(bench.train.U, bench.train.Y),
        lambda m, u: m.predict(u),
    )
    out["Wie"] = (
        lambda: Wiener(degree=3, memory=s["memory"]).fit(bench.train.U, bench.train.Y),
        lambda m, u: m.predict(u),
    )
    out["WH"] = (
        lambda: WienerHammerstein(degree=3, memory=s["wh"]).fit(bench.train.U, bench.train.Y),
        lambda m, u: m.predict(u),
    )
    # NARX models need the initial outputs: their predict takes (model, u, y)
    out["NARX"] = (lambda: NARX().fit(bench.train.U, bench.train.Y), narx_predict)
    out["NARX3"] = (
        lambda: NARX(ylag=3, ulag=3, degree=3).fit(bench.train.U, bench.train.Y),
        narx_predict,
    )
    if with_sysidentpy:
        out["SysIdentPy"] = (
            lambda: sysidentpy_narx(bench.train.U, bench.train.Y),
            sysidentpy_predict,
        )
    return out


NEEDS_OUTPUT = {"NARX", "NARX3", "SysIdentPy"}


def run(benches, quick, with_sysidentpy, only=None):
    rows = []
    for bench in benches:
        for name, (fit, predict) in methods(bench, quick, with_sysidentpy).items():
            if only and name not in only:
                continue
            t0 = time.perf_counter()
            try:
                with np.errstate(all="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    model = fit()
            except Exception as exc:  # a failing method is a row, not a crash
                rows.append(dict(dataset=bench.name, method=name, test="-", error=str(exc)[:80]))
                continue
            fit_s = time.perf_counter() - t0
            for test, rec in bench.tests.items():
                t1 = time.perf_counter()
                try:
                    with np.errstate(all="ignore"):
                        if name in NEEDS_OUTPUT:
                            preds = [predict(model, u, y) for u, y in zip(rec.U, rec.Y)]
                        else:
                            preds = [predict(model, u) for u in rec.U]
                    finite = all(np.all(np.isfinite(p)) for p in preds)
                except Exception:  # romkit's NARX raises on a divergent free run
                    finite = False
                sim_s = time.perf_counter() - t1
                rmse = bench.score(preds, test) if finite else np.inf
                floor = bench.published.get("true system (noise floor)", {}).get(test)
                rows.append(
                    dict(
                        dataset=bench.name,
                        method=name,
                        test=test,
                        rmse=rmse,
                        unit=bench.unit,
                        rmse_over_noise=rmse / floor if floor else np.nan,
                        fit_s=round(fit_s, 2),
                        sim_s=round(sim_s, 3),
                        n_steps=int(sum(u.shape[0] for u in rec.U)),
                    )
                )
            print(f"{bench.name:24s} {name:12s} fit {fit_s:7.1f} s", flush=True)
    return pd.DataFrame(rows)


def figure(table, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = table.dropna(subset=["rmse"]).copy()
    short = t["dataset"].str.replace("wiener_hammerstein", "WH")
    t["case"] = short + "\n" + t["test"]
    arx = t[t.method == "ARX"].set_index("case")["rmse"]
    t["ratio"] = t["rmse"] / t["case"].map(arx)
    piv = t.pivot_table(index="case", columns="method", values="ratio")
    piv = piv[[m for m in METHODS if m in piv]]
    diverged = np.isinf(piv)
    fig, ax = plt.subplots(figsize=(11, 6.2))
    piv.where(~diverged).plot.bar(ax=ax, width=0.85)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylabel("free-run RMSE / ARX(4,4) RMSE (-, log scale)")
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
    ax.legend(ncol=10, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def markdown(table):
    """The leaderboard as a markdown table: one row per data set and test, RMSE (fit s)."""
    t = table.dropna(subset=["rmse"])
    cols = [m for m in METHODS if m in set(t.method)]
    lines = ["| data set | test | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for (ds, test), g in t.groupby(["dataset", "test"], sort=False):
        g = g.set_index("method")
        cells = []
        for m in cols:
            if m not in g.index:
                cells.append("-")
            elif not np.isfinite(g.loc[m, "rmse"]):
                cells.append(f"diverged ({g.loc[m, 'fit_s']:.3g} s)")
            else:
                cells.append(f"{g.loc[m, 'rmse']:.4g} ({g.loc[m, 'fit_s']:.3g} s)")
        lines.append(f"| {ds} | {test} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("results") / "dynamics_harness")
    ap.add_argument("--quick", action="store_true", help="5 imputation passes, shorter Vol")
    ap.add_argument("--no-sysidentpy", action="store_true")
    ap.add_argument("--methods", default="", help="comma-separated subset of " + ",".join(METHODS))
    ap.add_argument(
        "--datasets",
        default="silverbox,msd,wiener_hammerstein,duffing",
        help="comma-separated subset of silverbox, msd, wiener_hammerstein, duffing",
    )
    args = ap.parse_args(argv)
    try:
        import sysidentpy  # noqa: F401

        with_sip = not args.no_sysidentpy
    except ImportError:
        print("SysIdentPy not installed (see benchmarks/README.md): its row is skipped")
        with_sip = False
    only = {m.strip() for m in args.methods.split(",") if m.strip()}
    unknown = only - set(METHODS)
    if unknown:
        ap.error(f"unknown method(s) {sorted(unknown)}; choose from {', '.join(METHODS)}")
    wanted = {d.strip() for d in args.datasets.split(",") if d.strip()}
    benches = []
    if "silverbox" in wanted:
        benches.append(load_silverbox())
    if "msd" in wanted:
        benches += [load_msd(1), load_msd(2)]
    if "wiener_hammerstein" in wanted:
        benches += [make_wh(a) for a in (0.5, 1.0, 2.0)]
    if "duffing" in wanted:
        benches += [make_duffing(a) for a in (0.3, 1.0, 3.0)]
    table = run(benches, args.quick, with_sip, only)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "leaderboard.csv", index=False)
    figure(table, args.out / "leaderboard.png")
    print(markdown(table))
    print(f"written: {args.out / 'leaderboard.csv'}, {args.out / 'leaderboard.png'}")


if __name__ == "__main__":
    main()

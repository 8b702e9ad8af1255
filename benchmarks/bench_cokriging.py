"""romkit.CoKriging (fast / ls / mle / joint) vs SMT's MFK, side by side in one run.

Problems
--------
1. Forrester 1-D: f_e = (6x - 2)^2 sin(12x - 4), f_c = 0.5 f_e + 10 (x - 0.5) - 5,
   X_e = {0, 0.4, 0.6, 1}, 11 cheap points; RMSE on 101 points, fitted rho.
2. 5-D field problem: a pressure-like field on 400 stations (a moving,
   widening bump plus a wave; the expensive field is 1.6 x cheap plus a smooth
   discrepancy); the 100 outputs are its amplitudes on the first 100 POD modes
   of the cheap snapshots. n_cheap = 300, n_exp = 40 (nested: the first 40
   cheap sites), 300 hold-out points. Errors: relative RMSE per output
   (averaged), and the median normalized L2 error of the reconstructed field.
   romkit fits all 100 outputs at once (shared correlation per level). SMT's MFK
   does not accept multi-output y, so it is fitted output by output on the
   ``--mfk-outputs`` most energetic outputs; its time for 100 outputs is that
   time scaled by 100 / n (stated as extrapolated). Errors are compared on the
   same outputs.

Run:  python benchmarks/bench_cokriging.py [--quick] [--mfk-outputs 3]
      python benchmarks/bench_cokriging.py --quick --mfpod-time   (MultiFidelityPOD fit cost)
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

from romkit import CoKriging
from romkit.sampling import latin_hypercube


def f_exp(x):
    return (6 * x - 2) ** 2 * np.sin(12 * x - 4)


def f_cheap(x):
    return 0.5 * f_exp(x) + 10 * (x - 0.5) - 5


def fit_mfk(Xc, yc, Xe, ye):
    from smt.applications.mfk import MFK

    sm = MFK(theta0=[1.0] * Xc.shape[1], print_global=False)
    sm.set_training_values(Xc, yc.reshape(-1, 1), name=0)
    sm.set_training_values(Xe, ye.reshape(-1, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sm.train()
    return sm


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def forrester():
    print("== Forrester 1-D (true rho = 2) ==")
    Xe = np.array([0.0, 0.4, 0.6, 1.0])[:, None]
    Xc = np.linspace(0, 1, 11)[:, None]
    xt = np.linspace(0, 1, 101)[:, None]
    yt = f_exp(xt[:, 0])
    mfk, t_mfk = timed(lambda: fit_mfk(Xc, f_cheap(Xc), Xe, f_exp(Xe)))
    rmse_mfk = float(np.sqrt(np.mean((mfk.predict_values(xt)[:, 0] - yt) ** 2)))
    print(f"{'model':34s} {'fit s':>7s} {'t/t_MFK':>8s} {'RMSE':>8s} {'rho':>7s}")
    print(f"{'SMT MFK':34s} {t_mfk:7.2f} {1.0:8.2f} {rmse_mfk:8.4f} {'-':>7s}")
    configs = [
        ("romkit fast (poly_diff=3: n/a)", None),
        ("romkit fast, poly_diff=2", {"rho": "fast", "poly_diff": 2}),
        ("romkit fast, poly_diff=0", {"rho": "fast", "poly_diff": 0}),
        (
            "romkit fast, poly_diff=0, theta>=1e-3",
            {"rho": "fast", "poly_diff": 0, "theta_bounds": (1e-3, 1e2)},
        ),
        ("romkit ls", {"rho": "ls"}),
        ("romkit mle", {"rho": "mle"}),
        ("romkit joint (default)", {"rho": "joint"}),
        ("romkit mle, theta in [1, 200]", {"rho": "mle", "theta_bounds": (1.0, 200.0)}),
    ]
    for name, kw in configs:
        if kw is None:
            try:
                CoKriging(rho="fast").fit(Xc, f_cheap(Xc[:, 0]), Xe, f_exp(Xe[:, 0]))
            except ValueError as exc:
                print(f"{name:34s} ValueError: {str(exc)[:60]}...")
            continue
        m, t = timed(lambda kw=kw: CoKriging(**kw).fit(Xc, f_cheap(Xc[:, 0]), Xe, f_exp(Xe[:, 0])))
        rmse = float(np.sqrt(np.mean((m.predict(xt) - yt) ** 2)))
        rho = f"{m.rho_:.3f}" + (f" (raw {m.rho_raw_:.2f})" if kw["rho"] == "fast" else "")
        print(f"{name:34s} {t:7.2f} {t / t_mfk:8.3f} {rmse:8.4f} {rho:>7s}")


def field_problem(n_points=400):
    """Cheap and expensive pressure-like fields of 5 inputs on ``n_points`` stations."""
    s = np.linspace(0.0, 1.0, n_points)

    def cheap(X):
        x1, x2, x3, x4, x5 = (X[:, k : k + 1] for k in range(5))
        bump = (1 + 0.5 * x1) * np.exp(-(((s - 0.3 - 0.4 * x2) / (0.08 + 0.1 * x3)) ** 2))
        return bump + 0.3 * x4 * np.sin(2 * np.pi * s * (1 + x5))

    def exp(X):
        x1, x3, x5 = X[:, :1], X[:, 2:3], X[:, 4:5]
        return 1.6 * cheap(X) + 0.2 * (x1 - x3) * np.cos(np.pi * s) + 0.3 * x5 * s**2

    return cheap, exp


def field(n_mfk: int, quick: bool, args_only=()):
    n_c, n_e, n_t, n_out, d = (120, 25, 100, 100, 5) if quick else (300, 40, 300, 100, 5)
    print(f"\n== 5-D field problem: n_cheap={n_c}, n_exp={n_e} (nested), {n_out} outputs ==")
    from romkit import PODBasis

    cheap, exp = field_problem()
    bounds = [[0.0, 1.0]] * d
    Xc = latin_hypercube(n_c, bounds, random_state=1)
    Xe = Xc[:n_e]
    Xt = latin_hypercube(n_t, bounds, random_state=2)
    # outputs: amplitudes of the first n_out POD modes of the cheap snapshots
    basis = PODBasis(n_components=n_out).fit(cheap(Xc))
    Yc, Ye, Yt = (basis.transform(f(X)) for f, X in ((cheap, Xc), (exp, Xe), (exp, Xt)))
    Ft = exp(Xt)
    sub = np.arange(n_mfk if n_mfk > 0 else 2)  # outputs compared in "err first"

    def err(P, cols):
        # relative RMSE over hold-out points, averaged over the given outputs
        e = np.sqrt(np.mean((P[:, cols] - Yt[:, cols]) ** 2, axis=0)) / Yt[:, cols].std(axis=0)
        return float(np.mean(e))

    t_mfk, e_mfk = np.nan, np.nan
    if n_mfk > 0:
        t_mfk = 0.0
        P_mfk = np.empty((n_t, n_mfk))
        for j in sub:
            sm, t = timed(lambda j=j: fit_mfk(Xc, Yc[:, j], Xe, Ye[:, j]))
            t_mfk += t
            P_mfk[:, j] = sm.predict_values(Xt)[:, 0]
        e_mfk = err(np.column_stack([P_mfk, np.zeros((n_t, n_out - n_mfk))]), sub)
        print(
            f"SMT MFK: {n_mfk} outputs fitted one by one in {t_mfk:.1f} s -> "
            f"{t_mfk * n_out / n_mfk:.0f} s for {n_out} outputs (extrapolated)"
        )
    else:
        print("SMT MFK skipped (--mfk-outputs 0)")
    t_mfk_100 = t_mfk * n_out / max(n_mfk, 1)
    hdr = f"{'model':38s} {'fit s':>7s} {'t/t_MFK(100)':>13s} {'err first':>10s} {'MFK err':>8s} "
    print(hdr + f"{'err all':>8s} {'field L2':>10s}")
    configs = [
        ("romkit fast (poly_diff=1)", {"rho": "fast", "poly_diff": 1}),
        ("romkit ls (defaults: poly=0)", {"rho": "ls"}),
        ("romkit ls, poly=3", {"rho": "ls", "poly": 3}),
        ("romkit mle, poly=3", {"rho": "mle", "poly": 3}),
        ("romkit ls, per-output theta", {"rho": "ls", "shared_theta": False}),
    ]
    if args_only:
        configs = [c for c in configs if c[0] in args_only]
    for name, kw in configs:
        m, t = timed(lambda kw=kw: CoKriging(**kw).fit(Xc, Yc, Xe, Ye))
        P = m.predict(Xt)
        field_err = np.median(
            np.linalg.norm(basis.inverse_transform(P) - Ft, axis=1) / np.linalg.norm(Ft, axis=1)
        )
        print(
            f"{name:38s} {t:7.1f} {t / t_mfk_100:13.4f} {err(P, sub):10.4f} {e_mfk:8.4f} "
            f"{err(P, np.arange(n_out)):8.4f} {field_err:10.4f}"
        )


def field_defaults(quick: bool, rho: str, per_output: bool):
    """Default ``MultiFidelityPOD`` / ``PODSurrogate`` against shared and per-mode fits.

    The fields of :func:`field_problem`; ``MultiFidelityPOD`` on the cheap and (nested)
    expensive snapshots with the expensive POD basis (all modes), ``PODSurrogate`` on the
    cheap snapshots alone (a single-fidelity field of more samples, all modes). Rows:
    ``mode_groups=1`` (one shared model, the dissertation's setting), the default
    ``"auto"``, and one model per mode (``"separate"``). Field error:
    median normalized L2 over the hold-out fields; time relative to the shared fit.
    """
    from romkit import CoKriging, Kriging, MultiFidelityPOD, PODSurrogate

    n_c, n_e, n_t, d = (120, 25, 100, 5) if quick else (300, 40, 300, 5)
    cheap, exp = field_problem()
    bounds = [[0.0, 1.0]] * d
    Xc = latin_hypercube(n_c, bounds, random_state=1)
    Xe = Xc[:n_e]
    Xt = latin_hypercube(n_t, bounds, random_state=2)
    Pc, Pe, Pt, Pct = cheap(Xc), exp(Xe), exp(Xt), cheap(Xt)

    def l2(P, T):
        return float(np.median(np.linalg.norm(P - T, axis=1) / np.linalg.norm(T, axis=1)))

    print(
        f"\n== field surrogate defaults: n_cheap={n_c}, n_exp={n_e}, {n_t} hold-out, rho={rho!r} =="
    )
    print("| model | mode_groups | groups | fit s | t / t_shared | field L2 | L2 / per-mode |")
    print("|---|---|---|---|---|---|---|")
    cases = [
        (
            "MultiFidelityPOD",
            lambda g: MultiFidelityPOD(cokriging=CoKriging(rho=rho), mode_groups=g),
            lambda m: m.fit(Xc, Pc, Xe, Pe),
            Pt,
        ),
        (
            "PODSurrogate (cheap data)",
            lambda g: PODSurrogate(regressor=Kriging(), mode_groups=g),
            lambda m: m.fit(Xc, Pc),
            Pct,
        ),
    ]
    for name, make, fit, truth in cases:
        rows = []
        settings = [1, "auto"] + (["separate"] if per_output else [])
        for sm in settings:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m, t = timed(lambda sm=sm, fit=fit, make=make: fit(make(sm)))
            rows.append((sm, len(m.mode_groups_), t, l2(m.predict(Xt), truth)))
        t0 = rows[0][2]
        ref = rows[-1][3] if per_output else np.nan
        for sm, g, t, e in rows:
            label = repr(sm)
            print(
                f"| {name} | {label} | {g} | {t:.2f} | {t / t0:.1f} | {e:.4f} | {e / ref:.2f} |",
                flush=True,
            )


def mfpod_time(quick: bool):
    """``MultiFidelityPOD`` fit cost and field error: default co-Kriging, ``"mle"``, ``"joint"``.

    The fields of :func:`field_problem`, default ``mode_groups="auto"``, on a nested design
    (the expensive sites are the first cheap ones) and a non-nested one (an independent
    Latin hypercube). CPU time of this process beside the wall time (the machine is shared).
    """
    from romkit import MultiFidelityPOD

    n_c, n_e, n_t, d = (120, 25, 100, 5) if quick else (300, 40, 300, 5)
    cheap, exp = field_problem()
    bounds = [[0.0, 1.0]] * d
    Xc = latin_hypercube(n_c, bounds, random_state=1)
    Xt = latin_hypercube(n_t, bounds, random_state=2)
    Pt = exp(Xt)
    print(f"\n== MultiFidelityPOD fit cost: n_cheap={n_c}, n_exp={n_e}, {n_t} hold-out ==")
    print("| design | co-Kriging | groups (modes) | fit CPU s | fit wall s | field L2 (median) |")
    print("|---|---|---|---|---|---|")
    Xe_free = latin_hypercube(n_e, bounds, random_state=3)
    for kind, Xe in (("nested", Xc[:n_e]), ("non-nested", Xe_free)):
        for label, ck in (
            ("CoKriging() (default)", None),
            ('rho="mle"', CoKriging(rho="mle")),
            ('rho="joint"', CoKriging(rho="joint")),
        ):
            c0, w0 = time.process_time(), time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m = MultiFidelityPOD(cokriging=ck).fit(Xc, cheap(Xc), Xe, exp(Xe))
            c, w = time.process_time() - c0, time.perf_counter() - w0
            err = np.linalg.norm(m.predict(Xt) - Pt, axis=1) / np.linalg.norm(Pt, axis=1)
            sizes = ", ".join(str(len(g)) for g in m.mode_groups_)
            print(
                f"| {kind} | {label} | {sizes} | {c:.2f} | {w:.2f} | {np.median(err):.4f} |",
                flush=True,
            )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller field problem")
    ap.add_argument(
        "--mfk-outputs", type=int, default=3, help="outputs fitted by SMT MFK (0: skip MFK)"
    )
    ap.add_argument("--only", nargs="*", default=(), help="field-problem romkit configs to run")
    ap.add_argument("--skip-forrester", action="store_true")
    ap.add_argument(
        "--field-defaults",
        action="store_true",
        help="only the MultiFidelityPOD / PODSurrogate mode_groups comparison",
    )
    ap.add_argument("--rho", default="mle", help="rho of the --field-defaults co-Kriging")
    ap.add_argument("--no-per-mode", action="store_true", help="skip the per-mode reference")
    ap.add_argument(
        "--mfpod-time", action="store_true", help="only MultiFidelityPOD's fit cost by co-Kriging"
    )
    args = ap.parse_args()
    print(f"cpus: {os.cpu_count()}, load average: {os.getloadavg()}")
    if args.mfpod_time:
        mfpod_time(args.quick)
        return
    if args.field_defaults:
        field_defaults(args.quick, args.rho, not args.no_per_mode)
        return
    if not args.skip_forrester:
        forrester()
    field(args.mfk_outputs, args.quick, tuple(args.only))


if __name__ == "__main__":
    main()

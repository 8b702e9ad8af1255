"""Cost of RegularizedVolterra's fit, before and after the factored marginal likelihood.

Usage: python benchmarks/bench_regularized.py [--n 8000] [--memory 150] [--before full]
       [--orders 1,2] [--grid] [--grid-only] [--models TC3,Hammerstein,...]

Data: the first ``n`` samples of the Silverbox training record (``load_silverbox``). For
order 1 and order 2 (``memory2`` default 20) the default call is timed, and the call
without the order-2 hold-out check against "before". "Before" is the
previous evaluation of the marginal likelihood, kept in the module as the dense
reference: Cholesky of the full prior covariance ``P``, ``L^T (Phi^T Phi) L`` and a
second Cholesky per evaluation, with the default BLAS threads. ``--before estimate``
(default) times a few dense evaluations and multiplies by the number of evaluations the
fit used (same optimizer, same starts); ``--before full`` runs the whole dense fit
(minutes on a loaded machine). Results of the two paths are compared (prediction on the
test record, negative log marginal likelihood). ``--grid`` prints fit time against ``n``
and memory for the dynamic models (TC, TC2, TC3, ED, NARX, Hammerstein, Wiener,
Wiener-Hammerstein), with the peak memory the fit allocates (``tracemalloc``, MB);
``--models`` picks rows by the start of their name.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from threadpoolctl import threadpool_limits

from romkit.datasets import load_silverbox
from romkit.dynamics import (
    NARX,
    EffectiveDynamics,
    Hammerstein,
    RegularizedVolterra,
    Wiener,
    WienerHammerstein,
)
from romkit.dynamics._regularized import _neg_log_marginal, _normal_equations, _pairs


class DenseRegularizedVolterra(RegularizedVolterra):
    """The previous fit: dense prior covariance, two Cholesky factorizations per evaluation.

    ``threads=None`` runs it as before, with the default BLAS thread pool (``fit`` now
    limits the search to one thread); ``threads=1`` keeps that limit.
    """

    threads = None

    def _fit_output(self, reg, M, n_in, pairs, M3=0):
        with threadpool_limits(limits=self.threads or os.cpu_count(), user_api="blas"):
            return self._dense_fit_output(reg, M, n_in, pairs)

    def _dense_fit_output(self, reg, M, n_in, pairs):
        from scipy import optimize

        p = reg.G.shape[0]
        ls = np.linalg.lstsq(reg.G + 1e-8 * np.trace(reg.G) / p * np.eye(p), reg.b, rcond=None)[0]
        s2 = max((reg.yy - ls @ reg.b) / max(reg.n - p, 1), 1e-12 * reg.yy / reg.n, 1e-300)
        scale = max(float(np.mean(ls[: n_in * M] ** 2)), 1e-12)
        start = [np.log(scale), 1.5] + ([0.0] if self.prior == "dc" else [])
        if pairs is not None:
            start += [np.log(max(float(np.mean(ls[n_in * M :] ** 2)), 1e-12)), 1.0]
        start = np.array(start + [np.log(s2)])

        def nlml(theta):
            P, _ = self._covariance(theta, M, n_in, pairs)
            try:
                return _neg_log_marginal(reg, P, np.exp(theta[-1]))[0]
            except np.linalg.LinAlgError:
                return np.inf

        best = None
        for shift in (0.0, -2.0, 2.0):
            x0 = start.copy()
            x0[1] += shift
            res = optimize.minimize(nlml, x0, method="L-BFGS-B", bounds=[(-30, 30)] * x0.size)
            if best is None or res.fun < best.fun:
                best = res
        P, _ = self._covariance(best.x, M, n_in, pairs)
        val, theta = _neg_log_marginal(reg, P, np.exp(best.x[-1]))
        return theta, val, self._describe(best.x, pairs), np.zeros((p, p)), best.x


def count_evaluations(model, U, Y):
    """Fit ``model`` counting marginal-likelihood evaluations (wraps the module function)."""
    from romkit.dynamics import _regularized as mod

    calls = [0]
    inner = mod._factored_neg_log_marginal

    def counted(*args, **kwargs):
        calls[0] += 1
        return inner(*args, **kwargs)

    mod._factored_neg_log_marginal = counted
    try:
        t0 = time.perf_counter()
        model.fit(U, Y)
        return time.perf_counter() - t0, calls[0]
    finally:
        mod._factored_neg_log_marginal = inner


def dense_evaluation_time(model, U, Y, repeats=3):
    M, M2, _ = model._check()
    pairs = _pairs(M2, 1) if M2 else None
    reg = _normal_equations([U], [Y], M, M2, pairs)[0]
    theta = np.r_[np.log(1e-3), 1.5] + 0.0
    if pairs is not None:
        theta = np.r_[theta, np.log(1e-4), 1.0]
    theta = np.r_[theta, np.log(1e-6)]
    P, _ = model._covariance(theta, M, 1, pairs)
    t0 = time.perf_counter()
    for _ in range(repeats):
        _neg_log_marginal(reg, P, np.exp(theta[-1]))
    return (time.perf_counter() - t0) / repeats


def target(n, memory, before, orders=(1, 2)):
    bench = load_silverbox()
    U, Y = bench.train.U[0][:n], bench.train.Y[0][:n]
    ut, yt = bench.tests["multisine"].U[0][:5000], bench.tests["multisine"].Y[0][:5000]
    print(f"load {os.getloadavg()[0]:.1f}; n = {n}, memory = {memory}")
    print(
        "before: dense evaluation, default BLAS threads (the previous code); dense 1-thr: "
        "the same with the search on one BLAS thread; after: factored, one thread"
    )
    print(
        f"{'order':>5} {'after s':>8} {'evals':>6} {'dense/eval s':>12} {'before s':>9} "
        f"{'ratio':>6} {'dense 1-thr s':>13} {'nlml diff':>10} {'pred diff / rms':>15}"
    )
    for order in orders:
        t0 = time.perf_counter()
        RegularizedVolterra(order=order, memory=memory).fit(U, Y)  # the default call
        t_default = time.perf_counter() - t0
        # the comparison without the order-2 hold-out check (the previous fit had none)
        new = RegularizedVolterra(order=order, memory=memory, holdout=None)
        t_new, n_eval = count_evaluations(new, U, Y)
        old = DenseRegularizedVolterra(order=order, memory=memory, holdout=None)
        with threadpool_limits(limits=os.cpu_count(), user_api="blas"):
            per = dense_evaluation_time(old, U, Y)
        if before == "full":
            t0 = time.perf_counter()
            old.fit(U, Y)
            t_old, kind = time.perf_counter() - t0, ""
        else:
            t_old, kind = per * n_eval, "~"
        one = DenseRegularizedVolterra(order=order, memory=memory, holdout=None)
        one.threads = 1
        t0 = time.perf_counter()
        one.fit(U, Y)
        t_one = time.perf_counter() - t0
        dnl = one.neg_log_marginal_[0] - new.neg_log_marginal_[0]
        dpred = np.sqrt(np.mean((one.predict(ut) - new.predict(ut)) ** 2))
        dpred /= np.sqrt(np.mean(new.predict(ut) ** 2))
        print(
            f"{order:>5} {t_new:8.2f} {n_eval:6d} {per:12.3f} {kind + f'{t_old:.1f}':>9} "
            f"{t_old / t_new:6.0f} {t_one:13.2f} {dnl:10.2e} {dpred:15.2e}"
        )
        rmse = 1e3 * np.sqrt(np.mean((new.predict(ut)[50:] - yt[50:]) ** 2))
        print(
            f"      default call (with the order-2 hold-out check): {t_default:.2f} s; "
            f"test RMSE (multisine, first 5000, skip 50): {rmse:.2f} mV"
        )


def grid(ns=(2000, 8000), memories=(50, 150), only=()):
    import tracemalloc
    import warnings

    bench = load_silverbox()
    print(f"load {os.getloadavg()[0]:.1f}; fit time in s (peak MB) (Silverbox training samples)")
    models = {
        "TC (order 1)": lambda m: RegularizedVolterra(memory=m),
        "TC2 (order 2, memory2 20)": lambda m: RegularizedVolterra(order=2, memory=m),
        "TC3 (order 3, memory2 20, cubic memory m)": lambda m: RegularizedVolterra(
            order=3, memory=m
        ),
        "ED (order 1, memory m)": lambda m: EffectiveDynamics(memory=m),
        "NARX (ylag = ulag = m / 25, degree 3)": lambda m: NARX(
            ylag=m // 25, ulag=m // 25, degree=3
        ),
        "Hammerstein (degree 3, memory m)": lambda m: Hammerstein(memory=m),
        "Wiener (degree 3, memory m)": lambda m: Wiener(memory=m),
        "WH (degree 3, memory (m/2, m/2 + 1))": lambda m: WienerHammerstein(
            memory=(m // 2, m // 2 + 1)
        ),
    }
    print(f"{'model':<42}" + "".join(f"  n={n:<5} m={m:<9}" for n in ns for m in memories))
    for name, make in models.items():
        if only and not any(name.startswith(o) for o in only):
            continue
        row = f"{name:<42}"
        for n in ns:
            for m in memories:
                U, Y = bench.train.U[0][:n], bench.train.Y[0][:n]
                tracemalloc.start()
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    make(m).fit(U, Y)
                dt = time.perf_counter() - t0
                peak = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
                row += f"  {dt:7.2f} ({peak:5.0f})"
        print(row, flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=8000)
    ap.add_argument("--memory", type=int, default=150)
    ap.add_argument("--before", choices=("estimate", "full"), default="estimate")
    ap.add_argument("--orders", default="1,2", help="comma-separated, e.g. 1")
    ap.add_argument("--grid", action="store_true")
    ap.add_argument("--grid-only", action="store_true", help="the grid without the target run")
    ap.add_argument("--models", default="", help="comma-separated name starts for --grid")
    a = ap.parse_args()
    if not a.grid_only:
        target(a.n, a.memory, a.before, tuple(int(o) for o in a.orders.split(",")))
    if a.grid or a.grid_only:
        grid(only=tuple(m.strip() for m in a.models.split(",") if m.strip()))


if __name__ == "__main__":
    main()

"""Benchmarks of romkit.dynamics.

1. Duhamel convolution of 6 inputs x 1e5 steps (kernels as long as the record): FFT vs the
   direct sum (np.convolve per input, the reference implementation), same model, same run.
2. EffectiveDynamics(order=2) fit on 200 maneuvers of 400 samples (dual per-bin ridge
   solver, Gram matrices by FFT): wall time and peak memory (tracemalloc), against a naive
   per-bin ``np.linalg.lstsq`` loop (what one would write without batching), measured on a
   subset of bins in the same run and extrapolated to all bins.

Usage: python benchmarks/bench_dynamics.py [--quick]
"""

from __future__ import annotations

import argparse
import resource
import time
import tracemalloc

import numpy as np

from romkit.dynamics import EffectiveDynamics, StepResponseModel


def bench_convolution(n_steps: int, n_inputs: int = 6):
    rng = np.random.default_rng(0)
    t = np.arange(n_steps)
    H = np.stack(
        [1 - np.exp(-t / (200.0 * (i + 1))) * np.cos(t / (50.0 + i)) for i in range(n_inputs)],
        axis=-1,
    )[:, None, :]  # (n, 1, 6)
    u = rng.standard_normal((n_steps, n_inputs)).cumsum(axis=0) * 1e-2
    fft_model = StepResponseModel(H, method="fft").fit()
    direct_model = StepResponseModel(H, method="direct").fit()
    t0 = time.perf_counter()
    y_fft = fft_model.predict(u)
    t_fft = time.perf_counter() - t0
    t0 = time.perf_counter()
    y_dir = direct_model.predict(u)
    t_dir = time.perf_counter() - t0
    err = float(np.abs(y_fft - y_dir).max() / np.abs(y_dir).max())
    return t_fft, t_dir, err


def volterra_maneuvers(n_man, n, rng):
    """Maneuvers of a smooth second-order system (a lightly damped filter plus a square)."""
    from scipy import signal

    b, a = signal.butter(2, 0.1)
    U = [rng.standard_normal((n, 1)) for _ in range(n_man)]
    Y = []
    for u in U:
        z = signal.lfilter(b, a, u[:, 0])
        Y.append((z + 0.3 * signal.lfilter([0.5, 0.5], [1.0], z**2))[:, None])
    return U, Y


def naive_lstsq_time(U, Y, n_bins_measured=8):
    """Per-bin np.linalg.lstsq with explicitly built regressors (Eq. 2.18-2.19), SISO."""
    n = U[0].shape[0]
    P = 2 * n
    X = np.fft.fft(np.stack([u[:, 0] for u in U]), P, axis=1)
    Yh = np.fft.fft(
        np.concatenate([np.stack([y[:, 0] for y in Y]), np.stack([y[::-1, 0] for y in Y])], axis=1),
        axis=1,
    )
    m = np.arange(P)
    t0 = time.perf_counter()
    for k in range(n_bins_measured):
        l_ = (k - m) % P
        sel = m <= l_
        A = np.column_stack([X[:, k], X[:, m[sel]] * X[:, l_[sel]]])
        np.linalg.lstsq(A, Yh[:, k], rcond=None)
    return (time.perf_counter() - t0) / n_bins_measured * (P // 2 + 1)


def bench_effective(n_man=200, n=400, ridge=1e-2):
    rng = np.random.default_rng(1)
    U, Y = volterra_maneuvers(n_man, n, rng)
    tracemalloc.start()
    t0 = time.perf_counter()
    ed = EffectiveDynamics(order=2, ridge=ridge, tail="zero").fit(U, Y)
    t_fit = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    t_naive = naive_lstsq_time(U, Y)
    U2, Y2 = volterra_maneuvers(5, n, rng)

    def rel(model):
        pred = model.predict(U2)
        return float(np.mean([np.linalg.norm(p - y) / np.linalg.norm(y) for p, y in zip(pred, Y2)]))

    ed1 = EffectiveDynamics(order=1, tail="zero").fit(U, Y)
    return t_fit, peak / 2**20, t_naive, ed, (rel(ed), rel(ed1))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="1e4 steps, 50 maneuvers")
    args = ap.parse_args(argv)
    n_steps = 10_000 if args.quick else 100_000
    t_fft, t_dir, err = bench_convolution(n_steps)
    print(f"[convolution] 6 inputs x {n_steps} steps, kernels of {n_steps} lags")
    print(f"  FFT   : {t_fft:8.3f} s")
    print(f"  direct: {t_dir:8.3f} s   (np.convolve per input, reference implementation)")
    print(f"  speed-up direct/FFT = {t_dir / t_fft:.0f}x   max rel. difference {err:.1e}")
    n_man = 50 if args.quick else 200
    t_fit, peak, t_naive, ed, rel = bench_effective(n_man=n_man)
    print(
        f"[EffectiveDynamics(order=2)] {n_man} maneuvers x 400 samples, ridge=1e-2, tail=zero, "
        f"{ed.n_unknowns_} unknowns/bin, solver={ed.solver_}"
    )
    print(
        f"  fit   : {t_fit:8.2f} s   peak traced memory {peak:.0f} MiB, "
        f"process max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB"
    )
    print(
        f"  naive per-bin np.linalg.lstsq (extrapolated from 8 bins): {t_naive:8.2f} s "
        f"-> ratio naive/romkit = {t_naive / t_fit:.1f}x"
    )
    print(
        f"  relative L2 prediction error on 5 unseen maneuvers: EDV {rel[0]:.3f}, ED {rel[1]:.3f}"
    )


if __name__ == "__main__":
    main()

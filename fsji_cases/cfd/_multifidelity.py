"""Multi-fidelity surrogate of the slot-jet wall pressure on real CFD (Ch. 4.2 analog).

Cheap level: the semi-empirical JI model in 2-D use (:func:`model_profile`), many
Latin-hypercube samples. Expensive level: the laminar rhoCentralFoam slot-jet
cases (few). Three predictors of the wall ``p/p_inf`` profile are compared by
leave-one-out over the expensive samples (each left-out CFD case is predicted by a
model refitted without it, basis included):

- ``cheap``: the semi-empirical model itself at the left-out inputs;
- ``kriging``: expensive-only :class:`romkit.PODSurrogate` (POD + Kriging);
- ``fused``: :class:`romkit.MultiFidelityPOD` (expensive POD basis, cheap and
  expensive coefficients fused by co-Kriging, Eqs. 2.28-2.36).

Error metrics per left-out case (Table 4.2 layout): the normalized L2 norm of the
profile error, and the relative error of the JI force per unit span
``F = int (p/p_inf - 1) dx`` and of its moment about the slot; medians with
95 % bootstrap intervals (:func:`romkit.validation.bootstrap_median_ci`).

With 7 training cases in 3 inputs the Kriging correlation lengths often end on a
bound of ``theta_bounds`` (romkit's ``ThetaBoundWarning``); those warnings are
silenced inside the leave-one-out loop, the errors say how good the fits are.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from fsji_cases.cfd._slotjet import DESIGN_BOUNDS, X_REL, design, model_profile
from romkit import CoKriging, Kriging, MultiFidelityPOD, PODSurrogate, ThetaBoundWarning
from romkit.validation import bootstrap_median_ci


def functionals(x_rel=X_REL) -> np.ndarray:
    """Trapezoid weights of ``F = int (p/p_inf - 1) dx`` and ``M = int (p/p_inf - 1) x dx``.

    Applied to ``p/p_inf - 1`` (the fields are shifted by 1 before the surrogates).
    """
    x = np.asarray(x_rel, dtype=float)
    w = np.zeros_like(x)
    dx = np.diff(x)
    w[:-1] += 0.5 * dx
    w[1:] += 0.5 * dx
    return np.vstack([w, w * x])


def _fit_predict(method, Xc, Pc, Xe, Pe, Xt):
    with warnings.catch_warnings():
        # 7-point designs: theta often ends on a bound (said in the docstring)
        warnings.simplefilter("ignore", ThetaBoundWarning)
        if method == "kriging":
            m = PODSurrogate(regressor=Kriging(poly=0))
            return m.fit(Xe, Pe).predict(Xt)
        if method == "fused":
            m = MultiFidelityPOD(cokriging=CoKriging(rho="ls", poly=0, poly_diff=0))
            return m.fit(Xc, Pc, Xe, Pe).predict(Xt)
    raise ValueError(f"unknown method {method!r}")


def _normalize(X):
    lo = np.array([v[0] for v in DESIGN_BOUNDS.values()])
    hi = np.array([v[1] for v in DESIGN_BOUNDS.values()])
    return (np.asarray(X, float) - lo) / (hi - lo)


def loo_study(X_exp, P_exp, *, n_cheap: int = 200, seed: int = 7):
    """Leave-one-out comparison of cheap-only, expensive-only Kriging and fused models.

    Parameters
    ----------
    X_exp : array_like (n, 3)
        Expensive inputs (mach, pr, width).
    P_exp : array_like (n, n_points)
        CFD ``p/p_inf`` on :data:`X_REL`.
    n_cheap : int, default 200
        Cheap Latin-hypercube samples.
    seed : int, default 7
        Seed of the cheap design.

    Returns
    -------
    errors : pandas.DataFrame
        One row per (left-out case, method): ``l2``, ``force_rel``, ``moment_rel``.
    predictions : pandas.DataFrame
        Long table of the LOO profiles: ``case, method, x_rel, p_ratio``.
    """
    Xe = np.asarray(X_exp, dtype=float)
    Pe = np.asarray(P_exp, dtype=float) - 1.0
    Xc = design(n_cheap, seed)
    Pc = np.array([model_profile(*row) for row in Xc]) - 1.0
    L = functionals()
    rows, preds = [], []
    for i in range(len(Xe)):
        keep = np.arange(len(Xe)) != i
        out = {
            "cfd": Pe[i],
            "cheap": model_profile(*Xe[i]) - 1.0,
            "kriging": _fit_predict(
                "kriging",
                _normalize(Xc),
                Pc,
                _normalize(Xe[keep]),
                Pe[keep],
                _normalize(Xe[i : i + 1]),
            )[0],
            "fused": _fit_predict(
                "fused",
                _normalize(Xc),
                Pc,
                _normalize(Xe[keep]),
                Pe[keep],
                _normalize(Xe[i : i + 1]),
            )[0],
        }
        q_ref = L @ out["cfd"]
        for method, p in out.items():
            preds.append(
                pd.DataFrame({"case": i, "method": method, "x_rel": X_REL, "p_ratio": p + 1.0})
            )
            if method == "cfd":
                continue
            q = L @ p
            rows.append(
                {
                    "case": i,
                    "mach": Xe[i, 0],
                    "pr": Xe[i, 1],
                    "width_mm": 1e3 * Xe[i, 2],
                    "method": method,
                    "l2": float(np.linalg.norm(p - out["cfd"]) / np.linalg.norm(out["cfd"] + 1.0)),
                    "force_rel": float(abs(q[0] - q_ref[0]) / abs(q_ref[0])),
                    "moment_rel": float(abs(q[1] - q_ref[1]) / abs(q_ref[1])),
                }
            )
    return pd.DataFrame(rows), pd.concat(preds, ignore_index=True)


def ci_table(errors: pd.DataFrame, *, level: float = 0.95) -> pd.DataFrame:
    """Median error and bootstrap interval per method and metric (Table 4.2 layout)."""
    frames = []
    for method, d in errors.groupby("method", sort=False):
        ci = bootstrap_median_ci(
            d[["l2", "force_rel", "moment_rel"]], n_resamples=1000 * len(d), level=level
        )
        ci.insert(0, "method", method)
        frames.append(ci)
    return pd.concat(frames, ignore_index=True)

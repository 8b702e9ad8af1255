"""Boundary analysis and claims of the Sec. 7.3 stability study (from fitted SVM boundaries).

Boundary stiffness per altitude and Mach, boundary altitude per stiffness and
Mach, the decision-grid and boundary-point tables behind Figs. 7.16-7.17, and the
dissertation's statements about the boundaries checked on ours. Pure functions of
the fitted :class:`romkit.stability.SVMBoundary` objects and the sample tables;
nothing is simulated or written here.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fsji_cases.studies._stability_labels import NAMES, VEHICLES, Box, f1_hz
from romkit.stability import SVMBoundary

__all__ = [
    "boundary_altitude",
    "boundary_stiffness",
    "boundary_summary",
    "boundary_tables",
    "claims_table",
    "uniform_grid",
]


def _stiffness_line(box: Box, n: int = 181) -> np.ndarray:
    lo, hi = box.array[2]
    line = np.linspace(lo, hi, n)
    return 10.0**line if box.stiffness_axis == "log10" else line


def _predict_physical(svm: SVMBoundary, box: Box, Xp) -> np.ndarray:
    return svm.predict(box.from_physical(Xp))


def boundary_stiffness(svm, box: Box, altitude_km: float, mach: float):
    """Largest stiffness (%) still predicted unstable on one (altitude, Mach) line.

    Returns ``(stiffness_pct, kind)``; ``kind`` is ``"crossing"``, ``"all
    stable"`` (the box's lowest stiffness is returned) or ``"all unstable"``
    (its highest).
    """
    k = _stiffness_line(box)
    X = np.column_stack([np.full(k.size, altitude_km), np.full(k.size, mach), k])
    pred = _predict_physical(svm, box, X)
    if not pred.any():
        return float(k[0]), "all stable"
    if pred.all():
        return float(k[-1]), "all unstable"
    return float(k[np.flatnonzero(pred)[-1]]), "crossing"


def boundary_altitude(svm, box: Box, stiffness_pct: float, mach: float, n: int = 181):
    """Highest altitude (km) still predicted unstable at one stiffness and Mach."""
    h = np.linspace(box.array[0, 0], box.array[0, 1], n)
    X = np.column_stack([h, np.full(n, mach), np.full(n, stiffness_pct)])
    pred = _predict_physical(svm, box, X)
    if not pred.any():
        return float(h[0]), "all stable"
    if pred.all():
        return float(h[-1]), "all unstable"
    return float(h[np.flatnonzero(pred)[-1]]), "crossing"


def boundary_tables(box: Box, vehicle: str, svm: SVMBoundary, grid_n: tuple, points_n: int):
    """Decision grid (Fig. 7.17 data) and boundary points (Fig. 7.16 data) of one SVM.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The grid in box coordinates plus ``stiffness_pct``, and the boundary
        points in physical coordinates.
    """
    grid = svm.decision_grid(n=grid_n).to_frame(box.axis_names)
    grid["stiffness_pct"] = box.to_physical(grid[box.axis_names].to_numpy())[:, 2]
    grid.insert(0, "vehicle", vehicle)
    pts = svm.boundary_points(n=points_n)
    pts = pd.DataFrame(box.to_physical(pts) if len(pts) else np.zeros((0, 3)), columns=NAMES)
    pts.insert(0, "vehicle", vehicle)
    return grid, pts


def boundary_summary(box: Box, svms: dict) -> pd.DataFrame:
    """Boundary stiffness (and its f1) per altitude and Mach for each vehicle's SVM."""
    rows = []
    for vehicle, svm in svms.items():
        for mach in (2.0, 3.0, 4.0):
            for h in np.linspace(12, 30, 7):
                k, kind = boundary_stiffness(svm, box, h, mach)
                rows.append(
                    {
                        "box": box.name,
                        "vehicle": vehicle,
                        "mach": mach,
                        "altitude_km": h,
                        "boundary_stiffness_pct": k,
                        "boundary_f1_hz": f1_hz(k),
                        "kind": kind,
                    }
                )
    return pd.DataFrame(rows)


def _unstable_share(svm: SVMBoundary, n=21) -> float:
    return float(np.mean(svm.decision_grid(n=n).values > 0))


def _row(claim, vehicle, dissertation, ours, value, holds, box):
    return {
        "box": box,
        "claim": claim,
        "vehicle": vehicle,
        "dissertation": dissertation,
        "ours": ours,
        "value": value,
        "holds": holds,
    }


def claims_table(box: Box, svms: dict, samples: dict) -> pd.DataFrame:
    """Check the dissertation's Sec. 7.3 statements on our samples and boundaries."""
    rows = []
    for v, tab in samples.items():
        n_uns = int(tab.label.sum())
        rows.append(
            _row(
                "unstable samples found",
                v,
                "an unstable region inside Table 7.4 (Fig. 7.15: 12 km, Mach 3, 10 %)",
                f"{n_uns} of {len(tab)} simulations unstable",
                float(n_uns),
                bool(n_uns > 0),
                box.name,
            )
        )
    for v, svm in svms.items():
        lo = [boundary_stiffness(svm, box, 12.0, m)[0] for m in (2.0, 3.0, 4.0)]
        hi = [boundary_stiffness(svm, box, 30.0, m)[0] for m in (2.0, 3.0, 4.0)]
        rows.append(
            _row(
                "unstable at low altitude and low stiffness",
                v,
                "boundary stiffness falls as altitude rises",
                f"boundary stiffness {np.median(lo):.2f} % at 12 km vs {np.median(hi):.2f} % at "
                "30 km (median over Mach 2, 3, 4)",
                float(np.median(lo) - np.median(hi)),
                bool(np.median(lo) > np.median(hi)),
                box.name,
            )
        )
        ratios = []
        for h in np.linspace(12, 30, 7):
            ks = [boundary_stiffness(svm, box, h, m) for m in (2.0, 3.0, 4.0)]
            if all(kind == "crossing" for _, kind in ks):
                ratios.append(max(k for k, _ in ks) / min(k for k, _ in ks))
        rows.append(
            _row(
                "weak Mach dependence of the boundary",
                v,
                "boundary surfaces nearly parallel to the Mach axis (Fig. 7.17)",
                (
                    f"boundary stiffness varies by a factor {np.median(ratios):.2f} over Mach 2-4 "
                    f"(median over {len(ratios)} altitudes)"
                    if ratios
                    else "no altitude where the boundary crosses at all three Mach numbers"
                ),
                float(np.median(ratios)) if ratios else float("nan"),
                bool(ratios and np.median(ratios) <= 1.4),
                box.name,
            )
        )
    if set(svms) == set(VEHICLES):
        fa, fb = _unstable_share(svms["finned"]), _unstable_share(svms["baseline"])
        rows.append(
            _row(
                "finned vehicle unstable over a larger region",
                "both",
                "yes",
                f"unstable share of the box (21^3 grid): finned {fa:.3f}, finless {fb:.3f}",
                fa - fb,
                bool(fa > fb),
                box.name,
            )
        )
        dk, dh = [], []
        for m in (2.0, 3.0, 4.0):
            for h in np.linspace(12, 30, 7):
                kf, kindf = boundary_stiffness(svms["finned"], box, h, m)
                kb, kindb = boundary_stiffness(svms["baseline"], box, h, m)
                if kindf == kindb == "crossing":
                    dk.append(kf / kb - 1.0)
            for k in _stiffness_line(box, 7):
                hf, kindf = boundary_altitude(svms["finned"], box, k, m)
                hb, kindb = boundary_altitude(svms["baseline"], box, k, m)
                if kindf == kindb == "crossing":
                    dh.append(hf - hb)
        rows.append(
            _row(
                "finned boundary at ~40 % higher stiffness",
                "both",
                "+40 %",
                (
                    f"median {100 * np.median(dk):+.0f} % over {len(dk)} (altitude, Mach) lines "
                    "where both boundaries cross"
                    if dk
                    else "no (altitude, Mach) line where both boundaries cross"
                ),
                float(np.median(dk)) if dk else float("nan"),
                bool(dk and 0.2 <= np.median(dk) <= 0.6),
                box.name,
            )
        )
        rows.append(
            _row(
                "finned boundary ~5 km higher in altitude",
                "both",
                "+5 km",
                (
                    f"median {np.median(dh):+.1f} km over {len(dh)} (stiffness, Mach) lines "
                    "where both boundaries cross"
                    if dh
                    else "no (stiffness, Mach) line where both boundaries cross"
                ),
                float(np.median(dh)) if dh else float("nan"),
                bool(dh and 2.5 <= np.median(dh) <= 7.5),
                box.name,
            )
        )
    return pd.DataFrame(rows)


def uniform_grid(box: Box, n: int) -> np.ndarray:
    """Return the ``n^3`` uniform grid of the box (box coordinates)."""
    axes = [np.linspace(lo, hi, n) for lo, hi in box.array]
    return np.column_stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")])

"""The CFD database of the package: which cases, and the compact tables built from them.

:func:`database_cases` lists every case; :func:`build_tables` turns the finished
cases into the compact tables that ship in ``fsji_cases/cfd/data`` (read back by
:func:`load_shipped`). All cases are inviscid (Euler) on this project's grids:
2-D planar or axisymmetric, never the dissertation's 3-D RANS.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.cfd import _jetswitch_tables
from fsji_cases.cfd._cases import CaseResult, WallCase, data_dir, run_cases
from fsji_cases.cfd._indicial import build_indicial_tables, indicial_cases
from fsji_cases.cfd._jetswitch import run_jetswitch_database
from fsji_cases.cfd._slotjet import (
    SLOTJET_FLOW_THROUGHS,
    SLOTJET_N,
    SLOTJET_SEED,
    X_REL,
    cfd_profile,
    design,
    grid_cases,
    grid_profiles,
    model_profile,
    slot_jet_case,
)
from fsji_cases.cfd._validation import (
    P_INF,
    T_INF,
    planar_profile_case,
    planar_reference,
    vehicle_axisymmetric_case,
)
from fsji_cases.vehicle import AeroModel, Vehicle
from romkit.utils import atomic_write_bytes

#: Planar profile surfaces: (profile, alpha_deg, side), Mach 3.
PLANAR_SET = (
    ("wedge", 0.0, "windward"),
    ("wedge", 10.0, "windward"),
    ("wedge", 20.0, "windward"),
    ("wedge", 10.0, "leeward"),
    ("wedge", 20.0, "leeward"),
    ("wedge", 30.0, "leeward"),
    ("ogive", 0.0, "windward"),
    ("ogive", 10.0, "windward"),
    ("ogive", 10.0, "leeward"),
    ("ogive", 20.0, "leeward"),
    ("ogive", 30.0, "leeward"),
)
PLANAR_MACH = 3.0
#: Planar surfaces that need a longer run than the default 3 flow-through times: the
#: 30-deg windward wedge (4 deg below detachment) has slow post-shock flow (M ~ 1.4),
#: and after 3 passages its aft half was still 6 % low and moving (measured: 3 / 6
#: passages give an aft-half mean of 5.954 / 6.342 against the exact 6.356).
PLANAR_FLOW_THROUGHS = {("wedge", 20.0, "windward"): 6.0}
#: Axisymmetric baseline vehicle at alpha = 0: Mach numbers (Table 6.1 range 2-4).
AXISYM_MACH = (2.0, 3.0, 4.0)
#: Grid-convergence case: the planar ogive windward at alpha = 0, grids n x n/2.
GRID_NX = (60, 120, 240)

TABLES = (
    "cases",
    "planar_surface",
    "grid_convergence",
    "axisym_surface",
    "axisym_loads",
    "slotjet_profiles",
    "slotjet_grid",
    # Transient 1: step in incidence (fsji_cases.cfd._indicial)
    "indicial_history",
    "indicial_lift",
    "indicial_cases",
    # jet switched on / off and the total-pressure jet BC (fsji_cases.cfd._jetswitch)
    "jetswitch_cases",
    "jetswitch_states",
    "jetswitch_forces",
    "jetswitch_history",
    "jetswitch_total",
)


def database_cases(quick: bool = False) -> dict[str, list[WallCase]]:
    """Return the cases of the database, by group.

    Parameters
    ----------
    quick : bool, default False
        Coarser grids (planar 60 x 30, axisymmetric 60 x 20, grid study 30/60/120),
        for a fast rerun; the shipped data are the full grids.
    """
    nx = 60 if quick else 120
    planar = [
        planar_profile_case(
            p,
            a,
            s,
            PLANAR_MACH,
            n_x=nx,
            n_y=nx // 2,
            flow_throughs=PLANAR_FLOW_THROUGHS.get((p, a, s), 3.0),
        )
        for p, a, s in PLANAR_SET
    ]
    grids = tuple(n // 2 for n in GRID_NX) if quick else GRID_NX
    grid = [
        planar_profile_case("ogive", 0.0, "windward", PLANAR_MACH, n_x=n, n_y=n // 2) for n in grids
    ]
    ax_nx, ax_ny = (60, 20) if quick else (80, 24)
    axisym = [vehicle_axisymmetric_case(m, n_x=ax_nx, n_y=ax_ny) for m in AXISYM_MACH]
    sj_nx, sj_ny = (60, 26) if quick else (100, 44)
    slotjet = [
        slot_jet_case(m, pr, w, n_x=sj_nx, n_y=sj_ny, flow_throughs=SLOTJET_FLOW_THROUGHS)
        for m, pr, w in design(SLOTJET_N, SLOTJET_SEED)
    ]
    groups = {"planar": planar, "grid": grid, "axisym": axisym, "slotjet": slotjet}
    groups["slotjet_grid"] = grid_cases(quick)
    # Transient 1: flat plate given a step in incidence (frame change), fsji_cases.cfd._indicial

    groups["indicial"] = indicial_cases(quick)
    return groups


def run_database(root, executor=None, *, quick: bool = False) -> dict[str, list[CaseResult]]:
    """Run (or reuse, see :func:`run_case`) every case of :func:`database_cases`."""
    groups = database_cases(quick)
    unique = {}
    for cases in groups.values():
        for c in cases:
            unique.setdefault(c.name, c)
    done = {r.case.name: r for r in run_cases(list(unique.values()), root, executor)}
    out = {g: [done[c.name] for c in cases] for g, cases in groups.items()}
    # jet switched on / off and the total-pressure jet BC: their own runner

    out.update(run_jetswitch_database(root, executor, quick=quick))
    return out


# ------------------------------------------------------------------ tables
def _planar_coefficients(case: WallCase, wall: pd.DataFrame, column: str) -> tuple[float, float]:
    """Pressure force per unit span on the surface, (C_axial, C_normal) on q_inf x chord."""
    xw, yw = np.asarray(case.x), np.asarray(case.y)
    # face lengths from the face centres: the wall is resolved, use the midpoints
    xc = wall["x"].to_numpy()
    edges = np.concatenate([[xw[0]], 0.5 * (xc[1:] + xc[:-1]), [xw[-1]]])
    ye = np.interp(edges, xw, yw)
    dx, dy = np.diff(edges), np.diff(ye)
    dp = wall[column].to_numpy() - 1.0
    qn = 0.5 * case.gamma * case.mach**2  # q_inf / p_inf
    chord = xw[-1] - xw[0]
    # the body lies below the wall, the flow above it: the body's outward normal is
    # (-dy, dx)/ds and the pressure force on the body -dp n ds = dp (dy, -dx). Returned:
    # C_axial = sum dp dy (drag-like, + aft) and C_normal = sum dp dx (+ pressing onto
    # the wall), both on q_inf x chord.
    return float(np.sum(dp * dy) / (qn * chord)), float(np.sum(dp * dx) / (qn * chord))


def observed_order(f1: float, f2: float, f3: float, ratio: float = 2.0) -> dict:
    """Observed order and Richardson estimate from three grids (``f1`` finest).

    ``p = ln((f3 - f2)/(f2 - f1)) / ln r``, ``f_exact ~ f1 + (f1 - f2)/(r^p - 1)``,
    Roache's grid-convergence index on the fine grid ``GCI = 1.25 |(f1 - f2)/f1| / (r^p - 1)``.
    NaN order when the differences change sign (oscillatory convergence).
    """
    e21, e32 = f1 - f2, f2 - f3
    if e21 == 0 or e32 / e21 <= 0:
        p = float("nan")
        rich = float("nan")
        gci = float("nan")
    else:
        p = math.log(e32 / e21) / math.log(ratio)
        rich = f1 + e21 / (ratio**p - 1.0)
        gci = 1.25 * abs(e21 / f1) / (ratio**p - 1.0)
    return {"observed_order": p, "richardson": rich, "gci_fine": gci}


def _case_row(r: CaseResult) -> dict:
    m = r.meta
    c = r.case
    return {
        "name": c.name,
        "family": c.tags.get("family", ""),
        "mach": c.mach,
        "n_x": c.n_x,
        "n_y": c.n_y,
        "n_cells": m["n_cells"],
        "n_steps": m["n_steps"],
        "cpu_seconds": m["cpu_seconds"],
        "us_per_cell_step": 1e6 * m["cpu_seconds"] / max(m["n_cells"] * m["n_steps"], 1),
        "max_abs_dp_last": m["max_abs_dp_last"],
        "flow_throughs": c.flow_throughs,
        "max_co": c.max_co,
        "solver": m["solver"],
        "openfoam_version": m["openfoam_version"],
        "settings": json.dumps(m["settings"], sort_keys=True, default=repr),
    }


def build_tables(results: dict[str, list[CaseResult]]) -> dict[str, pd.DataFrame]:
    """Compact tables of a finished database (what ships in ``fsji_cases/cfd/data``)."""
    # jet switch / total-BC groups: tables of their own (not CaseResult lists)
    jetswitch_tables = _jetswitch_tables.build_jetswitch_tables(results)
    results = {k: v for k, v in results.items() if k not in _jetswitch_tables.GROUPS}
    # the steady cases; the transient ones have their own case tables (indicial_cases,
    # jetswitch_cases), so a rebuilt cases table is the shipped one
    allres = {r.case.name: r for g, rs in results.items() if g != "indicial" for r in rs}
    tables = {"cases": pd.DataFrame([_case_row(r) for r in allres.values()])}

    frames = []
    planar_names = {r.case.name for r in results["planar"]}
    grid_only = [r for r in results["grid"] if r.case.name not in planar_names]
    for group, r in [("planar", r) for r in results["planar"]] + [("grid", r) for r in grid_only]:
        d = planar_reference(r.case, r.wall)
        d.insert(0, "case", r.case.name)
        d.insert(1, "group", group)
        for k in ("profile", "alpha_deg", "side"):
            d.insert(1, k, r.case.tags[k])
        d["n_x"] = r.case.n_x
        d["mach"] = r.case.mach
        frames.append(d)
    tables["planar_surface"] = pd.concat(frames, ignore_index=True)

    rows = []
    for r in results["grid"]:
        d = planar_reference(r.case, r.wall)
        cx, cy = _planar_coefficients(r.case, d, "p_ratio")
        rows.append(
            {
                "n_x": r.case.n_x,
                "n_y": r.case.n_y,
                "n_cells": r.case.n_cells,
                "C_axial": cx,
                "C_normal": cy,
            }
        )
    g = pd.DataFrame(rows).sort_values("n_x", ascending=False).reset_index(drop=True)
    d0 = planar_reference(results["grid"][0].case, results["grid"][0].wall)
    se = _planar_coefficients(results["grid"][0].case, d0, "p_se")
    for q, ref in (("C_axial", se[0]), ("C_normal", se[1])):
        est = observed_order(*g[q].to_numpy()[:3])
        for k, v in est.items():
            g[f"{q}_{k}"] = v
        g[f"{q}_shock_expansion"] = ref
    tables["grid_convergence"] = g

    surf, loads = [], []
    vehicle = Vehicle.baseline()
    models = {w: AeroModel(vehicle, windward=w) for w in ("shock-expansion", "tangent-cone")}
    for r in results["axisym"]:
        c, w = r.case, r.wall
        mach = c.mach
        xs = w["x"].to_numpy()
        theta = np.arctan(vehicle.radius_slope(xs))
        d = w[["x", "y", "p_ratio", "dp_last"]].copy()
        d.insert(0, "mach", mach)
        d["theta_deg"] = np.degrees(theta)
        for wname, col in (("shock-expansion", "p_tw"), ("tangent-cone", "p_tc")):
            d[col] = models[wname].steady_pressure_ratio(mach, theta)
        surf.append(d)
        loads.append(axisym_loads_row(mach, xs, w["p_ratio"].to_numpy(), models, c.gamma))
    tables["axisym_surface"] = pd.concat(surf, ignore_index=True)
    tables["axisym_loads"] = pd.DataFrame(loads)
    prof = []
    for i, r in enumerate(results.get("slotjet", [])):
        c = r.case
        width = c.tags["width"]
        prof.append(
            pd.DataFrame(
                {
                    "sample": i,
                    "case": c.name,
                    "mach": c.mach,
                    "pr": c.tags["pr"],
                    "width": width,
                    "x_rel": X_REL,
                    "p_cfd": cfd_profile(r.wall),
                    "p_model": model_profile(c.mach, c.tags["pr"], width),
                }
            )
        )
    tables["slotjet_profiles"] = pd.concat(prof, ignore_index=True) if prof else pd.DataFrame()
    tables["slotjet_grid"] = grid_profiles(results.get("slotjet_grid", []))
    # Transient 1: step in incidence (station histories, c_n histories, case rows)

    tables.update(build_indicial_tables(results.get("indicial", [])))
    tables.update(jetswitch_tables)
    return tables


def panel_axial_coefficient(model, x, p_ratio, mach, gamma=1.4, *, nose_only=False) -> float:
    """Axial-force coefficient of an axisymmetric ``p/p_inf(x)`` mapped onto the panel mesh.

    The wall pressure (a function of x only at alpha = 0) is interpolated to the
    body-panel centroids of ``model.mesh`` and integrated as the panel model does,
    ``C_A = -sum (p/p_inf - 1) A n_x / (q_inf/p_inf S_ref)`` (no base pressure).

    Parameters
    ----------
    model : AeroModel
        Supplies the panel mesh and ``s_ref``.
    x, p_ratio : array_like
        Wall stations (m, increasing) and p/p_inf there.
    mach, gamma : float
    nose_only : bool, default False
        Sum over the ogive nose panels only (the forebody share).
    """
    mesh = model.mesh
    body = mesh.component == "body"
    if nose_only:
        body = body & (mesh.x < model.vehicle.nose_length)
    dp = np.interp(mesh.x[body], np.asarray(x, float), np.asarray(p_ratio, float)) - 1.0
    qn = 0.5 * gamma * mach**2
    return float(-np.sum(dp * mesh.areas[body] * mesh.normals[body, 0]) / (qn * model.s_ref_))


def axisym_loads_row(mach, x, p_ratio, models, gamma=1.4) -> dict:
    """CFD and panel-model axial-force coefficients (whole body and nose) at alpha = 0."""
    m_tw, m_tc = models["shock-expansion"], models["tangent-cone"]
    row = {
        "mach": mach,
        "CA_cfd": panel_axial_coefficient(m_tw, x, p_ratio, mach, gamma),
        "CA_nose_cfd": panel_axial_coefficient(m_tw, x, p_ratio, mach, gamma, nose_only=True),
    }
    for label, model in (("tangent_wedge", m_tw), ("tangent_cone", m_tc)):
        # the model's own loads; its panel pressures integrated the same way for the nose share
        ld = model.loads(mach, P_INF, T_INF, 0.0, gamma=gamma)
        row[f"CA_{label}"] = ld.CA
        mesh = model.mesh
        nose = (mesh.component == "body") & (mesh.x < model.vehicle.nose_length)
        dp = ld.panel_pressure[nose] / P_INF - 1.0
        qn = 0.5 * gamma * mach**2
        row[f"CA_nose_{label}"] = float(
            -np.sum(dp * mesh.areas[nose] * mesh.normals[nose, 0]) / (qn * model.s_ref_)
        )
    return row


def save_tables(tables: dict[str, pd.DataFrame], folder) -> None:
    """Write the tables as ``<name>.csv.gz`` (atomically) into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, df in tables.items():
        data = df.to_csv(index=False, float_format="%.6g").encode()
        import gzip

        atomic_write_bytes(folder / f"{name}.csv.gz", gzip.compress(data, mtime=0))


def load_shipped(folder=None) -> dict[str, pd.DataFrame]:
    """Read the shipped tables (or those in ``folder``).

    Raises
    ------
    FileNotFoundError
        If a table is missing (a broken installation).
    """
    folder = data_dir() if folder is None else Path(folder)
    out = {}
    for name in TABLES:
        path = folder / f"{name}.csv.gz"
        if not path.exists():
            raise FileNotFoundError(f"CFD table {name!r} not found at {path}.")
        try:
            out[name] = pd.read_csv(path)
        except pd.errors.EmptyDataError:  # a group without cases (e.g. no slot-jet runs)
            out[name] = pd.DataFrame()
    return out


__all__ = [
    "P_INF",
    "T_INF",
    "build_tables",
    "database_cases",
    "load_shipped",
    "observed_order",
    "run_database",
    "save_tables",
]

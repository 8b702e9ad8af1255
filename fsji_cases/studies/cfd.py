"""CFD reference level: rhoCentralFoam cases against the engineering models.

``fsji reproduce cfd`` draws its tables and figures from the compact results that
ship inside the package (``fsji_cases/cfd/data``), so it runs on any machine
without OpenFOAM; ``fsji reproduce cfd --rerun`` reruns the cases with
OpenFOAM (through foamlib) into ``out_dir/cache/cfd_cases`` (resumable: a finished
case is not rerun) and rebuilds the tables from them.

Every CFD number here is a 2-D planar or axisymmetric **Euler** solution
(rhoCentralFoam, Kurganov central-upwind scheme) on this project's grids, except
the one 3-D Euler family of the body at incidence (``cfd_body3d_*``); none is the
dissertation's 3-D FUN3D RANS.

Tables written into ``out_dir``:

- ``cfd_cases.csv``: one row per case (grid, steps, CPU seconds, steadiness
  check, OpenFOAM version, full settings);
- ``cfd_planar_surface.csv``: wall p/p_inf of the planar profiles with the 2-D
  shock-expansion (``p_se``) and panel tangent-wedge (``p_tw``) values;
- ``cfd_planar_errors.csv``: per surface, RMS and max error of each model
  against CFD (faces beyond 5 % chord: the first cells smear the leading-edge shock);
- ``cfd_grid_convergence.csv``: three grids, observed order, Richardson estimate;
- ``cfd_axisym_surface.csv``, ``cfd_axisym_errors.csv``, ``cfd_axisym_loads.csv``:
  the baseline vehicle at alpha = 0 against the panel model's tangent-wedge
  ("shock-expansion") and tangent-cone options: surface pressure per body part,
  axial-force coefficient (forebody and whole body without base);
- ``cfd_slotjet_profiles.csv``: the laminar slot-jet CFD wall profiles with the
  semi-empirical model's; ``cfd_mf_errors.csv``, ``cfd_mf_ci.csv`` (Table 4.2
  layout), ``cfd_mf_loo_profiles.csv``: leave-one-out comparison of the cheap model,
  expensive-only Kriging and the fused multi-fidelity POD (Fig. 4.7 analog);
- ``cfd_indicial_history.csv``, ``cfd_indicial_lift.csv``, ``cfd_indicial_summary.csv``,
  ``cfd_indicial_cases.csv`` (Transient 1, :mod:`fsji_cases.cfd._indicial`): a flat
  plate given a step in incidence by a frame change, Mach 1.5-3, 1-10 deg: wall
  p/p_inf at stations vs time and the surface's c_n vs chords travelled (CFD,
  linear exact solution, the local indicial model of ``UnsteadyLoads``), and per
  case the t = 0+ (piston) value, the final value, the time to 90 % and the
  model's RMS error (:func:`indicial_tables`).
- ``cfd_jetswitch_cases``, ``cfd_jetswitch_metrics``, ``cfd_jetswitch_symmetry``,
  ``cfd_jetswitch_forces``, ``cfd_jetswitch_xt``: the laminar slot jet switched on
  and off against the transient JI model (memory law on the CFD's own end states,
  and the full cheap model); ``cfd_jetswitch_total``: the ``jet_bc="total"`` jet
  against the sonic exit.
- ``cfd_body3d_cases``, ``cfd_body3d_stations``, ``cfd_body3d_sections``,
  ``cfd_body3d_loads``, ``cfd_body3d_grid``, ``cfd_body3d_history``
  (:mod:`fsji_cases.cfd._body3d`): the one 3-D family, Euler of the baseline body at
  Mach 3 and alpha 5, 10, 20 deg on a half-domain O-grid (coarse and medium),
  against the current panel model (default, its inviscid part, the slender-body
  option and the inviscid local-inclination tangent-wedge / tangent-cone kernels):
  circumferential Cp at x/L = 0.065, 0.5, 0.9, sectional
  normal force, C_N, C_A, C_m. Euler has no viscous crossflow separation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.cfd import (
    INSTALL_HINT,
    P_INF_JET,
    FoamNotFoundError,
    body3d_study,
    build_tables,
    ci_table,
    foam_available,
    indicial_summary,
    jet_force,
    jetswitch_study_tables,
    load_shipped,
    loo_study,
    model_columns,
    observed_order,
    rerun_body3d,
    run_database,
    save_tables,
    separation_onset,
)
from fsji_cases.vehicle import Vehicle
from romkit.utils import atomic_to_csv

DESCRIPTION = (
    "rhoCentralFoam (2-D / axisymmetric Euler, shipped results; --rerun needs "
    "OpenFOAM) vs shock-expansion, tangent wedge and tangent cone; grid convergence; "
    "slot-jet multi-fidelity on laminar CFD; transients: step in incidence vs the local "
    "indicial model, slot jet switched on / off vs the transient JI model; 3-D Euler of "
    "the body at incidence vs the panel model"
)

SOURCE = (
    "OpenFOAM rhoCentralFoam, 2-D planar / axisymmetric Euler, 2-D laminar slot jet and "
    "3-D Euler of the body at incidence on this project's grids (shipped results), not "
    "the dissertation's 3-D FUN3D RANS"
)
RUN_TIME = ("~20 s (shipped data)", "~30 s (shipped data); --rerun: ~65 CPU-min")
CAPTIONS = {
    "fig_cfd_planar_wedge.png": "planar 10-deg wedge at incidence, Mach 3: rhoCentralFoam "
    "wall p/p_inf vs the exact oblique shock / Prandtl-Meyer value",
    "fig_cfd_planar_ogive.png": "planar vehicle outline (ogive + cylinder) at incidence, Mach 3: "
    "CFD vs 2-D shock-expansion and the panel model's tangent-wedge kernel",
    "fig_cfd_grid_convergence.png": "three-grid convergence of the planar ogive surface force, "
    "observed order and Richardson estimate",
    "fig_cfd_axisymmetric_vehicle.png": "baseline vehicle at alpha 0, Mach 2-4: axisymmetric "
    "Euler wall pressure vs tangent wedge and tangent cone, axial-force coefficients",
    "fig_cfd_slotjet_multifidelity.png": "slot jet on a flat plate: leave-one-out profiles of "
    "the cheap model, expensive-only POD-Kriging and fused MF-POD; median errors with CIs",
    "fig_cfd_indicial_lift.png": "flat plate given a step in incidence at t = 0 (frame "
    "change), 2-D Euler: normal force of one surface c_n(s)/c_n(final) vs chords travelled, "
    "CFD vs the exact linear solution (Lomax/Chang) and the local indicial model "
    "(UnsteadyLoads); thin: the CFD's numerical start-up (clipped)",
    "fig_cfd_indicial_stations.png": "same, Mach 2, +-5 and +-10 deg: wall p/p_inf at "
    "x/c = 0.25-0.95 vs time (x/c = 0.1, in the table, carries the leading-edge shock's "
    "numerical oscillation)",
    "cfd_indicial_summary.csv": "per step-in-incidence case: piston value at 0+, final "
    "value vs oblique shock / Prandtl-Meyer, time to 90 %, model RMS errors",
    "fig_cfd_slotjet_grid.png": "slot jet (Mach 3, PR 5, 1 mm) on three grids: wall p/p_inf; the "
    "laminar separation length is not grid-converged",
    "cfd_slotjet_grid_summary.csv": "slot-jet grid study: separation onset, JI forces per span, "
    "observed order per grid",
    "cfd_mf_ci.csv": "median LOO errors with bootstrap 95 % CIs per method (Table 4.2 layout)",
    "cfd_*.csv": "data behind the CFD figures (see fsji_cases.studies.cfd)",
    # jet switched on / off (fsji_cases.cfd._jetswitch)
    "fig_cfd_jetswitch_xt.png": "laminar slot jet switched on and off (2-D, not 3-D RANS): "
    "x-t maps of wall p/p_inf, CFD vs the transient JI memory law on the CFD's end states "
    "(a) and the full cheap model (b)",
    "fig_cfd_jetswitch_forces.png": "slot jet switched on and off: upstream / downstream JI "
    "force per span after the switch, CFD vs models (a), (b); the off response inverted",
    "fig_cfd_jet_total.png": "slot jet with OpenFOAM's total-pressure / total-temperature jet "
    "BC vs the sonic exit: wall p/p_inf, exit Mach number and jet mass flow",
    "cfd_jetswitch_metrics.csv": "per switch case and source (CFD, model a, model b): force "
    "changes, 63 / 90 % times, x-t RMS error, arrival times, fitted upstream_time_factor",
    "cfd_jetswitch_symmetry.csv": "CFD on-response vs inverted off-response per design point",
    "cfd_jetswitch_total.csv": "jet_bc='total' vs sonic exit: profiles, mass flow, exit state",
    # 3-D Euler of the body at incidence (fsji_cases.cfd._body3d)
    "fig_cfd_body3d.png": "baseline body at Mach 3, alpha 5 / 10 / 20 deg, 3-D Euler (no "
    "viscous crossflow separation) vs the panel model: circumferential Cp at three stations, "
    "sectional normal force, C_N, C_m, C_A",
    "cfd_body3d_loads.csv": "3-D Euler vs panel model per case: C_N, C_A, C_m, relative "
    "differences, the model's share of the cut tip",
    "cfd_body3d_grid.csv": "3-D Euler grid check: coarse vs medium grid C_N, C_A, C_m",
}


@dataclass(frozen=True)
class CFDSettings:
    """What the study's results depend on.

    ``rerun`` reruns the OpenFOAM cases (else the shipped tables are drawn);
    ``quick`` coarsens the rerun grids and the cheap design of the MF study.
    """

    quick: bool = False
    n_cheap: int = 200


def settings(quick: bool) -> CFDSettings:
    """Return the study's settings (``quick``: 60 cheap samples, coarse rerun grids)."""
    return CFDSettings(quick=quick, n_cheap=60 if quick else 200)


#: Faces closer than this fraction of the chord to the leading edge are left out
#: of the planar error norms (the scheme smears the leading-edge shock over them).
LE_EXCLUDE = 0.05


def _rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a * a))) if a.size else float("nan")


def planar_errors(surface: pd.DataFrame) -> pd.DataFrame:
    """RMS / max error of shock-expansion and tangent wedge against CFD, per surface."""
    rows = []
    for name, d in surface.groupby("case", sort=False):
        chord = d["x"].max()
        keep = d[d["x"] > LE_EXCLUDE * chord]
        row = {
            "case": name,
            "group": d["group"].iloc[0],
            "profile": d["profile"].iloc[0],
            "alpha_deg": d["alpha_deg"].iloc[0],
            "side": d["side"].iloc[0],
            "n_x": int(d["n_x"].iloc[0]),
            "theta_le_deg": float(d["theta_deg"].iloc[0]),
            "p_cfd_mean": float(keep["p_ratio"].mean()),
        }
        for col, label in (("p_se", "shock_expansion"), ("p_tw", "tangent_wedge")):
            err = keep[col] - keep["p_ratio"]
            row[f"rms_{label}"] = _rms(err)
            row[f"max_{label}"] = float(np.max(np.abs(err)))
            row[f"rel_rms_{label}"] = _rms(err / keep["p_ratio"])
        rows.append(row)
    return pd.DataFrame(rows)


def axisym_errors(surface: pd.DataFrame) -> pd.DataFrame:
    """RMS relative error of the panel kernels against CFD on nose, cylinder and flare."""
    v = Vehicle.baseline()
    parts = {
        "nose": (0.02 * v.nose_length, v.nose_length),
        "cylinder": (v.nose_length, v.flare_start),
        "flare": (v.flare_start, v.length),
    }
    rows = []
    for mach, d in surface.groupby("mach"):
        for part, (a, b) in parts.items():
            s = d[(d["x"] > a) & (d["x"] <= b)]
            row = {"mach": mach, "part": part, "n_faces": len(s), "p_cfd_mean": s["p_ratio"].mean()}
            for col, label in (("p_tw", "tangent_wedge"), ("p_tc", "tangent_cone")):
                row[f"rel_rms_{label}"] = _rms((s[col] - s["p_ratio"]) / s["p_ratio"])
                row[f"mean_{label}"] = s[col].mean()
            rows.append(row)
    return pd.DataFrame(rows)


def multifidelity_tables(profiles: pd.DataFrame, *, quick: bool = False) -> dict:
    """LOO errors, Table 4.2-style intervals and LOO profiles of the slot-jet surrogates."""
    if profiles.empty or profiles["sample"].nunique() < 4:
        return {}  # leave-one-out needs a few expensive cases
    samples = profiles.groupby("sample", sort=True)
    X = np.array([[g["mach"].iloc[0], g["pr"].iloc[0], g["width"].iloc[0]] for _, g in samples])
    P = np.array([g["p_cfd"].to_numpy() for _, g in samples])
    errors, preds = loo_study(X, P, n_cheap=settings(quick).n_cheap)
    return {"cfd_mf_errors": errors, "cfd_mf_ci": ci_table(errors), "cfd_mf_loo_profiles": preds}


# ------------------------------------------------------------------ Transient 1: step in incidence
def indicial_tables(raw: dict) -> dict[str, pd.DataFrame]:
    """Study tables of the flat plate given a step in incidence (:mod:`fsji_cases.cfd._indicial`).

    ``cfd_indicial_history`` (wall p/p_inf at stations vs time: CFD, linear exact,
    the model in both ``indicial_state`` compositions, recomputed with today's
    model, and ``p_model`` its default), ``cfd_indicial_lift`` (c_n vs chords
    travelled, also normalized by each curve's own final value: ``cn_norm_*``),
    ``cfd_indicial_summary`` (:func:`fsji_cases.cfd._indicial.indicial_summary`) and
    ``cfd_indicial_cases``.
    Empty when the shipped data hold no indicial cases.
    """
    hist = raw.get("indicial_history")
    if hist is None or hist.empty:
        return {}
    lift, cases = raw["indicial_lift"], raw["indicial_cases"]
    hist, lift = model_columns(hist, lift, cases)  # today's model, both states
    summary = indicial_summary(hist, lift, cases)
    finals = [f"cn_final_{k}" for k in ("cfd", "linear", "model")]
    lift = lift.merge(summary[["case", *finals]], on="case", how="left")
    for k in ("cfd", "linear", "model"):
        lift[f"cn_norm_{k}"] = lift[f"cn_{k}"] / lift[f"cn_final_{k}"]
    lift = lift.drop(columns=finals)
    return {
        "cfd_indicial_history": hist,
        "cfd_indicial_lift": lift,
        "cfd_indicial_summary": summary,
        "cfd_indicial_cases": cases,
    }


def jetswitch_tables(raw: dict[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """Slot jet switched on / off against the transient JI model, and the total-pressure BC.

    See :func:`fsji_cases.cfd.jetswitch_study_tables` (``cfd_jetswitch_*``).
    """
    return jetswitch_study_tables(raw)


def slotjet_grid_summary(grid: pd.DataFrame) -> pd.DataFrame:
    """Per grid of the slot-jet grid study: separation onset, JI forces, peak; observed order.

    ``x_s_mm`` is the distance ahead of the slot centre where ``p/p_inf`` first exceeds
    1.3 (:func:`fsji_cases.cfd._jetswitch_tables.separation_onset`); ``F_up`` / ``F_down``
    the JI force per span ahead of / behind the slot centre, ``p_inf int (p/p_inf - 1)
    dx`` over the stations (N/m). The ``*_order`` columns are the observed order of
    :func:`fsji_cases.cfd.observed_order` on the three grids (refinement ratio 1.4;
    NaN when the differences change sign); ``*_richardson`` its Richardson estimate,
    given only where the order is at least 0.5 (below that the grids are not in the
    asymptotic range and the extrapolation means nothing).
    """
    rows = []
    for (nx, ny), g in grid.groupby(["n_x", "n_y"], sort=False):
        x, p = g["x_rel"].to_numpy(), g["p_cfd"].to_numpy()
        rows.append(
            {
                "n_x": nx,
                "n_y": ny,
                "n_cells": int(g["n_cells"].iloc[0]),
                "x_s_mm": 1e3 * separation_onset(x, p),
                "F_up": float(jet_force(x, p, P_INF_JET, "up")),
                "F_down": float(jet_force(x, p, P_INF_JET, "down")),
                "p_peak": float(p.max()),
                "max_abs_dp_last": float(g["max_abs_dp_last"].iloc[0]),
                "cpu_seconds": float(g["cpu_seconds"].iloc[0]),
            }
        )
    out = pd.DataFrame(rows).sort_values("n_x", ascending=False, ignore_index=True)
    if len(out) == 3:
        for col in ("x_s_mm", "F_up", "F_down", "p_peak"):
            est = observed_order(*out[col].to_numpy(), ratio=1.4)
            order = est["observed_order"]
            out[f"{col}_order"] = order
            out[f"{col}_richardson"] = est["richardson"] if order >= 0.5 else float("nan")
    return out


def body3d_tables(out_dir: Path, executor=None, *, rerun: bool = False, quick: bool = False):
    """3-D Euler of the baseline body at incidence vs the current panel model (``cfd_body3d_*``).

    The CFD is the shipped data (or, with ``rerun``, the cases of
    :func:`fsji_cases.cfd.body3d_cases` run into ``out_dir/cache``); the model side
    (:func:`fsji_cases.cfd.body3d_study`) is evaluated now, so the comparison follows
    the model.
    """
    raw = None
    if rerun:
        raw = rerun_body3d(out_dir / "cache" / "cfd_cases", executor, quick=quick)
        save_tables(raw, out_dir / "cache" / "cfd_data")
    return body3d_study(raw)


def _tables(quick: bool, executor, rerun: bool, out_dir: Path) -> dict[str, pd.DataFrame]:
    if not rerun:
        return load_shipped()
    if not foam_available():  # foamlib missing or no OpenFOAM installation
        raise FoamNotFoundError(INSTALL_HINT)
    # every case checks its own settings hash (a case of other settings is rerun)
    results = run_database(out_dir / "cache" / "cfd_cases", executor, quick=quick)
    tables = build_tables(results)
    save_tables(tables, out_dir / "cache" / "cfd_data")  # same layout as the shipped data
    return tables


def run(out_dir: Path, *, quick: bool = False, executor=None, rerun: bool = False):
    """Write the CFD comparison tables into ``out_dir`` (figures: :mod:`paper_figures.cfd`).

    Parameters
    ----------
    out_dir : Path
    quick : bool, default False
        With ``rerun``: coarser grids. Without: no effect (the shipped data are drawn).
    executor : concurrent.futures.Executor, optional
        Runs the cases (``rerun`` only).
    rerun : bool, default False
        Run the OpenFOAM cases instead of reading the shipped results.

    Raises
    ------
    FoamNotFoundError
        With ``rerun`` when OpenFOAM is not installed (the message says how to install it).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    raw = _tables(quick, executor, rerun, out_dir)
    tables = {
        "cfd_cases": raw["cases"],
        "cfd_planar_surface": raw["planar_surface"],
        "cfd_planar_errors": planar_errors(raw["planar_surface"]),
        "cfd_grid_convergence": raw["grid_convergence"],
        "cfd_axisym_surface": raw["axisym_surface"],
        "cfd_axisym_errors": axisym_errors(raw["axisym_surface"]),
        "cfd_axisym_loads": raw["axisym_loads"],
        "cfd_slotjet_profiles": raw["slotjet_profiles"],
    }
    tables.update(multifidelity_tables(raw["slotjet_profiles"], quick=quick))
    if not raw.get("slotjet_grid", pd.DataFrame()).empty:
        tables["cfd_slotjet_grid"] = raw["slotjet_grid"]
        tables["cfd_slotjet_grid_summary"] = slotjet_grid_summary(raw["slotjet_grid"])
    tables.update(indicial_tables(raw))  # Transient 1: step in incidence
    tables.update(jetswitch_tables(raw))
    tables.update(body3d_tables(out_dir, executor, rerun=rerun, quick=quick))
    for name, df in tables.items():
        atomic_to_csv(df, out_dir / f"{name}.csv", index=False)
    return tables

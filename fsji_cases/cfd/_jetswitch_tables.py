"""Slot jet switched on and off: post-processing and the study tables.

The cases and their OpenFOAM runs are in :mod:`fsji_cases.cfd._jetswitch`; this module
turns the runs into the shipped compact tables (:func:`switch_tables`,
:func:`total_bc_table`, :func:`build_jetswitch_tables`) and those into the study tables
(:func:`jetswitch_study_tables`): the CFD histories against (a) the memory law of
:class:`~fsji_cases.jet_interaction.TransientJI` applied to the CFD's own end states and
(b) the full cheap model (:func:`model_profile`, Sec. 2.3.1, Eqs. 2.20-2.27) under the
same mask.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from fsji_cases.cfd._cases import (
    data_dir,
)
from fsji_cases.cfd._jetswitch import (
    ONSET_RATIO,
    JetSwitchCase,
    SwitchResult,
    sonic_mass_flow,
)
from fsji_cases.cfd._slotjet import (
    JET_X,
    P_INF_JET,
    T0_JET,
    T_INF_JET,
    X_REL,
    model_profile,
)
from fsji_cases.jet_interaction import FreeStream, JetConditions, SemiEmpiricalJI, TransientJI

# ------------------------------------------------------------------ compact tables
#: Stations of the shipped x-t histories (every second X_REL station: even mm, 2 mm apart).
HISTORY_X_REL = X_REL[1::2]
#: Shipped history times: every sample over the first HISTORY_DENSE passages,
#: every HISTORY_STRIDE-th sample after that.
HISTORY_DENSE, HISTORY_STRIDE = 2.0, 4
#: Smoothing width (m) of the model's moving region edges on the 2-D plate (the
#: vehicle default 0.05 m is one panel ring; here about one cell and the slot width).
MODEL_FRONT_WIDTH = 1.0e-3


def case_label(case: JetSwitchCase) -> str:
    """Short label ``M3.0_PR5.0_w1.0_on_100x44`` of a switch case."""
    b = case.base
    return (
        f"M{b.mach:.1f}_PR{b.tags['pr']:.1f}_w{1e3 * b.tags['width']:.1f}_{case.switch}"
        f"_{b.n_x}x{b.n_y}"
    )


def _on_state(x_rel, wall: pd.DataFrame) -> np.ndarray:
    return np.interp(JET_X + np.asarray(x_rel), wall["x"].to_numpy(), wall["p_ratio"].to_numpy())


def _wide(history: pd.DataFrame, x_rel) -> tuple[np.ndarray, np.ndarray]:
    """History as (times, P[n_t, n_x]) of p/p_inf interpolated to ``JET_X + x_rel``."""
    times, rows = [], []
    for t, d in history.groupby("time", sort=True):
        times.append(float(t))
        rows.append(_on_state(x_rel, d))
    return np.asarray(times), np.asarray(rows)


def jet_force(x_rel, p_ratio, p_inf, side: str) -> np.ndarray:
    """JI force per unit span (N/m) on one side of the slot: ``p_inf int (p/p_inf - 1) dx``.

    Parameters
    ----------
    x_rel : array_like
        Stations (m from the slot centre), increasing.
    p_ratio : ndarray
        ``p/p_inf`` on the stations, last axis (any leading axes, e.g. time).
    side : {"up", "down"}
        Stations ``x_rel < 0`` (ahead of the slot centre) or ``x_rel > 0``; a station
        at the centre itself (within 1 nm) is on neither side.
    """
    x = np.asarray(x_rel, dtype=float)
    if side not in ("up", "down"):
        raise ValueError(f"`side` must be 'up' or 'down'; got {side!r}.")
    tol = 1e-9  # the slot-centre station (round-off of linspace) belongs to neither side
    keep = x < -tol if side == "up" else x > tol
    p = np.asarray(p_ratio, dtype=float)[..., keep]
    return p_inf * np.trapezoid(p - 1.0, x[keep], axis=-1)


def switch_tables(results: list[SwitchResult]) -> dict[str, pd.DataFrame]:
    """Compact tables of finished switch cases (what ships as ``jetswitch_*.csv.gz``).

    Returns
    -------
    dict
        ``jetswitch_cases`` (one row per case: design, grid, cost, steadiness of both
        phases, x_s of the CFD and of the semi-empirical model, settings);
        ``jetswitch_states`` (p/p_inf before and after, and the model's jet-on
        profile, on :data:`X_REL`); ``jetswitch_forces`` (upstream / downstream JI
        force per span at every sample, from the :data:`X_REL` stations);
        ``jetswitch_history`` (p/p_inf on :data:`HISTORY_X_REL`, times thinned as
        :data:`HISTORY_DENSE` / :data:`HISTORY_STRIDE`).
    """
    rows, states, forces, hist = [], [], [], []
    for r in results:
        c, b = r.case, r.case.base
        label = case_label(c)
        pr, width = b.tags["pr"], b.tags["width"]
        times, P = _wide(r.history, X_REL)
        p_before, p_after = P[0], P[-1]
        p_on = p_after if c.switch == "on" else p_before
        flow = FreeStream(b.mach, P_INF_JET, T_INF_JET)
        jet = JetConditions.from_pressure_ratio(pr, P_INF_JET, T0_JET, width)
        params = SemiEmpiricalJI().parameters(flow, jet)
        m = r.meta
        rows.append(
            {
                "case": label,
                "name": c.name,
                "mach": b.mach,
                "pr": pr,
                "width": width,
                "switch": c.switch,
                "n_x": b.n_x,
                "n_y": b.n_y,
                "n_cells": m["n_cells"],
                "u_inf": b.velocity,
                "p_inf": b.p_inf,
                "passage_time": m["passage_time"],
                "phase1_flow_throughs": b.flow_throughs,
                "transient_flow_throughs": c.transient_flow_throughs,
                "sample_interval": c.sample_interval,
                "phase1_cpu_seconds": m["phase1_cpu_seconds"],
                "phase2_cpu_seconds": m["phase2_cpu_seconds"],
                "phase1_n_steps": m["phase1_n_steps"],
                "phase2_n_steps": m["phase2_n_steps"],
                "phase1_max_abs_dp_last": m["phase1_max_abs_dp_last"],
                "phase2_max_abs_dp_last": m["phase2_max_abs_dp_last"],
                "x_s_cfd": separation_onset(X_REL, p_on),
                "x_s_model": params.separation_distance,
                "openfoam_version": m["openfoam_version"],
                "settings": json.dumps(m["settings"], sort_keys=True, default=repr),
            }
        )
        states.append(
            pd.DataFrame(
                {
                    "case": label,
                    "x_rel": X_REL,
                    "p_before": p_before,
                    "p_after": p_after,
                    "p_model_on": model_profile(b.mach, pr, width),
                }
            )
        )
        forces.append(
            pd.DataFrame(
                {
                    "case": label,
                    "time": times,
                    "F_up": jet_force(X_REL, P, b.p_inf, "up"),
                    "F_down": jet_force(X_REL, P, b.p_inf, "down"),
                }
            )
        )
        tp = times / c.passage_time
        idx = np.arange(times.size)
        keep = (tp <= HISTORY_DENSE + 1e-9) | (idx % HISTORY_STRIDE == 0) | (idx == idx[-1])
        th, Ph = _wide(r.history, HISTORY_X_REL)
        nk = int(keep.sum())
        hist.append(
            pd.DataFrame(
                {
                    "case": label,
                    "time": np.repeat(th[keep], HISTORY_X_REL.size),
                    "x_rel": np.tile(HISTORY_X_REL, nk),
                    "p_ratio": Ph[keep].ravel(),
                }
            )
        )
    cat = lambda fr: pd.concat(fr, ignore_index=True) if fr else pd.DataFrame()  # noqa: E731
    return {
        "jetswitch_cases": pd.DataFrame(rows),
        "jetswitch_states": cat(states),
        "jetswitch_forces": cat(forces),
        "jetswitch_history": cat(hist),
    }


def total_bc_table(pairs, sonic_profiles: pd.DataFrame | None = None) -> pd.DataFrame:
    """Tabulate the ``jet_bc="total"`` steady case(s) against the sonic exit (``jetswitch_total``).

    One row per station of :data:`X_REL` with ``p_total`` (this case) and
    ``p_sonic`` (the shipped sonic case of the same design point from
    ``slotjet_profiles``, NaN if absent), plus per-case columns repeated on every
    row: jet mass flow per depth from the jet-patch face values of the last time
    folder (``mdot_total``) and of the isentropic sonic exit (``mdot_sonic``),
    mean exit Mach number, pressure and temperature, separation onsets, steadiness.
    """
    frames = []
    for res, flow in pairs:
        c = res.case
        p_tot = _on_state(X_REL, res.wall)
        p_son = np.full_like(p_tot, np.nan)
        if sonic_profiles is not None and not sonic_profiles.empty:
            d = sonic_profiles[
                np.isclose(sonic_profiles["mach"], c.mach, rtol=1e-5)
                & np.isclose(sonic_profiles["pr"], c.tags["pr"], rtol=1e-5)
                & np.isclose(sonic_profiles["width"], c.tags["width"], rtol=1e-5)
            ]
            if len(d) == X_REL.size:
                p_son = d["p_cfd"].to_numpy()
        frames.append(
            pd.DataFrame(
                {
                    "case": c.name,
                    "mach": c.mach,
                    "pr": c.tags["pr"],
                    "width": c.tags["width"],
                    "x_rel": X_REL,
                    "p_total": p_tot,
                    "p_sonic": p_son,
                    "mdot_total": flow["mdot_per_depth"],
                    "mdot_sonic": sonic_mass_flow(c),
                    "exit_mach_total": flow["exit_mach_mean"],
                    "exit_p_total": flow["exit_p_mean"],
                    "exit_T_total": flow["exit_T_mean"],
                    "x_s_total": separation_onset(X_REL, p_tot),
                    "x_s_sonic": separation_onset(X_REL, p_son),
                    "max_abs_dp_last": res.meta["max_abs_dp_last"],
                    "cpu_seconds": res.meta["cpu_seconds"],
                    "flow_throughs": c.flow_throughs,
                }
            )
        )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def separation_onset(x_rel, p_ratio, threshold: float = ONSET_RATIO) -> float:
    """Separation distance x_s (m, > 0): distance of the first station with ``p/p_inf > threshold``.

    Stations are searched from upstream (``x_rel`` increasing, only ``x_rel < 0``),
    linearly interpolated between the last station below and the first above; NaN
    if none exceeds the threshold.
    """
    x = np.asarray(x_rel, dtype=float)
    p = np.asarray(p_ratio, dtype=float)
    up = np.flatnonzero((x < 0) & (p > threshold))
    if not up.size or not np.isfinite(p).all():
        return float("nan")
    i = int(up[0])
    if i == 0:
        return float(-x[0])
    x0, x1, p0, p1 = x[i - 1], x[i], p[i - 1], p[i]
    xc = x0 + (threshold - p0) * (x1 - x0) / (p1 - p0)
    return float(-xc)


# ------------------------------------------------------------------ model and metrics
def model_fields(
    times, x_rel, p_before, p_after, x_s, u_j, *, upstream_time_factor: float = 2.0
) -> np.ndarray:
    """Transient JI memory law on given end states: ``p_before + (p_after - p_before) m``.

    ``m = TransientJI.mask(x_rel, t; x_s, u_j)`` (:mod:`fsji_cases.jet_interaction._transient`,
    Sec. 5.4 / Fig. 5.22 model) with ``front_width`` :data:`MODEL_FRONT_WIDTH`; the same
    masks serve a switch-on and a cut-off (the increment's sign is in the states).

    Returns
    -------
    ndarray
        ``p/p_inf``, shape ``(len(times), len(x_rel))``.
    """
    tji = TransientJI(
        upstream_time_factor=upstream_time_factor,
        front_width=MODEL_FRONT_WIDTH,
        convection="free-stream",
    )
    tji.validate()
    xi = np.asarray(x_rel, dtype=float)
    d = np.asarray(p_after, dtype=float) - np.asarray(p_before, dtype=float)
    return np.asarray(p_before, dtype=float) + d * tji.mask_history(xi, times, x_s, u_j)


def _crossing(t, f, level) -> float:
    """First time the normalized response ``f`` reaches ``level`` (linear interpolation)."""
    hit = np.flatnonzero(f >= level)
    if not hit.size:
        return float("nan")
    i = int(hit[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - f[i - 1]) * (t[i] - t[i - 1]) / (f[i] - f[i - 1]))


def normalized(f) -> np.ndarray:
    """Return ``(f - f[0]) / (f[-1] - f[0])``: 0 at the switch, 1 at the end (NaN if no change)."""
    f = np.asarray(f, dtype=float)
    change = f[..., -1:] - f[..., :1]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(change != 0.0, (f - f[..., :1]) / change, np.nan)


def _of(table: pd.DataFrame, label: str) -> pd.DataFrame:
    """Rows of one case (column ``case``) of a long table."""
    return table[table["case"] == label]


def _sources(case_row, states: pd.DataFrame, times, *, factor: float = 2.0) -> dict:
    """p/p_inf fields ``{"a": ..., "b": ...}`` of the two model variants on ``times`` x X_REL."""
    x = states["x_rel"].to_numpy()
    pb, pa = states["p_before"].to_numpy(), states["p_after"].to_numpy()
    u = case_row["u_inf"]
    r_on = states["p_model_on"].to_numpy()
    mb, ma = (
        (np.ones_like(r_on), r_on) if case_row["switch"] == "on" else (r_on, np.ones_like(r_on))
    )
    return {
        "a": model_fields(times, x, pb, pa, case_row["x_s_cfd"], u, upstream_time_factor=factor),
        "b": model_fields(times, x, mb, ma, case_row["x_s_model"], u, upstream_time_factor=factor),
    }


#: Downstream / upstream stations (m from the slot centre) of the arrival times.
#: (Stations of :data:`HISTORY_X_REL`.)
ARRIVAL_STATIONS = (0.004, 0.010, 0.020, 0.030)
UPSTREAM_STATIONS = (-0.006, -0.010, -0.016, -0.020)


def _station_time(times, P, x_rel, xs, level=0.5) -> float:
    """First time the change of p/p_inf at station ``xs`` reaches ``level`` of its total change."""
    j = int(np.argmin(np.abs(np.asarray(x_rel) - xs)))
    return _crossing(times, normalized(P[:, j]), level)


def fit_upstream_time_factor(case_row, states, forces, factors=None) -> float:
    """``upstream_time_factor`` of the memory law (a) that best fits the CFD's upstream force.

    Least squares of the normalized upstream force history over the record on a
    log grid of factors (0.1-300); reported, never used as the model default.
    """
    factors = np.geomspace(0.1, 300.0, 241) if factors is None else np.asarray(factors)
    t = forces["time"].to_numpy()
    x = states["x_rel"].to_numpy()
    f_cfd = normalized(forces["F_up"].to_numpy())
    pb, pa = states["p_before"].to_numpy(), states["p_after"].to_numpy()
    err = []
    for k in factors:
        P = model_fields(
            t, x, pb, pa, case_row["x_s_cfd"], case_row["u_inf"], upstream_time_factor=k
        )
        f = normalized(jet_force(x, P, 1.0, "up"))
        err.append(np.sqrt(np.mean((f - f_cfd) ** 2)))
    return float(factors[int(np.argmin(err))])


def switch_metrics(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Per case and source (CFD, model (a), model (b)): the comparison metrics.

    Columns: ``case``, ``source`` (``cfd``, ``a`` memory law on the CFD's end
    states, ``b`` full cheap model), and per side ``up`` / ``down``: ``F0_<s>``,
    ``dF_<s>`` (N/m), ``t63_<s>``, ``t90_<s>`` (s; first crossing of 63 % / 90 % of
    the change); ``rms_rel`` (RMS over the x-t window of the history stations of
    ``p_model - p_cfd`` over the RMS of the CFD's change, window: switch to the
    CFD's settling time ``t_settle``, after which every station stays within 10 %
    of the largest change); ``t_settle``; ``peak_<s>``, ``t_peak_<s>``: the largest
    change of the force since the switch and its time (an overshoot when
    ``|peak| > |dF|``); ``drift_<s>``: change over the last quarter of the record
    over ``dF`` (steadiness); arrival times ``t_arr_<mm>`` (50 % of
    the change) and ``t_min_<mm>`` (time of the lowest p/p_inf of the record: the
    passage of a low-pressure front) at :data:`ARRIVAL_STATIONS` with
    ``u_min_front`` (m/s, slope of station vs ``t_min``; CFD rows only), and ``t_up_<mm>`` at
    :data:`UPSTREAM_STATIONS`; and for the CFD rows ``fit_factor``
    (:func:`fit_upstream_time_factor`) and ``u_up_eff = x_s / t90_up`` (m/s).
    """
    cases = tables["jetswitch_cases"]
    out = []
    for _, row in cases.iterrows():
        lab = row["case"]
        st, fo, hi = (_of(tables[f"jetswitch_{k}"], lab) for k in ("states", "forces", "history"))
        x = st["x_rel"].to_numpy()
        t = fo["time"].to_numpy()
        th = np.sort(hi["time"].unique())
        xh = np.sort(hi["x_rel"].unique())
        Ph = hi.pivot(index="time", columns="x_rel", values="p_ratio").loc[th, xh].to_numpy()
        pb, pa = st["p_before"].to_numpy(), st["p_after"].to_numpy()
        dph = np.interp(xh, x, pa - pb)
        dev = np.max(np.abs(Ph - np.interp(xh, x, pa)[None, :]), axis=1)
        bad = np.flatnonzero(dev > 0.1 * np.max(np.abs(dph)))
        t_settle = float(th[min(bad[-1] + 1, th.size - 1)]) if bad.size else 0.0
        win = th <= max(t_settle, th[1])
        mod_t = _sources(row, st, t)
        mod_h = _sources(row, st, th)
        fields_h = {
            "cfd": Ph,
            **{k: np.array([np.interp(xh, x, p) for p in v]) for k, v in mod_h.items()},
        }
        for src in ("cfd", "a", "b"):
            rec = {"case": lab, "source": src, "switch": row["switch"], "t_settle": t_settle}
            for side in ("up", "down"):
                if src == "cfd":
                    F = fo[f"F_{side}"].to_numpy()
                else:
                    F = jet_force(x, mod_t[src], row["p_inf"], side)
                f = normalized(F)
                rec[f"F0_{side}"] = float(F[0])
                rec[f"dF_{side}"] = float(F[-1] - F[0])
                rec[f"t63_{side}"] = _crossing(t, f, 0.63)
                rec[f"t90_{side}"] = _crossing(t, f, 0.90)
                late = t >= 0.75 * t[-1]  # drift over the last quarter of the record
                rec[f"drift_{side}"] = float((F[-1] - F[late][0]) / (F[-1] - F[0]))
                k = int(np.argmax(np.abs(F - F[0])))
                rec[f"peak_{side}"] = float(F[k] - F[0])
                rec[f"t_peak_{side}"] = float(t[k])
            P = fields_h[src]
            rec["rms_rel"] = float(
                np.sqrt(np.mean((P[win] - Ph[win]) ** 2)) / np.sqrt(np.mean(dph**2))
            )
            t_min = []
            for xs in ARRIVAL_STATIONS:
                rec[f"t_arr_{1e3 * xs:.0f}mm"] = _station_time(th, P, xh, xs)
                j = int(np.argmin(np.abs(xh - xs)))
                t_min.append(float(th[int(np.argmin(P[:, j]))]))
                rec[f"t_min_{1e3 * xs:.0f}mm"] = t_min[-1]
            # speed of the lowest-pressure front over the stations (slope of x vs t_min)
            tm = np.asarray(t_min)
            ok = src == "cfd" and np.ptp(tm) > 0  # the models have no travelling minimum
            rec["u_min_front"] = float(np.polyfit(tm, ARRIVAL_STATIONS, 1)[0]) if ok else np.nan
            for xs in UPSTREAM_STATIONS:
                rec[f"t_up_{-1e3 * xs:.0f}mm"] = _station_time(th, P, xh, xs)
            if src == "cfd":
                rec["fit_factor"] = fit_upstream_time_factor(row, st, fo)
                # speed at which the upstream region grows to x_s (90 % of its force)
                rec["u_up_eff"] = row["x_s_cfd"] / rec["t90_up"]
            out.append(rec)
    return pd.DataFrame(out)


def symmetry_table(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """On-response vs inverted off-response of the CFD at each design point and grid.

    The change of the upstream / downstream force since the switch, the off case's
    inverted, both over the on case's total change ``dF_on``, compared on the
    common times: RMS and max difference, the two 63 % times (first crossing of
    0.63 on that scale), the total changes ``dF_on_<s>``, ``dF_off_<s>`` (N/m),
    and the end states (jet-on steady state of the on case vs the initial state of
    the off case: RMS difference of p/p_inf over the stations).
    """
    cases = tables["jetswitch_cases"]
    rows = []
    for (m, pr, w, nx), g in cases.groupby(["mach", "pr", "width", "n_x"]):
        if set(g["switch"]) != {"on", "off"}:
            continue
        lab = {s: g[g["switch"] == s]["case"].iloc[0] for s in ("on", "off")}
        fo = {s: _of(tables["jetswitch_forces"], lab[s]) for s in lab}
        st = {s: _of(tables["jetswitch_states"], lab[s]) for s in lab}
        t_end = min(fo["on"]["time"].max(), fo["off"]["time"].max())
        t = fo["off"]["time"].to_numpy()
        t = t[t <= t_end]
        rec = {"mach": m, "pr": pr, "width": w, "n_x": nx, "t_common": float(t_end)}
        for side in ("up", "down"):
            f_on, f_off = (fo[s][f"F_{side}"].to_numpy() for s in ("on", "off"))
            scale = f_on[-1] - f_on[0]
            fon = np.interp(t, fo["on"]["time"], (f_on - f_on[0]) / scale)
            foff = np.interp(t, fo["off"]["time"], -(f_off - f_off[0]) / scale)
            rec[f"dF_on_{side}"] = float(f_on[-1] - f_on[0])
            rec[f"dF_off_{side}"] = float(f_off[-1] - f_off[0])
            rec[f"rms_diff_{side}"] = float(np.sqrt(np.mean((fon - foff) ** 2)))
            rec[f"max_diff_{side}"] = float(np.max(np.abs(fon - foff)))
            rec[f"t63_on_{side}"] = _crossing(t, fon, 0.63)
            rec[f"t63_off_{side}"] = _crossing(t, foff, 0.63)
        d_on = st["on"]["p_after"].to_numpy() - st["off"]["p_before"].to_numpy()
        rec["rms_on_state_diff"] = float(np.sqrt(np.mean(d_on**2)))
        d_off = st["on"]["p_before"].to_numpy() - st["off"]["p_after"].to_numpy()
        rec["rms_off_state_diff"] = float(np.sqrt(np.mean(d_off**2)))
        rows.append(rec)
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ database and study hooks
#: Keys of this module's groups in a ``run_database`` result and its shipped tables.
GROUPS = ("jetswitch", "jet_total")
TABLES = (
    "jetswitch_cases",
    "jetswitch_states",
    "jetswitch_forces",
    "jetswitch_history",
    "jetswitch_total",
)


def build_jetswitch_tables(results: dict) -> dict[str, pd.DataFrame]:
    """Shipped tables of this module from a ``run_database`` result (empty if not run).

    ``results["jetswitch"]`` (SwitchResult list) and ``results["jet_total"]``
    ((CaseResult, flow) pairs); the sonic profile of the total-BC design point is
    taken from the slot-jet group of the same result when present, else from the
    shipped ``slotjet_profiles``.
    """
    sw = results.get("jetswitch", [])
    tables = switch_tables(sw) if sw else {k: pd.DataFrame() for k in TABLES[:4]}
    sonic = None
    if results.get("slotjet"):
        sonic = pd.DataFrame(
            [
                {
                    "mach": r.case.mach,
                    "pr": r.case.tags["pr"],
                    "width": r.case.tags["width"],
                    "x_rel": xr,
                    "p_cfd": p,
                }
                for r in results["slotjet"]
                for xr, p in zip(X_REL, _on_state(X_REL, r.wall), strict=True)
            ]
        )
    else:
        path = data_dir() / "slotjet_profiles.csv.gz"
        sonic = pd.read_csv(path) if path.exists() else None
    tables["jetswitch_total"] = total_bc_table(results.get("jet_total", []), sonic)
    return tables


def jetswitch_study_tables(raw: dict[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """Study tables ``cfd_jetswitch_*`` from the shipped (or rerun) tables.

    ``cfd_jetswitch_cases``, ``cfd_jetswitch_metrics`` (:func:`switch_metrics`),
    ``cfd_jetswitch_symmetry`` (:func:`symmetry_table`), ``cfd_jetswitch_forces``
    (force histories of CFD and models (a), (b)), ``cfd_jetswitch_xt`` (p/p_inf of
    CFD and models on the history stations and times), ``cfd_jetswitch_total``.
    Empty dict when the tables hold no switch case.
    """
    cases = raw.get("jetswitch_cases")
    if cases is None or cases.empty:
        return {}
    forces, xt = [], []
    for _, row in cases.iterrows():
        lab = row["case"]
        st, fo, hi = (_of(raw[f"jetswitch_{k}"], lab) for k in ("states", "forces", "history"))
        x = st["x_rel"].to_numpy()
        t = fo["time"].to_numpy()
        mods = _sources(row, st, t)
        d = {"case": lab, "time": t, "source": "cfd", "F_up": fo["F_up"], "F_down": fo["F_down"]}
        forces.append(pd.DataFrame(d))
        for k, P in mods.items():
            f_up, f_dn = (jet_force(x, P, row["p_inf"], s) for s in ("up", "down"))
            forces.append(
                pd.DataFrame({"case": lab, "time": t, "source": k, "F_up": f_up, "F_down": f_dn})
            )
        th = np.sort(hi["time"].unique())
        xh = np.sort(hi["x_rel"].unique())
        Ph = hi.pivot(index="time", columns="x_rel", values="p_ratio").loc[th, xh].to_numpy()
        mh = _sources(row, st, th)
        xt.append(
            pd.DataFrame(
                {
                    "case": lab,
                    "time": np.repeat(th, xh.size),
                    "x_rel": np.tile(xh, th.size),
                    "p_cfd": Ph.ravel(),
                    **{
                        f"p_{k}": np.array([np.interp(xh, x, p) for p in v]).ravel()
                        for k, v in mh.items()
                    },
                }
            )
        )
    return {
        "cfd_jetswitch_cases": cases,
        "cfd_jetswitch_metrics": switch_metrics(raw),
        "cfd_jetswitch_symmetry": symmetry_table(raw),
        "cfd_jetswitch_forces": pd.concat(forces, ignore_index=True),
        "cfd_jetswitch_xt": pd.concat(xt, ignore_index=True),
        "cfd_jetswitch_total": raw.get("jetswitch_total", pd.DataFrame()),
    }

"""Sec. 7.2: static aerodynamics of the deformed vehicle and responses to attitude-jet pulses.

``fsji reproduce flight [--quick]`` writes

- ``static_deflection.csv`` (Fig. 7.3): C_L, C_D, C_m and static margin (Eq. 7.2) at
  Mach 3, 40 kft, alpha 0-60 deg, for 0/1/3/5 % (of L) nose-tip deflection in the first
  bending mode of Configuration 1;
- ``static_sigma.csv`` (Fig. 7.4): the same for mode shapes blended from Configuration 1
  to 2 (Eq. 7.1, sigma 0-1) at a constant first-mode amplitude;
- ``responses/<case>.csv``: time histories of the short and long Table 7.1 pulses for
  first bending 25-40 Hz (Figs. 7.5-7.8), Configuration 1 -> 2 at 25 Hz (Figs. 7.9-7.12)
  and a rigid reference;
- ``flight_peaks.csv``: peak normal acceleration, gamma_dot, gamma_ddot, final velocity
  of every case; ``table_7_2_flight_percent.csv`` / ``table_7_3_flight_percent.csv``: our
  percent increases beside the dissertation's;
- ``flight_gap_sensitivity.csv`` (figure ``fig_flight_gap_sensitivity.png``): the Table
  7.2 / 7.3 percentages again with one parameter the dissertation does not state
  changed at a time (:data:`GAP_PARAMETERS`: modal damping, number of modes, pulse
  amplitude, a common scale of both vehicles' bending frequencies), beside the
  dissertation's, to explain why our flexible-vehicle effect is smaller.

Coefficients are normalized as in Sec. 7.2.1: free-stream dynamic pressure, 1 m^2
reference area and 3 m reference length, moments about the c.g. (1.5 m).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.studies._resume import PieceStore
from fsji_cases.vehicle.aero import static_sweep
from fsji_cases.vehicle.flight import DACSPulse, FlightCase, FlightLimitWarning, simulate_case
from romkit.utils import atomic_to_csv, atomic_write_bytes

DESCRIPTION = (
    "Sec. 7.2: static aero of the deformed vehicle (Figs. 7.3-7.4) and flexible responses to "
    "attitude-jet pulses (Tables 7.1-7.3, Figs. 7.5-7.12)"
)
SOURCE = "our engineering-level model (shock-expansion + piston theory aerodynamics, beam modes)"
RUN_TIME = ("~30 s", "~5 min")
CAPTIONS = {
    "fig_7_3_*": "C_L, C_D, C_m and static margin vs alpha for 0-5 % nose-tip deflection",
    "fig_7_4_*": "the same for mode shapes blended from Configuration 1 to 2 (sigma 0-1)",
    "fig_7_*_stiffness_*_performance.png": "normal acceleration, gamma_dot, gamma_ddot, V "
    "after a DACS pulse for first bending 25-40 Hz and rigid",
    "fig_7_*_stiffness_*_structure.png": "alpha, pitch rate and modal responses for first "
    "bending 25-40 Hz",
    "fig_7_*_config_*_performance.png": "performance after a DACS pulse, Configuration 1 -> 2",
    "fig_7_*_config_*_structure.png": "flight and structural response, Configuration 1 -> 2",
    "static_deflection.csv": "static coefficients of the deformed vehicle (Fig. 7.3 data)",
    "static_sigma.csv": "static coefficients for blended mode shapes (Fig. 7.4 data)",
    "flight_peaks.csv": "peak normal acceleration, gamma_dot, gamma_ddot and final V per case",
    "table_7_2_*": "percent increase of the peaks from 40 to 25 Hz, ours vs Table 7.2",
    "table_7_3_*": "percent increase of the peaks from Configuration 1 to 2, ours vs Table 7.3",
    "flight_gap_sensitivity.csv": "Tables 7.2 / 7.3 percentages against parameters the "
    "dissertation does not state (damping, modes, pulse amplitude, frequency scale)",
    "fig_flight_gap_sensitivity.png": "Tables 7.2 / 7.3 percentages against the unstated "
    "parameters, beside the dissertation's values",
    "responses/*": "time history of one response case",
}

#: Flight condition of Sec. 7.2 (Mach 3, 40,000 ft).
MACH = 3.0
ALTITUDE = 12192.0
#: Sec. 7.2.1 normalization.
S_REF = 1.0
L_REF = 3.0

#: Dissertation Table 7.2 (40 -> 25 Hz) and Table 7.3 (Configuration 1 -> 2), percent.
TABLE_7_2 = {"short": (13.08, 11.92, 7.10), "long": (23.09, 21.48, 13.13)}
TABLE_7_3 = {"short": (2.58, 2.34, 2.45), "long": (5.20, 4.77, 3.06)}
METRICS = ("normal_accel", "gamma_dot", "gamma_ddot")

#: Parameters of Tables 7.2 / 7.3 the dissertation does not state (or states in a way
#: open to two readings), varied one at a time about our defaults (the first value).
#: ``damping_ratio``: modal damping of every bending mode (not given; 2 %);
#: ``n_modes``: bending modes kept (Sec. 7.2 says 3; 1 shows the truncation);
#: ``impulse_scale``: the Eq. 7.3 force amplitude times this factor (read as the net
#: impulse, ``I`` = 2500 N s would need 1.57x for the short pulse, 4.71x for the long);
#: ``stiffness_scale``: both vehicles' first bending frequencies times this factor
#: (the stated 25 and 40 Hz kept in ratio; a proxy for any structural-model
#: difference that makes the beam softer relative to the aerodynamic load, such as a
#: modal normalization or a stiffness reference we cannot check). The mass
#: distribution is stated (85 kg, uniform), so it is not varied.
GAP_PARAMETERS = {
    "damping_ratio": (0.02, 0.1),
    "n_modes": (3, 1),
    "impulse_scale": (1.0, 0.5, 2.0),
    "stiffness_scale": (1.0, 0.7, 0.5),
}
#: The reduced grid of ``--quick`` (short pulse only).
GAP_PARAMETERS_QUICK = {
    "damping_ratio": (0.02, 0.1),
    "n_modes": (3, 1),
    "impulse_scale": (1.0, 2.0),
    "stiffness_scale": (1.0, 0.5),
}


@dataclass(frozen=True)
class FlightSettings:
    """Static-aero grids, response cases and simulation settings of the Sec. 7.2 study."""

    alphas_deg: tuple
    deflections_pct: tuple
    sigmas: tuple
    freqs: tuple
    sigmas_dyn: tuple
    t_end: float
    dt: float
    n_x: int
    n_phi: int
    output_every: int
    gap_parameters: tuple = ()
    gap_durations: tuple = ("short", "long")


def _frozen(grid: dict) -> tuple:
    return tuple((k, tuple(v)) for k, v in grid.items())


def settings(quick: bool) -> FlightSettings:
    """Return the study's grids (``quick`` = same code path, coarser)."""
    if quick:
        return FlightSettings(
            alphas_deg=tuple(np.arange(0.0, 60.1, 5.0)),
            deflections_pct=(0.0, 1.0, 3.0, 5.0),
            sigmas=(0.0, 0.5, 1.0),
            freqs=(25.0, 40.0),
            sigmas_dyn=(0.0, 1.0),
            t_end=2.0,
            dt=2.0e-3,
            n_x=40,
            n_phi=26,
            output_every=1,
            gap_parameters=_frozen(GAP_PARAMETERS_QUICK),
            gap_durations=("short",),
        )
    return FlightSettings(
        alphas_deg=tuple(np.arange(0.0, 60.1, 2.5)),
        deflections_pct=(0.0, 1.0, 3.0, 5.0),
        sigmas=(0.0, 0.25, 0.5, 0.75, 1.0),
        freqs=(25.0, 30.0, 35.0, 40.0),
        sigmas_dyn=(0.0, 0.5, 1.0),
        t_end=3.0,
        dt=1.0e-3,
        n_x=60,
        n_phi=24,
        output_every=2,
        gap_parameters=_frozen(GAP_PARAMETERS),
    )


# ---------------------------------------------------------------------------
# static aerodynamics (Figs. 7.3, 7.4)
# ---------------------------------------------------------------------------
def _static_task(item):
    """One piece of F1's ``static_sweep``: a tip deflection, or a sigma at 1/3/5 %."""
    kind, value, st = item
    common = dict(
        mach=MACH,
        altitude=ALTITUDE,
        alphas_deg=st.alphas_deg,
        s_ref=S_REF,
        n_x=st.n_x,
        n_phi=st.n_phi,
    )
    if kind == "deflection":
        return static_sweep(tip_deflections=(value,), sigmas=(), **common)
    return static_sweep(
        tip_deflections=(), sigmas=(value,), sigma_tip_deflections=(0.01, 0.03, 0.05), **common
    )


# ---------------------------------------------------------------------------
# responses (Tables 7.2, 7.3; Figs. 7.5-7.12)
# ---------------------------------------------------------------------------
def case_id(duration: str, f1: float, sigma: float, elastic: bool) -> str:
    """File stem of one response case."""
    return f"{duration}_f{f1:g}_s{sigma:g}_{'elastic' if elastic else 'rigid'}"


def _cases(st: FlightSettings) -> list[dict]:
    out = {}
    for dur in ("short", "long"):
        for f1 in st.freqs:
            out[case_id(dur, f1, 0.0, True)] = (dur, f1, 0.0, True)
        for s in st.sigmas_dyn:
            out[case_id(dur, 25.0, s, True)] = (dur, 25.0, s, True)
        out[case_id(dur, 25.0, 0.0, False)] = (dur, 25.0, 0.0, False)
    return [
        {"id": k, "duration": v[0], "f1_hz": v[1], "sigma": v[2], "elastic": v[3]}
        for k, v in out.items()
    ]


def _simulate(spec: dict, st: FlightSettings, schedule: DACSPulse, **options):
    """Fly one case of the Sec. 7.2 condition from trim; return its history and summary.

    ``spec`` gives ``f1_hz`` and ``sigma`` (Configuration 1 -> 2 blend); ``options``
    the rest of :class:`FlightCase` (``n_modes``, ``elastic``, ``damping_ratio``). The
    summary is ``spec`` with the peaks and the stop reason added.
    """
    case = FlightCase(
        mach=MACH,
        altitude=ALTITUDE,
        f1_hz=spec["f1_hz"],
        config=1,
        sigma=spec["sigma"],
        schedule=schedule,
        t_end=st.t_end,
        dt=st.dt,
        start="trim",
        n_x=st.n_x,
        n_phi=st.n_phi,
        **options,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FlightLimitWarning)
        df = simulate_case(case)
    summary = dict(spec)
    summary.update(_peaks(df))
    summary["stop_reason"] = df.attrs.get("stop_reason") or "reached t_end"
    return df, summary


def _run_response(item) -> dict:
    """Run one response case; return its summary and (thinned) time history."""
    spec, st = item
    schedule = DACSPulse.table_7_1(spec["duration"])
    df, summary = _simulate(spec, st, schedule, n_modes=3, elastic=spec["elastic"])
    keep = df.iloc[:: st.output_every]
    if keep.index[-1] != df.index[-1]:
        keep = pd.concat([keep, df.iloc[[-1]]])
    return {"summary": summary, "history": keep}


_PEAK_COLUMNS = (
    "peak_normal_accel",
    "peak_gamma_dot",
    "peak_gamma_ddot",
    "peak_alpha_deg",
    "peak_tip_deflection",
    "t_final",
    "final_V",
    "final_gamma_deg",
)


def _peaks(df: pd.DataFrame) -> dict:
    return {
        "peak_normal_accel": float(df["normal_accel"].max()),
        "peak_gamma_dot": float(df["gamma_dot"].max()),
        "peak_gamma_ddot": float(df["gamma_ddot"].max()),
        "peak_alpha_deg": float(df["alpha_deg"].max()),
        "peak_tip_deflection": float(df["tip_deflection"].abs().max()),
        "t_final": float(df["t"].iloc[-1]),
        "final_V": float(df["V"].iloc[-1]),
        "final_gamma_deg": float(np.degrees(df["gamma"].iloc[-1])),
    }


# ---------------------------------------------------------------------------
# the stiffness gap: Tables 7.2 / 7.3 against the unstated parameters
# ---------------------------------------------------------------------------
#: The three elastic cases behind one Table 7.2 / 7.3 column: the stiffer vehicle
#: (40 Hz), the softer one (25 Hz), Configuration 2 at 25 Hz; times the frequency scale.
_GAP_ROLES = ("stiff", "soft", "config2")


def _gap_spec(st: FlightSettings, parameter: str, value, duration: str, role: str) -> dict:
    """One response case of the gap sensitivity (plain data; the id names its settings)."""
    p = {"damping_ratio": 0.02, "n_modes": 3, "impulse_scale": 1.0, "stiffness_scale": 1.0}
    p[parameter] = value
    f1 = (max(st.freqs) if role == "stiff" else 25.0) * float(p["stiffness_scale"])
    sigma = 1.0 if role == "config2" else 0.0
    cid = (
        f"{duration}_f{f1:g}_s{sigma:g}_z{float(p['damping_ratio']):g}_m{int(p['n_modes'])}"
        f"_i{float(p['impulse_scale']):g}"
    )
    return {
        "id": cid,
        "duration": duration,
        "f1_hz": f1,
        "sigma": sigma,
        "damping_ratio": float(p["damping_ratio"]),
        "n_modes": int(p["n_modes"]),
        "impulse_scale": float(p["impulse_scale"]),
    }


def _gap_cases(st: FlightSettings) -> list[tuple[str, object, str, str, dict]]:
    """(parameter, value, duration, role, spec) of every cell of the sensitivity table."""
    return [
        (name, v, dur, role, _gap_spec(st, name, v, dur, role))
        for name, values in st.gap_parameters
        for v in values
        for dur in st.gap_durations
        for role in _GAP_ROLES
    ]


def _run_gap_case(item) -> dict:
    """Run one case of the gap sensitivity; return its peaks (no history is kept)."""
    spec, st = item
    pulse = DACSPulse.table_7_1(spec["duration"])
    pulse = replace(pulse, impulse=pulse.impulse * spec["impulse_scale"])
    options = dict(n_modes=spec["n_modes"], elastic=True, damping_ratio=spec["damping_ratio"])
    return _simulate(spec, st, pulse, **options)[1]


def gap_table(cells, peaks: dict) -> pd.DataFrame:
    """Tabulate the Table 7.2 / 7.3 percentages per varied parameter value.

    Parameters
    ----------
    cells : list
        :func:`_gap_cases` of the settings.
    peaks : dict
        Case id -> the peaks of :func:`_run_gap_case`.

    Returns
    -------
    DataFrame
        One row per (parameter, value, table, impulse, metric): ``ours_pct``, the
        dissertation's ``dissertation_pct``, their ratio ``ratio_to_dissertation``,
        ``is_default`` (our setting), ``peak_tip_deflection_pct`` (of L, the softer
        vehicle) and ``stopped`` (a case of the pair left the flight limits early).
    """
    ids = {(n, v, d, r): spec["id"] for n, v, d, r, spec in cells}
    defaults = {k: v[0] for k, v in GAP_PARAMETERS.items()}
    rows = []
    done = set()
    for name, value, dur, _, _ in cells:
        if (name, value, dur) in done:
            continue
        done.add((name, value, dur))
        pk = {r: peaks[ids[(name, value, dur, r)]] for r in _GAP_ROLES}
        for table, base, new, ref in (
            ("Table 7.2", "stiff", "soft", TABLE_7_2),
            ("Table 7.3", "soft", "config2", TABLE_7_3),
        ):
            for i, metric in enumerate(METRICS):
                vb, vn = pk[base][f"peak_{metric}"], pk[new][f"peak_{metric}"]
                ours = 100.0 * (vn - vb) / abs(vb)
                rows.append(
                    {
                        "parameter": name,
                        "value": float(value),
                        "is_default": bool(value == defaults[name]),
                        "table": table,
                        "impulse": dur,
                        "metric": metric,
                        "ours_pct": ours,
                        "dissertation_pct": ref[dur][i],
                        "ratio_to_dissertation": ours / ref[dur][i],
                        "f1_soft_hz": pk["soft"]["f1_hz"],
                        "peak_tip_deflection_pct": 100.0 * pk[new]["peak_tip_deflection"] / L_REF,
                        "stopped": any(
                            pk[r]["stop_reason"] != "reached t_end" for r in (base, new)
                        ),
                    }
                )
    return pd.DataFrame(rows)


def _percent_table(peaks: pd.DataFrame, base: dict, new: dict, ref: dict, label: str):
    rows = []
    for dur in ("short", "long"):
        sel = peaks["duration"] == dur
        b = peaks[sel & np.all([peaks[k] == v for k, v in base.items()], axis=0)]
        n = peaks[sel & np.all([peaks[k] == v for k, v in new.items()], axis=0)]
        for i, metric in enumerate(METRICS):
            vb = float(b[f"peak_{metric}"].iloc[0])
            vn = float(n[f"peak_{metric}"].iloc[0])
            rows.append(
                {
                    "comparison": label,
                    "impulse": dur,
                    "metric": metric,
                    "baseline_peak": vb,
                    "new_peak": vn,
                    "ours_pct": 100.0 * (vn - vb) / abs(vb),
                    "dissertation_pct": ref[dur][i],
                    "same_sign": bool(np.sign(vn - vb) == np.sign(ref[dur][i])),
                }
            )
    return pd.DataFrame(rows)


def run(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Run the Sec. 7.2 study; see the module docstring for the files written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    st = settings(quick)
    store = PieceStore(out_dir, st)
    tables: dict[str, pd.DataFrame] = {}

    # -- static aerodynamics ------------------------------------------------
    items = [("deflection", pct / 100.0, st) for pct in st.deflections_pct]
    items += [("sigma", sg, st) for sg in st.sigmas]
    res = store.map(
        _static_task,
        items,
        [f"static/{kind}_{value!r}.csv" for kind, value, _ in items],
        executor,
        desc="flight: static aero",
    )
    both = pd.concat(res, ignore_index=True)
    # percent of L of the Configuration 1 amplitude (the line label in Figs. 7.3-7.4)
    both.insert(3, "deflection_pct", np.round(100.0 * both["tip_deflection_sigma0"], 6))
    static = {
        f"static_{kind}": both[both["study"] == kind].reset_index(drop=True)
        for kind in ("deflection", "sigma")
    }
    for k, df in static.items():
        atomic_to_csv(df, out_dir / f"{k}.csv")
        tables[k] = df

    # -- responses ----------------------------------------------------------
    cases = _cases(st)
    results = store.map(
        _run_response,
        [(spec, st) for spec in cases],
        [
            {"history": f"responses/{spec['id']}.csv", "summary": f"responses/{spec['id']}.json"}
            for spec in cases
        ],
        executor,
        desc="flight: responses",
        unit="case",
        save_kwargs={"float_format": "%.8g"},
    )
    summaries = {res["summary"]["id"]: res["summary"] for res in results}
    for spec in cases:  # the time histories behind Figs. 7.5-7.12, beside the figures
        name = f"responses/{spec['id']}.csv"
        atomic_write_bytes(out_dir / name, store.path(name).read_bytes())
    # fixed column order: a summary reused from JSON has its keys sorted
    columns = [*cases[0], *_PEAK_COLUMNS, "stop_reason"]
    peaks = pd.DataFrame([summaries[c["id"]] for c in cases])[columns]
    atomic_to_csv(peaks, out_dir / "flight_peaks.csv")
    tables["flight_peaks"] = peaks

    t72 = _percent_table(
        peaks,
        {"f1_hz": max(st.freqs), "sigma": 0.0, "elastic": True},
        {"f1_hz": 25.0, "sigma": 0.0, "elastic": True},
        TABLE_7_2,
        f"{max(st.freqs):g} Hz -> 25 Hz (Table 7.2)",
    )
    t73 = _percent_table(
        peaks,
        {"f1_hz": 25.0, "sigma": 0.0, "elastic": True},
        {"f1_hz": 25.0, "sigma": 1.0, "elastic": True},
        TABLE_7_3,
        "Configuration 1 -> 2 at 25 Hz (Table 7.3)",
    )
    atomic_to_csv(t72, out_dir / "table_7_2_flight_percent.csv")
    atomic_to_csv(t73, out_dir / "table_7_3_flight_percent.csv")
    tables["table_7_2_flight_percent"], tables["table_7_3_flight_percent"] = t72, t73

    # -- the stiffness gap: one unstated parameter at a time ------------------
    if st.gap_parameters:
        cells = _gap_cases(st)
        specs = {spec["id"]: spec for *_, spec in cells}
        order = list(specs)
        res = store.map(
            _run_gap_case,
            [(specs[k], st) for k in order],
            [f"gap/{k}.json" for k in order],
            executor,
            desc="flight: stiffness-gap sensitivity",
            unit="case",
        )
        gap = gap_table(cells, dict(zip(order, res, strict=True)))
        atomic_to_csv(gap, out_dir / "flight_gap_sensitivity.csv")
        tables["flight_gap_sensitivity"] = gap
    return tables

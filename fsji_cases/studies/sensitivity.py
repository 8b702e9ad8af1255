"""Ch. 5 and Sec. 8.2: dynamic FSJI sensitivity on the engineering-level unsteady model.

**Data source.** The dissertation's numbers come from time-accurate FUN3D RANS. Ours
come from :class:`fsji_cases.vehicle.unsteady.UnsteadyLoads` (shock-expansion + local
piston theory with local indicial memory, semi-empirical jet interaction with a
transient model): an engineering-level stand-in for the CFD, not CFD. Every table
and figure written here says so.

``fsji reproduce sensitivity [--quick]`` writes

- ``step_responses.csv``: lift and pitch-moment
  histories of every step case (columns ``time``, ``t_star = t a_inf / L``, surface
  coefficients ``CL``, ``Cm``, ideal-thrust coefficients ``CL_thrust``, ``Cm_thrust``
  and their sums ``CL_total``, ``Cm_total``);
- ``table_5_4_linearity.csv`` (Table 5.3 steps, 1 and 2 x amplitude, finless baseline): relative
  error (Sec. 5.1 RE) of the linear approximation 2 x single-step response against
  the double-step response, beside the dissertation's;
- ``table_5_5_coupled_linearity.csv``: the coupled steps (fluid-structure, fluid-jet, structure-jet,
  fluid-structure-jet): superposition of the single responses against the
  simultaneous step;
- ``table_8_2_amplification.csv`` (Table 8.2 steps, finless and finned): steady, minimum and
  maximum JI amplification factors of lift and pitch moment over time
  ``K(t) = (C_thrust + C_JI(t)) / C_thrust`` with ``C_JI`` the surface load of the
  jet case minus that of the same case without jet (Eq. 1.1 over time);
- ``sweeps.csv`` / ``sweep_summary.csv`` (Table 5.6, finned; full runs and, with
  fewer points, quick runs): the 8.8 deg angle-of-attack step and the 1.47 MPa
  attitude-jet step across altitude, Mach, initial angle of attack and initial jet
  pressure;
- ``frequency.csv`` / ``frequency_summary.csv`` (Sec. 5.4, finless): pitch, bending
  and jet-pulse histories at reduced frequencies 0.01, 0.1, 1 (Eq. 5.1) with the
  memory model and the quasi-steady model. "Pitch" is the dissertation's rigid-body pitch
  motion (Sec. 5.4: "rigid-body pitch motion", "rigid-body pitch angle"): a pitching
  oscillation ``theta = A sin(omega t)`` about the c.g. (the moment reference) on a fixed
  flight path, so ``alpha = theta`` and the pitch rate ``q = d(theta)/dt`` enters; the
  bending oscillation carries its modal velocity. The quasi-steady model is the steady
  solution at each instantaneous state (no rates), as the dissertation's quasi-steady
  curves;
- ``fig_5_20_21_jet_pulse_overlay.csv`` (Figs. 5.20-5.21): the jet-pulse half-period
  responses, jet-on and inverted jet-off, normalized by the quasi-steady change
  (:func:`jet_pulse_overlay`);
- figures ``fig_5_2_8_step_linearity.png`` (Figs. 5.2-5.8),
  ``fig_8_3_9_step_responses.png`` (Figs. 8.3-8.9), ``fig_8_6_9_amplification.png``
  (Figs. 8.6-8.9), ``fig_5_9_16_sweeps.png`` (Figs. 5.9-5.16),
  ``fig_5_17_19_frequency.png`` (Figs. 5.17-5.19) and
  ``fig_5_20_21_jet_pulse_overlay.png`` (Figs. 5.20-5.21), drawn afterwards by
  :func:`paper_figures.sensitivity.draw`.

Pieces (one CSV per simulated case) are cached in a
:class:`~fsji_cases.studies._resume.PieceStore` under ``cache/``.

Settings (the dissertation's, passed explicitly): Mach 3, 70 kft (21.336 km), zero
incidence, undeformed, jets off (Sec. 5.1 Table 5.2, Sec. 8.2); S_ref = 0.39 m^2,
L_ref = 3 m (Table 3.1); first bending mode of Configuration 1 at 25 Hz; attitude
jet at 25 % L on the bottom ray. Lift is the stability-axis lift coefficient; the
ideal jet thrust (sonic nozzle, 300 K) is added for the *total* coefficients and
the amplification factors, and the relative errors are computed on the total
response (surface + thrust) of each case, which is what the vehicle feels.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.jet_interaction import TransientJI
from fsji_cases.studies._resume import PieceStore
from fsji_cases.vehicle import atmosphere
from fsji_cases.vehicle.aero3d import jet_thrust_loads
from fsji_cases.vehicle.builder import vehicle_model
from fsji_cases.vehicle.unsteady import UnsteadyLoads
from romkit.utils import atomic_to_csv

DESCRIPTION = (
    "Ch. 5 and Sec. 8.2: FSJI step responses and linearity (Tables 5.3-5.5, 8.2), Table 5.6 "
    "sweeps and frequency sweeps on the engineering-level unsteady model (stand-in for FUN3D)"
)

#: Label put on every table and figure of this study.
SOURCE = "engineering-level unsteady model (stand-in for the dissertation's FUN3D RANS)"
RUN_TIME = ("~1 min", "~2 min")
CAPTIONS = {
    "fig_5_2_8_*": "Table 5.3 double steps and coupled steps vs their linear approximation "
    "(finless, Mach 3, 70 kft)",
    "fig_8_3_9_*": "Table 8.2 step responses, finless vs finned (Fig. 8.5, Mach contours, "
    "not reproduced)",
    "fig_8_6_9_*": "JI amplification factors K - 1 of lift and moment over time, finless vs "
    "finned, Table 8.2 jet cases",
    "fig_5_9_16_*": "Table 5.6 sweeps (altitude, Mach, initial alpha, initial jet pressure) of "
    "the 8.8 deg alpha and 1.47 MPa jet step responses, finned",
    "fig_5_17_19_*": "sinusoidal pitch and bending at k = 0.01, 0.1, 1, memory vs "
    "quasi-steady, normalized by the largest quasi-steady magnitude",
    "fig_5_20_21_*.png": "jet-pulse responses at k = 0.01, 0.1, 1: jet-on and inverted jet-off "
    "half periods overlaid, one curve per cycle",
    "fig_5_20_21_*.csv": "data of Figs. 5.20-5.21: normalized jet-on and inverted jet-off "
    "half-period responses per k, cycle and model",
    "table_5_4_*": "relative error of 2 x single step vs double step, ours vs Table 5.4",
    "table_5_5_*": "relative error of superposed vs coupled steps, ours vs Table 5.5",
    "table_8_2_*": "steady / min / max JI amplification per Table 8.2 case, ours vs Sec. 8.2 text",
    "step_responses.csv": "lift and moment histories of every Table 5.3 / 8.2 step case "
    "(data of Figs. 5.2-5.8, 8.3-8.9)",
    "amplification.csv": "K(t) of lift and moment for the Table 8.2 jet cases (data of "
    "Figs. 8.6-8.9)",
    "sweeps.csv": "step-response histories of the Table 5.6 sweeps (data of Figs. 5.9-5.16)",
    "sweep_summary.csv": "steady and transient variation of each Table 5.6 sweep (Figs. 5.9-5.16)",
    "frequency.csv": "histories of the frequency sweeps, memory and quasi-steady (data of "
    "Figs. 5.17-5.21)",
    "frequency_summary.csv": "deviation from quasi-steady, peak ratio, jet rise time per k "
    "(Sec. 5.4, Figs. 5.17-5.21)",
}

#: Reference condition (Table 5.2, Sec. 8.2): Mach 3, 70 kft.
MACH = 3.0
ALTITUDE = 21336.0
KFT = 304.8

#: Table 5.3 step amplitudes (deg, fraction of L, Pa).
TABLE_5_3 = {"alpha": 5.0, "tip": 0.005, "jet": 5e5}
#: Table 8.2 step amplitudes.
TABLE_8_2 = {"alpha": 10.0, "tip": 0.01, "jet": 1e6}
#: Table 5.4 (lift %, moment %) and Table 5.5.
TABLE_5_4 = {"structure": (0.5, 0.5), "jet": (4.7, 1.5), "alpha": (37.0, 43.0)}
TABLE_5_5 = {
    "fluid-structure": (5.2, 16.0),
    "fluid-jet": (37.0, 29.0),
    "structure-jet": (4.2, 7.2),
    "fluid-structure-jet": (38.0, 21.0),
}
#: Sec. 8.2 statements on the amplification factors (K - 1, %), read from the text.
SEC_8_2 = {
    ("baseline", "jet", "CL"): "steady about -10 %, range about -30 % to +10 %",
    ("finned", "jet", "CL"): "steady about +20 %, dynamic peaks up to +50 %",
    ("finned", "jet", "Cm"): "steady about +200 %",
    ("baseline", "jet", "Cm"): "dynamic peak-to-peak about 20 %",
    ("baseline", "fluid-jet", "CL"): "same steady value as finned; dynamics up to ~400 %; "
    "degradation and slight reversal",
    ("finned", "fluid-jet", "CL"): "same steady value as finless; dynamics up to ~400 %",
    ("finned", "fluid-jet", "Cm"): "control reversal immediately after the step",
    ("baseline", "structure-jet", "Cm"): "about 40 % above the JI-only dynamic response",
}
#: Table 5.6 bounds (finned vehicle); spacing "uniform" or "cosine".
TABLE_5_6 = {
    "altitude": (40.0 * KFT, 100.0 * KFT, "uniform"),
    "mach": (2.0, 4.0, "uniform"),
    "alpha0": (0.0, 60.0, "cosine"),
    "jet0": (0.0, 10e6, "cosine"),
}
SWEEP_STEPS = {"alpha": 8.8, "jet": 1.47e6}
#: Version of the cached pieces (2: jet pulses switch at exact sample counts; 3: pitch and
#: bending oscillations with their rates, apparent mass and crossflow lag of the body).
PIECES_VERSION = 3


@dataclass(frozen=True)
class SensitivitySettings:
    """Grids of the study (``settings(quick)``)."""

    dt: float
    t_end: float
    n_x: int
    n_phi: int
    n_sweep: int
    sweep_dt: float
    sweep_t_end: float
    reduced_frequencies: tuple
    n_cycles: int
    samples_per_cycle: int
    f1_hz: float = 25.0
    upstream_time_factor: float = 2.0  # TransientJI's T_up / (x_s / U_j)


def settings(quick: bool) -> SensitivitySettings:
    """Return the study's settings (``quick`` = same code path, coarser and shorter)."""
    if quick:
        return SensitivitySettings(
            dt=1e-4,
            t_end=0.012,
            n_x=40,
            n_phi=16,
            n_sweep=5,
            sweep_dt=2e-4,
            sweep_t_end=0.02,
            reduced_frequencies=(0.01, 0.1, 1.0),
            n_cycles=2,
            samples_per_cycle=100,
        )
    return SensitivitySettings(
        dt=2.5e-5,
        t_end=0.02,
        n_x=60,
        n_phi=16,
        n_sweep=21,
        sweep_dt=5e-5,
        sweep_t_end=0.02,
        reduced_frequencies=(0.01, 0.1, 1.0),
        n_cycles=3,
        samples_per_cycle=400,
    )


def spacing(lo, hi, n, kind) -> np.ndarray:
    """Return ``n`` points in [lo, hi]: uniform, or cosine (clustered at both ends)."""
    i = np.arange(n) / max(n - 1, 1)
    u = i if kind == "uniform" else 0.5 * (1.0 - np.cos(math.pi * i))
    return lo + (hi - lo) * u


# -------------------------------------------------------------------------------------
# one simulation
# -------------------------------------------------------------------------------------
def _model(vehicle_name: str, st: SensitivitySettings):
    return vehicle_model(
        vehicle_name, aero="3d", f1_hz=st.f1_hz, n_modes=1, n_x=st.n_x, n_phi=st.n_phi
    )[2]


def step_case(name, vehicle="baseline", *, alpha=0.0, tip=0.0, jet=0.0, **base):
    """Return a step case: the inputs jump by ``alpha`` (deg), ``tip`` (/L), ``jet`` (Pa)."""
    spec = {
        "id": name,
        "kind": "step",
        "vehicle": vehicle,
        "altitude": ALTITUDE,
        "mach": MACH,
        "alpha0": 0.0,
        "jet0": 0.0,
        "alpha": float(alpha),
        "tip": float(tip),
        "jet": float(jet),
    }
    spec.update(base)
    return spec


def _thrust_coefficients(model, p0, alpha, p_inf, qdyn):
    if p0 == 0:
        return 0.0, 0.0
    f, m = jet_thrust_loads(model, {"attitude": p0}, p_inf)
    qs = qdyn * model.s_ref_
    cn, ca = f[2] / qs, f[0] / qs
    return cn * math.cos(alpha) - ca * math.sin(alpha), m[1] / (qs * model.l_ref_)


def simulate_case(spec: dict, st: SensitivitySettings) -> pd.DataFrame:
    """Simulate one case (step, sinusoid or pulse train) and return its load history."""
    model = _model(spec["vehicle"], st)
    memory = spec.get("memory", True)

    tji = TransientJI(upstream_time_factor=st.upstream_time_factor) if memory else None
    sim = UnsteadyLoads(model, memory=memory, jet_transient=tji)
    if spec["kind"] == "step":
        dt = spec.get("dt", st.dt)
        t_end = spec.get("t_end", st.t_end)
        n = int(round(t_end / dt)) + 1
        t = np.arange(n) * dt
        on = (np.arange(n) >= 1).astype(float)  # the step at the second sample
        alpha = np.radians(spec["alpha0"] + spec["alpha"] * on)
        tip = spec["tip"] * on
        jet = spec["jet0"] + spec["jet"] * on
        q = tip_dot = np.zeros(n)
    else:  # periodic input at reduced frequency k (Eq. 5.1)
        u_inf = spec["mach"] * math.sqrt(1.4 * 287.05 * atmosphere(spec["altitude"]).temperature)
        omega = 2.0 * u_inf * spec["k"] / model.l_ref_
        period = 2.0 * math.pi / omega
        dt = period / st.samples_per_cycle
        n = st.n_cycles * st.samples_per_cycle + 1
        t = np.arange(n) * dt
        wave = np.sin(omega * t)
        alpha = np.radians(spec["alpha"]) * wave
        tip = spec["tip"] * wave
        if memory:  # the unsteady run moves the body: the rates of the prescribed motion
            rate = omega * np.cos(omega * t)
            q = np.radians(spec["alpha"]) * rate  # rigid pitch about the c.g.
            tip_dot = spec["tip"] * rate
        # the jet is off for the first half of each cycle (the history starts jet-off);
        # the phase is counted in samples (np.mod of the times misplaced switches by one)
        i = np.arange(n)
        spc = st.samples_per_cycle
        pulse = (i % spc >= spc // 2) & (i < st.n_cycles * spc)
        jet = spec["jet"] * pulse.astype(float)
        if not memory:  # quasi-steady: the steady solution at each instantaneous state
            q = tip_dot = np.zeros(n)
    u = pd.DataFrame(
        {
            "time": t,
            "altitude": spec["altitude"],
            "mach": spec["mach"],
            "alpha": alpha,
            "q": q,
            "tip_long": tip,
            "tip_long_dot": tip_dot,
            "attitude": jet,
        }
    )
    y = sim.simulate(u)
    atm = atmosphere(spec["altitude"])
    a_inf = math.sqrt(1.4 * 287.05 * atm.temperature)
    qdyn = 0.5 * 1.4 * atm.pressure * spec["mach"] ** 2
    pairs, inv = np.unique(np.column_stack([jet, alpha]), axis=0, return_inverse=True)
    thrust = np.array([_thrust_coefficients(model, p, a, atm.pressure, qdyn) for p, a in pairs])[
        inv.reshape(-1)
    ]
    out = pd.DataFrame(
        {
            "time": t,
            "t_star": t * a_inf / model.l_ref_,
            "CL": y["CL"],
            "Cm": y["Cm"],
            "CL_thrust": thrust[:, 0],
            "Cm_thrust": thrust[:, 1],
        }
    )
    out["CL_total"] = out["CL"] + out["CL_thrust"]
    out["Cm_total"] = out["Cm"] + out["Cm_thrust"]
    if spec["kind"] != "step":
        out["cycles"] = t / period
    out["input_alpha_deg"] = np.degrees(alpha)
    out["input_tip"] = tip
    out["input_jet"] = jet
    return out


def _task(item):
    spec, st = item
    return simulate_case(spec, st)


def _run_cases(specs, st, store, executor, desc):
    # the pieces are saved in the parent and read back, so that a fresh and a
    # resumed run see the same (CSV-rounded) histories
    res = store.map(
        _task,
        [(s, st) for s in specs],
        [f"steps/{s['id']}.csv" for s in specs],
        executor,
        reread=True,
        desc=desc,
        unit="case",
        save_kwargs={"float_format": "%.10g"},
    )
    return {s["id"]: df for s, df in zip(specs, res, strict=True)}


# -------------------------------------------------------------------------------------
# metrics
# -------------------------------------------------------------------------------------
def relative_error(y1, y0) -> float:
    """Percent L2-norm relative error of ``y1`` to ``y0`` (Sec. 5.1)."""
    y1, y0 = np.asarray(y1, float), np.asarray(y0, float)
    return float(np.linalg.norm(y1 - y0) / np.linalg.norm(y0) * 100.0)


def _response(df, col):
    return df[col].to_numpy() - df[col].iloc[0]


def _ch5_cases():
    a, s, j = TABLE_5_3["alpha"], TABLE_5_3["tip"], TABLE_5_3["jet"]
    out = []
    for mult in (1, 2):
        out += [
            step_case(f"ch5_alpha_x{mult}", alpha=mult * a),
            step_case(f"ch5_structure_x{mult}", tip=mult * s),
            step_case(f"ch5_jet_x{mult}", jet=mult * j),
        ]
    out += [
        step_case("ch5_fluid-structure", alpha=a, tip=s),
        step_case("ch5_fluid-jet", alpha=a, jet=j),
        step_case("ch5_structure-jet", tip=s, jet=j),
        step_case("ch5_fluid-structure-jet", alpha=a, tip=s, jet=j),
    ]
    return out


_COUPLED = {
    "fluid-structure": ("alpha", "structure"),
    "fluid-jet": ("alpha", "jet"),
    "structure-jet": ("structure", "jet"),
    "fluid-structure-jet": ("alpha", "structure", "jet"),
}


def table_5_4(res) -> pd.DataFrame:
    """Relative error of 2 x single-step against the double-step response (Table 5.4)."""
    rows = []
    names = {"structure": "Structural Deformation", "jet": "Jet Total Pressure"}
    names["alpha"] = "Angle of Attack"
    for key in ("structure", "jet", "alpha"):
        one, two = res[f"ch5_{key}_x1"], res[f"ch5_{key}_x2"]
        rl = relative_error(2 * _response(one, "CL_total"), _response(two, "CL_total"))
        rm = relative_error(2 * _response(one, "Cm_total"), _response(two, "Cm_total"))
        dl, dm = TABLE_5_4[key]
        rows.append(
            {
                "step_input": names[key],
                "lift_RE_pct": rl,
                "moment_RE_pct": rm,
                "dissertation_lift_RE_pct": dl,
                "dissertation_moment_RE_pct": dm,
                "source": SOURCE,
            }
        )
    return pd.DataFrame(rows)


def table_5_5(res) -> pd.DataFrame:
    """Relative error of the superposed single steps against the coupled step (Table 5.5)."""
    rows = []
    for key, parts in _COUPLED.items():
        coupled = res[f"ch5_{key}"]
        out = {"step_input": key}
        for col, lab in (("CL_total", "lift"), ("Cm_total", "moment")):
            lin = sum(_response(res[f"ch5_{p}_x1"], col) for p in parts)
            out[f"{lab}_RE_pct"] = relative_error(lin, _response(coupled, col))
        out["dissertation_lift_RE_pct"], out["dissertation_moment_RE_pct"] = TABLE_5_5[key]
        out["source"] = SOURCE
        rows.append(out)
    return pd.DataFrame(rows)


def _ch8_cases():
    a, s, j = TABLE_8_2["alpha"], TABLE_8_2["tip"], TABLE_8_2["jet"]
    out = []
    for veh in ("baseline", "finned"):
        out += [
            step_case(f"ch8_{veh}_fluid", veh, alpha=a),
            step_case(f"ch8_{veh}_structure", veh, tip=s),
            step_case(f"ch8_{veh}_fluid-structure", veh, alpha=a, tip=s),
            step_case(f"ch8_{veh}_jet", veh, jet=j),
            step_case(f"ch8_{veh}_fluid-jet", veh, alpha=a, jet=j),
            step_case(f"ch8_{veh}_structure-jet", veh, tip=s, jet=j),
            step_case(f"ch8_{veh}_fluid-structure-jet", veh, alpha=a, tip=s, jet=j),
        ]
    return out


_JET_OFF = {
    "jet": None,
    "fluid-jet": "fluid",
    "structure-jet": "structure",
    "fluid-structure-jet": "fluid-structure",
}


def amplification_history(res, vehicle, case) -> pd.DataFrame:
    """``K(t) = (C_thrust + C_JI(t)) / C_thrust`` for lift and pitch moment (Eq. 1.1 in time)."""
    on = res[f"ch8_{vehicle}_{case}"]
    ref = _JET_OFF[case]
    out = pd.DataFrame({"time": on["time"], "t_star": on["t_star"]})
    for c in ("CL", "Cm"):
        off = 0.0 if ref is None else res[f"ch8_{vehicle}_{ref}"][c].to_numpy()
        c_ji = on[c].to_numpy() - (off if ref is not None else on[c].iloc[0])
        thrust = on[f"{c}_thrust"].to_numpy()
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(thrust != 0.0, (thrust + c_ji) / np.where(thrust != 0, thrust, 1), np.nan)
        out[f"K_{c}"] = k
    out["vehicle"], out["case"] = vehicle, case
    return out


def table_8_2(res) -> pd.DataFrame:
    """Steady, minimum and maximum (K - 1) in % per configuration and jet case."""
    rows = []
    for veh in ("baseline", "finned"):
        for case in _JET_OFF:
            h = amplification_history(res, veh, case).iloc[1:]
            for c in ("CL", "Cm"):
                k = (h[f"K_{c}"].to_numpy() - 1.0) * 100.0
                rows.append(
                    {
                        "configuration": "advanced (finless)" if veh == "baseline" else "finned",
                        "vehicle": veh,
                        "case": case,
                        "coefficient": c,
                        "steady_pct": float(k[-1]),
                        "min_pct": float(np.nanmin(k)),
                        "max_pct": float(np.nanmax(k)),
                        "dissertation": SEC_8_2.get((veh, case, c), ""),
                        "source": SOURCE,
                    }
                )
    return pd.DataFrame(rows)


def _sweep_cases(st):
    out = []
    for step, amount in SWEEP_STEPS.items():
        for param, (lo, hi, kind) in TABLE_5_6.items():
            for i, v in enumerate(spacing(lo, hi, st.n_sweep, kind)):
                base = {"dt": st.sweep_dt, "t_end": st.sweep_t_end, param: float(v)}
                spec = step_case(
                    f"sweep_{step}_{param}_{i:02d}", "finned", **{step: amount}, **base
                )
                spec.update({"sweep": param, "sweep_value": float(v), "step": step, "index": i})
                out.append(spec)
    return out


def sweep_summary(specs, res) -> pd.DataFrame:
    """Steady and transient variation of each sweep's step response (Sec. 5.3.1)."""
    rows = []
    for step in SWEEP_STEPS:
        for param in TABLE_5_6:
            group = [s for s in specs if s["step"] == step and s["sweep"] == param]
            for c in ("CL_total", "Cm_total"):
                resp = np.array([_response(res[s["id"]], c) for s in group])
                steady = resp[:, -1]
                ref_i = int(np.argmin([abs(s["sweep_value"] - _ref_value(param)) for s in group]))
                ref = resp[ref_i]
                scale = np.abs(ref).max()
                rows.append(
                    {
                        "step": step,
                        "sweep": param,
                        "coefficient": c.replace("_total", ""),
                        "reference_value": group[ref_i]["sweep_value"],
                        "steady_min": float(steady.min()),
                        "steady_max": float(steady.max()),
                        "steady_variation_pct": float(np.ptp(steady) / abs(steady[ref_i]) * 100),
                        "transient_variation_pct": float(
                            np.ptp(resp, axis=0).max() / scale * 100.0
                        ),
                        "source": SOURCE,
                    }
                )
    return pd.DataFrame(rows)


def _ref_value(param):
    return {"altitude": ALTITUDE, "mach": MACH, "alpha0": 0.0, "jet0": 0.0}[param]


def _frequency_cases():
    out = []
    for k in (0.01, 0.1, 1.0):
        for what, amp in (("pitch", {"alpha": 5.0}), ("structure", {"tip": 0.005})):
            for mem in (True, False):
                spec = {
                    "id": f"freq_{what}_k{k:g}_{'memory' if mem else 'qs'}",
                    "kind": "periodic",
                    "vehicle": "baseline",
                    "altitude": ALTITUDE,
                    "mach": MACH,
                    "alpha": 0.0,
                    "tip": 0.0,
                    "jet": 0.0,
                    "k": k,
                    "what": what,
                    "memory": mem,
                }
                spec.update(amp)
                out.append(spec)
        for mem in (True, False):
            out.append(
                {
                    "id": f"freq_jet_k{k:g}_{'memory' if mem else 'qs'}",
                    "kind": "periodic",
                    "vehicle": "baseline",
                    "altitude": ALTITUDE,
                    "mach": MACH,
                    "alpha": 0.0,
                    "tip": 0.0,
                    "jet": TABLE_5_3["jet"] * 2,
                    "k": k,
                    "what": "jet",
                    "memory": mem,
                }
            )
    return out


def _rise_fraction(y, y0, jet, cycles):
    """Time to 90 % of the quasi-steady jet-on change, in half periods (first pulse)."""
    edges = np.flatnonzero(np.diff((jet > 0).astype(int)))
    if edges.size < 2:
        return float("nan")
    i_on, i_off = edges[0] + 1, edges[1] + 1
    target = y0[i_off - 1] - y0[i_on - 1]
    if target == 0:
        return float("nan")
    reached = np.flatnonzero(np.abs(y[i_on:i_off] - y[i_on - 1]) >= 0.9 * abs(target))
    if not reached.size:
        return float("nan")
    return float((cycles[i_on + reached[0]] - cycles[i_on]) / 0.5)


def frequency_summary(specs, res) -> pd.DataFrame:
    """Deviation of the memory model from the quasi-steady one per reduced frequency.

    ``RE_vs_quasi_steady_pct`` (Sec. 5.1 RE over the whole history), ``peak_ratio``
    (max |memory| / max |quasi-steady|: about 2 for the dissertation's k = 1 jet
    pulses) and, for jet pulses, ``rise_half_periods`` (time to 90 % of the
    quasi-steady jet-on change over the half period the jet is on).
    """
    rows = []
    for s in specs:
        if not s["memory"]:
            continue
        mem = res[s["id"]]
        qs = res[s["id"].replace("_memory", "_qs")]
        for c in ("CL_total", "Cm_total"):
            y, y0 = mem[c].to_numpy(), qs[c].to_numpy()
            scale = np.abs(y0).max()
            rise = float("nan")
            if s["what"] == "jet":
                rise = _rise_fraction(y, y0, mem["input_jet"].to_numpy(), mem["cycles"].to_numpy())
            rows.append(
                {
                    "input": s["what"],
                    "k": s["k"],
                    "coefficient": c.replace("_total", ""),
                    "RE_vs_quasi_steady_pct": relative_error(y, y0),
                    "peak_ratio": float(np.abs(y).max() / scale),
                    "rise_half_periods": rise,
                    "source": SOURCE,
                }
            )
    return pd.DataFrame(rows)


def jet_pulse_overlay(freq: pd.DataFrame) -> pd.DataFrame:
    """Jet-on and inverted jet-off half-period responses, overlaid (Figs. 5.20-5.21).

    Sec. 5.4: "the response to turning the jet off is inverted to overlay onto the
    jet-on response"; the Figs. 5.20-5.21 captions: "the jet-off values have been
    multiplied by a factor of -1 ... normalized by the maximum absolute value of the
    quasi-steady solution ... multiple curves ... from each cycle".

    For every jet switch of the ``input == "jet"`` histories of ``frequency.csv``
    whose following half period lies inside the history, the change of ``CL_total``
    and ``Cm_total`` from the last sample before the switch, times +1 after a jet-on
    and -1 after a jet-off switch, divided by the maximum absolute quasi-steady
    change (same ``k``), against ``tau`` = time since that last sample in periods T
    (Eq. 5.2), 0 to 0.5. The reference jet-off level is zero here (symmetric finless
    body at zero incidence), so this is the dissertation's normalization.

    Parameters
    ----------
    freq : pandas.DataFrame
        The ``frequency.csv`` table (columns ``input``, ``k``, ``memory``,
        ``cycles``, ``input_jet``, ``CL_total``, ``Cm_total``).

    Returns
    -------
    pandas.DataFrame
        Long table: ``k``, ``model`` ("memory" / "quasi-steady"), ``cycle`` (1-based),
        ``switch`` ("on" / "off-inverted"), ``tau``, ``CL``, ``Cm``, ``source``.
    """
    jets = freq[freq["input"] == "jet"]
    rows = []
    for k, kgroup in jets.groupby("k", sort=True):
        mem_flag = kgroup["memory"].astype(str).str.lower().eq("true")
        qs = kgroup[~mem_flag]
        scale = {
            c: float(np.abs(qs[c].to_numpy() - qs[c].iloc[0]).max()) or 1.0
            for c in ("CL_total", "Cm_total")
        }
        for is_mem, d in ((True, kgroup[mem_flag]), (False, qs)):
            if d.empty:
                continue
            cyc = d["cycles"].to_numpy()
            half = int(round(0.5 / (cyc[1] - cyc[0])))
            on = d["input_jet"].to_numpy() > 0
            edges = np.flatnonzero(np.diff(on.astype(int))) + 1
            for j, edge in enumerate(edges):
                i0 = edge - 1  # last sample before the switch: tau = 0
                nxt = edges[j + 1] if j + 1 < len(edges) else len(d)
                if i0 + half >= nxt:
                    continue  # the half period after this switch is cut short
                sign = 1.0 if on[edge] else -1.0
                sl = slice(i0, i0 + half + 1)
                part = {"tau": cyc[sl] - cyc[i0]}
                for c in ("CL_total", "Cm_total"):
                    y = d[c].to_numpy()
                    part[c.replace("_total", "")] = sign * (y[sl] - y[i0]) / scale[c]
                rows.append(
                    pd.DataFrame(part).assign(
                        k=float(k),
                        model="memory" if is_mem else "quasi-steady",
                        cycle=int(math.floor(cyc[i0])) + 1,
                        switch="on" if sign > 0 else "off-inverted",
                    )
                )
    cols = ["k", "model", "cycle", "switch", "tau", "CL", "Cm"]
    if not rows:
        return pd.DataFrame(columns=[*cols, "source"])
    out = pd.concat(rows, ignore_index=True)[cols]
    out["source"] = SOURCE
    return out


# -------------------------------------------------------------------------------------
# the study
# -------------------------------------------------------------------------------------
def run(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Run the study; see the module docstring for the files written (figures: ``draw``)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    st = settings(quick)
    # PIECES_VERSION: bumped when a piece's content changes for the same settings
    store = PieceStore(out_dir, {"settings": asdict(st), "pieces": PIECES_VERSION})
    tables: dict[str, pd.DataFrame] = {}

    res = _run_cases(_ch5_cases() + _ch8_cases(), st, store, executor, "sensitivity: steps")
    tables["step_responses"] = pd.concat(
        [df.assign(case=cid) for cid, df in res.items()], ignore_index=True
    )
    tables["table_5_4_linearity"] = table_5_4(res)
    tables["table_5_5_coupled_linearity"] = table_5_5(res)
    tables["table_8_2_amplification"] = table_8_2(res)
    tables["amplification"] = pd.concat(
        [amplification_history(res, v, c) for v in ("baseline", "finned") for c in _JET_OFF],
        ignore_index=True,
    )

    sweeps = _sweep_cases(st)
    sres = _run_cases(sweeps, st, store, executor, "sensitivity: Table 5.6 sweeps")
    tables["sweeps"] = pd.concat(
        [
            sres[s["id"]].assign(
                case=s["id"], step=s["step"], sweep=s["sweep"], sweep_value=s["sweep_value"]
            )
            for s in sweeps
        ],
        ignore_index=True,
    )
    tables["sweep_summary"] = sweep_summary(sweeps, sres)

    freq = _frequency_cases()
    fres = _run_cases(freq, st, store, executor, "sensitivity: frequency sweeps")
    tables["frequency"] = pd.concat(
        [
            fres[s["id"]].assign(case=s["id"], input=s["what"], k=s["k"], memory=s["memory"])
            for s in freq
        ],
        ignore_index=True,
    )
    tables["frequency_summary"] = frequency_summary(freq, fres)
    tables["fig_5_20_21_jet_pulse_overlay"] = jet_pulse_overlay(tables["frequency"])

    for name, df in tables.items():
        atomic_to_csv(df, out_dir / f"{name}.csv")
    return tables

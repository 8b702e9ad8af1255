"""Jet interaction (Sec. 2.3.1, 4.1, 4.3, 5.2, 8.1): the semi-empirical JI model and its uses.

``fsji reproduce ji [--quick]`` writes

- ``table_4_1_flat_plate_summary.csv``: Table 4.1 cases -- plateau values, terminal-shock height,
  separation distance x_s, lateral shock-front half-width (default model);
- ``flat_plate_sensitivity.csv``: the same for the swappable choices (front formula,
  front origin, blast-energy definition);
- ``flat_plate_distributions.csv``: stream-wise and span-wise p/p_inf (Figs. 4.1-4.2 analogs);
- ``flat_plate_field.csv``: p/p_inf on a plate grid (a Fig. 2.3 analog);
- ``amplification_<vehicle>.csv`` and ``svm_<vehicle>.csv``: K_F (Eq. 1.1) of normal force
  and pitch moment over alpha, tip deflection and jet total pressure at Mach 3, 21 km,
  with a linear-SVM boundary between amplification and loss (Figs. 5.1, 8.1-8.2 analogs);
  ``amplification_sensitivity.csv``: K_F at a few alphas for each swappable model choice;
- ``flight/<case>.csv`` and ``flight_summary.csv``: Table 4.3 combinations that need no
  CFD, impulse and step inputs of Table 4.4 (Figs. 4.10-4.15 analogs).

Figures are drawn from the saved CSV files by :mod:`paper_figures.ji`. Every table and
every sweep slice is a verified piece in ``out_dir/cache/`` (keyed by
:func:`settings`): a rerun reuses them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.jet_interaction import (
    FlowStraighteningProfile,
    JetInteractionModifier,
    MomentumEnergy,
    SemiEmpiricalJI,
    ThrustEnergy,
    amplification_factors,
    fit_linear_svm,
    flat_plate_case,
    flat_plate_distributions,
    flat_plate_summary,
)
from fsji_cases.studies._resume import PieceStore
from fsji_cases.vehicle.aero import AeroModel
from fsji_cases.vehicle.atmosphere import atmosphere
from fsji_cases.vehicle.builder import vehicle_model
from fsji_cases.vehicle.flight import FlightLimitWarning, FlightSimulator, JetPressureSchedule
from romkit.utils import atomic_to_csv, atomic_write_bytes

DESCRIPTION = (
    "Sec. 2.3.1/4.1/4.3/5.2/8.1: semi-empirical jet interaction -- flat plate (Table 4.1), "
    "amplification maps with SVM boundary, JI flight responses (Table 4.4)"
)
SOURCE = (
    "our semi-empirical JI model on the engineering-level vehicle model "
    "(a stand-in for the dissertation's CFD where it used FUN3D RANS)"
)
RUN_TIME = ("~10 s", "~2 min")
CAPTIONS = {
    "fig_4_1_*": "stream-wise and span-wise p/p_inf on the flat plate, Table 4.1 test 1",
    "fig_4_2_*": "stream-wise and span-wise p/p_inf on the flat plate, Table 4.1 test 2",
    "fig_2_3_*": "model p/p_inf over the plate around the jet",
    "fig_5_1_amplification_baseline.png": "the dissertation's Fig. 5.1 (its vehicle, finless): "
    "JI amplification factors over alpha, tip deflection and jet pressure, with the linear-SVM "
    "boundary between amplification and loss",
    "fig_5_1_amplification_finned.png": "not in the dissertation's Fig. 5.1: the same maps for "
    "the finned vehicle, the baseline dashed beside it (the comparison of Figs. 8.1-8.2)",
    "fig_5_1_*": "JI amplification factors over alpha, tip deflection and jet pressure, with "
    "the linear-SVM boundary between amplification and loss",
    "fig_4_10_*": "impulse input: amplification factors K of normal force and pitch moment",
    "fig_4_11_*": "impulse input: alpha and nose-tip deflection",
    "fig_4_12_*": "impulse input: normal acceleration and pitch rate",
    "fig_4_13_*": "step input: amplification factors K of normal force and pitch moment",
    "fig_4_14_*": "step input: alpha and nose-tip deflection",
    "fig_4_15_*": "step input: normal acceleration and pitch rate",
    "table_4_1_*": "Table 4.1 cases: plateau values, shock height, separation distance",
    "flat_plate_sensitivity.csv": "the same for the swappable model choices",
    "flat_plate_distributions.csv": "stream-wise and span-wise p/p_inf (Figs. 4.1-4.2 data)",
    "flat_plate_field.csv": "p/p_inf on a plate grid (Fig. 2.3 data)",
    "amplification_sensitivity.csv": "K_F at a few alphas for each modelling choice",
    "amplification_*.csv": "K_F of normal force, pitch moment and lift over the Fig. 5.1 grid",
    "svm_*.csv": "linear-SVM boundaries between amplification and loss",
    "flight_summary.csv": "peaks and mean amplification of the Table 4.4 flights",
    "flight_claims.csv": "the Sec. 4.3 claims checked on our flights",
    "flight/*.csv": "time history of one Table 4.4 flight",
}


@dataclass(frozen=True)
class JISettings:
    """Grids of the flat-plate tables, the amplification maps and the Table 4.4 flights."""

    distributions_n: int = 401
    field_nx: int = 161
    field_ny: int = 121
    amp_alphas: tuple = tuple(np.arange(-60.0, 60.1, 5.0))
    amp_tips: tuple = (-5.0, -2.5, 0.0, 2.5, 5.0)
    amp_p0s: tuple = (0.25, 0.5, 1.0, 2.5, 5.0, 10.0)
    amp_n_x: int = 100
    amp_n_phi: int = 32
    flight_t_end_impulse: float = 3.0
    flight_t_end_step: float = 5.0
    flight_dt: float = 1.0e-3
    flight_n_modes: int = 3
    flight_n_x: int = 60
    flight_n_phi: int = 24
    flight_output_every: int = 1  # every step: the 40 ms pulse and the 25 Hz mode resolved


def settings(quick: bool) -> JISettings:
    """Return the study's settings; ``quick``: coarser grids and shorter flights."""
    if not quick:
        return JISettings()
    return JISettings(
        distributions_n=161,
        field_nx=81,
        field_ny=61,
        amp_alphas=tuple(np.arange(-60.0, 60.1, 15.0)),
        amp_tips=(-5.0, 0.0, 5.0),
        amp_p0s=(0.25, 1.0, 10.0),
        amp_n_x=60,
        amp_n_phi=24,
        flight_t_end_impulse=2.0,
        flight_t_end_step=2.0,
        flight_dt=2.0e-3,
        flight_n_modes=1,
        flight_n_x=40,
        flight_n_phi=16,
        flight_output_every=1,
    )


def _table(store: PieceStore, out_dir: Path, name: str, make) -> pd.DataFrame:
    """Table ``name`` from the piece store (or ``make()``), written to ``out_dir/<name>.csv``."""
    df = store.get(f"{name}.csv", make)
    atomic_to_csv(df, Path(out_dir) / f"{name}.csv")
    return df


# ----------------------------------------------------------------- part 2
def flat_plate_tables(out_dir: Path, *, quick: bool = False) -> dict[str, pd.DataFrame]:
    """Tables of the flat-plate verification (Sec. 4.1); cached in ``out_dir/cache``."""
    st = settings(quick)
    store = PieceStore(out_dir, st)
    tables = {}
    tables["table_4_1_flat_plate_summary"] = _table(
        store, out_dir, "table_4_1_flat_plate_summary", flat_plate_summary
    )

    def sensitivity():
        variants = {
            "default (cylindrical front, separation origin, Broadwell energy)": SemiEmpiricalJI(),
            "Eq. 2.26 as printed": SemiEmpiricalJI(front_form="as-printed"),
            "front origin at the jet": SemiEmpiricalJI(front_origin="jet"),
            "momentum energy E = 2 mdot U": SemiEmpiricalJI(energy=MomentumEnergy()),
            "thrust energy E = F_j": SemiEmpiricalJI(energy=ThrustEnergy()),
        }
        frames = []
        for label, model in variants.items():
            df = flat_plate_summary(model)
            df.insert(0, "variant", label)
            frames.append(df)
        return pd.concat(frames, ignore_index=True)

    tables["flat_plate_sensitivity"] = _table(store, out_dir, "flat_plate_sensitivity", sensitivity)
    n = st.distributions_n
    tables["flat_plate_distributions"] = _table(
        store, out_dir, "flat_plate_distributions", lambda: flat_plate_distributions(n=n)
    )

    def field():
        model = SemiEmpiricalJI()
        frames = []
        nx, ny = st.field_nx, st.field_ny
        for test in (1, 2):
            flow, jet = flat_plate_case(test)
            prm = model.parameters(flow, jet)
            b = jet.exit_diameter
            X, Y = np.meshgrid(np.linspace(-50, 50, nx), np.linspace(-60, 60, ny), indexing="ij")
            frames.append(
                pd.DataFrame(
                    {
                        "test": test,
                        "x_over_b": X.ravel(),
                        "y_over_b": Y.ravel(),
                        "p_ratio": model.pressure_ratio(prm, X.ravel() * b, Y.ravel() * b),
                    }
                )
            )
        return pd.concat(frames, ignore_index=True)

    tables["flat_plate_field"] = _table(store, out_dir, "flat_plate_field", field)
    return tables


# ----------------------------------------------------------------- part 3
#: Sec. 5.2 / 8.1 condition: Mach 3, 70 kft (21.3 km).
AMP_MACH = 3.0
AMP_ALTITUDE = 21336.0
JET_T0 = 300.0
SVM_FEATURES = ("alpha_deg", "tip_pct", "p0_MPa")
K_COLUMNS = ("k_normal", "k_moment", "k_lift")


def amplification_grid(quick: bool) -> dict:
    """Alpha (deg), nose-tip deflection (% L) and jet total pressure (MPa) grids of part 3."""
    st = settings(quick)
    return {
        "alphas": st.amp_alphas,
        "tips": st.amp_tips,
        "p0s": st.amp_p0s,
        "n_x": st.amp_n_x,
        "n_phi": st.amp_n_phi,
    }


def _vehicle_aero(name: str, n_x: int, n_phi: int):
    """Vehicle, first bending mode (25 Hz) and aero model with the JI pressures."""
    return vehicle_model(name, f1_hz=25.0, n_modes=1, n_x=n_x, n_phi=n_phi, jet_interaction=True)


def _amplification_task(task) -> list[dict]:
    """One vehicle and angle of attack over all deflections and jet pressures (picklable)."""
    name, alpha_deg, tips, p0s, n_x, n_phi = task

    veh, modes, aero = _vehicle_aero(name, n_x, n_phi)
    atm = atmosphere(AMP_ALTITUDE)
    p, T = float(atm.pressure), float(atm.temperature)
    phi_nose = float(np.asarray(modes.at(0.0)[0]).ravel()[0])
    alpha = np.radians(alpha_deg)
    nozzle = veh.jets["attitude"]
    rows = []
    for tip in tips:
        eta = np.array([tip / 100.0 * veh.length / phi_nose])
        off = aero.loads(AMP_MACH, p, T, alpha, 0.0, eta, None)
        for p0 in p0s:
            r = amplification_factors(
                aero,
                nozzle,
                mach=AMP_MACH,
                p_inf=p,
                T_inf=T,
                alpha=alpha,
                p0=p0 * 1e6,
                T0=JET_T0,
                eta=eta,
                off=off,
            )
            rows.append(
                {
                    "vehicle": name,
                    "alpha_deg": float(alpha_deg),
                    "tip_pct": float(tip),
                    "p0_MPa": float(p0),
                    "PR": p0 * 1e6 / p,
                    "thrust_normal_N": r.thrust_normal,
                    "thrust_moment_Nm": r.thrust_moment,
                    "ji_normal_N": r.ji_normal,
                    "ji_moment_Nm": r.ji_moment,
                    "ji_lift_N": r.ji_lift,
                    "CN_off": off.CN,
                    "Cm_off": off.Cm,
                    "k_normal": r.k_normal,
                    "k_moment": r.k_moment,
                    "k_lift": r.k_lift,
                }
            )
    return rows


def _sensitivity_variants() -> dict:
    return {
        "default": JetInteractionModifier(),
        "free-stream conditions (no local p_1, M_1)": JetInteractionModifier(
            local_conditions=False
        ),
        "Eq. 2.26 as printed": JetInteractionModifier(SemiEmpiricalJI(front_form="as-printed")),
        "front origin at the jet": JetInteractionModifier(SemiEmpiricalJI(front_origin="jet")),
        "thrust energy E = F_j": JetInteractionModifier(SemiEmpiricalJI(energy=ThrustEnergy())),
        "long strong wake (p/p_1 = 0.2 to 10 h_s)": JetInteractionModifier(
            SemiEmpiricalJI(
                downstream=FlowStraighteningProfile(
                    wake_ratio=0.2, wake_length=3.0, recovery_length=10.0
                )
            )
        ),
        "no jet-side confinement": JetInteractionModifier(jet_side_only=False),
    }


def amplification_sensitivity(quick: bool) -> pd.DataFrame:
    """K_F at a few angles of attack (undeformed, 1 MPa) for each modelling choice."""
    g = amplification_grid(quick)
    atm = atmosphere(AMP_ALTITUDE)
    p, T = float(atm.pressure), float(atm.temperature)
    rows = []
    for name in ("baseline", "finned"):
        veh, modes, _ = _vehicle_aero(name, g["n_x"], g["n_phi"])
        for label, mod in _sensitivity_variants().items():
            aero = AeroModel(veh, None, n_x=g["n_x"], n_phi=g["n_phi"], pressure_modifier=mod)
            for a in (-45.0, -20.0, 0.0, 20.0, 45.0):
                r = amplification_factors(
                    aero,
                    veh.jets["attitude"],
                    mach=AMP_MACH,
                    p_inf=p,
                    T_inf=T,
                    alpha=np.radians(a),
                    p0=1.0e6,
                    T0=JET_T0,
                )
                rows.append(
                    {
                        "vehicle": name,
                        "variant": label,
                        "alpha_deg": a,
                        "k_normal": r.k_normal,
                        "k_moment": r.k_moment,
                        "k_lift": r.k_lift,
                    }
                )
    return pd.DataFrame(rows)


def svm_table(amp: pd.DataFrame) -> pd.DataFrame:
    """Linear-SVM boundaries (K > 1 vs K < 1) of every amplification factor, raw units."""
    rows = []
    for (name,), df in amp.groupby(["vehicle"]):
        for col in K_COLUMNS:
            fit = fit_linear_svm(df, SVM_FEATURES, col)
            row = {"vehicle": name, "quantity": col, "n_samples": len(df)}
            if fit is None:
                n_gain = int((df[col] > 1).sum())
                row.update(
                    status="no boundary: all samples on one side",
                    n_gain=n_gain,
                    n_loss=len(df) - n_gain,
                )
            else:
                row.update(
                    status="fitted",
                    n_gain=fit.n_gain,
                    n_loss=fit.n_loss,
                    accuracy=fit.accuracy,
                    intercept=fit.intercept,
                    **{f"coef_{f}": c for f, c in zip(SVM_FEATURES, fit.coef, strict=True)},
                )
            rows.append(row)
    return pd.DataFrame(rows)


def amplification_tables(
    out_dir: Path, *, quick: bool = False, executor=None
) -> dict[str, pd.DataFrame]:
    """K_F maps of both vehicles (cached per vehicle and angle of attack in ``out_dir/cache``)."""
    g = amplification_grid(quick)
    store = PieceStore(out_dir, settings(quick))
    tables = {}
    frames_all = []
    for name in ("baseline", "finned"):
        # the map is rebuilt from the (settings-keyed) parts on every run
        tasks = [(name, a, g["tips"], g["p0s"], g["n_x"], g["n_phi"]) for a in g["alphas"]]
        # through CSV text like a reused part, so a fresh and a resumed run agree exactly
        parts = store.map(
            _amplification_task,
            tasks,
            [f"amplification/{name}_{t[1]:+06.1f}.csv" for t in tasks],
            executor,
            encode=lambda rows, task: pd.DataFrame(rows),
            reread=True,
            desc=f"JI amplification {name}",
            unit="alpha",
        )
        amp = pd.concat(parts, ignore_index=True)
        atomic_to_csv(amp, out_dir / f"amplification_{name}.csv")
        tables[f"amplification_{name}"] = amp
        frames_all.append(amp)
    tables["amplification_sensitivity"] = _table(
        store, out_dir, "amplification_sensitivity", lambda: amplification_sensitivity(quick)
    )
    svm = svm_table(pd.concat(frames_all, ignore_index=True))
    for name in ("baseline", "finned"):
        sub = svm[svm.vehicle == name].reset_index(drop=True)
        atomic_to_csv(sub, out_dir / f"svm_{name}.csv")
        tables[f"svm_{name}"] = sub
    return tables


# ----------------------------------------------------------------- part 4
#: Table 4.4 flight condition.
FLIGHT_MACH = 3.0
FLIGHT_ALTITUDE = 15000.0
#: Table 4.3 combinations that need no CFD: aero (E = shock-expansion + piston theory),
#: jet model (E = ideal jet, J = semi-empirical JI), structure (F = elastic, R = rigid).
FLIGHT_COMBOS = {
    "EEF": {"ji": False, "elastic": True},
    "EJF": {"ji": True, "elastic": True},
    "EER": {"ji": False, "elastic": False},
    "EJR": {"ji": True, "elastic": False},
}


def flight_settings(quick: bool) -> dict:
    """Durations, step and model sizes of the Table 4.4 flights."""
    st = settings(quick)
    return {
        "t_end": {"impulse": st.flight_t_end_impulse, "step": st.flight_t_end_step},
        "dt": st.flight_dt,
        "n_modes": st.flight_n_modes,
        "n_x": st.flight_n_x,
        "n_phi": st.flight_n_phi,
        "output_every": st.flight_output_every,
    }


def _flight_task(spec) -> pd.DataFrame:
    """One Table 4.4 flight (picklable): ``(kind, combo, settings)``."""
    import warnings

    kind, combo, st = spec
    opts = FLIGHT_COMBOS[combo]
    veh, modes, aero = vehicle_model(
        "baseline",
        f1_hz=25.0,
        n_modes=st["n_modes"],
        n_x=st["n_x"],
        n_phi=st["n_phi"],
        jet_interaction=opts["ji"],
    )
    schedule = JetPressureSchedule.table_4_4(
        kind, veh.jets["attitude"], altitude=FLIGHT_ALTITUDE, T0=JET_T0
    )
    sim = FlightSimulator(veh, aero, modes, elastic=opts["elastic"], jet_schedule=schedule)
    initial = sim.trim(FLIGHT_MACH, FLIGHT_ALTITUDE, 0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FlightLimitWarning)
        df = sim.simulate(st["t_end"][kind], st["dt"], initial, output_every=st["output_every"])
    df.insert(0, "combo", combo)
    df.insert(0, "input", kind)
    reason = df.attrs.get("stop_reason") or (str(caught[0].message) if caught else "")
    df["stop_reason"] = reason or "reached t_end"
    return df


def flight_summary(runs: dict) -> pd.DataFrame:
    """Peaks and jet-on mean amplification factors of every flight."""
    rows = []
    for (kind, combo), df in runs.items():
        t = df["t"].to_numpy()
        on = t >= 1.0
        row = {
            "input": kind,
            "combo": combo,
            "t_final": float(t[-1]),
            "stop_reason": str(df["stop_reason"].iloc[0]),
            "peak_alpha_deg": float(np.degrees(df["alpha"][on].abs().max())),
            "peak_q_deg_s": float(np.degrees(df["q"][on].abs().max())),
            "peak_normal_accel_g": float(df["normal_accel_g"][on].abs().max()),
            "peak_gamma_dot_deg_s": float(np.degrees(df["gamma_dot"][on].abs().max())),
            "peak_tip_deflection_mm": 1e3 * float(df["tip_deflection"][on].abs().max()),
        }
        for col in ("jet_amp_normal", "jet_amp_moment"):
            vals = df[col].to_numpy(float) if col in df else np.array([np.nan])
            vals = vals[np.isfinite(vals)]
            row[f"mean_{col}"] = float(vals.mean()) if vals.size else float("nan")
            row[f"final_{col}"] = float(vals[-1]) if vals.size else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def flight_tables(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Table 4.4 impulse and step flights for the Table 4.3 combinations without CFD."""
    st = flight_settings(quick)
    store = PieceStore(out_dir, settings(quick))
    specs = [(k, c, st) for k in ("impulse", "step") for c in FLIGHT_COMBOS]
    names = [f"flight/{k}_{c}.csv" for k, c, _ in specs]
    store.map(_flight_task, specs, names, executor, desc="JI flights", unit="flight")
    runs = {}
    for k, c, _ in specs:  # the flight time histories, beside the figures
        name = f"flight/{k}_{c}.csv"
        atomic_write_bytes(out_dir / name, store.path(name).read_bytes())
        runs[k, c] = pd.read_csv(out_dir / name)
    summ = flight_summary(runs)
    atomic_to_csv(summ, out_dir / "flight_summary.csv")
    claims = flight_claims(summ)
    atomic_to_csv(claims, out_dir / "flight_claims.csv")
    return {"flight_summary": summ, "flight_claims": claims}


def flight_claims(summ: pd.DataFrame) -> pd.DataFrame:
    """Check the Sec. 4.3 claims on our flights (relative differences of peaks)."""
    s = summ.set_index(["input", "combo"])

    def rel(kind, a, b, col):
        return float(s.loc[(kind, a), col] / s.loc[(kind, b), col] - 1.0)

    rows = []
    for col in ("peak_normal_accel_g", "peak_alpha_deg"):
        di = rel("impulse", "EJF", "EEF", col)
        ds = rel("step", "EJF", "EEF", col)
        rows.append(
            {
                "claim": "impulse: JI has little effect (ideal jet sufficient)",
                "metric": f"{col}: EJF/EEF - 1, impulse (holds if |.| < 0.10)",
                "ours": f"{di:+.3f}",
                "holds": bool(abs(di) < 0.10),
            }
        )
        rows.append(
            {
                "claim": "step: the JI effect accumulates (larger than for the impulse)",
                "metric": f"{col}: EJF/EEF - 1, step vs impulse",
                "ours": f"{ds:+.3f} vs {di:+.3f}",
                "holds": bool(abs(ds) > abs(di)),
            }
        )
    for kind in ("impulse", "step"):
        for jet in ("E", "J"):
            d = rel(kind, f"E{jet}R", f"E{jet}F", "peak_normal_accel_g")
            rows.append(
                {
                    "claim": "the rigid vehicle under-predicts maneuverability",
                    "metric": f"{kind}, peak normal accel: E{jet}R/E{jet}F - 1",
                    "ours": f"{d:+.3f}",
                    "holds": bool(d < 0),
                }
            )
    k = float(s.loc[("step", "EJF"), "final_jet_amp_moment"])
    rows.append(
        {
            "claim": "step: JI amplification trends below 1 (loss of control effectiveness)",
            "metric": "step EJF final K_moment",
            "ours": f"{k:.3f}",
            "holds": bool(k < 1),
        }
    )
    return pd.DataFrame(rows)


def run(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Run the jet-interaction study; write CSV tables and figures into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tables = flat_plate_tables(out_dir, quick=quick)
    tables.update(amplification_tables(out_dir, quick=quick, executor=executor))
    tables.update(flight_tables(out_dir, quick=quick, executor=executor))
    return tables

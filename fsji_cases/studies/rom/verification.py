"""Sec. 6.2.3 of the ROM study: the unsteady models against the truth (Table 6.7, Figs. 6.4-6.9).

Reduced-frequency sweeps and the Fig. 6.9 chirps flown through the truth, the
steady-only ROM, the linear convolution (Eq. 6.1) and the NCF model (Eq. 2.4-2.6),
plus effective dynamics (ED, Eq. 2.10) identified from random maneuvers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal
from sklearn.base import clone

from fsji_cases.loads_rom import ncf_model
from fsji_cases.studies.rom.config import SOURCE_NOTE, Settings, piece_store
from fsji_cases.studies.rom.steps import STEP_INPUTS
from fsji_cases.studies.rom.truth import steady_truth, truth_model, unsteady_truth
from fsji_cases.vehicle.atmosphere import atmosphere
from romkit.dynamics import NARX, EffectiveDynamics, SimulationDivergedError
from romkit.utils import atomic_to_csv

__all__ = [
    "MEAN_CONDITION",
    "SWEEP_AMPLITUDES",
    "TABLE_6_7_DISSERTATION",
    "VERIFY_MODELS",
    "VERIFY_OUTPUTS",
    "anchored_steady",
    "fig_6_9_claims",
    "fit_narx",
    "model_ranking",
    "random_maneuvers",
    "run_effective_dynamics",
    "run_verification",
    "steady_inputs",
    "table_6_7",
    "verification_errors",
    "verification_inputs",
]

#: Table 6.8 / 6.9 verification condition (altitude km, Mach)
MEAN_CONDITION = (21.3, 3.0)
#: Table 5.3 amplitudes used for the reduced-frequency sweeps (alpha deg, tip %, jet MPa)
SWEEP_AMPLITUDES = (5.0, 0.5, 0.5)

#: Table 6.7 dissertation values, percent: input -> (k = 0.01, 0.1, 1.0)
TABLE_6_7_DISSERTATION = {
    "alpha": (32.0, 35.0, 44.0),
    "eta_1": (10.0, 13.0, 38.0),
    "jet": (18.0, 21.0, 22.0),
}
#: outputs compared in the verification (the dissertation's figures show lift and moment)
VERIFY_OUTPUTS = ("C_Z", "C_MY")
#: models compared: steady-only ROM, linear convolution (Eq. 6.1), NCF (Eq. 2.4-2.6),
#: effective dynamics (ED, Eq. 2.10), ED with the steady correction (EDC) and, beyond the
#: dissertation, a polynomial NARX with output feedback from the same maneuvers as ED
VERIFY_MODELS = ("steady", "linear", "unsteady", "ed", "edc", "narx")


def _free_stream_speed(condition) -> float:
    alt, mach = condition
    atm = atmosphere(alt * 1e3)
    return float(mach * np.sqrt(1.4 * 287.05 * float(atm.temperature)))


def verification_inputs(s: Settings, condition=MEAN_CONDITION) -> list[tuple[str, np.ndarray]]:
    """Input histories (alpha deg, tip % L, jet MPa) of the verification cases.

    * reduced-frequency sweeps (Sec. 5.4 / 6.2.3, Eq. 5.1 ``k = omega L / (2 U)``):
      sinusoidal pitch and first-bending motion and an on/off attitude-jet pulse
      train, Table 5.3 amplitudes, ``s.periods`` periods at each ``k``;
    * Fig. 6.9 (a)-(d): pitch oscillation of 7.2 deg and first-bending
      deformation of 5 % tip, frequency rising quadratically from 1 to 10 Hz
      over ``s.maneuver_time`` seconds.
    """
    L = truth_model(s.n_x, s.n_phi)[0].length
    U = _free_stream_speed(condition)
    cases = []
    for k in s.k_bars:
        omega = 2.0 * U * k / L
        n = int(round(s.periods * 2.0 * np.pi / omega / s.dt)) + 1
        t = np.arange(n) * s.dt
        wave = np.sin(omega * t)
        for i, (name, _, _) in enumerate(STEP_INPUTS):
            u = np.zeros((n, 3))
            if name == "jet":  # pulse train: on during the first half of each period
                u[:, i] = SWEEP_AMPLITUDES[i] * (wave >= 0.0)
                u[0, i] = 0.0
            else:
                u[:, i] = SWEEP_AMPLITUDES[i] * wave
            cases.append((f"{name} k={k:g}", u))
    T = s.maneuver_time
    t = np.arange(int(round(T / s.dt)) + 1) * s.dt
    phase = 2.0 * np.pi * (t + 3.0 * t**3 / T**2)  # f(t) = 1 + 9 (t/T)^2 Hz
    for i, (label, amp) in enumerate(
        (("Fig. 6.9 pitch chirp", 7.2), ("Fig. 6.9 bending chirp", 5.0))
    ):
        u = np.zeros((t.size, 3))
        u[:, i] = amp * np.sin(phase)
        cases.append((label, u))
    return cases


def steady_inputs(u, condition) -> np.ndarray:
    """Table 6.2 inputs along a (alpha, tip, jet) history at a fixed flight condition."""
    Z = np.zeros((len(u), 9))
    Z[:, 0], Z[:, 1] = condition
    Z[:, 2], Z[:, 4], Z[:, 6] = u[:, 0], u[:, 1], u[:, 2]
    return Z


def anchored_steady(steady, s: Settings, condition=MEAN_CONDITION):
    """Anchor the steady ROM to the truth's steady solution at ``condition``.

    Sec. 6.2.3 builds the unsteady models from the step responses *and the
    steady-state solution* at the condition: the steady ROM is shifted
    (additively) to the truth's steady loads at the reference input (rest).

    Returns
    -------
    steady_fn : callable
        ``steady_fn(u)``: anchored steady loads along ``u`` (alpha deg, tip % L, jet MPa).
    y0 : ndarray
        The truth's steady loads at the reference input.
    u_ref : ndarray of shape (3,)
        The reference input (zeros).
    """
    u_ref = np.zeros(3)
    y0 = unsteady_truth(condition, u_ref[None], s.dt, s)[0]
    shift = y0 - steady.predict_loads(steady_inputs(u_ref[None], condition))[0]

    def steady_fn(v):
        return steady.predict_loads(steady_inputs(np.asarray(v), condition)) + shift

    return steady_fn, y0, u_ref


def _verify_task(task) -> pd.DataFrame:
    """Truth, steady-only ROM and NCF ROM along one verification input (picklable)."""
    s, label, u, ks, steady = task["settings"], task["label"], task["u"], task["ks"], task["steady"]
    ed = task.get("ed")
    cond = MEAN_CONDITION
    names = steady_truth(s).load_names
    y_true = unsteady_truth(cond, u, s.dt, s)

    # Sec. 6.2.3 builds the model from the step responses *and the steady-state
    # solution* at the condition: the steady ROM is anchored to the truth's steady
    # loads at the reference input (an additive shift), y0 is that solution
    steady_fn, y0, u_ref = anchored_steady(steady, s, cond)
    linear, ncf = ncf_model(ks, cond, steady_fn, y0, u_ref)
    y_ss, y_ncf, y_lin = steady_fn(u), ncf.predict(u), linear.predict(u)
    names_out = list(VERIFY_OUTPUTS)
    cols = [names.index(o) for o in names_out]
    y_ed = y_edc = y_narx = None
    if ed is not None:
        y_ed = ed.predict(u)
        edc = clone(ed).set_params(steady_model=lambda v: steady_fn(v)[:, cols])
        y_edc = edc.fit(task["ed_U"], task["ed_Y"]).predict(u)
    narx = task.get("narx")
    if narx is not None:
        # free run from rest: the reference input before the record, the truth's steady
        # loads at it as the initial outputs (what the linear and NCF models are given)
        lag = narx.max_lag_
        try:
            y_narx = narx.predict(
                u, u_past=np.tile(u_ref, (lag, 1)), y_past=np.tile(y0[cols], (lag, 1))
            )
        except SimulationDivergedError:  # reported as an infinite error, never as NaN
            y_narx = np.full((len(u), len(cols)), np.inf)
    rows = []
    t = np.arange(len(u)) * s.dt
    for name in VERIFY_OUTPUTS:
        j = names.index(name)
        rows.append(
            pd.DataFrame(
                {
                    "case": label,
                    "output": name,
                    "t": t,
                    "alpha_deg": u[:, 0],
                    "tip_pct": u[:, 1],
                    "jet_MPa": u[:, 2],
                    "truth": y_true[:, j],
                    "steady": y_ss[:, j],
                    "linear": y_lin[:, j],
                    "unsteady": y_ncf[:, j],
                    "ed": np.nan if y_ed is None else y_ed[:, names_out.index(name)],
                    "edc": np.nan if y_edc is None else y_edc[:, names_out.index(name)],
                    "narx": np.nan if y_narx is None else y_narx[:, names_out.index(name)],
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def verification_errors(signals: pd.DataFrame) -> pd.DataFrame:
    """RE (Sec. 5.1, percent L2 relative error) of each model per case, outputs stacked.

    Each output is divided by the largest ``|truth|`` of its case first (the
    dissertation's figures normalize by the quasi-steady maximum), so lift and
    moment weigh alike.
    """
    rows = []
    for case, g in signals.groupby("case", sort=False):
        parts = {m: [] for m in VERIFY_MODELS if m in g and g[m].notna().all()}
        ref = []
        for _, h in g.groupby("output", sort=False):
            sc = float(np.abs(h.truth).max()) or 1.0
            ref.append(h.truth.to_numpy() / sc)
            for m in parts:
                parts[m].append(h[m].to_numpy() / sc)
        r = np.concatenate(ref)
        row = {"case": case}
        for m, v in parts.items():
            row[f"re_{m}_pct"] = 100.0 * float(
                np.linalg.norm(np.concatenate(v) - r) / np.linalg.norm(r)
            )
        rows.append(row)
    return pd.DataFrame(rows)


def table_6_7(errors: pd.DataFrame) -> pd.DataFrame:
    """Table 6.7 layout: NCF (and steady-only) RE per input and reduced frequency."""
    rows = []
    for name, _, _ in STEP_INPUTS:
        for j, k in enumerate((0.01, 0.1, 1.0)):
            sub = errors[errors.case == f"{name} k={k:g}"]
            if sub.empty:
                continue
            rows.append(
                {
                    "input": name,
                    "k_bar": k,
                    "re_unsteady_pct": float(sub.re_unsteady_pct.iloc[0]),
                    "re_steady_pct": float(sub.re_steady_pct.iloc[0]),
                    "re_linear_pct": float(sub.re_linear_pct.iloc[0]),
                    "dissertation_pct": TABLE_6_7_DISSERTATION[name][j],
                    "holds": float(sub.re_unsteady_pct.iloc[0]) <= TABLE_6_7_DISSERTATION[name][j],
                    "source": SOURCE_NOTE,
                }
            )
    return pd.DataFrame(rows)


def random_maneuvers(s: Settings) -> list[np.ndarray]:
    """Random input histories (alpha deg, tip % L, jet MPa) for the effective dynamics.

    Smooth random pitch and bending motion (Gaussian noise low-passed at 150 Hz,
    the band of the verification inputs, scaled to the Table 5.3 amplitudes) and
    a random on/off attitude jet (on/off switching every 2-10 ms, 0.5 MPa); every
    maneuver starts at the reference (rest) input.
    """
    rng = np.random.default_rng(s.seed + 101)
    b, a = signal.butter(2, 150.0 * 2.0 * s.dt)
    out = []
    for _ in range(s.ed_maneuvers):
        u = np.zeros((s.ed_steps, 3))
        for i in range(2):
            w = signal.lfilter(b, a, rng.standard_normal(s.ed_steps))
            u[:, i] = SWEEP_AMPLITUDES[i] * w / max(np.abs(w).max(), 1e-12)
        t, on = 0, bool(rng.integers(2))
        while t < s.ed_steps:
            d = int(rng.integers(20, 100))
            u[t : t + d, 2] = SWEEP_AMPLITUDES[2] * on
            t, on = t + d, not on
        u -= u[0]  # start at rest
        u[:, 2] = np.maximum(u[:, 2], 0.0)
        out.append(u)
    return out


def _ed_task(task) -> np.ndarray:
    return unsteady_truth(MEAN_CONDITION, task["u"], task["settings"].dt, task["settings"])


def run_effective_dynamics(out_dir: Path, s: Settings, executor=None):
    """ED (Eq. 2.10, 2.13) identified from random maneuvers of the truth at the mean condition.

    Beyond the dissertation (Sec. 6.3 proposes it for the vehicle but applies it
    to the mass-spring-damper only): first-order effective dynamics of C_Z and
    C_MY from :func:`random_maneuvers`; returns ``(ed, U, Y)``: the fitted model
    and its maneuvers (EDC, the steady-corrected form, is fitted in the
    verification with the steady ROM).
    """
    store = piece_store(out_dir, s, "ed")
    U = random_maneuvers(s)
    names_ = [f"ed_{i}.npz" for i in range(len(U))]
    Y = store.map(
        _ed_task,
        [{"u": u, "settings": s} for u in U],
        names_,
        executor,
        encode=lambda y, task: {"u": task["u"], "y": y},
        decode=lambda piece, task: piece["y"],
    )
    cols = [steady_truth(s).load_names.index(o) for o in VERIFY_OUTPUTS]
    Y = [y[:, cols] for y in Y]
    return EffectiveDynamics(order=1, ridge=1e-8, dt=s.dt).fit(U, Y), U, Y


def fit_narx(U, Y) -> NARX:
    """NARX with romkit's defaults from the effective-dynamics maneuvers (beyond the dissertation).

    ``romkit.dynamics.NARX()`` (two output and input lags, degree 2, BIC term
    selection, free-run refinement) of C_Z and C_MY on the maneuvers of
    :func:`run_effective_dynamics`, each simulated from its first measured outputs.
    A verification free run that diverges (:class:`~romkit.dynamics.SimulationDivergedError`)
    is kept as an infinite prediction, so its RE is ``inf`` in the tables.
    """
    return NARX().fit(U, Y)


def fig_6_9_claims(errors: pd.DataFrame) -> pd.DataFrame:
    """Check the Sec. 6.2.3 claims about Fig. 6.9 (a)-(d) on the two chirp maneuvers.

    "Adequate" is read as an RE no larger than the dissertation's own Table 6.7
    error at the highest frequency (44 % pitch, 38 % deformation), since the
    chirps reach k of about 0.1.
    """
    e = errors.set_index("case")
    pitch, bend = e.loc["Fig. 6.9 pitch chirp"], e.loc["Fig. 6.9 bending chirp"]
    rows = [
        {
            "claim": "steady and unsteady models adequate for rigid-body input (RE <= 44 %)",
            "ours": f"steady {pitch.re_steady_pct:.1f} %, NCF {pitch.re_unsteady_pct:.1f} %",
            "holds": max(pitch.re_steady_pct, pitch.re_unsteady_pct) <= 44.0,
        },
        {
            "claim": "steady and unsteady models adequate for structural input (RE <= 38 %)",
            "ours": f"steady {bend.re_steady_pct:.1f} %, NCF {bend.re_unsteady_pct:.1f} %",
            "holds": max(bend.re_steady_pct, bend.re_unsteady_pct) <= 38.0,
        },
        {
            "claim": "the unsteady model augments the steady one for the deformation case",
            "ours": f"NCF {bend.re_unsteady_pct:.1f} % vs steady {bend.re_steady_pct:.1f} %",
            "holds": bend.re_unsteady_pct < bend.re_steady_pct,
        },
        {
            "claim": "at worst the unsteady model matches the steady one (every case)",
            "ours": "NCF - steady RE, max over cases: "
            f"{(e.re_unsteady_pct - e.re_steady_pct).max():+.1f} points",
            "holds": bool((e.re_unsteady_pct <= e.re_steady_pct + 0.5).all()),
        },
    ]
    out = pd.DataFrame(rows)
    out["source"] = SOURCE_NOTE
    return out


def model_ranking(errors: pd.DataFrame) -> pd.DataFrame:
    """All models ranked by their median RE over the verification cases (one table)."""
    label = {
        "steady": "steady-state ROM",
        "linear": "linear convolution (Eq. 6.1)",
        "unsteady": "NCF (Eq. 6.1 + 2.4-2.6)",
        "ed": "ED (Eq. 2.10)",
        "edc": "EDC (ED + steady correction)",
        "narx": "NARX (output feedback, romkit defaults)",
    }
    rows = []
    for m in VERIFY_MODELS:
        col = f"re_{m}_pct"
        if col in errors and errors[col].notna().all():
            rows.append(
                {
                    "model": label[m],
                    "median_re_pct": float(errors[col].median()),
                    "max_re_pct": float(errors[col].max()),
                    "best_in_cases": int(
                        (errors[col] == errors.filter(like="re_").min(axis=1)).sum()
                    ),
                }
            )
    out = pd.DataFrame(rows).sort_values("median_re_pct", ignore_index=True)
    out.insert(0, "rank", np.arange(1, len(out) + 1))
    out["source"] = SOURCE_NOTE
    return out


def run_verification(out_dir: Path, s: Settings, ks, steady, executor=None, ed=None):
    """Sec. 6.2.3: the NCF, linear, steady-only (and ED/EDC) models against the truth.

    ``ed``: optional ``(EffectiveDynamics, U, Y)`` from :func:`run_effective_dynamics`;
    with it, a NARX (:func:`fit_narx`) from the same maneuvers is compared too.
    """
    store = piece_store(out_dir, s, "verification")
    cases = verification_inputs(s)
    names_ = [f"verification_{i}.csv" for i in range(len(cases))]
    extra = {}
    if ed is not None:
        extra = {"ed": ed[0], "ed_U": ed[1], "ed_Y": ed[2], "narx": fit_narx(ed[1], ed[2])}
    tasks = [
        {"settings": s, "label": label, "u": u, "ks": ks, "steady": steady} | extra
        for label, u in cases
    ]
    signals = pd.concat(store.map(_verify_task, tasks, names_, executor), ignore_index=True)
    errors = verification_errors(signals)
    errors["source"] = SOURCE_NOTE
    tables = {
        "verification_signals": signals,
        "verification_errors": errors,
        "table_6_7_verification": table_6_7(errors),
        "claims_fig_6_9": fig_6_9_claims(errors),
        "model_ranking": model_ranking(errors),
    }
    for name, df in tables.items():
        atomic_to_csv(df, Path(out_dir) / f"{name}.csv")
    return tables

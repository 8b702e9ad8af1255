"""Sec. 7.3: dynamic stability boundaries of the finless and finned vehicles.

Free-flight simulations (shock-expansion + piston-theory aerodynamics, free-free
beam modes, RK4, :mod:`fsji_cases.vehicle.flight`) start from trim; a small
nose-up point force near the nose perturbs them, and the ARMA(2, 1) test of
:func:`romkit.stability.arma_stability` labels the response stable (0) or
unstable (1) (Figs. 7.14-7.15). :class:`romkit.stability.EDSD` then refines the
boundary over altitude 12-30 km, Mach 2-4 and 10-100 % of the baseline
stiffness (Table 7.4), from the 8 corners, up to 100 simulations per vehicle
(Figs. 7.16-7.17). A uniform grid of simulations, checked on the same random
validation simulations, measures what EDSD saves.

Label of a sample: the response analysed is the difference between the
perturbed and an unperturbed run from the same trim, so that the slow
gravity-driven drift of the uncontrolled vehicle (which cannot hold its weight
at trim) does not masquerade as a unit root. ARMA(2, 1) is fitted to the
angle-of-attack and the nose-deflection differences after the pulse; the
sample is unstable if either is unstable or if the perturbed run hit the
simulator's divergence limits.

Outputs (CSV, in ``out_dir``): ``responses.csv`` and ``response_stability.csv``
(Figs. 7.14-7.15), ``samples_<vehicle>.csv``, ``edsd_history_<vehicle>.csv``,
``boundary_grid_<vehicle>.csv``, ``boundary_points_<vehicle>.csv``,
``boundary_summary.csv`` (boundary stiffness per altitude and Mach),
``claims.csv`` (the dissertation's statements checked), ``grid_comparison.csv``
(EDSD vs uniform grid) and the figures drawn from them.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.studies._resume import piece_dir
from romkit.stability import EDSD, SVMBoundary, arma_stability, dmd_stability
from romkit.utils import atomic_to_csv, atomic_write_json, executor_map

DESCRIPTION = (
    "Sec. 7.3 stability boundaries: ARMA(2,1)-labelled free flights, EDSD/SVM over "
    "altitude x Mach x stiffness (Table 7.4), finless vs finned (Figs. 7.14-7.17)"
)

#: Table 7.4 bounds: altitude (km), Mach, structural stiffness (% of baseline).
BOUNDS = np.array([[12.0, 30.0], [2.0, 4.0], [10.0, 100.0]])
NAMES = ["altitude_km", "mach", "stiffness_pct"]


@dataclass(frozen=True)
class Box:
    """A design box of the sweep; the third axis is stiffness in % or log10(%)."""

    name: str
    bounds: tuple
    stiffness_axis: str = "pct"

    @property
    def array(self) -> np.ndarray:
        """Bounds as a (3, 2) array in the box's own coordinates."""
        return np.asarray(self.bounds, dtype=float)

    @property
    def axis_names(self) -> list[str]:
        """Column names of the box coordinates."""
        return NAMES[:2] + (
            ["stiffness_pct"] if self.stiffness_axis == "pct" else ["log10_stiffness_pct"]
        )

    def to_physical(self, X) -> np.ndarray:
        """Box coordinates -> (altitude_km, mach, stiffness_pct)."""
        X = np.array(X, dtype=float, ndmin=2)
        if self.stiffness_axis == "log10":
            X[:, 2] = 10.0 ** X[:, 2]
        return X

    def from_physical(self, X) -> np.ndarray:
        """(altitude_km, mach, stiffness_pct) -> box coordinates."""
        X = np.array(X, dtype=float, ndmin=2)
        if self.stiffness_axis == "log10":
            X[:, 2] = np.log10(X[:, 2])
        return X


#: The Table 7.4 box, and the same box with the stiffness axis extended down to
#: 1 % (log scale) because our model has no instability above 10 %.
BOXES = {
    "table74": Box("table74", ((12.0, 30.0), (2.0, 4.0), (10.0, 100.0)), "pct"),
    "extended": Box("extended", ((12.0, 30.0), (2.0, 4.0), (0.0, 2.0)), "log10"),
}
#: First bending frequency at 100 % stiffness. Table 7.4 pairs 10-100 % stiffness
#: with 13-40 Hz, i.e. f1 = 40 Hz sqrt(stiffness/100) (12.6 Hz at 10 %).
F1_AT_100_PCT = 40.0
VEHICLES = ("baseline", "finned")
LABELS = {"baseline": "advanced concept (finless)", "finned": "state of the art (finned)"}


@dataclass(frozen=True)
class SimSettings:
    """Simulation and labelling settings of one study run."""

    t_end: float = 1.5
    dt: float = 1.0e-3
    output_every: int = 2
    n_modes: int = 2
    n_x: int = 40
    n_phi: int = 16
    pulse_force: float = 500.0
    pulse_x: float = 0.3
    pulse_start: float = 0.05
    pulse_duration: float = 0.01
    settle: float = 0.02
    linear_alpha_deg: float = 5.0
    linear_tip_frac: float = 0.01

    @property
    def key(self) -> str:
        """Short hash identifying the settings (cache file names)."""
        return hashlib.sha1(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:10]


#: Full runs analyse 2.4 s after the pulse: with only ~1 s, ARMA(2, 1) misjudged
#: the 0.4-0.6 Hz short-period mode at 30 km (less than one period in the
#: window) and disagreed with DMD; with 2.5 s both agree.
FULL = SimSettings(t_end=2.5, dt=1.0e-3, output_every=3, n_modes=2, n_x=30, n_phi=12)
QUICK = SimSettings(t_end=0.5, dt=1.0e-3, output_every=2, n_modes=2, n_x=20, n_phi=8)


def f1_hz(stiffness_pct: float) -> float:
    """First bending frequency (Hz) for a stiffness in % of baseline (Table 7.4)."""
    from fsji_cases.vehicle.structure import f1_for_stiffness_percent

    return f1_for_stiffness_percent(stiffness_pct, base_hz=F1_AT_100_PCT)


@functools.lru_cache(maxsize=8)
def _model(vehicle: str, f1: float, n_modes: int, n_x: int, n_phi: int):
    from fsji_cases.vehicle.aero import AeroModel
    from fsji_cases.vehicle.geometry import Vehicle
    from fsji_cases.vehicle.structure import BeamStructure

    if vehicle not in VEHICLES:
        raise ValueError(f"`vehicle` must be one of {VEHICLES}; got {vehicle!r}.")
    veh = Vehicle.baseline() if vehicle == "baseline" else Vehicle.finned()
    modes = BeamStructure(veh, config=1, f1_hz=f1, damping_ratio=0.02).modes(n_modes)
    aero = AeroModel(veh, modes, n_x=n_x, n_phi=n_phi)
    return veh, modes, aero


def _diverged(exc: Exception) -> bool:
    """Whether a simulator exception means the state blew up (a divergence).

    Decided by type: a non-finite state, or the motion leaving the altitude
    range of the atmosphere or the angle-of-attack range of the aerodynamics
    (a :class:`~fsji_cases.errors.ModelRangeError` on a state quantity; a Mach
    number below the aero range is a bad start, not a divergence).
    """
    from fsji_cases.errors import ModelRangeError
    from fsji_cases.vehicle.flight import FlightSimulationError

    if isinstance(exc, FlightSimulationError):
        return True
    return isinstance(exc, ModelRangeError) and exc.quantity in ("altitude", "alpha")


def simulate_pair(vehicle: str, altitude_km: float, mach: float, stiffness_pct: float, s):
    """Perturbed and unperturbed free flights from the same start.

    Uniform (Configuration 1) beam with the first bending frequency of
    :func:`f1_hz`, shock-expansion + local piston-theory aerodynamics, RK4
    (:class:`fsji_cases.vehicle.flight.FlightSimulator`). The start is level
    flight at alpha = 0 with the vehicle undeformed, the pitch and
    static-elastic equilibrium of these symmetric vehicles (gravity then bends
    the flight path slowly; the reference run removes that drift from the
    analysed response).

    Returns
    -------
    (pandas.DataFrame or None, pandas.DataFrame or None, str)
        Perturbed and reference runs and a divergence note; a run whose state
        blew up (non-finite, or out of the models' range within one step) is
        ``None`` with the note.
    """
    from fsji_cases.vehicle.flight import FlightLimitWarning, FlightSimulator, RectangularPulse

    veh, modes, aero = _model(vehicle, f1_hz(stiffness_pct), s.n_modes, s.n_x, s.n_phi)
    pulse = RectangularPulse(
        force=s.pulse_force, x=s.pulse_x, t_start=s.pulse_start, duration=s.pulse_duration
    )
    initial = {"mach": float(mach), "altitude": float(altitude_km) * 1000.0, "gamma": 0.0}
    out, notes = [], []
    for schedule, name in ((pulse, "perturbed"), (None, "reference")):
        sim = FlightSimulator(veh, aero, modes, elastic=True, jet_schedule=schedule)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FlightLimitWarning)
            try:
                out.append(sim.simulate(s.t_end, s.dt, initial, output_every=s.output_every))
            except (ValueError, RuntimeError) as exc:
                if not _diverged(exc):
                    raise
                out.append(None)
                notes.append(f"{name} run diverged: {type(exc).__name__}: {str(exc)[:160]}")
    return out[0], out[1], "; ".join(notes)


def analyse_pair(pert, ref, s, note: str = "") -> dict:
    """ARMA(2, 1) (and DMD) verdicts on the perturbation response of one sample.

    The analysed signals are the perturbed-minus-reference angle of attack and
    nose deflection from ``settle`` s after the pulse. The window ends where the
    perturbation leaves the small-amplitude (linear) regime, ``|d alpha| >
    s.linear_alpha_deg`` or ``|d tip| > s.linear_tip_frac L``: beyond that the
    nonlinear aerodynamics can saturate a growing response into a limit cycle,
    which a single ARMA(2, 1) fit over the whole record would call stable. A
    response that leaves the linear regime before ARMA has enough samples, a
    perturbed run that blew up, or one stopped at the simulator's divergence
    limits is unstable without further test.
    """
    if pert is None or ref is None:
        return {"stop_reason": note, "n_analysed": 0, "label": 1}
    n = min(len(pert), len(ref))
    t = pert["t"].to_numpy()[:n]
    t0 = s.pulse_start + s.pulse_duration + s.settle
    d_alpha_all = pert["alpha"].to_numpy()[:n] - ref["alpha"].to_numpy()[:n]
    d_tip_all = pert["tip_deflection"].to_numpy()[:n] - ref["tip_deflection"].to_numpy()[:n]
    big = (np.abs(np.degrees(d_alpha_all)) > s.linear_alpha_deg) | (
        np.abs(d_tip_all) > s.linear_tip_frac * 3.0
    )
    big &= t >= s.pulse_start
    t_cut = float(t[np.flatnonzero(big)[0]]) if big.any() else np.inf
    win = (t >= t0) & (t < t_cut)
    d_alpha, d_tip = d_alpha_all[win], d_tip_all[win]
    dt_out = float(t[1] - t[0])
    stop = pert.attrs.get("stop_reason")
    rec = {
        "stop_reason": stop or "",
        "n_analysed": int(win.sum()),
        "dt_out": dt_out,
        "nonlinear_at_s": t_cut if np.isfinite(t_cut) else -1.0,
        "peak_d_alpha_deg": float(np.max(np.abs(np.degrees(d_alpha_all)))),
    }
    unstable = bool(stop)
    for name, sig in (("alpha", d_alpha), ("tip", d_tip)):
        try:
            res = arma_stability(sig, dt_out, order=(2, 1))
        except ValueError as exc:
            rec[f"arma_{name}_error"] = str(exc)
            continue
        rec[f"arma_{name}_stable"] = bool(res.stable)
        rec[f"arma_{name}_freq_hz"] = res.critical_frequency_hz
        rec[f"arma_{name}_zeta"] = res.critical_damping_ratio
        rec[f"arma_{name}_margin"] = res.margin
        unstable |= not res.stable
    k = sum(c.startswith("eta_dot_") for c in pert.columns)
    cols = (
        ["alpha", "q"] + [f"eta_{i + 1}" for i in range(k)] + [f"eta_dot_{i + 1}" for i in range(k)]
    )
    try:
        X = pert[cols].to_numpy()[:n][win] - ref[cols].to_numpy()[:n][win]
        dm = dmd_stability(X / np.maximum(np.std(X, axis=0), 1e-300), dt_out)
        rec["dmd_stable"] = bool(dm.stable)
        rec["dmd_margin"] = dm.margin
    except ValueError as exc:
        rec["dmd_error"] = str(exc)
    has_arma = any(k.startswith("arma") and k.endswith("_stable") for k in rec)
    if not has_arma and np.isfinite(t_cut):
        rec["stop_reason"] = (
            rec["stop_reason"] + f" left the linear regime at t = {t_cut:.3f} s"
        ).strip()
        unstable = True
    elif not has_arma and not stop:
        raise ValueError(f"no ARMA verdict could be formed: {rec}")
    rec["label"] = int(unstable)
    return rec


class VehicleStabilityLabel:
    """Picklable EDSD labelling function: 1 = unstable, 0 = stable.

    Parameters
    ----------
    vehicle : {"baseline", "finned"}
    settings : SimSettings
    cache_dir : path, optional
        Each evaluated sample is written (atomically) there as JSON with its
        diagnostics, keyed by the physical point, which makes re-evaluations
        free (also across boxes) and fills the sample tables.
    box : Box, optional
        Coordinates of the points passed in (default: Table 7.4, stiffness in %).
    """

    def __init__(self, vehicle: str, settings: SimSettings, cache_dir=None, box=None):
        self.vehicle = vehicle
        self.settings = settings
        self.cache_dir = None if cache_dir is None else str(cache_dir)
        self.box = BOXES["table74"] if box is None else box

    def _path(self, xp) -> Path | None:
        if self.cache_dir is None:
            return None
        tag = "_".join(f"{v:.9g}" for v in xp)
        return Path(self.cache_dir) / f"{self.vehicle}_{self.settings.key}_{tag}.json"

    def evaluate(self, x) -> dict:
        """Diagnostics record of one sample given in box coordinates."""
        xp = [float(v) for v in self.box.to_physical(x)[0]]
        path = self._path(xp)
        if path is not None and path.exists():
            return json.loads(path.read_text())
        t0 = time.perf_counter()
        pert, ref, note = simulate_pair(self.vehicle, *xp, self.settings)
        rec = analyse_pair(pert, ref, self.settings, note)
        rec.update(dict(zip(NAMES, xp)))
        rec["vehicle"] = self.vehicle
        rec["f1_hz"] = f1_hz(xp[2])
        rec["runtime_s"] = time.perf_counter() - t0
        if path is not None:
            atomic_write_json(path, rec)
        return rec

    def __call__(self, X):
        """Labels (0 stable, 1 unstable) of the rows of ``X`` (box coordinates)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return np.array([self.evaluate(x)["label"] for x in X], dtype=int)


def _records(label: VehicleStabilityLabel, Xp) -> pd.DataFrame:
    rows = []
    for x in np.atleast_2d(Xp):
        path = label._path([float(v) for v in x])
        if path is not None and path.exists():
            rec = json.loads(path.read_text())
        else:  # evaluated on a worker that does not share the output folder
            rec = {"diagnostics": "not on this host"}
        rows.append({k: v for k, v in rec.items() if k not in (*NAMES, "label", "vehicle")})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# pieces of the study
# --------------------------------------------------------------------------
RESPONSE_CASES = (100.0, 10.0, 1.0)  # % stiffness at 12 km, Mach 3 (Figs. 7.14-7.15 + 1 %)


def _sample_responses(
    out_dir: Path, s: SimSettings, pieces: Path
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Figs. 7.14-7.15: finless vehicle, 12 km, Mach 3, 100 % and 10 % (and 1 %) stiffness."""
    path, spath = pieces / "responses.csv", pieces / "response_stability.csv"
    if path.exists() and spath.exists():
        df, st = pd.read_csv(path), pd.read_csv(spath)
        atomic_to_csv(df, out_dir / path.name)
        atomic_to_csv(st, out_dir / spath.name)
        return df, st
    frames, stats = [], []
    for pct in RESPONSE_CASES:
        pert, ref, note = simulate_pair("baseline", 12.0, 3.0, pct, s)
        rec = analyse_pair(pert, ref, s, note)
        stats.append({"altitude_km": 12.0, "mach": 3.0, "stiffness_pct": pct, **rec})
        if pert is None or ref is None:
            continue
        n = min(len(pert), len(ref))

        def col(df, c, n=n):
            return df[c].to_numpy()[:n]

        frames.append(
            pd.DataFrame(
                {
                    "stiffness_pct": pct,
                    "t": col(pert, "t"),
                    "alpha_deg": np.degrees(col(pert, "alpha")),
                    "d_alpha_deg": np.degrees(col(pert, "alpha") - col(ref, "alpha")),
                    "q": col(pert, "q"),
                    "tip_deflection": col(pert, "tip_deflection"),
                    "d_tip_deflection": col(pert, "tip_deflection") - col(ref, "tip_deflection"),
                    "eta_1": col(pert, "eta_1"),
                }
            )
        )
    df, st = pd.concat(frames, ignore_index=True), pd.DataFrame(stats)
    atomic_to_csv(df, path)
    atomic_to_csv(st, spath)
    atomic_to_csv(df, out_dir / path.name)
    atomic_to_csv(st, out_dir / spath.name)
    return df, st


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


def _boundary_tables(box: Box, vehicle: str, svm: SVMBoundary, out_dir: Path, quick: bool):
    n = (12, 3, 12) if quick else (31, 5, 31)
    grid = svm.decision_grid(n=n).to_frame(box.axis_names)
    grid["stiffness_pct"] = box.to_physical(grid[box.axis_names].to_numpy())[:, 2]
    grid.insert(0, "vehicle", vehicle)
    atomic_to_csv(grid, out_dir / f"boundary_grid_{box.name}_{vehicle}.csv")
    pts = svm.boundary_points(n=10 if quick else 18)
    pts = pd.DataFrame(box.to_physical(pts) if len(pts) else np.zeros((0, 3)), columns=NAMES)
    pts.insert(0, "vehicle", vehicle)
    atomic_to_csv(pts, out_dir / f"boundary_points_{box.name}_{vehicle}.csv")
    return grid, pts


def _summary(box: Box, svms: dict) -> pd.DataFrame:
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


def _claims(box: Box, svms: dict, samples: dict) -> pd.DataFrame:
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


def _uniform_grid(box: Box, n: int) -> np.ndarray:
    axes = [np.linspace(lo, hi, n) for lo, hi in box.array]
    return np.column_stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")])


def _eval_points(label, X, executor, desc):
    from tqdm.auto import tqdm

    items = [list(map(float, x)) for x in X]
    with tqdm(total=len(items), desc=desc, leave=False) as bar:
        return executor_map(label.evaluate, items, executor, progress=bar.update)


def _grid_comparison(box, label, edsd_res, executor, out_dir, quick, pieces):
    """EDSD vs uniform grids, scored on the same random validation simulations."""
    path = pieces / f"grid_comparison_{box.name}.csv"
    if path.exists():
        df = pd.read_csv(path)
        atomic_to_csv(df, out_dir / path.name)
        return df
    rng = np.random.default_rng(20261214)
    n_val = 6 if quick else 30
    b = box.array
    # the unstable pocket fills only a few % of the box: uniform validation
    # points would all be stable and score every method 100 %, so they are
    # drawn uniformly in the low-stiffness slab (log10 % <= 0.5, 1-3.2 %)
    # that holds the boundary
    vb = b.copy()
    if box.stiffness_axis == "log10":
        vb[2, 1] = min(vb[2, 1], 0.5)
    Xv = vb[:, 0] + rng.random((n_val, 3)) * np.ptp(vb, axis=1)
    yv = np.array([r["label"] for r in _eval_points(label, Xv, executor, "validation")])
    rows = []

    # second yardstick, no extra simulations: agreement with the boundary of all
    # EDSD samples on a dense 21^3 grid of the same slab (favours EDSD by design)
    g = [np.linspace(lo, hi, 21) for lo, hi in vb]
    dense = np.column_stack([m.ravel() for m in np.meshgrid(*g, indexing="ij")])
    ref_pred = edsd_res.boundary.predict(dense)
    agreement = {}

    def score(X, y):
        if len(np.unique(y)) < 2:
            agreement["last"] = float(np.mean(ref_pred == y[0]))
            return float(np.mean(yv == y[0])), "one class only: predicts it everywhere"
        svm = SVMBoundary(bounds=b).fit(X, y)
        agreement["last"] = float(np.mean(svm.predict(dense) == ref_pred))
        return float(np.mean(svm.predict(Xv) == yv)), ""

    X, y = edsd_res.X, edsd_res.labels
    steps = (8, 12, len(X)) if quick else (8, 27, 40, 64, 80, len(X))
    for n in sorted({min(len(X), m) for m in steps}):
        acc, note = score(X[:n], y[:n])
        rows.append(
            {
                "method": "EDSD",
                "n_simulations": n,
                "validation_accuracy": acc,
                "agreement_with_edsd_final": agreement["last"],
                "note": note,
            }
        )
    for n_grid in (2, 3) if quick else (2, 3, 4):
        Xg = _uniform_grid(box, n_grid)
        recs = _eval_points(label, Xg, executor, f"grid {n_grid}^3")
        yg = np.array([r["label"] for r in recs])
        acc, note = score(Xg, yg)
        rows.append(
            {
                "method": f"uniform grid {n_grid}^3",
                "n_simulations": len(Xg),
                "validation_accuracy": acc,
                "agreement_with_edsd_final": agreement["last"],
                "note": note,
            }
        )
    df = pd.DataFrame(rows)
    df.insert(0, "box", box.name)
    df["n_validation"] = n_val
    df["validation_region"] = (
        f"h {vb[0, 0]:g}-{vb[0, 1]:g} km, M {vb[1, 0]:g}-{vb[1, 1]:g}, "
        f"stiffness {box.to_physical(vb[:, 0])[0, 2]:.3g}-{box.to_physical(vb[:, 1])[0, 2]:.3g} %"
    )
    df["validation_unstable_share"] = float(np.mean(yv))
    atomic_to_csv(df, path)
    atomic_to_csv(df, out_dir / path.name)
    return df


def _run_box(box, vehicles, s, budget, executor, out_dir, quick, label_cls, tables, pieces):
    from tqdm.auto import tqdm

    cache = out_dir / "sims"
    svms, samples, results = {}, {}, {}
    for v in vehicles:
        label = label_cls(v, s, cache, box)
        # like the dissertation (8 corners + 92 samples), spend the whole budget;
        # the eps1/eps2 criterion is still recorded (first_converged_at)
        edsd = EDSD(box.array, max_samples=budget, random_state=7, batch_size=2, min_samples=budget)
        with tqdm(total=budget, desc=f"EDSD {box.name} {v}", leave=False) as bar:
            res = edsd.run(
                label,
                executor=executor,
                checkpoint=pieces / f"edsd_{box.name}_{v}.json",
                progress=bar.update,
            )
        results[v] = res
        table = res.samples_frame(box.axis_names)
        phys = box.to_physical(table[box.axis_names].to_numpy())
        table["stiffness_pct"] = phys[:, 2]
        table.insert(0, "vehicle", v)
        table.insert(1, "order", np.arange(len(table)))
        diag = _records(label, phys)
        table = pd.concat([table.reset_index(drop=True), diag.reset_index(drop=True)], axis=1)
        atomic_to_csv(table, out_dir / f"samples_{box.name}_{v}.csv")
        hist = res.history.copy()
        hist.insert(0, "vehicle", v)
        atomic_to_csv(hist, out_dir / f"edsd_history_{box.name}_{v}.csv")
        tables[f"samples_{box.name}_{v}"] = table
        tables[f"edsd_history_{box.name}_{v}"] = hist
        samples[v] = table[table.kind != "failed"]
        if res.boundary is not None:
            svms[v] = res.boundary
            g, p = _boundary_tables(box, v, res.boundary, out_dir, quick)
            tables[f"boundary_grid_{box.name}_{v}"] = g
            tables[f"boundary_points_{box.name}_{v}"] = p
    return svms, samples, results


def run_study(
    out_dir,
    *,
    quick: bool = False,
    executor=None,
    settings=None,
    vehicles=VEHICLES,
    budgets=None,
    label_cls=VehicleStabilityLabel,
    grid_comparison=True,
    responses=True,
) -> dict[str, pd.DataFrame]:
    """Run the study; ``run`` with overridable settings (tests, benchmarks).

    Parameters
    ----------
    budgets : dict, optional
        EDSD sample budget per box name; default ``{"table74": 16, "extended":
        100}`` (quick: 10 and 16).
    responses : bool, default True
        Simulate the sample responses of Figs. 7.14-7.15.
    """
    from paper_figures import stability as figs

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    s = settings if settings is not None else (QUICK if quick else FULL)
    if budgets is None:
        budgets = {"table74": 10, "extended": 16} if quick else {"table74": 16, "extended": 100}
    stamp = {**asdict(s), "budgets": budgets, "quick": quick}
    atomic_write_json(out_dir / "settings.json", stamp)
    # EDSD checkpoints and cached tables hold only pieces of these settings (the
    # per-sample simulations in sims/ are keyed by SimSettings.key in their names)
    pieces = piece_dir(out_dir / "stability_pieces", {**stamp, "label": label_cls.__qualname__})
    tables: dict[str, pd.DataFrame] = {}
    if responses:
        resp, resp_st = _sample_responses(out_dir, s, pieces)
        tables["responses"], tables["response_stability"] = resp, resp_st

    summaries, claims, runs = [], [], []
    for name, budget in budgets.items():
        box = BOXES[name]
        svms, samples, results = _run_box(
            box, vehicles, s, budget, executor, out_dir, quick, label_cls, tables, pieces
        )
        summaries.append(_summary(box, svms))
        claims.append(_claims(box, svms, samples))
        for v, r in results.items():
            runs.append(
                {
                    "box": name,
                    "vehicle": v,
                    "n_evaluations": r.n_evaluations,
                    "n_unstable": int(r.labels.sum()),
                    "n_failed": len(r.errors),
                    "converged": r.converged,
                    "first_converged_at": r.first_converged_at,
                    "n_iterations": r.n_iterations,
                    "gamma": None if r.boundary is None else r.boundary.gamma_,
                    "training_errors": None if r.boundary is None else r.boundary.training_errors_,
                }
            )
        if grid_comparison and name == "extended" and "baseline" in svms:
            label = label_cls("baseline", s, out_dir / "sims", box)
            tables[f"grid_comparison_{name}"] = _grid_comparison(
                box, label, results["baseline"], executor, out_dir, quick, pieces
            )
    for key, frames in (("boundary_summary", summaries), ("claims", claims)):
        df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
        atomic_to_csv(df, out_dir / f"{key}.csv")
        tables[key] = df
    tables["edsd_runs"] = pd.DataFrame(runs)
    atomic_to_csv(tables["edsd_runs"], out_dir / "edsd_runs.csv")
    figs.draw_all(out_dir)
    return tables


def run(out_dir, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Reproduce Sec. 7.3 (Figs. 7.14-7.17, Table 7.4) into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder; finished simulations (``sims/``) and the EDSD
        checkpoints (``stability_pieces/edsd_<box>_<vehicle>.json``, dropped when the
        settings change) make a rerun resume.
    quick : bool, default False
        Shorter, coarser simulations and smaller EDSD budgets.
    executor : concurrent.futures.Executor, optional
        Runs each EDSD batch (and the grid/validation sweeps) in parallel.

    Returns
    -------
    dict of pandas.DataFrame
    """
    return run_study(out_dir, quick=quick, executor=executor)

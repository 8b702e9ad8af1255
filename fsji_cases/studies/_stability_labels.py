"""Labelling of the Sec. 7.3 stability study: one sample -> two free flights -> stable or not.

Free-flight simulations (shock-expansion + piston-theory aerodynamics, free-free
beam modes, RK4, :mod:`fsji_cases.vehicle.flight`) start from trim; a small
nose-up point force near the nose perturbs them, and the ARMA(2, 1) test of
:func:`romkit.stability.arma_stability` labels the response stable (0) or
unstable (1) (Figs. 7.14-7.15).

Label of a sample: the response analysed is the difference between the
perturbed and an unperturbed run from the same trim, so that the slow
gravity-driven drift of the uncontrolled vehicle (which cannot hold its weight
at trim) does not masquerade as a unit root. ARMA(2, 1) is fitted to the
angle-of-attack and the nose-deflection differences after the pulse; the
sample is unstable if either is unstable or if the perturbed run hit the
simulator's divergence limits.

The orchestration is in :mod:`fsji_cases.studies.stability`, the boundary
analysis and the claims in :mod:`fsji_cases.studies._stability_analysis`.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.errors import ModelRangeError
from fsji_cases.studies._resume import PieceStore
from fsji_cases.vehicle.builder import VEHICLE_NAMES, vehicle_model
from fsji_cases.vehicle.flight import (
    FlightLimitWarning,
    FlightSimulationError,
    FlightSimulator,
    RectangularPulse,
)
from fsji_cases.vehicle.structure import f1_for_stiffness_percent
from romkit.stability import arma_stability, dmd_stability
from romkit.utils import SerialExecutor

__all__ = [
    "BOUNDS",
    "BOXES",
    "F1_AT_100_PCT",
    "FULL",
    "LABELS",
    "NAMES",
    "QUICK",
    "VEHICLES",
    "Box",
    "SimSettings",
    "VehicleStabilityLabel",
    "analyse_pair",
    "f1_hz",
    "sample_records",
    "simulate_pair",
]

#: Vehicle names of the study (finless and finned, as Sec. 7.3 compares them).
VEHICLES = VEHICLE_NAMES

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


#: Full runs analyse 2.4 s after the pulse: with only ~1 s, ARMA(2, 1) misjudged
#: the 0.4-0.6 Hz short-period mode at 30 km (less than one period in the
#: window) and disagreed with DMD; with 2.5 s both agree.
FULL = SimSettings(t_end=2.5, dt=1.0e-3, output_every=3, n_modes=2, n_x=30, n_phi=12)
QUICK = SimSettings(t_end=0.5, dt=1.0e-3, output_every=2, n_modes=2, n_x=20, n_phi=8)


def f1_hz(stiffness_pct: float) -> float:
    """First bending frequency (Hz) for a stiffness in % of baseline (Table 7.4)."""
    return f1_for_stiffness_percent(stiffness_pct, base_hz=F1_AT_100_PCT)


def _model(vehicle_name: str, f1: float, n_modes: int, n_x: int, n_phi: int):
    return vehicle_model(vehicle_name, f1_hz=f1, n_modes=n_modes, n_x=n_x, n_phi=n_phi)


def _diverged(exc: Exception) -> bool:
    """Whether a simulator exception means the state blew up (a divergence).

    Decided by type: a non-finite state, or the motion leaving the altitude
    range of the atmosphere or the angle-of-attack range of the aerodynamics
    (a :class:`~fsji_cases.errors.ModelRangeError` on a state quantity; a Mach
    number below the aero range is a bad start, not a divergence).
    """
    if isinstance(exc, FlightSimulationError):
        return True
    return isinstance(exc, ModelRangeError) and exc.quantity in ("altitude", "alpha")


def simulate_pair(vehicle_name: str, altitude_km: float, mach: float, stiffness_pct: float, s):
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
    veh, modes, aero = _model(vehicle_name, f1_hz(stiffness_pct), s.n_modes, s.n_x, s.n_phi)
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
    vehicle_name : {"baseline", "finned"}
    settings : SimSettings
    cache_dir : PieceStore or path, optional
        Each evaluated sample is stored there (a verified JSON piece with its
        diagnostics, keyed by the physical point), which makes re-evaluations
        free (also across boxes) and fills the sample tables. A path is turned
        into a :class:`~fsji_cases.studies._resume.PieceStore` keyed by
        ``settings`` and the class name.
    box : Box, optional
        Coordinates of the points passed in (default: Table 7.4, stiffness in %).
    """

    def __init__(self, vehicle_name: str, settings: SimSettings, cache_dir=None, box=None):
        self.vehicle_name = vehicle_name
        self.settings = settings
        if cache_dir is not None and not isinstance(cache_dir, PieceStore):
            cache_dir = PieceStore(
                cache_dir,
                {"label": type(self).__qualname__, "sim": asdict(settings)},
                name="sims",
            )
        self.store = cache_dir
        self.box = BOXES["table74"] if box is None else box

    def __getstate__(self):
        # a copy sent to a worker process has no store: a worker neither reads nor
        # writes the parent's folder (it may be on another host); it hands each
        # record back (see :func:`record_and_label`) and the parent saves it
        state = dict(self.__dict__)
        state["store"] = None
        state["_in_worker"] = True
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def _name(self, xp) -> str:
        tag = "_".join(f"{v:.9g}" for v in xp)
        return f"{self.vehicle_name}_{tag}.json"

    def _path(self, xp) -> Path | None:
        return None if self.store is None else self.store.path(self._name(xp))

    def cached(self, xp, *, count: bool = True) -> dict | None:
        """Return the stored record of the physical point ``xp``, or ``None``."""
        if self.store is None:
            return None
        return self.store.load(self._name(xp), count=count)

    def store_record(self, xp, rec: dict) -> dict:
        """Store the record of the physical point ``xp`` (in a worker: hand it to the parent)."""
        if self.store is not None:
            self.store.save(self._name(xp), rec)
        elif getattr(self, "_in_worker", False):
            _SHIPPED[:] = [(list(xp), rec)]
        return rec

    def record_name(self, x) -> str:
        """Piece name of the record of the point ``x`` (box coordinates)."""
        return self._name([float(v) for v in self.box.to_physical(x)[0]])

    def evaluate(self, x) -> dict:
        """Diagnostics record of one sample given in box coordinates."""
        xp = [float(v) for v in self.box.to_physical(x)[0]]
        rec = self.cached(xp)
        if rec is not None:
            return rec
        t0 = time.perf_counter()
        pert, ref, note = simulate_pair(self.vehicle_name, *xp, self.settings)
        rec = analyse_pair(pert, ref, self.settings, note)
        rec.update(dict(zip(NAMES, xp)))
        rec["vehicle"] = self.vehicle_name
        rec["f1_hz"] = f1_hz(xp[2])
        rec["runtime_s"] = time.perf_counter() - t0
        return self.store_record(xp, rec)

    def __call__(self, X):
        """Labels (0 stable, 1 unstable) of the rows of ``X`` (box coordinates)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return np.array([self.evaluate(x)["label"] for x in X], dtype=int)

    def checkpoint_key(self, box_name: str) -> str:
        """Key of the EDSD checkpoint of this labelling (vehicle, box, settings, class)."""
        spec = {
            "label": f"{type(self).__module__}.{type(self).__qualname__}",
            "vehicle": self.vehicle_name,
            "box": box_name,
            "sim": asdict(self.settings),
        }
        return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


#: the record of the last evaluation in this (worker) process, for record_and_label
_SHIPPED: list = []


def record_and_label(fn, x):
    """Run one EDSD label task ``fn(x)`` in a worker; return its result and the sample's record.

    The labelling object inside ``fn`` was pickled without its store, so the
    record it computes is handed back here instead of being written by the
    worker; :class:`ParentSavingExecutor` saves it in the parent.
    """
    _SHIPPED.clear()
    res = fn(x)
    shipped = _SHIPPED.pop() if _SHIPPED else None
    return res, shipped


class ParentSavingExecutor(cf.Executor):
    """Executor for EDSD's label tasks whose sample records are saved by this (parent) process.

    Each task runs on ``executor`` through :func:`record_and_label`; when it is
    done, the record of the sample is saved into ``label.store`` here and only
    then is the task's future completed, so the EDSD checkpoint never holds a
    label whose record was not saved, and workers need no shared disk. A sample
    whose record is already stored is labelled here from it, without a task.
    """

    def __init__(self, executor, label: VehicleStabilityLabel):
        self.executor, self.label = executor, label

    def submit(self, fn, /, *args, **kwargs):  # noqa: D102
        (x,) = args
        if self.label.cached(self.label.box.to_physical(x)[0].tolist(), count=False) is not None:
            return SerialExecutor().submit(fn, x)  # fn's label reads the stored record
        inner = self.executor.submit(record_and_label, fn, x)
        outer: cf.Future = cf.Future()

        def done(f):
            try:
                res, shipped = f.result()
                if shipped is not None:
                    self.label.store_record(*shipped)
            except BaseException as exc:  # noqa: BLE001 - handed to the waiting caller
                outer.set_exception(exc)
            else:
                outer.set_result(res)

        inner.add_done_callback(done)
        return outer

    def shutdown(self, wait=True, *, cancel_futures=False):  # noqa: D102
        pass  # the wrapped executor belongs to the caller


def _record_task(item) -> dict:
    """Record of one sample (picklable task; the label has no store in a worker)."""
    label, x = item
    return label.evaluate(x)


def ensure_records(label: VehicleStabilityLabel, X, executor=None, desc=None) -> list[dict]:
    """Return the records of the points ``X`` (box coordinates), computing the missing ones.

    A missing or damaged record (deleted, truncated, altered) is recomputed
    through ``executor`` and saved in this process; every returned record is the
    one read back from the store.
    """
    items = [list(map(float, x)) for x in np.atleast_2d(X)]
    if label.store is None:
        return [label.evaluate(x) for x in items]
    return label.store.map(
        _record_task,
        [(label, x) for x in items],
        [label.record_name(x) for x in items],
        executor,
        reread=True,
        desc=desc,
        unit="sample",
    )


def sample_records(label: VehicleStabilityLabel, Xp) -> pd.DataFrame:
    """Diagnostics of the evaluated physical points ``Xp`` (one row each) from the store."""
    rows = []
    for x in np.atleast_2d(Xp):
        rec = label.cached([float(v) for v in x], count=False)
        if rec is None:  # evaluated on a worker that does not share the output folder
            rec = {"diagnostics": "not on this host"}
        rows.append({k: v for k, v in rec.items() if k not in (*NAMES, "label", "vehicle")})
    return pd.DataFrame(rows)

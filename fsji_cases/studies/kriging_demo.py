"""Kriging + leave-one-out demonstration on an embedded analytic pressure field (no CFD).

What it shows
-------------
The validation workflow of dissertation Sec. 2.3.3 and 6.2.1 (POD of surface
pressure snapshots, Kriging of the modal amplitudes, leave-one-out errors of
the field and of integrated loads, bootstrap 95 % confidence intervals of the
median, Tables 4.2 / 6.4) run end to end on an analytic stand-in for the CFD:
a jet-interaction-like pressure field on an unrolled body surface. The numbers
it writes are a **demonstration of the method, not dissertation numbers**.

The field
---------
Surface coordinates: axial ``s`` in [0, 1] and azimuth ``phi`` in [0, 2 pi)
(``phi = 0`` windward). Inputs (Latin hypercube, maximin): Mach ``M`` in [2, 4],
incidence ``alpha`` in [0, 20] deg, jet throttle ``J`` in [0.1, 1] and jet
axial station ``s_j`` in [0.5, 0.7]. The pressure coefficient-like field is

* a windward/leeward body term ``2 sin^2(delta)`` with the local inclination
  ``delta = 8 deg (1 - s) + alpha cos(phi)`` (modified Newtonian, floored at 0);
* an upstream separation plateau ahead of the jet (on the jet ray
  ``phi = pi``), of height ``J (0.6 + 1.2 / M)``, starting a distance
  ``0.06 + 0.18 J / M`` ahead of the jet behind a smooth front
  (``tanh((s - s_sep) / 0.04)``);
* a low-pressure wake behind the jet, ``-0.5 J exp(-(s - s_j) / 0.12)``.

Integrated quantities (linear functionals of the field): normal force
``sum p cos(phi) dA``, pitch moment about ``s = 0.5`` and a generalized force
on a free-free first bending mode shape.

Tables (CSV in ``out_dir``)
---------------------------
``loo_errors.csv``
    Per sample and design size: normalized L2 field error and relative
    errors of the three integrated quantities (closed-form LOO, theta held
    fixed).
``loo_median_ci.csv``
    Median and 95 % bootstrap CI per metric and design size (100 x n resamples).
``holdout.csv``
    Median errors on an independent test set, to compare with the LOO medians.
``energy_ratio.csv``
    Cumulative POD energy per mode (Fig. 4.8 analogue) and whether the mode
    is retained.

Choices
-------
The POD basis keeps 99.9 % of the energy rather than all modes (the
dissertation kept all): Kriging normalizes every modal amplitude to unit
variance and fits one theta to all of them, so with all modes the many
near-noise modes dominate the shared likelihood and the dominant modes get a
poor theta (measured on this field at n = 160: median hold-out L2 error 0.31
with all modes, 0.034 at 99.9 %). The trend is linear (``poly=1``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.studies._resume import PieceStore
from romkit import Kriging, PODBasis, PODSurrogate
from romkit.sampling import latin_hypercube
from romkit.utils import atomic_to_csv
from romkit.validation import (
    bootstrap_median_ci,
    leave_one_out,
    normalized_l2_error,
    relative_error,
)

DESCRIPTION = (
    "Kriging + closed-form leave-one-out on an analytic pressure field: POD surrogate, "
    "bootstrap median CIs (Table 4.2/6.4 shape; demonstration, not a dissertation number)"
)

SOURCE_NOTE = "demonstration on an analytic field (not a dissertation number)"
SOURCE = "analytic stand-in field (a demonstration of the method, not dissertation numbers)"
RUN_TIME = ("~5 s", "~30 s")
CAPTIONS = {
    "fig_kriging_demo.png": "LOO and hold-out errors of the POD + Kriging surrogate vs design "
    "size, with bootstrap 95 % CIs of the median; POD energy per mode",
    "loo_errors.csv": "closed-form leave-one-out errors per sample and design size",
    "loo_median_ci.csv": "median LOO error with bootstrap 95 % CI and the hold-out median "
    "(the Table 4.2 / 6.4 layout)",
    "holdout.csv": "median errors on an independent test set",
    "energy_ratio.csv": "cumulative POD energy per mode (Fig. 4.8 analogue)",
}

#: input bounds: Mach, incidence [deg], jet throttle, jet station
BOUNDS = np.array([[2.0, 4.0], [0.0, 20.0], [0.1, 1.0], [0.5, 0.7]])
INPUT_NAMES = ("mach", "alpha_deg", "jet_throttle", "jet_station")
METRICS = ("l2", "normal_force", "pitch_moment", "generalized_force")


@dataclass(frozen=True)
class KrigingDemoSettings:
    """Design sizes, test-set size, surface grid, Kriging trend and POD energy."""

    n_train: tuple = (20, 40, 80, 160)
    n_test: int = 200
    n_s: int = 40
    n_phi: int = 24
    poly: int = 1
    energy: float = 0.999


def settings(quick: bool) -> KrigingDemoSettings:
    """Return the study's settings; ``quick``: two design sizes on a coarser grid."""
    full = KrigingDemoSettings()
    if quick:
        return replace(full, n_train=(20, 40), n_test=60, n_s=30, n_phi=16)
    return full


# --------------------------------------------------------------------------
# the analytic field
# --------------------------------------------------------------------------
def surface_grid(n_s: int, n_phi: int):
    """Axial stations, azimuths and panel areas of the unrolled surface (flattened)."""
    s = (np.arange(n_s) + 0.5) / n_s
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    S, P = np.meshgrid(s, phi, indexing="ij")
    area = np.full(S.size, (1.0 / n_s) * (2.0 * np.pi / n_phi))
    return S.ravel(), P.ravel(), area


def pressure_field(X: np.ndarray, n_s: int, n_phi: int) -> np.ndarray:
    """Analytic jet-interaction-like pressure field, one row per input row of ``X``."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    s, phi, _ = surface_grid(n_s, n_phi)
    M, alpha, J, sj = (X[:, k : k + 1] for k in range(4))
    delta = np.deg2rad(8.0) * (1.0 - s) + np.deg2rad(alpha) * np.cos(phi)
    body = 2.0 * np.sin(np.maximum(delta, 0.0)) ** 2
    jet_ray = np.exp(-0.5 * ((phi - np.pi) / 0.45) ** 2)
    width = 0.04
    sep = sj - (0.06 + 0.18 * J / M)
    plateau = J * (0.6 + 1.2 / M) * 0.5 * (1.0 + np.tanh((s - sep) / width))
    plateau *= 0.5 * (1.0 - np.tanh((s - sj) / width))
    behind = 0.5 * (1.0 + np.tanh((s - sj) / width))
    wake = -0.5 * J * np.exp(-np.maximum(s - sj, 0.0) / 0.12) * behind
    return body + (plateau + wake) * jet_ray


def functionals(n_s: int, n_phi: int) -> np.ndarray:
    """Rows: normal force, pitch moment about s = 0.5, first-bending generalized force."""
    s, phi, area = surface_grid(n_s, n_phi)
    bl = 4.730040744862704  # free-free first bending root
    x = bl * s
    sn = (np.cosh(bl) - np.cos(bl)) / (np.sinh(bl) - np.sin(bl))
    mode = np.cosh(x) + np.cos(x) - sn * (np.sinh(x) + np.sin(x))
    normal = np.cos(phi) * area
    return np.vstack([normal, normal * (s - 0.5), normal * mode])


# --------------------------------------------------------------------------
# one design size
# --------------------------------------------------------------------------
def _run_piece(task: dict) -> dict:
    """Fit the POD + Kriging surrogate for one design size; LOO and hold-out errors."""
    n, cfg = task["n_train"], task["config"]
    n_s, n_phi = cfg["n_s"], cfg["n_phi"]
    X = latin_hypercube(n, BOUNDS, optimization="maximin", random_state=1000 + n)
    Y = pressure_field(X, n_s, n_phi)
    L = functionals(n_s, n_phi)
    # the settings of the published demo numbers, passed explicitly since the romkit defaults
    # changed: one shared theta for all modes and theta bounds (1e-3, 1e2)
    surrogate = PODSurrogate(
        basis=PODBasis(energy=cfg["energy"]),
        regressor=Kriging(poly=cfg["poly"], theta_bounds=(1e-3, 1e2)),
        functionals=L,
        mode_groups=1,
    )
    loo = leave_one_out(surrogate, X, Y)  # closed form: theta and basis held fixed
    q_true, q_loo = Y @ L.T, loo.predictions @ L.T
    errs = pd.DataFrame({"n_train": n, "sample": np.arange(n)})
    errs["l2"] = normalized_l2_error(Y, loo.predictions)
    rel = relative_error(q_true, q_loo)
    for k, name in enumerate(METRICS[1:]):
        errs[name] = rel[:, k]
    for k, name in enumerate(INPUT_NAMES):
        errs[name] = X[:, k]

    fitted = surrogate.fit(X, Y)
    Xt = latin_hypercube(cfg["n_test"], BOUNDS, random_state=7)
    Yt = pressure_field(Xt, n_s, n_phi)
    Yp = fitted.predict(Xt)
    hold = {"l2": normalized_l2_error(Yt, Yp)}
    rel_t = relative_error(Yt @ L.T, fitted.integrate(Yp))
    for k, name in enumerate(METRICS[1:]):
        hold[name] = rel_t[:, k]
    holdout = pd.DataFrame(
        {
            "n_train": n,
            "metric": list(hold),
            "median_holdout": [float(np.median(v)) for v in hold.values()],
            "n_test": cfg["n_test"],
        }
    )
    energy = pd.DataFrame(
        {
            "n_train": n,
            "mode": np.arange(1, fitted.basis_.energy_ratio_.size + 1),
            "energy_ratio": fitted.basis_.energy_ratio_,
            "retained": np.arange(fitted.basis_.energy_ratio_.size) < fitted.basis_.n_components_,
        }
    )
    return {"loo": errs, "holdout": holdout, "energy": energy, "method": loo.method}


def _piece_names(n: int) -> dict[str, str]:
    return {k: f"{k}_n{n}.csv" for k in ("loo", "holdout", "energy")}


# --------------------------------------------------------------------------
# study entry point
# --------------------------------------------------------------------------
def run(out_dir: Path, *, quick: bool = False, executor=None) -> dict[str, pd.DataFrame]:
    """Run the demonstration; write the CSV tables and the figure into ``out_dir``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (created). Finished design sizes are cached in
        ``out_dir/cache/`` and reused on a rerun with the same settings.
    quick : bool, default False
        Two design sizes (20, 40) on a coarser surface grid (well under a minute).
    executor : concurrent.futures.Executor, optional
        Runs the design sizes in parallel; ``None`` runs serially.

    Returns
    -------
    dict of str to pandas.DataFrame
        ``loo_errors``, ``loo_median_ci``, ``holdout``, ``energy_ratio``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    st = settings(quick)
    cfg = asdict(st)
    store = PieceStore(out_dir, st)

    tasks = [{"n_train": n, "config": cfg} for n in st.n_train]
    results = store.map(
        _run_piece,
        tasks,
        [_piece_names(n) for n in st.n_train],
        executor,
        desc="kriging demo: design sizes",
        unit="fit",
    )
    pieces = {
        n: {k: res[k] for k in ("loo", "holdout", "energy")}
        for n, res in zip(st.n_train, results, strict=True)
    }

    order = sorted(pieces)
    loo = pd.concat([pieces[n]["loo"] for n in order], ignore_index=True)
    holdout = pd.concat([pieces[n]["holdout"] for n in order], ignore_index=True)
    energy = pieces[order[-1]]["energy"]

    ci_rows = []
    for n in order:
        sub = loo[loo.n_train == n]
        t = bootstrap_median_ci(sub[list(METRICS)], random_state=n)
        t.insert(0, "n_train", n)
        ci_rows.append(t)
    ci = pd.concat(ci_rows, ignore_index=True)
    ci = ci.merge(holdout[["n_train", "metric", "median_holdout"]], on=["n_train", "metric"])
    ci["loo_method"] = "closed_form (theta and POD basis held fixed)"
    ci["source"] = SOURCE_NOTE

    tables = {"loo_errors": loo, "loo_median_ci": ci, "holdout": holdout, "energy_ratio": energy}
    for name, df in tables.items():
        atomic_to_csv(df, out_dir / f"{name}.csv")
    return tables

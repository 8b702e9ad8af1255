"""A 2-D sonic slot jet on a flat plate in supersonic crossflow (Ch. 4.2 analog).

Expensive level: a laminar rhoCentralFoam case (:func:`slot_jet_case`): a flat
no-slip adiabatic plate from the leading edge ``x = 0`` to ``PLATE_LENGTH``, a
sonic slot of width ``w`` centred at ``JET_X`` blowing normal to the wall
(sonic exit from the jet total pressure ``p0j = PR p_inf`` and ``T0j``). The
viscosity is set for a plate Reynolds number ``RE_PLATE`` (laminar on purpose: an
inviscid slot jet at high PR does not separate and its bow shock walks upstream,
the boundary layer gives the upstream separation a physical length).

Cheap level: the semi-empirical JI model of :mod:`fsji_cases.jet_interaction`
(Sec. 2.3.1, Eqs. 2.20-2.27) in 2-D form: its stream-wise centreline profile
:meth:`SemiEmpiricalJI.centreline_ratio` with the slot width as the exit diameter.
It is a round-jet model applied to a slot, so it is expected to be biased; the
multi-fidelity step is there to correct that bias from a few CFD solutions.

Both levels give ``p/p_inf`` on the same stations ``x - JET_X`` (:data:`X_REL`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fsji_cases.cfd._cases import R_AIR, JetSlot, WallCase
from fsji_cases.jet_interaction import FreeStream, JetConditions, SemiEmpiricalJI

#: Slot-jet expensive design: Latin-hypercube size and seed; flow-through times
#: (the laminar separation creeps upstream for ~5 passages, measured).
SLOTJET_N, SLOTJET_SEED, SLOTJET_FLOW_THROUGHS = 8, 1, 6.0

PLATE_LENGTH = 0.10
JET_X = 0.065
RE_PLATE = 5.0e4
T_INF_JET = 220.0
P_INF_JET = 5000.0
T0_JET = 300.0
#: Design box: Mach, PR = p0j/p_inf, slot width (m).
DESIGN_BOUNDS = {"mach": (2.5, 3.5), "pr": (3.0, 8.0), "width": (0.5e-3, 1.5e-3)}
#: Output stations, m from the slot centre (upstream negative), inside the plate.
X_REL = np.linspace(-0.055, 0.030, 86)
#: Grid study of the slot jet: one design point (Mach, PR, width), three grids (ratio
#: ~1.4 in each direction), 8 flow-through times (the separation creeps upstream).
GRID_POINT = (3.0, 5.0, 1.0e-3)
GRID_STUDY = ((100, 44), (140, 60), (200, 88))
GRID_FLOW_THROUGHS = 8.0


def viscosity_for(mach: float, p_inf: float = P_INF_JET, T_inf: float = T_INF_JET) -> float:
    """Constant viscosity (Pa s) giving ``Re = rho U L / mu = RE_PLATE`` on the plate."""
    rho = p_inf / (R_AIR * T_inf)
    u = mach * np.sqrt(1.4 * R_AIR * T_inf)
    return float(rho * u * PLATE_LENGTH / RE_PLATE)


def slot_jet_case(
    mach: float,
    pr: float,
    width: float,
    *,
    n_x: int = 140,
    n_y: int = 60,
    name: str | None = None,
    **kwargs,
) -> WallCase:
    """Build the laminar flat-plate slot-jet case at (Mach, PR, slot width)."""
    a, b = JET_X - 0.5 * width, JET_X + 0.5 * width
    x = (0.0, a, b, PLATE_LENGTH)
    y = (0.0, 0.0, 0.0, 0.0)
    name = name or f"slotjet_M{mach:.3f}_PR{pr:.3f}_w{width * 1e3:.3f}mm_{n_x}x{n_y}"
    # the slot gets at least 6 cells: density relative to the plate
    dens_slot = max(1.0, 6.0 * PLATE_LENGTH / (n_x * width))
    kw = {
        "breaks": (a, b),
        "jet_block": 1,
        "jet": JetSlot(pr * P_INF_JET, T0_JET),
        "mu": viscosity_for(mach),
        "height": 0.04,
        "top_slope": 0.6,
        "y_grading": 12.0,
        "block_density": (1.0, dens_slot, 1.0),
        "flow_throughs": 3.0,
        "tags": {"family": "slotjet", "pr": pr, "width": width},
    }
    kw.update(kwargs)
    return WallCase(name, x, y, mach, P_INF_JET, T_INF_JET, n_x=n_x, n_y=n_y, **kw)


def grid_cases(quick: bool = False) -> list[WallCase]:
    """Return the slot-jet grid study (:data:`GRID_STUDY`, finest first; quick: half the cells)."""
    grids = tuple((nx // 2, ny // 2) for nx, ny in GRID_STUDY) if quick else GRID_STUDY
    cases = [
        slot_jet_case(
            *GRID_POINT,
            n_x=nx,
            n_y=ny,
            flow_throughs=GRID_FLOW_THROUGHS,
            n_writes=8,
            name=f"slotjet_grid_M3_PR5_w1mm_{nx}x{ny}",
        )
        for nx, ny in grids
    ]
    return cases[::-1]


def grid_profiles(results) -> pd.DataFrame:
    """Wall ``p/p_inf`` on :data:`X_REL` of each grid of the study (shipped ``slotjet_grid``)."""
    frames = [
        pd.DataFrame(
            {
                "case": r.case.name,
                "n_x": r.case.n_x,
                "n_y": r.case.n_y,
                "n_cells": r.case.n_cells,
                "x_rel": X_REL,
                "p_cfd": cfd_profile(r.wall),
                "max_abs_dp_last": r.meta["max_abs_dp_last"],
                "cpu_seconds": r.meta["cpu_seconds"],
            }
        )
        for r in results
    ]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def cfd_profile(wall, x_rel=X_REL) -> np.ndarray:
    """CFD wall ``p/p_inf`` interpolated to the stations ``JET_X + x_rel``."""
    return np.interp(JET_X + np.asarray(x_rel), wall["x"].to_numpy(), wall["p_ratio"].to_numpy())


def model_profile(mach: float, pr: float, width: float, x_rel=X_REL, model=None) -> np.ndarray:
    """Cheap level: the semi-empirical JI centreline profile ``p/p_inf`` (2-D use, slot width)."""
    model = SemiEmpiricalJI() if model is None else model
    flow = FreeStream(mach, P_INF_JET, T_INF_JET)
    jet = JetConditions.from_pressure_ratio(pr, P_INF_JET, T0_JET, width)
    params = model.parameters(flow, jet)
    return np.asarray(model.centreline_ratio(params, np.asarray(x_rel, dtype=float)))


def design(n: int, seed: int) -> np.ndarray:
    """Latin-hypercube sample (scipy.stats.qmc) of the design box, rows (mach, pr, width)."""
    from scipy.stats import qmc

    lo = np.array([v[0] for v in DESIGN_BOUNDS.values()])
    hi = np.array([v[1] for v in DESIGN_BOUNDS.values()])
    u = qmc.LatinHypercube(d=3, seed=seed).random(n)
    return qmc.scale(u, lo, hi)

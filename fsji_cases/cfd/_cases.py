"""rhoCentralFoam cases along a wall profile: generate (foamlib), run, read.

Every case of this package is one *wall-bounded* 2-D domain: a wall curve
``y_w(x)`` from the leading edge (or nose tip) ``x_0`` to ``x_1``, the free stream
entering through the left boundary (``x = x_0``) and through a straight top
boundary that rises faster than the shock (both ``supersonic inflow``: all
variables fixed), and leaving through the right boundary (``supersonic outflow``:
zero gradient). The domain is either

- *planar* (one cell thick, ``empty`` front/back): a 2-D profile surface at
  incidence, the body turned rather than the stream (the free stream is along x),
  one surface per case. In supersonic flow with an attached leading-edge shock
  the upper and lower surfaces of a sharp profile do not communicate, so a
  windward and a leeward case together are the whole profile;
- *axisymmetric* (a 5-degree wedge about the x axis, ``wedge`` front/back): a body
  of revolution at zero incidence, ``y`` being the radius. The nose tip is cut at
  a small ``x_0`` (a blunt face of radius ``r(x_0)`` that the mesh does not hold),
  which keeps the axis out of the mesh; the left boundary above ``r(x_0)`` is
  free stream.

The wall is split into blocks at ``breaks`` (profile corners such as the
ogive-cylinder junction, and the edges of a jet slot). A block whose wall is a
*jet* patch blows a sonic jet normal to the wall: exit state from the jet total
pressure ``p0`` and temperature ``T0`` (isentropic sonic exit, ``p_e = p0
(2/(g+1))^(g/(g-1))``, ``T_e = 2 T0/(g+1)``, ``U_e = a_e``), or with
``jet_bc="total"`` OpenFOAM's ``totalPressure``/``totalTemperature`` conditions
with a ``pressureInletOutletVelocity`` (the mass flow then follows from the
solution). The shipped cases use the sonic exit; one shipped comparison
(``jetswitch_total``, :mod:`fsji_cases.cfd._jetswitch`) runs ``"total"``: its exit
face goes supersonic (Mach 1.46, the velocity condition takes the accelerating
jet's velocity from the cell) and passes 0.86 of the sonic mass flow.

Gas: calorically perfect air (``hePsiThermo``, ``R = 287.05``, ``gamma`` given),
inviscid (``mu = 0``, slip walls) or laminar with a constant viscosity (no-slip,
adiabatic walls). Numerics of the shipped rhoCentralFoam tutorials: Kurganov
central-upwind fluxes, van Leer reconstruction, Euler time stepping at a fixed
maximum Courant number.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.cfd import _foam
from romkit.utils import SerialExecutor, atomic_to_csv, atomic_write_json, check_positive

R_AIR = 287.05
_R_UNIVERSAL = 8314.47
_WEDGE_HALF_ANGLE_DEG = 2.5
#: WallCase options added after the shipped database: omitted from the key at default.
_LATE_DEFAULTS = {"flow_angle": 0.0, "sample_interval": None}
#: OpenFOAM dimensions (kg, m, s, K, mol, A, cd exponents) of the solved fields.
FIELD_DIMENSIONS = {
    "p": [1, -1, -2, 0, 0, 0, 0],
    "T": [0, 0, 0, 1, 0, 0, 0],
    "U": [0, 1, -1, 0, 0, 0, 0],
}


def settings_key(settings: dict) -> str:
    """Short hash of a case's settings: the key its stored result is found by."""
    text = json.dumps(settings, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class JetSlot:
    """A sonic slot jet on a planar wall: wall block ``block`` blows normal to the wall.

    Parameters
    ----------
    p0, T0 : float
        Jet total pressure (Pa) and total temperature (K).
    """

    p0: float
    T0: float

    def __post_init__(self):
        check_positive(self.p0, "p0")
        check_positive(self.T0, "T0")


@dataclass(frozen=True)
class WallCase:
    """One rhoCentralFoam case along a wall profile (see the module docstring).

    Parameters
    ----------
    name : str
        Folder name of the case (unique in a database).
    x, y : tuple of float
        Wall points from ``x_0`` to ``x_1`` (m), ``x`` strictly increasing; for an
        axisymmetric case ``y`` is the radius (> 0).
    mach, p_inf, T_inf : float
        Free stream (along +x).
    breaks : tuple of float
        Interior x positions where the wall is split into blocks (must be wall points).
    jet_block : int, optional
        Index of the block whose wall is the jet patch (planar cases only).
    jet : JetSlot, optional
        The jet of ``jet_block``.
    axisymmetric : bool, default False
    n_x, n_y : int
        Cells along the wall (split over the blocks by length, at least
        ``min_block_cells`` each) and across the domain.
    height : float
        Domain height above the wall at ``x_0`` (m).
    top_slope : float
        Slope of the top boundary (dy/dx), steeper than the shock.
    y_grading : float, default 4
        Ratio of the top to the wall cell height.
    x_grading : float, default 1
        Ratio of the last to the first cell length in the first block
        (> 1 clusters cells at the leading edge / nose).
    gamma : float, default 1.4
    mu : float, default 0
        Dynamic viscosity (Pa s); 0 = Euler with slip walls, > 0 = laminar, no-slip,
        adiabatic walls.
    flow_throughs : float, default 3
        End time in units of ``(x_1 - x_0) / U_inf``.
    max_co : float, default 0.4
        Courant number of the adaptive time step.
    n_writes : int, default 4
        Field writes over the run (the last two give the steadiness check).
    jet_bc : {"sonic", "total"}, default "sonic"
    min_block_cells : int, default 4
    block_density : tuple of float, optional
        Relative cell density of each block along x (default uniform).
    flow_angle : float, default 0
        Direction of the free stream (degrees) turned *towards* the wall (``u = U
        cos(a)``, ``v = -U sin(a)``; negative turns it away), applied to the inflow
        boundaries and to the initial field. Over a flat wall at rest in uniform
        flow along x, a case with ``flow_angle`` is the indicial problem of a step
        in incidence (:mod:`fsji_cases.cfd._indicial`).
    sample_interval : float, optional
        Also sample the wall (and jet) surface every ``sample_interval`` seconds of
        physical time (``postProcessing/wallHistory``, read by :func:`read_history`).
    """

    name: str
    x: tuple
    y: tuple
    mach: float
    p_inf: float
    T_inf: float
    breaks: tuple = ()
    jet_block: int | None = None
    jet: JetSlot | None = None
    axisymmetric: bool = False
    n_x: int = 80
    n_y: int = 40
    height: float = 0.1
    top_slope: float = 1.0
    y_grading: float = 4.0
    x_grading: float = 1.0
    gamma: float = 1.4
    mu: float = 0.0
    flow_throughs: float = 3.0
    max_co: float = 0.4
    n_writes: int = 4
    jet_bc: str = "sonic"
    min_block_cells: int = 4
    block_density: tuple = ()
    flow_angle: float = 0.0
    sample_interval: float | None = None
    tags: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        x = np.asarray(self.x, dtype=float)
        y = np.asarray(self.y, dtype=float)
        if x.ndim != 1 or x.shape != y.shape or x.size < 2:
            raise ValueError(
                f"`x` and `y` must be 1-D of equal length >= 2; got {x.shape}, {y.shape}."
            )
        if not np.all(np.diff(x) > 0):
            raise ValueError("`x` (wall points) must be strictly increasing.")
        if self.axisymmetric and np.any(y <= 0):
            raise ValueError("`y` (radius) must be > 0 everywhere for an axisymmetric case.")
        for b in self.breaks:
            if not np.any(np.isclose(x, b, rtol=0, atol=1e-12)) or not (x[0] < b < x[-1]):
                raise ValueError(f"`breaks` entry {b!r} must be an interior wall point of `x`.")
        if (self.jet is None) != (self.jet_block is None):
            raise ValueError("`jet` and `jet_block` must be given together.")
        if self.jet_block is not None:
            if self.axisymmetric:
                raise ValueError("A jet slot (`jet_block`) needs a planar case.")
            if not 0 <= self.jet_block <= len(self.breaks):
                raise ValueError(
                    f"`jet_block` must be in [0, {len(self.breaks)}]; got {self.jet_block!r}."
                )
        if self.mach <= 1.0:
            raise ValueError(f"`mach` must be > 1 (supersonic inflow); got {self.mach!r}.")
        for name in ("p_inf", "T_inf", "height", "top_slope", "y_grading", "x_grading"):
            check_positive(getattr(self, name), name)
        check_positive(self.mu, "mu", strict=False)
        if self.gamma <= 1.0:
            raise ValueError(f"`gamma` must be > 1; got {self.gamma!r}.")
        if self.jet_bc not in ("sonic", "total"):
            raise ValueError(f"`jet_bc` must be 'sonic' or 'total'; got {self.jet_bc!r}.")
        if self.block_density and len(self.block_density) != len(self.breaks) + 1:
            raise ValueError(
                f"`block_density` needs one entry per block ({len(self.breaks) + 1}); "
                f"got {len(self.block_density)}."
            )
        if not (math.isfinite(self.flow_angle) and abs(self.flow_angle) < 60.0):
            raise ValueError(f"`flow_angle` must be in (-60, 60) degrees; got {self.flow_angle!r}.")
        if self.sample_interval is not None:
            check_positive(self.sample_interval, "sample_interval")
        if int(self.n_x) < 2 or int(self.n_y) < 2:
            raise ValueError(f"`n_x`, `n_y` must be >= 2; got {self.n_x!r}, {self.n_y!r}.")

    # -- derived quantities ----------------------------------------------------
    @property
    def speed_of_sound(self) -> float:
        """Free-stream speed of sound (m/s)."""
        return math.sqrt(self.gamma * R_AIR * self.T_inf)

    @property
    def velocity(self) -> float:
        """Free-stream speed (m/s)."""
        return self.mach * self.speed_of_sound

    @property
    def end_time(self) -> float:
        """Physical end time (s): ``flow_throughs`` passages of the wall length."""
        return self.flow_throughs * (self.x[-1] - self.x[0]) / self.velocity

    @property
    def n_cells(self) -> int:
        """Cells of the mesh."""
        return int(sum(self.block_cells())) * int(self.n_y)

    def block_cells(self) -> list[int]:
        """Cells along the wall in each block (proportional to the block length)."""
        edges = [self.x[0], *self.breaks, self.x[-1]]
        lens = np.diff(edges)
        if self.block_density:
            lens = lens * np.asarray(self.block_density, dtype=float)
        n = np.maximum(self.min_block_cells, np.round(self.n_x * lens / lens.sum())).astype(int)
        return [int(v) for v in n]

    @property
    def free_stream_velocity(self) -> list[float]:
        """Free-stream velocity vector (m/s), turned towards the wall by ``flow_angle``."""
        a = math.radians(self.flow_angle)
        return [self.velocity * math.cos(a), -self.velocity * math.sin(a), 0.0]

    def settings(self) -> dict:
        """Everything the result depends on (JSON-able).

        Options added after the shipped database was computed (``flow_angle``,
        ``sample_interval``) are left out while at their defaults, so the keys of
        the shipped cases do not change.
        """
        d = asdict(self)
        d.pop("tags")
        for name, default in _LATE_DEFAULTS.items():
            if d.get(name) == default:
                d.pop(name)
        d["x"] = [float(v) for v in self.x]
        d["y"] = [float(v) for v in self.y]
        return d

    def key(self) -> str:
        """Short hash of :meth:`settings`."""
        return settings_key(self.settings())


# ------------------------------------------------------------------ writing
def _header_fields(case: WallCase):
    """Boundary conditions of p, T, U per patch."""
    g = case.gamma
    u_inf = case.free_stream_velocity
    fixed = lambda v: {"type": "fixedValue", "value": v}  # noqa: E731
    viscous = case.mu > 0
    p = {
        "inlet": fixed(case.p_inf),
        "top": fixed(case.p_inf),
        "outlet": {"type": "zeroGradient"},
        "wall": {"type": "zeroGradient"},
    }
    t = {
        "inlet": fixed(case.T_inf),
        "top": fixed(case.T_inf),
        "outlet": {"type": "inletOutlet", "inletValue": case.T_inf, "value": case.T_inf},
        "wall": {"type": "zeroGradient"},
    }
    u = {
        "inlet": fixed(u_inf),
        "top": fixed(u_inf),
        "outlet": {"type": "inletOutlet", "inletValue": u_inf, "value": u_inf},
        "wall": {"type": "noSlip"} if viscous else {"type": "slip"},
    }
    if case.jet is not None:
        jet = case.jet
        if case.jet_bc == "sonic":
            pe = jet.p0 * (2.0 / (g + 1.0)) ** (g / (g - 1.0))
            te = 2.0 * jet.T0 / (g + 1.0)
            ue = math.sqrt(g * R_AIR * te)
            p["jet"] = fixed(pe)
            t["jet"] = fixed(te)
            u["jet"] = fixed([0.0, ue, 0.0])
        else:
            p["jet"] = {
                "type": "totalPressure",
                "p0": jet.p0,
                "rho": "none",
                "psi": "thermo:psi",
                "gamma": g,
                "value": jet.p0,
            }
            t["jet"] = {
                "type": "totalTemperature",
                "T0": jet.T0,
                "gamma": g,
                "psi": "thermo:psi",
                "value": jet.T0,
            }
            u["jet"] = {"type": "pressureInletOutletVelocity", "value": [0.0, 0.0, 0.0]}
    side = "wedge" if case.axisymmetric else "empty"
    for bc in (p, t, u):
        bc["front"] = {"type": side}
        bc["back"] = {"type": side}
    return p, t, u


def _vertices(case: WallCase):
    """Front/back vertices, polyLine edges and hex blocks of the block mesh."""
    x = np.asarray(case.x, dtype=float)
    y = np.asarray(case.y, dtype=float)
    edges_x = [x[0], *case.breaks, x[-1]]
    y_top0 = y[0] + case.height
    pts2d = []  # per station k: bottom (wall) and top points
    for xe in edges_x:
        yw = float(np.interp(xe, x, y))
        pts2d.append(((xe, yw), (xe, y_top0 + case.top_slope * (xe - x[0]))))

    if case.axisymmetric:
        w = math.radians(_WEDGE_HALF_ANGLE_DEG)

        def lift(px, py, side):
            return [px, py * math.cos(w), side * py * math.sin(w)]
    else:
        dz = 0.05 * case.height

        def lift(px, py, side):
            return [px, py, side * dz]

    n_st = len(edges_x)
    verts = []
    for side in (-1.0, 1.0):  # back plane (z < 0) first: local x3 = +z
        for bot, top in pts2d:
            verts.append(lift(*bot, side))
            verts.append(lift(*top, side))
    off = 2 * n_st

    def bv(k, s):  # wall vertex of station k on plane s (0 back, 1 front)
        return 2 * k + s * off

    def tv(k, s):
        return 2 * k + 1 + s * off

    blocks, edges = [], []
    ncx = case.block_cells()
    for k in range(n_st - 1):
        hexv = [bv(k, 0), bv(k + 1, 0), tv(k + 1, 0), tv(k, 0)]
        hexv += [bv(k, 1), bv(k + 1, 1), tv(k + 1, 1), tv(k, 1)]
        gx = case.x_grading if k == 0 else 1.0
        blocks += ["hex", hexv, [ncx[k], int(case.n_y), 1], "simpleGrading"]
        blocks.append([gx, case.y_grading, 1])
        inner = (x > edges_x[k] + 1e-12) & (x < edges_x[k + 1] - 1e-12)
        if np.any(inner):
            for s, side in ((0, -1.0), (1, 1.0)):
                pts = [lift(px, py, side) for px, py in zip(x[inner], y[inner])]
                edges += ["polyLine", bv(k, s), bv(k + 1, s), pts]

    def face(a, b):  # quad between the back/front copies of the 2-D edge (a, b)
        (ka, fa), (kb, fb) = a, b
        return [fa(ka, 0), fb(kb, 0), fb(kb, 1), fa(ka, 1)]

    last = n_st - 1
    patches = {
        "inlet": [face((0, bv), (0, tv))],
        "outlet": [face((last, bv), (last, tv))],
        "top": [face((k, tv), (k + 1, tv)) for k in range(n_st - 1)],
        "wall": [face((k, bv), (k + 1, bv)) for k in range(n_st - 1) if k != case.jet_block],
        "back": [[bv(k, 0), tv(k, 0), tv(k + 1, 0), bv(k + 1, 0)] for k in range(n_st - 1)],
        "front": [[bv(k, 1), bv(k + 1, 1), tv(k + 1, 1), tv(k, 1)] for k in range(n_st - 1)],
    }
    if case.jet_block is not None:
        k = case.jet_block
        patches["jet"] = [face((k, bv), (k + 1, bv))]
    return verts, blocks, edges, patches


def write_case(case: WallCase, case_dir) -> Path:
    """Write the OpenFOAM case of ``case`` into ``case_dir`` (emptied first) with foamlib.

    Returns
    -------
    pathlib.Path
        The case folder.
    """
    foamlib = _foam.require_foamlib()
    case_dir = new_case_dir(case_dir)
    verts, blocks, edges, patches = _vertices(case)
    side = "wedge" if case.axisymmetric else "empty"
    types = {
        "inlet": "patch",
        "outlet": "patch",
        "top": "patch",
        "wall": "wall",
        "jet": "patch",
        "front": side,
        "back": side,
    }
    bmd = foamlib.FoamFile(case_dir / "system" / "blockMeshDict")
    bmd["scale"] = 1
    bmd["vertices"] = np.asarray(verts, dtype=float)
    bmd["blocks"] = blocks
    bmd["edges"] = edges
    bmd["boundary"] = [
        (name, {"type": types[name], "faces": faces}) for name, faces in patches.items()
    ]
    bmd["mergePatchPairs"] = []

    dx_min = (case.x[-1] - case.x[0]) / max(case.n_x, 1) / 50.0
    sampled = ["wall"] + (["jet"] if case.jet is not None else [])
    surfaces = {
        "type": "surfaces",
        "libs": ["libsampling.so"],
        "writeControl": "writeTime",
        "surfaceFormat": "raw",
        "fields": ["p", "T"],
        "interpolationScheme": "cellPoint",
        "surfaces": [
            (name, {"type": "patch", "patches": [name], "interpolate": False}) for name in sampled
        ],
    }
    functions = {"wallSurface": surfaces}
    if case.sample_interval is not None:
        functions["wallHistory"] = {
            **surfaces,
            "writeControl": "adjustableRunTime",
            "writeInterval": float(case.sample_interval),
        }
    write_control_dict(
        case_dir,
        start_from="startTime",
        end_time=case.end_time,
        delta_t=0.1 * dx_min / (case.velocity + case.speed_of_sound),
        write_interval=case.end_time / case.n_writes,
        max_co=case.max_co,
        functions=functions,
    )
    solvers = {
        '"(rho|rhoU|rhoE)"': {"solver": "diagonal"},
        "U": {
            "solver": "smoothSolver",
            "smoother": "GaussSeidel",
            "nSweeps": 2,
            "tolerance": 1e-9,
            "relTol": 0.01,
        },
        "e": {
            "solver": "smoothSolver",
            "smoother": "GaussSeidel",
            "nSweeps": 2,
            "tolerance": 1e-10,
            "relTol": 0,
        },
    }
    write_solver_setup(case_dir, solvers, case.gamma, float(case.mu))

    p_bc, t_bc, u_bc = _header_fields(case)
    for name, internal, bc in (
        ("p", case.p_inf, p_bc),
        ("T", case.T_inf, t_bc),
        ("U", case.free_stream_velocity, u_bc),
    ):
        f = foamlib.FoamFieldFile(case_dir / "0" / name)
        f.dimensions = foamlib.DimensionSet(*FIELD_DIMENSIONS[name])
        f.internal_field = internal
        f.boundary_field = bc
    return case_dir


def new_case_dir(case_dir) -> Path:
    """Empty ``case_dir`` (removed if it exists) with its ``0``, ``constant``, ``system``."""
    case_dir = Path(case_dir)
    if case_dir.exists():
        shutil.rmtree(case_dir)
    for sub in ("0", "constant", "system"):
        (case_dir / sub).mkdir(parents=True)
    return case_dir


def write_control_dict(
    case_dir: Path, *, start_from, end_time, delta_t, write_interval, max_co, functions
) -> None:
    """Write ``system/controlDict`` of a rhoCentralFoam run.

    ASCII writes every ``write_interval`` s of simulated time up to ``end_time``; the
    time step starts at ``delta_t`` and adapts to the Courant number ``max_co``;
    ``functions`` are the function objects (sampling, forces, averages).
    """
    ctrl = _foam.require_foamlib().FoamFile(case_dir / "system" / "controlDict")
    ctrl["application"] = "rhoCentralFoam"
    for k, v in {
        "startFrom": start_from,
        "startTime": 0,
        "stopAt": "endTime",
        "endTime": end_time,
        "deltaT": delta_t,
        "writeControl": "adjustableRunTime",
        "writeInterval": write_interval,
        "purgeWrite": 0,
        "writeFormat": "ascii",
        "writePrecision": 8,
        "writeCompression": False,
        "timeFormat": "general",
        "timePrecision": 8,
        "runTimeModifiable": False,
        "adjustTimeStep": True,
        "maxCo": max_co,
        "maxDeltaT": 1.0,
    }.items():
        ctrl[k] = v
    ctrl["functions"] = functions


def write_solver_setup(case_dir: Path, solvers: dict, gamma: float, mu: float) -> None:
    """Write the schemes, the linear ``solvers`` and the gas (perfect, laminar) of a case."""
    FoamFile = _foam.require_foamlib().FoamFile
    write_central_schemes(case_dir)
    FoamFile(case_dir / "system" / "fvSolution")["solvers"] = solvers
    write_perfect_gas(case_dir, gamma, mu)
    FoamFile(case_dir / "constant" / "turbulenceProperties")["simulationType"] = "laminar"


def write_central_schemes(case_dir: Path) -> None:
    """Write ``system/fvSchemes`` of every rhoCentralFoam case here (Kurganov fluxes, van Leer)."""
    FoamFile = _foam.require_foamlib().FoamFile

    sch = FoamFile(case_dir / "system" / "fvSchemes")
    sch["fluxScheme"] = "Kurganov"
    sch["ddtSchemes"] = {"default": "Euler"}
    sch["gradSchemes"] = {"default": ("Gauss", "linear")}
    sch["divSchemes"] = {"default": "none", "div(tauMC)": ("Gauss", "linear")}
    sch["laplacianSchemes"] = {"default": ("Gauss", "linear", "corrected")}
    sch["interpolationSchemes"] = {
        "default": "linear",
        "reconstruct(rho)": "vanLeer",
        "reconstruct(U)": "vanLeerV",
        "reconstruct(T)": "vanLeer",
    }
    sch["snGradSchemes"] = {"default": "corrected"}


def write_perfect_gas(case_dir: Path, gamma: float, mu: float) -> None:
    """Write ``constant/thermophysicalProperties``: a calorically perfect gas of ``R_AIR``."""
    FoamFile = _foam.require_foamlib().FoamFile

    cp = gamma * R_AIR / (gamma - 1.0)
    thermo = FoamFile(case_dir / "constant" / "thermophysicalProperties")
    thermo["thermoType"] = {
        "type": "hePsiThermo",
        "mixture": "pureMixture",
        "transport": "const",
        "thermo": "hConst",
        "equationOfState": "perfectGas",
        "specie": "specie",
        "energy": "sensibleInternalEnergy",
    }
    thermo["mixture"] = {
        "specie": {"molWeight": _R_UNIVERSAL / R_AIR},
        "thermodynamics": {"Cp": cp, "Hf": 0},
        "transport": {"mu": mu, "Pr": 0.72},
    }


# ------------------------------------------------------------------ results
def result_files(root: Path, name: str, *tables: str) -> tuple[Path, ...]:
    """Return the files of the stored result of case ``name`` under ``root`` (created).

    ``<name>.json`` (the metadata), then ``<name>.<table>.csv`` for each of ``tables``.
    """
    root.mkdir(parents=True, exist_ok=True)
    return (root / f"{name}.json", *(root / f"{name}.{t}.csv" for t in tables))


def finished_meta(meta_path: Path, key: str, *files: Path) -> dict | None:
    """Return the stored metadata of a finished run with settings key ``key``, or ``None``.

    ``None`` also when ``meta_path`` or one of ``files`` (its tables) is missing.
    """
    if not (meta_path.exists() and all(f.exists() for f in files)):
        return None
    meta = json.loads(meta_path.read_text())
    return meta if meta.get("key") == key else None


def run_meta(case, **results) -> dict:
    """Metadata of a finished rhoCentralFoam run of ``case``.

    Its name, settings key, solver, OpenFOAM version and cells, then the ``results``
    (steps, CPU seconds, checks), then its settings and tags.
    """
    return {
        "name": case.name,
        "key": case.key(),
        "solver": "rhoCentralFoam",
        "openfoam_version": _foam.foam_version(),
        "n_cells": case.n_cells,
        **results,
        "settings": case.settings(),
        "tags": dict(case.tags),
    }


def _read_raw(path: Path) -> np.ndarray:
    return np.loadtxt(path, comments="#", ndmin=2)


def read_surface(case: WallCase, case_dir, patch: str = "wall") -> pd.DataFrame:
    """Wall pressure (and temperature) of the last two writes of a finished case.

    Returns
    -------
    pandas.DataFrame
        Columns ``x`` (m), ``y`` (m; the radius in an axisymmetric case), ``p`` (Pa),
        ``T`` (K), ``p_ratio`` (``p/p_inf``) and ``dp_last`` (change of ``p/p_inf``
        since the previous write: the steadiness check), sorted by ``x``.
    """
    root = Path(case_dir) / "postProcessing" / "wallSurface"
    times = sorted((d for d in root.iterdir() if d.is_dir()), key=lambda d: float(d.name))
    if not times:
        raise RuntimeError(f"No sampled surfaces under {root}; did the case run?")

    def one(tdir):
        pth = _read_raw(tdir / f"p_{patch}.raw")
        tt = _read_raw(tdir / f"T_{patch}.raw")
        return pth, tt

    p_last, t_last = one(times[-1])
    p_prev = one(times[-2])[0] if len(times) > 1 else p_last
    order = np.argsort(p_last[:, 0])
    y = p_last[:, 1]
    if case.axisymmetric:
        y = np.hypot(p_last[:, 1], p_last[:, 2])
    df = pd.DataFrame(
        {
            "x": p_last[order, 0],
            "y": y[order],
            "p": p_last[order, 3],
            "T": t_last[order, 3],
        }
    )
    df["p_ratio"] = df["p"] / case.p_inf
    df["dp_last"] = (p_last[order, 3] - p_prev[order, 3]) / case.p_inf
    return df


def read_history(case: WallCase, case_dir, patch: str = "wall") -> pd.DataFrame:
    """Wall pressure history of a case run with ``sample_interval`` (long format).

    Returns
    -------
    pandas.DataFrame
        Columns ``time`` (s), ``x`` (m), ``p`` (Pa), ``T`` (K), ``p_ratio``
        (``p/p_inf``), one row per sampled time and wall face, sorted by time then x.
    """
    root = Path(case_dir) / "postProcessing" / "wallHistory"
    if case.sample_interval is None or not root.is_dir():
        raise RuntimeError(
            f"No wall history under {root}: the case needs `sample_interval` and must have run."
        )
    frames = []
    for tdir in sorted((d for d in root.iterdir() if d.is_dir()), key=lambda d: float(d.name)):
        pf, tf = tdir / f"p_{patch}.raw", tdir / f"T_{patch}.raw"
        if not (pf.is_file() and tf.is_file()):
            continue
        pth, tt = _read_raw(pf), _read_raw(tf)
        order = np.argsort(pth[:, 0])
        frames.append(
            pd.DataFrame(
                {
                    "time": float(tdir.name),
                    "x": pth[order, 0],
                    "p": pth[order, 3],
                    "T": tt[order, 3],
                }
            )
        )
    if not frames:
        raise RuntimeError(f"No sampled {patch!r} surfaces under {root}.")
    df = pd.concat(frames, ignore_index=True)
    df["p_ratio"] = df["p"] / case.p_inf
    return df


@dataclass
class CaseResult:
    """Result of one case: wall table and metadata (cells, steps, CPU seconds, version)."""

    case: WallCase
    wall: pd.DataFrame
    meta: dict
    jet: pd.DataFrame | None = None
    history: pd.DataFrame | None = None


def run_case(case: WallCase, root, *, nice: int = 19, keep_fields: bool = False) -> CaseResult:
    """Generate, run and read one case; a case finished with the same settings is reused.

    Parameters
    ----------
    case : WallCase
    root : path-like
        Database folder; the case lives in ``root/<case.name>``, its compact result
        in ``root/<case.name>.wall.csv`` and ``root/<case.name>.json`` (written
        atomically after the run, so an interrupted run is redone, a finished one
        is not).
    nice : int, default 19
        ``nice`` increment of blockMesh and the solver.
    keep_fields : bool, default False
        Keep the OpenFOAM case folder after reading (default: delete it, the
        compact result is what the studies use).

    Returns
    -------
    CaseResult
    """
    root = Path(root)
    meta_path, wall_path, jet_path, hist_path = result_files(
        root, case.name, "wall", "jet", "history"
    )
    meta = finished_meta(meta_path, case.key(), wall_path)
    if meta is not None and (case.sample_interval is None or hist_path.exists()):
        jet = pd.read_csv(jet_path) if jet_path.exists() else None
        hist = pd.read_csv(hist_path) if hist_path.exists() else None
        return CaseResult(case, pd.read_csv(wall_path), meta, jet, hist)
    case_dir = root / case.name
    write_case(case, case_dir)
    mesh_log = _foam.run_tool(case_dir, ["blockMesh"], "log.blockMesh", nice=nice)
    log = _foam.run_tool(case_dir, ["rhoCentralFoam"], "log.rhoCentralFoam", nice=nice)
    wall = read_surface(case, case_dir)
    jet = read_surface(case, case_dir, "jet") if case.jet is not None else None
    hist = read_history(case, case_dir) if case.sample_interval is not None else None
    meta = run_meta(
        case,
        n_steps=_foam.n_time_steps(log),
        cpu_seconds=_foam.execution_time(log),
        max_abs_dp_last=float(np.max(np.abs(wall["dp_last"]))),
        blockmesh_ok="End" in mesh_log,
    )
    if jet is not None:
        atomic_to_csv(jet, jet_path)
    if hist is not None:
        atomic_to_csv(hist, hist_path)
    atomic_to_csv(wall, wall_path)
    atomic_write_json(meta_path, meta)
    if not keep_fields:
        shutil.rmtree(case_dir, ignore_errors=True)
    return CaseResult(case, wall, meta, jet, hist)


def run_cases(cases, root, executor=None, *, nice: int = 19) -> list[CaseResult]:
    """Run ``cases`` (resumable, see :func:`run_case`) through ``executor``.

    Parameters
    ----------
    cases : iterable of WallCase
    root : path-like
        Database folder.
    executor : concurrent.futures.Executor, optional
        From :func:`romkit.utils.make_executor` (default serial). Each case is one
        single-core solver run.

    Returns
    -------
    list of CaseResult
        In the order of ``cases``.
    """
    return submit_cases(run_case, cases, root, executor, nice=nice)


def submit_cases(runner, cases, root, executor=None, *, nice: int = 19) -> list:
    """Call ``runner(case, root, nice=nice)`` for every case through ``executor``.

    The one place that checks names and submits; :func:`run_cases` and
    :func:`fsji_cases.cfd._jetswitch.run_jetswitches` use it. Results are in the
    order of ``cases``.
    """
    cases = list(cases)
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ValueError("`cases` must have unique names.")
    executor = SerialExecutor() if executor is None else executor
    futures = [executor.submit(runner, c, root, nice=nice) for c in cases]
    return [f.result() for f in futures]


def data_dir() -> Path:
    """Folder of the shipped tables inside the installed package."""
    return Path(str(resources.files("fsji_cases.cfd") / "data"))

"""3-D Euler of the baseline body of revolution at incidence (rhoCentralFoam, half domain).

The mesh is a structured O-grid about the body axis over the half space ``y >= 0``
(azimuth ``phi`` from the windward bottom ray, 0, to the top ray, pi, as in
:mod:`fsji_cases.vehicle.geometry`); the pitch plane ``y = 0`` is a
``symmetryPlane``. blockMesh makes one block of a unit cube with the wanted cell
counts, and every mesh point is then mapped, in Python, onto

``x = X(a)``, ``r = r_b(x) + (R_o(x, phi) - r_b(x)) s(x, b)``, ``phi = pi c``,
``(y, z) = (r sin phi, -r cos phi)``,

so the wall points lie exactly on the surface of revolution ``r_b(x)`` (no
interpolation of a curved block face), the axial cells follow the local radius
(small at the nose, long on the cylinder) and the radial ones are geometric from a
first cell that scales with the circumferential spacing.

Nose tip. The mesh starts at ``x_tip`` (20 mm by default, 0.7 % of L): the tip is
cut by a plane whose disc of radius ``r_b(x_tip)`` (6.7 mm) is not in the mesh, and
the annulus of that plane between the body and the outer boundary is a free-stream
inflow, as in the axisymmetric cases (:func:`fsji_cases.cfd.vehicle_axisymmetric_case`).
So the axis never enters the mesh (no degenerate cells, no small core block, no
blunting that would put a subsonic pocket on the nose). What it changes: the nose
shock starts at the wall at ``x_tip`` instead of at the sharp tip (the flow forgets
the offset a few tip lengths aft), and the first 20 mm of the ogive (and the cut
disc) carry no load: their share of the panel model's C_N is below 0.3 % and of C_A
about 1 % (:func:`model_comparison` reports it as ``*_tip``).

Marching zones. The smallest cells (at the nose) would set the explicit time step
of the whole 3-m body. The body is therefore run in axial zones (default: the
ogive nose, then cylinder and flare): zone 1 runs to steady state, and its outlet
plane (where the axial Mach number must exceed 1 everywhere: checked and recorded)
is imposed, face by face, as the fixed inflow of zone 2, whose inlet faces coincide
with zone 1's outlet faces. In supersonic axial flow nothing downstream of that
plane reaches upstream, so the zoned solution is the one-domain solution; each
zone runs at its own time step.

Boundaries: slip wall, free stream (fixed) on the outer boundary, which lies
outside the nose shock on the windward side and outside the nose Mach cone on the
leeward side (half-angles relative to the axis ``beta_w - alpha + margin`` and
``mu + alpha + margin``, blended in phi), zero-gradient outflow at the base plane
(the base itself is not modelled: no base pressure, as in the panel model).
Calorically perfect air, Euler: no boundary layer, so no viscous crossflow
separation and no leeward vortices of viscous origin; the Euler result is the
inviscid part of the loads. (At high incidence the Euler crossflow itself turns
transonic, and behind its crossflow shock the leeward flow can reverse: an
inviscid, shock- and dissipation-induced vortex, not the viscous separation.)

Convergence: a ``forces`` function object writes the pressure force on the wall
every few steps. The solution settles after about one flow-through to a small
non-decaying oscillation (measured below 1 % of the force on the coarse grid), so
each zone runs ``flow_throughs`` passages, the fields are time-averaged over the
last one (``fieldAverage``: the shipped surface and the next zone's inflow are the
means), and a zone is converged when the mean force of its last passage differs
from that of the passage before by less than ``tolerance`` (the drift); the
oscillation is recorded beside it. Unconverged cases are flagged in the case
table and left out of the comparison.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.cfd import _foam
from fsji_cases.cfd._cases import (
    FIELD_DIMENSIONS,
    R_AIR,
    data_dir,
    finished_meta,
    new_case_dir,
    result_files,
    run_meta,
    settings_key,
    submit_cases,
    write_control_dict,
    write_solver_setup,
)
from fsji_cases.cfd._validation import P_INF, T_INF
from fsji_cases.vehicle import Vehicle
from fsji_cases.vehicle.aero3d import AeroModel3D
from romkit.utils import atomic_to_csv, atomic_write_bytes, atomic_write_json, check_positive

__all__ = [
    "BODY3D_ALPHAS",
    "BODY3D_TABLES",
    "Body3DCase",
    "Body3DResult",
    "body3d_cases",
    "body3d_study",
    "body3d_tables",
    "comparison_models",
    "load_body3d",
    "model_comparison",
    "rerun_body3d",
    "run_body3d",
    "run_body3d_cases",
    "sectional_normal_force",
    "slender_body_potential",
]

#: Incidences (deg) of the shipped 3-D cases, Mach 3.
BODY3D_ALPHAS = (5.0, 10.0, 20.0)
#: Stations (fractions of L) of the circumferential pressure comparison: mid-nose,
#: mid-cylinder and mid-flare.
STATIONS = (0.065, 0.5, 0.9)


def _vehicle():
    return Vehicle.baseline()


@dataclass(frozen=True)
class Body3DCase:
    """One 3-D Euler case of the baseline body at incidence (module docstring).

    Parameters
    ----------
    name : str
        Case name (unique in a database).
    mach : float
        Free-stream Mach number (> 1).
    alpha_deg : float
        Angle of attack (deg, 0 to 30): the free stream in vehicle axes is
        ``U (cos a, 0, sin a)`` (from below; the bottom ray is windward).
    n_x, n_r, n_phi : int
        Cells along the body (split over the zones by their share of the axial
        cell-size integral), radially, and over the half circumference.
    p_inf, T_inf : float
        Free stream (Pa, K); in inviscid flow p/p_inf depends only on Mach, alpha
        and gamma.
    x_tip : float, default 0.02
        Station (m) where the tip is cut (module docstring).
    zone_breaks : tuple of float, optional
        Zone boundaries (m); default the ogive-cylinder junction.
    gamma : float, default 1.4
    flow_throughs : float, default 3
        Run time of each zone in passages of its length at the free-stream speed
        (>= 2: the last passage is averaged, the one before is the drift check).
    max_co : float, default 0.5
    tolerance : float, default 0.005
        Convergence: the largest change of the mean pressure-force components
        (F_x, F_z) of each zone from its second-last to its last flow-through,
        relative to the force magnitude.
    margin_deg : float, default 8
        Outer boundary beyond the nose shock / Mach cone.
    """

    name: str
    mach: float
    alpha_deg: float
    n_x: int = 60
    n_r: int = 24
    n_phi: int = 24
    p_inf: float = P_INF
    T_inf: float = T_INF
    x_tip: float = 0.02
    zone_breaks: tuple | None = None
    gamma: float = 1.4
    flow_throughs: float = 3.0
    max_co: float = 0.5
    tolerance: float = 0.005
    margin_deg: float = 8.0
    tags: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        if not (math.isfinite(self.mach) and self.mach > 1.0):
            raise ValueError(f"`mach` must be > 1 (supersonic inflow); got {self.mach!r}.")
        if not (math.isfinite(self.alpha_deg) and 0.0 <= self.alpha_deg <= 30.0):
            raise ValueError(f"`alpha_deg` must be in [0, 30] degrees; got {self.alpha_deg!r}.")
        for name in ("n_x", "n_r", "n_phi"):
            v = getattr(self, name)
            if int(v) != v or v < 4:
                raise ValueError(f"`{name}` must be an integer >= 4; got {v!r}.")
        for name in ("p_inf", "T_inf", "flow_throughs", "max_co", "tolerance", "margin_deg"):
            check_positive(getattr(self, name), name)
        if self.flow_throughs < 2.0:
            raise ValueError(f"`flow_throughs` must be >= 2; got {self.flow_throughs!r}.")
        v = _vehicle()
        if not 0.0 < self.x_tip < 0.5 * v.nose_length:
            raise ValueError(
                f"`x_tip` must be in (0, {0.5 * v.nose_length}) m (half the nose); got "
                f"{self.x_tip!r}."
            )
        for b in self.breaks:
            if not self.x_tip < b < v.length:
                raise ValueError(f"`zone_breaks` entries must lie in (x_tip, L); got {b!r}.")
        if self.gamma <= 1.0:
            raise ValueError(f"`gamma` must be > 1; got {self.gamma!r}.")

    # -- derived --------------------------------------------------------------
    @property
    def breaks(self) -> tuple:
        """Zone boundaries (m)."""
        if self.zone_breaks is None:
            return (float(_vehicle().nose_length),)
        return tuple(sorted(float(b) for b in self.zone_breaks))

    @property
    def speed_of_sound(self) -> float:
        """Free-stream speed of sound (m/s)."""
        return math.sqrt(self.gamma * R_AIR * self.T_inf)

    @property
    def velocity(self) -> list[float]:
        """Free-stream velocity vector in vehicle axes (m/s)."""
        u = self.mach * self.speed_of_sound
        a = math.radians(self.alpha_deg)
        return [u * math.cos(a), 0.0, u * math.sin(a)]

    @property
    def n_cells(self) -> int:
        """Cells of all zones."""
        return int(sum(self.zone_cells())) * int(self.n_r) * int(self.n_phi)

    def zone_edges(self) -> list[float]:
        """Axial limits of the zones (m)."""
        return [float(self.x_tip), *self.breaks, float(_vehicle().length)]

    def _cell_size_integral(self, x):
        """``int dx / h(x)`` with the target axial cell size ``h ~ r_b(x) + r_b(x_tip)``."""
        v = _vehicle()
        xs = np.linspace(self.x_tip, v.length, 4001)
        h = v.radius(xs) + float(v.radius(self.x_tip))
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (1 / h[1:] + 1 / h[:-1]) * np.diff(xs))])
        return np.interp(x, xs, cum)

    def zone_cells(self) -> list[int]:
        """Axial cells of each zone."""
        e = self._cell_size_integral(np.asarray(self.zone_edges()))
        share = np.diff(e) / (e[-1] - e[0])
        return [max(4, int(round(self.n_x * s))) for s in share]

    def settings(self) -> dict:
        """Everything the result depends on (JSON-able)."""
        d = asdict(self)
        d.pop("tags")
        d["zone_breaks"] = list(self.breaks)
        return d

    def key(self) -> str:
        """Short hash of :meth:`settings`."""
        return settings_key(self.settings())

    # -- geometry ---------------------------------------------------------------
    def axial_points(self, zone: int) -> np.ndarray:
        """Axial point stations (m) of ``zone`` (cells follow ``h(x)``)."""
        lo, hi = self.zone_edges()[zone], self.zone_edges()[zone + 1]
        n = self.zone_cells()[zone]
        v = _vehicle()
        xs = np.linspace(lo, hi, 2001)
        e = self._cell_size_integral(xs)
        targets = np.linspace(e[0], e[-1], n + 1)
        x = np.interp(targets, e, xs)
        x[0], x[-1] = lo, hi
        del v
        return x

    def outer_radius(self, x, phi) -> np.ndarray:
        """Radius (m) of the outer boundary at stations ``x`` and azimuths ``phi``."""
        v = _vehicle()
        a = math.radians(self.alpha_deg)
        margin = math.radians(self.margin_deg)
        delta = v.nose_half_angle + a  # windward tip inclination to the stream
        # conical shock angle (Rasmussen): beta ~ delta sqrt((g+1)/2 + 1/K^2), K = M delta
        k = self.mach * delta
        beta = max(delta * math.sqrt(0.5 * (self.gamma + 1.0) + 1.0 / k**2), 1.0 / self.mach)
        t_w = math.tan(min(beta - a + margin, math.radians(70.0)))
        t_l = math.tan(min(math.asin(1.0 / self.mach) + a + margin, math.radians(70.0)))
        x = np.asarray(x, float)
        phi = np.asarray(phi, float)
        w = 0.5 * (1.0 - np.cos(phi))  # 0 windward, 1 leeward
        slope = t_w + (t_l - t_w) * w
        h0 = 2.0 * float(v.radius(self.x_tip)) + 0.01
        return v.radius(x) + h0 + (x - self.x_tip) * slope

    def radial_fraction(self, x, b) -> np.ndarray:
        """Radial point fraction ``s(x, b)`` in [0, 1]: geometric from the wall.

        The first cell is ``0.5 r_b(x) pi / n_phi`` (half the circumferential spacing
        at the wall), or uniform where that is larger than the average cell.
        """
        v = _vehicle()
        x = np.asarray(x, float)
        b = np.asarray(b, float)
        n = int(self.n_r)
        # span at the windward ray (the smaller); the same fraction all around
        span = self.outer_radius(x, 0.0) - v.radius(x)
        first = 0.5 * v.radius(x) * math.pi / self.n_phi
        f = np.clip(first / span, 1e-6, 1.0 / n)
        # solve (q - 1) / (q^n - 1) = f for the ratio q >= 1 (bisection, vectorized)
        lo, hi = np.ones_like(f), np.full_like(f, 3.0)
        for _ in range(60):
            q = 0.5 * (lo + hi)
            val = np.where(q > 1 + 1e-12, (q - 1.0) / (q**n - 1.0), 1.0 / n)
            big = val > f
            lo = np.where(big, q, lo)
            hi = np.where(big, hi, q)
        q = 0.5 * (lo + hi)
        k = b * n
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(q > 1 + 1e-9, (q**k - 1.0) / (q**n - 1.0), b)
        return np.clip(s, 0.0, 1.0)

    def map_points(self, zone: int, unit: np.ndarray) -> np.ndarray:
        """Map the unit-cube points of ``zone``'s blockMesh onto the body mesh (n, 3)."""
        v = _vehicle()
        xa = self.axial_points(zone)
        a, b, c = unit[:, 0], unit[:, 1], unit[:, 2]
        x = np.interp(a, np.linspace(0.0, 1.0, xa.size), xa)
        phi = math.pi * c
        rb = v.radius(x)
        r = rb + (self.outer_radius(x, phi) - rb) * self.radial_fraction(x, b)
        return np.column_stack([x, r * np.sin(phi), -r * np.cos(phi)])


def body3d_cases(quick: bool = False) -> list[Body3DCase]:
    """List the 3-D cases: Mach 3, alpha 5, 10, 20 deg (coarse grid), 10 and 20 deg (medium).

    Parameters
    ----------
    quick : bool, default False
        A few cells only (a smoke test of the whole chain; not results).
    """
    if quick:
        return [
            Body3DCase(f"body3d_M3_a{a:g}_quick", 3.0, a, n_x=16, n_r=8, n_phi=8)
            for a in BODY3D_ALPHAS
        ]
    coarse = [
        Body3DCase(f"body3d_M3_a{a:g}_48x20x20", 3.0, a, n_x=48, n_r=20, n_phi=20)
        for a in BODY3D_ALPHAS
    ]
    medium = [
        Body3DCase(f"body3d_M3_a{a:g}_72x30x30", 3.0, a, n_x=72, n_r=30, n_phi=30)
        for a in (10.0, 20.0)
    ]
    return coarse + medium


# ------------------------------------------------------------------ polyMesh i/o
_HEADER = """FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    location    "{loc}";
    object      {obj};
}}
"""


def _read_list_block(text: str) -> tuple[int, str]:
    """Return the length and body of the first ``N ( ... )`` list of an ascii OpenFOAM file."""
    m = re.search(r"\n(\d+)\s*\n\(", text)
    if m is None:
        raise RuntimeError("no list found in OpenFOAM file")
    start = m.end()
    end = text.rfind(")")
    return int(m.group(1)), text[start:end]


def read_points(mesh_dir: Path) -> np.ndarray:
    """Points of an ascii ``polyMesh/points`` file (n, 3)."""
    n, body = _read_list_block((mesh_dir / "points").read_text())
    vals = np.array(body.replace("(", " ").replace(")", " ").split(), dtype=float)
    return vals.reshape(n, 3)


def write_points(mesh_dir: Path, pts: np.ndarray) -> None:
    """Write ``polyMesh/points`` (ascii)."""
    lines = [_HEADER.format(cls="vectorField", loc="constant/polyMesh", obj="points")]
    lines.append(f"\n{len(pts)}\n(")
    lines.extend(f"({p[0]:.10g} {p[1]:.10g} {p[2]:.10g})" for p in pts)
    lines.append(")\n")
    (mesh_dir / "points").write_text("\n".join(lines))


def read_faces(mesh_dir: Path) -> list[np.ndarray]:
    """Faces of an ascii ``polyMesh/faces`` file (every face of this mesh is a quad)."""
    n, body = _read_list_block((mesh_dir / "faces").read_text())
    nums = np.array(re.findall(r"4\(([^)]*)\)", body)[:n])
    arr = np.array(" ".join(nums).split(), dtype=np.int64).reshape(n, 4)
    return arr


def read_boundary(mesh_dir: Path) -> dict[str, tuple[int, int]]:
    """``{patch: (startFace, nFaces)}`` of ``polyMesh/boundary``."""
    text = (mesh_dir / "boundary").read_text()
    out = {}
    for m in re.finditer(r"(\w+)\s*\{([^}]*)\}", text):
        body = m.group(2)
        s = re.search(r"startFace\s+(\d+)", body)
        n = re.search(r"nFaces\s+(\d+)", body)
        if s and n:
            out[m.group(1)] = (int(s.group(1)), int(n.group(1)))
    return out


def patch_geometry(mesh_dir: Path, patch: str) -> tuple[np.ndarray, np.ndarray]:
    """Face centres and outward area vectors of ``patch`` (quads, in patch face order)."""
    pts = read_points(mesh_dir)
    faces = read_faces(mesh_dir)
    start, n = read_boundary(mesh_dir)[patch]
    f = faces[start : start + n]
    p0, p1, p2, p3 = (pts[f[:, k]] for k in range(4))
    area = 0.5 * np.cross(p2 - p0, p3 - p1)  # outward of the domain (OpenFOAM ordering)
    centre = 0.25 * (p0 + p1 + p2 + p3)
    return centre, area


def read_owner(mesh_dir: Path) -> np.ndarray:
    """Owner cell of every face (``polyMesh/owner``, ascii)."""
    n, body = _read_list_block((mesh_dir / "owner").read_text())
    return np.array(body.split(), dtype=np.int64)[:n]


def read_internal(field_path: Path, ncomp: int) -> np.ndarray:
    """Cell values of a written ascii field file ((n,) or (n, 3))."""
    text = field_path.read_text()
    m = re.search(
        r"internalField\s+nonuniform\s+List<\w+>\s*(\d+)\s*\((.*?)\n\)\s*;", text, flags=re.S
    )
    if m is None:
        raise RuntimeError(f"no nonuniform internalField in {field_path}")
    vals = np.array(m.group(2).replace("(", " ").replace(")", " ").split(), dtype=float)
    return vals.reshape(int(m.group(1)), ncomp).squeeze()


def _patch_values(time_dir: Path, mesh_dir: Path, patch: str, name: str) -> np.ndarray:
    """Cell values next to ``patch`` (the zero-gradient face values) of field ``name``."""
    start, n = read_boundary(mesh_dir)[patch]
    own = read_owner(mesh_dir)[start : start + n]
    return read_internal(time_dir / name, 3 if name.startswith("U") else 1)[own]


# ------------------------------------------------------------------ case writing
def _fmt_list(values: np.ndarray, kind: str) -> str:
    if kind == "scalar":
        body = "\n".join(f"{v:.9g}" for v in values)
    else:
        body = "\n".join(f"({v[0]:.9g} {v[1]:.9g} {v[2]:.9g})" for v in values)
    return f"nonuniform List<{kind}> {len(values)}\n(\n{body}\n)"


def _field_text(name, dims, internal, patches: dict) -> str:
    cls = "volVectorField" if name == "U" else "volScalarField"
    lines = [_HEADER.format(cls=cls, loc="0", obj=name)]
    lines.append(f"dimensions [{' '.join(str(d) for d in dims)}];\n")
    lines.append(f"internalField uniform {internal};\n")
    lines.append("boundaryField\n{")
    for pname, entries in patches.items():
        lines.append(f"    {pname}\n    {{")
        for k, v in entries.items():
            lines.append(f"        {k} {v};")
        lines.append("    }")
    lines.append("}\n")
    return "\n".join(lines)


def _vec(v) -> str:
    return f"({v[0]:.9g} {v[1]:.9g} {v[2]:.9g})"


def _end_time(case: Body3DCase, zone: int) -> float:
    e = case.zone_edges()
    return case.flow_throughs * (e[zone + 1] - e[zone]) / (case.mach * case.speed_of_sound)


def write_zone(case: Body3DCase, zone: int, case_dir, inflow: dict | None = None) -> Path:
    """Write zone ``zone`` of ``case`` (mesh made by :func:`mesh_zone` afterwards).

    ``inflow`` (zones after the first): ``{"p": (n,), "T": (n,), "U": (n, 3)}`` on the
    inlet faces, in the inlet patch's face order.
    """
    foamlib = _foam.require_foamlib()
    case_dir = new_case_dir(case_dir)
    nx = case.zone_cells()[zone]
    bmd = foamlib.FoamFile(case_dir / "system" / "blockMeshDict")
    bmd["scale"] = 1
    bmd["vertices"] = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    bmd["blocks"] = [
        "hex",
        [0, 1, 2, 3, 4, 5, 6, 7],
        [int(nx), int(case.n_r), int(case.n_phi)],
        "simpleGrading",
        [1, 1, 1],
    ]
    bmd["edges"] = []
    bmd["boundary"] = [
        ("inlet", {"type": "patch", "faces": [[0, 4, 7, 3]]}),
        ("outlet", {"type": "patch", "faces": [[1, 2, 6, 5]]}),
        ("wall", {"type": "wall", "faces": [[0, 1, 5, 4]]}),
        ("farfield", {"type": "patch", "faces": [[3, 7, 6, 2]]}),
        # two planar patches: the windward (phi = 0) and leeward (phi = pi) half-planes
        ("symmetry_windward", {"type": "symmetryPlane", "faces": [[0, 3, 2, 1]]}),
        ("symmetry_leeward", {"type": "symmetryPlane", "faces": [[4, 5, 6, 7]]}),
    ]
    bmd["mergePatchPairs"] = []

    end = _end_time(case, zone)
    xa = case.axial_points(zone)
    r_tip = float(_vehicle().radius(xa[0]))
    dx_min = min(np.min(np.diff(xa)), r_tip * math.pi / case.n_phi) / 20.0
    u_inf = case.mach * case.speed_of_sound
    n_out = 10
    functions = {
        "wallForces": {
            "type": "forces",
            "libs": ["libforces.so"],
            "writeControl": "adjustableRunTime",
            "writeInterval": end / (n_out * case.flow_throughs * 4),
            "patches": ["wall"],
            "p": "p",
            "U": "U",
            "rho": "rho",
            "pRef": case.p_inf,
            "CofR": [float(_vehicle().x_ref_moment), 0.0, 0.0],
        },
        # time average over the last flow-through: the shipped surface and the
        # next zone's inflow (the solution keeps a small non-decaying oscillation)
        "average": {
            "type": "fieldAverage",
            "libs": ["libfieldFunctionObjects.so"],
            "timeStart": end * (1.0 - 1.0 / case.flow_throughs),
            "writeControl": "writeTime",
            "fields": [
                (name, {"mean": True, "prime2Mean": False, "base": "time"})
                for name in ("p", "T", "U")
            ],
        },
    }
    write_control_dict(
        case_dir,
        start_from="latestTime",
        end_time=end,
        delta_t=0.1 * dx_min / (u_inf + case.speed_of_sound),
        write_interval=end / 2.0,
        max_co=case.max_co,
        functions=functions,
    )
    write_solver_setup(case_dir, {'"(rho|rhoU|rhoE)"': {"solver": "diagonal"}}, case.gamma, 0.0)

    u = _vec(case.velocity)
    fixed = lambda v: {"type": "fixedValue", "value": f"uniform {v}"}  # noqa: E731
    sym = {"type": "symmetryPlane"}
    bcs = {
        "p": {"wall": {"type": "zeroGradient"}, "outlet": {"type": "zeroGradient"}},
        "T": {
            "wall": {"type": "zeroGradient"},
            "outlet": {"type": "inletOutlet", "inletValue": f"uniform {case.T_inf}"},
        },
        "U": {
            "wall": {"type": "slip"},
            "outlet": {"type": "inletOutlet", "inletValue": f"uniform {u}"},
        },
    }
    bcs["T"]["outlet"]["value"] = f"uniform {case.T_inf}"
    bcs["U"]["outlet"]["value"] = f"uniform {u}"
    for name, val in (("p", case.p_inf), ("T", case.T_inf), ("U", u)):
        bcs[name]["farfield"] = fixed(val)
        bcs[name]["symmetry_windward"] = sym
        bcs[name]["symmetry_leeward"] = sym
        if inflow is None:
            bcs[name]["inlet"] = fixed(val)
        else:
            kind = "vector" if name == "U" else "scalar"
            bcs[name]["inlet"] = {"type": "fixedValue", "value": _fmt_list(inflow[name], kind)}
    internal = {"p": case.p_inf, "T": case.T_inf, "U": u}
    for name, dims in FIELD_DIMENSIONS.items():
        (case_dir / "0" / name).write_text(_field_text(name, dims, internal[name], bcs[name]))
    return case_dir


def mesh_zone(case: Body3DCase, zone: int, case_dir, *, nice: int = 19) -> str:
    """Run blockMesh on the unit cube and map its points onto the body mesh."""
    log = _foam.run_tool(case_dir, ["blockMesh"], "log.blockMesh", nice=nice)
    mesh_dir = Path(case_dir) / "constant" / "polyMesh"
    unit = read_points(mesh_dir)
    write_points(mesh_dir, case.map_points(zone, unit))
    return log


# ------------------------------------------------------------------ reading
def read_force_history(case_dir) -> pd.DataFrame:
    """Pressure force (N) and moment (N m about the reference) on the wall vs time."""
    root = Path(case_dir) / "postProcessing" / "wallForces"
    frames = []
    for kind in ("force", "moment"):
        files = sorted(root.glob(f"*/{kind}.dat"), key=lambda p: float(p.parent.name))
        rows = []
        for f in files:
            for line in f.read_text().splitlines():
                if not line.strip() or line.lstrip().startswith("#"):
                    continue
                vals = line.replace("(", " ").replace(")", " ").split()
                rows.append([float(v) for v in vals[:4]])  # time, total x y z
        d = pd.DataFrame(
            rows,
            columns=["time", f"{kind[0].upper()}x", f"{kind[0].upper()}y", f"{kind[0].upper()}z"],
        )
        frames.append(d.drop_duplicates("time", keep="last").set_index("time"))
    if not frames[0].size:
        raise RuntimeError(f"No force history under {root}; did the zone run?")
    return frames[0].join(frames[1], how="inner").reset_index()


def _convergence(hist: pd.DataFrame, end: float, flow_throughs: float) -> dict:
    """Drift and oscillation of the wall force over the last two flow-throughs.

    ``drift``: largest change of the mean of (F_x, F_z) from the second-last to the
    last flow-through, relative to the magnitude of the last mean; ``oscillation``:
    largest (max - min) of a component over the last flow-through, same scale.
    """
    t = hist["time"].to_numpy()
    ft = end / flow_throughs
    last = hist[t > end - ft]
    prev = hist[(t > end - 2 * ft) & (t <= end - ft)]
    cols = ["Fx", "Fz"]
    m1, m0 = last[cols].mean().to_numpy(), prev[cols].mean().to_numpy()
    scale = max(float(np.linalg.norm(m1)), 1e-300)
    osc = (last[cols].max() - last[cols].min()).to_numpy()
    return {
        "force_drift": float(np.max(np.abs(m1 - m0)) / scale),
        "force_oscillation": float(np.max(osc) / scale),
    }


def _latest_time_dir(case_dir: Path) -> Path:
    times = [d for d in case_dir.iterdir() if d.is_dir() and re.fullmatch(r"[0-9.eE+-]+", d.name)]
    times = [d for d in times if float(d.name) > 0]
    if not times:
        raise RuntimeError(f"No written time in {case_dir}; did the zone run?")
    return max(times, key=lambda d: float(d.name))


@dataclass
class Body3DResult:
    """A finished 3-D case: wall faces, force history per zone, metadata."""

    case: Body3DCase
    wall: pd.DataFrame
    history: pd.DataFrame
    meta: dict


def _run_zone(case, zone, zdir, inflow, nice):
    write_zone(case, zone, zdir, inflow)
    mesh_log = mesh_zone(case, zone, zdir, nice=nice)
    if "End" not in mesh_log:
        raise RuntimeError(f"blockMesh failed in {zdir}")
    log = _foam.run_tool(zdir, ["rhoCentralFoam"], "log.rhoCentralFoam", nice=nice)
    mesh_dir = zdir / "constant" / "polyMesh"
    tdir = _latest_time_dir(zdir)
    cen, area = patch_geometry(mesh_dir, "wall")
    p = _patch_values(tdir, mesh_dir, "wall", "pMean")
    # the write before the last (half the run): steadiness of the surface
    prev = sorted(
        (d for d in zdir.iterdir() if d.is_dir() and re.fullmatch(r"[0-9.eE+-]+", d.name)),
        key=lambda d: float(d.name),
    )
    wall = pd.DataFrame(
        {
            "zone": zone,
            "x": cen[:, 0],
            "y": cen[:, 1],
            "z": cen[:, 2],
            "Ax": area[:, 0],
            "Ay": area[:, 1],
            "Az": area[:, 2],
            "p_ratio": p / case.p_inf,
        }
    )
    hist = read_force_history(zdir)
    hist.insert(0, "zone", zone)
    end = _end_time(case, zone)
    # outlet plane: state for the next zone and the axial Mach number check
    ocen, _ = patch_geometry(mesh_dir, "outlet")
    out = {k: _patch_values(tdir, mesh_dir, "outlet", f"{k}Mean") for k in ("p", "T", "U")}
    a_out = np.sqrt(case.gamma * R_AIR * out["T"])
    zmeta = {
        "zone": zone,
        "x0": case.zone_edges()[zone],
        "x1": case.zone_edges()[zone + 1],
        "n_cells": int(case.zone_cells()[zone] * case.n_r * case.n_phi),
        "n_steps": _foam.n_time_steps(log),
        "cpu_seconds": _foam.execution_time(log),
        "end_time": end,
        **_convergence(hist, end, case.flow_throughs),
        "min_axial_mach_outlet": float(np.min(out["U"][:, 0] / a_out)),
        "max_p_ratio_wall": float(np.max(p / case.p_inf)),
        "written_times": [d.name for d in prev],
    }
    return wall, hist, zmeta, (ocen, out)


def run_body3d(case: Body3DCase, root, *, nice: int = 19, keep_fields: bool = False):
    """Generate, run (zone by zone) and read one 3-D case; resumable.

    A finished zone leaves ``root/<name>.zone<k>.pkl`` (its wall, force history,
    metadata and outlet state, written atomically), so an interrupted case restarts
    at the first unfinished zone; a finished case (``<name>.json`` with the same
    settings key) is read back without running.

    Returns
    -------
    Body3DResult
    """
    root = Path(root)
    meta_path, wall_path, hist_path = result_files(root, case.name, "wall", "history")
    meta = finished_meta(meta_path, case.key(), wall_path, hist_path)
    if meta is not None:
        return Body3DResult(case, pd.read_csv(wall_path), pd.read_csv(hist_path), meta)
    walls, hists, zmetas = [], [], []
    inflow_state = None
    for zone in range(len(case.zone_edges()) - 1):
        zpath = root / f"{case.name}.zone{zone}.pkl"
        done = None
        if zpath.exists():
            done = pd.read_pickle(zpath)
            if done.get("key") != case.key():
                done = None
        if done is None:
            zdir = root / f"{case.name}_zone{zone}"
            inflow = None
            if inflow_state is not None:
                inflow = _match_inflow(case, zone, zdir, inflow_state, nice)
            wall, hist, zmeta, inflow_next = _run_zone(case, zone, zdir, inflow, nice)
            done = {
                "key": case.key(),
                "wall": wall,
                "hist": hist,
                "meta": zmeta,
                "outlet": inflow_next,
            }
            _atomic_pickle(done, zpath)
            if not keep_fields:
                shutil.rmtree(zdir, ignore_errors=True)
        walls.append(done["wall"])
        hists.append(done["hist"])
        zmetas.append(done["meta"])
        inflow_state = done["outlet"]
    wall = pd.concat(walls, ignore_index=True)
    hist = pd.concat(hists, ignore_index=True)
    conv = max(z["force_drift"] for z in zmetas)
    supersonic = all(z["min_axial_mach_outlet"] > 1.0 for z in zmetas[:-1])
    meta = run_meta(
        case,
        n_steps=int(sum(z["n_steps"] for z in zmetas)),
        cpu_seconds=float(sum(z["cpu_seconds"] for z in zmetas)),
        force_drift=conv,
        force_oscillation=max(z["force_oscillation"] for z in zmetas),
        zone_outlets_supersonic=bool(supersonic),
        converged=bool(conv < case.tolerance and supersonic),
        zones=zmetas,
    )
    atomic_to_csv(wall, wall_path)
    atomic_to_csv(hist, hist_path)
    atomic_write_json(meta_path, meta)
    return Body3DResult(case, wall, hist, meta)


def _atomic_pickle(obj, path: Path) -> None:
    import pickle

    atomic_write_bytes(path, pickle.dumps(obj))


def _match_inflow(case, zone, zdir, inflow_state, nice):
    """Previous zone's outlet state on this zone's inlet faces (coincident faces)."""
    from scipy.spatial import cKDTree

    # the mesh is needed for the inlet face order: write and mesh once with free stream
    write_zone(case, zone, zdir)
    mesh_zone(case, zone, zdir, nice=nice)
    icen, _ = patch_geometry(zdir / "constant" / "polyMesh", "inlet")
    ocen, out = inflow_state
    dist, idx = cKDTree(ocen[:, 1:]).query(icen[:, 1:])
    scale = float(np.min(np.linalg.norm(icen[:, 1:], axis=1)))
    if len(icen) != len(ocen) or np.max(dist) > 1e-3 * scale or len(set(idx)) != len(idx):
        raise RuntimeError("zone inlet faces do not coincide with the previous zone's outlet")
    return {k: v[idx] for k, v in out.items()}


def run_body3d_cases(cases, root, executor=None, *, nice: int = 19) -> list[Body3DResult]:
    """Run ``cases`` (resumable, :func:`run_body3d`) through ``executor`` (one core each)."""
    return submit_cases(run_body3d, cases, root, executor, nice=nice)


# ------------------------------------------------------------------ tables
def _coefficients(wall: pd.DataFrame, case: Body3DCase) -> dict:
    """C_N, C_A, C_m of the whole body (both halves) from the wall faces (S_ref, L, x_ref)."""
    v = _vehicle()
    q = 0.5 * case.gamma * case.mach**2  # q / p_inf
    dp = wall["p_ratio"].to_numpy() - 1.0
    # force on the body = - dp A_out_of_body; the faces' area vectors point out of the
    # fluid domain, i.e. into the body, so the force on the body is + dp A
    fx = np.sum(dp * wall["Ax"].to_numpy())
    fz = np.sum(dp * wall["Az"].to_numpy())
    xr = wall["x"].to_numpy() - v.x_ref_moment
    my = np.sum(dp * (wall["z"].to_numpy() * wall["Ax"].to_numpy() - xr * wall["Az"].to_numpy()))
    s, ell = v.s_ref, v.length
    return {
        "CN": 2.0 * fz / (q * s),
        "CA": 2.0 * fx / (q * s),
        "Cm": 2.0 * my / (q * s * ell),
    }


def _phi(wall: pd.DataFrame) -> np.ndarray:
    return np.arctan2(wall["y"].to_numpy(), -wall["z"].to_numpy())


#: Force-history rows kept per zone in the shipped table (the convergence check of
#: the case table uses every written row).
HISTORY_ROWS = 200


def _thin(df: pd.DataFrame, n: int) -> pd.DataFrame:
    """Every k-th row of ``df`` (at most about ``n``), always with the last."""
    k = max(1, int(math.ceil(len(df) / n)))
    idx = sorted(set(range(0, len(df), k)) | {len(df) - 1})
    return df.iloc[idx]


def body3d_tables(results) -> dict[str, pd.DataFrame]:
    """Compact shipped tables of finished 3-D cases.

    ``body3d_cases`` (one row per case: grid, steps, CPU seconds, convergence,
    C_N, C_A, C_m); ``body3d_surface`` (every wall face: x, phi, p/p_inf, area
    vector, for the station and sectional comparisons); ``body3d_history``
    (pressure-force history of each zone, the convergence monitor, thinned to
    about :data:`HISTORY_ROWS` rows per zone).
    """
    rows, surf, hist = [], [], []
    for r in results:
        c, m = r.case, r.meta
        row = {
            "name": c.name,
            "mach": c.mach,
            "alpha_deg": c.alpha_deg,
            "n_x": c.n_x,
            "n_r": c.n_r,
            "n_phi": c.n_phi,
            "n_cells": m["n_cells"],
            "n_steps": m["n_steps"],
            "cpu_seconds": m["cpu_seconds"],
            "force_drift": m["force_drift"],
            "force_oscillation": m["force_oscillation"],
            "zone_outlets_supersonic": m["zone_outlets_supersonic"],
            "min_axial_mach_zone_outlet": min(z["min_axial_mach_outlet"] for z in m["zones"][:-1])
            if len(m["zones"]) > 1
            else float("nan"),
            "converged": m["converged"],
            "x_tip": c.x_tip,
            "solver": m["solver"],
            "openfoam_version": m["openfoam_version"],
            "settings": json.dumps(m["settings"], sort_keys=True, default=repr),
        }
        row.update(_coefficients(r.wall, c))
        rows.append(row)
        w = r.wall.copy()
        w.insert(0, "case", c.name)
        w.insert(1, "alpha_deg", c.alpha_deg)
        w["phi_deg"] = np.degrees(_phi(w))
        surf.append(w)
        h = pd.concat([_thin(g, HISTORY_ROWS) for _, g in r.history.groupby("zone")])
        h.insert(0, "case", c.name)
        hist.append(h)
    return {
        "body3d_cases": pd.DataFrame(rows),
        "body3d_surface": pd.concat(surf, ignore_index=True),
        "body3d_history": pd.concat(hist, ignore_index=True),
    }


# ------------------------------------------------------------------ model comparison
def sectional_normal_force(surface: pd.DataFrame, mach: float, gamma: float = 1.4, x0=0.02):
    """Sectional normal force ``dC_N/d(x/L)`` of one case's wall faces (both halves).

    Faces are grouped by their axial cell (equal x of the centre), the first cell
    starting at ``x0`` (the case's ``x_tip``); returns a frame of ``x`` (m),
    ``dCN_dxi`` and the running integral ``CN_cum`` (C_N of the body ahead of the
    ring's aft edge).
    """
    v = _vehicle()
    q = 0.5 * gamma * mach**2
    d = surface.assign(fz=(surface["p_ratio"] - 1.0) * surface["Az"])
    d = d.assign(xk=d["x"].round(6))
    g = d.groupby("xk", sort=True)["fz"].sum()
    x = g.index.to_numpy()
    cn = 2.0 * g.to_numpy() / (q * v.s_ref)
    return pd.DataFrame(
        {"x": x, "dCN_dxi": cn / _ring_widths(x, v.length, x0), "CN_cum": np.cumsum(cn)}
    )


def _ring_widths(x, length, x0) -> np.ndarray:
    """Widths (fractions of L) of rings whose centres ``x`` are the midpoints of their edges.

    Both meshes place a ring centre halfway between its edges (the CFD wall face
    centre is the mean of its corners; the panel mesh's centroid ring is the
    mid-ring), so the edges follow from the first, ``x0``: ``e_{i+1} = 2 x_i - e_i``.
    """
    x = np.asarray(x, float)
    edges = np.empty(x.size + 1)
    edges[0] = x0
    for i, xi in enumerate(x):
        edges[i + 1] = 2.0 * xi - edges[i]
    w = np.diff(edges)
    if np.any(w <= 0):
        raise ValueError("ring centres are not the midpoints of increasing edges")
    return w / length


def slender_body_potential(alpha, x0: float = 0.0) -> dict:
    """Potential (inviscid) part of Jorgensen's body-alone C_N and C_m of the baseline body.

    ``C_N = (A_b / S_ref) sin(2a) cos(a/2)`` and ``C_m = ((V - A_b (L - x_m)) /
    (S_ref L)) sin(2a) cos(a/2)`` (nose up > 0 about ``x_m`` = the moment
    reference): the slender-body-theory terms of Jorgensen's method (L. H.
    Jorgensen, NASA TR R-474, 1977, Eqs. 1-2), without its viscous crossflow term.
    ``A_b`` is the base area, ``V`` the volume aft of ``x0`` (the cut tip; the
    cut disc's area is removed from ``A_b``).
    """
    v = _vehicle()
    a = np.asarray(alpha, float)
    xs = np.linspace(x0, v.length, 20001)
    area = math.pi * v.radius(xs) ** 2
    vol = float(np.sum(0.5 * (area[1:] + area[:-1]) * np.diff(xs)))
    a_b = float(area[-1] - area[0])
    k = np.sin(2 * a) * np.cos(0.5 * a)
    x_m = float(v.x_ref_moment)
    # the cut tip moves the integration start: M = (x_m - x) A |_x0^L + V
    arm = vol - area[-1] * (v.length - x_m) + area[0] * (x0 - x_m)
    return {
        "CN": a_b / v.s_ref * k,
        "Cm": arm / (v.s_ref * v.length) * k,
    }


def model_comparison(surface, cases, models, stations=STATIONS) -> dict[str, pd.DataFrame]:
    """Circumferential pressure, sectional normal force and C_N, C_A, C_m: CFD vs models.

    Parameters
    ----------
    surface, cases : pandas.DataFrame
        ``body3d_surface`` and ``body3d_cases`` (shipped or rebuilt); only cases
        flagged ``converged`` are compared.
    models : dict
        ``{label: AeroModel3D}``; each is evaluated at the cases' Mach, incidence,
        ``p_inf``, ``T_inf`` (``loads_at``) with its own panel mesh.
    stations : sequence of float
        Stations as fractions of L for the circumferential comparison.

    Returns
    -------
    dict
        ``body3d_stations`` (per case, station, CFD face ring: phi, Cp_cfd and
        each model's Cp interpolated in phi from its panel ring nearest the
        station), ``body3d_sections`` (dC_N/d(x/L) of CFD and models), and
        ``body3d_loads`` (C_N, C_A, C_m of CFD and models, with each model's share
        of the cut tip ``x < x_tip`` and the relative differences, and the
        slender-body potential C_N, C_m of :func:`slender_body_potential` for the
        body aft of the cut).
    """
    v = _vehicle()
    st_rows, sec_rows, load_rows = [], [], []
    for _, c in cases[cases["converged"].astype(bool)].iterrows():
        s = surface[surface["case"] == c["name"]]
        settings = json.loads(c["settings"])
        mach, gamma = float(c["mach"]), float(settings["gamma"])
        p_inf, t_inf = float(settings["p_inf"]), float(settings["T_inf"])
        alpha = math.radians(float(c["alpha_deg"]))
        q = 0.5 * gamma * mach**2
        x_tip = float(c["x_tip"])
        cfd_sec = sectional_normal_force(s, mach, gamma, x0=float(c["x_tip"]))
        lrow = {"case": c["name"], "alpha_deg": c["alpha_deg"], "n_cells": c["n_cells"]}
        for k in ("CN", "CA", "Cm"):
            lrow[f"{k}_cfd"] = float(c[k])
        sbt = slender_body_potential(alpha, x_tip)
        lrow["CN_slender_body"], lrow["Cm_slender_body"] = float(sbt["CN"]), float(sbt["Cm"])
        model_out = {}
        for label, model in models.items():
            ld = model.loads_at(mach, p_inf, t_inf, alpha, gamma=gamma)
            mesh = model.mesh_
            body = mesh.component == "body"
            cp = (ld.panel_pressure - p_inf) / (q * p_inf)
            model_out[label] = (mesh, body, cp)
            for k in ("CN", "CA", "Cm"):
                lrow[f"{k}_{label}"] = float(ld.coefficients[k])
            # the model's share of the cut tip (x < x_tip), panel pressures integrated
            f = -(ld.panel_pressure - p_inf)[:, None] * mesh.areas[:, None] * mesh.normals
            tip = body & (mesh.x < x_tip)
            lrow[f"CN_tip_{label}"] = float(f[tip, 2].sum() / (q * p_inf * v.s_ref))
            lrow[f"CA_tip_{label}"] = float(f[tip, 0].sum() / (q * p_inf * v.s_ref))
            # sectional normal force of the panel pressures (rings of equal x from 0)
            xs = np.unique(mesh.x[body])
            fz = np.array([f[body & (mesh.x == xv), 2].sum() for xv in xs]) / (q * p_inf * v.s_ref)
            dxi = _ring_widths(xs, v.length, 0.0)
            for xv, val, cum in zip(xs, fz / dxi, np.cumsum(fz), strict=True):
                sec_rows.append(
                    {
                        "case": c["name"],
                        "alpha_deg": c["alpha_deg"],
                        "source": label,
                        "x": float(xv),
                        "dCN_dxi": float(val),
                        "CN_cum": float(cum),
                    }
                )
        for k in ("CN", "CA", "Cm"):
            for label in models:
                lrow[f"{k}_rel_{label}"] = (lrow[f"{k}_{label}"] - lrow[f"{k}_cfd"]) / abs(
                    lrow[f"{k}_cfd"]
                )
        load_rows.append(lrow)
        for _, srow in cfd_sec.iterrows():
            sec_rows.append(
                {
                    "case": c["name"],
                    "alpha_deg": c["alpha_deg"],
                    "source": "cfd",
                    "x": float(srow["x"]),
                    "dCN_dxi": float(srow["dCN_dxi"]),
                    "CN_cum": float(srow["CN_cum"]),
                }
            )
        # stations: the CFD face ring nearest each station
        xk = np.unique(s["x"].round(6))
        phi_cfd = np.radians(s["phi_deg"].to_numpy())
        for frac in stations:
            xt = frac * v.length
            xr = xk[np.argmin(np.abs(xk - xt))]
            ring = s[np.isclose(s["x"].round(6), xr)]
            ph = np.radians(ring["phi_deg"].to_numpy())
            order = np.argsort(ph)
            row = pd.DataFrame(
                {
                    "case": c["name"],
                    "alpha_deg": c["alpha_deg"],
                    "station": frac,
                    "x": float(xr),
                    "phi_deg": np.degrees(ph[order]),
                    "cp_cfd": (ring["p_ratio"].to_numpy()[order] - 1.0) / q,
                }
            )
            for label, (mesh, body, cp) in model_out.items():
                xm = np.unique(mesh.x[body])
                xn = xm[np.argmin(np.abs(xm - xr))]
                sel = body & (mesh.x == xn)
                pm = np.mod(mesh.phi[sel], 2 * math.pi)
                pm = np.where(pm > math.pi, 2 * math.pi - pm, pm)  # mirror: symmetric in pitch
                o = np.argsort(pm)
                row[f"cp_{label}"] = np.interp(ph[order], pm[o], cp[sel][o])
                row[f"x_{label}"] = float(xn)
            st_rows.append(row)
        del phi_cfd
    return {
        "body3d_stations": pd.concat(st_rows, ignore_index=True) if st_rows else pd.DataFrame(),
        "body3d_sections": pd.DataFrame(sec_rows),
        "body3d_loads": pd.DataFrame(load_rows),
    }


# ------------------------------------------------------------------ shipped data, study
#: Shipped tables of the 3-D cases (``fsji_cases/cfd/data/<name>.csv.gz``).
BODY3D_TABLES = ("body3d_cases", "body3d_surface", "body3d_history")


def load_body3d(folder=None) -> dict[str, pd.DataFrame]:
    """Read the shipped 3-D tables (or those in ``folder``).

    Raises
    ------
    FileNotFoundError
        If a table is missing.
    """
    folder = data_dir() if folder is None else Path(folder)
    out = {}
    for name in BODY3D_TABLES:
        path = folder / f"{name}.csv.gz"
        if not path.exists():
            raise FileNotFoundError(f"CFD table {name!r} not found at {path}.")
        out[name] = pd.read_csv(path)
    return out


def comparison_models() -> dict:
    """Return the panel models the 3-D Euler is compared with, by label.

    ``model``: :class:`~fsji_cases.vehicle.AeroModel3D` at its defaults (the
    stand-in truth of the studies); ``model_inviscid``: the same with the
    viscous-crossflow term switched off (``crossflow=False``: the model's inviscid
    part, what Euler can check); ``linear_slender``: the linear slender-body incidence
    treatment, inviscid; ``tangent_wedge`` / ``tangent_cone``: the two windward
    kernels with every body panel at its local inclination (``incidence=
    "local-inclination"``, the treatment of the 2-D model and the stand-in's former
    default), inviscid.
    """
    v = Vehicle.baseline()
    local = dict(incidence="local-inclination", crossflow=False)
    return {
        "model": AeroModel3D(v),
        "model_inviscid": AeroModel3D(v, crossflow=False),
        "linear_slender": AeroModel3D(v, incidence="slender-body", crossflow=False),
        "tangent_wedge": AeroModel3D(v, windward="shock-expansion", **local),
        "tangent_cone": AeroModel3D(v, windward="tangent-cone", **local),
    }


def body3d_study(raw=None, models=None) -> dict[str, pd.DataFrame]:
    """Study tables of the 3-D cases: case table, stations, sections, loads, history.

    Parameters
    ----------
    raw : dict, optional
        :func:`body3d_tables` output (default the shipped tables, :func:`load_body3d`).
    models : dict, optional
        ``{label: AeroModel3D}`` (default :func:`comparison_models`): the current
        model is evaluated each time, against the fixed CFD data.

    Returns
    -------
    dict
        ``cfd_body3d_cases``, ``cfd_body3d_stations``, ``cfd_body3d_sections``,
        ``cfd_body3d_loads`` (:func:`model_comparison`), ``cfd_body3d_grid`` (the
        cases of one incidence on more than one grid: C_N, C_A, C_m per grid and
        the relative change coarse -> finest) and ``cfd_body3d_history``.
    """
    raw = load_body3d() if raw is None else raw
    models = comparison_models() if models is None else models
    comp = model_comparison(raw["body3d_surface"], raw["body3d_cases"], models)
    cases = raw["body3d_cases"]
    grid_rows = []
    for alpha, g in cases[cases["converged"].astype(bool)].groupby("alpha_deg"):
        if len(g) < 2:
            continue
        g = g.sort_values("n_cells")
        fine = g.iloc[-1]
        for _, r in g.iterrows():
            row = {"alpha_deg": alpha, "name": r["name"], "n_cells": int(r["n_cells"])}
            for k in ("CN", "CA", "Cm"):
                row[k] = float(r[k])
                row[f"{k}_rel_to_finest"] = (float(r[k]) - float(fine[k])) / abs(float(fine[k]))
            grid_rows.append(row)
    return {
        "cfd_body3d_cases": cases,
        "cfd_body3d_stations": comp["body3d_stations"],
        "cfd_body3d_sections": comp["body3d_sections"],
        "cfd_body3d_loads": comp["body3d_loads"],
        "cfd_body3d_grid": pd.DataFrame(grid_rows),
        "cfd_body3d_history": raw["body3d_history"],
    }


def rerun_body3d(root, executor=None, *, quick: bool = False) -> dict[str, pd.DataFrame]:
    """Run (or reuse) the cases of :func:`body3d_cases` under ``root``; their tables."""
    return body3d_tables(run_body3d_cases(body3d_cases(quick), root, executor))

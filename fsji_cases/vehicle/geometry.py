"""Vehicle geometry: the finless baseline and the finned configuration, and panel meshes.

Conventions (the vehicle interface contract, shared by every ``fsji_cases.vehicle``
module; model choices in docs/reproduction.md, section "Vehicle"): SI units;
body station ``x`` from the nose tip aft; body axes ``(x aft, y, z up)`` where
"up" is the lift direction at positive angle of attack; the azimuth ``phi`` of a
body panel is measured from the *bottom* ray (``phi = 0`` is the windward ray at
alpha > 0, point ``(x, r sin phi, -r cos phi)``), ``phi = pi`` is the top ray.

Dissertation Table 3.1 fixes L = 3 m, D = 0.13 m at mid-length, S_ref = 0.39 m^2
(= L x D, a planform area), moment reference 1.5 m, 85 kg uniform. Everything the
dissertation does not give is chosen in :data:`DESIGN` (the one documented
place), tuned so that the baseline's static margin is about 7 % at Mach 3,
21.3 km by the shock-expansion model (see ``tests/fsji_cases/test_vehicle_aero.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from romkit.utils import check_positive

__all__ = ["DESIGN", "FinSet", "Nozzle", "PanelMesh", "Vehicle"]

#: Dimensions the dissertation leaves open, chosen here and only here.
#:
#: - ``nose_length``: tangent-ogive nose, 3 calibers (0.39 m); tip half-angle 18.9 deg.
#: - ``flare_start`` / ``base_diameter``: conical flare over the aft 20 % (2.40 m to
#:   the base); the base diameter (0.2439 m, flare half-angle 5.4 deg) was solved
#:   (brentq) for a 7.0 % static margin at Mach 3, 21.3 km, alpha -> 0 with the
#:   default shock-expansion model on the default 60 x 16 mesh (7.02 % on 30 x 8,
#:   6.99 % on 120 x 32).
#: - ``nozzle_exit_diameter``: 20 mm sonic nozzles (Table 7.1's 5 kN peak force needs
#:   p0 ~ 12.5 MPa vacuum-thrust equivalent; JI pressure ratios 500-3000 at 15 km).
#: - ``divert_azimuth``: divert nozzles 30 deg either side of the bottom ray,
#:   exhausting along -z (body z axis) but off the centerline (roll moment).
#: - finned vehicle: same ogive-cylinder without flare; cruciform (+) canards and tail
#:   fins (trapezoidal flat plates); the tail-fin span (0.152 m) was solved for a
#:   static margin of 7 % as well, at the same condition.
DESIGN = MappingProxyType(
    {
        "length": 3.0,
        "diameter": 0.13,
        "mass": 85.0,
        "x_ref_moment": 1.5,
        "s_ref": 0.39,
        "nose_length": 0.39,
        "flare_start": 2.40,
        "base_diameter": 0.2439,
        "nozzle_exit_diameter": 0.020,
        "attitude_x_fraction": 0.25,
        "divert_x_fraction": 0.50,
        "divert_azimuth_deg": 30.0,
        # finned configuration (flat-plate fins measured from the body surface)
        "canard_x_le": 0.55,
        "canard_root_chord": 0.10,
        "canard_tip_chord": 0.05,
        "canard_span": 0.06,
        "tail_x_le": 2.70,
        "tail_root_chord": 0.28,
        "tail_tip_chord": 0.14,
        "tail_span": 0.152,
    }
)


class _FrozenDict(dict):
    """A read-only, hashable, picklable dict (MappingProxyType does not pickle)."""

    def _readonly(self, *args, **kwargs):
        raise TypeError("this mapping is read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _readonly

    def __hash__(self):
        return hash(tuple(sorted(self.items())))

    def __reduce__(self):
        return (_FrozenDict, (dict(self),))


@dataclass(frozen=True)
class Nozzle:
    """A reaction-control nozzle on the body surface.

    Parameters
    ----------
    name : str
    x : float
        Body station of the exit centre (m from the nose tip).
    phi : float
        Azimuth of the exit (rad; 0 = bottom / windward ray).
    direction : tuple of float
        Unit vector of the *exhaust* in body axes (x aft, y, z up). The thrust
        on the vehicle acts along ``-direction`` (:attr:`thrust_direction`).
    exit_diameter : float
        Exit diameter ``b_e`` (m).
    radius : float
        Body radius at ``x`` (m), to place the exit on the surface.
    """

    name: str
    x: float
    phi: float
    direction: tuple
    exit_diameter: float
    radius: float

    @property
    def side(self) -> str:
        """'bottom' (windward at alpha > 0) or 'top' by the sign of the exhaust z."""
        return "bottom" if self.direction[2] < 0 else "top"

    @property
    def azimuth(self) -> float:
        """Alias of :attr:`phi` (rad)."""
        return self.phi

    @property
    def exit_area(self) -> float:
        """Exit area (m^2)."""
        return math.pi * self.exit_diameter**2 / 4.0

    @property
    def position(self) -> np.ndarray:
        """Exit centre in body axes (m)."""
        return np.array(
            [self.x, self.radius * math.sin(self.phi), -self.radius * math.cos(self.phi)]
        )

    @property
    def thrust_direction(self) -> np.ndarray:
        """Unit vector of the ideal jet force on the vehicle (``-direction``)."""
        return -np.asarray(self.direction, dtype=float)


@dataclass(frozen=True)
class FinSet:
    """A cruciform (+) set of four trapezoidal flat-plate fins.

    The fins stand at azimuths 0, 90, 180, 270 deg; only the horizontal pair
    (90/270 deg) carries pitch loads. Dimensions in m; ``x_le`` is the root
    leading edge station, ``span`` the exposed semi-span from the body surface.
    """

    name: str
    x_le: float
    root_chord: float
    tip_chord: float
    span: float


@dataclass(frozen=True)
class PanelMesh:
    """Surface panels (quadrilaterals) of a vehicle.

    Attributes
    ----------
    centroids : ndarray (n, 3)
        Panel centroids in body axes (x aft, y, z up), m.
    normals : ndarray (n, 3)
        Outward unit normals.
    areas : ndarray (n,)
        Panel areas, m^2: flat-chord areas of the body sectors (a factor
        ``sin(h)/h``, ``h = pi/n_phi``, below the curved area), so that
        ``sum(areas * normals)`` over a sector is exact.
    x : ndarray (n,)
        Body station of the centroid.
    phi : ndarray (n,)
        Azimuth of the centroid, 0 = bottom (windward at alpha > 0) ray.
    component : ndarray (n,) of str
        "body", "canard" or "tail".
    n_x, n_phi : int
        Body grid size (body panels are ``n_x * n_phi``, stored x-major).
    """

    centroids: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    x: np.ndarray
    phi: np.ndarray
    component: np.ndarray
    n_x: int
    n_phi: int

    @property
    def n_panels(self) -> int:
        """Number of panels."""
        return int(self.areas.shape[0])

    def modal(self, modes, length: float | None = None):
        """Mode-shape displacement and slope at the panel centroids.

        Parameters
        ----------
        modes : Modes
            From :meth:`BeamStructure.modes`.
        length : float, optional
            Clip stations to [0, length] (default: the last beam node).

        Returns
        -------
        phi, dphi : ndarray (n, k)
            ``w_panel = phi @ eta`` (m, up) and slope ``dw/dx = dphi @ eta`` (Eq. 2.1).
        """
        top = float(modes.x_nodes[-1]) if length is None else float(length)
        return modes.at(np.clip(self.x, 0.0, top))


@dataclass(frozen=True)
class Vehicle:
    """Slender axisymmetric high-speed vehicle (dissertation Table 3.1, Figs. 3.1, 3.3).

    Cone-cylinder-flare with a tangent-ogive nose (baseline) or ogive-cylinder
    with canards and tail fins (finned). Use :meth:`baseline` / :meth:`finned`.

    Attributes
    ----------
    name : str
    length, diameter : float
        Length and diameter at mid-length (m).
    mass : float
        Total mass (kg), uniformly distributed.
    x_cg : float
        Centre of gravity station (m); ``length / 2`` for the uniform mass.
    x_ref_moment : float
        Pitch-moment reference (m), Table 3.1: 1.5 m (= x_cg).
    s_ref : float
        Reference area of Table 3.1 (0.39 m^2 = L x D).
    nose_length, flare_start, base_diameter : float
        Body-of-revolution profile (see :data:`DESIGN`).
    fins : tuple of FinSet
    jets : mapping name -> Nozzle
        "attitude" (25 % L, bottom ray, exhaust -z), "divert" and "divert_2"
        (50 % L, +/- 30 deg off the bottom ray, exhaust -z).
    """

    name: str
    length: float
    diameter: float
    mass: float
    x_cg: float
    x_ref_moment: float
    s_ref: float
    nose_length: float
    flare_start: float
    base_diameter: float
    fins: tuple = ()
    jets: _FrozenDict = field(default_factory=lambda: _FrozenDict())

    def __post_init__(self):
        check_positive(self.length, "length")
        check_positive(self.diameter, "diameter")
        check_positive(self.mass, "mass")
        check_positive(self.s_ref, "s_ref")
        check_positive(self.nose_length, "nose_length")
        check_positive(self.base_diameter, "base_diameter")
        if not 0.0 < self.x_cg < self.length:
            raise ValueError(f"`x_cg` must lie in (0, length={self.length}); got {self.x_cg}.")
        if not self.nose_length < self.flare_start <= self.length:
            raise ValueError(
                f"`flare_start` must lie in (nose_length={self.nose_length}, length="
                f"{self.length}]; got {self.flare_start}."
            )

    # -- constructors ------------------------------------------------------
    @classmethod
    def _make(cls, name, *, flare: bool, fins: tuple, **overrides):
        d = dict(DESIGN)
        d.update(overrides)
        length = check_positive(d["length"], "length")
        diameter = check_positive(d["diameter"], "diameter")
        r = diameter / 2.0
        nozzle_d = check_positive(d["nozzle_exit_diameter"], "nozzle_exit_diameter")
        xa = d["attitude_x_fraction"] * length
        xd = d["divert_x_fraction"] * length
        phd = math.radians(d["divert_azimuth_deg"])
        down = (0.0, 0.0, -1.0)
        jets = {
            "attitude": Nozzle("attitude", xa, 0.0, down, nozzle_d, r),
            "divert": Nozzle("divert", xd, phd, down, nozzle_d, r),
            "divert_2": Nozzle("divert_2", xd, -phd, down, nozzle_d, r),
        }
        return cls(
            name=name,
            length=length,
            diameter=diameter,
            mass=d["mass"],
            x_cg=length / 2.0,
            x_ref_moment=d["x_ref_moment"],
            s_ref=d["s_ref"],
            nose_length=d["nose_length"],
            flare_start=d["flare_start"] if flare else length,
            base_diameter=d["base_diameter"] if flare else diameter,
            fins=fins,
            jets=_FrozenDict(jets),
        )

    @classmethod
    def baseline(cls, **overrides) -> Vehicle:
        """Build the finless cone-cylinder-flare baseline (Table 3.1, Fig. 3.1).

        ``overrides`` replace entries of :data:`DESIGN` (e.g. ``base_diameter``).
        """
        return cls._make("baseline", flare=True, fins=(), **overrides)

    @classmethod
    def finned(cls, **overrides) -> Vehicle:
        """Build the conventional configuration: ogive-cylinder, canards, tail fins (Fig. 3.3)."""
        d = dict(DESIGN)
        d.update(overrides)
        fins = (
            FinSet(
                "canard",
                d["canard_x_le"],
                d["canard_root_chord"],
                d["canard_tip_chord"],
                d["canard_span"],
            ),
            FinSet(
                "tail", d["tail_x_le"], d["tail_root_chord"], d["tail_tip_chord"], d["tail_span"]
            ),
        )
        return cls._make("finned", flare=False, fins=fins, **overrides)

    # -- profile -------------------------------------------------------------
    @property
    def radius_body(self) -> float:
        """Cylinder radius (m)."""
        return self.diameter / 2.0

    @property
    def i_yy(self) -> float:
        """Pitch inertia about the c.g. of the uniform slender rod, ``m L^2 / 12`` (kg m^2)."""
        return self.mass * self.length**2 / 12.0

    @property
    def base_area(self) -> float:
        """Cross-section area of the cylinder, ``pi D^2 / 4`` (m^2)."""
        return math.pi * self.diameter**2 / 4.0

    def _ogive_rho(self) -> float:
        r, ln = self.radius_body, self.nose_length
        return (r * r + ln * ln) / (2.0 * r)

    def radius(self, x) -> np.ndarray:
        """Body radius r(x) (m): tangent ogive, cylinder, conical flare."""
        x = np.asarray(x, dtype=float)
        r, ln, rho = self.radius_body, self.nose_length, self._ogive_rho()
        xo = np.clip(x, 0.0, ln)
        r_nose = np.sqrt(np.maximum(rho * rho - (ln - xo) ** 2, 0.0)) + r - rho
        out = np.where(x < ln, r_nose, r)
        if self.flare_start < self.length:
            rb = self.base_diameter / 2.0
            frac = (x - self.flare_start) / (self.length - self.flare_start)
            out = np.where(x > self.flare_start, r + (rb - r) * np.clip(frac, 0, 1), out)
        return np.where((x < 0) | (x > self.length), 0.0, out)

    def radius_slope(self, x) -> np.ndarray:
        """dr/dx of the profile."""
        x = np.asarray(x, dtype=float)
        r, ln, rho = self.radius_body, self.nose_length, self._ogive_rho()
        xo = np.clip(x, 0.0, ln)
        s_nose = (ln - xo) / np.sqrt(np.maximum(rho * rho - (ln - xo) ** 2, 1e-300))
        out = np.where(x < ln, s_nose, 0.0)
        if self.flare_start < self.length:
            rb = self.base_diameter / 2.0
            out = np.where(x > self.flare_start, (rb - r) / (self.length - self.flare_start), out)
        return out

    @property
    def nose_half_angle(self) -> float:
        """Tip half-angle of the tangent ogive (rad)."""
        return float(np.arctan(self.radius_slope(0.0)))

    # -- mesh ------------------------------------------------------------------
    def _x_stations(self, n_x: int) -> np.ndarray:
        """Panel edges along x, breaking exactly at the nose/cylinder/flare junctions."""
        breaks = [0.0, self.nose_length]
        if self.flare_start < self.length:
            breaks.append(self.flare_start)
        breaks.append(self.length)
        lens = np.diff(breaks)
        # nose gets 3x the density of the rest (curvature, tip gradients)
        weights = lens * np.where(np.arange(len(lens)) == 0, 3.0, 1.0)
        counts = np.maximum(2, np.round(n_x * weights / weights.sum()).astype(int))
        counts[np.argmax(counts)] += n_x - counts.sum()
        edges = [np.array([0.0])]
        for i, c in enumerate(counts):
            a, b = breaks[i], breaks[i + 1]
            s = np.linspace(0.0, 1.0, c + 1)[1:]
            if i == 0:
                s = 1.0 - (1.0 - s) ** 1.3  # mild clustering toward the tip
                s = s**1.0
            edges.append(a + (b - a) * s)
        return np.concatenate(edges)

    def panel_mesh(self, n_x: int = 60, n_phi: int = 16) -> PanelMesh:
        """Quadrilateral surface panels of the body (and fins).

        Parameters
        ----------
        n_x : int, default 60
            Body panels along x (>= 6).
        n_phi : int, default 16
            Body panels around the circumference (>= 4, even).

        Returns
        -------
        PanelMesh
            Body panels first (x-major, ``phi`` from the bottom ray), then fin panels.
        """
        if int(n_x) != n_x or n_x < 6:
            raise ValueError(f"`n_x` must be an integer >= 6; got {n_x!r}.")
        if int(n_phi) != n_phi or n_phi < 4 or n_phi % 2:
            raise ValueError(f"`n_phi` must be an even integer >= 4; got {n_phi!r}.")
        n_x, n_phi = int(n_x), int(n_phi)
        xe = self._x_stations(n_x)
        re = self.radius(xe)
        re[0] = 0.0
        dphi = 2.0 * np.pi / n_phi
        phi_c = (np.arange(n_phi) + 0.5) * dphi
        dx, dr = np.diff(xe), np.diff(re)
        slant = np.hypot(dx, dr)
        db = np.arctan2(dr, dx)  # body inclination of each ring
        xc = 0.5 * (xe[1:] + xe[:-1])
        rc = 0.5 * (re[1:] + re[:-1])
        # exact area of a frustum sector; centroid on the mid-ring
        area_ring = 0.5 * (re[1:] + re[:-1]) * dphi * slant
        X, P = np.meshgrid(xc, phi_c, indexing="ij")
        R = np.broadcast_to(rc[:, None], X.shape)
        D = np.broadcast_to(db[:, None], X.shape)
        A = np.broadcast_to(area_ring[:, None], X.shape)
        # sector-averaged radial direction (chord factor keeps sum(n A) exact)
        chord = np.sin(dphi / 2.0) / (dphi / 2.0)
        nx = -np.sin(D)
        ny = np.cos(D) * np.sin(P) * chord
        nz = -np.cos(D) * np.cos(P) * chord
        norm = np.sqrt(nx**2 + ny**2 + nz**2)
        cent = np.stack([X, R * np.sin(P), -R * np.cos(P)], axis=-1).reshape(-1, 3)
        normals = (np.stack([nx, ny, nz], axis=-1) / norm[..., None]).reshape(-1, 3)
        areas = (A * norm).reshape(-1)
        comps = [np.full(areas.shape, "body", dtype=object)]
        cents, norms, ars, xs, phis = [cent], [normals], [areas], [X.ravel()], [P.ravel()]
        for fin in self.fins:
            c, n, a, ph = self._fin_panels(fin)
            cents.append(c)
            norms.append(n)
            ars.append(a)
            xs.append(c[:, 0])
            phis.append(ph)
            comps.append(np.full(a.shape, fin.name, dtype=object))
        mesh = PanelMesh(
            centroids=np.ascontiguousarray(np.concatenate(cents)),
            normals=np.ascontiguousarray(np.concatenate(norms)),
            areas=np.concatenate(ars),
            x=np.concatenate(xs),
            phi=np.concatenate(phis),
            component=np.concatenate(comps).astype(str),
            n_x=n_x,
            n_phi=n_phi,
        )
        for arr in (mesh.centroids, mesh.normals, mesh.areas, mesh.x, mesh.phi):
            arr.setflags(write=False)
        return mesh

    def _fin_panels(self, fin: FinSet, n_chord: int = 4, n_span: int = 3):
        """Flat-plate fin panels: two faces per panel, four fins at 0/90/180/270 deg."""
        r0 = float(self.radius(fin.x_le + 0.5 * fin.root_chord))
        s = (np.arange(n_span) + 0.5) / n_span
        c = (np.arange(n_chord) + 0.5) / n_chord
        S, C = np.meshgrid(s, c, indexing="ij")
        chord = fin.root_chord + (fin.tip_chord - fin.root_chord) * S
        # leading edge swept so that the trailing edge is unswept
        x_le = fin.x_le + (fin.root_chord - chord)
        xc = x_le + C * chord
        span_pos = r0 + S * fin.span
        area = (chord / n_chord) * (fin.span / n_span)
        cents, norms, areas, phis = [], [], [], []
        for phi in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi):
            # radial unit vector of the fin plane and the plate normal (tangential)
            er = np.array([0.0, np.sin(phi), -np.cos(phi)])
            et = np.array([0.0, np.cos(phi), np.sin(phi)])
            pts = xc.ravel()[:, None] * np.array([1.0, 0, 0]) + span_pos.ravel()[:, None] * er
            for sign in (1.0, -1.0):
                cents.append(pts)
                norms.append(np.broadcast_to(sign * et, pts.shape))
                areas.append(area.ravel())
                phis.append(np.full(pts.shape[0], phi))
        return (
            np.concatenate(cents),
            np.concatenate(norms).copy(),
            np.concatenate(areas),
            np.concatenate(phis),
        )

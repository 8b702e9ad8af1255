"""Mapping the flat-surface jet-interaction model onto a vehicle surface.

:class:`JetInteractionModifier` is the ``pressure_modifier(mesh, flow, p_local,
jets) -> p_new`` plug-in of the vehicle aerodynamics (``fsji_cases.vehicle``
contract). For each active jet it

1. finds the jet on the surface: the ring of body panels closest to the nozzle
   station ``x`` and, on it, the azimuth whose outward normal matches the
   exhaust direction (so no axis-naming convention is assumed);
2. builds the local flow at the jet from the jet-off pressure there, p_1, with
   the free-stream total pressure and temperature (isentropic; shock losses on
   the windward side are neglected), the Mach number floored at
   ``min_local_mach`` where the local flow is barely supersonic;
3. evaluates :class:`~fsji_cases.jet_interaction.SemiEmpiricalJI` in local
   stream-wise / span-wise coordinates: the body unrolled to (x, arc length
   around the body) and rotated by the surface-flow angle at the jet,
   psi = atan(sin(alpha) sin(phi_j) / cos(alpha)) (the cross-flow component of
   the free stream; psi = 0 for jets on the windward or leeward ray); with a
   3-D ``flow.direction`` (sideslip) psi = atan2(V . e_phi, V . e_x);
4. keeps the interaction on the jet's side of the body (panels whose outward
   normal does not face away from the normal at the jet; ``jet_side_only``);
5. multiplies the jet-off pressure of every panel by p/p_1 (several jets:
   product of their ratios).

Fin panels (``component != "body"``) are reached along the body to the fin root
and then up the fin: span-wise distance ``r_j |dphi| + (rho - r_j)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fsji_cases.jet_interaction._gas import FreeStream, JetConditions
from fsji_cases.jet_interaction._model import SemiEmpiricalJI
from romkit.utils import check_array

__all__ = ["JetInteractionModifier", "JetOnSurface"]


@dataclass(frozen=True)
class JetOnSurface:
    """Where one jet sits on a surface mesh and the local flow it sees.

    Attributes
    ----------
    panel : int
        Index of the body panel at the jet.
    x, phi, radius : float
        Station (m), azimuth (rad, mesh convention) and body radius (m) at the jet.
    local_flow : FreeStream
        Flow used for the model (local or free stream).
    mach_floored : bool
        True if the local Mach number was raised to ``min_local_mach``.
    flow_angle : float
        Surface-flow angle psi (rad) of the local coordinates.
    normal : tuple of float
        Unit exhaust direction (the surface normal at the jet), body axes.
    """

    panel: int
    x: float
    phi: float
    radius: float
    local_flow: FreeStream
    mach_floored: bool
    flow_angle: float
    normal: tuple = (0.0, 0.0, -1.0)


_GEOMETRY_CACHE: dict = {}


@dataclass(frozen=True)
class _Geometry:
    x: np.ndarray
    phi: np.ndarray
    normals: np.ndarray
    rho: np.ndarray
    body: np.ndarray
    all_body: bool
    idx_body: np.ndarray


def _geometry(mesh) -> _Geometry:
    """Mesh-derived arrays, cached per mesh object (meshes are treated as immutable)."""
    hit = _GEOMETRY_CACHE.get(id(mesh))
    if hit is not None and hit[0] is mesh:
        return hit[1]
    x = np.asarray(mesh.x, float)
    c = np.asarray(mesh.centroids, float)
    comp = _get(mesh, "component")
    body = np.ones(x.size, dtype=bool) if comp is None else np.asarray(comp) == "body"
    if not body.any():
        body = np.ones(x.size, dtype=bool)
    geo = _Geometry(
        x=x,
        phi=np.asarray(mesh.phi, float),
        normals=np.asarray(mesh.normals, float),
        rho=np.hypot(c[:, 1], c[:, 2]),
        body=body,
        all_body=bool(body.all()),
        idx_body=np.flatnonzero(body),
    )
    if len(_GEOMETRY_CACHE) > 16:
        _GEOMETRY_CACHE.clear()
    _GEOMETRY_CACHE[id(mesh)] = (mesh, geo)
    return geo


def _get(obj, *names, default=None):
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return default


@dataclass(frozen=True)
class JetInteractionModifier:
    """Semi-empirical jet-interaction pressure plug-in for the vehicle aerodynamics.

    Parameters
    ----------
    model : SemiEmpiricalJI, default SemiEmpiricalJI()
        The flat-surface model (with its profile and energy strategies).
    local_conditions : bool, default True
        Use the local flow at the jet (pressure p_1, isentropic local Mach) rather than
        the free stream in Eq. 2.20-2.27.
    min_local_mach : float, default 1.4
        Floor of the local Mach number (the plateau of Eq. 2.20 needs a separation shock
        weaker than the detached one, which fails below about Mach 1.3).
    align_with_crossflow : bool, default True
        Rotate the local coordinates by the surface-flow angle at the jet.
    jet_side_only : bool, default True
        Apply the interaction only to panels that face the jet's side of the body
        (outward normal n with n . d >= 0, d the exhaust direction: the jet's
        half of the body and the fin faces turned toward it). Without it, the flat-plate
        footprint (x_s is often longer than the body's half circumference) wraps around
        the body and the separation pressure of a windward jet lands on the leeward side.
        This is our 3-D correction; the dissertation does not describe its own.

    Notes
    -----
    ``__call__(mesh, flow, p_local, jets)`` returns new panel pressures; with no active
    jet it returns a copy of ``p_local`` (exactly the jet-off pressures).
    """

    model: SemiEmpiricalJI = field(default_factory=SemiEmpiricalJI)
    local_conditions: bool = True
    min_local_mach: float = 1.4
    align_with_crossflow: bool = True
    jet_side_only: bool = True

    # ------------------------------------------------------------------
    def _free_stream(self, flow) -> FreeStream:
        mach = _get(flow, "mach")
        p = _get(flow, "p_inf", "pressure")
        T = _get(flow, "T_inf", "temperature")
        gamma = _get(flow, "gamma", default=1.4)
        if mach is None or p is None or T is None:
            raise ValueError(
                "`flow` must provide mach, p_inf and T_inf (and optionally gamma, alpha); "
                f"got {type(flow).__name__}."
            )
        return FreeStream(float(mach), float(p), float(T), float(gamma))

    @staticmethod
    def _jet_conditions(jet) -> tuple[JetConditions, object]:
        nozzle = _get(jet, "nozzle")
        if nozzle is None:
            raise ValueError(f"Each jet must have a `nozzle`; got {type(jet).__name__}.")
        b_e = _get(nozzle, "exit_diameter")
        if b_e is None:
            raise ValueError("The jet's nozzle must define `exit_diameter`.")
        p0 = _get(jet, "p0", "total_pressure")
        t0 = _get(jet, "T0", "total_temperature")
        if p0 is None or t0 is None:
            raise ValueError("Each jet must define `p0` (Pa) and `T0` (K).")
        cond = JetConditions(
            total_pressure=p0,
            total_temperature=t0,
            exit_diameter=float(b_e),
            gamma=float(_get(jet, "gamma", default=1.4)),
            exit_mach=float(_get(nozzle, "exit_mach", default=1.0)),
        )
        return cond, nozzle

    def locate(self, mesh, flow, p_local, jet) -> JetOnSurface:
        """Find ``jet`` on ``mesh`` and build its local flow.

        Raises
        ------
        ValueError
            If the nozzle station is outside the body, or no body panel there faces the
            exhaust direction (the jet is off the surface or points into it).
        """
        try:
            m_min = float(self.min_local_mach)
        except (TypeError, ValueError):
            m_min = float("nan")
        if not (np.isfinite(m_min) and m_min >= 1.3):
            raise ValueError(
                f"`min_local_mach` must be a finite number >= 1.3 (below it Eq. 2.24 has no weak "
                f"separation shock); got {self.min_local_mach!r}."
            )
        free = self._free_stream(flow)
        _, nozzle = self._jet_conditions(jet)
        geo = _geometry(mesh)
        x, phi, normals = geo.x, geo.phi, geo.normals
        xb = x[geo.body]
        xj = float(_get(nozzle, "x"))
        lo, hi = float(xb.min()), float(xb.max())
        span = hi - lo
        if not (np.isfinite(xj) and lo - 0.02 * span <= xj <= hi + 0.02 * span):
            raise ValueError(
                f"The jet nozzle at x = {xj!r} m is off the surface: the body panels span "
                f"x in [{lo:.4g}, {hi:.4g}] m."
            )
        idx_body = geo.idx_body
        dist = np.abs(xb - xj)
        ring = idx_body[dist <= dist.min() * (1 + 1e-9) + 1e-12]
        d = _get(nozzle, "direction")
        if d is None:
            raise ValueError(
                "The jet's nozzle must define an exhaust `direction` (unit vector, body axes)."
            )
        d = np.asarray(d, float).ravel()
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ValueError(
                f"The nozzle `direction` must be a finite non-zero 3-vector; got {d!r}."
            )
        d = d / np.linalg.norm(d)
        dots = normals[ring] @ d
        best = int(np.argmax(dots))
        if dots[best] < 0.5:
            raise ValueError(
                "The jet is off the surface: no body panel at the nozzle station faces the exhaust "
                f"direction {d.tolist()} (best cos = {dots[best]:.3f}); a jet must exhaust "
                "outward, "
                "near-normal to the surface."
            )
        i0 = int(ring[best])
        # azimuth: circular mean over the ring weighted by the alignment, sharpened
        w = np.clip(dots, 0.0, None) ** 40
        phi_j = float(np.arctan2(np.sum(w * np.sin(phi[ring])), np.sum(w * np.cos(phi[ring]))))
        explicit = _get(nozzle, "azimuth", "phi")
        if explicit is not None and np.isfinite(float(explicit)):
            phi_j = float(explicit)
        radius = float(geo.rho[i0])
        # panels tied for the best alignment (the mirror pair either side of a ray
        # between two sectors): their mean pressure, so that the port/starboard mirror
        # of a flow gives the mirrored interaction (equal to the single panel's value
        # in a pitch-plane flow, where the pair has equal pressures)
        tied = ring[dots >= dots[best] - 1e-12]
        p1 = float(np.mean(np.asarray(p_local, float)[tied]))
        floored = False
        if self.local_conditions:
            g = free.gamma
            ratio = free.total_pressure / p1
            m2 = 2.0 / (g - 1.0) * (max(ratio, 1.0) ** ((g - 1.0) / g) - 1.0)
            m_loc = math.sqrt(max(m2, 0.0))
            if m_loc < self.min_local_mach:
                m_loc, floored = float(self.min_local_mach), True
            t_loc = free.total_temperature / (1.0 + 0.5 * (g - 1.0) * m_loc**2)
            local = FreeStream(m_loc, p1, t_loc, g)
        else:
            local = free
        alpha = float(_get(flow, "alpha", default=0.0))
        direction = _get(flow, "direction")
        if not self.align_with_crossflow:
            psi = 0.0
        elif direction is not None:
            # 3-D flow (sideslip): surface-flow angle from the unit free-stream direction,
            # atan2(V . e_phi, V . e_x), e_phi = (0, cos phi, sin phi); equals the
            # pitch-plane formula below when V = (cos a, 0, sin a)
            v = np.asarray(direction, dtype=float).ravel()
            psi = math.atan2(v[1] * math.cos(phi_j) + v[2] * math.sin(phi_j), v[0])
        else:
            psi = math.atan2(math.sin(alpha) * math.sin(phi_j), math.cos(alpha))
        return JetOnSurface(i0, xj, phi_j, radius, local, floored, psi, tuple(d.tolist()))

    def jet_ratio(self, mesh, flow, p_local, jet):
        """p/p_1 of one jet on every panel of ``mesh`` (vectorized)."""
        return self.jet_field(mesh, flow, p_local, jet)[0]

    def jet_field(self, mesh, flow, p_local, jet):
        """p/p_1 of one jet and the local coordinates it was evaluated in.

        Returns
        -------
        ratio : ndarray (n_panels,)
            As :meth:`jet_ratio`.
        xi : ndarray (n_panels,)
            Stream-wise distance from the jet centre (m, > 0 downstream), in the
            local coordinates rotated by the surface-flow angle.
        params : JIParameters
        where : JetOnSurface
        """
        cond, _ = self._jet_conditions(jet)
        where = self.locate(mesh, flow, p_local, jet)
        params = self.model.parameters(where.local_flow, cond)
        geo = _geometry(mesh)
        x, rho = geo.x, geo.rho
        dphi = np.remainder(geo.phi - where.phi + np.pi, 2.0 * np.pi) - np.pi
        s = dphi * rho
        if not geo.all_body:
            fin = ~geo.body
            sgn = np.where(dphi[fin] >= 0.0, 1.0, -1.0)
            s[fin] = sgn * (
                np.abs(dphi[fin]) * where.radius + np.maximum(rho[fin] - where.radius, 0.0)
            )
        dx = x - where.x
        cp, sp = math.cos(where.flow_angle), math.sin(where.flow_angle)
        xi = dx * cp + s * sp
        eta = -dx * sp + s * cp
        ratio = self.model.pressure_ratio(params, xi, eta)
        if self.jet_side_only:
            facing = geo.normals @ np.asarray(where.normal) >= -1e-9
            ratio = np.where(facing, ratio, 1.0)
        return ratio, xi, params, where

    def __call__(self, mesh, flow, p_local, jets):
        """Panel pressures with jet interaction: ``p_local * prod_j (p/p_1)_j``.

        Parameters
        ----------
        mesh : PanelMesh
            ``x``, ``phi``, ``centroids``, ``normals`` (outward), optional ``component``.
        flow : object
            ``mach``, ``p_inf``, ``T_inf``, ``gamma``, ``alpha``.
        p_local : array_like, shape (n_panels,)
            Jet-off panel pressures p_1 (Pa).
        jets : list of JetState or None
            ``nozzle`` (``x``, ``direction``, ``exit_diameter``), ``p0``, ``T0``, ``gamma``, ``on``.

        Returns
        -------
        numpy.ndarray, shape (n_panels,)

        Raises
        ------
        ValueError
            Jet total pressure <= 0, subsonic free stream, jet off the surface, or
            ``p_local`` not matching the mesh.
        """
        p_local = check_array(p_local, "p_local", ndim=1)
        n = np.asarray(mesh.x).shape[0]
        if p_local.shape[0] != n:
            raise ValueError(
                f"`p_local` must have one entry per panel ({n}); got {p_local.shape[0]}."
            )
        if np.any(p_local <= 0):
            raise ValueError(f"`p_local` must be > 0 everywhere; min is {p_local.min()!r}.")
        active = [j for j in (jets or []) if bool(_get(j, "on", default=True))]
        if not active:
            return p_local.copy()
        ratio = np.ones(n)
        for jet in active:
            ratio *= self.jet_ratio(mesh, flow, p_local, jet)
        return p_local * ratio

"""Shock-expansion panel aerodynamics with local piston theory (UM/HSV baseline aero).

Steady part (dissertation Sec. 2.1, "analytic shock-expansion approach"): every
panel sees the free stream at its local inclination
``delta = asin(-V_hat . n)`` (Bertin eq. 6.7 for a body of revolution, with the
normal rotated by the local elastic slope); windward panels (``delta > 0``) get
the pressure behind an oblique shock turning the flow by ``delta`` (normal shock
past detachment) or, optionally, a tangent cone or modified Newtonian value;
leeward panels get a Prandtl-Meyer expansion through ``|delta|`` (vacuum cap).
This is the panel-wise, two-dimensional shock-expansion of UM/HSV; it "does not
account for three-dimensional effects" (dissertation Sec. 2.1), so a long
cylinder at incidence carries strip-theory lift (docs/reproduction.md, section
"Vehicle", "Model choices and why numbers differ").

Unsteady part: third-order *local* piston theory from the surface normal
velocity ``w`` (rigid pitch rate and elastic velocity), about the local steady
state ``p_l, a_l``:
``p = p_l [1 + g (w/a_l) + g(g+1)/4 (w/a_l)^2 + g(g+1)/12 (w/a_l)^3]``.
``w = q (z n_x - (x - x_cg) n_z) + sum_i phi_i(x) eta_dot_i n_z`` is evaluated on
the undeformed surface (the change of ``w`` with the deformed normal is a
product of two small quantities, slope x body inclination); the quasi-steady
effect of the deformed normal, ``V . delta_n``, is in the steady part through
the local inclination. ``a_l`` comes from ``p_l/p_inf`` (Rankine-Hugoniot on
compression, isentrope on expansion).

Body panels use a fast path (``tabulated=True``): the kernels are tabulated in
(Mach, sin delta), each ring of the x-major body grid rotates rigidly by the
local elastic slope, and the integrated loads are one matrix product of the
azimuthal pressure moments ``S_m = sum_j dp_ij cos^m(phi_j)``; the generic
per-panel path (``tabulated=False``) is the reference it is tested against.

Jet interaction plugs in through ``pressure_modifier(mesh, flow, p_local, jets)``.
The ideal-jet thrust itself is applied by the flight simulator, not here.

Reference quantities: coefficients use ``s_ref`` (default the vehicle's Table
3.1 value, 0.39 m^2 = L x D) and ``l_ref`` (default the length, 3 m); the Sec.
7.2.1 sweep (:func:`static_sweep`) uses 1 m^2 as the dissertation does.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fsji_cases import gasdynamics as gd
from fsji_cases.errors import ModelRangeError
from fsji_cases.vehicle.atmosphere import atmosphere
from fsji_cases.vehicle.crossflow import ViscousCrossflow, apply_bounds, base_pressure
from fsji_cases.vehicle.geometry import Vehicle
from fsji_cases.vehicle.structure import BeamStructure
from romkit.utils import check_positive

__all__ = [
    "MACH_MIN",
    "P_FLOOR",
    "R_AIR",
    "AeroLoads",
    "AeroModel",
    "FlowState",
    "JetState",
    "static_margin",
    "static_sweep",
]

#: Specific gas constant of air (J/kg/K).
R_AIR = 287.05
#: Lowest free-stream Mach number accepted by the shock-expansion model.
MACH_MIN = 1.05
#: Floor of panel pressure relative to the local value (vacuum cap, piston clip).
P_FLOOR = 1e-10

_WINDWARD = ("shock-expansion", "tangent-wedge", "tangent-cone", "newtonian")
_LEEWARD = ("prandtl-meyer", "newtonian")


@dataclass(frozen=True)
class FlowState:
    """Free-stream state handed to a pressure modifier (SI units, alpha in rad)."""

    mach: float
    p_inf: float
    T_inf: float
    gamma: float
    alpha: float
    velocity: float
    density: float
    speed_of_sound: float
    dynamic_pressure: float


@dataclass(frozen=True)
class JetState:
    """A jet at one instant: nozzle, total pressure ``p0`` (Pa) and temperature ``T0`` (K)."""

    nozzle: object
    p0: float
    T0: float
    gamma: float = 1.4
    on: bool = True


@dataclass(frozen=True)
class AeroLoads:
    """Integrated aerodynamic loads (body axes: x aft, z up).

    Attributes
    ----------
    normal_force : float
        Force along +z (lift direction at small alpha), N.
    axial_force : float
        Force along +x (aft, i.e. drag-like), N. Base pressure is taken as
        free-stream (no base drag).
    pitch_moment : float
        About the c.g. ``x_cg``, positive nose up, N m.
    generalized_forces : ndarray (k,)
        ``Q_i = sum_panels F_z phi_i(x)`` (empty without modes).
    CN, CA, Cm, CL, CD : float
        Coefficients on ``s_ref`` (and ``l_ref`` for Cm) at the free-stream
        dynamic pressure. ``CL = CN cos a - CA sin a``, ``CD = CN sin a + CA cos a``.
    panel_pressure : ndarray (n,)
        Panel pressure (Pa), after piston theory and any pressure modifier.
    s_ref, l_ref, dynamic_pressure : float
    """

    normal_force: float
    axial_force: float
    pitch_moment: float
    generalized_forces: np.ndarray
    CN: float
    CA: float
    Cm: float
    CL: float
    CD: float
    panel_pressure: np.ndarray
    s_ref: float
    l_ref: float
    dynamic_pressure: float


def _finite_scalar(value, name):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"`{name}` must be a finite number; got {value!r}.") from None
    if not math.isfinite(v):
        raise ValueError(f"`{name}` must be a finite number; got {value!r}.")
    return v


class AeroModel:
    """Shock-expansion + local piston-theory panel loads on a (flexible) vehicle.

    Parameters
    ----------
    vehicle : Vehicle
    modes : Modes, optional
        Elastic modes; needed for ``eta``/``eta_dot`` and the generalized forces.
    n_x, n_phi : int, default 60, 16
        Body panel grid (960 body panels by default).
    windward : {"shock-expansion", "tangent-wedge", "tangent-cone", "newtonian"}
        Windward-panel model. "shock-expansion" (= "tangent-wedge") uses the exact
        oblique shock with the normal shock past detachment; "tangent-cone" the
        Rasmussen tangent-cone up to the normal-shock static pressure and a Newtonian rise
        to the stagnation pressure beyond (:func:`_tangent_cone_blunt_cp`); "newtonian"
        modified Newtonian ``Cp_max sin^2 delta``.
    piston_order : {0, 1, 2, 3}, default 3
        Order of the local piston-theory expansion (0 = quasi-steady, no
        rate terms).
    pressure_modifier : callable, optional
        ``pressure_modifier(mesh, flow, p_local, jets) -> p_new`` (vectorized over
        panels), called by :meth:`loads` when ``jets`` is given.
    leeward : {"prandtl-meyer", "newtonian"}, default "prandtl-meyer"
        Leeward-panel model; "newtonian" puts shadowed panels at ``p_inf``.
    s_ref, l_ref : float, optional
        Reference area and length (default ``vehicle.s_ref``, ``vehicle.length``).
    crossflow : bool or ViscousCrossflow, default False
        Add the viscous crossflow of the separated leeward flow (Allen & Perkins,
        Jorgensen; :mod:`fsji_cases.vehicle.crossflow`) to the body panels, after the
        piston terms and before any pressure modifier. ``True`` is
        ``ViscousCrossflow()``. Off by default here (the dissertation's engineering
        model, Ch. 7); on by default in :class:`~fsji_cases.vehicle.aero3d.AeroModel3D`.
    tabulated : bool, default True
        Evaluate the steady kernels by bilinear interpolation in a table over
        Mach (step 0.01) and ``sin(delta)`` (1601 points), built lazily per Mach
        row from the exact kernels; the detachment jump is applied per panel at
        the exact theta_max(M). Agrees with ``tabulated=False`` to 5e-4 in
        integrated loads (tests) and is several times faster.

    Examples
    --------
    >>> from fsji_cases.vehicle import Vehicle, AeroModel
    >>> aero = AeroModel(Vehicle.baseline())
    >>> ld = aero.loads(3.0, 4513.0, 217.9, 0.05)
    >>> ld.CN > 0 and ld.Cm < 0
    True
    """

    def __init__(
        self,
        vehicle,
        modes=None,
        *,
        n_x=60,
        n_phi=16,
        windward="shock-expansion",
        piston_order=3,
        pressure_modifier=None,
        leeward="prandtl-meyer",
        s_ref=None,
        l_ref=None,
        tabulated=True,
        crossflow=False,
    ):
        self.vehicle = vehicle
        self.modes = modes
        self.n_x = n_x
        self.n_phi = n_phi
        self.windward = windward
        self.piston_order = piston_order
        self.pressure_modifier = pressure_modifier
        self.leeward = leeward
        self.s_ref = s_ref
        self.l_ref = l_ref
        self.tabulated = tabulated
        self.crossflow = crossflow
        self._rows = {}
        if windward not in _WINDWARD:
            raise ValueError(f"`windward` must be one of {_WINDWARD}; got {windward!r}.")
        if leeward not in _LEEWARD:
            raise ValueError(f"`leeward` must be one of {_LEEWARD}; got {leeward!r}.")
        if piston_order not in (0, 1, 2, 3):
            raise ValueError(f"`piston_order` must be 0, 1, 2 or 3; got {piston_order!r}.")
        if pressure_modifier is not None and not callable(pressure_modifier):
            raise ValueError(
                f"`pressure_modifier` must be callable (mesh, flow, p_local, jets) -> p; "
                f"got {type(pressure_modifier).__name__}."
            )

        if crossflow is True:
            crossflow = ViscousCrossflow()
        if crossflow is False or crossflow is None:
            self.crossflow_ = None
        elif isinstance(crossflow, ViscousCrossflow):
            self.crossflow_ = crossflow
            self.crossflow_eta_ = crossflow.efficiency(vehicle)
        else:
            raise ValueError(
                f"`crossflow` must be True, False or a ViscousCrossflow; got {crossflow!r}."
            )
        self.s_ref_ = check_positive(vehicle.s_ref if s_ref is None else s_ref, "s_ref")
        self.l_ref_ = check_positive(vehicle.length if l_ref is None else l_ref, "l_ref")
        self.mesh_ = vehicle.panel_mesh(n_x, n_phi)
        m = self.mesh_
        self._nx = np.ascontiguousarray(m.normals[:, 0])
        self._nz = np.ascontiguousarray(m.normals[:, 2])
        self._area = m.areas
        self._z = np.ascontiguousarray(m.centroids[:, 2])
        self._dx = m.x - float(vehicle.x_cg)
        self.x_cg_ = float(vehicle.x_cg)
        self._ring_setup(m, modes, vehicle.length)
        # piston theory: normal velocity of the undeformed surface, per unit q / eta_dot
        self._wq = self._z * self._nx - self._dx * self._nz
        if modes is not None:
            phi, dphi = modes.at(np.clip(m.x, 0.0, vehicle.length))
            self.phi_panels_ = np.ascontiguousarray(phi)
            self.dphi_panels_ = np.ascontiguousarray(dphi)
            self.n_modes_ = phi.shape[1]
        else:
            self.phi_panels_ = np.zeros((m.n_panels, 0))
            self.dphi_panels_ = np.zeros((m.n_panels, 0))
            self.n_modes_ = 0
        self._wphi = self.phi_panels_ * self._nz[:, None]
        self._wq_body = self._wq[: self._n_body]
        self._wphi_body = np.ascontiguousarray(self._wphi[: self._n_body])

    @property
    def mesh(self):
        """The (undeformed) :class:`PanelMesh`."""
        return self.mesh_

    # -- pressure kernels ------------------------------------------------------
    def steady_pressure_ratio(self, mach, delta, gamma=1.4) -> np.ndarray:
        """Jet-off steady ``p/p_inf`` for local inclinations ``delta`` (rad)."""
        delta = np.asarray(delta, dtype=float)
        out = np.empty_like(delta)
        w = delta > 0.0
        dw = delta[w]
        if self.windward in ("shock-expansion", "tangent-wedge"):
            out[w] = gd.oblique_shock_pressure_ratio(mach, dw, gamma)
        elif self.windward == "tangent-cone":
            out[w] = 1.0 + 0.5 * gamma * mach**2 * _tangent_cone_blunt_cp(mach, dw, gamma)
        else:
            p02 = _pitot_ratio(mach, gamma)
            out[w] = 1.0 + (p02 - 1.0) * np.sin(dw) ** 2
        lw = ~w
        if self.leeward == "prandtl-meyer":
            out[lw] = gd.expansion_pressure_ratio(mach, -delta[lw], gamma)[0]
        else:
            out[lw] = 1.0
        # vacuum cap: keep a tiny positive pressure so that p/p_local stays defined
        return np.maximum(out, P_FLOOR)

    # -- tabulated kernels (speed) -----------------------------------------------
    def _table_row(self, i: int, gamma: float) -> np.ndarray:
        """Exact kernels at Mach row ``i``: (N, 2) array of p/p_inf and a_l/a_inf."""
        key = (i, gamma)
        row = self._rows.get(key)
        if row is None:
            mach = _TAB_M0 + i * _TAB_DM
            delta = np.arcsin(_TAB_S)
            if self.windward in ("shock-expansion", "tangent-wedge"):
                # continue the attached branch at its detachment value (the exact
                # normal-shock jump is applied after interpolation, at the true M)
                tmax = float(gd.max_deflection(mach, gamma)[0])
                delta = np.minimum(delta, tmax - 1e-9)
            ratio = self.steady_pressure_ratio(mach, delta, gamma)
            a_ratio = np.sqrt(gd.rankine_hugoniot_temperature_ratio(ratio, gamma))
            row = (np.ascontiguousarray(ratio), np.ascontiguousarray(a_ratio))
            if len(self._rows) > 4096:
                self._rows.clear()
            self._rows[key] = row
        return row

    def _table_lookup(self, mach, gamma, sin_d, p_inf, a_inf, need_a):
        """Interpolate p (Pa) and a_l (m/s) in (M, sin delta); exact detachment jump."""
        fm = (mach - _TAB_M0) / _TAB_DM
        i = int(fm)
        w = fm - i
        (p0, a0), (p1, a1) = self._table_row(i, gamma), self._table_row(i + 1, gamma)
        fs = (sin_d + 1.0) * _TAB_H
        # |sin_d| <= 1 up to rounding: truncation toward zero keeps j >= 0
        j = np.minimum(fs.astype(np.intp), _TAB_N - 2)
        j1 = j + 1
        f = fs - j
        col = (p0 + (p1 - p0) * w) * p_inf
        lo = col.take(j)
        p = lo + (col.take(j1) - lo) * f
        a_l = None
        if need_a:
            col = (a0 + (a1 - a0) * w) * a_inf
            lo = col.take(j)
            a_l = lo + (col.take(j1) - lo) * f
        if self.windward in ("shock-expansion", "tangent-wedge"):
            det = sin_d > _sin_max_deflection(mach, gamma)
            if det.any():  # exact jump to the normal shock past detachment
                pns = 1.0 + 2.0 * gamma / (gamma + 1.0) * (mach * mach - 1.0)
                p = np.where(det, pns * p_inf, p)
                if need_a:
                    ans = math.sqrt(float(gd.rankine_hugoniot_temperature_ratio(pns, gamma)))
                    a_l = np.where(det, ans * a_inf, a_l)
        return p, a_l

    # -- loads -------------------------------------------------------------------
    def loads(
        self, mach, p_inf, T_inf, alpha, q=0.0, eta=None, eta_dot=None, *, gamma=1.4, jets=None
    ) -> AeroLoads:
        """Aerodynamic loads at one flight state.

        Parameters
        ----------
        mach : float
            Free-stream Mach number (> 1.05).
        p_inf, T_inf : float
            Free-stream pressure (Pa) and temperature (K).
        alpha : float
            Angle of attack (rad, nose up > 0), |alpha| <= 90 deg.
        q : float, default 0
            Pitch rate (rad/s, nose up > 0) -> piston theory.
        eta, eta_dot : array_like (k,), optional
            Modal amplitudes and rates (need ``modes``).
        gamma : float, default 1.4
        jets : list of JetState, optional
            Passed to ``pressure_modifier`` (no thrust is added here).

        Returns
        -------
        AeroLoads
        """
        mach = _finite_scalar(mach, "mach")
        if mach <= MACH_MIN:
            raise ModelRangeError(
                f"`mach` must be > {MACH_MIN} (supersonic shock-expansion range); got {mach}.",
                model="aero",
                quantity="mach",
                value=mach,
                low=MACH_MIN,
            )
        p_inf = _finite_scalar(p_inf, "p_inf")
        T_inf = _finite_scalar(T_inf, "T_inf")
        if p_inf <= 0 or T_inf <= 0:
            raise ValueError(f"`p_inf` and `T_inf` must be > 0; got p_inf={p_inf}, T_inf={T_inf}.")
        alpha = _finite_scalar(alpha, "alpha")
        if abs(alpha) > 0.5 * math.pi:
            raise ModelRangeError(
                f"`alpha` must be within [-pi/2, pi/2] rad; got {alpha}.",
                model="aero",
                quantity="alpha",
                value=alpha,
                low=-0.5 * math.pi,
                high=0.5 * math.pi,
            )
        q = _finite_scalar(q, "q")
        gamma = _finite_scalar(gamma, "gamma")
        if gamma <= 1.0:
            raise ValueError(f"`gamma` must be > 1; got {gamma}.")

        k = self.n_modes_
        if (eta is not None or eta_dot is not None) and k == 0:
            raise ValueError("`eta`/`eta_dot` given but the AeroModel has no `modes`.")
        if eta is not None:
            eta = np.asarray(eta, dtype=float).reshape(-1)
            if eta.shape != (k,) or not math.isfinite(float(eta.sum())):
                raise ValueError(f"`eta` must be {k} finite modal amplitudes; got {eta!r}.")
        if eta_dot is not None:
            eta_dot = np.asarray(eta_dot, dtype=float).reshape(-1)
            if eta_dot.shape != (k,) or not math.isfinite(float(eta_dot.sum())):
                raise ValueError(f"`eta_dot` must be {k} finite modal rates; got {eta_dot!r}.")
        a_inf = math.sqrt(gamma * R_AIR * T_inf)
        qdyn = 0.5 * gamma * p_inf * mach * mach
        state = (mach, p_inf, a_inf, gamma, alpha, q, eta, eta_dot)
        if self.tabulated:
            p_body, ring = self._ring_pressure(*state)
            if self._n_body < self._area.shape[0]:
                p_rest, geom = self._panel_pressure(slice(self._n_body, None), *state)
                p = np.concatenate([p_body, p_rest])
            else:
                p_rest, p = None, p_body
        else:
            p, geom = self._panel_pressure(slice(None), *state)
        if self.crossflow_ is not None:
            slope = None if eta is None else self._rdphi @ eta
            nb = self._n_body
            pb = self._crossflow_2d(p[:nb], mach, p_inf, gamma, alpha, slope)
            p = pb if nb == p.shape[0] else np.concatenate([pb, p[nb:]])
            if self.tabulated:
                p_body = pb
        if self.pressure_modifier is not None and jets:
            flow = FlowState(
                mach, p_inf, T_inf, gamma, alpha, mach * a_inf, p_inf / (R_AIR * T_inf), a_inf, qdyn
            )
            p = np.asarray(self.pressure_modifier(self.mesh_, flow, p, list(jets)), dtype=float)
            if p.shape != self._area.shape or not np.all(np.isfinite(p)):
                raise ValueError(
                    f"`pressure_modifier` must return {self._area.shape[0]} finite panel "
                    f"pressures; got shape {p.shape}."
                )
            if self.tabulated:
                p_body = p[: self._n_body]
                p_rest = p[self._n_body :] if p_rest is not None else None
        if self.tabulated:
            fx, fz, moment, gen = self._ring_forces(p_body, p_inf, ring)
            if p_rest is not None:
                f2 = self._panel_forces(p_rest, p_inf, slice(self._n_body, None), geom)
                fx, fz, moment, gen = fx + f2[0], fz + f2[1], moment + f2[2], gen + f2[3]
        else:
            fx, fz, moment, gen = self._panel_forces(p, p_inf, slice(None), geom)
        qs = qdyn * self.s_ref_
        cn, cax = fz / qs, fx / qs
        ca, sa = math.cos(alpha), math.sin(alpha)
        return AeroLoads(
            normal_force=fz,
            axial_force=fx,
            pitch_moment=moment,
            generalized_forces=gen,
            CN=cn,
            CA=cax,
            Cm=moment / (qs * self.l_ref_),
            CL=cn * ca - cax * sa,
            CD=cn * sa + cax * ca,
            panel_pressure=p,
            s_ref=self.s_ref_,
            l_ref=self.l_ref_,
            dynamic_pressure=qdyn,
        )

    # -- viscous crossflow --------------------------------------------------------
    def _crossflow_bounds(self, p, dp, mach, p_inf, gamma):
        ceiling = np.asarray(p_inf * _pitot_ratio(np.asarray(mach), gamma))
        if ceiling.ndim:
            ceiling = ceiling[..., None]
        return apply_bounds(p, dp, P_FLOOR * p, ceiling)

    def _crossflow_2d(self, p_body, mach, p_inf, gamma, alpha, slope):
        """Body-panel pressures with the viscous crossflow, pitch plane (rings rotate rigidly).

        On ring i the local incidence is ``alpha - w'(x_i)`` and, in the ring's frame,
        ``n . e_c = sign(sin(alpha_i)) n_z`` of the undeformed panel.
        """
        a_i = alpha - (0.0 if slope is None else slope)
        sn = np.sin(np.broadcast_to(a_i, (self._n_rings,)))
        nz = -self._gnz  # undeformed n_z = b_i cos(phi_j), (R, P)
        ndot = np.sign(sn)[:, None] * nz
        area = self._area[: self._n_body].reshape(self._n_rings, -1)
        qdyn = 0.5 * gamma * p_inf * mach * mach

        nr = np.broadcast_to(np.abs(self._ring_b)[:, None], nz.shape)
        dp = self.crossflow_.ring_increment(
            ndot, area, np.abs(sn), mach, qdyn, self.crossflow_eta_, nr,
            p_body.reshape(nz.shape), base_pressure(mach, p_inf, gamma),
        ).ravel()  # fmt: skip
        return self._crossflow_bounds(p_body, dp, mach, p_inf, gamma)

    # -- pressure and force kernels ----------------------------------------------
    def _piston(self, p, a_l, wn, gamma):
        """Third-order local piston theory about the local state (p, a_l)."""
        u = wn / np.maximum(a_l, 1e-12)
        g = gamma
        c2 = 0.25 * g * (g + 1.0) if self.piston_order >= 2 else 0.0
        c3 = g * (g + 1.0) / 12.0 if self.piston_order >= 3 else 0.0
        return p * np.maximum(1.0 + u * (g + u * (c2 + u * c3)), P_FLOOR)  # Horner

    def _pressure_at(self, mach, gamma, sin_d, p_inf, a_inf, need_a):
        if self.tabulated:
            return self._table_lookup(mach, gamma, sin_d, p_inf, a_inf, need_a)
        ratio = self.steady_pressure_ratio(mach, np.arcsin(np.clip(sin_d, -1.0, 1.0)), gamma)
        return ratio * p_inf, a_inf * np.sqrt(gd.rankine_hugoniot_temperature_ratio(ratio, gamma))

    def _panel_pressure(self, sl, mach, p_inf, a_inf, gamma, alpha, q, eta, eta_dot):
        """Compute panel pressures generically (reference path; fins in the fast path)."""
        nx, nz, z, dx = self._nx[sl], self._nz[sl], self._z[sl], self._dx[sl]
        if eta is not None:
            slope = self.dphi_panels_[sl] @ eta
            th = -slope  # local nose-up rotation of the surface
            sin_d = -(nx * np.cos(alpha + th) + nz * np.sin(alpha + th))
            c, s = np.cos(th), np.sin(th)
            nx, nz = nx * c + nz * s, nz * c - nx * s
            # Euler-Bernoulli kinematics: w(x) up, section rotation -> u = -z w'(x)
            dx = dx - z * slope
            z = z + self.phi_panels_[sl] @ eta
        else:
            sin_d = -(math.cos(alpha) * nx + math.sin(alpha) * nz)
        unsteady = bool(self.piston_order) and (q != 0.0 or eta_dot is not None)
        p, a_l = self._pressure_at(mach, gamma, sin_d, p_inf, a_inf, unsteady)
        if unsteady:
            wn = q * self._wq[sl]
            if eta_dot is not None:
                wn = wn + self._wphi[sl] @ eta_dot
            p = self._piston(p, a_l, wn, gamma)
        return p, (nx, nz, z, dx)

    def _panel_forces(self, p, p_inf, sl, geom):
        nx, nz, z, dx = geom
        fa = -(p - p_inf) * self._area[sl]  # force per panel = fa * n
        fzp = fa * nz
        gen = fzp @ self.phi_panels_[sl] if self.n_modes_ else np.zeros(0)
        return float(fa @ nx), float(fzp.sum()), float(fa @ (z * nx) - fzp @ dx), gen

    def _ring_pressure(self, mach, p_inf, a_inf, gamma, alpha, q, eta, eta_dot):
        """Body panels on the (ring, azimuth) grid: per-ring rotation, per-panel lookups.

        On ring i, ``n_x = a_i``, ``n_z = b_i cos(phi_j)``, ``z = -r_i cos(phi_j)``; a
        ring rotates rigidly by ``th_i = -w'(x_i)`` (Euler-Bernoulli), so the local
        inclination is ``sin(delta) = -(a_i cos(alpha + th_i) + b_i cos(phi_j)
        sin(alpha + th_i))``.
        """
        if eta is not None:
            slope = self._rdphi @ eta
            t = alpha - slope
            sin_d = (np.cos(t)[:, None] * self._gnx + np.sin(t)[:, None] * self._gnz).ravel()
            ring = (slope, self._rphi @ eta)
        else:
            sin_d = math.cos(alpha) * self._snx + math.sin(alpha) * self._snz
            ring = None
        unsteady = bool(self.piston_order) and (q != 0.0 or eta_dot is not None)
        p, a_l = self._pressure_at(mach, gamma, sin_d, p_inf, a_inf, unsteady)
        if unsteady:
            wn = q * self._wq_body
            if eta_dot is not None:
                wn = wn + self._wphi_body @ eta_dot
            p = self._piston(p, a_l, wn, gamma)
        return p, ring

    def _ring_forces(self, p, p_inf, ring):
        """Integrated loads from the azimuthal moments S_m = sum_j dp_ij cos^m(phi_j)."""
        sm = (p - p_inf).reshape(self._n_rings, -1) @ self._cmat  # (n_x, 3)
        if ring is None:
            out = sm.ravel() @ self._kmat[0]
        else:
            slope, w = ring
            c, s = np.cos(slope), -np.sin(slope)
            basis = np.stack([c, s, w * c, w * s, slope * s, slope * c])  # (6, n_x)
            out = (basis[:, :, None] * sm).ravel() @ self._kmat.reshape(-1, self._kmat.shape[-1])
        return float(out[0]), float(out[1]), float(out[2]), out[3:]

    def _ring_setup(self, m, modes, length):
        """Precompute the body ring data and the load-integration matrix ``K``.

        ``K[b, i, m, o]``: contribution of basis ``b`` in (c, s, w c, w s, w' s, w' c)
        of ring ``i`` times ``S_m`` to output ``o`` in (F_x, F_z, M, Q_1..Q_k), where
        ``c = cos(th)``, ``s = sin(th)``, ``th = -w'``: a ring of the deflected body is the
        undeformed ring shifted by ``w`` and rotated by ``th`` about the y axis (its normals
        rotate with it), so every load is linear in these six bases.
        """
        nb = m.n_x * m.n_phi
        self._n_body, self._n_rings = nb, m.n_x
        first = np.arange(m.n_x) * m.n_phi
        cphi = np.cos(m.phi[: m.n_phi])
        self._cmat = np.stack([np.ones(m.n_phi), cphi, cphi**2], axis=1)
        a = m.normals[first, 0].copy()
        b = m.normals[first, 2] / cphi[0]
        self._ring_b = b
        r = -m.centroids[first, 2] / cphi[0]
        dx = self._dx[first]
        area = m.areas[first]
        self._gnx = -np.broadcast_to(a[:, None], (m.n_x, m.n_phi)).copy()
        self._gnz = -(b[:, None] * cphi[None, :])
        self._snx, self._snz = self._gnx.ravel(), self._gnz.ravel()
        if modes is not None:
            self._rphi, self._rdphi = modes.at(np.clip(m.x[first], 0.0, length))
        else:
            self._rphi = self._rdphi = np.zeros((m.n_x, 0))
        k = self._rphi.shape[1]
        K = np.zeros((6, m.n_x, 3, 3 + k))
        ph = self._rphi
        K[0, :, 0, 0] = -area * a
        K[0, :, 1, 1] = -area * b
        K[0, :, 1, 2] = area * (r * a + dx * b)
        K[0, :, 1, 3:] = -(area * b)[:, None] * ph
        K[1, :, 1, 0] = -area * b
        K[1, :, 0, 1] = area * a
        K[1, :, 2, 2] = area * r * b
        K[1, :, 0, 2] = -area * dx * a
        K[1, :, 0, 3:] = (area * a)[:, None] * ph
        K[2, :, 0, 2] = -area * a
        K[3, :, 1, 2] = -area * b
        K[4, :, 1, 2] = -area * r * a
        K[5, :, 2, 2] = area * r * b
        self._kmat = K.reshape(6, -1, 3 + k)


_TAB_M0 = 1.0
_TAB_DM = 0.01
_TAB_N = 1601
_TAB_H = 0.5 * (_TAB_N - 1)
_TAB_S = np.linspace(-1.0, 1.0, _TAB_N)


def _sin_max_deflection(mach, gamma):
    """sin(theta_max(M)) with scalar math (hot path of the table lookup)."""
    m2 = mach * mach
    gp = gamma + 1.0
    root = math.sqrt(gp * (gp * m2 * m2 / 16.0 + (gamma - 1.0) * m2 / 2.0 + 1.0))
    s2 = gp * m2 / 4.0 - 1.0 + root
    s2 = min(max(s2 / (gamma * m2), 0.0), 1.0)
    beta = math.asin(math.sqrt(s2))
    tan_t = 2.0 / math.tan(beta) * (m2 * s2 - 1.0) / (m2 * (gamma + math.cos(2.0 * beta)) + 2.0)
    return math.sin(math.atan(tan_t))


@functools.lru_cache(maxsize=4096)
def _tangent_cone_onset(mach, gamma):
    """Inclination where the tangent-cone Cp reaches the normal-shock static Cp (bisection)."""
    cp_ns = 2.0 * (2.0 * gamma / (gamma + 1.0) * (mach * mach - 1.0)) / (gamma * mach * mach)
    lo, hi = 1e-6, 0.5 * math.pi
    if float(gd.tangent_cone_cp(mach, hi, gamma)) <= cp_ns:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if float(gd.tangent_cone_cp(mach, mid, gamma)) < cp_ns:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _tangent_cone_blunt_cp(mach, delta, gamma):
    """Tangent-cone Cp up to the normal-shock static pressure, then a Newtonian rise to Cp_max.

    Rasmussen's tangent-cone fit is a small-angle hypersonic-similarity result; at large
    inclinations it grows without bound (Cp ~ 2.9 at 90 deg, Mach 3, i.e. 1.7 times the
    stagnation pressure). Past ``delta*``, where it reaches the static pressure behind a
    normal shock (the largest static pressure behind any shock; 47 deg at Mach 3), the
    panel is a blunt, locally stagnating element: ``Cp = Cp*(delta*) + (Cp_max - Cp*)
    (sin^2 delta - sin^2 delta*) / (1 - sin^2 delta*)``, continuous, monotone and equal to
    the pitot value at 90 deg (modified Newtonian's ``sin^2`` shape).
    """
    delta = np.asarray(delta, dtype=float)
    d_star = _tangent_cone_onset(float(mach), float(gamma))
    cp_max = (_pitot_ratio(mach, gamma) - 1.0) / (0.5 * gamma * mach * mach)
    cp_star = float(gd.tangent_cone_cp(mach, d_star, gamma))
    s2, s2_star = np.sin(delta) ** 2, math.sin(d_star) ** 2
    if s2_star >= 1.0:
        return gd.tangent_cone_cp(mach, delta, gamma)
    blunt = cp_star + (cp_max - cp_star) * (s2 - s2_star) / (1.0 - s2_star)
    return np.where(delta <= d_star, gd.tangent_cone_cp(mach, delta, gamma), blunt)


def _pitot_ratio(mach, gamma):
    """Stagnation pressure behind a normal shock over free-stream static pressure."""
    m2 = mach * mach
    a = ((gamma + 1.0) ** 2 * m2 / (4.0 * gamma * m2 - 2.0 * (gamma - 1.0))) ** (
        gamma / (gamma - 1.0)
    )
    return a * (1.0 - gamma + 2.0 * gamma * m2) / (gamma + 1.0)


def static_margin(
    aero: AeroModel,
    mach,
    p_inf,
    T_inf,
    alpha=0.0,
    eta=None,
    *,
    dalpha=0.25 * math.pi / 180.0,
    gamma=1.4,
) -> dict:
    """Compute the static margin (Eq. 7.2) and neutral-point margin at one state.

    ``SM = (x_cp - x_cg)/L_ref`` with ``x_cp = x_cg - M/N`` (Eq. 7.2; > 0 stable).
    Where ``|C_N| < 1e-6`` (undeformed vehicle at alpha = 0) the centre of
    pressure is taken as its limit, the neutral point ``-dCm/dCN``.

    Returns
    -------
    dict
        ``static_margin``, ``neutral_point_margin`` (``-dCm/dCN`` by central
        differences in alpha), ``x_cp``, and the loads' ``CN``, ``Cm``.
    """
    ld = aero.loads(mach, p_inf, T_inf, alpha, 0.0, eta, None, gamma=gamma)
    hi = aero.loads(mach, p_inf, T_inf, alpha + dalpha, 0.0, eta, None, gamma=gamma)
    lo = aero.loads(mach, p_inf, T_inf, alpha - dalpha, 0.0, eta, None, gamma=gamma)
    npm = -(hi.Cm - lo.Cm) / (hi.CN - lo.CN)
    sm = -ld.Cm / ld.CN if abs(ld.CN) >= 1e-6 else npm
    return {
        "static_margin": float(sm),
        "neutral_point_margin": float(npm),
        "x_cp": aero.x_cg_ + sm * aero.l_ref_,
        "CN": ld.CN,
        "Cm": ld.Cm,
    }


def static_sweep(
    vehicle=None,
    *,
    mach=3.0,
    altitude=12192.0,
    alphas_deg=None,
    tip_deflections=(0.0, 0.01, 0.03, 0.05),
    sigmas=(0.0, 0.25, 0.5, 0.75, 1.0),
    sigma_tip_deflections=(0.01, 0.03, 0.05),
    f1_hz=25.0,
    s_ref=1.0,
    n_x=60,
    n_phi=16,
    windward="shock-expansion",
    progress=False,
) -> pd.DataFrame:
    """Tabulate the static aerodynamics of Sec. 7.2.1 (Figs. 7.3 and 7.4) as one table.

    Two studies at Mach 3, 40 kft (12.19 km), alpha 0-60 deg, first bending mode only:

    - ``study == "deflection"`` (Fig. 7.3): Configuration 1, nose-tip deflection of
      0/1/3/5 % of the length (positive = nose up).
    - ``study == "sigma"`` (Fig. 7.4): mode shapes blended from Configuration 1
      (sigma 0) to 2 (sigma 1) by Eq. 7.1 at *constant modal amplitude* (constant
      strain energy at 25 Hz, as the dissertation states): the amplitude gives
      1/3/5 % tip deflection on Configuration 1.

    Coefficients use ``s_ref`` (default 1 m^2, Sec. 7.2.1) and L_ref = 3 m; Cm is
    about the c.g.; ``static_margin`` is Eq. 7.2 (see :func:`static_margin`).

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default ``Vehicle.baseline()``.
    mach, altitude : float
    alphas_deg : array_like, optional
        Default 0, 2.5, ..., 60.
    tip_deflections, sigmas, sigma_tip_deflections : sequences
    f1_hz : float, default 25
    s_ref : float, default 1.0
    n_x, n_phi : int
    windward : str
    progress : bool, default False
        Show a tqdm bar.

    Returns
    -------
    pandas.DataFrame
        Columns: study, sigma, tip_deflection, tip_deflection_sigma0, alpha_deg,
        CL, CD, Cm, CN, CA, x_cp, static_margin, neutral_point_margin, s_ref, l_ref,
        mach, altitude.
    """
    if vehicle is None:
        vehicle = Vehicle.baseline()
    alphas = np.arange(0.0, 60.01, 2.5) if alphas_deg is None else np.asarray(alphas_deg, float)
    if alphas.ndim != 1 or alphas.size == 0 or not np.all(np.isfinite(alphas)):
        raise ValueError(f"`alphas_deg` must be a non-empty 1-D finite array; got {alphas_deg!r}.")
    if np.any(np.abs(alphas) > 89.0):
        raise ValueError(f"`alphas_deg` must be within [-89, 89]; got {alphas_deg!r}.")
    atm = atmosphere(altitude)
    p, T = atm.pressure, atm.temperature
    base = BeamStructure(vehicle, config=1, f1_hz=f1_hz).modes(1)

    jobs = []
    for tip in tip_deflections:
        jobs.append(
            ("deflection", 0.0, base, base.eta_for_tip_deflection(tip, vehicle.length), tip)
        )
    for sg in sigmas:
        modes = BeamStructure(vehicle, config=1, sigma=sg, f1_hz=f1_hz).modes(1)
        for tip in sigma_tip_deflections:
            eta = base.eta_for_tip_deflection(tip, vehicle.length)
            jobs.append(("sigma", float(sg), modes, eta, tip))
    rows = []
    it = jobs
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(jobs, desc="static sweep")
    cache = {}
    for study, sg, modes, eta, tip in it:
        key = id(modes)
        if key not in cache:
            cache[key] = AeroModel(
                vehicle, modes, n_x=n_x, n_phi=n_phi, windward=windward, s_ref=s_ref
            )
        aero = cache[key]
        tip_actual = float(modes.shapes[0] @ eta)
        for a in alphas:
            ar = math.radians(float(a))
            ld = aero.loads(mach, p, T, ar, 0.0, eta)
            sm = static_margin(aero, mach, p, T, ar, eta)
            rows.append(
                {
                    "study": study,
                    "sigma": sg,
                    "tip_deflection": tip_actual / vehicle.length,
                    "tip_deflection_sigma0": float(tip),
                    "alpha_deg": float(a),
                    "CL": ld.CL,
                    "CD": ld.CD,
                    "Cm": ld.Cm,
                    "CN": ld.CN,
                    "CA": ld.CA,
                    "x_cp": sm["x_cp"],
                    "static_margin": sm["static_margin"],
                    "neutral_point_margin": sm["neutral_point_margin"],
                    "s_ref": aero.s_ref_,
                    "l_ref": aero.l_ref_,
                    "mach": float(mach),
                    "altitude": float(altitude),
                }
            )
    return pd.DataFrame(rows)

"""3-D steady panel loads: incidence AND sideslip, bending in both planes, three jets.

This extends :class:`~fsji_cases.vehicle.aero.AeroModel` (shock-expansion + local
piston theory, dissertation Sec. 2.1) from the pitch plane to any flow direction,
as the 9-input steady model of dissertation Sec. 6.1 (Tables 6.1, 6.2) needs.

Public API (stable; the steady ROM of the rom study is built on it)
---------------------------------------------------------------
``AeroModel3D(vehicle, modes, **AeroModel_options)``, then::

    ld = model.loads_altitude(altitude, mach, alpha, beta,
                     eta=..., eta_lat=...,            # modal displacements (k,) each
                     jets={"attitude": p0, "divert": p0, "divert_2": p0})  # Pa, signed
    ld.p_over_q        # (n_panels,) panel pressure / free-stream dynamic pressure
    ld.coefficients    # dict C_X, C_Y, C_Z, C_MX, C_MY, C_MZ (S_ref 0.39 m^2, L_ref 3 m)
    ld.generalized_forces   # (2k,) [longitudinal modes..., lateral modes...] (N sqrt(kg))

``model.table(conditions)`` evaluates a DataFrame of conditions (columns
``altitude, mach, alpha, beta`` and optionally ``tip_long, tip_lat`` (fractions of
L), ``eta_0.. / eta_lat_0..``, ``attitude, divert, divert_2`` (Pa)) and returns one
row of coefficients and generalized forces per condition (``pressures=True`` also
returns the (n_conditions, n_panels) p/q matrix). Angles are in radians. For
many conditions at once, ``UnsteadyLoads(model, memory=False,
jet_transient=None).simulate(columns, dt=1.0)`` (:mod:`fsji_cases.vehicle.unsteady`)
evaluates the same loads vectorized over the rows.

Conventions
-----------
* Geometry and panel data live in the vehicle's axes (x aft, y starboard, z up;
  :mod:`fsji_cases.vehicle.geometry`). The six coefficients are given in the
  dissertation's body frame (Sec. 6.1: x out of the nose, y starboard, z down,
  right-handed): ``C_X = -F_x/(q S)``, ``C_Y = F_y/(q S)``, ``C_Z = -F_z/(q S)``,
  ``C_MX = -M_x/(q S L)`` (roll, starboard down > 0), ``C_MY = M_y/(q S L)``
  (pitch, nose up > 0), ``C_MZ = -M_z/(q S L)`` (yaw, nose to starboard > 0),
  moments about the c.g. on the axis. Today's names are kept: ``CN = -C_Z``,
  ``CA = -C_X``, ``Cm = C_MY``; ``CL = CN cos a - CA sin a`` and
  ``CD = CN sin a + CA cos a`` (stability axes).
* Flow direction. ``angles="polar"`` (default) reads ``(alpha, beta)`` as the
  polar chart of total incidence ``sigma`` and roll ``phi_r`` that the dissertation
  uses for Tables 6.1 -> 6.2 (and :mod:`romkit.sampling` implements):
  ``alpha = sigma cos(phi_r)``, ``beta = sigma sin(phi_r)``, so ``sigma =
  hypot(alpha, beta)`` and the free stream in vehicle axes is
  ``V/|V| = (cos sigma, -sin sigma sin phi_r, sin sigma cos phi_r)``.
  ``angles="aircraft"`` reads them as the usual aerodynamic angles,
  ``V/|V| = (cos a cos b, -sin b, sin a cos b)``. Both agree for ``beta = 0``
  (then the direction is exactly today's ``(cos a, 0, sin a)``) and to first order
  in the angles. Positive beta = wind from starboard.
* Lateral bending uses the same beam and mode shapes as the longitudinal plane
  (an axisymmetric beam): ``v(x) = phi(x) @ eta_lat`` toward starboard (+y),
  section rotation ``v'(x)``; the generalized force of lateral mode i is
  ``sum_panels F_y phi_i(x)``, that of longitudinal mode i ``sum F_z phi_i(x)``.
* Jets (Sec. 6.1, Table 6.2): ``attitude``, ``divert`` (= divert 1, +30 deg from
  the bottom ray, negative roll), ``divert_2`` (-30 deg, positive roll), all
  exhausting downward (-z, the dissertation's +z surface). A negative total
  pressure puts the jet on the opposite side: its nozzle rotated by 180 deg about
  the body axis (top surface, exhausting +z). Jet interaction goes through the
  ``pressure_modifier`` (default the semi-empirical
  :class:`~fsji_cases.jet_interaction.JetInteractionModifier`); the jet total
  temperature is ``jet_T0`` (300 K, as in the flight studies). Loads are the
  surface-pressure loads only; the ideal jet thrust is not included (see
  :func:`jet_thrust_loads`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fsji_cases import gasdynamics as gd
from fsji_cases.jet_interaction import JetInteractionModifier
from fsji_cases.vehicle.aero import (
    MACH_MIN,
    P_FLOOR,
    R_AIR,
    AeroModel,
    FlowState,
    JetState,
    _finite_scalar,
    _pitot_ratio,
)
from fsji_cases.vehicle.atmosphere import atmosphere
from fsji_cases.vehicle.crossflow import base_pressure
from fsji_cases.vehicle.flight_schedules import ideal_jet_thrust

__all__ = [
    "ANGLE_CONVENTIONS",
    "COEFFICIENTS",
    "INCIDENCE_TREATMENTS",
    "JET_NAMES",
    "AeroModel3D",
    "FlowState3D",
    "Loads3D",
    "alpha_beta_from_incidence",
    "flow_direction",
    "incidence_roll",
    "jet_thrust_loads",
    "opposite_nozzle",
    "roll_matrix",
]

#: The three reference jets of Sec. 6.1, in the order of Table 6.2.
JET_NAMES = ("attitude", "divert", "divert_2")
#: The six load coefficients (dissertation body frame: x nose, y starboard, z down).
COEFFICIENTS = ("C_X", "C_Y", "C_Z", "C_MX", "C_MY", "C_MZ")
ANGLE_CONVENTIONS = ("polar", "aircraft")
#: Incidence treatments of the body of revolution (:class:`AeroModel3D`, ``incidence``).
INCIDENCE_TREATMENTS = (
    "newtonian-increment",
    "cone-leeward-nose",
    "cone-leeward",
    "cone-nose",
    "slender-body",
    "local-inclination",
)
#: The treatments built on the Newtonian increment (its crossflow share, its rate terms).
_NEWTONIAN_FAMILY = ("newtonian-increment", "cone-leeward-nose", "cone-leeward", "cone-nose")
#: Dissertation frame from vehicle axes (x aft, y starboard, z up): rotation by pi about y.
_TO_DISSERTATION = np.array([-1.0, 1.0, -1.0])


def flow_direction(alpha, beta=0.0, angles="polar") -> np.ndarray:
    """Return the unit free-stream direction in vehicle axes (x aft, y starboard, z up).

    Parameters
    ----------
    alpha, beta : float
        Angle of attack and sideslip (rad); see the module docstring for ``angles``.
    angles : {"polar", "aircraft"}

    Returns
    -------
    ndarray (3,)
        ``(cos a, 0, sin a)`` exactly when ``beta == 0`` (either convention).
    """
    if angles not in ANGLE_CONVENTIONS:
        raise ValueError(f"`angles` must be one of {ANGLE_CONVENTIONS}; got {angles!r}.")
    a = _finite_scalar(alpha, "alpha")
    b = _finite_scalar(beta, "beta")
    if b == 0.0:
        return np.array([math.cos(a), 0.0, math.sin(a)])
    if angles == "aircraft":
        cb = math.cos(b)
        return np.array([math.cos(a) * cb, -math.sin(b), math.sin(a) * cb])
    sigma = math.hypot(a, b)
    s = math.sin(sigma) / sigma
    return np.array([math.cos(sigma), -b * s, a * s])


def incidence_roll(alpha, beta=0.0, angles="polar") -> tuple[float, float]:
    """Total incidence ``sigma`` in [0, pi] and roll ``phi_r`` of a flow direction (rad).

    ``V = (cos sigma, -sin sigma sin phi_r, sin sigma cos phi_r)``: the flow at
    (sigma, phi_r) is the flow at (alpha = sigma, beta = 0) rotated by ``phi_r``
    about the body axis (:func:`roll_matrix`).
    """
    v = flow_direction(alpha, beta, angles)
    sigma = math.atan2(math.hypot(v[1], v[2]), v[0])
    roll = math.atan2(-v[1], v[2]) if sigma > 0 else 0.0
    return sigma, roll


def alpha_beta_from_incidence(sigma, roll, angles="polar") -> tuple[float, float]:
    """Invert :func:`incidence_roll` (rad); polar: ``(sigma cos phi_r, sigma sin phi_r)``."""
    sigma = _finite_scalar(sigma, "sigma")
    roll = _finite_scalar(roll, "roll")
    if angles == "polar":
        return sigma * math.cos(roll), sigma * math.sin(roll)
    if angles != "aircraft":
        raise ValueError(f"`angles` must be one of {ANGLE_CONVENTIONS}; got {angles!r}.")
    v = np.array([math.cos(sigma), -math.sin(sigma) * math.sin(roll)])
    vz = math.sin(sigma) * math.cos(roll)
    beta = math.asin(max(-1.0, min(1.0, -v[1])))
    return math.atan2(vz, v[0]), beta


def roll_matrix(angle) -> np.ndarray:
    """Rotation about the body x axis by ``angle`` (rad), vehicle axes: z -> (-sin, cos)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def opposite_nozzle(nozzle):
    """Return the nozzle rotated by 180 deg about the body axis (negative throttle, Table 6.2)."""
    d = tuple(float(v) for v in nozzle.direction)
    return dataclasses.replace(
        nozzle,
        name=f"{nozzle.name}_opposite",
        phi=float(np.remainder(nozzle.phi + math.pi, 2.0 * math.pi)),
        direction=(d[0], -d[1], -d[2]),
    )


@dataclass(frozen=True)
class FlowState3D(FlowState):
    """:class:`FlowState` plus sideslip and the unit flow ``direction`` (vehicle axes)."""

    beta: float = 0.0
    direction: tuple = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class Loads3D:
    """Steady 3-D loads at one flight condition.

    Attributes
    ----------
    force, moment : ndarray (3,)
        Surface-pressure force (N) and moment about the c.g. (N m), vehicle axes
        (x aft, y starboard, z up).
    coefficients : dict
        ``C_X, C_Y, C_Z, C_MX, C_MY, C_MZ`` in the dissertation body frame, plus
        ``CN, CA, Cm, CL, CD`` (module docstring).
    generalized_forces : ndarray (2k,)
        Longitudinal modes then lateral modes.
    panel_pressure, p_over_q, cp : ndarray (n_panels,)
        Pressure (Pa), ``p / q_inf`` and ``(p - p_inf) / q_inf``.
    dynamic_pressure, p_inf, mach : float
    s_ref, l_ref : float
    """

    force: np.ndarray
    moment: np.ndarray
    coefficients: dict
    generalized_forces: np.ndarray
    panel_pressure: np.ndarray
    p_over_q: np.ndarray
    cp: np.ndarray
    dynamic_pressure: float
    p_inf: float
    mach: float
    s_ref: float
    l_ref: float

    def __getattr__(self, name):
        # C_X ... CD as attributes
        coeffs = self.__dict__.get("coefficients")
        if coeffs is not None and name in coeffs:
            return coeffs[name]
        raise AttributeError(name)


@dataclass(frozen=True)
class _PanelState:
    """Quasi-steady per-panel state (before piston rate terms and jets)."""

    sin_d: np.ndarray
    p: np.ndarray
    a_l: np.ndarray
    normals: np.ndarray  # deformed
    positions: np.ndarray  # deformed, relative to the c.g.
    mach: float
    p_inf: float
    a_inf: float
    gamma: float
    direction: np.ndarray


class AeroModel3D(AeroModel):
    """Shock-expansion + local piston theory at any flow direction, bending in two planes.

    Parameters
    ----------
    vehicle, modes
        As :class:`AeroModel`; the modes serve both bending planes.
    angles : {"polar", "aircraft"}, default "polar"
        Meaning of ``(alpha, beta)`` (module docstring).
    jet_T0 : float, default 300
        Jet total temperature (K).
    windward : str, default "tangent-cone"
        Windward kernel (:class:`AeroModel`). The tangent cone is the default of this
        CFD stand-in: the project's axisymmetric rhoCentralFoam cases put its forebody
        axial force within 5-10 % where the tangent wedge ("shock-expansion", the
        dissertation's Ch. 7 model) is 67-136 % high.
    crossflow : bool or ViscousCrossflow, default True
        Viscous crossflow (:mod:`fsji_cases.vehicle.crossflow`); False switches it off.
    incidence : str, default "newtonian-increment"
        How the body of revolution carries incidence, one of ``INCIDENCE_TREATMENTS``
        (fin panels always use the local-inclination kernels, the strip theory of a
        thin supersonic plate).
        Each body panel has its body slope ``delta_0`` (its inclination at zero
        incidence, ``sin delta_0 = -n_x``) and its local inclination ``delta`` in the
        actual flow (incidence, sideslip, elastic slope).

        * ``"newtonian-increment"`` (default): the axisymmetric pressure from the
          windward kernel at the body slope plus the incidence increment of modified
          Newtonian theory (Lees, 1955; e.g. Anderson, *Hypersonic and
          High-Temperature Gas Dynamics*, Ch. 3),
          ``Cp = Cp_kernel(delta_0) + Cp_max [sin^2 delta^+ - sin^2 delta_0^+]``
          (``^+``: shadowed panels count zero), capped at the pitot pressure. In the
          thin limit the increment is ``2 Cp_max alpha r' cos(phi)``, slender-body
          theory's linear pressure (Cp_max / 2 of it: 0.88 at Mach 3), and a cylinder
          gets the Newtonian ``sin^2`` crossflow load instead of strip-theory lift.
          The project's 3-D Euler of the baseline body supports it against the other
          two (docs/reproduction.md, CFD section). Rates (pitch, yaw, roll, modal
          velocity) enter the same increment as ``sin delta -> sin delta + w/V``
          (unsteady Newtonian impact theory; the slender-body option likewise), not
          as piston theory; the fins keep piston theory.
        * ``"cone-leeward-nose"``: the Newtonian increment, except on the leeward
          side of the nose (the rings ahead of the first ring of zero body slope,
          where ``delta < delta_0``): there the windward kernel at the local
          inclination, i.e. the tangent cone of half-angle ``delta`` (each leeward
          meridian of a cone at incidence taken as the cone of its own inclination,
          the tangent-cone idea that the cone-at-incidence tables of Sims, NASA
          SP-3007, 1964, check), and the leeward (Prandtl-Meyer) kernel where
          ``delta < 0``. Continuous at ``delta = delta_0`` (both give the body-slope
          pressure); the windward side, the cylinder and the flare are those of
          ``"newtonian-increment"``. The nose expands on its leeward side as in the
          3-D Euler instead of stopping at the Newtonian shadow value.
        * ``"cone-leeward"``: the same on the leeward side of every panel of positive
          body slope (nose and flare).
        * ``"cone-nose"``: the nose on both sides at the tangent cone of its local
          inclination (the cone at ``delta_0 + alpha cos(phi)`` to first order) instead
          of the Newtonian increment; cylinder and flare as ``"newtonian-increment"``.
        * ``"slender-body"``: ``Cp = Cp_kernel(delta_0) + 4 sin(delta_0) (sin delta -
          sin delta_0)``, the linear pressure of slender-body theory (``4 alpha r'
          cos(phi)`` in the thin limit); no load on a cylinder.
        * ``"local-inclination"``: every panel at its local inclination with the
          windward / leeward kernels (the 2-D :class:`AeroModel`'s treatment,
          dissertation Sec. 2.1), which gives a cylinder at incidence strip-theory lift.

        The three ``cone-*`` options keep the default's cylinder, so the viscous crossflow
        counts the same Newtonian crossflow share as inviscid, and their rate terms enter
        the same way (``sin delta -> sin delta + w/V``). They are measured against the 3-D
        Euler in ``benchmarks/bench_body_incidence.py``; none is the default
        (docs/reproduction.md, Vehicle section).
    pressure_modifier : callable, optional
        Default :class:`~fsji_cases.jet_interaction.JetInteractionModifier` ().
    **kwargs
        The other :class:`AeroModel` options (``n_x``, ``n_phi``, ``leeward``,
        ``piston_order``, ``s_ref``, ``l_ref``, ``tabulated``).

    Examples
    --------
    >>> from fsji_cases.vehicle import Vehicle
    >>> m = AeroModel3D(Vehicle.baseline())
    >>> ld = m.loads_altitude(21300.0, 3.0, 0.05, 0.02)
    >>> ld.coefficients["C_Z"] < 0 and ld.coefficients["C_Y"] < 0
    True
    """

    def __init__(
        self,
        vehicle,
        modes=None,
        *,
        angles="polar",
        jet_T0=300.0,
        windward="tangent-cone",
        crossflow=True,
        incidence="newtonian-increment",
        **kwargs,
    ):
        if incidence not in INCIDENCE_TREATMENTS:
            raise ValueError(
                f"`incidence` must be one of {INCIDENCE_TREATMENTS}; got {incidence!r}."
            )
        self.incidence = incidence
        self._body_rows = {}
        kwargs["windward"] = windward
        kwargs["crossflow"] = crossflow
        if kwargs.get("pressure_modifier") is None:
            kwargs["pressure_modifier"] = JetInteractionModifier()
        super().__init__(vehicle, modes, **kwargs)
        if angles not in ANGLE_CONVENTIONS:
            raise ValueError(f"`angles` must be one of {ANGLE_CONVENTIONS}; got {angles!r}.")
        self.angles = angles
        self.jet_T0 = _finite_scalar(jet_T0, "jet_T0")
        if self.jet_T0 <= 0:
            raise ValueError(f"`jet_T0` must be > 0 K; got {jet_T0!r}.")
        m = self.mesh_
        self._n0 = np.ascontiguousarray(m.normals)
        rel = m.centroids.copy()
        rel[:, 0] -= self.x_cg_
        self._r0 = rel
        first = np.arange(m.n_x) * m.n_phi
        self._ring_first = first
        nb = m.n_x * m.n_phi
        self._xf_n0 = np.ascontiguousarray(m.normals[:nb].reshape(m.n_x, m.n_phi, 3))
        self._xf_area = m.areas[:nb].reshape(m.n_x, m.n_phi)
        self._xf_nr = np.sqrt(np.maximum(1.0 - self._xf_n0[..., 0] ** 2, 0.0))
        self._sin_body = np.ascontiguousarray(-m.normals[:nb, 0])  # sin(delta_0)
        self._sin_body_plus2 = np.maximum(self._sin_body, 0.0) ** 2
        # the nose: the rings ahead of the first ring of zero (or negative) body slope
        s0_ring = self._sin_body[first]
        flat = np.flatnonzero(s0_ring <= 1e-9)
        self._n_nose = int(flat[0] if flat.size else m.n_x) * m.n_phi
        self._nozzles = {n: vehicle.jets[n] for n in JET_NAMES if n in vehicle.jets}
        self._opposite = {n: opposite_nozzle(z) for n, z in self._nozzles.items()}

    # -- inputs --------------------------------------------------------------
    def _modal(self, eta, name):
        if eta is None:
            return None
        k = self.n_modes_
        if k == 0:
            raise ValueError(f"`{name}` given but the model has no `modes`.")
        arr = np.asarray(eta, dtype=float).reshape(-1)
        if arr.shape != (k,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"`{name}` must be {k} finite modal values; got {eta!r}.")
        return arr

    def jet_states(self, jets) -> list:
        """``JetState`` list from ``{name: signed p0 (Pa)}`` or a 3-sequence (Table 6.2 order).

        Zero (or None) is off; a negative value fires the opposite-side nozzle.
        """
        if jets is None:
            return []
        if not hasattr(jets, "items"):
            vals = list(np.asarray(jets, dtype=float).reshape(-1))
            if len(vals) != len(JET_NAMES):
                raise ValueError(
                    f"`jets` as a sequence must give {len(JET_NAMES)} total pressures "
                    f"{JET_NAMES} (Pa); got {jets!r}."
                )
            jets = dict(zip(JET_NAMES, vals, strict=True))
        out = []
        for name, p0 in jets.items():
            if name not in self._nozzles:
                raise ValueError(f"Unknown jet {name!r}; the vehicle has {tuple(self._nozzles)}.")
            if p0 is None:
                continue
            p0 = _finite_scalar(p0, f"jets[{name!r}]")
            if p0 == 0.0:
                continue
            nozzle = self._nozzles[name] if p0 > 0 else self._opposite[name]
            out.append(JetState(nozzle, abs(p0), self.jet_T0))
        return out

    def _free_stream(self, altitude, mach, p_inf, T_inf, gamma):
        mach = _finite_scalar(mach, "mach")
        if mach <= MACH_MIN:
            raise ValueError(f"`mach` must be > {MACH_MIN} (supersonic range); got {mach}.")
        if altitude is not None:
            atm = atmosphere(_finite_scalar(altitude, "altitude"))
            p_inf, T_inf = float(atm.pressure), float(atm.temperature)
        p_inf = _finite_scalar(p_inf, "p_inf")
        T_inf = _finite_scalar(T_inf, "T_inf")
        if p_inf <= 0 or T_inf <= 0:
            raise ValueError(f"`p_inf` and `T_inf` must be > 0; got p_inf={p_inf}, T_inf={T_inf}.")
        gamma = _finite_scalar(gamma, "gamma")
        if gamma <= 1.0:
            raise ValueError(f"`gamma` must be > 1; got {gamma}.")
        return mach, p_inf, T_inf, gamma

    # -- kernels ---------------------------------------------------------------
    def _body_ratio(self, mach, gamma):
        """``p/p_inf`` of the body panels at their body slope (zero incidence), cached."""
        key = (float(mach), float(gamma))
        row = self._body_rows.get(key)
        if row is None:
            row = super()._pressure_at(mach, gamma, self._sin_body, 1.0, 1.0, False)[0]
            if len(self._body_rows) > 4096:
                self._body_rows.clear()
            self._body_rows[key] = row
        return row

    def _pressure_at(self, mach, gamma, sin_d, p_inf, a_inf, need_a):
        """Panel pressure (Pa) and local sound speed (m/s) at local inclinations ``sin_d``.

        ``sin_d`` (..., n_panels): the body panels follow ``self.incidence`` (class
        docstring), the fin panels the local-inclination kernels.
        """
        if self.incidence == "local-inclination":
            return super()._pressure_at(mach, gamma, sin_d, p_inf, a_inf, need_a)
        sin_d = np.asarray(sin_d, dtype=float)
        nb = self._n_body
        if sin_d.shape[-1] != self.mesh_.n_panels:
            raise ValueError(
                f"`sin_d` must have the {self.mesh_.n_panels} panels last; got {sin_d.shape} "
                f"(with incidence={self.incidence!r} a body panel's pressure depends on its "
                "body slope; incidence='local-inclination' has panel-independent kernels)."
            )
        ratio = self._body_incidence_ratio(mach, gamma, sin_d[..., :nb])
        p = ratio * p_inf
        a_l = None
        if need_a:
            a_l = a_inf * np.sqrt(gd.rankine_hugoniot_temperature_ratio(ratio, gamma))
        if nb < sin_d.shape[-1]:
            pf, af = super()._pressure_at(mach, gamma, sin_d[..., nb:], p_inf, a_inf, need_a)
            p = np.concatenate([p, pf], axis=-1)
            if need_a:
                a_l = np.concatenate([a_l, af], axis=-1)
        return p, a_l

    def _body_incidence_ratio(self, mach, gamma, s):
        """``p/p_inf`` of the body panels at local inclinations ``s = sin(delta)`` (..., n_body).

        The ``incidence`` treatment (class docstring) about the cached body-slope row.
        """
        ratio = self._body_ratio(mach, gamma)
        inc = self.incidence
        if inc == "slender-body":  # Cp increment 4 sin(delta_0) (sin delta - sin delta_0)
            ratio = ratio + 2.0 * gamma * mach * mach * self._sin_body * (s - self._sin_body)
            return np.maximum(ratio, P_FLOOR)
        pitot = _pitot_ratio(mach, gamma)
        sp = np.maximum(s, 0.0)
        ratio = np.minimum(ratio + (pitot - 1.0) * (sp * sp - self._sin_body_plus2), pitot)
        if inc != "newtonian-increment":
            # the tangent cone (or Prandtl-Meyer) at the local inclination on part of the body
            k = self._n_nose if inc != "cone-leeward" else ratio.shape[-1]
            if k:
                sk = np.clip(s[..., :k], -1.0, 1.0)
                local = super()._pressure_at(mach, gamma, sk, 1.0, 1.0, False)[0]
                if inc == "cone-nose":
                    use = np.ones(sk.shape, dtype=bool)
                else:
                    s0 = self._sin_body[:k]
                    use = sk < s0
                    if inc == "cone-leeward":
                        use &= s0 > 1e-9
                ratio = np.array(ratio, dtype=float, copy=True)
                ratio[..., :k] = np.where(use, np.minimum(local, pitot), ratio[..., :k])
        return np.maximum(ratio, P_FLOOR)

    def _rate_pressure(self, p, a_l, sin_d, w, mach, p_inf, velocity, gamma, at_state=False):
        """Panel pressure with the rate normal velocity ``w`` (m/s) added to state ``p``.

        Fin panels (and every panel with ``incidence="local-inclination"``): third-order
        local piston theory about ``(p, a_l)``. Body panels with the Newtonian or
        slender-body treatment: unsteady impact theory (Zartarian, Hsu & Ashley,
        WADD TN 61-71, 1961; Tobak & Wehrend, NACA TN 3788, 1956, for cones), the
        surface's normal velocity changes the local inclination of the relative flow,
        ``sin(delta) -> sin(delta) + w/V``, in the *same* increment as the steady
        model: ``p + p_inf [r(s + w/V) - r(s)]`` with ``r`` of
        :meth:`_body_incidence_ratio` (``velocity`` = V, the free-stream speed).
        ``mach``, ``p_inf``, ``velocity`` are scalars (one free stream).
        ``at_state=True``: the body part of ``p`` is the steady ``p_inf r(s)`` itself
        (no memory), so the result there is ``p_inf r(s + w/V)`` directly.
        """
        if self.incidence == "local-inclination":
            return self._piston(p, a_l, w, gamma)
        nb = self._n_body
        out = np.array(p, dtype=float, copy=True)
        if out.shape[-1] > nb:
            out[..., nb:] = self._piston(p[..., nb:], a_l[..., nb:], w[..., nb:], gamma)
        s = sin_d[..., :nb]
        wb = w[..., :nb]
        r1 = self._body_incidence_ratio(mach, gamma, s + wb / velocity)
        if at_state:
            out[..., :nb] = p_inf * r1
        else:
            dr = r1 - self._body_incidence_ratio(mach, gamma, s)
            out[..., :nb] = np.maximum(p[..., :nb] + p_inf * dr, P_FLOOR * p_inf)
        return out

    def panel_state(
        self, mach, p_inf, T_inf, alpha, beta=0.0, eta=None, eta_lat=None, *, gamma=1.4
    ) -> _PanelState:
        """Quasi-steady panel pressures and local sound speed (no rates, no jets)."""
        eta = self._modal(eta, "eta")
        eta_lat = self._modal(eta_lat, "eta_lat")
        v = flow_direction(alpha, beta, self.angles)
        n = self._n0
        r = self._r0
        if eta is not None or eta_lat is not None:
            n = n.copy()
            r = r.copy()
        if eta is not None:  # longitudinal: rotation in the x-z plane by w'(x)
            s = self.dphi_panels_ @ eta
            c, sn = np.cos(s), np.sin(s)
            nx, nz = n[:, 0] * c - n[:, 2] * sn, n[:, 2] * c + n[:, 0] * sn
            n[:, 0], n[:, 2] = nx, nz
            r[:, 0] = r[:, 0] - r[:, 2] * s
            r[:, 2] = r[:, 2] + self.phi_panels_ @ eta
        if eta_lat is not None:  # lateral: rotation in the x-y plane by v'(x)
            s = self.dphi_panels_ @ eta_lat
            c, sn = np.cos(s), np.sin(s)
            nx, ny = n[:, 0] * c - n[:, 1] * sn, n[:, 1] * c + n[:, 0] * sn
            n[:, 0], n[:, 1] = nx, ny
            r[:, 0] = r[:, 0] - r[:, 1] * s
            r[:, 1] = r[:, 1] + self.phi_panels_ @ eta_lat
        sin_d = -((v[0] * n[:, 0] + v[1] * n[:, 1]) + v[2] * n[:, 2])
        a_inf = math.sqrt(gamma * R_AIR * T_inf)
        p, a_l = self._pressure_at(mach, gamma, sin_d, p_inf, a_inf, True)
        return _PanelState(sin_d, p, a_l, n, r, mach, p_inf, a_inf, gamma, v)

    def crossflow_pressure(self, p, normals, direction, eta, eta_lat, mach, p_inf, gamma=1.4):
        """Panel pressures with the viscous crossflow on the (deformed) body rings.

        Ring i has the axis ``t_i`` of the bent body (rotation by ``w'`` in the x-z plane,
        then ``v'`` in the x-y plane, as :meth:`panel_state`); its crossflow is
        ``V - (V . t_i) t_i`` (``|.| = sin`` of the local incidence).
        """
        if self.crossflow_ is None:
            return p
        nb = self._n_body
        geo = self.crossflow_geometry(direction, eta, eta_lat)
        out = np.array(p, dtype=float, copy=True)
        dp = self.crossflow_increment(geo, out[:nb], mach, p_inf, gamma)
        out[:nb] = self._crossflow_bounds(out[:nb], dp, mach, p_inf, gamma)
        return out

    def crossflow_increment(self, geo, p_body, mach, p_inf, gamma=1.4):
        """Crossflow increments (Pa) of the body panels from :meth:`crossflow_geometry`."""
        ndot, area, sn, n_r, cs = geo
        qdyn = 0.5 * gamma * np.asarray(p_inf) * np.asarray(mach) ** 2
        inviscid = None
        if self.incidence in _NEWTONIAN_FAMILY:
            inviscid = self.newtonian_crossflow_force(ndot, area, sn, cs, mach, qdyn, gamma)
        dp = self.crossflow_.ring_increment(
            ndot, area, sn, mach, qdyn, self.crossflow_eta_, n_r,
            np.asarray(p_body).reshape(ndot.shape), base_pressure(mach, np.asarray(p_inf), gamma),
            inviscid,
        )  # fmt: skip
        return dp.reshape(*dp.shape[:-2], -1)

    def newtonian_crossflow_force(self, ndot, area, sin_sigma, cos_sigma, mach, qdyn, gamma=1.4):
        """Crossflow force (N) per body ring carried by the Newtonian incidence increment.

        With ``s = sin(delta)`` and ``s_0 = sin(delta_0)`` of a panel (``s = s_0 cos(sigma)
        - sin(sigma) n . e_c`` in the ring's frame), the increment ``Cp_max (s^{+2} -
        s_0^2)`` is its linear (slender-body) part ``2 Cp_max s_0 (s - s_0)`` plus the
        crossflow part ``Cp_max [(s - s_0)^2 - min(s, 0)^2]``; this returns the force of
        the latter along the crossflow, ``sum q Cp A (-n . e_c)`` over each ring. On a
        cylinder it is the Newtonian crossflow drag ``(2/3) Cp_max q D sin^2(sigma)`` per
        unit length, the inviscid share of Allen & Perkins' crossflow drag.
        """
        nr = self._n_rings
        s0 = self._sin_body.reshape(nr, -1)
        s = s0 * np.asarray(cos_sigma)[..., None] - np.asarray(sin_sigma)[..., None] * ndot
        d = s - s0
        neg = np.minimum(s, 0.0)
        mach = np.asarray(mach, dtype=float)
        qd = np.asarray(qdyn, dtype=float)
        cp_max = (_pitot_ratio(mach, gamma) - 1.0) / (0.5 * gamma * mach * mach)
        scale = (cp_max * qd)[..., None] if np.ndim(qd) or np.ndim(cp_max) else cp_max * qd
        return scale * np.sum((d * d - neg * neg) * area * (-ndot), axis=-1)

    def crossflow_geometry(self, direction, eta, eta_lat):
        """``n . e_c``, areas, ring ``sin(sigma)``, ``|n_r|`` and ``cos(sigma)`` of the rings.

        A ring of the bent body is the undeformed ring rotated by ``w'`` in the x-z plane
        and then ``v'`` in the x-y plane (as :meth:`panel_state`), so ``n . e_c`` is the
        undeformed normal dotted with the crossflow direction rotated back into the
        ring's frame, and ``|n_r|`` is the undeformed one. ``direction`` (..., 3) and
        ``eta``/``eta_lat`` (..., k) (or None) may carry leading dimensions (one per
        flow state).
        """
        nr = self._n_rings
        first = self._ring_first
        dphi = self.dphi_panels_[first]  # (R, k)
        v = np.asarray(direction, dtype=float)
        lead = v.shape[:-1]
        sl = np.zeros((*lead, nr)) if eta is None else np.asarray(eta) @ dphi.T
        st = np.zeros((*lead, nr)) if eta_lat is None else np.asarray(eta_lat) @ dphi.T
        sl, st = np.broadcast_arrays(sl, st)
        c1, s1, c2, s2 = np.cos(sl), np.sin(sl), np.cos(st), np.sin(st)
        t = np.stack([c1 * c2, c1 * s2, s1], axis=-1)  # ring axes (..., R, 3)
        v = v[..., None, :]
        vp = v - np.sum(t * v, axis=-1, keepdims=True) * t
        sn = np.sqrt(np.sum(vp * vp, axis=-1))
        with np.errstate(divide="ignore", invalid="ignore"):
            ec = np.where(sn[..., None] > 1e-300, vp / sn[..., None], 0.0)
        # back into the ring's frame: undo the lateral, then the longitudinal rotation
        x = ec[..., 0] * c2 + ec[..., 1] * s2
        y = ec[..., 1] * c2 - ec[..., 0] * s2
        z = ec[..., 2]
        loc = np.stack([x * c1 + z * s1, y, z * c1 - x * s1], axis=-1)
        ndot = np.einsum("...rk,rpk->...rp", loc, self._xf_n0)
        cs = np.sum(t * v, axis=-1)
        return ndot, self._xf_area, sn, self._xf_nr, cs

    def rate_velocity(self, rates=(0.0, 0.0, 0.0), eta_dot=None, eta_lat_dot=None):
        """Surface normal velocity into the fluid (m/s) from body rates and modal rates.

        ``rates = (p, q, r)`` in the dissertation body frame (roll, pitch nose up,
        yaw nose right; rad/s); ``w = (omega x r) . n + phi (eta_dot n_z +
        eta_lat_dot n_y)`` on the undeformed surface, as in :class:`AeroModel`.
        """
        rates = np.asarray(rates, dtype=float).reshape(-1)
        if rates.shape != (3,) or not np.all(np.isfinite(rates)):
            raise ValueError(f"`rates` must be 3 finite body rates (p, q, r); got {rates!r}.")
        eta_dot = self._modal(eta_dot, "eta_dot")
        eta_lat_dot = self._modal(eta_lat_dot, "eta_lat_dot")
        om = rates * np.array([-1.0, 1.0, -1.0])  # dissertation frame -> vehicle axes
        w = np.zeros(self._n0.shape[0])
        if np.any(om != 0.0):
            vel = np.cross(np.broadcast_to(om, self._r0.shape), self._r0)
            w = np.einsum("ij,ij->i", vel, self._n0)
        if eta_dot is not None:
            w = w + (self.phi_panels_ @ eta_dot) * self._n0[:, 2]
        if eta_lat_dot is not None:
            w = w + (self.phi_panels_ @ eta_lat_dot) * self._n0[:, 1]
        return w

    def apply_jets(self, st: _PanelState, p, T_inf, alpha, beta, jets):
        """Jet-interaction pressures through the pressure modifier (``jets``: JetState list)."""
        if not jets:
            return p
        qdyn = 0.5 * st.gamma * st.p_inf * st.mach**2
        flow = FlowState3D(
            st.mach,
            st.p_inf,
            T_inf,
            st.gamma,
            float(alpha),
            st.mach * st.a_inf,
            st.p_inf / (R_AIR * T_inf),
            st.a_inf,
            qdyn,
            beta=float(beta),
            direction=tuple(float(x) for x in st.direction),
        )
        out = np.asarray(self.pressure_modifier(self.mesh_, flow, p, list(jets)), dtype=float)
        if out.shape != p.shape or not np.all(np.isfinite(out)):
            raise ValueError(
                f"`pressure_modifier` must return {p.shape[0]} finite panel pressures; "
                f"got shape {out.shape}."
            )
        return out

    def integrate(self, p, st: _PanelState, alpha=0.0):
        """Integrate panel pressures ``p``: forces, moments, coefficients, generalized forces."""
        fa = -(p - st.p_inf) * self._area
        f = fa[:, None] * st.normals
        force = f.sum(axis=0)
        moment = np.cross(st.positions, f).sum(axis=0)
        if self.n_modes_:
            gen = np.concatenate([f[:, 2] @ self.phi_panels_, f[:, 1] @ self.phi_panels_])
        else:
            gen = np.zeros(0)
        qdyn = 0.5 * st.gamma * st.p_inf * st.mach**2
        qs = qdyn * self.s_ref_
        cf = force * _TO_DISSERTATION / qs
        cm = moment * _TO_DISSERTATION / (qs * self.l_ref_)
        cn, ca = -cf[2], -cf[0]
        a = float(alpha)
        coeffs = {
            "C_X": float(cf[0]),
            "C_Y": float(cf[1]),
            "C_Z": float(cf[2]),
            "C_MX": float(cm[0]),
            "C_MY": float(cm[1]),
            "C_MZ": float(cm[2]),
            "CN": float(cn),
            "CA": float(ca),
            "Cm": float(cm[1]),
            "CL": float(cn * math.cos(a) - ca * math.sin(a)),
            "CD": float(cn * math.sin(a) + ca * math.cos(a)),
        }
        return force, moment, coeffs, gen, qdyn

    # -- public ------------------------------------------------------------------
    def loads(
        self,
        mach,
        p_inf,
        T_inf,
        alpha,
        q=0.0,
        eta=None,
        eta_dot=None,
        *,
        beta=0.0,
        eta_lat=None,
        eta_lat_dot=None,
        rates=None,
        jets=None,
        gamma=1.4,
    ) -> Loads3D:
        """Steady (quasi-steady with rates) 3-D loads at a free-stream pressure and temperature.

        The leading arguments are those of :meth:`AeroModel.loads` with the same
        meaning, so a 3-D model answers a 2-D call with the same loads (at ``beta =
        0``); the altitude form is :meth:`loads_altitude`.

        Parameters
        ----------
        mach : float
            Free-stream Mach number (> 1.05).
        p_inf, T_inf : float
            Free-stream pressure (Pa) and temperature (K).
        alpha : float
            Angle of attack (rad; convention ``self.angles`` with ``beta``).
        q : float, default 0
            Pitch rate (rad/s, nose up > 0), the pitch component of ``rates``.
        eta, eta_dot : array_like (k,), optional
            Longitudinal (up) modal displacements and rates.
        beta : float, default 0
            Sideslip (rad).
        eta_lat, eta_lat_dot : array_like (k,), optional
            Lateral (starboard) modal displacements and rates.
        rates : (p, q, r), optional
            Body rates (rad/s), dissertation frame; give ``q`` or ``rates``, not both.
        jets : dict or sequence, optional
            Signed jet total pressures (Pa), see :meth:`jet_states`.
        gamma : float, default 1.4

        Returns
        -------
        Loads3D
        """
        q = _finite_scalar(q, "q")
        if rates is None:
            rates = (0.0, q, 0.0)
        elif q != 0.0:
            raise ValueError("Give the pitch rate as `q` or inside `rates`, not both.")
        mach, p_inf, T_inf, gamma = self._free_stream(None, mach, p_inf, T_inf, gamma)
        return self._loads(
            mach, p_inf, T_inf, gamma, alpha, beta, eta, eta_lat, eta_dot, eta_lat_dot, rates, jets
        )

    def loads_at(self, mach, p_inf, T_inf, alpha, beta=0.0, **kwargs) -> Loads3D:
        """:meth:`loads` with ``beta`` as the fifth positional argument (keywords as there)."""
        return self.loads(mach, p_inf, T_inf, alpha, beta=beta, **kwargs)

    def loads_altitude(
        self,
        altitude,
        mach,
        alpha,
        beta=0.0,
        *,
        eta=None,
        eta_lat=None,
        eta_dot=None,
        eta_lat_dot=None,
        rates=(0.0, 0.0, 0.0),
        jets=None,
        gamma=1.4,
    ) -> Loads3D:
        """Steady (quasi-steady with rates) 3-D loads at an altitude of the standard atmosphere.

        Parameters
        ----------
        altitude : float
            Geometric altitude (m), ICAO standard atmosphere.
        mach : float
            Free-stream Mach number (> 1.05).
        alpha, beta : float
            Angle of attack and sideslip (rad; convention ``self.angles``).
        eta, eta_lat : array_like (k,), optional
            Longitudinal (up) and lateral (starboard) modal displacements.
        eta_dot, eta_lat_dot : array_like (k,), optional
            Modal rates (local piston theory).
        rates : (p, q, r), default 0
            Body rates (rad/s), dissertation frame (local piston theory).
        jets : dict or sequence, optional
            Signed jet total pressures (Pa), see :meth:`jet_states`.
        gamma : float, default 1.4

        Returns
        -------
        Loads3D
        """
        mach, p_inf, T_inf, gamma = self._free_stream(altitude, mach, None, None, gamma)
        return self._loads(
            mach, p_inf, T_inf, gamma, alpha, beta, eta, eta_lat, eta_dot, eta_lat_dot, rates, jets
        )

    def _loads(
        self, mach, p_inf, T_inf, gamma, alpha, beta, eta, eta_lat, eta_dot, eta_ldot, rates, jets
    ):
        st = self.panel_state(mach, p_inf, T_inf, alpha, beta, eta, eta_lat, gamma=gamma)
        p = st.p
        if self.piston_order:
            w = self.rate_velocity(rates, eta_dot, eta_ldot)
            if np.any(w != 0.0):
                v = mach * math.sqrt(gamma * R_AIR * T_inf)
                p = self._rate_pressure(p, st.a_l, st.sin_d, w, mach, p_inf, v, gamma)
        p = self.crossflow_pressure(
            p, st.normals, st.direction, self._modal(eta, "eta"), self._modal(eta_lat, "eta_lat"),
            mach, p_inf, gamma,
        )  # fmt: skip
        p = self.apply_jets(st, p, T_inf, alpha, beta, self.jet_states(jets))
        force, moment, coeffs, gen, qdyn = self.integrate(p, st, alpha)
        return Loads3D(
            force=force,
            moment=moment,
            coefficients=coeffs,
            generalized_forces=gen,
            panel_pressure=p,
            p_over_q=p / qdyn,
            cp=(p - p_inf) / qdyn,
            dynamic_pressure=qdyn,
            p_inf=p_inf,
            mach=mach,
            s_ref=self.s_ref_,
            l_ref=self.l_ref_,
        )

    def table(self, conditions, *, pressures=False):
        """Evaluate many conditions (DataFrame or list of dicts) into a table of loads.

        Columns read: ``altitude`` (m), ``mach``, ``alpha``, ``beta`` (rad); optional
        ``tip_long``, ``tip_lat`` (first-bending tip displacement, fraction of the
        length, nose up / to starboard) or ``eta_<i>``, ``eta_lat_<i>``; optional
        ``attitude``, ``divert``, ``divert_2`` (signed jet total pressures, Pa).

        Returns
        -------
        DataFrame, or (DataFrame, ndarray (n, n_panels) of p/q) if ``pressures``.
        The frame holds the input columns, the six coefficients, CN, CA, Cm, CL,
        CD and ``Q_long_<i>``, ``Q_lat_<i>``.
        """
        df = pd.DataFrame(conditions).reset_index(drop=True)
        missing = [c for c in ("altitude", "mach", "alpha") if c not in df]
        if missing:
            raise ValueError(f"`conditions` must have columns {missing}; got {list(df.columns)}.")
        k = self.n_modes_
        rows, pq = [], []
        for rec in df.to_dict("records"):
            eta = self._eta_from_record(rec, "long")
            eta_lat = self._eta_from_record(rec, "lat")
            jets = {n: rec[n] for n in JET_NAMES if n in rec and rec[n] == rec[n]}
            ld = self.loads_altitude(
                rec["altitude"],
                rec["mach"],
                rec["alpha"],
                rec.get("beta", 0.0),
                eta=eta,
                eta_lat=eta_lat,
                jets=jets or None,
            )
            row = dict(ld.coefficients)
            for i in range(k):
                row[f"Q_long_{i}"] = float(ld.generalized_forces[i])
                row[f"Q_lat_{i}"] = float(ld.generalized_forces[k + i])
            rows.append(row)
            if pressures:
                pq.append(ld.p_over_q)
        out = pd.concat([df, pd.DataFrame(rows)], axis=1)
        return (out, np.array(pq)) if pressures else out

    def _eta_from_record(self, rec, plane):
        k = self.n_modes_
        tip_key = "tip_long" if plane == "long" else "tip_lat"
        pre = "eta_" if plane == "long" else "eta_lat_"
        keys = [f"{pre}{i}" for i in range(k)]
        if k and all(kk in rec for kk in keys):
            return np.array([rec[kk] for kk in keys], dtype=float)
        if tip_key in rec and rec[tip_key] == rec[tip_key] and rec[tip_key] != 0.0:
            if not k:
                raise ValueError(f"`{tip_key}` given but the model has no `modes`.")
            return self.modes.eta_for_tip_deflection(rec[tip_key], self.vehicle.length)
        return None


def jet_thrust_loads(model: AeroModel3D, jets, p_inf) -> tuple[np.ndarray, np.ndarray]:
    """Ideal jet thrust force (N) and moment about the c.g. (N m), vehicle axes.

    Uses :func:`fsji_cases.vehicle.flight.ideal_jet_thrust` per active jet (force
    along ``-direction`` at the nozzle exit).
    """
    force = np.zeros(3)
    moment = np.zeros(3)
    for js in model.jet_states(jets):
        fn, fa = ideal_jet_thrust(js, p_inf)
        d = np.asarray(js.nozzle.direction, float)
        d = d / np.linalg.norm(d)
        mag = math.hypot(fn, fa) / math.hypot(d[0], d[2])  # the thrust magnitude
        f = -mag * d
        pos = js.nozzle.position - np.array([model.x_cg_, 0.0, 0.0])
        force += f
        moment += np.cross(pos, f)
    return force, moment

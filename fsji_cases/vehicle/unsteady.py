"""Unsteady 3-D vehicle loads with physical memory (engineering-level stand-in for CFD).

The dissertation's Ch. 5, Sec. 6.1-6.2 and Sec. 8.2 results come from time-accurate
FUN3D RANS. This module is the engineering-level stand-in for them: the
instantaneous model of :mod:`fsji_cases.vehicle.aero3d` (shock-expansion + local
piston theory + semi-empirical jet interaction) given memory. It is *not* CFD;
every study built on it says so.

Local indicial aerodynamics
---------------------------
In linear supersonic flow a disturbance emitted at the nose at t = 0 reaches a
surface point a distance x aft between ``x/(U+a)`` and ``x/(U-a)`` (domain of
dependence). Before, the point sees only its own motion (1-D piston theory is
exact); after, it is in the new steady state. For a 2-D flat plate whose normal
velocity steps to ``w0`` (a step in incidence, ``w0 = U alpha``) the exact
linear solution (the indicial problem of Chang 1948 and Lomax, Heaslet, Fuller &
Sluder, NACA Rep. 1077, 1952; Bisplinghoff, Ashley & Halfman 1955) is, at each
point, :func:`indicial_pressure_ratio`

``p'/(rho a w0) = R = (1 + M/B)/2 + [asin(u) - (M/B) asin((1 + M u)/(M + u))]/pi``,
``u = clip(x/(a t) - M, -1, 1)``, ``B = sqrt(M^2 - 1)``,

which we derived from the retarded-potential (Green's function) solution of the
2-D convected wave equation (the test checks it against a direct quadrature of
that solution): R = 1 (piston) for ``t <= x/(U+a)``, ``R = M/B`` (Ackeret) for
``t >= x/(U-a)``. The chord integral starts at the piston lift 4 alpha/M and ends
at Ackeret's 4 alpha/B at ``U t/c = M/(M-1)``.

On the vehicle each panel i carries the weight ``A_i(t) = (R - 1)/(M/B - 1)``
(0 -> 1) with x_i measured from the nose and the local Mach number and sound
speed of its shock-expansion state at the start of the history (the linearization
state of the transient; local Mach floored at ``MIN_LOCAL_MACH`` where the panel
is behind a detached shock, where the domain-of-dependence argument fails). The
history of the local inclination ``s_i = sin(delta_i)`` (from alpha, beta and the
modal displacements) is split into the part the steady flow has adapted to,
``s_eff = s - e``, and the lagging part
``e_i(t) = sum_k (1 - A_i(t - t_k)) (s_i(t_k) - s_i(t_{k-1}))`` (a convolution,
evaluated with :func:`scipy.signal.fftconvolve`). The panel pressure is today's
third-order local piston theory about the *adapted* state,
``p = P3(p_ss(s_eff), a_l(s_eff), w)``, ``w = U_l(s_eff) sin(delta - delta_eff) +
w_rates``, with ``U_l`` from the energy equation and ``w_rates`` the body- and
modal-rate normal velocity of :meth:`AeroModel3D.rate_velocity`. Hence:

* t -> 0+ after a step: ``s_eff`` is the old inclination, p is the local piston
  theory about the old state;
* t -> infinity: ``s_eff = s``, p is the shock-expansion steady state at any
  amplitude (large-incidence nonlinearity kept), i.e. today's model;
* linearized for a flat plate: ``p - p_0 = rho a w0 R`` exactly;
* slowly varying input: ``e -> 0``, the quasi-steady (today's) model.

That composition is ``indicial_state="effective"``. The default,
``indicial_state="blend"``, keeps the same weight and the same two limits but lets
the nonlinear kernels enter only through them: every input step ``k`` carries
its own memory part, the steady change minus the piston change about the state
before it,
``dm_k = [p_ss(s_k) - p_ss(s_{k-1})] - [P3(p_ss(s_{k-1}), a_l, U_l sin(delta_k -
delta_{k-1})) - p_ss(s_{k-1})]``, and the panel pressure is
``p = p_ss(s) - sum_k (1 - A_i(t - t_k)) dm_k`` (then piston theory for the
rates). After one step from a steady state this is ``p_0+ + A (p_final -
p_0+)``: piston theory at ``t = 0+``, the steady kernel for good, the linear
weight in between, i.e. the indicial response of the linear theory normalized by
its two nonlinear end values, in the spirit of the nonlinear indicial response of
Tobak & Schiff (NASA TR R-456, 1976: the amplitude of a step's response depends on
the state it starts from; here its time shape stays the weight of the initial
state) and of normalized indicial functions scaled to the steady values in the
Beddoes-Leishman airfoil models (Leishman, J. Aircraft 25, 1988); both are named
for the form, not checked against their data.
For small steps both states are the linear solution. The choice is made on the
project's 2-D Euler step-in-incidence transients (Transient 1 of the CFD level):
at 5-10 deg the effective-state composition puts the undershoot lobe after the
first arrival 26-85 % off (it evaluates the steady kernel at ``s_eff`` beyond the
initial state, where ``A < 0``, and piston theory about it), the blend within
4-17 %; the blend's surface c_n history is the closer one in all ten cases and
its wall-pressure RMS in the memory window in all but the two Mach 1.5 ones
(within 3 % of each other there) (``docs/reproduction.md``, Transient 1).

Body of revolution under the Newtonian or slender-body incidence treatment
---------------------------------------------------------------------------
The above is the treatment of every panel with ``incidence="local-inclination"`` and
of the fin panels always. The body panels of the default ``AeroModel3D``
(``incidence="newtonian-increment"``, and ``"slender-body"``) carry the steady
pressure ``Cp_kernel(delta_0) + Cp_max [sin^2 delta^+ - sin^2 delta_0^+]`` (or its
slender-body linear form), and their unsteady terms linearize that same increment:

* rates: unsteady Newtonian impact theory (Zartarian, Hsu & Ashley, WADD TN 61-71,
  1961; Tobak & Wehrend, NACA TN 3788, 1956, for cones) -- the surface's normal
  velocity ``w`` (pitch/yaw/roll rate, modal velocity) tilts the relative flow, so it
  enters as ``sin delta -> sin delta + w/V`` in the increment
  (:meth:`AeroModel3D._rate_pressure`), not as local piston theory. For the pitch
  damping of the finless baseline body at Mach 3 (alpha 0, about the CG) this gives
  ``C_mq = -0.0370`` (``l_ref = L``), against ``-0.0369`` from the quadrature of
  ``dCp = 2 Cp_max sin(delta_0) w/V`` over the profile ``r(x)`` (the slender-body
  option: ``-0.0421`` vs ``-0.0420`` with ``4 sin(delta_0)``); piston theory on the
  same panels gives ``-0.110``.
* indicial memory: none on the body panels (:meth:`UnsteadyLoads.kernel` is zero
  there). The 2-D chordwise kernel (relief by the axial arrival ``x/(U - a)``, 5 ms for
  this body) describes a plate's chordwise wave system, not the crossflow of a body of
  revolution, whose circumferential relief takes ``~r/a`` (0.2 ms here). Impact theory
  has no time scale of its own: its pressure at ``t = 0+`` and at ``t -> infinity`` is
  the same Newtonian value, so a lag between the two ends is identically zero. The fins
  keep their 2-D indicial response (finned vehicle, 10 deg step at Mach 3: C_L 0.086 at
  0+, peak 0.099, steady 0.075, without the two terms below).
* apparent mass (``apparent_mass``, on by default with ``memory``): the ``d/dt`` part
  of slender-body theory, ``dN/dx = -(d/dt + U d/dx)[rho S(x) w(x, t)]`` (Munk 1924;
  Bryson 1954; Nielsen, *Missile Aerodynamics*, Ch. 5; Ashley & Landahl, Ch. 6), the
  unsteady term impact theory lacks: ``f = rho S dv_c/dt`` per unit length of ring,
  ``v_c`` the crossflow velocity of the fluid relative to the ring axis (incidence,
  sideslip and elastic slope of the ring, the body rates about the c.g., the modal
  velocity), with the acoustic relief of :mod:`fsji_cases.vehicle.slender` (one pole,
  ``tau = r/a_inf``: the piston force ``pi r rho a dv_c`` at ``t = 0+`` of an impulsive
  change, the apparent-mass impulse ``rho S dv_c`` in total), put on the ring's panels
  with the cosine distribution of slender-body theory
  (:meth:`UnsteadyLoads.apparent_mass_pressure`), so the forces, moments and
  generalized forces see it. It gives ``C_N_alpha_dot``, ``C_m_alpha_dot``, the added
  pitch inertia and the modal added mass of slender-body theory (tests: within 1-2 % of
  the closed forms of the profile on 60 x 16 panels); the ``U d/dx`` part stays that of
  the incidence treatment (impact theory for the rates).
* convective lag of the separated crossflow (``crossflow_lag``, on by default with
  ``memory``): the viscous crossflow of each ring is evaluated at its crossflow state of
  ``(x - x_s)/U`` ago (Ericsson & Reding's convective time lag,
  :class:`~fsji_cases.vehicle.crossflow.CrossflowLag`); the inviscid Newtonian crossflow
  stays instantaneous.

Not represented: the fluid's acoustic response of the panels beyond the one-pole relief,
and the leeward vortex dynamics themselves (the lag only delays the quasi-steady
crossflow).

Transient jet interaction: :class:`~fsji_cases.jet_interaction.TransientJI`
(module :mod:`fsji_cases.jet_interaction._transient` lists its constants).

Simulation API
--------------
``UnsteadyLoads(model).simulate(inputs)``: ``inputs`` a DataFrame on a uniform
time step (column ``time`` or ``dt=``) or a dict of arrays with columns
``altitude`` (m), ``mach``, ``alpha``, ``beta`` (rad, ``model.angles``),
``tip_long``/``tip_lat`` (first-bending tip displacement / L) or ``eta_<i>`` /
``eta_lat_<i>``, ``eta_dot_<i>`` / ``eta_lat_dot_<i>``, body rates ``p, q, r``
(rad/s, dissertation frame), jets ``attitude``, ``divert``, ``divert_2`` (signed
total pressure, Pa). Missing columns are 0 (``altitude`` and ``mach`` are
required). The output is a DataFrame of ``time``, the coefficients of
:class:`~fsji_cases.vehicle.aero3d.Loads3D` and the generalized forces.
:meth:`UnsteadyLoads.simulator` wraps it as the ``simulate(u) -> y`` callable of
``romkit.dynamics`` ``from_simulator`` constructors. The history is assumed to
start from the steady state of its first sample.

With ``memory=False, jet_transient=None`` the rows are independent: ``simulate``
is then a vectorized evaluator of many steady conditions of
:meth:`AeroModel3D.loads` (any ``dt``), equal to it to round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import fftconvolve

from fsji_cases.jet_interaction import TransientJI, combine_increments
from fsji_cases.vehicle.aero import P_FLOOR, R_AIR, JetState, _finite_scalar
from fsji_cases.vehicle.aero3d import (
    COEFFICIENTS,
    JET_NAMES,
    AeroModel3D,
    FlowState3D,
    flow_direction,
)
from fsji_cases.vehicle.atmosphere import atmosphere
from fsji_cases.vehicle.crossflow import CrossflowLag
from fsji_cases.vehicle.slender import relieved_rate

__all__ = [
    "DEFAULT_INDICIAL_STATE",
    "INDICIAL_STATES",
    "MIN_LOCAL_MACH",
    "UnsteadyLoads",
    "indicial_pressure_ratio",
    "indicial_weight",
    "flat_plate_indicial_lift",
]

#: Floor of the local Mach number used in the indicial kernel (not in the pressures).
MIN_LOCAL_MACH = 1.2
#: Compositions of the indicial memory with the nonlinear kernels (module docstring).
INDICIAL_STATES = ("blend", "effective")
#: The default of :class:`UnsteadyLoads` (chosen on the CFD's Transient 1, module docstring).
DEFAULT_INDICIAL_STATE = "blend"

_OUT_COEFFS = (*COEFFICIENTS, "CN", "CA", "Cm", "CL", "CD")


def indicial_pressure_ratio(x, t, mach, a=1.0):
    """Exact 2-D local indicial pressure ``p'/(rho a w0)`` after a normal-velocity step.

    Parameters
    ----------
    x : array_like
        Distance behind the leading edge (m, > 0).
    t : array_like
        Time since the step (s, >= 0).
    mach : float
        Mach number (> 1) of the flow over the plate.
    a : float, default 1
        Speed of sound (m/s); ``U = mach * a``.

    Returns
    -------
    ndarray
        1 (piston theory) for ``t <= x/(U+a)``, ``M/sqrt(M^2-1)`` (Ackeret) for
        ``t >= x/(U-a)`` (module docstring for the formula).
    """
    m = float(mach)
    if not m > 1.0:
        raise ValueError(f"`mach` must be > 1; got {mach!r}.")
    x, t = np.broadcast_arrays(np.asarray(x, float), np.asarray(t, float))
    b = math.sqrt(m * m - 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(t > 0.0, x / (a * np.where(t > 0.0, t, 1.0)) - m, 1.0)
    u = np.clip(u, -1.0, 1.0)
    g = np.clip((1.0 + m * u) / (m + u), -1.0, 1.0)
    return 0.5 * (1.0 + m / b) + (np.arcsin(u) - (m / b) * np.arcsin(g)) / math.pi


def indicial_weight(x, t, mach, a=1.0):
    """Return the indicial weight ``A = (R - 1)/(M/B - 1)``: 0 (piston) -> 1 (steady)."""
    m = float(mach)
    r = indicial_pressure_ratio(x, t, m, a)
    return (r - 1.0) / (m / math.sqrt(m * m - 1.0) - 1.0)


def flat_plate_indicial_lift(s, mach, n=2001):
    """Lift coefficient per radian of a 2-D flat plate after a step in incidence.

    ``C_L(s)/alpha = (4/M) int_0^1 R(x c, t) d(x/c)`` at chord lengths travelled
    ``s = U t / c`` (both surfaces, linear theory); ``4/M`` at ``s = 0+`` and
    ``4/sqrt(M^2 - 1)`` for ``s >= M/(M - 1)``.
    """
    s = np.atleast_1d(np.asarray(s, float))
    m = float(mach)
    xc = (np.arange(n) + 0.5) / n
    # t = s c / U with c = 1, a = 1 -> U = M
    r = indicial_pressure_ratio(xc[None, :], s[:, None] / m, m, 1.0)
    return 4.0 / m * r.mean(axis=1)


def _checked_part(value, cls, name, alternatives):
    """``value`` (an instance of ``cls``, validated) or None; else a clear error."""
    if value is None:
        return None
    if not isinstance(value, cls):
        raise ValueError(
            f"`{name}` must be a {cls.__name__}{alternatives}; got {type(value).__name__}."
        )
    value.validate()
    return value


@dataclass(frozen=True)
class _Batch:
    """Quasi-steady data: per time row, and per unique state / geometry."""

    inv: np.ndarray  # (N,) row -> unique state
    sin_d_u: np.ndarray  # (U, P)
    geom_u: np.ndarray  # (U,) unique state -> geometry
    weights: np.ndarray  # (G, P, 6 + 2k) integration matrices
    direction: np.ndarray  # (N, 3)
    p_inf: np.ndarray  # (N,)
    T_inf: np.ndarray
    a_inf: np.ndarray
    mach: np.ndarray
    geo_modal: np.ndarray = None  # (G, 2k) eta, eta_lat of each geometry
    direction_u: np.ndarray = None  # (U, 3)


class UnsteadyLoads:
    """Load histories of the vehicle with aerodynamic and jet-interaction memory.

    Parameters
    ----------
    model : AeroModel3D
        The instantaneous 3-D model whose limits this model keeps.
    memory : bool, default True
        Local indicial aerodynamics (False: the instantaneous model per step).
    jet_transient : TransientJI or None, default TransientJI()
        Transient jet interaction; None = the steady JI field at every step.
    min_local_mach : float, default MIN_LOCAL_MACH
        The floor of the local Mach number of the indicial kernel.
    indicial_state : {"blend", "effective"}, default "blend"
        How the indicial weight meets the nonlinear kernels: ``"blend"``, each
        input step's memory part (steady change minus piston change about the
        state before the step) lags with the weight, so a step goes from piston
        theory to the steady kernel along the linear weight; ``"effective"``, the
        steady kernel at the adapted inclination ``s_eff`` with piston theory
        about it (module docstring). Both coincide for small steps and in both
        limits.

    apparent_mass : bool, optional
        The slender-body apparent mass of the body (module docstring). Default: on
        with ``memory`` when the body has impact-theory rate terms (``incidence`` other
        than ``"local-inclination"``, whose piston theory and kernel carry the acoustic
        start already; True is an error there).
    crossflow_lag : CrossflowLag, None or False, optional
        Convective lag of the viscous crossflow (module docstring); None / False:
        quasi-steady crossflow. Default: ``CrossflowLag()`` with ``memory`` for the
        body incidence treatments with impact-theory rates, None with
        ``"local-inclination"`` (whose behaviour is kept; pass one to lag it there).

    Notes
    -----
    The body panels of a model with ``incidence`` other than ``"local-inclination"``
    (the default ``AeroModel3D``) take their rate terms from unsteady Newtonian (or
    slender-body) theory and carry no indicial memory (module docstring); their
    unsteady terms are the apparent mass and the crossflow lag. The fins keep local
    piston theory and the 2-D kernel.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from fsji_cases.vehicle import Vehicle
    >>> from fsji_cases.vehicle.aero3d import AeroModel3D
    >>> sim = UnsteadyLoads(AeroModel3D(Vehicle.finned(), n_x=30, n_phi=8))
    >>> n = 60
    >>> u = pd.DataFrame({"time": np.arange(n) * 1e-4, "altitude": 21300.0, "mach": 3.0,
    ...                   "alpha": np.where(np.arange(n) >= 5, 0.05, 0.0)})
    >>> y = sim.simulate(u)
    >>> bool(y.CN.iloc[5] > y.CN.iloc[-1])  # the fins start at piston theory, then relieve
    True
    """

    def __init__(
        self,
        model,
        *,
        memory=True,
        jet_transient="default",
        min_local_mach=None,
        indicial_state=DEFAULT_INDICIAL_STATE,
        apparent_mass=None,
        crossflow_lag="default",
    ):
        if not isinstance(model, AeroModel3D):
            raise ValueError(f"`model` must be an AeroModel3D; got {type(model).__name__}.")

        self.model = model
        self.memory = bool(memory)
        if jet_transient == "default":
            jet_transient = TransientJI()
        self.jet_transient = _checked_part(jet_transient, TransientJI, "jet_transient", " or None")
        mlm = MIN_LOCAL_MACH if min_local_mach is None else min_local_mach
        self.min_local_mach = _finite_scalar(mlm, "min_local_mach")
        if self.min_local_mach <= 1.0:
            raise ValueError(f"`min_local_mach` must be > 1; got {min_local_mach!r}.")
        if indicial_state not in INDICIAL_STATES:
            raise ValueError(
                f"`indicial_state` must be one of {INDICIAL_STATES}; got {indicial_state!r}."
            )
        self.indicial_state = indicial_state
        mesh = model.mesh_
        self._x = np.maximum(np.asarray(mesh.x, float), 1e-6)
        body_rates = model.incidence != "local-inclination"
        if apparent_mass is None:
            apparent_mass = self.memory and body_rates
        elif apparent_mass and not body_rates:
            raise ValueError(
                "`apparent_mass=True` needs a body incidence treatment with impact-theory "
                "rate terms (`incidence` 'newtonian-increment' or 'slender-body'); with "
                "'local-inclination' the body panels carry local piston theory and the "
                "indicial kernel, whose t = 0+ response is the acoustic part already."
            )
        self.apparent_mass = bool(apparent_mass)
        if isinstance(crossflow_lag, str) and crossflow_lag == "default":
            # the local-inclination path (the 2-D model's treatment) keeps its behaviour
            crossflow_lag = CrossflowLag() if self.memory and body_rates else None
        elif crossflow_lag is False:
            crossflow_lag = None
        self.crossflow_lag = _checked_part(
            crossflow_lag, CrossflowLag, "crossflow_lag", ", None or False"
        )
        # body rings: stations, mid radii, apparent mass per ring and load distribution
        first = model._ring_first
        cen = mesh.centroids[first]
        self._ring_x = np.asarray(mesh.x[first], float)
        self._ring_r = np.hypot(cen[:, 1], cen[:, 2])
        n0 = model._xf_n0
        area = model._xf_area
        planform = np.sum(area * model._xf_nr, axis=-1) / math.pi  # D dx per ring
        self._ring_volume = 0.5 * math.pi * self._ring_r * planform  # S dx = pi r^2 dx
        self._ring_den = np.sum(area * n0[..., 2] ** 2, axis=-1)  # sum A n_z^2 = sum A n_y^2
        self._ring_dphi = model.dphi_panels_[first]
        self._ring_phi = model.phi_panels_[first]

    # -- inputs ------------------------------------------------------------------
    def _parse(self, inputs, dt):
        if isinstance(inputs, pd.DataFrame):
            cols = {c: inputs[c].to_numpy(dtype=float) for c in inputs.columns}
        elif isinstance(inputs, dict):
            cols = {c: np.asarray(v, dtype=float) for c, v in inputs.items()}
        else:
            raise ValueError(
                f"`inputs` must be a DataFrame or a dict of arrays; got {type(inputs).__name__}."
            )
        lengths = {c: v.shape for c, v in cols.items() if v.ndim != 0}
        n = max((s[0] for s in lengths.values()), default=1)
        for c, v in cols.items():
            if v.ndim == 0:
                cols[c] = np.full(n, float(v))
            elif v.shape != (n,):
                raise ValueError(f"Input `{c}` must be 1-D of length {n}; got shape {v.shape}.")
            if not np.all(np.isfinite(cols[c])):
                raise ValueError(f"Input `{c}` must be finite everywhere.")
        if n < 1:
            raise ValueError("`inputs` must hold at least one time sample.")
        for c in ("altitude", "mach"):
            if c not in cols:
                raise ValueError(f"`inputs` must have a `{c}` column; got {sorted(cols)}.")
        known = {"time", "altitude", "mach", "alpha", "beta", "tip_long", "tip_lat", "p", "q", "r"}
        known |= {"tip_long_dot", "tip_lat_dot"}
        known |= set(JET_NAMES)
        k = self.model.n_modes_
        for pre in ("eta_", "eta_lat_", "eta_dot_", "eta_lat_dot_"):
            known |= {f"{pre}{i}" for i in range(k)}
        unknown = sorted(set(cols) - known)
        if unknown:
            raise ValueError(f"Unknown input columns {unknown}; known: {sorted(known)}.")
        if "time" in cols:
            t = cols["time"]
            if n > 1:
                d = np.diff(t)
                if not np.allclose(d, d[0], rtol=1e-6, atol=0) or d[0] <= 0:
                    raise ValueError("`time` must be uniformly spaced and increasing.")
                if dt is not None and not math.isclose(float(dt), d[0], rel_tol=1e-6):
                    raise ValueError(f"`dt` = {dt} disagrees with the `time` column ({d[0]}).")
                dt = float(d[0])
        if dt is None:
            if n > 1:
                raise ValueError("Give `dt` or a `time` column for a history of > 1 sample.")
            dt = 1.0
        dt = _finite_scalar(dt, "dt")
        if dt <= 0:
            raise ValueError(f"`dt` must be > 0; got {dt}.")
        if "time" not in cols:
            cols["time"] = np.arange(n) * dt
        return cols, n, dt

    def _modal(self, cols, n, plane, rate=False):
        k = self.model.n_modes_
        pre = {
            ("long", False): "eta_",
            ("lat", False): "eta_lat_",
            ("long", True): "eta_dot_",
            ("lat", True): "eta_lat_dot_",
        }[(plane, rate)]
        keys = [f"{pre}{i}" for i in range(k)]
        present = [kk in cols for kk in keys]
        tip = "tip_long" if plane == "long" else "tip_lat"
        if rate:
            tip += "_dot"
        if any(present):
            if tip in cols and np.any(cols[tip] != 0.0):
                raise ValueError(f"Give `{tip}` or `{pre}<i>`, not both.")
            return np.stack([cols.get(kk, np.zeros(n)) for kk in keys], axis=1)
        if tip in cols and np.any(cols[tip] != 0.0):
            if not k:
                raise ValueError(f"`{tip}` given but the model has no `modes`.")
            unit = self.model.modes.eta_for_tip_deflection(1.0, self.model.vehicle.length)
            return cols[tip][:, None] * unit[None, :]
        return None

    # -- quasi-steady batch --------------------------------------------------------
    def _batch(self, cols, n, gamma):
        m = self.model
        mach = cols["mach"]
        if np.any(mach <= 1.05):
            raise ValueError(f"`mach` must be > 1.05 everywhere; min is {mach.min()}.")
        alt = cols["altitude"]
        atm = atmosphere(alt)
        p_inf = np.asarray(atm.pressure, float).reshape(n)
        T_inf = np.asarray(atm.temperature, float).reshape(n)
        a_inf = np.sqrt(gamma * R_AIR * T_inf)
        alpha = cols.get("alpha", np.zeros(n))
        beta = cols.get("beta", np.zeros(n))
        eta = self._modal(cols, n, "long")
        eta_lat = self._modal(cols, n, "lat")
        k = m.n_modes_
        geo_cols = np.concatenate(
            [
                np.zeros((n, k)) if eta is None else eta,
                np.zeros((n, k)) if eta_lat is None else eta_lat,
            ],
            axis=1,
        )
        state = np.column_stack([alt, mach, alpha, beta, geo_cols])
        uniq, first, inv = np.unique(state, axis=0, return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
        g_uniq, g_inv = np.unique(uniq[:, 4:], axis=0, return_inverse=True)
        g_inv = g_inv.reshape(-1)
        nx, ny, nz, w = self._geometries(g_uniq[:, :k], g_uniq[:, k:])
        v = np.array([flow_direction(alpha[i], beta[i], m.angles) for i in first])
        sin_d_u = -(
            (v[:, 0:1] * nx[g_inv] + v[:, 1:2] * ny[g_inv]) + v[:, 2:3] * nz[g_inv]
        )  # per unique state
        weights = w
        return _Batch(
            inv, sin_d_u, g_inv, weights, v[inv], p_inf, T_inf, a_inf, mach,
            g_uniq, v,
        )  # fmt: skip

    def _geometries(self, eta, eta_lat):
        """Deformed normals and load-integration weights of G modal states (vectorized).

        The kinematics of :meth:`AeroModel3D.panel_state` (longitudinal rotation by
        w'(x) in the x-z plane, then lateral by v'(x) in the x-y plane). Returns
        ``nx, ny, nz`` (G, P) and ``W`` (G, P, 6 + 2k) with ``[F, M, Q_long, Q_lat] =
        (p - p_inf) @ W``.
        """
        m = self.model
        g = eta.shape[0]
        n0, r0 = m._n0, m._r0
        nx = np.broadcast_to(n0[:, 0], (g, n0.shape[0]))
        ny = np.broadcast_to(n0[:, 1], nx.shape)
        nz = np.broadcast_to(n0[:, 2], nx.shape)
        rx = np.broadcast_to(r0[:, 0], nx.shape)
        ry = np.broadcast_to(r0[:, 1], nx.shape)
        rz = np.broadcast_to(r0[:, 2], nx.shape)
        k = m.n_modes_
        if k and np.any(eta != 0.0):
            s = eta @ m.dphi_panels_.T
            c, sn = np.cos(s), np.sin(s)
            nx, nz = nx * c - nz * sn, nz * c + nx * sn
            rx = rx - rz * s
            rz = rz + eta @ m.phi_panels_.T
        if k and np.any(eta_lat != 0.0):
            s = eta_lat @ m.dphi_panels_.T
            c, sn = np.cos(s), np.sin(s)
            nx, ny = nx * c - ny * sn, ny * c + nx * sn
            rx = rx - ry * s
            ry = ry + eta_lat @ m.phi_panels_.T
        cols = [nx, ny, nz, ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx]
        w = np.stack(np.broadcast_arrays(*cols), axis=-1)
        if k:
            phi = m.phi_panels_[None, :, :]
            w = np.concatenate([w, nz[..., None] * phi, ny[..., None] * phi], axis=-1)
        w = -m._area[None, :, None] * w
        return (
            np.broadcast_to(nx, w.shape[:2]),
            np.broadcast_to(ny, w.shape[:2]),
            np.broadcast_to(nz, w.shape[:2]),
            w,
        )

    def _lookup(self, sin_d, mach, p_inf, a_inf, gamma):
        """Steady kernels for rows of ``sin_d`` with per-row free streams."""
        p = np.empty_like(sin_d)
        a_l = np.empty_like(sin_d)
        keys = np.stack([mach, p_inf, a_inf], axis=1)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        for g in range(uniq.shape[0]):
            rows = np.flatnonzero(inv == g)
            mg, pg, ag = uniq[g]
            pp, aa = self.model._pressure_at(mg, gamma, sin_d[rows], pg, ag, True)
            p[rows], a_l[rows] = pp, aa
        return p, a_l

    def _rate_velocity(self, cols, n):
        m = self.model
        rates = np.stack([cols.get(c, np.zeros(n)) for c in ("p", "q", "r")], axis=1)
        w = np.zeros((n, m._n0.shape[0]))
        if np.any(rates != 0.0):
            om = rates * np.array([-1.0, 1.0, -1.0])
            vel = np.cross(om[:, None, :], m._r0[None, :, :])
            w = w + np.einsum("tij,ij->ti", vel, m._n0)
        ed = self._modal(cols, n, "long", rate=True)
        if ed is not None:
            w = w + (ed @ m.phi_panels_.T) * m._n0[None, :, 2]
        el = self._modal(cols, n, "lat", rate=True)
        if el is not None:
            w = w + (el @ m.phi_panels_.T) * m._n0[None, :, 1]
        return w

    # -- memory ----------------------------------------------------------------------
    def kernel(self, a_l0, a_inf, u_inf, dt, gamma=1.4):
        """Return the per-panel lag kernel ``1 - A_i(j dt)`` (J, P) at the initial local state.

        Zero on the body panels when the model's ``incidence`` is not
        ``"local-inclination"`` (their pressure follows the instantaneous Newtonian or
        slender-body increment, module docstring).
        """
        u_l = np.sqrt(np.maximum(u_inf**2 + 2.0 / (gamma - 1.0) * (a_inf**2 - a_l0**2), 0.0))
        m_l = np.maximum(u_l / a_l0, self.min_local_mach)
        t_end = self._x / (a_l0 * (m_l - 1.0))
        n_lag = int(math.ceil(float(t_end.max()) / dt)) + 2
        t = np.arange(n_lag)[:, None] * dt
        b = np.sqrt(m_l * m_l - 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(t > 0.0, self._x / (a_l0 * np.where(t > 0.0, t, 1.0)) - m_l, 1.0)
        u = np.clip(u, -1.0, 1.0)
        g = np.clip((1.0 + m_l * u) / (m_l + u), -1.0, 1.0)
        r = 0.5 * (1.0 + m_l / b) + (np.arcsin(u) - (m_l / b) * np.arcsin(g)) / math.pi
        weight = (r - 1.0) / (m_l / b - 1.0)
        # no clipping: just after the first arrival the exact solution dips below the
        # piston value (R < 1, A < 0; R ~ 1 - sqrt(2(1 - u))/(pi (M + 1)) near u = 1)
        kern = 1.0 - weight
        kern[-1] = 0.0
        if self.model.incidence != "local-inclination":
            kern[:, : self.model._n_body] = 0.0  # impact theory: no memory (module docstring)
        return kern

    def _lagging(self, s, kern):
        return self._lag_increments(np.diff(s, axis=0, prepend=s[:1]), kern)

    def _lag_increments(self, ds, kern):
        """``e(t_n) = sum_k kern(t_n - t_k) ds_k``: the lagging part of increments ``ds`` (n, P)."""
        s = ds
        if not np.any(ds):
            return np.zeros_like(s)
        nz = np.flatnonzero(np.any(ds != 0.0, axis=1))
        e = np.zeros_like(s)
        if nz.size * kern.shape[0] < 4 * s.shape[0] * math.log2(s.shape[0] + kern.shape[0] + 1):
            for k in nz:  # few steps: direct superposition (exact zeros after the kernel)
                j = min(kern.shape[0], s.shape[0] - k)
                e[k : k + j] += kern[:j] * ds[k]
            return e
        e = fftconvolve(ds, kern, mode="full", axes=0)[: s.shape[0]]
        e[np.abs(e) < 1e-13 * float(np.abs(ds).max())] = 0.0  # FFT round-off is not memory
        return e

    def _blend(self, s, p, a_l, b: _Batch, kern, gamma):
        """Pressures of ``indicial_state="blend"``: ``p_ss(s) - sum_k (1 - A) dm_k``.

        ``dm_k`` is the memory part of the input step k, the steady change minus the
        piston change about the state before it (module docstring); ``p`` and ``a_l``
        are the quasi-steady states of the rows (not modified).
        """
        ds = np.diff(s, axis=0)
        steps = np.flatnonzero(np.any(ds != 0.0, axis=1))
        if not steps.size:
            return p
        prev, new = steps, steps + 1
        p_prev, a_prev = p[prev], a_l[prev]
        u2 = (b.mach[prev] * b.a_inf[prev]) ** 2
        g1 = 2.0 / (gamma - 1.0)
        u_l = np.sqrt(np.maximum(u2[:, None] + g1 * (b.a_inf[prev, None] ** 2 - a_prev**2), 0.0))
        w = u_l * np.sin(np.arcsin(np.clip(s[new], -1, 1)) - np.arcsin(np.clip(s[prev], -1, 1)))
        dm = np.zeros_like(p)
        dm[new] = (p[new] - p_prev) - (self.model._piston(p_prev, a_prev, w, gamma) - p_prev)
        e = self._lag_increments(dm, kern)
        if not np.any(e):
            return p
        return np.maximum(p - e, P_FLOOR * b.p_inf[:, None])

    # -- jets ----------------------------------------------------------------------------
    def _jet_increments(self, cols, n, dt, b: _Batch, p_qs, gamma):
        """Per-jet pressure-increment histories (n, P), combined by the caller."""
        m = self.model
        jets = {j: cols[j] for j in JET_NAMES if j in cols and np.any(cols[j] != 0.0)}
        if not jets:
            return []
        tji = self.jet_transient
        state_id = b.inv  # rows with the same quasi-steady state share their JI fields
        out = []
        for name, hist in jets.items():
            if tji is not None:
                hist = tji.lag(hist, dt)
            for side, nozzle in ((1.0, m._nozzles[name]), (-1.0, m._opposite[name])):
                level = np.maximum(side * hist, 0.0)
                if np.any(level > 0.0):
                    out.append(self._one_jet(nozzle, level, state_id, b, p_qs, gamma, dt))
        return out

    def _one_jet(self, nozzle, level, state_id, b, p_qs, gamma, dt):
        m = self.model
        mod = m.pressure_modifier
        n, npan = level.shape[0], p_qs.shape[1]
        cache = {}

        def field(lev, i):
            if lev == 0.0:
                return None
            key = (lev, state_id[i])
            hit = cache.get(key)
            if hit is None:
                qd = 0.5 * gamma * b.p_inf[i] * b.mach[i] ** 2
                flow = FlowState3D(
                    float(b.mach[i]),
                    float(b.p_inf[i]),
                    float(b.T_inf[i]),
                    gamma,
                    0.0,
                    float(b.mach[i] * b.a_inf[i]),
                    float(b.p_inf[i] / (R_AIR * b.T_inf[i])),
                    float(b.a_inf[i]),
                    float(qd),
                    direction=tuple(float(x) for x in b.direction[i]),
                )
                js = JetState(nozzle, float(lev), m.jet_T0, gamma)
                p_off = p_qs[state_id[i]]
                if hasattr(mod, "jet_increment"):
                    r, xi, params, where = mod.jet_increment(m.mesh_, flow, p_off, js)
                    u_j = where.local_flow.velocity
                    x_s = params.separation_distance
                else:  # a user modifier without coordinates: steady field only
                    r = mod(m.mesh_, flow, p_off, [js]) - p_off
                    xi, x_s, u_j = None, None, None
                if self.jet_transient is not None and xi is not None:
                    u_j = self.jet_transient.speed(u_j, flow.velocity)
                hit = (r, xi, x_s, u_j)
                if len(cache) > 512:
                    cache.clear()
                cache[key] = hit
            return hit

        steps = np.flatnonzero(np.diff(level) != 0.0) + 1
        out = np.empty((n, npan))
        if self.jet_transient is None or steps.size == 0:
            for i in range(n):
                f = field(level[i], i)
                out[i] = 0.0 if f is None else f[0]
            return out
        tji = self.jet_transient

        def settle_time(inc, i):
            k, lp, ln = inc
            big = field(max(ln, lp), i)
            _, xi, x_s, u_j = big
            return 0.0 if xi is None else tji.settle_time(xi, x_s, u_j)

        settled = level[0]
        active = []  # (k, previous level, new level), oldest first
        ptr = 0
        for i in range(n):
            while ptr < steps.size and steps[ptr] <= i:
                k = steps[ptr]
                active.append((k, level[k - 1], level[k]))
                ptr += 1
            # the oldest increments that are fully established join the settled base
            while active and (i - active[0][0]) * dt >= settle_time(active[0], i):
                settled = active.pop(0)[2]
            base = field(settled, i)
            r = np.zeros(npan) if base is None else base[0].copy()
            for k, lp, ln in active:
                fn, fp = field(ln, i), field(lp, i)
                _, xi, x_s, u_j = fn if ln >= lp else fp
                tau = (i - k) * dt
                msk = 1.0 if xi is None else tji.mask(xi, tau, x_s, u_j)
                rn = 0.0 if fn is None else fn[0]
                rp = 0.0 if fp is None else fp[0]
                r += (rn - rp) * msk
            out[i] = r
        return out

    # -- public -------------------------------------------------------------------------
    def simulate(self, inputs, *, dt=None, gamma=1.4, return_pressures=False):
        """Load histories for input histories on a uniform time step.

        Parameters
        ----------
        inputs : DataFrame or dict of arrays
            Columns listed in the module docstring.
        dt : float, optional
            Time step (s) if ``inputs`` has no ``time`` column.
        gamma : float, default 1.4
        return_pressures : bool, default False
            Also return the (n_steps, n_panels) panel pressures p/q.

        Returns
        -------
        DataFrame
            ``time``, C_X, C_Y, C_Z, C_MX, C_MY, C_MZ, CN, CA, Cm, CL, CD,
            ``Q_long_<i>``, ``Q_lat_<i>`` (and the pressure array if asked).
        """
        m = self.model
        cols, n, dt = self._parse(inputs, dt)
        b = self._batch(cols, n, gamma)
        first = np.zeros(b.sin_d_u.shape[0], dtype=np.intp)
        first[b.inv[::-1]] = np.arange(n)[::-1]  # a row of each unique state
        p_u, a_u = self._lookup(b.sin_d_u, b.mach[first], b.p_inf[first], b.a_inf[first], gamma)
        p = p_u[b.inv]
        a_l = a_u[b.inv]
        w = self._rate_velocity(cols, n) if m.piston_order else None
        if self.memory and n > 1:
            s = b.sin_d_u[b.inv]
            u_inf = b.mach[0] * b.a_inf[0]
            kern = self.kernel(a_l[0], b.a_inf[0], u_inf, dt, gamma)
            if self.indicial_state == "blend":
                p = self._blend(s, p, a_l, b, kern, gamma)
                rows = np.array([], dtype=np.intp)
            else:
                e = self._lagging(s, kern)
                rows = np.flatnonzero(np.any(e != 0.0, axis=1))
            if rows.size:
                s_eff = np.clip(s[rows] - e[rows], -1.0, 1.0)
                pe, ae = self._lookup(s_eff, b.mach[rows], b.p_inf[rows], b.a_inf[rows], gamma)
                u2 = (b.mach[rows] * b.a_inf[rows]) ** 2
                u_l = np.sqrt(
                    np.maximum(
                        u2[:, None] + 2.0 / (gamma - 1.0) * (b.a_inf[rows, None] ** 2 - ae**2),
                        0.0,
                    )
                )
                p[rows], a_l[rows] = pe, ae
                if w is None:
                    w = np.zeros_like(p)
                w[rows] += u_l * np.sin(np.arcsin(s[rows]) - np.arcsin(s_eff))
        if w is not None:
            rows = np.flatnonzero(np.any(w != 0.0, axis=1))
            if rows.size:
                p[rows] = self._rates(p[rows], a_l[rows], b, rows, w[rows], gamma)
        if m.crossflow_ is not None:
            need = any(j in cols and np.any(cols[j] != 0.0) for j in JET_NAMES)
            p_pre = p
            p, p_u = self._crossflow(b, p, p_u, first, gamma, need)
            if self.crossflow_lag is not None and n > 1:
                p = self._lagged_crossflow(cols, n, dt, b, p_pre, p, gamma)
        if self.apparent_mass and n > 1:
            am = self.apparent_mass_pressure(cols, n, dt, b)
            if am is not None:
                rows, dp = am
                nb = m._n_body
                p = p.copy()
                floor = P_FLOOR * b.p_inf[rows, None]
                p[rows, :nb] = np.maximum(p[rows, :nb] + dp, floor)
        incs = self._jet_increments(cols, n, dt, b, p_u, gamma)
        if incs:
            p = combine_increments(p, incs)
        out = self._integrate(b, p, cols, gamma)
        out.insert(0, "time", cols["time"])
        if return_pressures:
            qd = 0.5 * gamma * b.p_inf * b.mach**2
            return out, p / qd[:, None]
        return out

    def _rates(self, p, a_l, b: _Batch, rows, w, gamma):
        """:meth:`AeroModel3D._rate_pressure` on ``rows``, grouped by free stream."""
        m = self.model
        if m.incidence == "local-inclination":
            return m._piston(p, a_l, w, gamma)
        s = b.sin_d_u[b.inv[rows]]
        keys = np.stack([b.mach[rows], b.p_inf[rows], b.a_inf[rows]], axis=1)
        if np.all(keys == keys[0]):  # one free stream (the usual history)
            uniq, inv = keys[:1], np.zeros(rows.size, dtype=np.intp)
        else:
            uniq, inv = np.unique(keys, axis=0, return_inverse=True)
            inv = inv.reshape(-1)
        out = np.empty_like(p)
        for g in range(uniq.shape[0]):
            r = np.flatnonzero(inv == g) if uniq.shape[0] > 1 else slice(None)
            mg, pg, ag = uniq[g]
            # the body panels have no memory: their p is the steady p_inf r(s) here
            out[r] = m._rate_pressure(
                p[r], a_l[r], s[r], w[r], mg, pg, mg * ag, gamma, at_state=True
            )
        return out

    def _crossflow(self, b: _Batch, p, p_u, first, gamma, need_states):
        """Viscous crossflow on every row (its own pressure sets the leeward floor).

        Rows still at their quasi-steady state take the increment of that state
        (computed once per state); ``p_u`` (the jet-off states the jet interaction
        reads) is updated when ``need_states``.
        """
        m = self.model
        k = m.n_modes_
        nb = m._n_body

        def geometry(states):
            g = b.geom_u[states]
            eta = b.geo_modal[g, :k] if k else None
            eta_lat = b.geo_modal[g, k:] if k else None
            return m.crossflow_geometry(b.direction_u[states], eta, eta_lat)

        p = p.copy()
        moved = np.any(p[:, :nb] != p_u[b.inv, :nb], axis=1)
        still = np.flatnonzero(~moved)
        states = np.unique(b.inv[still])
        if need_states:
            states = np.arange(p_u.shape[0])
        p_u = p_u.copy()
        if states.size:
            i = first[states]
            dp = m.crossflow_increment(
                geometry(states), p_u[states, :nb], b.mach[i], b.p_inf[i], gamma
            )
            p_u[states, :nb] = m._crossflow_bounds(
                p_u[states, :nb], dp, b.mach[i], b.p_inf[i], gamma
            )
            where = np.full(p_u.shape[0], -1)
            where[states] = np.arange(states.size)
            r = still
            j = where[b.inv[r]]
            p[r, :nb] = m._crossflow_bounds(p[r, :nb], dp[j], b.mach[r], b.p_inf[r], gamma)
        rows = np.flatnonzero(moved)
        if rows.size:
            dp = m.crossflow_increment(
                geometry(b.inv[rows]), p[rows, :nb], b.mach[rows], b.p_inf[rows], gamma
            )
            p[rows, :nb] = m._crossflow_bounds(p[rows, :nb], dp, b.mach[rows], b.p_inf[rows], gamma)
        return p, p_u

    # -- body of revolution: ring crossflow, its lag, apparent mass ------------------------
    def _ring_states(self, cols, n, b: _Batch, rates):
        """Relative flow at each body ring, in the ring's frame (n, R, 3).

        ``rates=False``: the unit free-stream direction (``(cos sigma, sin sigma e_c)``
        of the ring, as :meth:`AeroModel3D.crossflow_geometry`); ``rates=True``: the
        velocity (m/s) of the fluid relative to the ring axis, ``U V - v_axis`` with the
        axis velocity from the body rates (about the c.g.) and the modal velocities.
        """
        m = self.model
        nr = self._ring_x.shape[0]
        k = m.n_modes_
        geo = b.geo_modal
        sl = geo[:, :k] @ self._ring_dphi.T if k else np.zeros((geo.shape[0], nr))
        st = geo[:, k:] @ self._ring_dphi.T if k else np.zeros((geo.shape[0], nr))
        rot = (np.cos(sl), np.sin(sl), np.cos(st), np.sin(st))  # per geometry (G, R)

        def to_ring(vec, g):
            c1, s1, c2, s2 = (r[g] for r in rot)
            # undo the lateral, then the longitudinal rotation (crossflow_geometry)
            x = vec[..., 0] * c2 + vec[..., 1] * s2
            y = vec[..., 1] * c2 - vec[..., 0] * s2
            z = vec[..., 2]
            return np.stack([x * c1 + z * s1, y, z * c1 - x * s1], axis=-1)

        # per unique state, then per row (most rows of a step history share a state)
        g = to_ring(np.broadcast_to(b.direction_u[:, None, :], (b.direction_u.shape[0], nr, 3)),
                    b.geom_u)[b.inv]  # fmt: skip
        if not rates:
            return g
        g = g * (b.mach * b.a_inf)[:, None, None]
        rr = np.stack([cols.get(c, np.zeros(n)) for c in ("p", "q", "r")], axis=1)
        ed = self._modal(cols, n, "long", rate=True)
        el = self._modal(cols, n, "lat", rate=True)
        if not np.any(rr[:, 1:] != 0.0) and ed is None and el is None:
            return g  # roll about the axis moves no ring axis
        om = rr * np.array([-1.0, 1.0, -1.0])  # dissertation frame -> vehicle axes
        arm = self._ring_x - m.x_cg_  # axis point relative to the c.g. (x only)
        vel = np.zeros((n, nr, 3))
        vel[..., 1] = om[:, 2:3] * arm[None, :]
        vel[..., 2] = -om[:, 1:2] * arm[None, :]
        if ed is not None:
            vel[..., 2] += ed @ self._ring_phi.T
        if el is not None:
            vel[..., 1] += el @ self._ring_phi.T
        return g - to_ring(vel, b.geom_u[b.inv])

    def _lagged_crossflow(self, cols, n, dt, b: _Batch, p_pre, p, gamma):
        """Viscous crossflow at the lagged ring states (:class:`CrossflowLag`) where they lag.

        ``p_pre`` are the pressures before the crossflow, ``p`` with the quasi-steady one;
        rows whose lagged state equals their own keep ``p``.
        """
        m = self.model
        g = self._ring_states(cols, n, b, rates=False)
        if not np.any(g != g[:1]):
            return p
        u0 = float(b.mach[0] * b.a_inf[0])
        gl = self.crossflow_lag.apply(g, self._ring_x, u0, dt)
        rows = np.flatnonzero(np.any(np.abs(gl - g) > 1e-15, axis=(1, 2)))
        if not rows.size:
            return p
        gr = gl[rows]
        sn = np.hypot(gr[..., 1], gr[..., 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            ey = np.where(sn > 1e-300, gr[..., 1] / sn, 0.0)
            ez = np.where(sn > 1e-300, gr[..., 2] / sn, 0.0)
        n0 = m._xf_n0
        ndot = ey[..., None] * n0[None, ..., 1] + ez[..., None] * n0[None, ..., 2]
        cs = gr[..., 0] / np.maximum(np.hypot(gr[..., 0], sn), 1e-300)
        sn = sn / np.maximum(np.hypot(gr[..., 0], sn), 1e-300)
        nb = m._n_body
        geo = (ndot, m._xf_area, sn, m._xf_nr, cs)
        mach, p_inf = b.mach[rows], b.p_inf[rows]
        dp = m.crossflow_increment(geo, p_pre[rows, :nb], mach, p_inf, gamma)
        p = p.copy()
        p[rows, :nb] = m._crossflow_bounds(p_pre[rows, :nb], dp, mach, p_inf, gamma)
        return p

    def apparent_mass_pressure(self, cols, n, dt, b: _Batch):
        """Apparent-mass pressure increments (Pa) of the body panels: ``(rows, dp)`` or None.

        The ``d/dt`` part of slender-body theory, ``f = rho S dv_c/dt`` per ring
        (:mod:`fsji_cases.vehicle.slender`, with its acoustic relief ``tau = r/a_inf``),
        ``v_c`` the crossflow velocity of the fluid relative to the ring axis
        (:meth:`_ring_states`), put on the ring as ``dp_j = -F . n_j / sum A n_z^2``
        (the cosine distribution of slender-body theory, ``-rho r cos(phi) dv_c/dt`` on
        a circle). ``dp`` (len(rows), n_body) on the rows that carry a load; None when
        ``v_c`` is constant.
        """
        m = self.model
        vc = self._ring_states(cols, n, b, rates=True)[..., 1:]  # (n, R, 2): y, z
        if not np.any(vc != vc[:1]):
            return None
        tau = np.maximum(self._ring_r, 1e-9) / float(b.a_inf[0])
        rel = relieved_rate(vc, tau[:, None], dt)
        # rows with a load (a relieved step leaves round-off behind: not a load)
        rows = np.flatnonzero(np.any(np.abs(rel) > 1e-13 * np.abs(rel).max(), axis=(1, 2)))
        rho = b.p_inf[rows] / (R_AIR * b.T_inf[rows])
        force = rel[rows] * (rho[:, None] * (self._ring_volume / tau)[None, :])[..., None]
        n0 = m._xf_n0
        dp = -(force[..., 0:1] * n0[None, ..., 1] + force[..., 1:2] * n0[None, ..., 2])
        dp = dp / self._ring_den[None, :, None]
        return rows, dp.reshape(rows.size, -1)

    def _integrate(self, b: _Batch, p, cols, gamma):
        m = self.model
        k = m.n_modes_
        dp = p - b.p_inf[:, None]
        geo = b.geom_u[b.inv]
        res = np.empty((p.shape[0], 6 + 2 * k))
        wts = b.weights
        if wts.shape[0] <= 16:
            for g in range(wts.shape[0]):
                rows = np.flatnonzero(geo == g)
                res[rows] = dp[rows] @ wts[g]
        else:  # many geometries (smooth bending history): row-wise, in chunks
            for i in range(0, p.shape[0], 256):
                sl = slice(i, i + 256)
                res[sl] = np.einsum("np,npk->nk", dp[sl], wts[geo[sl]])
        force, moment = res[:, :3], res[:, 3:6]
        qd = 0.5 * gamma * b.p_inf * b.mach**2
        qs = qd * m.s_ref_
        cf = force * np.array([-1.0, 1.0, -1.0]) / qs[:, None]
        cm = moment * np.array([-1.0, 1.0, -1.0]) / (qs[:, None] * m.l_ref_)
        alpha = cols.get("alpha", np.zeros(len(qd)))
        cn, ca = -cf[:, 2], -cf[:, 0]
        data = {
            "C_X": cf[:, 0],
            "C_Y": cf[:, 1],
            "C_Z": cf[:, 2],
            "C_MX": cm[:, 0],
            "C_MY": cm[:, 1],
            "C_MZ": cm[:, 2],
            "CN": cn,
            "CA": ca,
            "Cm": cm[:, 1],
            "CL": cn * np.cos(alpha) - ca * np.sin(alpha),
            "CD": cn * np.sin(alpha) + ca * np.cos(alpha),
        }
        for i in range(k):
            data[f"Q_long_{i}"] = res[:, 6 + i]
            data[f"Q_lat_{i}"] = res[:, 6 + k + i]
        return pd.DataFrame(data)

    def simulator(self, inputs, outputs=("CL", "Cm"), base=None, dt=1e-4):
        """Return ``simulate(u (n_steps, n_inputs)) -> y (n_steps, n_outputs)`` for romkit.

        Parameters
        ----------
        inputs : sequence of str
            Input columns carried by the columns of ``u`` (e.g. ``("alpha",
            "tip_long", "attitude")``).
        outputs : sequence of str
            Output columns of :meth:`simulate`.
        base : dict, optional
            Constant values of the other inputs (default Mach 3 at 21.3 km, the
            Sec. 8.2 reference condition).
        dt : float, default 1e-4
            Time step (s) of ``u``.
        """
        inputs = tuple(inputs)
        outputs = tuple(outputs)
        base = {"altitude": 21336.0, "mach": 3.0} if base is None else dict(base)

        def simulate(u):
            u = np.asarray(u, dtype=float)
            if u.ndim == 1:
                u = u[:, None]
            if u.ndim != 2 or u.shape[1] != len(inputs):
                raise ValueError(
                    f"`u` must be (n_steps, {len(inputs)}) for inputs {inputs}; got {u.shape}."
                )
            cols = {k: np.full(u.shape[0], float(v)) for k, v in base.items()}
            for j, name in enumerate(inputs):
                cols[name] = cols.get(name, 0.0) + u[:, j]
            y = self.simulate(cols, dt=dt)
            return y.loc[:, list(outputs)].to_numpy()

        return simulate

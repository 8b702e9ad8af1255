"""Transient 1: a flat plate given a step in incidence, CFD vs the local indicial model.

The indicial problem, and why by a frame change
-----------------------------------------------
A flat plate (slip wall ``y = 0``, ``0 <= x <= c``, Euler) in a uniform stream along
x is the steady state at incidence 0. The case starts instead with the *whole*
field (initial condition and inflow boundaries) turned towards the wall by
``dalpha`` (:attr:`WallCase.flow_angle`): in the body frame every fluid particle
carries the normal velocity ``-U sin(dalpha)`` at ``t = 0`` while the wall stays
where it is. That is the plate impulsively given the incidence ``dalpha`` at
``t = 0`` with no pitch rate and no displacement -- exactly the *indicial*
(step-in-incidence, step-in-normal-velocity) problem of Chang (1948) and Lomax,
Heaslet, Fuller & Sluder (NACA Rep. 1077, 1952), whose linear solution is the
kernel of the local indicial model (:func:`fsji_cases.vehicle.unsteady.indicial_pressure_ratio`).
A mesh rotation would be another problem: the plate pitched about a pivot
through a finite angle in a finite time, with a pitch rate, a normal velocity
varying linearly along the chord and moving boundaries; its response is the
convolution of the indicial one with that motion, not the indicial response
itself. The frame change needs neither a moving mesh nor a time-varying boundary
condition.

One case is one surface, as for the steady planar cases
(:mod:`fsji_cases.cfd._validation`): ``dalpha > 0`` is the windward (compression)
surface, ``dalpha < 0`` the leeward (expansion) one; the surfaces of a flat plate
do not communicate ahead of the trailing edge in supersonic flow.

Domain. Every disturbance of the plate stays inside the leading-edge wave (the
Mach wedge of the free stream in linear theory, the leading-edge shock or the
first expansion wave otherwise), so the fixed free stream of the left and top
boundaries is exact as long as the top boundary rises faster than that wave:
its angle to the wall is the final wave angle (oblique-shock angle ``beta`` minus
``dalpha`` windward, Mach angle plus ``|dalpha|`` leeward) plus ``TOP_MARGIN_DEG``;
the upward-running piston wave then never reaches it inside the domain (the
domain ends at the trailing edge), so there is no reflection to keep out of
the record. The record runs to ``RECORD`` times the linear settling time
``c/(U - a)`` (or 1.3 times the settling time ``c/(U_2 - a_2)`` behind the final
oblique shock, whichever is longer), sampled ``N_SAMPLES`` times.

References and the model (module :mod:`fsji_cases.vehicle.unsteady`)
--------------------------------------------------------------------
- :func:`linear_pressure`: the exact linear solution ``p/p_inf - 1 = gamma M
  sin(dalpha) R(x, t)`` (``R`` of the module docstring of
  :mod:`fsji_cases.vehicle.unsteady`; piston theory ``R = 1`` before the
  leading-edge signal arrives at ``t = x/(U+a)``, Ackeret ``M/B`` after
  ``t = x/(U-a)``);
- :func:`model_pressure`: the engineering model as :meth:`UnsteadyLoads.simulate`
  applies it to one panel, in either ``indicial_state``: ``"blend"`` (default),
  ``p_0+ + A(x, t) (p_final - p_0+)`` with the indicial weight ``A`` of the
  initial local state, ``p_0+`` third-order local piston theory
  :meth:`AeroModel._piston` about the initial state and ``p_final`` the steady
  kernel :meth:`AeroModel.steady_pressure_ratio` (tangent wedge / Prandtl-Meyer);
  ``"effective"``, the steady kernel at ``s_eff = s_0 + A (s_1 - s_0)`` and
  piston theory about it with ``w = U_l(s_eff) sin(delta - delta_eff)``;
- :func:`piston_exact`: the exact 1-D piston (a shock for compression, a simple
  wave for expansion), the true nonlinear value at ``t = 0+`` that third-order
  piston theory approximates;
- :func:`weighted_pressure`: the blend written from its three pieces (end values
  and the linear weight) independently of the vehicle model's code path.

Tables: :func:`case_tables` / :func:`build_indicial_tables` (shipped:
``indicial_history``, ``indicial_lift``, ``indicial_cases``) and
:func:`indicial_summary` (the study's ``cfd_indicial_summary``; :func:`model_columns`
recomputes the shipped model columns with today's model). Findings are in
the "Transient 1" subsection of the CFD section of ``docs/reproduction.md``.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from fsji_cases import gasdynamics as gd
from fsji_cases.cfd._cases import R_AIR, WallCase
from fsji_cases.cfd._validation import P_INF, T_INF, oblique_shock_mach
from fsji_cases.vehicle import AeroModel, Vehicle
from fsji_cases.vehicle.unsteady import (
    DEFAULT_INDICIAL_STATE,
    INDICIAL_STATES,
    MIN_LOCAL_MACH,
    indicial_pressure_ratio,
    indicial_weight,
)

#: Chord of the plate (m).
CHORD = 0.1
#: Top boundary angle above the final leading-edge wave (deg).
TOP_MARGIN_DEG = 8.0
#: Domain height at the leading edge in chords.
HEIGHT = 0.25
#: Record length in linear settling times c/(U - a).
RECORD = 2.0
#: Wall samples over the record.
N_SAMPLES = 150
#: The shipped set: (mach, dalpha_deg). Windward > 0, leeward < 0.
INDICIAL_SET = (
    (1.5, 1.0),
    (1.5, 5.0),
    (2.0, 1.0),
    (2.0, 5.0),
    (3.0, 1.0),
    (3.0, 5.0),
    (2.0, 10.0),
    (2.0, -5.0),
    (2.0, -10.0),
)
#: Grid check: this case also on a grid of half the cells in each direction.
GRID_CHECK = (2.0, 5.0)
#: Stations (x/c) of the shipped pressure histories.
STATIONS = (0.1, 0.25, 0.5, 0.75, 0.95)


def _speed_of_sound(T_inf: float = T_INF, gamma: float = 1.4) -> float:

    return math.sqrt(gamma * R_AIR * T_inf)


def wave_angle(mach: float, dalpha_deg: float, gamma: float = 1.4) -> float:
    """Angle to the wall (deg) of the final leading-edge wave after the step.

    The oblique-shock angle minus ``dalpha`` (windward; the stream is turned
    towards the wall by ``dalpha``) or the Mach angle plus ``|dalpha|`` (leeward).
    NaN if the shock is detached.
    """
    a = math.radians(dalpha_deg)
    if a > 0:
        beta = float(gd.oblique_shock_beta(mach, a, gamma))
        return math.degrees(beta - a)
    return math.degrees(math.asin(1.0 / mach) - a)


def settling_time(mach: float, dalpha_deg: float, chord: float = CHORD, gamma: float = 1.4):
    """Linear settling time ``c/(U - a)`` and the nonlinear one behind the final wave (s).

    Returns
    -------
    t_lin, t_nl : float
        ``t_nl = c/(U_2 - a_2)`` with the state behind the oblique shock (windward) or
        the Prandtl-Meyer expansion (leeward).
    """
    a_inf = _speed_of_sound(gamma=gamma)
    t_lin = chord / (a_inf * (mach - 1.0))
    th = math.radians(abs(dalpha_deg))
    if dalpha_deg > 0:
        p2 = float(gd.oblique_shock_pressure_ratio(mach, th, gamma))
        m2 = float(oblique_shock_mach(mach, th, gamma))
        a2 = a_inf * math.sqrt(float(gd.rankine_hugoniot_temperature_ratio(p2, gamma)))
    else:
        p2, m2 = (float(v) for v in gd.expansion_pressure_ratio(mach, th, gamma))
        a2 = a_inf * p2 ** ((gamma - 1.0) / (2.0 * gamma))
    return t_lin, chord / (a2 * (m2 - 1.0))


def indicial_case(
    mach: float,
    dalpha_deg: float,
    *,
    n_x: int = 200,
    n_y: int = 60,
    chord: float = CHORD,
    record: float = RECORD,
    n_samples: int = N_SAMPLES,
    name: str | None = None,
    **kwargs,
) -> WallCase:
    """Build the flat plate given a step in incidence ``dalpha_deg`` at ``t = 0`` (frame change).

    Parameters
    ----------
    mach : float
        Free-stream Mach number (> 1).
    dalpha_deg : float
        Step in incidence (deg, non-zero, ``|dalpha| <= 20``): > 0 windward
        (the stream turned towards the wall), < 0 leeward.
    n_x, n_y : int
        Cells along the plate and across the domain.
    chord : float, default CHORD
    record : float, default RECORD
        Record length in linear settling times ``c/(U - a)`` (at least 1.3 times
        the settling time behind the final wave is recorded).
    n_samples : int, default N_SAMPLES
        Wall samples over the record (:attr:`WallCase.sample_interval`).
    **kwargs
        Passed to :class:`WallCase` (e.g. ``max_co``, ``y_grading``).

    Returns
    -------
    WallCase
    """
    mach = float(mach)
    dalpha_deg = float(dalpha_deg)
    if not (math.isfinite(mach) and mach > 1.0):
        raise ValueError(f"`mach` must be > 1; got {mach!r}.")
    if not (math.isfinite(dalpha_deg) and 0.0 < abs(dalpha_deg) <= 20.0):
        raise ValueError(
            f"`dalpha_deg` must be non-zero with |dalpha_deg| <= 20; got {dalpha_deg!r}."
        )
    if not (math.isfinite(record) and record >= 1.0):
        raise ValueError(f"`record` must be >= 1 (linear settling times); got {record!r}.")
    if int(n_samples) != n_samples or n_samples < 10:
        raise ValueError(f"`n_samples` must be an integer >= 10; got {n_samples!r}.")
    wave = wave_angle(mach, dalpha_deg)
    if not math.isfinite(wave):
        raise ValueError(
            f"`dalpha_deg` = {dalpha_deg} detaches the leading-edge shock at Mach {mach}."
        )
    top = min(wave + TOP_MARGIN_DEG, 75.0)
    t_lin, t_nl = settling_time(mach, dalpha_deg, chord)
    t_end = max(record * t_lin, 1.3 * t_nl)
    u_inf = mach * _speed_of_sound()
    side = "windward" if dalpha_deg > 0 else "leeward"
    name = name or f"indicial_M{mach:g}_a{dalpha_deg:g}_{n_x}x{n_y}"
    kw = {
        "height": HEIGHT * chord,
        "top_slope": math.tan(math.radians(top)),
        "y_grading": 2.0,
        "flow_throughs": t_end * u_inf / chord,
        "sample_interval": t_end / int(n_samples),
        "n_writes": 2,
        "flow_angle": dalpha_deg,
        "tags": {
            "family": "indicial",
            "dalpha_deg": dalpha_deg,
            "side": side,
            "chord": chord,
            "t_settle_linear": t_lin,
            "t_settle_nonlinear": t_nl,
        },
    }
    kw.update(kwargs)
    return WallCase(name, (0.0, chord), (0.0, 0.0), mach, P_INF, T_INF, n_x=n_x, n_y=n_y, **kw)


def indicial_cases(quick: bool = False) -> list[WallCase]:
    """Return the shipped set :data:`INDICIAL_SET` plus the grid check of :data:`GRID_CHECK`.

    Parameters
    ----------
    quick : bool, default False
        Half the cells in each direction (100 x 30, grid check 150 x 45), for a
        fast rerun; the shipped data are the full grids (200 x 60, grid check 300 x 90).
    """
    nx, ny = (100, 30) if quick else (200, 60)
    cases = [indicial_case(m, a, n_x=nx, n_y=ny) for m, a in INDICIAL_SET]
    cases.append(indicial_case(*GRID_CHECK, n_x=3 * nx // 2, n_y=3 * ny // 2))
    return cases


# ------------------------------------------------------------------ references and the model
def _default_model():
    # the default kernels and piston order of the panel model; the mesh is not used
    return AeroModel(Vehicle.baseline(), n_x=6, n_phi=4, tabulated=False)


def linear_pressure(x, t, mach, dalpha_deg, *, a_inf=None, gamma=1.4):
    """Exact linear ``p/p_inf`` on a flat plate after a step in incidence.

    ``p/p_inf - 1 = gamma M sin(dalpha) R(x, t)`` (``p' = rho a w0 R`` with ``w0 = U
    sin(dalpha)``), ``R`` the exact 2-D local indicial pressure of Chang (1948) /
    Lomax et al. (NACA Rep. 1077): :func:`fsji_cases.vehicle.unsteady.indicial_pressure_ratio`.

    Parameters
    ----------
    x, t : array_like
        Distance behind the leading edge (m) and time since the step (s), broadcast.
    mach : float
    dalpha_deg : float
        Step in incidence (deg; < 0 leeward).
    a_inf : float, optional
        Free-stream speed of sound (m/s; default that of ``T_INF``).
    gamma : float, default 1.4
    """
    a = _speed_of_sound(gamma=gamma) if a_inf is None else float(a_inf)
    r = indicial_pressure_ratio(x, t, mach, a)
    return 1.0 + gamma * mach * math.sin(math.radians(dalpha_deg)) * r


def panel_step_pressure(
    x,
    t,
    mach,
    s0,
    s1,
    *,
    model=None,
    a_inf=None,
    gamma=1.4,
    min_local_mach=None,
    indicial_state=None,
):
    """``p/p_inf`` of one panel of the local indicial model after a step ``s0 -> s1`` at t = 0.

    What :meth:`fsji_cases.vehicle.unsteady.UnsteadyLoads.simulate` does to one panel
    (module docstring of :mod:`fsji_cases.vehicle.unsteady`), with the model's own
    functions: the initial local state (``a_l0``, ``U_l0`` from the energy equation,
    ``M_l0 = max(U_l0/a_l0, min_local_mach)``) from the steady kernel at ``s0``; the
    weight ``A = indicial_weight(x, t, M_l0, a_l0)``; the adapted inclination
    ``s_eff = s - e = s0 + A (s1 - s0)``; the steady state ``p_ss, a_l`` at ``s_eff``
    (``model._pressure_at``: :meth:`AeroModel.steady_pressure_ratio`, tangent wedge /
    Prandtl-Meyer, with ``a_l`` from the Rankine-Hugoniot temperature ratio); local
    piston theory of the model's ``piston_order`` (:meth:`AeroModel._piston`) about it
    with ``w = U_l(s_eff) sin(asin s1 - asin s_eff)`` (``indicial_state="effective"``);
    or, ``indicial_state="blend"``, ``p_0+ + A (p_ss(s1) - p_0+)`` with ``p_0+`` that
    piston theory about the state at ``s0`` with ``w = U_l0 sin(asin s1 - asin s0)``.

    Parameters
    ----------
    x, t : array_like
        Distance from the leading edge / nose (m) and time since the step (s, >= 0).
    mach : float
        Free-stream Mach number.
    s0, s1 : float
        Sine of the local inclination before and after the step.
    model : AeroModel, optional
        Default: ``AeroModel(Vehicle.baseline(), tabulated=False)`` (exact kernels,
        piston order 3).
    a_inf : float, optional
        Free-stream speed of sound (m/s; default that of ``T_INF``).
    gamma : float, default 1.4
    min_local_mach : float, optional
        Floor of the kernel's local Mach number (default
        :data:`fsji_cases.vehicle.unsteady.MIN_LOCAL_MACH`).
    indicial_state : {"blend", "effective"}, optional
        The composition of :class:`~fsji_cases.vehicle.unsteady.UnsteadyLoads`
        (default its default,
        :data:`~fsji_cases.vehicle.unsteady.DEFAULT_INDICIAL_STATE`).

    Returns
    -------
    ndarray
        ``p/p_inf`` broadcast over ``x`` and ``t``.
    """
    state = DEFAULT_INDICIAL_STATE if indicial_state is None else indicial_state
    if state not in INDICIAL_STATES:
        raise ValueError(f"`indicial_state` must be one of {INDICIAL_STATES}; got {state!r}.")
    model = _default_model() if model is None else model
    a = _speed_of_sound(gamma=gamma) if a_inf is None else float(a_inf)
    mlm = MIN_LOCAL_MACH if min_local_mach is None else float(min_local_mach)
    for v, nm in ((s0, "s0"), (s1, "s1")):
        if not (math.isfinite(v) and -1.0 <= v <= 1.0):
            raise ValueError(f"`{nm}` must be a sine in [-1, 1]; got {v!r}.")
    x, t = np.broadcast_arrays(np.asarray(x, float), np.asarray(t, float))
    if np.any(t < 0):
        raise ValueError("`t` must be >= 0 (time since the step).")
    u_inf = mach * a
    g1 = 2.0 / (gamma - 1.0)

    def local(sin_d):
        p, a_l = model._pressure_at(mach, gamma, np.asarray(sin_d, float), 1.0, a, True)
        u_l = np.sqrt(np.maximum(u_inf**2 + g1 * (a**2 - a_l**2), 0.0))
        return p, a_l, u_l

    p_0, a_l0, u_l0 = local(np.array([s0]))
    m_l0 = max(float(u_l0[0] / a_l0[0]), mlm)
    weight = indicial_weight(x, t, m_l0, float(a_l0[0]))
    if state == "blend":
        w0 = u_l0 * math.sin(math.asin(s1) - math.asin(s0))
        p_start = float(model._piston(p_0, a_l0, w0, gamma)[0])
        p_end = float(local(np.array([s1]))[0][0])
        return p_start + weight * (p_end - p_start)
    s_eff = np.clip(s0 + weight * (s1 - s0), -1.0, 1.0)
    p, a_l, u_l = local(s_eff.ravel())
    w = u_l * np.sin(math.asin(s1) - np.arcsin(s_eff.ravel()))
    return model._piston(p, a_l, w, gamma).reshape(x.shape)


def model_pressure(
    x, t, mach, dalpha_deg, *, model=None, a_inf=None, gamma=1.4, indicial_state=None
):
    """``p/p_inf`` of the local indicial model on the flat plate (``s0 = 0 -> sin dalpha``).

    :func:`panel_step_pressure` from the plate's initial state (free stream, local
    Mach = ``mach``). At ``t = 0+`` third-order piston theory about the free stream,
    at ``t >= x/(U - a)`` the steady oblique shock / Prandtl-Meyer value; in between
    the composition ``indicial_state`` (default that of ``UnsteadyLoads``).
    """
    return panel_step_pressure(
        x,
        t,
        mach,
        0.0,
        math.sin(math.radians(dalpha_deg)),
        model=model,
        a_inf=a_inf,
        gamma=gamma,
        indicial_state=indicial_state,
    )


def weighted_pressure(x, t, mach, dalpha_deg, *, model=None, a_inf=None, gamma=1.4):
    """Blend the model's end values by the linear weight (``indicial_state="blend"``).

    ``p = p_0+ + A(x, t) (p_final - p_0+)`` with the model's own ``t = 0+`` value
    (third-order piston theory), final value (steady kernel) and indicial weight
    ``A``; on the flat plate this is :func:`model_pressure` with
    ``indicial_state="blend"``, computed here from the three pieces independently
    of :meth:`UnsteadyLoads.simulate` (a test checks that the two agree).
    """
    a = _speed_of_sound(gamma=gamma) if a_inf is None else float(a_inf)
    x, t = np.broadcast_arrays(np.asarray(x, float), np.asarray(t, float))
    p0 = model_pressure(
        0.0 * x, 0.0 * t, mach, dalpha_deg, model=model, a_inf=a, gamma=gamma,
        indicial_state="effective",
    )  # fmt: skip
    pf = final_pressure(mach, dalpha_deg, gamma)
    return p0 + indicial_weight(x, t, mach, a) * (pf - p0)


def model_columns(history: pd.DataFrame, lift: pd.DataFrame, cases: pd.DataFrame):
    """Recompute the model columns of the shipped tables with today's model, both states.

    The shipped ``p_model`` / ``cn_model`` were written with the model of the day the
    CFD ran; this recomputes, from the stored stations, times and case set-up,
    ``p_effective``, ``p_blend`` (:func:`model_pressure` with each
    ``indicial_state``) and ``p_model`` (today's default), and the surface's
    ``cn_effective``, ``cn_blend``, ``cn_model`` on the case's uniform wall faces
    (``n_x`` faces over the chord, as the solver's plate patch).

    Returns
    -------
    (DataFrame, DataFrame)
        Copies of ``history`` and ``lift`` with those columns.
    """
    history, lift = history.copy(), lift.copy()
    for _, c in cases.iterrows():
        mach, da, a, g = (float(c[k]) for k in ("mach", "dalpha_deg", "a_inf", "gamma"))
        chord, nx = float(c["chord"]), int(c["n_x"])
        hm = (history["case"] == c["case"]).to_numpy()
        lm = (lift["case"] == c["case"]).to_numpy()
        xs = (np.arange(nx) + 0.5) * chord / nx
        t = lift.loc[lm, "time"].to_numpy()
        for st in INDICIAL_STATES:
            kw = {"a_inf": a, "gamma": g, "indicial_state": st}
            h = history.loc[hm]
            history.loc[hm, f"p_{st}"] = model_pressure(h["x"], h["time"], mach, da, **kw)
            p = model_pressure(xs[None, :], t[:, None], mach, da, **kw)
            lift.loc[lm, f"cn_{st}"] = _cn(xs, p - 1.0, chord, mach, g)
    history["p_model"] = history[f"p_{DEFAULT_INDICIAL_STATE}"]
    lift["cn_model"] = lift[f"cn_{DEFAULT_INDICIAL_STATE}"]
    return history, lift


def piston_exact(mach, dalpha_deg, gamma=1.4) -> float:
    """Exact 1-D piston ``p/p_inf`` for the normal velocity ``U sin(dalpha)`` (the t = 0+ value).

    Compression (``dalpha > 0``): the shock ahead of a piston of Mach number
    ``M_p = M sin(dalpha)``, ``p/p_inf = 1 + gamma M_p (k M_p + sqrt(1 + k^2 M_p^2))``,
    ``k = (gamma + 1)/4``; expansion: the simple wave ``(1 - (gamma - 1)/2
    M_p)^(2 gamma/(gamma - 1))`` (Anderson, *Modern Compressible Flow*, Ch. 7).
    """
    mp = mach * math.sin(math.radians(dalpha_deg))
    if mp >= 0:
        k = 0.25 * (gamma + 1.0)
        return 1.0 + gamma * mp * (k * mp + math.sqrt(1.0 + k * k * mp * mp))
    return max(1.0 + 0.5 * (gamma - 1.0) * mp, 0.0) ** (2.0 * gamma / (gamma - 1.0))


def final_pressure(mach, dalpha_deg, gamma=1.4) -> float:
    """Steady ``p/p_inf`` after the step: oblique shock (windward) or Prandtl-Meyer (leeward)."""
    th = math.radians(dalpha_deg)
    if th > 0:
        return float(gd.oblique_shock_pressure_ratio(mach, th, gamma))
    return float(gd.expansion_pressure_ratio(mach, -th, gamma)[0])


# ------------------------------------------------------------------ tables
def _cn(x, dp, chord, mach, gamma=1.4):
    """Normal-force coefficient of one surface (on q_inf x chord) from face-centre ``dp``.

    ``c_n = sum (p/p_inf - 1) dx / (gamma M^2 / 2 c)``, face widths from the midpoints
    between face centres (as :func:`fsji_cases.cfd._database._planar_coefficients`);
    > 0 presses onto the wall. ``dp`` may be (n_times, n_faces).
    """
    x = np.asarray(x, float)
    edges = np.concatenate([[0.0], 0.5 * (x[1:] + x[:-1]), [chord]])
    return np.asarray(dp, float) @ np.diff(edges) / (0.5 * gamma * mach**2 * chord)


def case_tables(case: WallCase, history: pd.DataFrame, meta: dict, stations=STATIONS) -> dict:
    """Build the three shipped tables of one finished indicial case.

    Parameters
    ----------
    case : WallCase
        From :func:`indicial_case`.
    history : DataFrame
        ``CaseResult.history`` (time, x, p_ratio per wall face and sample).
    meta : dict
        ``CaseResult.meta`` (cells, steps, CPU seconds, solver version).
    stations : sequence of float
        x/c of the pressure histories kept (the face nearest each).

    Returns
    -------
    dict
        ``history``: p/p_inf at the stations vs time (CFD, linear exact, model);
        ``lift``: c_n(t) of the surface (CFD, linear, model on the same faces);
        ``case``: one row of set-up and cost.
    """
    tags = case.tags
    chord, dalpha = float(tags["chord"]), float(tags["dalpha_deg"])
    mach, a_inf, u_inf = case.mach, case.speed_of_sound, case.velocity
    piv = history.pivot_table(index="time", columns="x", values="p_ratio").sort_index()
    times = piv.index.to_numpy()
    xs = piv.columns.to_numpy()
    p_cfd = piv.to_numpy()
    tt, xx = np.meshgrid(times, xs, indexing="ij")
    p_lin = linear_pressure(xx, tt, mach, dalpha, a_inf=a_inf, gamma=case.gamma)
    p_mod = model_pressure(xx, tt, mach, dalpha, a_inf=a_inf, gamma=case.gamma)
    ident = {"case": case.name, "mach": mach, "dalpha_deg": dalpha, "n_x": case.n_x}
    s = u_inf * times / chord
    lift = pd.DataFrame(
        {
            **ident,
            "time": times,
            "s": s,
            **{
                f"cn_{k}": _cn(xs, p - 1.0, chord, mach, case.gamma)
                for k, p in (("cfd", p_cfd), ("linear", p_lin), ("model", p_mod))
            },
        }
    )
    frames = []
    for st in stations:
        j = int(np.argmin(np.abs(xs - st * chord)))
        frames.append(
            pd.DataFrame(
                {
                    **ident,
                    "station": st,
                    "x": xs[j],
                    "time": times,
                    "s": s,
                    "p_cfd": p_cfd[:, j],
                    "p_linear": p_lin[:, j],
                    "p_model": p_mod[:, j],
                }
            )
        )
    row = {
        **ident,
        "side": tags["side"],
        "n_y": case.n_y,
        "n_cells": meta["n_cells"],
        "n_steps": meta["n_steps"],
        "cpu_seconds": meta["cpu_seconds"],
        "chord": chord,
        "gamma": case.gamma,
        "top_angle_deg": math.degrees(math.atan(case.top_slope)),
        "end_time": case.end_time,
        "sample_interval": case.sample_interval,
        "t_settle_linear": tags["t_settle_linear"],
        "t_settle_nonlinear": tags["t_settle_nonlinear"],
        "u_inf": u_inf,
        "a_inf": a_inf,
        "max_abs_dp_last": meta["max_abs_dp_last"],
        "solver": meta["solver"],
        "openfoam_version": meta["openfoam_version"],
        "key": case.key(),
    }
    return {
        "history": pd.concat(frames, ignore_index=True),
        "lift": lift,
        "case": pd.DataFrame([row]),
    }


def build_indicial_tables(results) -> dict[str, pd.DataFrame]:
    """Shipped tables ``indicial_history``, ``indicial_lift``, ``indicial_cases`` of the group.

    Parameters
    ----------
    results : list of CaseResult
        Finished cases of :func:`indicial_cases` (with their ``history``).
    """
    parts = [case_tables(r.case, r.history, r.meta) for r in results]
    names = {"history": "indicial_history", "lift": "indicial_lift", "case": "indicial_cases"}
    if not parts:
        return {name: pd.DataFrame() for name in names.values()}
    return {name: pd.concat([p[k] for p in parts], ignore_index=True) for k, name in names.items()}


# ------------------------------------------------------------------ summary (study table)
#: Piston plateau window at the aft station, as fractions of the leading-edge
#: signal's arrival time x/(U + a) (the first fraction lets the captured piston
#: wave form over a few cells).
PISTON_WINDOW = (0.4, 0.9)
#: Fraction of the record at its end averaged for the final CFD values.
FINAL_WINDOW = 0.1
#: Stations (x/c) entering the RMS errors (the first one sits in the wiggles of
#: the captured leading-edge shock, it is shown but left out of the norms).
RMS_MIN_STATION = 0.2
#: The impulsive start is captured over the first wall cells: the c_n error norm
#: and the 90 % times start at this fraction of the aft station's arrival time.
STARTUP_FRACTION = 0.4


def last_crossing(s, y, level: float) -> float:
    """Last ``s`` at which ``y`` rises through ``level`` (linear interpolation).

    The last upward crossing, so that the numerical start-up spike of the CFD does
    not count. 0 if ``y >= level`` throughout (reached at ``t = 0+``), NaN if ``y``
    ends below ``level``.
    """
    s, y = np.asarray(s, float), np.asarray(y, float)
    if y.size == 0 or y[-1] < level:
        return float("nan")
    below = np.flatnonzero(y < level)
    if below.size == 0:
        return 0.0
    k = int(below[-1]) + 1
    f = (level - y[k - 1]) / (y[k] - y[k - 1])
    return float(s[k - 1] + f * (s[k] - s[k - 1]))


def _rms(a) -> float:
    a = np.asarray(a, float)
    return float(np.sqrt(np.mean(a * a))) if a.size else float("nan")


#: Station (x/c) of the undershoot-lobe metric of :func:`indicial_summary`.
LOBE_STATION = 0.75


def indicial_summary(history: pd.DataFrame, lift: pd.DataFrame, cases: pd.DataFrame):
    """One row per case: the t = 0+ value, the final value, the time to 90 %, model errors.

    Columns (``p`` is wall p/p_inf, ``cn`` the surface's normal-force coefficient):

    - ``p0_exact_piston`` (:func:`piston_exact`), ``p0_model`` (third-order piston
      theory, the model at t = 0+), ``p0_linear`` (``1 + gamma M sin dalpha``),
      ``p0_cfd``: median CFD sample at the aft station over :data:`PISTON_WINDOW` of
      the leading-edge signal's arrival time (before it, the flow there is 1-D);
    - ``p_final_exact`` (oblique shock / Prandtl-Meyer = the model's final value),
      ``p_final_ackeret``, ``p_final_cfd`` (stations from :data:`RMS_MIN_STATION`,
      last :data:`FINAL_WINDOW` of the record) and ``final_dev`` (CFD / exact - 1);
    - ``s90_*``: chords travelled ``U t/c`` until ``cn`` reaches 90 % of its final
      value for good (:func:`last_crossing`; 0 when the piston value at ``t = 0+``
      is already above 90 %) for ``cfd``, ``linear``, ``model``;
      ``s100_theory = M/(M-1)`` (linear theory settles there; ``s_settle_nonlinear``:
      where the rear front ``x = (U_2 - a_2) t`` behind the final wave leaves the
      trailing edge); ``s90_change_*``:
      until 90 % of the change from the ``t = 0+`` value (the memory part; the
      CFD's 0+ value from ``p0_cfd``). Searched after :data:`STARTUP_FRACTION` of
      the aft station's arrival time (the CFD's start-up spike);
    - ``rms_p_<k>``: RMS of (``k`` - CFD) over the stations from
      :data:`RMS_MIN_STATION` and the samples of the memory window (from the
      arrival ``x/(U + a)`` to the station's settling time, ``x/(U - a)`` or behind
      the final wave, the later), relative to the step's change ``|p_final_exact -
      1|``; ``rms_p_<k>_transient`` relative to the memory part ``|p_final_exact -
      p0_exact_piston|``; ``k`` = ``model``, ``linear`` and ``weighted``
      and the two ``indicial_state`` compositions ``effective`` and ``blend``
      (``model`` is today's default of them); ``rms_cn_<k>``: RMS of the c_n
      error after the start-up relative to the final CFD c_n;
    - ``lobe_<k>``: depth of the undershoot lobe at :data:`LOBE_STATION` (the
      largest excursion against the step from the curve's own ``t = 0+`` value,
      between the first arrival and ``x/(U - a)``; p/p_inf), ``k`` = ``cfd``,
      ``linear``, ``model``, ``effective``, ``blend``.

    The model columns are recomputed with today's model (:func:`model_columns`)
    when ``history`` lacks ``p_effective``.
    """
    if "p_effective" not in history.columns:
        history, lift = model_columns(history, lift, cases)
    rows = []
    for _, c in cases.iterrows():
        name, mach, da = c["case"], float(c["mach"]), float(c["dalpha_deg"])
        u, a, chord = float(c["u_inf"]), float(c["a_inf"]), float(c["chord"])
        h = history[history["case"] == name]
        lf = lift[lift["case"] == name].sort_values("time")
        aft = h[h["station"] == h["station"].max()]
        t_arr = float(aft["x"].iloc[0]) / (u + a)
        win = aft[
            (aft["time"] >= PISTON_WINDOW[0] * t_arr) & (aft["time"] <= PISTON_WINDOW[1] * t_arr)
        ]
        p0_cfd = float(win["p_cfd"].median()) if len(win) else float("nan")
        t_end = float(lf["time"].max())
        tail = h[(h["time"] >= (1.0 - FINAL_WINDOW) * t_end) & (h["station"] >= RMS_MIN_STATION)]
        g = float(c["gamma"])
        p_f = final_pressure(mach, da, g)
        qn = 0.5 * g * mach**2
        row = {
            "case": name,
            "mach": mach,
            "dalpha_deg": da,
            "side": c["side"],
            "n_x": int(c["n_x"]),
            "p0_exact_piston": piston_exact(mach, da, g),
            "p0_model": float(model_pressure(chord, 0.0, mach, da, a_inf=a, gamma=g)),
            "p0_linear": 1.0 + g * mach * math.sin(math.radians(da)),
            "p0_cfd": p0_cfd,
            "p_final_exact": p_f,
            "p_final_ackeret": 1.0
            + g * mach * math.sin(math.radians(da)) * mach / math.sqrt(mach**2 - 1.0),
            "p_final_cfd": float(tail["p_cfd"].mean()),
        }
        row["final_dev"] = row["p_final_cfd"] / p_f - 1.0
        t_start = STARTUP_FRACTION * t_arr
        lf = lf[lf["time"] >= t_start]
        s = lf["s"].to_numpy()
        tail_l = lf["time"] >= (1.0 - FINAL_WINDOW) * t_end
        cn_f = {k: float(lf.loc[tail_l, f"cn_{k}"].mean()) for k in ("cfd", "linear", "model")}
        cn_0 = {
            "cfd": (p0_cfd - 1.0) / qn,
            "linear": (row["p0_linear"] - 1.0) / qn,
            "model": (row["p0_model"] - 1.0) / qn,
        }
        for k in ("cfd", "linear", "model"):
            y = lf[f"cn_{k}"].to_numpy()
            row[f"cn_final_{k}"] = cn_f[k]
            row[f"s90_{k}"] = last_crossing(s, y / cn_f[k], 0.9)
            row[f"s90_change_{k}"] = last_crossing(s, (y - cn_0[k]) / (cn_f[k] - cn_0[k]), 0.9)
        row["s100_theory"] = mach / (mach - 1.0)
        row["s_settle_nonlinear"] = u * float(c["t_settle_nonlinear"]) / chord
        t_settle = max(float(c["t_settle_linear"]), float(c["t_settle_nonlinear"]))
        xh = h["x"] / chord
        hh = h[
            (h["station"] >= RMS_MIN_STATION)
            & (h["time"] >= h["x"] / (u + a))
            & (h["time"] <= t_settle * xh)
        ]
        for k in ("model", "linear", *INDICIAL_STATES):
            err = hh[f"p_{k}"] - hh["p_cfd"]
            row[f"rms_p_{k}"] = _rms(err) / abs(p_f - 1.0)
            row[f"rms_p_{k}_transient"] = _rms(err) / abs(p_f - row["p0_exact_piston"])
        for k in ("model", "linear", *INDICIAL_STATES):
            row[f"rms_cn_{k}"] = _rms(lf[f"cn_{k}"] - lf["cn_cfd"]) / abs(cn_f["cfd"])
        # the undershoot lobe just after the first arrival at LOBE_STATION: the
        # extreme excursion against the step's direction from each curve's own
        # t = 0+ value, between the arrival x/(U + a) and the linear settling x/(U - a)
        st = h[h["station"] == LOBE_STATION]
        x_l = float(st["x"].iloc[0])
        win = st[(st["time"] > x_l / (u + a)) & (st["time"] < x_l / (u - a))]
        sign = 1.0 if da > 0 else -1.0
        p0s = {"cfd": p0_cfd, "linear": row["p0_linear"], "model": row["p0_model"]}
        p0s.update({k: row["p0_model"] for k in INDICIAL_STATES})
        for k, p0k in p0s.items():
            ext = float(np.max(sign * (p0k - win[f"p_{k}"]))) if len(win) else float("nan")
            row[f"lobe_{k}"] = max(ext, 0.0)
        row["cpu_seconds"] = float(c["cpu_seconds"])
        rows.append(row)
    return pd.DataFrame(rows)

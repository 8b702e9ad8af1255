"""Validation cases (planar profiles at incidence, the axisymmetric vehicle) and references.

Planar profiles: a sharp profile ``y = +-f(x)`` at incidence alpha
in a free stream along x is simulated one surface at a time (the surfaces do not
communicate ahead of the trailing edge when the leading-edge shock is attached);
the windward surface is the profile turned by ``+alpha`` (local inclination
``atan f' + alpha``), the leeward one by ``-alpha`` (``atan f' - alpha``).

The references:

- :func:`shock_expansion_2d` -- the planar shock-expansion method: an oblique shock
  (or a Prandtl-Meyer expansion) at the leading edge, then simple-wave
  Prandtl-Meyer turning along the surface (Anderson, *Modern Compressible Flow*,
  Sec. 4.15). Exact for planar inviscid flow up to the (neglected) reflection of
  the expansion waves at the curved shock;
- :func:`panel_kernel_ratio` -- the local-inclination kernels of
  :class:`fsji_cases.vehicle.AeroModel` (``windward="shock-expansion"`` is the
  tangent-wedge oblique shock at the local inclination; ``"tangent-cone"`` the
  Rasmussen cone), i.e. the code path of the 3-D panel model.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from fsji_cases import gasdynamics as gd
from fsji_cases.cfd._cases import WallCase
from fsji_cases.vehicle import AeroModel, Vehicle

#: Free stream of the validation cases: 21.3 km standard atmosphere (the vehicle's
#: design point). In inviscid flow p/p_inf depends only on Mach and gamma.
P_INF = 4513.0
T_INF = 217.9


# ------------------------------------------------------------------ references
def oblique_shock_mach(mach, theta, gamma=1.4):
    """Mach number behind the weak oblique shock turning the flow by ``theta`` (rad).

    ``M_n2^2 = (1 + (g-1)/2 M_n1^2) / (g M_n1^2 - (g-1)/2)``, ``M_2 = M_n2 / sin(beta - theta)``
    (Anderson, Eqs. 4.7-4.12). NaN where the shock is detached.
    """
    beta = gd.oblique_shock_beta(mach, theta, gamma)
    mn1 = mach * np.sin(beta)
    mn2 = np.sqrt((1.0 + 0.5 * (gamma - 1.0) * mn1**2) / (gamma * mn1**2 - 0.5 * (gamma - 1.0)))
    return mn2 / np.sin(beta - theta)


def shock_expansion_2d(mach, theta, gamma=1.4) -> np.ndarray:
    """Planar shock-expansion ``p/p_inf`` along a surface of local inclinations ``theta``.

    Parameters
    ----------
    mach : float
        Free-stream Mach number.
    theta : array_like
        Surface inclination to the free stream (rad, > 0 compresses) at the wall
        points, in stream-wise order; ``theta[0]`` is the leading-edge value.
    gamma : float, default 1.4

    Returns
    -------
    ndarray
        ``p/p_inf`` at each point: oblique shock (``theta[0] > 0``) or Prandtl-Meyer
        expansion (``theta[0] <= 0``) at the leading edge, then isentropic simple-wave
        turning ``nu(M) = nu(M_LE) + theta[0] - theta``. NaN if the leading-edge
        shock is detached.
    """
    theta = np.asarray(theta, dtype=float)
    t0 = float(theta[0])
    if t0 > 0:
        p_le = float(gd.oblique_shock_pressure_ratio(mach, t0, gamma))
        m_le = float(oblique_shock_mach(mach, t0, gamma))
        if not np.isfinite(m_le):
            return np.full(theta.shape, np.nan)
    else:
        p_le, m_le = (float(v) for v in gd.expansion_pressure_ratio(mach, -t0, gamma))
    turn = t0 - theta
    ratio = np.empty_like(theta)
    exp = turn >= 0
    ratio[exp] = gd.expansion_pressure_ratio(m_le, turn[exp], gamma)[0]
    if np.any(~exp):  # isentropic compression along the surface (inverse simple wave)
        nu = gd.prandtl_meyer(m_le, gamma) + turn[~exp]
        ml = gd.inverse_prandtl_meyer(np.maximum(nu, 0.0), gamma)
        g1 = 0.5 * (gamma - 1.0)
        ratio[~exp] = ((1 + g1 * m_le**2) / (1 + g1 * ml**2)) ** (gamma / (gamma - 1.0))
    return p_le * ratio


def panel_kernel_ratio(mach, theta, windward="shock-expansion", gamma=1.4) -> np.ndarray:
    """``p/p_inf`` of the panel model's local-inclination kernel at inclinations ``theta``.

    Calls :meth:`fsji_cases.vehicle.AeroModel.steady_pressure_ratio` (the kernel of the
    3-D panel model) with ``windward`` = "shock-expansion" (tangent wedge) or
    "tangent-cone"; leeward inclinations get the Prandtl-Meyer expansion.
    """
    model = AeroModel(Vehicle.baseline(), n_x=6, n_phi=4, windward=windward)
    return model.steady_pressure_ratio(mach, np.asarray(theta, dtype=float), gamma)


def wall_inclination(x, y) -> np.ndarray:
    """Local wall inclination atan(dy/dx) (rad) at the points ``x`` (central differences)."""
    return np.arctan(np.gradient(np.asarray(y, float), np.asarray(x, float)))


# ------------------------------------------------------------------ profiles
def ogive_outline(vehicle=None, n: int = 81, length: float | None = None):
    """Pitch-plane outline ``(x, r)`` of the vehicle's tangent-ogive nose and cylinder.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default :meth:`Vehicle.baseline`.
    n : int, default 81
        Points (cosine-clustered toward the tip on the nose, uniform on the cylinder).
    length : float, optional
        Outline length (default two nose lengths).

    Returns
    -------
    x, r : ndarray
        The last nose point is the ogive-cylinder junction.
    """
    v = Vehicle.baseline() if vehicle is None else vehicle
    ln = v.nose_length
    length = 2.0 * ln if length is None else float(length)
    n_nose = (2 * n) // 3
    s = np.linspace(0.0, 1.0, n_nose)
    xn = ln * (1.0 - np.cos(0.5 * np.pi * s))  # clustered at the tip
    xc = np.linspace(ln, length, n - n_nose + 1)[1:]
    x = np.concatenate([xn, xc])
    return x, v.radius(x)


def _turned(x, y, angle):
    c, s = math.cos(angle), math.sin(angle)
    return x * c - y * s, x * s + y * c


def _top_slope(mach, theta0, gamma=1.4, margin_deg=8.0) -> float:
    """Slope of the top boundary: the leading-edge wave angle plus a margin."""
    mu = math.asin(1.0 / mach)
    wave = mu
    if theta0 > 0:
        beta = float(gd.oblique_shock_beta(mach, theta0, gamma))
        wave = beta if np.isfinite(beta) else 0.5 * math.pi
    return math.tan(min(wave + math.radians(margin_deg), math.radians(80.0)))


def planar_profile_case(
    profile: str,
    alpha_deg: float,
    side: str,
    mach: float,
    *,
    n_x: int = 120,
    n_y: int = 60,
    half_angle_deg: float = 10.0,
    name: str | None = None,
    **kwargs,
) -> WallCase:
    """Build a planar profile surface case at incidence (the body turned, the stream along x).

    Parameters
    ----------
    profile : {"wedge", "ogive"}
        "wedge": a wedge of ``half_angle_deg``, chord 1 m; "ogive": the pitch-plane
        outline of the baseline vehicle's tangent-ogive nose and cylinder
        (:func:`ogive_outline`, two nose lengths).
    alpha_deg : float
        Incidence (deg, >= 0).
    side : {"windward", "leeward"}
    mach : float
    n_x, n_y : int
        Cells along and across.
    **kwargs
        Passed to :class:`WallCase` (e.g. ``flow_throughs``).
    """
    if profile == "wedge":
        x = np.linspace(0.0, 1.0, 3)
        y = x * math.tan(math.radians(half_angle_deg))
        breaks = ()
        tip = half_angle_deg
    elif profile == "ogive":
        v = Vehicle.baseline()
        x, y = ogive_outline(v)
        breaks = (float(v.nose_length),)
        tip = math.degrees(v.nose_half_angle)
    else:
        raise ValueError(f"`profile` must be 'wedge' or 'ogive'; got {profile!r}.")
    if side not in ("windward", "leeward"):
        raise ValueError(f"`side` must be 'windward' or 'leeward'; got {side!r}.")
    if alpha_deg < 0:
        raise ValueError(f"`alpha_deg` must be >= 0; got {alpha_deg!r}.")
    sign = 1.0 if side == "windward" else -1.0
    xt, yt = _turned(x, y, sign * math.radians(alpha_deg))
    theta0 = math.radians(tip + sign * alpha_deg)
    if breaks:
        breaks = (float(xt[np.argmin(np.abs(x - breaks[0]))]),)
    chord = float(xt[-1] - xt[0])
    name = name or f"{profile}_M{mach:g}_a{alpha_deg:g}_{side}_{n_x}x{n_y}"
    kw = {
        "height": 0.15 * chord,
        "top_slope": _top_slope(mach, theta0),
        "y_grading": 3.0,
        "tags": {
            "family": "planar",
            "profile": profile,
            "alpha_deg": alpha_deg,
            "side": side,
            "theta_le_deg": math.degrees(theta0),
        },
    }
    if breaks:
        kw["block_density"] = (1.5, 1.0)
    kw.update(kwargs)
    return WallCase(
        name,
        tuple(float(v) for v in xt - xt[0]),
        tuple(float(v) for v in yt - yt[0]),
        mach,
        P_INF,
        T_INF,
        breaks=tuple(b - float(xt[0]) for b in breaks),
        n_x=n_x,
        n_y=n_y,
        **kw,
    )


def planar_reference(case: WallCase, wall: pd.DataFrame) -> pd.DataFrame:
    """CFD wall pressures of a planar case next to the engineering references.

    Returns
    -------
    pandas.DataFrame
        ``wall`` with the local inclination ``theta_deg`` (of the wall curve at the
        face centre) and ``p_se`` (2-D shock-expansion), ``p_tw`` (panel kernel,
        tangent wedge) as ``p/p_inf``.
    """
    xw, yw = np.asarray(case.x), np.asarray(case.y)
    th_pts = wall_inclination(xw, yw)
    # piecewise-linear wall between points: the face inclination is the segment's
    seg = np.arctan(np.diff(yw) / np.diff(xw))
    idx = np.clip(np.searchsorted(xw, wall["x"].to_numpy()) - 1, 0, len(seg) - 1)
    theta = seg[idx] if len(xw) <= 3 else np.interp(wall["x"], xw, th_pts)
    out = wall.copy()
    out["theta_deg"] = np.degrees(theta)
    out["p_se"] = shock_expansion_2d(case.mach, np.concatenate([[th_pts[0]], theta]))[1:]
    out["p_tw"] = panel_kernel_ratio(case.mach, theta)
    return out


# ------------------------------------------------------------------ axisymmetric vehicle
def vehicle_axisymmetric_case(
    mach: float,
    *,
    vehicle=None,
    n_x: int = 150,
    n_y: int = 40,
    x_tip: float = 0.004,
    p_inf: float = P_INF,
    T_inf: float = T_INF,
    name: str | None = None,
    **kwargs,
) -> WallCase:
    """Build the vehicle's body of revolution at zero incidence on a 5-degree wedge mesh.

    The nose tip is cut at ``x_tip`` (a blunt face of radius ``r(x_tip)`` that the
    mesh leaves out, 0.3 mm by default: the axis stays out of the mesh); blocks
    break at the ogive-cylinder and cylinder-flare junctions, the nose block holds
    three times the cell density of the rest (as the panel mesh does).
    """
    v = Vehicle.baseline() if vehicle is None else vehicle
    ln, xf, length = v.nose_length, v.flare_start, v.length
    s = np.linspace(0.0, 1.0, 60)
    xn = x_tip + (ln - x_tip) * (1.0 - np.cos(0.5 * np.pi * s))
    xs = [xn, np.array([xf])]
    breaks = [ln]
    if xf < length:
        xs.append(np.linspace(xf, length, 4)[1:])
        breaks.append(xf)
    x = np.concatenate(xs)
    r = v.radius(x)
    theta0 = math.atan(float(v.radius_slope(x_tip)))
    # conical shock angle (Rasmussen): beta ~ delta sqrt((g+1)/2 + 1/K^2)
    k = mach * theta0
    beta = theta0 * math.sqrt(1.2 + 1.0 / k**2)
    top = math.tan(beta + math.radians(6.0))
    name = name or f"vehicle_M{mach:g}_{n_x}x{n_y}"
    kw = {
        "height": 0.05,
        "top_slope": top,
        "y_grading": 6.0,
        "axisymmetric": True,
        "block_density": (3.0, 1.0, 1.0)[: len(breaks) + 1],
        "flow_throughs": 1.6,
        "tags": {"family": "axisymmetric", "vehicle": v.name, "x_tip": x_tip},
    }
    kw.update(kwargs)
    return WallCase(
        name,
        tuple(float(val) for val in x),
        tuple(float(val) for val in r),
        mach,
        p_inf,
        T_inf,
        breaks=tuple(float(b) for b in breaks),
        n_x=n_x,
        n_y=n_y,
        **kw,
    )

"""Slender-body apparent mass of a body of revolution, with its acoustic relief.

Slender-body theory (Munk 1924, the airship-hull theory, NACA Rep. 184; Bryson, J. Aero.
Sci. 21, 1954; Nielsen, *Missile Aerodynamics*, 1960, Ch. 5; Ashley & Landahl,
*Aerodynamics of Wings and Bodies*, 1965, Ch. 6) gives the normal force per unit length of
a body of revolution with cross-section area ``S(x)`` whose axis moves with the normal
velocity ``w(x, t)`` relative to the fluid (``w = dh/dt + U dh/dx`` for an axis
displacement ``h``)::

    dN/dx = -(d/dt + U d/dx) [rho S(x) w(x, t)]                              (1)

The ``U d/dx`` part is quasi-steady: for a steady incidence it is the ``rho U^2 S'(x)
alpha`` of the nose and flare, which the panel model carries through its incidence
treatment (``AeroModel3D``, ``incidence``), and with a rotation or a modal velocity it is
what unsteady impact theory linearizes. The ``d/dt`` part is the apparent (added) mass
``rho S(x)`` of each cross section times the acceleration of the crossflow,
``f = rho S dv_c/dt`` with ``v_c = -w`` the crossflow velocity of the fluid relative to the
axis: it gives ``C_N_alpha_dot``, ``C_m_alpha_dot`` and the modal added mass, and impact
theory has no such term.

Acoustic relief
---------------
For an impulsive change of ``v_c`` (a step in incidence) the incompressible apparent
mass of (1) is an impulse ``rho S dv_c`` delivered in no time. In a compressible fluid a
circular section started impulsively with normal velocity ``w0`` first sees the piston
pressure ``rho a w0 cos(phi)`` (force ``pi r rho a w0`` per unit length), which the
circumferential relief removes within a few ``r/a`` (:mod:`fsji_cases.vehicle.unsteady`,
"Body of revolution"). The one-pole response ``f = rho S dy/dt``, ``tau dy/dt + y =
v_c``, ``tau = r/a`` keeps both limits exactly: ``f(0+) = rho S dv_c / tau = pi r rho a
dv_c`` (the piston force) and ``int f dt = rho S dv_c`` (the apparent-mass impulse), and
for inputs slow against ``r/a`` it is (1). This is the form of the non-circulatory
indicial terms of the Beddoes-Leishman models (Leishman, J. Aircraft 25, 1988: an
exponential decaying from the piston-theory value, its time constant set by the
apparent-mass impulse), here for a circular section; named for the form, not checked
against its data. :func:`relieved_rate` is its exact discretization for inputs linear
between samples.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad
from scipy.signal import lfilter

__all__ = ["acoustic_relief_time", "relieved_rate", "slender_body_derivatives"]


def acoustic_relief_time(radius, sound_speed):
    """Time constant ``tau = r / a`` (s) of the relief of a section's apparent-mass impulse.

    Parameters
    ----------
    radius : array_like
        Section radius (m, >= 0).
    sound_speed : float
        Speed of sound of the surrounding flow (m/s, > 0).

    Returns
    -------
    ndarray
    """
    a = float(sound_speed)
    if not (math.isfinite(a) and a > 0.0):
        raise ValueError(f"`sound_speed` must be finite and > 0; got {sound_speed!r}.")
    r = np.asarray(radius, dtype=float)
    if np.any(~np.isfinite(r)) or np.any(r < 0.0):
        raise ValueError("`radius` must be finite and >= 0.")
    return r / a


def relieved_rate(v, tau, dt):
    """Return the unrelieved part ``v - y`` of ``tau dy/dt + y = v`` along axis 0.

    ``y`` starts at rest at ``v[0]`` (the history starts from a steady state) and is
    integrated exactly for ``v`` linear between samples, so an input step between two
    samples is a ramp over one ``dt`` and the impulse ``int (v - y)/tau dt`` equals the
    step for any ``dt`` (module docstring). ``f = rho S (v - y) / tau``.

    Parameters
    ----------
    v : ndarray (n, ...)
        Input history on a uniform step.
    tau : ndarray (...)
        Time constants (s, > 0), broadcast against ``v[0]``.
    dt : float
        Time step (s).

    Returns
    -------
    ndarray (n, ...)
        ``v - y``; zero at the first sample and for a constant ``v``.
    """
    v = np.asarray(v, dtype=float)
    tau = np.broadcast_to(np.asarray(tau, dtype=float), v.shape[1:])
    if np.any(~np.isfinite(tau)) or np.any(tau <= 0.0):
        raise ValueError("`tau` must be finite and > 0.")
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"`dt` must be finite and > 0; got {dt!r}.")
    flat = v.reshape(v.shape[0], -1)
    tf = tau.reshape(-1)
    out = np.zeros_like(flat)
    for j in range(flat.shape[1]):
        col = flat[:, j]
        if not np.any(col != col[0]):
            continue
        e = math.exp(-dt / tf[j])
        c = tf[j] / dt * (1.0 - e)  # exact first-order hold
        b = [1.0 - c, c - e]
        y0 = col[0]
        y, _ = lfilter(b, [1.0, -e], col - y0, zi=[0.0])
        out[:, j] = col - (y + y0)
    return out.reshape(v.shape)


def slender_body_derivatives(vehicle, x_ref=None, s_ref=None, l_ref=None):
    """Slender-body pitch-rate derivatives of a body of revolution from its profile r(x).

    Per unit ``alpha_dot l/U`` and ``q l/U`` (``l = l_ref``), nose-up moments about
    ``x_ref``, from Eq. (1) of the module docstring with ``S = pi r^2``, volume ``Vol``:

    * the ``d/dt`` (apparent-mass) part: ``C_N_alpha_dot = 2 Vol / (S_ref l)``,
      ``C_m_alpha_dot = -2 int (x - x_ref) S dx / (S_ref l^2)``;
    * the pitch acceleration (``d/dt`` of the rotation's ``w``), per ``q_dot l^2/U^2``:
      ``C_m_q_dot = -2 int (x - x_ref)^2 S dx / (S_ref l^3)`` (added pitch inertia);
    * the whole theory (both parts) for a pitching body: ``C_N_q = 2 S_b (L - x_ref) /
      (S_ref l)`` and ``C_m_q + C_m_alpha_dot = -2 S_b (L - x_ref)^2 / (S_ref l^2)``
      (the damping depends on the base area only).

    Parameters
    ----------
    vehicle : Vehicle
    x_ref : float, optional
        Moment reference (m from the nose); default ``vehicle.x_cg``.
    s_ref, l_ref : float, optional
        Reference area (m^2) and length (m); default ``vehicle.s_ref``, ``vehicle.length``.

    Returns
    -------
    dict
        ``CN_alpha_dot``, ``Cm_alpha_dot``, ``Cm_q_dot``, ``CN_q``, ``Cm_q_plus_alpha_dot``,
        ``volume`` (m^3), ``base_area`` (m^2).
    """
    xr = float(vehicle.x_cg if x_ref is None else x_ref)
    sr = float(vehicle.s_ref if s_ref is None else s_ref)
    lr = float(vehicle.length if l_ref is None else l_ref)
    length = float(vehicle.length)
    breaks = [b for b in (vehicle.nose_length, vehicle.flare_start) if 0.0 < b < length]

    def area(x):
        return math.pi * float(vehicle.radius(x)) ** 2

    vol = quad(area, 0.0, length, points=breaks, limit=200)[0]
    mom = quad(lambda x: (x - xr) * area(x), 0.0, length, points=breaks, limit=200)[0]
    mom2 = quad(lambda x: (x - xr) ** 2 * area(x), 0.0, length, points=breaks, limit=200)[0]
    s_b = area(length)
    return {
        "CN_alpha_dot": 2.0 * vol / (sr * lr),
        "Cm_alpha_dot": -2.0 * mom / (sr * lr * lr),
        "Cm_q_dot": -2.0 * mom2 / (sr * lr**3),
        "CN_q": 2.0 * s_b * (length - xr) / (sr * lr),
        "Cm_q_plus_alpha_dot": -2.0 * s_b * (length - xr) ** 2 / (sr * lr * lr),
        "volume": vol,
        "base_area": s_b,
    }

"""Viscous crossflow on a body of revolution at incidence (Allen & Perkins; Jorgensen).

A slender body at incidence carries, besides the potential (attached-flow) normal
force, the drag of its separated crossflow: each station behaves like a 2-D
circular cylinder in the crossflow velocity ``V sin(sigma)`` (Allen & Perkins, NACA
Rep. 1048, 1951; Jorgensen, NASA TR R-474, 1977, and TN D-6996, 1973)::

    C_N = (A_b / A_ref) sin(2 sigma) cos(sigma / 2) + eta C_dc (A_p / A_ref) sin^2(sigma)

with ``A_b`` the base area, ``A_p`` the planform area, ``C_dc`` the 2-D cylinder drag
coefficient at the crossflow Mach number ``M_c = M sin(sigma)`` and ``eta`` the
finite-length factor (ratio of the drag of a finite cylinder to that of an infinite
one). :func:`jorgensen_normal_force` is that body-alone correlation.

:class:`ViscousCrossflow` puts the second (viscous) term on the panel model: per
unit length ``f(x) = eta C_dc(M_c) q D(x) sin^2(sigma)`` along the crossflow, as a
pressure increment on every body ring that varies as the cosine of the angle
between the panel normal and the crossflow (``dp_j = -k n_j.e_c``: the
lowest-order distribution carrying a net force), leeward down to the base
pressure of a separated region and windward up by the rest of the ring force
(:meth:`ViscousCrossflow.ring_increment`). No panel is pushed above the
free-stream pitot pressure (that part is lost). So the structure, the generalized
forces, the panel fields and the jet interaction (which reads the jet-off
pressures) all see it.

Tables. ``C_dc(M_c)``: the subcritical value 1.2 up to M_c = 0.4, the rise to a
peak near M_c = 1 and the slow fall towards the Newtonian-like value at large M_c,
read from the curve Jorgensen uses (TR R-474, Fig. 3, after Lindsey's cylinder
data). The Reynolds-number drop of the subcritical value (supercritical crossflow,
Re_c > ~5e5, M_c < ~0.4) is not modelled: the crossflow Reynolds numbers of this
vehicle are 1e4-3e5 (21 km, D = 0.13 m). ``eta(L/D)``: Jorgensen's finite-length
factor (TR R-474, Fig. 4). Both were read from the plots (two significant digits);
they are correlations, not fits to anything in this project.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsji_cases.vehicle.slender import relieved_rate

__all__ = [
    "CDC_TABLE",
    "CROSSFLOW_LAG_FORMS",
    "CrossflowLag",
    "ETA_TABLE",
    "ViscousCrossflow",
    "base_pressure",
    "crossflow_drag_coefficient",
    "crossflow_efficiency",
    "jorgensen_normal_force",
]

#: Cylinder crossflow drag coefficient vs crossflow Mach number (Jorgensen TR R-474, Fig. 3).
CDC_TABLE = (
    (0.0, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 10.0),
    (1.20, 1.20, 1.25, 1.33, 1.45, 1.57, 1.67, 1.70, 1.65, 1.58, 1.49, 1.43, 1.39, 1.35, 1.33),
)
#: Finite-length factor vs fineness ratio L/D (Jorgensen TR R-474, Fig. 4).
ETA_TABLE = (
    (0.0, 2.0, 4.0, 8.0, 12.0, 16.0, 20.0, 24.0, 28.0, 36.0, 1e3),
    (0.54, 0.55, 0.57, 0.61, 0.65, 0.68, 0.70, 0.73, 0.75, 0.78, 1.0),
)


def crossflow_drag_coefficient(mach_c):
    """2-D cylinder drag coefficient ``C_dc`` at crossflow Mach number ``M_c`` (vectorized)."""
    m = np.abs(np.asarray(mach_c, dtype=float))
    return np.interp(m, *CDC_TABLE)


def crossflow_efficiency(fineness):
    """Finite-length factor ``eta`` at fineness ratio L/D (Jorgensen TR R-474, Fig. 4)."""
    return float(np.interp(float(fineness), *ETA_TABLE))


def jorgensen_normal_force(alpha, mach, base_area, planform_area, s_ref, fineness):
    """Body-alone normal-force coefficient of Jorgensen (NASA TR R-474, Eq. 1), vectorized.

    ``C_N = (A_b/A_ref) sin(2a) cos(a/2) + eta C_dc(M sin a) (A_p/A_ref) sin^2 a``, with
    the sign of ``alpha`` (odd in alpha). Small-incidence slope ``2 A_b/A_ref`` per rad
    (slender-body theory).
    """
    a = np.asarray(alpha, dtype=float)
    pot = base_area / s_ref * np.sin(2.0 * a) * np.cos(0.5 * a)
    s = np.sin(a)
    visc = (
        crossflow_efficiency(fineness)
        * crossflow_drag_coefficient(mach * s)
        * planform_area
        / s_ref
        * s
        * np.abs(s)
    )
    return pot + visc


@dataclass(frozen=True)
class ViscousCrossflow:
    """The viscous-crossflow pressure increment of the panel model (module docstring).

    Parameters
    ----------
    eta : float, optional
        Finite-length factor; default from the vehicle's fineness ratio
        (:func:`crossflow_efficiency`).
    drag_coefficient : callable, default crossflow_drag_coefficient
        ``C_dc(M_c)``, vectorized.
    """

    eta: float | None = None
    drag_coefficient: object = crossflow_drag_coefficient

    def efficiency(self, vehicle) -> float:
        """``eta`` for ``vehicle`` (length over the cylinder diameter)."""
        if self.eta is not None:
            e = float(self.eta)
            if not (math.isfinite(e) and 0.0 < e <= 1.0):
                raise ValueError(f"`eta` must be in (0, 1]; got {self.eta!r}.")
            return e
        return crossflow_efficiency(vehicle.length / vehicle.diameter)

    def ring_increment(
        self, ndot, area, sin_sigma, mach, qdyn, eta, n_radial, p, p_base, inviscid=None
    ):
        """Pressure increments (Pa) on body rings.

        The ring force is ``F = eta C_dc q sin^2(sigma) D dx`` with the exact planform of
        a ring of a surface of revolution, ``D dx = sum_j A_j |n_r,j| / pi``. It is put
        on the ring as ``dp_j = -k n_j . e_c`` (``k = F / sum A (n . e_c)^2``): suction on
        the leeward half, compression on the windward half. The leeward suction stops at
        the base pressure ``p_base`` of a separated region (a panel already below it is
        left alone: in a supersonic stream the inviscid Prandtl-Meyer expansion of a
        leeward panel at incidence soon goes below a separated region's pressure), and
        the force the leeward half cannot take is put on the windward half, so the ring
        carries ``F`` (up to the pitot bound applied by the caller).

        Parameters
        ----------
        ndot : ndarray (..., R, P)
            ``n . e_c`` of each panel (outward normal, unit crossflow direction).
        area : ndarray (R, P)
        sin_sigma : ndarray (..., R)
            Sine of the local incidence of each ring (>= 0).
        mach, qdyn : float or ndarray (...)
            Free-stream Mach number and dynamic pressure (Pa).
        eta : float
        n_radial : ndarray (..., R, P)
            Radial component ``|n_r|`` of each panel normal (relative to the ring axis).
        p : ndarray (..., R, P)
            Panel pressures without the crossflow (Pa).
        p_base : float or ndarray (...)
            Floor of the leeward suction (Pa).
        inviscid : ndarray (..., R), optional
            Crossflow force of each ring (N) that the inviscid pressures already carry
            (the crossflow drag counted once: only the excess of ``F`` over its positive
            part is added, never a negative force).

        Returns
        -------
        ndarray (..., R, P)
        """
        s = np.asarray(sin_sigma, dtype=float)
        mach = np.asarray(mach, dtype=float)[..., None] if np.ndim(mach) else float(mach)
        qdyn = np.asarray(qdyn, dtype=float)[..., None] if np.ndim(qdyn) else float(qdyn)
        pb = np.asarray(p_base, dtype=float)[..., None, None] if np.ndim(p_base) else p_base
        planform = np.sum(area * np.abs(n_radial), axis=-1) / math.pi
        force = eta * self.drag_coefficient(mach * s) * qdyn * s * s * planform
        if inviscid is not None:
            force = np.maximum(force - np.maximum(inviscid, 0.0), 0.0)
        lee = ndot > 0.0
        a_nd = area * ndot
        a2 = a_nd * ndot
        den = a2.sum(axis=-1)
        den_w = den - (a2 * lee).sum(axis=-1)
        k = np.divide(force, den, out=np.zeros_like(force), where=den > 0.0)
        suction = ndot * (-k[..., None])  # negative on the leeward half
        room = np.minimum(pb - p, 0.0)  # most negative allowed increment (<= 0)
        dp_lee = np.maximum(suction, room) * lee
        short = np.maximum(force + (dp_lee * a_nd).sum(axis=-1), 0.0)  # force - leeward's
        k_w = np.divide(short, den_w, out=np.zeros_like(short), where=den_w > 0.0)
        dp_wind = (ndot * (-k_w[..., None])) * ~lee
        return dp_lee + dp_wind


#: Forms of :class:`CrossflowLag`.
CROSSFLOW_LAG_FORMS = ("delay", "first-order")


@dataclass(frozen=True)
class CrossflowLag:
    """Convective time lag of the separated (viscous) crossflow of a body at incidence.

    The separated leeward flow at station ``x`` is not set by today's incidence but by the
    incidence the flow had when it passed the onset of the separation: Ericsson & Reding's
    convective time lag, ``dt(x) = (x - x_s) / U`` (Ericsson & Reding, "Unsteady
    aerodynamics of slender bodies", AIAA 79-0133 / J. Spacecraft; and their chapter in
    Hemsch & Nielsen, *Tactical Missile Aerodynamics*, 1986; named for the form, not
    checked against their data). The crossflow state of each ring (the direction of the
    relative flow in the ring's frame, from incidence, sideslip and the elastic slope) is
    lagged, and the viscous-crossflow increment of :class:`ViscousCrossflow` is evaluated
    at the lagged state (the inviscid share it subtracts included); the leeward floor
    stays the current panel pressure.

    Parameters
    ----------
    form : {"delay", "first-order"}, default "delay"
        ``"delay"``: the ring sees its state of ``dt(x)`` ago (linear interpolation
        between samples); ``"first-order"``: a one-pole lag with time constant ``dt(x)``
        (exact for inputs linear between samples).
    onset : float, default 0
        Station ``x_s`` (m from the nose) where the separated crossflow starts; ahead of
        it the crossflow follows the incidence at once. The default, the nose tip, is the
        station from which the model applies the crossflow.

    Notes
    -----
    Both forms are causal, leave a steady state unchanged (the quasi-steady crossflow) and
    carry no load at zero incidence. The convective speed is the free-stream speed of the
    history's first sample.
    """

    form: str = "delay"
    onset: float = 0.0

    def validate(self):
        """Raise ValueError for a bad ``form`` or ``onset``."""
        if self.form not in CROSSFLOW_LAG_FORMS:
            raise ValueError(f"`form` must be one of {CROSSFLOW_LAG_FORMS}; got {self.form!r}.")
        o = float(self.onset)
        if not (math.isfinite(o) and o >= 0.0):
            raise ValueError(f"`onset` must be finite and >= 0 (m); got {self.onset!r}.")

    def lag_time(self, x, speed):
        """``dt(x) = max(x - onset, 0) / speed`` (s) at stations ``x`` (m)."""
        speed = float(speed)
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError(f"`speed` must be finite and > 0; got {speed!r}.")
        return np.maximum(np.asarray(x, dtype=float) - float(self.onset), 0.0) / speed

    def apply(self, g, x, speed, dt):
        """Lagged history of ring states ``g`` (n, R, ...) at ring stations ``x`` (R,).

        The history is taken to be at rest at ``g[0]`` before its first sample.
        """
        self.validate()
        g = np.asarray(g, dtype=float)
        n, nr = g.shape[:2]
        lag = self.lag_time(x, speed) / float(dt)  # in samples, (R,)
        if lag.shape != (nr,):
            raise ValueError(f"`x` must have the {nr} ring stations of `g`; got {lag.shape}.")
        live = lag > 0.0
        out = g.copy()
        if not np.any(live) or n < 2:
            return out
        if self.form == "delay":
            s = np.maximum(np.arange(n)[:, None] - lag[None, live], 0.0)  # source sample
            k0 = np.floor(s).astype(np.intp)
            w = (s - k0).reshape(s.shape + (1,) * (g.ndim - 2))
            k1 = np.minimum(k0 + 1, n - 1)
            cols = np.flatnonzero(live)[None, :]
            out[:, live] = (1.0 - w) * g[k0, cols] + w * g[k1, cols]
        else:
            tau = (lag[live] * float(dt)).reshape((-1,) + (1,) * (g.ndim - 2))
            tau = np.broadcast_to(tau, g[:, live].shape[1:])
            out[:, live] = g[:, live] - relieved_rate(g[:, live], tau, dt)
        return out


def base_pressure(mach, p_inf, gamma=1.4):
    """Separated-region (base) pressure ``p_inf (1 + Cp_b g M^2 / 2)``, ``Cp_b = -1/M^2``.

    The classical supersonic base-pressure estimate (``Cp_b ~ -1/M^2``, e.g. Hoerner,
    Fluid-Dynamic Drag, 1965, Ch. 16), i.e. ``p_b = p_inf (1 - g/2)``; used as the floor
    of the crossflow suction.
    """
    return p_inf * (1.0 - 0.5 * gamma)


def apply_bounds(p, dp, p_floor, p_ceiling):
    """``p + dp`` kept within ``[p_floor, max(p, p_ceiling)]`` (vacuum, free-stream pitot)."""
    return np.clip(p + dp, p_floor, np.maximum(p, p_ceiling))

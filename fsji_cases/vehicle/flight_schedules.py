"""Jet forces and schedules of the flight simulator: ``t -> list`` of forces.

A schedule is any callable ``t -> list`` of :class:`PointForce` (an ideal
point force) and/or ``JetState`` (a jet whose ideal thrust, from
:func:`ideal_jet_thrust`, is applied and which the aero model's
``pressure_modifier`` sees). The dataclasses here are picklable, so cases that
carry them run on process and Dask executors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fsji_cases.vehicle.aero import JetState
from fsji_cases.vehicle.atmosphere import atmosphere_fast

__all__ = [
    "CombinedSchedule",
    "DACSPulse",
    "JetPressureSchedule",
    "PointForce",
    "RectangularPulse",
    "ideal_jet_thrust",
]

#: Specific gas constant of air (J/(kg K)), also used for the jet gas.
R_AIR = 287.05287


@dataclass(frozen=True)
class PointForce:
    """An ideal point force on the vehicle (thrust only, no interaction).

    Parameters
    ----------
    x : float
        Body station of the point of application, from the nose tip aft (m).
    normal : float
        Force component in the lift ("up") direction (N).
    axial : float, default 0
        Force component along the body axis, positive FORWARD (toward the nose) (N).
    name : str, default "jet"
        Label used in the output columns.
    """

    x: float
    normal: float
    axial: float = 0.0
    name: str = "jet"


def ideal_jet_thrust(jet, p_inf: float) -> tuple[float, float]:
    """Ideal (sonic, perfectly expanded to the exit) jet thrust on the vehicle.

    ``F_j = mdot u_e + (p_e - p_inf) A_e`` with the sonic-exit relations
    ``p_e = p0 (2/(g+1))^(g/(g-1))``, ``T_e = 2 T0/(g+1)``, ``u_e = sqrt(g R T_e)``,
    ``mdot = p0 A_e sqrt(g/(R T0)) (2/(g+1))^((g+1)/(2(g-1)))`` (physics notes;
    the "ideal jet" of dissertation Table 4.3). The force acts opposite to the
    exhaust direction ``jet.nozzle.direction``.

    Parameters
    ----------
    jet : JetState
        ``nozzle`` (with ``direction`` unit vector in body axes x aft, y, z up, and
        ``exit_diameter``), ``p0`` (Pa), ``T0`` (K), ``gamma``, ``on``.
    p_inf : float
        Ambient pressure (Pa).

    Returns
    -------
    (normal, axial) : tuple of float
        Force in the lift direction and along the body axis (positive forward), N.
    """
    if not getattr(jet, "on", True):
        return 0.0, 0.0
    g = float(getattr(jet, "gamma", 1.4))
    p0 = float(jet.p0)
    T0 = float(jet.T0)
    if p0 <= 0 or T0 <= 0:
        raise ValueError(f"jet total pressure and temperature must be > 0; got p0={p0}, T0={T0}.")
    area = math.pi * float(jet.nozzle.exit_diameter) ** 2 / 4.0
    p_e = p0 * (2.0 / (g + 1.0)) ** (g / (g - 1.0))
    T_e = 2.0 * T0 / (g + 1.0)
    u_e = math.sqrt(g * R_AIR * T_e)
    mdot = (
        p0 * area * math.sqrt(g / (R_AIR * T0)) * (2.0 / (g + 1.0)) ** ((g + 1.0) / (2 * (g - 1.0)))
    )
    thrust = mdot * u_e + (p_e - p_inf) * area
    d = np.asarray(jet.nozzle.direction, float).ravel()
    d = d / np.linalg.norm(d)
    # exhaust along d (x aft, y, z up) -> force along -d
    return float(-thrust * d[-1]), float(thrust * d[0])


@dataclass(frozen=True)
class DACSPulse:
    """Attitude-jet force pulse of dissertation Eq. 7.3 (Table 7.1).

    ``F(t) = I / t_d sin(2 pi f (t - t0))`` for ``0 < t - t0 < t_d`` and 0 otherwise,
    applied in the lift direction at body station ``x``.

    Parameters
    ----------
    impulse : float, default 2500
        ``I`` (N s). Note that Eq. 7.3 delivers a net impulse of ``I/(pi t_d)``
        for ``f = 1`` Hz and ``t_d`` = 0.5 or 1.5 s (the sine is not a half wave).
    frequency : float, default 1
        ``f`` (Hz).
    duration : float, default 0.5
        ``t_d`` (s): 0.5 s "short", 1.5 s "long".
    x : float, default 0.75
        Body station (m): 25 % of the 3 m length.
    t_start : float, default 0
        Time ``t0`` at which the pulse starts (s).
    name : str, default "attitude"
    """

    impulse: float = 2500.0
    frequency: float = 1.0
    duration: float = 0.5
    x: float = 0.75
    t_start: float = 0.0
    name: str = "attitude"

    @classmethod
    def table_7_1(cls, duration: str = "short", *, length: float = 3.0, t_start: float = 0.0):
        """Return the Table 7.1 pulse (I = 2500 N s, f = 1 Hz, at 25 % L).

        Parameters
        ----------
        duration : {"short", "long"}
            ``t_d`` = 0.5 s or 1.5 s.
        length : float, default 3
            Vehicle length (m); the force acts at 25 % of it.
        t_start : float, default 0
        """
        table = {"short": 0.5, "long": 1.5}
        if duration not in table:
            raise ValueError(f"`duration` must be 'short' or 'long'; got {duration!r}.")
        return cls(duration=table[duration], x=0.25 * float(length), t_start=t_start)

    def force(self, t: float) -> float:
        """Force magnitude (N, + up) at time ``t`` (Eq. 7.3)."""
        tau = t - self.t_start
        if 0.0 < tau < self.duration:
            return self.impulse / self.duration * math.sin(2.0 * math.pi * self.frequency * tau)
        return 0.0

    def net_impulse(self) -> float:
        """Exact time integral of :meth:`force` over the pulse (N s)."""
        w = 2.0 * math.pi * self.frequency
        return self.impulse / self.duration * (1.0 - math.cos(w * self.duration)) / w

    def __call__(self, t: float) -> list[PointForce]:
        """Return the active forces at time ``t``."""
        f = self.force(t)
        return [PointForce(self.x, f, 0.0, self.name)] if f != 0.0 else []


@dataclass(frozen=True)
class RectangularPulse:
    """A constant point force in the lift direction during ``[t_start, t_start + duration)``.

    Used as the small nose-up perturbation of the stability study (Sec. 7.3).

    Parameters
    ----------
    force : float
        Force (N, + up).
    x : float
        Body station (m).
    t_start : float
        Start time (s).
    duration : float
        Duration (s).
    name : str, default "perturbation"
    """

    force: float
    x: float
    t_start: float
    duration: float
    name: str = "perturbation"

    def __call__(self, t: float) -> list[PointForce]:
        """Return the active forces at time ``t``."""
        if self.t_start <= t < self.t_start + self.duration:
            return [PointForce(self.x, self.force, 0.0, self.name)]
        return []


@dataclass(frozen=True)
class JetPressureSchedule:
    """A jet total-pressure step or impulse (dissertation Table 4.4).

    Returns one ``JetState(nozzle, p0=pressure_ratio * p_ref, T0, gamma)`` while
    active. The simulator applies its ideal thrust and passes it to the aero
    model (whose ``pressure_modifier`` adds the jet-interaction pressure).

    Parameters
    ----------
    nozzle : Nozzle
        The vehicle's nozzle (e.g. ``vehicle.jets["attitude"]``).
    pressure_ratio : float
        ``p0j / p_ref``.
    p_ref : float
        Reference (free-stream) pressure (Pa) that the ratio is taken against;
        held fixed during the run.
    t_start : float, default 1.0
        Start time (s).
    duration : float or None, default None
        Impulse length (s); None is a step (on until the end).
    T0 : float, default 300
        Jet total temperature (K).
    gamma : float, default 1.4
        Jet ratio of specific heats.
    """

    nozzle: Any
    pressure_ratio: float
    p_ref: float
    t_start: float = 1.0
    duration: float | None = None
    T0: float = 300.0
    gamma: float = 1.4

    @classmethod
    def table_4_4(cls, kind: str, nozzle, *, altitude: float = 15000.0, T0: float = 300.0):
        """Table 4.4 inputs at 15 km: impulse PR 3000 for 0.04 s, or step PR 500, from 1 s.

        Parameters
        ----------
        kind : {"impulse", "step"}
        nozzle : Nozzle
        altitude : float, default 15000
            Altitude (m) whose ambient pressure is ``p_ref``.
        T0 : float, default 300
        """
        p_ref = atmosphere_fast(float(altitude))[0]
        if kind == "impulse":
            return cls(nozzle, 3000.0, p_ref, t_start=1.0, duration=0.04, T0=T0)
        if kind == "step":
            return cls(nozzle, 500.0, p_ref, t_start=1.0, duration=None, T0=T0)
        raise ValueError(f"`kind` must be 'impulse' or 'step'; got {kind!r}.")

    def __call__(self, t: float) -> list:
        """Return the active jets at time ``t``."""
        end = math.inf if self.duration is None else self.t_start + self.duration
        if self.t_start <= t < end:
            return [
                JetState(self.nozzle, self.pressure_ratio * self.p_ref, self.T0, gamma=self.gamma)
            ]
        return []


@dataclass(frozen=True)
class CombinedSchedule:
    """Concatenation of several schedules (callables ``t -> list``)."""

    schedules: tuple

    def __call__(self, t: float) -> list:
        """Return the forces of all schedules at time ``t``."""
        out: list = []
        for s in self.schedules:
            out.extend(s(t))
        return out

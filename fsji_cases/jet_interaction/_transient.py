"""Transient jet interaction: how the JI pressure field builds up and convects away.

The dissertation's time-accurate CFD (Sec. 5.4, Fig. 5.22; Sec. 8.2) shows the
high-pressure separation region ahead of the jet forming faster than the
low-pressure expansion region behind it, and, after cut-off, the low-pressure
region convected downstream while the high-pressure region dissipates ("transient
loads due to JI take time to reach a steady-state value"). :class:`TransientJI`
models that on top of the steady semi-empirical field ``r_ss = p/p_1`` of
:class:`~fsji_cases.jet_interaction.JetInteractionModifier`:

* every change of a jet's total pressure at ``t_k`` from level ``L_{k-1}`` to
  ``L_k`` starts an indicial contribution ``(r_ss(L_k) - r_ss(L_{k-1})) m_k(t)``
  (fields at the current flow state), so the field is
  ``r(t) = r_ss(L_0) + sum_k (r_ss(L_k) - r_ss(L_{k-1})) m_k(t)``; the steady limit
  (all ``m_k = 1``) is the steady model exactly;
* upstream of the jet centre (``xi <= 0``) the region is established out to
  ``l(tau) = (rise_start x_s + w) g(tau / T_up)`` ahead of the jet, ``g(u) = 1 -
  (1 - min(u, 1))^2``, ``T_up = upstream_time_factor * x_s / U_j``: the separation
  region grows to its steady length on the time scale x_s/U;
* downstream (``xi > 0``) the expansion and blast-front region exists only where
  the flow that passed the jet since ``t_k`` has arrived, ``xi <= U_j tau``
  (item c). For a cut-off (negative increment) the same masks make the
  downstream region's trailing edge move away from the jet at ``U_j`` (the region
  is swept downstream) and the upstream region decay from the jet outward within
  ``T_up``;
* optionally (item a, default off: the CFD imposed the jet as an inflow
  condition) a first-order lag of the jet total pressure (valve / chamber).

Constants (the one place where they are set; ``w`` is ``front_width``)
-----------------------------------------------------------------------
=========================  =========  ==================================================
constant                   default    source / reading
=========================  =========  ==================================================
``upstream_time_factor``   2.0        Fig. 5.22 at k = 1: the high-pressure region is
                                      fully developed at T/8 ~ 1.3 ms (Mach 3, 21 km);
                                      our x_s = 0.61 m at 1 MPa gives 2 x_s/U = 1.4 ms
                                      (physics notes).
``front_width``            0.05 m     smoothing of the moving region boundaries, about
                                      one panel ring of the 60-ring mesh (3 m / 60);
                                      numerical, not physical.
``convection``             "local"    U_j = velocity of the local flow at the jet (the
                                      flow that carries the disturbance); "free-stream"
                                      uses U_inf (the issue's wording).
``rise_start``             1.1        upstream extent of the steady profile in x_s
                                      (``ForwardStepProfile.rise_start``).
``valve_time_constant``    None       off; e.g. 2e-3 s for a small valve (no value in
                                      the dissertation).
=========================  =========  ==================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TransientJI"]

_CONVECTION = ("local", "free-stream")


@dataclass(frozen=True)
class TransientJI:
    """Build-up, convection and decay of the jet-interaction field (module docstring).

    Parameters
    ----------
    upstream_time_factor : float, default 2.0
        ``T_up = upstream_time_factor * x_s / U_j``.
    front_width : float, default 0.05
        Width (m) of the smoothed edges of the moving regions.
    convection : {"local", "free-stream"}, default "local"
        Convection speed U_j.
    rise_start : float, default 1.1
        Upstream extent of the steady field in units of x_s.
    valve_time_constant : float, optional
        First-order lag (s) of the jet total pressure; None (default) = no lag.
    """

    upstream_time_factor: float = 2.0
    front_width: float = 0.05
    convection: str = "local"
    rise_start: float = 1.1
    valve_time_constant: float | None = None

    def validate(self):
        """Raise ValueError on a bad constant (names the constant, rule and value)."""
        for name in ("upstream_time_factor", "front_width", "rise_start"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"`{name}` must be a finite number > 0; got {v!r}.")
        if self.convection not in _CONVECTION:
            raise ValueError(f"`convection` must be one of {_CONVECTION}; got {self.convection!r}.")
        tau = self.valve_time_constant
        if tau is not None and not (math.isfinite(tau) and tau > 0):
            raise ValueError(f"`valve_time_constant` must be None or > 0 s; got {tau!r}.")

    def lag(self, p0, dt) -> np.ndarray:
        """Apply the first-order valve lag to a total-pressure history (exact for steps).

        ``p_eff[n] = p_eff[n-1] + (1 - exp(-dt/tau)) (p_cmd[n] - p_eff[n-1])``, starting
        from the steady ``p_eff[0] = p_cmd[0]``; no lag returns a copy.
        """
        p0 = np.asarray(p0, dtype=float).copy()
        tau = self.valve_time_constant
        if tau is None or p0.size < 2:
            return p0
        c = 1.0 - math.exp(-float(dt) / tau)
        out = np.empty_like(p0)
        out[0] = p0[0]
        for n in range(1, p0.size):
            out[n] = out[n - 1] + c * (p0[n] - out[n - 1])
        return out

    def speed(self, local_velocity, free_stream_velocity) -> float:
        """Convection speed U_j (m/s)."""
        return float(local_velocity if self.convection == "local" else free_stream_velocity)

    def upstream_time(self, x_s, u_j) -> float:
        """``T_up`` (s)."""
        return self.upstream_time_factor * float(x_s) / float(u_j)

    def settle_time(self, xi, x_s, u_j) -> float:
        """Time (s) after which an increment's masks are 1 on every panel."""
        down = (max(float(np.max(xi)), 0.0) + self.front_width) / float(u_j)
        return max(self.upstream_time(x_s, u_j), down)

    def mask(self, xi, tau, x_s, u_j) -> np.ndarray:
        """Return the established fraction ``m(tau)`` in [0, 1] of an increment's field per panel.

        Parameters
        ----------
        xi : ndarray
            Stream-wise distance from the jet centre (m, > 0 downstream).
        tau : float
            Time since the increment (s), >= 0.
        x_s, u_j : float
            Separation distance (m) and convection speed (m/s) of the field.
        """
        xi = np.asarray(xi, dtype=float)
        if tau >= self.settle_time(xi, x_s, u_j):
            return np.ones_like(xi)
        return self.mask_history(xi, [tau], x_s, u_j).reshape(xi.shape)

    def mask_history(self, xi, taus, x_s, u_j) -> np.ndarray:
        """Return :meth:`mask` at every time of ``taus`` at once, shape ``(len(taus), xi.size)``.

        Parameters
        ----------
        xi : ndarray
            Stream-wise distance from the jet centre (m, > 0 downstream).
        taus : array_like of shape (n_t,)
            Times since the increment (s), >= 0.
        x_s, u_j : float
            Separation distance (m) and convection speed (m/s) of the field.
        """
        xi = np.asarray(xi, dtype=float).ravel()[None, :]
        tau = np.asarray(taus, dtype=float).reshape(-1, 1)
        w = self.front_width
        u = np.minimum(tau / self.upstream_time(x_s, u_j), 1.0)
        reach = (self.rise_start * x_s + w) * (1.0 - (1.0 - u) ** 2)
        up = np.where(u < 1.0, np.clip((reach + xi) / w + 0.5, 0.0, 1.0), 1.0)
        down = np.clip((u_j * tau - xi) / w + 0.5, 0.0, 1.0)
        m = np.where(xi <= 0.0, up, down)
        return np.where(tau >= self.settle_time(xi, x_s, u_j), 1.0, m)

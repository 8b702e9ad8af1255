"""Standard atmosphere via the maintained ``ambiance`` package (ICAO 1993).

Two entry points: :func:`atmosphere` (vectorized, full state straight from
ambiance) and :func:`atmosphere_fast` (one scalar altitude, tabulated lookup for
inner loops such as the flight simulator's RK4 right-hand side).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from fsji_cases.errors import ModelRangeError

__all__ = [
    "FAST_H_MAX",
    "FAST_H_MIN",
    "H_MAX",
    "H_MIN",
    "AtmosphereState",
    "atmosphere",
    "atmosphere_fast",
]

#: Geometric altitude range of ambiance's ICAO 1993 model (m).
H_MIN = -5004.0
H_MAX = 81020.0
#: Altitude range (m) of the table behind :func:`atmosphere_fast`.
FAST_H_MIN = -5000.0
FAST_H_MAX = 81000.0
_FAST_STEP = 5.0


@dataclass(frozen=True)
class AtmosphereState:
    """Ambient state at one or more altitudes (SI units; arrays follow ``altitude``)."""

    altitude: np.ndarray | float
    pressure: np.ndarray | float
    temperature: np.ndarray | float
    density: np.ndarray | float
    speed_of_sound: np.ndarray | float
    dynamic_viscosity: np.ndarray | float


def atmosphere(h_m) -> AtmosphereState:
    """ICAO 1993 standard atmosphere at geometric altitude ``h_m`` (m).

    Parameters
    ----------
    h_m : float or array_like
        Geometric altitude(s), within [-5004, 81020] m.

    Returns
    -------
    AtmosphereState
        Scalars for a scalar input, arrays otherwise.

    Raises
    ------
    ValueError
        If any altitude is not finite or lies outside the model range.

    Examples
    --------
    >>> round(atmosphere(21300.0).pressure)
    4513
    """
    from ambiance import Atmosphere

    h = np.asarray(h_m, dtype=float)
    if not np.all(np.isfinite(h)):
        raise ValueError(f"`h_m` must be finite; got {h_m!r}.")
    if np.any(h < H_MIN) or np.any(h > H_MAX):
        raise ModelRangeError(
            f"`h_m` must be within the ICAO 1993 atmosphere range [{H_MIN:g}, {H_MAX:g}] m; "
            f"got {h_m!r}.",
            model="atmosphere",
            quantity="altitude",
            value=h_m,
            low=H_MIN,
            high=H_MAX,
        )
    atm = Atmosphere(np.atleast_1d(h))
    scalar = h.ndim == 0

    def out(v):
        v = np.asarray(v, dtype=float)
        return float(v[0]) if scalar else v.reshape(h.shape)

    return AtmosphereState(
        altitude=float(h) if scalar else h,
        pressure=out(atm.pressure),
        temperature=out(atm.temperature),
        density=out(atm.density),
        speed_of_sound=out(atm.speed_of_sound),
        dynamic_viscosity=out(atm.dynamic_viscosity),
    )


@lru_cache(maxsize=1)
def _fast_table():
    from ambiance import Atmosphere

    h = np.arange(FAST_H_MIN, FAST_H_MAX + 1.0, _FAST_STEP)
    atm = Atmosphere(h)
    # plain lists: scalar indexing in a Python loop is faster than on ndarrays
    return (
        h.tolist(),
        np.log(np.asarray(atm.pressure, float)).tolist(),
        np.asarray(atm.temperature, float).tolist(),
        np.log(np.asarray(atm.density, float)).tolist(),
    )


def atmosphere_fast(altitude: float) -> tuple[float, float, float, float]:
    """Return ``(p, T, rho, a)`` at one geometric altitude (m), ICAO 1993, fast.

    The ambiance standard atmosphere is tabulated every 5 m on first use (about
    17 000 points); pressure and density are interpolated linearly in their
    logarithm, temperature linearly (relative error < 1e-7 against
    :func:`atmosphere`), and ``a = sqrt(1.4 p / rho)``. A call costs about a
    microsecond, which is why the flight simulator uses it inside its RK4 loop.

    Parameters
    ----------
    altitude : float
        Geometric altitude, within [-5000, 81000] m (the table range).

    Returns
    -------
    tuple of float
        Pressure (Pa), temperature (K), density (kg/m^3), speed of sound (m/s).

    Raises
    ------
    ValueError
        If ``altitude`` is not finite or lies outside the table range (the
        message names the ICAO 1993 atmosphere range).

    Examples
    --------
    >>> round(atmosphere_fast(21300.0)[0])
    4513
    """
    h = altitude
    if not (FAST_H_MIN <= h <= FAST_H_MAX):
        raise ModelRangeError(
            f"`altitude` must be within the ICAO 1993 atmosphere range "
            f"[{FAST_H_MIN:.0f}, {FAST_H_MAX:.0f}] m; got {h!r}.",
            model="atmosphere",
            quantity="altitude",
            value=h,
            low=FAST_H_MIN,
            high=FAST_H_MAX,
        )
    hh, lnp, tt, lnr = _fast_table()
    i = min(int((h - FAST_H_MIN) // _FAST_STEP), len(hh) - 2)
    f = (h - hh[i]) / _FAST_STEP
    p = math.exp(lnp[i] + f * (lnp[i + 1] - lnp[i]))
    T = tt[i] + f * (tt[i + 1] - tt[i])
    rho = math.exp(lnr[i] + f * (lnr[i + 1] - lnr[i]))
    a = math.sqrt(1.4 * p / rho)
    return p, T, rho, a

"""The FSJI flight envelope: the dissertation's 9-parameter steady-model design.

The dissertation samples its CFD inputs by Latin hypercube (Sec. 6.1, Table 6.1)
and then maps some pairs and triples of sampled parameters through polar and
spherical coordinates, so that the final model inputs (Table 6.2) cluster near
the mean flight condition (Fig. 6.1):

* total incidence ``sigma`` and roll ``phi_r`` -> angle of attack
  ``alpha = sigma cos(phi_r)`` and sideslip ``beta = sigma sin(phi_r)``;
* total deformation ``d`` and its body-frame angle ``psi`` -> longitudinal and
  lateral first-bending tip displacements ``d cos(psi)``, ``d sin(psi)``;
* jet throttle ``r`` and the jet lateral and vertical angles ``theta``, ``phi``
  (an "artificial spherical coordinate system") -> attitude, divert-1 and
  divert-2 jet throttles ``r sin(phi) cos(theta)``, ``r sin(phi) sin(theta)``,
  ``r cos(phi)``. A negative throttle means the jet on the opposite side.

A uniform sample of the radius and angle puts the same number of points in each
radial ring, so the point density in the Cartesian plane (space) grows as
``1/r`` (``1/r^2``) toward the origin: the clustering of Fig. 6.1.

The dissertation states the coordinate systems but not the formulas; the ones
above are the plain polar and spherical maps (:mod:`romkit.sampling`), which
reproduce the Table 6.2 ranges exactly (each output in ``[-max, max]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from romkit.sampling import (
    cartesian_to_polar,
    cartesian_to_spherical,
    latin_hypercube,
    polar_to_cartesian,
    spherical_to_cartesian,
)
from romkit.utils import check_array

__all__ = [
    "FSJI_INPUTS",
    "FSJI_PARAMETERS",
    "ClusteredSample",
    "fsji_clustered_sample",
    "fsji_inputs_from_parameters",
    "fsji_parameters_from_inputs",
]

#: Table 6.1: Latin hypercube parameters ``(name, low, high, unit)``.
FSJI_PARAMETERS: tuple[tuple[str, float, float, str], ...] = (
    ("altitude", 12.0, 30.0, "km"),
    ("mach", 2.0, 4.0, ""),
    ("total_incidence", 0.0, 120.0, "deg"),
    ("roll", -180.0, 180.0, "deg"),
    ("total_deformation", 0.0, 5.0, "% L_ref"),
    ("deformation_angle", -180.0, 180.0, "deg"),
    ("jet_throttle", 0.0, 10.0, "MPa"),
    ("jet_lateral_angle", -180.0, 180.0, "deg"),
    ("jet_vertical_angle", 0.0, 180.0, "deg"),
)

#: Table 6.2: surrogate model inputs ``(name, low, high, unit)``.
FSJI_INPUTS: tuple[tuple[str, float, float, str], ...] = (
    ("altitude", 12.0, 30.0, "km"),
    ("mach", 2.0, 4.0, ""),
    ("angle_of_attack", -120.0, 120.0, "deg"),
    ("angle_of_sideslip", -120.0, 120.0, "deg"),
    ("longitudinal_tip_displacement", -5.0, 5.0, "% L_ref"),
    ("lateral_tip_displacement", -5.0, 5.0, "% L_ref"),
    ("attitude_jet_throttle", -10.0, 10.0, "MPa"),
    ("divert_jet_1_throttle", -10.0, 10.0, "MPa"),
    ("divert_jet_2_throttle", -10.0, 10.0, "MPa"),
)


def _check_table(values, name, width=9) -> np.ndarray:
    V = check_array(values, name, ndim=(1, 2))
    V = np.atleast_2d(V)
    if V.shape[1] != width:
        raise ValueError(f"`{name}` must have {width} columns; got shape {V.shape}.")
    return V


def fsji_inputs_from_parameters(parameters) -> np.ndarray:
    """Map Table 6.1 parameters to the Table 6.2 model inputs (Sec. 6.1).

    Parameters
    ----------
    parameters : array_like of shape (n, 9)
        Columns in :data:`FSJI_PARAMETERS` order: altitude, Mach, total
        incidence, roll, total deformation, deformation angle, jet throttle,
        jet lateral angle theta, jet vertical angle phi (angles in degrees).

    Returns
    -------
    ndarray of shape (n, 9)
        Columns in :data:`FSJI_INPUTS` order: altitude, Mach, angle of attack,
        angle of sideslip, longitudinal and lateral tip displacement, attitude,
        divert-1 and divert-2 jet throttles (see the module docstring for the
        polar and spherical maps).
    """
    P = _check_table(parameters, "parameters")
    out = np.empty_like(P)
    out[:, :2] = P[:, :2]
    out[:, 2], out[:, 3] = polar_to_cartesian(P[:, 2], P[:, 3])
    out[:, 4], out[:, 5] = polar_to_cartesian(P[:, 4], P[:, 5])
    out[:, 6], out[:, 7], out[:, 8] = spherical_to_cartesian(P[:, 6], P[:, 7], P[:, 8])
    return out


def fsji_parameters_from_inputs(inputs) -> np.ndarray:
    """Inverse of :func:`fsji_inputs_from_parameters` (Table 6.2 -> Table 6.1).

    Parameters
    ----------
    inputs : array_like of shape (n, 9)
        Columns in :data:`FSJI_INPUTS` order.

    Returns
    -------
    ndarray of shape (n, 9)
        Columns in :data:`FSJI_PARAMETERS` order; angles in (-180, 180] (phi in
        [0, 180]); angles at a zero radius are returned as 0.
    """
    Z = _check_table(inputs, "inputs")
    out = np.empty_like(Z)
    out[:, :2] = Z[:, :2]
    out[:, 2], out[:, 3] = cartesian_to_polar(Z[:, 2], Z[:, 3])
    out[:, 4], out[:, 5] = cartesian_to_polar(Z[:, 4], Z[:, 5])
    out[:, 6], out[:, 7], out[:, 8] = cartesian_to_spherical(Z[:, 6], Z[:, 7], Z[:, 8])
    return out


@dataclass(frozen=True)
class ClusteredSample:
    """A clustered FSJI design (Sec. 6.1).

    Attributes
    ----------
    parameters : ndarray of shape (n, 9)
        The Latin hypercube sample of the Table 6.1 parameters.
    inputs : ndarray of shape (n, 9)
        The Table 6.2 model inputs, clustered near the origin of the flow,
        structure and jet parameters.
    """

    parameters: np.ndarray
    inputs: np.ndarray


def fsji_clustered_sample(n, *, optimization: str | None = None, random_state=0) -> ClusteredSample:
    """Latin hypercube of the Table 6.1 parameters mapped to the Table 6.2 inputs.

    Parameters
    ----------
    n : int
        Number of samples (the dissertation's steady model used 1030).
    optimization : {None, "maximin", "random-cd", "lloyd"}, optional
        See :func:`romkit.sampling.latin_hypercube`.
    random_state : int, numpy.random.Generator or None, default 0

    Returns
    -------
    ClusteredSample
    """
    bounds = np.array([(lo, hi) for _, lo, hi, _ in FSJI_PARAMETERS])
    P = latin_hypercube(n, bounds, optimization=optimization, random_state=random_state)
    return ClusteredSample(parameters=P, inputs=fsji_inputs_from_parameters(P))

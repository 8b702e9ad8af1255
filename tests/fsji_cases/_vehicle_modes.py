"""Prescribed structural 'modes' for the rigid-motion checks of the vehicle models.

A test helper (imported by the test modules of this folder, not collected by pytest).
"""

from __future__ import annotations

import numpy as np

from fsji_cases.vehicle.structure import Modes


def prescribed_mode(shape, slope) -> Modes:
    """One 'mode' of shape ``shape(x)`` and slope ``slope(x)`` on 41 nodes along 3 m."""
    x = np.linspace(0.0, 3.0, 41)
    return Modes(
        freqs_hz=np.array([10.0]),
        x_nodes=x,
        shapes=shape(x)[:, None],
        slopes=slope(x)[:, None],
        damping_ratio=np.array([0.0]),
        config=1,
        sigma=0.0,
        stiffness_percent=100.0,
        ei_max=1.0,
        mass_per_length=85 / 3,
    )


def rigid_rotation_mode(c: float) -> Modes:
    """A rigid nose-up rotation of ``c`` rad per unit modal amplitude about x = 1.5 m."""
    return prescribed_mode(lambda x: -c * (x - 1.5), lambda x: np.full(x.size, -c))

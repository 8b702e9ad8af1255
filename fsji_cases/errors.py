"""Typed errors of the case studies, caught by type rather than by message text.

A simulator or a study that must tell "the state left a model's validity range"
(a stop, or a divergence label) from a genuine bad input catches
:class:`ModelRangeError` and reads its fields; rewording a message cannot
change a result. :class:`FoamNotFoundError` (no OpenFOAM for a CFD rerun) and
:class:`OutputInUseError` (another run holds the output folder) live here too, so
the command line can catch them without importing the CFD driver or the
resume machinery.
"""

from __future__ import annotations

__all__ = ["FoamNotFoundError", "ModelRangeError", "OutputInUseError"]


class ModelRangeError(ValueError):
    """A physical model was evaluated outside its range of validity.

    Raised by the atmosphere (altitude outside the ICAO 1993 table) and by the
    panel aerodynamics (Mach at or below the shock-expansion limit, angle of
    attack beyond +-90 deg). A subclass of :class:`ValueError`, so code that
    treats it as a bad argument keeps working.

    Parameters
    ----------
    message : str
        The full message (names the argument, the range and the value).
    model : str
        Which model refused: ``"atmosphere"`` or ``"aero"``.
    quantity : str
        The out-of-range quantity: ``"altitude"``, ``"mach"`` or ``"alpha"``.
    value : float
        The offending value.
    low, high : float or None
        The validity range (``None`` for an open end).
    """

    def __init__(self, message: str, *, model: str, quantity: str, value, low=None, high=None):
        super().__init__(message)
        self.model = model
        self.quantity = quantity
        self.value = value
        self.low = low
        self.high = high

    def __reduce__(self):  # picklable across process executors, keyword fields included
        return (
            _rebuild,
            (str(self), self.model, self.quantity, self.value, self.low, self.high),
        )


def _rebuild(message, model, quantity, value, low, high):
    return ModelRangeError(message, model=model, quantity=quantity, value=value, low=low, high=high)


class FoamNotFoundError(RuntimeError):
    """OpenFOAM (or foamlib) is not installed; the message says how to install it."""


class OutputInUseError(RuntimeError):
    """Another run holds the lock of the output folder."""

"""Declarative constraints for scalar parameters (one message style for all of romkit).

scikit-learn validates estimator parameters from a table of constraints
(``sklearn.utils._param_validation``); that module is private, so romkit keeps
this small local equivalent. A caller states what each parameter may be and
calls :func:`validate_params` (or :func:`check_scalar` for one value) at the
top of ``fit`` / ``run`` (never in ``__init__``, so ``clone`` and
``set_params`` keep working). The converted values are returned, so the caller
uses ``int`` / ``float`` values from then on.

Constraints
-----------
``Interval(int | float, low, high, closed="both")``
    An integer or real number in a range; ``None`` for an open end. ``bool`` is
    never a number here, strings are never converted, NaN is always rejected,
    ``inf`` only where the range includes it (``high=np.inf, closed="both"``).
``Options({...})``
    One of a fixed set of values (usually strings).
``None``
    The value ``None``.
``"boolean"``
    ``True`` / ``False`` (also numpy booleans).
``"random_state"``
    ``None``, an integer ``>= 0`` or a :class:`numpy.random.Generator`; use
    :func:`check_random_state` to get the generator.
a class
    Any instance of it (``isinstance``).

A list of constraints means "any of these".

Messages follow scikit-learn's pattern, with the project's backtick quoting::

    The `max_bins` parameter of HistGradientBoosting must be an int in the range
    [2, 255]; got 511.

Without an ``owner`` the message starts with the name: "`dt` must be a float in
the range (0, inf); got -1.".

Examples
--------
>>> from romkit.utils import Interval, Options, validate_params
>>> CONSTRAINTS = {
...     "C": [Interval(float, 0, None, closed="neither")],
...     "kernel": [Options({"rbf", "linear"})],
...     "n_iter": [Interval(int, 1, None)],
... }
>>> validate_params({"C": 2, "kernel": "rbf", "n_iter": 5}, CONSTRAINTS, owner="Model")
{'C': 2.0, 'kernel': 'rbf', 'n_iter': 5}
>>> validate_params({"C": -1, "kernel": "rbf", "n_iter": 5}, CONSTRAINTS, owner="Model")
Traceback (most recent call last):
...
ValueError: The `C` parameter of Model must be a float in the range (0, inf); got -1.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

__all__ = [
    "Interval",
    "Options",
    "check_random_state",
    "check_scalar",
    "validate_params",
]


class Interval:
    """A range of integers or real numbers.

    Parameters
    ----------
    kind : {int, float}
        ``int`` accepts integers only (``numbers.Integral``, not ``bool``; a
        float with an integer value such as ``3.0`` is accepted when
        ``integral_floats=True``); ``float`` accepts any real number (not
        ``bool``, not NaN).
    low, high : float or None
        Ends of the range; ``None`` means unbounded on that side.
    closed : {"both", "left", "right", "neither"}, default "both"
        Which ends belong to the range. An unbounded end is never closed, so
        ``inf`` is accepted only with an explicit ``high=np.inf`` and a closed
        right end.
    integral_floats : bool, default False
        For ``kind=int``: also accept floats with an integer value (``5.0``).
    """

    def __init__(self, kind, low=None, high=None, *, closed="both", integral_floats=False):
        if kind not in (int, float):
            raise ValueError(f"`kind` must be int or float; got {kind!r}.")
        if closed not in ("both", "left", "right", "neither"):
            raise ValueError(
                f"`closed` must be 'both', 'left', 'right' or 'neither'; got {closed!r}."
            )
        if low is not None and high is not None and low > high:
            raise ValueError(f"Interval low ({low!r}) must be <= high ({high!r}).")
        self.kind = kind
        self.low = low
        self.high = high
        self.closed = closed
        self.integral_floats = bool(integral_floats)

    def convert(self, value):
        """Return the converted value, or raise ``_Reject`` if it does not qualify."""
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            value = value.item()  # a 0-d numeric array is a scalar
        if isinstance(value, bool | np.bool_) or isinstance(value, str | bytes):
            raise _Reject
        if self.kind is int:
            if isinstance(value, numbers.Integral):
                v = int(value)
            elif (
                self.integral_floats
                and isinstance(value, numbers.Real)
                and math.isfinite(float(value))
                and float(value) == int(float(value))
            ):
                v = int(float(value))
            else:
                raise _Reject
        else:
            if not isinstance(value, numbers.Real):
                raise _Reject
            v = float(value)
            if math.isnan(v):
                raise _Reject
        if not self._contains(v):
            raise _Reject
        return v

    def _contains(self, v) -> bool:
        left_closed = self.closed in ("both", "left")
        right_closed = self.closed in ("both", "right")
        if self.low is None:
            if v == -math.inf:
                return False
        elif v < self.low or (v == self.low and not left_closed):
            return False
        if self.high is None:
            if v == math.inf:
                return False
        elif v > self.high or (v == self.high and not right_closed):
            return False
        return True

    def __str__(self) -> str:
        kind = "an int" if self.kind is int else "a float"
        if self.low is None and self.high is None:
            return f"{kind}" if self.kind is int else "a finite float"
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        lo = "-inf" if self.low is None else _fmt(self.low)
        hi = "inf" if self.high is None else _fmt(self.high)
        return f"{kind} in the range {left}{lo}, {hi}{right}"

    def __repr__(self) -> str:
        return (
            f"Interval({self.kind.__name__}, {self.low!r}, {self.high!r}, closed={self.closed!r})"
        )


class Options:
    """One of a fixed set of values (compared with ``==``; strings never match numbers).

    Parameters
    ----------
    values : iterable
        The allowed values.
    """

    def __init__(self, values: Iterable):
        self.values = tuple(values)
        if not self.values:
            raise ValueError("`values` of Options must not be empty.")

    def convert(self, value):
        for allowed in self.values:
            if isinstance(allowed, str) != isinstance(value, str):
                continue
            if isinstance(value, bool | np.bool_) != isinstance(allowed, bool | np.bool_):
                continue
            try:
                if bool(value == allowed):
                    return allowed
            except (TypeError, ValueError):  # e.g. an array compared to a value
                continue
        raise _Reject

    def __str__(self) -> str:
        shown = sorted(self.values, key=repr)
        kind = "a str" if all(isinstance(v, str) for v in shown) else "a value"
        return f"{kind} among {{{', '.join(repr(v) for v in shown)}}}"

    def __repr__(self) -> str:
        return f"Options({self.values!r})"


class _Reject(Exception):
    """Internal: a value does not satisfy one constraint."""


class _InstanceOf:
    def __init__(self, cls):
        self.cls = cls

    def convert(self, value):
        if isinstance(value, self.cls):
            return value
        raise _Reject

    def __str__(self) -> str:
        return f"an instance of {self.cls.__module__}.{self.cls.__qualname__}"


class _NoneConstraint:
    def convert(self, value):
        if value is None:
            return None
        raise _Reject

    def __str__(self) -> str:
        return "None"


class _Boolean:
    def convert(self, value):
        if isinstance(value, bool | np.bool_):
            return bool(value)
        raise _Reject

    def __str__(self) -> str:
        return "a bool"


class _RandomState:
    def convert(self, value):
        if value is None or isinstance(value, np.random.Generator):
            return value
        if isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_):
            if int(value) >= 0:
                return int(value)
        raise _Reject

    def __str__(self) -> str:
        return "None, an int >= 0 or a numpy.random.Generator"


def _make_constraint(c):
    if c is None:
        return _NoneConstraint()
    if isinstance(c, Interval | Options | _InstanceOf | _NoneConstraint | _Boolean | _RandomState):
        return c
    if c == "boolean":
        return _Boolean()
    if c == "random_state":
        return _RandomState()
    if isinstance(c, type):
        return _InstanceOf(c)
    raise TypeError(f"Unknown parameter constraint {c!r}.")


def _fmt(x) -> str:
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e16:
        return str(int(x))
    return repr(x) if not isinstance(x, float) else f"{x:g}"


def _describe(constraints) -> str:
    parts = [str(c) for c in constraints]
    if len(parts) == 1:
        return parts[0]
    return ", ".join(parts[:-1]) + " or " + parts[-1]


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_scalar(value: Any, name: str, constraints, *, owner: str | None = None):
    """Check one parameter against one constraint or a list of constraints.

    Parameters
    ----------
    value : object
        The parameter value.
    name : str
        Its name, used in the error message.
    constraints : constraint or list of constraints
        See the module docstring; a list means "any of these".
    owner : str, optional
        The estimator or function the parameter belongs to (named in the message).

    Returns
    -------
    object
        The converted value (``int`` for an int interval, ``float`` for a float
        interval, the matching option, ``bool``, ...).

    Raises
    ------
    ValueError
        Naming the parameter, the rule and the value.
    """
    if not isinstance(constraints, list | tuple):
        constraints = [constraints]
    made = [_make_constraint(c) for c in constraints]
    for c in made:
        try:
            return c.convert(value)
        except _Reject:
            continue
    head = f"The `{name}` parameter of {owner}" if owner else f"`{name}`"
    raise ValueError(f"{head} must be {_describe(made)}; got {_shown(value)}.")


def validate_params(params: Mapping[str, Any], constraints: Mapping[str, Any], *, owner=None):
    """Check several parameters against a constraint table.

    Parameters
    ----------
    params : mapping of name -> value
        E.g. ``self.get_params(deep=False)`` or a dict of a function's arguments.
        Names without an entry in ``constraints`` are passed through unchanged.
    constraints : mapping of name -> constraint or list of constraints
    owner : str, optional
        Named in error messages (usually the class or function name).

    Returns
    -------
    dict
        The converted values, in the order of ``params``.

    Raises
    ------
    ValueError
        For the first parameter that satisfies none of its constraints.
    """
    out = {}
    for name, value in params.items():
        if name in constraints:
            out[name] = check_scalar(value, name, constraints[name], owner=owner)
        else:
            out[name] = value
    return out


def check_random_state(value, name: str = "random_state", *, owner=None) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` from a seed, a generator or ``None``.

    Parameters
    ----------
    value : None, int >= 0 or numpy.random.Generator
        ``None`` gives a fresh unseeded generator; a generator is returned as is.
    name : str, default "random_state"
    owner : str, optional

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    ValueError
        For anything else (a float, a string, a negative integer), naming ``name``.
    """
    v = check_scalar(value, name, "random_state", owner=owner)
    if isinstance(v, np.random.Generator):
        return v
    return np.random.default_rng(v)

"""Shared base of the signal models: signal lists, past input context, y0, scores."""

from __future__ import annotations

import abc
from typing import NamedTuple

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from romkit.utils import check_array

from ._signals import as_signal, as_signal_list, check_pairs, pack_output


def check_y0(y0, n_out: int) -> np.ndarray:
    """Steady term as ``(1, n_out)`` or a baseline trajectory ``(n, n_out)`` (default zero)."""
    if y0 is None:
        return np.zeros((1, n_out))
    arr = check_array(y0, "y0", ndim=(0, 1, 2))
    if arr.ndim == 0:
        return np.full((1, n_out), float(arr))
    if arr.ndim == 1:
        if arr.shape[0] != n_out:
            raise ValueError(
                f"`y0` must have {n_out} entries (one per output); got shape {arr.shape}."
            )
        return arr[None, :]
    if arr.shape[1] != n_out:
        raise ValueError(f"`y0` as a trajectory must be (n, {n_out}); got shape {arr.shape}.")
    return arr


def _past_list(past, n_signals: int, n_ch: int, name: str = "u_past"):
    """Past context ``name`` as one ``(n_past, n_ch)`` array per signal (or ``None`` each)."""
    if past is None:
        return [None] * n_signals
    if isinstance(past, list | tuple) or np.asarray(past).ndim == 3:
        pasts, _ = as_signal_list(past, name, n_ch)
        if len(pasts) != n_signals:
            raise ValueError(
                f"`{name}` must hold one signal per signal of `u` ({n_signals}); got {len(pasts)}."
            )
        return pasts
    if n_signals != 1:
        raise ValueError(
            f"`{name}` must be a list of {n_signals} signals (one per signal of `u`); "
            "got a single array."
        )
    return [as_signal(past, name, n_ch)]


def _check_finite_output(y: np.ndarray, u: np.ndarray, model: str) -> np.ndarray:
    if not np.all(np.isfinite(y)):
        peak = float(np.max(np.abs(u))) if u.size else 0.0
        raise ValueError(
            f"{model}.predict overflowed: {int(np.count_nonzero(~np.isfinite(y)))} non-finite "
            f"output value(s) for `u` with max |u| = {peak:.3g}; the kernels times the input "
            "exceed the float range (rescale the input)."
        )
    return y


def _r2(preds, Ys) -> float:
    """R^2 of predictions ``preds`` against records ``Ys`` (outputs averaged uniformly)."""
    y = np.vstack(Ys)
    res = np.sum((y - np.vstack(preds)) ** 2, axis=0)
    tot = np.sum((y - y.mean(axis=0)) ** 2, axis=0)
    r2 = np.where(tot > 0, 1.0 - res / np.where(tot > 0, tot, 1.0), np.where(res > 0, 0, 1))
    return float(np.mean(r2))


def _check_skip(skip) -> int:
    """``int(skip)`` of a non-negative integer ``skip`` (the rmse initialization window)."""
    if not _is_count(skip) or skip < 0:
        raise ValueError(f"`skip` must be a non-negative integer; got {skip!r}.")
    return int(skip)


def _rmse(preds, Ys, skip: int) -> float:
    """RMS error of ``preds`` against ``Ys`` without the first ``skip`` samples of each."""
    if any(y.shape[0] <= skip for y in Ys):
        raise ValueError(
            f"`skip` ({skip}) must be smaller than every record; the shortest has "
            f"{min(y.shape[0] for y in Ys)} steps."
        )
    err = np.concatenate([(p[skip:] - y[skip:]).ravel() for p, y in zip(preds, Ys)])
    return float(np.sqrt(np.mean(err**2)))


def _is_count(value) -> bool:
    """Integer-valued real number (``3`` or ``3.0``), not a bool."""
    if isinstance(value, bool | np.bool_):
        return False
    try:
        return bool(np.isfinite(value)) and int(value) == value
    except (TypeError, ValueError):
        return False


class SignalModel(BaseEstimator, abc.ABC):
    """Base of the dynamic models that map input signals to output signals.

    An abstract class: a model implements ``fit(U, Y)`` (returning ``self``,
    setting ``n_inputs_`` and ``n_outputs_``; models built from kernels take
    ``fit(U=None, Y=None)``) and ``_predict_one(u, **options)`` for one
    validated ``(n_steps, n_inputs)`` signal. :func:`check_pairs`,
    :func:`lti_response` and :func:`resolve_dt` are the pieces a new model
    usually needs. Everything a prediction needs is computed in ``fit``: ``predict``
    only validates the signal and evaluates (with one BLAS thread, so that the
    numbers do not depend on the process or executor).

    Notes
    -----
    Shared behaviour:

    * ``predict(u, u_past=None)``: ``u`` one signal ``(n_steps, n_inputs)``
      (1-D: one input), a list of them, or a 3-D array; the result has the
      same form. ``u_past`` is the input applied *before* ``u`` (same forms,
      one per signal), so that the model does not assume the system was at
      rest (input zero, or at its reference) before the record: the model is
      run over ``[u_past, u]`` and the first ``len(u_past)`` samples are dropped.
    * ``score(U, Y)``: coefficient of determination R^2 of the free-run
      prediction over all samples and outputs (scikit-learn convention:
      ``1 - SS_res / SS_tot``, outputs averaged uniformly).
    * ``rmse(U, Y, skip=0)``: root mean square free-run error, skipping the
      first ``skip`` samples of every record (an initialization window).
    """

    @abc.abstractmethod
    def fit(self, U, Y):
        """Identify the model from input and output signals; return ``self``.

        Parameters
        ----------
        U : array_like (n_steps, n_inputs), a list of them or a 3-D array
        Y : array_like (n_steps, n_outputs), same form as ``U``

        Returns
        -------
        self
        """

    @abc.abstractmethod
    def _predict_one(self, u, **options):
        """Output ``(n_steps, n_outputs)`` for one validated ``(n_steps, n_inputs)`` signal."""

    def _predict_signals(self, u, u_past=None, **options):
        check_is_fitted(self)
        sigs, form = as_signal_list(u, "u", self.n_inputs_)
        pasts = _past_list(u_past, len(sigs), self.n_inputs_)
        out = []
        # one BLAS thread: same numbers in every process; overflow is reported below
        with (
            threadpool_limits(limits=1, user_api="blas"),
            np.errstate(over="ignore", invalid="ignore"),
        ):
            for s, p in zip(sigs, pasts):
                full = s if p is None else np.vstack([p, s])
                y = self._predict_one(full, **options)
                y = y if p is None else y[p.shape[0] :]
                out.append(_check_finite_output(y, full, type(self).__name__))
        return pack_output(out, form)

    def predict(self, u, u_past=None):
        """Free-run output for one input signal or a list / 3-D array of them.

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays
        u_past : array_like, shape (n_past, n_inputs), or a list, optional
            Input applied before ``u`` (one array per signal). Default: none
            (the model's rest state before the record).

        Returns
        -------
        ndarray, shape (n_steps, n_outputs), or a list of them
        """
        return self._predict_signals(u, u_past)

    def _pairs_and_predictions(self, U, Y, u_past, **options):
        Us, Ys = check_pairs(U, Y)
        preds = self._predict_signals(list(Us), u_past, **options)
        for i, (p, y) in enumerate(zip(preds, Ys)):
            if y.shape[1] != p.shape[1]:
                raise ValueError(
                    f"`Y[{i}]` must have {p.shape[1]} output column(s); got {y.shape[1]}."
                )
        return preds, Ys

    def score(self, U, Y, u_past=None):
        """R^2 of the free-run prediction (scikit-learn convention).

        Parameters
        ----------
        U, Y : signals or lists of signals (as for ``fit``)
        u_past : optional past input context per signal (see :meth:`predict`)

        Returns
        -------
        float
            ``1 - sum (y - y_hat)^2 / sum (y - mean y)^2`` per output over all
            samples of all records, averaged over the outputs.
        """
        return _r2(*self._pairs_and_predictions(U, Y, u_past))

    def rmse(self, U, Y, skip=0, u_past=None):
        """Root mean square free-run simulation error.

        Parameters
        ----------
        U, Y : signals or lists of signals
        skip : int, default 0
            Samples at the start of every record left out (initialization window,
            e.g. 50 for the Silverbox benchmark).
        u_past : optional past input context per signal

        Returns
        -------
        float
            ``sqrt(mean (y - y_hat)^2)`` over the kept samples of all records and
            all outputs, in the unit of ``Y``.
        """
        skip = _check_skip(skip)
        return _rmse(*self._pairs_and_predictions(U, Y, u_past), skip)


class Segments(NamedTuple):
    """Maneuvers cut from one long record by :func:`segment_record`."""

    U: list
    """Input segments, each ``(length, n_inputs)``."""
    Y: list | None
    """Output segments, each ``(length, n_outputs)`` (``None`` without ``y``)."""
    starts: np.ndarray
    """First sample of every segment in the record."""
    warmup: int
    """Leading samples of every segment that depend on inputs before it."""


def segment_record(u, y=None, length=256, hop=None, warmup=0):
    """Cut one long record into equal maneuvers for :class:`EffectiveDynamics`.

    Parameters
    ----------
    u : array_like, shape (n_steps, n_inputs)
    y : array_like, shape (n_steps, n_outputs), optional
    length : int, default 256
        Samples per segment (the maneuver length ``n``; the frequency grid of
        the fit has spacing ``1 / (2 n dt)``).
    hop : int, optional
        Samples between the starts of consecutive segments (default
        ``length``: no overlap; smaller values give overlapping segments, hence
        more maneuvers per bin).
    warmup : int, default 0
        Leading samples of every segment whose output depends on inputs before
        the segment (about the system's memory). Returned as
        :attr:`Segments.warmup`, to be passed on as
        ``EffectiveDynamics(tail="fit", warmup=segments.warmup)``, which imputes
        those samples instead of fitting them.

    Returns
    -------
    Segments
        ``(U, Y, starts, warmup)``; the last ``n_steps - starts[-1] - length``
        samples that do not fill a segment are left out.
    """
    us = as_signal(u, "u")
    ys = None if y is None else as_signal(y, "y")
    if ys is not None and ys.shape[0] != us.shape[0]:
        raise ValueError(
            f"`u` and `y` must have the same number of steps; got {us.shape[0]} and {ys.shape[0]}."
        )
    n = us.shape[0]
    checks = (("length", length, 2, n), ("hop", length if hop is None else hop, 1, None))
    for name, val, lo, hi in checks:
        if not _is_count(val) or val < lo or (hi and val > hi):
            rule = f"in [{lo}, {hi}] (the record has {n} steps)" if hi else f">= {lo}"
            raise ValueError(f"`{name}` must be an integer {rule}; got {val!r}.")
    length = int(length)
    hop = length if hop is None else int(hop)
    if not _is_count(warmup) or not 0 <= warmup < length:
        raise ValueError(f"`warmup` must be an integer in [0, {length - 1}]; got {warmup!r}.")
    starts = np.arange(0, n - length + 1, hop)
    U = [us[s : s + length] for s in starts]
    Y = None if ys is None else [ys[s : s + length] for s in starts]
    return Segments(U, Y, starts, int(warmup))

"""Effective dynamics: Volterra kernels by least squares per frequency bin (Eq. 2.10-2.19)."""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from scipy import fft as sfft
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from romkit._warn import user_stacklevel
from romkit.exceptions import IdentifiabilityWarning, OrderWarning
from romkit.utils import Interval, Options, validate_params

from ._base import SignalModel, _is_count
from ._perbin import (
    PerBinSolver,
    project_offset,
    reconstruct_kernels,
    term_table,
)
from ._signals import (
    _lti,
    as_signal,
    check_pairs,
    check_reference,
    quadratic_factors,
    quadratic_response,
    resolve_dt,
    steady_output,
)

# structural unexcited directions of a bin (lag pairs no record length excites)
_STRUCTURAL_DEFICIENCY = 1


class _Grid(NamedTuple):
    """Sizes of one fit: record length, padded grid, channels, band, memory."""

    n: int
    P: int
    K: int
    n_man: int
    n_in: int
    n_out: int
    memory: int
    warmup: int
    n_freq: int | None


class _Offsets(NamedTuple):
    """Input reference subtracted from ``u`` and output level added to the prediction."""

    u: np.ndarray
    y: np.ndarray


class _Passes(NamedTuple):
    """Result of the (iterated) per-bin solution."""

    coef: np.ndarray
    tail_change: list
    solver: PerBinSolver
    output_offset: np.ndarray


class EffectiveDynamics(SignalModel):
    """Effective (frequency-domain) Volterra kernels identified from maneuvers.

    The kernels are identified by least squares, frequency bin by frequency bin,
    from ``N`` maneuvers of equal length ``n`` (Sec. 2.2.3 and 6.3.1):

    * ``order=1`` (ED): ``y_hat[k] = sum_i H_i[k] x_hat_i[k]`` (Eq. 2.10, 2.13);
    * ``order=2`` (EDV): plus ``sum_{i,j} sum_m H2_ij[m, k-m] x_hat_i[m]
      x_hat_j[k-m] / P`` (Eq. 2.12, 2.14-2.17, cross terms for several inputs),
      one least-squares system per bin ``k`` (Eq. 2.18-2.19) whose unknowns are
      the first-order coefficients and the distinct second-order coefficients
      on the anti-diagonal ``m + l = k`` (``H2`` is symmetric, so pairs
      ``{m, l}`` are counted once);
    * ``kernel="impulse"`` exposes effective impulse responses,
      ``kernel="step"`` effective step responses (the kernels that act on the
      input increments ``u[n] - u[n-1]``, Eq. 2.9). Both are identified from
      the zero-padded input itself and the step kernels obtained by summation
      over lags (regressing on padded increments would hold the input at its
      last value over the padding, and a step response, which does not decay,
      would then wrap around the circular grid);
    * Fig. 2.2 processing: every signal is extended to ``P = 2 n`` samples,
      the input by zeros (so frequency products are linear, not circular,
      convolutions) and the output by a tail (``tail``, see below);
    * ``steady_model`` (EDC / EDVC): the zero-frequency component of the
      prediction is replaced by the mean steady-state output along the input.

    **Defaults are for measured data**; the dissertation's processing (Sec. 6.3)
    is ``tail="mirror", causal=False, offset=None`` and is passed explicitly by
    the reproduction study. The defaults:

    * ``offset="fit"``: a constant output offset (a sensor or operating-point
      level the input does not explain) is estimated jointly with the kernels
      by variable projection and added to every prediction
      (:attr:`output_offset_`); the input is expanded about ``input_ref``
      (default zero). Exact for records that start from rest at ``input_ref``
      (e.g. simulations); for segments of a long record about a nonzero
      operating point, ``offset="mean"`` (remove the training means of input
      and output, expand about the mean input) is the alternative;
      ``offset=None`` removes nothing (the dissertation's setting);
    * ``tail="fit"``: the unobserved ringdown after each record is imputed by
      the model itself (the right choice for records that do not end at rest;
      exact as ``tail="zero"`` for those that do);
    * ``causal=True``: :meth:`predict` uses only the non-negative lags of the
      identified kernels, i.e. it never reads inputs after the predicted
      sample (a physical, causal system). The per-bin solution is not causal
      (the output tail is not the true ringdown, and the best linear fit of a
      nonlinear system uses future inputs); ``causal=False`` keeps both sides
      (:attr:`kernel1_two_sided_`), so that :meth:`predict` equals the
      padded-grid product of Sec. 6.3.1 (:meth:`predict_frequency`) on records
      of the training length. :attr:`acausal_fraction_` tells how much of the
      first-order kernel the causal prediction drops.

    The per-bin solves run with one BLAS thread, so a fit gives the same numbers
    in any process (serial, worker pool, Dask), whatever the machine's thread
    settings: the near-square systems amplify round-off, and a multi-threaded
    BLAS sums in a thread-count dependent order.

    When a bin's system is not determined by the data, the fit says so with an
    :class:`IdentifiabilityWarning` that gives the numbers (unknowns,
    maneuvers, unexcited directions): never a silent extrapolation.

    The per-bin systems are solved batched over bins: normal equations when
    there are at least as many maneuvers as unknowns, or the dual (kernel
    ridge) form ``c = A^H (A A^H + lambda I)^-1 y`` when there are fewer
    (``ridge > 0`` required), whose Gram matrices are obtained for all bins at
    once by FFT convolution. Cut a long record into maneuvers with
    :func:`romkit.dynamics.segment_record`.

    Parameters
    ----------
    order : {1, 2}, default 1
    kernel : {"impulse", "step"}, default "impulse"
    ridge : float, default 0.0
        Tikhonov regularization, relative: ``lambda_k = ridge * trace / O``
        over the penalized columns of bin ``k``. With ``order=2`` only the
        second-order coefficients are penalized (a large ridge tends to ED, not
        to zero); with ``order=1`` the first-order ones. Required (``> 0``) when
        there are fewer maneuvers than unknowns per bin. The penalty is the same
        for every lag; for decaying, smooth (stable-spline TC / DC) priors tuned
        by marginal likelihood use :class:`RegularizedVolterra`: a prior over
        lags couples all frequency bins, which this per-bin solver keeps apart.
    steady_model : fitted regressor with ``predict`` or callable, optional
        Nonlinear steady state ``u (n_steps, n_inputs) -> y_ss``; enables the
        EDC / EDVC zero-frequency correction.
    n_freq : int, optional
        Band of the second-order kernel in bins of the padded grid: ``H2[m, l]``
        is identified only where both signed bin indices satisfy ``abs(m) <= n_freq``
        and ``abs(l) <= n_freq`` (spacing ``1 / (P dt)``, so the band in Hz depends on the
        record length; see ``band_hz``) and is zero elsewhere; the first-order
        kernel always covers every bin. Reduces the unknowns per bin (hence the
        maneuvers needed). Default: no band limit.
    band_hz : float, optional
        The same band in Hz (``dt`` in seconds): ``n_freq = floor(band_hz * P *
        dt)``, independent of the record length. Give ``n_freq`` or
        ``band_hz``, not both.
    memory : int, optional
        Lags kept on each side of the time-domain kernels used by
        :meth:`predict`: lags ``-(memory - 1) ... memory - 1`` (default ``n``:
        every lag that acts on a record of ``n`` samples).
    tail : {"fit", "zero", "mirror"}, default "fit"
        Output extension of Fig. 2.2. ``"zero"``: exact when every maneuver
        ends at rest and its output has decayed inside the record.
        ``"mirror"``: the time-reversed output ``y[::-1]`` (continuous at both
        joins; the dissertation's Fig. 2.2 reading, biased for general data).
        ``"fit"`` starts from the zero tail and replaces it, ``n_iter - 1``
        times, by the model's own ringdown after the input stops (iterative
        imputation of the unobserved samples; each pass lowers the
        least-squares misfit on the observed samples).
    n_iter : int, default 50
        Passes of ``tail="fit"`` (stops early when the tail no longer changes;
        convergence is linear, see :attr:`tail_change_`).
    warmup : int, default 0
        With ``tail="fit"``: the first ``warmup`` samples of every maneuver are
        also treated as unobserved and imputed (for segments cut from a long
        record, whose start depends on inputs before the segment).
    offset : {"fit", "mean", None}, default "fit"
        Output offset fitted (``"fit"``), training means of input and output
        removed (``"mean"``), or nothing (``None``); see above.
    input_ref : array_like of shape (n_inputs,), optional
        Input about which the kernels are expanded (default zero); not with
        ``offset="mean"``.
    dt : float or array_like, default 1.0
        Time step (for :attr:`frequencies_` and ``band_hz``).
    causal : bool, default True
        Default of :meth:`predict` (see above); ``predict(u, causal=...)``
        overrides it for one call. Use ``causal=False`` when the records to
        predict are maneuvers of the training length (the padded-grid model of
        Sec. 6.3.1): there the two-sided kernels are much more accurate (MSD of
        Sec. 6.3, A0 = 1: EDV free-run RMSE 9e-6 two-sided vs 5e-4 causal), while
        the causal part is the model for long records (Silverbox).
    holdout : float or None, default 0.2
        With ``order=2``: share of the maneuvers held out (every
        ``round(1 / holdout)``-th one) to check that the second-order kernel
        helps. Orders 1 and 2 are refitted on the other maneuvers with the same
        settings and scored (free-run RMSE of :meth:`predict`) on the held-out
        ones; when order 2 is not better an :class:`OrderWarning` gives both
        RMSEs (:attr:`holdout_rmse_`). The returned model is always the fit on
        every maneuver. ``None`` or 0: no check (it costs about one more fit of
        each order).

    Attributes
    ----------
    kernel1_freq_ : ndarray, complex, shape (P // 2 + 1, n_outputs, n_inputs)
        First-order kernel on the non-negative bins (impulse form, the per-bin
        least-squares solution, for either ``kernel``).
    kernel2_freq_ : ndarray, complex, shape (P, P, n_outputs, n_inputs, n_inputs) or None
        Second-order kernel ``H2[m, l]`` on the full grid (impulse form).
    kernel1_ : ndarray, shape (memory, n_outputs, n_inputs)
        Causal part (lags ``0 ... memory - 1``) of the time-domain first-order
        kernel (effective impulse or step response).
    kernel2_ : ndarray, shape (memory, memory, n_outputs, n_inputs, n_inputs) or None
        Causal quadrant of the second-order kernel (step form: double sum from lag 0).
    kernel1_two_sided_ : ndarray, shape (2 memory - 1, n_outputs, n_inputs)
        The identified (circular) first-order kernel at :attr:`lags_`, impulse
        form for either ``kernel``.
    kernel2_two_sided_ : ndarray, shape (L, L, n_outputs, n_inputs, n_inputs) or None
        Second-order kernel at lags ``(lags_[a], lags_[b])``, impulse form
        (``L = 2 memory - 1``).
    lags_ : ndarray of int, shape (2 memory - 1,)
    acausal_fraction_ : float
        Share of the energy of :attr:`kernel1_two_sided_` at negative lags.
    input_offset_ : ndarray, shape (n_inputs,)
        Input reference subtracted before the kernels act.
    output_offset_ : ndarray, shape (n_outputs,)
        Output level added to the kernels' response.
    frequencies_ : ndarray, shape (P // 2 + 1,)
        Bin frequencies (Hz if ``dt`` is in seconds).
    n_freq_ : int or None
        Band of the second-order kernel in bins (from ``n_freq`` or ``band_hz``).
    n_fft_ : int
        ``P``.
    n_unknowns_ : int
        Largest number of unknowns in one bin.
    n_maneuvers_ : int
    solver_ : {"primal", "dual"}
    tail_change_ : list of float
        Relative change of the imputed tail at each ``tail="fit"`` pass.
    rank_deficiency_ : int
        Largest number of unexcited directions in a bin (primal, ``ridge == 0``;
        0 otherwise).
    holdout_rmse_ : dict or None
        ``{"order1": ..., "order2": ...}``: held-out RMSE of the check (see
        ``holdout``); None for order 1, without a check, or when the maneuvers
        left after the hold-out do not determine the kernels.
    n_inputs_, n_outputs_, n_steps_ : int

    Examples
    --------
    >>> import numpy as np
    >>> from romkit.dynamics import EffectiveDynamics
    >>> u = np.random.default_rng(0).normal(size=(400, 1))
    >>> y = np.convolve(u[:, 0], 0.5 * 0.8 ** np.arange(30))[:400]  # a first-order lag
    >>> ed = EffectiveDynamics().fit(u, y)
    >>> print(ed.predict(u[:5]).shape, f"R^2 {ed.score(u, y):.2f}")
    (5, 1) R^2 1.00
    """

    def __init__(
        self,
        order=1,
        kernel="impulse",
        ridge=0.0,
        steady_model=None,
        n_freq=None,
        band_hz=None,
        memory=None,
        tail="fit",
        input_ref=None,
        dt=1.0,
        n_iter=50,
        warmup=0,
        causal=True,
        offset="fit",
        holdout=0.2,
    ):
        self.order = order
        self.kernel = kernel
        self.ridge = ridge
        self.steady_model = steady_model
        self.n_freq = n_freq
        self.band_hz = band_hz
        self.memory = memory
        self.tail = tail
        self.input_ref = input_ref
        self.dt = dt
        self.n_iter = n_iter
        self.warmup = warmup
        self.causal = causal
        self.offset = offset
        self.holdout = holdout

    # ------------------------------------------------------------ validation
    #: declarative constraints of the data-independent scalar parameters (checked in ``fit``;
    #: the length-dependent ones, ``memory``, ``n_freq``, ``band_hz`` and ``warmup``, in
    #: ``_grid``)
    _parameter_constraints = {
        "order": [Options((1, 2))],
        "kernel": [Options(("impulse", "step"))],
        "tail": [Options(("fit", "zero", "mirror"))],
        "offset": [Options(("fit", "mean")), None],
        "causal": ["boolean"],
        "ridge": [Interval(float, 0, None, closed="left")],
        "n_iter": [Interval(int, 1, None, integral_floats=True)],
        "holdout": [Interval(float, 0, 1, closed="left"), None],
    }

    def _check_params(self) -> float:
        """Check the data-independent parameters; returns ``ridge`` as a float."""
        params = validate_params(
            self.get_params(deep=False), self._parameter_constraints, owner="EffectiveDynamics"
        )
        ridge = params["ridge"]
        if self.steady_model is not None and not (
            hasattr(self.steady_model, "predict") or callable(self.steady_model)
        ):
            raise ValueError(
                "`steady_model` must have `predict` or be callable; got "
                f"{type(self.steady_model).__name__}."
            )
        if self.offset == "mean" and self.input_ref is not None:
            raise ValueError(
                "`input_ref` is a fixed input reference and needs offset=None; with "
                "offset='mean' the reference is the training mean. "
                f"Got input_ref={self.input_ref!r}."
            )
        if self.n_freq is not None and self.band_hz is not None:
            raise ValueError(
                f"give `n_freq` or `band_hz`, not both; got n_freq={self.n_freq!r}, "
                f"band_hz={self.band_hz!r}."
            )
        return ridge

    def _grid(self, Us, Ys, dt) -> _Grid:
        """Check the record lengths and the length-dependent parameters."""
        lengths = sorted({u.shape[0] for u in Us})
        if len(lengths) > 1:
            more = "..." if len(lengths) > 6 else ""
            raise ValueError(
                "all maneuvers must have the same number of steps (one frequency "
                f"grid); got lengths {lengths[:6]}{more}. Cut a long record with "
                "romkit.dynamics.segment_record."
            )
        n = lengths[0]
        if n < 2:
            raise ValueError(f"maneuvers need at least 2 steps; got {n}.")
        memory = n if self.memory is None else self.memory
        if not _is_count(memory) or not 1 <= memory <= n:
            raise ValueError(
                f"`memory` must be an integer in [1, {n}] (the maneuver length); "
                f"got {self.memory!r}."
            )
        if not _is_count(self.warmup) or not 0 <= self.warmup < n:
            raise ValueError(f"`warmup` must be an integer in [0, {n - 1}]; got {self.warmup!r}.")
        if self.warmup and self.tail != "fit":
            raise ValueError(
                f"`warmup` > 0 needs tail='fit' (the warm-up samples are imputed); "
                f"got tail={self.tail!r}."
            )
        P = 2 * n
        n_freq = self.n_freq
        if n_freq is not None and (not _is_count(n_freq) or n_freq < 0):
            raise ValueError(f"`n_freq` must be a non-negative integer; got {self.n_freq!r}.")
        if self.band_hz is not None:
            try:
                band = float(self.band_hz)
            except (TypeError, ValueError):
                band = -1.0
            if not np.isfinite(band) or band < 0:
                raise ValueError(f"`band_hz` must be a finite number >= 0; got {self.band_hz!r}.")
            n_freq = int(np.floor(band * P * dt + 1e-9))
        return _Grid(
            n,
            P,
            P // 2 + 1,
            len(Us),
            Us[0].shape[1],
            Ys[0].shape[1],
            int(memory),
            int(self.warmup),
            None if n_freq is None else int(n_freq),
        )

    def _offsets(self, Us, Ys, n_in, n_out) -> _Offsets:
        if self.offset == "mean":
            return _Offsets(np.vstack(Us).mean(axis=0), np.vstack(Ys).mean(axis=0))
        return _Offsets(check_reference(self.input_ref, n_in), np.zeros(n_out))

    def _check_determined(self, g: _Grid, O: int, ridge: float):
        """Refuse an under-determined system without ridge; warn with the numbers with it."""
        what = (
            f"{g.n_in} first-order"
            if self.order == 1
            else f"{g.n_in} first-order + {O - g.n_in} second-order"
        )
        hint = (
            "band-limit the second-order kernel (n_freq / band_hz), or use more maneuvers"
            if self.order == 2
            else "use more maneuvers"
        )
        msg = (
            f"EffectiveDynamics(order={self.order}) is under-determined: a frequency bin has "
            f"{O} unknown kernel coefficients ({what}) but only {g.n_man} maneuver(s) were given"
        )
        if g.n_man >= O:
            return
        if ridge == 0:
            raise ValueError(f"{msg}. Pass at least {O} maneuvers, set ridge > 0, or {hint}.")
        warnings.warn(
            f"{msg}; the ridge (minimum-norm) solution fills the {O - g.n_man} undetermined "
            f"direction(s) per bin with zeros and predictions of inputs unlike the training "
            f"ones are extrapolations. To determine the system, {hint}.",
            IdentifiabilityWarning,
            stacklevel=user_stacklevel(),
        )

    # ------------------------------------------------------------------- fit
    def fit(self, U, Y):
        """Identify the kernels from maneuvers.

        Parameters
        ----------
        U : list of array_like (n_steps, n_inputs), or array (n_maneuvers, n_steps, n_inputs)
        Y : list of array_like (n_steps, n_outputs), or array (n_maneuvers, n_steps, n_outputs)

        Returns
        -------
        self

        Raises
        ------
        ValueError
            For maneuvers of different lengths, non-finite data, bad
            parameters, or an under-determined system without ``ridge`` (the
            message says how many maneuvers are needed).

        Warns
        -----
        IdentifiabilityWarning
            When the per-bin systems are under-determined (fewer maneuvers than
            unknowns, solved with ``ridge``) or, without ridge, leave more than
            the structural direction unexcited.
        """
        ridge = self._check_params()
        Us, Ys = check_pairs(U, Y)
        dt = resolve_dt(self.dt)
        g = self._grid(Us, Ys, dt)
        off = self._offsets(Us, Ys, g.n_in, g.n_out)
        x = np.stack(Us) - off.u  # (N, n, n_in)
        y = np.stack(Ys) - off.y  # (N, n, n_out)
        X = sfft.fft(x, g.P, axis=1).transpose(0, 2, 1)  # (N, n_in, P)
        terms = term_table(self.order, g.n_freq, g.P, g.K, g.n_in)
        counts = np.bincount(terms.k, minlength=g.K)
        self._check_determined(g, int(counts.max()), ridge)
        Xe = np.concatenate(
            [X.reshape(g.n_man, g.n_in * g.P), np.ones((g.n_man, 1)), np.zeros((g.n_man, 1))],
            axis=1,
        )
        solver = PerBinSolver(
            X, Xe, terms, counts, ridge, self.order, g.n_freq, multi_pass=self.tail == "fit"
        )
        # one BLAS thread: the near-square per-bin systems amplify round-off, and the
        # summation order of a multi-threaded BLAS depends on the thread count, so a fit in
        # a serial run and in a worker process (one thread) would differ (MSD EDV: 2.9 %)
        with threadpool_limits(limits=1, user_api="blas"):
            passes = self._solve_passes(solver, y, g)
        self._warn_rank(solver, int(counts.max()))
        kern = reconstruct_kernels(terms, passes.coef, g.P, g.memory, g.n_out, g.n_in, self.order)
        self._store(kern, g, off, passes, dt, int(counts.max()))
        self.holdout_rmse_ = None
        if self.order == 2 and self.holdout:
            self.holdout_rmse_ = self._holdout_check(Us, Ys)
        return self

    def _holdout_check(self, Us, Ys):
        """Order 2 against order 1 on held-out maneuvers; warns when order 2 is not better."""
        from sklearn.base import clone

        step = max(2, int(round(1.0 / self.holdout)))
        held = [i for i in range(len(Us)) if i % step == step - 1]
        if not held:
            return None
        rest = [i for i in range(len(Us)) if i % step != step - 1]
        rmse = {}
        for order in (1, 2):
            sub = clone(self).set_params(order=order, holdout=None)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", IdentifiabilityWarning)
                    sub.fit([Us[i] for i in rest], [Ys[i] for i in rest])
                pred = sub.predict([Us[i] for i in held])
            except ValueError:  # the remaining maneuvers do not determine the kernels
                return None
            err = np.concatenate([(p - Ys[i]).ravel() for p, i in zip(pred, held)])
            rmse[f"order{order}"] = float(np.sqrt(np.mean(err**2)))
        # both at round-off of the held-out outputs: nothing to choose between them
        scale = np.sqrt(np.mean(np.concatenate([Ys[i].ravel() for i in held]) ** 2))
        if rmse["order2"] >= rmse["order1"] and rmse["order2"] > 1e-9 * scale:
            warnings.warn(
                OrderWarning(
                    f"order 2 does not predict the {len(held)} held-out maneuvers (every "
                    f"{step}th) better than order 1 (RMSE {rmse['order2']:.4g} vs "
                    f"{rmse['order1']:.4g}, both fitted on the other {len(rest)}): the "
                    "second-order kernel does not help on this data; order=1 is the "
                    "simpler model."
                ),
                stacklevel=user_stacklevel(),
            )
        return rmse

    def _solve_passes(self, solver: PerBinSolver, y, g: _Grid) -> _Passes:
        """Solve the per-bin systems; with ``tail="fit"`` impute tail and warm-up, repeat.

        With ``offset="fit"`` the output offset is estimated in every pass by
        variable projection (:func:`project_offset`): a constant on the
        observed samples (and on the tail for ``tail="mirror"``).
        """
        tail = y[:, ::-1] if self.tail == "mirror" else np.zeros_like(y)
        n_iter = 1 if self.tail != "fit" else int(self.n_iter)
        Wh = None
        if self.offset == "fit":
            w = np.r_[np.ones(g.n), np.full(g.n, 1.0 if self.tail == "mirror" else 0.0)]
            Wh = np.broadcast_to(sfft.fft(w)[: g.K, None], (g.n_man, g.K, 1))
        changes = []
        c = np.zeros(g.n_out)
        scale = max(np.linalg.norm(y), 1e-300)
        for it in range(n_iter):
            Yh = sfft.fft(np.concatenate([y, tail], axis=1), axis=1)[:, : g.K]  # (N, K, n_out)
            if Wh is None:
                coef, spec = solver.solve(Yh)
            else:
                both, fit_all = solver.solve(np.concatenate([Yh, Wh], axis=2))
                c, coef, spec = project_offset(both, fit_all, Yh, Wh, g.P)
            if it == n_iter - 1:
                break
            fitted = sfft.irfft(spec, g.P, axis=1)
            new_tail = fitted[:, g.n :]
            change = np.linalg.norm(new_tail - tail) / scale
            if g.warmup:
                start = fitted[:, : g.warmup] + c
                change += np.linalg.norm(start - y[:, : g.warmup]) / scale
                y = y.copy()
                y[:, : g.warmup] = start
            changes.append(float(change))
            tail = new_tail
            if change < 1e-13:
                break
        return _Passes(coef, changes, solver, c)

    def _warn_rank(self, solver: PerBinSolver, O: int):
        if solver.kind == "primal" and solver.rank_deficiency > _STRUCTURAL_DEFICIENCY:
            warnings.warn(
                f"EffectiveDynamics(order={self.order}): the maneuvers leave "
                f"{solver.rank_deficiency} of {O} kernel coefficients of a frequency bin "
                "unexcited (rank-deficient per-bin system; the minimum-norm solution sets "
                "them to zero). The maneuvers are too alike or too narrow-band for this "
                "model: predictions of other inputs are extrapolations. Use more varied "
                "maneuvers, band-limit the second-order kernel (n_freq / band_hz), or "
                "set ridge > 0 to accept the regularized solution.",
                IdentifiabilityWarning,
                stacklevel=user_stacklevel(),
            )

    def _store(self, kern, g: _Grid, off: _Offsets, passes: _Passes, dt: float, O: int):
        """Set the fitted attributes."""
        self.dt_ = dt
        self.kernel1_freq_ = kern.freq1
        self.kernel2_freq_ = kern.freq2
        self.kernel1_two_sided_ = kern.two_sided1
        self.kernel2_two_sided_ = kern.two_sided2
        self.lags_ = kern.lags
        self.acausal_fraction_ = kern.acausal_fraction
        if self.kernel == "step":
            # causal part: H[n] = sum_{0<=a<=n} h[a]; H2[a, b] = sum_{0<=a'<=a, 0<=b'<=b} h2
            self.kernel1_ = np.cumsum(kern.causal1, axis=0)
            self.kernel2_ = (
                None if kern.causal2 is None else np.cumsum(np.cumsum(kern.causal2, axis=0), axis=1)
            )
        else:
            self.kernel1_, self.kernel2_ = kern.causal1, kern.causal2
        self.input_offset_ = off.u
        self.output_offset_ = off.y + passes.output_offset
        self._ref = off.u
        self.tail_change_ = passes.tail_change
        self.solver_ = passes.solver.kind
        self.rank_deficiency_ = passes.solver.rank_deficiency
        self.frequencies_ = np.arange(g.K) / (g.P * dt)
        self.n_freq_ = g.n_freq
        self.n_fft_ = g.P
        self.n_unknowns_ = O
        self.n_maneuvers_ = g.n_man
        self.n_inputs_, self.n_outputs_, self.n_steps_ = g.n_in, g.n_out, g.n
        neg = self.lags_.size // 2
        h2 = self.kernel2_two_sided_
        with threadpool_limits(limits=1, user_api="blas"):
            self._qfactors = {
                False: None if h2 is None else quadratic_factors(h2),
                True: None if h2 is None else quadratic_factors(h2[neg:, neg:]),
            }

    # --------------------------------------------------------------- predict
    def _predict_one(self, u, causal=True):
        x = u - self._ref
        n = x.shape[0]
        neg = self.lags_.size // 2  # number of negative lags
        shift = 0 if causal else neg
        h1 = self.kernel1_two_sided_[neg - shift :]
        h2 = (
            None
            if self.kernel2_two_sided_ is None
            else self.kernel2_two_sided_[neg - shift :, neg - shift :]
        )
        # two-sided linear convolution: a causal one with the kernel delayed by `shift`
        # samples, read `shift` samples later (the input is zero after the record)
        xp = np.vstack([x, np.zeros((shift, x.shape[1]))])
        y = _lti(h1, xp)[shift : shift + n]
        if h2 is not None:
            y = y + quadratic_response(h2, xp, factors=self._qfactors[causal])[shift : shift + n]
        return self._steady_correction(u, y + self.output_offset_)

    def _steady_correction(self, u, y):
        """EDC / EDVC: replace the mean (zero-frequency component) by the mean steady state."""
        if self.steady_model is None:
            return y
        yss = steady_output(self.steady_model, u, y.shape[1])
        return y + (yss.mean(axis=0) - y.mean(axis=0))

    def predict(self, u, u_past=None, causal=None):
        """Predict the output by single and double convolution with the kernels.

        Linear (not circular) convolution of ``u - input_offset_`` with the
        kernels, plus :attr:`output_offset_`. ``causal=True`` (the default of
        the constructor): lags ``>= 0`` only (:attr:`kernel1_`,
        :attr:`kernel2_` in impulse form), a free-run model of a causal
        system. ``causal=False``: the two-sided kernels
        :attr:`kernel1_two_sided_`, :attr:`kernel2_two_sided_` (lags
        ``-(memory - 1) ... memory - 1``); the input is taken as zero (at the
        offset) outside the given record; on a record of the training length
        (and the default ``memory``) this equals :meth:`predict_frequency` to
        round-off. With ``steady_model`` the mean (zero-frequency component) is
        replaced by the mean steady-state output (EDC / EDVC).

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays
        u_past : array_like, shape (n_past, n_inputs), or a list, optional
            Input before ``u`` (e.g. the samples before a test record cut from
            a long one), so that the prediction does not start from rest.
        causal : bool, optional
            Overrides the ``causal`` parameter for this call.

        Returns
        -------
        ndarray, shape (n_steps, n_outputs), or a list of them
        """
        check_is_fitted(self)
        causal = self.causal if causal is None else causal
        if not isinstance(causal, bool | np.bool_):
            raise ValueError(f"`causal` must be True or False; got {causal!r}.")
        return self._predict_signals(u, u_past, causal=bool(causal))

    def predict_frequency(self, u):
        """Dissertation-literal prediction on the padded grid (signals of the training length).

        The input is zero-padded to ``P``, transformed, multiplied by the
        first- and second-order frequency kernels (Eq. 2.12), summed and
        transformed back; the first ``n`` samples are returned (plus
        :attr:`output_offset_`). Equal to ``predict(u, causal=False)`` up to
        round-off.

        Parameters
        ----------
        u : array_like, shape (n_steps_, n_inputs)

        Returns
        -------
        ndarray, shape (n_steps_, n_outputs)
        """
        check_is_fitted(self)
        s = as_signal(u, "u", self.n_inputs_)
        if s.shape[0] != self.n_steps_:
            raise ValueError(
                f"`u` must have the training length {self.n_steps_}; got {s.shape[0]} steps."
            )
        P = self.n_fft_
        X = sfft.fft(s - self._ref, P, axis=0)  # (P, n_in)
        K = P // 2 + 1
        H1 = np.concatenate([self.kernel1_freq_, np.conj(self.kernel1_freq_[1 : P - K + 1][::-1])])
        Yf = np.einsum("koi,ki->ko", H1, X)
        if self.kernel2_freq_ is not None:
            m = np.arange(P)
            kk = (m[:, None] + m[None, :]) % P
            prod = np.einsum("mlOij,mi,lj->mlO", self.kernel2_freq_, X, X) / P
            for o in range(Yf.shape[1]):
                Yf[:, o] += np.bincount(kk.ravel(), prod[:, :, o].real.ravel(), minlength=P)
                Yf[:, o] += 1j * np.bincount(kk.ravel(), prod[:, :, o].imag.ravel(), minlength=P)
        y = np.real(sfft.ifft(Yf, axis=0))[: s.shape[0]]
        return self._steady_correction(s, y + self.output_offset_)

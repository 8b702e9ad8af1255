"""Polynomial NARX / NARMAX models: FROLS term selection, free-run refinement, uncertainty."""

from __future__ import annotations

import itertools
import warnings
from operator import mul

import numpy as np
from scipy import linalg, optimize, signal
from sklearn.utils.validation import check_is_fitted

from romkit.exceptions import DivergenceWarning, SimulationDivergedError
from romkit.utils import Interval, Options, check_random_state, check_scalar, validate_params

from ._base import SignalModel, _check_skip, _is_count, _past_list, _r2, _rmse
from ._signals import as_signal_list, check_pairs, pack_output

_MAX_LIBRARY_ENTRIES = 2.5e8  # rows x candidate terms of the FROLS regression matrix
_SSE_FLOOR = 1e-24  # FROLS stops when the residual is this fraction of sum y^2 (exact fit)


def _lags(value, name: str, low: int) -> np.ndarray:
    """Lags as a sorted unique int array: an integer ``n`` means lags ``1..n``."""
    if _is_count(value):
        if value < 0:
            raise ValueError(
                f"`{name}` must be a non-negative integer or a list of lags; got {value!r}."
            )
        return np.arange(1, int(value) + 1)
    try:
        arr = np.asarray(list(value))
    except TypeError:
        raise ValueError(
            f"`{name}` must be an integer (lags 1..n) or a list of integer lags; got {value!r}."
        ) from None
    if arr.size == 0:
        return np.zeros(0, dtype=int)
    if arr.ndim != 1 or not all(_is_count(v) for v in arr) or np.min(arr) < low:
        raise ValueError(f"`{name}` as a list must hold integer lags >= {low}; got {value!r}.")
    return np.unique(arr.astype(int))


def _last_rows(past, n_rows: int, n_ch: int) -> np.ndarray:
    """Return the last ``n_rows`` rows of a past signal, zero-padded at the top (rest before)."""
    out = np.zeros((n_rows, n_ch))
    if past is not None and n_rows:
        take = past[-n_rows:]
        out[n_rows - take.shape[0] :] = take
    return out


class NARX(SignalModel):
    """Polynomial NARX / NARMAX model with output feedback, identified by FROLS.

    One regression per output over a shared library of monomials of the lagged
    outputs ``y_j(k - l)`` (``l`` in ``ylag``) and inputs ``u_i(k - l)`` (``l``
    in ``ulag``) up to total degree ``degree``, plus a constant::

        y_j(k) = sum_t theta_tj * phi_t(y(k-1), ..., u(k-l), ...) [+ e_j(k) + sum_l c_lj e_j(k-l)]

    Terms are chosen per output by forward regression with orthogonal least
    squares and the error-reduction ratio (FROLS, Billings 2013, ch. 3): the
    candidate that explains the largest share of the remaining output energy is
    added until the information criterion ``criterion`` stops decreasing (or
    ``n_terms`` terms). With ``elag > 0`` a moving-average noise model of that
    order is estimated by extended least squares (NARMAX); it enters the
    one-step prediction only. With ``refine=True`` the coefficients of the
    selected terms are then re-estimated on the *simulation* error (free run of
    every training record from its measured first outputs) by
    :func:`scipy.optimize.least_squares` with the exact Jacobian from the
    sensitivity recursion, which usually gives a much better free run than the
    one-step fit.

    Parameters
    ----------
    ylag : int or list of int, default 2
        Output lags: ``n`` means lags ``1..n``; a list gives them explicitly
        (each >= 1).
    ulag : int or list of int, default 2
        Input lags: ``n`` means lags ``1..n``; a list gives them explicitly
        (lag 0, a direct feedthrough of ``u(k)``, allowed).
    degree : int, default 2
        Largest total degree of a monomial term.
    intercept : bool, default True
        Include the constant term in the library.
    n_terms : int, optional
        Number of process terms per output. Default: chosen by ``criterion``.
    criterion : {"bic", "aic", "aicc"}, default "bic"
        Information criterion on the one-step residual variance that chooses
        the number of terms along the FROLS order (when ``n_terms`` is None).
    max_terms : int, default 40
        Largest number of terms FROLS considers per output.
    elag : int, default 0
        Order of the moving-average noise model (0: NARX; > 0: NARMAX by
        extended least squares).
    refine : bool, default True
        Re-estimate the selected coefficients on the free-run simulation error
        (kept only if it lowers that error; skipped when the least-squares
        model already diverges on a training record).
    max_nfev : int, default 30
        Largest number of residual evaluations (free runs of the training
        records) of the refinement.
    divergence_factor : float, default 100.0
        A free run is declared divergent when an output leaves the training
        output mean by more than ``divergence_factor`` times the training
        output's peak-to-peak range.

    Attributes
    ----------
    n_inputs_, n_outputs_ : int
    max_lag_ : int
        Largest lag (rows of past context a prediction uses).
    regressors_ : list of str
        Names of the lagged variables, e.g. ``"y1(k-1)"``, ``"u1(k-2)"``.
    terms_ : ndarray of int, shape (n_terms, degree)
        Selected monomials (union over the outputs) as indices into
        :attr:`regressors_`, padded with -1 (all -1: the constant).
    term_names_ : list of str
    coef_ : ndarray, shape (n_terms, n_outputs)
        Coefficients (zero where an output does not use a term).
    support_ : ndarray of bool, shape (n_terms, n_outputs)
        Which terms each output uses.
    err_ : ndarray, shape (n_terms, n_outputs)
        Error-reduction ratio of each selected term (share of ``sum y^2``).
    coef_cov_ : ndarray, shape (n_outputs * n_terms, n_outputs * n_terms)
        Covariance of ``coef_.T.ravel()`` (zero outside the support): of the
        least-squares fit, or of the refinement (Gauss-Newton) when ``refine``.
    noise_coef_ : ndarray, shape (elag, n_outputs)
        Moving-average noise coefficients ``c_lj``.
    noise_var_ : ndarray, shape (n_outputs,)
        One-step residual variance on the training records.
    simulation_var_ : ndarray, shape (n_outputs,)
        Free-run residual variance on the training records (NaN if diverged).
    stable_ : bool
        Whether the free run of every training record stayed bounded.
    refined_ : bool
        Whether the simulation-error refinement was run and kept.
    n_pruned_ : int
        Terms dropped from the end of the FROLS order (with ``refine``) because
        the least-squares model with all of them diverged in simulation.
    criterion_path_ : list of ndarray
        Per output, the information criterion after 1, 2, ... FROLS terms.

    Notes
    -----
    The free run is evaluated with the input-only parts of every term
    precomputed over the whole record and the output monomials updated step by
    step, so its cost is about one microsecond per step and output monomial.

    ``predict(u, u_past, y_past)`` is the free run from given initial outputs:
    ``y_past`` (at least ``max(ylag)`` rows) are the outputs and ``u_past`` the
    inputs just before ``u``. Without ``y_past`` the model starts from rest
    (zero outputs and inputs) and runs over ``[u_past, u]``, as the other
    signal models do.

    Predictive standard deviations (``return_std=True``) include the parameter
    uncertainty (``coef_cov_``) and the residual variance: ``noise_var_`` for
    the one-step prediction (exact for the linear-in-parameters regression),
    ``simulation_var_`` for the free run, whose parameter part is sampled
    (``n_samples`` coefficient draws simulated together).

    Examples
    --------
    A second-order system with a quadratic feedback term, recovered exactly
    from noiseless data:

    >>> import numpy as np
    >>> from romkit.dynamics import NARX
    >>> rng = np.random.default_rng(0)
    >>> u = rng.uniform(-1, 1, 2000)
    >>> y = np.zeros(2000)
    >>> for k in range(2, 2000):
    ...     y[k] = 0.5 * y[k - 1] - 0.2 * y[k - 2] + 0.8 * u[k - 1] - 0.1 * y[k - 1] ** 2
    >>> model = NARX(ylag=2, ulag=2, degree=2).fit(u, y)
    >>> model.term_names_
    ['y1(k-1)', 'y1(k-2)', 'u1(k-1)', 'y1(k-1)^2']
    >>> np.round(model.coef_[:, 0], 6)
    array([ 0.5, -0.2,  0.8, -0.1])
    >>> u_new = rng.uniform(-1, 1, 500)
    >>> y_sim, y_std = model.predict(u_new, return_std=True)
    >>> y_sim.shape, y_std.shape
    ((500, 1), (500, 1))
    """

    _constraints = {
        "degree": [Interval(int, 1, 5)],
        "intercept": ["boolean"],
        "n_terms": [None, Interval(int, 1, None)],
        "criterion": [Options({"bic", "aic", "aicc"})],
        "max_terms": [Interval(int, 1, None)],
        "elag": [Interval(int, 0, None)],
        "refine": ["boolean"],
        "max_nfev": [Interval(int, 1, None)],
        "divergence_factor": [Interval(float, 1.0, None, closed="neither")],
    }

    def __init__(
        self,
        ylag=2,
        ulag=2,
        degree=2,
        intercept=True,
        n_terms=None,
        criterion="bic",
        max_terms=40,
        elag=0,
        refine=True,
        max_nfev=30,
        divergence_factor=100.0,
    ):
        self.ylag = ylag
        self.ulag = ulag
        self.degree = degree
        self.intercept = intercept
        self.n_terms = n_terms
        self.criterion = criterion
        self.max_terms = max_terms
        self.elag = elag
        self.refine = refine
        self.max_nfev = max_nfev
        self.divergence_factor = divergence_factor

    # ------------------------------------------------------------------ library
    def _check(self):
        p = validate_params(self.get_params(deep=False), self._constraints, owner="NARX")
        ylags = _lags(self.ylag, "ylag", 1)
        ulags = _lags(self.ulag, "ulag", 0)
        if ylags.size == 0 and ulags.size == 0:
            raise ValueError("`ylag` and `ulag` must not both be empty (no regressor).")
        return p, ylags, ulags

    def _variables(self):
        """(kind, lag, channel) of every lagged variable, outputs first."""
        ny, nu = self.n_outputs_, self.n_inputs_
        out = [("y", int(lag), j) for lag in self.ylags_ for j in range(ny)]
        out += [("u", int(lag), i) for lag in self.ulags_ for i in range(nu)]
        return out

    @staticmethod
    def _library(n_vars: int, degree: int, intercept: bool) -> list:
        terms = [()] if intercept else []
        for d in range(1, degree + 1):
            terms += list(itertools.combinations_with_replacement(range(n_vars), d))
        return terms

    def _term_name(self, term) -> str:
        if not term:
            return "1"
        parts = []
        for v, group in itertools.groupby(term):
            power = len(list(group))
            parts.append(self.regressors_[v] + (f"^{power}" if power > 1 else ""))
        return "*".join(parts)

    def _columns(self, term_list, uext, yext, p0, n):
        """Values of the terms for steps ``p0..p0+n-1`` of the extended records."""
        var = self._variables()
        X = np.ones((n, len(term_list)))
        for c, term in enumerate(term_list):
            for v in term:
                kind, lag, ch = var[v]
                src = yext if kind == "y" else uext
                X[:, c] *= src[p0 - lag : p0 - lag + n, ch]
        return X

    # ---------------------------------------------------------------------- fit
    def fit(self, U, Y):
        """Select the terms and estimate the coefficients from one or several records.

        Parameters
        ----------
        U : array_like, shape (n_steps, n_inputs), or a list / 3-D array of records
        Y : array_like, shape (n_steps, n_outputs), or a list / 3-D array of records
            Measured outputs; records may have different lengths.

        Returns
        -------
        self

        Warns
        -----
        DivergenceWarning
            If the fitted model's free run diverges on a training record
            (``stable_`` is then False).
        """
        p, ylags, ulags = self._check()
        Us, Ys = check_pairs(U, Y)
        self.ylags_, self.ulags_ = ylags, ulags
        self.n_inputs_, self.n_outputs_ = Us[0].shape[1], Ys[0].shape[1]
        L = int(max(ylags.max(initial=0), ulags.max(initial=0), p["elag"]))
        self.max_lag_ = L
        short = min(y.shape[0] for y in Ys)
        if short <= L:
            raise ValueError(
                f"every record needs more than the largest lag ({L}) samples; "
                f"the shortest has {short}."
            )
        var = self._variables()
        self.regressors_ = [
            f"{kind}{c + 1}(k-{lag})" if lag else f"{kind}{c + 1}(k)" for kind, lag, c in var
        ]
        library = self._library(len(var), p["degree"], p["intercept"])
        n_rows = sum(y.shape[0] - L for y in Ys)
        if n_rows * len(library) > _MAX_LIBRARY_ENTRIES:
            raise ValueError(
                f"the term library has {len(library)} candidates for {n_rows} regression rows "
                f"({n_rows * len(library):.3g} entries > {_MAX_LIBRARY_ENTRIES:.3g}); "
                "reduce `ylag`, `ulag` or `degree`."
            )
        if n_rows < 2:
            raise ValueError(f"the records give {n_rows} regression row(s); need at least 2.")
        X = np.vstack([self._columns(library, u, y, L, y.shape[0] - L) for u, y in zip(Us, Ys)])
        T = np.vstack([y[L:] for y in Ys])
        Ycat = np.vstack(Ys)
        self.y_mean_ = Ycat.mean(axis=0)
        self.y_range_ = np.maximum(np.ptp(Ycat, axis=0), 1e-300)

        n_out = self.n_outputs_
        selected, errs, self.criterion_path_ = [], [], []
        for j in range(n_out):
            sel, err, path = _frols(X, T[:, j], p["max_terms"], p["n_terms"], p["criterion"])
            selected.append(sel)
            errs.append(err)
            self.criterion_path_.append(path)
        union = sorted(
            set(itertools.chain.from_iterable(selected)), key=lambda c: (len(library[c]), c)
        )
        terms = [library[c] for c in union]
        pos = {c: i for i, c in enumerate(union)}
        self.support_ = np.zeros((len(union), n_out), dtype=bool)
        self.err_ = np.zeros((len(union), n_out))
        for j in range(n_out):
            for c, e in zip(selected[j], errs[j]):
                self.support_[pos[c], j] = True
                self.err_[pos[c], j] = e
        width = max(p["degree"], 1)
        self.terms_ = np.full((len(terms), width), -1, dtype=int)
        for i, t in enumerate(terms):
            self.terms_[i, : len(t)] = t
        self.term_names_ = [self._term_name(t) for t in terms]
        Xs = X[:, union]
        lengths = [y.shape[0] - L for y in Ys]
        self._fit_least_squares(Xs, T, p["elag"], lengths)
        self.refined_, self.refine_cost_, self.n_pruned_ = False, None, 0
        if p["refine"]:
            if not self._runs_bounded(Us, Ys):
                order = [[pos[c] for c in sel] for sel in selected]
                self._stable_prefix(order, Us, Ys, Xs, T, p["elag"], lengths)
            self._refine(Us, Ys, p["max_nfev"])
            if self.refined_:  # one-step residual variance of the refined coefficients
                self._one_step_variance(Xs, T, lengths)
        self._compact()
        self._training_free_run(Us, Ys)
        return self

    def _compact(self):
        """Drop the terms no output uses any more (after a stable-prefix cut)."""
        keep = np.flatnonzero(self.support_.any(axis=1))
        n_terms, n_out = self.coef_.shape
        if keep.size == n_terms:
            return
        g = np.concatenate([j * n_terms + keep for j in range(n_out)])
        self.coef_cov_ = self.coef_cov_[np.ix_(g, g)]
        self.coef_, self.support_, self.err_ = (
            a[keep] for a in (self.coef_, self.support_, self.err_)
        )
        self.terms_ = self.terms_[keep]
        self.term_names_ = [self.term_names_[i] for i in keep]

    def _runs_bounded(self, Us, Ys):
        with np.errstate(over="ignore", invalid="ignore"):
            return all(
                self._simulate(u, uh, yh)[1] == u.shape[0]
                for u, uh, yh, _ in self._training_runs(Us, Ys)
            )

    def _stable_prefix(self, order, Us, Ys, Xs, T, elag, lengths):
        """Shorten the FROLS order until the least-squares free run stays bounded.

        A one-step fit with many terms can be unstable in simulation; the
        refinement then starts from the longest prefix of the FROLS order (the
        same fraction of every output's terms) whose free run is bounded on
        every training record. ``n_pruned_`` records how many terms were
        dropped; nothing changes if no prefix is stable.
        """
        full = self.support_.copy()
        n_max = max(len(o) for o in order)
        for k in range(n_max - 1, 0, -max(1, n_max // 10)):
            frac = k / n_max
            self.support_ = np.zeros_like(full)
            for j, o in enumerate(order):
                self.support_[o[: max(1, int(np.ceil(frac * len(o))))], j] = True
            self._fit_least_squares(Xs, T, elag, lengths)
            if self._runs_bounded(Us, Ys):
                self.n_pruned_ = int(full.sum() - self.support_.sum())
                return
        self.support_ = full
        self._fit_least_squares(Xs, T, elag, lengths)

    def _one_step_variance(self, Xs, T, lengths):
        bounds = np.cumsum([0, *lengths])
        for j in range(T.shape[1]):
            r = T[:, j] - Xs @ self.coef_[:, j]
            c = self.noise_coef_[:, j]
            if c.size:
                r = np.concatenate(
                    [
                        signal.lfilter([1.0], np.r_[1.0, c], r[a:b])
                        for a, b in zip(bounds[:-1], bounds[1:])
                    ]
                )
            dof = max(T.shape[0] - int(self.support_[:, j].sum()) - c.size, 1)
            self.noise_var_[j] = float(r @ r) / dof

    def _fit_least_squares(self, Xs, T, elag, lengths):
        """Per-output least squares (extended least squares with a noise model)."""
        n_terms, n_out = Xs.shape[1], T.shape[1]
        self.coef_ = np.zeros((n_terms, n_out))
        self.noise_coef_ = np.zeros((elag, n_out))
        self.noise_var_ = np.zeros(n_out)
        cov = np.zeros((n_out * n_terms, n_out * n_terms))
        bounds = np.cumsum([0, *lengths])
        for j in range(n_out):
            idx = np.flatnonzero(self.support_[:, j])
            A = Xs[:, idx]
            theta, Cinv = _lstsq(A, T[:, j])
            c = np.zeros(elag)
            for _ in range(8 if elag else 0):  # extended least squares
                e = T[:, j] - A @ theta
                e = np.concatenate(
                    [
                        signal.lfilter([1.0], np.r_[1.0, c], e[a:b])
                        for a, b in zip(bounds[:-1], bounds[1:])
                    ]
                )
                E = np.zeros((T.shape[0], elag))
                for a, b in zip(bounds[:-1], bounds[1:]):
                    for lag in range(1, elag + 1):
                        E[a + lag : b, lag - 1] = e[a : b - lag]
                full, Cinv = _lstsq(np.hstack([A, E]), T[:, j])
                theta, c = full[: idx.size], full[idx.size :]
                Cinv = Cinv[: idx.size, : idx.size]
            r = T[:, j] - A @ theta
            if elag:
                r = np.concatenate(
                    [
                        signal.lfilter([1.0], np.r_[1.0, c], r[a:b])
                        for a, b in zip(bounds[:-1], bounds[1:])
                    ]
                )
            s2 = float(r @ r) / max(T.shape[0] - idx.size - elag, 1)
            self.coef_[idx, j] = theta
            self.noise_coef_[:, j] = c
            self.noise_var_[j] = s2
            g = j * n_terms + idx
            cov[np.ix_(g, g)] = s2 * Cinv
        self.coef_cov_ = cov

    # ------------------------------------------------------------- simulation
    def _plan(self):
        """Split every term into its output monomial and its input part.

        Returns ``(chain, mono_of_term, u_parts, n_mono)``: monomial 0 is the
        constant, monomial ``m`` of ``chain`` entry ``(m, parent, zi)`` is
        ``mono[parent] * z[zi]`` (the monomials are closed under prefixes, so
        each costs one multiplication per step), with ``z[(lag - 1) * n_out +
        j] = y_j(k - lag)`` the output window.
        """
        n_y = self.ylags_.size * self.n_outputs_
        var = self._variables()

        def zi(v):
            return (var[v][1] - 1) * self.n_outputs_ + var[v][2]

        index = {(): 0}
        chain, mono_of_term, u_parts = [], [], []
        for row in self.terms_:
            t = [int(v) for v in row if v >= 0]
            ym = tuple(sorted(zi(v) for v in t if v < n_y))
            for d in range(1, len(ym) + 1):
                if ym[:d] not in index:
                    index[ym[:d]] = len(index)
                    chain.append((index[ym[:d]], index[ym[: d - 1]], ym[d - 1]))
            mono_of_term.append(index[ym])
            u_parts.append(tuple(v for v in t if v >= n_y))
        return chain, np.asarray(mono_of_term, dtype=int), u_parts, len(index)

    def _input_parts(self, u_parts, uext, p0, n):
        var = self._variables()
        Pu = np.ones((n, len(u_parts)))
        for c, part in enumerate(u_parts):
            for v in part:
                _, lag, ch = var[v]
                Pu[:, c] *= uext[p0 - lag : p0 - lag + n, ch]
        return Pu

    def _bounds(self):
        half = self.divergence_factor * self.y_range_
        return self.y_mean_ - half, self.y_mean_ + half

    def _simulate(self, u, u_hist, y_hist, coef=None):
        """Free run over ``u`` from histories; returns ``(y, n_ok)``.

        ``coef`` ``(n_terms, n_out)`` (default ``coef_``) or ``(n_samples,
        n_terms, n_out)`` for a batch of coefficient draws (then ``y`` is
        ``(n, n_out, n_samples)``). ``n_ok`` is the number of steps before the
        output left the divergence bounds (``n`` if it never did; for a batch,
        a boolean ``(n_samples,)`` mask of the draws that stayed bounded).
        """
        coef = self.coef_ if coef is None else coef
        n, n_out = u.shape[0], self.n_outputs_
        Lu = int(self.ulags_.max(initial=0))
        Ly = int(self.ylags_.max(initial=0))
        uext = np.vstack([u_hist, u])  # u_hist has exactly Lu rows
        chain, mono_of_term, u_parts, n_mono = self._plan()
        Pu = self._input_parts(u_parts, uext, Lu, n)
        onehot = np.zeros((len(mono_of_term), n_mono))
        onehot[np.arange(len(mono_of_term)), mono_of_term] = 1.0
        lo, hi = self._bounds()
        z0 = np.asarray(y_hist[::-1][:Ly], dtype=float).reshape(-1)  # (lag-1)*n_out + j
        if coef.ndim == 2:
            # G[k, j, m] = sum over the terms of monomial m of coef * input part
            G = np.einsum("kt,tj,tm->kjm", Pu, coef, onehot, optimize=True)
            return _run_scalar(G, chain, z0.tolist(), lo.tolist(), hi.tolist())
        return _run_batch(Pu, coef, onehot, chain, z0, n_out, lo, hi)

    def _histories(self, u_past, y_past, n_ch_u):
        Lu = int(self.ulags_.max(initial=0))
        Ly = int(self.ylags_.max(initial=0))
        return _last_rows(u_past, Lu, n_ch_u), _last_rows(y_past, Ly, self.n_outputs_)

    def _free_run(self, u, u_past, y_past):
        """Free run of one validated signal with its context: ``(u_run, u_hist, y_hist, drop)``."""
        Ly = int(self.ylags_.max(initial=0))
        if y_past is None:
            full = u if u_past is None else np.vstack([u_past, u])
            drop = 0 if u_past is None else u_past.shape[0]
            u_hist, y_hist = self._histories(None, None, self.n_inputs_)
            return full, u_hist, y_hist, drop
        if y_past.shape[0] < Ly:
            raise ValueError(
                f"`y_past` must have at least {Ly} rows (the largest output lag); "
                f"got {y_past.shape[0]}."
            )
        u_hist, y_hist = self._histories(u_past, y_past, self.n_inputs_)
        return u, u_hist, y_hist, 0

    def _predict_one(self, u, u_past=None, **options):
        """Free run of one signal from rest (the :class:`SignalModel` hook; see :meth:`predict`)."""
        return self._predict_signals(u, u_past)

    def _predict_signals(
        self, u, u_past=None, y_past=None, return_std=False, n_samples=100, random_state=0
    ):
        check_is_fitted(self)
        sigs, form = as_signal_list(u, "u", self.n_inputs_)
        upasts = _past_list(u_past, len(sigs), self.n_inputs_)
        ypasts = _past_list(y_past, len(sigs), self.n_outputs_, "y_past")
        if return_std:
            rule = Interval(int, 2, None, integral_floats=True)
            n_samples = check_scalar(n_samples, "n_samples", rule, owner="NARX.predict")
            draws = self._draw_coefficients(n_samples, check_random_state(random_state))
        means, stds = [], []
        for i, (s, up, yp) in enumerate(zip(sigs, upasts, ypasts)):
            full, u_hist, y_hist, drop = self._free_run(s, up, yp)
            with np.errstate(over="ignore", invalid="ignore"):
                y, n_ok = self._simulate(full, u_hist, y_hist)
            if n_ok < full.shape[0]:
                where = f" of signal {i}" if len(sigs) > 1 else ""
                raise SimulationDivergedError(
                    f"the NARX free run{where} diverged at step {n_ok - drop} (output outside "
                    f"the training mean +- {self.divergence_factor:g} x its range): the model "
                    "is unstable for this input. Try refine=True, a lower `degree`, fewer "
                    "terms, or inputs within the training range."
                )
            means.append(y[drop:])
            if return_std:
                with np.errstate(over="ignore", invalid="ignore"):
                    yb, ok = self._simulate(full, u_hist, y_hist, coef=draws)
                if not ok.any():
                    raise SimulationDivergedError(
                        "every coefficient draw of the NARX free run diverged: the "
                        "predictive spread is undefined (the fit is too uncertain)."
                    )
                if ok.mean() < 0.95:
                    warnings.warn(
                        f"{int((~ok).sum())} of {ok.size} coefficient draws of the free run "
                        "diverged and were left out of the predictive std.",
                        DivergenceWarning,
                        stacklevel=3,
                    )
                var = np.var(yb[..., ok], axis=-1, ddof=1)
                sim = np.where(np.isfinite(self.simulation_var_), self.simulation_var_, 0.0)
                stds.append(np.sqrt(var[drop:] + sim))
        if return_std:
            return pack_output(means, form), pack_output(stds, form)
        return pack_output(means, form)

    def predict(self, u, u_past=None, y_past=None, return_std=False, n_samples=100, random_state=0):
        """Free-run simulation for one input signal or a list / 3-D array of them.

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays
        u_past : array_like, shape (n_past, n_inputs), or a list, optional
            Inputs applied before ``u``.
        y_past : array_like, shape (n_past, n_outputs), or a list, optional
            Outputs before ``u`` (at least ``max(ylag)`` rows): the initial
            condition of the free run. Default: the model starts from rest
            (zero outputs and inputs) before ``[u_past, u]``.
        return_std : bool, default False
            Also return the predictive standard deviation.
        n_samples : int, default 100
            Coefficient draws from ``N(coef_, coef_cov_)`` simulated for the std.
        random_state : int, Generator or None, default 0
            Seed of the draws.

        Returns
        -------
        y : ndarray, shape (n_steps, n_outputs), or a list of them
        y_std : same form, only with ``return_std=True``
            Square root of the variance of the draws' free runs plus
            ``simulation_var_``.

        Raises
        ------
        SimulationDivergedError
            If the free run leaves the divergence bounds (see
            ``divergence_factor``).
        """
        return self._predict_signals(u, u_past, y_past, return_std, n_samples, random_state)

    def _draw_coefficients(self, n_samples, rng):
        n_terms, n_out = self.coef_.shape
        mean = self.coef_.T.ravel()
        w, V = np.linalg.eigh(0.5 * (self.coef_cov_ + self.coef_cov_.T))
        L = V * np.sqrt(np.clip(w, 0.0, None))
        z = rng.standard_normal((n_samples, mean.size))
        draws = mean + z @ L.T
        return draws.reshape(n_samples, n_out, n_terms).transpose(0, 2, 1)

    def predict_one_step(self, u, y, u_past=None, y_past=None, return_std=False):
        """One-step-ahead prediction from measured outputs.

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays
        y : array_like, shape (n_steps, n_outputs), or a list (the measured outputs)
        u_past, y_past : optional context before the record (default zero)
        return_std : bool, default False
            Also return the predictive standard deviation
            ``sqrt(phi^T Cov phi + noise_var_)`` (exact for the regression).

        Returns
        -------
        y_hat : ndarray, shape (n_steps, n_outputs), or a list of them
            ``y_hat(k)`` from ``y(k - l)``, ``u(k - l)`` (and, with ``elag``, the
            one-step residuals' moving-average term).
        y_std : same form, only with ``return_std=True``
        """
        check_is_fitted(self)
        sigs, form = as_signal_list(u, "u", self.n_inputs_)
        ys, _ = as_signal_list(y, "y", self.n_outputs_)
        if len(ys) != len(sigs):
            raise ValueError(
                f"`y` must hold one record per signal of `u` ({len(sigs)}); got {len(ys)}."
            )
        upasts = _past_list(u_past, len(sigs), self.n_inputs_)
        ypasts = _past_list(y_past, len(sigs), self.n_outputs_, "y_past")
        terms = [tuple(int(v) for v in row if v >= 0) for row in self.terms_]
        n_terms, n_out = self.coef_.shape
        means, stds = [], []
        for i, (s, yy, up, yp) in enumerate(zip(sigs, ys, upasts, ypasts)):
            if yy.shape[0] != s.shape[0]:
                raise ValueError(
                    f"`y[{i}]` must have the same number of steps as `u[{i}]` "
                    f"({s.shape[0]}); got {yy.shape[0]}."
                )
            L = self.max_lag_
            uext = np.vstack([_last_rows(up, L, self.n_inputs_), s])
            yext = np.vstack([_last_rows(yp, L, n_out), yy])
            X = self._columns(terms, uext, yext, L, s.shape[0])
            yhat = X @ self.coef_
            if self.noise_coef_.shape[0]:
                c = self.noise_coef_
                for j in range(n_out):
                    e = signal.lfilter([1.0], np.r_[1.0, c[:, j]], yy[:, j] - yhat[:, j])
                    yhat[:, j] += yy[:, j] - yhat[:, j] - e
            means.append(yhat)
            if return_std:
                var = np.empty_like(yhat)
                for j in range(n_out):
                    blk = slice(j * n_terms, (j + 1) * n_terms)
                    C = self.coef_cov_[blk, blk]
                    var[:, j] = np.einsum("ka,ab,kb->k", X, C, X) + self.noise_var_[j]
                stds.append(np.sqrt(var))
        if return_std:
            return pack_output(means, form), pack_output(stds, form)
        return pack_output(means, form)

    # ----------------------------------------------------------------- scores
    def score(self, U, Y, u_past=None, y_past=None):
        """R^2 of the free-run prediction (scikit-learn convention).

        Parameters
        ----------
        U, Y : signals or lists of signals (as for ``fit``)
        u_past, y_past : optional context per signal (see :meth:`predict`)

        Returns
        -------
        float
        """
        return _r2(*self._pairs_and_predictions(U, Y, u_past, y_past=y_past))

    def rmse(self, U, Y, skip=0, u_past=None, y_past=None):
        """Root mean square free-run simulation error.

        Parameters
        ----------
        U, Y : signals or lists of signals
        skip : int, default 0
            Samples at the start of every record left out.
        u_past, y_past : optional context per signal (see :meth:`predict`)

        Returns
        -------
        float
        """
        skip = _check_skip(skip)
        return _rmse(*self._pairs_and_predictions(U, Y, u_past, y_past=y_past), skip)

    # ------------------------------------------------------------- refinement
    def _training_runs(self, Us, Ys):
        """(u_run, u_hist, y_hist, y_target) of every training record, started from data."""
        L = self.max_lag_
        runs = []
        for u, y in zip(Us, Ys):
            u_hist, y_hist = self._histories(u[:L], y[:L], self.n_inputs_)
            runs.append((u[L:], u_hist, y_hist, y[L:]))
        return runs

    def _training_free_run(self, Us, Ys):
        res, ok = [], True
        with np.errstate(over="ignore", invalid="ignore"):
            for u, uh, yh, yt in self._training_runs(Us, Ys):
                y, n_ok = self._simulate(u, uh, yh)
                ok &= n_ok == u.shape[0]
                res.append(y[:n_ok] - yt[:n_ok])
        self.stable_ = bool(ok)
        if ok:
            r = np.vstack(res)
            self.simulation_var_ = np.mean(r**2, axis=0)
        else:
            self.simulation_var_ = np.full(self.n_outputs_, np.nan)
            warnings.warn(
                "the fitted NARX model's free run diverges on its training records "
                "(stable_ = False); its free-run predictions will raise "
                "SimulationDivergedError. Try refine=True, a lower `degree` or fewer terms.",
                DivergenceWarning,
                stacklevel=3,
            )

    def _sensitivities(self, u, u_hist, y_hist, y):
        """Jacobian ``d y_sim / d theta`` ``(n, n_out, P)`` of a free run ``y`` ``(n, n_out)``."""
        n, n_out = y.shape
        Ly = int(self.ylags_.max(initial=0))
        Lu = int(self.ulags_.max(initial=0))
        L = self.max_lag_
        uext = np.vstack([np.zeros((L - Lu, self.n_inputs_)), u_hist, u])
        yext = np.vstack([np.zeros((L - Ly, n_out)), y_hist, y])
        terms = [tuple(int(v) for v in row if v >= 0) for row in self.terms_]
        Phi = self._columns(terms, uext, yext, L, n)  # (n, n_terms)
        var = self._variables()
        n_y = self.ylags_.size * n_out
        # A[k, j, z]: d y_j(k) / d z(k), z = (lag - 1) * n_out + i
        A = np.zeros((n, n_out, Ly * n_out))
        for t, term in enumerate(terms):
            for pos, v in enumerate(term):
                if v >= n_y:
                    continue
                rest = term[:pos] + term[pos + 1 :]
                d = self._columns([rest], uext, yext, L, n)[:, 0]
                zi = (var[v][1] - 1) * n_out + var[v][2]
                A[:, :, zi] += d[:, None] * self.coef_[t][None, :]
        supp = [np.flatnonzero(self.support_[:, j]) for j in range(n_out)]
        P = sum(s.size for s in supp)
        S = np.zeros((n + Ly, n_out, P))
        off = 0
        for j in range(n_out):
            S[Ly:, j, off : off + supp[j].size] = Phi[:, supp[j]]
            off += supp[j].size
        if Ly:
            for k in range(n):
                win = S[k : k + Ly][::-1].reshape(Ly * n_out, P)
                S[Ly + k] += A[k] @ win
        return S[Ly:]

    def _refine(self, Us, Ys, max_nfev):
        runs = self._training_runs(Us, Ys)
        n_out = self.n_outputs_
        supp = [np.flatnonzero(self.support_[:, j]) for j in range(n_out)]
        scale = self.y_range_
        lo, hi = self._bounds()
        cache = {}

        def unpack(theta):
            coef = np.zeros_like(self.coef_)
            off = 0
            for j in range(n_out):
                coef[supp[j], j] = theta[off : off + supp[j].size]
                off += supp[j].size
            return coef

        def simulate(theta):
            key = theta.tobytes()
            if key not in cache:
                cache.clear()
                self.coef_ = unpack(theta)
                out = []
                with np.errstate(over="ignore", invalid="ignore"):
                    for u, uh, yh, _ in runs:
                        y, n_ok = self._simulate(u, uh, yh)
                        y[n_ok:] = hi  # a diverged run: a large, finite residual
                        out.append((y, n_ok))
                cache[key] = out
            return cache[key]

        def fun(theta):
            sims = simulate(theta)
            return np.concatenate([((y - r[3]) / scale).ravel() for (y, _), r in zip(sims, runs)])

        def jac(theta):
            sims = simulate(theta)
            blocks = []
            for (y, n_ok), (u, uh, yh, _) in zip(sims, runs):
                S = np.zeros((y.shape[0], n_out, n_par))
                with np.errstate(over="ignore", invalid="ignore"):
                    S[:n_ok] = self._sensitivities(u[:n_ok], uh, yh, y[:n_ok])
                S[~np.isfinite(S)] = 0.0
                blocks.append((S / scale[None, :, None]).reshape(-1, n_par))
            return np.vstack(blocks)

        theta0 = np.concatenate([self.coef_[supp[j], j] for j in range(n_out)])
        n_par = theta0.size
        coef_ls = self.coef_.copy()
        cost0 = 0.5 * float(np.sum(fun(theta0) ** 2))
        if any(n_ok < y.shape[0] for y, n_ok in simulate(theta0)):
            self.coef_ = coef_ls  # no refinement from a start that diverges (warned below)
            return
        sol = optimize.least_squares(
            fun, theta0, jac=jac, method="trf", x_scale="jac", max_nfev=max_nfev
        )
        if not np.isfinite(sol.cost) or sol.cost >= cost0:
            self.coef_ = coef_ls
            return
        self.coef_ = unpack(sol.x)
        r = sol.fun
        s2 = float(r @ r) / max(r.size - sol.x.size, 1)
        d = np.linalg.norm(sol.jac, axis=0)
        d = np.where(d > 0, d, 1.0)
        Js = sol.jac / d  # column scaling: the coefficients span many decades
        Cs = s2 * linalg.pinvh(Js.T @ Js) / np.outer(d, d)
        n_terms = self.coef_.shape[0]
        g = np.concatenate([j * n_terms + supp[j] for j in range(n_out)])
        cov = np.zeros_like(self.coef_cov_)
        cov[np.ix_(g, g)] = Cs
        self.coef_cov_ = cov
        self.refined_ = True
        self.refine_cost_ = (cost0, float(sol.cost))


# ---------------------------------------------------------------------- kernels
def _lstsq(A, b):
    """Least squares with column scaling; returns ``(theta, (A^T A)^-1)``."""
    norms = np.linalg.norm(A, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    As = A / norms
    Q, R = np.linalg.qr(As)
    theta_s = linalg.solve_triangular(R, Q.T @ b) if R.size else np.zeros(0)
    Rinv = linalg.solve_triangular(R, np.eye(R.shape[0])) if R.size else np.zeros((0, 0))
    Cs = Rinv @ Rinv.T
    return theta_s / norms, Cs / np.outer(norms, norms)


def _frols(X, y, max_terms, n_terms, criterion):
    """Forward orthogonal least squares with the error-reduction ratio.

    Returns the selected columns (in FROLS order), their ERR and the
    information-criterion path. Orthogonalization is implicit: the projection
    of every candidate on the newest orthonormal vector is ``X^T q`` (the
    earlier ones are orthogonal to ``q``), so ``X`` is never copied.
    """
    N, C = X.shape
    yy = float(y @ y)
    if yy == 0.0:
        raise ValueError("an output is identically zero: nothing to identify.")
    ww = np.einsum("ij,ij->j", X, X)
    ww0 = ww.copy()
    wy = X.T @ y
    active = ww0 > 0
    k_max = min(max_terms if n_terms is None else n_terms, C, N - 1)
    Q = np.zeros((N, k_max))
    sel, err, sse = [], [], []
    resid = yy
    for _ in range(k_max):
        ok = active & (ww > 1e-9 * ww0)
        if not ok.any():
            break
        score = np.where(ok, wy**2 / np.where(ok, ww, 1.0), -1.0)
        s = int(np.argmax(score))
        Qk = Q[:, : len(sel)]
        w = X[:, s] - Qk @ (Qk.T @ X[:, s])
        w -= Qk @ (Qk.T @ w)  # second pass: orthogonal to rounding
        nw = float(np.linalg.norm(w))
        if nw <= 1e-7 * np.sqrt(ww0[s]):
            active[s] = False
            continue
        q = w / nw
        g = float(q @ y)
        sel.append(s)
        err.append(g * g / yy)
        resid -= g * g
        sse.append(max(resid, 0.0))
        active[s] = False
        r = X.T @ q
        ww -= r**2
        wy -= r * g
        Q[:, len(sel) - 1] = q
        if resid <= _SSE_FLOOR * yy:
            break
    if not sel:
        raise ValueError("no library term correlates with an output: nothing to identify.")
    path = np.array([_criterion(v, i + 1, N, yy, criterion) for i, v in enumerate(sse)])
    if n_terms is not None:
        return sel, err, path
    keep = int(np.argmin(path)) + 1
    sel, err = _prune(X, y, sel[:keep], err[:keep], criterion)
    return sel, err, path


def _criterion(sse, k, N, yy, criterion):
    s2 = max(sse, _SSE_FLOOR * yy) / N
    pen = {"aic": 2.0 * k, "bic": k * np.log(N)}.get(criterion)
    if pen is None:  # aicc
        pen = 2.0 * k + 2.0 * k * (k + 1) / max(N - k - 1, 1)
    return N * np.log(s2) + pen


def _prune(X, y, sel, err, criterion):
    """Backward elimination after the forward pass: drop a term while that lowers the criterion.

    The forward pass can take a proxy term early (a lag correlated with the
    true regressor) that the later terms make redundant; removing the term with
    the smallest increase of the residual ``theta_i^2 / [(A^T A)^-1]_ii``
    while the criterion decreases removes it.
    """
    N, yy = X.shape[0], float(y @ y)
    sel, err = list(sel), list(err)
    while len(sel) > 1:
        A = X[:, sel]
        theta, Cinv = _lstsq(A, y)
        r = y - A @ theta
        sse = float(r @ r)
        delta = theta**2 / np.maximum(np.diag(Cinv), 1e-300)
        i = int(np.argmin(delta))
        k = len(sel)
        if _criterion(sse + delta[i], k - 1, N, yy, criterion) >= _criterion(
            sse, k, N, yy, criterion
        ):
            break
        del sel[i], err[i]
    # error-reduction ratios of the kept terms, orthogonalized in the kept order
    Q = np.linalg.qr(X[:, sel])[0]
    return sel, list((Q.T @ y) ** 2 / yy)


def _run_scalar(G, chain, z, lo, hi):
    """Free run with Python floats (fast for one trajectory): ``(y, n_ok)``.

    ``G[k, j, m]`` is the coefficient of output monomial ``m`` in output ``j``
    at step ``k`` (input parts included); ``z`` the initial output window.
    """
    n, n_out, nm = G.shape
    width = len(z)
    mv = [1.0] * nm
    out = []
    if n_out == 1:
        Gl = G[:, 0, :].tolist()
        lo0, hi0 = lo[0], hi[0]
        for k in range(n):
            for m, par, i in chain:
                mv[m] = mv[par] * z[i]
            v = sum(map(mul, Gl[k], mv))
            if not lo0 < v < hi0:
                break
            out.append(v)
            if width:
                z.insert(0, v)
                z.pop()
        k = len(out)
        y = np.full((n, 1), np.nan)
        y[:k, 0] = out
        return y, k
    Gl = G.tolist()
    rng = range(n_out)
    for k in range(n):
        for m, par, i in chain:
            mv[m] = mv[par] * z[i]
        Gk = Gl[k]
        ynew = [sum(map(mul, Gk[j], mv)) for j in rng]
        if not all(lo[j] < ynew[j] < hi[j] for j in rng):
            break
        out.append(ynew)
        if width:
            z = ynew + z[: width - n_out]
    k = len(out)
    y = np.full((n, n_out), np.nan)
    if k:
        y[:k] = out
    return y, k


def _run_batch(Pu, coef, onehot, chain, z0, n_out, lo, hi, chunk=2048):
    """Free run of ``S`` coefficient draws at once: ``(y (n, n_out, S), ok (S,))``."""
    n = Pu.shape[0]
    S = coef.shape[0]
    out = np.zeros((n, n_out, S))
    z = np.repeat(z0[:, None], S, axis=1)  # (width, S)
    width = z.shape[0]
    ok = np.ones(S, dtype=bool)
    mv = np.ones((onehot.shape[1], S))
    lo_, hi_ = lo[:, None], hi[:, None]
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        G = np.einsum("kt,stj,tm->kjms", Pu[a:b], coef, onehot, optimize=True)
        for k in range(a, b):
            for m, par, i in chain:
                np.multiply(mv[par], z[i], out=mv[m])
            ynew = (G[k - a] * mv).sum(axis=1)
            bad = ~((ynew > lo_) & (ynew < hi_)).all(axis=0)
            if bad.any():
                ok &= ~bad
                ynew[:, bad] = 0.0  # a diverged draw is dropped; keep the others finite
            out[k] = ynew
            if width:
                z = np.vstack([ynew, z[: width - n_out]])
    return out, ok

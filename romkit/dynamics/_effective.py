"""Effective dynamics: Volterra kernels by least squares per frequency bin (Eq. 2.10-2.19)."""

from __future__ import annotations

import numpy as np
from scipy import fft as sfft
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from ._signals import (
    as_signal,
    as_signal_list,
    check_pairs,
    check_reference,
    lti_response,
    pack_output,
    quadratic_factors,
    quadratic_response,
    resolve_dt,
    steady_output,
)

_CHUNK_BYTES = 48 * 2**20
_RCOND = 1e-12  # eigenvalue cut-off (relative) of the minimum-norm per-bin solution


def _is_int(value) -> bool:
    """Tell whether ``value`` is an integer-valued real number (``3``, ``3.0``), not a bool."""
    if isinstance(value, bool | np.bool_):
        return False
    try:
        return bool(np.isfinite(value)) and int(value) == value
    except (TypeError, ValueError):
        return False


class EffectiveDynamics(BaseEstimator):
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
      over lags: regressing on padded increments instead would hold the input
      at its last value over the padding, and a step response, which does not
      decay, would then wrap around the circular grid (a circular, not a
      linear, convolution). The two regressions have the same least-squares
      fit (one is a per-bin rescaling of the other) except at zero frequency,
      where increments of a record that returns to its start carry nothing;
    * Fig. 2.2 processing: every signal is extended to ``P = 2 n`` samples,
      the input by zeros (so frequency products are linear, not circular,
      convolutions); the output by its time-reversed copy ``y[::-1]``
      (``tail="mirror"``, continuous at both joins) or by zeros
      (``tail="zero"``, exact when every maneuver ends at rest and its output
      has decayed inside the record);
    * ``steady_model`` (EDC / EDVC): the zero-frequency component of the
      prediction is replaced by the mean steady-state output along the input.

    The per-bin systems are solved batched over bins: normal equations with a
    batched solve when there are at least as many maneuvers as unknowns, or
    the dual (kernel ridge) form ``c = A^H (A A^H + lambda I)^-1 y`` when there
    are fewer (``ridge > 0`` required), whose Gram matrices are obtained for all
    bins at once by FFT convolution.

    Parameters
    ----------
    order : {1, 2}, default 1
    kernel : {"impulse", "step"}, default "impulse"
    ridge : float, default 0.0
        Tikhonov regularization, relative: ``lambda_k = ridge * trace / O``
        over the penalized columns of bin ``k``. With ``order=2`` only the
        second-order coefficients are penalized (a large ridge tends to ED, not
        to zero); with ``order=1`` the first-order ones. Required (``> 0``) when
        there are fewer maneuvers than unknowns per bin.
    steady_model : fitted regressor with ``predict`` or callable, optional
        Nonlinear steady state ``u (n_steps, n_inputs) -> y_ss``; enables the
        EDC / EDVC zero-frequency correction.
    n_freq : int, optional
        Band of the second-order kernel: ``H2[m, l]`` is identified only where
        both signed bin indices satisfy ``|m|, |l| <= n_freq`` (bins of the
        padded grid, spacing ``1 / (P dt)``) and is zero elsewhere; the
        first-order kernel always covers every bin. Reduces the unknowns per
        bin (hence the maneuvers needed). Default: no band limit.
    memory : int, optional
        Lags kept on each side of the time-domain kernels used by
        :meth:`predict`: lags ``-(memory - 1) ... memory - 1`` (default ``n``:
        every lag that acts on a record of ``n`` samples, so :meth:`predict`
        equals :meth:`predict_frequency` on such records).
    tail : {"mirror", "zero", "fit"}, default "mirror"
        Output extension of Fig. 2.2 (see above). ``"fit"`` starts from the
        zero tail and replaces it, ``n_iter - 1`` times, by the model's own
        ringdown after the input stops (iterative imputation of the unobserved
        samples; each pass lowers the least-squares misfit on the observed
        samples), which removes the bias of a guessed tail for records that do
        not end at rest.
    n_iter : int, default 50
        Passes of ``tail="fit"`` (stops early when the tail no longer changes;
        convergence is linear, see :attr:`tail_change_`).
    warmup : int, default 0
        With ``tail="fit"``: the first ``warmup`` samples of every maneuver are
        also treated as unobserved and imputed (for segments cut from a long
        record, whose start depends on inputs before the segment).
    input_ref : array_like of shape (n_inputs,), optional
        Reference input subtracted before identification (default zero).
    dt : float or array_like, default 1.0
        Time step (only for :attr:`frequencies_`).
    causal : bool, default False
        Used by :meth:`predict` only. ``False``: the identified two-sided
        kernels, so that :meth:`predict` equals :meth:`predict_frequency` on
        records of the training length. ``True``: only their causal part (lags
        ``>= 0``), a different model on every record; meant for free-run
        prediction of records much longer than the maneuvers of a causal
        system, where the negative-lag part, identified from short records
        only, mostly adds error (e.g. with ``tail="fit"`` and ``warmup``).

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
        form for either ``kernel``: the per-bin solution is not causal (the
        output tail of Fig. 2.2 is not the system's ringdown, and the best
        linear fit of a nonlinear system uses future inputs), and
        :meth:`predict` uses both sides.
    kernel2_two_sided_ : ndarray, shape (L, L, n_outputs, n_inputs, n_inputs) or None
        Second-order kernel at lags ``(lags_[a], lags_[b])``, impulse form
        (``L = 2 memory - 1``).
    lags_ : ndarray of int, shape (2 memory - 1,)
        ``-(memory - 1) ... memory - 1``.
    acausal_fraction_ : float
        Share of the energy of :attr:`kernel1_two_sided_` at negative lags.
    frequencies_ : ndarray, shape (P // 2 + 1,)
        Bin frequencies (Hz if ``dt`` is in seconds).
    n_fft_ : int
        ``P``.
    n_unknowns_ : int
        Largest number of unknowns in one bin.
    n_maneuvers_ : int
    solver_ : {"primal", "dual"}
        ``"primal"``: normal equations (minimum-norm solution when
        ``ridge == 0``); ``"dual"``: kernel-ridge form (fewer maneuvers than
        unknowns).
    tail_change_ : list of float
        Relative change of the imputed tail at each ``tail="fit"`` pass.
    rank_deficiency_ : int
        Largest number of unexcited directions in a bin (primal, ``ridge == 0``);
        a few are structural (lag pairs the padded grid cannot excite), many mean
        the maneuvers are too alike.
    n_inputs_, n_outputs_, n_steps_ : int
    """

    def __init__(
        self,
        order=1,
        kernel="impulse",
        ridge=0.0,
        steady_model=None,
        n_freq=None,
        memory=None,
        tail="mirror",
        input_ref=None,
        dt=1.0,
        n_iter=50,
        warmup=0,
        causal=False,
    ):
        self.order = order
        self.kernel = kernel
        self.ridge = ridge
        self.steady_model = steady_model
        self.n_freq = n_freq
        self.memory = memory
        self.tail = tail
        self.input_ref = input_ref
        self.dt = dt
        self.n_iter = n_iter
        self.warmup = warmup
        self.causal = causal

    # --------------------------------------------------------------- helpers
    def _check_params(self):
        if self.order not in (1, 2):
            raise ValueError(f"`order` must be 1 or 2; got {self.order!r}.")
        if self.kernel not in ("impulse", "step"):
            raise ValueError(f"`kernel` must be 'impulse' or 'step'; got {self.kernel!r}.")
        if self.tail not in ("mirror", "zero", "fit"):
            raise ValueError(f"`tail` must be 'mirror', 'zero' or 'fit'; got {self.tail!r}.")
        try:
            ridge = float(self.ridge)
        except (TypeError, ValueError):
            raise ValueError(f"`ridge` must be a number >= 0; got {self.ridge!r}.") from None
        if not np.isfinite(ridge) or ridge < 0:
            raise ValueError(f"`ridge` must be a finite number >= 0; got {self.ridge!r}.")
        if self.causal not in (True, False):
            raise ValueError(f"`causal` must be True or False; got {self.causal!r}.")
        if self.steady_model is not None and not (
            hasattr(self.steady_model, "predict") or callable(self.steady_model)
        ):
            raise ValueError(
                "`steady_model` must have `predict` or be callable; got "
                f"{type(self.steady_model).__name__}."
            )
        return ridge

    def _inputs(self, u):
        """Regressor signal ``x = u - input_ref`` (both kernel kinds, see the class notes)."""
        return u - self._ref

    def _term_table(self, P, K, n_in):
        """Columns of every per-bin system (Eq. 2.18-2.19).

        Returns flat arrays over terms: bin k, indices I, J into the extended
        spectrum (index ``n_in * P`` is the constant 1), and the
        reconstruction info (type, i, j, m, l, factor).
        """
        one = n_in * P
        ks, Is, Js, typ, ii, jj, mm, ll, fac = ([] for _ in range(9))
        m = np.arange(P)
        signed = np.where(m <= P // 2, m, m - P)
        band = np.ones(P, bool) if self.n_freq is None else np.abs(signed) <= self.n_freq
        for k in range(K):
            for i in range(n_in):
                ks.append([k])
                Is.append([i * P + k])
                Js.append([one])  # noqa: E702
                typ.append([0])
                ii.append([i])
                jj.append([i])  # noqa: E702
                mm.append([k])
                ll.append([0])
                fac.append([1.0])  # noqa: E702
            if self.order < 2:
                continue
            l_ = (k - m) % P
            ok_band = band & band[l_]
            for i in range(n_in):
                for j in range(i, n_in):
                    sel = ok_band & (m <= l_) if i == j else ok_band
                    ms, ls = m[sel], l_[sel]
                    cnt = ms.size
                    ks.append(np.full(cnt, k))
                    Is.append(i * P + ms)  # noqa: E702
                    Js.append(j * P + ls)
                    typ.append(np.ones(cnt, int))  # noqa: E702
                    ii.append(np.full(cnt, i))
                    jj.append(np.full(cnt, j))  # noqa: E702
                    mm.append(ms)
                    ll.append(ls)  # noqa: E702
                    fac.append(np.where((i == j) & (ms == ls), 1.0, 2.0))
        cat = np.concatenate
        return dict(
            k=cat(ks).astype(int),
            I=cat(Is).astype(int),
            J=cat(Js).astype(int),
            typ=cat(typ).astype(int),
            i=cat(ii).astype(int),
            j=cat(jj).astype(int),
            m=cat(mm).astype(int),
            l=cat(ll).astype(int),
            fac=cat(fac),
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
        """
        ridge = self._check_params()
        Us, Ys = check_pairs(U, Y)
        lengths = sorted({u.shape[0] for u in Us})
        if len(lengths) > 1:
            more = "..." if len(lengths) > 6 else ""
            raise ValueError(
                "all maneuvers must have the same number of steps (one frequency "
                f"grid); got lengths {lengths[:6]}{more}."
            )
        n = lengths[0]
        if n < 2:
            raise ValueError(f"maneuvers need at least 2 steps; got {n}.")
        n_man, n_in, n_out = len(Us), Us[0].shape[1], Ys[0].shape[1]
        self.dt_ = resolve_dt(self.dt)
        self._ref = check_reference(self.input_ref, n_in)
        memory = n if self.memory is None else self.memory
        if not _is_int(memory) or not 1 <= memory <= n:
            raise ValueError(
                f"`memory` must be an integer in [1, {n}] (the maneuver length); "
                f"got {self.memory!r}."
            )
        memory = int(memory)
        if self.n_freq is not None and (not _is_int(self.n_freq) or self.n_freq < 0):
            raise ValueError(f"`n_freq` must be a non-negative integer; got {self.n_freq!r}.")
        if self.tail == "fit" and (not _is_int(self.n_iter) or self.n_iter < 1):
            raise ValueError(f"`n_iter` must be a positive integer; got {self.n_iter!r}.")
        if not _is_int(self.warmup) or not 0 <= self.warmup < n:
            raise ValueError(f"`warmup` must be an integer in [0, {n - 1}]; got {self.warmup!r}.")
        warmup = int(self.warmup)
        if warmup and self.tail != "fit":
            raise ValueError(
                f"`warmup` > 0 needs tail='fit' (the warm-up samples are imputed); "
                f"got tail={self.tail!r}."
            )

        P = 2 * n
        K = P // 2 + 1
        x = np.stack([self._inputs(u) for u in Us])  # (N, n, n_in)
        y = np.stack(Ys)  # (N, n, n_out)
        tail = y[:, ::-1] if self.tail == "mirror" else np.zeros_like(y)
        X = sfft.fft(x, P, axis=1).transpose(0, 2, 1)  # (N, n_in, P)

        table = self._term_table(P, K, n_in)
        counts = np.bincount(table["k"], minlength=K)
        O = int(counts.max())
        if ridge == 0 and n_man < O:
            what = (
                f"{n_in} first-order"
                if self.order == 1
                else f"{n_in} first-order + {O - n_in} second-order"
            )
            raise ValueError(
                f"EffectiveDynamics(order={self.order}) is under-determined: a frequency bin has "
                f"{O} unknown kernel coefficients ({what}) but only {n_man} maneuver(s) were "
                f"given. Pass at least {O} maneuvers, set ridge > 0"
                + (
                    ", or band-limit the second-order kernel with n_freq."
                    if self.order == 2
                    else "."
                )
            )
        Xe = np.concatenate(
            [X.reshape(n_man, n_in * P), np.ones((n_man, 1)), np.zeros((n_man, 1))], axis=1
        )
        n_iter = 1 if self.tail != "fit" else int(self.n_iter)
        gscale = self._global_scale(Xe, table)
        self.tail_change_ = []
        state = {}
        for it in range(n_iter):
            Yh = sfft.fft(np.concatenate([y, tail], axis=1), axis=1)[:, :K]  # (N, K, n_out)
            if n_man >= O:
                coef = self._solve_primal(Xe, Yh, table, counts, ridge, n_in * P, gscale, state)
                self.solver_ = "primal"
            else:
                coef = self._solve_dual(X, Xe, Yh, table, counts, ridge, P, K, gscale, state)
                self.solver_ = "dual"
                self.rank_deficiency_ = 0
            if it < n_iter - 1:
                fitted = self._fitted_output(Xe, table, coef, K, P)
                new_tail = fitted[:, n:]
                change = np.linalg.norm(new_tail - tail) / max(np.linalg.norm(y), 1e-300)
                if warmup:
                    change += np.linalg.norm(fitted[:, :warmup] - y[:, :warmup]) / max(
                        np.linalg.norm(y), 1e-300
                    )
                    y = y.copy()
                    y[:, :warmup] = fitted[:, :warmup]
                self.tail_change_.append(float(change))
                tail = new_tail
                if change < 1e-13:
                    break

        # ---- reconstruct the kernels on the full grid
        lin = table["typ"] == 0
        H1 = np.zeros((K, n_out, n_in), complex)
        H1[table["k"][lin], :, table["i"][lin]] = coef[lin]
        self.kernel1_freq_ = H1
        h1 = sfft.irfft(H1, P, axis=0)
        # two-sided lags -(memory-1) .. memory-1 of the circular kernel (lag n never acts on
        # a record of n samples: it multiplies the zero padding)
        lags = np.arange(-(memory - 1), memory)
        self.lags_ = lags
        self.kernel1_two_sided_ = h1[lags % P].copy()
        self.kernel1_ = h1[:memory].copy()
        self.acausal_fraction_ = float(
            np.sum(h1[lags[lags < 0] % P] ** 2) / max(np.sum(self.kernel1_two_sided_**2), 1e-300)
        )
        if self.order == 2:
            H2 = np.zeros((n_in, n_in, P, P, n_out), complex)
            q = ~lin
            val = P * coef[q] / table["fac"][q][:, None]
            i_, j_, m_, l_ = table["i"][q], table["j"][q], table["m"][q], table["l"][q]
            H2[i_, j_, m_, l_] = val
            H2[j_, i_, l_, m_] = val
            # bins k > P/2 by conjugate symmetry H2[-m, -l] = conj(H2[m, l])
            kk = (np.arange(P)[:, None] + np.arange(P)[None, :]) % P
            upper = kk > P // 2
            neg = (-np.arange(P)) % P
            H2c = np.conj(H2[:, :, neg][:, :, :, neg])
            H2 = np.where(upper[None, None, :, :, None], H2c, H2)
            H2 = np.transpose(H2, (2, 3, 4, 0, 1))  # (P, P, n_out, n_in, n_in)
            self.kernel2_freq_ = H2
            h2 = np.real(sfft.ifft2(H2, axes=(0, 1)))
            self.kernel2_two_sided_ = h2[np.ix_(lags % P, lags % P)].copy()
            self.kernel2_ = h2[:memory, :memory].copy()
        else:
            self.kernel2_freq_ = None
            self.kernel2_two_sided_ = None
            self.kernel2_ = None
        self._build_impulse_form()
        self.frequencies_ = np.arange(K) / (P * self.dt_)
        self.n_fft_ = P
        self.n_unknowns_ = O
        self.n_maneuvers_ = n_man
        self.n_inputs_, self.n_outputs_, self.n_steps_ = n_in, n_out, n
        return self

    @staticmethod
    def _global_scale(Xe, table):
        """Scale of the per-bin normal matrices: ``sum_n max_c |Xe[n, c]|^4``.

        An upper bound of every diagonal entry ``sum_n |a_t(n)|^2`` (each
        regressor is a product of two spectral values, or one value times 1),
        used for the rank cut-off and the ridge floor.
        """
        mx = np.abs(Xe[:, :-2]).max(axis=1)
        g = float(np.sum(np.maximum(mx, 1.0) ** 2 * mx**2))
        if g == 0:
            raise ValueError(
                "the maneuver inputs are identically zero (after subtracting "
                "`input_ref`): nothing can be identified."
            )
        return g

    @staticmethod
    def _weights(table):
        """Column weights ``sqrt(fac)`` of the per-bin systems.

        A distinct second-order coefficient ``c`` stands for ``fac`` entries of
        ``H2`` (``H2[m, l]`` and ``H2[l, m]``, each ``P c / fac``). Solving for
        ``c' = c / sqrt(fac)`` on columns scaled by ``sqrt(fac)`` makes the
        norm the minimum-norm and ridge solutions minimize proportional to the
        Frobenius norm of ``H2``, hence (Parseval) of the time-domain kernel:
        lag pairs that no training record excites are then left at zero
        instead of being filled by the unequal weighting of diagonal and
        off-diagonal pairs (they act on inputs longer than the records).
        """
        return np.sqrt(table["fac"])

    def _solve_primal(self, Xe, Yh, table, counts, ridge, one, gscale, state):
        """Batched normal equations, one system per bin.

        ``state`` keeps the per-bin solution operators between ``tail="fit"``
        passes (only the right-hand sides change).
        """
        n_man = Xe.shape[0]
        K = counts.size
        O = int(counts.max())
        order = np.argsort(table["k"], kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)])
        # padded per-bin index matrices (pad -> the zero column)
        zero = one + 1
        Ipad = np.full((K, O), zero)
        Jpad = np.full((K, O), zero)
        pos = np.arange(order.size) - starts[table["k"][order]]
        Ipad[table["k"][order], pos] = table["I"][order]
        Jpad[table["k"][order], pos] = table["J"][order]
        wpad = np.ones((K, O))  # column weights sqrt(fac) (see `_weights`)
        wpad[table["k"][order], pos] = self._weights(table)[order]
        valid = np.arange(O)[None, :] < counts[:, None]
        n_lin = int((table["typ"][table["k"] == 0] == 0).sum())  # first-order columns lead
        coef_pad = np.zeros((K, O, Yh.shape[2]), complex)
        deficiency = 0
        step = max(1, int(_CHUNK_BYTES // (16 * n_man * O * 2)))
        XeT = np.ascontiguousarray(Xe.T)  # (columns, N): per-bin blocks come out contiguous
        ops = state.setdefault("primal", {})
        keep = K * O * O * 16 <= 4 * _CHUNK_BYTES
        for b0 in range(0, K, step):
            b = slice(b0, min(K, b0 + step))
            Bm = XeT[Ipad[b]] * XeT[Jpad[b]] * wpad[b][:, :, None]  # (nb, O, N) = A_k^T
            Bc = np.conj(Bm)
            rhs = Bc @ np.ascontiguousarray(Yh[:, b].transpose(1, 0, 2))  # A^H y
            if b0 in ops:
                coef_pad[b] = (ops[b0] @ rhs) * wpad[b][:, :, None]
                continue
            G = Bc @ np.swapaxes(Bm, 1, 2)  # A^H A
            diag = np.einsum("bii->bi", G).real
            pad = ~valid[b]
            idx = np.arange(O)
            pen = np.ones(O, bool) if self.order == 1 else idx >= n_lin
            qdiag = np.where(pen[None, :] & ~pad, diag, 0.0)
            n_pen = np.maximum(counts[b] - (0 if self.order == 1 else n_lin), 1)
            lam = ridge * (qdiag.sum(axis=1) / n_pen + _RCOND * gscale)
            G[:, idx, idx] += lam[:, None] * pen[None, :] + pad * gscale
            if ridge == 0:
                # minimum-norm least squares: the per-bin systems are structurally
                # rank-deficient by a few directions (lag pairs no record length excites)
                ev, V = np.linalg.eigh(G)
                tol = _RCOND * gscale
                inv = np.where(ev > tol, 1.0 / np.where(ev > tol, ev, 1.0), 0.0)
                rank = (ev > tol).sum(axis=1) - pad.sum(axis=1)
                deficiency = max(deficiency, int((counts[b] - rank).max()))
                Vh = np.conj(np.swapaxes(V, 1, 2))
                W = V @ (inv[:, :, None] * Vh)  # pseudo-inverse of A^H A
            else:
                try:
                    W = np.linalg.inv(G)
                except np.linalg.LinAlgError:
                    raise ValueError(
                        "a per-bin ridge system is singular; increase `ridge`."
                    ) from None
            coef_pad[b] = (W @ rhs) * wpad[b][:, :, None]
            if keep:
                ops[b0] = W
        if "deficiency" not in state:
            state["deficiency"] = deficiency
        self.rank_deficiency_ = state["deficiency"]
        return coef_pad[table["k"][order], pos][np.argsort(order)]

    def _solve_dual(self, X, Xe, Yh, table, counts, ridge, P, K, gscale, state):
        """Kernel-ridge form per bin; Gram matrices for all bins by FFT convolution.

        For ``order=2`` only the second-order coefficients are penalized: with
        ``M = A_q A_q^H + lambda I`` and the first-order regressors ``X_1``,
        ``beta = (X_1^H M^-1 X_1)^-1 X_1^H M^-1 y``, ``alpha = M^-1 (y - X_1
        beta)`` and ``c_q = A_q^H alpha`` (penalized least squares in dual form).
        """
        n_man, n_in, _ = X.shape
        X1 = np.ascontiguousarray(X[:, :, :K].transpose(2, 0, 1))  # (K, N, n_in)
        Yk = Yh.transpose(1, 0, 2)  # (K, N, n_out)
        if "dual" not in state:
            if self.order == 1:
                gram = X1 @ np.conj(np.swapaxes(X1, 1, 2))
                n_pen = counts
            else:
                gram = self._quadratic_gram(X, P, K)
                n_pen = np.maximum(counts - n_in, 1)
            tr = np.einsum("kii->k", gram).real
            lam = ridge * (tr / n_pen + _RCOND * gscale)
            idx = np.arange(n_man)
            gram[:, idx, idx] += lam[:, None]
            state["dual"] = gram
            if self.tail == "fit":  # several passes: keep the inverse
                state["dual_inv"] = self._checked(np.linalg.inv, gram)
        rhs = Yk if self.order == 1 else np.concatenate([Yk, X1], axis=2)
        if "dual_inv" in state:
            Z = state["dual_inv"] @ rhs
        else:
            Z = self._checked(np.linalg.solve, state["dual"], rhs)
        if self.order == 1:
            return self._dual_coef(Xe, table, Z)
        n_out = Yk.shape[2]
        Zy, Zx = Z[:, :, :n_out], Z[:, :, n_out:]
        S = np.conj(np.swapaxes(X1, 1, 2)) @ Zx  # (K, n_in, n_in)
        beta = np.linalg.solve(S, np.conj(np.swapaxes(X1, 1, 2)) @ Zy)  # (K, n_in, n_out)
        alpha = Zy - Zx @ beta
        # columns scaled by w = sqrt(fac): c' = w A^H alpha, and c = w c'
        coef = self._dual_coef(Xe, table, alpha) * table["fac"][:, None]
        lin = table["typ"] == 0
        coef[lin] = beta[table["k"][lin], table["i"][lin]]
        return coef

    @staticmethod
    def _checked(fn, *args):
        try:
            out = fn(*args)
        except np.linalg.LinAlgError:
            raise ValueError("a per-bin ridge system is singular; increase `ridge`.") from None
        if not np.all(np.isfinite(out)):
            raise ValueError("a per-bin ridge system is singular; increase `ridge`.")
        return out

    def _quadratic_gram(self, X, P, K):
        """``A_q A_q^H`` of the second-order columns of every bin, by FFT convolution.

        Entry ``(n, p)`` of bin ``k`` is ``sum_{pairs {m, l}: m + l = k} fac Z[m] Z[l]``
        with ``Z = X_n conj(X_p)``, the spectrum of the (real) circular
        cross-correlation of maneuvers ``n`` and ``p`` (columns weighted by
        ``sqrt(fac)``, see :meth:`_weights`): the sum over *ordered* pairs, so
        one real FFT product per pair of maneuvers gives all bins (twice that
        for cross terms ``i != j``). Only pairs ``p >= n`` are computed
        (Hermitian).
        """
        n_man, n_in, _ = X.shape
        gram = np.zeros((K, n_man, n_man), complex)
        m = np.arange(K)
        band = np.ones(K, bool) if self.n_freq is None else m <= self.n_freq
        Xh = X[:, :, :K] * band  # non-negative bins; the band is symmetric
        rows = max(1, int(_CHUNK_BYTES // (16 * n_man * P * (n_in + 1))))
        for r0 in range(0, n_man, rows):
            r1 = min(n_man, r0 + rows)
            Z = Xh[r0:r1, None] * np.conj(Xh[None, r0:])  # (c, N - r0, n_in, K)
            z = sfft.irfft(Z, P, axis=-1)  # real cross-correlations
            blk = np.zeros((K, r1 - r0, n_man - r0), complex)
            for i in range(n_in):
                for j in range(i, n_in):
                    S = P * sfft.rfft(z[:, :, i] * z[:, :, j], axis=-1)  # ordered sum
                    blk += np.moveaxis(S if i == j else 2.0 * S, -1, 0)
            gram[:, r0:r1, r0:] = blk
            gram[:, r1:, r0:r1] = np.conj(np.swapaxes(blk[:, :, r1 - r0 :], 1, 2))
        return gram

    @staticmethod
    def _dual_coef(Xe, table, alpha):
        """Primal coefficients ``c = A^H alpha`` of every term."""
        n_man = Xe.shape[0]
        T = table["k"].size
        coef = np.empty((T, alpha.shape[2]), complex)
        step = max(1, int(_CHUNK_BYTES // (16 * n_man * 3)))
        for t0 in range(0, T, step):
            t = slice(t0, min(T, t0 + step))
            a = np.conj(Xe[:, table["I"][t]] * Xe[:, table["J"][t]])  # (N, nt)
            coef[t] = np.einsum("nt,tno->to", a, alpha[table["k"][t]])
        return coef

    @staticmethod
    def _fitted_output(Xe, table, coef, K, P):
        """Model output of every maneuver on the padded grid, ``(N, P, n_outputs)``."""
        n_man = Xe.shape[0]
        Yp = np.zeros((n_man, K, coef.shape[1]), complex)
        T = table["k"].size
        step = max(1, int(_CHUNK_BYTES // (16 * n_man * (coef.shape[1] + 1))))
        for t0 in range(0, T, step):
            t = slice(t0, min(T, t0 + step))
            a = Xe[:, table["I"][t]] * Xe[:, table["J"][t]]  # (N, nt)
            contrib = a[:, :, None] * coef[t][None]  # (N, nt, n_out)
            ks = table["k"][t]  # sorted by bin
            first = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
            Yp[:, ks[first]] += np.add.reduceat(contrib, first, axis=1)
        return sfft.irfft(Yp, P, axis=1)

    def _build_impulse_form(self):
        """Keep the impulse-form kernels for prediction; expose step kernels if asked."""
        self._qfactors = {}  # eigen-factors of the second-order kernels, built on first use
        if self.kernel == "step":
            # causal part: H[n] = sum_{0<=a<=n} h[a]; H2[a, b] = sum_{0<=a'<=a, 0<=b'<=b} h2[a', b']
            self.kernel1_ = np.cumsum(self.kernel1_, axis=0)
            if self.kernel2_ is not None:
                self.kernel2_ = np.cumsum(np.cumsum(self.kernel2_, axis=0), axis=1)

    # --------------------------------------------------------------- predict
    def _predict_one(self, u, causal):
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
        y = lti_response(h1, xp)[shift : shift + n]
        if h2 is not None:
            if causal not in self._qfactors:
                self._qfactors[causal] = quadratic_factors(h2)
            y = y + quadratic_response(h2, xp, factors=self._qfactors[causal])[shift : shift + n]
        return self._steady_correction(u, y)

    def _steady_correction(self, u, y):
        """EDC / EDVC: replace the mean (zero-frequency component) by the mean steady state."""
        if self.steady_model is None:
            return y
        yss = steady_output(self.steady_model, u, y.shape[1])
        return y + (yss.mean(axis=0) - y.mean(axis=0))

    def predict(self, u):
        """Predict the output by single and double convolution with the kernels.

        Linear (not circular) convolution of ``u - input_ref`` with the
        two-sided kernels :attr:`kernel1_two_sided_` and
        :attr:`kernel2_two_sided_` (lags ``-(memory - 1) ... memory - 1``),
        the input taken as zero outside the given record. On a record of the
        training length ``n`` (and the default ``memory``) this equals the
        frequency-domain product of Sec. 6.3.1, :meth:`predict_frequency`, to
        round-off. A shorter record gives the prediction of the record
        zero-padded to ``n``. A longer record is predicted with the same
        kernels, which reach up to ``memory - 1`` samples into the future
        (the identified model is not causal) and are zero beyond; near the end
        of the record the future input is taken as zero. With ``causal=True``
        only the non-negative lags are used (:attr:`kernel1_`,
        :attr:`kernel2_`): a causal free-run model for records longer than the
        maneuvers, which no longer equals :meth:`predict_frequency`. With
        ``steady_model`` the mean (zero-frequency component) is replaced by
        the mean steady-state output (EDC / EDVC).

        Parameters
        ----------
        u : array_like, shape (n_steps, n_inputs), or a list of such arrays

        Returns
        -------
        ndarray, shape (n_steps, n_outputs), or a list of them
        """
        check_is_fitted(self)
        if self.causal not in (True, False):
            raise ValueError(f"`causal` must be True or False; got {self.causal!r}.")
        sigs, form = as_signal_list(u, "u", self.n_inputs_)
        return pack_output([self._predict_one(s, bool(self.causal)) for s in sigs], form)

    def predict_frequency(self, u):
        """Dissertation-literal prediction on the padded grid (signals of the training length).

        The input is zero-padded to ``P``, transformed, multiplied by the
        first- and second-order frequency kernels (Eq. 2.12), summed and
        transformed back; the first ``n`` samples are returned. Equal to
        :meth:`predict` (which also takes other lengths) up to round-off.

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
        X = sfft.fft(self._inputs(s), P, axis=0)  # (P, n_in)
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
        return self._steady_correction(s, y)

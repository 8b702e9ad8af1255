"""Per-bin least-squares systems of the effective dynamics (Eq. 2.18-2.19).

Pure functions and one solver object; :class:`EffectiveDynamics` assembles them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import fft as sfft

CHUNK_BYTES = 48 * 2**20
RCOND = 1e-12  # eigenvalue cut-off (relative) of the minimum-norm per-bin solution


class Terms(NamedTuple):
    """Columns of every per-bin system, as flat arrays over terms.

    ``k``: bin; ``I``, ``J``: indices into the extended spectrum (``n_in * P``
    is the constant 1); ``typ``: 0 first order, 1 second order; ``i``, ``j``:
    inputs; ``m``, ``l``: bins of the two factors; ``fac``: 1 or 2 (entries of
    ``H2`` one distinct coefficient stands for).
    """

    k: np.ndarray
    I: np.ndarray  # noqa: E741
    J: np.ndarray
    typ: np.ndarray
    i: np.ndarray
    j: np.ndarray
    m: np.ndarray
    l: np.ndarray  # noqa: E741
    fac: np.ndarray


def band_mask(P: int, n_freq: int | None) -> np.ndarray:
    """Bins ``m`` of the padded grid with ``|signed m| <= n_freq`` (all if ``None``)."""
    m = np.arange(P)
    signed = np.where(m <= P // 2, m, m - P)
    return np.ones(P, bool) if n_freq is None else np.abs(signed) <= n_freq


def term_table(order: int, n_freq: int | None, P: int, K: int, n_in: int) -> Terms:
    """Columns of every per-bin system (Eq. 2.18-2.19).

    Bin ``k`` has one first-order column per input and, for ``order=2``, one
    column per distinct pair ``{m, l}`` with ``m + l = k (mod P)`` inside the
    band (pairs of the same input counted once, ``H2`` being symmetric).
    """
    one = n_in * P
    cols = {name: [] for name in Terms._fields}

    def add(**kw):
        for name, val in kw.items():
            cols[name].append(np.atleast_1d(val))

    m = np.arange(P)
    band = band_mask(P, n_freq)
    for k in range(K):
        for i in range(n_in):
            add(k=k, I=i * P + k, J=one, typ=0, i=i, j=i, m=k, l=0, fac=1.0)
        if order < 2:
            continue
        l_ = (k - m) % P
        ok_band = band & band[l_]
        for i in range(n_in):
            for j in range(i, n_in):
                sel = ok_band & (m <= l_) if i == j else ok_band
                ms, ls = m[sel], l_[sel]
                cnt = ms.size
                add(
                    k=np.full(cnt, k),
                    I=i * P + ms,
                    J=j * P + ls,
                    typ=np.ones(cnt, int),
                    i=np.full(cnt, i),
                    j=np.full(cnt, j),
                    m=ms,
                    l=ls,
                    fac=np.where((i == j) & (ms == ls), 1.0, 2.0),
                )
    out = {name: np.concatenate(v) for name, v in cols.items()}
    return Terms(**{n: (v if n == "fac" else v.astype(int)) for n, v in out.items()})


def global_scale(Xe: np.ndarray) -> float:
    """Scale of the per-bin normal matrices: ``sum_n max_c |Xe[n, c]|^4``.

    An upper bound of every diagonal entry ``sum_n |a_t(n)|^2`` (each
    regressor is a product of two spectral values, or one value times 1),
    used for the rank cut-off and the ridge floor.
    """
    mx = np.abs(Xe[:, :-2]).max(axis=1)
    g = float(np.sum(np.maximum(mx, 1.0) ** 2 * mx**2))
    if g == 0:
        raise ValueError(
            "the maneuver inputs are identically zero (after removing the input "
            "offset / `input_ref`): nothing can be identified."
        )
    return g


def column_weights(terms: Terms) -> np.ndarray:
    """Column weights ``sqrt(fac)`` of the per-bin systems.

    A distinct second-order coefficient ``c`` stands for ``fac`` entries of
    ``H2`` (``H2[m, l]`` and ``H2[l, m]``, each ``P c / fac``). Solving for
    ``c' = c / sqrt(fac)`` on columns scaled by ``sqrt(fac)`` makes the norm
    the minimum-norm and ridge solutions minimize proportional to the
    Frobenius norm of ``H2``, hence (Parseval) of the time-domain kernel: lag
    pairs that no training record excites are then left at zero instead of
    being filled by the unequal weighting of diagonal and off-diagonal pairs
    (they act on inputs longer than the records).
    """
    return np.sqrt(terms.fac)


def _singular(fn, *args):
    try:
        out = fn(*args)
    except np.linalg.LinAlgError:
        raise ValueError("a per-bin ridge system is singular; increase `ridge`.") from None
    if not np.all(np.isfinite(out)):
        raise ValueError("a per-bin ridge system is singular; increase `ridge`.")
    return out


class _PrimalLayout(NamedTuple):
    """Per-bin column indices padded to the largest bin (pad -> a zero column)."""

    Ipad: np.ndarray
    Jpad: np.ndarray
    wpad: np.ndarray
    valid: np.ndarray
    order: np.ndarray
    pos: np.ndarray
    n_lin: int


def _primal_layout(terms: Terms, counts: np.ndarray, one: int) -> _PrimalLayout:
    K, O = counts.size, int(counts.max())
    order = np.argsort(terms.k, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)])
    zero = one + 1
    Ipad = np.full((K, O), zero)
    Jpad = np.full((K, O), zero)
    pos = np.arange(order.size) - starts[terms.k[order]]
    Ipad[terms.k[order], pos] = terms.I[order]
    Jpad[terms.k[order], pos] = terms.J[order]
    wpad = np.ones((K, O))
    wpad[terms.k[order], pos] = column_weights(terms)[order]
    valid = np.arange(O)[None, :] < counts[:, None]
    n_lin = int((terms.typ[terms.k == 0] == 0).sum())  # first-order columns lead
    return _PrimalLayout(Ipad, Jpad, wpad, valid, order, pos, n_lin)


class PerBinSolver:
    """Solve the per-bin systems for one set of regressors, several right-hand sides.

    The regressors (and hence the solution operators) stay fixed between the
    ``tail="fit"`` passes of :class:`EffectiveDynamics`; only the output
    spectra change, so the operators are built on the first call to
    :meth:`solve` and kept (if they fit in memory).

    Primal (at least as many maneuvers as unknowns): batched normal
    equations, minimum-norm when ``ridge == 0``. Dual (fewer maneuvers):
    the kernel-ridge form ``c = A^H (A A^H + lambda I)^-1 y``, whose Gram
    matrices are obtained for all bins at once by FFT convolution.

    Attributes
    ----------
    kind : {"primal", "dual"}
    rank_deficiency : int
        Largest number of unexcited directions in a bin (primal, ``ridge == 0``).
    """

    def __init__(self, X, Xe, terms, counts, ridge, order, n_freq, multi_pass):
        self.X, self.Xe, self.terms, self.counts = X, Xe, terms, counts
        self.ridge, self.order, self.n_freq = ridge, order, n_freq
        self.multi_pass = multi_pass
        self.P = X.shape[2]
        self.K = counts.size
        self.gscale = global_scale(Xe)
        self.kind = "primal" if Xe.shape[0] >= int(counts.max()) else "dual"
        self.rank_deficiency = 0
        self._ops = None
        self._layout = (
            _primal_layout(terms, counts, Xe.shape[1] - 2) if self.kind == "primal" else None
        )

    def solve(self, Yh):
        """Solve for the output spectra ``Yh`` ``(N, K, n_rhs)``.

        Returns
        -------
        coef : ndarray, shape (n_terms, n_rhs)
            Coefficients of every term.
        fit : ndarray, shape (N, K, n_rhs)
            The model's spectra of the training maneuvers, ``A_k c_k`` per bin
            (obtained from the per-bin blocks, not by re-summing the terms).
        """
        if self.kind == "primal":
            return self._solve_primal(Yh)
        return self._solve_dual(Yh)

    # ---------------------------------------------------------------- primal
    def _primal_operator(self, lay, b, Bm, Bc):
        """Solution operator ``(A^H A + lambda)^-1`` (or pseudo-inverse) of the bins ``b``."""
        O = lay.Ipad.shape[1]
        G = Bc @ np.swapaxes(Bm, 1, 2)  # A^H A
        diag = np.einsum("bii->bi", G).real
        pad = ~lay.valid[b]
        idx = np.arange(O)
        pen = np.ones(O, bool) if self.order == 1 else idx >= lay.n_lin
        qdiag = np.where(pen[None, :] & ~pad, diag, 0.0)
        n_pen = np.maximum(self.counts[b] - (0 if self.order == 1 else lay.n_lin), 1)
        lam = self.ridge * (qdiag.sum(axis=1) / n_pen + RCOND * self.gscale)
        G[:, idx, idx] += lam[:, None] * pen[None, :] + pad * self.gscale
        if self.ridge != 0:
            return _singular(np.linalg.inv, G)
        # minimum-norm least squares: the per-bin systems are structurally
        # rank-deficient by a few directions (lag pairs no record length excites)
        ev, V = np.linalg.eigh(G)
        tol = RCOND * self.gscale
        inv = np.where(ev > tol, 1.0 / np.where(ev > tol, ev, 1.0), 0.0)
        rank = (ev > tol).sum(axis=1) - pad.sum(axis=1)
        self.rank_deficiency = max(self.rank_deficiency, int((self.counts[b] - rank).max()))
        Vh = np.conj(np.swapaxes(V, 1, 2))
        return V @ (inv[:, :, None] * Vh)

    def _solve_primal(self, Yh):
        n_man = self.Xe.shape[0]
        K, O = self.K, int(self.counts.max())
        lay = self._layout
        coef_pad = np.zeros((K, O, Yh.shape[2]), complex)
        fit = np.empty((K, n_man, Yh.shape[2]), complex)
        step = max(1, int(CHUNK_BYTES // (16 * n_man * O * 2)))
        XeT = np.ascontiguousarray(self.Xe.T)  # (columns, N): per-bin blocks are contiguous
        first = self._ops is None
        keep = K * O * O * 16 <= 4 * CHUNK_BYTES
        if first:
            self._ops = {}
        for b0 in range(0, K, step):
            b = slice(b0, min(K, b0 + step))
            Bm = XeT[lay.Ipad[b]] * XeT[lay.Jpad[b]] * lay.wpad[b][:, :, None]  # A_k^T
            Bc = np.conj(Bm)
            rhs = Bc @ np.ascontiguousarray(Yh[:, b].transpose(1, 0, 2))  # A^H y
            W = self._ops.get(b0)
            if W is None:
                W = self._primal_operator(lay, b, Bm, Bc)
                if keep and self.multi_pass:
                    self._ops[b0] = W
            scaled = W @ rhs  # c / w
            coef_pad[b] = scaled * lay.wpad[b][:, :, None]
            fit[b] = np.swapaxes(Bm, 1, 2) @ scaled  # A_k c_k = (A_k w) (c / w)
        coef = coef_pad[self.terms.k[lay.order], lay.pos][np.argsort(lay.order)]
        return coef, fit.transpose(1, 0, 2)

    # ------------------------------------------------------------------ dual
    def _dual_gram(self, X1):
        n_in = self.X.shape[1]
        if self.order == 1:
            gram = X1 @ np.conj(np.swapaxes(X1, 1, 2))
            n_pen = self.counts
        else:
            gram = quadratic_gram(self.X, self.P, self.K, self.n_freq)
            n_pen = np.maximum(self.counts - n_in, 1)
        tr = np.einsum("kii->k", gram).real
        lam = self.ridge * (tr / n_pen + RCOND * self.gscale)
        idx = np.arange(gram.shape[1])
        gram[:, idx, idx] += lam[:, None]
        return gram, lam

    def _solve_dual(self, Yh):
        """Kernel-ridge form per bin.

        For ``order=2`` only the second-order coefficients are penalized: with
        ``M = A_q A_q^H + lambda I`` and the first-order regressors ``X_1``,
        ``beta = (X_1^H M^-1 X_1)^-1 X_1^H M^-1 y``, ``alpha = M^-1 (y - X_1
        beta)`` and ``c_q = A_q^H alpha`` (penalized least squares in dual form).
        """
        K = self.K
        X1 = np.ascontiguousarray(self.X[:, :, :K].transpose(2, 0, 1))  # (K, N, n_in)
        Yk = Yh.transpose(1, 0, 2)  # (K, N, n_out)
        if self._ops is None:
            gram, lam = self._dual_gram(X1)
            inv = _singular(np.linalg.inv, gram) if self.multi_pass else None
            self._ops = (gram, lam, inv)
        gram, lam, inv = self._ops
        rhs = Yk if self.order == 1 else np.concatenate([Yk, X1], axis=2)
        Z = inv @ rhs if inv is not None else _singular(np.linalg.solve, gram, rhs)
        if self.order == 1:
            # fitted A c = A A^H Z = (gram - lambda) Z
            fit = gram @ Z - lam[:, None, None] * Z
            return dual_coef(self.Xe, self.terms, Z), fit.transpose(1, 0, 2)
        n_out = Yk.shape[2]
        Zy, Zx = Z[:, :, :n_out], Z[:, :, n_out:]
        X1h = np.conj(np.swapaxes(X1, 1, 2))
        beta = np.linalg.solve(X1h @ Zx, X1h @ Zy)  # (K, n_in, n_out)
        alpha = Zy - Zx @ beta
        # columns scaled by w = sqrt(fac): c' = w A^H alpha, and c = w c'
        coef = dual_coef(self.Xe, self.terms, alpha) * self.terms.fac[:, None]
        lin = self.terms.typ == 0
        coef[lin] = beta[self.terms.k[lin], self.terms.i[lin]]
        # fitted A_q c_q + X_1 beta = (gram - lambda) alpha + X_1 beta (weighted gram)
        fit = gram @ alpha - lam[:, None, None] * alpha + X1 @ beta
        return coef, fit.transpose(1, 0, 2)


def quadratic_gram(X, P, K, n_freq):
    """``A_q A_q^H`` of the second-order columns of every bin, by FFT convolution.

    Entry ``(n, p)`` of bin ``k`` is ``sum_{pairs {m, l}: m + l = k} fac Z[m] Z[l]``
    with ``Z = X_n conj(X_p)``, the spectrum of the (real) circular
    cross-correlation of maneuvers ``n`` and ``p`` (columns weighted by
    ``sqrt(fac)``, see :func:`column_weights`): the sum over *ordered* pairs,
    so one real FFT product per pair of maneuvers gives all bins (twice that
    for cross terms ``i != j``). Only pairs ``p >= n`` are computed (Hermitian).
    """
    n_man, n_in, _ = X.shape
    gram = np.zeros((K, n_man, n_man), complex)
    m = np.arange(K)
    band = np.ones(K, bool) if n_freq is None else m <= n_freq
    Xh = X[:, :, :K] * band  # non-negative bins; the band is symmetric
    rows = max(1, int(CHUNK_BYTES // (16 * n_man * P * (n_in + 1))))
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


def dual_coef(Xe, terms: Terms, alpha):
    """Primal coefficients ``c = A^H alpha`` of every term."""
    n_man = Xe.shape[0]
    T = terms.k.size
    coef = np.empty((T, alpha.shape[2]), complex)
    step = max(1, int(CHUNK_BYTES // (16 * n_man * 3)))
    for t0 in range(0, T, step):
        t = slice(t0, min(T, t0 + step))
        a = np.conj(Xe[:, terms.I[t]] * Xe[:, terms.J[t]])  # (N, nt)
        coef[t] = np.einsum("nt,tno->to", a, alpha[terms.k[t]])
    return coef


def fitted_spectrum(Xe, terms: Terms, coef, K):
    """Model output spectra of every maneuver on the non-negative bins, ``(N, K, n_out)``."""
    n_man = Xe.shape[0]
    Yp = np.zeros((n_man, K, coef.shape[1]), complex)
    T = terms.k.size
    step = max(1, int(CHUNK_BYTES // (16 * n_man * (coef.shape[1] + 1))))
    for t0 in range(0, T, step):
        t = slice(t0, min(T, t0 + step))
        a = Xe[:, terms.I[t]] * Xe[:, terms.J[t]]  # (N, nt)
        contrib = a[:, :, None] * coef[t][None]  # (N, nt, n_out)
        ks = terms.k[t]  # sorted by bin
        first = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])
        Yp[:, ks[first]] += np.add.reduceat(contrib, first, axis=1)
    return Yp


def fitted_output(Xe, terms: Terms, coef, K, P):
    """Model output of every maneuver on the padded grid, ``(N, P, n_outputs)``."""
    return sfft.irfft(fitted_spectrum(Xe, terms, coef, K), P, axis=1)


def project_offset(coef_all, fit_all, Yh, Wh, P):
    """Output offset by variable projection.

    The per-bin systems were solved for the output spectra ``Yh`` and for the
    spectrum ``Wh`` of the offset's shape on the padded grid (the same linear
    solution operator ``S``; ``coef_all`` and the fitted spectra ``fit_all``
    hold both, outputs first). With ``theta(c) = S (y - c w)`` the residual is
    ``r_y - c r_w``; the real ``c`` minimizing its energy over all bins
    (Parseval: bins ``0 < k < P/2`` counted twice) is
    ``Re sum conj(r_w) r_y / sum |r_w|^2``, and ``theta = S y - c S w``.

    Returns
    -------
    c : ndarray, shape (n_out,)
    coef : ndarray, shape (n_terms, n_out)
    fitted : ndarray, shape (N, K, n_out)
        Spectra of the kernels' response (without the offset).
    """
    K = Yh.shape[1]
    n_out = Yh.shape[2]
    fit_y, fit_w = fit_all[:, :, :n_out], fit_all[:, :, n_out:]
    ry = Yh - fit_y
    rw = Wh - fit_w
    wk = np.full(K, 2.0)
    wk[0] = 1.0
    if P % 2 == 0:
        wk[-1] = 1.0
    num = np.einsum("k,nko->o", wk, (np.conj(rw) * ry).real)
    den = float(np.einsum("k,nk->", wk, np.abs(rw[:, :, 0]) ** 2))
    ref = float(np.einsum("k,nk->", wk, np.abs(Wh[:, :, 0]) ** 2))
    c = num / den if den > 1e-10 * max(ref, 1e-300) else np.zeros(n_out)
    coef = coef_all[:, :n_out] - coef_all[:, n_out:] * c
    return c, coef, fit_y - fit_w * c


class Kernels(NamedTuple):
    """Kernels reconstructed from the per-bin coefficients (impulse form)."""

    freq1: np.ndarray
    freq2: np.ndarray | None
    two_sided1: np.ndarray
    two_sided2: np.ndarray | None
    causal1: np.ndarray
    causal2: np.ndarray | None
    lags: np.ndarray
    acausal_fraction: float


def _second_order_kernel(terms: Terms, coef, P, n_out, n_in):
    """Full-grid ``H2`` ``(P, P, n_out, n_in, n_in)`` from the distinct coefficients."""
    H2 = np.zeros((n_in, n_in, P, P, n_out), complex)
    q = terms.typ != 0
    val = P * coef[q] / terms.fac[q][:, None]
    i_, j_, m_, l_ = terms.i[q], terms.j[q], terms.m[q], terms.l[q]
    H2[i_, j_, m_, l_] = val
    H2[j_, i_, l_, m_] = val
    # bins k > P/2 by conjugate symmetry H2[-m, -l] = conj(H2[m, l])
    kk = (np.arange(P)[:, None] + np.arange(P)[None, :]) % P
    upper = kk > P // 2
    neg = (-np.arange(P)) % P
    H2c = np.conj(H2[:, :, neg][:, :, :, neg])
    H2 = np.where(upper[None, None, :, :, None], H2c, H2)
    return np.transpose(H2, (2, 3, 4, 0, 1))


def reconstruct_kernels(terms: Terms, coef, P, memory, n_out, n_in, order) -> Kernels:
    """Frequency and time-domain kernels (Eq. 2.12) from the per-bin solution."""
    K = P // 2 + 1
    lin = terms.typ == 0
    H1 = np.zeros((K, n_out, n_in), complex)
    H1[terms.k[lin], :, terms.i[lin]] = coef[lin]
    h1 = sfft.irfft(H1, P, axis=0)
    # two-sided lags -(memory-1) .. memory-1 of the circular kernel (lag n never acts on
    # a record of n samples: it multiplies the zero padding)
    lags = np.arange(-(memory - 1), memory)
    two1 = h1[lags % P].copy()
    acausal = float(np.sum(h1[lags[lags < 0] % P] ** 2) / max(np.sum(two1**2), 1e-300))
    H2 = two2 = causal2 = None
    if order == 2:
        H2 = _second_order_kernel(terms, coef, P, n_out, n_in)
        h2 = np.real(sfft.ifft2(H2, axes=(0, 1)))
        two2 = h2[np.ix_(lags % P, lags % P)].copy()
        causal2 = h2[:memory, :memory].copy()
    return Kernels(H1, H2, two1, two2, h1[:memory].copy(), causal2, lags, acausal)

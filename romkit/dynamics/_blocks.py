"""Block-structured models: a linear FIR filter and a static polynomial in series.

* Hammerstein ``y = c + h * f(u)``, ``f(u) = u + a_2 u^2 + ... + a_d u^d``: the
  model is linear in the products ``h_j a_k``, so the free FIR filters of every
  power of the input are fitted by least squares, the rank-one structure is
  taken from their SVD, and the bilinear model is refined by Gauss-Newton.
* Wiener ``y = f(h * u)``, ``f(x) = c_0 + x + c_2 x^2 + ... + c_d x^d``: the
  filter starts from the best linear approximation (BLA, for Gaussian input
  proportional to ``h`` by Bussgang's theorem), the polynomial from least
  squares on its output, and both are refined jointly (Gauss-Newton).

The linear coefficient of ``f`` is fixed to 1 (the gain sits in ``h``), which
removes the scale ambiguity between the two blocks. The filter keeps the TC
prior of its linear start (a :class:`RegularizedVolterra` fit) through the
refinement, as a penalty (maximum a posteriori), so a long memory on a
low-pass input stays well posed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy import optimize
from sklearn.utils.validation import check_is_fitted

from ._base import SignalModel, _is_count
from ._signals import check_pairs, lti_response, resolve_dt


def _tc_penalty(reg_model, M: int, sigma2: float, gain: float = 1.0) -> np.ndarray:
    """``Pm`` with ``|Pm h|^2 = sigma2 h^T (gain^2 c1 K_tc)^-1 h`` (the TC prior as a penalty).

    ``c1, lam1`` from the linear start ``reg_model``; ``sigma2`` the residual
    variance of the block model's start (the linear fit's own includes the
    nonlinear distortion); ``K_tc^-1/2`` from :func:`_tc_root`.
    """
    hyp = reg_model.hyperparameters_[0]
    return np.sqrt(sigma2 / (gain**2 * hyp["c1"])) * _tc_root(M, hyp["lam1"])


def _tc_root(M: int, lam: float) -> np.ndarray:
    """``K_tc^-1/2`` of the unit-scale TC prior of decay ``lam`` (``M`` lags).

    ``K_tc = T diag(d) T^T`` (:func:`_tc_increments`), so ``K^-1/2`` is
    ``diag(d)^-1/2`` times the first difference ``T^-1``.
    """
    from ._regularized import _tc_increments

    d = np.maximum(_tc_increments(M, lam), 1e-300)
    Tinv = np.eye(M) - np.eye(M, k=1)
    return Tinv / np.sqrt(d)[:, None]


def _lagged(x: np.ndarray, M: int) -> np.ndarray:
    """Rows ``t = M-1 ... n-1`` of ``[x[t], x[t-1], ..., x[t-M+1]]``."""
    return sliding_window_view(x, M)[:, ::-1]


def _order(value, name: str) -> int:
    """``int(value)`` of an integer-valued ``value >= 1`` (``degree``, ``memory``)."""
    if not _is_count(value) or value < 1:
        raise ValueError(f"`{name}` must be an integer >= 1; got {value!r}.")
    return int(value)


class _Records(NamedTuple):
    """Validated single-input single-output records of a fit.

    ``U``, ``Y``: the signals, each ``(n_steps, 1)``; ``u``: the inputs as 1-D arrays;
    ``y``: the outputs with a full input history, all records in a row.
    """

    U: list
    Y: list
    u: list
    y: np.ndarray


#: The ``Parameters`` section of the one-filter models (Hammerstein, Wiener).
_ONE_FILTER_PARAMETERS = """Parameters
    ----------
    degree : int, default 3
        Degree of the static polynomial ``f``.
    memory : int, default 100
        Lags of the FIR filter ``h``.
    dt : float, default 1.0
        Sample interval of the records.
    refine : bool, default True
        Joint Gauss-Newton refinement of both blocks; False returns the start as it is."""


def _one_filter_doc(cls):
    """Put :data:`_ONE_FILTER_PARAMETERS` into the ``{parameters}`` slot of ``cls.__doc__``."""
    cls.__doc__ = cls.__doc__.replace("{parameters}", _ONE_FILTER_PARAMETERS)
    return cls


class _BlockModel(SignalModel):
    """Parameters, record checks and ``fit`` shared by the block-structured models.

    A subclass implements ``_identify(records, memories, degree)`` (the fitted
    attributes) and ``_predict_one``; ``_memories`` gives the filter lengths.
    """

    def __init__(self, degree=3, memory=100, dt=1.0, refine=True):
        self.degree = degree
        self.memory = memory
        self.dt = dt
        self.refine = refine

    def _memories(self) -> tuple:
        """Return the validated filter lengths: ``(memory,)`` for a one-filter model."""
        return (_order(self.memory, "memory"),)

    def _orders(self) -> tuple:
        """Return the validated ``(memories, degree)`` (the degree is checked first)."""
        degree = _order(self.degree, "degree")
        return self._memories(), degree

    def fit(self, U, Y):
        """Identify the filter(s) and the static polynomial from records.

        Parameters
        ----------
        U, Y : array_like (n_steps, 1) or lists of them

        Returns
        -------
        self
        """
        memories, degree = self._orders()
        # samples whose output depends on inputs inside their record
        total = sum(memories) - len(memories) + 1
        self._identify(self._records(U, Y, total), memories, degree)
        return self

    def _records(self, U, Y, M: int) -> _Records:
        Us, Ys = check_pairs(U, Y)
        if Us[0].shape[1] != 1 or Ys[0].shape[1] != 1:
            raise ValueError(
                f"{type(self).__name__} is single-input single-output; got "
                f"{Us[0].shape[1]} input(s) and {Ys[0].shape[1]} output(s)."
            )
        short = min(u.shape[0] for u in Us)
        if short < M + 1:
            raise ValueError(
                f"every record needs more than `memory` = {M} samples; the shortest has {short}."
            )
        self.dt_ = resolve_dt(self.dt)
        self.n_inputs_ = self.n_outputs_ = 1
        u = [r[:, 0] for r in Us]
        y = np.concatenate([r[M - 1 :, 0] for r in Ys])
        return _Records(Us, Ys, u, y)


@_one_filter_doc
class Hammerstein(_BlockModel):
    """Static polynomial followed by a linear FIR filter: ``y = c + h * f(u)``.

    ``f(u) = u + a_2 u^2 + ... + a_d u^d`` (``d = degree``), ``h`` an FIR
    filter of ``memory`` lags. Identified from the free filters of every input
    power (least squares; a Hammerstein system makes their matrix rank one),
    its leading singular pair, then a joint Gauss-Newton refinement of ``h``,
    ``a`` and ``c`` (``refine=True``). Only samples with a full input history
    inside their record enter the fit.

    {parameters}

    Attributes
    ----------
    kernel_ : ndarray, shape (memory, 1, 1)
        ``h``.
    poly_ : ndarray, shape (degree,)
        ``(1, a_2, ..., a_d)``: coefficients of ``u, u^2, ...``.
    output_offset_ : ndarray, shape (1,)
    n_inputs_, n_outputs_ : int
    """

    def _identify(self, data, memories, d):
        from ._regularized import RegularizedVolterra

        (M,), u, y, Us, Ys = memories, data.u, data.y, data.U, data.Y
        # the free filters of u, u^2, ..., u^d: a first-order TC fit with d inputs
        powers = [np.hstack([r ** (k + 1) for k in range(d)]) for r in Us]
        free = RegularizedVolterra(order=1, memory=M, holdout=None).fit(powers, Ys)
        H = free.kernel1_[:, 0, :]  # column k: filter of u^(k+1)
        Uh, s, Vt = np.linalg.svd(H, full_matrices=False)
        h = Uh[:, 0] * s[0] * Vt[0, 0]
        a = Vt[0] / Vt[0, 0] if abs(Vt[0, 0]) > 1e-12 * np.abs(Vt[0]).max() else Vt[0]
        # lagged powers: X[k][t, j] = u[t-j]^(k+1)
        X = [np.concatenate([_lagged(r ** (k + 1), M) for r in u]) for k in range(d)]
        fu = sum(a[k] * X[k] for k in range(d))
        c = float(np.mean(y - fu @ h))
        if self.refine:
            Pm = _tc_penalty(free, M, float(np.mean((fu @ h + c - y) ** 2)))

            def residual(p):
                h_, a_ = p[:M], np.r_[1.0, p[M : M + d - 1]]
                fu = sum(a_[k] * X[k] for k in range(d))
                return np.r_[fu @ h_ + p[-1] - y, Pm @ h_]

            def jac(p):
                h_, a_ = p[:M], np.r_[1.0, p[M : M + d - 1]]
                fu = sum(a_[k] * X[k] for k in range(d))
                cols = [X[k] @ h_ for k in range(1, d)]
                top = np.column_stack([fu] + cols + [np.ones(y.size)])
                bottom = np.hstack([Pm, np.zeros((M, d))])
                return np.vstack([top, bottom])

            p0 = np.r_[h, a[1:], c]
            p = optimize.least_squares(residual, p0, jac=jac, method="lm").x
            h, a, c = p[:M], np.r_[1.0, p[M : M + d - 1]], float(p[-1])
        self.kernel_ = h.reshape(M, 1, 1)
        self.poly_ = np.asarray(a, float)
        self.output_offset_ = np.array([c])

    def _predict_one(self, u):
        fu = sum(self.poly_[k] * u ** (k + 1) for k in range(self.poly_.size))
        return lti_response(self.kernel_, fu) + self.output_offset_


@_one_filter_doc
class Wiener(_BlockModel):
    """Linear FIR filter followed by a static polynomial: ``y = f(h * u)``.

    ``f(x) = c_0 + x + c_2 x^2 + ... + c_d x^d`` (``d = degree``), ``h`` an FIR
    filter of ``memory`` lags. The filter starts from the best linear
    approximation (a first-order :class:`RegularizedVolterra`, TC prior; for
    Gaussian input the BLA of a Wiener system is proportional to ``h``), the
    polynomial from least squares on the filtered input, and both are refined
    jointly by Gauss-Newton (``refine=True``).

    {parameters}

    Attributes
    ----------
    kernel_ : ndarray, shape (memory, 1, 1)
        ``h``.
    poly_ : ndarray, shape (degree + 1,)
        ``(c_0, 1, c_2, ..., c_d)``: coefficients of ``1, x, x^2, ...``.
    n_inputs_, n_outputs_ : int
    """

    def _identify(self, data, memories, d):
        from ._regularized import RegularizedVolterra

        (M,), u, y, Us, Ys = memories, data.u, data.y, data.U, data.Y
        bla = RegularizedVolterra(order=1, memory=M, holdout=None).fit(Us, Ys)
        h = bla.kernel1_[:, 0, 0].copy()
        L = np.concatenate([_lagged(r, M) for r in u])
        x = L @ h
        # f with its linear coefficient free first, then the gain moved into h
        V = np.vander(x, d + 1, increasing=True)
        c = np.linalg.lstsq(V, y, rcond=None)[0]
        g = c[1] if abs(c[1]) > 1e-12 * np.abs(c).max() else 1.0
        h = h * g
        c = c / g ** np.arange(d + 1)
        if self.refine:
            Pm = _tc_penalty(bla, M, float(np.mean((V @ (c * g ** np.arange(d + 1)) - y) ** 2)), g)

            def parts(p):
                h_ = p[:M]
                cc = np.r_[p[M], 1.0, p[M + 1 :]]
                return h_, cc, L @ h_

            def residual(p):
                h_, cc, x_ = parts(p)
                return np.r_[np.polynomial.polynomial.polyval(x_, cc) - y, Pm @ h_]

            def jac(p):
                _, cc, x_ = parts(p)
                df = np.polynomial.polynomial.polyval(x_, np.polynomial.polynomial.polyder(cc))
                V_ = np.vander(x_, d + 1, increasing=True)
                top = np.column_stack([df[:, None] * L, V_[:, :1], V_[:, 2:]])
                return np.vstack([top, np.hstack([Pm, np.zeros((M, d))])])

            p0 = np.r_[h, c[0], c[2:]]
            p = optimize.least_squares(residual, p0, jac=jac, method="lm").x
            h, c = p[:M], np.r_[p[M], 1.0, p[M + 1 :]]
        self.kernel_ = h.reshape(M, 1, 1)
        self.poly_ = np.asarray(c, float)
        self.bla_ = bla

    def _predict_one(self, u):
        x = lti_response(self.kernel_, u)
        return np.polynomial.polynomial.polyval(x, self.poly_)


def _tc_filter_penalty(g: np.ndarray, lam: float, sigma2: float) -> np.ndarray:
    """TC-prior penalty ``Pm`` of one filter, scale from the filter's own energy.

    ``K = c K_tc(lam)`` with ``c = |g|^2 / trace(K_tc)`` (the prior's expected
    energy equals that of the start ``g``), ``|Pm g|^2 = sigma2 g^T K^-1 g``.
    """
    M = g.size
    tr = float(np.sum(lam ** np.arange(M, dtype=float)))
    c = max(float(g @ g), 1e-300) / tr
    return np.sqrt(sigma2 / c) * _tc_root(M, lam)


def _levenberg_marquardt(residual, jac, p, max_iter=50, rtol=1e-10):
    """Minimize ``|residual(p)|^2`` by Levenberg-Marquardt on the normal equations.

    ``J^T J`` is ``p x p``: much cheaper than a QR factorization of the tall
    Jacobian (MINPACK) when there are many more samples than parameters.
    Marquardt's scaling ``mu diag(J^T J)``; a step is kept only if it lowers the cost.
    """
    r = residual(p)
    cost = float(r @ r)
    mu = 1e-3
    for _ in range(max_iter):
        J = jac(p)
        A, g = J.T @ J, J.T @ r
        D = np.maximum(np.diag(A), 1e-12 * max(float(np.max(np.diag(A))), 1e-300))
        while True:
            try:
                step = -np.linalg.solve(A + mu * np.diag(D), g)
            except np.linalg.LinAlgError:
                step = None
            if step is not None:
                r_new = residual(p + step)
                c_new = float(r_new @ r_new)
                if np.isfinite(c_new) and c_new < cost:
                    break
            mu *= 10.0
            if mu > 1e12:
                return p
        small = np.linalg.norm(step) <= 1e-8 * (np.linalg.norm(p) + 1e-8)
        p, r, gain = p + step, r_new, cost - c_new
        cost, mu = c_new, max(mu / 10.0, 1e-12)
        if small or (gain <= rtol * cost and mu <= 1e-3):
            break
    return p


class WienerHammerstein(_BlockModel):
    """FIR filter, static polynomial, FIR filter in series: ``y = c + g2 * f(g1 * u)``.

    ``f(x) = x + c_2 x^2 + ... + c_d x^d`` (``d = degree``; the linear
    coefficient is 1, the gain sits in the filters), ``g1`` an FIR filter of
    ``memory[0]`` lags before the nonlinearity and ``g2`` one of ``memory[1]``
    lags after it. The model has ``m1 + m2 + d`` unknowns; its Volterra kernels
    are ``h1 = g2 * g1`` and, for ``d >= 2``,
    ``h2[a, b] = c_2 sum_k g2[k] g1[a - k] g1[b - k]`` (memory ``m1 + m2 - 1``).

    Identification (``refine=True``): two starts, a :class:`Wiener` model
    (``g1`` from the best linear approximation, ``g2`` a unit pulse) and a
    :class:`Hammerstein` model (``g1`` a unit pulse, ``g2`` and ``f`` from the
    rank-one structure of the free per-power filters), each refined jointly
    (all of ``g1``, ``g2``, ``f`` and ``c``) by Levenberg-Marquardt on the
    output error with the exact Jacobian; the refined start with the smaller
    training cost is kept. Each filter carries a TC-prior penalty (decay of the
    BLA's marginal-likelihood fit, scale from the filter's start), which keeps
    long memories on band-limited inputs well posed. Only samples whose
    output depends on inputs inside their record (``t >= m1 + m2 - 2``) enter
    the fit. The split of the dynamics between the two filters is unique up
    to a common gain only when both are needed; the filters are reported with
    ``|g1| = 1`` and the largest tap of ``g1`` positive (the invariant
    quantities are the kernels ``h1``, ``h2``: :meth:`volterra_kernels`).

    Parameters
    ----------
    degree : int, default 3
        Degree of the static polynomial.
    memory : int or (int, int), default 50
        Lags of ``g1`` and ``g2`` (one integer: both).
    dt : float, default 1.0
        Sample interval of the records.
    refine : bool, default True
        Joint refinement of both starts; False returns the better start as it is.

    Attributes
    ----------
    kernel_in_ : ndarray, shape (m1, 1, 1)
        ``g1``, the filter before the nonlinearity.
    kernel_out_ : ndarray, shape (m2, 1, 1)
        ``g2``, the filter after it.
    poly_ : ndarray, shape (degree,)
        ``(1, c_2, ..., c_d)``: coefficients of ``x, x^2, ...``.
    output_offset_ : ndarray, shape (1,)
    start_ : str
        ``"wiener"`` or ``"hammerstein"``: the start that was kept.
    cost_ : dict
        Training mean squared output error of each refined start.
    n_inputs_, n_outputs_ : int

    Notes
    -----
    Cost: each Levenberg-Marquardt iteration forms the ``n x (m1 + m2 + d)``
    Jacobian, whose ``g1`` block is ``m1`` FIR filterings of length ``n`` by
    ``g2`` (``O(n m1 m2)``), and solves the normal equations
    (``O(n (m1 + m2)^2)``); memory ``O(n (m1 + m2))``. The two starts cost a
    :class:`Wiener` and a :class:`Hammerstein` fit.
    """

    def __init__(self, degree=3, memory=50, dt=1.0, refine=True):
        super().__init__(degree=degree, memory=memory, dt=dt, refine=refine)

    def _memories(self):
        """Return the validated ``(m1, m2)``: the lags of ``g1`` and ``g2``."""
        mem = self.memory
        pair = (mem, mem) if np.ndim(mem) == 0 else tuple(np.asarray(mem, dtype=object).ravel())
        if len(pair) != 2 or not all(_is_count(m) and m >= 1 for m in pair):
            raise ValueError(
                f"`memory` must be an integer >= 1 or a pair of them (lags of g1, g2); got {mem!r}."
            )
        return int(pair[0]), int(pair[1])

    def _orders(self):
        memories = self._memories()  # the pair is checked before the degree
        return memories, _order(self.degree, "degree")

    def _identify(self, data, memories, d):
        (m1, m2), u, y = memories, data.u, data.y
        L = m1 + m2 - 1
        ys = [r[L - 1 :, 0] for r in data.Y]
        starts = self._starts(data.U, data.Y, m1, m2, d)
        best = None
        self.cost_ = {}
        for name, (g1, g2, a, c, lam) in starts.items():
            if self.refine:
                g1, g2, a, c = self._refine(u, ys, g1, g2, a, c, lam, L)
            cost = float(np.mean((self._output(u, g1, g2, a, c, L) - y) ** 2))
            self.cost_[name] = cost
            if best is None or cost < best[0]:
                best = (cost, name, g1, g2, a, c)
        _, self.start_, g1, g2, a, c = best
        # gauge: |g1| = 1, largest tap of g1 positive (g1 -> s g1, g2 -> g2 / s,
        # c_k -> c_k / s^(k-1) leaves the model unchanged)
        s = float(np.linalg.norm(g1))
        s = s if s > 0 else 1.0
        s *= np.sign(g1[np.argmax(np.abs(g1))]) or 1.0
        g1, g2 = g1 / s, g2 * s
        a = a * s ** np.arange(d, dtype=float)
        self.kernel_in_ = g1.reshape(m1, 1, 1)
        self.kernel_out_ = g2.reshape(m2, 1, 1)
        self.poly_ = np.asarray(a, float)
        self.output_offset_ = np.array([float(c)])

    def _starts(self, U, Y, m1, m2, d):
        """Wiener and Hammerstein starts as ``(g1, g2, poly, offset, lam)``."""
        wie = Wiener(degree=d, memory=m1, dt=self.dt, refine=True).fit(U, Y)
        lam = float(wie.bla_.hyperparameters_[0]["lam1"])
        pulse1, pulse2 = np.zeros(m1), np.zeros(m2)
        pulse1[0] = pulse2[0] = 1.0
        ham = Hammerstein(degree=d, memory=m2, dt=self.dt, refine=True).fit(U, Y)
        return {
            "wiener": (wie.kernel_[:, 0, 0], pulse2, wie.poly_[1:], wie.poly_[0], lam),
            "hammerstein": (
                pulse1,
                ham.kernel_[:, 0, 0],
                ham.poly_,
                float(ham.output_offset_[0]),
                lam,
            ),
        }

    @staticmethod
    def _output(u, g1, g2, a, c, L):
        out = []
        for r in u:
            x = np.convolve(r, g1)[: r.size]
            v = np.polynomial.polynomial.polyval(x, np.r_[0.0, a])
            out.append(np.convolve(v, g2)[L - 1 : r.size])
        return np.concatenate(out) + c

    def _refine(self, u, ys, g1, g2, a, c, lam, L):
        from scipy.signal import oaconvolve

        m1, m2, d = g1.size, g2.size, a.size
        y = np.concatenate(ys)
        sigma2 = float(np.mean((self._output(u, g1, g2, a, c, L) - y) ** 2))
        # weak priors (about one sample's worth per lag against n data rows)
        P1 = _tc_filter_penalty(g1, lam, sigma2) if m1 > 1 else None
        P2 = _tc_filter_penalty(g2, lam, sigma2) if m2 > 1 else None

        def split(p):
            return p[:m1], p[m1 : m1 + m2], np.r_[1.0, p[m1 + m2 : m1 + m2 + d - 1]], p[-1]

        def pen(p):
            g1_, g2_ = p[:m1], p[m1 : m1 + m2]
            parts = [P @ g for P, g in ((P1, g1_), (P2, g2_)) if P is not None]
            return np.concatenate(parts) if parts else np.zeros(0)

        def residual(p):
            g1_, g2_, a_, c_ = split(p)
            return np.r_[self._output(u, g1_, g2_, a_, c_, L) - y, pen(p)]

        def jac(p):
            g1_, g2_, a_, _ = split(p)
            da = np.polynomial.polynomial.polyder(np.r_[0.0, a_])
            blocks = []
            for r in u:
                n = r.size
                x = np.convolve(r, g1_)[:n]
                v = np.polynomial.polynomial.polyval(x, np.r_[0.0, a_])
                fp = np.polynomial.polynomial.polyval(x, da)
                # d y / d g1[j] = g2 * (f'(x) u[. - j])
                Ush = _lagged(np.r_[np.zeros(m1 - 1), r], m1)
                J1 = oaconvolve(fp[:, None] * Ush, g2_[:, None], axes=0)[L - 1 : n]
                J2 = _lagged(v, m2)[m1 - 1 :]
                Jp = [np.convolve(x ** (k + 1), g2_)[L - 1 : n] for k in range(1, d)]
                blocks.append(np.column_stack([J1, J2] + Jp + [np.ones(n - L + 1)]))
            top = np.vstack(blocks)
            rows = []
            if P1 is not None:
                rows.append(np.hstack([P1, np.zeros((m1, top.shape[1] - m1))]))
            if P2 is not None:
                rows.append(
                    np.hstack([np.zeros((m2, m1)), P2, np.zeros((m2, top.shape[1] - m1 - m2))])
                )
            return np.vstack([top] + rows)

        # gauge: g1 -> s g1, g2 -> g2 / s, c_k -> c_k / s^(k-1) leaves the model
        # unchanged; a residual row holds |g1|^2 at its start value (zero at the
        # solution, so its weight biases nothing)
        s0 = max(float(g1 @ g1), 1e-300)
        w = np.sqrt(max(sigma2 * y.size, 1e-300)) / s0

        def res_gauged(p):
            return np.r_[residual(p), w * (p[:m1] @ p[:m1] - s0)]

        def jac_gauged(p):
            row = np.zeros(p.size)
            row[:m1] = 2.0 * w * p[:m1]
            return np.vstack([jac(p), row])

        p = _levenberg_marquardt(res_gauged, jac_gauged, np.r_[g1, g2, a[1:], c])
        g1, g2, a, c = split(p)
        return g1, g2, a, float(c)

    def volterra_kernels(self):
        """First- and second-order Volterra kernels of the identified model.

        Returns
        -------
        h1 : ndarray, shape (m1 + m2 - 1,)
            ``g2 * g1``.
        h2 : ndarray, shape (m1 + m2 - 1, m1 + m2 - 1)
            ``c_2 sum_k g2[k] g1[a - k] g1[b - k]`` (zeros for ``degree=1``).
        """
        check_is_fitted(self)
        g1, g2 = self.kernel_in_[:, 0, 0], self.kernel_out_[:, 0, 0]
        L = g1.size + g2.size - 1
        G = np.zeros((g2.size, L))
        for k in range(g2.size):
            G[k, k : k + g1.size] = g1
        c2 = self.poly_[1] if self.poly_.size > 1 else 0.0
        return np.convolve(g1, g2), c2 * np.einsum("k,ka,kb->ab", g2, G, G)

    def _predict_one(self, u):
        x = lti_response(self.kernel_in_, u)
        v = np.polynomial.polynomial.polyval(x, np.r_[0.0, self.poly_])
        return lti_response(self.kernel_out_, v) + self.output_offset_

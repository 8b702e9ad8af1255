"""Gaussian-process core shared by Kriging and both co-Kriging levels.

One numerical path for every Gaussian-process fit in romkit (dissertation
Sec. 2.1, 2.3.2-2.3.3): correlation functions with their derivatives, the
polynomial trend, the concentrated (profile) likelihood, or the restricted
one of the error contrasts (``reml``), with generalized
least squares for the trend and analytic gradients with respect to
``log(theta)``, DACE's nugget ladder, the multi-start L-BFGS-B maximization,
Dubrule's closed-form leave-one-out, and the choice of BLAS threads by
problem size. :class:`romkit.Kriging` is a thin estimator around it;
:class:`romkit.CoKriging` uses it for the cheap level, the difference level
and ``rho="mle"``, where the scaled cheap prediction is one more trend column
(per output) of the difference level (Le Gratiet 2013), so ``rho`` is a GLS
coefficient with the same likelihood, variance floor and gradients.

Notation (all on normalized data): ``R = Psi + nugget * I`` (n x n),
``R = L L^T``, ``F`` the trend matrix (n x p), ``F~ = L^-1 F = Q G`` (thin QR),
``y~ = L^-1 y``, ``beta = G^-1 Q^T y~`` (generalized least squares),
``r = y~ - F~ beta``, ``sigma2 = |r|^2 / n`` and ``alpha = L^-T r``. With an
extra per-output column ``c_j`` (``rho="mle"``), ``y~_j`` and ``c~_j = L^-1 c_j``
are first projected off ``Q`` (Frisch-Waugh), ``rho_j`` is their regression
coefficient and ``y~_j - rho_j c~_j`` takes the place of ``y~_j``.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import linalg
from scipy.linalg import blas, lapack
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from sklearn.utils import check_random_state

from romkit._param_validation import Interval, check_scalar
from romkit._warn import user_stacklevel
from romkit.exceptions import IllConditionedWarning, ThetaBoundWarning
from romkit.utils import check_array, check_numeric, check_same_rows  # noqa: F401 - re-exported

__all__ = [
    "CORRS",
    "GPFit",
    "IllConditionedWarning",
    "Noise",
    "OptimizationRun",
    "ThetaBoundWarning",
    "blas_threads",
    "correlation",
    "fit_at",
    "gradient",
    "loo_residuals",
    "maximize_likelihood",
    "n_trend_terms",
    "nugget_ladder",
    "trend_matrix",
    "trend_powers",
]

CORRS = ("gauss", "matern52", "exp")
EPS = np.finfo(float).eps
MAX_NUGGET = 1e-1  # R + 0.1 I is always numerically positive definite
_SQRT5 = math.sqrt(5.0)
#: isotropic scan points per decade of the theta bounds (9 points over 1e-3 .. 1e2)
SCAN_PER_DECADE = 1.6
#: below this many samples a fit runs with one BLAS thread (see blas_threads); measured
#: crossover on 2 cores (benchmarks/README.md): one thread 1.35x faster at n = 1500, two
#: threads 1.4x faster at n = 2000, log-interpolated ratio 1 at ~1750
THREADED_MIN_SAMPLES = 1750
#: the extra starts of :func:`maximize_likelihood` are log-uniform within this factor of the first
START_SPREAD = 10.0
#: an L-BFGS-B run of :func:`maximize_likelihood` stops when its line search asks for a point
#: within this distance (max norm, in log(theta)) of the current iterate: theta is then fixed
#: to 8 digits and the computed likelihood varies by rounding more than by the step (at a
#: condition number ~1e15 the line searches probed steps of 1e-10 for up to 80 evaluations)
XTOL = 1e-8
#: rows per block where an n x n temporary is avoided (matern52 correlation, gradients)
_ROWS = 256


@dataclass(frozen=True)
class OptimizationRun:
    """One L-BFGS-B run of the likelihood maximization.

    Attributes
    ----------
    theta_start : numpy.ndarray
        Starting correlation parameters, shape (n_features,).
    theta : numpy.ndarray
        Final correlation parameters of this run. With a noise model
        (``Kriging(noise=...)``) both carry one more entry, the noise parameter
        (the noise-to-process variance ratio, or the process variance of known
        noise, on normalized data).
    log_likelihood : float
        Concentrated log-likelihood at ``theta`` (normalized data, summed over outputs).
    n_evaluations : int
        Likelihood (and gradient) evaluations used.
    converged : bool
        Whether L-BFGS-B reported success.
    message : str
        L-BFGS-B status message.
    """

    theta_start: np.ndarray
    theta: np.ndarray
    log_likelihood: float
    n_evaluations: int
    converged: bool
    message: str


# --------------------------------------------------------------------------
# threads
# --------------------------------------------------------------------------
_CONTROLLER = []


def blas_threads(n_samples: int):
    """Context manager choosing the BLAS threads of a fit by its size.

    Below :data:`THREADED_MIN_SAMPLES` samples the factorizations are too small
    for a second thread to pay for its synchronization (measured on 2 cores:
    n = 500, d = 5 fits took 2.5x longer with two OpenBLAS threads than with
    one; ``benchmarks/bench_kriging.py --threads-scan`` measures the
    crossover), so the fit runs single-threaded; above it the library default
    is kept. Uses threadpoolctl (a scikit-learn dependency); if the threading
    library cannot be controlled the call is a no-op.

    Parameters
    ----------
    n_samples : int
        Size of the correlation matrix.

    Returns
    -------
    contextlib.AbstractContextManager
    """
    if n_samples >= THREADED_MIN_SAMPLES:
        return contextlib.nullcontext()
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    ctl = _CONTROLLER[0]
    if all(info.get("num_threads", 1) <= 1 for info in ctl.info() if info["user_api"] == "blas"):
        return contextlib.nullcontext()
    return ctl.limit(limits=1, user_api="blas")


# --------------------------------------------------------------------------
# trend
# --------------------------------------------------------------------------
def trend_powers(poly: int, n_features: int) -> np.ndarray:
    """Exponents of all monomials of total order <= ``poly`` in ``n_features`` variables.

    Parameters
    ----------
    poly : int
        Total polynomial order (0, 1, 2 or 3).
    n_features : int
        Number of input variables.

    Returns
    -------
    numpy.ndarray
        Integer array of shape (n_terms, n_features); row ``t`` holds the
        exponents of monomial ``t`` (constant first, then by increasing order).
    """
    rows = []
    for order in range(poly + 1):
        for combo in itertools.combinations_with_replacement(range(n_features), order):
            row = np.zeros(n_features, dtype=int)
            for k in combo:
                row[k] += 1
            rows.append(row)
    return np.array(rows, dtype=int).reshape(len(rows), n_features)


def n_trend_terms(poly: int, n_features: int) -> int:
    """Count the trend terms of a total-order ``poly`` polynomial: C(n_features + poly, poly).

    Parameters
    ----------
    poly : int
        Total polynomial order.
    n_features : int
        Number of input variables.

    Returns
    -------
    int
    """
    return math.comb(int(n_features) + int(poly), int(poly))


def trend_matrix(Xn: np.ndarray, powers: np.ndarray) -> np.ndarray:
    """Evaluate the monomials ``powers`` at the (normalized) points ``Xn``.

    Parameters
    ----------
    Xn : numpy.ndarray of shape (n, d)
    powers : numpy.ndarray of shape (p, d)
        As returned by :func:`trend_powers`.

    Returns
    -------
    numpy.ndarray of shape (n, p)
    """
    n = Xn.shape[0]
    F = np.ones((n, powers.shape[0]))
    for t, row in enumerate(powers):
        for k in np.flatnonzero(row):
            F[:, t] *= Xn[:, k] ** row[k]
    return F


def check_poly(value, name: str, owner: str) -> int:
    """Validate a trend order: an int in {0, 1, 2, 3} (shared by Kriging and CoKriging)."""
    return check_scalar(value, name, Interval(int, 0, 3), owner=owner)


#: constraint of the ``random_state`` of Kriging and CoKriging (seed of the extra starts)
RANDOM_STATE = [None, Interval(int, 0, 2**32 - 1), np.random.RandomState, np.random.Generator]


def as_generator(random_state):
    """Return the random generator of a validated ``random_state`` (:data:`RANDOM_STATE`).

    Seeds and ``None`` go through scikit-learn's ``check_random_state`` (a
    ``RandomState``, so seeded fits keep their starting points); a numpy
    ``Generator`` is used as given.
    """
    if isinstance(random_state, np.random.Generator):
        return random_state
    return check_random_state(random_state)


def broadcast_theta(value, name: str, d: int, *, owner: str | None = None) -> np.ndarray:
    """Return a scalar or one value per feature as a float array of shape ``(d,)``."""
    arr = check_array(value, name, ndim=(0, 1)).ravel()
    if arr.size == 1:
        return np.full(d, float(arr[0]))
    if arr.size != d:
        head = f"The `{name}` parameter of {owner}" if owner else f"`{name}`"
        raise ValueError(
            f"{head} must be a scalar or have one entry per feature ({d}); got {arr.size} entries."
        )
    return arr.astype(float)


def check_theta_bounds(theta_bounds, d: int, owner: str):
    """Validate ``theta_bounds`` (a pair ``(low, high)``, scalars or one per feature).

    The one check of Kriging and co-Kriging, so that each names itself in the
    message.

    Returns
    -------
    lo, hi : numpy.ndarray of shape (d,)
        With ``0 < lo <= hi``.
    """
    try:
        lo, hi = theta_bounds
    except (TypeError, ValueError):
        raise ValueError(
            f"The `theta_bounds` parameter of {owner} must be a pair (low, high). "
            f"Got {theta_bounds!r} instead."
        ) from None
    lo = broadcast_theta(lo, "theta_bounds[0]", d, owner=owner)
    hi = broadcast_theta(hi, "theta_bounds[1]", d, owner=owner)
    if np.any(lo <= 0) or np.any(hi < lo):
        raise ValueError(
            f"The `theta_bounds` parameter of {owner} must satisfy 0 < low <= high. "
            f"Got {theta_bounds!r} instead."
        )
    return lo, hi


def check_theta(value, name: str, d: int, owner: str) -> np.ndarray:
    """Return a fixed theta (scalar or one per feature) after checking every entry is > 0."""
    theta = broadcast_theta(value, name, d, owner=owner)
    if np.any(theta <= 0):
        raise ValueError(f"The `{name}` parameter of {owner} must be > 0. Got {value!r} instead.")
    return theta


def mean_std(A: np.ndarray, *, unit_if_zero: bool = False):
    """Column means and standard deviations (``ddof=1``) without overflow or underflow.

    The deviations are scaled by their largest magnitude before squaring, so data of
    order 1e200 or 1e-300 get a finite, nonzero std (``A.std`` returns inf or 0 there,
    which turned into NaN predictions or a misleading singular-matrix error). With
    ``unit_if_zero`` a zero std (constant column) is replaced by 1.
    """
    mean = A.mean(axis=0)
    dev = A - mean
    scale = np.max(np.abs(dev), axis=0)
    safe = np.where(scale > 0, scale, 1.0)
    std = safe * np.sqrt(np.sum((dev / safe) ** 2, axis=0) / max(A.shape[0] - 1, 1))
    std = np.where(scale > 0, std, 0.0)
    if unit_if_zero:
        std = np.where(std > 0, std, 1.0)
    return mean, std


def nugget_ladder(n: int, nugget) -> list[float]:
    """Nuggets to try in turn.

    ``[nugget]`` if fixed, else DACE's ``(10 + n) eps`` times ``10**k`` up to ``MAX_NUGGET``.
    """
    if nugget is not None:
        return [float(nugget)]
    base = (10 + n) * EPS
    return [base * 10.0**i for i in range(int(np.ceil(np.log10(MAX_NUGGET / base))) + 1)]


# --------------------------------------------------------------------------
# correlation functions
# --------------------------------------------------------------------------
def correlation(
    A: np.ndarray, B: np.ndarray | None, theta: np.ndarray, corr: str, *, derivative: bool = True
):
    """Correlation matrix between rows of ``A`` and rows of ``B`` (``B=None``: A with itself).

    Returns ``(Psi, G)`` where, for the squared-distance kernels (gauss,
    matern52), ``dPsi/dlog(theta_k) = theta_k * (a_k - b_k)^2 * G``; for "exp",
    or with ``derivative=False``, ``G`` is ``None``. ``Psi`` is computed in
    place in the distance array (one n x m array; matern52 works by row blocks),
    so a training fit holds one n x n array here.
    """
    if corr == "exp":
        d1 = cdist(A * theta, A * theta if B is None else B * theta, "cityblock")
        np.negative(d1, out=d1)
        return np.exp(d1, out=d1), None
    s = np.sqrt(theta)
    As = A * s
    d2 = cdist(As, As if B is None else B * s, "sqeuclidean")
    if corr == "gauss":
        np.negative(d2, out=d2)
        psi = np.exp(d2, out=d2)
        return psi, (-psi if derivative else None)
    G = np.empty_like(d2) if derivative else None
    for a in range(0, d2.shape[0], _ROWS):
        blk = d2[a : a + _ROWS]
        h = np.sqrt(blk)
        e = np.exp(-_SQRT5 * h)
        if derivative:
            G[a : a + _ROWS] = -(5.0 / 6.0) * (1.0 + _SQRT5 * h) * e
        blk[...] = (1.0 + _SQRT5 * h + (5.0 / 3.0) * blk) * e
    return d2, G


def _matern_derivative_rows(Xn, theta, rows):
    """Rows ``rows`` of matern52's ``G`` (see :func:`correlation`) of the training matrix."""
    s = np.sqrt(theta)
    h = np.sqrt(cdist(Xn[rows] * s, Xn * s, "sqeuclidean"))
    return -(5.0 / 6.0) * (1.0 + _SQRT5 * h) * np.exp(-_SQRT5 * h)


# Largest order of a multi-threaded LAPACK ``dpotrf`` or BLAS ``dsyrk`` call. OpenBLAS's
# threaded ``dsyrk`` (level3_syrk_threaded.c, also the trailing update inside its threaded
# ``dpotrf``) fails on large matrices, as several reports in OpenBLAS's issue tracker
# describe. Measured on a 2-core SkylakeX machine, 2 threads: scipy's ``dpotrf``
# (OpenBLAS 0.3.30) segfaults at n = 16,000 (not at 12,000) on the lower triangle; on
# the upper one it segfaulted in one run and in another returned a wrong factor
# (info > 0 on a positive definite matrix); ``numpy.linalg.cholesky`` (numpy's
# OpenBLAS 0.3.31) ran in one run and segfaulted in another.
# ``dsyrk`` of order 15,904 segfaults with k >= 384 and runs with k <= 320, and runs at
# order 14,000 with k = 4096, consistent with one thread's share of the rows times the
# k-blocking overrunning a fixed packing buffer. ``dgemm`` and ``dtrsm`` (other drivers) ran
# at every size tried. Larger matrices are factorized by :func:`potrf_lower`'s blocked
# Cholesky, whose threaded ``dpotrf``/``dsyrk`` calls stay at or below this order.
POTRF_THREADED_MAX = 8192

_RAW = {}


def _raw_lapack():
    """``ctypes`` callables of scipy's BLAS/LAPACK ``dpotrf``, ``dtrsm``, ``dsyrk``, ``dgemm``.

    Taken from the function pointers scipy exports in :mod:`scipy.linalg.cython_blas`
    and :mod:`scipy.linalg.cython_lapack` (the library scipy.linalg itself calls), so
    that they run on sub-blocks of one array in place, with its leading dimension
    (scipy's Python wrappers copy a non-contiguous block). ``None`` when they are not
    available with the expected signature (32-bit ``int`` arguments).
    """
    if "fns" in _RAW:
        return _RAW["fns"]
    fns = None
    try:
        import ctypes

        from scipy.linalg import cython_blas, cython_lapack

        # private prototypes (the shared ctypes.pythonapi attributes are left as they are)
        api = ctypes.pythonapi
        get = ctypes.PYFUNCTYPE(ctypes.c_void_p, ctypes.py_object, ctypes.c_char_p)(
            ("PyCapsule_GetPointer", api)
        )
        cname = ctypes.PYFUNCTYPE(ctypes.c_char_p, ctypes.py_object)(("PyCapsule_GetName", api))
        c, p = ctypes.c_char_p, ctypes.c_void_p  # characters; int/double/array pointers
        # argument kinds: c char*, i int*, d double* (scalar or array)
        spec = {
            "dpotrf": (cython_lapack, "cidii"),
            "dtrsm": (cython_blas, "cccciiddidi"),
            "dsyrk": (cython_blas, "cciiddiddi"),
            "dgemm": (cython_blas, "cciiiddididdi"),
        }
        fns = {}
        for name, (module, kinds) in spec.items():
            cap = module.__pyx_capi__[name]
            sig = cname(cap).decode()
            args = [a.strip() for a in sig[sig.index("(") + 1 : sig.rindex(")")].split(",")]
            kind = {"char *": "c", "int *": "i"}
            found = "".join(kind.get(a, "d" if a.endswith("_d *") else "?") for a in args)
            if not sig.startswith("void (") or found != kinds:
                raise TypeError(f"{name}: unexpected signature {sig}")
            proto = ctypes.CFUNCTYPE(None, *[c if k == "c" else p for k in kinds])
            fns[name] = proto(get(cap, cname(cap)))
    except (ImportError, AttributeError, KeyError, TypeError, ValueError):
        fns = None
    _RAW["fns"] = fns
    return fns


#: Order of the diagonal blocks of :func:`potrf_lower`'s blocked Cholesky (at most
#: ``POTRF_THREADED_MAX``). Measured at n = 20,000 on 2 cores (``benchmarks/bench_scale.py
#: --factorizations``): 2048 30-33 s, 4096 35 s, a recursive halving 34 s; one thread 59 s.
POTRF_BLOCK = 2048


def _potrf_blocked(A: np.ndarray, fns, threaded_max: int, block: int) -> int:
    """Lower Cholesky factor of the F-ordered ``A`` in place, right-looking by blocks; ``info``.

    For each diagonal block ``A11`` of order ``block``, with the panel ``A21`` below it
    and the trailing matrix ``A22``: ``A11 = L11 L11^T`` (``dpotrf``),
    ``A21 <- A21 L11^-T`` (``dtrsm``) and ``A22 <- A22 - A21 A21^T`` (lower triangle:
    ``dsyrk`` on diagonal blocks of order <= ``threaded_max``, ``dgemm`` below them, by
    recursive halving of ``A22``). Every call is a multi-threaded LAPACK/BLAS-3 call on
    a sub-block of ``A`` (its address and leading dimension, no copy). ``info`` as
    LAPACK's: 0, or the order of the first leading minor that is not positive definite.
    The strict upper triangle is left as it was.
    """
    import ctypes

    n = A.shape[0]
    base, item = A.ctypes.data, A.itemsize
    ld = ctypes.c_int(n)
    ref = ctypes.byref

    def at(i, j):  # address of A[i, j] (Fortran order)
        return ctypes.c_void_p(base + item * (i + j * n))

    def num(v):
        return ref(ctypes.c_int(v))

    one, minus = ref(ctypes.c_double(1.0)), ref(ctypes.c_double(-1.0))
    potrf, trsm, syrk, gemm = (fns[k] for k in ("dpotrf", "dtrsm", "dsyrk", "dgemm"))

    def update(o, m, c, k):  # A[o:o+m, o:o+m] -= A[o:o+m, c:c+k] A[o:o+m, c:c+k]^T (lower)
        if m <= threaded_max:
            syrk(b"L", b"N", num(m), num(k), minus, at(o, c), ref(ld), one, at(o, o), ref(ld))
            return
        h = m // 2
        update(o, h, c, k)
        gemm(b"N", b"T", num(m - h), num(h), num(k), minus, at(o + h, c), ref(ld),
             at(o, c), ref(ld), one, at(o + h, o), ref(ld))  # fmt: skip
        update(o + h, m - h, c, k)

    info = ctypes.c_int(0)
    block = max(1, min(int(block), threaded_max))
    for j in range(0, n, block):
        jb = min(block, n - j)
        potrf(b"L", num(jb), at(j, j), ref(ld), ref(info))
        if info.value:
            return j + info.value
        m = n - j - jb
        if m:
            trsm(b"R", b"L", b"T", b"N", num(m), num(jb), one, at(j, j), ref(ld),
                 at(j + jb, j), ref(ld))  # fmt: skip
            update(j + jb, m, j, jb)
    return 0


def potrf_lower(R: np.ndarray):
    """In-place lower Cholesky factor ``(L, info)`` of the Fortran-ordered ``R``.

    LAPACK's ``dpotrf`` (upper triangle zeroed) up to ``POTRF_THREADED_MAX`` rows.
    Above, a blocked right-looking Cholesky (:func:`_potrf_blocked`) built from
    multi-threaded ``dtrsm``/``dsyrk``/``dgemm`` calls and ``dpotrf`` on diagonal
    blocks of ``POTRF_BLOCK`` rows, in place on ``R``: it uses every BLAS thread
    without OpenBLAS's threaded ``dpotrf`` and ``dsyrk`` on large matrices, which can
    crash the process. If scipy's BLAS function pointers are not available, the
    factorization runs as one ``dpotrf`` call with one BLAS thread.

    Parameters
    ----------
    R : numpy.ndarray of shape (n, n)
        Symmetric positive definite matrix, float64; its lower triangle is read. A
        Fortran-ordered array is overwritten (a C-ordered one is copied first).

    Returns
    -------
    L : numpy.ndarray of shape (n, n)
        Lower Cholesky factor (strict upper triangle zero), ``R`` itself when it was
        Fortran-ordered float64.
    info : int
        0 on success; ``k > 0`` if the leading minor of order ``k`` is not positive
        definite (``L`` is then incomplete).
    """
    if R.ndim != 2 or R.shape[0] != R.shape[1]:
        raise ValueError(f"potrf_lower: `R` must be a square matrix, got shape {R.shape}")
    limit = int(POTRF_THREADED_MAX)
    if R.shape[0] <= limit:
        return lapack.dpotrf(R, lower=1, clean=1, overwrite_a=1)
    fns = _raw_lapack()
    if fns is None:
        from threadpoolctl import threadpool_limits  # a dependency of scikit-learn

        with threadpool_limits(limits=1, user_api="blas"):
            return lapack.dpotrf(R, lower=1, clean=1, overwrite_a=1)
    A = R if R.dtype == np.float64 and R.flags.f_contiguous else np.asfortranarray(R, float)
    info = _potrf_blocked(A, fns, limit, POTRF_BLOCK)
    n, step = A.shape[0], 512
    for a in range(0, n, step):  # zero the strict upper triangle, by column blocks
        b = min(n, a + step)
        A[:a, a:b] = 0.0
        A[a:b, a:b] = np.tril(A[a:b, a:b])
    return A, info


def cholesky(Psi: np.ndarray, nugget):
    """Lower Cholesky factor of ``Psi + diag(nugget)`` or ``None`` if not positive definite.

    ``nugget`` is a scalar or one value per row (a nugget plus noise variances).
    ``Psi`` is symmetric, so its transpose (a Fortran-ordered view) is copied
    once and factorized in place: one new n x n array.
    """
    R = np.array(Psi.T, order="F")
    R.flat[:: R.shape[0] + 1] += nugget
    c, info = potrf_lower(R)
    if info != 0 or not np.all(np.isfinite(np.diag(c))):
        return None
    return c


# --------------------------------------------------------------------------
# likelihood
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Noise:
    """Noise model of a fit: one extra log-parameter ``eta`` beside ``log(theta)``.

    ``mode="ratio"``: ``R = Psi + exp(eta) * base`` with the process variance
    profiled out (``exp(eta)`` is the noise-to-signal variance ratio; ``base`` is
    ones for homoscedastic noise). ``mode="known"``: the noise variances
    ``base`` (normalized units) are known and ``exp(eta)`` is the process
    variance ``s``, so ``K = s (Psi + base / s)`` and the likelihood is not
    concentrated in ``s``. ``lo``/``hi`` bound ``exp(eta)``; ``start`` is its
    starting value.
    """

    mode: str
    base: np.ndarray
    lo: float
    hi: float
    start: float

    def diagonal(self, eta: float) -> np.ndarray:
        """Noise added to the diagonal of ``R`` at ``exp(eta)``."""
        v = math.exp(eta)
        return self.base * v if self.mode == "ratio" else self.base / v


@dataclass
class GPFit:
    """Everything computed at one theta.

    ``rho`` holds the GLS coefficients of the extra per-output trend columns
    (``None`` without them); ``resid`` is the whitened residual ``r``;
    ``noise_diag`` the noise part of the diagonal of ``R`` (``None`` without a
    noise model) and ``nugget`` the nugget of the ladder on top of it.
    """

    L: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    beta: np.ndarray
    resid: np.ndarray
    sigma2: np.ndarray
    logdet: float
    loglik: float
    nugget: float
    Psi: np.ndarray
    obj_var: np.ndarray  # process variance per output as seen by the objective
    rho: np.ndarray | None = None
    noise: Noise | None = None
    noise_diag: np.ndarray | None = None
    reml: bool = False


def fit_at(theta, Xn, F, Y, corr, nuggets, pooled=False, C=None, noise=None, eta=None, reml=False):
    """GLS fit and concentrated log-likelihood at ``theta``, trying each nugget in turn.

    Parameters
    ----------
    theta : numpy.ndarray of shape (d,)
    Xn : numpy.ndarray of shape (n, d)
        Normalized inputs.
    F : numpy.ndarray of shape (n, p)
        Trend matrix shared by all outputs.
    Y : numpy.ndarray of shape (n, m)
        Normalized outputs.
    corr : str
    nuggets : list of float
        Nugget ladder (:func:`nugget_ladder`).
    pooled : bool
        ``False``: one process variance per output (the sum of the per-output
        concentrated log-likelihoods); ``True``: one common variance for all
        (normalized) outputs, DACE's objective ``(sum_j sigma2_j) |R|^(1/n)``.
    C : numpy.ndarray of shape (n, m), optional
        One extra trend column per output (the cheap prediction of co-Kriging,
        Eq. 2.31 with ``rho`` as its coefficient).
    noise : Noise, optional
        Noise model; ``eta`` is its log-parameter.
    eta : float, optional
    reml : bool, default False
        Restricted (residual) likelihood instead of the full one (Patterson and
        Thompson 1971; Harville 1977): the likelihood of the ``n - p`` error
        contrasts, ``-(n - p)/2 log(sigma2) - 1/2 log|R| - 1/2 log|F^T R^-1 F|``
        per output with ``sigma2 = |r|^2 / (n - p)``. The trend coefficients are
        the same GLS estimates; ``sigma2`` is no longer biased low by the ``p``
        fitted trend terms, and theta is not pulled towards values where the
        trend absorbs the data.

    Returns
    -------
    GPFit or None
        ``None`` when no nugget gives a positive definite matrix, or when an
        extra column is collinear with the trend.
    """
    return _Likelihood(Xn, F, Y, corr, nuggets, pooled, C, noise, reml).fit(theta, eta)


def _trtrs(L, b, lower, trans=0):
    """``scipy.linalg.solve_triangular(L, b, ...)`` of a nonsingular ``L`` without its checks.

    The same LAPACK call (``dtrtrs``, on ``L`` or, if ``L`` is not Fortran-ordered,
    on its transpose with ``lower`` and ``trans`` flipped, as scipy does), so the
    same result; ``b`` is copied, not overwritten.
    """
    if L.flags.f_contiguous:
        x, _ = lapack.dtrtrs(L, b, lower=lower, trans=trans)
    else:
        x, _ = lapack.dtrtrs(L.T, b, lower=not lower, trans=not trans)
    return x


class _Likelihood:
    """:func:`fit_at` on one data set, with what does not depend on theta computed once.

    A maximization evaluates the likelihood 20-200 times on the same data: the
    right-hand side ``[F, Y, C]`` of the triangular solve, the variance floor,
    the squared inputs of :func:`gradient` and LAPACK's QR workspace sizes are
    computed once, and LAPACK is called directly, without scipy.linalg's input
    checks and workspace queries on every call. The operations are those of the
    scipy.linalg calls they replace, in the same order, so each evaluation gives
    the same numbers; on designs of 12-48 points the overhead was most of an
    evaluation's cost.
    """

    def __init__(self, Xn, F, Y, corr, nuggets, pooled=False, C=None, noise=None, reml=False):
        if reml and C is not None:  # the extra columns would count as trend terms of P
            raise ValueError("fit_at: `reml` does not take extra trend columns `C`.")
        self.Xn, self.Y, self.corr, self.nuggets = Xn, Y, corr, nuggets
        self.pooled, self.noise, self.reml, self.has_c = pooled, noise, reml, C is not None
        self.p = F.shape[1]
        self.rhs = np.asfortranarray(np.hstack([F, Y] if C is None else [F, Y, C]))
        # an output exactly in the trend space has sigma2 ~ 0: keep the log finite
        self.floor = 1e-30 * np.mean(Y**2, axis=0) + 1e-300
        self.X2 = Xn**2
        self.lwork = None  # of dgeqrf and dorgqr, queried once (they depend on the shape only)
        self.lower = np.tril_indices(self.p, -1)  # strict lower triangle of G

    def qr(self, A):
        """``scipy.linalg.qr(A, mode="economic")`` of an (n, p) array, n >= p: ``Q, G``."""
        if self.lwork is None:
            lw = int(lapack.dgeqrf(A, lwork=-1)[-2][0].real)
            qr, tau, _, _ = lapack.dgeqrf(A, lwork=lw)
            self.lwork = (lw, int(lapack.dorgqr(qr, tau, lwork=-1)[-2][0].real))
        qr, tau, _, _ = lapack.dgeqrf(A, lwork=self.lwork[0])
        G = np.array(qr[: A.shape[1], :], order="C")  # np.triu's (C-ordered) result
        if self.p > 1:
            G[self.lower] = 0.0
        Q, _, _ = lapack.dorgqr(qr, tau, lwork=self.lwork[1], overwrite_a=1)
        return Q, G

    def fit(self, theta, eta=None):
        """:func:`fit_at` at ``theta`` (and ``eta``)."""
        Y, p, noise, reml = self.Y, self.p, self.noise, self.reml
        n, m = Y.shape
        Psi, _ = correlation(self.Xn, None, theta, self.corr, derivative=False)
        ndiag = None if noise is None else noise.diagonal(eta)
        for nug in self.nuggets:
            L = cholesky(Psi, nug if ndiag is None else ndiag + nug)
            if L is None:
                continue
            logdet = 2.0 * np.log(L.diagonal()).sum()
            B = _trtrs(L, self.rhs, 1)
            Ft, Yt = B[:, :p], B[:, p : p + m]
            Q, G = self.qr(Ft)
            if p == 1:
                dG = abs(float(G[0, 0]))
                if dG <= 1e-12 * max(dG, 1e-300):
                    continue
            else:
                dG = np.abs(G.diagonal())
                if dG.min() <= 1e-12 * max(dG.max(), 1e-300):
                    continue
            rho = None
            if self.has_c:
                Ct = B[:, p + m :]
                Cp = Ct - Q @ (Q.T @ Ct)
                cc = np.einsum("ij,ij->j", Cp, Cp)
                if np.any(cc <= 1e-14 * np.einsum("ij,ij->j", Ct, Ct)):
                    return None
                Yp = Yt - Q @ (Q.T @ Yt)
                rho = np.einsum("ij,ij->j", Cp, Yp) / cc
                Yt = Yt - Ct * rho
            beta = _trtrs(G, Q.T @ Yt, 0)
            resid = Yt - Ft @ beta
            rss = np.einsum("ij,ij->j", resid, resid)
            # REML: n - p error contrasts and the extra log|F~^T F~| = log|G|^2 per output
            dof = n - p if reml else n
            sigma2 = rss / dof
            if not (math.isfinite(sigma2[0]) if m == 1 else np.all(np.isfinite(sigma2))):
                continue
            if reml:
                logdet = logdet + 2.0 * float(np.sum(np.log(np.abs(G.diagonal()))))
            if noise is not None and noise.mode == "known":
                # K = s R with R = Psi + N / s: the likelihood is not concentrated in s
                s = math.exp(eta)
                sigma2 = np.full(m, s)
                obj_var = sigma2
                loglik = -0.5 * np.sum(dof * np.log(2.0 * np.pi * s) + rss / s) - 0.5 * m * logdet
            else:
                sigma2 = np.maximum(sigma2, self.floor)
                if m == 1:  # the mean and the sum of one number are that number
                    obj_var = sigma2.copy() if self.pooled else sigma2
                    loglik = -0.5 * dof * (np.log(2.0 * np.pi * obj_var) + 1.0)[0] - 0.5 * logdet
                else:
                    obj_var = np.full(m, sigma2.mean()) if self.pooled else sigma2
                    loglik = (
                        -0.5 * dof * np.sum(np.log(2.0 * np.pi * obj_var) + 1.0) - 0.5 * m * logdet
                    )
            return GPFit(
                L,
                Q,
                G,
                beta,
                resid,
                sigma2,
                logdet,
                float(loglik),
                nug,
                Psi,
                obj_var,
                rho,
                noise,
                ndiag,
                reml,
            )
        return None


def gradient(fit: GPFit, theta, Xn, corr, *, overwrite=False, X2=None):
    """Analytic gradient of the concentrated log-likelihood w.r.t. log(theta) (and eta).

    ``d l / d log theta_k = 1/2 sum_il W_il dR_il/dlog theta_k`` with
    ``W = sum_j alpha_j alpha_j^T / sigma2_j - m R^-1`` (beta, rho and sigma2
    at their optimum, so their own derivatives drop out). With a noise model
    one more entry: ``1/2 sum_i N_i W_ii`` for the noise ratio (``R = Psi + N``),
    ``1/2 (sum_j |r_j|^2 / s - n m) - 1/2 sum_i N_i W_ii`` for the process
    variance ``s`` of known noise (``R = Psi + N / s``). For the restricted
    likelihood (``fit.reml``) ``R^-1`` becomes ``P = R^-1 - B B^T`` with
    ``B = L^-T Q`` (``P y = alpha``) and ``n`` becomes ``n - p``.

    At most three n x n arrays are alive: ``Psi``, ``W`` and ``R^-1``, which is
    computed in the Cholesky factor's memory when ``overwrite`` is True (the
    fit's ``L`` is then destroyed) and in a copy otherwise. ``X2`` is ``Xn**2``
    if the caller has it.
    """
    n, m = fit.resid.shape
    A = _trtrs(fit.L, fit.resid / np.sqrt(fit.obj_var), 1, 1)
    # lower triangles only (W and the kernel derivative are symmetric, D_ii = 0):
    # sum_il W_il dR_il = 2 sum_{i>=l} W_il dR_il
    W = blas.dsyrk(1.0, A, lower=1)
    if fit.reml:  # W += m B B^T (P = R^-1 - B B^T), before the factor is overwritten
        B = _trtrs(fit.L, fit.Q, 1, 1)
        W = blas.dsyrk(float(m), B, beta=1.0, c=W, lower=1, overwrite_c=1)
        del B
    if overwrite and fit.L.flags.f_contiguous:
        L, fit.L = fit.L, None  # R^-1 takes the factor's memory, which is freed below
    else:
        L = np.array(fit.L, order="F")
    Rinv, _ = lapack.dpotri(L, lower=1, overwrite_c=1)  # upper triangle stays 0 (clean L)
    del L
    if m != 1:
        Rinv *= m
    W -= Rinv
    del Rinv
    extra = None
    if fit.noise is not None:
        extra = 0.5 * float(fit.noise_diag @ np.diag(W))
        if fit.noise.mode == "known":
            rss = float(np.sum(fit.resid**2))
            dof = n - fit.Q.shape[1] if fit.reml else n
            extra = 0.5 * (rss / fit.obj_var[0] - dof * m) - extra
    d = Xn.shape[1]
    # M = W * dR / dlog(theta) without theta_k (C order, as the sums below expect); W is freed
    if corr == "matern52":
        M = np.empty((n, n))
        for a in range(0, n, _ROWS):
            M[a : a + _ROWS] = W[a : a + _ROWS] * _matern_derivative_rows(
                Xn, theta, slice(a, a + _ROWS)
            )
    else:
        M = np.multiply(W, fit.Psi)
        if corr == "gauss":
            np.negative(M, out=M)  # dPsi = -Psi
    del W
    if corr == "exp":
        g = np.zeros(d)
        for k in range(d):
            for a in range(0, n, _ROWS):
                g[k] -= theta[k] * np.sum(
                    M[a : a + _ROWS] * np.abs(Xn[a : a + _ROWS, k, None] - Xn[None, :, k])
                )
    else:
        # sum_{i>=l} M_il (x_ik - x_lk)^2 = sum_i x_ik^2 (M 1)_i + sum_l x_lk^2 (1^T M)_l
        #                                   - 2 x_k^T M x_k
        X2 = Xn**2 if X2 is None else X2
        quad = np.einsum("ik,ik->k", Xn, M @ Xn)
        g = theta * (X2.T @ M.sum(axis=1) + X2.T @ M.sum(axis=0) - 2.0 * quad)
    return g if extra is None else np.append(g, extra)


_SETULB = []
_XTOL_MESSAGE = "CONVERGENCE: LINE SEARCH STEP <= XTOL"


def _setulb():
    """Return the L-BFGS-B step function of scipy and its messages, or ``None`` (:func:`lbfgsb`)."""
    if not _SETULB:
        found = None
        try:
            from scipy.optimize import _lbfgsb
            from scipy.optimize._lbfgsb_py import status_messages, task_messages

            found = (_lbfgsb.setulb, status_messages, task_messages)
            _SETULB.append(found)  # checked against scipy.optimize.minimize below
            ok = _lbfgsb_check()
        except (ImportError, AttributeError, TypeError, ValueError, IndexError, KeyError):
            ok = False
        _SETULB[:] = [found if ok else None]
    return _SETULB[0]


def _lbfgsb_check() -> bool:
    """Whether :func:`lbfgsb` gives scipy.optimize.minimize's iterates on a test problem."""

    def fun(x):
        r = x[1] - x[0] ** 2
        return float((1.0 - x[0]) ** 2 + 5.0 * r**2), np.array(
            [-2.0 * (1.0 - x[0]) - 20.0 * x[0] * r, 10.0 * r]
        )

    x0, bounds = np.array([-1.2, 1.0]), [(-2.0, 0.9), (-1.0, 2.0)]
    ref = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 200})
    res = lbfgsb(fun, x0, bounds, maxiter=200)
    return bool(
        np.array_equal(res.x, ref.x)
        and res.fun == ref.fun
        and res.nfev == ref.nfev
        and res.success == ref.success
        and res.message == ref.message
    )


@dataclass(frozen=True)
class _LbfgsbResult:
    x: np.ndarray
    fun: float
    nfev: int
    success: bool
    message: str


def lbfgsb(fun, x0, bounds, *, maxiter, xtol=None):
    """``scipy.optimize.minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds)``.

    The same algorithm, iterates and stopping rules (scipy's L-BFGS-B step function
    ``setulb`` driven as :func:`scipy.optimize.minimize` drives it, default options,
    ``maxiter``), without the per-evaluation wrappers of ``minimize`` (about 60 us an
    evaluation, as much as a whole likelihood evaluation on 24 points). ``setulb`` is
    private to scipy, so the loop is used only after it reproduced ``minimize``
    exactly on a test problem in this process (once); otherwise, and when every
    variable is fixed by its bounds, ``minimize`` itself runs (with ``xtol`` through
    its callback).

    With ``xtol``, the run also stops, converged, when the line search asks for a
    point within ``xtol`` (max norm) of the current iterate, which is returned: a
    step that small cannot change the result, and it is asked for where rounding
    errors of ``fun`` exceed the decrease the step could bring.

    Returns
    -------
    result
        With ``x``, ``fun``, ``nfev``, ``success`` and ``message`` as ``minimize``'s.
    """
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    api = _setulb() if not np.all(lo == hi) else None
    if api is None or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return _lbfgsb_minimize(fun, x0, bounds, maxiter, xtol)
    setulb, status_messages, task_messages = api
    mcor, maxfun, maxls = 10, 15000, 20  # minimize's defaults (maxcor, maxfun, maxls)
    factr = 2.2204460492503131e-09 / np.finfo(float).eps  # ftol
    pgtol = 1e-5  # gtol
    x = np.clip(np.asarray(x0, dtype=float).ravel(), lo, hi)
    nv = x.size
    nbd = np.full(nv, 2, np.int32)  # finite lower and upper bounds
    f = np.array(0.0)
    g = np.zeros(nv)
    wa = np.zeros(2 * mcor * nv + 5 * nv + 11 * mcor * mcor + 8 * mcor)
    iwa = np.zeros(3 * nv, np.int32)
    task, ln_task = np.zeros(2, np.int32), np.zeros(2, np.int32)
    lsave, isave, dsave = np.zeros(4, np.int32), np.zeros(44, np.int32), np.zeros(29)
    # x as Python floats: the comparisons below cost less than numpy calls on a few entries
    nfev, n_iter, last, xk, fk, stopped = 0, 0, None, None, None, False
    while True:
        setulb(mcor, x, lo, hi, nbd, f, g, factr, pgtol, wa, iwa, task, lsave, isave, dsave,
               maxls, ln_task)  # fmt: skip
        if task[0] == 3:  # f and g at x wanted (minimize evaluates a repeated x once)
            xl = x.tolist()
            if xl != last:
                if xtol is not None and xk is not None:
                    if max(abs(a - b) for a, b in zip(xl, xk)) <= xtol:
                        stopped = True
                        break
                last = xl
                fv, gv = fun(x.copy())
                f, g = float(fv), np.array(gv, dtype=np.float64).ravel()
                nfev += 1
                if xk is None:
                    xk, fk = xl, f
        elif task[0] == 1:  # a new iterate
            xk, fk = x.tolist(), f
            n_iter += 1
            if n_iter >= maxiter:
                task[0], task[1] = 5, 504
            elif nfev > maxfun:
                task[0], task[1] = 5, 502
        else:
            break
    if stopped:
        return _LbfgsbResult(np.array(xk), float(fk), nfev, True, _XTOL_MESSAGE)
    if task[0] == 4:
        warnflag = 0
    elif nfev > maxfun or n_iter >= maxiter:
        warnflag = 1
    else:
        warnflag = 2
    msg = status_messages[task[0]] + ": " + task_messages[task[1]]
    return _LbfgsbResult(x, float(f), nfev, warnflag == 0, msg)


class _XtolStop(Exception):
    pass


def _lbfgsb_minimize(fun, x0, bounds, maxiter, xtol):
    """:func:`lbfgsb` through :func:`scipy.optimize.minimize` (``xtol`` in a wrapper)."""
    options = {"maxiter": maxiter}
    if xtol is None:
        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=bounds, options=options)
        return _LbfgsbResult(res.x, float(res.fun), int(res.nfev), bool(res.success), res.message)
    state = {"x": None, "f": None, "nfev": 0}

    def wrapped(x):
        if state["x"] is not None and np.max(np.abs(x - state["x"])) <= xtol:
            raise _XtolStop
        val, grad = fun(x)
        state["nfev"] += 1
        if state["x"] is None:
            state["x"], state["f"] = np.array(x, dtype=float), float(val)
        return val, grad

    def callback(intermediate_result):
        state["x"] = np.array(intermediate_result.x, dtype=float)
        state["f"] = float(intermediate_result.fun)

    try:
        res = minimize(
            wrapped,
            x0,
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            options=options,
            callback=callback,
        )
    except _XtolStop:
        return _LbfgsbResult(state["x"], state["f"], state["nfev"], True, _XTOL_MESSAGE)
    return _LbfgsbResult(res.x, float(res.fun), int(res.nfev), bool(res.success), res.message)


def n_scan(lo, hi) -> int:
    """Isotropic scan points across the bounds: ``SCAN_PER_DECADE`` per decade, at least 5."""
    decades = float(np.mean(np.log10(hi) - np.log10(lo)))
    return max(5, int(round(SCAN_PER_DECADE * decades)) + 1)


def maximize_likelihood(
    Xn,
    F,
    Y,
    *,
    corr,
    lo,
    hi,
    ladder,
    pooled,
    theta0,
    n_starts,
    random_state,
    C=None,
    noise=None,
    reml=False,
):
    """Maximize the concentrated likelihood over ``log(theta)`` within ``[lo, hi]``.

    ``theta0=None`` starts from the best of an isotropic likelihood scan across
    the bounds (:func:`n_scan` points; anisotropic local searches from one
    default point miss the small-theta, near-polynomial optimum of smooth
    functions); the other ``n_starts - 1`` starts are log-uniform within a
    factor 10 of the first, per feature. Each start is an L-BFGS-B run with the
    analytic gradient (:func:`lbfgsb`), stopped also when its line search asks for
    a step below :data:`XTOL` in log(theta): on designs whose correlation matrix
    has a condition number near 1e15 (smooth functions, theta near 0) the
    computed likelihood varies by ~1e-3 relative between points 1e-10 apart, and
    the runs spent up to 80 evaluations there (benchmarks/README.md).

    With a :class:`Noise` model its log-parameter ``eta`` is optimized jointly
    with ``log(theta)`` (bounds ``noise.lo``/``noise.hi``); the scan and the
    extra starts keep it at ``noise.start``. ``reml`` maximizes the restricted
    likelihood (:func:`fit_at`).

    Returns
    -------
    theta : numpy.ndarray of shape (d,)
        With a noise model, ``d + 1`` entries: theta, then ``exp(eta)``.
    runs : list of OptimizationRun
    """
    n, d = Xn.shape
    m = Y.shape[1]
    scale = 1.0 / (n * m)
    lik = _Likelihood(Xn, F, Y, corr, ladder, pooled, C, noise, reml)
    if theta0 is None:
        scan = []
        grid = np.exp(np.linspace(np.mean(np.log(lo)), np.mean(np.log(hi)), n_scan(lo, hi)))
        for g in grid:
            th = np.clip(np.full(d, g), lo, hi)
            fit = lik.fit(th, _noise_args(noise)[1])
            if fit is not None:
                scan.append((fit.loglik, th))
            del fit  # free its two n x n arrays before the next point is computed
        theta0 = max(scan, key=lambda t: t[0])[1] if scan else np.sqrt(lo * hi)
    start0 = np.clip(theta0, lo, hi)
    rng = as_generator(random_state)
    starts = [start0]
    llo = np.maximum(np.log(lo), np.log(start0) - np.log(START_SPREAD))
    lhi = np.minimum(np.log(hi), np.log(start0) + np.log(START_SPREAD))
    for _ in range(int(n_starts) - 1):
        starts.append(np.exp(rng.uniform(llo, lhi)))
    bounds = list(zip(np.log(lo), np.log(hi)))
    if noise is not None:
        bounds.append((math.log(noise.lo), math.log(noise.hi)))
        starts = [np.append(s, noise.start) for s in starts]
    worst = [0.0]  # largest objective seen; returned (plus a margin) where R is singular

    npar = d + (noise is not None)

    def objective(logt):
        theta = np.exp(logt[:d])
        eta = float(logt[d]) if noise is not None else None
        fit = lik.fit(theta, eta)
        if fit is None:  # a fixed, too small nugget, or rho collinear with the trend
            return worst[0] + 10.0, np.zeros(npar)
        g = gradient(fit, theta, Xn, corr, overwrite=True, X2=lik.X2)
        val = -fit.loglik * scale
        del fit
        worst[0] = max(worst[0], val)
        return val, -g * scale

    runs, best, best_val = [], None, np.inf
    for s in starts:
        res = lbfgsb(objective, np.log(s), bounds, maxiter=200, xtol=XTOL)
        theta = np.exp(res.x)
        runs.append(
            OptimizationRun(
                theta_start=s,
                theta=theta,
                log_likelihood=-res.fun / scale,
                n_evaluations=int(res.nfev),
                converged=bool(res.success),
                message=str(res.message),
            )
        )
        if res.fun < best_val:
            best, best_val = theta, res.fun
    if best is None:
        best = starts[0]
    return best, runs


def _noise_args(noise):
    return (None, None) if noise is None else (noise, math.log(noise.start))


# --------------------------------------------------------------------------
# diagnostics
# --------------------------------------------------------------------------
def warn_theta_on_bounds(owner, theta, lo, hi, *, stacklevel=3):
    """Warn (ThetaBoundWarning) when an optimized theta ended on a bound."""
    at_lo = np.flatnonzero(theta <= lo * (1.0 + 1e-6))
    at_hi = np.flatnonzero(theta >= hi * (1.0 - 1e-6))
    parts = []
    if at_lo.size:
        parts.append(
            f"feature(s) {at_lo.tolist()[:10]} at the lower bound {np.unique(lo[at_lo])[0]:.3g} "
            "(the output is smoother, nearly polynomial, along them than the bounds allow: "
            "lower the bound, or the input may not matter)"
        )
    if at_hi.size:
        parts.append(
            f"feature(s) {at_hi.tolist()[:10]} at the upper bound {np.unique(hi[at_hi])[0]:.3g} "
            "(correlation shorter than the bounds allow: raise the bound, or the data are "
            "noisy or too sparse along them)"
        )
    if parts:
        warnings.warn(
            f"{owner}: the optimized theta ended on a bound of `theta_bounds`: "
            + "; ".join(parts)
            + ".",
            ThetaBoundWarning,
            stacklevel=user_stacklevel(),  # the user's call, however deep the fit
        )
    return at_lo, at_hi


def reciprocal_condition(fit: GPFit) -> float:
    """LAPACK estimate of ``1 / cond_1(R)`` from the Cholesky factor (O(n^2), no copy of R)."""
    # the correlation kernels are nonnegative, so the 1-norm needs no |.| and no copy of R
    diag = fit.nugget if fit.noise_diag is None else fit.noise_diag + fit.nugget
    anorm = float(np.max(np.sum(fit.Psi, axis=0) + diag))
    rcond, info = lapack.dpocon(fit.L, anorm, uplo="L")
    return float(rcond) if info == 0 else 0.0


def loo_residuals(L, Q, gamma, return_q=False):
    """Dubrule's (1983) closed-form leave-one-out residuals ``e_i = [Q y]_i / Q_ii``.

    ``Q = R^-1 - R^-1 F (F^T R^-1 F)^-1 F^T R^-1`` with theta (and nugget, noise
    and normalization) fixed; ``Q y = gamma = L^-T r`` and
    ``Q_ii = [R^-1]_ii - |row_i(L^-T Q_F)|^2``. With noise (or a nugget) on the
    diagonal of ``R`` the formula stays exact: it is the residual of the
    observation ``y_i`` predicted from the other ``n - 1``, and
    ``sigma2 / Q_ii`` is its variance (Dubrule 1983), noise included.

    Parameters
    ----------
    L : numpy.ndarray of shape (n, n)
        Lower Cholesky factor of R.
    Q : numpy.ndarray of shape (n, p)
        Orthonormal factor of ``L^-1 F``.
    gamma : numpy.ndarray of shape (n, m)
    return_q : bool, default False
        Also return ``Q_ii``.

    Returns
    -------
    numpy.ndarray of shape (n, m)
        ``y_i - y_hat_{-i}(x_i)`` per output, on the normalized scale.
    numpy.ndarray of shape (n,)
        ``Q_ii``, only with ``return_q``.
    """
    # diag(R^-1) = column sums of squares of L^-1 (one n x n array, L kept)
    Linv, info = lapack.dtrtri(L, lower=1)
    diag = np.einsum("ij,ij->j", Linv, Linv)
    del Linv
    B = linalg.solve_triangular(L, Q, lower=True, trans="T", check_finite=False)
    qii = diag - np.einsum("ij,ij->i", B, B)
    e = gamma / qii[:, None]
    return (e, qii) if return_q else e

"""DMD stability test of a multi-degree-of-freedom response (Eq. 2.41-2.43)."""

from __future__ import annotations

import warnings

import numpy as np

from romkit.stability._modal import ModalStability, _check_dt, _from_discrete
from romkit.utils import Interval, check_array, check_scalar

__all__ = ["dmd_stability"]


#: -1 keeps all singular values, 0 is the optimal hard threshold, a positive
#: integer is a rank, a float in (0, 1) an energy fraction.
_SVD_RANK = [Interval(int, -1, None), Interval(float, 0.0, 1.0, closed="neither")]


def _check_rank(svd_rank):
    return check_scalar(svd_rank, "svd_rank", _SVD_RANK, owner="dmd_stability")


def dmd_stability(X, dt, svd_rank=-1, *, delays: int = 0) -> ModalStability:
    """Stability of a snapshot history from dynamic mode decomposition (Eq. 2.41-2.43).

    PyDMD's exact DMD fits ``V_2^n = A V_1^{n-1}`` (Eq. 2.41) through the SVD of
    the snapshot matrix (Eq. 2.42-2.43); its discrete eigenvalues ``lambda`` give
    ``s = log(lambda) / dt`` (PyDMD's ``growth_rate`` property is ``Re(lambda)/dt``
    and is not used). By default all singular values are kept, as in the
    dissertation.

    Parameters
    ----------
    X : array_like, shape (n_steps, n_dofs)
        Snapshot history, one row per time step (romkit orientation; it is
        transposed for PyDMD, which wants snapshots as columns).
    dt : float
        Sampling interval (s), > 0.
    svd_rank : int or float, default -1
        PyDMD's truncation: -1 keeps all singular values that are nonzero to
        machine precision (``s > s_max max(shape) eps``, as
        ``numpy.linalg.matrix_rank``), 0 optimal hard
        threshold, ``r > 0`` integer rank, ``0 < r < 1`` energy fraction.
    delays : int, default 0
        Number of time-delayed copies stacked onto each snapshot (Hankel
        embedding). A single degree of freedom needs ``delays >= 1`` to
        represent an oscillation (two eigenvalues per mode).

    Returns
    -------
    ModalStability
        ``method="dmd"``; ``details`` holds ``modes`` (columns sorted like the
        eigenvalues, first ``n_dofs`` rows), ``amplitudes`` and
        ``singular_values``.

    Raises
    ------
    ValueError
        If ``X`` is not finite, has fewer than 4 snapshots (after the delay
        embedding), is constant, or ``dt``/``svd_rank``/``delays`` are invalid.
    """
    dt = _check_dt(dt)
    svd_rank = _check_rank(svd_rank)
    if isinstance(delays, bool) or not isinstance(delays, int | np.integer) or delays < 0:
        raise ValueError(f"`delays` must be a non-negative integer; got {delays!r}.")
    arr = check_array(X, "X", ndim=(1, 2))
    if arr.ndim == 1:
        arr = arr[:, None]
    n_steps, n_dofs = arr.shape
    min_rows = 4 + int(delays)
    if n_steps < min_rows:
        raise ValueError(
            f"`X` needs at least {min_rows} snapshots (rows) for DMD with delays={delays}; "
            f"got {n_steps}."
        )
    if np.all(np.ptp(arr, axis=0) == 0.0):
        raise ValueError(
            "`X` is constant in time (every column has zero range); a constant response "
            "carries no dynamics to test for stability."
        )
    if delays:
        arr = np.hstack([arr[k : n_steps - delays + k] for k in range(delays + 1)])

    from pydmd import DMD  # heavy import, lazily

    sv = np.linalg.svd(arr[:-1].T, compute_uv=False)
    rank = svd_rank
    if svd_rank == -1:
        # "all singular values" = all numerically nonzero ones: exactly rank-deficient
        # directions would only add round-off eigenvalues (possibly |lambda| > 1)
        tol = sv[0] * max(arr.shape) * np.finfo(float).eps
        rank = max(1, int(np.count_nonzero(sv > tol)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dmd = DMD(svd_rank=rank)
        try:
            dmd.fit(arr.T)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(f"The DMD of `X` failed: {exc}") from exc
    lam = np.asarray(dmd.eigs, dtype=complex)
    details = {
        "modes": np.asarray(dmd.modes)[:n_dofs],
        "amplitudes": np.asarray(dmd.amplitudes),
        "singular_values": sv,
        "svd_rank": svd_rank,
        "delays": int(delays),
    }
    return _from_discrete("dmd", lam, dt, details)

"""Stability from time responses and stability boundaries (dissertation Sec. 2.4).

- :func:`arma_stability`: ARMA(M, N) fit of one response, companion-matrix
  eigenvalues (Eq. 2.37-2.40, Pak & Friedmann).
- :func:`dmd_stability`: dynamic mode decomposition of a multi-DOF snapshot
  history (Eq. 2.41-2.43, via PyDMD).
- :class:`SVMBoundary`: explicit SVM decision boundary between stable and
  unstable samples (Sec. 2.4.1).
- :class:`EDSD`: explicit design space decomposition with max-min and
  anti-locking samples (Sec. 2.4.2, Basudhar & Missoum), checkpointed and
  evaluated through any :class:`concurrent.futures.Executor`.
"""

from romkit.stability._arma import arma_stability, companion_matrix
from romkit.stability._dmd import dmd_stability
from romkit.stability._edsd import EDSD, EDSDCheckpointError, EDSDResult
from romkit.stability._modal import ModalStability
from romkit.stability._svm import DecisionGrid, SVMBoundary, check_bounds

__all__ = [
    "EDSD",
    "DecisionGrid",
    "EDSDCheckpointError",
    "EDSDResult",
    "ModalStability",
    "SVMBoundary",
    "arma_stability",
    "check_bounds",
    "companion_matrix",
    "dmd_stability",
]

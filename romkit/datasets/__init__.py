"""Benchmark data sets for dynamic-model identification, offline, with fixed splits.

Every loader returns a :class:`DynamicsBenchmark`: training and test records
(lists of ``(n_steps, n_channels)`` arrays on a uniform ``dt``), the community's
split and score (free-run RMSE skipping an initialization window), published
reference scores, and, for generated systems, the known answer.

Functions
---------
load_silverbox()
    The Silverbox electronic Duffing oscillator (real measurements, shipped
    compressed inside the package), with the usual split and published scores.
load_msd(case=1)
    The nonlinear mass-spring-damper of Sec. 6.3 of the FSJI dissertation
    (Eq. 6.2-6.4, Table 6.10): the 200 training and 20 test maneuvers of one
    load case, shipped as generated arrays.
make_wiener_hammerstein(n_train=20000, n_test=5000, noise=0.0, seed=0)
    A Wiener-Hammerstein system (FIR, quadratic static map, FIR) generated on
    the fly; it is an exact second-order Volterra system whose kernels are
    returned as the known answer.
"""

from ._core import (
    DynamicsBenchmark,
    Records,
    load_msd,
    load_silverbox,
    make_wiener_hammerstein,
)

__all__ = [
    "DynamicsBenchmark",
    "Records",
    "load_msd",
    "load_silverbox",
    "make_wiener_hammerstein",
]

"""romkit: reduced-order modelling toolkit.

POD/SVD bases, universal Kriging and co-Kriging (including the fast-rho method
of the FSJI dissertation), multi-fidelity field surrogates, convolution with a
nonlinear correction factor, time- and frequency-domain Volterra models
("effective dynamics"), ARMA and DMD stability analysis, SVM boundaries with
explicit design space decomposition, and leave-one-out validation with
bootstrap confidence intervals.

Public names are imported lazily, so ``import romkit`` stays light; the heavy
dependencies (statsmodels, pydmd) load only when the feature that needs them is
used.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# public name -> private module that defines it
_LAZY_ATTRS = {
    "PODBasis": "romkit._pod",
    "PODSurrogate": "romkit._pod",
    "Kriging": "romkit._kriging",
    "CoKriging": "romkit._cokriging",
    "MultiFidelityPOD": "romkit._pod",
}
_SUBMODULES = ("dynamics", "stability", "validation", "sampling", "utils")

__all__ = sorted([*_LAZY_ATTRS, *_SUBMODULES])


def __getattr__(name: str):
    if name in _LAZY_ATTRS:
        module = importlib.import_module(_LAZY_ATTRS[name])
        value = getattr(module, name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        module = importlib.import_module(f"romkit.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module 'romkit' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))

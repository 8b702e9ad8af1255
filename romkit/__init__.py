"""romkit: reduced-order modelling toolkit.

POD/SVD bases, universal Kriging and co-Kriging (including the fast-rho method
of the FSJI dissertation), multi-fidelity field surrogates, convolution with a
nonlinear correction factor, time- and frequency-domain Volterra models
("effective dynamics"), ARMA and DMD stability analysis, SVM boundaries with
explicit design space decomposition, leave-one-out validation with bootstrap
confidence intervals, and versioned pickle-free model files (:func:`save`,
:func:`load`).

The warning classes users filter are public here too: :class:`ThetaBoundWarning`
(a fitted Kriging theta ended on a bound), :class:`IllConditionedWarning` (nugget
raised, or a predicted variance dominated by rounding) and
:class:`ModelVersionWarning` (a model file from another romkit version);
:class:`romkit.dynamics.IdentifiabilityWarning` lives with the dynamic models.

All of them live in :mod:`romkit.exceptions`. The public names are listed once,
in a name -> module table from which ``__all__`` is built (and imported under
``TYPE_CHECKING`` for type checkers and IDEs). The light modules (``utils``,
``sampling``, ``exceptions``, persistence) are imported at once; the estimators
and the ``validation``, ``dynamics`` and ``stability`` subpackages, which pull
in scikit-learn, pandas, statsmodels or PyDMD, load on first access through a
module ``__getattr__``, so ``import romkit`` stays light.
"""

import importlib as _importlib
import typing as _typing

__version__ = "0.1.0"

#: The one list of public names: name -> the module that defines it. ``__all__``,
#: the lazy table below and the public-surface test derive from it (a new public
#: estimator is one line here, plus its import under ``TYPE_CHECKING``, which a
#: test checks against this dict).
_PUBLIC = {
    "CoKriging": "romkit._cokriging",
    "ColumnGroupRegressor": "romkit._groups",
    "IllConditionedWarning": "romkit.exceptions",
    "Kriging": "romkit._kriging",
    "LocalKriging": "romkit._sparse",
    "ModelVersionWarning": "romkit.exceptions",
    "MultiFidelityPOD": "romkit._pod",
    "MultiLevelCoKriging": "romkit._cokriging",
    "PODBasis": "romkit._pod",
    "PODSurrogate": "romkit._pod",
    "SMTRegressor": "romkit._smt",
    "ThetaBoundWarning": "romkit.exceptions",
    "datasets": "romkit.datasets",
    "dynamics": "romkit.dynamics",
    "exceptions": "romkit.exceptions",
    "load": "romkit._persistence",
    "register_model_type": "romkit._persistence",
    "sampling": "romkit.sampling",
    "save": "romkit._persistence",
    "stability": "romkit.stability",
    "utils": "romkit.utils",
    "validation": "romkit.validation",
}
#: modules light enough to import with ``import romkit`` (numpy and the standard library)
_EAGER_MODULES = ("romkit._persistence", "romkit.exceptions", "romkit.sampling", "romkit.utils")

__all__ = list(_PUBLIC)

if _typing.TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from romkit import datasets, dynamics, exceptions, sampling, stability, utils, validation  # noqa: F401
    from romkit._cokriging import CoKriging, MultiLevelCoKriging  # noqa: F401
    from romkit._groups import ColumnGroupRegressor  # noqa: F401
    from romkit._kriging import Kriging  # noqa: F401
    from romkit._persistence import load, register_model_type, save  # noqa: F401
    from romkit._pod import MultiFidelityPOD, PODBasis, PODSurrogate  # noqa: F401
    from romkit._smt import SMTRegressor  # noqa: F401
    from romkit._sparse import LocalKriging  # noqa: F401
    from romkit.exceptions import IllConditionedWarning, ModelVersionWarning, ThetaBoundWarning  # noqa: F401


def _resolve(name: str):
    module_name = _PUBLIC[name]
    module = _importlib.import_module(module_name)
    value = module if module_name == f"romkit.{name}" else getattr(module, name)
    globals()[name] = value
    return value


for _name, _module in _PUBLIC.items():
    if _module in _EAGER_MODULES:
        _resolve(_name)
del _name, _module


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'romkit' has no attribute {name!r}")
    return _resolve(name)


def __dir__():
    return sorted(set(__all__) | {n for n in globals() if n.startswith("__")})

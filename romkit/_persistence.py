"""Versioned, pickle-free model files that cannot run code: :func:`save` / :func:`load`.

A model file is a NumPy ``.npz`` archive (a zip) holding

* ``__romkit__.json``: a JSON header with the file format version, the romkit,
  scikit-learn, NumPy, SciPy and Python versions that wrote it, the estimator's
  class and its parameters (``get_params(deep=False)``), and a tree that
  describes every attribute of the estimator (nested estimators included);
* one ``.npy`` member per NumPy array of that tree.

What a file can contain (the closed schema)
-------------------------------------------
Loading rebuilds a file from two things only:

* **plain values**: ``None``, bools, ints, floats (``nan``/``inf`` included),
  complex numbers, strings, NumPy arrays of a numeric, bool, string or
  datetime dtype (read with ``allow_pickle=False`` after their ``.npy`` header
  has been checked), NumPy scalars, ``numpy.dtype`` objects of those kinds,
  lists, tuples, sets and dicts of plain values (dict keys and set items:
  strings, numbers, bools, ``None`` or tuples of those), and the *state* of
  :class:`numpy.random.Generator` / :class:`numpy.random.RandomState` objects
  (the documented ``bit_generator.state`` dict of one of NumPy's five bit
  generators);
* **objects of registered classes**: a fixed registry of the romkit estimators
  (and the small result dataclasses and named tuples they hold) and of the
  scikit-learn classes romkit models hold (``GaussianProcessRegressor`` and
  its kernels, ``SVC``), plus classes that *code* (never a file) registers
  with :func:`register_model_type`. A class is looked up by the real
  ``__module__`` and ``__qualname__`` of the class object (checked after its
  module was imported from the registry's own, fixed import list); a name in a
  file is only ever compared with that table, so no module a file names is
  imported. Each registered class declares the attributes it may have and
  their types; an object is built by ``object.__new__`` and its checked state
  is written into ``__dict__``: no constructor, ``__reduce__``,
  ``__setstate__`` or ``__setattr__`` runs, and an attribute can never shadow a
  method (``predict`` cannot be replaced).

Nothing else is ever rebuilt: no function, class, type, enum or module is
restored from a file (a registered attribute may offer a fixed table of
values, e.g. a pair of transform functions, chosen by code; the file then
stores only the table's label).

Resource limits are checked before anything is decompressed: the header's
size (:data:`MAX_HEADER_BYTES`), its nesting depth (:data:`MAX_DEPTH`), the
size each array member declares in the zip directory and in its ``.npy``
header (which must agree), and the total size of the arrays a file references
(``max_bytes`` argument of :func:`load`). Archive members the tree does not
reference are never read.
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import json
import math
import os
import platform
import re
import types
import typing
import warnings
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from romkit.exceptions import ModelVersionWarning

__all__ = ["ModelVersionWarning", "load", "register_model_type", "save"]

#: Version of the file layout; bumped when an older romkit could not read a new file.
FORMAT_VERSION = 1
#: The file layouts this romkit reads.
KNOWN_FORMAT_VERSIONS = frozenset({1})
#: Largest JSON header accepted (the safetensors header limit is 100 MB).
MAX_HEADER_BYTES = 64 * 2**20
#: Deepest nesting of the JSON header accepted (a model of nested estimators uses ~40).
MAX_DEPTH = 200
#: Default of ``load(max_bytes=...)``: total bytes of the arrays a file may hold.
DEFAULT_MAX_BYTES = 2**30

_HEADER = "__romkit__.json"
_FORMAT_NAME = "romkit-model"
_ARRAY_KINDS = "biufcUSmM"  # numeric, bool, str, bytes, timedelta, datetime


# --------------------------------------------------------------------------
# versions
# --------------------------------------------------------------------------
def _versions() -> dict[str, str]:
    import scipy
    import sklearn

    import romkit

    return {
        "romkit": romkit.__version__,
        "sklearn": sklearn.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
    }


def _minor(version: str) -> tuple:
    parts = []
    for p in str(version).split(".")[:2]:
        digits = "".join(ch for ch in p if ch.isdigit())
        parts.append(int(digits) if digits else 0)
    return tuple(parts)


def _name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


# --------------------------------------------------------------------------
# attribute types (the schema language of register_model_type)
# --------------------------------------------------------------------------
class _Plain:
    """Any plain value (no object of a registered class)."""


class _Any:
    """Plain values and objects of registered classes, nested in lists, tuples and dicts."""


_PLAIN = _Plain()
_ANY = _Any()
_SCALAR_TYPES = {
    bool: (bool, np.bool_),
    int: (int, np.integer),
    float: (float, np.floating),
    complex: (complex, np.complexfloating),
    str: (str,),
}


@dataclasses.dataclass(frozen=True)
class _Choice:
    """One of a fixed table of values given by code; the file stores the label."""

    table: tuple  # ((label, value), ...)

    def label_of(self, value):
        for label, v in self.table:
            if _same(value, v):
                return label
        return None


def _same(a, b) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a is b


def _normalize_spec(spec, where: str, top: bool = False):
    """Check an attribute type given to :func:`register_model_type`; return its internal form."""
    if isinstance(spec, _Plain | _Any):
        return spec
    if isinstance(spec, typing.ForwardRef):  # "plain" inside list["plain"], dict[str, "plain"]
        spec = spec.__forward_arg__
    if isinstance(spec, str):
        if spec == "plain":
            return _PLAIN
        raise TypeError(f"{where}: unknown attribute type {spec!r} (the string form is 'plain').")
    if spec is None or spec is type(None):
        return None
    if isinstance(spec, Mapping):
        if not top:
            raise TypeError(f"{where}: a table of values must be the whole attribute type.")
        if not spec or not all(isinstance(k, str) for k in spec):
            raise TypeError(f"{where}: a table of values needs string labels; got {spec!r}.")
        return _Choice(tuple(spec.items()))
    origin = typing.get_origin(spec)
    if origin in (typing.Union, types.UnionType):
        return ("union", tuple(_normalize_spec(s, where) for s in typing.get_args(spec)))
    if origin in (list, set, frozenset):
        (item,) = typing.get_args(spec)
        return (origin, _normalize_spec(item, where))
    if origin is tuple:
        args = typing.get_args(spec)
        if len(args) == 2 and args[1] is Ellipsis:
            return (tuple, _normalize_spec(args[0], where))
        return ("fixed_tuple", tuple(_normalize_spec(a, where) for a in args))
    if origin is dict:
        k, v = typing.get_args(spec)
        return (dict, _normalize_spec(k, where), _normalize_spec(v, where))
    if origin is not None:
        raise TypeError(f"{where}: unsupported attribute type {spec!r}.")
    if spec in (list, tuple, set, frozenset, dict):
        return (spec, _PLAIN) if spec is not dict else (dict, _PLAIN, _PLAIN)
    if isinstance(spec, type):
        if issubclass(
            spec,
            type
            | types.FunctionType
            | types.BuiltinFunctionType
            | types.MethodType
            | types.ModuleType,
        ):
            raise TypeError(
                f"{where}: functions, types and modules cannot be restored from a file."
            )
        return spec
    raise TypeError(
        f"{where}: an attribute type must be a class, None, 'plain', a union (A | B), "
        f"list[...], tuple[...], set[...], dict[str, ...] or a dict of labelled values; "
        f"got {spec!r}."
    )


def _spec_repr(spec) -> str:
    if spec is None:
        return "None"
    if isinstance(spec, _Plain):
        return "a plain value"
    if isinstance(spec, _Any):
        return "plain data or registered objects"
    if spec is object:
        return "an object of a registered class"
    if isinstance(spec, _Choice):
        return "one of " + ", ".join(repr(k) for k, _ in spec.table)
    if isinstance(spec, type):
        return spec.__qualname__
    if spec[0] == "union":
        return " | ".join(_spec_repr(s) for s in spec[1])
    if spec[0] == "fixed_tuple":
        return "tuple[" + ", ".join(_spec_repr(s) for s in spec[1]) + "]"
    if spec[0] is dict:
        return f"dict[{_spec_repr(spec[1])}, {_spec_repr(spec[2])}]"
    return f"{spec[0].__name__}[{_spec_repr(spec[1])}]"


def _is_plain(value, depth=0) -> bool:
    """Whether ``value`` is a plain value (see the module docstring)."""
    if depth > MAX_DEPTH:
        return False
    if value is None or type(value) in (bool, int, float, complex, str):
        return True
    if isinstance(value, np.generic):
        return value.dtype.kind in _ARRAY_KINDS
    if isinstance(value, np.ndarray):
        if value.dtype.kind in _ARRAY_KINDS and value.dtype.fields is None:
            return True
        return value.dtype == object and all(_is_plain(v, depth + 1) for v in value.flat)
    if isinstance(value, np.random.Generator | np.random.RandomState | np.dtype):
        return True
    if type(value) in (list, tuple, set, frozenset):
        return all(_is_plain(v, depth + 1) for v in value)
    if type(value) is dict:
        return all(_is_key(k) and _is_plain(v, depth + 1) for k, v in value.items())
    return False


def _is_key(key) -> bool:
    if key is None or type(key) in (bool, int, float, str):
        return True
    return type(key) is tuple and all(_is_key(k) for k in key)


def _matches(value, spec, registry, depth=0) -> bool:
    """Whether a (decoded or to-be-saved) value has the declared attribute type."""
    if spec is None:
        return value is None
    if isinstance(spec, _Plain):
        return _is_plain(value)
    if isinstance(spec, _Any):
        if depth > MAX_DEPTH:
            return False
        if type(value) in (list, tuple):
            return all(_matches(v, spec, registry, depth + 1) for v in value)
        if type(value) is dict:
            return all(
                _is_key(k) and _matches(v, spec, registry, depth + 1) for k, v in value.items()
            )
        if type(value) is np.ndarray and value.dtype == object:
            return all(_matches(v, spec, registry, depth + 1) for v in value.flat)
        return _is_plain(value) or _registered(value, registry)
    if isinstance(spec, _Choice):
        return spec.label_of(value) is not None
    if isinstance(spec, type):
        if spec in _SCALAR_TYPES:
            if spec is not bool and isinstance(value, bool | np.bool_):
                return False
            return isinstance(value, _SCALAR_TYPES[spec])
        if spec is np.ndarray:
            return isinstance(value, np.ndarray) and _is_plain(value)
        if spec in (np.random.Generator, np.random.RandomState, np.dtype, np.generic):
            return isinstance(value, spec) and _is_plain(value)
        # an object: of a registered class that is the declared class or a subclass of it
        return _registered(value, registry) and isinstance(value, spec)
    kind = spec[0]
    if kind == "union":
        return any(_matches(value, s, registry) for s in spec[1])
    if kind == "fixed_tuple":
        return (
            type(value) is tuple
            and len(value) == len(spec[1])
            and all(_matches(v, s, registry) for v, s in zip(value, spec[1]))
        )
    if kind is dict:
        return type(value) is dict and all(
            _matches(k, spec[1], registry) and _matches(v, spec[2], registry)
            for k, v in value.items()
        )
    if kind is tuple:
        return type(value) is tuple and all(_matches(v, spec[1], registry) for v in value)
    return type(value) is kind and all(_matches(v, spec[1], registry) for v in value)


def _registered(value, registry) -> bool:
    entry = registry.get(_name(type(value)))
    return entry is not None and entry.cls is type(value)


# --------------------------------------------------------------------------
# the registry
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class _Entry:
    cls: type
    attributes: dict  # name -> normalized spec
    validate: Callable | None = None
    notes: dict = dataclasses.field(default_factory=dict)  # attribute -> why it cannot be saved

    @property
    def kind(self) -> str:
        if issubclass(self.cls, tuple) and hasattr(self.cls, "_fields"):
            return "namedtuple"
        if dataclasses.is_dataclass(self.cls):
            return "dataclass"
        return "object"


_USER_REGISTRY: dict[str, _Entry] = {}
_BUILTIN_REGISTRY: dict[str, _Entry] | None = None


def _make_entry(cls, attributes, validate, where, check_methods=True) -> _Entry:
    if not isinstance(cls, type):
        raise TypeError(f"{where}: `cls` must be a class; got {cls!r}.")
    if "<locals>" in cls.__qualname__:
        raise TypeError(f"{where}: {cls.__qualname__} is defined inside a function.")
    if issubclass(cls, type) or cls.__module__ == "builtins":
        raise TypeError(f"{where}: built-in types and metaclasses cannot be registered.")
    if getattr(cls, "__del__", None) is not None:
        raise TypeError(
            f"{where}: {cls.__qualname__} defines __del__, which would run on state read "
            "from a file; such classes cannot be registered."
        )
    if not isinstance(attributes, Mapping):
        raise TypeError(f"{where}: `attributes` must be a mapping of name to type.")
    specs = {}
    for name, spec in attributes.items():
        if not isinstance(name, str) or not name.isidentifier() or name.startswith("__"):
            raise ValueError(f"{where}: attribute name {name!r} is not allowed.")
        if check_methods and not (issubclass(cls, tuple) and hasattr(cls, "_fields")):
            shadowed = inspect.getattr_static(cls, name, None)
            if not isinstance(shadowed, types.MemberDescriptorType) and (
                callable(shadowed) or hasattr(type(shadowed), "__get__")
            ):
                raise ValueError(
                    f"{where}: attribute {name!r} would shadow {cls.__qualname__}.{name}; "
                    "a file must never replace a method or property."
                )
        specs[name] = _normalize_spec(spec, f"{where} attribute {name!r}", top=True)
    kind = _Entry(cls, {}, None).kind
    if kind == "namedtuple" and set(specs) != set(cls._fields):
        raise ValueError(f"{where}: a named tuple declares exactly its fields {cls._fields}.")
    if kind == "dataclass":
        fields = {f.name for f in dataclasses.fields(cls)}
        if not fields <= set(specs):
            raise ValueError(f"{where}: declare every field of {cls.__qualname__}: {fields}.")
    if validate is not None and not callable(validate):
        raise TypeError(f"{where}: `validate` must be callable or None.")
    return _Entry(cls, specs, validate)


def register_model_type(
    cls: type, attributes: Mapping[str, Any], *, validate: Callable | None = None
) -> None:
    """Allow :func:`save` / :func:`load` to store objects of ``cls``, with a closed schema.

    Registration is done by code (a module that defines a model class calls
    this at import); a file can never add a class. A file may then contain
    objects of ``cls`` whose attributes are exactly among ``attributes`` and of
    the declared types; anything else in a file is refused before any object
    is built.

    Parameters
    ----------
    cls : type
        The class, looked up by its real ``__module__`` and ``__qualname__``
        (a class defined inside a function, a built-in type or a class with a
        ``__del__`` method cannot be registered). A named tuple declares
        exactly its fields; a dataclass at least its fields.
    attributes : mapping of str to type
        The attributes an instance may have (a saved object may have fewer)
        and the type of each:

        * ``bool``, ``int``, ``float``, ``complex``, ``str``, ``np.ndarray``
          (of a numeric, bool, string or datetime dtype), ``np.generic``,
          ``np.dtype``, ``np.random.Generator``, ``np.random.RandomState``,
          ``None``;
        * ``"plain"``: any plain value (nested lists, tuples, dicts of the
          above, no objects);
        * a class: an object of a registered class that is this class or a
          subclass of it (``object``: of any registered class);
        * ``A | B``, ``list[A]``, ``tuple[A, ...]``, ``tuple[A, B]``,
          ``set[A]``, ``dict[str, A]``; bare ``list``, ``tuple``, ``dict``
          hold plain values;
        * a dict ``{label: value}`` given by code: the attribute must be one of
          these values (compared by identity, element-wise for tuples) and the
          file stores only the label. This is how a model holding functions
          is saved: the functions never come from the file.
    validate : callable, optional
        Called with each rebuilt object; raises ``ValueError`` when its state
        is inconsistent (e.g. array shapes that native code would trust).

    Raises
    ------
    TypeError, ValueError
        If the class or a declared type is not allowed, an attribute name
        would shadow a method or property of the class, or ``cls`` was already
        registered with another schema.

    Examples
    --------
    >>> import numpy as np
    >>> import romkit
    >>> class Offset:  # defined at module level in your package
    ...     def fit(self, X, y):
    ...         self.model_ = romkit.Kriging().fit(X, y)
    ...         self.value_ = np.mean(y)
    ...         return self
    >>> romkit.register_model_type(Offset, {"model_": romkit.Kriging, "value_": float})
    """
    entry = _make_entry(cls, attributes, validate, "register_model_type")
    key = _name(cls)
    if key in _builtin_registry():
        raise ValueError(f"register_model_type: {key} is registered by romkit already.")
    old = _USER_REGISTRY.get(key)
    if old is not None and (
        old.cls is not cls or old.attributes != entry.attributes or old.validate is not validate
    ):
        raise ValueError(f"register_model_type: {key} is registered already with another schema.")
    _USER_REGISTRY[key] = entry


def _registry() -> dict[str, _Entry]:
    return {**_builtin_registry(), **_USER_REGISTRY}


def _sk(*names):
    """Attributes every scikit-learn estimator may set in ``fit``."""
    return dict.fromkeys(("n_features_in_", "feature_names_in_", *names), _PLAIN)


def _plain(names: str, **typed):
    out = dict.fromkeys(names.split(), _PLAIN)
    out.update(typed)
    return out


def _validate_svc(svc) -> None:
    """Check the shapes libsvm trusts when an SVC predicts (it does not check them itself)."""
    try:
        n_sup = np.asarray(svc._n_support)
        sv = svc.support_vectors_
        n_class = n_sup.size
        pairs = n_class * (n_class - 1) // 2
        ok = (
            not svc._sparse
            and n_class >= 2
            and n_sup.dtype.kind == "i"
            and n_sup.ndim == 1
            and (n_sup >= 0).all()
            and sv.ndim == 2
            and sv.dtype == np.float64
            and int(n_sup.sum()) == sv.shape[0]
            and svc.support_.shape == (sv.shape[0],)
            and svc._dual_coef_.shape == (n_class - 1, sv.shape[0])
            and svc._intercept_.shape == (pairs,)
            and np.asarray(svc.classes_).shape == (n_class,)
            and np.asarray(svc._probA).size in (0, pairs)
            and np.asarray(svc._probB).size in (0, pairs)
            and sv.shape[1] == svc.n_features_in_
        )
    except (AttributeError, TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError("the saved SVC's support vectors, coefficients and classes disagree.")


def _builtin_registry() -> dict[str, _Entry]:
    """Build (once) the fixed registry: romkit's estimators and the sklearn classes they hold."""
    global _BUILTIN_REGISTRY
    if _BUILTIN_REGISTRY is not None:
        return _BUILTIN_REGISTRY
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process import kernels as K
    from sklearn.svm import SVC

    from romkit._cokriging import CoKriging, MultiLevelCoKriging
    from romkit._gp import OptimizationRun
    from romkit._groups import ColumnGroupRegressor
    from romkit._kriging import Kriging
    from romkit._mf_joint import JointFit
    from romkit._pod import ModeGroups, MultiFidelityPOD, PODBasis, PODSurrogate
    from romkit._smt import SMTRegressor
    from romkit._sparse import LocalKriging
    from romkit.dynamics._blocks import Hammerstein, Wiener, WienerHammerstein
    from romkit.dynamics._convolution import NonlinearCorrection, StepResponseModel
    from romkit.dynamics._effective import EffectiveDynamics
    from romkit.dynamics._narx import NARX
    from romkit.dynamics._regularized import RegularizedVolterra
    from romkit.dynamics._surrogate import KernelLOOResult, KernelSurrogate
    from romkit.dynamics._volterra import TimeVolterra
    from romkit.stability._modal import ModalStability
    from romkit.stability._svm import DecisionGrid, SVMBoundary
    from romkit.validation import LeaveOneOutResult

    model = object  # any registered object (a regressor, a dynamic model, ...)
    table = {
        OptimizationRun: _plain("theta_start theta log_likelihood n_evaluations converged message"),
        Kriging: {
            **_sk(),
            **_plain(
                "poly corr theta0 theta_bounds optimize normalize nugget n_starts random_state "
                "output_variance X_train_ _G _L _Q _Xn _gamma _powers _sigma2n _single _x_mean "
                "_x_std _y_mean _y_std beta_ condition_number_ log_likelihood_ n_trend_terms_ "
                "nugget_ sigma2_ theta_ y_train_ noise std_calibration noise_ noise_ratio_ "
                "std_scale_ _known_noise _noise_kind _noise_n _qii likelihood likelihood_ "
                "loo_log_density_ calibration_z_ profile_starts theta_uncertainty _mixture "
                "theta_draws_ theta_weights_ theta_ess_",
                optimization_runs_=list[OptimizationRun],
            ),
        },
        CoKriging: {
            **_sk(),
            **_plain(
                "rho poly poly_diff corr theta_bounds theta_cheap theta_diff nugget n_starts "
                "random_state shared_theta X_exp_ _rho _single _yc_hat_exp _yc_mean _yc_std "
                "_ye_mean _ye_std n_outputs_ rho_ rho_raw_ theta_diff_log_likelihood_ y_exp_ "
                "noise std_calibration discrepancy_prior selection selection_",
                cheap_model_=Kriging | CoKriging | list[Kriging] | None,  # a list: one per output
                diff_model_=Kriging | list[Kriging] | None,
                estimators_=list[CoKriging] | None,
                joint_=JointFit | None,
            ),
        },
        JointFit: _plain(
            "Xn level theta rho lam sigma2 powers chol Q G beta gamma nugget loglik x_mean "
            "x_std y_mean y_std corr"
        ),
        MultiLevelCoKriging: {
            **_sk(),
            **_plain(
                "rho poly poly_diff corr theta_bounds nugget n_starts random_state _single "
                "n_levels_ n_outputs_ rho_ discrepancy_prior selection selection_",
                steps_=list[CoKriging],
                joint_=JointFit | None,
            ),
        },
        PODBasis: {
            **_sk(),
            **_plain(
                "n_components energy center all_singular_values_ components_ energy_ratio_ "
                "mean_ n_components_ singular_values_"
            ),
        },
        ModeGroups: _plain("groups n_outputs n_outputs_", estimators=list[model]),
        ColumnGroupRegressor: {
            **_sk(),
            **_plain(
                "groups groups_ n_outputs_ _single _takes",
                regressor=model | None,
                estimators_=list[model],
            ),
        },
        PODSurrogate: {
            **_sk(),
            **_plain(
                "functionals mode_groups _single mode_groups_ n_modes_regressed_ n_points_",
                basis=PODBasis | None,
                basis_=PODBasis,
                regressor=model | None,
                regressor_=model | None,
            ),
        },
        LocalKriging: {
            **_sk(),
            **_plain(
                "poly corr theta_bounds nugget n_fit n_neighbors exact_max_n overlap n_starts "
                "random_state "
                "_F _Xn _Yn _hoods _ladder _centers_metric centers_ fit_indices_ n_neighbors_ "
                "neighbourhood_nuggets_ nugget_ sigma2_ theta_ y_train_ X_train_",
                kriging_=Kriging,
            ),
        },
        MultiFidelityPOD: {
            **_sk(),
            **_plain(
                "functionals mode_groups mode_groups_ n_points_",
                basis=PODBasis | None,
                basis_=PODBasis,
                cokriging=CoKriging | None,
                cokriging_=model | None,
            ),
        },
        StepResponseModel: {
            **_sk(),
            **_plain(
                "step_responses dt y0 input_ref kind method _ref _y0 dc_gain_ dt_ "
                "impulse_responses_ n_inputs_ n_outputs_ step_responses_"
            ),
        },
        NonlinearCorrection: {
            **_sk(),
            **_plain(
                "delta n_inputs_ n_outputs_",
                linear_model=model,
                linear_model_=model,
                steady_model=model,
                steady_model_=model,
            ),
        },
        EffectiveDynamics: {
            **_sk(),
            **_plain(
                "order kernel ridge n_freq band_hz memory tail input_ref dt n_iter warmup causal "
                "offset holdout holdout_rmse_ _qfactors _ref acausal_fraction_ dt_ frequencies_ "
                "input_offset_ kernel1_ "
                "kernel1_freq_ kernel1_two_sided_ kernel2_ kernel2_freq_ kernel2_two_sided_ "
                "lags_ n_fft_ n_freq_ n_inputs_ n_maneuvers_ n_outputs_ n_steps_ n_unknowns_ "
                "output_offset_ rank_deficiency_ solver_ tail_change_",
                steady_model=model | None,
            ),
        },
        RegularizedVolterra: {
            **_sk(),
            **_plain(
                "order memory memory2 memory3 prior dt holdout _factors _phi_means dt_ coef_cov_ "
                "holdout_rmse_ hyperparameters_ kernel1_ kernel2_ kernel3_ n_fit_rows_ "
                "n_inputs_ n_outputs_ neg_log_marginal_ output_offset_ _data_scales"
            ),
        },
        NARX: {
            **_sk(),
            **_plain(
                "ylag ulag degree intercept n_terms criterion max_terms elag refine max_nfev "
                "divergence_factor dt dt_ n_inputs_ n_outputs_ coef_ coef_cov_ criterion_path_ "
                "err_ max_lag_ n_pruned_ noise_coef_ noise_var_ refine_cost_ refined_ "
                "regressors_ simulation_var_ stable_ support_ term_names_ terms_ ulags_ ylags_ "
                "y_mean_ y_range_"
            ),
        },
        Hammerstein: {
            **_sk(),
            **_plain(
                "degree memory dt refine dt_ kernel_ poly_ output_offset_ n_inputs_ n_outputs_"
            ),
        },
        Wiener: {
            **_sk(),
            **_plain("degree memory dt refine dt_ kernel_ poly_ n_inputs_ n_outputs_", bla_=model),
        },
        WienerHammerstein: {
            **_sk(),
            **_plain(
                "degree memory dt refine dt_ kernel_in_ kernel_out_ poly_ output_offset_ "
                "start_ cost_ n_inputs_ n_outputs_"
            ),
        },
        TimeVolterra: {
            **_sk(),
            **_plain(
                "kernel1 kernel2 dt y0 input_ref _factors _ref _y0 dt_ kernel1_ kernel2_ "
                "n_inputs_ n_outputs_"
            ),
        },
        KernelSurrogate: {
            **_sk(),
            **_plain(
                "kind dt conditions_ dt_ kernel_shape_ kernels_",
                regressor=model | None,
                regressor_=model | None,
            ),
        },
        SVMBoundary: {
            **_sk(),
            **_plain(
                "kernel C gamma bounds bounds_ classes_ gamma_ training_errors_",
                svc_=SVC | None,
            ),
        },
        # unfitted only: a trained SMT model is an object of another package
        SMTRegressor: {**_sk(), **_plain("_single n_outputs_", model=str, options=dict | None)},
        KernelLOOResult: _plain("predictions kernels relative_errors method"),
        LeaveOneOutResult: _plain("predictions y method"),
        DecisionGrid: _plain("axes values"),
        ModalStability: _plain(
            "method dt eigenvalues continuous_eigenvalues frequencies_hz damping_ratios "
            "growth_rates spectral_radius margin stable details"
        ),
        # scikit-learn: what romkit models hold
        GaussianProcessRegressor: {
            **_sk(),
            **_plain(
                "alpha optimizer n_restarts_optimizer normalize_y copy_X_train n_targets "
                "random_state _y_train_mean _y_train_std X_train_ y_train_ "
                "log_marginal_likelihood_value_ L_ alpha_",
                kernel=K.Kernel | None,
                kernel_=K.Kernel,
                _rng=np.random.RandomState | np.random.Generator | None,
            ),
        },
        K.ConstantKernel: _plain("constant_value constant_value_bounds"),
        K.WhiteKernel: _plain("noise_level noise_level_bounds"),
        K.RBF: _plain("length_scale length_scale_bounds"),
        K.Matern: _plain("length_scale length_scale_bounds nu"),
        K.RationalQuadratic: _plain("length_scale alpha length_scale_bounds alpha_bounds"),
        K.ExpSineSquared: _plain("length_scale periodicity length_scale_bounds periodicity_bounds"),
        K.DotProduct: _plain("sigma_0 sigma_0_bounds"),
        K.Sum: {"k1": K.Kernel, "k2": K.Kernel},
        K.Product: {"k1": K.Kernel, "k2": K.Kernel},
        K.Exponentiation: {"kernel": K.Kernel, "exponent": float | int},
        SVC: _sk(
            *(
                "decision_function_shape break_ties kernel degree gamma coef0 tol C nu epsilon "
                "shrinking probability cache_size class_weight verbose max_iter random_state "
                "_sparse class_weight_ classes_ _effective_probability _gamma support_ "
                "support_vectors_ _n_support dual_coef_ intercept_ _probA _probB fit_status_ "
                "_num_iter shape_fit_ _intercept_ _dual_coef_ n_iter_"
            ).split()
        ),
    }
    validators = {SVC: _validate_svc}
    notes = {
        SMTRegressor: {
            "model_": "a trained SMT model cannot be stored without pickle (it is an object of "
            "the smt package); save the training data and refit, or use romkit.Kriging"
        }
    }
    reg = {}
    for cls, attrs in table.items():
        entry = _make_entry(cls, attrs, validators.get(cls), f"romkit registry ({cls.__name__})")
        reg[_name(cls)] = dataclasses.replace(entry, notes=notes.get(cls, {}))
    _BUILTIN_REGISTRY = reg
    return reg


# --------------------------------------------------------------------------
# random generators: their documented state, never a pickle
# --------------------------------------------------------------------------
def _bit_generators() -> dict[str, type]:
    r = np.random
    return {_name(c): c for c in (r.PCG64, r.PCG64DXSM, r.MT19937, r.Philox, r.SFC64)}


# --------------------------------------------------------------------------
# encoding
# --------------------------------------------------------------------------
class _Encoder:
    def __init__(self, registry):
        self.registry = registry
        self.arrays: dict[str, np.ndarray] = {}
        self._ids: dict[int, str] = {}

    def array(self, a: np.ndarray, path: str):
        if a.dtype.kind in _ARRAY_KINDS and a.dtype.fields is None and a.dtype.subdtype is None:
            key = self._ids.get(id(a))
            if key is None:
                key = f"a{len(self.arrays)}"
                self.arrays[key] = a
                self._ids[id(a)] = key
            return {"__ndarray__": key}
        if a.dtype.kind == "O":
            return {
                "__objarray__": list(a.shape),
                "items": [self.encode(v, f"{path}[{i}]") for i, v in enumerate(a.ravel())],
            }
        raise TypeError(f"cannot save `{path}`: arrays of dtype {a.dtype} are not supported.")

    def key(self, k, path):
        if not _is_key(k):
            raise TypeError(
                f"cannot save `{path}`: dict keys and set items must be strings, numbers, "
                f"bools, None or tuples of those; got {type(k).__qualname__}."
            )
        return self.encode(k, path)

    def encode(self, obj: Any, path: str):
        if obj is None or isinstance(obj, bool | str) and type(obj) in (bool, str):
            return obj
        if type(obj) is int:
            return obj
        if type(obj) is float:
            return obj if math.isfinite(obj) else {"__float__": repr(obj)}
        if type(obj) is complex:
            return {"__complex__": [self.encode(obj.real, path), self.encode(obj.imag, path)]}
        if isinstance(obj, np.ndarray) and type(obj) is np.ndarray:
            return self.array(obj, path)
        if isinstance(obj, np.generic) and obj.dtype.kind in _ARRAY_KINDS:
            return {"__npscalar__": self.array(np.asarray(obj), path)}
        if type(obj) is list:
            return {"__list__": [self.encode(v, f"{path}[{i}]") for i, v in enumerate(obj)]}
        if type(obj) is tuple:
            return {"__tuple__": [self.encode(v, f"{path}[{i}]") for i, v in enumerate(obj)]}
        if type(obj) in (set, frozenset):
            kind = "__frozenset__" if type(obj) is frozenset else "__set__"
            return {kind: [self.key(v, f"{path}{{}}") for v in sorted(obj, key=repr)]}
        if type(obj) is dict:
            return {
                "__dict__": [
                    [self.key(k, f"{path} key"), self.encode(v, f"{path}[{k!r}]")]
                    for k, v in obj.items()
                ]
            }
        if type(obj) is np.random.Generator:
            bg = obj.bit_generator
            return {"__generator__": self.bit_generator(bg, path), "state": self.state(bg, path)}
        if type(obj) is np.random.RandomState:
            state = obj.get_state(legacy=False)
            bg = obj._bit_generator
            return {
                "__randomstate__": self.bit_generator(bg, path),
                "state": self.encode(state, f"{path}.get_state()"),
            }
        if isinstance(obj, np.dtype):
            if obj.kind not in _ARRAY_KINDS or obj.fields is not None:
                raise TypeError(f"cannot save `{path}`: dtype {obj} is not a plain dtype.")
            return {"__dtype__": obj.str}
        return self.instance(obj, path)

    def bit_generator(self, bg, path):
        name = _name(type(bg))
        if name not in _bit_generators():
            raise TypeError(f"cannot save `{path}`: bit generator {name} is not one of NumPy's.")
        return name

    def state(self, bg, path):
        return self.encode(bg.state, f"{path}.bit_generator.state")

    def instance(self, obj: Any, path: str):
        cls = type(obj)
        name = _name(cls)
        entry = self.registry.get(name)
        if entry is None or entry.cls is not cls:
            what = "a callable" if callable(obj) and not hasattr(obj, "get_params") else "objects"
            raise TypeError(
                f"cannot save `{path}`: {what} of {cls.__module__}.{cls.__qualname__} cannot be "
                "stored without pickle (only plain data and objects of registered classes: "
                "romkit's estimators and the scikit-learn classes they hold). Replace it by such "
                "an object (e.g. a fitted regressor instead of a function), or register the "
                "class, with the types of its attributes, by romkit.register_model_type."
            )
        if entry.kind == "namedtuple":
            state = dict(zip(cls._fields, obj))
        elif entry.kind == "dataclass" and not hasattr(obj, "__dict__"):
            state = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        elif hasattr(obj, "__dict__"):
            state = dict(vars(obj))
        else:
            raise TypeError(f"cannot save `{path}`: {name} has no attribute dictionary.")
        items = []
        for k, v in state.items():
            spec = entry.attributes.get(k, _MISSING)
            where = f"{path}.{k}"
            if spec is _MISSING:
                why = entry.notes.get(k) or (
                    f"{cls.__qualname__} has no attribute {k!r} in its registered schema "
                    "(register_model_type declares the attributes a class may have)"
                )
                raise TypeError(f"cannot save `{where}`: {why}.")
            if not _matches(v, spec, self.registry):
                if callable(v) and not isinstance(v, type) and not hasattr(v, "get_params"):
                    raise TypeError(
                        f"cannot save `{where}`: a callable ({type(v).__qualname__}) cannot be "
                        "stored without pickle; pass a fitted estimator instead of a function."
                    )
                raise TypeError(
                    f"cannot save `{where}`: expected {_spec_repr(spec)}, got "
                    f"{type(v).__module__}.{type(v).__qualname__}."
                )
            if isinstance(spec, _Choice):
                items.append([k, {"__choice__": spec.label_of(v)}])
            else:
                items.append([k, self.encode(v, where)])
        tag = "__namedtuple__" if entry.kind == "namedtuple" else "__object__"
        if tag == "__namedtuple__":
            return {tag: name, "items": [v for _, v in items]}
        return {tag: name, "state": items}


_MISSING = object()


# --------------------------------------------------------------------------
# limits and reading
# --------------------------------------------------------------------------
def _json_depth(tree, limit: int = MAX_DEPTH) -> int:
    """Nesting depth of parsed JSON (iteratively; stops counting past ``limit``)."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict | list):
            deepest = max(deepest, d)
            if d > limit:
                return d
            items = node.values() if isinstance(node, dict) else node
            stack.extend((v, d + 1) for v in items if isinstance(v, dict | list))
    return deepest


class _Refused(ValueError):
    """A model file refused by :func:`load` (a ``ValueError`` naming the file)."""


class _Archive:
    """Reads only the members the tree references, each checked before decompression."""

    def __init__(self, zf: zipfile.ZipFile, path: Path, max_bytes: int):
        self.zf, self.path, self.max_bytes = zf, path, max_bytes
        self.total = 0
        self.cache: dict[str, np.ndarray] = {}

    def fail(self, msg: str):
        raise _Refused(f"{str(self.path)!r}: {msg}")

    def array(self, key) -> np.ndarray:
        if not isinstance(key, str) or not re.fullmatch(r"a\d{1,9}", key):
            self.fail(f"corrupt model file: bad array reference {key!r:.80}.")
        if key in self.cache:
            return self.cache[key]
        try:
            info = self.zf.getinfo(f"{key}.npy")
        except KeyError:
            self.fail(f"corrupt model file: array {key!r} is missing.")
        budget = self.max_bytes - self.total
        if info.file_size > budget + 65536:
            self.limit(info.file_size)
        try:
            with self.zf.open(info) as f:
                version = np.lib.format.read_magic(f)
                if version == (1, 0):
                    shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
                elif version == (2, 0):
                    shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
                else:
                    self.fail(f"array {key!r} uses .npy format {version}, not 1.0 or 2.0.")
                if dtype.kind not in _ARRAY_KINDS or dtype.fields is not None or dtype.subdtype:
                    self.fail(f"array {key!r} has dtype {dtype}, not a plain dtype.")
                if not all(type(n) is int and n >= 0 for n in shape):
                    self.fail(f"array {key!r} has an invalid shape {shape!r:.80}.")
                count = math.prod(shape)
                nbytes = count * dtype.itemsize
                if nbytes > budget:
                    self.limit(nbytes)
                if info.file_size != f.tell() + nbytes:
                    self.fail(
                        f"corrupt model file: array {key!r} declares {nbytes} bytes in its "
                        f"header but its archive member holds {info.file_size - f.tell()}."
                    )
                data = bytearray(nbytes)
                view, done = memoryview(data), 0
                while done < nbytes:
                    n = f.readinto(view[done:])
                    if not n:
                        self.fail(f"corrupt model file: array {key!r} is truncated.")
                    done += n
                if f.read(1):  # also makes zipfile check the member's CRC
                    self.fail(f"corrupt model file: array {key!r} is longer than declared.")
        except _Refused:
            raise
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            self.fail(f"corrupt model array {key!r} ({exc}).")
        self.total += nbytes
        a = np.frombuffer(data, dtype=dtype, count=count)
        a = a.reshape(shape[::-1]).T if fortran else a.reshape(shape)
        self.cache[key] = a
        return a

    def limit(self, nbytes):
        self.fail(
            f"the arrays of this file need more than the max_bytes limit of {self.max_bytes} "
            f"bytes (at least {self.total + nbytes}); if you expect a model this large, load "
            "it with romkit.load(path, max_bytes=...) set above that."
        )


# --------------------------------------------------------------------------
# decoding
# --------------------------------------------------------------------------
class _Decoder:
    def __init__(self, archive: _Archive, registry: dict[str, _Entry]):
        self.archive = archive
        self.registry = registry

    def fail(self, msg: str):
        self.archive.fail(msg)

    def decode(self, node: Any, spec=_PLAIN, path="model"):
        """Rebuild ``node``; its value must have the attribute type ``spec``."""
        if isinstance(spec, _Choice):
            label = node.get("__choice__") if isinstance(node, dict) and len(node) == 1 else None
            for k, v in spec.table:
                if isinstance(label, str) and k == label:
                    return v
            self.fail(f"`{path}` must be one of the labels {[k for k, _ in spec.table]}.")
        value = self.node(node, spec, path)
        if not _matches(value, spec, self.registry):
            self.fail(
                f"`{path}` must be {_spec_repr(spec)}; the file holds "
                f"{type(value).__module__}.{type(value).__qualname__}."
            )
        return value

    def items(self, node, key, path):
        seq = node.get(key)
        if not isinstance(seq, list):
            self.fail(f"corrupt model file: `{path}` is not a list of items.")
        return seq

    def node(self, node: Any, spec, path):  # noqa: C901 - one branch per tag
        if node is None or type(node) in (bool, int, float, str):
            return node
        if not isinstance(node, dict) or len(node) == 0:
            self.fail(f"corrupt model file: unexpected node {node!r:.80} at `{path}`.")
        tag = next(iter(node))
        if tag == "__ndarray__":
            return self.archive.array(node[tag])
        if tag == "__npscalar__":
            inner = node[tag]
            if not (isinstance(inner, dict) and "__ndarray__" in inner):
                self.fail(f"corrupt model file: bad scalar at `{path}`.")
            a = self.archive.array(inner["__ndarray__"])
            if a.shape != ():
                self.fail(f"corrupt model file: scalar at `{path}` is not 0-d.")
            return a[()]
        if tag == "__objarray__":
            shape = node[tag]
            items = self.items(node, "items", path)
            if (
                not isinstance(shape, list)
                or not all(type(n) is int and n >= 0 for n in shape)
                or math.prod(shape) != len(items)
            ):
                self.fail(f"corrupt model file: bad object-array shape at `{path}`.")
            out = np.empty(len(items), dtype=object)
            for i, v in enumerate(items):
                out[i] = self.decode(v, _ANY, f"{path}[{i}]")
            return out.reshape(shape)
        if tag == "__float__":
            if node[tag] not in ("nan", "inf", "-inf"):
                self.fail(f"corrupt model file: bad float {node[tag]!r:.40} at `{path}`.")
            return float(node[tag])
        if tag == "__complex__":
            parts = node[tag]
            if not (isinstance(parts, list) and len(parts) == 2):
                self.fail(f"corrupt model file: bad complex at `{path}`.")
            re_, im = (self.decode(p, float, path) for p in parts)
            return complex(re_, im)
        if tag in ("__list__", "__tuple__", "__set__", "__frozenset__"):
            seq = node[tag]
            if not isinstance(seq, list):
                self.fail(f"corrupt model file: `{path}` is not a list.")
            if tag in ("__set__", "__frozenset__"):
                vals = [self.decode(v, _PLAIN, f"{path}{{}}") for v in seq]
                if not all(_is_key(v) for v in vals):
                    self.fail(f"set items at `{path}` must be strings, numbers or tuples.")
                return set(vals) if tag == "__set__" else frozenset(vals)
            item_specs = _item_specs(spec, len(seq), tuple if tag == "__tuple__" else list)
            vals = [
                self.decode(v, s, f"{path}[{i}]") for i, (v, s) in enumerate(zip(seq, item_specs))
            ]
            return vals if tag == "__list__" else tuple(vals)
        if tag == "__dict__":
            pairs = node[tag]
            if not isinstance(pairs, list) or not all(
                isinstance(p, list) and len(p) == 2 for p in pairs
            ):
                self.fail(f"corrupt model file: bad dict at `{path}`.")
            kspec, vspec = _dict_specs(spec)
            out = {}
            for k, v in pairs:
                key = self.decode(k, kspec, f"{path} key")
                if not _is_key(key):
                    self.fail(f"dict keys at `{path}` must be strings, numbers or tuples.")
                out[key] = self.decode(v, vspec, f"{path}[{key!r:.40}]")
            return out
        if tag in ("__generator__", "__randomstate__"):
            cls = _bit_generators().get(node[tag]) if isinstance(node[tag], str) else None
            if cls is None:
                self.fail(f"`{path}`: {node[tag]!r:.80} is not one of NumPy's bit generators.")
            state = self.decode(node.get("state"), (dict, _PLAIN, _PLAIN), f"{path}.state")
            try:
                if tag == "__generator__":
                    bg = cls()
                    bg.state = state
                    return np.random.Generator(bg)
                rs = np.random.RandomState(cls())
                rs.set_state(state)
                return rs
            except (TypeError, ValueError, KeyError, OverflowError) as exc:
                self.fail(f"`{path}`: invalid random generator state ({exc}).")
        if tag == "__dtype__":
            try:
                dt = np.dtype(node[tag]) if isinstance(node[tag], str) else None
            except TypeError:
                dt = None
            if dt is None or dt.kind not in _ARRAY_KINDS or dt.fields is not None:
                self.fail(f"`{path}`: {node[tag]!r:.40} is not a plain dtype.")
            return dt
        if tag in ("__object__", "__namedtuple__"):
            return self.instance(node, tag, path)
        if tag in ("__type__", "__enum__"):
            self.fail(
                f"refusing to load `{path}` as a {tag.strip('_')} ({node[tag]!r:.120}): not a "
                "class of the expected kind (types, enums and functions are never restored "
                "from a file)."
            )
        self.fail(f"corrupt model file: unknown tag {tag!r:.40} at `{path}`.")

    def instance(self, node, tag, path):
        name = node[tag]
        entry = self.registry.get(name) if isinstance(name, str) else None
        if entry is None:
            self.fail(
                f"refusing to load `{path}`: {name!r:.120} is not a registered model class "
                "(only romkit's estimators, the scikit-learn classes they hold and classes "
                "registered by code with romkit.register_model_type are rebuilt; a file can "
                "never name a module to import)."
            )
        cls = entry.cls
        if (tag == "__namedtuple__") != (entry.kind == "namedtuple"):
            self.fail(f"corrupt model file: `{path}` stores {name} with the wrong tag.")
        if tag == "__namedtuple__":
            vals = self.items(node, "items", path)
            if len(vals) != len(cls._fields):
                self.fail(f"`{path}`: {name} has {len(cls._fields)} fields.")
            pairs = list(zip(cls._fields, vals))
        else:
            pairs = self.items(node, "state", path)
            if not all(
                isinstance(p, list) and len(p) == 2 and isinstance(p[0], str) for p in pairs
            ):
                self.fail(f"corrupt model file: bad attribute list at `{path}`.")
        state = {}
        for k, v in pairs:
            spec = entry.attributes.get(k, _MISSING)
            if spec is _MISSING:
                self.fail(
                    f"refusing to load `{path}`: {cls.__qualname__} has no attribute {k!r:.80} "
                    "in its registered schema."
                )
            if k in state:
                self.fail(f"corrupt model file: attribute {k!r} twice at `{path}`.")
            state[k] = self.decode(v, spec, f"{path}.{k}")
        if entry.kind == "namedtuple":
            obj = tuple.__new__(cls, [state[f] for f in cls._fields])
        else:
            obj = object.__new__(cls)
            if entry.kind == "dataclass":
                missing = {f.name for f in dataclasses.fields(cls)} - set(state)
                if missing:
                    self.fail(f"`{path}`: {name} lacks the fields {sorted(missing)}.")
            if hasattr(obj, "__dict__"):
                obj.__dict__.update(state)
            else:
                for k, v in state.items():
                    object.__setattr__(obj, k, v)
        if entry.validate is not None:
            try:
                entry.validate(obj)
            except ValueError as exc:
                self.fail(f"refusing to load `{path}`: {exc}")
        return obj


def _item_specs(spec, n, container):
    """Return the attribute type of each item of a list/tuple node (from the container's)."""
    specs = (
        [spec]
        if spec is None or isinstance(spec, type | _Plain | _Any | _Choice)
        else (list(spec[1]) if spec[0] == "union" else [spec])
    )
    for s in specs:
        if isinstance(s, _Plain | _Any) or s is object:
            return [s] * n
        if isinstance(s, tuple) and s[0] is container:
            return [s[1]] * n
        if (
            isinstance(s, tuple)
            and s[0] == "fixed_tuple"
            and container is tuple
            and (len(s[1]) == n)
        ):
            return list(s[1])
    # a container the type does not allow: decode its items as plain and let the check fail
    return [_PLAIN] * n


def _dict_specs(spec):
    specs = (
        [spec]
        if spec is None or isinstance(spec, type | _Plain | _Any | _Choice)
        else (list(spec[1]) if spec[0] == "union" else [spec])
    )
    for s in specs:
        if isinstance(s, _Plain | _Any) or s is object:
            return _PLAIN, s
        if isinstance(s, tuple) and s[0] is dict:
            return s[1], s[2]
    return _PLAIN, _PLAIN


# --------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------
def save(model, path: str | os.PathLike | typing.BinaryIO) -> Path | None:
    """Save a (fitted) romkit model to ``path`` without pickle.

    Parameters
    ----------
    model : estimator
        Any romkit estimator (Kriging, CoKriging, PODBasis, PODSurrogate,
        MultiFidelityPOD, the dynamic models, SVMBoundary, ...), fitted or not,
        possibly holding a scikit-learn ``GaussianProcessRegressor`` (with its
        kernels) or ``SVC``; an object of a class registered with
        :func:`register_model_type`; or plain data (see :func:`load`).
    path : str, path-like or binary file object
        Output file; written atomically (a ``.romkit`` or ``.npz`` suffix is
        customary, any name works). A writable binary file object (e.g.
        ``io.BytesIO``) receives the file's bytes instead.

    Returns
    -------
    pathlib.Path or None
        The path written (``None`` for a file object).

    Raises
    ------
    TypeError
        If some attribute cannot be stored without pickle (a Python function,
        an object of an unregistered class, an attribute outside its class's
        registered schema); the message names the attribute. Nothing is
        written then.

    Notes
    -----
    Random generators are stored as their documented state (the bit
    generator's name and ``state`` dict); a ``RandomState`` also keeps its
    cached Gaussian. Every file :func:`save` writes can be read by :func:`load`
    of the same romkit.
    """
    from romkit.utils import atomic_write_bytes

    registry = _registry()
    enc = _Encoder(registry)
    root = type(model).__name__
    tree = enc.encode(model, root)
    params = None
    if hasattr(model, "get_params") and _name(type(model)) in registry:
        # recorded for reading the file by eye (load rebuilds from the tree): each parameter
        # encoded as the attribute of the same name (a table of values as its label)
        specs = registry[_name(type(model))].attributes
        pairs = []
        for k, v in model.get_params(deep=False).items():
            spec = specs.get(k)
            if isinstance(spec, _Choice) and spec.label_of(v) is not None:
                node = {"__choice__": spec.label_of(v)}
            else:
                node = enc.encode(v, f"{root}.get_params()[{k!r}]")
            pairs.append([k, node])
        params = {"__dict__": pairs}
    header = {
        "format": _FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "versions": _versions(),
        "estimator": _name(type(model)),
        "params": params,
        "tree": tree,
    }
    text = json.dumps(header, allow_nan=False).encode("utf-8")
    if len(text) > MAX_HEADER_BYTES or _json_depth(header) > MAX_DEPTH:
        raise TypeError(
            f"cannot save {root}: its description exceeds the model-file limits (header "
            f"{MAX_HEADER_BYTES} bytes, nesting depth {MAX_DEPTH}); store large data as arrays."
        )
    buf = io.BytesIO()
    np.savez_compressed(buf, **enc.arrays)
    # the header goes into the same zip (np.load ignores non-.npy members)
    with zipfile.ZipFile(buf, "a", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_HEADER, text)
    if hasattr(path, "write"):
        path.write(buf.getvalue())
        return None
    return atomic_write_bytes(path, buf.getvalue())


def load(
    path: str | os.PathLike | typing.BinaryIO,
    *,
    strict: bool = False,
    expected: type | tuple[type, ...] | None = None,
    max_bytes: int = DEFAULT_MAX_BYTES,
):
    """Load a model written by :func:`save`; a crafted file cannot run code.

    What is trusted: the code of romkit, scikit-learn and NumPy, and of classes
    your code registered with :func:`register_model_type`. What is not: the
    file. A file is rebuilt only from plain values (numbers, strings, NumPy
    arrays of numeric, bool, string or datetime dtype read without pickle,
    lists, tuples, sets and dicts of those, random-generator states) and from
    objects of registered classes, each attribute checked against its class's
    declared schema; no function, type or module is ever taken from the file,
    and no module the file names is imported. A class is matched by the real
    ``__module__:__qualname__`` of the registered class object, never by a
    prefix of a name written in the file.

    Not protected: the *values* of a well-formed file. A file from an untrusted
    source can hold a model that predicts wrong numbers, or arrays as large as
    ``max_bytes``; only load models you would also trust to predict.

    Parameters
    ----------
    path : str, path-like or binary file object
        The file (a readable, seekable binary file object such as
        ``io.BytesIO`` works too).
    strict : bool, default False
        When the file was written by another romkit version, or another
        scikit-learn or NumPy minor version, raise instead of warning.
    expected : class or tuple of classes, optional
        The class(es) the model must be an instance of (e.g.
        ``romkit.stability.SVMBoundary``); checked from the header before
        anything else is read.
    max_bytes : int, default 2**30
        Most bytes the file's arrays may take once loaded (1 GiB by default);
        checked from each array's header before it is decompressed. Raise it
        for a larger model you trust.

    Returns
    -------
    object
        The model, with the attributes it had when saved.

    Raises
    ------
    ValueError
        Not a romkit model file, a corrupt file, an unknown file format
        (``format_version`` must be a positive integer this romkit reads), an
        object of an unregistered class or with attributes outside its
        schema, a model of another class than ``expected`` (or than the
        header states), a limit exceeded (header size
        :data:`MAX_HEADER_BYTES`, nesting depth :data:`MAX_DEPTH`,
        ``max_bytes``), or (``strict=True``) different versions. The message
        names the file and the problem.

    Warns
    -----
    ModelVersionWarning
        When the versions that wrote the file differ from the running ones
        (predictions may then differ; refit to be sure).
    """
    if type(strict) is not bool:
        raise TypeError(f"`strict` must be a bool; got {strict!r}.")
    if type(max_bytes) is not int or max_bytes < 0:
        raise ValueError(f"`max_bytes` must be a non-negative int; got {max_bytes!r}.")
    if expected is not None:
        kinds = expected if isinstance(expected, tuple) else (expected,)
        if not kinds or not all(isinstance(k, type) for k in kinds):
            raise TypeError(f"`expected` must be a class or a tuple of classes; got {expected!r}.")
    if hasattr(path, "read"):
        source, path = path, Path(str(getattr(path, "name", "<file object>")))
    else:
        source = path = Path(path)
    try:
        zf = zipfile.ZipFile(source)
    except (zipfile.BadZipFile, OSError) as exc:
        if isinstance(exc, FileNotFoundError | IsADirectoryError | PermissionError):
            raise
        raise ValueError(
            f"{str(path)!r} is not a romkit model file (written by romkit.save): {exc}"
        ) from None
    try:
        model = _load(zf, path, strict, kinds if expected is not None else None, max_bytes)
    except _Refused as exc:  # a plain ValueError for the caller, without the internals
        raise ValueError(str(exc)) from None
    return model


def _load(zf, path, strict, kinds, max_bytes):
    with zf:
        header = _read_header(zf, path)
        registry = _registry()
        tree = header.get("tree")
        name = header.get("estimator")
        root = (
            tree.get("__object__", tree.get("__namedtuple__")) if isinstance(tree, dict) else None
        )
        unknown = _unregistered(tree, registry)
        if unknown:  # refused before any object is built or any array read
            shown = ", ".join(repr(n[:120]) for n in unknown[:10])
            more = f" and {len(unknown) - 10} more" if len(unknown) > 10 else ""
            raise ValueError(
                f"{str(path)!r}: refusing to load {shown}{more}: not a registered model class "
                "(only romkit's estimators, the scikit-learn classes they hold and classes "
                "registered by code with romkit.register_model_type are rebuilt; a file can "
                "never name a module to import)."
            )
        if root is not None and root != name:
            raise ValueError(
                f"{str(path)!r}: the header says the model is {name!r:.120} but its tree holds "
                f"{root!r:.120}; the file was edited or damaged."
            )
        if kinds is not None:
            entry = registry.get(name) if isinstance(name, str) else None
            if entry is None or not issubclass(entry.cls, kinds):
                want = " or ".join(k.__qualname__ for k in kinds)
                raise ValueError(f"{str(path)!r} holds a {name!r:.120}, not the expected {want}.")
        _check_versions(header.get("versions"), path, strict)
        archive = _Archive(zf, path, max_bytes)
        model = _Decoder(archive, registry).decode(tree, _ANY, "model")
    if _name(type(model)) != name:
        raise ValueError(
            f"{str(path)!r}: the header says the model is {name!r:.120} but the file holds "
            f"{_name(type(model))}; the file was edited or damaged."
        )
    return model


def _unregistered(tree, registry) -> list[str]:
    """Class names a header tree uses that are not registered (like skops' untrusted types)."""
    names, stack = set(), [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            for tag in ("__object__", "__namedtuple__"):
                name = node.get(tag)
                if name is not None and (not isinstance(name, str) or name not in registry):
                    names.add(str(name))
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    return sorted(names)


def _read_header(zf: zipfile.ZipFile, path: Path) -> dict:
    try:
        info = zf.getinfo(_HEADER)
    except KeyError:
        raise ValueError(
            f"{str(path)!r} is not a romkit model file (written by romkit.save): no header."
        ) from None
    if info.file_size > MAX_HEADER_BYTES:
        raise ValueError(
            f"{str(path)!r}: its header declares {info.file_size} bytes, more than the "
            f"MAX_HEADER_BYTES limit of {MAX_HEADER_BYTES} bytes; refusing to read it."
        )
    try:
        with zf.open(info) as f:
            raw = f.read(MAX_HEADER_BYTES + 1)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise ValueError(f"{str(path)!r}: unreadable model header ({exc}).") from None
    if len(raw) > MAX_HEADER_BYTES:
        raise ValueError(f"{str(path)!r}: header larger than {MAX_HEADER_BYTES} bytes.")
    deep = (
        f"{str(path)!r}: its header is nested more than the MAX_DEPTH limit of {MAX_DEPTH} "
        "levels; refusing to decode it."
    )
    try:  # the C parser guards its recursion: a deeper text raises RecursionError
        header = json.loads(raw.decode("utf-8"))
    except RecursionError:
        raise ValueError(deep) from None
    except (json.JSONDecodeError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(
            f"{str(path)!r} is not a romkit model file (written by romkit.save): {exc}"
        ) from None
    if _json_depth(header) > MAX_DEPTH:
        raise ValueError(deep)
    if not isinstance(header, dict) or header.get("format") != _FORMAT_NAME:
        raise ValueError(f"{str(path)!r} is not a romkit model file (no romkit header).")
    fmt = header.get("format_version")
    if type(fmt) is not int or fmt < 1:
        raise ValueError(
            f"{str(path)!r}: format_version must be a positive integer; the file has {fmt!r:.40}."
        )
    if fmt > FORMAT_VERSION:
        raise ValueError(
            f"{str(path)!r} uses model file format {fmt}; this romkit reads format "
            f"{FORMAT_VERSION} and older. Upgrade romkit to load it."
        )
    if fmt not in KNOWN_FORMAT_VERSIONS:
        raise ValueError(
            f"{str(path)!r} uses model file format {fmt}, which no romkit wrote; "
            f"this romkit reads formats {sorted(KNOWN_FORMAT_VERSIONS)}."
        )
    if not isinstance(header.get("estimator"), str) or "tree" not in header:
        raise ValueError(f"{str(path)!r}: corrupt model header (no estimator or tree).")
    return header


def _check_versions(saved, path: Path, strict: bool) -> None:
    if not isinstance(saved, dict):
        saved = {}
    saved = {k: str(v)[:40] for k, v in saved.items() if isinstance(k, str)}
    now = _versions()
    problems = []
    if saved.get("romkit") != now["romkit"]:
        problems.append(f"romkit {saved.get('romkit')} (running {now['romkit']})")
    for lib, label in (("sklearn", "scikit-learn"), ("numpy", "NumPy")):
        if _minor(saved.get(lib, "0")) != _minor(now[lib]):
            problems.append(f"{label} {saved.get(lib)} (running {now[lib]})")
    if not problems:
        return
    msg = (
        f"{str(path)!r} was written with {', '.join(problems)}; its attributes may not mean "
        "the same to this version and predictions may differ. Refit the model, or load it "
        "with the versions that wrote it."
    )
    if strict:
        raise ValueError(msg)
    warnings.warn(msg, ModelVersionWarning, stacklevel=3)

"""Versioned, pickle-free persistence of fitted romkit models: :func:`save` / :func:`load`.

A model file is a NumPy ``.npz`` archive (a zip) holding

* ``__romkit__.json``: a JSON header with the file format version, the romkit,
  scikit-learn, NumPy, SciPy and Python versions that wrote it, the estimator's
  class and its parameters (``get_params(deep=False)``), and a tree that
  describes every attribute of the estimator (nested estimators included);
* one array entry per NumPy array of that tree.

Loading reads arrays with ``allow_pickle=False`` and rebuilds objects only of
classes defined in ``romkit``, ``sklearn``, ``scipy`` and ``numpy`` (by
``cls.__new__`` and the recorded attributes: no constructor, ``__reduce__`` or
``__setstate__`` runs), so a crafted file cannot execute code. A file written
by another romkit, scikit-learn or NumPy version warns with
:class:`ModelVersionWarning` (or raises with ``strict=True``); a file of a newer
format than this romkit understands is refused.

What can be saved: attributes that are ``None``, bools, numbers (complex
included), strings, NumPy arrays of numbers, booleans or strings, NumPy
scalars, lists, tuples, dicts, sets, :class:`numpy.random.Generator` objects,
dataclasses, enums and objects of the allowed packages made of these. A
Python callable (e.g. a user ``steady_model`` function) cannot be stored
without pickle: :func:`save` raises a ``TypeError`` naming the attribute.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import io
import json
import math
import os
import platform
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ModelVersionWarning", "load", "save"]

#: Version of the file layout; bumped when an older romkit could not read a new file.
FORMAT_VERSION = 1
_HEADER = "__romkit__.json"
_FORMAT_NAME = "romkit-model"
_ALLOWED_ROOTS = ("romkit", "sklearn", "scipy", "numpy")


class ModelVersionWarning(UserWarning):
    """A saved model was written by other versions of romkit or its dependencies."""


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


# --------------------------------------------------------------------------
# encoding
# --------------------------------------------------------------------------
class _Encoder:
    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}
        self._ids: dict[int, str] = {}

    def array(self, a: np.ndarray, path: str):
        if a.dtype.kind in "biufcUSmM":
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

    def encode(self, obj: Any, path: str):
        if obj is None or isinstance(obj, bool | str):
            return obj
        if isinstance(obj, int) and type(obj) is int:
            return obj
        if isinstance(obj, float) and type(obj) is float:
            return obj if math.isfinite(obj) else {"__float__": repr(obj)}
        if isinstance(obj, complex):
            return {"__complex__": [self.encode(obj.real, path), self.encode(obj.imag, path)]}
        if isinstance(obj, np.ndarray):
            return self.array(obj, path)
        if isinstance(obj, np.generic):
            return {"__npscalar__": self.array(np.asarray(obj), path)}
        if isinstance(obj, enum.Enum):
            return {"__enum__": _qualname(type(obj), path), "value": self.encode(obj.value, path)}
        if isinstance(obj, list):
            return {"__list__": [self.encode(v, f"{path}[{i}]") for i, v in enumerate(obj)]}
        if isinstance(obj, tuple) and not hasattr(obj, "_fields"):
            return {"__tuple__": [self.encode(v, f"{path}[{i}]") for i, v in enumerate(obj)]}
        if isinstance(obj, set | frozenset):
            kind = "__frozenset__" if isinstance(obj, frozenset) else "__set__"
            return {kind: [self.encode(v, f"{path}{{}}") for v in sorted(obj, key=repr)]}
        if isinstance(obj, dict) and type(obj) is dict:
            return {
                "__dict__": [
                    [self.encode(k, f"{path} key"), self.encode(v, f"{path}[{k!r}]")]
                    for k, v in obj.items()
                ]
            }
        if isinstance(obj, np.random.Generator):
            bg = obj.bit_generator
            return {
                "__generator__": _qualname(type(bg), path),
                "state": self.encode(bg.state, f"{path}.bit_generator.state"),
            }
        if isinstance(obj, np.dtype):
            return {"__dtype__": obj.str}
        if isinstance(obj, type):
            return {"__type__": _qualname(obj, path)}
        return self.instance(obj, path)

    def instance(self, obj: Any, path: str):
        cls = type(obj)
        name = _qualname(cls, path)
        if callable(obj) and not hasattr(obj, "__dict__") and not hasattr(obj, "get_params"):
            raise TypeError(f"cannot save `{path}`: {name} is a callable without state.")
        if isinstance(obj, tuple):  # a named tuple
            return {
                "__namedtuple__": name,
                "items": [self.encode(v, f"{path}.{f}") for f, v in zip(obj._fields, obj)],
            }
        if dataclasses.is_dataclass(obj) and not hasattr(obj, "__dict__"):
            state = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        elif hasattr(obj, "__dict__"):
            state = dict(vars(obj))
            for slot in getattr(cls, "__slots__", ()):
                if hasattr(obj, slot):
                    state[slot] = getattr(obj, slot)
        else:
            raise TypeError(f"cannot save `{path}`: {name} has no attribute dictionary.")
        return {
            "__object__": name,
            "state": [[k, self.encode(v, f"{path}.{k}")] for k, v in state.items()],
        }


def _qualname(cls: type, path: str) -> str:
    module = cls.__module__
    if module.split(".")[0] not in _ALLOWED_ROOTS or "<locals>" in cls.__qualname__:
        raise TypeError(
            f"cannot save `{path}`: objects of {module}.{cls.__qualname__} are not supported "
            f"(only romkit, scikit-learn, SciPy and NumPy classes, and plain data, can be "
            "stored without pickle). Replace it by such an object, e.g. a fitted regressor "
            "instead of a function."
        )
    return f"{module}:{cls.__qualname__}"


# --------------------------------------------------------------------------
# decoding
# --------------------------------------------------------------------------
def _resolve(name: str, base: type | None = None) -> type:
    """Import the class ``module:qualname`` of an allowed package (a subclass of ``base``)."""
    module, _, qual = name.partition(":")
    if module.split(".")[0] not in _ALLOWED_ROOTS:
        raise ValueError(f"refusing to load an object of {name!r}: not a romkit/sklearn class.")
    obj: Any = importlib.import_module(module)
    for part in qual.split("."):
        obj = getattr(obj, part)
    if not isinstance(obj, type) or (base is not None and not issubclass(obj, base)):
        raise ValueError(f"refusing to load {name!r}: not a class of the expected kind.")
    return obj


class _Decoder:
    def __init__(self, arrays):
        self.arrays = arrays

    def decode(self, node: Any):
        if node is None or isinstance(node, bool | int | float | str):
            return node
        if isinstance(node, list):  # pragma: no cover - every list is tagged
            raise ValueError("corrupt model file: untagged list.")
        if not isinstance(node, dict) or len(node) == 0:
            raise ValueError(f"corrupt model file: unexpected node {node!r:.80}.")
        tag = next(iter(node))
        if tag == "__ndarray__":
            key = node[tag]
            if key not in self.arrays:
                raise ValueError(f"corrupt model file: array {key!r} is missing.")
            return self.arrays[key]
        if tag == "__npscalar__":
            return self.decode(node[tag])[()]
        if tag == "__objarray__":
            items = [self.decode(v) for v in node["items"]]
            out = np.empty(len(items), dtype=object)
            out[:] = items
            return out.reshape(node[tag])
        if tag == "__float__":
            return float(node[tag])
        if tag == "__complex__":
            re, im = node[tag]
            return complex(self.decode(re), self.decode(im))
        if tag == "__list__":
            return [self.decode(v) for v in node[tag]]
        if tag == "__tuple__":
            return tuple(self.decode(v) for v in node[tag])
        if tag == "__set__":
            return {self.decode(v) for v in node[tag]}
        if tag == "__frozenset__":
            return frozenset(self.decode(v) for v in node[tag])
        if tag == "__dict__":
            return {self.decode(k): self.decode(v) for k, v in node[tag]}
        if tag == "__enum__":
            return _resolve(node[tag], enum.Enum)(self.decode(node["value"]))
        if tag == "__generator__":
            bg = _resolve(node[tag], np.random.BitGenerator)()
            bg.state = self.decode(node["state"])
            return np.random.Generator(bg)
        if tag == "__dtype__":
            return np.dtype(node[tag])
        if tag == "__type__":
            return _resolve(node[tag])
        if tag == "__namedtuple__":
            cls = _resolve(node[tag], tuple)
            if not hasattr(cls, "_fields"):
                raise ValueError(f"refusing to load {node[tag]!r}: not a named tuple.")
            return cls(*[self.decode(v) for v in node["items"]])
        if tag == "__object__":
            cls = _resolve(node[tag])
            obj = cls.__new__(cls)
            state = {k: self.decode(v) for k, v in node["state"]}
            if hasattr(obj, "__dict__"):
                obj.__dict__.update(state)
            else:
                for k, v in state.items():
                    object.__setattr__(obj, k, v)
            return obj
        raise ValueError(f"corrupt model file: unknown tag {tag!r}.")


# --------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------
def save(model, path: str | os.PathLike) -> Path:
    """Save a (fitted) romkit model to ``path`` without pickle.

    Parameters
    ----------
    model : estimator
        Any romkit estimator (Kriging, CoKriging, PODBasis, PODSurrogate,
        MultiFidelityPOD, the dynamic models, SVMBoundary, ...), fitted or not,
        or any object made of romkit / scikit-learn objects, arrays and plain
        data.
    path : str or path-like
        Output file; written atomically (a ``.romkit`` or ``.npz`` suffix is
        customary, any name works).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    TypeError
        If some attribute cannot be stored without pickle (a Python function,
        an object of another package); the message names the attribute.
    """
    from romkit.utils import atomic_write_bytes

    enc = _Encoder()
    tree = enc.encode(model, type(model).__name__)
    params = None
    if hasattr(model, "get_params"):
        params = enc.encode(model.get_params(deep=False), f"{type(model).__name__}.get_params()")
    header = {
        "format": _FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "versions": _versions(),
        "estimator": f"{type(model).__module__}:{type(model).__qualname__}",
        "params": params,
        "tree": tree,
    }
    buf = io.BytesIO()
    np.savez_compressed(buf, **enc.arrays)
    # the header goes into the same zip (np.load ignores non-.npy members)
    with zipfile.ZipFile(buf, "a", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_HEADER, json.dumps(header, allow_nan=False))
    return atomic_write_bytes(path, buf.getvalue())


def load(path: str | os.PathLike, *, strict: bool = False):
    """Load a model written by :func:`save`.

    Parameters
    ----------
    path : str or path-like
    strict : bool, default False
        When the file was written by another romkit version, or another
        scikit-learn or NumPy minor version, raise instead of warning.

    Returns
    -------
    object
        The model, with the attributes it had when saved.

    Raises
    ------
    ValueError
        Not a romkit model file, a corrupt file, a newer file format, a class
        outside romkit / scikit-learn / SciPy / NumPy, or (``strict=True``)
        different versions.

    Warns
    -----
    ModelVersionWarning
        When the versions that wrote the file differ from the running ones
        (predictions may then differ; refit to be sure).
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            header = json.loads(zf.read(_HEADER).decode("utf-8"))
    except (KeyError, zipfile.BadZipFile, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(
            f"{str(path)!r} is not a romkit model file (written by romkit.save): {exc}"
        ) from None
    if not isinstance(header, dict) or header.get("format") != _FORMAT_NAME:
        raise ValueError(f"{str(path)!r} is not a romkit model file (no romkit header).")
    fmt = header.get("format_version")
    if not isinstance(fmt, int) or fmt > FORMAT_VERSION:
        raise ValueError(
            f"{str(path)!r} uses model file format {fmt!r}; this romkit reads format "
            f"{FORMAT_VERSION} and older. Upgrade romkit to load it."
        )
    _check_versions(header.get("versions") or {}, path, strict)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files if k != _HEADER}
    except (ValueError, OSError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{str(path)!r}: corrupt model arrays ({exc}).") from None
    return _Decoder(arrays).decode(header["tree"])


def _check_versions(saved: dict, path: Path, strict: bool) -> None:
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

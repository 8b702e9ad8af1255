"""Shared utilities: input checks, executors and atomic file writes.

Scalar parameters are checked against declarative constraints
(:class:`Interval`, :class:`Options`, :func:`validate_params`,
:func:`check_scalar`, :func:`check_random_state`; see
``romkit._param_validation`` for the rules and the message style).

These are used across romkit and by packages built on it (fsji_cases). They
are public so that downstream code does not need private imports.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from romkit._param_validation import (
    Interval,
    Options,
    check_random_state,
    check_scalar,
    validate_params,
)

__all__ = [
    "Interval",
    "Options",
    "SerialExecutor",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_json",
    "atomic_to_csv",
    "atomic_save_npz",
    "check_array",
    "check_bounds",
    "check_callable",
    "check_estimator",
    "check_executor",
    "check_numeric",
    "check_positive",
    "check_real",
    "check_same_rows",
    "check_random_state",
    "check_scalar",
    "executor_map",
    "make_executor",
    "terminate_executor",
    "validate_params",
]


# --------------------------------------------------------------------------
# input validation
# --------------------------------------------------------------------------
def check_array(
    value: Any,
    name: str,
    *,
    ndim: int | tuple[int, ...] | None = None,
    min_rows: int | None = None,
    finite: bool = True,
    dtype: Any = float,
) -> np.ndarray:
    """Convert ``value`` to an ndarray and check it, naming ``name`` in errors.

    Parameters
    ----------
    value : array_like
        The input.
    name : str
        Argument name used in error messages.
    ndim : int or tuple of int, optional
        Allowed number of dimensions.
    min_rows : int, optional
        Minimum length of the first axis.
    finite : bool, default True
        Reject NaN and infinite entries.
    dtype : dtype, default float
        Target dtype.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        With a message naming ``name``, the rule and the offending value.
    """
    if dtype is not None and not np.issubdtype(np.dtype(dtype), np.complexfloating):
        check_real(value, name)
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"`{name}` must be numeric array-like; got {type(value).__name__}: {exc}"
        ) from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if arr.ndim not in allowed:
            want = " or ".join(f"{d}-D" for d in allowed)
            raise ValueError(f"`{name}` must be {want}; got an array of shape {arr.shape}.")
    if min_rows is not None and (arr.ndim == 0 or arr.shape[0] < min_rows):
        n = 0 if arr.ndim == 0 else arr.shape[0]
        raise ValueError(f"`{name}` needs at least {min_rows} rows; got {n}.")
    if finite and np.issubdtype(arr.dtype, np.number) and not np.all(np.isfinite(arr)):
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise ValueError(f"`{name}` must be finite; it contains {bad} NaN or infinite value(s).")
    return arr


def check_real(value: Any, name: str) -> None:
    """Raise a ValueError naming ``name`` when ``value`` holds complex numbers.

    numpy casts complex input to real with only a ``ComplexWarning`` and drops
    the imaginary part; romkit refuses it instead (pass ``np.real(value)`` or
    ``np.abs(value)`` explicitly when that is what is meant).

    Parameters
    ----------
    value : array_like
    name : str
        Argument name for the message.

    Raises
    ------
    ValueError
        If ``value`` (or an entry of it) is complex.
    """
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        if kind == "O":
            complex_entry = any(isinstance(v, complex | np.complexfloating) for v in value.flat)
            kind = "c" if complex_entry else "O"
    elif isinstance(value, complex | np.complexfloating):
        kind = "c"
    elif isinstance(value, list | tuple):
        try:
            kind = np.asarray(value).dtype.kind
        except (TypeError, ValueError):  # ragged: numpy's own conversion reports it
            kind = "O"
    else:
        kind = getattr(getattr(value, "dtype", None), "kind", "")
    if kind == "c":
        raise ValueError(
            f"`{name}` must be real (Complex data not supported); got complex values. Pass "
            f"`np.real({name})` or "
            f"`np.abs({name})` explicitly if one of them is meant."
        )


def check_numeric(value: Any, name: str):
    """Raise a ValueError naming ``name`` when ``value`` holds entries that are not real numbers.

    The light check run before scikit-learn's ``validate_data`` in the
    estimators: numpy's own message (``could not convert string to float:
    'a'``) names no argument, and complex input would be cast to real with only
    a warning. Sparse matrices are left to scikit-learn's validation; entries
    numpy cannot convert at all (e.g. a dict) give a TypeError naming ``name``
    that keeps numpy's reason (scikit-learn's estimator checks match it).

    Parameters
    ----------
    value : array_like
    name : str
        Argument name for the message.

    Returns
    -------
    tuple or None
        Shape of the converted array (``None`` for a sparse matrix).

    Raises
    ------
    ValueError
        For strings, complex numbers or other entries that are not numbers.
    TypeError
        For entries numpy cannot convert at all (a dict, an object).
    """
    if hasattr(value, "tocsr") and hasattr(value, "nnz"):  # a scipy.sparse matrix or array
        return None
    check_real(value, name)
    try:
        return np.asarray(value, dtype=float).shape
    except ValueError as exc:
        raise ValueError(f"`{name}` must be a numeric array; {exc}.") from None
    except TypeError as exc:
        raise TypeError(f"`{name}` must be a numeric array; {exc}.") from None


def check_same_rows(shape_x, shape_y, name_x: str = "X", name_y: str = "y") -> None:
    """Raise a ValueError when two inputs have different numbers of rows.

    Parameters
    ----------
    shape_x, shape_y : tuple or None
        Shapes (e.g. from :func:`check_numeric`); ``None`` or ``()`` skips the check.
    name_x, name_y : str
        Argument names for the message.

    Raises
    ------
    ValueError
        If both shapes are known and their first entries differ.
    """
    if shape_x and shape_y and shape_x[0] != shape_y[0]:
        raise ValueError(
            f"`{name_y}` must have one row per row of `{name_x}`; got {shape_y[0]} rows of "
            f"`{name_y}` and {shape_x[0]} of `{name_x}`."
        )


def check_estimator(value: Any, name: str, *, owner: str | None = None, methods=("fit",)):
    """Raise a TypeError naming ``name`` unless ``value`` is an estimator with ``methods``.

    A scikit-learn style estimator has ``get_params`` (so that it can be
    cloned) and the given methods (``fit`` by default; e.g. ``("fit",
    "predict")`` for a regressor).

    Parameters
    ----------
    value : object
    name : str
        Argument name for the message.
    owner : str, optional
        Class or function named in the message.
    methods : tuple of str, default ("fit",)

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    TypeError
        If ``value`` lacks ``get_params`` or one of ``methods`` (a class instead
        of an instance is named as such).
    """
    missing = [m for m in ("get_params", *methods) if not callable(getattr(value, m, None))]
    if isinstance(value, type):
        missing = missing or ["an instance"]
    if missing:
        head = f"The `{name}` parameter of {owner}" if owner else f"`{name}`"
        what = "a class; pass an instance" if isinstance(value, type) else _type_name(value)
        raise TypeError(
            f"{head} must be an unfitted scikit-learn style estimator with "
            f"{', '.join('`' + m + '`' for m in ('get_params', *methods))}; got {what}."
        )
    return value


def _type_name(value) -> str:
    text = repr(value)
    text = text if len(text) <= 60 else text[:57] + "..."
    return f"{type(value).__name__} {text}"


def check_callable(value: Any, name: str, *, allow_none: bool = True, owner: str | None = None):
    """Raise a TypeError naming ``name`` unless ``value`` is callable (or ``None``).

    Parameters
    ----------
    value : object
    name : str
    allow_none : bool, default True
    owner : str, optional

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    TypeError
        If ``value`` is not callable (and not an allowed ``None``).
    """
    if (value is None and allow_none) or callable(value):
        return value
    head = f"The `{name}` parameter of {owner}" if owner else f"`{name}`"
    rule = "a callable or None" if allow_none else "a callable"
    raise TypeError(f"{head} must be {rule}; got {_type_name(value)}.")


def check_executor(value: Any, name: str = "executor", *, owner: str | None = None):
    """Raise a TypeError unless ``value`` is ``None`` or has ``submit`` (an Executor).

    Parameters
    ----------
    value : concurrent.futures.Executor or None
    name : str, default "executor"
    owner : str, optional

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    TypeError
        If ``value`` is neither ``None`` nor an object with a callable ``submit``.
    """
    if value is None or callable(getattr(value, "submit", None)):
        return value
    head = f"The `{name}` parameter of {owner}" if owner else f"`{name}`"
    raise TypeError(
        f"{head} must be None or a concurrent.futures.Executor (an object with `submit`); "
        f"got {_type_name(value)}."
    )


def check_positive(
    value: Any, name: str, *, strict: bool = True, owner: str | None = None
) -> float:
    """Return ``float(value)`` after checking it is finite and positive.

    A shortcut for ``check_scalar(value, name, Interval(float, 0, None,
    closed="neither" if strict else "left"))``.

    Parameters
    ----------
    value : float
    name : str
        Argument name used in error messages.
    strict : bool, default True
        ``> 0`` when True, ``>= 0`` when False.
    owner : str, optional
        Function or class named in the message.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the value is not a finite real number ``> 0`` (``>= 0`` when
        ``strict`` is False); strings are not converted.
    """
    strict = check_scalar(strict, "strict", "boolean", owner="check_positive")
    rule = Interval(float, 0, None, closed="neither" if strict else "left")
    return check_scalar(value, name, rule, owner=owner)


def check_bounds(bounds, name: str = "bounds") -> np.ndarray:
    """Validate box bounds given as ``(d, 2)`` rows ``[lower, upper]``.

    The one bounds check of romkit (sampling, :class:`romkit.stability.SVMBoundary`,
    :class:`romkit.stability.EDSD`).

    Parameters
    ----------
    bounds : array_like, shape (d, 2)
    name : str, default "bounds"
        Argument name used in error messages.

    Returns
    -------
    ndarray, shape (d, 2)

    Raises
    ------
    ValueError
        If the shape is wrong, an entry is not finite, or some ``lower >= upper``.
    """
    b = check_array(bounds, name, ndim=2)
    if b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(
            f"`{name}` must have shape (n_dims, 2) with rows [lower, upper]; got shape {b.shape}."
        )
    bad = np.flatnonzero(b[:, 0] >= b[:, 1])
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"`{name}` must have lower < upper in every row; row {i} is [{b[i, 0]!r}, {b[i, 1]!r}]."
        )
    return b


def _to_unit_box(X: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(X - lower) / (upper - lower)``, without overflow when a width exceeds float max."""
    with np.errstate(over="ignore"):  # an infinite width takes the halved path below
        width = b[:, 1] - b[:, 0]
    if np.all(np.isfinite(width)):
        return (X - b[:, 0]) / width
    half = 0.5 * b  # bounds near +-1.8e308: widths overflow, halved ones do not
    return (0.5 * X - half[:, 0]) / (half[:, 1] - half[:, 0])


def _from_unit_box(U: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``lower + U (upper - lower)``, without overflow when a width exceeds float max."""
    with np.errstate(over="ignore"):  # an infinite width takes the halved path below
        width = b[:, 1] - b[:, 0]
    if np.all(np.isfinite(width)):
        return b[:, 0] + U * width
    half = 0.5 * b
    return 2.0 * (half[:, 0] + U * (half[:, 1] - half[:, 0]))


# --------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------
class SerialExecutor(cf.Executor):
    """A :class:`concurrent.futures.Executor` that runs tasks in the calling process.

    The default executor of every long job: no processes, deterministic order,
    exceptions kept in the returned future. :meth:`submit` runs the task at once;
    :meth:`map` and :func:`executor_map` run one task at a time and hand each
    result over as soon as it is finished, so a caller that checkpoints results
    (``executor_map(..., on_result=...)``) has saved every finished task when
    the run is interrupted.
    """

    def submit(self, fn: Callable, /, *args, **kwargs) -> cf.Future:  # noqa: D102
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - stored in the future
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(exc)
        return future

    def map(self, fn: Callable, *iterables, timeout=None, chunksize=1):  # noqa: D102
        # lazy, unlike Executor.map (which submits, i.e. here runs, everything first)
        for args in zip(*iterables):
            yield fn(*args)


def make_executor(workers: int | None = None, scheduler: str | None = None) -> cf.Executor:
    """Build the executor for a sweep.

    Parameters
    ----------
    workers : int, optional
        ``None`` or 1: :class:`SerialExecutor`; ``> 1``: a local
        :class:`concurrent.futures.ProcessPoolExecutor` with that many processes,
        each limited to one BLAS thread (the processes are the parallelism).
    scheduler : str, optional
        Address of a Dask distributed scheduler (``"tcp://host:8786"``). When
        given, the returned executor submits to that cluster (requires the
        ``dask`` extra: ``pip install "fsji-romkit[dask]"``).

    Returns
    -------
    concurrent.futures.Executor
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError(
                "A Dask scheduler address was given but dask.distributed is not installed; "
                'install the extra: pip install "fsji-romkit[dask]"'
            ) from exc
        client = Client(scheduler)
        executor = client.get_executor()
        executor._romkit_client = client  # keep the client alive with the executor
        return executor
    if workers is None or workers == 1:
        return SerialExecutor()
    if int(workers) != workers or workers < 1:
        raise ValueError(f"`workers` must be a positive integer; got {workers!r}.")
    executor = cf.ProcessPoolExecutor(max_workers=int(workers), initializer=_init_worker)
    _start_workers(executor)
    return executor


def _start_workers(executor: cf.ProcessPoolExecutor) -> None:
    """Start the worker processes of ``executor`` now, with Ctrl-C held while they fork.

    A SIGINT that arrives while the parent forks a worker is handled inside the
    interpreter's after-fork hooks (the logging module's lock release), where Python
    prints "Exception ignored" and drops the KeyboardInterrupt: the run went on as if
    Ctrl-C had not been pressed. Blocked during the fork, the signal stays pending and
    is raised here, as soon as the workers exist.
    """
    import signal  # lazy: only for a process pool
    import threading

    can_block = hasattr(signal, "pthread_sigmask")
    can_block = can_block and threading.current_thread() is threading.main_thread()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if can_block else None
    try:
        executor.submit(int)  # the first task starts the workers (all of them with fork)
    finally:
        if can_block:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _init_worker() -> None:
    """Worker initializer: one BLAS thread, leave Ctrl-C to the parent, die with it.

    With several worker processes, each running a multi-threaded BLAS on small
    matrices, the cores are oversubscribed and small factorizations become
    10-100x slower; the processes already provide the parallelism. SIGINT is
    ignored (the parent handles Ctrl-C and ends the pool), and a watchdog
    thread ends the worker when its parent process has died (killed with
    SIGKILL, the parent cannot shut the pool down itself).
    """
    import signal
    import threading

    from threadpoolctl import threadpool_limits  # a dependency of scikit-learn

    threadpool_limits(limits=1)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if hasattr(signal, "pthread_sigmask"):  # forked while the parent held SIGINT back
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    parent = os.getppid()
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _exit_with_parent(parent: int, interval: float = 0.5) -> None:
    """Poll the parent process id; exit this process once the parent is gone."""
    import time

    while True:
        time.sleep(interval)
        if os.getppid() != parent:  # re-parented: the parent died
            os._exit(1)


def terminate_executor(executor: cf.Executor) -> None:
    """Stop ``executor`` now: cancel queued tasks and end running worker processes.

    For an interrupted run (Ctrl-C): ``shutdown(wait=True)`` would wait for the
    running tasks to finish. Finished results were already saved by the
    caller's ``on_result``; a rerun resumes from them.
    """
    if isinstance(executor, cf.ProcessPoolExecutor):
        for proc in list(getattr(executor, "_processes", {}).values()):
            if proc.is_alive():
                proc.terminate()
    try:
        executor.shutdown(wait=False, cancel_futures=True)
    except TypeError:  # an Executor whose shutdown() predates cancel_futures
        executor.shutdown(wait=False)


def executor_map(
    fn: Callable,
    items: Iterable,
    executor: cf.Executor | None = None,
    *,
    on_result: Callable[[int, Any], None] | None = None,
    progress: Callable[[int], None] | None = None,
) -> list:
    """Map ``fn`` over ``items`` through ``executor``, results in input order.

    Parameters
    ----------
    fn : callable
        Must be picklable for process or Dask executors.
    items : iterable
    executor : concurrent.futures.Executor, optional
        Defaults to :class:`SerialExecutor`.
    on_result : callable, optional
        ``on_result(index, result)`` is called as each task finishes (in
        completion order), e.g. to checkpoint it.
    progress : callable, optional
        ``progress(n)`` is called with ``1`` after each finished task (a
        ``tqdm.update`` fits).

    Returns
    -------
    list
        Results in the order of ``items``. The first exception raised by a task
        is re-raised; results finished before it have been passed to
        ``on_result``. With :class:`SerialExecutor` the tasks run one after
        another and each result is handed over as soon as it is computed.
    """
    check_callable(fn, "fn", allow_none=False)
    check_executor(executor)
    check_callable(on_result, "on_result")
    check_callable(progress, "progress")
    executor = SerialExecutor() if executor is None else executor
    items = list(items)
    if isinstance(executor, SerialExecutor):
        results = []
        for i, res in enumerate(executor.map(fn, items)):
            results.append(res)
            if on_result is not None:
                on_result(i, res)
            if progress is not None:
                progress(1)
        return results
    futures = {executor.submit(fn, item): i for i, item in enumerate(items)}
    results: list = [None] * len(items)
    for fut in cf.as_completed(futures):
        i = futures[fut]
        res = fut.result()
        results[i] = res
        if on_result is not None:
            on_result(i, res)
        if progress is not None:
            progress(1)
    return results


# --------------------------------------------------------------------------
# atomic writes (a result file is either complete or absent)
# --------------------------------------------------------------------------
def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp creates the file 0600; give it the permissions of a normal file
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any, *, allow_nan: bool = False) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically.

    Standard JSON has no NaN or infinity: such a value is an error naming where
    it sits (``obj['a'][2]``), not a file that strict JSON readers reject.

    Parameters
    ----------
    path : str or os.PathLike
    obj : JSON-like (dict, list, str, numbers, numpy arrays and scalars, None)
    allow_nan : bool, default False
        Write NaN and infinity as Python's ``json`` does (``NaN``,
        ``Infinity``: readable by Python, not standard JSON) instead of
        refusing them.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        If ``obj`` holds a NaN or infinite number.
    TypeError
        If ``obj`` holds a value JSON cannot represent.
    """
    allow_nan = check_scalar(allow_nan, "allow_nan", "boolean")
    where = None if allow_nan else _non_finite_path(obj, "obj")
    if where is not None:
        raise ValueError(
            f"`{where}` is not finite; JSON has no NaN or infinity. Replace it (e.g. by None) "
            "before writing."
        )
    text = json.dumps(obj, indent=2, sort_keys=True, default=_json_default, allow_nan=allow_nan)
    return atomic_write_text(path, text)


def _non_finite_path(obj: Any, where: str, depth: int = 0) -> str | None:
    """Where the first NaN / infinite number in a JSON-like tree sits (or None)."""
    if depth > 200:
        return None
    if isinstance(obj, float | np.floating):
        return None if np.isfinite(obj) else where
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and not np.all(np.isfinite(obj)):
            idx = np.argwhere(~np.isfinite(obj))[0]
            return where + "".join(f"[{int(i)}]" for i in idx)
        return None
    if isinstance(obj, dict):
        for k, v in obj.items():
            got = _non_finite_path(v, f"{where}[{k!r}]", depth + 1)
            if got is not None:
                return got
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            got = _non_finite_path(v, f"{where}[{i}]", depth + 1)
            if got is not None:
                return got
    return None


def _json_default(o: Any):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"Object of type {type(o).__name__} is not JSON serializable")


def atomic_to_csv(df, path: str | os.PathLike, **kwargs) -> Path:
    """Write a pandas DataFrame to CSV atomically (``index=False`` by default)."""
    kwargs.setdefault("index", False)
    return atomic_write_text(path, df.to_csv(**kwargs))


def atomic_save_npz(path: str | os.PathLike, **arrays) -> Path:
    """Save arrays to an ``.npz`` file atomically."""
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())

"""Piece store of the studies: verified, settings-keyed caches that a rerun resumes from.

A study caches finished pieces (one simulation, one sweep slice, one fitted model's
errors) so that a rerun after an interruption reuses them. :class:`PieceStore`
guarantees that a reused piece is exactly what was written, for exactly the
settings of the run:

* **per-settings, per-code folders** -- pieces live in
  ``<study out_dir>/cache/<name>-<key>/``, the key a hash of the settings and of
  the source of the code that computes the pieces (:func:`code_digest`: every
  module of ``fsji_cases`` and ``romkit`` but the command line and the results
  index); a ``--quick`` and a full run (or any two settings, or a run after an
  edit of the model code) never share a folder, so none can reuse or delete
  another's pieces. ``settings.json`` in the folder records what it was computed
  for; :func:`clean_caches` (``fsji clean``) removes the folders no current run uses.
* **verified pieces** -- every piece is written atomically and then a sidecar
  ``<piece>.sha256`` with its size and SHA-256. A piece is reused only if the
  sidecar exists and matches; a truncated, corrupted or half-written piece (or one
  that fails to parse) is deleted and recomputed with a :class:`PieceWarning`,
  never used and never fatal.
* **one run per output folder** -- :func:`study_lock` holds an exclusive lock on
  the study's output folder for the duration of a run; a second run into the
  same folder stops at once with a one-line message.

The number of pieces reused in this process is counted (:func:`reused_count`), so
the command line can say ``msd: 12 tables (reused 15 cached pieces)``.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import warnings
from dataclasses import asdict, is_dataclass
from pathlib import Path

import pandas as pd

import fsji_cases
import romkit
from fsji_cases.errors import OutputInUseError
from fsji_cases.studies import CACHE_DIR
from fsji_cases.studies._progress import progress_bar
from fsji_cases.studies._warnings import RecordingTask, reemit
from romkit.utils import (
    atomic_save_npz,
    atomic_to_csv,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    executor_map,
)

__all__ = [
    "CACHE_DIR",
    "OutputInUseError",
    "PieceStore",
    "PieceWarning",
    "cached_csv",
    "clean_caches",
    "code_digest",
    "piece_dir",
    "reused_count",
    "settings_key",
    "study_lock",
]

_CHECK_SUFFIX = ".sha256"
_REUSED = [0]
#: store folders opened in this process (recorded per run for ``fsji clean``)
_OPENED: set = set()
#: record of the store folders of the last quick and full run, in ``cache/``
STORES_RECORD = "stores.json"


class PieceWarning(UserWarning):
    """A cached piece was incomplete or corrupt and is recomputed."""


def reused_count() -> int:
    """Return the number of cached pieces reused by :class:`PieceStore` objects in this process.

    A piece read back through the store object that wrote it (e.g. a sample shared
    by two boxes of one run) is not counted: only work of an earlier run not redone.
    """
    return _REUSED[0]


#: Modules whose source does not change a piece (the command line, the results index,
#: progress lines): left out of :func:`code_digest`.
_NOT_MODEL_CODE = ("fsji_cases/cli.py", "fsji_cases/__main__.py", "fsji_cases/studies/_index.py",
                   "fsji_cases/studies/_progress.py")  # fmt: skip


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """Return a short hash of the source of ``fsji_cases`` and ``romkit`` (the code of every piece).

    Part of every :class:`PieceStore` key (unless ``code=False``): after an edit of
    the model code, no piece computed by the old code is reused. Raw source bytes
    are hashed (an edited comment also starts new folders; ``fsji clean`` removes
    the old ones).
    """
    h = hashlib.sha256()
    for pkg in (fsji_cases, romkit):
        root = Path(pkg.__file__).resolve().parent
        for p in sorted(root.rglob("*.py")):
            rel = p.relative_to(root.parent).as_posix()
            if rel in _NOT_MODEL_CODE:
                continue
            h.update(rel.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def _jsonable(settings):
    if is_dataclass(settings):
        return asdict(settings)
    return settings


def settings_key(settings) -> str:
    """Short hash of a settings object (dataclass, dict or any ``repr``-able value)."""
    text = json.dumps(_jsonable(settings), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _digest(path: Path) -> tuple[str, int]:
    h = hashlib.sha256()
    n = 0
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
            n += len(chunk)
    return h.hexdigest(), n


class PieceStore:
    """Verified cache of one study's finished pieces for one set of settings.

    Parameters
    ----------
    out_dir : path-like
        The study's output folder; the store lives in ``out_dir/cache/``.
    settings : dataclass, dict or repr-able
        Everything the pieces depend on (the frozen settings of the study, plus
        anything else, e.g. the labelling function's name).
    name : str, default "pieces"
        Prefix of the store's folder (a study may keep several stores).
    code : bool, default True
        Key the store by :func:`code_digest` as well (off only for pieces that
        depend on nothing but the settings, e.g. in tests).

    Notes
    -----
    Picklable (it holds only paths). Pieces are read and written in the parent
    process (:meth:`map` runs the tasks through an executor and saves each
    result as it arrives), so that workers need no shared disk and
    :func:`reused_count` sees every reuse. Piece names may contain ``/`` (subfolders).
    The file type follows the suffix: ``.csv`` (pandas DataFrame), ``.json``
    (JSON-serialisable object), ``.npz`` (dict of arrays).
    """

    def __init__(self, out_dir, settings, *, name: str = "pieces", code: bool = True):
        if not isinstance(name, str) or not name or "/" in name:
            raise ValueError(f"`name` must be a non-empty folder name; got {name!r}.")
        digest = code_digest() if code else None
        self.key = settings_key(settings if digest is None else {"s": settings, "code": digest})
        self._saved: set[str] = set()  # written through this object: reading is no reuse
        self.root = Path(out_dir) / CACHE_DIR / f"{name}-{self.key}"
        self.root.mkdir(parents=True, exist_ok=True)
        _record_store(self.root)
        stamp = self.root / "settings.json"
        if not stamp.exists():
            atomic_write_json(
                stamp, {"key": self.key, "code": digest, "settings": _jsonable(settings)}
            )

    def __repr__(self) -> str:
        return f"PieceStore({str(self.root)!r})"

    # ------------------------------------------------------------ checks
    def path(self, name: str) -> Path:
        """Path of piece ``name`` (whether or not it exists)."""
        return self.root / name

    def _check_path(self, name: str) -> Path:
        p = self.path(name)
        return p.with_name(p.name + _CHECK_SUFFIX)

    def _invalid(self, name: str, why: str) -> None:
        warnings.warn(
            f"cached piece {self.path(name)} is {why}; recomputing it",
            PieceWarning,
            stacklevel=3,
        )
        for p in (self.path(name), self._check_path(name)):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()

    def valid(self, name: str) -> bool:
        """Whether piece ``name`` exists and matches its recorded size and checksum.

        A piece that exists but does not match (or has no record) is deleted
        with a :class:`PieceWarning`.
        """
        p, c = self.path(name), self._check_path(name)
        if not p.exists():
            if c.exists():
                c.unlink()
            return False
        try:
            want_hash, want_size = c.read_text().split()
            want_size = int(want_size)
        except FileNotFoundError:
            self._invalid(name, "incomplete (no checksum record: the run stopped while writing)")
            return False
        except (ValueError, OSError):
            self._invalid(name, "unverifiable (its checksum record is damaged)")
            return False
        have_hash, have_size = _digest(p)
        if have_size != want_size:
            self._invalid(name, f"truncated or altered ({have_size} bytes, expected {want_size})")
            return False
        if have_hash != want_hash:
            self._invalid(name, "corrupt (checksum mismatch)")
            return False
        return True

    # ------------------------------------------------------- read/write
    def load(self, name: str, *, count: bool = True):
        """Return the verified piece ``name`` (see the class notes for types), or ``None``.

        ``count=False``: a read that is not a reuse (not counted by :func:`reused_count`).
        """
        if not self.valid(name):
            return None
        p = self.path(name)
        try:
            if p.suffix == ".csv":
                obj = pd.read_csv(p)
            elif p.suffix == ".json":
                obj = json.loads(p.read_text())
            elif p.suffix == ".npz":
                import numpy as np

                with np.load(p) as data:
                    obj = {k: data[k] for k in data.files}
            else:
                obj = p.read_bytes()
        except Exception as exc:  # noqa: BLE001 - any unreadable piece is recomputed
            self._invalid(name, f"unreadable ({type(exc).__name__}: {exc})")
            return None
        if count and str(p) not in self._saved:
            _REUSED[0] += 1
        return obj

    def save(self, name: str, obj, **kwargs):
        """Write piece ``name`` atomically, then its checksum record; return ``obj``.

        ``kwargs`` go to the writer (e.g. ``float_format`` for CSV).
        """
        p = self.path(name)
        c = self._check_path(name)
        with contextlib.suppress(FileNotFoundError):
            c.unlink()
        if p.suffix == ".csv":
            atomic_to_csv(obj, p, **kwargs)
        elif p.suffix == ".json":
            atomic_write_json(p, obj, allow_nan=True)  # pieces are read back by Python
        elif p.suffix == ".npz":
            atomic_save_npz(p, **obj)
        else:
            atomic_write_bytes(p, obj)
        digest, size = _digest(p)
        atomic_write_text(c, f"{digest} {size}\n")
        self._saved.add(str(p))
        return obj

    def get(self, name: str, make, **kwargs):
        """Piece ``name`` if cached and valid, else ``make()`` saved as that piece."""
        obj = self.load(name)
        if obj is None:
            obj = self.save(name, make(), **kwargs)
        return obj

    def map(
        self,
        fn,
        tasks,
        names,
        executor=None,
        *,
        encode=None,
        decode=None,
        reread: bool = False,
        desc: str | None = None,
        unit: str = "task",
        save_kwargs: dict | None = None,
    ) -> list:
        """Run ``fn`` over the tasks whose pieces are not cached; return every task's result.

        The resume loop of a study: for each task the piece(s) ``names[i]`` are
        loaded (verified); the tasks without a valid piece run through
        ``executor`` (:func:`romkit.utils.executor_map`), and each result is
        saved here, in the calling (parent) process, as soon as it arrives, so
        workers need no access to the output folder and an interrupted run
        keeps every finished piece. The warnings a task raises (in a worker
        process too) are recorded with its result and raised again here, with
        their class, message and origin, as each result arrives, so a collector
        in this process (see :func:`~fsji_cases.studies.reproduce`) sees them all.

        Parameters
        ----------
        fn : callable
            Picklable top-level function of one task (plain data).
        tasks : sequence
            One item per piece (or group of pieces).
        names : sequence of str or of dict
            ``names[i]`` is the piece name of task ``i``, or a dict ``{part:
            piece name}`` when the result is a dict with those parts (each
            saved as its own piece; other keys of the result are not saved).
        executor : concurrent.futures.Executor, optional
            Default: serial, in this process.
        encode : callable, optional
            ``encode(result, task)`` -> what is saved (the piece, or the dict of
            parts); default: the result itself.
        decode : callable, optional
            ``decode(piece, task)`` -> the task's result from its loaded piece,
            or ``None`` if the piece does not fit the task (then it is recomputed);
            default: the piece itself.
        reread : bool, default False
            Return each computed result as read back from its saved piece (through
            ``decode``), so that a fresh and a resumed run give identical values
            (e.g. a CSV round trip).
        desc, unit : str, optional
            Progress line of the computed tasks (:func:`progress_bar`); none if
            ``desc`` is ``None``.
        save_kwargs : dict, optional
            Passed to :meth:`save` (e.g. ``float_format`` for CSV).

        Returns
        -------
        list
            One result per task, in the order of ``tasks``.
        """
        tasks, names = list(tasks), list(names)
        if len(tasks) != len(names):
            raise ValueError(
                "`names` must give one piece name per task; "
                f"got {len(names)} names for {len(tasks)} tasks."
            )
        save_kwargs = save_kwargs or {}

        def identity(obj, task):
            return obj

        encode = encode or identity
        decode = decode or identity

        def read(i):
            nm = names[i]
            if isinstance(nm, dict):
                parts = {k: self.load(v) for k, v in nm.items()}
                piece = None if any(v is None for v in parts.values()) else parts
            else:
                piece = self.load(nm)
            return None if piece is None else decode(piece, tasks[i])

        results: list = [None] * len(tasks)
        todo = []
        for i in range(len(tasks)):
            res = read(i)
            if res is None:
                todo.append(i)
            else:
                results[i] = res

        def save(j, res):
            i = todo[j]
            nm, obj = names[i], encode(res, tasks[i])
            if isinstance(nm, dict):
                for k, v in nm.items():
                    self.save(v, obj[k], **save_kwargs)
            else:
                self.save(nm, obj, **save_kwargs)
            if reread:
                res = read(i)
                if res is None:
                    raise RuntimeError(f"piece {nm} could not be read back after saving it")
            results[i] = res

        def arrived(j, res_and_warnings):
            # warnings of the task (in a worker or here) are raised again here, so the
            # collector of reproduce() counts those of worker processes too
            res, caught = res_and_warnings
            reemit(caught)
            save(j, res)

        if todo:
            items = [tasks[i] for i in todo]
            task = RecordingTask(fn)
            if desc is None:
                executor_map(task, items, executor, on_result=arrived)
            else:
                with progress_bar(len(todo), desc, unit=unit) as bar:
                    executor_map(task, items, executor, on_result=arrived, progress=bar.update)
        return results


_ACTIVE_RUN: list = []  # [(cache folder, mode)] while reproduce() runs a study


@contextlib.contextmanager
def recording_stores(out_dir, mode: str):
    """Record the store folders a run of mode ``mode`` ("quick"/"full") opens in ``out_dir``.

    :func:`reproduce` wraps each study run in it; the record (``cache/stores.json``,
    written as each store is opened, so an interrupted run is recorded too) tells
    :func:`clean_caches` which folders the current code and settings use.
    """
    cache = (Path(out_dir) / CACHE_DIR).resolve()
    cache.mkdir(parents=True, exist_ok=True)
    record = _read_record(cache)
    record[mode] = []
    atomic_write_json(cache / STORES_RECORD, record)
    _ACTIVE_RUN.append((cache, mode))
    try:
        yield
    finally:
        _ACTIVE_RUN.remove((cache, mode))


def _read_record(cache: Path) -> dict:
    try:
        record = json.loads((cache / STORES_RECORD).read_text())
        if not isinstance(record, dict) or record.get("code") != code_digest():
            raise ValueError("another code version")
    except (OSError, ValueError):
        record = {"code": code_digest(), "quick": [], "full": []}
    return record


def _record_store(root: Path) -> None:
    root = root.resolve()
    for cache, mode in _ACTIVE_RUN:
        if root.parent == cache:
            record = _read_record(cache)
            if root.name not in record[mode]:
                record[mode].append(root.name)
                atomic_write_json(cache / STORES_RECORD, record)


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def clean_caches(study_dir, *, dry_run: bool = False) -> list[tuple[Path, int]]:
    """Remove the cache folders of a study that neither its last quick nor its last full run use.

    A store folder (``cache/<name>-<key>/``) is kept if the last ``--quick`` or
    full run of the *current* code opened it (``cache/stores.json``); folders of
    other settings or of an earlier version of the code are removed.

    Parameters
    ----------
    study_dir : path-like
        The study's output folder (e.g. ``results/rom``).
    dry_run : bool, default False
        Only list what would be removed.

    Returns
    -------
    list of (pathlib.Path, int)
        The removed (or, with ``dry_run``, removable) folders and their sizes in bytes.
    """
    import shutil

    cache = Path(study_dir) / CACHE_DIR
    if not cache.is_dir():
        return []
    record = _read_record(cache.resolve())
    keep = set(record["quick"]) | set(record["full"])
    out = []
    for d in sorted(cache.iterdir()):
        if d.is_dir() and (d / "settings.json").exists() and d.name not in keep:
            out.append((d, _size(d)))
            if not dry_run:
                shutil.rmtree(d)
    return out


@contextlib.contextmanager
def study_lock(out_dir):
    """Hold an exclusive lock on a study's output folder (one run at a time).

    Raises
    ------
    OutputInUseError
        If another process holds it; the message names the folder and that
        process's id. The lock is released when the run ends or its process
        dies (an OS file lock; nothing stale is left behind).
    """
    folder = Path(out_dir)
    lock_path = folder / CACHE_DIR / "run.lock"
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(lock_path, "a+")  # noqa: SIM115 - held for the duration of the context
    try:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock, document it
            fcntl = None
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                holder = fh.read().strip() or "unknown"
                raise OutputInUseError(
                    f"{folder} is in use by another fsji run (pid {holder}); "
                    "wait for it to finish or pass another --out"
                ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        yield
    finally:
        fh.close()


# --------------------------------------------------------------------------
# deprecated helpers (kept for studies not yet moved to PieceStore)
# --------------------------------------------------------------------------
_STAMP = "_settings.json"
_PIECE_SUFFIXES = (".csv", ".json", ".npz")


def piece_dir(path, settings) -> Path:
    """Create a settings-stamped piece folder (deprecated: use :class:`PieceStore`).

    Creates ``path`` for pieces computed with ``settings`` and drops pieces of
    other settings (unverified; kept so that code written against it still runs).
    """
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    stamp = path / _STAMP
    key = settings_key(settings)
    old = json.loads(stamp.read_text()).get("key") if stamp.exists() else None
    if old != key:
        for f in path.iterdir():
            if f.is_file() and f.suffix in _PIECE_SUFFIXES and f.name != _STAMP:
                f.unlink()
        atomic_write_json(stamp, {"key": key})
    return path


def cached_csv(path, make) -> pd.DataFrame:
    """Read ``path`` or build and write it (deprecated: use :meth:`PieceStore.get`)."""
    path = Path(path)
    if path.exists():
        return pd.read_csv(path)
    df = make()
    atomic_to_csv(df, path)
    return df

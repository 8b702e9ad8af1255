"""Collect the warnings of a study run and summarize them, one line per kind.

:func:`~fsji_cases.studies.reproduce` runs a study inside :func:`collecting`, so
nothing is printed while it runs (no warning breaks the progress bar); the tasks a
:meth:`PieceStore.map <fsji_cases.studies._resume.PieceStore.map>` sends to an
executor run through :class:`RecordingTask`, which returns the warnings of the task
beside its result, and :func:`reemit` raises them again in the parent, so warnings
from worker processes are counted too. :func:`summarize` groups them by kind (the
category and the message with its numbers and arrays blanked out).
"""

from __future__ import annotations

import contextlib
import importlib
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from romkit.utils import atomic_to_csv

#: File name of the warning table in a study's output folder.
WARNINGS_FILE = "warnings.csv"

#: What a warning of a known romkit class means for a reader of a study run.
MEANINGS: dict[str, str] = {
    "romkit.exceptions.ThetaBoundWarning": (
        "an input the data barely constrain (expected for inputs that do not matter; "
        "see the Kriging docs)"
    ),
    "romkit.exceptions.IllConditionedWarning": (
        "near-duplicate or strongly correlated training sites; the nugget was raised "
        "or the predicted variance is less reliable"
    ),
    "romkit.exceptions.IdentifiabilityWarning": (
        "the data do not determine every kernel coefficient of a per-bin system "
        "(the regularization picks them)"
    ),
    "romkit.exceptions.OrderWarning": (
        "a higher model order does not predict held-out data better (a lower order suffices)"
    ),
    "romkit.exceptions.DivergenceWarning": (
        "a fitted model's free run diverged on some of its own training records"
    ),
    "romkit.exceptions.ModelVersionWarning": (
        "a saved model was written by other versions of romkit or its dependencies"
    ),
}

#: Messages of a known class that mean something more specific: (class, pattern, meaning),
#: tried in order before :data:`MEANINGS`.
SPECIFIC_MEANINGS: list[tuple[str, str, str]] = [
    (
        "romkit.exceptions.ThetaBoundWarning",
        r"no two training sites are correlated",
        "the design is too sparse to correlate any two sites, so predictions follow the "
        "trend (expected for the smallest designs)",
    ),
    (
        "romkit.exceptions.ThetaBoundWarning",
        r"^(?:(?!lower bound).)*upper bound",
        "a correlation shorter than the bounds allow (the data are noisy or sparse along "
        "that input; see the Kriging docs)",
    ),
]


def meaning_of(category: str, message: str) -> str:
    """Return what a ``category`` (qualified name) warning saying ``message`` means.

    ``""`` for a class not known here.
    """
    for cat, pattern, meaning in SPECIFIC_MEANINGS:
        if cat == category and re.search(pattern, message):
            return meaning
    return MEANINGS.get(category, "")


_ARRAY = re.compile(r"\[[^\[\]]*\]|\([^()]*\d[^()]*\)")
_NUMBER = re.compile(r"(?<![A-Za-z_])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_SPACE = re.compile(r"\s+")


def normalize_message(message: str) -> str:
    """Return ``message`` with arrays replaced by ``[...]`` and numbers by ``#``.

    Two warnings of one kind that differ only in the numbers they report (e.g.
    ``"feature(s) [1] at the lower bound 1e-06"`` and ``"feature(s) [0, 2] at the
    lower bound 1e-06"``) normalize to the same text.
    """
    text = str(message)
    previous = None
    while previous != text:  # innermost brackets first, so nested arrays collapse
        previous, text = text, _ARRAY.sub("\x00", text)
    text = re.sub("\x00+(?:\\s*\x00)*", "[...]", _NUMBER.sub("#", text))
    return _SPACE.sub(" ", text).strip()


def qualified_name(category: type) -> str:
    """``module.QualName`` of a warning class (``UserWarning`` for built-ins)."""
    module = getattr(category, "__module__", "builtins")
    name = getattr(category, "__qualname__", category.__name__)
    return name if module == "builtins" else f"{module}.{name}"


def _category(name: str) -> type:
    """Return the warning class called ``name`` (:func:`qualified_name`), else ``UserWarning``."""
    module, _, attr = name.rpartition(".")
    try:
        obj = importlib.import_module(module or "builtins")
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError, ValueError):
        return UserWarning
    return obj if isinstance(obj, type) and issubclass(obj, Warning) else UserWarning


def _record(w: warnings.WarningMessage) -> tuple[str, str, str, int]:
    return (qualified_name(w.category), str(w.message), str(w.filename), int(w.lineno or 0))


class RecordingTask:
    """Picklable wrapper of a task function: returns ``(result, warnings)``.

    ``warnings`` is a list of ``(category qualified name, message, filename,
    lineno)`` of every warning the call raised; :func:`reemit` raises them again
    where the result arrives.
    """

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, task):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = self.fn(task)
        return result, [_record(w) for w in caught]


def reemit(records) -> None:
    """Raise again (:func:`warnings.warn_explicit`) warnings recorded by :class:`RecordingTask`."""
    for name, message, filename, lineno in records:
        category = _category(name)
        if qualified_name(category) != name:  # a class this process cannot import
            message = f"{name}: {message}"
        warnings.warn_explicit(message, category, filename, lineno)


@contextlib.contextmanager
def collecting():
    """Record every warning raised inside (none is printed); yields the list of records."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught


def _where(filename: str, lineno: int) -> str:
    """``package/module.py:line`` without the folders of the machine."""
    parts = Path(filename).parts
    for i in range(len(parts) - 1, -1, -1):
        if parts[i] in ("romkit", "fsji_cases", "paper_figures", "site-packages"):
            rel = parts[i + 1 :] if parts[i] == "site-packages" else parts[i:]
            return f"{'/'.join(rel)}:{lineno}"
    return f"{Path(filename).name}:{lineno}"


@dataclass
class WarningKind:
    """One kind of warning of a run: its category, normalized text and count.

    Attributes
    ----------
    category : str
        Qualified name of the warning class.
    kind : str
        The message with numbers and arrays blanked (:func:`normalize_message`).
    count : int
    example : str
        The first message of this kind.
    where : list of str
        The code locations (``module.py:line``) that raised it, in order of appearance.
    """

    category: str
    kind: str
    count: int = 0
    example: str = ""
    where: list = field(default_factory=list)

    @property
    def meaning(self) -> str:
        """What it means (:func:`meaning_of`); ``""`` for a kind not known here."""
        return meaning_of(self.category, self.example)

    def line(self, width: int = 120) -> str:
        """One line for the terminal, e.g. ``59 x ThetaBoundWarning: an input ...``.

        A known kind shows what it means, an unknown one its first message
        (shortened to ``width`` characters).
        """
        short = self.category.rsplit(".", 1)[-1]
        text = self.meaning or self.example
        if len(text) > width:
            text = text[: width - 3].rstrip() + "..."
        return f"{self.count} x {short}: {text}"


def summarize(caught) -> list[WarningKind]:
    """Group warnings (``warnings.WarningMessage`` objects) by kind, most frequent first."""
    kinds: dict[tuple[str, str], WarningKind] = {}
    for w in caught:
        name, message, filename, lineno = _record(w)
        key = (name, normalize_message(message))
        entry = kinds.setdefault(key, WarningKind(name, key[1], example=message))
        entry.count += 1
        loc = _where(filename, lineno)
        if loc not in entry.where:
            entry.where.append(loc)
    return sorted(kinds.values(), key=lambda k: (-k.count, k.category, k.kind))


def write_table(kinds: list[WarningKind], out_dir) -> Path:
    """Write ``warnings.csv`` (kind, category, count, meaning, example, where) atomically.

    Into ``out_dir``; one row per kind, header only when the run raised none.
    """
    import pandas as pd

    df = pd.DataFrame(
        {
            "kind": [k.kind for k in kinds],
            "category": [k.category for k in kinds],
            "count": [k.count for k in kinds],
            "meaning": [k.meaning for k in kinds],
            "example": [k.example for k in kinds],
            "where": ["; ".join(k.where) for k in kinds],
        },
        columns=["kind", "category", "count", "meaning", "example", "where"],
    )
    return atomic_to_csv(df, Path(out_dir) / WARNINGS_FILE)

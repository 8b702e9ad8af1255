"""Reproduction studies, one module each, run by ``fsji reproduce <study>``.

The study protocol
------------------
Adding a study is one module here plus one in :mod:`paper_figures`, and one line
in :data:`STUDIES`. The study module ``fsji_cases.studies.<mod>`` defines

``DESCRIPTION : str``
    One line shown by ``fsji list`` and in the results index.
``SOURCE : str``
    Where the numbers come from, e.g. ``"our engineering-level model"`` or
    ``"engineering-level stand-in for CFD (FUN3D RANS)"``; shown in the index.
``RUN_TIME : tuple[str, str]``
    Expected wall time of the quick and the full run on one core (``fsji
    reproduce --help`` lists them).
``CAPTIONS : dict[str, str]``
    Glob pattern of an output file name -> one line of what it shows (the results
    index); patterns are tried in order, the first match wins.
``settings(quick: bool) -> frozen dataclass``
    Everything the results depend on; ``quick`` runs the same code path on less
    data. A reproduction passes the dissertation's settings explicitly here.
``run(out_dir, *, quick=False, executor=None) -> dict[str, pandas.DataFrame]``
    Computes the study's tables, writes each as CSV into ``out_dir`` (atomically,
    with :func:`romkit.utils.atomic_to_csv`) and returns them. It does not draw:
    :func:`reproduce` calls the figure module afterwards. Long loops are
    :meth:`PieceStore.map <fsji_cases.studies._resume.PieceStore.map>` calls on a
    :class:`~fsji_cases.studies._resume.PieceStore` built from ``settings(quick)``:
    verified (checksummed) pieces in ``out_dir/cache/<name>-<key>/``, the key a
    hash of the settings and of the source of the code that computes them, so a
    rerun after an interruption resumes, a damaged piece is recomputed, and a run
    with other settings or changed model code never reuses them.

The figure module ``paper_figures.<mod>`` (same module name; a study may name
another in ``FIGURES``) defines ``draw(out_dir) -> list[pathlib.Path]``, drawing
every figure from the CSV files in ``out_dir`` (never from live objects).

File names (one scheme for every study): a figure or table that reproduces a
numbered one of the dissertation is ``fig_<chapter>_<number>_<what>.png`` /
``table_<chapter>_<number>_<what>.csv`` (e.g. ``fig_6_10_steady_state.png``,
``table_7_2_flight_percent.csv``); figures without a dissertation counterpart are
``fig_<what>.png``; other CSV files are the data behind the figures and tables,
``<what>.csv``. Caches live only under ``out_dir/cache/``.

Vehicle models are built with :func:`fsji_cases.vehicle.vehicle_model` (a vehicle
name, ``"baseline"`` or ``"finned"``, -> the vehicle, its beam modes and the 2-D or
3-D aerodynamic model, built once per process), which refuses unknown names.

Adopting the protocol in a study (checklist)
--------------------------------------------
1. ``settings(quick)`` returns a frozen dataclass; nothing else the numbers
   depend on is read inside ``run`` (tests override it with ``monkeypatch``).
2. ``store = PieceStore(out_dir, settings(quick))``; every long loop is
   ``results = store.map(task, tasks, names, executor)``: ``task`` a picklable
   top-level function of plain data (no store, no open files), ``names[i]`` the
   piece name(s) of ``tasks[i]``. The store loads the valid pieces, runs the
   others through ``executor`` and saves each result in the parent as it
   arrives, so remote workers need no shared disk and an interruption keeps
   every finished piece. Never read a cached file with ``pd.read_csv`` directly,
   and never write a piece from a worker.
3. ``run`` writes the deliverable tables with ``atomic_to_csv`` into ``out_dir``
   under the file-name scheme above and does not draw; ``paper_figures.<mod>.draw``
   returns the paths it wrote.
4. ``DESCRIPTION``, ``SOURCE``, ``RUN_TIME``, ``CAPTIONS`` feed ``fsji list``,
   ``fsji reproduce --help`` and ``<out>/index.md``; a table with a ``holds``
   column is listed there as the study's checked claims.
5. Extra keyword options of ``run`` (e.g. ``rerun`` of ``cfd``) pass through
   :func:`reproduce`.
6. Imports go at the top of the study module: it is imported only to run (``fsji
   list`` reads the constants of 4 without importing it), so nothing is gained by
   importing inside functions; ``tests/test_architecture.py`` lists the few lazy
   imports of the package and fails on a new one.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from dataclasses import dataclass, field
from pathlib import Path

#: Subfolder of a study's output folder that holds caches (see ``_resume``), and the
#: record of the last run in it.
CACHE_DIR = "cache"
LAST_RUN = "last_run.json"

# study name -> module; the order is the order `fsji reproduce` (no name) runs them
STUDIES: dict[str, str] = {
    "kriging": "fsji_cases.studies.kriging_demo",
    "msd": "fsji_cases.studies.msd",
    "flight": "fsji_cases.studies.flight",
    "ji": "fsji_cases.studies.ji",
    "stability": "fsji_cases.studies.stability",
    "rom": "fsji_cases.studies.rom",
    "cfd": "fsji_cases.studies.cfd",
    "sensitivity": "fsji_cases.studies.sensitivity",
}


def available_studies() -> list[str]:
    """Names of the studies whose module is present in this installation."""
    return [name for name, mod in STUDIES.items() if importlib.util.find_spec(mod) is not None]


#: Module-level constants :func:`study_info` reads without importing the study.
_INFO_NAMES = ("DESCRIPTION", "SOURCE", "RUN_TIME")
#: Measured run times (``benchmarks/time_studies.py`` writes it), next to this file.
RUN_TIMES_FILE = "run_times.json"


def study_info(name: str) -> dict:
    """Return ``DESCRIPTION``, ``SOURCE`` and ``RUN_TIME`` of study ``name`` without importing it.

    Read from the module's source (they are literals), so that ``fsji list`` and
    ``fsji reproduce --help`` need none of the numerical libraries.

    Raises
    ------
    ValueError
        If ``name`` is not a known, installed study.
    """
    import ast

    avail = available_studies()
    if name not in avail:
        raise ValueError(f"unknown study {name!r}; available studies: {', '.join(avail)}")
    spec = importlib.util.find_spec(STUDIES[name])
    tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    info = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            if isinstance(target, ast.Name) and target.id in _INFO_NAMES:
                try:
                    info[target.id] = ast.literal_eval(node.value)
                except ValueError:  # not a literal: import the module after all
                    info[target.id] = getattr(load_study(name), target.id)
    return info


def run_times() -> dict:
    """Return the measured run times: ``{"conditions", "notes", "quick", "full"}``.

    Seconds per study, measured by ``benchmarks/time_studies.py`` (serial, one
    core, a fresh output folder); a study missing from ``quick`` or ``full`` was
    not measured in that mode; ``notes`` has the conditions of each mode.
    """
    import json

    path = Path(__file__).with_name(RUN_TIMES_FILE)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    return {
        "conditions": data.get("conditions", ""),
        "notes": dict(data.get("notes", {})),
        "quick": dict(data.get("quick", {})),
        "full": dict(data.get("full", {})),
    }


def load_study(name: str):
    """Import and return the module of study ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not a known, installed study (the message lists them).
    """
    avail = available_studies()
    if name not in avail:
        raise ValueError(f"unknown study {name!r}; available studies: {', '.join(avail)}")
    return importlib.import_module(STUDIES[name])


def figure_module(name: str):
    """Return the module that draws study ``name``.

    ``paper_figures.<module name of the study>``, unless the study module names
    another one in its ``FIGURES`` attribute.
    """
    module = load_study(name)
    default = "paper_figures." + STUDIES[name].rsplit(".", 1)[-1]
    return importlib.import_module(getattr(module, "FIGURES", default))


@dataclass
class StudyReport:
    """What one :func:`reproduce` call produced.

    Attributes
    ----------
    name : str
    out_dir : pathlib.Path
    tables : dict of str to pandas.DataFrame
    figures : list of pathlib.Path
    reused : int
        Cached pieces reused instead of recomputed.
    seconds : float
    warnings : list of fsji_cases.studies._warnings.WarningKind
        The warnings the run raised, one entry per kind (category and message
        with its numbers blanked), most frequent first; also written to
        ``out_dir/warnings.csv``.
    """

    name: str
    out_dir: Path
    tables: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    reused: int = 0
    seconds: float = 0.0
    warnings: list = field(default_factory=list)

    def warning_lines(self) -> list[str]:
        """One line per kind of warning: count, class and what it means (empty if none)."""
        if not self.warnings:
            return []
        total = sum(k.count for k in self.warnings)
        head = (
            f"{self.name}: {total} warning{'' if total == 1 else 's'} of "
            f"{len(self.warnings)} kind{'' if len(self.warnings) == 1 else 's'} "
            f"(table in {self.out_dir / 'warnings.csv'}):"
        )
        return [head] + ["  " + k.line() for k in self.warnings]

    def line(self) -> str:
        """One-line summary, e.g. ``msd: 12 tables, 30 figures (reused 15 cached pieces)``."""

        def count(n, word):
            return f"{n} {word}" + ("" if n == 1 else "s")

        reused = f" (reused {count(self.reused, 'cached piece')})" if self.reused else ""
        return (
            f"{self.name}: {count(len(self.tables), 'table')}, "
            f"{count(len(self.figures), 'figure')}{reused} "
            f"in {self.seconds:.1f} s -> {self.out_dir}"
        )


def reproduce(name: str, out_dir, *, quick: bool = False, executor=None, **options) -> StudyReport:
    """Run study ``name`` into ``out_dir`` and draw its figures (the protocol above).

    ``options`` are passed to the study's ``run`` (e.g. ``rerun=True`` for ``cfd``).

    Holds the output folder's lock (:func:`~fsji_cases.studies._resume.study_lock`)
    for the duration, so a second run into the same folder stops with a message.
    The warnings raised while the study runs and draws (in worker processes too)
    are not printed but collected: :attr:`StudyReport.warnings` has one entry per
    kind, and ``out_dir/warnings.csv`` the same table.
    """
    # lazy: numpy and pandas; the CLI imports this package for `fsji list` / `--version`
    from fsji_cases.studies._resume import recording_stores, reused_count, study_lock
    from fsji_cases.studies._warnings import collecting, summarize, write_table
    from romkit.utils import atomic_write_json

    module = load_study(name)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with study_lock(out_dir):
        started = time.time()
        before = reused_count()
        # nothing is printed while the study runs: its warnings (those of worker
        # processes too, see PieceStore.map) are summarized after it, one line per kind
        with collecting() as caught:
            with recording_stores(out_dir, "quick" if quick else "full"):
                tables = module.run(out_dir, quick=quick, executor=executor, **options)
            figures = list(figure_module(name).draw(out_dir))
        kinds = summarize(caught)
        write_table(kinds, out_dir)
        reused = reused_count() - before
        report = StudyReport(
            name, out_dir, tables, figures, reused, time.perf_counter() - t0, kinds
        )
        # what the last run wrote: the results index lists only files written since
        atomic_write_json(
            out_dir / CACHE_DIR / LAST_RUN,
            {
                "study": name,
                "quick": bool(quick),
                "started": started,
                "finished": time.time(),
                "tables": len(tables),
                "table_names": sorted(tables),
                "figures": len(figures),
                "reused": reused,
            },
        )
    return report

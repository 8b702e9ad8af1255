"""Fixtures shared by the whole test run (session scope): built once, read by many modules.

They are shared objects: a test must not modify them (copy first).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys

import numpy  # noqa: F401 - load the BLAS libraries before the limit below
import pytest
import scipy.linalg  # noqa: F401
from threadpoolctl import threadpool_limits

# One BLAS / OpenMP thread for the test run. The matrices of the tests are small: a second
# OpenBLAS thread only adds synchronization, and on a loaded machine its spin-waiting costs
# more CPU than the work (the CoKriging bad-input matrix: 56 s CPU with two threads at
# load 13, 7 s with one). Tests about thread counts set their own limits (threadpoolctl),
# which override this one. Subprocesses started by tests inherit the environment variables;
# they are set after numpy / scipy are loaded, so they do not affect this process.
_THREAD_LIMIT = threadpool_limits(limits=1)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def pytest_collection_finish(session):
    """Apply the one-thread limit also to the libraries the test modules loaded (OpenMP)."""
    threadpool_limits(limits=1)


# ------------------------------------------------------------------ pytest-xdist groups
#: session fixtures whose work is shared: the tests that use one run in one xdist group
_SHARED_SESSION_WORK = ("cfd_study", "msd_tiny_run")
#: the groups of most CPU time first (measured; the rest follow in collection order), so
#: that with two workers none of them starts last and leaves the other worker idle
_HEAVY_FIRST = (
    "cfd_study",  # ~40 s CPU; the others here 4 to 16 s each (measured in a default run)
    "tests/test_figures.py",
    "tests/fsji_cases/test_sensitivity_figures.py",
    "tests/fsji_cases/test_cfd_jetswitch.py",
    "msd_tiny_run",
    "tests/fsji_cases/test_flight_study.py",
    "tests/romkit/test_stability.py",
    "tests/romkit/test_bad_inputs.py",
    "tests/fsji_cases/test_sensitivity_study.py",
    "tests/romkit/test_sparse.py",
    "tests/romkit/test_persistence_security.py",
    "tests/fsji_cases/test_stability_study.py",
    "tests/test_readme.py",
    "tests/romkit/test_cokriging_multilevel.py",
    "tests/fsji_cases/test_runs.py",
    "tests/fsji_cases/test_cfd.py",
    "tests/romkit/test_kriging.py",
    "tests/fsji_cases/test_rom_study.py",
    "tests/romkit/test_dynamics_api.py",
    "tests/fsji_cases/test_jet_interaction_limits.py",
)


def _xdist_group(item) -> str:
    shared = [name for name in _SHARED_SESSION_WORK if name in item.fixturenames]
    return shared[0] if shared else item.nodeid.split("::")[0]


def pytest_collection_modifyitems(config, items):
    """Group the tests for ``pytest -n 2`` (``--dist loadgroup`` in ``pyproject.toml``).

    A session or module fixture runs once per worker process, so each group runs on one
    worker: a test file is a group (its module fixtures are computed once), and the tests
    of all files that read a shared session run (`_SHARED_SESSION_WORK`) are one group.
    In a worker, the heaviest groups come first (`_HEAVY_FIRST`).
    """
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(_xdist_group(item)))
    if os.environ.get("PYTEST_XDIST_WORKER"):
        rank = {name: i for i, name in enumerate(_HEAVY_FIRST)}
        marks = {id(it): it.get_closest_marker("xdist_group") for it in items}
        groups = {k: m.args[0] if m.args else m.kwargs.get("name") for k, m in marks.items()}
        items.sort(key=lambda it: rank.get(groups[id(it)], len(rank)))  # stable


@pytest.fixture(scope="session")
def veh():
    """The finless baseline vehicle (Table 3.1, Fig. 3.1)."""
    from fsji_cases.vehicle import Vehicle

    return Vehicle.baseline()


@pytest.fixture(scope="session")
def shipped():
    """The shipped rhoCentralFoam tables (``fsji_cases/cfd/data``)."""
    from fsji_cases.cfd import load_shipped

    return load_shipped()


@pytest.fixture(scope="session")
def cfd_study(tmp_path_factory):
    """One run of the cfd study from the shipped data (tables and figures) for the test run.

    Its figures are drawn watched (`_figure_checks.FigureWatch`): `cfd_study_figures` has
    the records. Skipped in a checkout without the shipped CFD data.
    """
    from _figure_checks import FigureWatch

    from fsji_cases.studies import reproduce
    from paper_figures import cfd as cfd_figs

    out = tmp_path_factory.mktemp("cfd_study")
    watch = FigureWatch()
    draw = cfd_figs.draw

    def watched_draw(out_dir):
        with pytest.MonkeyPatch.context() as mp:
            watch.install(mp, [cfd_figs])
            return draw(out_dir)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cfd_figs, "draw", watched_draw)
        try:
            report = reproduce("cfd", out)
        except FileNotFoundError:
            pytest.skip("no shipped CFD data in this checkout")
    _CFD_FIGURES[report.out_dir] = watch.saved
    return report


#: per cfd study run of `cfd_study`: the records of the figures its draw saved
_CFD_FIGURES: dict = {}


@pytest.fixture(scope="session")
def cfd_study_figures(cfd_study):
    """``(out_dir, records)`` of the figures the `cfd_study` run drew (`FigureWatch.saved`)."""
    return cfd_study.out_dir, _CFD_FIGURES[cfd_study.out_dir]


class CountingExecutor(cf.Executor):
    """Serial executor that records what it was asked to run."""

    def __init__(self):
        self.submitted = []

    def submit(self, fn, /, *args, **kwargs):
        self.submitted.append(args[0])
        fut = cf.Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


#: the settings of the tiny msd study run of `msd_tiny_run` (``MSDStudyConfig``)
MSD_TINY = dict(n_train=60, n_test=3, n_samples=40, step_kernel_steps=400, ridge=1e-10)


@pytest.fixture(scope="session")
def msd_tiny_run(tmp_path_factory):
    """A tiny run of the msd study (`MSD_TINY`): ``(out_dir, tables, CountingExecutor)``.

    Shared by the msd study and figure tests; a test that changes its folder copies it.
    """
    from fsji_cases.msd import MSDStudyConfig
    from fsji_cases.studies import msd as study

    out = tmp_path_factory.mktemp("msd")
    ex = CountingExecutor()
    tables = study.run(out, executor=ex, config=MSDStudyConfig(**MSD_TINY))
    return out, tables, ex


@pytest.fixture(scope="session")
def msd_tiny_figures(msd_tiny_run):
    """The msd figures drawn once from `msd_tiny_run`, watched: ``(paths, FigureWatch.saved)``."""
    from _figure_checks import FigureWatch

    from paper_figures import msd as figures

    with pytest.MonkeyPatch.context() as mp:
        watch = FigureWatch()
        watch.install(mp, [figures])
        paths = figures.draw(msd_tiny_run[0])
    return paths, watch.saved


# The Python code run by ``python -c`` in `as_from_a_terminal`: SIGINT back to its default
# disposition (and not blocked), then the real command replaces this process (exec keeps a
# default disposition; the new interpreter installs its KeyboardInterrupt handler).
_DEFAULT_SIGINT_EXEC = (
    "import os, signal, sys; "
    "signal.signal(signal.SIGINT, signal.SIG_DFL); "
    "signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT}); "
    "os.execv(sys.argv[1], sys.argv[1:])"
)


def as_from_a_terminal(cmd: list[str]) -> list[str]:
    """``cmd`` (an argv list) wrapped so that it starts with SIGINT at its default.

    A process started in the background of a non-interactive shell (``cmd &`` in a script,
    a CI runner, some pytest-xdist set-ups) has SIGINT ignored, and every process it starts
    inherits that; Python keeps SIGINT ignored if it is ignored at start-up (as ``nohup``
    users want). A test that sends SIGINT to a child to check the Ctrl-C path starts the
    child through this wrapper, so it sees SIGINT as a process started from a terminal
    does, whatever the disposition of the test run itself.
    """
    return [sys.executable, "-c", _DEFAULT_SIGINT_EXEC, *cmd]

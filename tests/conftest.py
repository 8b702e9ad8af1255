"""Fixtures shared by the whole test run (session scope): built once, read by many modules.

They are shared objects: a test must not modify them (copy first).
"""

from __future__ import annotations

import os
import shutil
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

    Skipped in a checkout without the shipped CFD data.
    """
    from fsji_cases.studies import reproduce

    out = tmp_path_factory.mktemp("cfd_study")
    try:
        return reproduce("cfd", out)
    except FileNotFoundError:
        pytest.skip("no shipped CFD data in this checkout")


def copy_study_tables(report, dest) -> None:
    """Copy the CSV tables of a finished study run into ``dest`` (for figure tests)."""
    dest.mkdir(parents=True, exist_ok=True)
    for csv in report.out_dir.glob("*.csv"):
        shutil.copy2(csv, dest / csv.name)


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

"""Locating an OpenFOAM installation and running its tools (the optional ``cfd`` level).

OpenFOAM is never a Python dependency of the package. It is found, in order, from

1. an active OpenFOAM environment (``WM_PROJECT_DIR`` set, ``rhoCentralFoam`` on ``PATH``);
2. the ``FSJI_FOAM_BASHRC`` environment variable (path of OpenFOAM's ``etc/bashrc``);
3. the usual install locations of the Debian/Ubuntu package (``apt-get install openfoam``)
   and of the openfoam.com binary packages.

The environment that the ``bashrc`` sets up is captured once per process (``bash -c
'. bashrc && env -0'``) and handed to foamlib's subprocesses.
"""

from __future__ import annotations

import functools
import glob
import os
import re
import shutil
import subprocess
from pathlib import Path

from fsji_cases.errors import FoamNotFoundError

INSTALL_HINT = (
    "OpenFOAM (rhoCentralFoam, blockMesh) was not found. Install it, e.g. on Debian/Ubuntu "
    "`sudo apt-get update && sudo apt-get install openfoam` (v1912 in Debian 12), "
    "and the Python interface `pip install 'fsji-romkit[cfd]'` (foamlib); then either "
    "source OpenFOAM's etc/bashrc before running or set FSJI_FOAM_BASHRC to its path."
)

_CANDIDATES = (
    "/usr/share/openfoam/etc/bashrc",
    "/usr/lib/openfoam/openfoam*/etc/bashrc",
    "/opt/openfoam*/etc/bashrc",
    "/opt/OpenFOAM/OpenFOAM-*/etc/bashrc",
)


def _bashrc_candidates() -> list[str]:
    env = os.environ.get("FSJI_FOAM_BASHRC")
    found = [env] if env else []
    for pattern in _CANDIDATES:
        found.extend(sorted(glob.glob(pattern)))
    return [p for p in found if p and Path(p).is_file()]


@functools.lru_cache(maxsize=1)
def foam_environment() -> dict[str, str]:
    """Environment variables under which OpenFOAM's tools run.

    Returns
    -------
    dict
        A copy of ``os.environ`` extended by OpenFOAM's ``etc/bashrc``.

    Raises
    ------
    FoamNotFoundError
        If no installation is found.
    """
    # Debian puts the binaries on PATH, but they need the variables of etc/bashrc
    if os.environ.get("WM_PROJECT_DIR") and shutil.which("rhoCentralFoam"):
        return dict(os.environ)
    for bashrc in _bashrc_candidates():
        try:
            out = subprocess.run(
                ["bash", "-c", f'. "{bashrc}" >/dev/null 2>&1; env -0'],
                capture_output=True,
                check=True,
                timeout=60,
            ).stdout
        except (subprocess.SubprocessError, OSError):
            continue
        env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
        if shutil.which("rhoCentralFoam", path=env.get("PATH", "")):
            return env
    raise FoamNotFoundError(INSTALL_HINT)


def foam_available() -> bool:
    """Return True when both OpenFOAM (rhoCentralFoam, blockMesh) and foamlib are usable."""
    try:
        import foamlib  # noqa: F401
    except ImportError:
        return False
    try:
        foam_environment()
    except FoamNotFoundError:
        return False
    return True


def require_foamlib():
    """Import and return :mod:`foamlib`, or raise an ImportError naming the extra."""
    try:
        import foamlib
    except ImportError as exc:
        raise ImportError(
            "The CFD driver needs foamlib: pip install 'fsji-romkit[cfd]' "
            "(and OpenFOAM itself, e.g. apt-get install openfoam)."
        ) from exc
    return foamlib


def foam_version(env: dict[str, str] | None = None) -> str:
    """OpenFOAM version string of the installation (e.g. ``"v1912"``)."""
    env = foam_environment() if env is None else env
    for key in ("WM_PROJECT_VERSION", "FOAM_API"):
        if env.get(key):
            return ("v" if key == "FOAM_API" else "") + env[key]
    return "unknown"


def run_tool(case_dir: Path, args: list[str], log_name: str, *, nice: int = 19) -> str:
    """Run one OpenFOAM tool in ``case_dir`` through foamlib, at low CPU priority.

    Parameters
    ----------
    case_dir : Path
        The case folder.
    args : list of str
        Command and arguments, e.g. ``["rhoCentralFoam"]``.
    log_name : str
        Log file name inside the case (``log.<tool>``).
    nice : int, default 19
        ``nice`` increment of the tool's process (the machine is shared).

    Returns
    -------
    str
        The log text.
    """
    foamlib = require_foamlib()
    env = foam_environment()
    old = dict(os.environ)
    os.environ.update(env)  # foamlib's subprocesses inherit the process environment
    try:
        cmd = (["nice", "-n", str(int(nice))] if nice else []) + list(args)
        foamlib.FoamCase(case_dir).run(cmd, log=Path(case_dir) / log_name)
    finally:
        os.environ.clear()
        os.environ.update(old)
    return (Path(case_dir) / log_name).read_text()


def execution_time(log: str) -> float:
    """Last ``ExecutionTime = ... s`` (CPU seconds) reported in an OpenFOAM log, or NaN."""
    hits = re.findall(r"ExecutionTime = ([0-9.eE+-]+) s", log)
    return float(hits[-1]) if hits else float("nan")


def n_time_steps(log: str) -> int:
    """Count the ``Time = `` lines (solver time steps) in an OpenFOAM solver log."""
    return len(re.findall(r"^Time = ", log, flags=re.MULTILINE))

"""Helpers shared by the benchmark scripts (not part of the package).

``run_worker`` runs a benchmark script's ``--worker`` mode in a fresh interpreter with
another code tree first on ``PYTHONPATH``, so that two checkouts (``--before`` and this
one) are timed side by side in one run on the same machine state.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path


def run_worker(script, root, cfg, **env):
    """Run ``script --worker <json cfg>`` with ``root`` on ``PYTHONPATH``; return its JSON.

    Parameters
    ----------
    script : str or Path
        The benchmark script (its ``--worker`` option prints one JSON line last).
    root : Path
        Root of the code tree to import (``fsji_cases`` and ``romkit`` from there).
    cfg : dict
        Passed to the worker as JSON.
    **env : str
        Extra environment variables for the worker (e.g. ``OPENBLAS_NUM_THREADS="1"``).
    """
    full_env = dict(os.environ, PYTHONPATH=str(root), **env)
    cmd = [sys.executable, str(Path(script).resolve()), "--worker", json.dumps(cfg)]
    res = subprocess.run(
        cmd, env=full_env, cwd=str(root), capture_output=True, text=True, check=False
    )
    if res.returncode:
        raise SystemExit(f"worker failed under {root}:\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])

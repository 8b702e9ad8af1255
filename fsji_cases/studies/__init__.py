"""Reproduction studies, one module each, run by ``fsji reproduce <study>``.

A study module defines

``DESCRIPTION : str``
    One line shown by ``fsji list``.
``run(out_dir, *, quick=False, executor=None) -> dict[str, pandas.DataFrame]``
    Computes the study's tables, writes each as CSV into ``out_dir`` (atomically,
    with :func:`romkit.utils.atomic_to_csv`), draws the figures from those saved
    tables with :mod:`paper_figures`, and returns the tables. ``quick`` runs the
    same code path on less data. Long loops go through ``executor`` (a
    :class:`concurrent.futures.Executor`); finished pieces are cached in
    ``out_dir`` so that a rerun after an interruption resumes.
"""

from __future__ import annotations

import importlib
import importlib.util

# study name -> module; the order is the order `fsji reproduce` (no name) runs them
STUDIES: dict[str, str] = {
    "kriging": "fsji_cases.studies.kriging_demo",
    "msd": "fsji_cases.studies.msd",
    "flight": "fsji_cases.studies.flight",
    "ji": "fsji_cases.studies.ji",
    "stability": "fsji_cases.studies.stability",
    "cfd": "fsji_cases.studies.cfd",
}


def available_studies() -> list[str]:
    """Names of the studies whose module is present in this installation."""
    return [name for name, mod in STUDIES.items() if importlib.util.find_spec(mod) is not None]


def load_study(name: str):
    """Import and return the module of study ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not a known, installed study.
    """
    avail = available_studies()
    if name not in avail:
        raise ValueError(f"Unknown study {name!r}; available studies: {', '.join(avail)}.")
    return importlib.import_module(STUDIES[name])

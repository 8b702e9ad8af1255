"""Sphinx configuration of the romkit / fsji_cases documentation.

Build with ``python -m sphinx -W -b html docs docs/_build/html`` after
``pip install -e ".[docs]"``. The reproduction pages are cut from
``docs/reproduction.md`` at build time (one page per ``##`` section), so that
file stays the single place where reproduced numbers are written.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import romkit  # noqa: E402

project = "romkit + fsji_cases"
author = "fsji-romkit developers"
copyright = "2026, fsji-romkit developers"  # noqa: A001
release = version = romkit.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "reproduction.md", "examples", "**.ipynb_checkpoints"]
templates_path = ["_templates"]
smartquotes = False  # code in docstrings keeps its straight quotes

html_theme = "pydata_sphinx_theme"
html_title = "romkit + fsji_cases"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path = ["_static"]
html_css_files = ["gallery.css"]  # long code lines wrap (the gallery cells overflowed)

autosummary_generate = True
# no "inherited-members" key here: Sphinx 9 lets a non-string default replace the
# directive's own value, so ``inherited-members: False`` switched off the template's
# ``:inherited-members:`` (score, rmse of SignalModel were missing from every page)
autodoc_default_options = {"members": True}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

sphinx_gallery_conf = {
    "examples_dirs": str(DOCS / "examples"),
    "gallery_dirs": str(DOCS / "auto_examples"),
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
}


sys.path.insert(0, str(DOCS / "_ext"))
import quick_figures  # noqa: E402
from build_pages import (  # noqa: E402
    plain_text_docstrings,
    skip_foreign_members,
    split_reproduction,
    strip_cdn_scripts,
    write_api_pages,
)

# the figures and checked claims of each study's quick run, appended to its page (the
# runs resume from their cache under _build; FSJI_DOCS_QUICK_RUNS=0 leaves them out)
if os.environ.get(quick_figures.ENV_SWITCH, "1") != "0":
    quick_runs = quick_figures.build(
        DOCS / "reproduction.md",
        run_root=DOCS / "_build" / "quick_runs",
        image_root=DOCS / "reproduction" / "figures",
    )
else:
    quick_runs = {}
split_reproduction(DOCS / "reproduction.md", DOCS / "reproduction", extra=quick_runs)
write_api_pages(DOCS / "api")


def setup(app):
    """Connect the docstring hooks (after numpydoc, which runs at priority 500)."""
    app.connect("autodoc-skip-member", skip_foreign_members)
    app.connect("autodoc-process-docstring", plain_text_docstrings, priority=900)
    app.connect("source-read", strip_cdn_scripts)

"""Pages the documentation generates at build time, and its docstring hooks.

Imported by ``docs/conf.py``; kept apart so that it can be tested without Sphinx.
"""

from __future__ import annotations

import re
from pathlib import Path


# --- reproduction pages: one per "## " section of docs/reproduction.md -------------------
def _slug(title: str) -> str:
    """File name of a reproduction page from its heading (stable across small edits)."""
    study = re.search(r"fsji reproduce (\w+)", title)
    if study:
        return study.group(1)
    words = re.sub(r"[^a-z0-9]+", " ", title.lower()).split()
    return "-".join(words[:3]) or "section"


def split_reproduction(src: Path, out: Path, extra: dict[str, str] | None = None):
    """Cut ``reproduction.md`` into ``reproduction/<slug>.md`` pages and an index.

    The text before the first ``##`` heading and the ``Summary`` section form
    the index page; every other ``##`` section becomes a page whose headings
    move up one level, followed by ``extra[<its heading>]`` if given (the quick
    run's figures, see ``quick_figures.build``). Pages are rewritten only when
    their text changed.
    """
    extra = extra or {}
    text = src.read_text(encoding="utf-8")
    parts = re.split(r"^## ", text, flags=re.M)
    intro, sections = parts[0], parts[1:]
    intro = re.sub(r"^# .*\n", "", intro, count=1)
    out.mkdir(exist_ok=True)
    pages, summary, seen = [], "", set()
    for sec in sections:
        title, _, body = sec.partition("\n")
        if title.strip().lower() == "summary":
            summary = body
            continue
        slug = _slug(title)
        while slug in seen:
            slug += "-2"
        seen.add(slug)
        body = re.sub(r"^#(#+) ", r"\1 ", body, flags=re.M)
        pages.append((slug, f"# {title.strip()}\n{body}{extra.get(title.strip(), '')}"))
    toc = "\n".join(slug for slug, _ in pages)
    index = (
        "# Reproduction of the dissertation\n\n"
        "These pages are cut from `docs/reproduction.md` of the repository, one page per "
        f"section.\n{intro}\n## Summary\n{summary}\n"
        f"```{{toctree}}\n:maxdepth: 1\n\n{toc}\n```\n"
    )
    wanted = {"index.md": index, **{f"{slug}.md": page for slug, page in pages}}
    for name, content in wanted.items():
        path = out / name
        if not path.exists() or path.read_text(encoding="utf-8") != content:
            path.write_text(content, encoding="utf-8")
    for stale in out.glob("*.md"):
        if stale.name not in wanted:
            stale.unlink()


# --- API reference: one page per public module, listing its ``__all__`` ---------------------
API_MODULES = {
    "romkit": "Static surrogates: POD bases, Kriging, co-Kriging, multi-fidelity POD; "
    "saving and loading fitted models.",
    "romkit.dynamics": "Dynamic models: convolution, nonlinear correction, Volterra, "
    "effective dynamics, kernel surrogates.",
    "romkit.stability": "Stability: ARMA, DMD, modal stability, SVM boundaries, EDSD.",
    "romkit.validation": "Validation: leave-one-out, error measures, bootstrap intervals.",
    "romkit.sampling": "Sampling: Latin hypercube, Halton, coordinate transforms.",
    "romkit.utils": "Utilities: executors, atomic writes, argument checks.",
    "romkit.exceptions": "Every warning and error class of romkit.",
    "romkit.datasets": "Measured records shipped with the package.",
    "fsji_cases.vehicle": "The slender high-speed vehicle: geometry, atmosphere, beam modes, "
    "aerodynamics, flexible flight.",
    "fsji_cases.jet_interaction": "The semi-empirical jet-interaction model.",
    "fsji_cases.msd": "The nonlinear mass-spring-damper benchmark of Sec. 6.3.",
    "fsji_cases.envelope": "The dissertation's 9-parameter FSJI flight-envelope design.",
}


def _public_callables(modname: str) -> list[str] | None:
    import importlib
    import inspect

    try:
        module = importlib.import_module(modname)
    except ImportError:
        return None  # a module another branch has not landed yet
    names = []
    for name in getattr(module, "__all__", []):
        obj = getattr(module, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            names.append(name)
    return sorted(names, key=lambda n: (not inspect.isclass(getattr(module, n)), n.lower()))


def write_api_pages(out: Path, modules: dict[str, str] = API_MODULES):
    """Write ``api/<module>.rst`` (an autosummary of the module's public names) and an index."""
    out.mkdir(exist_ok=True)
    wanted, toc = {}, []
    for modname, blurb in modules.items():
        names = _public_callables(modname)
        if names is None:
            continue
        rows = "\n".join(f"   {name}" for name in names)
        title = f"``{modname}``"
        wanted[f"{modname}.rst"] = (
            f"{title}\n{'=' * len(title)}\n\n{blurb}\n\n"
            f".. automodule:: {modname}\n   :no-members:\n\n"
            f".. currentmodule:: {modname}\n\n"
            f".. autosummary::\n   :toctree: generated/\n   :nosignatures:\n\n{rows}\n"
        )
        toc.append(modname)
    wanted["index.rst"] = (
        "API reference\n=============\n\n"
        "Generated from the docstrings (numpydoc). Every public name of each module "
        "(its ``__all__``) is listed.\n\n.. toctree::\n   :maxdepth: 1\n\n"
        + "\n".join(f"   {m}" for m in toc)
        + "\n"
    )
    for name, content in wanted.items():
        path = out / name
        if not path.exists() or path.read_text(encoding="utf-8") != content:
            path.write_text(content, encoding="utf-8")
    for stale in out.glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()


# --- docstring hooks ----------------------------------------------------------------------------
_OURS = ("romkit", "fsji_cases", "paper_figures")


def _defining_module(obj) -> str:
    target = getattr(obj, "fget", obj)  # properties
    target = getattr(target, "__func__", target)  # class/static methods
    return getattr(target, "__module__", None) or ""


def strip_cdn_scripts(app, docname, source):
    """Drop the CDN scripts and styles sphinx-gallery writes into its execution-times page.

    The page is a plain table without them; with them it is blank offline.
    """
    if docname.endswith("sg_execution_times"):
        source[0] = re.sub(
            r"  \.\. raw:: html\n.*?(?=\n  \.\. list-table::)", "", source[0], flags=re.S
        )


#: Members inherited from scikit-learn that a class page still shows: what a user calls
#: on a fitted estimator (the parameter and metadata-routing plumbing is left out).
FOREIGN_MEMBERS_SHOWN = frozenset({"score"})


def skip_foreign_members(app, what, name, obj, skip, options):
    """Leave out members a class inherits from scikit-learn / the standard library.

    Members inherited from this project's own classes (``SignalModel.score``,
    ``SignalModel.rmse``) are shown on every subclass page, and so is scikit-learn's
    ``score`` (:data:`FOREIGN_MEMBERS_SHOWN`); ``get_params`` and the
    ``set_*_request`` methods are documented by scikit-learn. Members defined here
    without a docstring of their own (an override of ``Executor.submit``, say) are
    left out too.
    """
    if skip or what not in ("class", "exception"):
        return None
    module = _defining_module(obj)
    if module and not module.startswith(_OURS):
        return None if name in FOREIGN_MEMBERS_SHOWN and module.startswith("sklearn") else True
    if callable(obj) and getattr(obj, "__doc__", None) is None:
        return True
    return None


_FOREIGN_ROLE = re.compile(r":(?:ref|term|doc):`([^`<]*?)\s*(?:<[^`>]*>)?`")
_BACKTICKS = re.compile(r"(`+)[^`]*?\1")
_TRAILING_UNDERSCORE = re.compile(r"(?<![\\\w])([A-Za-z]\w*?)_(?=[\s,;:.)\]]|$)")


def _escape_plain(text: str) -> str:
    text = _TRAILING_UNDERSCORE.sub(r"\1\\_", text)
    return re.sub(r"(?<!\\)\|", r"\\|", text)


def _escape_outside_literals(line: str) -> str:
    out, pos = [], 0
    for m in _BACKTICKS.finditer(line):
        out.append(_escape_plain(line[pos : m.start()]))
        out.append(m.group(0))
        pos = m.end()
    out.append(_escape_plain(line[pos:]))
    return "".join(out)


def plain_text_docstrings(app, what, name, obj, options, lines):
    """Read the docstrings as the plain text they are written as.

    * ``n_components_`` outside backticks is a fitted attribute, not an RST
      hyperlink reference: its trailing underscore is escaped;
    * ``|alpha|`` outside backticks is an absolute value, not an RST
      substitution: the bars are escaped;
    * in module docstrings, a class signature wrapped over several lines (a
      definition-list term) is joined into one line;
    * a docstring inherited from scikit-learn keeps the text of its ``:ref:`` and
      ``:term:`` cross-references (they point into scikit-learn's site) and is
      otherwise left as scikit-learn wrote it.
    """
    if what != "module" and _defining_module(obj).startswith("sklearn"):
        # a docstring inherited from scikit-learn: its cross-references point into
        # scikit-learn's own site (``:ref:`r2_score```), unresolved here
        lines[:] = [_FOREIGN_ROLE.sub(r"\1", line) for line in lines]
        return
    if what == "module":
        joined: list[str] = []
        for line in lines:
            prev = joined[-1] if joined else ""
            if prev and prev.count("(") > prev.count(")") and line.startswith(" "):
                joined[-1] = f"{prev} {line.strip()}"
            else:
                joined.append(line)
        lines[:] = joined
    lines[:] = [
        line if line.lstrip().startswith(("..", ":", "|", "+")) else _escape_outside_literals(line)
        for line in lines
    ]

"""The figures and checked claims of each study's quick run, for its reproduction page.

At build time ``docs/conf.py`` runs ``fsji reproduce <study> --quick`` for every study
that has a reproduction page (into a folder under ``docs/_build``, so a rebuild resumes
from the study's own cache), copies the figures next to the pages and appends to each
page a section with the figures (captioned from the study's ``CAPTIONS``, with what
the quick run computes on less data than the full one) and the claims tables the
quick run checked. Set ``FSJI_DOCS_QUICK_RUNS=0`` to build the pages without them.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
from pathlib import Path

#: Environment variable that switches the quick runs off (``0``) for a fast local build.
ENV_SWITCH = "FSJI_DOCS_QUICK_RUNS"


def study_sections(text: str, studies: list[str]) -> dict[str, str]:
    """Map each study to the heading of the ``## `` section of ``reproduction.md`` that is its page.

    The section whose heading names ``fsji reproduce <study>``; failing that, the
    section whose text names it most often (the first of equals). The ``Summary``
    section, which names every study, is never a study's page.
    """
    sections = []
    for part in re.split(r"^## ", text, flags=re.M)[1:]:
        title, _, body = part.partition("\n")
        if title.strip().lower() != "summary":
            sections.append((title.strip(), body))
    pages = {}
    for study in studies:
        pattern = rf"fsji reproduce {re.escape(study)}\b"
        named = [t for t, _ in sections if re.search(pattern, t)]
        if named:
            pages[study] = named[0]
            continue
        counts = [(len(re.findall(pattern, body)), -i, t) for i, (t, body) in enumerate(sections)]
        best = max(counts, default=(0, 0, ""))
        if best[0]:
            pages[study] = best[2]
    return pages


def _fmt(value) -> str:
    """Short text of a setting's value (long sequences as count and range)."""
    if isinstance(value, (tuple, list)) and len(value) > 4:
        try:
            nums = [float(v) for v in value]
        except (TypeError, ValueError):
            return f"{len(value)} values"
        return f"{len(value)} values from {min(nums):g} to {max(nums):g}"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    if isinstance(value, float) or type(value).__name__.startswith("float"):
        return f"{float(value):g}"
    return str(value)


def settings_difference(quick, full, prefix: str = "") -> list[str]:
    """``"name: quick value (full: full value)"`` for every setting the two runs differ in.

    ``quick`` and ``full`` are the study's ``settings(True)`` and ``settings(False)``;
    nested settings dataclasses are compared field by field.
    """
    lines = []
    for f in dataclasses.fields(quick):
        q, v = getattr(quick, f.name), getattr(full, f.name)
        name = f"{prefix}{f.name}"
        if f.name == "quick":  # the flag itself, not a setting
            continue
        if dataclasses.is_dataclass(q) and type(q) is type(v):
            lines += settings_difference(q, v, prefix=f"{name}.")
        elif _fmt(q) != _fmt(v):
            lines.append(f"`{name}`: {_fmt(q)} (full: {_fmt(v)})")
    return lines


_LINK = re.compile(r"\[([^\]]+)\]\([^)]+\)")


def page_section(study: str, report, study_dir: Path, image_dir: str) -> str:
    """Return the Markdown appended to the page of ``study``: its quick run's figures, claims.

    ``report`` is the :class:`~fsji_cases.studies.StudyReport` of the quick run in
    ``study_dir``; the figures are referenced as ``<image_dir>/<file name>``.
    """
    from fsji_cases.studies import load_study
    from fsji_cases.studies._index import _caption, _claims, dissertation_number, natural_key

    module = load_study(study)
    captions = getattr(module, "CAPTIONS", {})
    diff = settings_difference(module.settings(True), module.settings(False))
    lines = [
        f"## Figures and checks of the quick run (`fsji reproduce {study} --quick`)",
        "",
        "Drawn when this site was built, by the same code path as the full run on less "
        "data; the full run (`fsji reproduce "
        + study
        + "`) draws the same figures"
        + (", and differs in:" if diff else "."),
        "",
        *[f"- {d}" for d in diff],
        "",
    ]
    figures = sorted(report.figures, key=lambda p: natural_key(Path(p).name))
    for fig in figures:
        rel = Path(fig).relative_to(study_dir).as_posix()
        number = dissertation_number(Path(fig).name)
        what = _caption(captions, rel) or Path(fig).stem.replace("_", " ")
        lead = f"{number} (quick run): " if number else "Quick run: "
        lines += [
            f"```{{figure}} {image_dir}/{rel}",
            ":width: 100%",
            f":alt: {what}",
            "",
            f"{lead}{what} (`{rel}`)",
            "```",
            "",
        ]
    tables = sorted(
        (p for p in study_dir.rglob("*.csv") if "cache" not in p.relative_to(study_dir).parts),
        key=lambda p: natural_key(p.relative_to(study_dir).as_posix()),
    )
    claims = [_LINK.sub(lambda m: f"`{m.group(1)}`", line) for line in _claims(study_dir, tables)]
    if claims:
        lines += ["### Claims checked by the quick run", *claims, ""]
    return "\n".join(lines) + "\n"


def build(reproduction_md: Path, run_root: Path, image_root: Path, studies=None) -> dict:
    """Run the quick studies and return ``{section heading: Markdown to append}``.

    Each study runs into ``run_root/<study>`` (resuming from its cache there) and
    its figures are copied into ``image_root/<study>/``, which the appended Markdown
    references relative to the reproduction pages' folder (``image_root``'s parent).
    """
    from fsji_cases.studies import available_studies, reproduce

    studies = available_studies() if studies is None else list(studies)
    pages = study_sections(reproduction_md.read_text(encoding="utf-8"), studies)
    extra: dict[str, str] = {}
    for study, heading in pages.items():
        study_dir = run_root / study
        report = reproduce(study, study_dir, quick=True)
        dest = image_root / study
        if dest.exists():
            shutil.rmtree(dest)
        for fig in report.figures:
            target = dest / Path(fig).relative_to(study_dir)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(fig, target)
        section = page_section(study, report, study_dir, f"{image_root.name}/{study}")
        extra[heading] = extra.get(heading, "") + "\n" + section
    return extra

"""The results index that ``fsji reproduce`` writes into the output folder (``index.md``).

Per study: what it reproduces, where its numbers come from, each figure and table
with its dissertation number (read from the file name, see the naming scheme in
:mod:`fsji_cases.studies`) and one line of what it shows (the study's
``CAPTIONS``), and the claims checked (every table with a ``holds`` or
``same_sign`` column).
"""

from __future__ import annotations

import fnmatch
import json
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd

from fsji_cases.studies import CACHE_DIR, LAST_RUN, STUDIES, load_study
from fsji_cases.studies._warnings import WARNINGS_FILE
from romkit.utils import atomic_write_text

__all__ = ["dissertation_number", "write_index"]

_NUMBER = re.compile(r"^(fig|table)_(\d+)_(\d+)([a-z]*)(?:_(\d+))?(?=[_.]|$)")

#: Column names that label a row of a claims table (shown in the table's column order).
_LABELS = (
    "box",
    "claim",
    "comparison",
    "impulse",
    "metric",
    "vehicle",
    "case",
    "input",
    "quantity",
    "n",
    "k_bar",
)
#: Column names that hold our value in a claims table, the first present is shown.
_OURS = ("ours", "ours_pct", "median", "re_unsteady_pct", "value")


def dissertation_number(file_name: str) -> str:
    """``"Fig. 6.10"``, ``"Figs. 7.14-7.15"``, ``"Fig. 6.9e-f"``, ``"Table 7.2"`` or ``""``.

    Read from a file name of the scheme in :mod:`fsji_cases.studies`; panel letters
    after the number (``fig_6_9ef_...``) name the panels of that figure.
    """
    m = _NUMBER.match(file_name)
    if not m:
        return ""
    kind, chapter, first, panels, last = m.groups()
    if kind == "table":
        return "" if last else f"Table {chapter}.{first}"
    if last:
        return f"Figs. {chapter}.{first}-{chapter}.{last}"
    if len(panels) > 1:
        panels = f"{panels[0]}-{panels[-1]}"
    return f"Fig. {chapter}.{first}{panels}"


def natural_key(text: str) -> tuple:
    """Sort key that orders embedded numbers by value (``fig_7_3`` before ``fig_7_10``)."""
    return tuple(
        (0, int(part), "") if part.isdigit() else (1, 0, part)
        for part in re.split(r"(\d+)", text)
        if part
    )


def _verdict(value) -> str | None:
    """``"yes"``, ``"no"`` or ``None`` (no dissertation value to check against)."""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    text = str(value).strip().lower()
    if text in ("true", "1", "1.0", "yes"):
        return "yes"
    if text in ("false", "0", "0.0", "no"):
        return "no"
    return None


def _cell(text) -> str:
    """``text`` safe inside a Markdown table cell (``|`` escaped, one line)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _caption(captions: dict, rel: str) -> str:
    if rel == WARNINGS_FILE:  # every study writes it (see reproduce)
        return "warnings the run raised, one row per kind: count, what it means, where"
    for pattern, text in captions.items():
        if fnmatch.fnmatch(rel, pattern):
            return _cell(text)
    return ""


def _deliverables(folder: Path) -> tuple[list[Path], list[Path], dict]:
    """Files of the last run, older files (stale: earlier versions or settings), run record."""
    files = sorted(
        p
        for p in folder.rglob("*")
        if p.is_file()
        and CACHE_DIR not in p.relative_to(folder).parts
        and p.suffix in (".png", ".csv")
    )
    try:
        last = json.loads((folder / CACHE_DIR / LAST_RUN).read_text())
        since = float(last["started"]) - 1.0
    except (OSError, ValueError, KeyError, TypeError):
        return files, [], {}
    fresh = [p for p in files if p.stat().st_mtime >= since]
    return fresh, [p for p in files if p.stat().st_mtime < since], last


def _link(folder: Path, p: Path) -> str:
    rel = p.relative_to(folder.parent).as_posix()
    return f"[{_cell(p.relative_to(folder).as_posix())}]({rel})"


def _format(val) -> str:
    if isinstance(val, float):
        return "" if np.isnan(val) else f"{val:.4g}"
    return _cell(val)


def _claims(folder: Path, tables: list[Path]) -> list[str]:
    """Render the claims tables of a study folder as Markdown.

    A table is a claims table when it has a ``holds`` (or ``same_sign``) column.
    Rows with no dissertation value to check (an empty ``holds``) are listed as
    ``n/a`` and not counted as failures.
    """
    lines = []
    for p in tables:
        try:
            df = pd.read_csv(p)
        except (OSError, ValueError, pd.errors.EmptyDataError):
            continue
        col = "holds" if "holds" in df else "same_sign" if "same_sign" in df else None
        if col is None or df.empty:
            continue
        what = [c for c in df.columns if c in _LABELS]
        if not what:  # label by the first text column that is not a verdict or a note
            text = [c for c in df.columns if df[c].dtype == object and c not in (col, "source")]
            what = text[:1]
        ours = next((c for c in _OURS if c in df), None)
        theirs = next((c for c in df.columns if c.startswith("dissertation")), None)
        verdicts = [_verdict(v) for v in df[col]]
        checked = [v for v in verdicts if v is not None]
        held = sum(v == "yes" for v in checked)
        na = len(verdicts) - len(checked)
        extra = f"; {na} without a dissertation value (n/a)" if na else ""
        lines.append(f"\n{_link(folder, p)}: {held} of {len(checked)} checked hold{extra}\n")
        head = [" / ".join(what) or "row", ours or "ours"]
        if theirs:
            head.append("dissertation")
        lines.append("| " + " | ".join([*head, col]) + " |")
        lines.append("|" + "---|" * (len(head) + 1))
        for i, (_, row) in enumerate(df.iterrows()):
            desc = " / ".join(_format(row[c]) for c in what) or str(i + 1)
            cells = [desc, _format(row[ours]) if ours else ""]
            if theirs:
                cells.append(_format(row[theirs]))
            cells.append(verdicts[i] or "n/a")
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def _study_section(name: str, folder: Path) -> list[str]:
    module = load_study(name)
    captions = getattr(module, "CAPTIONS", {})
    files, stale, last = _deliverables(folder)
    files = sorted(files, key=lambda p: natural_key(p.relative_to(folder).as_posix()))
    figures = [p for p in files if p.suffix == ".png"]
    csvs = [p for p in files if p.suffix == ".csv"]
    # the tables run() returned (what the CLI counts); other CSV files are data behind figures
    names = set(last.get("table_names", ())) if last else set()
    tables = [p for p in csvs if p.stem in names] if names else csvs
    data = [p for p in csvs if p not in tables]
    run = ""
    if last:
        when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(last["finished"]))
        run = f" Last run: {'--quick' if last.get('quick') else 'full'}, finished {when}."
    counts = f"Figures: {len(figures)}, tables: {len(tables)}"
    if data:
        counts += f", other data files: {len(data)}"
    out = [
        f"## {name}",
        "",
        module.DESCRIPTION,
        "",
        f"Source of the numbers: {getattr(module, 'SOURCE', 'not stated')}.",
        "",
        f"{counts}, in [{folder.name}/]({folder.name}/).{run}",
        "",
        "| file | dissertation | what it shows |",
        "|---|---|---|",
    ]
    grouped: dict[str, list[Path]] = {}
    for p in figures + tables + data:
        rel = p.relative_to(folder)
        key = rel.parts[0] + "/" if len(rel.parts) > 1 else rel.as_posix()
        grouped.setdefault(key, []).append(p)
    for key, paths in grouped.items():
        rel = paths[0].relative_to(folder).as_posix()
        number = dissertation_number(key) or "—"
        if key.endswith("/"):
            label = f"[{key}]({folder.name}/{key}) ({len(paths)} files)"
        else:
            label = _link(folder, paths[0])
        out.append(f"| {label} | {number} | {_caption(captions, rel)} |")
    if stale:
        listed = ", ".join(f"`{p.relative_to(folder).as_posix()}`" for p in stale[:5])
        more = f" and {len(stale) - 5} more" if len(stale) > 5 else ""
        out += [
            "",
            f"Not listed: {len(stale)} older files not written by the last run "
            f"(an earlier version or other settings): {listed}{more}.",
        ]
    claims = _claims(folder, csvs)
    if claims:
        out += ["", "### Claims checked", *claims]
    out.append("")
    return out


def write_index(out_root) -> Path:
    """Write ``out_root/index.md`` for every study folder present in ``out_root``.

    Returns
    -------
    pathlib.Path
        The index file.
    """
    out_root = Path(out_root)
    lines = [
        "# Reproduced results",
        "",
        "Written by `fsji reproduce`; one section per study folder. File names follow one "
        "scheme: `fig_<chapter>_<number>_<what>.png` and `table_<chapter>_<number>_<what>.csv` "
        "reproduce the dissertation's numbered figures and tables, `fig_<what>.png` have no "
        "dissertation counterpart, other CSV files hold the data behind them. Each study's "
        f"`{CACHE_DIR}/` subfolder holds resumable pieces only (safe to delete).",
        "",
    ]
    for name in STUDIES:
        folder = out_root / name
        if folder.is_dir():
            try:
                lines += _study_section(name, folder)
            except ValueError:  # a study folder of a study not installed here
                continue
    return atomic_write_text(out_root / "index.md", "\n".join(lines) + "\n")

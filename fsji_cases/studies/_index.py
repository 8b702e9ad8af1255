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

import pandas as pd

from fsji_cases.studies import CACHE_DIR, LAST_RUN, STUDIES, load_study

__all__ = ["dissertation_number", "write_index"]

_NUMBER = re.compile(r"^(fig|table)_(\d+)_(\d+)(?:_(\d+))?(?=[_.]|$)")


def dissertation_number(file_name: str) -> str:
    """``"Fig. 6.10"``, ``"Figs. 7.14-7.15"``, ``"Table 7.2"`` or ``""`` from a file name."""
    m = _NUMBER.match(file_name)
    if not m:
        return ""
    kind, chapter, first, last = m.groups()
    word = "Fig." if kind == "fig" else "Table"
    if last:
        return f"{word[:-1]}s. {chapter}.{first}-{chapter}.{last}" if kind == "fig" else ""
    return f"{word} {chapter}.{first}"


def _cell(text) -> str:
    """``text`` safe inside a Markdown table cell (``|`` escaped, one line)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _caption(captions: dict, rel: str) -> str:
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


def _claims(folder: Path, tables: list[Path]) -> list[str]:
    lines = []
    for p in tables:
        try:
            df = pd.read_csv(p)
        except (OSError, ValueError, pd.errors.EmptyDataError):
            continue
        col = "holds" if "holds" in df else "same_sign" if "same_sign" in df else None
        if col is None or df.empty:
            continue
        keys = ("box", "claim", "comparison", "impulse", "metric", "vehicle")
        what = [c for c in keys if c in df]
        ours = next((c for c in ("ours", "ours_pct") if c in df), None)
        held = int(df[col].astype(str).str.lower().eq("true").sum())
        lines.append(f"\n`{p.relative_to(folder).as_posix()}`: {held} of {len(df)} hold\n")
        lines.append(f"| {' / '.join(what)} | ours | {col} |")
        lines.append("|---|---|---|")
        for _, row in df.iterrows():
            desc = _cell(" / ".join(str(row[c]) for c in what))
            val = row[ours] if ours else ""
            if isinstance(val, float):
                val = f"{val:.4g}"
            lines.append(f"| {desc} | {val} | {row[col]} |")
    return lines


def _study_section(name: str, folder: Path) -> list[str]:
    module = load_study(name)
    captions = getattr(module, "CAPTIONS", {})
    files, stale, last = _deliverables(folder)
    figures = [p for p in files if p.suffix == ".png"]
    tables = [p for p in files if p.suffix == ".csv"]
    run = ""
    if last:
        when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(last["finished"]))
        run = f" Last run: {'--quick' if last.get('quick') else 'full'}, finished {when}."
    out = [
        f"## {name}",
        "",
        module.DESCRIPTION,
        "",
        f"Source of the numbers: {getattr(module, 'SOURCE', 'not stated')}.",
        "",
        f"Figures: {len(figures)}, tables: {len(tables)}, in `{folder.name}/`.{run}",
        "",
        "| file | dissertation | what it shows |",
        "|---|---|---|",
    ]
    grouped: dict[str, list[Path]] = {}
    for p in figures + tables:
        rel = p.relative_to(folder)
        key = rel.parts[0] + "/" if len(rel.parts) > 1 else rel.as_posix()
        grouped.setdefault(key, []).append(p)
    for key, paths in grouped.items():
        rel = paths[0].relative_to(folder).as_posix()
        label = f"`{key}` ({len(paths)} files)" if key.endswith("/") else f"`{key}`"
        out.append(f"| {label} | {dissertation_number(key)} | {_caption(captions, rel)} |")
    if stale:
        names = ", ".join(f"`{p.relative_to(folder).as_posix()}`" for p in stale[:5])
        more = f" and {len(stale) - 5} more" if len(stale) > 5 else ""
        out += [
            "",
            f"Not listed: {len(stale)} older files not written by the last run "
            f"(an earlier version or other settings): {names}{more}.",
        ]
    claims = _claims(folder, tables)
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
    from romkit.utils import atomic_write_text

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

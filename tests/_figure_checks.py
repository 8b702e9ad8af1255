"""Checks of what a reader sees in a saved figure, and a recorder of the figures a draw saves.

Shared by the figure tests (``tests/test_figures.py``) and the session fixtures of
``tests/conftest.py`` that draw the cfd and msd figures once for the test run.
"""

import re

import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.text import Text

# ------------------------------------------------------------ what a reader sees

_MATH = re.compile(r"(?<!\\)\$.*?(?<!\\)\$")
_MICRO = re.compile(r"\bus\b(?=\)|/|$| per)")


def _raw_text_defects(fig) -> list[str]:
    bad = []
    for t in fig.findobj(Text):
        s = t.get_text()
        if not s or not t.get_visible():
            continue
        plain = _MATH.sub("", s)
        if "_" in plain:
            bad.append(f"raw underscore in {s!r}")
        if _MICRO.search(plain):
            bad.append(f"'us' for microseconds in {s!r}")
    return list(dict.fromkeys(bad))


def _has_content(ax) -> bool:
    if ax.lines or ax.collections or ax.images or ax.patches or ax.texts or ax.tables:
        return True
    return any(a.get_visible() for a in ax.artists)


def _data_points(ax) -> np.ndarray:
    """Display coordinates of the plotted data points (line vertices, scatter offsets)."""
    pts = []
    for line in ax.lines:
        if not line.get_visible():
            continue
        xy = np.asarray(line.get_xydata(), float)
        if len(xy) == 0:
            continue
        xy = xy[np.isfinite(xy).all(axis=1)]
        if len(xy):
            d = line.get_transform().transform(xy)
            if len(d) > 1 and line.get_linestyle() not in ("None", "", " "):
                # the segments between the vertices are data too: 8 points per segment
                f = np.linspace(0.0, 1.0, 8, endpoint=False)[None, :, None]
                seg = d[:-1, None, :] + f * (d[1:, None, :] - d[:-1, None, :])
                d = np.concatenate([seg.reshape(-1, 2), d[-1:]])
            pts.append(d)
    for coll in ax.collections:
        if isinstance(coll, PolyCollection) or type(coll).__name__.endswith("ContourSet"):
            continue
        off = np.asarray(coll.get_offsets(), float)
        if off.size:
            off = off[np.isfinite(off).all(axis=1)]
            pts.append(coll.get_offset_transform().transform(off))
    return np.concatenate(pts) if pts else np.empty((0, 2))


def _bands(ax):
    """Filled bands (fill_between): their paths in display coordinates."""
    out = []
    for coll in ax.collections:
        if isinstance(coll, PolyCollection) and not type(coll).__name__.endswith("ContourSet"):
            tr = coll.get_transform()
            out += [tr.transform_path(p) for p in coll.get_paths()]
    return out


def legend_defects(fig, dpi=130) -> list[str]:
    fig.set_dpi(dpi)  # the dpi of the saved file: 'best' legend places depend on it
    # the layout of a draw (constrained layout, 'best' legend places) without rasterizing
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    bad = []
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None or not legend.get_visible():
            continue
        box = legend.get_window_extent(renderer)
        axbox = ax.get_window_extent(renderer)
        if not box.overlaps(axbox):
            continue  # outside the axes
        pts = _data_points(ax)
        x, y = pts.T  # Bbox.contains, for all points at once
        inside = (box.xmin <= x) & (x <= box.xmax) & (box.ymin <= y) & (y <= box.ymax)
        n = int(inside.sum())
        if n > max(2, 0.01 * len(pts)):
            bad.append(f"legend of {ax.get_title()!r} covers {n} of {len(pts)} data points")
        probe = np.array(
            [
                [box.x0 + fx * box.width, box.y0 + fy * box.height]
                for fx in np.linspace(0.05, 0.95, 5)
                for fy in np.linspace(0.05, 0.95, 5)
            ]
        )
        covered = np.zeros(len(probe), bool)
        for path in _bands(ax):
            covered |= path.contains_points(probe)
        if covered.sum() >= 2:
            bad.append(f"legend of {ax.get_title()!r} sits on a filled band")
        bars = [p for c in ax.containers if hasattr(c, "patches") for p in c.patches]
        for bar in bars:
            ext = bar.get_window_extent(renderer)
            w = min(box.x1, ext.x1) - max(box.x0, ext.x0)
            h = min(box.y1, ext.y1) - max(box.y0, ext.y0)
            if w > 0 and h > 0 and w * h > 0.02 * box.width * box.height:
                bad.append(f"legend of {ax.get_title()!r} covers a bar")
                break
    return bad


def figure_defects(fig) -> list[str]:
    """Empty axes, raw underscores / 'us' outside math text, legends on the data."""
    bad = []
    for i, ax in enumerate(fig.axes):
        if ax.get_visible() and not _has_content(ax):
            bad.append(f"axes {i} ({ax.get_title()!r}) is empty")
    bad += _raw_text_defects(fig)
    bad += legend_defects(fig)
    return bad


class FigureWatch:
    """Record the tables the draws read and, per saved figure, its texts, legends and defects.

    ``saved`` maps the path of each saved figure to ``{"texts", "tables", "axes", "defects"}``:
    ``tables`` are the CSV files read since the watch began, ``axes`` per axes its legend
    entries and number of contour sets, ``defects`` the list of :func:`figure_defects`.
    """

    def __init__(self):
        self.reads = []
        self.saved = {}

    def install(self, monkeypatch, modules) -> dict:
        """Watch ``pandas.read_csv`` and the ``savefig`` of each figure module in ``modules``."""
        from paper_figures import _style

        real_read = pd.read_csv

        def read_csv(path, *a, **kw):
            self.reads.append(path)
            return real_read(path, *a, **kw)

        def savefig(fig, path, **kw):
            texts = [t.get_text() for t in fig.findobj(Text)]
            axes = []
            for ax in fig.axes:
                legend = ax.get_legend()
                labels = [t.get_text() for t in legend.get_texts()] if legend else []
                contours = [c for c in ax.collections if type(c).__name__.endswith("ContourSet")]
                axes.append({"legend": labels, "n_contours": len(contours)})
            self.saved[path] = {"texts": texts, "tables": list(self.reads), "axes": axes}
            self.saved[path]["defects"] = figure_defects(fig)
            return _style.savefig(fig, path, **kw)

        monkeypatch.setattr(pd, "read_csv", read_csv)
        for module in modules:
            monkeypatch.setattr(module, "savefig", savefig)
        return self.saved

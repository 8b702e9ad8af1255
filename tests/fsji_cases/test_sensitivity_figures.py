"""The sensitivity figures: drawn from their CSVs, numbered, labelled, honest legends."""

import re

import pandas as pd
import pytest
from matplotlib.text import Text

from fsji_cases.studies import sensitivity
from fsji_cases.studies._index import _caption, dissertation_number
from paper_figures import _style
from paper_figures import sensitivity as figs

TINY = sensitivity.SensitivitySettings(
    dt=2e-4,
    t_end=4e-3,
    n_x=12,
    n_phi=8,
    n_sweep=2,
    sweep_dt=5e-4,
    sweep_t_end=3e-3,
    reduced_frequencies=(0.01, 0.1, 1.0),
    n_cycles=2,
    samples_per_cycle=16,
)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    out = tmp_path_factory.mktemp("sensitivity")
    mp = pytest.MonkeyPatch()
    mp.setattr(sensitivity, "settings", lambda quick: TINY)
    mp.setattr(sensitivity, "TABLE_5_6", {"mach": (2.5, 3.5, "uniform")})
    sensitivity.run(out, quick=True)
    mp.undo()
    return out


@pytest.fixture()
def saved(monkeypatch):
    """Per saved figure: its texts, its axes (labels, legend entries, drawn line labels)."""
    out = {}

    def savefig(fig, path, **kw):
        axes = []
        for ax in fig.axes:
            if not ax.axison:
                axes.append({"off": True, "texts": [t.get_text() for t in ax.texts]})
                continue
            lines = {ln.get_label() for ln in ax.lines if not ln.get_label().startswith("_")}
            axes.append(
                {
                    "off": False,
                    "xlabel": ax.get_xlabel(),
                    "ylabel": ax.get_ylabel(),
                    "n_lines": len(ax.lines),
                    "lines": lines,
                }
            )
        legends = [[t.get_text() for t in lg.get_texts()] for lg in fig.legends]
        title = fig._suptitle.get_text() if fig._suptitle else ""
        texts = [t.get_text() for t in fig.findobj(Text)]
        handles = {ln.get_label() for ax in fig.axes for ln in ax.lines}
        out[path.name] = {
            "axes": axes,
            "legends": legends,
            "title": title,
            "texts": texts,
            "labels": handles,
        }
        return _style.savefig(fig, path, **kw)

    monkeypatch.setattr(figs, "savefig", savefig)
    return out


def test_every_figure_is_numbered_labelled_and_says_not_cfd(tables, saved):
    paths = figs.draw(tables)
    assert [p.name for p in paths] == list(figs.FIGURES.values())
    assert set(saved) == set(figs.FIGURES.values())
    unit = re.compile(r"\(([^()]*)\)\s*$")
    for name, info in saved.items():
        assert (tables / name).stat().st_size > 5_000
        number = dissertation_number(name)
        assert number.startswith("Figs. "), name
        assert number in info["title"], (name, info["title"])
        assert "not CFD" in info["title"] and "stand-in for FUN3D" in info["title"]
        for ax in info["axes"]:
            if ax["off"]:
                assert any(t.strip() for t in ax["texts"]), f"{name}: empty axes, no sentence"
                continue
            if "xlabel" in ax and ax["n_lines"]:  # a plot panel (colorbars have no lines)
                assert unit.search(ax["ylabel"]), (name, ax["ylabel"])
        # every legend entry names something drawn
        for legend in info["legends"]:
            assert legend and set(legend) <= info["labels"], (name, legend)
        # the x labels of the bottom row carry units
        xlabels = [ax["xlabel"] for ax in info["axes"] if not ax["off"] and ax.get("xlabel")]
        assert xlabels and all(unit.search(x) for x in xlabels), (name, xlabels)


def test_overlay_figure_draws_every_half_period_and_says_so_when_empty(tables, saved, tmp_path):
    overlay = pd.read_csv(tables / "fig_5_20_21_jet_pulse_overlay.csv")
    path = tmp_path / "overlay.png"
    figs.draw_jet_pulse_overlay(overlay, path)
    info = saved["overlay.png"]
    panels = [ax for ax in info["axes"] if not ax["off"]]
    halves = overlay.groupby(["k", "model", "switch", "cycle"]).ngroups
    assert sum(ax["n_lines"] for ax in panels) == 2 * halves  # CL and Cm panel each
    assert info["legends"] == [
        [
            "with memory: jet on",
            "with memory: jet off x (-1)",
            "quasi-steady: jet on and jet off x (-1)",
        ]
    ]

    figs.draw_jet_pulse_overlay(overlay.iloc[:0], tmp_path / "empty.png")
    empty = saved["empty.png"]
    assert all(ax["off"] for ax in empty["axes"])
    assert any("no complete jet half period" in t for t in empty["texts"])
    assert empty["legends"] == []


def test_sweep_panels_without_data_say_so(tables, saved, tmp_path):
    sweeps = pd.read_csv(tables / "sweeps.csv")
    figs.draw_sweeps(sweeps, tmp_path / "sweeps.png")
    info = saved["sweeps.png"]
    sentences = [t for ax in info["axes"] if ax["off"] for t in ax["texts"]]
    # the fixture ran the Mach sweep only: the other three rows say so, per step, per panel
    assert len(sentences) == 3 * 2 * 2
    assert any("no altitude sweep in this run" in t for t in sentences)


def test_every_file_of_the_study_has_a_caption_for_the_results_index(tables):
    if len(list(tables.glob("fig_*.png"))) < len(figs.FIGURES):  # drawn above unless run alone
        figs.draw(tables)
    files = [p.name for p in tables.iterdir() if p.suffix in (".csv", ".png")]
    assert len(files) == 10 + len(figs.FIGURES)
    missing = [f for f in files if not _caption(sensitivity.CAPTIONS, f)]
    assert not missing, missing
    numbered = [f for f in files if f.startswith(("fig_", "table_"))]
    assert all(dissertation_number(f) for f in numbered), numbered

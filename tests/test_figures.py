"""Every figure is drawn from tables saved beside it, and says so when it has nothing to show.

Small but real runs of the cheap studies (the Kriging demonstration, a tiny
mass-spring-damper run, the stability pipeline on an analytic label, the flat
plate of Table 4.1, the amplification maps, the shipped CFD tables) write their
tables; the figures are then drawn from those tables while ``pandas.read_csv``
and ``savefig`` are watched (each drawer once per module, `drawn`; the msd and cfd figures
once per test run, in the `msd_tiny_figures` and `cfd_study_figures` fixtures of
``conftest.py``).
"""

import warnings

import numpy as np
import pandas as pd
import pytest
from _figure_checks import FigureWatch, figure_defects

from fsji_cases.studies import ji, kriging_demo, stability
from paper_figures import _style
from paper_figures import cfd as cfd_figs
from paper_figures import flight as flight_figs
from paper_figures import ji as ji_figs
from paper_figures import kriging_demo as kriging_figs
from paper_figures import msd as msd_figs
from paper_figures import rom as rom_figs
from paper_figures import sensitivity as sensitivity_figs
from paper_figures import stability as stability_figs


class AnalyticLabel(stability.VehicleStabilityLabel):
    """Unstable only below ~8 % stiffness: the Table 7.4 box (10-100 %) has no unstable sample."""

    def evaluate(self, x):
        xp = [float(v) for v in self.box.to_physical(x)[0]]
        h, _, k = xp
        rec = {"label": int(np.log10(k) < 0.9 - 0.03 * (h - 12.0)), "stop_reason": ""}
        rec.update(dict(zip(stability.NAMES, xp)))
        return rec


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """Tables of three studies, each in its own folder (the layout of `fsji reproduce`)."""
    root = tmp_path_factory.mktemp("reproduce")
    with warnings.catch_warnings():  # expected in the quick design (see its test)
        warnings.filterwarnings("ignore", "Kriging. at theta=.*no two training sites")
        kriging_demo.run(root / "kriging", quick=True)
    stability.run_study(
        root / "stability",
        quick=True,
        label_cls=AnalyticLabel,
        responses=False,
        budgets={"table74": 10, "extended": 16},
    )
    ji.flat_plate_tables(root / "ji", quick=True)
    ji.amplification_tables(root / "ji", quick=True)
    for png in root.rglob("*.png"):  # the figures below are drawn afresh
        png.unlink()
    return root


FIGURE_MODULES = (
    cfd_figs,
    flight_figs,
    ji_figs,
    kriging_figs,
    msd_figs,
    rom_figs,
    sensitivity_figs,
    stability_figs,
)


@pytest.fixture()
def watched(monkeypatch):
    """Record the tables each draw reads and the texts of each figure it saves."""
    return FigureWatch().install(monkeypatch, FIGURE_MODULES)


@pytest.fixture(scope="module")
def drawn(outputs):
    """``drawn(drawer, study)``: the records of ``drawer(outputs / study)``, drawn once.

    A figure is drawn and checked once for the tests of this module that read it.
    """
    records = {}

    def draw(drawer, study):
        if drawer not in records:
            with pytest.MonkeyPatch.context() as mp:
                records[drawer] = FigureWatch().install(mp, FIGURE_MODULES)
                drawer(outputs / study)
        return records[drawer]

    return draw


DRAWERS = {  # each module's draw() (the paper_figures protocol); ji: its flat-plate part
    "kriging": [kriging_figs.draw],
    "stability": [stability_figs.draw],
    "ji": [ji_figs.flat_plate_figures, ji_figs.amplification_figures],
}
#: the modules whose tables come from the slower studies (tiny settings, see `more_outputs`)
MORE_DRAWERS = {
    "flight": [flight_figs.draw],
    "rom": [rom_figs.draw],
    "sensitivity": [sensitivity_figs.draw],
}


def _check_drawn(out, watched):
    """Each figure exists, read tables beside it, and shows no defect."""
    assert watched, f"{out.name}: no figure drawn"
    for path, info in watched.items():
        path = out / path.name if not path.is_absolute() else path
        assert path.exists() and path.stat().st_size > 5_000, path
        assert path.suffix == ".png"
        assert info["tables"], f"{path.name} was drawn without reading a table"
        for table in info["tables"]:
            table = type(path)(table)
            assert table.exists(), table
            assert table.suffix == ".csv"
            assert out in table.parents, f"{path.name} read {table}, which is not beside it"
    # what a reader sees: no empty axes, no raw labels, no legend on the data
    defects = {p.name: info["defects"] for p, info in watched.items() if info["defects"]}
    assert not defects, defects


@pytest.mark.parametrize("study", sorted(DRAWERS))
def test_each_figure_exists_reads_its_tables_and_shows_no_defect(outputs, drawn, study):
    out = outputs / study
    watched = {}
    for draw in DRAWERS[study]:
        watched.update(drawn(draw, study))
    _check_drawn(out, watched)


def test_msd_figures_exist_read_their_tables_and_show_no_defect(msd_tiny_run, msd_tiny_figures):
    """The figures of the tiny msd study run of this test run (``conftest.py``)."""
    _check_drawn(msd_tiny_run[0], msd_tiny_figures[1])


def test_cfd_figures_exist_read_their_tables_and_show_no_defect(cfd_study_figures):
    """The figures of the cfd study (shipped rhoCentralFoam tables), as its run drew them."""
    out, watched = cfd_study_figures
    _check_drawn(out, watched)


def test_empty_box_says_so_on_the_canvas(outputs, drawn):
    """The Table 7.4 box has no unstable sample here: a sentence, no legend of absent dots."""
    watched = drawn(stability_figs.draw, "stability")
    runs = pd.read_csv(outputs / "stability" / "edsd_runs.csv")
    assert (runs[runs.box == "table74"].n_unstable == 0).all()
    assert (runs[runs.box == "extended"].n_unstable > 0).all()
    by_name = {p.name: info["texts"] for p, info in watched.items()}
    for name in ("fig_7_16_boundary_3d_table74.png", "fig_7_17_side_view_table74.png"):
        text = " ".join(by_name[name])
        assert "no boundary" in text.lower(), (name, text)
        assert "filled: unstable" not in text
        samples = pd.read_csv(outputs / "stability" / "samples_table74_baseline.csv")
        if "arma_alpha_margin" in samples:  # what was computed: the samples' margins
            assert "margin to instability" in text
    # EDSD did not iterate there: no figure of an empty history (edsd_runs.csv says so)
    assert "fig_edsd_convergence_table74.png" not in by_name
    assert not (outputs / "stability" / "fig_edsd_convergence_table74.png").exists()
    assert "fig_edsd_convergence_extended.png" in by_name
    extended = " ".join(by_name["fig_7_16_boundary_3d_extended.png"])
    assert "filled: unstable sample" in extended
    assert "No unstable sample" not in extended


def test_msd_axes_carry_units(msd_tiny_figures):
    # the unit responses and the Volterra kernel (unit_response_figure, kernel_figure)
    _, watched = msd_tiny_figures
    names = {"fig_6_11_unit_responses.png", "fig_6_12_volterra_kernel.png"}
    assert names <= {p.name for p in watched}
    texts = " ".join(t for p, info in watched.items() if p.name in names for t in info["texts"])
    assert "(mm/N)" in texts and "t (s)" in texts and "m/N$^2$" in texts
    assert "[s]" not in texts


def test_units_are_written_in_parentheses_everywhere():
    """One unit style, '(s)', in every figure module: no '[s]'-style units in axis labels."""
    import re
    from pathlib import Path

    import paper_figures

    root = Path(paper_figures.__file__).parent
    bracketed = re.compile(r"""set_[xyz]label\(r?f?["'][^"']*\[[^\]"']+\]""")
    offenders = [
        f"{path.name}:{i}: {line.strip()}"
        for path in sorted(root.glob("*.py"))
        for i, line in enumerate(path.read_text().splitlines(), 1)
        if bracketed.search(line)
    ]
    assert not offenders, offenders


def test_svm_legend_entries_only_where_a_boundary_is_drawn(drawn):
    """Fig. 5.1: 'linear SVM boundary' in a legend exactly where its zero contour is drawn."""
    watched = drawn(ji_figs.amplification_figures, "ji")
    assert len(watched) == 2
    n_lines = n_notes = 0
    for info in watched.values():
        for ax in info["axes"]:
            listed = "linear SVM boundary" in ax["legend"]
            assert listed == (ax["n_contours"] > 0), ax
            n_lines += listed
        n_notes += sum(
            "SVM" in t and ("no SVM line" in t or "does not cross" in t) for t in info["texts"]
        )
        assert not any("_deg" in t or "_pct" in t or "_MPa" in t for t in info["texts"])
    assert n_lines > 0  # the quick maps have losses at negative tip deflection: a boundary
    assert n_notes > 0  # and slices without one, which say so


def test_the_checks_catch_what_they_claim():
    """Each check fails on a figure with its defect and passes on the repaired one."""
    plt = _style.use_agg()
    fig, (empty, raw, covered) = plt.subplots(1, 3)
    raw.plot([0, 1], [0, 1])
    raw.set_xlabel("p_inf (us)")
    raw.set_ylabel(r"$p / p_\infty$ ($\mu$s)")  # math text: fine
    x = np.linspace(0, 1, 200)
    covered.plot(x, np.ones_like(x), label="flat line")
    covered.fill_between(x, 0.0, 2.0, alpha=0.3)
    covered.legend(loc="center")
    found = " | ".join(figure_defects(fig))
    assert "axes 0" in found and "is empty" in found
    assert "raw underscore in 'p_inf (us)'" in found and "microseconds" in found
    assert "infty" not in found
    assert "covers" in found and "filled band" in found
    plt.close(fig)
    fig, ax = plt.subplots()
    ax.plot(x, x, label="rising")
    ax.legend(loc="upper left")
    ax.set_xlabel("$x_s$ (mm)")
    assert figure_defects(fig) == []
    plt.close(fig)


FLIGHT_TINY = dict(
    alphas_deg=(0.0, 10.0),
    deflections_pct=(0.0, 5.0),
    sigmas=(0.0, 1.0),
    freqs=(25.0, 40.0),
    sigmas_dyn=(0.0, 1.0),
    t_end=0.3,
    dt=2e-3,
    n_x=24,
    n_phi=12,
    output_every=2,
)


SENSITIVITY_TINY = dict(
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
def more_outputs(tmp_path_factory):
    """Tables of the flight, ROM and sensitivity studies at tiny settings."""
    import warnings

    from fsji_cases.studies import flight, rom, sensitivity
    from fsji_cases.vehicle import FlightLimitWarning

    root = tmp_path_factory.mktemp("more")
    mp = pytest.MonkeyPatch()
    try:
        tiny = flight.FlightSettings(**FLIGHT_TINY)
        mp.setattr(flight, "settings", lambda quick: tiny)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FlightLimitWarning)
            flight.run(root / "flight", quick=True)
        mp.setattr(
            sensitivity,
            "settings",
            lambda quick: sensitivity.SensitivitySettings(**SENSITIVITY_TINY),
        )
        mp.setattr(sensitivity, "TABLE_5_6", {"mach": (2.5, 3.5, "uniform")})
        sensitivity.run(root / "sensitivity", quick=True)
    finally:
        mp.undo()
    small = rom.Settings(sizes=(20, 24), modes=(3, 6), n_x=16, n_phi=8, n_starts=1, select_max_n=20)
    rom.run_steady(root / "rom", small)
    for png in root.rglob("*.png"):
        png.unlink()
    return root


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::romkit.ThetaBoundWarning")  # tiny ROM designs: expected
@pytest.mark.parametrize("study", sorted(MORE_DRAWERS))
def test_no_figure_of_the_slower_studies_has_a_defect(more_outputs, watched, study):
    """The flight, ROM and sensitivity figures (tables of tiny runs; slow: ~1 min)."""
    out = more_outputs / study
    for draw in MORE_DRAWERS[study]:
        draw(out)
    assert watched, study
    defects = {p.name: info["defects"] for p, info in watched.items() if info["defects"]}
    assert not defects, defects

"""Tests of the ``fsji reproduce ji`` study pieces (tables, caching, claims, figures)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fsji_cases.studies import ji


def test_flat_plate_tables_cached_and_figures(tmp_path):
    t = ji.flat_plate_tables(tmp_path, quick=True)
    assert set(t) == {
        "table_4_1_flat_plate_summary",
        "flat_plate_sensitivity",
        "flat_plate_distributions",
        "flat_plate_field",
    }
    sens = t["flat_plate_sensitivity"]
    # the variants change the lateral front but not the stream-wise Eq. 2.20-2.24 values
    for test in (1, 2):
        sub = sens[sens.test == test]
        assert sub["x_s_over_b"].nunique() == 1
        assert sub["R_x10_over_b"].nunique() == len(sub)
    # cached: a second call reads the piece instead of recomputing, and republishes it
    from fsji_cases.studies._resume import PieceStore, PieceWarning

    store = PieceStore(tmp_path, ji.settings(True))
    name = "table_4_1_flat_plate_summary.csv"
    (tmp_path / name).unlink()
    ji.flat_plate_tables(tmp_path, quick=True)
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / name), pd.read_csv(store.path(name)))
    # a hand-edited piece is not trusted: recomputed, with a warning
    df = pd.read_csv(store.path(name))
    x_s = df.loc[0, "x_s_over_b"]
    df.loc[0, "x_s_over_b"] = -1.0
    df.to_csv(store.path(name), index=False)
    with pytest.warns(PieceWarning, match="checksum|truncated"):
        again = ji.flat_plate_tables(tmp_path, quick=True)
    assert again["table_4_1_flat_plate_summary"].loc[0, "x_s_over_b"] == x_s
    assert pd.read_csv(tmp_path / name).loc[0, "x_s_over_b"] == x_s
    from paper_figures import ji as figs

    paths = figs.flat_plate_figures(tmp_path)
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)


def test_amplification_task_and_svm_table():
    rows = ji._amplification_task(("baseline", 20.0, (-5.0, 0.0), (1.0,), 30, 16))
    df = pd.DataFrame(rows)
    assert len(df) == 2
    np.testing.assert_allclose(df.k_normal, 1 + df.ji_normal_N / df.thrust_normal_N)
    assert np.all(df.thrust_normal_N > 0)  # bottom jet exhausts down, pushes up
    fake = pd.DataFrame(
        {
            "vehicle": "v",
            "alpha_deg": [-30.0, -10.0, 10.0, 30.0] * 2,
            "tip_pct": [0.0] * 4 + [5.0] * 4,
            "p0_MPa": 1.0,
            "k_normal": [0.5, 0.7, 1.5, 2.0] * 2,
            "k_moment": 2.0,
            "k_lift": [0.5, 0.7, 1.5, 2.0] * 2,
        }
    )
    svm = ji.svm_table(fake).set_index("quantity")
    assert svm.loc["k_normal", "status"] == "fitted"
    assert svm.loc["k_normal", "coef_alpha_deg"] > 0
    assert svm.loc["k_moment", "status"].startswith("no boundary")


def test_flight_claims_logic():
    def row(kind, combo, acc, alpha, k=np.nan):
        return {
            "input": kind,
            "combo": combo,
            "peak_normal_accel_g": acc,
            "peak_alpha_deg": alpha,
            "final_jet_amp_moment": k,
        }

    summ = pd.DataFrame(
        [
            row("impulse", "EEF", 10.0, 10.0),
            row("impulse", "EJF", 10.2, 10.1, 1.0),
            row("impulse", "EER", 9.0, 9.0),
            row("impulse", "EJR", 9.1, 9.0, 1.0),
            row("step", "EEF", 10.0, 10.0),
            row("step", "EJF", 8.0, 7.0, 0.8),
            row("step", "EER", 9.5, 9.0),
            row("step", "EJR", 7.5, 7.0, 0.8),
        ]
    )
    c = ji.flight_claims(summ)
    assert c["holds"].all()
    summ.loc[summ.combo == "EJF", "peak_normal_accel_g"] = 20.0  # impulse JI now large
    c2 = ji.flight_claims(summ)
    assert not c2[c2.claim.str.startswith("impulse")]["holds"].iloc[0]


@pytest.mark.slow
def test_quick_study_end_to_end(tmp_path):
    from fsji_cases.studies import reproduce

    tables = reproduce("ji", tmp_path, quick=True).tables
    for name in (
        "amplification_baseline",
        "amplification_finned",
        "flight_summary",
        "flight_claims",
    ):
        assert name in tables and len(tables[name]) > 0
    assert (tmp_path / "fig_5_1_amplification_finned.png").exists()
    assert (tmp_path / "fig_4_13_step.png").exists()
    summ = tables["flight_summary"].set_index(["input", "combo"])
    assert np.isnan(summ.loc[("impulse", "EEF"), "mean_jet_amp_normal"])  # ideal jet: no JI
    assert np.isfinite(summ.loc[("impulse", "EJF"), "mean_jet_amp_normal"])

"""A tiny end-to-end run of `fsji reproduce msd` (same code path, few short signals)."""

import shutil

import numpy as np
import pandas as pd
import pytest
from conftest import MSD_TINY, CountingExecutor

from fsji_cases.msd import MSDStudyConfig
from fsji_cases.studies import msd as study

TINY = MSDStudyConfig(**MSD_TINY)


@pytest.fixture(scope="module")
def tiny_run(msd_tiny_run):
    """The session's tiny msd run (``conftest.py``; its figures are checked in test_figures)."""
    return msd_tiny_run


def test_tables_written_and_consistent(tiny_run):
    out, tables, ex = tiny_run
    assert len(ex.submitted) == 3 * len(study.GROUPS)
    for name in (
        "errors",
        "summary",
        "time_histories",
        "steady_state",
        "unit_responses",
        "volterra_kernel",
        "step_variation",
        "integrator_error",
        "table_6_10_system",
    ):
        assert (out / f"{name}.csv").exists(), name
        table = tables[name]
        # nullable integers (summary's Table 6.11 rank, empty for NARX) read back as floats
        table = table.astype({c: float for c in table if str(table[c].dtype) == "Int64"})
        pd.testing.assert_frame_equal(
            pd.read_csv(out / f"{name}.csv"),
            table,
            check_dtype=False,
            check_exact=False,
            rtol=1e-9,
        )
    errors = tables["errors"]
    assert list(errors.columns) == ["case", "A0", "A1", "model", "signal", "error"]
    assert len(errors) == 3 * 8 * TINY.n_test
    assert set(errors["model"]) == set(study.MODELS) | {"NARX"}
    assert np.all(np.isfinite(errors["error"])) and np.all(errors["error"] >= 0)
    # the time-domain models are accurate on the smallest case even on these short records
    small = errors[errors["A0"] == 0.1].groupby("model")["error"].median()
    assert small[["CV", "Vol"]].max() < 1e-3, small
    assert small["NCF"] < 0.2, small
    # the summary is the errors' median and quartiles
    s = tables["summary"].set_index(["case", "model"])
    e = errors.groupby(["case", "model"])["error"]
    np.testing.assert_allclose(s["median"].sort_index(), e.median().sort_index())
    np.testing.assert_allclose(s["q3"].sort_index(), e.quantile(0.75).sort_index())
    # rank: Table 6.11's seven models only; rank_with_narx: all eight
    summ = tables["summary"]
    assert summ.loc[summ.model == "NARX", "rank"].isna().all()
    for _, g in summ.groupby("case"):
        seven = g[g.model.isin(study.MODELS)]
        assert sorted(seven["rank"].astype(int)) == sorted(
            seven["median"].rank(method="min").astype(int)
        )
        assert sorted(g["rank_with_narx"]) == sorted(g["median"].rank(method="min").astype(int))
    # NARX (output feedback, degree 3) is identified from the same training signals as
    # the ED models and beats all four on every case (free run from rest like them)
    med = summ.pivot(index="case", columns="model", values="median")
    assert (med["NARX"] < med[["ED", "EDC", "EDV", "EDVC"]].min(axis=1)).all(), med
    assert (med["NARX"] < 1e-2).all(), med


def test_reference_in_time_histories_matches_simulation(tiny_run):
    _, tables, _ = tiny_run
    th = tables["time_histories"]
    ref = th[(th["case"] == 2) & (th["series"] == "Ref")]["value"].to_numpy()
    force = study.case_signals(TINY, 2, "test", n=1)
    eta = TINY.system.simulate(force[0])[:: TINY.decimation]
    np.testing.assert_allclose(ref, eta, rtol=1e-12, atol=1e-18)
    assert len(ref) == TINY.n_samples


def test_figures_drawn(tiny_run, msd_tiny_figures):
    out, _, _ = tiny_run
    paths, _ = msd_tiny_figures  # figures.draw(out), once for the test run
    pngs = {p.name for p in out.glob("*.png")}
    assert pngs == {p.name for p in paths}
    for stem in (
        "fig_6_10_steady_state",
        "fig_6_12_volterra_kernel",
        "fig_6_14_linearity",
        "fig_6_16_models_case0_A0_0.1",
        "fig_6_26_errors_case2_A0_1",
    ):
        assert f"{stem}.png" in pngs, sorted(pngs)


def test_rerun_resumes_from_cache(tiny_run, tmp_path):
    from fsji_cases.studies._resume import PieceWarning

    shared, tables, _ = tiny_run
    out = tmp_path / "msd"
    shutil.copytree(shared, out)  # the session's run is shared: resume a copy of it
    (cache,) = (out / "cache").glob("pieces-*")
    (cache / "case0_CV.npz").unlink()  # an interrupted run: one piece missing
    # a corrupted piece (bytes changed after it was written) is not reused
    path = cache / "case1_ED+EDC.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    ex = CountingExecutor()
    with pytest.warns(PieceWarning, match="case1_ED"):
        again = study.run(out, executor=ex, config=TINY)
    assert sorted((t.case_index, t.models) for t in ex.submitted) == [
        (0, ("CV",)),
        (1, ("ED", "EDC")),
    ]
    pd.testing.assert_frame_equal(again["errors"], tables["errors"])
    # and now everything is cached
    ex = CountingExecutor()
    study.run(out, executor=ex, config=TINY)
    assert ex.submitted == []


def test_signals_deterministic_and_prefix_stable():
    a = study.case_signals(TINY, 1, "test", n=5)
    b = study.case_signals(TINY, 1, "test", n=2)
    np.testing.assert_array_equal(a[:2], b)
    assert not np.array_equal(a, study.case_signals(TINY, 1, "train", n=5))
    assert not np.array_equal(a, study.case_signals(TINY, 2, "test", n=5))
    with pytest.raises(ValueError, match="`split`"):
        study.case_signals(TINY, 0, "validation")


def test_corrected_models_share_the_uncorrected_fit():
    """EDC from the shared ED fit equals an EffectiveDynamics fitted with the steady model."""
    from romkit.dynamics import EffectiveDynamics

    res = {r.model: r for r in study.run_case_models(study._Task(TINY, 1, ("ED", "EDC")))}
    force = study.case_signals(TINY, 1, "train")
    y = study._reference(TINY, force)
    u = force[:, :: TINY.decimation]
    est = EffectiveDynamics(
        order=1,
        kernel=TINY.ed_kernel,
        tail=TINY.ed_tail,
        ridge=TINY.ridge,
        steady_model=study._SteadyModel(TINY.system),
        dt=TINY.sample_dt,
    )
    est.fit(list(u[:, :, None]), list(y[:, :, None]))
    test_u = study.case_signals(TINY, 1, "test")[:, :: TINY.decimation]
    direct = np.stack([est.predict_frequency(row[:, None])[:, 0] for row in test_u])
    np.testing.assert_allclose(res["EDC"].predictions, direct, rtol=1e-10, atol=1e-15)
    assert not np.allclose(res["ED"].predictions, direct)


def test_high_frequency_ratio():
    cfg = MSDStudyConfig()
    t = np.arange(cfg.n_samples) * cfg.sample_dt
    ref = np.sin(2 * np.pi * 5 * t)[None, :] + 0.1 * np.sin(2 * np.pi * 30 * t)[None, :]
    np.testing.assert_allclose(study.high_frequency_ratio(ref, ref, cfg), 1.0)
    noisy = ref + 0.1 * np.sin(2 * np.pi * 40 * t)
    assert study.high_frequency_ratio(noisy, ref, cfg)[0] == pytest.approx(2.0, rel=1e-6)
    slow = ref + 0.5 * np.sin(2 * np.pi * 10 * t)  # below 4 f: not counted
    np.testing.assert_allclose(study.high_frequency_ratio(slow, ref, cfg), 1.0)

"""The run layer of `fsji reproduce`: piece store, resume after a kill, locks, the command line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import as_from_a_terminal

from fsji_cases.studies import available_studies
from fsji_cases.studies._resume import (
    OutputInUseError,
    PieceStore,
    PieceWarning,
    reused_count,
    study_lock,
)
from fsji_cases.studies._stability_labels import VehicleStabilityLabel

ROOT = Path(__file__).resolve().parents[2]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _wait_for(predicate, timeout=60.0, what="condition"):
    """Poll ``predicate`` (a generous timeout: a guard against hangs, not a speed test)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


# --------------------------------------------------------------------------
# piece store
# --------------------------------------------------------------------------
def test_store_round_trip_and_reuse_count(tmp_path):
    store = PieceStore(tmp_path, {"n": 3})
    df = pd.DataFrame({"a": [1.0, 2.0], "b": ["x", "y"]})
    store.save("t.csv", df)
    store.save("sub/s.json", {"v": [1, 2]})
    store.save("a.npz", {"x": np.arange(4.0)})
    before = reused_count()
    pd.testing.assert_frame_equal(store.load("t.csv"), df)
    assert reused_count() == before  # written through this store: not a reuse
    store = PieceStore(tmp_path, {"n": 3})  # a new run opens its own store
    pd.testing.assert_frame_equal(store.load("t.csv"), df)
    assert store.load("sub/s.json") == {"v": [1, 2]}
    np.testing.assert_array_equal(store.load("a.npz")["x"], np.arange(4.0))
    assert reused_count() - before == 3
    assert store.load("missing.csv") is None
    calls = []
    assert store.get("g.csv", lambda: calls.append(1) or df).equals(df)
    assert store.get("g.csv", lambda: calls.append(1) or df).equals(df)
    assert calls == [1]
    # the folder records its settings, and other settings get another folder
    assert json.loads((store.root / "settings.json").read_text())["settings"] == {"n": 3}
    other = PieceStore(tmp_path, {"n": 4})
    assert other.root != store.root and other.load("t.csv") is None
    assert store.root.parent == tmp_path / "cache"


@pytest.mark.parametrize(
    "damage",
    ["truncate_csv", "empty_csv", "flip_npz_byte", "truncate_npz", "no_record", "bad_record"],
)
def test_damaged_pieces_are_recomputed_with_a_warning(tmp_path, damage):
    store = PieceStore(tmp_path, {"k": 1})
    df = pd.DataFrame({"x": np.arange(50.0)})
    store.save("loo.csv", df)
    store.save("m.npz", {"e": np.linspace(0, 1, 200)})
    name = "loo.csv" if "csv" in damage or "record" in damage else "m.npz"
    path = store.path(name)
    data = path.read_bytes()
    if damage == "truncate_csv":  # cut to 10 lines: a silently shorter table before
        path.write_text("".join(path.read_text().splitlines(keepends=True)[:10]))
    elif damage == "empty_csv":
        path.write_text("")
    elif damage == "flip_npz_byte":
        b = bytearray(data)
        b[len(b) // 2] ^= 0x01
        path.write_bytes(bytes(b))
    elif damage == "truncate_npz":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "no_record":  # killed between the piece and its checksum record
        path.with_name(path.name + ".sha256").unlink()
    elif damage == "bad_record":
        path.with_name(path.name + ".sha256").write_text("not a record")
    with pytest.warns(PieceWarning, match=name.replace(".", r"\.")):
        assert store.load(name) is None
    assert not path.exists()  # never used again
    # the study then recomputes it
    assert len(store.get("loo.csv", lambda: df)) == 50


def test_broken_settings_stamp_is_not_fatal(tmp_path):
    store = PieceStore(tmp_path, {"k": 1})
    store.save("t.csv", pd.DataFrame({"x": [1]}))
    (store.root / "settings.json").write_text("{broken")
    again = PieceStore(tmp_path, {"k": 1})
    assert again.load("t.csv")["x"].tolist() == [1]


def test_pieces_written_by_a_worker_process_are_verified(tmp_path):
    import concurrent.futures as cf

    store = PieceStore(tmp_path, {"k": 2})
    with cf.ProcessPoolExecutor(1) as ex:
        ex.submit(_save_in_worker, store).result()
    assert store.load("w.csv")["x"].tolist() == [7]


def _save_in_worker(store):
    store.save("w.csv", pd.DataFrame({"x": [7]}))


def _square_frame(i):
    _CALLS.append(i)
    return pd.DataFrame({"i": [i], "sq": [i * i]})


_CALLS: list = []


def test_store_map_computes_only_missing_or_damaged_pieces(tmp_path):
    names = [f"p{i}.csv" for i in range(5)]
    _CALLS.clear()
    first = PieceStore(tmp_path, {"n": 5}).map(_square_frame, range(5), names)
    assert _CALLS == [0, 1, 2, 3, 4]
    store = PieceStore(tmp_path, {"n": 5})
    store.path("p1.csv").unlink()
    store.path("p3.csv").write_text("i,sq\n3,0\n")  # altered: checksum mismatch
    _CALLS.clear()
    before = reused_count()
    with pytest.warns(PieceWarning, match="p3.csv"):
        again = store.map(_square_frame, range(5), names)
    assert _CALLS == [1, 3]  # only the missing and the damaged piece ran again
    assert reused_count() - before == 3
    for a, b in zip(first, again, strict=True):
        pd.testing.assert_frame_equal(a, b)
    assert store.valid("p1.csv") and store.valid("p3.csv")


def _parts_task(i):
    return {"a": pd.DataFrame({"x": [i]}), "b": {"y": i}, "scratch": "not saved"}


def test_store_map_parts_encode_decode_and_reread(tmp_path):
    store = PieceStore(tmp_path, {"k": 1})
    names = [{"a": f"a{i}.csv", "b": f"b{i}.json"} for i in range(3)]
    res = store.map(_parts_task, range(3), names)
    assert res[2]["scratch"] == "not saved" and not store.path("scratch").exists()
    again = PieceStore(tmp_path, {"k": 1}).map(_parts_task, range(3), names)
    assert [r["b"]["y"] for r in again] == [0, 1, 2] and "scratch" not in again[0]
    # a piece that decode rejects is recomputed; reread returns the saved piece
    fresh = PieceStore(tmp_path, {"k": 2}).map(
        _square_frame,
        [0.5],
        ["f.csv"],
        encode=lambda df, task: df.round(0),
        reread=True,
    )
    assert fresh[0]["sq"].iloc[0] == 0.0
    rejected = PieceStore(tmp_path, {"k": 2}).map(
        _square_frame, [0.5], ["f.csv"], decode=lambda piece, task: None
    )
    assert rejected[0]["sq"].iloc[0] == 0.25
    with pytest.raises(ValueError, match="one piece name per task"):
        store.map(_square_frame, range(3), ["x.csv"])


# --------------------------------------------------------------------------
# one run per output folder
# --------------------------------------------------------------------------
def test_second_run_into_the_same_folder_is_refused(tmp_path):
    with study_lock(tmp_path):
        with pytest.raises(OutputInUseError, match=f"pid {os.getpid()}"):
            with study_lock(tmp_path):
                pass
    with study_lock(tmp_path):  # released after the first run
        pass


def test_cli_concurrent_run_one_line_error(tmp_path, capsys):
    from fsji_cases.cli import main

    with study_lock(tmp_path / "kriging"):
        rc = main(["reproduce", "kriging", "--quick", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 3
    assert err[-1].startswith("fsji: ") and "in use by another fsji run" in err[-1]


# --------------------------------------------------------------------------
# kill and resume with the serial executor
# --------------------------------------------------------------------------
_SLOW_STUDY = """
import sys, time
import pandas as pd
from fsji_cases.studies._resume import PieceStore

def task(i):
    if i >= 2:  # the first two finish at once, the others wait (the kill comes first)
        time.sleep(float(sys.argv[2]))
    return pd.DataFrame({"i": [i], "sq": [i * i]})

out = sys.argv[1]
store = PieceStore(out, {"n": 6})
names = [f"p{i}.csv" for i in range(6)]
print("todo", [i for i in range(6) if not store.valid(names[i])], flush=True)
store.map(task, range(6), names)
print("done", flush=True)
"""


def test_killed_serial_run_resumes_from_finished_pieces(tmp_path):
    script = tmp_path / "slow.py"
    script.write_text(_SLOW_STUDY)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, str(script), str(out), "600"], env=_env(), stdout=subprocess.PIPE
    )
    try:
        _wait_for(
            lambda: len(list(out.glob("cache/*/p*.csv.sha256"))) >= 2, timeout=300, what="2 pieces"
        )
        proc.kill()  # SIGKILL: no cleanup at all
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
    done = sorted(int(p.name[1]) for p in out.glob("cache/*/p*.csv.sha256"))
    assert done == [0, 1]  # results were saved as each task finished
    rerun = subprocess.run(
        [sys.executable, str(script), str(out), "0"],
        env=_env(),
        capture_output=True,
        text=True,
        check=True,
    )
    todo = json.loads(rerun.stdout.splitlines()[0].split(" ", 1)[1])
    assert todo == [i for i in range(6) if i not in done]
    store = PieceStore(out, {"n": 6})
    assert [int(store.load(f"p{i}.csv")["sq"].iloc[0]) for i in range(6)] == [
        i * i for i in range(6)
    ]


# --------------------------------------------------------------------------
# the command line
# --------------------------------------------------------------------------
def test_cli_version_help_and_unknown_study(capsys):
    from fsji_cases import __version__
    from fsji_cases.cli import main

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and __version__ in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    out = capsys.readouterr().out
    assert "quick / full" in out
    for name in available_studies():
        assert f"  {name} " in out
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "krigin"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "unknown study 'krigin'" in err and all(n in err for n in available_studies())


def test_cli_unwritable_out_is_one_line(tmp_path, capsys):
    from fsji_cases.cli import main

    a_file = tmp_path / "file"
    a_file.write_text("x")
    for out in (a_file, a_file / "sub"):
        assert main(["reproduce", "kriging", "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("fsji: ") and str(out) in err[0]


def test_cli_ctrl_c_is_one_line_and_exit_130(tmp_path, monkeypatch, capsys):
    import fsji_cases.cli as cli
    from fsji_cases.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "reproduce", interrupted)
    assert main(["reproduce", "kriging", "--out", str(tmp_path)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["fsji: interrupted; rerun the same command to resume"]


_SLEEPY_STUDY = """
import os
import time
from pathlib import Path

DESCRIPTION = "sleeps"
FIGURES = "sleepy"


def nap(i):
    Path(os.environ["SLEEPY_MARKS"], str(i)).touch()  # the test waits for these
    time.sleep(0.2)


def run(out_dir, *, quick=False, executor=None):
    from romkit.utils import executor_map

    print("started", flush=True)
    executor_map(nap, range(500), executor)
    return {}


def draw(out_dir):
    return []
"""

_LAUNCH = """
import sys

import fsji_cases.studies as studies
from fsji_cases.cli import main

studies.STUDIES["sleepy"] = "sleepy"
sys.exit(main(["reproduce", "sleepy", "--out", sys.argv[1]] + sys.argv[2:]))
"""


@pytest.mark.parametrize("workers", [[], ["--workers", "2"]])
def test_cli_sigint_prints_one_line_no_traceback(tmp_path, workers):
    (tmp_path / "sleepy.py").write_text(textwrap.dedent(_SLEEPY_STUDY))
    (tmp_path / "launch.py").write_text(textwrap.dedent(_LAUNCH))
    env = _env()
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env["PYTHONPATH"]])
    marks = tmp_path / "marks"
    marks.mkdir()
    env["SLEEPY_MARKS"] = str(marks)
    proc = subprocess.Popen(
        as_from_a_terminal(
            [sys.executable, str(tmp_path / "launch.py"), str(tmp_path / "out"), *workers]
        ),
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip().endswith("sleeps")
        assert proc.stdout.readline().strip() == "started"
        # in the tasks: two have started (a fixed sleep was too short on a loaded machine)
        _wait_for(lambda: len(list(marks.iterdir())) >= 2, timeout=300, what="two tasks")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "fsji: interrupted; rerun the same command to resume"


def test_cli_reports_reuse_figures_and_writes_the_index(tmp_path, capsys):
    from fsji_cases.cli import main

    args = ["reproduce", "kriging", "--quick", "--out", str(tmp_path)]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "kriging: 4 tables, 1 figure in" in first and "reused" not in first
    assert main(args) == 0
    again = capsys.readouterr().out
    assert "kriging: 4 tables, 1 figure (reused 6 cached pieces)" in again
    index = (tmp_path / "index.md").read_text()
    assert "## kriging" in index and "[fig_kriging_demo.png](kriging/fig_kriging_demo.png)" in index
    assert "Last run: --quick" in index and "Not listed" not in index
    # a file of an earlier version (or other settings) is not listed as a result
    old = tmp_path / "kriging" / "kriging_demo.png"
    old.write_bytes(b"old")
    os.utime(old, (1e9, 1e9))
    assert main(args) == 0
    index = (tmp_path / "index.md").read_text()
    assert "Not listed: 1 older files" in index and "[kriging_demo.png]" not in index
    assert "Source of the numbers: analytic stand-in" in index
    assert "cache" not in {p.name for p in (tmp_path / "kriging").glob("*.csv")}


def test_index_numbers_and_claims(tmp_path):
    from fsji_cases.studies._index import dissertation_number, write_index

    assert dissertation_number("fig_6_10_steady_state.png") == "Fig. 6.10"
    assert dissertation_number("fig_7_14_15_responses.png") == "Figs. 7.14-7.15"
    assert dissertation_number("table_7_2_flight_percent.csv") == "Table 7.2"
    assert dissertation_number("fig_kriging_demo.png") == ""
    assert dissertation_number("table_6_4.csv") == "Table 6.4"
    assert dissertation_number("fig_6_4_9_verification.png") == "Figs. 6.4-6.9"
    d = tmp_path / "stability"
    d.mkdir()
    pd.DataFrame(
        {"claim": ["a", "b"], "ours": ["1 of 2", "x"], "holds": [True, False], "box": "t"}
    ).to_csv(d / "claims.csv", index=False)
    (d / "cache").mkdir()
    pd.DataFrame({"x": [1]}).to_csv(d / "cache" / "piece.csv", index=False)
    text = write_index(tmp_path).read_text()
    assert "[claims.csv](stability/claims.csv): 1 of 2 checked hold" in text
    assert "| a / t | 1 of 2 | yes |" in text
    assert "piece.csv" not in text


def test_every_study_follows_the_protocol():
    from fsji_cases.studies import figure_module, load_study, study_info

    for name in available_studies():
        module = load_study(name)
        assert isinstance(module.DESCRIPTION, str) and callable(module.run), name
        assert callable(figure_module(name).draw), name
        assert isinstance(module.SOURCE, str) and module.SOURCE, name
        assert isinstance(module.CAPTIONS, dict) and module.CAPTIONS, name
        quick, full = module.RUN_TIME
        assert isinstance(quick, str) and isinstance(full, str), name
        # what `fsji list` and `--help` read without importing the study
        info = study_info(name)
        assert info == {k: getattr(module, k) for k in ("DESCRIPTION", "SOURCE", "RUN_TIME")}
        for q in (True, False):
            st = module.settings(q)
            with pytest.raises(AttributeError):  # frozen dataclass
                setattr(st, next(iter(st.__dataclass_fields__)), None)


def test_vehicle_factory_refuses_unknown_names():
    from fsji_cases.vehicle import make_vehicle, vehicle_model

    assert make_vehicle("finned").fins and not make_vehicle("baseline").fins
    match = "`vehicle_name` must be one of baseline, finned; got 'fined'"
    with pytest.raises(ValueError, match=match):
        vehicle_model("fined")
    with pytest.raises(ValueError, match="`aero` must be one of 2d, 3d; got '2D'"):
        vehicle_model("baseline", aero="2D")
    veh, modes, aero = vehicle_model("baseline", aero="3d", n_x=12, n_phi=8)
    assert type(aero).__name__ == "AeroModel3D" and aero.pressure_modifier is not None
    assert vehicle_model("baseline", aero="3d", n_x=12, n_phi=8)[2] is aero  # built once
    _, _, aero2 = vehicle_model("finned", n_x=12, n_phi=8, jet_interaction=True)
    assert type(aero2).__name__ == "AeroModel" and aero2.pressure_modifier is not None
    assert vehicle_model("finned", n_x=12, n_phi=8)[2].pressure_modifier is None


def test_progress_in_a_log_ends_each_stage_with_a_line(capsys):
    from fsji_cases.studies._progress import progress_bar

    with progress_bar(3, "demo stage", unit="fit", every=0.0) as bar:
        for _ in range(3):
            bar.update(1)
    err = capsys.readouterr().err.strip().splitlines()  # stderr is not a terminal here
    assert err[-1].startswith("[fsji] demo stage: 3/3 fits in ")
    assert "[fsji] demo stage: 1/3 fits" in err  # intermediate lines, no carriage returns
    assert not any("\r" in line for line in err)
    with progress_bar(0, "nothing to do"):
        pass
    assert capsys.readouterr().err == ""


def test_index_escapes_pipes_in_captions_and_claims(tmp_path):
    from fsji_cases.studies import _index

    assert _index._cell("max |quasi-steady|\n value") == "max \\|quasi-steady\\| value"
    d = tmp_path / "stability"
    d.mkdir()
    pd.DataFrame({"claim": ["|x| small"], "ours": ["1"], "holds": [True]}).to_csv(
        d / "claims.csv", index=False
    )
    text = _index.write_index(tmp_path).read_text()
    row = next(line for line in text.splitlines() if "small" in line)
    assert "\\|x\\| small" in row
    # an unescaped pipe would add table columns
    assert row.replace("\\|", "").count("|") == 4


# --------------------------------------------------------------------------
# damaged simulation records, code-keyed caches, clean, scheduler, --out
# --------------------------------------------------------------------------
class AnalyticStabilityLabel(VehicleStabilityLabel):
    """Unstable below log10(stiffness %) = 0.9 - 0.03 (h - 12); counts its simulations."""

    calls: list = []

    def evaluate(self, x):
        xp = [float(v) for v in self.box.to_physical(x)[0]]
        rec = self.cached(xp)
        if rec is not None:
            return rec
        type(self).calls.append(xp)
        h, _, k = xp
        rec = {"label": int(np.log10(k) < 0.9 - 0.03 * (h - 12.0)), "stop_reason": "", "peak": h}
        rec.update({"altitude_km": h, "mach": xp[1], "stiffness_pct": k})
        return self.store_record(xp, rec)


def _stability(out, executor=None):
    from fsji_cases.studies.stability import run_study

    return run_study(
        out,
        quick=True,
        executor=executor,
        vehicles=("baseline",),
        budgets={"table74": 10},
        label_cls=AnalyticStabilityLabel,
        grid_comparison=False,
        responses=False,
    )


def test_deleted_or_damaged_simulation_record_is_recomputed(tmp_path):
    AnalyticStabilityLabel.calls.clear()
    first = _stability(tmp_path)["samples_table74_baseline"]
    assert len(AnalyticStabilityLabel.calls) == 10 and "diagnostics" not in first
    records = sorted(tmp_path.glob("cache/sims-*/baseline_*.json"))
    assert len(records) == 10
    records[3].unlink()  # deleted
    records[5].write_text(records[5].read_text().replace("0", "1"))  # damaged
    AnalyticStabilityLabel.calls.clear()
    with pytest.warns(PieceWarning, match="recomputing it"):
        again = _stability(tmp_path)["samples_table74_baseline"]
    assert len(AnalyticStabilityLabel.calls) == 2  # exactly the two holes, simulated again
    assert all(p.exists() for p in records)
    pd.testing.assert_frame_equal(again, first)
    AnalyticStabilityLabel.calls.clear()
    _stability(tmp_path)  # and a third run finds nothing to redo
    assert AnalyticStabilityLabel.calls == []


def test_pieces_are_keyed_by_the_code_that_computed_them(tmp_path, monkeypatch):
    from fsji_cases.studies import _resume

    a = PieceStore(tmp_path, {"n": 1})
    a.save("p.csv", pd.DataFrame({"x": [1]}))
    assert PieceStore(tmp_path, {"n": 1}).root == a.root
    monkeypatch.setattr(_resume, "code_digest", lambda: "edited-model")
    b = PieceStore(tmp_path, {"n": 1})
    assert b.root != a.root and b.load("p.csv") is None  # not reused after a code change
    assert json.loads((b.root / "settings.json").read_text())["code"] == "edited-model"


def test_fsji_clean_removes_folders_of_other_settings_and_code(tmp_path, monkeypatch, capsys):
    from fsji_cases.cli import main
    from fsji_cases.studies import _resume

    study = tmp_path / "kriging"
    with _resume.recording_stores(study, "quick"):
        quick = PieceStore(study, {"quick": True})
    with _resume.recording_stores(study, "full"):
        full = PieceStore(study, {"quick": False})
    other = PieceStore(study, {"quick": True, "n": 99})  # settings no current run uses
    monkeypatch.setattr(_resume, "code_digest", lambda: "old-code")
    old = PieceStore(study, {"quick": True})  # written by an earlier version of the code
    monkeypatch.undo()
    for s in (quick, full, other, old):
        s.save("p.csv", pd.DataFrame({"x": range(1000)}))
    assert main(["clean", "kriging", "--out", str(tmp_path), "--dry-run"]) == 0
    assert other.root.exists() and old.root.exists()
    assert main(["clean", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"removed {other.root}" in out and f"removed {old.root}" in out
    assert quick.root.exists() and full.root.exists()
    assert not other.root.exists() and not old.root.exists()


def test_cli_unreachable_scheduler_is_one_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    from fsji_cases.cli import SCHEDULER_TIMEOUT, main

    assert SCHEDULER_TIMEOUT < 10
    args = ["reproduce", "kriging", "--quick", "--out", str(tmp_path)]
    rc = main([*args, "--scheduler", "tcp://127.0.0.1:9"])  # nothing listens on port 9
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert err[0].startswith("fsji: cannot reach the Dask scheduler at --scheduler tcp://")


def test_cli_empty_out_and_plan_without_a_study(tmp_path, capsys, monkeypatch):
    from fsji_cases.cli import main

    with pytest.raises(SystemExit) as e:
        main(["reproduce", "kriging", "--out", ""])
    assert e.value.code == 2 and "--out: must be a folder name" in capsys.readouterr().err
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce"]) == 0  # prints the plan, runs nothing
    out = capsys.readouterr().out
    assert "Nothing was run" in out and "total" in out
    assert all(f"  {name} " in out for name in available_studies())
    assert not (tmp_path / "results").exists()


@pytest.mark.slow
def test_cluster_workers_without_the_parents_disk_give_identical_results(tmp_path):
    """Workers of a LocalCluster run in other folders; the output folder is relative."""
    distributed = pytest.importorskip("distributed")
    from fsji_cases.studies import reproduce

    parent, elsewhere = tmp_path / "parent", tmp_path / "worker"
    parent.mkdir()
    elsewhere.mkdir()
    cwd = os.getcwd()
    os.chdir(parent)
    try:
        from threadpoolctl import threadpool_limits

        serial = _stability(Path("serial"))
        with threadpool_limits(limits=1):  # as the Dask workers (one BLAS thread): same sums
            ref = reproduce("kriging", Path("serial_k"), quick=True)
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as lc:
            with distributed.Client(lc) as client:
                client.run(os.chdir, str(elsewhere))  # a relative path means another disk
                ex = client.get_executor()
                AnalyticStabilityLabel.calls.clear()
                dist = _stability(Path("dist"), ex)
                rep = reproduce("kriging", Path("dist_k"), quick=True, executor=ex)
    finally:
        os.chdir(cwd)
    assert list(elsewhere.rglob("*")) == []  # no worker wrote a piece
    for name, df in serial.items():
        pd.testing.assert_frame_equal(dist[name], df, check_exact=True)
    for name, df in ref.tables.items():
        pd.testing.assert_frame_equal(rep.tables[name], df, check_exact=True)
    assert len(list((parent / "dist").glob("cache/sims-*/baseline_*.json"))) == 10

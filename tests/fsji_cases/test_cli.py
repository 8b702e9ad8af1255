"""The command line: `fsji list` and the argument checks of `fsji reproduce`."""

import pytest

from fsji_cases.cli import main
from fsji_cases.studies import STUDIES


def test_cli_lists_every_study(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    missing = [name for name in STUDIES if name not in out]
    assert not missing, f"fsji list does not show {missing}:\n{out}"


def test_cli_rejects_unknown_study(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["reproduce", "no-such-study", "--out", str(tmp_path)])
    assert "unknown study" in capsys.readouterr().err.lower()


def test_cli_rejects_bad_workers(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["reproduce", "kriging", "--workers", "0", "--out", str(tmp_path)])
    assert "--workers" in capsys.readouterr().err


def test_plan_says_one_convention_and_which_studies_are_not_measured(monkeypatch, capsys):
    import fsji_cases.cli as cli
    import fsji_cases.studies as studies
    from fsji_cases.cli import main

    note = "serial on one core, fresh output folder, mean load 0.5 on 2 cores"
    measured = {"conditions": f"quick: {note}; full: {note}", "notes": {}}
    measured["notes"] = {"quick": f"quick: {note}", "full": f"full: {note}"}
    measured["quick"] = {name: 20.0 for name in studies.available_studies()}
    measured["full"] = {"kriging": 30.0, "msd": 60.0}
    monkeypatch.setattr(studies, "run_times", lambda: measured)
    monkeypatch.setattr(cli, "run_times", lambda: measured)  # bound at import
    assert main(["reproduce"]) == 0
    out = capsys.readouterr().out
    assert out.count(f"(measured {note})") == 1  # the convention said once
    others = [n for n in studies.available_studies() if n not in ("kriging", "msd")]
    assert f"1.5 min + {', '.join(others)}" in out  # the total says what it leaves out
    for name in others:
        assert f"{name} full: not measured" in out
    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    out = capsys.readouterr().out
    assert out.count(f"(measured {note})") == 1
    assert f"{len(measured['quick']) * 20 / 60:.1f} min" in out  # the quick total

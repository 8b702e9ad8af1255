import subprocess
import sys

import pytest

import romkit

ROMKIT_MODULES = [
    "romkit",
    "romkit.utils",
    "romkit.validation",
    "romkit.sampling",
    "romkit.dynamics",
    "romkit.stability",
]


def test_romkit_never_imports_fsji_cases():
    code = (
        "import importlib, sys\n"
        f"for m in {ROMKIT_MODULES!r}:\n"
        "    importlib.import_module(m)\n"
        "import romkit\n"
        "for name in romkit.__all__:\n"
        "    getattr(romkit, name)\n"
        "heavy = ('fsji_cases', 'paper_figures', 'matplotlib')\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in heavy)\n"
        "assert not bad, bad\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_public_names_resolve():
    for name in romkit.__all__:
        assert getattr(romkit, name) is not None


def test_unknown_attribute_raises():
    with pytest.raises(AttributeError, match="no_such_name"):
        romkit.no_such_name  # noqa: B018


def test_cli_lists_studies(capsys):
    from fsji_cases.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "kriging" in out or out.strip(), "fsji list printed nothing"


def test_cli_rejects_unknown_study(capsys):
    from fsji_cases.cli import main

    with pytest.raises(SystemExit):
        main(["reproduce", "no-such-study", "--out", "/tmp/unused"])
    assert "unknown study" in capsys.readouterr().err.lower()


def test_cli_rejects_bad_workers(capsys, tmp_path):
    from fsji_cases.cli import main
    from fsji_cases.studies import available_studies

    studies = available_studies()
    if not studies:
        pytest.skip("no study installed yet")
    with pytest.raises(SystemExit):
        main(["reproduce", studies[0], "--workers", "0", "--out", str(tmp_path)])
    assert "--workers" in capsys.readouterr().err

"""The public surface of romkit: static ``__all__``, no stray names, light import."""

import ast
import importlib
import inspect
import json
import subprocess
import sys
from pathlib import Path

import pytest

import romkit

ROOT = Path(romkit.__file__).parent

PACKAGES = ["romkit", "romkit.datasets", "romkit.dynamics", "romkit.stability"]


def _literal(path: Path, name: str):
    """The value of the module-level assignment ``name = <literal>`` (IDEs read it statically)."""
    tree = ast.parse(path.read_text())
    values = [
        node.value
        for node in tree.body
        if isinstance(node, ast.Assign)
        and any(getattr(t, "id", None) == name for t in node.targets)
    ]
    assert len(values) == 1, f"{path}: {name} assigned {len(values)} times"
    return ast.literal_eval(values[0])


def test_top_level_names_come_from_one_table():
    """``__all__`` and the lazy loading derive from the one literal name -> module table."""
    table = _literal(ROOT / "__init__.py", "_PUBLIC")
    assert romkit.__all__ == list(table) == sorted(table)
    for name, module in table.items():
        obj = getattr(romkit, name)
        home = obj.__name__ if inspect.ismodule(obj) else obj.__module__
        # defined in (or, for re-exports, importable from) the module the table names
        assert home == module or getattr(importlib.import_module(module), name) is obj


def test_type_checking_imports_match_the_table():
    """The ``TYPE_CHECKING`` imports (for type checkers) name exactly the public names."""
    tree = ast.parse((ROOT / "__init__.py").read_text())
    block = next(
        n for n in tree.body if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test)
    )
    imported = {
        a.asname or a.name for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names
    }
    assert imported == set(romkit.__all__)


@pytest.mark.parametrize("package", PACKAGES[1:])
def test_all_is_a_static_literal(package):
    """IDEs and type checkers read ``__all__`` without running the package."""
    path = ROOT.joinpath(*package.split(".")[1:], "__init__.py")
    names = _literal(path, "__all__")
    assert names == importlib.import_module(package).__all__
    assert len(set(names)) == len(names)


def test_warnings_and_errors_live_in_one_module():
    from romkit import exceptions

    for name in exceptions.__all__:
        cls = getattr(exceptions, name)
        assert issubclass(cls, Warning | Exception)
    assert romkit.dynamics.IdentifiabilityWarning is exceptions.IdentifiabilityWarning
    assert romkit.stability.EDSDCheckpointError is exceptions.EDSDCheckpointError
    assert romkit.ThetaBoundWarning is exceptions.ThetaBoundWarning
    assert romkit.ModelVersionWarning is exceptions.ModelVersionWarning
    found = set()
    for path in ROOT.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.ClassDef)
                and not node.name.startswith("_")
                and any(
                    ast.unparse(b).endswith(("Warning", "Error", "Exception")) for b in node.bases
                )
            ):
                found.add((path.relative_to(ROOT).as_posix(), node.name))
    # the model-file classes are still defined beside the loader (re-exported here)
    elsewhere = {(p, n) for p, n in found if p != "exceptions.py" and p != "_persistence.py"}
    assert not elsewhere, elsewhere
    assert {n for p, n in found if p == "exceptions.py"} <= set(exceptions.__all__)


@pytest.mark.parametrize("package", PACKAGES)
def test_no_stray_public_names(package):
    mod = importlib.import_module(package)
    for name in mod.__all__:
        getattr(mod, name)  # load the lazy ones too
    public = {n for n in dir(mod) if not n.startswith("_")}
    submodules = {n for n in public if inspect.ismodule(getattr(mod, n))}
    stray = (
        public
        - set(mod.__all__)
        - {n for n in submodules if getattr(mod, n).__name__.startswith(package + ".")}
    )
    assert not stray, f"{package} exposes {sorted(stray)} outside __all__"
    for bad in ("annotations", "importlib", "typing", "TYPE_CHECKING"):
        assert bad not in dir(mod)


@pytest.mark.parametrize("package", PACKAGES)
def test_public_objects_are_defined_in_romkit(package):
    mod = importlib.import_module(package)
    for name in mod.__all__:
        obj = getattr(mod, name)
        home = obj.__name__ if inspect.ismodule(obj) else getattr(obj, "__module__", "")
        assert home.startswith("romkit"), (package, name, home)


#: checks that need a new interpreter, run in this order in one (`fresh_interpreter`)
FRESH_STAGES = {
    "import_is_light": (
        "import sys, romkit\n"
        "heavy = ('sklearn', 'pandas', 'statsmodels', 'pydmd', 'matplotlib', 'fsji_cases')\n"
        "loaded = sorted(m for m in heavy if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    ),
    "warning_classes": (
        "import warnings\n"
        "from romkit import IllConditionedWarning, ThetaBoundWarning\n"
        "import romkit._gp as gp, romkit._kriging as k\n"
        "assert ThetaBoundWarning is gp.ThetaBoundWarning is k.ThetaBoundWarning\n"
        "assert IllConditionedWarning is gp.IllConditionedWarning\n"
        "assert issubclass(ThetaBoundWarning, UserWarning)\n"
        "assert issubclass(IllConditionedWarning, RuntimeWarning)\n"
        "warnings.simplefilter('ignore', romkit.ThetaBoundWarning)\n"
    ),
    "lazy_names_resolve": (
        "assert 'Kriging' not in vars(romkit)\n"
        "assert romkit.Kriging.__name__ == 'Kriging'\n"
        "assert romkit.dynamics.__name__ == 'romkit.dynamics'\n"
        "assert 'Kriging' in vars(romkit)\n"  # cached after the first access
    ),
    "never_imports_fsji_cases": None,  # set below ROMKIT_MODULES
}
_FRESH_RUNNER = (
    "import json, sys, traceback\n"
    "namespace, failed = {}, {}\n"
    "for stage, code in json.loads(sys.argv[1]).items():\n"
    "    try:\n"
    "        exec(code, namespace)\n"
    "    except Exception:\n"
    "        failed[stage] = traceback.format_exc()\n"
    "print(json.dumps(failed))\n"
)


@pytest.fixture(scope="module")
def fresh_interpreter():
    """``FRESH_STAGES`` run in order in one new interpreter: failed stage -> traceback."""
    proc = subprocess.run(
        [sys.executable, "-c", _FRESH_RUNNER, json.dumps(FRESH_STAGES)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.splitlines()[-1])


def test_import_is_light_and_lazy_names_resolve(fresh_interpreter):
    for stage in ("import_is_light", "lazy_names_resolve"):
        assert stage not in fresh_interpreter, fresh_interpreter[stage]


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'annotations'"):
        romkit.annotations  # noqa: B018


def test_warning_classes_are_public_and_lazy(fresh_interpreter):
    """Users filter these by class; they must not need the private ``romkit._gp``."""
    # import_is_light: sklearn is not loaded by ``import romkit``
    for stage in ("import_is_light", "warning_classes"):
        assert stage not in fresh_interpreter, fresh_interpreter[stage]


def test_filtering_the_public_warning_silences_the_fit():
    import warnings

    import numpy as np

    X = np.linspace(0, 1, 8)[:, None]
    y = np.sin(3 * X[:, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", romkit.ThetaBoundWarning)
        romkit.Kriging(theta_bounds=(5.0, 100.0)).fit(X, y)  # theta ends on the lower bound
    with pytest.warns(romkit.ThetaBoundWarning):
        romkit.Kriging(theta_bounds=(5.0, 100.0)).fit(X, y)


ROMKIT_MODULES = [
    "romkit",
    "romkit.utils",
    "romkit.validation",
    "romkit.sampling",
    "romkit.dynamics",
    "romkit.stability",
]


FRESH_STAGES["never_imports_fsji_cases"] = (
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


def test_romkit_never_imports_fsji_cases(fresh_interpreter):
    assert "never_imports_fsji_cases" not in fresh_interpreter, fresh_interpreter[
        "never_imports_fsji_cases"
    ]


def test_public_names_resolve_to_what_they_name():
    for name, module in romkit._PUBLIC.items():
        value = getattr(romkit, name)
        if module == f"romkit.{name}":
            assert value is importlib.import_module(module), name
        else:
            assert value is getattr(importlib.import_module(module), name), name


def test_unknown_attribute_raises():
    with pytest.raises(AttributeError, match="no_such_name"):
        romkit.no_such_name  # noqa: B018

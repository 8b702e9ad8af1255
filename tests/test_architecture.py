"""Import structure of fsji_cases: module-level imports, no import cycles, a light CLI.

Internal imports (of ``fsji_cases`` or ``romkit``) sit at module level unless an import
is heavy and needed on one path only; the few that stay inside a function are listed in
``LAZY`` with the reason, and each carries a ``# lazy: ...`` comment on its line or on
the line above. ``PENDING`` lists the function-level imports of modules another change
is editing; they move to module level when it lands (the list only shrinks).
"""

import ast
import functools
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

import fsji_cases

ROOT = Path(fsji_cases.__file__).parent
INTERNAL = ("fsji_cases", "romkit")

#: Function-level internal imports kept on purpose: "file:function" -> reason.
LAZY = {
    # `fsji list` and `fsji --version` import neither numpy nor pandas
    "cli.py:_make_executor": "romkit.utils imports numpy",
    "cli.py:_clean": "the resume machinery imports pandas",
    "cli.py:_reproduce": "the results index and romkit.utils import pandas and numpy",
    "studies/__init__.py:reproduce": "the CLI imports this package for `fsji list`",
}

#: Function-level internal imports in modules another change is editing:
#: "file:function" -> count. Each moves to module level once that change is merged.
PENDING: dict[str, int] = {}


def _sources():
    for path in sorted(ROOT.rglob("*.py")):
        yield path.relative_to(ROOT).as_posix(), path


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _module_name(rel: str) -> str:
    parts = ["fsji_cases", *Path(rel).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_internal(node) -> bool:
    if isinstance(node, ast.ImportFrom):
        return bool(node.level) or node.module.split(".")[0] in INTERNAL
    return any(a.name.split(".")[0] in INTERNAL for a in node.names)


def _imports(tree):
    """``(node, qualified function name or "")`` of every import; "" at module level.

    Imports in a class body (outside a method) count as module level.
    """
    out = []

    def visit(node, func, scope):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                name = f"{scope}.{child.name}" if scope else child.name
                visit(child, name, name)
            elif isinstance(child, ast.ClassDef):
                visit(child, func, f"{scope}.{child.name}" if scope else child.name)
            elif isinstance(child, ast.Import | ast.ImportFrom):
                out.append((child, func))
            else:
                visit(child, func, scope)

    visit(tree, "", "")
    return out


def _function_level():
    """``Counter`` of "file:function" -> function-level internal imports, and their lines."""
    counts, where = Counter(), {}
    for rel, path in _sources():
        for node, func in _imports(_tree(path)):
            if func and _is_internal(node):
                key = f"{rel}:{func}"
                counts[key] += 1
                where.setdefault(key, []).append(node.lineno)
    return counts, where


def test_function_level_internal_imports_are_the_listed_ones():
    counts, where = _function_level()
    lazy = {k: n for k, n in counts.items() if k in LAZY}
    unlisted = {k: where[k] for k in counts if k not in LAZY and k not in PENDING}
    assert not unlisted, (
        f"internal imports inside functions (move them to module level, or say in LAZY "
        f"why one must stay lazy): {unlisted}"
    )
    over = {k: (counts[k], n) for k, n in PENDING.items() if counts[k] > n}
    assert not over, f"more function-level imports than listed in PENDING: {over}"
    stale = sorted(k for k in (*LAZY, *PENDING) if k not in counts)
    assert not stale, f"listed but gone (remove from the list): {stale}"
    assert sum(counts.values()) <= sum(PENDING.values()) + sum(lazy.values())


def test_every_lazy_import_says_why():
    counts, where = _function_level()
    for key in LAZY:
        rel = key.split(":")[0]
        lines = (ROOT / rel).read_text().splitlines()
        for lineno in where.get(key, []):
            near = lines[lineno - 1] + lines[lineno - 2]
            for back in range(3, 5):  # the comment may head a block of lazy imports
                near += lines[lineno - back]
            assert "# lazy:" in near, f"{rel}:{lineno}: a lazy import without `# lazy: why`"


def _resolve(module: str, name: str, modules: set, lazy_tables: dict) -> str:
    if f"{module}.{name}" in modules:
        return f"{module}.{name}"
    target = lazy_tables.get(module, {}).get(name)
    if target:
        return target if target.startswith("fsji_cases") else f"{module}.{target}"
    return module


def _lazy_tables(paths: dict) -> dict:
    """The ``_NAMES`` tables of packages that re-export names lazily (``__getattr__``)."""
    tables = {}
    for module, path in paths.items():
        for node in _tree(path).body:
            if isinstance(node, ast.Assign) and any(
                getattr(t, "id", None) == "_NAMES" for t in node.targets
            ):
                tables[module] = ast.literal_eval(node.value)
    return tables


def _module_graph():
    """Module-level imports between fsji_cases modules (a package's own submodules aside)."""
    paths = {_module_name(rel): path for rel, path in _sources()}
    modules, tables = set(paths), _lazy_tables(paths)
    graph = {m: set() for m in modules}
    for module, path in paths.items():
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        for node, func in _imports(_tree(path)):
            if func or not _is_internal(node):
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*parts, base] if base else parts)
                targets = [_resolve(base, a.name, modules, tables) for a in node.names]
            for target in targets:
                if target not in modules:
                    continue
                # importing a.b.c runs the packages a.b (and a) first
                parts = target.split(".")
                chain = [".".join(parts[:i]) for i in range(2, len(parts) + 1)]
                own = {".".join(module.split(".")[:i]) for i in range(1, module.count(".") + 2)}
                graph[module].update(t for t in chain if t in modules and t not in own)
    return graph


def _cycles(graph) -> list[list[str]]:
    index, low, stack, on, found = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return found


def test_fsji_cases_modules_import_each_other_without_a_circle():
    graph = _module_graph()
    assert graph["fsji_cases.cfd._database"] >= {"fsji_cases.cfd._jetswitch"}
    assert "fsji_cases.vehicle.aero" in graph["fsji_cases.vehicle.flight_schedules"]
    assert _cycles(graph) == []


def test_the_cycle_check_sees_a_circle():
    graph = _module_graph()
    graph["fsji_cases.vehicle.aero"].add("fsji_cases.vehicle.flight_schedules")
    assert ["fsji_cases.vehicle.aero", "fsji_cases.vehicle.flight_schedules"] in _cycles(graph)


@pytest.mark.parametrize("module", ["fsji_cases.cli", "fsji_cases.studies", "fsji_cases.errors"])
def test_the_command_line_imports_light(module):
    """``fsji list`` and ``fsji --version`` import no numerical library."""
    heavy = ("numpy", "pandas", "scipy", "sklearn", "matplotlib", "romkit")
    code = (
        f"import sys, {module}\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {heavy!r})\n"
        "assert not bad, bad\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr

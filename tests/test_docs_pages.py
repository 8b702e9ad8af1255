"""The pages the documentation build generates, and its docstring hooks (no Sphinx needed).

The site itself is built with ``-W`` by ``.ci/run`` after the tests (docs extra).
"""

import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
build_pages = pytest.importorskip("build_pages")

SOURCE = """# Reproduction

Intro line.

## Summary

| study | command |
|---|---|
| msd | `fsji reproduce msd` |

## Sec. 6.3: nonlinear mass-spring-damper (`fsji reproduce msd`)

Text of msd.

### Choices

More.

## Co-Kriging and the multi-fidelity field surrogate

Rows.
"""


def test_reproduction_is_cut_into_one_page_per_section(tmp_path):
    src = tmp_path / "reproduction.md"
    src.write_text(SOURCE)
    out = tmp_path / "pages"
    (out).mkdir()
    (out / "gone.md").write_text("a page of a section that no longer exists")
    build_pages.split_reproduction(src, out)
    assert sorted(p.name for p in out.glob("*.md")) == [
        "co-kriging-and.md",
        "index.md",
        "msd.md",
    ]
    msd = (out / "msd.md").read_text()
    assert msd.startswith("# Sec. 6.3: nonlinear mass-spring-damper")
    assert "\n## Choices\n" in msd and "### Choices" not in msd  # headings move up one level
    index = (out / "index.md").read_text()
    assert "Intro line." in index and "`fsji reproduce msd`" in index
    assert "{toctree}" in index and "\nmsd\n" in index and "co-kriging-and" in index
    assert "# Reproduction\n" not in index.split("\n", 1)[1]  # the source's title is replaced
    # unchanged text leaves the files alone (no rebuild of unchanged pages)
    mtime = (out / "msd.md").stat().st_mtime_ns
    build_pages.split_reproduction(src, out)
    assert (out / "msd.md").stat().st_mtime_ns == mtime


def test_api_pages_list_the_public_callables_of_each_module(tmp_path):
    build_pages.write_api_pages(
        tmp_path, {"romkit.validation": "Validation.", "romkit.not_landed_yet": "Skipped."}
    )
    assert sorted(p.name for p in tmp_path.glob("*.rst")) == ["index.rst", "romkit.validation.rst"]
    page = (tmp_path / "romkit.validation.rst").read_text()
    import romkit.validation

    for name in romkit.validation.__all__:
        assert f"   {name}\n" in page
    assert ".. autosummary::" in page and ":toctree: generated/" in page


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("shape (n, n_components_)", r"shape (n, n_components\_)"),
        ("``n_components_`` stays literal", "``n_components_`` stays literal"),
        ("where |alpha| > 60", r"where \|alpha\| > 60"),
        ("see :attr:`basis_` and ``|x|``", "see :attr:`basis_` and ``|x|``"),
        ("snake_case words stay", "snake_case words stay"),
    ],
)
def test_plain_text_docstrings_are_escaped_outside_literals(line, expected):
    lines = [line]
    build_pages.plain_text_docstrings(None, "class", "X", None, {}, lines)
    assert lines == [expected]


def test_wrapped_signature_terms_of_module_docstrings_are_joined():
    lines = ["Classes", "-------", "Model(a=1,", "      b=2)", "    What it does."]
    build_pages.plain_text_docstrings(None, "module", "m", None, {}, lines)
    assert lines == ["Classes", "-------", "Model(a=1, b=2)", "    What it does."]


def test_members_inherited_from_scikit_learn_are_skipped_except_score():
    from romkit import Kriging

    skip = build_pages.skip_foreign_members
    assert skip(None, "class", "score", Kriging.score, False, {}) is None
    assert skip(None, "class", "get_params", Kriging.get_params, False, {}) is True
    assert skip(None, "class", "set_score_request", Kriging.set_score_request, False, {}) is True
    assert skip(None, "class", "fit", Kriging.fit, False, {}) is None


def _conf_settings() -> dict:
    """The plain-literal assignments of ``docs/conf.py`` (read without running it)."""
    import ast

    tree = ast.parse((DOCS / "conf.py").read_text())
    settings = {}
    for node in tree.body:
        if isinstance(node, ast.Assign | ast.AnnAssign):
            target = node.targets[0] if isinstance(node, ast.Assign) else node.target
            if isinstance(target, ast.Name) and node.value is not None:
                try:
                    settings[target.id] = ast.literal_eval(node.value)
                except ValueError:
                    pass
    return settings


def test_class_pages_show_inherited_members(tmp_path):
    """A one-page Sphinx build with the site's templates, autodoc options and hooks.

    ``score`` and ``rmse`` of ``SignalModel`` appear on the ``EffectiveDynamics``
    page, scikit-learn's ``score`` on the ``Kriging`` page, its plumbing nowhere.
    """
    sphinx_app = pytest.importorskip("sphinx.application")
    pytest.importorskip("numpydoc")
    settings = _conf_settings()
    (tmp_path / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        "from build_pages import plain_text_docstrings, skip_foreign_members\n"
        "extensions = ['sphinx.ext.autodoc', 'sphinx.ext.autosummary', 'numpydoc']\n"
        f"templates_path = [{str(DOCS / '_templates')!r}]\n"
        "autosummary_generate = True\n"
        f"autodoc_default_options = {settings['autodoc_default_options']!r}\n"
        f"autodoc_typehints = {settings['autodoc_typehints']!r}\n"
        f"numpydoc_show_class_members = {settings['numpydoc_show_class_members']!r}\n"
        "numpydoc_class_members_toctree = False\n"
        "def setup(app):\n"
        "    app.connect('autodoc-skip-member', skip_foreign_members)\n"
        "    app.connect('autodoc-process-docstring', plain_text_docstrings, priority=900)\n"
    )
    (tmp_path / "index.rst").write_text(
        "API\n===\n\n.. autosummary::\n   :toctree: generated/\n\n"
        "   romkit.dynamics.EffectiveDynamics\n   romkit.Kriging\n"
    )
    import io

    out, warnings = tmp_path / "_build", io.StringIO()
    app = sphinx_app.Sphinx(
        str(tmp_path),
        str(tmp_path),
        str(out),
        str(out / ".doctrees"),
        "html",
        status=None,
        warning=warnings,
        freshenv=True,
    )
    app.build()
    assert warnings.getvalue() == ""  # the site builds with -W

    def members(page: str, cls: str) -> set[str]:
        import re

        html = (out / "generated" / page).read_text(encoding="utf-8")
        return set(re.findall(rf'id="{re.escape(cls)}\.(\w+)"', html))

    dyn = members("romkit.dynamics.EffectiveDynamics.html", "romkit.dynamics.EffectiveDynamics")
    assert {"fit", "predict", "score", "rmse"} <= dyn
    krig = members("romkit.Kriging.html", "romkit.Kriging")
    assert {"fit", "predict", "score"} <= krig
    for plumbing in ("get_params", "set_params", "set_score_request", "get_metadata_routing"):
        assert plumbing not in dyn | krig


def test_each_study_gets_the_reproduction_section_that_names_it():
    quick_figures = pytest.importorskip("quick_figures")
    text = (
        "## Summary\n`fsji reproduce msd`, `fsji reproduce ji`\n"
        "## Dynamics models\nsee `fsji reproduce msd`\n"
        "## Sec. 6.3: mass-spring-damper (`fsji reproduce msd`)\nText.\n"
        "## Jet interaction\n`fsji reproduce ji` and `fsji reproduce ji --quick`\n"
        "## Vehicle\n`fsji reproduce ji`\n"
    )
    pages = quick_figures.study_sections(text, ["msd", "ji", "rom"])
    assert pages == {  # the heading wins, else the most mentions; never the Summary
        "msd": "Sec. 6.3: mass-spring-damper (`fsji reproduce msd`)",
        "ji": "Jet interaction",
    }


def test_quick_run_caption_lists_what_differs_from_the_full_run():
    from dataclasses import dataclass

    quick_figures = pytest.importorskip("quick_figures")

    @dataclass(frozen=True)
    class Inner:
        t_end: float = 0.5
        n: int = 2

    @dataclass(frozen=True)
    class Settings:
        quick: bool = True
        sizes: tuple = (20, 40)
        alphas: tuple = tuple(float(a) for a in range(0, 65, 5))
        same: int = 3
        sim: Inner = Inner()

    full = Settings(False, (20, 40, 80), tuple(range(0, 61)), 3, Inner(2.5, 2))
    assert quick_figures.settings_difference(Settings(), full) == [
        "`sizes`: (20, 40) (full: (20, 40, 80))",
        "`alphas`: 13 values from 0 to 60 (full: 61 values from 0 to 60)",
        "`sim.t_end`: 0.5 (full: 2.5)",
    ]


def test_split_pages_end_with_the_quick_run_section(tmp_path):
    src = tmp_path / "reproduction.md"
    src.write_text(SOURCE)
    out = tmp_path / "pages"
    title = "Sec. 6.3: nonlinear mass-spring-damper (`fsji reproduce msd`)"
    build_pages.split_reproduction(src, out, extra={title: "\n## Figures of the quick run\n"})
    msd = (out / "msd.md").read_text()
    assert msd.index("## Choices") < msd.index("## Figures of the quick run")
    assert "quick run" not in (out / "co-kriging-and.md").read_text()

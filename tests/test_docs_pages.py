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


def test_members_inherited_from_scikit_learn_are_skipped():
    from romkit import Kriging

    skip = build_pages.skip_foreign_members
    assert skip(None, "class", "score", Kriging.score, False, {}) is True
    assert skip(None, "class", "fit", Kriging.fit, False, {}) is None

"""The chapters' markup renders in the HTML book and in JupyterLab alike (issue 14).

Glued values (deltalib.notebook), figures of code cells, citations and references to
equations are written in constructs that both myst-nb (Sphinx) and jupyterlab-myst
render; these tests hold the notebooks to them.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given
from hypothesis import strategies as st
from markup import ANCHOR_LINK, bib_keys, equation_labels, labels, markdown
from myst_nb.core.variables import format_plain_text

from deltalib import notebook
from deltalib.notebook import GluedText, glue, glued

sys.path.insert(0, str(ROOT / "book" / "_ext"))
import bookfixes  # noqa: E402


@pytest.fixture(autouse=True)
def _fresh_kernel(monkeypatch):
    monkeypatch.setattr(notebook, "_GLUED", {})


@given(x=st.floats(allow_nan=False, allow_infinity=False, width=64),
       fmt=st.sampled_from([".1f", ".3f", ".3g", ".2e", ".0f", ".1%", "g"]))
def test_a_number_is_formatted_as_python_formats_it(x, fmt):
    notebook._GLUED.clear()
    glue("k", x, display=False)
    assert str(glued(f"k:{fmt}")) == format(x, fmt)
    # the text the HTML book pastes: myst-nb's formatting of the glued text/plain
    assert str(glued(f"k:{fmt}")) == format_plain_text(repr(x), fmt)


def test_integers_texts_and_no_format():
    glue("n", 120, display=False)
    glue("verdict", "stable, 3 of 4", display=False)
    glue("x", 2.5, display=False)
    assert str(glued("n:d")) == "120" and str(glued("n")) == "120"
    # a text loses its quotes, as {glue:text} shows it and JupyterLab displays it
    assert str(glued("verdict")) == "stable, 3 of 4"
    assert repr(glued("verdict")) == "stable, 3 of 4"
    assert str(glued("x")) == "2.5"


def test_the_latest_value_wins_as_when_a_cell_is_run_again():
    glue("k", 1.0, display=False)
    glue("k", 2.0, display=False)
    assert glued("k:.1f") == "2.0"


def test_a_value_not_glued_yet_says_to_run_the_cell():
    with pytest.raises(KeyError, match="run the cell that computes it"):
        glued("never-glued:.2f")


def test_a_number_format_of_a_text_says_what_failed():
    glue("verdict", "stable", display=False)
    with pytest.raises(ValueError, match="cannot format"):
        glued("verdict:.2f")


@pytest.mark.parametrize("bad", [None, "", 3.0, ["k"]])
def test_junk_names_are_refused(bad):
    with pytest.raises(TypeError):
        glued(bad)
    with pytest.raises(TypeError):
        glue(bad, 1.0)


def test_glued_text_compares_and_hashes_as_its_text():
    assert GluedText("1.5") == "1.5" and GluedText("1.5") == GluedText("1.5")
    assert GluedText("1.5") != 1.5
    assert len({GluedText("a"), GluedText("a")}) == 1


# deltalib.notebook writes and formats glued values itself, without importing myst-nb
# (its module docstring says why): these hold it to what myst-nb writes and reads.
_TEXTS = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.integers(min_value=-10**12, max_value=10**12).map(repr),
    st.text(max_size=12).map(repr),
    st.sampled_from(["np.float64(2.5)", "array([1., 2.])", "stable", "", "(1, 2)"]),
)
_FORMATS = st.sampled_from(["", "s", ".1f", ".3g", ".2e", ".0%", "d", "x", ">8", "10.2f", "n"])


@given(text=_TEXTS, fmt=_FORMATS)
def test_glued_values_are_formatted_as_the_html_book_formats_them(text, fmt):
    def outcome(function):
        try:
            return function(text, fmt)
        except (TypeError, ValueError) as exc:  # e.g. a text with "d"
            return type(exc)
    assert outcome(notebook._as_text) == outcome(format_plain_text)


@pytest.mark.parametrize("display", [False, True])
@pytest.mark.parametrize("value", [2.5, 120, "stable, 3 of 4", np.arange(3.0),
                                   GluedText("1.5")], ids=repr)
def test_glue_writes_the_output_myst_nb_glue_writes(monkeypatch, value, display):
    from IPython.core import display_functions
    from IPython.core.interactiveshell import InteractiveShell
    from myst_nb import glue as myst_nb_glue

    published = []
    monkeypatch.setattr(InteractiveShell, "initialized", classmethod(lambda cls: True))
    monkeypatch.setattr(display_functions, "publish_display_data",
                        lambda **kwargs: published.append(kwargs))
    glue("k", value, display=display)
    myst_nb_glue("k", value, display=display)
    ours, theirs = published
    assert ours == theirs and "k" == ours["metadata"]["scrapbook"]["name"]


def test_importing_the_glue_does_not_import_nbformat():
    # nbformat imports jsonschema, 3 to 5 s at every kernel start (see the module)
    code = ("import sys, deltalib.notebook; print(sorted(m for m in "
            "('myst_nb', 'nbformat', 'jsonschema', 'rfc3987_syntax') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    assert out.strip() == "[]", f"importing deltalib.notebook imported {out.strip()}"


@pytest.mark.parametrize("text, spec", [('glued("st-x:.1f")', "st-x:.1f"),
                                        ("glued('n')", "n"),
                                        (' glued("a-b") ', "a-b")])
def test_the_books_eval_role_reads_only_glued(text, spec):
    match = bookfixes.GLUED.fullmatch(text.strip())
    assert match is not None and match.group(2) == spec


@pytest.mark.parametrize("text", ['glued(x)', '1 + 1', 'glued("a")+1', 'glued("a\')'])
def test_any_other_eval_is_not_the_books(text):
    assert bookfixes.GLUED.fullmatch(text.strip()) is None


def test_the_books_eval_role_refuses_other_expressions_with_a_message():
    from docutils.core import publish_doctree
    from docutils.parsers.rst import roles

    roles.register_local_role("eval", bookfixes.GluedRole())
    doctree = publish_doctree("A :eval:`1 + 1` here.",
                              settings_overrides={"report_level": 5, "halt_level": 5})
    messages = [m.astext() for m in doctree.findall(
        lambda n: n.tagname == "system_message")]
    assert any('takes only glued("name:format")' in m for m in messages), messages


NOTEBOOKS = sorted((ROOT / "book").glob("*.ipynb"))


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_chapters_quote_values_with_the_role_both_interfaces_render(nb: Path):
    # {glue:text} and {glue:md} show only their label in JupyterLab; {eval} of anything
    # but glued("...") cannot be built from the cache
    cells = json.loads(nb.read_text())["cells"]
    md = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    assert not re.findall(r"\{glue(:\w+)?\}`", md), f"{nb.name}: use {{eval}}`glued(...)`"
    for expr in re.findall(r"\{eval\}`([^`]*)`", md):
        assert bookfixes.GLUED.fullmatch(expr), f"{nb.name}: {{eval}}`{expr}`"
    assert "from myst_nb import glue" not in code, (
        f"{nb.name}: glue with deltalib.notebook.glue, which JupyterLab can read back")
    if "{eval}`glued(" in md:
        assert re.search(r"^from deltalib\.notebook import .*\bglued\b", code, re.MULTILINE), (
            f"{nb.name}: the text quotes glued values; import glued from deltalib.notebook "
            "so that JupyterLab can compute them")
    glued_names = set(re.findall(r"""glue\(\s*f?["']([^"'{]+)["']""", code))
    for spec in re.findall(r"""\{eval\}`glued\(["']([^"']+)["']\)`""", md):
        name = spec.rpartition(":")[0] or spec
        # names built in a loop (an f-string) are checked by the build
        if not re.search(r"""glue\(\s*f["']""", code):
            assert name in glued_names, f"{nb.name}: {name!r} is quoted but never glued"


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_references_resolve_inside_the_notebook_or_are_links(nb: Path):
    """jupyterlab-myst resolves roles only among the markdown cells of one notebook.

    So {eq}, {numref} and {ref} point into the chapter itself; a chapter is linked as
    ``[Title](file.ipynb)`` (not {doc}, a broken link in JupyterLab), a citation as
    ``[(Author, year)](#key)`` and another chapter's equation as ``[(chapter N)](#label)``
    (the HTML book resolves both and shows the citation and the equation's number).
    """
    md = markdown(nb)
    own = labels(md)
    for role, target in re.findall(r"\{(eq|numref|ref)\}`([^`]+)`", md):
        target = re.sub(r"^.*<(.+)>$", r"\1", target)
        assert target in own, f"{nb.name}: {{{role}}}`{target}` is not in this notebook"
    assert not re.findall(r"\{(cite(:\w+)?|doc)\}`", md), (
        f"{nb.name}: {{cite}} and {{doc}} show only labels in JupyterLab; use links")
    equations = {}
    for other in NOTEBOOKS:
        if other != nb:
            for label in equation_labels(markdown(other)):
                equations[label] = other
    keys = bib_keys()
    for text, target in ANCHOR_LINK.findall(md):
        if target in equations:
            chapter = int(equations[target].name[:2])
            assert text == f"(chapter {chapter})", (
                f"{nb.name}: the link to {target} reads {text!r}, not '(chapter {chapter})'")
        else:
            cited = target.split(",")
            assert set(cited) <= keys, f"{nb.name}: #{target} is no bib key nor equation"
            assert text.startswith("(") and text.endswith(")"), f"{nb.name}: {text!r}"
    titles = {p.stem: re.search(r"^# (.+)$", markdown(p), re.MULTILINE).group(1)
              for p in NOTEBOOKS}
    for text, target in re.findall(r"\[([^\]]*)\]\(([\w]+)\.ipynb\)", md):
        assert target in titles, f"{nb.name}: a link to {target}.ipynb, which is no chapter"
        assert text == titles[target], (
            f"{nb.name}: the link to {target}.ipynb reads {text!r}, its title is "
            f"{titles[target]!r}")


@pytest.mark.parametrize("nb", NOTEBOOKS, ids=lambda p: p.name)
def test_figures_of_code_cells_are_captioned_right_after_the_cell(nb: Path):
    """A code cell's figure is a ``{figure}`` without image in the next markdown cell
    (bookfixes.OutputFigure), numbered in the HTML book and in JupyterLab alike."""
    cells = json.loads(nb.read_text())["cells"]
    for i, cell in enumerate(cells):
        assert "figure" not in cell.get("metadata", {}).get("mystnb", {}), (
            f"{nb.name} cell {i}: a caption in metadata is invisible in JupyterLab")
        if cell["cell_type"] != "markdown":
            continue
        for _fence in re.findall(r"^(:{3,}|`{3,})\{figure\}[ \t]*$", "".join(cell["source"]),
                                re.MULTILINE):
            assert i > 0 and cells[i - 1]["cell_type"] == "code", (
                f"{nb.name} cell {i}: a figure without image follows no code cell")
            assert re.search(r"^:name:\s*fig-[\w-]+", "".join(cell["source"]), re.MULTILINE), (
                f"{nb.name} cell {i}: the figure has no :name: fig-...")


def _cell_with_images(n: int):
    from docutils import nodes

    cell = nodes.container(classes=["cell"])
    output = nodes.container(classes=["cell_output"])
    for _ in range(n):
        bundle = nodes.container(nb_element="mime_bundle")
        bundle += nodes.container(mime_type="image/png")
        output += bundle
    output += nodes.container(nb_element="mime_bundle")  # a text output stays where it is
    cell += output
    return cell


def _output_figure():
    from docutils import nodes

    figure = nodes.figure(**{bookfixes.OUTPUT_FIGURE: True}, names=["fig-x"])
    figure += nodes.caption("", "", nodes.Text("What it shows."))
    return figure


@pytest.mark.parametrize("n_images", [0, 1, 2])
def test_the_output_figure_takes_the_one_image_of_the_cell_above(n_images, caplog):
    from docutils.utils import new_document

    document = new_document("chapter")
    cell, figure = _cell_with_images(n_images), _output_figure()
    document += cell
    document += figure
    bookfixes.OutputFigureTransform(document).apply()
    if n_images == 1:
        # in the cell's outputs, where the image was: the figure, image first, then caption
        assert figure.parent is cell[0] and cell[0].index(figure) == 0
        assert figure[0].get("nb_element") == "mime_bundle" and figure[1].tagname == "caption"
        assert figure not in document.children
    else:
        assert figure.parent is document  # left alone, with an error naming the figure
        assert "needs exactly one image" in caplog.text and "fig-x" in caplog.text

"""The student edition removes every solution and nothing else, and still builds."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import nbformat
import pytest
from hypothesis import given
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("student_edition",
                                               ROOT / "tools" / "student_edition.py")
se = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(se)

CHAPTERS = sorted((ROOT / "book").glob("[0-9]*.ipynb"))
EXERCISE = re.compile(r"^:{3,}\{exercise\}", re.MULTILINE)


def test_remove_solutions_keeps_the_text_around_and_nested_blocks_go_too():
    text = ("Intro.\n\n::::{solution} ex-a\n:class: dropdown\n\n:::{note}\ninner\n:::\n"
            "answer\n::::\n\n:::{exercise} Next\n:label: ex-b\nDo it.\n:::\n")
    out, n = se.remove_solutions(text)
    assert n == 1
    assert "answer" not in out and "inner" not in out and "{solution}" not in out
    assert out.startswith("Intro.") and ":::{exercise} Next" in out and "Do it." in out


def test_an_unclosed_solution_is_an_error_that_says_where():
    with pytest.raises(ValueError, match="line 3.*never closed"):
        se.remove_solutions("a\n\n:::{solution} ex-a\nanswer\n")


@given(st.lists(st.tuples(st.text(alphabet="abc xyz\n", max_size=30),
                          st.booleans(), st.integers(3, 5)), max_size=6))
def test_remove_solutions_removes_exactly_the_solution_blocks(parts):
    pieces, kept = [], []
    for i, (body, is_solution, colons) in enumerate(parts):
        fence = ":" * colons
        name = "solution" if is_solution else "exercise"
        body = body.replace(":", "")
        pieces.append(f"{fence}{{{name}}} ex-{i}\nbody {i} {body}\n{fence}\n")
        if not is_solution:
            kept.append(f"body {i} ")
    out, n = se.remove_solutions("\n".join(pieces))
    assert n == sum(p[1] for p in parts)
    assert "{solution}" not in out
    for fragment in kept:
        assert fragment in out


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.name)
def test_student_notebook_has_every_exercise_scaffold_and_check_but_no_solution(path):
    nb = nbformat.read(path, as_version=4)
    student, removed = se.strip_notebook(nb)
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    student_text = "\n".join(c.source for c in student.cells if c.cell_type == "markdown")
    exercises = len(EXERCISE.findall(text))
    assert exercises >= 2 and removed == exercises, "every exercise has one solution"
    assert len(EXERCISE.findall(student_text)) == exercises
    assert "{solution}" not in student_text
    code = [c.source for c in nb.cells if c.cell_type == "code"]
    assert [c.source for c in student.cells if c.cell_type == "code"] == code
    assert all(not c.get("outputs") for c in student.cells if c.cell_type == "code")
    nbformat.validate(student)


def test_write_notebooks_never_overwrites_a_students_copy(tmp_path):
    mine = tmp_path / "01_introduction.ipynb"
    mine.write_text("my edited notebook")
    report = se.write_notebooks(tmp_path)
    assert report["01_introduction.ipynb"] == -1 and mine.read_text() == "my edited notebook"
    assert report["03_inverse_kinematics.ipynb"] > 0
    assert (tmp_path / "03_inverse_kinematics.ipynb").exists()
    assert (tmp_path / "matplotlibrc").read_text() == (ROOT / "book" / "matplotlibrc").read_text()
    se.write_notebooks(tmp_path, overwrite=True)
    assert "{exercise}" in mine.read_text()


def test_student_html_has_the_exercises_and_no_solution(tmp_path, monkeypatch):
    """Build a two-page student edition (the intro and chapter 1).

    The whole book takes minutes, so the test builds two pages; their links to the
    other chapters cannot resolve, so this build runs without ``-W -n`` (the tool
    itself passes the README's flags, which the test checks).
    """
    calls = []
    real_run = se.subprocess.run

    def run_small(cmd, check):
        src = Path(cmd[2])
        (src / "_toc.yml").write_text("format: jb-book\nroot: book/intro\nchapters:\n"
                                      "  - file: book/01_introduction\n")
        calls.append(cmd)
        return real_run(cmd[:3], check=check)

    monkeypatch.setattr(se.subprocess, "run", run_small)
    html = se.build_html(tmp_path)
    assert calls and calls[0][3:] == ["-W", "-n", "--keep-going"]
    page = (html / "book" / "01_introduction.html").read_text()
    assert page.count('class="exercise') >= 3
    assert 'class="solution' not in page and "Solution to" not in page
    notebook = (html / "_sources" / "book" / "01_introduction.ipynb").read_text()
    assert "{solution}" not in notebook and "{exercise}" in notebook

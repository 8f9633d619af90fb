"""The student edition of the book: the notebooks, and the HTML, without the solutions.

Instructors who hand out the book before a deadline need the exercises without their
solutions. Every solution in the book is a ``{solution}`` directive in a markdown cell,
fenced by colons (``::::{solution} ex-label`` ... ``::::``); the student edition
removes exactly those blocks (and a cell left empty by it) and nothing else: the
exercises, their scaffolds and their checks stay, and the checks still explain what is
wrong (they never print the answer).

Two commands, run from the repository's root in its environment::

    python tools/student_edition.py notebooks work       # student notebooks in work/
    python tools/student_edition.py html _build/student  # the HTML book, no solutions

The first writes every chapter's notebook, without solution cells and without
outputs, to a folder (``work/`` is the folder students work in, see the instructors
page; existing files are kept unless ``--overwrite`` is given, so a student's edited
notebooks are never lost). The second copies the book's sources (``_config.yml``,
``_toc.yml``, ``book/``) to ``<out>/source``, removes the solutions there, and builds
it with the README's flags (``-W -n --keep-going``) into ``<out>/source/_build/html``;
the download buttons of that build offer the student notebooks too.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
# Files the notebooks read from their own folder (matplotlib reads ``matplotlibrc``
# from the kernel's working directory, which is the notebook's folder).
SUPPORT = ("matplotlibrc",)
OPENING = re.compile(r"^(?P<fence>:{3,})\{solution\}", re.MULTILINE)

__all__ = ["build_html", "remove_solutions", "strip_notebook", "write_notebooks",
           "write_sources"]


def remove_solutions(text: str) -> tuple[str, int]:
    """Remove every ``{solution}`` directive block from a markdown text.

    A block runs from its opening line (three or more colons, then ``{solution}``) to
    the first later line made of the same number of colons (MyST's rule for colon
    fences, which lets a solution hold nested ``:::`` blocks with fewer colons).

    Parameters
    ----------
    text : str
        The markdown.

    Returns
    -------
    text : str
        The markdown without the blocks (runs of blank lines left by them collapsed).
    removed : int
        How many blocks were removed.

    Raises
    ------
    ValueError
        If a block is never closed (the book's markup is broken, and the HTML build
        would have said so too).
    """
    removed = 0
    while (match := OPENING.search(text)) is not None:
        fence = match.group("fence")
        closing = re.compile(rf"^{fence}[ \t]*$", re.MULTILINE)
        end = closing.search(text, match.end())
        if end is None:
            line = text.count("\n", 0, match.start()) + 1
            raise ValueError(f"the solution opened on line {line} ({fence}{{solution}}) "
                             f"is never closed by a line {fence!r}")
        text = text[:match.start()] + text[end.end():]
        removed += 1
    return re.sub(r"\n{3,}", "\n\n", text).strip("\n"), removed


def strip_notebook(nb: nbformat.NotebookNode) -> tuple[nbformat.NotebookNode, int]:
    """A copy of a notebook without its solutions and without outputs.

    Parameters
    ----------
    nb : NotebookNode
        The chapter's notebook (left unchanged).

    Returns
    -------
    student : NotebookNode
        The student's notebook.
    removed : int
        How many solution cells were removed.
    """
    student = nbformat.from_dict(nb)
    kept, removed = [], 0
    for cell in student.cells:
        if cell.cell_type == "markdown":
            cell.source, n = remove_solutions(cell.source)
            removed += n
            if n and not cell.source.strip():
                continue
        elif cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        kept.append(cell)
    student.cells = kept
    return student, removed


def write_notebooks(out: Path, *, source: Path = ROOT / "book",
                    overwrite: bool = False) -> dict[str, int]:
    """Write the student notebooks of every chapter to ``out``.

    The files the notebooks read from their folder (:data:`SUPPORT`) are copied too,
    if missing, so the figures look as in the book.

    Parameters
    ----------
    out : Path
        The folder to write to (created if needed).
    source : Path, optional
        The folder of the book's notebooks.
    overwrite : bool, default False
        Whether to replace notebooks that already exist in ``out``; by default they
        are kept (a student's edited copy is never overwritten) and reported with -1.

    Returns
    -------
    dict of str to int
        For each notebook's name, the number of solutions removed (-1 if kept).
    """
    out.mkdir(parents=True, exist_ok=True)
    for name in SUPPORT:
        if (source / name).exists() and not (out / name).exists():
            shutil.copy2(source / name, out / name)
    report = {}
    for path in sorted(source.glob("*.ipynb")):
        target = out / path.name
        if target.exists() and not overwrite:
            report[path.name] = -1
            continue
        student, removed = strip_notebook(nbformat.read(path, as_version=4))
        nbformat.write(student, target)
        report[path.name] = removed
    return report


def write_sources(out: Path, *, root: Path = ROOT) -> Path:
    """Copy the book's sources to ``out / "source"`` and remove the solutions there.

    Parameters
    ----------
    out : Path
        The folder of the student edition (``source/`` inside it is replaced).
    root : Path, optional
        The repository's root.

    Returns
    -------
    Path
        The folder to build (``out / "source"``).
    """
    src = out / "source"
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    for name in ("_config.yml", "_toc.yml"):
        shutil.copy2(root / name, src / name)
    shutil.copytree(root / "book", src / "book",
                    ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    for path in sorted((src / "book").glob("*.ipynb")):
        path.unlink()
    write_notebooks(src / "book", source=root / "book", overwrite=True)
    return src


def build_html(out: Path, *, root: Path = ROOT) -> Path:
    """Build the HTML book without solutions, with the README's flags.

    Parameters
    ----------
    out : Path
        The folder of the student edition.
    root : Path, optional
        The repository's root.

    Returns
    -------
    Path
        The built HTML folder, ``out / "source" / "_build" / "html"``.

    Raises
    ------
    subprocess.CalledProcessError
        If the build fails (its messages are printed above).
    """
    src = write_sources(out, root=root)
    jupyter_book = Path(sys.executable).with_name("jupyter-book")
    subprocess.run([str(jupyter_book), "build", str(src), "-W", "-n", "--keep-going"],
                   check=True)
    return src / "_build" / "html"


def main(argv: list[str] | None = None) -> int:
    """The command line (see the module's docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    nbs = sub.add_parser("notebooks", help="write student notebooks to a folder")
    nbs.add_argument("out", type=Path)
    nbs.add_argument("--overwrite", action="store_true",
                     help="replace notebooks that already exist in the folder")
    html = sub.add_parser("html", help="build the HTML book without solutions")
    html.add_argument("out", type=Path)
    args = parser.parse_args(argv)
    if args.what == "notebooks":
        report = write_notebooks(args.out, overwrite=args.overwrite)
        for name, removed in report.items():
            state = "kept (exists; --overwrite replaces it)" if removed < 0 else \
                f"{removed} solution(s) removed"
            print(f"{args.out / name}: {state}")
    else:
        print(f"student edition built in {build_html(args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

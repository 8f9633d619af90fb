"""What a chapter's markdown defines and cites, read from the notebook's source.

Shared by the tests that hold the chapters to markup both the HTML book and
JupyterLab render (test_notebook_markup, test_jupyterlab, test_book).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

BIBLIOGRAPHY = Path(__file__).resolve().parents[1] / "book" / "references.bib"
# a link to a citation or to another chapter's equation: [(text)](#target)
ANCHOR_LINK = re.compile(r"\[([^\]]*)\]\(#([^)\s]+)\)")


def markdown(nb: Path) -> str:
    """The notebook's markdown cells, joined."""
    return "\n".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"]
                     if c["cell_type"] == "markdown")


def equation_labels(md: str) -> set[str]:
    """Labels of the equations: ``$$ ... $$ (label)`` and ``:label:`` of math blocks."""
    return (set(re.findall(r"\$\$\s*\(([\w-]+)\)", md))
            | set(re.findall(r"^:label:\s*([\w-]+)", md, re.MULTILINE)))


def labels(md: str) -> set[str]:
    """Every label: equations, ``(target)=``, and ``:label:``/``:name:`` of directives."""
    return (set(re.findall(r"\$\$\s*\(([\w-]+)\)", md))
            | set(re.findall(r"^\(([\w-]+)\)=", md, re.MULTILINE))
            | set(re.findall(r"^:(?:label|name):\s*([\w-]+)", md, re.MULTILINE)))


def bib_keys() -> set[str]:
    """The keys of ``book/references.bib``."""
    return set(re.findall(r"^@\w+\{([^,\s]+),", BIBLIOGRAPHY.read_text(), re.MULTILINE))

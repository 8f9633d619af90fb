"""Find numbers in a chapter's prose that look computed and are not glued.

A number in the text that also appears in one of the notebook's outputs (after
rounding the output to the text's precision) was most likely copied from the output,
and goes stale when the code, a parameter or the machine changes; it should be glued
from the cell that computes it (``myst_nb.glue`` and ``{glue:text}``). Numbers that
are the paper's, physical constants or values the prose sets stay literal: they are
listed, with their reason, in :data:`LITERAL`.

Candidates are numbers with a decimal point (or an exponent) and at least three
significant digits, and integers of four digits or more; smaller integers (120 steps,
20 samples, 90 degrees) are parameters and counts, too often equal to an output by
chance. Code blocks, inline code, roles' targets and labels are not prose.
"""

from __future__ import annotations

import re
from typing import Any

NUMBER = re.compile(r"(?<![\w.{}`\\-])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w}])")

# Literal numbers and why they are not glued.
LITERAL = {
    "57.2958": "180/pi, the entry printed in the paper's output matrix C",
    "0.567": "the base triangle's side from Williams (2016), an input of the exercise",
    "0.076": "the platform triangle's side from Williams (2016), an input of the exercise",
    "1000": "the factor between metres and millimetres",
    "0.125": "a hand-worked example (chapter 10) whose entries are exact fractions",
    "1.75": "a hand-worked example (chapter 10) whose entries are exact fractions",
}


def prose(markdown: str) -> str:
    """The markdown without code blocks, inline code, roles (glue and eval) and labels."""
    text = re.sub(r"```.*?```", " ", markdown, flags=re.S)
    text = re.sub(r"\{[\w:-]+\}`[^`]*`", " ", text)   # roles with their targets
    text = re.sub(r"`[^`]*`", " ", text)              # inline code
    text = re.sub(r"^\(\w[\w-]*\)=\s*$", " ", text, flags=re.M)  # labels
    text = re.sub(r"^:[\w-]+:.*$", " ", text, flags=re.M)        # directive options
    # citations and other chapters' equations, [(Williams, 2016)](#williams2016delta):
    # their text is the bibliography's label or a chapter number
    text = re.sub(r"\[[^\]]*\]\(#[^)]*\)", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)          # link targets
    return text


def _significant(token: str) -> int:
    mantissa = re.sub(r"e.*", "", token.lstrip("-"))
    return len(mantissa.replace(".", "").lstrip("0"))


def is_candidate(token: str) -> bool:
    """Whether a number of the prose is precise enough to have been copied."""
    if "." in token or "e" in token:
        return _significant(token) >= 3
    return len(token.lstrip("-")) >= 4


def output_text(nb: dict[str, Any]) -> str:
    """All text the code cells of an executed notebook printed or displayed."""
    parts = []
    for cell in nb["cells"]:
        for out in cell.get("outputs", []):
            if "text" in out:
                parts.append("".join(out["text"]))
            for mime, value in out.get("data", {}).items():
                if mime in ("text/plain", "text/markdown", "text/html"):
                    parts.append("".join(value))
    return "\n".join(parts)


def _matches(token: str, outputs: list[str]) -> bool:
    if token in outputs:
        return True
    if "e" in token:
        return False
    decimals = len(token.split(".")[1]) if "." in token else 0
    value = float(token)
    for out in outputs:
        try:
            x = float(out)
        except ValueError:
            continue
        if abs(round(x, decimals) - value) < 0.5 * 10.0 ** -(decimals + 3):
            return True
    return False


def unglued_numbers(nb: dict[str, Any]) -> list[tuple[int, str, str]]:
    """The prose numbers of an executed notebook that equal an output and are not glued.

    Parameters
    ----------
    nb : dict
        The executed notebook (as read by ``json.load`` or nbformat).

    Returns
    -------
    list of (int, str, str)
        The cell index, the number, and the text around it.
    """
    outputs = sorted(set(NUMBER.findall(output_text(nb))))
    found = []
    for index, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "markdown":
            continue
        source = cell["source"] if isinstance(cell["source"], str) else "".join(cell["source"])
        text = prose(source)
        for match in NUMBER.finditer(text):
            token = match.group(0)
            if token in LITERAL or token.lstrip("-") in LITERAL or not is_candidate(token):
                continue
            if _matches(token, outputs):
                around = text[max(0, match.start() - 60):match.end() + 20]
                found.append((index, token, " ".join(around.split())))
    return found

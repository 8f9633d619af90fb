"""Computed numbers in a chapter's prose, the same in the HTML book and in JupyterLab.

A number that a chapter's text quotes from a computation is *glued*: the code cell
that computes it calls :func:`glue`, and the markdown quotes it with the role

.. code-block:: markdown

    The controller is {eval}`glued("st-speedup:.1f")` times faster.

The two places a student reads the chapter render that one construct each in its own
way, and both show the value that the code computed:

* **the HTML book** (Jupyter Book, myst-nb): the book's Sphinx extension
  (``book/_ext/bookfixes.py``) reads the role ``{eval}`` of ``glued("name:format")``
  as myst-nb's ``{glue:text}`` of ``name:format`` and pastes the value stored in the
  executed notebook;
* **JupyterLab and Notebook 7** (jupyterlab-myst): running the markdown cell (Run All
  does) evaluates ``glued("name:format")`` in the kernel, which returns the value
  that :func:`glue` kept, formatted the same way.

myst-nb's own ``{glue:text}`` role shows only its label in JupyterLab (jupyterlab-myst
does not read glued outputs), and myst-nb's ``{eval}`` role needs the whole book
executed without its cache; hence this small bridge, written here by hand.

It does not import myst-nb either, although it writes what ``myst_nb.glue`` writes
and formats as ``{glue:text}`` formats: myst-nb's glue module imports ``nbformat``,
which imports ``jsonschema``, whose format checkers build some thirty Lark parsers
when imported (the package ``rfc3987-syntax``; jsonschema issue 1428). On the 2-core
machine the book is tested on, that was 3.4 s of the 4.5 s this module took to
import, paid by every chapter's kernel: a chapter's imports took 6.4-7.0 s in a fresh
kernel with myst-nb and 2.3-3.6 s without. The two private functions that replace it,
``_publish`` and ``_as_text``, are compared with myst-nb's in the tests.
"""

from __future__ import annotations

import ast
from typing import Any, Callable

from IPython.core.formatters import format_display_data
from IPython.display import display as _display

__all__ = ["glue", "glued", "GluedText"]

# The MIME-type prefix of a glued value that is not shown under its cell, and the
# output metadata key under which myst-nb looks for glued values (its glue format).
_HIDDEN_PREFIX = "application/papermill.record/"
_GLUE_KEY = "scrapbook"

# What a format's type character turns the value into before it is formatted, as
# myst-nb's {glue:text} does: "120" formats with "d", "2.5" with ".1f".
_CONVERT: dict[str, Callable[[Any], Any]] = {
    **{kind: int for kind in "bcdoxX"},
    **{kind: float for kind in "eEfFgGn%"},
    "s": str,
}

# The values glued in this kernel, by name (the latest value wins, as when a student
# re-runs a cell).
_GLUED: dict[str, Any] = {}


class GluedText:
    """A glued value formatted for the prose: displays as its text, without quotes.

    Parameters
    ----------
    text : str
        The formatted value.
    """

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text

    def __str__(self) -> str:
        return self.text

    def __eq__(self, other: object) -> bool:
        return str(other) == self.text if isinstance(other, (str, GluedText)) else False

    def __hash__(self) -> int:
        return hash(self.text)


def glue(name: str, variable: Any, display: bool = True) -> None:
    """Keep ``variable`` under ``name`` for the prose, in the notebook and in the kernel.

    Writes the value as ``myst_nb.glue`` does (the executed notebook carries it for
    the HTML book) and keeps it in this kernel for :func:`glued` (for JupyterLab).

    Parameters
    ----------
    name : str
        The name the markdown quotes, e.g. ``"st-speedup"``.
    variable : Any
        The value. Numbers quoted with a format (``":.1f"``) must be Python numbers:
        ``float(x)`` of a NumPy scalar, whose text is ``np.float64(...)``.
    display : bool, optional
        Also show the value under the cell (``myst_nb.glue``'s default); the book
        passes ``display=False``.

    Raises
    ------
    TypeError
        If ``name`` is not a non-empty string.
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"glue: the name must be a non-empty string, got {name!r}")
    _GLUED[name] = variable
    _publish(name, variable, display)


def _publish(name: str, variable: Any, display: bool) -> None:
    """Write ``variable`` as an output of the running cell, in myst-nb's glue format.

    The output holds every MIME representation IPython makes of the value, its MIME
    types prefixed with ``application/papermill.record/`` when it is not to be shown,
    and the metadata ``{"scrapbook": {"name": ..., "mime_prefix": ...}}`` by which
    myst-nb finds it in the executed notebook.
    """
    bundle, metadata = format_display_data(variable)
    prefix = "" if display else _HIDDEN_PREFIX
    metadata[_GLUE_KEY] = {"name": name, "mime_prefix": prefix}
    _display({prefix + mime: data for mime, data in bundle.items()}, raw=True,
             metadata=metadata)


def _as_text(text: str, fmt: str) -> str:
    """Format a glued value's ``text/plain`` as myst-nb's ``{glue:text}`` does.

    The text is read back as a Python literal where it is one (``'stable'`` loses its
    quotes, ``2.5`` becomes a number), converted as the format's type character asks
    (see ``_CONVERT``) and formatted; an empty format gives the value's ``str``.
    """
    try:
        value = ast.literal_eval(text)
    except (SyntaxError, ValueError):
        value = text
    if not fmt:
        return str(value)
    convert = _CONVERT.get(fmt[-1])
    return format(value if convert is None else convert(value), fmt)


def glued(spec: str) -> GluedText:
    """The value glued under a name, formatted as the HTML book formats it.

    Parameters
    ----------
    spec : str
        ``"name"`` or ``"name:format"``, the format a Python format specification
        ending in its type character (``".1f"``, ``".2e"``, ``"d"``, ``".0%"``), as
        in myst-nb's ``{glue:text}`` role.

    Returns
    -------
    GluedText
        The value's text, displayed without quotes.

    Raises
    ------
    KeyError
        If nothing was glued under the name in this kernel: run the cell that
        computes it first (Run All does, in order).
    ValueError
        If the value cannot be formatted that way (a format for numbers given a text).
    """
    if not isinstance(spec, str) or not spec:
        raise TypeError(f"glued: give 'name' or 'name:format' as a string, got {spec!r}")
    name, sep, fmt = spec.rpartition(":")
    if not sep:
        name, fmt = spec, "s"
    if name not in _GLUED:
        raise KeyError(
            f"nothing is glued under {name!r} in this kernel: run the cell that computes "
            "it first (Run All runs the cells in order)")
    text = format_display_data(_GLUED[name])[0]["text/plain"]
    try:
        return GluedText(_as_text(text, fmt))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"glued({spec!r}): cannot format {text} with {fmt!r}: {exc}") from exc

"""Local Sphinx fixes for an offline book that reads well on every screen.

* Jupyter Book 1 always loads ``sphinx_thebe``. Its ``init_thebe_core`` handler runs
  twice per build, so every page declared ``const THEBE_JS_URL`` twice (a JavaScript
  ``SyntaxError`` on each page) and pointed at a CDN. The book has no live kernels
  (``launch_buttons.thebe: false``), so this extension drops thebe's scripts.
* The book's own style sheet ``book/_static/book.css`` (phones, wide equations,
  wrapped outputs, print) is served and linked from every page.
* A figure's image gets its caption as alt text (Sphinx would otherwise write the
  image's file path, which a screen reader reads out).
* The notebooks draw their figures at 200 dpi (``book/matplotlibrc``) for sharp
  text on high-density screens; each PNG is shown at 100 CSS px per inch of figure,
  the size it had at 100 dpi, so that its text keeps its size.
* Every notebook page offers the executed notebook (outputs and figures included)
  for download beside its source ``.ipynb``.
* Two pieces of generated markup fail an accessibility audit and are mended in the
  page body: matplotlib's animation player (a frame image without alt text, a slider
  without a label) and docutils' citation list (``role="list"`` whose entries are
  not list items).
* ``{eval}`glued("name:format")``` pastes a glued value, exactly as myst-nb's
  ``{glue:text}`name:format``` does. The same markup is evaluated in the kernel by
  jupyterlab-myst in JupyterLab (``deltalib.notebook.glued``), where ``{glue:text}``
  would show only its label. Any other ``{eval}`` is an error: the book's notebooks
  are executed with a cache, and myst-nb's ``{eval}`` needs them executed inline.
* A figure drawn by a code cell is numbered and captioned by a ``{figure}`` without
  an image, in the markdown cell right after that code cell (see
  :class:`OutputFigure`). jupyterlab-myst renders the same markup as "Figure n:
  caption" under the live output and resolves ``{numref}`` to it; myst-nb's way,
  a caption in the code cell's metadata, is invisible in JupyterLab.
* The notebooks this build executes itself (``jupyter-book build .`` without
  ``tools/build_book.py``) are executed with ``book/_ext/kernel_channels.py``, which keeps
  nbclient from waiting out a cell's timeout after a widget cell.
"""

from __future__ import annotations

import re
import struct
import sys
from pathlib import Path

from docutils import nodes
from sphinx.directives.patches import Figure as SphinxFigure
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

logger = logging.getLogger(__name__)

STATIC = Path(__file__).resolve().parents[1] / "_static"
EXECUTED = "_executed"  # folder of the HTML output that holds the executed notebooks


def _is_thebe(script) -> bool:
    filename = str(getattr(script, "filename", script) or "")
    body = str(getattr(script, "attributes", {}).get("body", ""))
    return "thebe" in filename or "THEBE_JS_URL" in body


def _drop_thebe(app, pagename, templatename, context, doctree):
    scripts = context.get("script_files")
    if scripts:
        context["script_files"] = [s for s in scripts if not _is_thebe(s)]


def _serve_static(app, config):
    """Serve ``book/_static`` (the book's CSS) with the build."""
    if str(STATIC) not in [str(p) for p in config.html_static_path]:
        config.html_static_path.append(str(STATIC))


def alt_text(caption: str, limit: int = 250) -> str:
    """A figure's alt text from its caption: the first sentence, at most ``limit`` chars.

    Parameters
    ----------
    caption : str
        The caption's plain text.
    limit : int, optional
        The longest alt text returned; a longer first sentence is cut at a word.

    Returns
    -------
    str
        The alt text (empty if the caption is).
    """
    text = " ".join(caption.split())
    end = text.find(". ")
    first = text if end < 0 else text[: end + 1]
    if len(first) > limit:
        first = first[:limit].rsplit(" ", 1)[0] + "…"
    return first


def _is_file_name(alt: str, uri: str) -> bool:
    return not alt or alt == uri or alt.rsplit("/", 1)[-1] == uri.rsplit("/", 1)[-1]


def _caption_alt_text(app, doctree, docname):
    """Give every figure's images its caption as alt text."""
    for figure in doctree.findall(nodes.figure):
        captions = list(figure.findall(nodes.caption))
        if not captions:
            continue
        alt = alt_text(captions[0].astext())
        for image in figure.findall(nodes.image):
            if alt and _is_file_name(image.get("alt", ""), image.get("uri", "")):
                image["alt"] = alt


CSS_PX_PER_INCH = 100  # the size a figure is shown at, per inch of its figsize


def png_size_and_dpi(data: bytes) -> tuple[int, int, float | None]:
    """Width and height in pixels of a PNG, and its resolution in dots per inch.

    Parameters
    ----------
    data : bytes
        The PNG file's bytes (its first chunks suffice).

    Returns
    -------
    tuple of (int, int, float or None)
        Width, height, and the dpi from the ``pHYs`` chunk (None if it has none or
        its unit is not the metre).
    """
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    width, height = struct.unpack(">II", data[16:24])
    at = 8
    while at + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[at: at + 8])
        if kind == b"pHYs":
            ppu_x, _, unit = struct.unpack(">IIB", data[at + 8: at + 17])
            return width, height, (ppu_x * 0.0254 if unit == 1 else None)
        if kind == b"IDAT":
            break
        at += 12 + length
    return width, height, None


#: Wider figures (in CSS px) keep this width on a phone and scroll inside their box
#: (book.css): shrunk to a 360 px column their text would be 4-6 px high.
WIDE_FIGURE_PX = 640


def _figure_sizes(app, doctree, docname):
    """Show a high-dpi PNG at 100 CSS px per inch (its size at 100 dpi).

    A figure wider than :data:`WIDE_FIGURE_PX` also gets the class ``wide-figure``.
    """
    for image in doctree.findall(nodes.image):
        uri = image.get("uri", "")
        if not uri.endswith(".png") or "width" in image or "scale" in image:
            continue
        path = Path(app.srcdir) / uri
        if not path.is_file():
            continue
        with path.open("rb") as f:
            head = f.read(4096)
        try:
            width, _, dpi = png_size_and_dpi(head)
        except (ValueError, struct.error):
            continue
        if dpi and dpi > CSS_PX_PER_INCH * 1.2:
            css_width = round(width * CSS_PX_PER_INCH / dpi)
            image["width"] = f"{css_width}px"
            if css_width > WIDE_FIGURE_PX:  # shrunk to a phone's column, its text is
                image["classes"].append("wide-figure")  # unreadable: book.css scrolls it


def _executed_notebook(app, pagename: str) -> str | None:
    """The page's notebook with its outputs, from the execution cache (or None).

    myst-nb's own copy in ``jupyter_execute`` has outputs only when the notebook
    was executed in this build, not when its outputs came from the cache.
    """
    import nbformat

    source = Path(app.srcdir) / f"{pagename}.ipynb"
    cache_path = getattr(app.env.mystnb_config, "execution_cache_path", "") or (
        Path(app.outdir).parent / ".jupyter_cache")
    notebook = nbformat.read(source, as_version=4)
    try:
        from jupyter_cache import get_cache

        _, notebook = get_cache(str(cache_path)).merge_match_into_notebook(notebook)
    except Exception:  # noqa: BLE001 - no cache, or no match: try myst-nb's copy
        executed = Path(app.outdir).parent / "jupyter_execute" / f"{pagename}.ipynb"
        if not executed.exists():
            return None
        notebook = nbformat.read(executed, as_version=4)
    if not any(cell.get("outputs") for cell in notebook.cells):
        return None
    return nbformat.writes(notebook)


def _executed_notebook_button(app, pagename, templatename, context, doctree):
    """Offer the executed notebook beside the source ``.ipynb`` download."""
    if context.get("page_source_suffix") != ".ipynb":
        return
    content = _executed_notebook(app, pagename)
    if content is None:
        return
    target = Path(app.outdir) / EXECUTED / f"{pagename}.ipynb"
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(content, encoding="utf-8")
    url = f"{context['pathto'](EXECUTED, 1)}/{pagename}.ipynb"
    for group in context.get("header_buttons", []):
        if group.get("label") != "download-buttons":
            continue
        buttons = group["buttons"]
        where = next(
            (i + 1 for i, b in enumerate(buttons)
             if b.get("label") in ("download-notebook-button", "download-source-button")),
            0,
        )
        buttons.insert(where, {
            "type": "link",
            "url": url,
            "text": ".ipynb with outputs",
            "tooltip": "Download the executed notebook, with its outputs and figures",
            "icon": "fas fa-chart-line",
            "label": "download-executed-notebook-button",
        })


_GROUPED_FIELD = re.compile(r"^(\s*):(ivar|vartype) (\w+(?:, \w+)+):(.*)$")


def split_grouped_fields(lines: list[str]) -> list[str]:
    """One ``:ivar:``/``:vartype:`` field per name, for numpydoc's grouped attributes.

    napoleon turns ``A, B, C : ndarray`` in an Attributes section into ``:ivar A, B, C:``,
    which Sphinx reads as the name ``C`` with the type ``A, B,``; each name gets its own
    field here, with the same description and type (parameters are split by napoleon
    itself).

    Parameters
    ----------
    lines : list of str
        A docstring's lines after napoleon.

    Returns
    -------
    list of str
    """
    out: list[str] = []
    i = 0
    while i < len(lines):
        match = _GROUPED_FIELD.match(lines[i])
        if not match:
            out.append(lines[i])
            i += 1
            continue
        indent, kind, names, rest = match.groups()
        j = i + 1
        while j < len(lines) and lines[j].startswith(indent + " ") and lines[j].strip():
            j += 1
        for name in names.split(", "):
            out.append(f"{indent}:{kind} {name}:{rest}")
            out.extend(lines[i + 1:j])
        i = j
    return out


def _split_grouped_fields(app, what, name, obj, options, lines):
    lines[:] = split_grouped_fields(lines)


_ANIM_IMG = re.compile(r'<img id="_anim_img(\w+)"(?![^>]*\balt=)')
_ANIM_SLIDER = re.compile(r'<input id="_anim_slider(\w+)"(?![^>]*\baria-label=)')


def accessible_body(body: str) -> str:
    """Mend generated markup that an accessibility audit rejects.

    Parameters
    ----------
    body : str
        A page's HTML body.

    Returns
    -------
    str
        The body with alt text on animation frames, a label on animation sliders
        and no ``role="list"`` on citation lists.
    """
    body = _ANIM_IMG.sub(
        r'<img id="_anim_img\1" alt="Animation frame (the buttons below play it)"', body
    )
    body = _ANIM_SLIDER.sub(r'<input id="_anim_slider\1" aria-label="Animation frame"', body)
    return body.replace('<div role="list" class="citation-list">', '<div class="citation-list">')


def _mend_body(app, pagename, templatename, context, doctree):
    if "body" in context:
        context["body"] = accessible_body(context["body"])


GLUED = re.compile(r"""glued\((["'])([^"'\\]+)\1\)""")


class GluedRole:
    """``{eval}`glued("name:format")```: myst-nb's ``{glue:text}`name:format```."""

    def __call__(self, name, rawtext, text, lineno, inliner, options=None, content=()):
        from myst_nb.ext.glue.roles import PasteTextRole

        match = GLUED.fullmatch(text.strip())
        if match is None:
            msg = inliner.reporter.error(
                f"the book's {{eval}} role takes only glued(\"name:format\") (a value "
                f"glued by deltalib.notebook.glue in a cell above), not {text!r}",
                line=lineno)
            return [inliner.problematic(rawtext, rawtext, msg)], [msg]
        return PasteTextRole()(name, rawtext, match.group(2), lineno, inliner,
                               options, content)


class OutputFigure(SphinxFigure):
    """``{figure}`` with no image: the figure of the code cell right above.

    The caption (and ``:name:``, ``:figclass:``, ``:align:``) are given as for any
    figure; :class:`OutputFigureTransform` then moves the image that the code cell
    above displayed into this figure, where myst-nb would have put it from the cell's
    ``mystnb.figure`` metadata. With an image argument the directive is Sphinx's own.
    """

    required_arguments = 0
    optional_arguments = 1

    def run(self):
        if self.arguments:
            return super().run()
        figure = nodes.figure()
        figure.source, figure.line = self.state_machine.get_source_and_line(self.lineno)
        figure["classes"] += self.options.get("figclass", [])
        if self.options.get("align"):
            figure["align"] = self.options["align"]
        figure[OUTPUT_FIGURE] = True
        self.add_name(figure)
        parsed = nodes.Element()
        self.state.nested_parse(self.content, self.content_offset, parsed)
        if not parsed.children or not isinstance(parsed[0], nodes.paragraph):
            error = self.state_machine.reporter.error(
                "a {figure} without an image (the figure of the code cell above) needs "
                "its caption: a paragraph after the options", line=self.lineno)
            return [error]
        first = parsed[0]
        caption = nodes.caption(first.rawsource, "", *first.children)
        caption.source, caption.line = figure.source, figure.line
        figure += caption
        if len(parsed) > 1:
            figure += nodes.legend("", *parsed[1:])
        return [figure]


OUTPUT_FIGURE = "delta_output_figure"


def _is_cell(node) -> bool:
    return isinstance(node, nodes.container) and "cell" in node.get("classes", [])


def _image_bundles(cell) -> list:
    return [n for n in cell.findall(nodes.container) if n.get("nb_element") == "mime_bundle"
            and any(str(c.get("mime_type", "")).startswith("image/") for c in n.children)]


class OutputFigureTransform(SphinxTransform):
    """Move the image a code cell displayed into the ``{figure}`` that follows the cell.

    The image's output (a myst-nb ``mime_bundle``, still holding every format) is
    replaced, in the cell's outputs, by the figure with the image and its caption:
    the same tree myst-nb builds from ``mystnb.figure`` metadata, so numbering,
    references, alt text and the page's layout are those of any figure. A figure
    whose cell above shows no image, or more than one, is a build error.
    """

    default_priority = 500

    def apply(self, **kwargs):
        last_cell = None
        pending = []
        for node in self.document.findall(
                lambda n: _is_cell(n) or (isinstance(n, nodes.figure) and n.get(OUTPUT_FIGURE))):
            if _is_cell(node):
                last_cell = node
            else:
                pending.append((node, last_cell))
        for figure, cell in pending:
            bundles = _image_bundles(cell) if cell is not None else []
            if len(bundles) != 1:
                logger.error(
                    "the figure %r needs exactly one image from the code cell right above "
                    "it, which shows %d (put the {figure} in the markdown cell after the "
                    "cell that draws it)", figure.get("names"), len(bundles),
                    location=figure)
                continue
            bundle = bundles[0]
            figure.parent.remove(figure)
            bundle.replace_self(figure)
            figure.insert(0, bundle)


def _register_glued_role(app):
    # once every extension is set up: myst_nb registers its own {eval} in its setup
    app.add_role("eval", GluedRole(), override=True)


def _read_replies_when_they_arrive() -> None:
    """A plain ``jupyter-book build`` executes the notebooks in this process: its
    nbclient reads kernel replies as ``tools/build_book.py`` and the tests do."""
    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    from kernel_channels import poll_in_slices

    poll_in_slices()


def setup(app):
    _read_replies_when_they_arrive()
    app.connect("builder-inited", _register_glued_role)
    app.add_directive("figure", OutputFigure, override=True)
    app.add_transform(OutputFigureTransform)
    app.connect("config-inited", _serve_static)
    app.add_css_file("book.css")
    app.connect("doctree-resolved", _caption_alt_text)
    app.connect("doctree-resolved", _figure_sizes)
    # after napoleon (priority 500) has turned the numpydoc sections into fields
    app.connect("autodoc-process-docstring", _split_grouped_fields, priority=600)
    app.connect("html-page-context", _drop_thebe, priority=900)
    app.connect("html-page-context", _mend_body)
    # after sphinx-book-theme's header buttons (priority 501)
    app.connect("html-page-context", _executed_notebook_button, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

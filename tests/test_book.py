"""The book: notebooks committed clean, the build warning-free, every page sound in a
real browser with the network blocked."""

from __future__ import annotations

import html
import json
import os
import re
from pathlib import Path

import pytest
from build_book import toc_files
from conftest import BUILD, HTML, ROOT, SCREENSHOTS
from markup import ANCHOR_LINK, bib_keys, markdown
from prose_numbers import unglued_numbers

BOOK = ROOT / "book"


def notebooks() -> list[Path]:
    return sorted(p for p in BOOK.glob("*.ipynb"))


def test_every_toc_file_exists():
    for f in toc_files():
        candidates = [ROOT / f"{f}{s}" for s in (".ipynb", ".md")]
        assert any(c.exists() for c in candidates), f"_toc.yml names {f}, which does not exist"


def test_every_book_file_is_in_the_toc():
    listed = {str(ROOT / f) for f in toc_files()}
    for path in list(BOOK.glob("*.ipynb")) + list(BOOK.glob("*.md")):
        assert str(path.with_suffix("")) in listed, f"{path.name} is not in _toc.yml"


@pytest.mark.parametrize("nb", notebooks(), ids=lambda p: p.name)
def test_notebook_committed_without_outputs(nb: Path):
    cells = json.loads(nb.read_text())["cells"]
    for i, cell in enumerate(cells):
        if cell["cell_type"] == "code":
            assert not cell.get("outputs"), f"{nb.name} cell {i} has outputs: clear them"
            assert cell.get("execution_count") is None, f"{nb.name} cell {i} has a count"


@pytest.mark.parametrize("nb", notebooks(), ids=lambda p: p.name)
def test_notebook_has_one_parameters_cell(nb: Path):
    cells = json.loads(nb.read_text())["cells"]
    tagged = [c for c in cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(tagged) == 1, f"{nb.name} needs exactly one cell tagged 'parameters'"
    assert tagged[0]["cell_type"] == "code"
    index = cells.index(tagged[0])
    assert index <= 6, f"{nb.name}: the parameters cell should sit near the top"


def test_book_builds(book_build):
    out = book_build.stdout + book_build.stderr
    assert book_build.returncode == 0, f"jupyter-book build failed:\n{out[-6000:]}"
    assert "build succeeded" in out
    assert not re.search(r"WARNING:|ERROR:|CRITICAL:", out), out[-6000:]


@pytest.mark.parametrize("nb", notebooks(), ids=lambda p: p.name)
def test_prose_numbers_from_computations_are_glued(built_html, nb: Path):
    """A number of the text that a cell also prints is glued from that cell (issue 12)."""
    executed = BUILD / "jupyter_execute" / "book" / nb.name
    assert executed.exists(), f"the build did not execute {nb.name}"
    found = unglued_numbers(json.loads(executed.read_text()))
    assert not found, (
        f"{nb.name}: numbers in the prose equal a printed output; glue them from the "
        "cell that computes them (deltalib.notebook.glue, {eval}`glued(...)`), or, if they are the "
        "paper's or constants, list them in tests/prose_numbers.py LITERAL:\n"
        + "\n".join(f"  cell {i}: {t} in '...{a}...'" for i, t, a in found))


@pytest.mark.parametrize("nb", notebooks(), ids=lambda p: p.name)
def test_citations_read_in_the_notebook_as_in_the_book(built_html, nb: Path):
    """A citation is the link ``[(Author et al., year)](#key)`` (issue 14): the HTML book
    resolves it to the bibliography entry with sphinxcontrib-bibtex's label, JupyterLab
    shows the link's own text. The two must say the same."""
    keys = bib_keys()
    texts = [text for text, target in ANCHOR_LINK.findall(markdown(nb))
             if set(target.split(",")) <= keys]
    page = (built_html / "book" / (nb.stem + ".html")).read_text()
    labels = [re.sub(r"<[^>]+>", "", html.unescape(m)) for m in re.findall(
        r'<span class="bibtex-citation"[^>]*>(.*?)</span>', page, re.S)]
    assert [f"({lab.strip('[]')})" for lab in labels] == texts


def _pages() -> list[str]:
    return [f + ".html" for f in toc_files()] + ["genindex.html", "search.html"]


DESKTOP, PHONE = 1280, 390


@pytest.mark.parametrize("width", [DESKTOP, PHONE], ids=["desktop", "phone"])
@pytest.mark.parametrize("page", _pages())
def test_page_in_browser(page, width, browser, book_server):
    """Open a page offline, at desktop and phone width, and check what a reader sees."""
    problems: list[str] = []
    context = browser.new_context(viewport={"width": width, "height": 900})

    def route(r):
        if r.request.url.startswith(book_server):
            r.continue_()
        else:
            problems.append(f"network request to {r.request.url}")
            r.abort()

    context.route("**/*", route)
    pg = context.new_page()
    pg.on("pageerror", lambda exc: problems.append(f"JavaScript error: {exc}"))
    pg.on(
        "console",
        lambda msg: problems.append(f"console {msg.type}: {msg.text}")
        if msg.type == "error"
        else None,
    )
    failed: list[str] = []
    pg.on("requestfailed", lambda req: failed.append(req.url))
    pg.on("response", lambda resp: failed.append(f"{resp.url} (HTTP {resp.status})")
          if resp.status >= 400 else None)
    response = pg.goto(f"{book_server}/{page}", wait_until="load")
    assert response is not None and response.ok, f"{page}: HTTP {response and response.status}"
    # wait for MathJax to typeset, if the page has math
    has_math = pg.evaluate("document.querySelectorAll('.math').length > 0")
    if has_math:
        pg.wait_for_function(
            "window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=20000
        )
        pg.evaluate("MathJax.startup.promise")
        raw = pg.evaluate(
            "Array.from(document.querySelectorAll('.math'))"
            ".filter(e => !e.querySelector('mjx-container')).map(e => e.textContent.slice(0, 60))"
        )
        if raw:
            problems.append(f"math left untypeset: {raw[:5]}")
        errors = pg.evaluate(
            "Array.from(document.querySelectorAll('mjx-merror, [data-mjx-error]'))"
            ".map(e => e.getAttribute('data-mjx-error') || e.textContent)"
        )
        if errors:
            problems.append(f"MathJax errors: {errors[:5]}")
    pg.wait_for_load_state("networkidle")
    broken = pg.evaluate(
        "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
        ".map(i => i.src)"
    )
    if broken:
        problems.append(f"images that do not load: {broken}")
    shown_errors = pg.evaluate(
        "Array.from(document.querySelectorAll("
        "'.output.stderr, .output.traceback, .output.error, div.stderr, .traceback'))"
        ".map(e => e.textContent.slice(0, 200))"
    )
    if shown_errors:
        problems.append(f"error output shown to the reader: {shown_errors}")
    text = pg.inner_text("article") if pg.query_selector("article") else pg.inner_text("body")
    outputs = "\n".join(pg.eval_on_selector_all(
        "div.cell_output", "els => els.map(e => e.innerText)"))
    for marker, where in (("Traceback (most recent call last)", text),
                          ("Error: ", outputs), ("Warning: ", outputs),
                          ("Exception", outputs)):
        if marker in where:
            at = where.index(marker)
            problems.append(f"'{marker}' shown on the page: ...{where[at - 80: at + 120]}...")
    if failed:
        problems.append(f"requests that failed: {failed}")
    problems += _layout_problems(pg, width)
    # colours are the same at both widths: they are audited on desktop, and on a
    # phone only on the first page (for the chrome a phone alone shows)
    problems += _axe_problems(pg, contrast=width == DESKTOP or page == _pages()[0])
    if re.match(r"book/\d\d_", page):
        problems += _chapter_problems(pg)
    problems += _sidebar_problems(pg, width)
    # a full-page screenshot costs as much as loading the page: taken when the page
    # fails (to see why) or when asked for (DELTA_SCREENSHOTS=1, to look at the book)
    shot = SCREENSHOTS / f"{page.replace('/', '__')}-{width}.png"
    if problems or os.environ.get("DELTA_SCREENSHOTS") == "1":
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        pg.evaluate("window.scrollTo(0, 0)")
        pg.screenshot(path=str(shot), full_page=True)
    context.close()
    assert not problems, f"{page} (screenshot: {shot}):\n" + "\n".join(problems)


def _click_centre(pg, element) -> None:
    """Click with the mouse at the element's centre (what a reader does)."""
    box = element.bounding_box()
    pg.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)


def _chapter_problems(pg) -> list[str]:
    """A chapter has a figure, two exercises, and solutions hidden until opened."""
    problems = []
    figures = pg.evaluate("document.querySelectorAll('article img').length")
    if figures < 1:
        problems.append("a chapter needs at least one figure")
    exercises = pg.evaluate("document.querySelectorAll('div.exercise').length")
    if exercises < 2:
        problems.append(f"a chapter needs at least two exercises, found {exercises}")
    solutions = pg.query_selector_all("div.solution")
    if len(solutions) < exercises:
        problems.append(f"{exercises} exercises but only {len(solutions)} solutions")
    for sol in solutions:
        label = sol.get_attribute("id")
        if "dropdown" not in (sol.get_attribute("class") or ""):
            problems.append(f"solution {label} is not a dropdown")
            continue
        body = sol.query_selector("section")
        if body is None:
            problems.append(f"solution {label} has no body")
            continue
        if body.is_visible():
            problems.append(f"solution {label} is shown before it is opened")
            continue
        # a reader clicks the title, whose text is a link to the exercise: it must
        # open the solution, not jump to the exercise
        title = sol.query_selector(".admonition-title a") or sol.query_selector(
            ".admonition-title")
        if title is None:
            problems.append(f"solution {label} has no title")
            continue
        url = pg.url
        title.scroll_into_view_if_needed()
        _click_centre(pg, title)
        try:
            body.wait_for_element_state("visible", timeout=3000)
        except Exception:  # noqa: BLE001 - reported below
            problems.append(f"solution {label} does not open when its title is clicked")
        if pg.url != url:
            problems.append(f"clicking solution {label}'s title went to {pg.url}")
        _click_centre(pg, title)
        try:
            body.wait_for_element_state("hidden", timeout=3000)
        except Exception:  # noqa: BLE001 - reported below
            problems.append(f"solution {label} does not close on a second click")
    return problems


# Text nodes of the prose (outside code and math) that show TeX or a MyST role
# instead of rendering it; doubled parentheses around a reference; display equations
# wider than their box; a page wider than the window; images without a real alt
# text; check outputs that show a bare True/False.
_LAYOUT_JS = r"""
() => {
  const art = document.querySelector("article") || document.body;
  const skip = "pre, code, .math, mjx-container, script, style, .highlight, kbd, "
    + ".cell_input, .cell_output, .MathJax";
  const walker = document.createTreeWalker(art, NodeFilter.SHOW_TEXT);
  const raw = [];
  const texRe = /\\[A-Za-z]+|\{(eq|ref|doc|numref|cite|math|glue|term|py:\w+)\}`|\$[^$\s][^$]*\$/;
  const gluedRe = /\{eval\}`|glued\(["']/;  // an {eval} the build did not paste
  while (walker.nextNode()) {
    const n = walker.currentNode;
    if (n.parentElement && n.parentElement.closest(skip)) continue;
    if (texRe.test(n.textContent) || gluedRe.test(n.textContent)) {
      raw.push(n.textContent.trim().slice(0, 100));
    }
  }
  const doubled = [];
  art.querySelectorAll("a.reference").forEach(a => {
    const before = (a.previousSibling && a.previousSibling.textContent) || "";
    if (/\(\s*\(/.test(before.slice(-3) + a.textContent.slice(0, 1)))
      doubled.push(before.slice(-20) + a.textContent);
  });
  const wideEq = Array.from(art.querySelectorAll("div.math mjx-container[display='true']"))
    .filter(c => c.scrollWidth > c.clientWidth + 1)
    .map(c => (c.closest("div.math").id || "?") + ` (${c.scrollWidth} px in ${c.clientWidth})`);
  const badAlt = Array.from(art.querySelectorAll("img"))
    .filter(i => !i.alt.trim() || /\.(png|jpe?g|svg|gif)$|_images\//i.test(i.alt))
    .map(i => i.alt || i.src.slice(0, 60));
  const bare = Array.from(art.querySelectorAll("div.cell_output"))
    .filter(e => /^(True|False)$/.test(e.innerText.trim()))
    .map(e => e.closest(".cell") ? e.closest(".cell").innerText.slice(0, 80) : "?");
  return {raw, doubled, wideEq, badAlt, bare,
          overflow: document.documentElement.scrollWidth - window.innerWidth};
}
"""


def _layout_problems(pg, width) -> list[str]:
    found = pg.evaluate(_LAYOUT_JS)
    problems = []
    if found["raw"]:
        problems.append(f"raw TeX or MyST roles in the prose: {found['raw'][:5]}")
    if found["doubled"]:
        problems.append(f"references in doubled parentheses: {found['doubled'][:5]}")
    if width == DESKTOP and found["wideEq"]:
        problems.append(f"display equations wider than the column: {found['wideEq']}")
    if found["overflow"] > 0:
        problems.append(f"the page scrolls sideways by {found['overflow']} px at {width} px")
    if found["badAlt"]:
        problems.append(f"images without a real alt text: {found['badAlt'][:5]}")
    if found["bare"]:
        problems.append(f"check outputs showing a bare True/False: {found['bare'][:3]}")
    return problems


def _sidebar_problems(pg, width) -> list[str]:
    """The navigation opens from its button (a dialog on a phone, a fold on desktop)."""
    toggle = pg.query_selector("button.primary-toggle")
    if toggle is None or not toggle.is_visible():
        return [f"no visible button for the navigation at {width} px"]
    pg.evaluate("window.scrollTo(0, 0)")
    toggle.click()
    problems = []
    if width == PHONE:
        try:
            pg.wait_for_selector("#pst-primary-sidebar-modal[open] .bd-docs-nav",
                                 state="visible", timeout=3000)
        except Exception:  # noqa: BLE001 - reported below
            problems.append("the navigation does not open from its button on a phone")
        pg.keyboard.press("Escape")
    else:
        hidden = pg.evaluate("document.querySelector('#pst-primary-sidebar')"
                             ".classList.contains('pst-sidebar-hidden')")
        if not hidden:
            problems.append("the navigation button does not fold the sidebar on desktop")
        toggle.click()
    return problems


# Violations that belong to the theme or toolchain, not to the book, with the reason.
# (Each is matched by rule and by a CSS selector of the offending element.)
THEME_VIOLATIONS: dict[tuple[str, str], str] = {}


# One element for each distinct look of text on the page: an element with text of its
# own, rendered, keyed by its tag, classes, colour, font, text shadow, the opacity and
# the background colours and images behind it (up to the first opaque colour), and the
# positioning of its ancestors. Two elements with the same key have the same contrast,
# so axe's colour-contrast rule needs to see one of them.
_TEXT_LOOKS_JS = r"""
() => {
  const styles = new Map();
  const style = e => {
    let s = styles.get(e);
    if (!s) { s = getComputedStyle(e); styles.set(e, s); }
    return s;
  };
  const seen = new Set();
  const picked = [];
  for (const el of document.body.querySelectorAll("*")) {
    let text = false;
    for (const n of el.childNodes) {
      if (n.nodeType === Node.TEXT_NODE && n.textContent.trim()) { text = true; break; }
    }
    if (!text || !el.checkVisibility({visibilityProperty: true})) continue;
    const cs = style(el);
    const key = [el.tagName, el.className, cs.color, cs.fontSize, cs.fontWeight,
                 cs.textShadow];
    let opacity = 1;
    for (let a = el; a; a = a.parentElement) {
      const s = style(a);
      opacity *= parseFloat(s.opacity);
      if (s.position !== "static") key.push("position:" + s.position);
      if (s.backgroundImage !== "none") key.push("image:" + s.backgroundImage.slice(0, 80));
      const bg = s.backgroundColor;
      if (bg !== "rgba(0, 0, 0, 0)" && bg !== "transparent") {
        key.push(bg);
        if (!bg.startsWith("rgba")) break;  // opaque: nothing behind it shows
      }
    }
    key.push(opacity);
    const k = key.join("|");
    if (!seen.has(k)) { seen.add(k); picked.push(el); }
  }
  return picked;
}
"""

def _axe_problems(pg, contrast: bool = True) -> list[str]:
    """An axe-core audit of the page (axe served from the Python package, offline).

    The colour-contrast rule is axe's slowest: on the API page it took four fifths of
    the audit, checking 11 000 elements that share fewer than a hundred looks. It runs on
    one element of each distinct look of text (``_TEXT_LOOKS_JS``), the other rules on
    the whole page. ``contrast=False`` leaves out the rules on colour alone
    (color-contrast, link-in-text-block), for a page whose colours are audited at
    another width (they are the same at every width).
    """
    from axe_playwright_python.base import AXE_SCRIPT

    pg.evaluate(AXE_SCRIPT)
    # (no preload: axe would fetch the style sheets again, resolving their @import
    # against the page, which 404s)
    options = {"resultTypes": ["violations"], "preload": False,
               "rules": {"color-contrast": {"enabled": False},
                         "link-in-text-block": {"enabled": contrast}}}
    violations = pg.evaluate("options => axe.run(document, options)", options)["violations"]
    if contrast:
        violations += pg.evaluate(
            f"options => {{ const looks = ({_TEXT_LOOKS_JS})();"
            " return looks.length ? axe.run({include: looks}, options)"
            " : {violations: []}; }",
            {"resultTypes": ["violations"], "preload": False,
             "runOnly": {"type": "rule", "values": ["color-contrast"]}},
        )["violations"]
    problems = []
    for v in violations:
        if v["impact"] not in ("serious", "critical"):
            continue
        nodes = [n for n in v["nodes"]
                 if not any(v["id"] == rule and pg.evaluate(
                     "([t, s]) => { const e = document.querySelector(t);"
                     " return !!(e && e.closest(s)); }", [n["target"][0], where])
                     for rule, where in THEME_VIOLATIONS)]
        if nodes:
            problems.append(f"axe {v['impact']} {v['id']} ({v['help']}): "
                            + "; ".join(n["html"][:100] for n in nodes[:3]))
    return problems


def test_contrast_audit_finds_one_bad_look_among_many_good(browser):
    """The contrast audit on one element per look still finds text of too low contrast:
    a grey paragraph among 400 dark ones of the same class, pale text on a dark box
    among the same text on white, and a look whose first element is hidden."""
    good = "".join(f'<p class="x">Paragraph {i} <a href="#t">link</a></p>' for i in range(400))
    pg = browser.new_page()
    pg.set_content(
        '<html lang="en"><head><title>t</title></head><body><main><h1 id="t">Test</h1>'
        f"{good}"
        '<p class="x" style="color: #bbbbbb">pale paragraph</p>'
        '<div style="background: #333333"><p class="y" style="color: #555555">dim</p></div>'
        '<div style="background: #ffffff"><p class="y" style="color: #555555">fine</p></div>'
        # the first of a look hidden (a closed solution): the visible one is audited
        '<details><summary>open</summary><p class="z" style="color: #cccccc">shut</p>'
        '</details><p class="z" style="color: #cccccc">open pale</p>'
        "</main></body></html>")
    looks = pg.evaluate(f"() => ({_TEXT_LOOKS_JS})().map(e => e.textContent)")
    assert len(looks) < 10, looks  # 400 paragraphs and links of two looks
    problems = _axe_problems(pg)
    pg.close()
    assert len(problems) == 1 and "color-contrast" in problems[0], problems
    for text in ("pale paragraph", "dim", "open pale"):
        assert text in problems[0], problems
    assert "fine" not in problems[0] and "Paragraph" not in problems[0], problems


def _open(browser, book_server, page):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    context.route("**/*", lambda r: r.continue_() if r.request.url.startswith(book_server)
                  else r.abort())
    pg = context.new_page()
    pg.goto(f"{book_server}/{page}", wait_until="load")
    return context, pg


def test_search_works_offline(browser, book_server):
    context, pg = _open(browser, book_server, "search.html?q=inverse+kinematics")
    pg.wait_for_selector("ul.search li", timeout=20000)
    hits = pg.eval_on_selector_all("ul.search li a", "els => els.map(e => e.textContent)")
    context.close()
    assert any("Inverse kinematics" in h for h in hits), hits


def test_every_notebook_page_offers_its_notebook_for_download(built_html):
    """Each notebook page links its .ipynb and, beside it, the executed notebook.

    The theme writes both buttons into the page's HTML (no script adds them), so the
    built files are read directly, and each link is followed to the file it names.
    """
    from bs4 import BeautifulSoup

    missing = []
    for f in toc_files():
        if not (ROOT / f"{f}.ipynb").exists():
            continue
        page = built_html / f"{f}.html"
        soup = BeautifulSoup(page.read_text(), "html.parser")
        for css, what in (("a.btn-download-source-button", "source"),
                          ("a.btn-download-executed-notebook-button", "executed")):
            link = soup.select_one(css)
            href = link.get("href") if link else None
            if not href or not href.endswith(".ipynb"):
                missing.append(f"{f}: no download of the {what} notebook ({href})")
                continue
            target = (page.parent / href).resolve()
            if not target.is_file() or built_html.resolve() not in target.parents:
                missing.append(f"{f}: the {what} download {href} is not in the build")
                continue
            cells = json.loads(target.read_text())["cells"]
            has_outputs = any(c.get("outputs") for c in cells)
            # the source is the committed notebook (no outputs); the other, its run
            if has_outputs != (what == "executed"):
                missing.append(f"{f}: the {what} notebook {href} has"
                               f" {'outputs' if has_outputs else 'no outputs'}")
    assert not missing, "\n".join(missing)


def test_animations_play_in_the_static_html(browser, book_server):
    """The book's animations (pick-and-place, closed-loop step) are present and play."""
    found = []
    for f in toc_files():
        html = HTML / f"{f}.html"
        if not html.exists() or 'class="animation"' not in html.read_text():
            continue
        context, pg = _open(browser, book_server, f + ".html")
        for anim in pg.query_selector_all("div.animation"):
            img = anim.query_selector("img")
            assert img is not None, f"{f}: an animation without frames"
            anim.scroll_into_view_if_needed()
            first = img.get_attribute("src")
            anim.query_selector("button[onclick*='next_frame']").click()
            pg.wait_for_timeout(200)
            assert img.get_attribute("src") != first, f"{f}: the animation does not advance"
            found.append(f)
        context.close()
    assert len(found) >= 2, f"expected at least two animations in the book, found {found}"


def _bookfixes():
    import importlib
    import sys

    sys.path.insert(0, str(BOOK / "_ext"))
    try:
        return importlib.import_module("bookfixes")
    finally:
        sys.path.pop(0)


def test_alt_text_is_the_captions_first_sentence():
    alt_text = _bookfixes().alt_text
    assert alt_text("Energy of the robot.  Potential energy turns.") == "Energy of the robot."
    assert alt_text("No full stop here") == "No full stop here"
    long = alt_text("word " * 100, limit=50)
    assert len(long) <= 51 and long.endswith("…") and not long.startswith(" ")
    assert alt_text("") == ""


def test_grouped_attributes_become_one_field_per_name():
    split = _bookfixes().split_grouped_fields
    lines = [":ivar A, B, C: The model (B has shape", "             (n, 0)).",
             ":vartype A, B, C: ndarray", ":ivar gain: The gain."]
    out = split(lines)
    assert out[:2] == [":ivar A: The model (B has shape", "             (n, 0))."]
    assert ":ivar C: The model (B has shape" in out and ":vartype B: ndarray" in out
    assert out[-1] == ":ivar gain: The gain." and len(out) == 3 * 2 + 3 + 1
    assert split(out) == out


def test_accessible_body_mends_animation_and_citation_markup():
    fix = _bookfixes().accessible_body
    body = ('<img id="_anim_imgab12" src="x.png"><input id="_anim_sliderab12" type="range">'
            '<div role="list" class="citation-list">')
    out = fix(body)
    assert 'id="_anim_imgab12" alt="' in out
    assert 'id="_anim_sliderab12" aria-label="' in out
    assert 'role="list"' not in out
    assert fix(out) == out  # mending twice changes nothing
    kept = '<img id="_anim_imgcd" alt="mine">'
    assert fix(kept) == kept


def test_png_size_and_dpi_reads_matplotlibs_header(tmp_path):
    from matplotlib.figure import Figure  # no pyplot: the backend is left alone

    png_size_and_dpi = _bookfixes().png_size_and_dpi
    fig = Figure(figsize=(3, 2))
    for dpi in (100, 200):
        fig.savefig(tmp_path / f"f{dpi}.png", dpi=dpi)
        width, height, found = png_size_and_dpi((tmp_path / f"f{dpi}.png").read_bytes())
        assert (width, height) == (3 * dpi, 2 * dpi)
        assert found == pytest.approx(dpi, rel=1e-3)
    with pytest.raises(ValueError):
        png_size_and_dpi(b"GIF89a" + bytes(30))


def _alnum(text: str) -> str:
    return re.sub(r"[^0-9A-Za-z]", "", text)


@pytest.mark.parametrize("page", ["book/05_velocity_kinematics.html",
                                  "book/16_mpc_as_linear_controller.html"])
def test_chapter_prints_as_a_readable_pdf(browser, book_server, page):
    """Printed from the browser (Chromium's own PDF), a chapter keeps every character
    of its code and outputs (lines wrap, none is cut), shows no "Show code cell source"
    stub, and starts with its numbered title."""
    import io

    from pypdf import PdfReader

    context, pg = _open(browser, book_server, page)
    pg.wait_for_timeout(500)  # MathJax typesets
    lines = pg.eval_on_selector_all(
        "div.cell_input pre, div.cell_output pre",
        "els => els.map(e => e.innerText.split('\\n')"
        ".reduce((a, b) => b.length > a.length ? b : a, ''))")
    title = pg.eval_on_selector("article h1", "e => e.innerText")
    pg.emulate_media(media="print")
    pdf = pg.pdf(format="A4", margin={"top": "15mm", "bottom": "15mm", "left": "12mm",
                                       "right": "12mm"})
    context.close()
    reader = PdfReader(io.BytesIO(pdf))
    pages = [p.extract_text() or "" for p in reader.pages]
    text = _alnum("".join(pages))
    assert "Showcodecellsource" not in text and "Hidecodecellsource" not in text
    assert re.match(r"\d+\.", title.strip()), f"the title has no chapter number: {title!r}"
    assert _alnum(title) in _alnum("".join(pages[:1])), "the first page lacks the title"
    long_lines = [line for line in lines if len(line) > 60]
    assert long_lines, "expected some long code or output lines on this page"
    cut = [line for line in long_lines if _alnum(line[-20:]) and _alnum(line[-20:]) not in text]
    assert not cut, f"{len(cut)} long lines lose their end in print, e.g. {cut[:3]}"


def test_wide_figures_keep_readable_text_on_a_phone(browser, book_server):
    """At 390 px a wide figure keeps 640 px (its text about 9 px high) and scrolls in its
    own box, with the caption in the column; on a desktop it fits the column."""
    page = "book/16_mpc_as_linear_controller.html"
    for width in (PHONE, DESKTOP):
        context = browser.new_context(viewport={"width": width, "height": 900})
        pg = context.new_page()
        pg.goto(f"{book_server}/{page}", wait_until="load")
        found = pg.eval_on_selector_all("figure img.wide-figure", """els => els.map(img => {
            const box = img.closest('a') || img.parentElement;
            const cap = img.closest('figure').querySelector('figcaption');
            return {img: img.clientWidth, box: box.clientWidth,
                    overflow: getComputedStyle(box).overflowX,
                    caption: cap ? cap.getBoundingClientRect().right : 0,
                    column: img.closest('figure').getBoundingClientRect().right};
        })""")
        context.close()
        assert found, "chapter 16's pole-path figure should be a wide figure"
        for f in found:
            if width == PHONE:
                assert f["img"] == 640 and f["overflow"] == "auto" and f["box"] < 400, f
                assert f["caption"] <= f["column"] + 1, f
            else:
                assert f["img"] <= f["box"] + 1, f


def _code_column() -> int:
    """The notebooks' line length, from ``book/ruff.toml``: the characters of code the
    desktop code column shows (78 at 1280 px: 684 px at 8.43 px per character)."""
    import tomllib

    return tomllib.loads((BOOK / "ruff.toml").read_text())["line-length"]


def test_notebook_code_fits_the_code_column():
    """No code block scrolls sideways on a desktop: every line of every code cell, and
    of every ```python block in a markdown cell (the solutions), fits the column."""
    width = _code_column()
    assert width == 78
    fence = re.compile(r"^([ \t]*)```(?:python|py|ipython3?)[ \t]*\n(.*?)^\1```", re.M | re.S)
    too_long = []
    for nb in notebooks():
        for index, cell in enumerate(json.loads(nb.read_text())["cells"]):
            source = "".join(cell["source"])
            if cell["cell_type"] == "code":
                blocks = [source]
            elif cell["cell_type"] == "markdown":
                blocks = [m.group(2) for m in fence.finditer(source)]
            else:
                continue
            too_long += [f"{nb.name} cell {index} ({cell['cell_type']}), {len(line)} chars: "
                         f"{line.strip()[:60]}"
                         for block in blocks for line in block.splitlines() if len(line) > width]
    assert not too_long, (f"{len(too_long)} notebook code lines are wider than {width} "
                          "characters:\n" + "\n".join(too_long[:40]))


def test_notebook_code_is_ruff_formatted():
    """The notebooks' code cells are as ``ruff format`` leaves them at the book's line
    length (book/ruff.toml extends the project's settings); the check does not write."""
    import subprocess
    import sys

    ruff = Path(sys.executable).with_name("ruff")
    if not ruff.exists():
        pytest.skip(f"ruff is not installed beside {sys.executable}")
    result = subprocess.run([str(ruff), "format", "--check", "book/"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, f"ruff format --check book/:\n{result.stdout[-3000:]}"


@pytest.mark.parametrize("nb", notebooks(), ids=lambda p: p.name)
def test_figures_have_at_most_two_panels_across(nb: Path):
    """Dense figures are stacked (issue 13): three panels across shrink the text below
    readable at the column's width."""
    code = "\n".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"]
                     if c["cell_type"] == "code")
    wide = re.findall(r"subplots\(\s*\d+\s*,\s*([3-9]|\d\d)\b|ncols\s*=\s*([3-9]|\d\d)\b"
                      r"|add_subplot\(\s*\d+\s*,\s*([3-9]|\d\d)\s*,", code)
    assert not wide, f"{nb.name}: a figure with {wide[0]} panels across; stack it"

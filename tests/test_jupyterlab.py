"""The notebooks as students open them: a real JupyterLab (and the classic Notebook 7)
started from this environment, driven in Chromium like a student does (open a chapter,
Run All, look at it), on copies of the notebooks.

Each chapter fails on: raw MyST markup in a rendered markdown cell, a glued value that
Run All did not compute, a figure caption without its number, a solution visible
before it is opened, an error or anything on stderr in an output, a console error of
the page, an animation without its picture (or one that does not play on the first
click), a widget that cannot be displayed after the notebook is saved and reopened, a
Run All that does not finish in 120 s. Screenshots go to
``_build/screenshots/jupyterlab/``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
import warnings
from pathlib import Path

import pytest
from conftest import ROOT, SCREENSHOTS
from markup import bib_keys, equation_labels, labels, markdown
from PIL import Image
from playwright.sync_api import TimeoutError as PlaywrightTimeout

BOOK = ROOT / "book"
SHOTS = SCREENSHOTS / "jupyterlab"
RUN_ALL_TIMEOUT_S = 120

# Marks of MyST source that must not survive rendering: roles, fences of directives,
# directive options, labels of equations and targets, and Sphinx-only role bodies.
RAW_MYST = re.compile(
    r"\{[a-z][\w:-]*\}`|^\s*:{3,}|^\s*`{3,}\{|^:(label|class|name):|\$\$|^\([\w-]+\)=\s*$"
    r"|~deltalib\.|<deltalib\.",
    re.MULTILINE,
)
# What jupyterlab-myst logs for a link to a target outside the notebook.
LINK_OUTSIDE = re.compile(r'No target for internal reference "#([\w,-]+)" was found\.')
# What it logs, while the cells render one by one, for a reference to a label of a
# cell it has not rendered yet (a figure referred to above it); the reference is
# resolved once that cell renders: the rendered page is checked for what stays
# unresolved ("Cross Reference Not Found").
FORWARD = re.compile(r"Cross reference target was not found: ([\w-]+)")
# JupyterLab 4.6's cell toolbar measures a rendered markdown cell through
# ``inputArea.renderedInput``, which a jupyterlab-myst cell does not have yet when the
# notebook opens: one TypeError in the console, nothing visible (the toolbar works).
TOOLBAR_MEASURE = re.compile(r"^page error: TypeError: .*\n\s+at \w+\._markdownOverlapsToolbar ")
# Notebook 7.6.6's keyboard-shortcut settings handler reads the schema of a plugin it
# does not have, once, while the settings load: the same with no extension of this book
# (jupyterlab-myst disabled, no shipped settings), and nothing visible.
SHORTCUTS_SCHEMA = re.compile(
    r"^page error: TypeError: Cannot read properties of undefined \(reading 'schema'\)\n"
    r"\s+at \S+/static/notebook/notebook_core\.")

def _link_targets_outside(chapter: str) -> set[str]:
    """Link targets that only the HTML book resolves: citations and other chapters' equations.

    jupyterlab-myst resolves references among the markdown cells of one notebook, so
    the chapters cite as ``[(Author, year)](#key)`` and point to another chapter's
    equation as ``[(chapter N)](#label)``: JupyterLab shows the link's text (and logs
    that it has no target), the HTML book resolves the target. Roles ({eq}, {numref},
    {ref}) point inside the chapter (tests/test_notebook_markup.py), so an unresolved
    role is an error here.
    """
    targets = bib_keys()
    for nb in BOOK.glob("*.ipynb"):
        if nb.stem != chapter:
            targets |= equation_labels(markdown(nb))
    return targets


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _jupyter_server(app: str, workdir: Path):
    """Start ``jupyter lab`` or ``jupyter notebook`` on a copy of the book's notebooks.

    Everything the server writes (runtime files, settings, workspaces) goes to
    ``workdir``; yields ``(base_url, token)``.
    """
    assert not workdir.resolve().is_relative_to(ROOT), "work on a copy, outside the repository"
    book = workdir / "book"
    shutil.copytree(BOOK, book, ignore=shutil.ignore_patterns("_build", ".ipynb_checkpoints"))
    port, token = _free_port(), uuid.uuid4().hex
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env.update(
        JUPYTER_RUNTIME_DIR=str(workdir / "runtime"),
        JUPYTER_CONFIG_DIR=str(workdir / "config"),
        JUPYTERLAB_SETTINGS_DIR=str(workdir / "settings"),
        JUPYTERLAB_WORKSPACES_DIR=str(workdir / "workspaces"),
        PYDEVD_DISABLE_FILE_VALIDATION="1",
    )
    module = {"lab": "jupyterlab", "notebook": "notebook"}[app]
    cmd = [sys.executable, "-m", module, "--no-browser", f"--ServerApp.port={port}",
           "--ServerApp.port_retries=0", "--ServerApp.ip=127.0.0.1",
           f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={workdir}",
           "--expose-app-in-browser"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")
    log = (workdir / "server.log").open("w")
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                pytest.fail(f"jupyter {app} exited:\n{(workdir / 'server.log').read_text()}")
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail(f"jupyter {app} did not start in 60 s")
                time.sleep(0.3)
        yield base, token
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    with _jupyter_server("lab", tmp_path_factory.mktemp("lab")) as server:
        yield server


@pytest.fixture(scope="module")
def classic(tmp_path_factory):
    with _jupyter_server("notebook", tmp_path_factory.mktemp("notebook")) as server:
        yield server


class Student:
    """A page of Chromium on one notebook, recording the page's console errors."""

    def __init__(self, browser, base: str, token: str, app: str, chapter: str):
        self.app, self.chapter = app, chapter
        self.context = browser.new_context(viewport={"width": 1280, "height": 900})
        # nothing but the local server: a page that calls out is a fault
        self.context.route("**/*", lambda r: r.continue_()
                           if r.request.url.startswith(base) else r.abort())
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text)
                     if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"page error: {e.stack or e}"))
        self.path = f"book/{chapter}.ipynb"
        # each page its own fresh workspace: no tabs restored from another chapter
        where = f"lab/workspaces/{uuid.uuid4().hex}/tree" if app == "lab" else "notebooks"
        self.url = f"{base}/{where}/{self.path}?token={token}"
        # in the page, NB() is this chapter's notebook panel, whichever tab is current
        self.context.add_init_script(
            "window.NB = () => { const app = window.jupyterapp; if (!app) return null;"
            " for (const w of app.shell.widgets('main')) {"
            f"   if (w.context && w.context.path === '{self.path}') return w; }}"
            " return null; };")

    def open(self) -> None:
        self.page.goto(self.url, wait_until="load")
        self.page.wait_for_function(
            """() => { const nb = window.NB();
                       const k = nb && nb.sessionContext && nb.sessionContext.session
                                 && nb.sessionContext.session.kernel;
                       return k && k.status === 'idle'
                              && nb.content.widgets.length === nb.content.model.cells.length; }""",
            timeout=90_000)
        self.page.wait_for_timeout(1500)  # let the markdown cells render
        # every markdown cell rendered by jupyterlab-myst, as a student sees it before
        # pressing Run All (on a loaded machine this takes a while)
        with contextlib.suppress(PlaywrightTimeout):
            self.page.wait_for_function(
                """() => window.NB().content.widgets.every(w => w.model.type !== 'markdown'
                           || (w.node.querySelector('.myst') || {}).textContent)""",
                timeout=60_000, polling=250)

    def rerun_uncomputed(self) -> list[int]:
        """Run again (Shift+Enter, as the instructors page advises) each markdown cell
        that still shows a ``glued(...)`` expression after Run All; return their indices.

        jupyterlab-myst evaluates a cell's expressions from the notebook-wide parse of
        the markdown. When Run All reaches a cell before that parse has caught up (seen
        on a loaded 2-core machine), the cell keeps showing the expression's code; one
        more run of the cell computes it.
        """
        stale = self.page.evaluate(
            """() => window.NB().content.widgets.map((w, i) => [w, i])
                 .filter(([w, i]) => w.model.type === 'markdown' && Array.from(
                   w.node.querySelectorAll('.myst code'))
                   .some(c => c.textContent.startsWith('glued(')))
                 .map(([w, i]) => i)""")
        for i in stale:
            self.page.evaluate(
                f"""() => {{ const nb = window.NB(); nb.content.activeCellIndex = {i};
                            window.jupyterapp.commands.execute('notebook:run-cell'); }}""")
        if stale:
            with contextlib.suppress(PlaywrightTimeout):
                self.page.wait_for_function(
                    """() => !Array.from(document.querySelectorAll('.myst code'))
                               .some(c => c.textContent.startsWith('glued('))""",
                    timeout=30_000, polling=250)
            self.page.wait_for_timeout(1000)
        return stale

    def run_all(self) -> float:
        t0 = time.monotonic()
        self.page.evaluate(
            """() => { window.__runAll = 'running';
                       window.jupyterapp.shell.activateById(window.NB().id);
                       window.jupyterapp.commands.execute('notebook:run-all-cells')
                         .then(r => { window.__runAll = String(r); },
                               e => { window.__runAll = 'error: ' + e; }); }""")
        self.page.wait_for_function(
            """() => { const s = window.NB().sessionContext.session;
                       return window.__runAll !== 'running' && s && s.kernel
                              && s.kernel.status === 'idle'; }""",
            timeout=RUN_ALL_TIMEOUT_S * 1000, polling=250)
        # the values of {eval}`glued(...)` arrive after their cell has run (one kernel
        # request per markdown cell): give a loaded machine time, then check them
        with contextlib.suppress(PlaywrightTimeout):
            self.page.wait_for_function(
                """() => !Array.from(document.querySelectorAll('.myst code'))
                           .some(c => c.textContent.startsWith('glued('))""",
                timeout=30_000, polling=250)
        self.page.wait_for_timeout(1000)
        return time.monotonic() - t0

    def cells(self) -> list[dict]:
        return self.page.evaluate(
            """() => window.NB().content.widgets.map((w, i) => ({
                 i, type: w.model.type,
                 count: w.model.type === 'code' ? w.model.executionCount : null,
                 outputs: w.model.type === 'code' ? w.model.outputs.toJSON() : [],
                 rendered: w.model.type === 'markdown'
                   ? (w.node.querySelector('.myst') || {textContent: null}).textContent : null,
                 figure: w.model.type === 'markdown'
                   && !!w.node.querySelector('.myst figure.fig-figure'),
                 unresolved: Array.from(w.node.querySelectorAll(
                     '.myst [title="Cross Reference Not Found"], '
                     + '.myst [title="Citation Not Found"]'))
                   .map(e => e.textContent),
                 failed: Array.from(w.node.querySelectorAll(
                     '.myst [data-mime-type="application/vnd.jupyter.stderr"]'))
                   .map(e => e.textContent),
               }))""")

    def shot(self, name: str, cell: int | None = None) -> Path:
        if cell is not None:
            # twice: cells above change height as the view reaches them
            for _ in range(2):
                self.page.evaluate(
                    f"window.NB().content.widgets[{cell}]"
                    ".node.scrollIntoView({block: 'start'})")
                self.page.wait_for_timeout(800)
        SHOTS.mkdir(parents=True, exist_ok=True)
        path = SHOTS / f"{self.app}_{self.chapter}_{name}.png"
        self.page.screenshot(path=str(path))
        return path

    def close(self) -> None:
        self.context.close()


def _cell_problems(cells: list[dict]) -> list[str]:
    problems = []
    for c in cells:
        if c["type"] == "code":
            if c["count"] is None:
                problems.append(f"cell {c['i']} did not run")
            for out in c["outputs"]:
                if out["output_type"] == "error":
                    problems.append(f"cell {c['i']} raised {out['ename']}: {out['evalue']}")
                elif out.get("name") == "stderr":
                    problems.append(f"cell {c['i']} wrote to stderr: {out['text'][:300]!r}")
                elif "Error displaying widget" in json.dumps(out.get("data", {})):
                    problems.append(f"cell {c['i']}: a widget could not be displayed")
        elif c["type"] == "markdown":
            if c["rendered"] is None:
                problems.append(f"markdown cell {c['i']} is not rendered by jupyterlab-myst")
                continue
            raw = sorted({m.group(0).strip() for m in RAW_MYST.finditer(c["rendered"])})
            if raw:
                problems.append(f"markdown cell {c['i']} shows raw MyST: {raw}")
            # {eval}`glued("...")` shows its code until the cell is run (Run All does)
            uncomputed = re.findall(r"glued\([^)]*\)", c["rendered"])
            if uncomputed:
                problems.append(f"markdown cell {c['i']} shows values it did not compute: "
                                f"{uncomputed[:3]}")
            if c["failed"]:
                problems.append(f"markdown cell {c['i']}: computing its values failed: "
                                f"{c['failed'][:3]}")
            if c["unresolved"]:
                problems.append(f"markdown cell {c['i']} shows unresolved references: "
                                f"{c['unresolved'][:3]}")
            if re.search(r"^Figure\s\d+:", c["rendered"].strip()) is None and c["figure"]:
                problems.append(f"markdown cell {c['i']}: its figure has no 'Figure n:' caption")
    return problems


def _console_problems(errors: list[str], chapter: str, app: str) -> list[str]:
    """Console errors, except links to targets only the HTML build can resolve."""
    outside = _link_targets_outside(chapter)
    own = labels(markdown(BOOK / f"{chapter}.ipynb"))
    problems = []
    for text in errors:
        if TOOLBAR_MEASURE.match(text) or (app == "notebook" and SHORTCUTS_SCHEMA.match(text)):
            continue
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if lines and all(
                ((m := LINK_OUTSIDE.fullmatch(ln.strip()))
                 and set(m.group(1).split(",")) <= outside)
                or ((m := FORWARD.fullmatch(ln.strip())) and m.group(1) in own)
                for ln in lines):
            continue
        problems.append(f"console: {text[:600]}")
    return problems


def _solution_problems(pg, chapter: str) -> list[str]:
    """Every solution of the chapter is rendered folded, its body not visible."""
    source = "".join("".join(c["source"]) for c in json.loads(
        (BOOK / f"{chapter}.ipynb").read_text())["cells"] if c["cell_type"] == "markdown")
    expected = len(re.findall(r"^:{3,}\{solution\}", source, re.MULTILINE))
    found = pg.evaluate(
        """() => Array.from(document.querySelectorAll('details.myst-exercise'))
             .filter(d => d.querySelector('summary').textContent.startsWith('Solution'))
             .map(d => ({open: d.open, visible: d.querySelector('.details-body')
                          .checkVisibility({contentVisibilityAuto: false})
                          && d.querySelector('.details-body').getClientRects().length > 0}))""")
    problems = []
    if len(found) != expected:
        problems.append(f"{expected} solutions in the notebook, {len(found)} rendered folded")
    problems += [f"solution {k + 1} is open before the student opens it"
                 for k, s in enumerate(found) if s["open"] or s["visible"]]
    return problems


def _animation_problems(student: Student) -> list[str]:
    """Each animation shows its first frame without a click and plays on the first."""
    pg, problems = student.page, []
    n = pg.evaluate("document.querySelectorAll('div.animation').length")
    if n == 0:
        return ["no animation after Run All"]
    for k in range(n):
        anim = pg.query_selector_all("div.animation")[k]
        anim.evaluate("a => a.scrollIntoView({block: 'center'})")
        pg.wait_for_timeout(1500)
        img = anim.query_selector("img")
        box = img.bounding_box()
        loaded = img.evaluate("i => i.complete && i.naturalWidth > 0")
        if not loaded or box is None or box["width"] < 100 or box["height"] < 100:
            problems.append(f"animation {k + 1} shows no picture (box {box}, loaded {loaded})")
        else:
            # what is painted, not only laid out: a drawing has many colours, a blank few
            painted = Image.open(io.BytesIO(img.screenshot())).convert("RGB")
            colours = painted.getcolors(maxcolors=1 << 16)
            if colours is not None and len(colours) < 20:
                problems.append(f"animation {k + 1}: its picture is blank on screen")
        student.shot(f"animation{k + 1}")
        first = img.get_attribute("src")
        anim.query_selector("button[title='Play']").click()
        pg.wait_for_timeout(1500)
        if img.get_attribute("src") == first:
            problems.append(f"animation {k + 1} does not play on the first click")
        anim.query_selector("button[title='Pause']").click()
    return problems


LAB_CHAPTERS = {
    # chapter: (has widgets, has an animation)
    "03_inverse_kinematics": (True, False),
    "13_nonlinear_mpc": (False, True),
    "14_end_effector_tracking": (False, True),
    "16_mpc_as_linear_controller": (False, False),  # a theory chapter: markup and figures
}


def _student_session(browser, server, app: str, chapter: str) -> list[str]:
    widgets, animated = LAB_CHAPTERS[chapter]
    student = Student(browser, *server, app, chapter)
    try:
        student.open()
        student.shot("opened")
        seconds = student.run_all()
        rerun = student.rerun_uncomputed()
        if rerun:  # in the warnings summary: how often the race happens
            warnings.warn(f"{app} {chapter}: after Run All, markdown cells {rerun} showed "
                          "glued(...) and were run once more", stacklevel=1)
        cells = student.cells()
        problems = _cell_problems(cells)
        problems += _solution_problems(student.page, chapter)
        first_solution = next((c["i"] for c in cells if c["type"] == "markdown"
                               and (c["rendered"] or "").startswith("Solution to")), None)
        student.shot("solution-folded", first_solution)
        if animated:
            problems += _animation_problems(student)
        if widgets:
            explorer = next(c["i"] for c in cells if any(
                "application/vnd.jupyter.widget-view+json" in o.get("data", {})
                for o in c["outputs"]))
            student.shot("explorer", explorer)
            n_sliders = student.page.evaluate(
                "document.querySelectorAll('.widget-slider, .jupyter-widget-slider').length")
            if n_sliders < 3:
                problems.append(f"the explorer shows {n_sliders} sliders, not 3")
            # save, stop the kernel and open the notebook again, as the next lesson does
            student.page.evaluate(
                """async () => { const nb = window.NB();
                                 await nb.context.save();
                                 await nb.sessionContext.shutdown(); }""")
            student.open()
            student.page.wait_for_timeout(3000)
            student.shot("reopened", explorer)
            text = student.page.evaluate("document.body.innerText")
            if "Error displaying widget" in text:
                problems.append("reopened after saving, a widget shows 'Error displaying widget'")
        problems += _console_problems(student.errors, chapter, app)
        student.shot("end")
    finally:
        student.close()
    assert not problems, f"{app} {chapter} (Run All {seconds:.0f} s):\n" + "\n".join(problems)
    return problems


@pytest.mark.parametrize("chapter", list(LAB_CHAPTERS))
def test_chapter_in_jupyterlab(browser, lab, chapter):
    _student_session(browser, lab, "lab", chapter)


def test_chapter_in_the_classic_notebook(browser, classic):
    _student_session(browser, classic, "notebook", "03_inverse_kinematics")


@pytest.mark.parametrize("nb", sorted(BOOK.glob("*.ipynb")), ids=lambda p: p.name)
def test_notebook_committed_without_widget_state(nb: Path):
    # JupyterLab saves widget state into the notebook's metadata (the shipped setting
    # that lets a student's saved chapter reopen without widget errors); the book's own
    # notebooks are committed without it, like without outputs
    content = json.loads(nb.read_text())
    assert "widgets" not in content.get("metadata", {}), (
        f"{nb.name} carries saved widget state: remove metadata.widgets")
    # nor the values jupyterlab-myst computed for {eval} when the cells were run
    assert not [c for c in content["cells"] if "user_expressions" in c.get("metadata", {})], (
        f"{nb.name} carries computed inline values: remove the cells' user_expressions")


def test_the_classroom_settings_are_installed():
    # pip install -r requirements.txt puts them where JupyterLab and Notebook 7 read
    # default settings; without them a reopened chapter shows widget errors
    shipped = json.loads((ROOT / "jupyter-settings" / "delta-book.json").read_text())
    installed = Path(sys.prefix) / "share/jupyter/lab/settings/overrides.d/delta-book.json"
    assert installed.exists(), "run pip install -r requirements.txt (installs jupyter-settings)"
    assert json.loads(installed.read_text()) == shipped, "reinstall: pip install ./jupyter-settings"
    assert shipped["@jupyter-widgets/jupyterlab-manager:plugin"]["saveState"] is True

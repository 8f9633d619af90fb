"""Shared fixtures: the built book, a local web server over it, and a browser."""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import executions
import pytest
from hypothesis import settings

# CI is reproducible: the same examples on every run (a failure can be replayed);
# local runs draw new examples each time and keep exploring.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))  # the tests import tools/ (build_book, ...)
sys.path.insert(0, str(ROOT / "book" / "_ext"))  # and the book's extensions
import kernel_channels  # noqa: E402  (book/_ext/)

# DELTA_BUILD_DIR names another ``_build`` folder to build into and test (its parent
# is given to ``--path-output``), e.g. to keep a development build apart.
BUILD = Path(os.environ.get("DELTA_BUILD_DIR") or ROOT / "_build").resolve()
HTML = BUILD / "html"
SCREENSHOTS = BUILD / "screenshots"
# the README's build command (tools/build_book.py: the notebooks the execution cache
# lacks executed in parallel, then jupyter-book build . -W -n --keep-going)
BUILD_COMMAND = ["python", "tools/build_book.py", "-W", "-n", "--keep-going"]
if BUILD != (ROOT / "_build").resolve():
    BUILD_COMMAND += ["--path-output", str(BUILD.parent)]
#: The build's execution cache (``execute_notebooks: cache``) and the markers of the
#: notebooks nbmake has finished in a run (see tests/executions.py).
EXECUTION_CACHE = BUILD / ".jupyter_cache"
NBMAKE_DONE = BUILD / ".nbmake-done"

# Every kernel of the suite (nbmake's, the variants', the build's, JupyterLab's) runs in
# the environment the book build gives its own: no MPLBACKEND (with Agg a kernel shows
# no figure) and no debugger warning about frozen modules on stderr.
os.environ.pop("MPLBACKEND", None)
os.environ["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"


def pytest_configure(config):
    # nbmake's runs go to the build's execution cache: each chapter is executed once
    executions.record_nbmake_runs(EXECUTION_CACHE, NBMAKE_DONE)
    # nbmake's and the variants' nbclient read a kernel's reply when it arrives, not at
    # the cell's timeout after a widget cell (book/_ext/kernel_channels.py says why)
    kernel_channels.poll_in_slices()


# The order in which the two workers take the tests (``--dist loadgroup`` hands them
# out one by one in this order): the notebooks under nbmake first, then the book
# build (which renders their outputs), then the other long tests, then the checks of
# the built pages (by then the build is done, so no worker waits for it), and the
# short unit tests last, to even out the two workers' ends (a unit test marked
# ``long`` goes with the long runs: at the end it would keep one worker busy alone).
def _stage(item) -> int:
    if Path(str(item.fspath)).suffix == ".ipynb":
        return 0
    if item.nodeid.endswith("::test_book_builds"):
        return 1
    if (Path(str(item.fspath)).name in ("test_notebook_variants.py", "test_jupyterlab.py")
            or item.get_closest_marker("long") is not None):
        return 2
    if "built_html" in getattr(item, "fixturenames", ()):
        return 3
    return 4


def pytest_collection_modifyitems(config, items):
    stages: list[list] = [[] for _ in range(5)]
    for item in items:
        stages[_stage(item)].append(item)
    for long_runs in (stages[0], stages[2]):  # the later (longer) chapters first
        long_runs.sort(key=lambda item: item.nodeid, reverse=True)
    items[:] = [item for stage in stages for item in stage]


def _run_dir(tmp_path_factory, worker_id: str) -> Path:
    """A directory private to this test run and shared by its xdist workers."""
    base = tmp_path_factory.getbasetemp()
    return base if worker_id == "master" else base.parent


@pytest.fixture(scope="session")
def book_build(request, tmp_path_factory, worker_id) -> subprocess.CompletedProcess:
    """Build the whole book once per test run (for all workers), warnings as errors.

    The build renders the notebooks nbmake has already run from its execution cache
    (it waits for those of this session not finished yet) and executes the rest itself.

    Set ``DELTA_BOOK_PREBUILT=1`` to reuse an existing ``_build/html`` (or the one
    in ``DELTA_BUILD_DIR``) while working on the browser tests (never in CI).
    """
    if os.environ.get("DELTA_BOOK_PREBUILT") == "1" and (HTML / "index.html").exists():
        return subprocess.CompletedProcess(BUILD_COMMAND, 0, "prebuilt", "")
    def build() -> subprocess.CompletedProcess:
        # the notebooks nbmake runs in this session (each worker collects them all)
        notebooks = sorted({Path(str(item.fspath)).name for item in request.session.items
                            if Path(str(item.fspath)).suffix == ".ipynb"})
        still = executions.wait_for_done(NBMAKE_DONE, notebooks)
        executions.forget_other_runs(NBMAKE_DONE)
        result = subprocess.run(
            [sys.executable, *BUILD_COMMAND[1:]], cwd=ROOT, capture_output=True, text=True,
            timeout=3000,
        )
        if still:
            result.stdout += f"\n(tests: nbmake had not finished {still} after 15 min)"
        return result

    return executions.shared_once(_run_dir(tmp_path_factory, worker_id), "book_build", build)


@pytest.fixture(scope="session")
def built_html(book_build) -> Path:
    """The directory of the built HTML; fails if the build did."""
    if book_build.returncode != 0:
        pytest.fail(
            "the book build failed, see test_book_builds for its output", pytrace=False
        )
    return HTML


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - signature from the base class
        pass


@pytest.fixture(scope="session")
def book_server(built_html):
    """Serve the built book on 127.0.0.1 (a random free port)."""
    handler = functools.partial(_QuietHandler, directory=str(built_html))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
    "--disable-quic",
]


@pytest.fixture(scope="session")
def browser():
    """Debian's Chromium, headless, driven by Playwright."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.fail(
            "the browser test needs Debian's chromium on the PATH: apt-get install chromium",
            pytrace=False,
        )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()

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

import pytest
from hypothesis import settings

# CI is reproducible: the same examples on every run (a failure can be replayed);
# local runs draw new examples each time and keep exploring.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parents[1]
# DELTA_BUILD_DIR names another ``_build`` folder to build into and test (its parent
# is given to ``--path-output``), e.g. to keep a development build apart.
BUILD = Path(os.environ.get("DELTA_BUILD_DIR") or ROOT / "_build").resolve()
HTML = BUILD / "html"
SCREENSHOTS = BUILD / "screenshots"
BUILD_COMMAND = ["jupyter-book", "build", ".", "-W", "-n", "--keep-going"]
if BUILD != (ROOT / "_build").resolve():
    BUILD_COMMAND += ["--path-output", str(BUILD.parent)]


@pytest.fixture(scope="session")
def book_build() -> subprocess.CompletedProcess:
    """Build the whole book once per test session, warnings as errors.

    Set ``DELTA_BOOK_PREBUILT=1`` to reuse an existing ``_build/html`` (or the one
    in ``DELTA_BUILD_DIR``) while working on the browser tests (never in CI).
    """
    if os.environ.get("DELTA_BOOK_PREBUILT") == "1" and (HTML / "index.html").exists():
        return subprocess.CompletedProcess(BUILD_COMMAND, 0, "prebuilt", "")
    exe = shutil.which("jupyter-book") or str(Path(sys.executable).with_name("jupyter-book"))
    # (no MPLBACKEND here: the kernels inherit it, and with Agg no figure is shown)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"
    return subprocess.run(
        [exe, *BUILD_COMMAND[1:]], cwd=ROOT, capture_output=True, text=True, env=env,
        timeout=3000,
    )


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

"""The suite executes each chapter once: nbmake's run is the one the book build renders.

``pytest`` executes every notebook under nbmake (``book/*.ipynb``) and builds the book,
which executes every notebook again unless the build's execution cache
(``_build/.jupyter_cache``, jupyter-cache, what ``execute_notebooks: cache`` reads)
already holds it. So that the suite does not pay for every chapter twice, each
notebook that nbmake runs without error is stored in that cache, keyed as myst-nb
keys it: the committed notebook (its code, cell metadata and kernelspec) with the
outputs of nbmake's run. The build then renders those outputs and executes only what
the cache lacks (a notebook nbmake has not run, or one it ran and failed). A cold
build outside the suite executes everything itself, as the README says.

The kernels run as the build's do: in ``book/``, the same timeout, and an environment
without ``MPLBACKEND`` (conftest removes it: with Agg a kernel shows no figure).

Under pytest-xdist the build runs once for all workers: the first worker that needs
it builds while holding a lock, and the others read its result (:func:`shared_once`).
Before building, it waits until nbmake has finished every notebook it runs in this
session, on either worker (:func:`wait_for_done`), so that their outputs are in the
cache when the build reads it. (No deadlock: conftest hands out the notebooks before
the build, so the notebooks left are queued on, or running on, the other worker.)
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import nbformat


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (created if missing), shared by the xdist workers."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def with_outputs_of(source: nbformat.NotebookNode,
                    executed: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """The committed notebook ``source`` with the outputs of its run ``executed``.

    Only the code cells' outputs and execution counts are taken: the execution adds
    timing to each cell's metadata, and jupyter-cache hashes cell metadata, so the
    executed notebook itself would never match the one the build reads.

    Raises
    ------
    ValueError
        If the two notebooks do not have the same cells in the same order.
    """
    if ([(c.cell_type, c.source) for c in source.cells]
            != [(c.cell_type, c.source) for c in executed.cells]):
        raise ValueError("the executed notebook's cells are not the committed notebook's")
    nb = nbformat.from_dict(source)
    for cell, ran in zip(nb.cells, executed.cells, strict=True):
        if cell.cell_type == "code":
            cell.outputs = ran.outputs
            cell.execution_count = ran.execution_count
    return nb


def store(cache_dir: Path, path: Path, executed: nbformat.NotebookNode,
          seconds: float | None = None) -> None:
    """Put the run ``executed`` of the notebook file ``path`` in the build's cache."""
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    nb = with_outputs_of(nbformat.read(path, as_version=4), executed)
    data = {} if seconds is None else {"execution_seconds": seconds}
    with _locked(cache_dir.with_name(cache_dir.name + ".lock")):
        get_cache(str(cache_dir)).cache_notebook_bundle(
            CacheBundleIn(nb, str(path), data=data), check_validity=False, overwrite=True)


def run_id() -> str:
    """This test run's id, the same in all its xdist workers (without xdist, the one
    process that runs every test: its pid, so that no earlier run's markers count)."""
    return os.environ.get("PYTEST_XDIST_TESTRUNUID", f"local-{os.getpid()}")


def mark_done(markers: Path, path: Path) -> None:
    """Record that nbmake has finished the notebook ``path`` in this run (pass or fail)."""
    markers.mkdir(parents=True, exist_ok=True)
    (markers / f"{path.name}.{run_id()}").touch()


def wait_for_done(markers: Path, names: list[str], timeout: float = 900.0) -> list[str]:
    """Wait until nbmake has finished each notebook of ``names`` in this run.

    Returns the names still not finished at ``timeout`` (s), e.g. after a worker
    crashed; the build then executes those itself.
    """
    deadline = time.monotonic() + timeout
    while True:
        left = [n for n in names if not (markers / f"{n}.{run_id()}").exists()]
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.5)


def forget_other_runs(markers: Path) -> None:
    """Remove the markers earlier runs left (one file per notebook and run)."""
    if markers.is_dir():
        for marker in markers.iterdir():
            if not marker.name.endswith(f".{run_id()}"):
                marker.unlink(missing_ok=True)


def record_nbmake_runs(cache_dir: Path, markers: Path) -> None:
    """Make nbmake store each notebook it runs without error in the build's cache.

    nbmake has no hook for its result, so its ``NotebookRun.execute`` is wrapped
    (nbmake is pinned in requirements.txt; ``tests/test_executions.py`` checks that the
    wrapped method is still there).
    """
    from nbmake import nb_run

    original = nb_run.NotebookRun.execute
    if getattr(original, "stores_in_cache", False):
        return

    def execute(self):
        start = time.perf_counter()
        try:
            result = original(self)
            if result.error is None:
                store(cache_dir, Path(self.filename), result.nb,
                      time.perf_counter() - start)
        finally:
            mark_done(markers, Path(self.filename))
        return result

    execute.stores_in_cache = True
    nb_run.NotebookRun.execute = execute


def shared_once(state_dir: Path, name: str,
                make: Callable[[], subprocess.CompletedProcess]
                ) -> subprocess.CompletedProcess:
    """``make()`` once for every xdist worker of this run; the others get its result.

    ``state_dir`` must be private to this test run (and shared by its workers).
    """
    result_file = state_dir / f"{name}.json"
    with _locked(state_dir / f"{name}.lock"):
        if result_file.exists():
            done = json.loads(result_file.read_text())
            return subprocess.CompletedProcess(**done)
        result = make()
        result_file.write_text(json.dumps({
            "args": result.args, "returncode": result.returncode,
            "stdout": result.stdout, "stderr": result.stderr}))
        return result

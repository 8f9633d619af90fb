"""tests/executions.py: nbmake's runs are what the book build renders, and the build
runs once for all workers."""

from __future__ import annotations

import os
import subprocess
import threading
import time
from pathlib import Path

import executions
import nbformat
import pytest
from jupyter_cache import get_cache

BOOK = Path(__file__).resolve().parents[1] / "book"


def _ran(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """What a run gives: outputs, counts, and (as nbclient records) timing metadata."""
    ran = nbformat.from_dict(nb)
    count = 0
    for cell in ran.cells:
        if cell.cell_type == "code":
            count += 1
            cell.execution_count = count
            cell.outputs = [nbformat.v4.new_output(
                "stream", name="stdout", text=f"cell {count}\n")]
            cell.metadata["execution"] = {"iopub.execute_input": "2026-12-23T12:00:00Z"}
    return ran


@pytest.mark.parametrize("chapter", ["01_introduction.ipynb", "16_mpc_as_linear_controller.ipynb"])
def test_a_stored_run_is_the_one_the_build_finds_for_the_committed_chapter(tmp_path, chapter):
    path = BOOK / chapter
    committed = nbformat.read(path, as_version=4)
    executions.store(tmp_path / "cache", path, _ran(committed), seconds=1.5)
    # what myst-nb does with execute_notebooks: cache (myst_nb/core/execute/cache.py)
    cache = get_cache(str(tmp_path / "cache"))
    record = cache.match_cache_notebook(nbformat.read(path, as_version=4))
    assert record.data["execution_seconds"] == 1.5
    _, merged = cache.merge_match_into_notebook(nbformat.read(path, as_version=4))
    outputs = [c.outputs for c in merged.cells if c.cell_type == "code"]
    assert outputs and all(o[0]["text"] == f"cell {i}\n" for i, o in enumerate(outputs, 1))
    # and a changed chapter is not matched: the build executes it
    code = next(c for c in reversed(committed.cells) if c.cell_type == "code")
    code.source += "\nprint('a student changed this')"
    with pytest.raises(KeyError):
        cache.match_cache_notebook(committed)


def test_outputs_are_taken_only_from_a_run_of_the_same_cells():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1")])
    other = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 2")])
    with pytest.raises(ValueError, match="not the committed notebook's"):
        executions.with_outputs_of(nb, _ran(other))
    out = executions.with_outputs_of(nb, _ran(nb))
    assert out.cells[0].outputs[0]["text"] == "cell 1\n"
    assert "execution" not in out.cells[0].metadata  # the committed metadata is kept


def test_nbmake_runs_are_recorded():
    # conftest wraps nbmake's NotebookRun.execute; an nbmake upgrade that renames it
    # must fail here, not silently execute every chapter twice
    from nbmake.nb_run import NotebookRun

    assert getattr(NotebookRun.execute, "stores_in_cache", False)


def test_shared_once_makes_its_result_once_and_hands_it_to_the_others(tmp_path):
    calls = []

    def make():
        calls.append(1)
        time.sleep(0.2)
        return subprocess.CompletedProcess(["build"], 0, "out", "err")

    results = []
    threads = [threading.Thread(target=lambda: results.append(
        executions.shared_once(tmp_path, "b", make))) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1
    assert [(r.returncode, r.stdout, r.stderr) for r in results] == [(0, "out", "err")] * 3


def test_the_build_waits_until_nbmake_has_finished_every_notebook(tmp_path, monkeypatch):
    markers = tmp_path / "done"
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "run-a")
    assert executions.wait_for_done(markers, []) == []  # nbmake is not in the session
    names = ["01_introduction.ipynb", "02_delta_robot.ipynb"]
    executions.mark_done(markers, BOOK / names[0])
    assert executions.wait_for_done(markers, names, timeout=0.0) == names[1:]
    done = []
    waiter = threading.Thread(target=lambda: done.append(
        executions.wait_for_done(markers, names, timeout=30)))
    waiter.start()
    time.sleep(0.3)
    assert not done  # still waiting for the second
    executions.mark_done(markers, BOOK / names[1])
    waiter.join()
    assert done == [[]]
    # an earlier run's markers do not count, and the build clears them away
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "run-b")
    assert executions.wait_for_done(markers, names, timeout=0.0) == names
    executions.mark_done(markers, BOOK / names[0])
    executions.forget_other_runs(markers)
    assert sorted(p.name for p in markers.iterdir()) == [f"{names[0]}.run-b"]


def test_without_xdist_the_run_is_this_process(monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_TESTRUNUID", raising=False)
    assert executions.run_id() == f"local-{os.getpid()}"

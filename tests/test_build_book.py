"""tools/build_book.py: the README's build command executes the notebooks in parallel
into the cache the book build reads, and leaves failures to the build."""

from __future__ import annotations

import sys
from pathlib import Path

import build_book  # tools/ (conftest puts it on the path)
import nbformat
import pytest
from jupyter_cache import get_cache

ROOT = Path(__file__).resolve().parents[1]


def _notebook(path: Path, code: str) -> Path:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, path)
    return path


def test_the_notebooks_are_the_table_of_contents_ones():
    found = build_book.book_notebooks()
    # every notebook of book/ is in the table of contents (test_book checks it)
    assert sorted(found) == sorted((ROOT / "book").glob("*.ipynb"))
    assert found[0].name == "setup_check.ipynb" and found[-1].name == "errata.ipynb"
    assert [p.name for p in found][1:19] == sorted(p.name for p in found[1:19])


@pytest.mark.parametrize(("args", "where"), [
    ([], ROOT / "_build"),
    (["-W", "--path-output", "/tmp/elsewhere"], Path("/tmp/elsewhere/_build")),
    (["--path-output=/tmp/b"], Path("/tmp/b/_build")),
])
def test_the_cache_is_where_jupyter_book_keeps_it(args, where):
    assert build_book.cache_dir(args) == (where / ".jupyter_cache").resolve()


def test_execute_caches_what_runs_and_leaves_failures_to_the_build(tmp_path, capsys):
    good = _notebook(tmp_path / "b_good.ipynb", "print(6 * 7)")
    bad = _notebook(tmp_path / "a_bad.ipynb", "1 / 0")
    cache_path = tmp_path / "cache"
    failed = build_book.execute([good, bad], cache_path, jobs=2, timeout=60,
                                allow_errors=False)
    assert failed == ["a_bad.ipynb"]
    out = capsys.readouterr().out
    assert "executing 2 of 2 notebooks, 2 at a time" in out
    assert "ZeroDivisionError" in out  # the reason is shown, the build reports it again
    # the cache holds the good one's outputs, keyed as the build reads it
    _, merged = get_cache(str(cache_path)).merge_match_into_notebook(
        nbformat.read(good, as_version=4))
    assert merged.cells[0].outputs[0]["text"] == "42\n"
    with pytest.raises(KeyError):
        get_cache(str(cache_path)).match_cache_file(str(bad))
    # a second run executes only what is missing
    build_book.execute([good], cache_path, jobs=2, timeout=60, allow_errors=False)
    assert "all 1 notebooks are in the cache" in capsys.readouterr().out


def test_suite_stages_sums_worker_seconds_by_kind(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "suite_stages", ROOT / "benchmarks" / "suite_stages.py")
    stages = importlib.util.module_from_spec(spec)
    sys.modules["suite_stages"] = stages  # (its dataclass looks itself up there)
    spec.loader.exec_module(stages)
    log = tmp_path / "suite.log"
    log.write_text("\n".join([
        "============================== slowest durations ===============================",
        "30.00s call     book/15_real_time.ipynb::15_real_time.ipynb",
        "50.50s setup    tests/test_book.py::test_book_builds",
        "12.00s call     tests/test_book.py::test_page_in_browser[book/api.html-desktop]",
        "3.00s call     tests/test_book.py::test_page_in_browser[intro.html-phone]",
        "1.25s teardown tests/test_jupyterlab.py::test_chapter_in_jupyterlab[13_nonlinear_mpc]",
        "2.00s call     tests/test_mpc.py::test_something",
        "0.50s call     tests/test_notebook_variants.py::test_notebook_runs_with_changed_"
        "parameters[14_end_effector_tracking.ipynb]",
        "== 7 passed in 99.0s ==",
    ]))
    assert stages.worker_seconds(log) == {
        "book build": 50.5, "notebooks (nbmake)": 30.0, "page checks": 15.0,
        "other tests": 2.0, "JupyterLab and Notebook 7": 1.25, "changed parameters": 0.5}

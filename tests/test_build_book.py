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


# book/_ext/kernel_channels.py: a kernel channel waits for a message in short slices, so
# that a reply whose arrival signal was used up is read within one slice.
class _Socket:
    """A stand-in for a ZMQ socket: ready after ``ready_after`` polls, on a fake clock."""

    def __init__(self, clock: list[float], ready_after: int | None):
        self.clock, self.ready_after, self.polls = clock, ready_after, []

    async def poll(self, timeout_ms):
        self.polls.append(timeout_ms)
        if self.ready_after is not None and len(self.polls) > self.ready_after:
            return 1
        self.clock[0] += timeout_ms / 1000  # nothing came: the whole slice went by
        return 0


def _run(coroutine):
    """Run a coroutine to its end in a thread of its own (this thread may already run
    an event loop, left by an earlier test of the same worker)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coroutine).result()


def _channel(monkeypatch, ready_after):
    import types

    import kernel_channels

    clock = [0.0]
    monkeypatch.setattr(kernel_channels.time, "monotonic", lambda: clock[0])

    async def recv():
        return {"msg_type": "execute_reply"}

    return types.SimpleNamespace(socket=_Socket(clock, ready_after), _recv=recv), clock


@pytest.mark.parametrize("timeout", [None, 120.0])
def test_a_reply_is_read_within_a_slice_of_its_arrival(monkeypatch, timeout):
    import kernel_channels

    channel, clock = _channel(monkeypatch, ready_after=7)
    msg = _run(kernel_channels._get_msg_in_slices(channel, timeout))
    assert msg == {"msg_type": "execute_reply"}
    # it was found by the eighth poll, 3.5 s in, not at the end of a 120 s poll
    assert len(channel.socket.polls) == 8 and clock[0] == pytest.approx(3.5)
    assert max(channel.socket.polls) <= kernel_channels.SLICE * 1000


def test_an_empty_channel_raises_empty_after_the_same_timeout(monkeypatch):
    from queue import Empty

    import kernel_channels

    channel, clock = _channel(monkeypatch, ready_after=None)
    with pytest.raises(Empty):
        _run(kernel_channels._get_msg_in_slices(channel, 2.2))
    # 0.5 + 0.5 + 0.5 + 0.5 + 0.2 s (a millisecond may go to rounding)
    assert clock[0] == pytest.approx(2.2, abs=2e-3)
    assert channel.socket.polls[:4] == [500] * 4 and 2199 <= sum(channel.socket.polls) <= 2200


def test_the_suite_build_and_sphinx_read_replies_in_slices(tmp_path):
    import kernel_channels
    from jupyter_client.channels import AsyncZMQSocketChannel

    # this process (conftest), as nbmake's and the variants' executions see it
    assert AsyncZMQSocketChannel.get_msg is kernel_channels._get_msg_in_slices
    kernel_channels.restore()
    try:
        assert AsyncZMQSocketChannel.get_msg is not kernel_channels._get_msg_in_slices
        # the build's workers: executing a notebook puts it back in place
        nb = _notebook(tmp_path / "n.ipynb", "print(1)")
        _, ok, _, _ = build_book._execute_one(str(tmp_path / "c"), str(nb), 60, False)
        assert ok and AsyncZMQSocketChannel.get_msg is kernel_channels._get_msg_in_slices
        # the Sphinx extension, for a plain jupyter-book build
        kernel_channels.restore()
        sys.path.insert(0, str(ROOT / "book" / "_ext"))
        import bookfixes

        bookfixes._read_replies_when_they_arrive()
        assert AsyncZMQSocketChannel.get_msg is kernel_channels._get_msg_in_slices
    finally:
        kernel_channels.poll_in_slices()

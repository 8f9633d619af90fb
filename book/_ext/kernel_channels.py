"""A kernel's reply is read when it arrives, not at the cell's timeout (nbclient and widgets).

When a notebook is executed without a browser (the book build, nbmake, the tests'
executions), nbclient stands in for the browser's Output widget: when the kernel shows
something inside one (``ipywidgets.interact`` does, for the explorers of chapters 3 and
12), nbclient sends the widget's new state back to the kernel on the shell channel. It
sends it while another of its coroutines waits on that same channel for the cell's
reply. The ZMQ socket's file descriptor signals arrivals by edge, and the send can use
up the edge of a reply that has just come in, so the waiting poll sees nothing until
its timeout runs out (120 s for the book and nbmake, 180 s for the tests' variants);
then a last check finds the reply and the execution goes on as if nothing had
happened. Four of five executions of the book's 20 notebooks, two at a time, lost
120 s this way (chapter 3 took 136 s instead of 14-17 s, chapter 12 149-158 s instead
of 40 s). It is nbclient issue 312 (open; its pull request 311 changes nbclient's
widget code, and its reviewer would rather fix the channel). A notebook of eight
``interact`` cells run 12 times, two at a time, waited out its 20 s timeout in 5 runs
without this module and in none with it.

:func:`poll_in_slices` fixes the channel, from outside: jupyter_client's asynchronous
channel waits for a message in slices of at most half a second, each ending with the
check that finds a message whose edge was lost. A message that is waiting is returned
as before; an empty channel raises ``queue.Empty`` after the same timeout as before.
It is written by hand because no released version of nbclient, jupyter_client or
pyzmq fixes it; remove it when one does (the test in ``tests/test_build_book.py``
shows what it must keep doing).
"""

from __future__ import annotations

import time
from queue import Empty
from typing import Any

from jupyter_client.channels import AsyncZMQSocketChannel

#: The longest wait of one poll, in seconds.
SLICE = 0.5

_ORIGINAL = AsyncZMQSocketChannel.get_msg


async def _get_msg_in_slices(
    self: AsyncZMQSocketChannel, timeout: float | None = None
) -> dict[str, Any]:
    """``AsyncZMQSocketChannel.get_msg``, waiting in slices of at most :data:`SLICE`."""
    assert self.socket is not None
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        left = SLICE if deadline is None else min(SLICE, max(0.0, deadline - time.monotonic()))
        if await self.socket.poll(int(left * 1000)):
            return await self._recv()
        if deadline is not None and time.monotonic() >= deadline:
            raise Empty


def poll_in_slices() -> None:
    """Make every asynchronous kernel channel of this process wait in slices.

    Idempotent; affects only this process (and the processes it forks later).
    """
    AsyncZMQSocketChannel.get_msg = _get_msg_in_slices  # type: ignore[method-assign]


def restore() -> None:
    """Undo :func:`poll_in_slices` (for the tests)."""
    AsyncZMQSocketChannel.get_msg = _ORIGINAL  # type: ignore[method-assign]

"""A bound on the CPU and wall time one request's breeding may take.

The API's caps estimate a step's cost from the population and the generations
asked for, but what a generation costs also grows with the trees (three in mode
axes, hundreds of nodes when they start deep): a step within the estimate took a
minute, found from outside.  So the engine also stops itself: ``with limit(s):``
around a call makes ``check()`` raise ``TooMuchWork`` once the calling thread has
used more than ``s`` seconds of CPU, or ``s`` seconds have passed on the wall clock.
The CPU bound says what a request costs; the wall bound says how long it holds a
thread: with four threads a worker on two cores, eight heavy requests each took
80 s to spend 10 s of CPU, and the health check waited as long (found from outside).
The limit lives in a context variable for the call only: nothing outlives the request.
"""

from __future__ import annotations

import contextvars
import time
from collections.abc import Iterator
from contextlib import contextmanager

from .errors import TooMuchWork

# [end in thread CPU seconds, the limit, calls until the clocks are read again, end on
# the monotonic clock]: the CPU clock is a system call (about 1 us), and check() runs
# once a node evaluated.
_DEADLINE: contextvars.ContextVar[list | None] = contextvars.ContextVar("shapebreeder_work_deadline", default=None)
EVERY = 32


@contextmanager
def limit(seconds: float | None) -> Iterator[None]:
    """Within the block, ``check()`` stops work past ``seconds`` of this thread's CPU
    time or of the wall clock (None: no limit)."""
    token = _DEADLINE.set(None if seconds is None
                          else [time.thread_time() + seconds, seconds, 0, time.monotonic() + seconds])
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def check() -> None:
    """Raise TooMuchWork if the current limit has passed (the clock is read every
    EVERY calls)."""
    deadline = _DEADLINE.get()
    if deadline is None:
        return
    if deadline[2] > 0:
        deadline[2] -= 1
        return
    deadline[2] = EVERY
    if time.thread_time() > deadline[0] or time.monotonic() > deadline[3]:
        raise TooMuchWork(deadline[1])

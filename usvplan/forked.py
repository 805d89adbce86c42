"""Independent computations run side by side in forked processes, where that is safe.

The chart-aware layout lays two lane directions in full and keeps the
shorter route; each takes seconds, and neither needs the other. On a
machine with two cores they run at once: the first in this process, the
others in children forked from it, which share its memory (the grid
world is not copied or pickled) and send back only their result.

Forking is only done where it is safe and useful: on a platform with
``fork``, with more than one core available to the process, from a
process running a single thread (a fork copies no other thread, and a lock
one of them held would stay locked in the child) and not itself a daemon
(a fleet's worker process on Dask), and not where the environment variable
``USVPLAN_FORK`` is ``0`` (a process pool's workers set it when the pool
alone fills the cores). Otherwise the tasks run one after the other.
Whatever happens in a child (an error, a kill), its task is run again here,
so the result, and any error raised, is the one a sequential run gives.
A child takes none of the parent's signal handlers: the parent stops it
with SIGTERM (when the parent fails or is stopped itself) and it dies
quietly; an interrupt is left to the parent.

Tasks that race to the least of something can share a :class:`SharedLeast`:
each offers its result when done, and the others, reading it, may stop
early once theirs cannot be the least.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any, TypeVar

T = TypeVar("T")

#: How long a child that has sent its result is given to exit, seconds.
EXIT_WAIT_S = 10.0
#: The environment variable that, set to ``0``, keeps every task in this process.
FORK_ENV = "USVPLAN_FORK"
#: The signals held while a child starts.
_HELD = {signal.SIGTERM, signal.SIGINT}


class SharedLeast:
    """The least of the values offered so far (``inf`` before any), seen by children forked after it is made.

    Where tasks may be forked (:func:`can_fork`), the value lives in shared
    memory, behind a lock; otherwise (or where no shared memory can be
    had) in this object, and a child's offer is not seen here: the tasks
    then only stop early less often.
    """

    def __init__(self) -> None:
        self._shared: Any = None
        if can_fork():
            try:
                self._shared = multiprocessing.get_context("fork").Value("d", math.inf)
            except OSError:
                pass
        self._local = math.inf

    def offer(self, value: float) -> None:
        """Keep ``value`` if it is less than the least so far."""
        if self._shared is None:
            self._local = min(self._local, value)
            return
        with self._shared.get_lock():
            self._shared.value = min(self._shared.value, value)

    def get(self) -> float:
        """The least value offered so far, in this process or any other sharing it."""
        return self._local if self._shared is None else float(self._shared.value)


def usable_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def fork_available() -> bool:
    """Whether this platform and machine allow it at all: the ``fork`` start method and two cores."""
    return "fork" in multiprocessing.get_all_start_methods() and usable_cores() > 1


def can_fork() -> bool:
    """Whether tasks may run in forked children here, now (see the module's description)."""
    return (
        fork_available()
        and os.environ.get(FORK_ENV) != "0"
        and threading.active_count() == 1
        and not multiprocessing.current_process().daemon
    )


def share_cores(processes: int) -> None:
    """In one of ``processes`` processes running at once: fork no more where they alone fill the cores.

    Each fork would add a process, so ``processes`` plans laying their
    directions side by side would run ``2 * processes`` on the machine's
    cores, with no gain where the cores are already busy (and twice the memory).
    """
    if 2 * processes > usable_cores():
        os.environ[FORK_ENV] = "0"


def side_by_side(tasks: Sequence[Callable[[], T]], workers: int = 2) -> list[T]:
    """Each task's result, in order; up to ``workers`` of them computed at once.

    Parameters
    ----------
    tasks
        Functions of no argument whose results can be pickled. They must
        not depend on each other's side effects: a child's are lost.
    workers
        How many run at once, this process included (1: one after the other).
    """
    if workers < 2 or len(tasks) < 2 or not can_fork():
        return [task() for task in tasks]
    out: list[T] = []
    for k in range(0, len(tasks), workers):
        out += _batch(tasks[k : k + workers])
    return out


def _batch(tasks: Sequence[Callable[[], T]]) -> list[T]:
    ctx = multiprocessing.get_context("fork")
    children = []
    try:
        for task in tasks[1:]:
            recv, send = ctx.Pipe(duplex=False)
            # Held until the child has its own handlers (a stop sent at once waits for them).
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
            proc = ctx.Process(target=_child, args=(task, send, mask), daemon=True)
            try:
                proc.start()
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            send.close()
            children.append((proc, recv))
        first = tasks[0]()
        out = [first] + [_result(task, recv) for task, (_, recv) in zip(tasks[1:], children)]
        for proc, _ in children:
            # It has sent its result; what is left is its exit (a child that hangs there is stopped below).
            proc.join(timeout=EXIT_WAIT_S)
        return out
    finally:
        for proc, recv in children:
            recv.close()
            if proc.is_alive():
                proc.terminate()
            proc.join()


def _child(task: Callable[[], Any], send: Connection, mask: set[signal.Signals]) -> None:
    # The parent's handlers are not the child's: it is stopped by the parent (SIGTERM, quietly),
    # and an interrupt is the parent's to handle.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    # Nothing escapes: the parent runs a failed task again, and raises its error there.
    try:
        send.send(("ok", task()))
    except BaseException:
        try:
            send.send(("failed", None))
        except BaseException:
            pass
    finally:
        send.close()


def _result(task: Callable[[], T], recv: Connection) -> T:
    try:
        status, value = recv.recv()
    except (EOFError, OSError):
        status, value = "failed", None
    return value if status == "ok" else task()

"""Tasks side by side in forked children: the results a sequential run gives, whatever a child does."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import threading
import time

import pytest

from usvplan import forked
from usvplan.forked import SharedLeast, can_fork, fork_available, side_by_side

from .conftest import single_threaded

needs_fork = pytest.mark.skipif(not fork_available(), reason="forking needs two cores and the fork start method")


def _pid() -> int:
    return os.getpid()


@needs_fork
@single_threaded
def test_the_tasks_after_the_first_run_in_children() -> None:
    parent = os.getpid()
    pids = side_by_side([_pid, _pid, _pid, _pid])
    assert pids[0] == parent and pids[2] == parent
    assert pids[1] != parent and pids[3] != parent


@needs_fork
@single_threaded
def test_the_least_offered_in_a_child_is_seen_here_while_it_runs() -> None:
    least = SharedLeast()

    def watch() -> float:
        # This process's task: it waits for what the child offers (the child's result comes later).
        give_up = time.monotonic() + 30.0
        while least.get() == float("inf") and time.monotonic() < give_up:
            time.sleep(0.01)
        return least.get()

    def offer() -> float:
        least.offer(7.0)
        least.offer(9.0)
        return 0.0

    assert side_by_side([watch, offer]) == [7.0, 0.0]
    least.offer(3.0)
    assert least.get() == 3.0


def test_the_least_is_kept_where_nothing_is_forked(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(forked, "can_fork", lambda: False)
    least = SharedLeast()
    assert least.get() == float("inf")
    for value in (5.0, 2.0, 4.0):
        least.offer(value)
    assert least.get() == 2.0


def test_results_come_back_in_order_and_equal_a_sequential_run() -> None:
    tasks = [lambda k=k: [k] * k for k in range(5)]
    assert side_by_side(tasks) == [task() for task in tasks] == [[k] * k for k in range(5)]


@needs_fork
@single_threaded
def test_a_task_failing_in_its_child_is_run_again_here() -> None:
    parent = os.getpid()

    def only_here() -> str:
        if os.getpid() != parent:
            raise RuntimeError("in the child")
        return "here"

    def killed_there() -> str:
        if os.getpid() != parent:
            os._exit(3)
        return "again"

    assert side_by_side([_pid, only_here]) == [parent, "here"]
    assert side_by_side([_pid, killed_there]) == [parent, "again"]


def test_an_error_is_raised_as_a_sequential_run_raises_it() -> None:
    def fails() -> int:
        raise ValueError("the task's own error")

    with pytest.raises(ValueError, match="the task's own error"):
        side_by_side([_pid, fails])


def test_no_fork_beside_another_thread_or_with_one_worker() -> None:
    parent = os.getpid()
    assert side_by_side([_pid, _pid], workers=1) == [parent, parent]
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert not can_fork()
        assert side_by_side([_pid, _pid]) == [parent, parent]
    finally:
        stop.set()
        other.join()


@needs_fork
@single_threaded
def test_children_are_stopped_quietly_when_the_parent_fails(capfd: pytest.CaptureFixture[str]) -> None:
    def handler(signum: int, frame: object) -> None:
        # Were a child to keep it, it would say so and sleep on, and the parent would wait for it.
        os.write(2, b"the parent's handler ran\n")

    def slow() -> int:
        time.sleep(60)
        return 1

    def fails() -> int:
        raise ValueError("the first task fails")

    before = signal.signal(signal.SIGTERM, handler)
    try:
        t = time.monotonic()
        with pytest.raises(ValueError, match="first task"):
            side_by_side([fails, slow])
        assert time.monotonic() - t < 30
    finally:
        signal.signal(signal.SIGTERM, before)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "handler" not in err


def test_processes_that_fill_the_cores_fork_no_more(monkeypatch: pytest.MonkeyPatch) -> None:
    # Set through monkeypatch first, so that what share_cores sets is undone after the test.
    monkeypatch.setenv(forked.FORK_ENV, "1")
    monkeypatch.setattr(forked, "usable_cores", lambda: 4)
    forked.share_cores(2)
    assert os.environ[forked.FORK_ENV] == "1"
    assert forked.can_fork() == (threading.active_count() == 1)
    forked.share_cores(3)
    assert os.environ.get(forked.FORK_ENV) == "0"
    assert not forked.can_fork()
    parent = os.getpid()
    assert side_by_side([_pid, _pid]) == [parent, parent]


def _may_fork_in_worker(_: int) -> tuple[bool, str | None]:
    return forked.can_fork(), os.environ.get(forked.FORK_ENV)


@needs_fork
def test_a_pool_of_plans_as_many_as_the_cores_does_not_fork_within(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(forked.FORK_ENV, raising=False)
    workers = forked.usable_cores()
    ctx = multiprocessing.get_context("forkserver")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx, initializer=forked.share_cores, initargs=(workers,)) as pool:
        assert list(pool.map(_may_fork_in_worker, range(workers))) == [(False, "0")] * workers
    # This process is not one of them.
    assert os.environ.get(forked.FORK_ENV) is None

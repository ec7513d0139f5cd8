"""The sim-time executor: a job reads what held when it was submitted;
its foreground: a worker gives way to the control loop's tick, for a
bounded time."""

from __future__ import annotations

import threading
from contextvars import ContextVar

from core.jobs import Foreground, SimTimeExecutor


def _worker(fg: Foreground, passed: threading.Event) -> threading.Thread:
    def run() -> None:
        fg.give_way()
        passed.set()
    t = threading.Thread(target=run)
    t.start()
    return t


def test_a_worker_waits_at_its_yield_point_while_the_loop_holds_the_foreground() -> None:
    fg, passed = Foreground(), threading.Event()
    with fg.hold():
        t = _worker(fg, passed)
        assert not passed.wait(0.01)
    assert passed.wait(1.0)
    t.join()
    assert fg.waits == 1


def test_a_free_foreground_costs_a_worker_no_wait_and_a_held_one_at_most_its_bound() -> None:
    fg, passed = Foreground(), threading.Event()
    _worker(fg, passed).join()
    assert passed.is_set() and fg.waits == 0
    passed.clear()
    with fg.hold():  # a loop that waits for its worker inside a tick is slowed, never deadlocked
        t = _worker(fg, passed)
        assert passed.wait(20 * Foreground.MAX_WAIT_S)
        t.join()


def test_a_job_reads_the_context_as_it_was_when_submitted() -> None:
    """The loop moves on while a job waits for the worker: what the job
    reads of its context (the controller's snapshot) is as of the request,
    so a run does not depend on how soon the worker got to it."""
    scene: ContextVar[str] = ContextVar("scene")
    executor, go = SimTimeExecutor(clock=lambda: 0.0), threading.Event()
    try:
        scene.set("as asked")
        job = executor.submit("check", lambda: (go.wait(1.0), scene.get())[1])
        scene.set("stepped on")  # the loop's next control step, before the worker reads it
        go.set()
        assert job.result() == "as asked"
        assert executor.submit("check", scene.get).result() == "stepped on"
    finally:
        executor.close()

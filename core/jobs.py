"""The one sim-time executor: background work (memory queries, internal
simulator checks, repairs, arm motion plans) runs in a worker thread so no
tick waits for it.

Runs are reproducible: a job's result becomes visible at a fixed sim-time
latency after it was submitted, never earlier, whatever the wall clock did;
the caller's loop calls `settle()` between ticks, which waits for any job
due by now (the tick itself never waits). A job runs in a copy of the
context it was submitted from (`contextvars`), so what it reads there is
what held when it was asked for, however far the loop has gone since.
"""

from __future__ import annotations

import contextvars
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

#: Seconds between Python's thread switches for a process that runs the
#: executive: OMPL calls back into Python for every collision check, and at
#: the default 5 ms a busy control loop makes each callback wait a whole
#: interval (a 10x slower planner).  Set by the CLI and the batch's workers
#: for their own processes; the library never sets it.
SWITCH_INTERVAL_S = 0.0002

T = TypeVar("T")

#: Sim seconds from submitting a job to seeing its result, per kind (the
#: executive's defaults; the robot's motion planner has its own).
LATENCY_S: Mapping[str, float] = {"memory": 0.3, "internal simulation": 0.2, "repair": 0.4}
DEFAULT_LATENCY_S = 0.2


class Foreground:
    """The control loop's priority over its workers.

    Python runs one thread at a time, and a worker busy with an arm plan or
    a geometric check takes turns with the loop every switch interval, so
    a tick with a job in flight took two to four times its own CPU time.
    While the loop holds the foreground (`hold()`, around a tick), worker
    code that reaches a yield point (`give_way()`: each collision check and
    inverse-kinematics solve of the planning copy) waits, then goes on.
    Only wall time changes: results still appear at their sim-time
    latencies.  The wait is bounded (`MAX_WAIT_S`), so a loop that waits
    for a worker inside a tick is slowed, never deadlocked.
    """

    MAX_WAIT_S = 0.05

    def __init__(self) -> None:
        self._free = threading.Event()
        self._free.set()
        #: Yield points at which a worker waited.
        self.waits = 0

    @contextmanager
    def hold(self) -> Iterator[None]:
        self._free.clear()
        try:
            yield
        finally:
            self._free.set()

    def give_way(self) -> None:
        """A worker's yield point: returns at once unless the loop holds the foreground."""
        if not self._free.is_set():
            self.waits += 1
            self._free.wait(self.MAX_WAIT_S)


def no_wait() -> None:
    """The yield point of code that no control loop shares a process with."""


@dataclass
class Job(Generic[T]):
    kind: str
    future: Future[T]
    ready_at: float
    clock: Callable[[], float]
    started: float = field(default_factory=time.perf_counter)

    def done(self) -> bool:
        """Finished, and its latency has passed in sim time."""
        return self.future.done() and self.clock() >= self.ready_at

    def result(self) -> T:
        """The job's value; re-raises what the job raised."""
        return self.future.result()

    def cancel(self) -> None:
        """Forget the job; one already running finishes and is ignored."""
        self.future.cancel()


class SimTimeExecutor:
    """One worker thread whose results appear at sim-time latencies."""

    def __init__(self, clock: Callable[[], float] = time.monotonic, *, latency: Mapping[str, float] = LATENCY_S,
                 name: str = "bt-exec-worker") -> None:
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=name)
        self.clock = clock
        self.latency = dict(latency)
        #: Wall seconds spent per job kind, in all and job by job.
        self.busy: dict[str, float] = defaultdict(float)
        self.durations: dict[str, list[float]] = defaultdict(list)
        self._jobs: list[Job[Any]] = []

    def submit(self, kind: str, fn: Callable[..., T], *args: Any) -> Job[T]:
        def run() -> T:
            t0 = time.perf_counter()
            try:
                return fn(*args)
            finally:
                took = time.perf_counter() - t0
                self.busy[kind] += took
                self.durations[kind].append(took)
        context = contextvars.copy_context()  # the submitter's, as of now
        job = Job(kind, self.pool.submit(context.run, run), self.clock() + self.latency.get(kind, DEFAULT_LATENCY_S),
                  self.clock)
        self._jobs.append(job)
        return job

    def settle(self) -> None:
        """Wait for every job that is due by now (between ticks, not in one)."""
        now = self.clock()
        for job in [j for j in self._jobs if j.ready_at <= now]:
            if not job.future.cancelled():
                job.future.exception()  # waits; a failure surfaces when its owner reads the result
            self._jobs.remove(job)

    @property
    def pending(self) -> int:
        return sum(not j.future.done() for j in self._jobs)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

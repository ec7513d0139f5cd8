"""The executive's worker: memory queries, internal-simulator checks and
repairs run here, so no tick waits for them.  A behaviour submits a job in
`update`, returns RUNNING while it runs, and polls it on later ticks.

Runs are reproducible: a job's result becomes visible at a fixed sim-time
latency after it was submitted (`LATENCY_S`), never earlier, whatever the
wall clock did; the runner calls `settle()` between ticks, which waits for
any job due by now (the tick itself never waits).
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

T = TypeVar("T")

#: Sim seconds from submitting a job to seeing its result, per kind.
LATENCY_S: dict[str, float] = {"memory": 0.3, "internal simulation": 0.2, "repair": 0.4}


@dataclass
class Job(Generic[T]):
    kind: str
    future: Future[T]
    ready_at: float
    clock: Callable[[], float]
    started: float = field(default_factory=time.perf_counter)

    def done(self) -> bool:
        return self.future.done() and self.clock() >= self.ready_at

    def result(self) -> T:
        return self.future.result()

    def cancel(self) -> None:
        """Forget the job; one already running finishes and is ignored."""
        self.future.cancel()


class Worker:
    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="bt-exec-worker")
        self.clock = clock
        #: Wall seconds spent per job kind (memory, internal simulation, repair).
        self.busy: dict[str, float] = defaultdict(float)
        self.in_flight = 0
        self._jobs: list[Job[Any]] = []

    def submit(self, kind: str, fn: Callable[..., T], *args: Any) -> Job[T]:
        def run() -> T:
            self.in_flight += 1
            t0 = time.perf_counter()
            try:
                return fn(*args)
            finally:
                self.busy[kind] += time.perf_counter() - t0
                self.in_flight -= 1
        job = Job(kind, self.pool.submit(run), self.clock() + LATENCY_S.get(kind, 0.2), self.clock)
        self._jobs.append(job)
        return job

    def settle(self) -> None:
        """Wait for every job that is due by now (between ticks, not in one)."""
        now = self.clock()
        for job in [j for j in self._jobs if j.ready_at <= now]:
            if not job.future.cancelled():
                job.future.exception()  # waits; a failure surfaces when the behaviour reads the result
            self._jobs.remove(job)

    @property
    def pending(self) -> int:
        return sum(not j.future.done() for j in self._jobs)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

"""The executive's worker: memory queries, internal-simulator checks and
repairs run here, so no tick waits for them.  A behaviour submits a job in
`update`, returns RUNNING while it runs, and polls it on later ticks."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

T = TypeVar("T")


@dataclass
class Job(Generic[T]):
    kind: str
    future: Future[T]
    started: float = field(default_factory=time.perf_counter)

    def done(self) -> bool:
        return self.future.done()

    def result(self) -> T:
        return self.future.result()

    def cancel(self) -> None:
        """Forget the job; one already running finishes and is ignored."""
        self.future.cancel()


class Worker:
    def __init__(self) -> None:
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="bt-exec-worker")
        #: Wall seconds spent per job kind (memory, internal simulation, repair).
        self.busy: dict[str, float] = defaultdict(float)
        self.in_flight = 0

    def submit(self, kind: str, fn: Callable[..., T], *args: Any) -> Job[T]:
        def run() -> T:
            self.in_flight += 1
            t0 = time.perf_counter()
            try:
                return fn(*args)
            finally:
                self.busy[kind] += time.perf_counter() - t0
                self.in_flight -= 1
        return Job(kind, self.pool.submit(run))

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

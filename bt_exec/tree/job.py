"""The one template for work that runs beside the tree (memory queries,
internal-simulator checks, repairs), after nav2's BT action node.

A subclass says what to submit (`on_tick`), what a result means
(`on_success`), what a job that raised means (`on_aborted`: by default a
logged failure with the reason) and what to do when it is interrupted
(`on_cancelled`).  `update` never blocks: it submits, then polls on later
ticks; `terminate` with INVALID (a higher-priority branch took over)
cancels the job.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar, Generic, TypeVar

from py_trees.common import Status

from bt_exec.tree.base import ExecutiveBehaviour
from core.jobs import Job

T = TypeVar("T")

#: What `on_tick` returns to start a job: a function and its arguments.
Request = tuple[Callable[..., Any], tuple[Any, ...]]


class JobBehaviour(ExecutiveBehaviour, Generic[T]):
    #: The worker's job kind (its sim-time latency and time share).
    KIND: ClassVar[str] = ""
    #: Status while the job runs: RUNNING, or SUCCESS for an intake that must
    #: not hold the tree up (the job stays in flight across ticks).
    WHILE_WAITING: ClassVar[Status] = Status.RUNNING

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._job: Job[T] | None = None

    @property
    def busy(self) -> bool:
        return self._job is not None

    # -- the template --------------------------------------------------------
    def on_tick(self) -> Request | Status:
        """A job to submit, or the status to return without one."""
        raise NotImplementedError

    def on_wait_for_result(self) -> str:
        """The feedback message while the job runs."""
        return f"waiting for {self.KIND}"

    def on_success(self, result: T) -> Status:
        raise NotImplementedError

    def on_aborted(self, error: Exception) -> Status:
        """The job raised: a logged failure with the reason, never a lost exception."""
        self.ctx.log.add("failed", f"{self.name}: {self.KIND} raised {type(error).__name__}: {error}",
                         job=self.KIND, error=f"{type(error).__name__}: {error}")
        return Status.FAILURE

    def on_cancelled(self) -> None:
        """The job was cancelled by `terminate(INVALID)`."""

    # -- py_trees ------------------------------------------------------------
    def update(self) -> Status:
        if self._job is None:
            request = self.on_tick()
            if isinstance(request, Status):
                return request
            fn, args = request
            self._job = self.ctx.worker.submit(self.KIND, fn, *args)
        if not self._job.done():
            self.feedback_message = self.on_wait_for_result()
            return self.WHILE_WAITING
        job, self._job = self._job, None
        try:
            result = job.result()
        except Exception as exc:  # whatever the job raised reaches the log as a reason
            return self.on_aborted(exc)
        return self.on_success(result)

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self._job is not None:
            self._job.cancel()
            self._job = None
            self.on_cancelled()

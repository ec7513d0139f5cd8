"""Repair: the FF-style planner makes a failed behaviour executable; the
scheduler inserts the repair before it.  No repair: "no executable
behaviour", the scheduler is cleared and GoHome takes over."""

from __future__ import annotations

from collections import Counter

from py_trees.common import Status

from bt_exec import keys
from bt_exec.internal_sim import Verdict
from bt_exec.jobs import Job
from bt_exec.planning.repair import RepairResult, RepairStatus
from bt_exec.tree.base import ExecutiveBehaviour

MAX_REPAIRS_PER_BEHAVIOUR = 3


class Repair(ExecutiveBehaviour):
    READS = (keys.WORLD, keys.REPAIR_PENDING)
    WRITES = (keys.REPAIR_PENDING, keys.WENT_HOME)

    def __init__(self, name: str = "Repair") -> None:
        super().__init__(name)
        self._job: Job[RepairResult] | None = None
        self._attempts: Counter[str] = Counter()

    def update(self) -> Status:
        verdict: Verdict | None = self.bb.get(keys.REPAIR_PENDING)
        if verdict is None:
            return Status.FAILURE
        b = verdict.behaviour
        if self._job is None:
            self._attempts[str(b)] += 1
            if self._attempts[str(b)] > MAX_REPAIRS_PER_BEHAVIOUR:
                return self._give_up(verdict, f"still not executable after {MAX_REPAIRS_PER_BEHAVIOUR} repairs")
            self._job = self.ctx.worker.submit("repair", self.ctx.repairer.repair, self.bb.get(keys.WORLD), b,
                                               verdict.reason)
        if not self._job.done():
            self.feedback_message = f"repairing {b}"
            return Status.RUNNING
        result = self._job.result()
        self._job = None
        if result.status is RepairStatus.NOT_NEEDED:
            self.bb.set(keys.REPAIR_PENDING, None)  # the world changed meanwhile: check again
            return Status.SUCCESS
        if not result.ok or result.plan is None:
            return self._give_up(verdict, result.reason)
        self.ctx.log.add("repair", f"{b}: insert " + ", ".join(map(str, result.plan)), **result.to_dict())
        self.ctx.scheduler.insert_repair(b, result.plan)
        self.bb.set(keys.REPAIR_PENDING, None)
        return Status.SUCCESS

    def _give_up(self, verdict: Verdict, why: str) -> Status:
        b = verdict.behaviour
        self.ctx.log.add("stopped", f"no executable behaviour: {b}: {why}", behaviour=list(b), reason=why)
        self.ctx.scheduler.repair_failed(b, why)
        self.bb.set(keys.REPAIR_PENDING, None)
        self.bb.set(keys.WENT_HOME, False)
        self._attempts.clear()
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self._job is not None:
            self._job.cancel()
            self._job = None

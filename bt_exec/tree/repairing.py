"""Recovery, as a visible part of the tree (after nav2's RecoveryNode):

    Recovery (selector)
    ├── At most N repairs (RepairLimit)   per failed behaviour
    │   └── Repair                        FF-style planner (worker)
    └── Give up                           "no executable behaviour"

Repair inserts a local plan before the behaviour that cannot run (and
drops one whose object was taken away meanwhile); the
retry limit counts the repairs of each behaviour; when the planner finds
none or the limit is reached, Give up clears the scheduler and the robot
goes home.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator

import py_trees
from py_trees.common import Access, Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from bt_exec.tree.job import JobBehaviour, Request
from core.language import Behaviour
from core.ports import RepairResult, RepairStatus, Verdict
from core.reasons import ReasonKind, unseen_objects


class Repair(JobBehaviour[RepairResult]):
    KIND = "repair"
    READS = (keys.WORLD, keys.REPAIR_PENDING)
    WRITES = (keys.REPAIR_PENDING, keys.REPAIR_FAILURE)

    def __init__(self, name: str = "Repair") -> None:
        super().__init__(name)
        #: The behaviour the current (or last) repair is for.
        self.target: Behaviour | None = None
        #: Behaviours not found once already, for which the robot looked over the tables.
        self._looked: set[str] = set()
        #: (behaviour, objects) whose check named objects the robot had not seen, looked for once.
        self._looked_for: set[tuple[str, tuple[str, ...]]] = set()
        #: This tick only looked (a look is no repair: RepairLimit does not count it).
        self.only_looked = False

    def on_tick(self) -> Request | Status:
        self.only_looked = False
        verdict: Verdict | None = self.bb.get(keys.REPAIR_PENDING)
        if verdict is None:
            return Status.FAILURE
        self.target = verdict.behaviour
        reason = verdict.reason
        if reason is not None and reason.kind is ReasonKind.NOT_FOUND and str(self.target) not in self._looked:
            # something the robot may just not see now (moved while it looked elsewhere): look first
            self._looked.add(str(self.target))
            return self._look(f"{self.target}: {reason.message}: looking over the tables")
        world = self.bb.get(keys.WORLD)
        # the check found in the way what the robot has not seen (it appeared where the head was not
        # looking): a plan from the world seen so far cannot set it aside, so look first
        unseen = unseen_objects(reason, {*world.names, *world.tables})
        if unseen and (str(self.target), unseen) not in self._looked_for:
            self._looked_for.add((str(self.target), unseen))
            return self._look(f"{self.target}: {', '.join(unseen)} in the way, not seen yet: looking over the tables")
        # still not there after looking: a repair's steps to set it aside are moot (someone took it away);
        # the scheduler's event names the steps it dropped
        if reason is not None and reason.kind is ReasonKind.NOT_FOUND and reason.objects \
                and self.ctx.scheduler.drop_gone(reason.objects[0]):
            self._looked.discard(str(self.target))
            self.bb.set(keys.REPAIR_PENDING, None)
            return Status.SUCCESS
        return self.ctx.repairer.repair, (world, verdict.behaviour, verdict.reason)

    def _look(self, text: str) -> Status:
        self.ctx.robot.request_look(around=True)
        self.ctx.log.add("look", text)
        self.bb.set(keys.REPAIR_PENDING, None)  # checked again once the look is in
        self.only_looked = True
        return Status.SUCCESS

    def on_wait_for_result(self) -> str:
        return f"repairing {self.target}"

    def on_success(self, result: RepairResult) -> Status:
        b = result.behaviour
        self._looked.discard(str(b))
        if result.status is RepairStatus.NOT_NEEDED:
            self.bb.set(keys.REPAIR_PENDING, None)  # the world changed meanwhile: check again
            return Status.SUCCESS
        if not result.ok or result.plan is None:
            self.bb.set(keys.REPAIR_FAILURE, result.reason)
            return Status.FAILURE
        self.ctx.log.add("repair", f"{b}: insert " + ", ".join(map(str, result.plan)), **result.to_dict())
        self.ctx.scheduler.insert_repair(b, result.plan)
        self.bb.set(keys.REPAIR_PENDING, None)
        return Status.SUCCESS

    def on_aborted(self, error: Exception) -> Status:
        super().on_aborted(error)
        self.bb.set(keys.REPAIR_FAILURE, f"the repair planner raised {type(error).__name__}: {error}")
        return Status.FAILURE


class RepairLimit(py_trees.decorators.Decorator):
    """Ticks its repair child at most `limit` times per failed behaviour;
    past that it fails without ticking it, and Give up takes over."""

    def __init__(self, name: str, child: Repair, limit: int) -> None:
        super().__init__(name=name, child=child)
        self.repair = child
        self.limit = limit
        self.repairs: Counter[str] = Counter()
        self._exhausted = False
        self._bb: py_trees.blackboard.Client | None = None

    def setup(self, **kwargs: object) -> None:
        context = kwargs.get("context")
        namespace = getattr(context, "namespace", keys.NAMESPACE)
        self._bb = self.attach_blackboard_client(name=self.name, namespace=namespace)
        self._bb.register_key(key=keys.REPAIR_PENDING, access=Access.READ)
        self._bb.register_key(key=keys.REPAIR_FAILURE, access=Access.WRITE)

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        assert self._bb is not None, f"{self.name}: setup() was not called"
        verdict: Verdict | None = self._bb.get(keys.REPAIR_PENDING)
        self._exhausted = verdict is not None and self.repairs[str(verdict.behaviour)] >= self.limit
        if self._exhausted:
            assert verdict is not None
            self._bb.set(keys.REPAIR_FAILURE, f"still not executable after {self.limit} repairs")
            self.repairs.clear()
            if self.decorated.status is Status.RUNNING:
                self.decorated.stop(Status.INVALID)
            yield from py_trees.behaviour.Behaviour.tick(self)  # update() only: the child is not ticked
            return
        yield from super().tick()

    def update(self) -> Status:
        if self._exhausted:
            self.feedback_message = f"{self.limit} repairs done: giving up"
            return Status.FAILURE
        status = self.decorated.status
        pending = self._bb.get(keys.REPAIR_PENDING) if self._bb is not None else None
        if status is Status.SUCCESS and not self.repair.only_looked:  # a repair (inserted, or not needed)
            self.repairs[str(self.repair.target)] += 1
        elif status is Status.FAILURE and pending is not None:
            self.repairs.clear()  # Give up follows; a new sequence starts afresh
        self.feedback_message = ", ".join(f"{b}: {n}/{self.limit}" for b, n in self.repairs.items()) or "no repairs yet"
        return status


class GiveUp(ExecutiveBehaviour):
    """"No executable behaviour": the scheduler is cleared and Go home runs."""

    READS = (keys.REPAIR_PENDING, keys.REPAIR_FAILURE)
    WRITES = (keys.REPAIR_PENDING, keys.REPAIR_FAILURE, keys.WENT_HOME)

    def update(self) -> Status:
        verdict: Verdict | None = self.bb.get(keys.REPAIR_PENDING)
        if verdict is None:
            return Status.FAILURE
        b = verdict.behaviour
        why = self.bb.get(keys.REPAIR_FAILURE) or "no repair"
        self.ctx.log.add("stopped", f"no executable behaviour: {b}: {why}", behaviour=list(b), reason=why)
        self.ctx.scheduler.repair_failed(b, why)
        self.bb.set(keys.REPAIR_PENDING, None)
        self.bb.set(keys.REPAIR_FAILURE, None)
        self.bb.set(keys.WENT_HOME, False)
        self.feedback_message = f"gave up on {b}"
        return Status.SUCCESS

"""The robot's turn: the scheduler's first behaviour goes to the internal
simulator (symbolic check, then the robot's geometric check) in the worker;
executable, the arms execute it; not, it waits for Repair."""

from __future__ import annotations

from collections import Counter

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from bt_exec.tree.job import JobBehaviour, Request
from core.language import VERB, Behaviour, split_parts
from core.ports import ExecStatus, Execution, Verdict
from core.progress import already_done, part_achieved
from core.reasons import Reason, ReasonKind
from core.world import Hand, World


class HasNext(ExecutiveBehaviour):
    """SUCCESS when there is a next behaviour and no repair is waiting."""

    READS = (keys.REPAIR_PENDING,)

    def update(self) -> Status:
        b = self.ctx.scheduler.next()
        if b is None or self.bb.get(keys.REPAIR_PENDING) is not None:
            self.feedback_message = "nothing to do" if b is None else "waiting for a repair"
            return Status.FAILURE
        self.feedback_message = str(b)
        return Status.SUCCESS


def hand_for_part(world: World, part: tuple[Behaviour, ...]) -> Hand | None:
    """For a part that starts with a grasp: the hand on the side the object
    goes to (a hand reaches across the table poorly), or None."""
    if not part or part[0].verb != "grasp":
        return None
    x = part[0].subject
    obj = world.get(x)
    if any(b.verb == "locate" and b.subject == x and b.object == x for b in part) and obj is not None \
            and obj.position is not None:
        return "left" if obj.position[1] > 0 else "right"  # it comes back here: the hand on its side
    for b in part[1:]:
        if b.subject == x and b.object not in (x, "table") and b.verb in ("move", "throw", "put", "locate", "pour",
                                                                          "sprinkle", "squeeze"):
            dest = world.get(b.object)
            if dest is not None and dest.position is not None:  # positions are in each table's own frame
                mid = dest.position[1] if obj is None or obj.position is None else \
                    0.7 * dest.position[1] + 0.3 * obj.position[1]
                return "left" if mid > 0 else "right"
            return None
    return None


class CheckNext(JobBehaviour[Verdict]):
    """The internal simulator's verdict on the scheduler's next behaviour."""

    KIND = "internal simulation"
    READS = (keys.WORLD,)
    WRITES = (keys.VERDICT, keys.REPAIR_PENDING)

    def __init__(self, name: str = "Internal simulation") -> None:
        super().__init__(name)
        self._b: Behaviour | None = None

    def on_tick(self) -> Request | Status:
        world: World = self.bb.get(keys.WORLD)
        b = self.ctx.scheduler.next()
        if b is None:
            return Status.FAILURE
        head = split_parts(self.ctx.scheduler.sequence)[0]
        done = list(head) if part_achieved(world, head) else [b] if already_done(world, b) else []
        if done:
            for d in done:
                self.ctx.log.add("finished", f"{d} (already true)", behaviour=list(d))
                self.ctx.scheduler.performed(d)
            return Status.FAILURE  # nothing to execute; the next tick takes the next one
        self._b = b
        at = head.index(b) if b in head else -1
        then = head[at + 1] if 0 <= at < len(head) - 1 else None  # a grasp's hand must manage that too
        coming = tuple(dict.fromkeys(n for c in self.ctx.scheduler.sequence for n in (c.subject, c.object)))
        return self.ctx.simulator.check, (world, b, hand_for_part(world, head), then, coming)

    def on_wait_for_result(self) -> str:
        return f"checking {self._b}"

    def on_aborted(self, error: Exception) -> Status:
        """The check itself raised: the behaviour counts as not executable
        (so Recovery repairs or gives up) instead of being checked forever."""
        super().on_aborted(error)
        assert self._b is not None
        reason = Reason(ReasonKind.PRECONDITION, f"the internal simulator raised {type(error).__name__}: {error}")
        self.bb.set(keys.REPAIR_PENDING, Verdict(self._b, False, reason=reason))
        return Status.FAILURE

    def on_success(self, result: Verdict) -> Status:
        verdict = result
        self.ctx.log.add("verdict", f"{verdict.behaviour}: " + (
                             ("executable" + (f", {verdict.detail}" if verdict.detail else "")) if verdict.executable
                             else f"not executable, {verdict.reason}"),
                         **verdict.to_dict())
        if verdict.executable:
            self.bb.set(keys.VERDICT, verdict)
            return Status.SUCCESS
        self.bb.set(keys.REPAIR_PENDING, verdict)
        return Status.FAILURE


def gaze_for(b: Behaviour, hand: str | None) -> str | None:
    """Paper Fig. 2, as each verb declares it: the object of the behaviour;
    the hand during locate and release; ahead while driving."""
    rule = VERB[b.verb].gaze
    if rule == "hand" and hand is not None:
        return f"{hand} hand"
    if rule == "ahead":
        return None
    return b.subject if b.object == b.subject else b.object


class Execute(ExecutiveBehaviour):
    READS = (keys.VERDICT,)
    WRITES = (keys.VERDICT, keys.REPAIR_PENDING, keys.EXECUTING, keys.GAZE_TARGET)

    def __init__(self, name: str = "Execute") -> None:
        super().__init__(name)
        self.execution: Execution | None = None
        self._b: Behaviour | None = None
        #: Executions of each behaviour that a fault (`ReasonKind.DISTURBED`) ended.
        self._disturbed: Counter[str] = Counter()

    def initialise(self) -> None:
        verdict: Verdict | None = self.bb.get(keys.VERDICT)
        self.execution = None
        if verdict is None or verdict.action is None:
            return
        self._b = verdict.behaviour
        self.execution = self.ctx.robot.start(verdict.action)
        self.bb.set(keys.EXECUTING, self._b)
        self.bb.set(keys.GAZE_TARGET, gaze_for(self._b, verdict.action.hand))
        self.ctx.log.add("started", str(self._b), behaviour=list(self._b), action=str(verdict.action),
                         hand=verdict.action.hand)

    def update(self) -> Status:
        if self.execution is None or self._b is None:
            return Status.FAILURE
        status = self.execution.update()
        if status is ExecStatus.RUNNING:
            self.feedback_message = f"executing {self._b}" + (" (planning)" if self.execution.waiting_for_planner else "")
            return Status.RUNNING
        b, execution = self._b, self.execution
        self.bb.set(keys.VERDICT, None)
        self.bb.set(keys.EXECUTING, None)
        if status is ExecStatus.SUCCESS:
            self._disturbed.pop(str(b), None)
            self.ctx.scheduler.performed(b)
            self.ctx.executed.append(str(b))
            self.ctx.log.add("finished", str(b), behaviour=list(b))
            self.ctx.robot.request_look()
            for callback in self.ctx.on_boundary:
                callback(b)
            return Status.SUCCESS
        reason = execution.reason
        # what made it fail may show anywhere (an object that slipped, one moved away): look over the tables
        self.ctx.robot.request_look(around=True)
        self.ctx.log.add("failed", f"{b}: {reason}", behaviour=list(b), reason=reason.to_dict() if reason else None)
        self._disturbed[str(b)] += reason is not None and reason.kind is ReasonKind.DISTURBED
        if 0 < self._disturbed[str(b)] <= self.ctx.settings.max_repairs and reason is not None \
                and reason.kind is ReasonKind.DISTURBED:
            return Status.FAILURE  # the behaviour stays first: the internal simulator checks it again as the world is now
        self.bb.set(keys.REPAIR_PENDING, Verdict(b, False, execution.action, reason))
        return Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.execution is not None and self._b is not None:
            if self.execution.status is ExecStatus.RUNNING:
                self.execution.cancel()  # the arms stop where they are; the behaviour stays scheduled
                self.ctx.log.add("interrupted", str(self._b), behaviour=list(self._b))
            self.bb.set(keys.EXECUTING, None)
            self.bb.set(keys.VERDICT, None)
        self.execution = None

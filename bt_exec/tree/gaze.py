"""Gaze (paper Fig. 2): the head follows `gaze_target`, which the running
behaviour sets (its object, the hand during locate and release, the user's
object while the user acts)."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from core.language import Behaviour


class Gaze(ExecutiveBehaviour):
    READS = (keys.GAZE_TARGET,)

    def __init__(self, name: str = "Gaze") -> None:
        super().__init__(name)
        self._current: str | None = "<none>"

    def update(self) -> Status:
        target = self.bb.get(keys.GAZE_TARGET)
        if target != self._current:
            self._current = target
            self.ctx.log.add("gaze", str(target or "ahead"), target=target)
        self.ctx.robot.look_at_object(target)
        self.feedback_message = f"looking at {target or 'ahead'}"
        return Status.SUCCESS


class Idle(ExecutiveBehaviour):
    """Nothing to do: hold still and wait (RUNNING, so the tree keeps ticking)."""

    WRITES = (keys.GAZE_TARGET,)

    def update(self) -> Status:
        self.ctx.robot.hold_still()
        self.bb.set(keys.GAZE_TARGET, None)
        self.feedback_message = "no executable behaviour" if self.ctx.scheduler.stopped else "waiting"
        return Status.RUNNING


class FinishTask(ExecutiveBehaviour):
    """The sequence is done but a hand still holds something: a plan may end
    with an object located and still held (watering does, by the contract);
    the task's end inserts what is missing, so the robot never stops with an
    object in hand."""

    READS = (keys.WORLD,)

    def update(self) -> Status:
        scheduler = self.ctx.scheduler
        if scheduler.next() is not None or scheduler.stopped or not self.ctx.executed:
            return Status.FAILURE
        world = self.bb.get(keys.WORLD)
        closing = []
        for obj in world.objects:
            if obj.hand is None:
                continue
            if not obj.set_down:
                closing.append(Behaviour(obj.name, "locate", obj.name))
            closing.append(Behaviour(obj.name, "release", obj.name))
        if not closing:
            return Status.FAILURE
        self.ctx.log.add("sequence", "the task ends with " + ", ".join(map(str, closing)), source="task end",
                         behaviours=[list(b) for b in closing])
        scheduler.receive(closing, source="task end")
        return Status.SUCCESS

"""Perception, every tick: the world state, the user's recognised
behaviours and whether the user's hand is in view, onto the blackboard."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from core.language import Behaviour


class Perceive(ExecutiveBehaviour):
    READS = ()
    WRITES = (keys.WORLD, keys.USER_ACTIVE, keys.USER_HAND_IN_VIEW, keys.USER_BEHAVIOURS, keys.USER_OBJECT,
              keys.LAST_USER_ACTIVITY)

    def __init__(self, name: str = "Perceive") -> None:
        super().__init__(name)
        self._seen: list[Behaviour] = []

    def see(self, behaviours: list[Behaviour]) -> None:
        """The runner hands over what the recognizer reported this step."""
        self._seen.extend(behaviours)

    def update(self) -> Status:
        robot, settings = self.ctx.robot, self.ctx.settings
        self.bb.set(keys.WORLD, robot.world())
        now = robot.time
        in_view = robot.user_hand_in_view()
        self.bb.set(keys.USER_HAND_IN_VIEW, in_view)
        if self._seen:
            behaviours = list(self.bb.get(keys.USER_BEHAVIOURS))
            for b in self._seen:
                behaviours.append(b)
                self.ctx.log.add("user", str(b), behaviour=list(b))
            self.bb.set(keys.USER_BEHAVIOURS, behaviours)
            self.bb.set(keys.USER_OBJECT, self._seen[-1].subject)
            self._seen.clear()
        if in_view or robot.user_holding() is not None:
            self.bb.set(keys.LAST_USER_ACTIVITY, now)
            self.bb.set(keys.USER_OBJECT, robot.user_holding() or self.bb.get(keys.USER_OBJECT))
        active = now - self.bb.get(keys.LAST_USER_ACTIVITY) < settings.quiet_period
        self.bb.set(keys.USER_ACTIVE, active)
        self.feedback_message = f"user {'acting' if active else 'still'}; {len(self.bb.get(keys.WORLD).objects)} objects"
        return Status.SUCCESS

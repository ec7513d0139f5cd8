"""Turn-taking (paper Sec. II): while the user acts the robot pauses and
watches; once the user has been still for the quiet period, the memory's
user-behaviour mode infers the continuation and the scheduler puts it in
front."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from bt_exec.tree.job import JobBehaviour, Request
from core.errors import BtExecError
from core.language import ALWAYS_KNOWN, Behaviour, user_first
from core.progress import part_achieved


class UsersTurn(ExecutiveBehaviour):
    """SUCCESS while it is the user's turn: acting, or done with behaviours
    whose intention has not been inferred yet."""

    READS = (keys.USER_ACTIVE, keys.USER_BEHAVIOURS)

    def update(self) -> Status:
        if self.bb.get(keys.USER_ACTIVE) or self.bb.get(keys.USER_BEHAVIOURS):
            return Status.SUCCESS
        return Status.FAILURE


class WatchUser(ExecutiveBehaviour):
    """RUNNING while the user acts (the arms stay where they stopped, the
    gaze on the user's object); SUCCESS once the user is still."""

    READS = (keys.USER_ACTIVE, keys.USER_OBJECT)
    WRITES = (keys.GAZE_TARGET,)

    def __init__(self, name: str = "Watch user") -> None:
        super().__init__(name)
        self._since: float | None = None

    def update(self) -> Status:
        robot = self.ctx.robot
        if self.bb.get(keys.USER_ACTIVE):
            if self._since is None:
                self._since = robot.time
                self.ctx.log.add("pause", "the user acts: the robot pauses and watches")
            robot.hold_still()
            self.bb.set(keys.GAZE_TARGET, self.bb.get(keys.USER_OBJECT) or "user")
            self.feedback_message = f"watching the user ({robot.time - self._since:.1f} s)"
            return Status.RUNNING
        self._resume()
        self.feedback_message = "the user is still"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        # the user's turn ended without this node seeing the user still (a hand
        # in view and gone, nothing recognised): the pause ends all the same
        if new_status is Status.INVALID:
            self._resume()

    def _resume(self) -> None:
        if self._since is not None:
            self._since = None
            self.ctx.log.add("resume", "the user has been still for the quiet period")


class InferIntent(JobBehaviour[list[Behaviour]]):
    """The memory's continuation of the user's behaviours, in a worker."""

    KIND = "memory"
    READS = (keys.WORLD, keys.EXECUTING)
    WRITES = (keys.USER_BEHAVIOURS,)

    def __init__(self, name: str = "Infer intention") -> None:
        super().__init__(name)
        self._prefix: list[Behaviour] = []

    def on_tick(self) -> Request | Status:
        prefix = list(self.bb.get(keys.USER_BEHAVIOURS))
        if not prefix:
            return Status.SUCCESS
        objects = list(self.bb.get(keys.WORLD).names)
        self._prefix = prefix
        return self._ask, (prefix, objects)

    def on_wait_for_result(self) -> str:
        return "inferring the user's intention"

    def on_success(self, result: list[Behaviour]) -> Status:
        continuation = result
        self.bb.set(keys.USER_BEHAVIOURS, [])
        text = ", ".join(map(str, continuation)) or "nothing to continue"
        self.ctx.log.add("sequence", f"intention from {len(self._prefix)} user behaviours: {text}",
                         source="intention", user=[list(b) for b in self._prefix],
                         behaviours=[list(b) for b in continuation])
        if continuation:
            world = self.bb.get(keys.WORLD)
            self.ctx.scheduler.receive(continuation, source="intention", running=self.bb.get(keys.EXECUTING),
                                       achieved=lambda part: part_achieved(world, part))
        return Status.SUCCESS

    def on_aborted(self, error: Exception) -> Status:
        # the memory cannot continue these behaviours: nothing to continue
        if isinstance(error, BtExecError):
            self.ctx.log.add("sequence", f"no intention inferred: {error}")
        else:
            super().on_aborted(error)
        return self.on_success([])

    def _ask(self, prefix: list[Behaviour], objects: list[str]) -> list[Behaviour]:
        # The prefix starts with the user's hand empty: Perceive keeps the user
        # active while the recognizer sees a hold, so no turn ends mid-part.  A
        # prefix that uses what it never grasped is refused by the memory
        # (`core.language.unheld_use`) and logged as no intention.
        names = set(objects) | ALWAYS_KNOWN
        usable = [b for b in prefix if all(n in names for n in b.names)]
        # what the user handled first comes first: plans go in list order, and the
        # user's part is the beginning of the plan
        ordered = list(user_first(objects, [usable]))
        return self.ctx.memory.from_user_behaviors(usable, ordered) if usable else []

    # terminate (JobBehaviour) cancels: the user moved again, ask later with the longer prefix

"""After "no executable behaviour": the robot returns to its initial state,
first setting down whatever it holds on a free spot (a few, then its
original place; where none is reached, the hand keeps it: it never lets an
object fall), then arms to rest and the base back to its first table."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.base import ExecutiveBehaviour
from core.actions import GroundAction
from core.language import Behaviour
from core.ports import ExecStatus, Execution
from core.world import Hand

#: Table spots tried for what a hand holds before its original place.
SET_DOWN_TRIES = 4


class GoHome(ExecutiveBehaviour):
    READS = (keys.WENT_HOME,)
    WRITES = (keys.WENT_HOME, keys.GAZE_TARGET)

    def __init__(self, name: str = "Go home") -> None:
        super().__init__(name)
        self._queue: list[GroundAction] = []
        self._execution: Execution | None = None
        self._started = False
        self._tries: dict[str, int] = {}
        #: The places (trays) each held object was tried on.
        self._on_places: dict[str, set[str]] = {}

    def initialise(self) -> None:
        self._queue, self._execution, self._started, self._tries, self._on_places = [], None, False, {}, {}

    def _plan_the_way_home(self) -> None:
        robot = self.ctx.robot
        table = robot.base_table()
        self._queue = []
        for hand, name in robot.holding().items():
            self._queue += [GroundAction(Behaviour(name, "locate", "table"), "locate-table", (name, hand, table), hand),
                            GroundAction(Behaviour(name, "release", name), "release", (name, hand), hand)]
        if table != self.ctx.home:
            self._queue.append(GroundAction(Behaviour(self.ctx.home, "go", self.ctx.home), "go", (table, self.ctx.home)))
        self._queue.append(GroundAction(Behaviour("robot", "go", "rest"), "rest", ()))
        self.ctx.log.add("home", "going to the initial state" + (", setting down " + ", ".join(
            robot.holding().values()) if robot.holding() else ""))

    def update(self) -> Status:
        if not self.ctx.scheduler.stopped or self.bb.get(keys.WENT_HOME):
            return Status.FAILURE
        if not self._started:
            self._started = True
            self._plan_the_way_home()
        if self._execution is None:
            if not self._queue:
                self.bb.set(keys.WENT_HOME, True)
                self.ctx.log.add("home", "at the initial state")
                return Status.SUCCESS
            action = self._queue.pop(0)
            self._execution = self.ctx.robot.start(action)
            self.bb.set(keys.GAZE_TARGET, f"{action.hand} hand" if action.hand else None)
            self.ctx.log.add("started", str(action.behaviour), behaviour=list(action.behaviour), action=str(action),
                             home=True)
        status = self._execution.update()
        if status is ExecStatus.RUNNING:
            self.feedback_message = f"going home: {self._execution.action.behaviour}"
            return Status.RUNNING
        action = self._execution.action
        b = action.behaviour
        if status is ExecStatus.SUCCESS:
            self.ctx.log.add("finished", str(b), behaviour=list(b), home=True)
        else:
            self.ctx.log.add("failed", f"{b}: {self._execution.reason}", behaviour=list(b), home=True)
            name, hand = (action.args[0] if action.args else ""), action.hand
            if action.action == "locate-table" and hand is not None:
                # never drop it: another spot (the failed one is ruled out), then back at its original place
                self._tries[name] = self._tries.get(name, 0) + 1
                if self._tries[name] < SET_DOWN_TRIES:
                    self._queue.insert(0, action)
                else:
                    origin = self.ctx.robot.world().origin_of(name) or self.ctx.home
                    self._queue.insert(0, GroundAction(Behaviour(name, "locate", name), "locate-back",
                                                       (name, hand, origin), hand))
            # after its own place, the places at this table (a tray), each carried to and set down on
            # (`_places_left` queues the next); with none left, or a place failed, nowhere to set it down:
            # the hand keeps it, rather than let it fall
            elif action.action in ("locate-back", "locate-at-place") and hand is not None and \
                    (action.action == "locate-at-place" or not self._places_left(name, hand)):
                self._queue = [a for a in self._queue if not (a.action == "release" and a.hand == hand)]
                self.ctx.log.add("home", f"still holding {name}: no spot to set it down")
        self._execution = None
        return Status.RUNNING

    def _places_left(self, name: str, hand: Hand) -> bool:
        """Queue the carry to the next place at this table (a tray) that `name`
        was not yet tried on, and its set-down there; False when none is left."""
        world, table = self.ctx.robot.world(), self.ctx.robot.base_table()
        tried = self._on_places.setdefault(name, set())
        place = next((o.name for o in world.objects if "place" in o.affordances and o.name != name
                      and o.name not in tried and world.table_of(o.name) == table), None)
        if place is None:
            return False
        tried.add(place)
        self._queue[:0] = [GroundAction(Behaviour(name, "move", place), "move-to-item", (name, place, hand, table), hand),
                           GroundAction(Behaviour(name, "locate", place), "locate-at-place", (name, place, hand, table),
                                        hand)]
        return True

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self._execution is not None:
            self._execution.cancel()
            self._execution = None

"""The executive's tree, tick by tick, against small fakes (after py_trees'
own tests): a command, the user interrupting, the quiet period ending, a
repair inserted, the retry limit, going home after a stop, jobs that raise,
and `import bt_exec.tree` without PyBullet, OMPL or torch.

No robot, memory, planner or torch is loaded here: the ports are fakes, one
control step is 1/60 s of the fake robot's sim time, and the worker's jobs
become visible at their sim-time latencies (`worker.settle()` between ticks,
as the runner's `step()` does).  Every assertion prints the tree with its
statuses (and the end of the event log) when it fails.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import py_trees
import pytest
from py_trees.common import Status

from bt_exec import keys
from bt_exec.eventlog import EventLog
from bt_exec.scheduler import TaskScheduler
from bt_exec.tree.base import blackboard, forget
from bt_exec.tree.build import build_tree, find
from bt_exec.tree.command import CommandIntake
from bt_exec.tree.context import ExecutiveContext, Settings
from bt_exec.tree.gaze import Idle
from bt_exec.tree.go_home import SET_DOWN_TRIES
from bt_exec.tree.perceive import Perceive
from bt_exec.tree.repairing import GiveUp, Repair, RepairLimit
from bt_exec.tree.robot_turn import Execute
from bt_exec.tree.turn_taking import InferIntent, WatchUser
from core.actions import GroundAction
from core.jobs import SimTimeExecutor
from core.language import Behaviour
from core.ports import (
    ExecStatus,
    Execution,
    MemoryPort,
    RepairPort,
    RepairResult,
    RepairStatus,
    RobotPort,
    SimulatorPort,
    Verdict,
)
from core.reasons import Reason, ReasonKind
from core.world import Hand, World

DT = 1 / 60  # one control step of sim time

GRASP = Behaviour("red arc toy", "grasp", "red arc toy")
MOVE = Behaviour("red arc toy", "move", "toy box a")
THROW = Behaviour("red arc toy", "throw", "toy box a")
PLAN = [GRASP, MOVE, THROW]
#: a repair's local plan: clear the way (what it is does not matter to the tree)
R1 = Behaviour("green square toy", "grasp", "green square toy")
R2 = Behaviour("green square toy", "release", "green square toy")
OBSTRUCTED = Reason(ReasonKind.OBSTRUCTED, "green square toy is in the way", objects=("green square toy",))


def toy_world(*, held: dict[Hand, str] | None = None) -> World:
    held = held or {}
    objects: list[dict[str, Any]] = []
    for name, category, y in (("red arc toy", "toy", -0.45), ("green square toy", "toy", -0.1),
                              ("toy box a", "toy box", -0.42), ("toy box b", "toy box", -0.12)):
        hand = next((h for h, n in held.items() if n == name), None)
        place: dict[str, Any] = {"hand": hand} if hand else {"on": "table"}
        objects.append({"name": name, "category": category, "position": [0.45, y, 0.75], **place})
    return World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": objects})


# -- the fakes ------------------------------------------------------------------
@dataclass
class FakeExecution:
    """Succeeds after `steps` updates, or fails then with `fail`."""

    action: GroundAction
    steps: int = 3
    fail: Reason | None = None
    on_success: Callable[[GroundAction], None] | None = None
    status: ExecStatus = ExecStatus.RUNNING
    reason: Reason | None = None
    updates: int = 0
    cancelled: bool = False

    @property
    def waiting_for_planner(self) -> bool:
        return False

    def update(self) -> ExecStatus:
        if self.status is not ExecStatus.RUNNING:
            return self.status
        self.updates += 1
        if self.updates >= self.steps:
            if self.fail is not None:
                self.status, self.reason = ExecStatus.FAILURE, self.fail
            else:
                self.status = ExecStatus.SUCCESS
                if self.on_success is not None:
                    self.on_success(self.action)
        return self.status

    def cancel(self) -> None:
        self.cancelled = True
        self.status = ExecStatus.FAILURE
        self.reason = Reason(ReasonKind.PRECONDITION, "cancelled")


class FakeRobot:
    """A RobotPort with settable perception; executions are FakeExecutions."""

    def __init__(self, world: World | None = None, *, steps: int = 3, table: str = "table") -> None:
        self.steps_taken = 0
        self._world = world or toy_world()
        self.hand_in_view = False
        self.user_holds: str | None = None
        self.hands: dict[Hand, str] = {}
        self.table = table
        self.exec_steps = steps
        #: behaviour -> the reason its executions fail with
        self.fail: dict[Behaviour, Reason] = {}
        self.executions: list[FakeExecution] = []
        self.hold_still_calls = 0
        self.looked_at: list[str | None] = []
        self.look_requests = 0

    @property
    def time(self) -> float:
        return self.steps_taken * DT

    def advance(self) -> None:
        self.steps_taken += 1

    def world(self) -> World:
        return self._world

    def user_hand_in_view(self) -> bool:
        return self.hand_in_view

    def user_holding(self) -> str | None:
        return self.user_holds

    def start(self, action: GroundAction) -> Execution:
        ex = FakeExecution(action, self.exec_steps, self.fail.get(action.behaviour), self._done)
        self.executions.append(ex)
        return ex

    def _done(self, action: GroundAction) -> None:
        if action.action == "release" and action.hand is not None:
            self.hands.pop(action.hand, None)

    def hold_still(self) -> None:
        self.hold_still_calls += 1

    def look_at_object(self, name: str | None) -> None:
        self.looked_at.append(name)

    def request_look(self, around: bool = False) -> None:
        self.look_requests += 1

    def holding(self) -> dict[Hand, str]:
        return dict(self.hands)

    def base_table(self) -> str:
        return self.table

    @property
    def running(self) -> list[FakeExecution]:
        return [e for e in self.executions if e.status is ExecStatus.RUNNING]


@dataclass
class FakeMemory:
    plan: list[Behaviour] = field(default_factory=lambda: list(PLAN))
    continuation: list[Behaviour] = field(default_factory=lambda: [MOVE, THROW])
    raises: Exception | None = None
    commands: list[tuple[str, list[str]]] = field(default_factory=list)
    prefixes: list[tuple[list[Behaviour], list[str]]] = field(default_factory=list)

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        self.commands.append((command, list(objects)))
        if self.raises is not None:
            raise self.raises
        return list(self.plan)

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        self.prefixes.append(([Behaviour(*b) for b in behaviours], list(objects)))
        if self.raises is not None:
            raise self.raises
        return list(self.continuation)


@dataclass
class FakeSimulator:
    """Executable, except `reject[b]` more times for behaviour b."""

    reject: dict[Behaviour, int] = field(default_factory=dict)
    checks: list[Behaviour] = field(default_factory=list)
    raises: Exception | None = None
    reason: Reason = OBSTRUCTED

    def check(self, world: World, behaviour: Behaviour | tuple[str, str, str], prefer: Hand | None = None,
              then: Behaviour | None = None, coming: Sequence[str] | None = None) -> Verdict:
        b = Behaviour(*behaviour)
        self.checks.append(b)
        if self.raises is not None:
            raise self.raises
        if self.reject.get(b, 0) > 0:
            self.reject[b] -= 1
            return Verdict(b, False, None, self.reason)
        return Verdict(b, True, GroundAction(b, b.verb, b.names, prefer or "right"))


@dataclass
class FakeRepairer:
    status: RepairStatus = RepairStatus.REPAIRED
    plan: tuple[Behaviour, ...] = (R1, R2)
    reason: str = ""
    raises: Exception | None = None
    calls: list[tuple[Behaviour, Reason | None]] = field(default_factory=list)

    def repair(self, world: World, behaviour: Behaviour | tuple[str, str, str],
               reason: Reason | None = None) -> RepairResult:
        b = Behaviour(*behaviour)
        self.calls.append((b, reason))
        if self.raises is not None:
            raise self.raises
        ok = self.status is RepairStatus.REPAIRED
        return RepairResult(self.status, b, self.plan if ok else None, "fake", 0.0, reason=self.reason)


# -- the harness ----------------------------------------------------------------
@dataclass
class Harness:
    robot: FakeRobot
    memory: FakeMemory
    simulator: FakeSimulator
    repairer: FakeRepairer
    settings: Settings
    ctx: ExecutiveContext
    bb: py_trees.blackboard.Client
    tree: py_trees.trees.BehaviourTree

    @property
    def root(self) -> py_trees.behaviour.Behaviour:
        return self.tree.root

    @property
    def log(self) -> EventLog:
        return self.ctx.log

    @property
    def scheduler(self) -> TaskScheduler:
        return self.ctx.scheduler

    def kinds(self) -> list[str]:
        return [e["kind"] for e in self.log.events if e["kind"] != "gaze"]

    def show(self) -> str:
        events = "\n".join(f"  [{e['t']:6.2f}] {e['kind']:<11} {e['text']}" for e in self.log.events[-15:])
        return (f"\n{py_trees.display.unicode_tree(self.root, show_status=True)}\n"
                f"t = {self.robot.time:.3f} s; scheduler: {[str(b) for b in self.scheduler.sequence]}"
                f"{' (stopped)' if self.scheduler.stopped else ''}\nlast events:\n{events}")

    def step(self) -> None:
        """One control step, as the runner's `step()`: settle the worker, tick, advance sim time."""
        self.ctx.worker.settle()
        self.tree.tick()
        self.robot.advance()

    def ticks(self, n: int) -> None:
        for _ in range(n):
            self.step()

    def until(self, done: Callable[[], bool], *, within: float = 5.0, what: str = "") -> None:
        """Tick until `done()` holds (checked after each tick), at most `within` sim seconds."""
        for _ in range(round(within / DT)):
            self.step()
            if done():
                return
        pytest.fail(f"not within {within} s of sim time: {what}" + self.show())

    def logged(self, kind: str, **match: Any) -> Callable[[], bool]:
        return lambda: any(all(e.get(k) == v for k, v in match.items()) for e in self.log.of(kind))

    def command(self, text: str = "arrange the toys") -> None:
        self.bb.set(keys.PENDING_COMMANDS, [*self.bb.get(keys.PENDING_COMMANDS), text])


@pytest.fixture
def make() -> Iterator[Callable[..., Harness]]:
    made: list[Harness] = []

    def build(*, robot: FakeRobot | None = None, memory: FakeMemory | None = None,
              simulator: FakeSimulator | None = None, repairer: FakeRepairer | None = None,
              settings: Settings | None = None) -> Harness:
        robot = robot or FakeRobot()
        memory = memory or FakeMemory()
        simulator = simulator or FakeSimulator()
        repairer = repairer or FakeRepairer()
        settings = settings or Settings()
        namespace = f"/test-{uuid.uuid4().hex[:12]}/"

        def clock() -> float:
            return robot.time

        ctx = ExecutiveContext(robot=robot, memory=memory, scheduler=TaskScheduler(clock=clock),
                               simulator=simulator, repairer=repairer, worker=SimTimeExecutor(clock=clock),
                               log=EventLog(clock=clock), settings=settings, home="table", namespace=namespace)
        bb = blackboard(namespace)
        tree = py_trees.trees.BehaviourTree(build_tree(settings))
        tree.setup(context=ctx)
        h = Harness(robot, memory, simulator, repairer, settings, ctx, bb, tree)
        made.append(h)
        return h

    yield build
    for h in made:
        h.tree.shutdown()
        h.ctx.worker.close()
        forget(h.ctx.namespace)


def test_the_fakes_implement_the_ports() -> None:
    assert isinstance(FakeRobot(), RobotPort)
    assert isinstance(FakeMemory(), MemoryPort)
    assert isinstance(FakeSimulator(), SimulatorPort)
    assert isinstance(FakeRepairer(), RepairPort)
    assert isinstance(FakeExecution(GroundAction(GRASP, "grasp", GRASP.names)), Execution)


# -- 1. a command -------------------------------------------------------------------
def test_a_command_becomes_the_schedule_and_each_behaviour_runs_in_order(make: Callable[..., Harness]) -> None:
    h = make()
    h.command("arrange the toys")
    h.step()
    assert h.robot.look_requests == 1, "a command first makes the robot look over the tables" + h.show()
    h.step()
    assert h.bb.get(keys.PENDING_COMMANDS) == [], h.show()
    assert find(h.root, CommandIntake).busy and h.log.of("command"), "the command was not sent" + h.show()
    assert h.root.status is Status.RUNNING and h.scheduler.sequence == (), "the intake must not hold the tree" + h.show()
    h.until(lambda: list(h.scheduler.sequence) == PLAN, within=1.0, what="the memory's plan in the scheduler")
    assert h.memory.commands == [("arrange the toys", list(toy_world().names))], h.show()
    h.until(lambda: bool(h.robot.executions), within=1.0, what="the robot starts the first behaviour")
    assert h.robot.executions[0].action.behaviour == GRASP, h.show()
    h.until(h.logged("finished", behaviour=list(THROW)), within=3.0, what="the last behaviour finishes")
    h.ticks(3)

    assert [e.action.behaviour for e in h.robot.executions] == PLAN, h.show()
    assert [e["behaviour"] for e in h.log.of("finished")] == [list(b) for b in PLAN], h.show()
    assert [e["behaviour"] for e in h.log.of("started")] == [list(b) for b in PLAN], h.show()
    assert h.ctx.executed == [str(b) for b in PLAN], h.show()
    assert h.scheduler.sequence == () and not h.scheduler.stopped, h.show()
    assert h.simulator.checks == PLAN, h.show()
    kinds = h.kinds()
    assert kinds[:2] == ["command", "sequence"], h.show()
    assert h.log.of("sequence")[0]["source"] == "command", h.show()
    for b in PLAN:  # each one: verdict, started, finished, in that order
        mine = [e["kind"] for e in h.log.events if e.get("behaviour") == list(b)]
        assert mine == ["verdict", "started", "finished"], f"{b}: {mine}" + h.show()
    assert h.robot.look_requests == 1 + len(PLAN), h.show()
    assert find(h.root, Idle).status is Status.RUNNING and h.root.status is Status.RUNNING, h.show()


def test_an_object_that_comes_into_view_asks_the_command_again_and_only_the_new_part_runs(
        make: Callable[..., Harness]) -> None:
    """A toy the robot could not see when asked (behind a cereal box) comes
    into view once the plan is done: the command is asked again with it,
    the part already done is dropped, the new toy's part runs, and the same
    objects never ask again."""
    h = make()
    h.command("arrange the toys")
    h.until(h.logged("finished", behaviour=list(THROW)), within=4.0, what="the plan runs")
    h.ticks(5)
    assert len(h.memory.commands) == 1, "nothing new in view: the command is not asked again" + h.show()
    blue = [Behaviour("blue cylinder toy", "grasp", "blue cylinder toy"),
            Behaviour("blue cylinder toy", "throw", "toy box b")]
    done = toy_world().to_dict()
    for obj in done["objects"]:
        if obj["name"] == "red arc toy":
            obj.pop("on"), obj.pop("position")
            obj["in"] = "toy box a"
    done["objects"].append({"name": "blue cylinder toy", "category": "toy", "on": "table",
                            "position": [0.5, 0.3, 0.75]})
    h.robot._world = World.from_dict(done)
    h.memory.plan = [*PLAN, *blue]
    h.until(h.logged("finished", behaviour=list(blue[-1])), within=4.0, what="the new toy's part runs")
    h.ticks(5)
    assert len(h.memory.commands) == 2 and "blue cylinder toy" in h.memory.commands[1][1], h.show()
    again = [e for e in h.log.of("command") if e.get("again")]
    assert len(again) == 1 and "blue cylinder toy came into view" in again[0]["text"], h.show()
    assert [e.action.behaviour for e in h.robot.executions] == [*PLAN, *blue], "the done part ran again" + h.show()


# -- 2. the user interrupts -----------------------------------------------------------
def test_the_user_interrupts_the_robot_pauses_then_takes_the_behaviour_up_again(
        make: Callable[..., Harness]) -> None:
    quiet = 1.0
    h = make(robot=FakeRobot(steps=30), settings=Settings(quiet_period=quiet))
    execute = find(h.root, Execute)
    h.command()
    h.until(lambda: execute.status is Status.RUNNING and h.robot.executions[0].updates >= 5, within=2.0,
            what="the first behaviour executes")
    first = h.robot.executions[0]
    holds_before = h.robot.hold_still_calls

    h.robot.hand_in_view, h.robot.user_holds = True, "toy box a"
    h.step()
    assert first.cancelled and first.status is ExecStatus.FAILURE, "the execution was not cancelled" + h.show()
    assert h.log.of("interrupted") and h.log.of("interrupted")[0]["behaviour"] == list(GRASP), h.show()
    assert len(h.log.of("pause")) == 1, h.show()
    assert execute.status is Status.INVALID and h.bb.get(keys.EXECUTING) is None, h.show()
    assert h.bb.get(keys.GAZE_TARGET) == "toy box a", h.show()
    assert h.scheduler.next() == GRASP, "the interrupted behaviour must stay scheduled" + h.show()
    h.ticks(10)
    assert h.robot.hold_still_calls >= holds_before + 10, "the arms were not held still" + h.show()
    assert h.robot.looked_at[-1] == "toy box a", h.show()
    assert len(h.robot.executions) == 1, "the robot started something while the user acts" + h.show()

    h.robot.user_holds = None  # still in view, holding nothing: the gaze goes to the user
    h.ticks(2)
    assert h.bb.get(keys.GAZE_TARGET) == "toy box a", "the user's object is remembered" + h.show()

    h.robot.hand_in_view = False
    out = h.robot.time
    h.until(lambda: len(h.robot.executions) > 1, within=quiet + 1.0, what="the behaviour is taken up again")
    restart = h.log.of("started")[-1]
    assert restart["behaviour"] == list(GRASP), h.show()
    assert restart["t"] >= out - DT + quiet, f"restarted at {restart['t']} within the quiet period" + h.show()
    assert len(h.robot.executions) == 2 and h.robot.executions[1].action.behaviour == GRASP, h.show()
    assert len(h.log.of("pause")) == 1, h.show()
    h.until(h.logged("finished", behaviour=list(THROW)), within=5.0, what="the plan ends")
    assert h.ctx.executed == [str(b) for b in PLAN], h.show()


def test_a_hand_only_interruption_logs_resume_and_the_next_one_pauses_again(make: Callable[..., Harness]) -> None:
    quiet = 0.5
    h = make(robot=FakeRobot(steps=40), settings=Settings(quiet_period=quiet))
    execute = find(h.root, Execute)
    h.command()
    h.until(lambda: execute.status is Status.RUNNING, within=2.0, what="the first behaviour executes")
    for n in (1, 2):
        h.robot.hand_in_view = True
        h.ticks(5)
        h.robot.hand_in_view = False
        h.until(lambda: execute.status is Status.RUNNING, within=quiet + 1.0, what=f"executing after pause {n}")
        assert len(h.log.of("pause")) == n, f"pause {n} not logged" + h.show()
        assert len(h.log.of("resume")) == n, f"resume {n} not logged" + h.show()


# -- 3. the quiet period ends -------------------------------------------------------
def test_after_the_quiet_period_the_intention_is_inferred_and_scheduled(make: Callable[..., Harness]) -> None:
    quiet = 1.0
    h = make(settings=Settings(quiet_period=quiet))
    perceive, infer, watch = find(h.root, Perceive), find(h.root, InferIntent), find(h.root, WatchUser)
    h.robot.hand_in_view, h.robot.user_holds = True, "red arc toy"
    h.ticks(5)
    perceive.see([GRASP, Behaviour("toy box z", "grasp", "toy box z")])  # an unknown object is left out
    h.ticks(5)
    assert h.bb.get(keys.USER_BEHAVIOURS) == [GRASP, Behaviour("toy box z", "grasp", "toy box z")], h.show()
    assert [e["behaviour"] for e in h.log.of("user")] == [list(GRASP), ["toy box z", "grasp", "toy box z"]]
    assert watch.status is Status.RUNNING and h.log.of("pause"), h.show()

    h.robot.hand_in_view, h.robot.user_holds = False, None
    last_seen = h.robot.time - DT  # the last tick with the hand in view
    asked_at: list[float] = []
    for _ in range(round((quiet + 0.2) / DT)):
        t = h.robot.time
        h.step()
        if infer.busy and not asked_at:
            asked_at.append(t)
    assert asked_at, "InferIntent did not ask the memory" + h.show()
    assert asked_at[0] >= last_seen + quiet - 1e-9, f"asked at {asked_at[0]:.3f} s, inside the quiet period" + h.show()
    assert h.log.of("resume"), h.show()
    h.until(h.logged("sequence", source="intention"), within=1.0, what="the continuation arrives")
    assert h.memory.prefixes == [([GRASP], ["red arc toy", *[n for n in toy_world().names if n != "red arc toy"]])], \
        h.show()
    event = h.log.of("sequence")[-1]
    assert event["user"] == [list(GRASP), ["toy box z", "grasp", "toy box z"]], h.show()
    assert event["behaviours"] == [list(MOVE), list(THROW)], h.show()
    assert list(h.scheduler.sequence) == [MOVE, THROW], h.show()
    assert h.bb.get(keys.USER_BEHAVIOURS) == [], h.show()
    assert h.scheduler.events[-1].detail == "intention", h.show()
    h.until(h.logged("finished", behaviour=list(THROW)), within=3.0, what="the robot continues the task")
    assert not h.memory.commands, h.show()


# -- 4. a repair is inserted --------------------------------------------------------------
def test_a_behaviour_that_cannot_run_gets_a_repair_inserted_before_it(make: Callable[..., Harness]) -> None:
    h = make(simulator=FakeSimulator(reject={MOVE: 1}))
    repair = find(h.root, Repair)
    h.command()
    h.until(h.logged("verdict", behaviour=list(MOVE), executable=False), within=3.0, what="MOVE is rejected")
    assert h.bb.get(keys.REPAIR_PENDING) == Verdict(MOVE, False, None, OBSTRUCTED), h.show()
    h.until(h.logged("repair"), within=1.0, what="the repair")
    assert h.repairer.calls == [(MOVE, OBSTRUCTED)], h.show()
    assert h.scheduler.sequence == (R1, R2, MOVE, THROW), h.show()
    event = h.log.of("repair")[0]
    assert event["repair"] == [list(R1), list(R2)] and event["status"] == "repaired", h.show()
    assert repair.status is Status.SUCCESS and h.bb.get(keys.REPAIR_PENDING) is None, h.show()
    assert find(h.root, RepairLimit).repairs == {str(MOVE): 1}, h.show()
    h.until(lambda: h.robot.executions[-1].action.behaviour == R1, within=1.0, what="R1 executes")
    h.until(h.logged("finished", behaviour=list(THROW)), within=3.0, what="the plan ends")
    assert h.ctx.executed == [str(b) for b in (GRASP, R1, R2, MOVE, THROW)], h.show()
    assert not h.log.of("stopped"), h.show()


def test_an_execution_that_fails_is_repaired_with_its_reason(make: Callable[..., Harness]) -> None:
    robot = FakeRobot()
    robot.fail[GRASP] = OBSTRUCTED
    h = make(robot=robot)
    h.command()
    h.until(h.logged("failed", behaviour=list(GRASP)), within=2.0, what="the grasp fails")
    assert h.log.of("failed")[0]["reason"]["kind"] == "obstructed", h.show()
    robot.fail.clear()
    h.until(h.logged("repair"), within=1.0, what="the repair")
    assert h.repairer.calls == [(GRASP, OBSTRUCTED)], h.show()
    assert h.scheduler.sequence == (R1, R2, *PLAN), h.show()
    h.until(h.logged("finished", behaviour=list(THROW)), within=3.0, what="the plan ends")


def test_a_check_that_finds_an_unseen_object_in_the_way_looks_before_it_repairs(
        make: Callable[..., Harness]) -> None:
    """An object that appeared where the head was not looking is in the scene the check plans in, not in the
    world seen so far, from which no repair can set it aside: the robot looks first, and that is no repair."""
    unseen = Reason(ReasonKind.OBSTRUCTED, "'red arc toy' is obstructed by 'blue bottle'", objects=("blue bottle",))
    h = make(simulator=FakeSimulator(reject={MOVE: 2}, reason=unseen), settings=Settings(max_repairs=1))
    h.command()
    h.until(h.logged("look"), within=3.0, what="the look")
    assert "blue bottle in the way, not seen yet" in h.log.of("look")[0]["text"], h.show()
    assert h.robot.look_requests >= 2 and not h.repairer.calls, h.show()  # the command's look, then this one
    assert not find(h.root, RepairLimit).repairs, "a look is no repair" + h.show()
    h.until(h.logged("repair"), within=2.0, what="the repair, after the second check")
    assert h.repairer.calls == [(MOVE, unseen)] and len(h.log.of("look")) == 1, h.show()
    h.until(h.logged("finished", behaviour=list(THROW)), within=3.0, what="the plan ends")
    assert not h.log.of("stopped"), h.show()


# -- 5. the retry limit ---------------------------------------------------------------
def test_after_max_repairs_the_limit_fails_without_repairing_and_give_up_stops(make: Callable[..., Harness]) -> None:
    wait = Behaviour("toy box b", "wait", "toy box b")  # a repair that changes nothing
    h = make(simulator=FakeSimulator(reject={MOVE: 10**6}), repairer=FakeRepairer(plan=(wait,)),
             settings=Settings(max_repairs=2))
    limit, repair, give_up = find(h.root, RepairLimit), find(h.root, Repair), find(h.root, GiveUp)
    assert limit.name == "At most 2 repairs" and limit.limit == 2
    h.command()
    statuses: list[tuple[Status, Status]] = []
    for _ in range(round(8.0 / DT)):
        h.step()
        if h.log.of("stopped"):
            statuses.append((limit.status, repair.status))
            break
    assert h.log.of("stopped"), "Give up never stopped" + h.show()
    assert statuses == [(Status.FAILURE, Status.INVALID)], f"limit, repair: {statuses}" + h.show()
    assert give_up.status is Status.SUCCESS, h.show()
    assert len(h.repairer.calls) == 2, f"{len(h.repairer.calls)} repairs" + h.show()
    assert len(h.log.of("repair")) == 2 and h.ctx.executed == [str(GRASP), str(wait), str(wait)], h.show()
    stopped = h.log.of("stopped")[0]
    assert stopped["reason"] == "still not executable after 2 repairs", h.show()
    assert stopped["behaviour"] == list(MOVE), h.show()
    assert "still not executable after 2 repairs" in stopped["text"], h.show()
    assert h.scheduler.stopped and h.scheduler.sequence == (), h.show()
    assert h.bb.get(keys.REPAIR_PENDING) is None and h.bb.get(keys.REPAIR_FAILURE) is None, h.show()
    assert not limit.repairs, "the count starts afresh for the next sequence" + h.show()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=1.0, what="the robot goes home")
    assert len(h.repairer.calls) == 2, h.show()


# -- 6. go home after a stop ------------------------------------------------------------
def test_after_a_stop_the_robot_sets_down_what_it_holds_and_goes_home(make: Callable[..., Harness]) -> None:
    robot = FakeRobot(toy_world(held={"right": "green square toy"}))
    robot.hands = {"right": "green square toy"}
    h = make(robot=robot, simulator=FakeSimulator(reject={GRASP: 10**6}),
             repairer=FakeRepairer(RepairStatus.FAILED, reason="no plan found"))
    h.command()
    h.until(h.logged("stopped"), within=3.0, what="the stop")
    stopped = h.log.of("stopped")[0]
    assert stopped["reason"] == "no plan found" and stopped["behaviour"] == list(GRASP), h.show()
    assert "no executable behaviour" in stopped["text"] and "no plan found" in stopped["text"], h.show()
    assert h.scheduler.stopped and h.scheduler.next() is None, h.show()
    assert h.repairer.calls == [(GRASP, OBSTRUCTED)], h.show()
    assert not robot.executions, "nothing of the plan may run" + h.show()

    h.until(lambda: h.bb.get(keys.WENT_HOME), within=2.0, what="the robot reaches its initial state")
    actions = [(e.action.action, e.action.args, e.action.hand) for e in robot.executions]
    assert actions == [("locate-table", ("green square toy", "right", "table"), "right"),
                       ("release", ("green square toy", "right"), "right"),
                       ("rest", (), None)], h.show()
    assert all(e.status is ExecStatus.SUCCESS for e in robot.executions), h.show()
    homes = h.log.of("home")
    assert "setting down green square toy" in homes[0]["text"] and homes[-1]["text"] == "at the initial state"
    assert [e["home"] for e in h.log.of("started")] == [True] * 3, h.show()

    h.ticks(10)
    assert robot.holding() == {} and not robot.running and len(robot.executions) == 3, h.show()
    assert find(h.root, Idle).status is Status.RUNNING, "the robot ends idle" + h.show()
    assert h.bb.get(keys.GAZE_TARGET) is None, h.show()

    h.command("arrange the toys again")  # a new sequence: checked afresh, and a second stop goes home again
    h.until(lambda: not h.scheduler.stopped, within=1.0, what="the new sequence")
    h.until(lambda: len(h.log.of("stopped")) == 2, within=2.0, what="the second stop")
    h.until(lambda: len(h.log.of("home")) == 4, within=2.0, what="home again")
    assert h.log.of("home")[-1]["text"] == "at the initial state" and h.bb.get(keys.WENT_HOME), h.show()
    assert [e.action.action for e in robot.executions[3:]] == ["rest"], h.show()


def test_going_home_tries_other_spots_then_its_place_and_never_lets_go_over_nothing(
        make: Callable[..., Harness]) -> None:
    """A set-down on the way home that fails is tried again (the robot rules
    the failed spot out, so the next try goes elsewhere), then at the
    object's original place; where none is reached the hand keeps the
    object rather than open over nothing (an outside tester's sugar fell to
    the floor after two failed set-downs)."""
    robot = FakeRobot(toy_world(held={"right": "green square toy"}))
    robot.hands = {"right": "green square toy"}
    blocked = Reason(ReasonKind.NO_PATH, "every arm pose for it collides")
    robot.fail = {Behaviour("green square toy", "locate", "table"): blocked,
                  Behaviour("green square toy", "locate", "green square toy"): blocked}
    h = make(robot=robot, simulator=FakeSimulator(reject={GRASP: 10**6}),
             repairer=FakeRepairer(RepairStatus.FAILED, reason="no plan found"))
    h.command()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=4.0, what="the robot reaches its initial state")
    assert [e.action.action for e in robot.executions] == ["locate-table"] * SET_DOWN_TRIES + ["locate-back", "rest"], \
        h.show()
    assert robot.holding() == {"right": "green square toy"}, "the hand let go of it" + h.show()
    assert any(e["text"] == "still holding green square toy: no spot to set it down" for e in h.log.of("home")), h.show()


@pytest.mark.parametrize("tray_too", [False, True], ids=["on-the-tray", "nowhere"])
def test_going_home_sets_it_on_a_tray_where_no_table_spot_is_reached(make: Callable[..., Harness],
                                                                     tray_too: bool) -> None:
    """Every table spot and its own place blocked (a fuzzed drop left a bowl where every set-down ran into a
    tray): a place at the table (the tray) next, carried to and set down on, then released; where that fails
    too the hand keeps it."""
    data = toy_world(held={"right": "green square toy"}).to_dict()
    data["objects"].append({"name": "tray", "category": "place", "on": "table", "position": [0.6, 0.3, 0.75]})
    robot = FakeRobot(World.from_dict(data))
    robot.hands = {"right": "green square toy"}
    blocked = Reason(ReasonKind.NO_PATH, "the right hand's straight move is blocked by tray")
    robot.fail = {Behaviour("green square toy", "locate", "table"): blocked,
                  Behaviour("green square toy", "locate", "green square toy"): blocked}
    if tray_too:
        robot.fail[Behaviour("green square toy", "locate", "tray")] = blocked
    h = make(robot=robot, simulator=FakeSimulator(reject={GRASP: 10**6}),
             repairer=FakeRepairer(RepairStatus.FAILED, reason="no plan found"))
    h.command()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=5.0, what="the robot reaches its initial state")
    on_tray = ["move-to-item", "locate-at-place"]
    then = ["rest"] if tray_too else ["release", "rest"]
    assert [e.action.action for e in robot.executions] == \
        ["locate-table"] * SET_DOWN_TRIES + ["locate-back", *on_tray, *then], h.show()
    assert robot.executions[-len(then) - 1].action.args == ("green square toy", "tray", "right", "table"), h.show()
    assert robot.holding() == ({"right": "green square toy"} if tray_too else {}), h.show()


def test_going_home_drives_the_base_back_to_its_first_table(make: Callable[..., Harness]) -> None:
    h = make(robot=FakeRobot(table="counter"), simulator=FakeSimulator(reject={GRASP: 10**6}),
             repairer=FakeRepairer(RepairStatus.FAILED, reason="no plan found"))
    h.command()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=4.0, what="home")
    assert [(e.action.action, e.action.args) for e in h.robot.executions] == [("go", ("counter", "table")),
                                                                              ("rest", ())], h.show()


# -- 7. a job raises -------------------------------------------------------------------
def test_a_memory_that_raises_is_a_logged_failure_and_the_tree_keeps_ticking(make: Callable[..., Harness]) -> None:
    h = make(memory=FakeMemory(raises=RuntimeError("the memory broke")))
    h.command()
    h.until(h.logged("failed"), within=1.0, what="the failure")  # until() raises if tick() does
    failed = h.log.of("failed")[0]
    assert failed["error"] == "RuntimeError: the memory broke" and failed["job"] == "memory", h.show()
    assert "RuntimeError" in failed["text"], h.show()
    h.ticks(30)
    assert h.scheduler.sequence == () and not h.scheduler.stopped, h.show()
    assert h.log.of("sequence")[-1]["text"].endswith("empty plan"), h.show()
    assert not h.robot.executions and not h.log.of("stopped"), h.show()
    assert h.root.status is Status.RUNNING and find(h.root, Idle).status is Status.RUNNING, h.show()

    h.memory.raises = None  # the next command goes through
    h.command()
    h.until(lambda: list(h.scheduler.sequence) == PLAN, within=1.0, what="the next command's plan")


def test_a_memory_that_raises_while_inferring_leaves_nothing_to_continue(make: Callable[..., Harness]) -> None:
    h = make(memory=FakeMemory(raises=RuntimeError("the memory broke")), settings=Settings(quiet_period=0.2))
    find(h.root, Perceive).see([GRASP])
    h.until(h.logged("failed"), within=1.0, what="the failure")
    assert h.log.of("failed")[0]["error"] == "RuntimeError: the memory broke", h.show()
    h.ticks(10)
    assert h.bb.get(keys.USER_BEHAVIOURS) == [] and h.scheduler.sequence == (), h.show()
    assert h.log.of("sequence")[-1]["source"] == "intention", h.show()
    assert find(h.root, Idle).status is Status.RUNNING, h.show()


def test_a_repairer_that_raises_is_a_logged_failure_then_give_up_stops(make: Callable[..., Harness]) -> None:
    h = make(simulator=FakeSimulator(reject={GRASP: 10**6}), repairer=FakeRepairer(raises=RuntimeError("no domain")))
    h.command()
    h.until(h.logged("stopped"), within=3.0, what="the stop")
    failed = [e for e in h.log.of("failed") if e.get("job") == "repair"]
    assert failed and failed[0]["error"] == "RuntimeError: no domain", h.show()
    stopped = h.log.of("stopped")[0]
    assert stopped["reason"] == "the repair planner raised RuntimeError: no domain", h.show()
    assert h.kinds().index("failed") < h.kinds().index("stopped"), h.show()
    assert h.scheduler.stopped and h.scheduler.sequence == (), h.show()
    assert len(h.repairer.calls) == 1, "a raising repair is not retried" + h.show()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=1.0, what="home")


def test_a_simulator_that_raises_is_not_executable_then_recovery_stops(make: Callable[..., Harness]) -> None:
    h = make(simulator=FakeSimulator(raises=RuntimeError("no world")), repairer=FakeRepairer(status=RepairStatus.FAILED,
                                                                                           reason="no plan found"))
    h.command()
    h.until(h.logged("stopped"), within=3.0, what="the stop")
    failed = [e for e in h.log.of("failed") if e.get("job") == "internal simulation"]
    assert len(failed) == 1 and failed[0]["error"] == "RuntimeError: no world", "checked once, not forever" + h.show()
    assert h.repairer.calls and "internal simulator raised RuntimeError" in str(h.repairer.calls[0][1]), h.show()
    h.until(lambda: h.bb.get(keys.WENT_HOME), within=1.0, what="home")


# -- 8. the tree without PyBullet, OMPL or torch -----------------------------------------
BLOCKED = ("pybullet", "ompl", "torch")


def test_the_tree_imports_without_pybullet_ompl_or_torch() -> None:
    code = textwrap.dedent(f"""
        import importlib.abc, sys

        BLOCKED = {BLOCKED!r}

        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.partition(".")[0] in BLOCKED:
                    raise ModuleNotFoundError(f"No module named {{name!r}} (blocked)", name=name)
                return None

        sys.meta_path.insert(0, Block())
        for name in [m for m in sys.modules if m.partition(".")[0] in BLOCKED]:
            del sys.modules[name]

        import bt_exec.tree
        import bt_exec.tree.build
        root = bt_exec.tree.build.build_tree()
        assert root.name == "Adaptive executive"
        loaded = sorted(m for m in sys.modules if m.partition(".")[0] in ("robot", "memory", *BLOCKED))
        assert not loaded, loaded
        try:
            import torch  # noqa: F401
        except ImportError:
            pass
        else:
            raise AssertionError("the finder did not block torch")
        print("ok")
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stdout + done.stderr

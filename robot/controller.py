"""The robot as the executive sees it: one object that owns the live scene,
the planning copy and its worker, perception, the simulated user and the
recognizer, and advances them together one control step at a time."""

from __future__ import annotations

import time
from collections.abc import Sequence
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.actions import GroundAction
from core.faults import Fault
from core.jobs import Foreground
from core.language import Behaviour
from core.ports import ExecStatus, SimulatorPort
from core.reasons import Reason, ReasonKind
from core.world import HANDS, Hand, World
from robot.disturb import Disturber
from robot.execution import Execution
from robot.feasibility import ArmFeasibility
from robot.geometry import top
from robot.perception import Perception, in_view, read_world
from robot.primitive_planning import CONTROL_DT, SUBSTEPS, Planning
from robot.render import render, save_png
from robot.scene import Scene
from robot.scene_state import Snapshot
from robot.skills import BASE_SHIFTS, SHIFT_REACH_X, to_park
from robot.user import SimulatedUser, UserRecognizer

LOOK_EVERY = 3.0  # seconds of sim time between camera renders, besides gaze changes


@dataclass(frozen=True)
class Outcome:
    ok: bool
    reason: Reason | None
    sim_time: float


@dataclass
class Timing:
    """Wall time spent per part, for the benchmarks."""

    physics: float = 0.0
    perception: float = 0.0
    user: float = 0.0


class RobotController:
    def __init__(self, world: World, source: str = "<world>", *, planner: str = "RRTConnect",
                 plan_timeout: float = 1.0, seed: int = 0, user_table: str | None = None, gui: bool = False) -> None:
        #: `gui`: the live scene in PyBullet's GUI window (the planning copy stays headless).
        self.live = Scene(world, source, gui=gui)
        try:
            self.planning = Planning(Scene(world, source, planning=True), lambda: self.live.time, planner=planner,
                                     timeout=plan_timeout,
                                     seed=seed)
        except Exception:
            self.live.close()
            raise
        self.seed = seed
        # what the check rules out the execution skips too, and what it chose the execution does
        self.planning.scene.spot_vetoes = self.live.spot_vetoes
        self.planning.scene.spot_chosen = self.live.spot_chosen
        self.planning.scene.base_chosen = self.live.base_chosen
        self.planning.scene.grasp_chosen = self.live.grasp_chosen
        self.planning.scene.keep_clear = self.live.keep_clear
        self.planning.scene.blocked_from = self.live.blocked_from
        #: The tick holds it; the planning copy's worker gives way to it.
        self.foreground = Foreground()
        self.planning.scene.robot.give_way = self.foreground.give_way
        self.perception = Perception(self.live)
        self.perception.look_around()
        self.user = SimulatedUser(self.live, user_table)
        self.recognizer = UserRecognizer(self.live, self.user.body)
        self.disturber = Disturber(self.live, self.planning.scene, self.planning.lock, self.perception, self.user,
                                   self.recognizer, np.random.default_rng(seed))
        self._snapshot = self.live.snapshot()
        #: The snapshot as of each request: a worker's job runs in a copy of
        #: the context it was submitted from (`core.jobs`), so a geometric
        #: check reads the scene it was asked about, not the one the loop has
        #: stepped to by the time the worker gets there (which depended on the
        #: machine's speed: one check started from 0.883 s of sim time in one
        #: run and from 1.000 s in another).
        self._asked: ContextVar[Snapshot | None] = ContextVar(f"bt-exec-snapshot-{id(self)}")
        self._asked.set(self._snapshot)
        self.feasibility = ArmFeasibility(self.planning, lambda: self._asked.get(None) or self._snapshot, seed=seed)
        self.timing = Timing()
        self._last_look = 0.0
        self._gaze: str | None = None
        self._executions = 0
        self._look_requested = False
        self._look_around = False

    @property
    def time(self) -> float:
        return self.live.time

    # -- one control step ------------------------------------------------------
    def step(self) -> list[Behaviour]:
        """Advance the user, physics and perception by one control step;
        returns the user behaviours recognised in it."""
        t0 = time.perf_counter()
        self.user.update(CONTROL_DT)
        t1 = time.perf_counter()
        self.live.step(SUBSTEPS)
        t2 = time.perf_counter()
        seen = self.recognizer.update(CONTROL_DT)
        if self._look_around:
            self._look_around = False
            self.perception.look_around()
            self.look_at_object(self._gaze)
        if self._look_requested or self.live.time - self._last_look >= LOOK_EVERY:
            self.look()
        self._snapshot = self.live.snapshot()
        self._asked.set(self._snapshot)
        t3 = time.perf_counter()
        self.timing.user += t1 - t0
        self.timing.physics += t2 - t1
        self.timing.perception += t3 - t2
        return seen

    def look(self) -> set[str]:
        """Render the head camera now (about 40 ms)."""
        self._last_look = self.live.time
        self._look_requested = False
        return self.perception.look()

    def request_look(self, around: bool = False) -> None:
        """Render at the end of this control step (the tree never renders:
        a tick stays short); `around`: over every table, then back to the gaze."""
        self._look_requested = True
        self._look_around = self._look_around or around

    def snapshot(self) -> Snapshot:
        return self._snapshot

    # -- what the executive asks -----------------------------------------------
    def world(self) -> World:
        return self.perception.world()

    def user_hand_in_view(self) -> bool:
        """The turn-taking trigger: the user's hand is over a table and in the
        head camera's field of view."""
        return self.recognizer.hand_in_workspace() and in_view(self.live, tuple(self.recognizer.hand_position()))

    def start(self, action: GroundAction) -> Execution:
        """The execution of `action`; an arm it does not use that a pause left
        out in the workspace goes back to rest first (holding what it holds)."""
        self._executions += 1
        return Execution(self.live, self.planning, action, seed=self.seed + self._executions,
                         park=to_park(self.live, action))

    def look_at_object(self, name: str | None) -> tuple[float, float, float] | None:
        """Gaze: the head at an object (or a hand: 'left hand'), None: ahead."""
        target: tuple[float, float, float] | None = None
        if name is not None:
            hand = name.removesuffix(" hand")
            if hand in HANDS:
                pos, _ = self.live.robot.ee_pose(hand)
                target = (float(pos[0]), float(pos[1]), float(pos[2]))
            elif name in self.live.bodies:
                x, y, _ = self.live.position(name)
                target = (x, y, top(self.live, name))
            elif name == "user":
                hx, hy, hz = self.recognizer.hand_position()
                target = (float(hx), float(hy), float(hz))
        changed = name != self._gaze
        self._gaze = name
        self.live.robot.look_at(target)
        if changed and target is not None:
            self.request_look()
        return target

    def perform(self, behaviour: Behaviour | tuple[str, str, str], simulator: SimulatorPort, *,
                limit: float = 60.0) -> Outcome:
        """Check (with `simulator`, an internal simulator over this robot's
        `feasibility`) and execute one behaviour to its end: blocking; tests,
        benchmarks and scripts use it, the executive ticks instead."""
        verdict = simulator.check(self.world(), behaviour)
        if not verdict.executable or verdict.action is None:
            return Outcome(False, verdict.reason, 0.0)
        execution = self.start(verdict.action)
        self.look_at_object(verdict.action.items[0] if verdict.action.items else None)
        start = self.live.time
        while execution.update() is ExecStatus.RUNNING:
            self.step()
            self.planning.settle()
            if self.live.time - start > limit:
                execution.cancel()
                break
        self.look()
        return Outcome(execution.status == "success", execution.reason, self.live.time - start)

    # -- faults (core.faults) --------------------------------------------------
    def check_fault(self, fault: Fault) -> str | None:
        return self.disturber.check(fault)

    def disturb(self, fault: Fault) -> str:
        """Someone changes the world now (the robot is not told)."""
        return self.disturber.apply(fault)

    def lost(self) -> dict[str, list[str]]:
        return self.disturber.lost()

    def out_of_reach(self) -> list[str]:
        """Graspable objects on the robot's table that neither hand can take
        from where the base stands (the geometric check of a grasp), each
        with its position and the region the arms reach."""
        world = self.truth()
        here = self.live.current_table().name
        out = []
        for obj in world.objects:
            if obj.hand is not None or obj.on != here or "graspable" not in obj.affordances:
                continue
            b = Behaviour(obj.name, "grasp", obj.name)
            reasons = [self.feasibility.check(world, GroundAction(b, "grasp", (obj.name, h, here), h)) for h in HANDS]
            if all(r is not None and r.kind is ReasonKind.UNREACHABLE for r in reasons):  # no arm pose, not a blocked path
                x, y, _ = obj.position or (0.0, 0.0, 0.0)
                lo = min(s[0] for s in BASE_SHIFTS) + SHIFT_REACH_X[0]
                hi = max(s[0] for s in BASE_SHIFTS) + SHIFT_REACH_X[1]
                out.append(f"'{obj.name}' at ({x:.2f}, {y:.2f}) on {here} is out of both arms' reach ({reasons[0]}); "
                           f"from the base poses at a table they reach about x {lo:.2f}-{hi:.2f} m ahead of its "
                           f"stand pose")
        return out

    def holding(self) -> dict[Hand, str]:
        return {h: v.name for h, v in self.live.held.items()}

    # -- the rest of the robot port (core.ports.RobotPort) ---------------------
    def user_holding(self) -> str | None:
        return self.recognizer.holding

    def hold_still(self) -> None:
        self.live.robot.hold_still()

    def base_table(self) -> str:
        return self.live.current_table().name

    # -- the simulation port (core.ports.SimulationPort) -----------------------
    def settle(self) -> None:
        self.planning.settle()

    @property
    def user_busy(self) -> bool:
        return self.user.busy

    def user_perform(self, behaviours: Sequence[Behaviour]) -> None:
        self.user.perform(list(behaviours))

    def recognised(self) -> list[Behaviour]:
        return list(self.recognizer.behaviours)

    def truth(self) -> World:
        return read_world(self.live, list(self.live.bodies))

    def time_spent(self) -> dict[str, float]:
        return {"motion planning": self.planning.planning_time, "physics": self.timing.physics,
                "perception": self.timing.perception}

    def save_png(self, path: Path, size: tuple[int, int] = (480, 360)) -> None:
        save_png(self.live, path, size=size)

    def frame(self, size: tuple[int, int] = (480, 360)) -> bytes:
        return render(self.live, size=size).tobytes()

    def things_on_floor(self) -> list[str]:
        return self.disturber.on_floor()

    def rest_arms_error(self) -> float:
        robot = self.live.robot
        return max(float(np.max(np.abs(robot.q(h) - robot.arms[h].rest))) for h in HANDS)

    def close(self) -> None:
        self._asked.set(None)  # the context outlives the controller (a batch worker runs many): keep no scene in it
        self.planning.close()
        self.live.close()

"""Planning one primitive's motion: the jobs the planning worker runs.

`Planning` owns the planning copy of the scene and the worker that plans
in it; `plan_primitive` and `plan_turn` build the job for a free-space
motion, a straight line or a turn of the held object, each returning a
`Planned` trajectory or the reason there is none.  `Execution` follows
what they return on the live scene.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from core.jobs import Job, SimTimeExecutor
from core.reasons import Reason, ReasonKind
from robot.body import ARM_JOINTS
from robot.grip import Point
from robot.kinematics import first_goal, line_ik, orn_error, solve_ik
from robot.motion import (
    CLEARANCE,
    TOUCH_CLEARANCE,
    CollisionCounter,
    MotionPlanner,
    get_collision_fn,
    get_extend_fn,
    time_parameterize,
)
from robot.scene import DT, Scene
from robot.scene_state import Snapshot
from robot.skills import (
    Home,
    Line,
    Primitive,
    Reach,
    Turn,
)

SUBSTEPS = 4
CONTROL_DT = DT * SUBSTEPS  # 1/60 s
#: Turns of the hand about the vertical a pose may take (radians): level
#: hands straight ahead of a shoulder are near a singularity.
TURNS = (0.0, 0.2, -0.2, 0.45, -0.45, 0.7, -0.7)


@dataclass
class Planned:
    trajectory: list[np.ndarray]
    reason: Reason | None = None
    planning_time: float = 0.0
    prims: list[Primitive] = field(default_factory=list)
    #: The arm's pose where a standing object blocked the motion (`robot.geometry.note_blocked`).
    blocked_at: np.ndarray | None = None


TILT_CLEARANCE = 0.005  # metres a tilted held object keeps from what it is not poured into
LATENCY_S = 0.15  # sim seconds from asking for a plan to seeing it


class Planning:
    """The planning scene and the one worker that may touch it (the
    project's sim-time executor: results appear `LATENCY_S` of sim time
    after the request, so a run never depends on wall time).

    OMPL calls back into Python for every collision check; with Python's
    default 5 ms GIL switch interval a busy control loop makes each callback
    wait a whole interval (a 10x slower planner).  The CLI lowers it
    (`sys.setswitchinterval(0.0002)`); a program that embeds the robot
    should do the same.
    """

    def __init__(self, scene: Scene, clock: Callable[[], float], *, planner: str = "RRTConnect",
                 timeout: float = 1.0, seed: int = 0) -> None:
        self.scene = scene
        self.motion = MotionPlanner(scene, planner, timeout=timeout, seed=seed)
        self.executor = SimTimeExecutor(clock, latency={"motion": LATENCY_S}, name="robot-planning")
        self.lock = threading.Lock()
        self.planning_time = 0.0

    def submit(self, snap: Snapshot, job: Callable[[Scene], Planned]) -> Job[Planned]:
        """Plan in the worker, from the state in `snap`."""
        def run() -> Planned:
            with self.lock:
                self.scene.apply(snap)
                out = job(self.scene)
                self.planning_time += out.planning_time
                return out
        return self.executor.submit("motion", run)

    def settle(self) -> None:
        """Wait for every plan due by now (between ticks)."""
        self.executor.settle()

    def run_now(self, snap: Snapshot, job: Callable[[Scene], Planned]) -> Planned:
        return self.submit(snap, job).result()

    def close(self) -> None:
        self.executor.close()
        self.scene.close()


def plan_turn(prim: Turn) -> Callable[[Scene], Planned]:
    """Tilt the wrist (pour), towards the side where the held object's sweep
    hits nothing; there and back, with a hold in between."""

    def job(scene: Scene) -> Planned:
        robot = scene.robot
        q = robot.q(prim.hand)
        arm = robot.arms[prim.hand]
        j = len(ARM_JOINTS) - 1
        # only the wrist turns, slowly, and the arm tracks that to a millimetre: what it holds may
        # tilt within 5 mm of what stands beside the receptacle (a cereal box beside the bowl)
        collision = get_collision_fn(scene, prim.hand, allow=(prim.target,) if prim.target else (),
                                     held_clearance=TILT_CLEARANCE)
        for angle, sign in ((prim.angle, 1.0), (prim.angle, -1.0), (0.75 * prim.angle, 1.0), (0.75 * prim.angle, -1.0)):
            end = float(np.clip(q[j] + sign * angle, arm.lower[j], arm.upper[j]))
            if abs(end - q[j]) < 0.8 * angle:
                continue  # the joint limit leaves too little tilt this way
            tilted = q.copy()
            tilted[j] = end
            sweep = [q + (tilted - q) * k / 8 for k in range(1, 9)]
            free = not any(collision(s) for s in sweep)
            robot.set_q(prim.hand, q)
            scene.follow_held()
            if free:
                out = time_parameterize([q, tilted], CONTROL_DT, 2.5)
                out += [tilted] * int(prim.hold / CONTROL_DT)
                out += time_parameterize([tilted, q], CONTROL_DT, 2.5)
                return Planned(out)
        return Planned([], Reason(ReasonKind.NO_PATH, f"no room to tilt what the {prim.hand} hand holds", hand=prim.hand))
    return job


def _plan_line(scene: Scene, prim: Line, pos: Point, counter: CollisionCounter) -> Planned:
    """A straight move of `prim`'s hand to `pos` (joint-continuous IK, else a
    joint-space move), free at every step but where it may touch."""
    hand, robot, touch = prim.hand, scene.robot, prim.touch
    clearance = 0.0  # short straight moves (approach, lift, retreat) go close to things on purpose
    collision = get_collision_fn(scene, hand, allow=prim.allow, counter=counter, clearance=clearance, touch=touch)
    q0 = robot.q(hand)
    # keep the turn about the vertical that the motion before it chose
    ee_orn = robot.ee_pose(hand)[1]
    orn = min((prim.orn if t == 0.0 else turned(prim.orn, t) for t in TURNS),
              key=lambda o: orn_error(o, ee_orn))
    path = line_ik(robot, hand, pos, orn)
    if path is None:  # no straight line in joint-continuous IK: a joint-space move instead
        goal_q = solve_ik(robot, hand, pos, orn, seeds=8, seed_q=q0, collision_fn=collision)
        if goal_q is None:
            return Planned([], Reason(ReasonKind.UNREACHABLE, f"the {hand} hand cannot move straight there",
                                      hand=hand))
        path = [q0, *get_extend_fn(0.02)(q0, goal_q)]
    touching = set(counter.last) if collision(q0) else set()  # contacts the move starts in may stay
    counter.last = ()
    allow = prim.allow
    if touching:
        collision = get_collision_fn(scene, hand, allow=allow, counter=counter, ignore_labels=touching,
                                     clearance=clearance, touch=touch)
        if collision(q0) and counter.last and counter.last[0] in touching:  # what it holds starts inside it
            allow = (*allow, *(n for n in touching if n in scene.bodies))
            collision = get_collision_fn(scene, hand, allow=allow, counter=counter, ignore_labels=touching,
                                         clearance=clearance, touch=touch)
        counter.last = ()
    # on the way the fingers keep clear of what they go around (a finger sliding along it shoves
    # it); only where the move ends may they touch it
    on_the_way = collision if not touch else get_collision_fn(
        scene, hand, allow=allow, counter=counter, ignore_labels=touching or None, clearance=clearance,
        touch=touch, touch_depth=-TOUCH_CLEARANCE)
    bad = next((q for q in path[1:-1] if on_the_way(q)), None)
    if bad is None and len(path) > 1 and collision(path[-1]):
        bad = path[-1]
    robot.set_q(hand, q0)
    scene.follow_held()
    if bad is not None:
        what = counter.last[0] if counter.last else "something"
        return Planned([], Reason(ReasonKind.NO_PATH, f"the {hand} hand's straight move is blocked by {what}",
                                  objects=counter.last if what in scene.bodies else (), hand=hand), blocked_at=bad)
    return Planned(time_parameterize(path, CONTROL_DT, 0.8))


def plan_primitive(planning: Planning, prim: Reach | Line | Home) -> Callable[[Scene], Planned]:
    """The job that turns one motion primitive into a joint trajectory."""

    def job(scene: Scene) -> Planned:
        hand = prim.hand
        robot = scene.robot
        counter = CollisionCounter()
        if isinstance(prim, Line):
            # the end the primitive names, else its fallbacks in order (a retreat that runs
            # into the other arm draws back less far up); the first end's reason if none is free
            first: Planned | None = None
            for pos in (prim.pos, *prim.fallbacks):
                planned = _plan_line(scene, prim, pos, counter)
                if planned.reason is None:
                    return planned
                first = first or planned
            assert first is not None
            return first
        clearance = CLEARANCE
        collision = get_collision_fn(scene, hand, allow=prim.allow, counter=counter, clearance=clearance)
        q0 = robot.q(hand)
        if isinstance(prim, Home):
            goal = robot.arms[hand].rest
        else:
            # the approach may turn about the vertical (about the grasp point, for a side grasp)
            poses = ((prim.pos if turn == 0.0 or prim.pivot is None else turned_about(prim.pos, prim.pivot, turn),
                      prim.orn if turn == 0.0 else turned(prim.orn, turn)) for turn in TURNS if abs(turn) <= prim.max_turn)
            goal_or_none = first_goal(robot, hand, poses, seeds=8, collision_fn=collision, seed_q=q0)
            if goal_or_none is None:
                plain = solve_ik(robot, hand, prim.pos, prim.orn, seeds=8, seed_q=q0)
                if plain is None:
                    return Planned([], Reason(ReasonKind.UNREACHABLE, f"the {hand} hand cannot get there: no arm pose "
                                              "reaches it", hand=hand))
                # what a pose that reaches it runs into: an object repair may set aside, or the robot itself
                counter.last = ()
                collision(plain)
                robot.set_q(hand, q0)
                scene.follow_held()
                what = counter.last[0] if counter.last else ""
                return Planned([], Reason(ReasonKind.NO_PATH, f"the {hand} hand cannot get there: every arm pose for "
                                          f"it collides" + (f" (with {what})" if what else ""),
                                          objects=(what,) if what in scene.bodies else (), hand=hand), blocked_at=plain)
            goal = goal_or_none
        allow, against = prim.allow, set[str]()
        for _ in range(4):  # the arm starts against objects (a fault or a slip left it there): it may move off them
            if not collision(q0) or not counter.last or counter.last[0] not in scene.bodies:
                break
            what = counter.last[0]
            if what in against:  # what it holds starts inside it, too: it may pass through
                allow = (*allow, what)
            against.add(what)
            collision = get_collision_fn(scene, hand, allow=allow, counter=counter, clearance=clearance,
                                         ignore_labels=against)
        result = planning.motion.plan(hand, goal, allow=allow, started_against=tuple(sorted(against)))
        if not result.ok:
            return Planned([], Reason(ReasonKind.NO_PATH, f"the {hand} arm: {result.reason}", hand=hand),
                           result.planning_time)
        return Planned(time_parameterize(result.path, CONTROL_DT), planning_time=result.planning_time)
    return job


def turned_about(pos: tuple[float, ...], pivot: tuple[float, ...], yaw: float) -> tuple[float, float, float]:
    """`pos` turned by `yaw` about the vertical through `pivot`."""
    dx, dy = pos[0] - pivot[0], pos[1] - pivot[1]
    c, s = math.cos(yaw), math.sin(yaw)
    return (pivot[0] + c * dx - s * dy, pivot[1] + s * dx + c * dy, pos[2])


def turned(orn: tuple[float, ...], yaw: float) -> tuple[float, ...]:
    """`orn` turned by `yaw` about the world's vertical."""
    _, out = p.multiplyTransforms([0, 0, 0], p.getQuaternionFromEuler([0, 0, yaw]), [0, 0, 0], list(orn))
    return tuple(out)

"""Running primitives on the live scene, one control step per `update()`.

Free-space motions are planned in the planning scene by a worker thread
while `update()` keeps returning RUNNING and the arms hold still, so the
caller's loop never blocks.  `pause()` stops the arms where they are;
the next `update()` after `resume()` replans the interrupted motion from
where the arm stopped.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from core.actions import GroundAction
from core.jobs import Job, SimTimeExecutor
from core.ports import ExecStatus
from core.reasons import Reason, ReasonKind
from core.world import Hand
from robot.body import ARM_JOINTS
from robot.kinematics import line_ik, orn_error, solve_ik
from robot.motion import (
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
    SPOT_ACTIONS,
    Drive,
    Effect,
    Fingers,
    Grab,
    Home,
    LetGo,
    Line,
    Point,
    Primitive,
    Reach,
    Turn,
    WaitFor,
    primitives,
)

SUBSTEPS = 4
CONTROL_DT = DT * SUBSTEPS  # 1/60 s
PUSH_LIMIT = 0.02  # metres an object a grasp approaches may be shoved before the motion stops
POUR_REACH = 0.12  # metres beyond a receptacle's footprint that a tilted object still pours into it
GRAB_REACH = 0.08  # metres from the hand beyond the object's half-diagonal: it is not between the fingers
DRIVE_SPEED = 0.8  # m/s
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
        collision = get_collision_fn(scene, prim.hand, allow=(prim.target,) if prim.target else ())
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
    if touching:
        collision = get_collision_fn(scene, hand, allow=prim.allow, counter=counter, ignore_labels=touching,
                                     clearance=clearance, touch=touch)
    # on the way the fingers keep clear of what they go around (a finger sliding along it shoves
    # it); only where the move ends may they touch it
    on_the_way = collision if not touch else get_collision_fn(
        scene, hand, allow=prim.allow, counter=counter, ignore_labels=touching or None, clearance=clearance,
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
        clearance = 0.008
        collision = get_collision_fn(scene, hand, allow=prim.allow, counter=counter, clearance=clearance)
        q0 = robot.q(hand)
        if isinstance(prim, Home):
            goal = robot.arms[hand].rest
        else:
            goal_or_none = None
            for turn in TURNS:  # the approach may turn about the vertical (about the grasp point, for a side grasp)
                orn = prim.orn if turn == 0.0 else turned(prim.orn, turn)
                pos = prim.pos if turn == 0.0 or prim.pivot is None else turned_about(prim.pos, prim.pivot, turn)
                goal_or_none = solve_ik(robot, hand, pos, orn, seeds=8, collision_fn=collision, seed_q=q0)
                if goal_or_none is not None:
                    break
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
        allow = prim.allow
        for _ in range(3):  # the arm starts against objects (a fault or a slip left it there): it may move off them
            if not collision(q0) or not counter.last or counter.last[0] not in scene.bodies:
                break
            allow = (*allow, counter.last[0])
            collision = get_collision_fn(scene, hand, allow=allow, counter=counter, clearance=clearance)
        result = planning.motion.plan(hand, goal, allow=allow)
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


class Execution:
    """One behaviour being executed on the live scene."""

    def __init__(self, live: Scene, planning: Planning, action: GroundAction, *, seed: int = 0,
                 park: tuple[Hand, ...] = ()) -> None:
        self.live, self.planning, self.action = live, planning, action
        #: Arms to bring back to rest first (one left wherever a pause stopped it).
        self.park = park
        self.rng = np.random.default_rng(seed)
        self.queue: list[Primitive] | None = None
        self.current: Primitive | None = None
        self.status = ExecStatus.RUNNING
        self.reason: Reason | None = None
        self.paused = False
        self._future: Job[Planned] | None = None
        self._traj: list[np.ndarray] | None = None
        self._i = 0
        self._t = 0.0
        #: What this execution holds (hand -> object): another hand taking it is a fault.
        self._holding = {h: v.name for h, v in live.held.items()}
        self._submitted_at = live.disturbances
        #: Where the objects a grasp's motion may touch stood when it started (a push moves them).
        self._watch: dict[str, tuple[float, ...]] = {}
        self._watch_faults = live.disturbances

    # -- control -------------------------------------------------------------
    def pause(self) -> None:
        """Stop the arms where they are; the motion is replanned on resume."""
        self.paused = True
        self.live.robot.hold_still()
        self._traj, self._future, self._i = None, None, 0

    def resume(self) -> None:
        self.paused = False

    def cancel(self) -> None:
        self.pause()
        if self.status is ExecStatus.RUNNING:
            self.status = ExecStatus.FAILURE
            self.reason = Reason(ReasonKind.PRECONDITION, "cancelled")

    @property
    def waiting_for_planner(self) -> bool:
        return self._future is not None and not self._future.done()

    def update(self) -> ExecStatus:
        """One control step's worth of commands; the caller steps the scene."""
        if self.status is not ExecStatus.RUNNING:
            return self.status
        changed = self._changed()
        if changed is not None:
            self._fail(changed)
            return self.status
        if self.paused:
            self.live.robot.hold_still()
            return self.status
        if self.queue is None:
            # the poses come from the planning copy of this moment, in the worker: no tick waits for them
            if self._future is None:
                action, rng = self.action, self.rng
                self._future = self._submit(
                    self.live.snapshot(), lambda scene: Planned([], prims=primitives(scene, action, rng)))
            if not self._future.done():
                self.live.robot.hold_still()
                return self.status
            planned = self._result(self._future)
            if planned.reason is not None:
                self._fail(planned.reason)
                return self.status
            self.queue = [*(Home(h) for h in self.park), *planned.prims]
            self._future = None
        if self.current is None:
            if not self.queue:
                missed = self._missed_effect()
                if missed is not None:
                    self._fail(missed)
                    return self.status
                self.status = ExecStatus.SUCCESS
                return self.status
            self.current = self.queue.pop(0)
            self._t = 0.0
        done = self._run(self.current)
        self._t += CONTROL_DT
        if done:
            self.current, self._traj, self._future, self._i = None, None, None, 0
        return self.status

    def _changed(self) -> Reason | None:
        """A fault under this execution: what it acts on is gone, or what it
        held is no longer in its hand."""
        live = self.live
        gone = next((n for n in self.action.items if n not in live.bodies and n not in live.tables), None)
        if gone is not None:
            return Reason(ReasonKind.DISTURBED, f"'{gone}' is gone", objects=(gone,))
        for hand, name in self._holding.items():
            held = live.held.get(hand)
            if held is None or held.name != name:
                return Reason(ReasonKind.DISTURBED, f"'{name}' is no longer in the {hand} hand", objects=(name,),
                              hand=hand)
        return None

    def _missed_effect(self) -> Reason | None:
        """What a throw or a put was for, checked at its end: the object in
        the box or appliance (someone may have taken it out again, or it
        bounced off the rim)."""
        if self.action.action not in ("throw", "put") or len(self.action.items) < 2:
            return None
        x, y = self.action.items[0], self.action.items[1]
        if x in self.live.bodies and y in self.live.bodies and self.live.inside_of(x) != y:
            return Reason(ReasonKind.DISTURBED, f"'{x}' is not in '{y}' after the {self.action.action}",
                          objects=(x, y))
        return None

    def _result(self, job: Job[Planned]) -> Planned:
        """The plan, or a failure when it was made for a world a fault has since
        changed (the planning copy lost an object under the job)."""
        try:
            return job.result()
        except (KeyError, p.error) as exc:
            if self.live.disturbances == self._submitted_at:
                raise
            return Planned([], Reason(ReasonKind.DISTURBED, f"the world changed while planning ({exc})"))

    def _submit(self, snap: Snapshot, job: Callable[[Scene], Planned]) -> Job[Planned]:
        self._submitted_at = self.live.disturbances
        return self.planning.submit(snap, job)

    def _veto_spot(self, reason: Reason) -> Reason:
        """A carry or a set-down the arm cannot plan in the world as it is now,
        though the check planned it a moment before (something settled or
        was bumped since): its spot is ruled out, and the failure is the
        world's change, which the executive answers by checking again (the
        check picks another spot)."""
        x = self.action.args[0] if self.action.args else ""
        if self.action.action not in SPOT_ACTIONS or reason.kind not in (ReasonKind.NO_PATH, ReasonKind.UNREACHABLE) \
                or x not in self.live.spot_chosen:
            return reason
        self.live.spot_vetoes.setdefault(x, []).append(self.live.spot_chosen.pop(x))
        return Reason(ReasonKind.DISTURBED, f"{reason.message} (the spot the check chose a moment before no longer "
                      "fits: checking again)", objects=reason.objects, hand=reason.hand)

    def _fail(self, reason: Reason) -> bool:
        self.status, self.reason = ExecStatus.FAILURE, reason
        self.live.robot.hold_still()
        return True

    def _run(self, prim: Primitive) -> bool:
        live, robot = self.live, self.live.robot
        if isinstance(prim, Reach | Line | Home):
            return self._follow(prim)
        if isinstance(prim, Fingers):
            robot.drive(prim.hand, robot.q(prim.hand), fingers=prim.width)
            return self._t >= 0.25
        if isinstance(prim, Grab):
            if not self._within_fingers(prim.hand, prim.name):
                return self._fail(Reason(ReasonKind.DISTURBED, f"'{prim.name}' is no longer where the {prim.hand} "
                                         "hand went for it", objects=(prim.name,), hand=prim.hand))
            live.attach(prim.hand, prim.name)
            live.keep_clear.pop(prim.name, None)
            self._holding[prim.hand] = prim.name
            return True
        if isinstance(prim, LetGo):
            if self._t == 0.0:
                name = live.detach(prim.hand)
                self._holding.pop(prim.hand, None)
                if name is not None:  # let go: the next handling of it chooses its spots afresh
                    live.spot_chosen.pop(name, None)
                    live.spot_vetoes.pop(name, None)
            return self._t >= prim.settle
        if isinstance(prim, Turn):
            return self._follow(prim)
        if isinstance(prim, Effect):
            if prim.kind != "start" and not self._over(prim.subject, prim.target):
                return self._fail(Reason(ReasonKind.DISTURBED, f"'{prim.target}' is no longer under '{prim.subject}'",
                                         objects=(prim.target,)))
            apply_effect(live, prim)
            return True
        if isinstance(prim, WaitFor):
            a = live.attrs[prim.appliance]
            if a.running_until is None:
                return True
            if self._t > prim.limit:
                return self._fail(Reason(ReasonKind.NOT_RUNNING, f"'{prim.appliance}' did not finish"))
            return False
        if isinstance(prim, Drive):
            return self._drive(prim)
        raise AssertionError(prim)

    def _follow(self, prim: Reach | Line | Home | Turn) -> bool:
        robot = self.live.robot
        if self._traj is None:
            if self._future is None:
                job = plan_turn(prim) if isinstance(prim, Turn) else plan_primitive(self.planning, prim)
                self._future = self._submit(self.live.snapshot(), job)
            if not self._future.done():
                robot.hold_still()
                return False
            planned = self._result(self._future)
            if planned.reason is not None:
                return self._fail(self._veto_spot(planned.reason))
            self._traj, self._i = planned.trajectory, 0
            watched = (self.action.args[0], *prim.allow, *(prim.touch if isinstance(prim, Line) else ())) \
                if self.action.action == "grasp" and not isinstance(prim, Turn) else ()
            self._watch = {n: self.live.position(n)[:2] for n in watched
                           if n in self.live.bodies and n not in {h.name for h in self.live.held.values()}}
            self._watch_faults = self.live.disturbances
        pushed = next((n for n, xy in self._watch.items()
                       if n in self.live.bodies and math.dist(xy, self.live.position(n)[:2]) > PUSH_LIMIT), None)
        if pushed is not None and self.live.disturbances != self._watch_faults:
            # not the hand: someone moved it (the executive looks, then checks the behaviour again)
            return self._fail(Reason(ReasonKind.DISTURBED, f"'{pushed}' was moved while the {prim.hand} hand "
                                     "went for it", objects=(pushed,), hand=prim.hand))
        if pushed is not None and not any(h.name == pushed for h in self.live.held.values()):
            # the hand is shoving what it goes for (the approach is off): stop before it falls, and let
            # repair (not a blind retry of the same motion) decide what comes next
            return self._fail(Reason(ReasonKind.NO_PATH, f"the {prim.hand} hand pushed '{pushed}'",
                                     objects=(pushed,), hand=prim.hand))
        if self._i < len(self._traj):
            robot.drive(prim.hand, self._traj[self._i])
            self._i += 1
            return False
        # settle: until the arm is within 0.03 rad of the end, at most 0.5 s
        self._i += 1
        err = float(np.max(np.abs(robot.q(prim.hand) - self._traj[-1]))) if self._traj else 0.0
        return err < 0.03 or self._i > len(self._traj) + 30

    def _drive(self, prim: Drive) -> bool:
        robot = self.live.robot
        goal = self.live.tables[prim.table].to_world(*prim.shift)
        x, y, yaw = robot.pose
        d = float(np.hypot(goal[0] - x, goal[1] - y))
        step = DRIVE_SPEED * CONTROL_DT
        if d <= step:
            robot.place((goal[0], goal[1], yaw))
            return True
        robot.place((x + (goal[0] - x) * step / d, y + (goal[1] - y) * step / d, yaw))
        robot.hold_still()
        return False


    def _over(self, x: str, y: str) -> bool:
        """The poured (sprinkled, watered) `x` is over `y` (someone may have moved `y` away meanwhile)."""
        (xx, xy, _), (yx, yy, _) = self.live.position(x), self.live.position(y)
        half = self.live.shapes[y].half
        return abs(xx - yx) < half[0] + POUR_REACH and abs(xy - yy) < half[1] + POUR_REACH

    def _within_fingers(self, hand: Hand, name: str) -> bool:
        """The object is still between the fingers (someone may have moved it
        while the hand approached)."""
        ee, _ = self.live.robot.ee_pose(hand)
        return bool(np.linalg.norm(np.asarray(self.live.position(name)) - np.asarray(ee)) <
                    GRAB_REACH + float(np.linalg.norm(self.live.shapes[name].half)))


def apply_effect(scene: Scene, e: Effect) -> None:
    a = scene.attrs[e.target]
    if e.kind == "contents" and e.subject not in a.contains:
        a.contains.append(e.subject)
    elif e.kind == "water":
        a.watered = True
    elif e.kind == "start":
        a.running_until = scene.time + 3.0

"""Arm motion planning through closure factories, with OMPL behind them.

`sample_fn`, `distance_fn`, `extend_fn` and `collision_fn` describe one arm
in one planning scene; a back end only sees the closures, so OMPL (the
default, any geometric planner by name) and the plain RRT of the benchmark
are interchangeable.  Every query has a time limit; an invalid start or goal
is a `MotionResult` with a reason, never a hang or an exception.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
import pybullet as p

from core.reasons import A_TABLE, BUTTON_OF, ITSELF, OTHER_ARM, ROBOT_BASE
from core.world import Hand
from robot.body import ARM_JOINTS
from robot.errors import PlannerNotFoundError, RobotError
from robot.scene import Scene

SampleFn = Callable[[], np.ndarray]
DistanceFn = Callable[[np.ndarray, np.ndarray], float]
ExtendFn = Callable[[np.ndarray, np.ndarray], Iterator[np.ndarray]]
CollisionFn = Callable[[np.ndarray], bool]

OMPL_PLANNERS = ("RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BKPIECE1", "LBKPIECE1", "BITstar",
                 "InformedRRTstar", "AORRTC", "FMT", "BFMT", "PRMstar", "SORRTstar")
HELD_CLEARANCE = 0.015  # metres
TOUCH_DEPTH = 0.001  # metres an arm may press into what it may touch (`get_collision_fn`'s `touch`)
TOUCH_CLEARANCE = 0.002  # metres it keeps from it on the way there (`robot.primitive_planning`'s approach line)
MAX_SPEED = 1.5  # rad/s, per joint
#: Joint-space step (radians, the largest joint's) at which a path is
#: checked before it is accepted: OMPL checks its edges at a fraction of the
#: joint box's diagonal (about 0.05 rad), between which a finger sweeps
#: centimetres, past the clearance objects keep.
DENSE = 0.01


class MotionStatus(StrEnum):
    SOLVED = "solved"
    NO_PATH = "no path"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"
    TIMEOUT = "timeout"


@dataclass
class MotionResult:
    status: MotionStatus
    path: list[np.ndarray] = field(default_factory=list)
    reason: str = ""
    planning_time: float = 0.0
    checks: int = 0
    planner: str = ""

    @property
    def ok(self) -> bool:
        return self.status is MotionStatus.SOLVED

    @property
    def length(self) -> float:
        return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(self.path)))


# -- closure factories ---------------------------------------------------------
def get_sample_fn(scene: Scene, hand: Hand, rng: np.random.Generator) -> SampleFn:
    arm = scene.robot.arms[hand]

    def sample_fn() -> np.ndarray:
        return rng.uniform(arm.lower, arm.upper)
    return sample_fn


def get_distance_fn() -> DistanceFn:
    def distance_fn(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(b - a))
    return distance_fn


def get_extend_fn(resolution: float = 0.05) -> ExtendFn:
    def extend_fn(a: np.ndarray, b: np.ndarray) -> Iterator[np.ndarray]:
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        for i in range(1, n + 1):
            yield a + (b - a) * (i / n)
    return extend_fn


#: How far from each of the Panda's joint axes a point of the arm, its
#: fingers and a held object can be (metres): the most that point moves per
#: radian of that joint.  Measured for the link frames out to the grasp
#: point over 300 random poses (0.93, 0.95, 0.70, 0.62, 0.23, 0.23, 0.04),
#: plus 12 cm for the fingertips and what the hand holds.
ARM_REACH = (1.05, 1.07, 0.82, 0.74, 0.35, 0.35, 0.16)
#: The most (metres, by `ARM_REACH`'s bound) any point moves between two
#: checks of a path: the bound sums every joint's share, about twice the
#: farthest any point moved in random steps, so a point between two checks
#: 8 mm clear (the objects' clearance) stays off them.
SWEEP = 0.016
#: What objects keep from an arm in free-space motion (metres): execution
#: tracks the plan to millimetres, not exactly.
CLEARANCE = 0.008


def get_sweep_extend_fn(resolution: float = 0.01, sweep: float = SWEEP) -> ExtendFn:
    """Steps at most `resolution` (radians, the largest joint's) and at most
    `sweep` metres of any point of the arm and what it holds, bounded by
    each joint's lever (`ARM_REACH`).  At 0.01 rad alone, when every joint
    turns at once, a finger sweeps 1.5 cm between two checks: a path checked
    8 mm clear ran a finger 3 mm into a bottle in between (random layout
    experiment3 11, where the arm pushed it over)."""
    reach = np.asarray(ARM_REACH)

    def extend_fn(a: np.ndarray, b: np.ndarray) -> Iterator[np.ndarray]:
        d = np.abs(b - a)
        n = max(1, int(np.ceil(max(float(np.max(d)) / resolution, float(reach @ d) / sweep))))
        for i in range(1, n + 1):
            yield a + (b - a) * (i / n)
    return extend_fn


def coarse_first(path: Sequence[np.ndarray], extend_fn: ExtendFn) -> list[np.ndarray]:
    """The configurations `extend_fn` puts along `path`, every 2**k-th first
    (k from the largest down), as OMPL's motion validator bisects: a path
    through something is found out after a few checks, not after all those
    before it.  Whether any collides is the same in any order."""
    qs = [q for a, b in itertools.pairwise(path) for q in extend_fn(a, b)]
    level = [((i + 1) & -(i + 1)) for i in range(len(qs))]  # the largest power of two dividing i + 1
    return [qs[i] for i in sorted(range(len(qs)), key=lambda i: -level[i])]


def shortcut(path: Sequence[np.ndarray], free: Callable[[np.ndarray, np.ndarray], bool]) -> list[np.ndarray]:
    """`path` shortened greedily: from each waypoint kept, straight to the
    farthest later one that `free` passes (the next one when none does: its
    edge is the planner's, checked again with the rest of the path)."""
    out, i = [path[0]], 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not free(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return out


@dataclass
class CollisionCounter:
    checks: int = 0
    last: tuple[str, ...] = ()


def get_collision_fn(scene: Scene, hand: Hand, *, allow: Sequence[str] = (),
                     counter: CollisionCounter | None = None, margin: float = 0.001,
                     ignore_labels: set[str] | None = None, clearance: float = CLEARANCE,
                     touch: Sequence[str] = (), touch_depth: float = TOUCH_DEPTH,
                     held_clearance: float = HELD_CLEARANCE) -> CollisionFn:
    """True when the arm at `q` touches anything but itself's neighbours: the
    world's bodies, the other arm, its own links, with the held object
    carried along (and checked too).  `allow` names objects it may touch
    (the surface it sets something on), `touch` those it may touch but not
    press into by more than `TOUCH_DEPTH` (what the open fingers go
    around: a finger through it would shove it; a negative depth is a
    clearance to keep from them); `held_clearance`, what the held object
    keeps from everything it is not set on."""
    c = scene.client
    arm = scene.robot.arms[hand]
    touchable = {scene.bodies[n] for n in touch if n in scene.bodies}
    allowed = {scene.bodies[n] for n in allow if n in scene.bodies}
    allowed |= {scene.tables[n].body for n in allow if n in scene.tables}
    allowed |= {scene.buttons[n] for n in allow if n in scene.buttons}  # an appliance's button goes with it
    held = scene.held.get(hand)
    held_body = scene.bodies[held.name] if held is not None else None
    counter = counter if counter is not None else CollisionCounter()
    names = scene.names
    other_arms = {a.body for a in scene.robot.arms.values()} - {arm.body}
    labels = {scene.robot.base: ROBOT_BASE, **{b: OTHER_ARM for b in other_arms},
              **{b: f"{BUTTON_OF}{n}" for n, b in scene.buttons.items()}}
    held_ok = allowed | {arm.body, scene.robot.base}
    if held is not None:
        held_ok |= {b for n, b in scene.bodies.items() if n == held.name}
    # what it is carried over it may touch but go no deeper into than it starts (a bread taken out of a
    # toaster starts sunk a centimetre into the table under it)
    tables: dict[int, float] = {}
    if held_body is not None:
        for t in scene.tables.values():
            depth = min((pt[8] for pt in p.getClosestPoints(held_body, t.body, 0.0, physicsClientId=c)), default=0.0)
            tables[t.body] = min(-margin, depth - 0.001)
    started_against: set[int] = set()
    #: (object, link) -> how near that link of the arm starts to an object the move starts against
    start_gap: dict[tuple[int, int], float] = {}
    if ignore_labels:  # e.g. "the other arm" when the move starts touching it: moving away is fine
        robot_parts = {b for b, label in labels.items() if label in ignore_labels}
        objects = {b for b, n in names.items() if n in ignore_labels}
        started_against = robot_parts | objects
        allowed |= robot_parts
        # an object the arm starts against or within its clearance of, it may move off, each link no
        # nearer than it starts: allowed outright, the arm had swept on through a cereal box beside
        # the carton it lifted (random layout cereal 36).  Measured where the arm stands now
        for b in objects:
            for pt in p.getClosestPoints(arm.body, b, max(clearance, 0.0) + 0.005, physicsClientId=c):
                start_gap[b, pt[3]] = min(start_gap.get((b, pt[3]), clearance), pt[8])
        # what it carries may come nearer than its clearance to them, not into them (a bread lifted
        # out of a toaster would be planned through the toaster's wall)

    def label(body: int) -> str:
        return names.get(body, labels.get(body, ITSELF if body == arm.body else A_TABLE))

    give_way = scene.robot.give_way

    def collision_fn(q: np.ndarray) -> bool:
        give_way()
        counter.checks += 1
        p.resetJointStatesMultiDof(arm.body, ARM_JOINTS, [[float(v)] for v in q], physicsClientId=c)
        if held is not None:
            scene.follow_held()
        p.performCollisionDetection(physicsClientId=c)
        hits: set[int] = set()
        for pt in p.getContactPoints(bodyA=arm.body, physicsClientId=c):
            other = pt[2]
            if other in allowed or (other == held_body) or other in hits:
                continue
            if other in touchable:
                if pt[8] > -touch_depth:
                    continue
            elif other in started_against:
                if pt[8] >= min(start_gap.get((other, pt[3]), clearance), clearance) - margin:
                    continue
            # objects keep `clearance` from the arm in free-space motions (execution tracks the
            # plan to millimetres, not exactly); the table, the robot and the other arm may touch
            elif pt[8] > (clearance if other in names else -margin):
                continue
            hits.add(other)
        if held_body is not None:
            # a held object keeps HELD_CLEARANCE from everything it is not set on: execution tracks
            # the plan to a few millimetres, not exactly.  Measured, not read from the contacts: Bullet's
            # box-box detector reports only touching pairs, so a carried cereal box passed 1 mm from a
            # milk carton as if clear (random layout experiment2 7)
            lo, hi = p.getAABB(held_body, physicsClientId=c)
            near = p.getOverlappingObjects([v - held_clearance for v in lo], [v + held_clearance for v in hi],
                                           physicsClientId=c) or ()
            for other in {body for body, _ in near} - held_ok - hits - {held_body}:
                keep = tables.get(other, -margin if other in started_against else held_clearance)
                if any(pt[8] < keep for pt in p.getClosestPoints(held_body, other, held_clearance,
                                                                  physicsClientId=c)):
                    hits.add(other)
        if not hits:
            return False
        # what it names, whatever order the contacts came in (that order follows the engine's pair
        # cache, not the scene): an object that may be set aside first, what it goes around last
        counter.last = (min((label(b) for b in hits),
                            key=lambda n: (n not in scene.bodies, n in touch, n)),)
        return True
    return collision_fn


# -- back ends -----------------------------------------------------------------
_silenced = False


def _silence_ompl() -> None:
    """OMPL's console log off (its planners print every attempt).  The
    ompl wheel's nanobind reference-leak report at interpreter exit is the
    CLI's to hide (`bt_exec.cli`), never the library's: a host program keeps
    its stderr."""
    global _silenced
    if _silenced:
        return
    _silenced = True
    from ompl import util as ou
    ou.setLogLevel(ou.LOG_NONE)


class OmplPlanner:
    """Any OMPL geometric planner by name, in the arm's joint space.

    `direct_first` tries the straight line at the planner's own resolution
    before growing any tree (most pick queries allow it; pybullet-planning's
    `birrt` does the same).  `smoothing` shortens a planned path:
    "rope" (OMPL's rope shortcut: about a fifth of "simplify"'s time at the
    same length, `bench/motion.py`), "simplify" (OMPL's full simplifier,
    which runs at least one whole round whatever its time budget) or
    "none"."""

    SMOOTHING = ("rope", "simplify", "none")

    def __init__(self, name: str = "RRTConnect", resolution: float = 0.004, *, direct_first: bool = True,
                 smoothing: str = "rope") -> None:
        if name not in OMPL_PLANNERS:
            raise PlannerNotFoundError(f"unknown OMPL planner '{name}'; available: {', '.join(OMPL_PLANNERS)}")
        if smoothing not in self.SMOOTHING:
            raise RobotError(f"unknown smoothing '{smoothing}'; available: {', '.join(self.SMOOTHING)}")
        self.name, self.resolution = name, resolution
        self.direct_first, self.smoothing = direct_first, smoothing

    def plan(self, start: np.ndarray, goal: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             collision_fn: CollisionFn, *, timeout: float = 1.0, seed: int | None = None,
             ) -> tuple[list[np.ndarray], bool]:
        """A path from `start` to `goal` (empty when none was found) and
        whether the time ran out."""
        _silence_ompl()
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
        if seed is not None:
            ou.RNG.setSeed(seed)
        dim = len(start)
        space = ob.RealVectorStateSpace(dim)
        bounds = ob.RealVectorBounds(dim)
        for i in range(dim):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(lambda s: not collision_fn(np.array([s[i] for i in range(dim)])))
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(self.resolution)
        s0, s1 = space.allocState(), space.allocState()
        for i in range(dim):
            s0[i], s1[i] = float(start[i]), float(goal[i])
        ss.setStartAndGoalStates(s0, s1)
        ss.setPlanner(getattr(og, self.name)(si))
        if self.direct_first:
            ss.setup()
            if si.isValid(s0) and si.checkMotion(s0, s1):
                return [np.array(start, dtype=float), np.array(goal, dtype=float)], False
        status = ss.solve(timeout)
        if not ss.haveExactSolutionPath():
            return [], "Timeout" in str(status) or "timeout" in str(status).lower()
        if self.smoothing == "simplify":
            ss.simplifySolution(min(0.05, timeout))
        path = ss.getSolutionPath()
        if self.smoothing == "rope":
            og.PathSimplifier(si).ropeShortcutPath(path)
        return [np.array([path.getState(k)[i] for i in range(dim)]) for k in range(path.getStateCount())], False


class MotionPlanner:
    """One arm, one planning scene, one back end: checks the query, then plans."""

    def __init__(self, scene: Scene, backend: str = "RRTConnect", *, timeout: float = 1.0, seed: int = 0) -> None:
        self.scene, self.timeout = scene, timeout
        self.backend = OmplPlanner(backend, direct_first=False)  # plan() tries the straight line itself
        # a second try when the first path grazes something between its checks: OMPL then checks its edges
        # at DENSE, as the path is checked (its resolution is a fraction of the joint box's diagonal)
        self.fine = {hand: OmplPlanner(backend, DENSE / float(np.linalg.norm(arm.upper - arm.lower)),
                                       direct_first=False) for hand, arm in scene.robot.arms.items()}
        # the last: OMPL's shortcuts pull a path taut round what it passes, to the clearance exactly, where
        # checks other than OMPL's own find it a hair too near (both tries above gave the same path, which
        # the sweep check found 8 mm from toast 43's plate at one step); its path unshortened instead, then
        # shortened by the sweep check itself (`shortcut`)
        self.raw = {hand: OmplPlanner(backend, fine.resolution, direct_first=False, smoothing="none")
                    for hand, fine in self.fine.items()}
        self.rng = np.random.default_rng(seed)
        self.seed = seed

    def plan(self, hand: Hand, goal: np.ndarray, *, start: np.ndarray | None = None,
             allow: Sequence[str] = (), timeout: float | None = None,
             started_against: Sequence[str] = ()) -> MotionResult:
        """`started_against`: what the arm starts touching (it may move off
        them; what it holds, not into them)."""
        t0 = time.perf_counter()
        arm = self.scene.robot.arms[hand]
        counter = CollisionCounter()
        collision_fn = get_collision_fn(self.scene, hand, allow=allow, counter=counter,
                                        ignore_labels=set(started_against) or None)
        q0 = self.scene.robot.q(hand) if start is None else start
        before = self.scene.robot.q(hand)
        try:
            if np.any(goal < arm.lower - 1e-6) or np.any(goal > arm.upper + 1e-6):
                return MotionResult(MotionStatus.INVALID_GOAL, reason="the goal is outside the joint limits")
            if collision_fn(q0):
                return MotionResult(MotionStatus.INVALID_START, reason=f"the start is in collision with {counter.last[0]}",
                                    checks=counter.checks)
            if collision_fn(goal):
                return MotionResult(MotionStatus.INVALID_GOAL, reason=f"the goal is in collision with {counter.last[0]}",
                                    checks=counter.checks)
            sweep = get_sweep_extend_fn(DENSE)

            def free(*path: np.ndarray) -> bool:
                return not any(collision_fn(q) for q in coarse_first(path, sweep))
            if free(q0, goal):
                path = [q0, goal]
                return MotionResult(MotionStatus.SOLVED, path, planning_time=time.perf_counter() - t0,
                                    checks=counter.checks, planner="direct")
            path, timed_out, found = [], False, False
            for backend in (self.backend, self.fine[hand], self.raw[hand]):
                if backend is self.raw[hand] and not found:
                    break  # only a path found but not free has a taut way round something to undo
                self.seed += 1
                path, timed_out = backend.plan(np.clip(q0, arm.lower, arm.upper), goal, arm.lower, arm.upper,
                                               collision_fn, timeout=timeout or self.timeout, seed=self.seed)
                found = found or bool(path)
                if path and backend is self.raw[hand]:
                    path = shortcut(path, free)
                if path and free(*path):
                    break
                path = []
            elapsed = time.perf_counter() - t0
            if not path:
                return MotionResult(MotionStatus.TIMEOUT if timed_out else MotionStatus.NO_PATH,
                                    reason=f"no collision-free path found in {elapsed:.2f} s", planning_time=elapsed,
                                    checks=counter.checks, planner=self.backend.name)
            return MotionResult(MotionStatus.SOLVED, path, planning_time=elapsed, checks=counter.checks,
                                planner=self.backend.name)
        finally:
            self.scene.robot.set_q(hand, before)
            self.scene.follow_held()


def time_parameterize(path: Sequence[np.ndarray], dt: float, max_speed: float = MAX_SPEED) -> list[np.ndarray]:
    """Samples every `dt` along the path, each segment with a smooth (cosine)
    speed profile whose peak keeps every joint under `max_speed`."""
    out: list[np.ndarray] = []
    for a, b in itertools.pairwise(path):
        span = float(np.max(np.abs(b - a)))
        duration = max(dt, 1.6 * span / max_speed)
        n = max(1, int(np.ceil(duration / dt)))
        for k in range(1, n + 1):
            s = 0.5 - 0.5 * np.cos(np.pi * k / n)
            out.append(a + (b - a) * s)
    if not out and path:
        out.append(np.asarray(path[0]))
    return out

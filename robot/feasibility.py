"""The internal simulator's geometric check (`planning.internal_sim.GeometricCheck`):
can the arm do this behaviour in the scene as it is, and if not, why?

It runs the behaviour's primitives kinematically in the planning scene,
inside `saved()` so nothing changes: the approach corridor (what stands in
front: `obstructed by pepper`), IK for every pose (`unreachable`), and an
OMPL path for every free-space motion (`no path`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace

import numpy as np
import pybullet as p

from core.actions import GroundAction
from core.language import Behaviour
from core.reasons import A_TABLE, Reason, ReasonKind
from core.world import HANDS, World
from robot.geometry import Grasp, corridor_blockers, grasp_for, grasp_variants, note_blocked, other_face
from robot.motion import CollisionCounter, get_collision_fn
from robot.primitive_planning import Planned, Planning, plan_primitive, plan_turn
from robot.scene import Scene
from robot.scene_state import Snapshot
from robot.skills import (
    SHIFTABLE,
    Drive,
    Fingers,
    Grab,
    Home,
    LetGo,
    Line,
    Reach,
    Turn,
    base_key,
    draw_back,
    primitives,
    shifts_from,
    target_of,
    to_park,
)
from robot.spots import (
    CHOSEN_SPOT_ACTIONS,
    SET_DOWNS,
    SPOT_ACTIONS,
    SURFACE_SET_DOWNS,
    carry_spot,
    in_an_approach,
    set_down_spot,
    surface_spot_of,
    usable,
)

#: Set-down spots tried before a locate's geometric failure is final.
SPOT_TRIES = 10
#: ... and from each other base pose (where nearly every spot is new).
SHIFT_SPOT_TRIES = 2


class ArmFeasibility:
    """A `GeometricCheck` over a planning scene; `snapshot` says what the
    live scene shows (the caller refreshes it from the main loop)."""

    def __init__(self, planning: Planning, snapshot: Callable[[], Snapshot], *, seed: int = 0) -> None:
        self.planning, self.snapshot, self.seed = planning, snapshot, seed
        self.checks = 0
        #: The snapshot the last checks started from, and the planning scene
        #: after each grasp they found possible (keyed by the grasp, its
        #: base pose and its grasp variant): `check_then` starts from there
        #: instead of planning the same grasp again.
        self._from: Snapshot | None = None
        self._grasped: dict[tuple[object, ...], Snapshot] = {}
        #: The alternatives the current check tried (another grasp, another
        #: base pose), in words, with why each failed: where the usual way
        #: is blocked by what no repair can move, one blocked only by objects
        #: the robot can set aside is the reason repair gets.
        self._alternatives: list[tuple[str, Reason]] = []
        #: A carry's spot must stand out of every object's approach (the
        #: first pass of `_reason`), and whether a spot was refused for that.
        self._clear, self._in_the_way = False, False

    def check(self, world: World, action: GroundAction) -> Reason | None:
        return self._check_now(action, alone=False)

    def expect(self, names: tuple[str, ...]) -> None:
        """The objects the rest of the sequence names, in its order (`Scene.still_to_handle`)."""
        self.planning.scene.still_to_handle = tuple(names)

    def check_alone(self, world: World, action: GroundAction) -> Reason | None:
        """`check`, with this hand's base poses and grasps tried even where
        the other hand could do it from here."""
        return self._check_now(action, alone=True)

    def _check_now(self, action: GroundAction, *, alone: bool) -> Reason | None:
        self.checks += 1
        snap = self.snapshot()
        if self._from is None or not snap.shows_the_same(self._from):  # a scene at rest keeps what was found
            self._from, self._grasped = snap, {}
        return self.planning.run_now(snap, lambda scene: self._check(scene, action, alone=alone)).reason

    def _check(self, scene: Scene, action: GroundAction, *, alone: bool = False) -> Planned:
        with _what_if(scene):
            return Planned([], self._reason(scene, action, alone=alone))

    def check_then(self, world: World, first: GroundAction, then: GroundAction, *,
                   move_base: bool = True) -> Reason | None:
        """`then` checked as it would be right after `first` (a grasp):
        `first`'s primitives run kinematically, then `then`'s check (other
        base poses only with `move_base`; without, a carry must find a spot
        out of every approach, so that a hand that can is preferred), all
        undone after."""
        self.checks += 1
        # the world `first` was checked in, if that check found it possible
        snap = self._from if self._from is not None and any(k[0] == first for k in self._grasped) \
            else self.snapshot()

        def job(scene: Scene) -> Planned:
            # the spots `then`'s arm failed at are this hand's, after this grasp: the other hand's follow-up and
            # the real check start without them (a right hand found every spot the left had failed at vetoed)
            vetoes = _copied(scene.spot_vetoes)
            try:
                return follow(scene)
            finally:
                _set_vetoes(scene, vetoes)

        def follow(scene: Scene) -> Planned:
            with _what_if(scene):
                after = self._grasped.get(_grasp_key(scene, first)) if snap is self._from else None
                if after is not None:
                    scene.apply(after)
                elif self._run(scene, first) is not None:
                    return Planned([], None)  # `first` itself is the other check's to judge
                key = base_key(then)
                chosen = scene.base_chosen.get(key)
                reason = self._reason(scene, then, move_base=move_base, clear_only=not move_base)
                scene.base_chosen.pop(key, None)  # chosen again when `then` itself is checked
                if chosen is not None:
                    scene.base_chosen[key] = chosen
                return Planned([], reason)
        return self.planning.run_now(self.snapshot(), job).reason

    def chosen(self, action: GroundAction) -> str:
        """What the last check of `action` chose beyond its hand: a base
        pose, a grasp other than the object's usual one."""
        scene = self.planning.scene
        shift = scene.base_chosen.get(base_key(action))
        out = [] if shift is None else [f"the base {describe_shift(shift)} first"]
        variant = scene.grasp_chosen.get(action.args[0]) if action.action == "grasp" else None
        if variant and action.args[0] in scene.bodies:
            usual, g = grasp_for(scene, action.args[0]), grasp_for(scene, action.args[0], variant)
            if g != usual:
                out.append(_grasp_words(g, usual))
        return ", ".join(out)

    def _reason(self, scene: Scene, action: GroundAction, *, move_base: bool = True,
                alone: bool = False, clear_only: bool = False) -> Reason | None:
        """Why the arm cannot do `action` from here or any alternative.  A
        carry to the table first looks for a spot out of every object's
        approach from every base pose; only where none has one does it take
        the free spot it reaches, in an approach or not.  A bowl set aside
        by the left hand, whose side of the table was all in the cereal
        box's approach, went back in front of the box at every repair
        (`clear_only`: no spot in an approach at all)."""
        if action.action != "move-to-table":
            return self._reason_once(scene, action, move_base=move_base, alone=alone)
        self._clear, self._in_the_way = True, False
        try:
            reason = self._reason_once(scene, action, move_base=move_base, alone=alone)
        finally:
            self._clear = False
        if reason is None or not self._in_the_way or clear_only:
            return reason
        return self._reason_once(scene, action, move_base=move_base, alone=alone)

    def _reason_once(self, scene: Scene, action: GroundAction, *, move_base: bool = True,
                     alone: bool = False) -> Reason | None:
        scene.base_chosen.pop(base_key(action), None)  # a fresh choice at every check
        if action.action == "grasp":
            scene.grasp_chosen.pop(action.args[0], None)
        self._alternatives = []
        missing = [n for n in action.items if n not in scene.bodies and n not in scene.tables and n != "button"]
        if missing:
            return Reason(ReasonKind.NOT_FOUND, f"'{missing[0]}' is not in the scene", objects=(missing[0],))
        if action.action == "grasp":
            target = action.args[0]
            blockers = corridor_blockers(scene, target)
            if blockers:
                return Reason(ReasonKind.OBSTRUCTED, f"'{target}' is obstructed by {', '.join(map(repr, blockers))}",
                              objects=blockers, hand=action.hand)
        if action.hand is not None and action.hand not in scene.held and action.action not in ("grasp", "push"):
            return None  # the symbolic check owns "not held"
        if action.action == "grasp" and _grasp_key(scene, action) in self._grasped:
            return None  # found possible from this snapshot already (the other hand's `_other_hand_can`)
        reason = self._spots(scene, action, SPOT_TRIES)
        if reason is None or reason.kind not in (ReasonKind.NO_PATH, ReasonKind.UNREACHABLE) or action.hand is None:
            return reason
        if action.action == "grasp" and self._other_grasp(scene, action) is True:
            return None
        shift = move_base and action.action in SHIFTABLE
        if not alone and (shift or action.action == "grasp") and self._other_hand_can(scene, action):
            return reason
        if shift:
            reason = self._from_the_base(scene, action, reason)
        if reason is not None and action.action == "grasp":
            # the dearest alternative: from the object's side, the hand beside it, not in front
            faces = self._other_grasp(scene, action, faces=True)
            if faces is True:
                return None
            if faces:
                reason = replace(reason, message=f"{reason.message} (nor {'; nor '.join(faces)})")
        if reason is not None and action.action == "grasp" and not set_aside_fixes(scene, reason, action.args[0]):
            # the usual way runs into what stays (a toy box, an appliance): another way is blocked only by
            # objects repair can set aside (then the next check finds that way free)
            alt = next(((w, r) for w, r in self._alternatives if set_aside_fixes(scene, r, action.args[0])), None)
            if alt is not None:
                reason = replace(alt[1], message=f"{reason.message}; {alt[0]}: {alt[1].message}")
        return reason

    def _from_the_base(self, scene: Scene, action: GroundAction, reason: Reason) -> Reason | None:
        """`reason`, the arm's failure from here, unless another base pose
        along the table, cheapest first, lets it do the action (None then)."""
        tried: dict[str, list[str]] = {}
        # the spots the arm failed at from one base pose are that pose's: ruled out for every pose, nine poses
        # of two spots each left a crowded table without a free spot for a cup that had one (tray_of_three)
        here = _copied(scene.spot_vetoes)
        for shift in shifts_from(scene, action):
            _set_vetoes(scene, here)
            scene.base_chosen[base_key(action)] = shift
            alt = self._spots(scene, action, SHIFT_SPOT_TRIES)
            if alt is None:
                return None
            self._alternatives.append((f"with the base {describe_shift(shift)}", alt))
            tried.setdefault(alt.message, []).append(describe_shift(shift))
        scene.base_chosen.pop(base_key(action), None)
        _set_vetoes(scene, here)
        if not tried:
            return replace(reason, message=f"{reason.message}, and no base pose at the table brings it within reach")
        others = "; ".join(f"{', '.join(where)}: {why}" for why, where in tried.items())
        return replace(reason, message=f"{reason.message} (nor from another base pose: {others})")

    def _other_grasp(self, scene: Scene, action: GroundAction, *, faces: bool = False) -> bool | list[str]:
        """Another grasp of the object that this hand can do from here (the
        execution takes the one chosen, `Scene.grasp_chosen`): from the same
        side (a top grasp turned), or with `faces`, from another face.  True
        if one can; else why each tried could not ("from its left side: ...")."""
        x = action.args[0]
        variants = grasp_variants(scene, x)
        why: list[str] = []
        for variant in range(1, len(variants)):
            if other_face(variants[variant], variants[0]) != faces:
                continue
            scene.grasp_chosen[x] = variant
            reason = self._spots(scene, action, 1)
            if reason is None:
                return True
            words = _grasp_words(variants[variant], variants[0])
            self._alternatives.append((words, reason))
            why.append(f"{words}: {reason.message}")
        scene.grasp_chosen.pop(x, None)
        return why

    def _other_hand_can(self, scene: Scene, action: GroundAction) -> bool:
        """A grasp the other, free hand can do from here: the internal
        simulator tries that hand before any base move (the cheaper alternative)."""
        if action.action != "grasp":
            return False
        x, hand, table = action.args
        other = next(h for h in HANDS if h != hand)
        if other in scene.held:
            return False
        return self._spots(scene, GroundAction(action.behaviour, "grasp", (x, other, table), other), 1) is None

    def _spots(self, scene: Scene, action: GroundAction, tries: int) -> Reason | None:
        """The action from the base pose chosen (or where it stands), set-downs
        and carries at up to `tries` spots."""
        reason = None
        x = action.args[0] if action.args else ""
        for _ in range(tries):
            # the spot is chosen once, before the run, and the run goes there: chosen again after it (and again
            # by the carry's set-down), the search cost three times as much, and where the run had noted an arm
            # blocked on its way, the spot ruled out below could be another than the one the arm failed at
            rng = np.random.default_rng(self.seed)
            spot = carry_spot(scene, action, rng) if action.action == "move-to-table" \
                else set_down_spot(scene, action, rng) or surface_spot_of(scene, action)
            pinned = spot is not None and action.action in CHOSEN_SPOT_ACTIONS
            before = scene.spot_chosen.get(x)
            if spot is not None and pinned:
                scene.spot_chosen[x] = spot
            with _what_if(scene):
                reason = self._run(scene, action)
                if reason is None and action.action == "grasp":
                    self._grasped[_grasp_key(scene, action)] = scene.snapshot()
                if reason is None and action.hand is not None and action.action in (*SET_DOWNS, *SURFACE_SET_DOWNS):
                    # the whole set-down: the hand must also let go there and draw back (a pepper set down at a
                    # serving tray's edge, the forearm low over the table, could not be let go of)
                    reason = self._run(scene, GroundAction(Behaviour(x, "release", x), "release", (x, action.hand),
                                                           action.hand))
                if reason is None and action.action == "move-to-table" and action.hand is not None:
                    reason = self._set_down_after_carry(scene, action)
            if pinned:  # chosen below only where the check passes
                if before is None:
                    scene.spot_chosen.pop(x, None)
                else:
                    scene.spot_chosen[x] = before
            if spot is not None and reason is not None and action.action in SPOT_ACTIONS \
                    and not usable(scene, action.args[0], spot):
                # the search found no spot (why the motion failed at its last resort is beside the point)
                return Reason(reason.kind, f"no free spot left on the table for '{action.args[0]}' (every one is "
                              "taken, or where an arm already failed with it)", hand=action.hand)
            if spot is not None and reason is None and self._clear and in_an_approach(scene, action.args[0], spot):
                self._in_the_way = True  # the arm can carry it there, but it would block another object
                return Reason(ReasonKind.UNREACHABLE, f"every free spot the {action.hand} hand reaches with "
                              f"'{action.args[0]}' stands in another object's approach", hand=action.hand)
            if spot is not None and reason is None and action.action in CHOSEN_SPOT_ACTIONS:
                scene.spot_chosen[action.args[0]] = spot  # the execution carries it or puts it down here
            if reason is None or spot is None or reason.kind not in (ReasonKind.NO_PATH, ReasonKind.UNREACHABLE):
                return reason
            vetoes = scene.spot_vetoes.setdefault(action.args[0], [])
            if spot in vetoes:
                return reason  # no spot left that the arm has not failed at
            # the arm cannot put it down there: another spot on the table or the tray, if any
            vetoes.append(spot)
        return reason

    def _set_down_after_carry(self, scene: Scene, action: GroundAction) -> Reason | None:
        """Can the hand that carried `x` over its spot also set it down
        there?  The carry's spot is chosen for the hover's reach: a pepper
        carried over the table's far edge could be neither set down there
        nor anywhere near, and the robot stopped holding it (tray_of_three,
        the pepper dropped while carried aside).  The set-down goes to the
        carry's spot: `_spots` holds it as chosen while the check runs."""
        x, table, hand = action.args[0], action.args[2], action.hand
        assert hand is not None
        return self._run(scene, GroundAction(Behaviour(x, "locate", table), "locate-table", (x, hand, table), hand))

    def _run(self, scene: Scene, action: GroundAction) -> Reason | None:
        rng = np.random.default_rng(self.seed)
        for prim in [*(prim for h in to_park(scene, action) for prim in draw_back(scene, h)),
                     *primitives(scene, action, rng)]:
            if isinstance(prim, Reach | Line | Home):
                out = plan_primitive(self.planning, prim)(scene)
                if out.reason is not None:
                    target = target_of(action)
                    if target and out.blocked_at is not None and out.reason.objects:
                        note_blocked(scene, target, prim.hand, out.blocked_at, out.reason.objects)
                    return out.reason
                if out.trajectory:
                    scene.robot.set_q(prim.hand, out.trajectory[-1])
                    scene.follow_held()
            elif isinstance(prim, Turn):
                out = plan_turn(prim)(scene)
                if out.reason is not None:
                    return out.reason
            elif isinstance(prim, Fingers):  # open for the approach: the fingers' width is part of the geometry
                scene.robot.set_fingers(prim.hand, prim.width)
            elif isinstance(prim, Grab):
                scene.attach(prim.hand, prim.name)
            elif isinstance(prim, LetGo):
                scene.held.pop(prim.hand, None)
            elif isinstance(prim, Drive):
                blocked = drive_blocked(scene, prim)
                if blocked is not None:
                    return blocked
        return None


def set_aside_fixes(scene: Scene, reason: Reason, target: str) -> bool:
    """Is `reason` a motion blocked only by objects the robot could set
    aside (graspable, free, not `target` itself)?"""
    held = {h.name for h in scene.held.values()}
    return reason.kind is ReasonKind.NO_PATH and bool(reason.objects) and all(
        o != target and o in scene.bodies and o not in held and "graspable" in scene.affordances(o)
        for o in reason.objects)


def _grasp_key(scene: Scene, action: GroundAction) -> tuple[object, ...]:
    """A grasp as the execution would do it: the action, the base pose and the grasp variant chosen."""
    return action, scene.base_chosen.get(base_key(action)), scene.grasp_chosen.get(action.args[0])


def _grasp_words(g: Grasp, default: Grasp) -> str:
    """A grasp other than the object's usual one, in words."""
    if not g.side:
        return "from above, the hand turned a quarter"
    return f"from its {'left' if math.remainder(g.yaw - default.yaw, 2 * math.pi) < 0 else 'right'} side"


def describe_shift(shift: tuple[float, float]) -> str:
    """A base shift in words: "0.12 m toward the table and 0.20 m to its right"."""
    dx, dy = shift
    parts = [f"{abs(dx):.2f} m {'toward' if dx > 0 else 'away from'} the table"] if abs(dx) > 1e-3 else []
    if abs(dy) > 1e-3:
        parts.append(f"{abs(dy):.2f} m to the {'left' if dy > 0 else 'right'}")
    return " and ".join(parts) if parts else "at the stand pose"


def drive_blocked(scene: Scene, prim: Drive) -> Reason | None:
    """The base driven to `prim`'s pose in the planning scene, checked at
    four poses on the way: the arms (and what they hold) touch nothing, nor
    does the base.  The base stays there (a check's `_what_if` restores it)."""
    x0, y0, yaw = scene.robot.pose
    gx, gy = scene.tables[prim.table].to_world(*prim.shift)
    robot_bodies = {scene.robot.base, *(a.body for a in scene.robot.arms.values())}
    held = {scene.bodies[v.name] for v in scene.held.values() if v.name in scene.bodies}
    for k in range(1, 5):
        scene.robot.place((x0 + (gx - x0) * k / 4, y0 + (gy - y0) * k / 4, yaw))
        scene.follow_held()
        for hand in HANDS:
            counter = CollisionCounter()
            if get_collision_fn(scene, hand, counter=counter)(scene.robot.q(hand)):
                return Reason(ReasonKind.NO_PATH, f"the base cannot move {describe_shift(prim.shift)}: the {hand} "
                              f"arm would touch {counter.last[0]}", hand=hand)
        for pt in p.getContactPoints(bodyA=scene.robot.base, physicsClientId=scene.client):
            if pt[2] not in robot_bodies and pt[2] not in held and pt[8] < 0.0:
                what = scene.names.get(pt[2], A_TABLE)
                return Reason(ReasonKind.NO_PATH, f"the base cannot move {describe_shift(prim.shift)}: it would "
                              f"touch {what}")
    return None


def _copied(vetoes: dict[str, list[tuple[float, float]]]) -> dict[str, list[tuple[float, float]]]:
    return {x: list(v) for x, v in vetoes.items()}


def _set_vetoes(scene: Scene, vetoes: dict[str, list[tuple[float, float]]]) -> None:
    """The scene's spot vetoes set to (a copy of) `vetoes`, in place: the live scene shares them."""
    scene.spot_vetoes.clear()
    scene.spot_vetoes.update(_copied(vetoes))


@contextmanager
def _what_if(scene: Scene) -> Iterator[None]:
    """Poses, joints, what the hands hold and which hand passes through what
    all restored on exit: a check grabs and lets go kinematically."""
    held, ghosts, pose = dict(scene.held), frozenset(scene.ghosts), scene.robot.pose
    try:
        with scene.saved():
            yield
    finally:
        scene.held = held
        scene.set_ghosts(ghosts)
        if scene.robot.pose != pose:  # a base move: the body's own record of where it stands
            scene.robot.place(pose)

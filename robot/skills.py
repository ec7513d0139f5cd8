"""Each PDDL action as a list of motion primitives, with poses read from the
scene when the behaviour starts.

Primitives are plain data; `robot.execution` runs them one control step at
a time (planning the free-space ones with OMPL in a worker), and the
feasibility check plans the same list in the planning scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pybullet as p

from core.actions import GroundAction
from core.catalogue import category
from core.world import HANDS, Hand
from robot.geometry import Grasp, bottom, grasp_for, side_turn_limit, top
from robot.grip import HOVER, Point, carry_orn, hand_over, held_offset
from robot.kinematics import top_grasp_orn
from robot.scene import Scene
from robot.spots import SET_DOWN_HEIGHT, SET_DOWNS, carry_spot, set_down_spot, surface_spot
from robot.tables import TABLE_TOP


@dataclass(frozen=True)
class Reach:
    """Free-space motion (OMPL) to a hand pose."""

    hand: Hand
    pos: Point
    orn: tuple[float, ...]
    allow: tuple[str, ...] = ()
    #: A side grasp's grasp point: when the pose turns about the vertical
    #: (`execution.TURNS`), it turns about this point, so that the approach
    #: that follows still points the fingers at it.
    pivot: Point | None = None
    #: The largest such turn (`robot.geometry.side_turn_limit`): past it the
    #: fingers that follow no longer fit around what they go for.
    max_turn: float = math.pi


@dataclass(frozen=True)
class Line:
    """A short straight motion (approach, lift, lower, retreat)."""

    hand: Hand
    pos: Point
    orn: tuple[float, ...]
    allow: tuple[str, ...] = ()
    #: What it may touch but not press into (what the open fingers close around).
    touch: tuple[str, ...] = ()
    #: Other ends, tried in order where the move to `pos` is not free (a retreat
    #: that would run into the other arm draws back less far).
    fallbacks: tuple[Point, ...] = ()


@dataclass(frozen=True)
class Home:
    hand: Hand
    allow: tuple[str, ...] = ()


@dataclass(frozen=True)
class Turn:
    """Roll the wrist by `angle` and back (pour, sprinkle, squeeze)."""

    hand: Hand
    angle: float
    hold: float = 0.5
    #: The receptacle poured into: touching it while tilting is fine.
    target: str = ""


@dataclass(frozen=True)
class Fingers:
    hand: Hand
    width: float


@dataclass(frozen=True)
class Grab:
    hand: Hand
    name: str


@dataclass(frozen=True)
class LetGo:
    hand: Hand
    #: Settle time after opening (a thrown object falls).
    settle: float = 0.3


@dataclass(frozen=True)
class Effect:
    """The symbolic effect physics cannot show."""

    kind: Literal["contents", "water", "start"]
    subject: str
    target: str


@dataclass(frozen=True)
class WaitFor:
    appliance: str
    limit: float = 20.0


@dataclass(frozen=True)
class Drive:
    """The base to `table`'s stand pose, shifted by `shift` (x toward the table, y along it)."""

    table: str
    shift: tuple[float, float] = (0.0, 0.0)


Primitive = Reach | Line | Home | Turn | Fingers | Grab | LetGo | Effect | WaitFor | Drive
POUR_HEIGHT = 0.12


#: Where, ahead of the base at a table (its frame's x, metres), both arms reach an object on it.
REACH_X = (0.45, 0.62)
#: A base move is worth trying only when it brings the action's target
#: within this band ahead of the base (a hand stretched further tracks its
#: approach too loosely and pushes what it goes for).
SHIFT_REACH_X = (REACH_X[0] - 0.05, REACH_X[1] + 0.08)
#: ... and at most this far to either side of it.
SHIFT_REACH_Y = 0.5
#: Base poses at a table, as shifts (m) from its stand pose (x toward the
#: table, y along it); `shifts_from` orders them by the drive from where the
#: base stands.  The base's front stays 0.12 m or more off the table's edge.
#: With `SHIFT_REACH_X`, they bring targets from about 0.34 to 0.94 m ahead
#: of the stand pose within reach, and 0.2 m further along the table.
BASE_SHIFTS: tuple[tuple[float, float], ...] = (
    (0.0, 0.0), (0.12, 0.0), (0.0, -0.2), (0.0, 0.2), (0.12, -0.2), (0.12, 0.2), (0.24, 0.0), (0.24, -0.2),
    (0.24, 0.2), (-0.06, 0.0))
#: The actions a base move may come before (a release lets go where its locate put the object).
SHIFTABLE = ("grasp", "push", "move-to-item", "move-to-table", "pour", "water", "sprinkle", "squeeze", "put", "throw",
             "locate-back", "locate-table", "locate-on", "locate-at-place")


#: Radians (an arm's largest joint) from its rest pose past which an arm
#: counts as out in the workspace.
OUT_FROM_REST = 0.5
#: The fingers' widest opening (metres).
FINGERS_OPEN = 0.08


def _out(scene: Scene, hand: Hand) -> bool:
    """Is `hand`'s arm out in the workspace (`OUT_FROM_REST` from rest)?"""
    return float(np.max(np.abs(scene.robot.q(hand) - scene.robot.arms[hand].rest))) > OUT_FROM_REST


def draw_back(scene: Scene, hand: Hand) -> list[Primitive]:
    """`hand`'s arm back to rest.  Holding nothing, it opens its fingers
    first: a grasp a pause or a failure interrupted may have closed them on
    its object, which the arm would drag along unheld (a toy dragged into a
    milk carton and off the table: random layout experiment1 30)."""
    width = scene.robot.finger_width[hand]
    if hand in scene.held or width >= FINGERS_OPEN:
        return [Home(hand)]
    return [Fingers(hand, min(FINGERS_OPEN, width + 0.02)), Home(hand)]


def to_park(scene: Scene, action: GroundAction) -> tuple[Hand, ...]:
    """The arms `action` does not use that a pause left out in the
    workspace: they go back to rest first, holding what they hold (the
    execution does, and the check plans it too, so that the arm it would
    have run into is not there)."""
    if action.action in ("go", "rest"):
        return ()
    return tuple(h for h in HANDS if h != action.hand and _out(scene, h))


def base_key(action: GroundAction) -> str:
    """`Scene.base_chosen`'s key for an action."""
    return f"{action.action}({', '.join(action.args)})"


def shifts_from(scene: Scene, action: GroundAction) -> list[tuple[float, float]]:
    """`BASE_SHIFTS` but where the base stands, the shortest drive first,
    each bringing the action's target (what it grasps, pours into, puts
    into, sets on) within `SHIFT_REACH_X` ahead of the base and
    `SHIFT_REACH_Y` to its side."""
    here = scene.base_shift()
    target = target_of(action)
    table = scene.current_table()
    at = table.to_local(*scene.position(target)[:2]) if target in scene.bodies else None
    return sorted((s for s in BASE_SHIFTS if math.dist(s, here) > 1e-3 and (at is None or (
                   SHIFT_REACH_X[0] <= at[0] - s[0] <= SHIFT_REACH_X[1] and abs(at[1] - s[1]) <= SHIFT_REACH_Y))),
                  key=lambda s: math.dist(s, here))


def target_of(action: GroundAction) -> str:
    """Where an action's hand goes: the object for a grasp or a push, the
    receiver or support otherwise (none for a set-down or a carry, whose
    spots are chosen ahead of the base wherever it stands)."""
    if action.action in ("grasp", "push"):
        return action.args[0]
    if action.action in SET_DOWNS or action.action == "move-to-table":
        return ""
    return action.args[1]


def primitives(scene: Scene, action: GroundAction, rng: np.random.Generator) -> list[Primitive]:
    """The primitives of `action` in the scene as it is now, after a base
    move when the geometric check chose one (`Scene.base_chosen`): both arms
    home first, so nothing sweeps over the table."""
    chosen = scene.base_chosen.get(base_key(action)) if action.action in SHIFTABLE else None
    if chosen is None or math.dist(chosen, scene.base_shift()) < 1e-3:
        return _primitives(scene, action, rng)
    homes = [prim for h, arm in scene.robot.arms.items()
             if float(np.max(np.abs(scene.robot.q(h) - arm.rest))) > 0.05 for prim in draw_back(scene, h)]
    return [*homes, Drive(scene.current_table().name, chosen), *_primitives(scene, action, rng)]


def _primitives(scene: Scene, action: GroundAction, rng: np.random.Generator) -> list[Primitive]:
    name, args, hand = action.action, action.args, action.hand
    if name == "go":
        return [*draw_back(scene, "left"), *draw_back(scene, "right"), Drive(args[1])]
    if name == "rest":  # the initial state's arms (going home)
        return [*draw_back(scene, "left"), *draw_back(scene, "right")]
    if name == "wait":
        return [WaitFor(args[0])]
    if name == "push":
        assert hand is not None
        return _push(scene, hand, args[0])
    assert hand is not None
    x = args[0]
    if name == "grasp":
        return _grasp(scene, hand, x)
    if name == "release":
        opening = min(FINGERS_OPEN, scene.robot.finger_width[hand] + 0.02)
        return [Fingers(hand, opening), LetGo(hand),
                Line(hand, _back(scene, hand, 0.03, up=0.08), carry_orn(scene, hand), (x,), fallbacks=_retreats(scene, hand)),
                Home(hand)]
    held_now = held_offset(scene, hand)
    if name == "move-to-item":
        return [Reach(hand, _next_to(scene, args[1], x, held_now), carry_orn(scene, hand))]
    if name == "move-to-table":
        spot = carry_spot(scene, action, rng)
        return [Reach(hand, hand_over(scene, x, spot, TABLE_TOP + HOVER, held_now), carry_orn(scene, hand))]
    if name in ("pour", "water", "sprinkle", "squeeze"):
        y = args[1]
        angle = {"sprinkle": 2.2, "squeeze": 1.6}.get(name, 1.9)
        effect: Literal["contents", "water"] = "water" if name == "water" else "contents"
        return [Reach(hand, _pour_point(scene, y, x, held_now), carry_orn(scene, hand)), Turn(hand, angle, target=y),
                Effect(effect, x, y)]
    if name == "put":
        y = args[1]
        inside = (scene.position(y)[0], scene.position(y)[1], top(scene, y) - 0.01)
        orn = carry_orn(scene, hand)
        return [Reach(hand, hand_over(scene, x, inside[:2], top(scene, y) + 0.02, held_now), orn),
                Line(hand, hand_over(scene, x, inside[:2], top(scene, y) - 0.01, held_now), orn, (y,)),
                Fingers(hand, FINGERS_OPEN), LetGo(hand, 0.6),
                Line(hand, _back(scene, hand, 0.1, up=0.04), orn, (x, y), fallbacks=_retreats(scene, hand)),
                Home(hand, (x,))]
    if name == "throw":
        y = args[1]
        above = _drop_point(scene, y, x)
        return [Reach(hand, hand_over(scene, x, above, top(scene, y) + 0.06, held_now), carry_orn(scene, hand)),
                Fingers(hand, FINGERS_OPEN), LetGo(hand, 0.8), Home(hand, (x,))]
    if name.startswith("locate"):
        table_spot = set_down_spot(scene, action, rng)
        if table_spot is not None:
            spot = table_spot
            z = TABLE_TOP
            support: tuple[str, ...] = (scene.attrs[x].origin_table if name == "locate-back" else args[2],)
        else:
            s = args[1]
            spot = surface_spot(scene, s, x) if category(scene.attrs[s].category).flat else \
                (scene.position(s)[0], scene.position(s)[1])
            z, support = top(scene, s), (s,)
        orn = carry_orn(scene, hand)
        return [Reach(hand, hand_over(scene, x, spot, z + 0.05, held_now), orn),
                Line(hand, hand_over(scene, x, spot, z + SET_DOWN_HEIGHT, held_now), orn, support)]
    raise AssertionError(f"no skill for {name}")


def _drop_point(scene: Scene, box: str, x: str) -> tuple[float, float]:
    """Where above `box` to let `x` fall: its centre when empty, else the
    spot of five (the centre, and four on the robot's side of it and to
    either side: no further to reach than the centre) farthest from what
    lies in it already (a toy dropped onto another rolls out)."""
    bx, by, _ = scene.position(box)
    inside = [scene.position(n)[:2] for n in scene.bodies if n not in (box, x) and scene.inside_of(n) == box]
    if not inside:
        return (bx, by)
    q = 0.45 * (min(scene.shapes[box].half[:2]) - max(scene.shapes[x].half[:2]))
    spots = [(bx, by), (bx - q, by - q), (bx - q, by + q), (bx, by - q), (bx, by + q)]
    return max(spots, key=lambda s: min(math.dist(s, o) for o in inside))


def _grasp(scene: Scene, hand: Hand, x: str) -> list[Primitive]:
    g: Grasp = grasp_for(scene, x, scene.grasp_chosen.get(x, 0))
    support = tuple(n for n in scene.bodies if n != x and abs(bottom(scene, x) - top(scene, n)) < 0.01)
    allow_table: tuple[str, ...] = (scene.attrs[x].origin_table,) if scene.shapes[x].wide else ()
    inside = scene.inside_of(x)
    if inside is not None:  # taken out of the toaster: the fingers go in
        allow_table = (*allow_table, inside)
    opening = FINGERS_OPEN if scene.shapes[x].wide else min(FINGERS_OPEN, g.width + 0.025)
    # an arm a failure left low over the table (someone took what it was setting down) draws back first
    back = draw_back(scene, hand) if _out(scene, hand) else []
    return [*back, Fingers(hand, opening), Reach(hand, g.pre, g.orn, allow_table, pivot=g.pos if g.side else None,
                                               max_turn=side_turn_limit(scene, x, g.yaw, opening) if g.side else math.pi),
            # from the side the fingers go around the object, not through it: a push tips it over (from
            # above, the fingers may nudge a short thing into place, and a wide thing's rim or wall is
            # pinched where its collision shape is solid)
            Line(hand, g.pos, g.orn, allow_table if g.side else (x, *allow_table), touch=(x,)),
            Fingers(hand, g.width), Grab(hand, x),
            Line(hand, g.lifted, g.orn, (x, *support, *scene.tables, *((inside,) if inside else ())))]


def _push(scene: Scene, hand: Hand, appliance: str) -> list[Primitive]:
    bx, by, bz = _button(scene, appliance)  # on top of the appliance, at its front
    orn = top_grasp_orn(0.0)
    return [Fingers(hand, 0.01), Reach(hand, (bx, by, bz + 0.08), orn),
            Line(hand, (bx, by, bz + 0.008), orn, (appliance,)), Effect("start", appliance, appliance),
            Line(hand, (bx, by, bz + 0.1), orn, (appliance,)), Home(hand)]


def _button(scene: Scene, appliance: str) -> Point:
    pos, _ = p.getBasePositionAndOrientation(scene.buttons[appliance], physicsClientId=scene.client)
    return (pos[0], pos[1], pos[2])


#: The orientations a hand carries in: from the side, pointing ahead, to the right
#: (`side_grasp_orn(0.0, pi / 2)` is `side_grasp_orn(-pi / 2)`: at a pitch of a quarter
#: turn, roll and yaw turn about the same axis) or to the left; from above, either way.
def _back(scene: Scene, hand: Hand, d: float, up: float = 0.0) -> Point:
    """`d` back the way the hand came and `up` higher: toward the robot, or
    out sideways for a hand that took its object from the object's side."""
    pos, orn = scene.robot.ee_pose(hand)
    ahead = p.rotateVector(list(orn), [0.0, 0.0, 1.0])  # the hand's approach axis
    bx, by = -1.0, 0.0
    if abs(ahead[1]) > max(abs(ahead[0]), abs(ahead[2])):
        bx, by = 0.0, -math.copysign(1.0, ahead[1])
    return (float(pos[0]) + bx * d, float(pos[1]) + by * d, float(pos[2]) + up)


#: A retreat's other ends (back, up) where the first is not free: the hand
#: only has to get clear of what it let go of before the planned Home.
RETREATS = ((0.05, 0.04), (0.06, 0.0), (0.0, 0.05))


def _retreats(scene: Scene, hand: Hand) -> tuple[Point, ...]:
    return tuple(_back(scene, hand, d, up=up) for d, up in RETREATS)


def _next_to(scene: Scene, y: str, x: str, offset: np.ndarray) -> Point:
    """Carried to `y`: over a free part of it when it is something to set
    things on (a tray), else over it, a little towards the robot."""
    if category(scene.attrs[y].category).flat:
        return hand_over(scene, x, surface_spot(scene, y, x), top(scene, y) + 0.04, offset)
    yx, yy, _ = scene.position(y)
    return hand_over(scene, x, (yx - 0.03, yy), top(scene, y) + 0.04, offset)


def _pour_point(scene: Scene, y: str, x: str, offset: np.ndarray) -> Point:
    """Over the target, high enough that the tilted object clears it."""
    yx, yy, _ = scene.position(y)
    return hand_over(scene, x, (yx - 0.03, yy), top(scene, y) + POUR_HEIGHT, offset)

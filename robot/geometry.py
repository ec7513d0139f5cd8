"""Where the hand goes for an object: grasp and approach poses, the
approach corridor (what stands in the way) and heights of things.  The
robot faces +x at every table and approaches horizontally along +x, so an
object in front of another blocks both hands, as in the paper."""

from __future__ import annotations

import math
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from core.world import Hand
from robot.kinematics import orn_error, side_grasp_orn, top_grasp_orn
from robot.motion import TOUCH_CLEARANCE
from robot.scene import Box, Scene
from robot.tables import TABLE_TOP

APPROACH = 0.09  # pre-grasp distance behind the grasp point
LIFT = 0.06
CORRIDOR_HALF_WIDTH = 0.045
SIDE_CLEARANCE = 0.036  # grasp height above an object's bottom: the side-turned hand is 6 cm thick
MIN_WIDTH = 0.008
FINGER_DEPTH = 0.035  # closed fingers never touch each other
MAX_OPENING = 0.08  # the Panda's fingers wide open


@dataclass(frozen=True)
class Grasp:
    pos: tuple[float, float, float]
    orn: tuple[float, ...]
    width: float  # finger opening when closed on the object
    side: bool = True  # approached horizontally (else from above)
    #: The side approach's direction about the vertical (0: along +x, ahead of the robot).
    yaw: float = 0.0

    @property
    def pre(self) -> tuple[float, float, float]:
        if self.side:
            return (self.pos[0] - APPROACH * math.cos(self.yaw), self.pos[1] - APPROACH * math.sin(self.yaw),
                    self.pos[2])
        return (self.pos[0], self.pos[1], self.pos[2] + APPROACH)

    @property
    def lifted(self) -> tuple[float, float, float]:
        return (self.pos[0], self.pos[1], self.pos[2] + LIFT)


def top(scene: Scene, name: str) -> float:
    return scene.position(name)[2] + scene.shapes[name].half[2]


def bottom(scene: Scene, name: str) -> float:
    return scene.position(name)[2] - scene.shapes[name].half[2]


def side_grasped(scene: Scene, name: str) -> bool:
    """Narrow things at least 9 cm tall are taken from the side (so what
    stands in front is in the way: the paper's pepper); wide or short ones,
    and anything inside a box or appliance, from above (the side-turned
    hand is 6 cm thick and would touch the table)."""
    s = scene.shapes[name]
    return not s.wide and s.height >= 0.09 and scene.inside_of(name) is None


def grasp_for(scene: Scene, name: str, variant: int = 0) -> Grasp:
    """Grasp `variant` of `name` (`grasp_variants`; 0, the default, when
    there is no such variant)."""
    variants = grasp_variants(scene, name)
    return variants[variant] if 0 <= variant < len(variants) else variants[0]


def grasp_variants(scene: Scene, name: str) -> tuple[Grasp, ...]:
    """The grasps an object affords, the default first: a top grasp also
    turned a quarter about the vertical (the hand is 22 cm long along its
    fingers: turned, it may clear a box wall the other way runs into); a
    side grasp also from the object's left and right, where the fingers fit
    across it that way (`other_face`: the hand beside it, not in front, clears
    what stands between the object and the robot's side of it)."""
    g = _default_grasp(scene, name)
    if g.side:
        faces = (_side_grasp(scene, name, g.yaw + turn, fit=True) for turn in (-math.pi / 2, math.pi / 2))
        return (g, *(f for f in faces if f is not None))
    if scene.shapes[name].wide:
        return (g,)
    s = scene.shapes[name]
    turned_yaw = math.pi / 2 if orn_error(g.orn, top_grasp_orn(0.0)) < 0.1 else 0.0
    width = s.width if turned_yaw == 0.0 else 2 * s.half[0]
    return (g, Grasp(g.pos, top_grasp_orn(turned_yaw), max(MIN_WIDTH, width - 0.004), side=False))


def other_face(g: Grasp, default: Grasp) -> bool:
    """Is `g` a side grasp from another face than `default`'s?"""
    return g.side and default.side and abs(math.remainder(g.yaw - default.yaw, 2 * math.pi)) > math.pi / 4


def _default_grasp(scene: Scene, name: str) -> Grasp:
    """Side grasp near the top for tall narrow things; from above for short
    ones, and at the near rim (fingers across the wall) for wide ones."""
    x, y, z = scene.position(name)
    s = scene.shapes[name]
    if side_grasped(scene, name):
        side = _side_grasp(scene, name, _near_face(scene, name), fit=False)
        assert side is not None
        return side
    t = z + s.half[2]
    if s.wide:
        rim_x = x - s.half[0] + (s.wall / 2 if s.kind == "open box" else 0.015)
        return Grasp((rim_x, y, t - 0.012), top_grasp_orn(math.pi / 2), MIN_WIDTH, side=False)
    gz = t - min(0.02, s.half[2])
    yaw = 0.0 if _hand_clear(scene, name, (x, y, gz), along_y=True) or \
        not _hand_clear(scene, name, (x, y, gz), along_y=False) else math.pi / 2
    width = s.width if yaw == 0.0 else 2 * s.half[0]
    return Grasp((x, y, gz), top_grasp_orn(yaw), max(MIN_WIDTH, width - 0.004), side=False)


def _side_grasp(scene: Scene, name: str, yaw: float, *, fit: bool) -> Grasp | None:
    """The side grasp approaching along `yaw`, near the top of tall things
    (low ones high enough that the hand clears the surface below); with
    `fit`, None where the open fingers do not go around the object that way."""
    x, y, z = scene.position(name)
    s = scene.shapes[name]
    gz = max(z, z + s.half[2] - 0.03, z - s.half[2] + SIDE_CLEARANCE)
    depth, across = approach_extent(scene, name, yaw)
    if fit and across > finger_room(MAX_OPENING):
        return None
    # the finger pads 3.5 cm past the near face: deep objects are held by their front, the palm off them
    d = min(0.0, FINGER_DEPTH - depth)
    return Grasp((x + d * math.cos(yaw), y + d * math.sin(yaw), gz), side_grasp_orn(yaw),
                 max(MIN_WIDTH, 2 * across - 0.004), yaw=yaw)


def approach_extent(scene: Scene, name: str, yaw: float) -> tuple[float, float]:
    """`name`'s half depth along a side approach at `yaw` and its half width
    across it: a box's, square to the face the approach meets; a cylinder's
    radius both ways."""
    s = scene.shapes[name]
    if s.kind != "box":
        return s.half[0], s.half[1]
    turn = p.getEulerFromQuaternion(scene.pose(name)[1])[2]
    quarter = round((yaw - turn) / (math.pi / 2))
    return (s.half[0], s.half[1]) if quarter % 2 == 0 else (s.half[1], s.half[0])


def _near_face(scene: Scene, name: str) -> float:
    """The yaw of the side approach to a box square to its face nearest
    facing the robot (a box turned by a set-down or a bump is gripped
    across its faces, not its corners; `approach_extent` gives its depth
    and width that way).  A cylinder, or a box turned by under a degree, is
    approached straight ahead."""
    if scene.shapes[name].kind != "box":
        return 0.0
    turn = p.getEulerFromQuaternion(scene.pose(name)[1])[2]
    yaw = turn - round(turn / (math.pi / 2)) * math.pi / 2  # in [-pi/4, pi/4]
    return 0.0 if abs(yaw) < math.radians(1.0) else yaw


#: Each finger pad's inner face stands this far inside half the opening
#: (the Panda's pads, measured with `getClosestPoints`: 77.8 mm apart at 80).
PAD_INSET = 0.0011


def finger_room(opening: float) -> float:
    """How far either side of the hand's centre the open fingers leave room
    for, keeping the approach's clearance."""
    return opening / 2 - PAD_INSET - TOUCH_CLEARANCE


def side_turn_limit(scene: Scene, name: str, yaw: float, opening: float) -> float:
    """The largest turn about the vertical (radians) that a side approach
    along `yaw` to `name` may take, the fingers `opening` apart: turned off
    square, a box shows the fingers more than its width (its half width `a`
    and half depth `d` give `a cos t + d sin t`), and the pads would slide
    into its corners.  A cylinder shows the same width at every turn."""
    if scene.shapes[name].kind != "box":
        return math.pi
    depth, across = approach_extent(scene, name, yaw)
    room = finger_room(opening)
    r, corner = math.hypot(across, depth), math.atan2(depth, across)
    if room >= r:
        return math.pi
    if room <= across:
        return 0.0  # square on is all there is (and is tried whatever its fit)
    return corner - math.acos(room / r)


HAND_HALF = (0.035, 0.11)  # the Panda hand's footprint seen from above: thin across, long along the fingers


def _hand_clear(scene: Scene, target: str, at: tuple[float, float, float], *, along_y: bool) -> bool:
    """Does a top-down hand at `at`, fingers opening along y (or x), miss
    everything that stands higher than the fingertips?"""
    hx, hy = (HAND_HALF[0], HAND_HALF[1]) if along_y else (HAND_HALF[1], HAND_HALF[0])
    for other in scene.bodies:
        if other == target:
            continue
        ox, oy, _ = scene.position(other)
        h = scene.shapes[other].half
        if top(scene, other) < at[2] - 0.01:
            continue
        if abs(ox - at[0]) < h[0] + hx and abs(oy - at[1]) < h[1] + hy:
            return False
    return True


def corridor_blockers(scene: Scene, target: str) -> tuple[str, ...]:
    """Objects standing in the hand's approach to `target` (nearest first)."""
    if not side_grasped(scene, target):
        return ()
    x, y, _ = scene.position(target)
    s = scene.shapes[target]
    g = grasp_for(scene, target)
    near_x = x - s.half[0]
    lo = (near_x - APPROACH - 0.04, y - CORRIDOR_HALF_WIDTH, TABLE_TOP + 0.03)  # the hand passes over trays
    hi = (near_x - 0.003, y + CORRIDOR_HALF_WIDTH, g.pos[2] + 0.02)
    held = {h.name for h in scene.held.values()}
    support = supports_of(scene, target)
    out: list[tuple[float, str]] = []
    for name in scene.bodies:
        if name == target or name in held or name in support:
            continue
        bx, by, bz = scene.position(name)
        h = scene.shapes[name].half
        if bx + h[0] < lo[0] or bx - h[0] > hi[0] or by + h[1] < lo[1] or by - h[1] > hi[1] \
                or bz + h[2] < lo[2] or bz - h[2] > hi[2]:
            continue
        out.append((x - bx, name))
    return tuple(n for _, n in sorted(out))


def supports_of(scene: Scene, name: str) -> set[str]:
    """What `name` stands on or in (the tray under it, the box around it)."""
    x, y, _ = scene.position(name)
    b = bottom(scene, name)
    out = set()
    for other in scene.bodies:
        if other == name:
            continue
        ox, oy, _ = scene.position(other)
        s = scene.shapes[other]
        if abs(x - ox) <= s.half[0] + 0.005 and abs(y - oy) <= s.half[1] + 0.005 \
                and bottom(scene, other) - 0.01 <= b <= top(scene, other) + 0.01:
            out.add(other)
    return out


def in_corridor_of_any(scene: Scene, xy: tuple[float, float], r: float, ignore: tuple[str, ...] = (),
                       among: Collection[str] | None = None) -> bool:
    """Would something standing at `xy` block the approach to an object
    (one of `among`, where given)?  For one taken from the side the
    corridor is as wide as the hand, which sticks out 11 cm to either side
    of its fingers at the object's height (for the others, as wide as the
    fingers)."""
    return any(corridors_at(scene, xy, r, ignore, among))


def corridors_at(scene: Scene, xy: tuple[float, float], r: float, ignore: tuple[str, ...] = (),
                 among: Collection[str] | None = None) -> Iterator[str]:
    """The objects (of `among`, where given) whose approach something
    standing at `xy` would block (`in_corridor_of_any`)."""
    for name, (ox, oy, _), s in scene.standing(ignore):
        if among is not None and name not in among:
            continue
        near_x = ox - s.half[0]
        half = HAND_HALF[1] if side_grasped(scene, name) else CORRIDOR_HALF_WIDTH
        if near_x - APPROACH - 0.06 - r <= xy[0] <= near_x and abs(xy[1] - oy) <= half + r + 0.01:
            yield name


#: How near a link of the blocked arm comes to a standing object to count as one that ran into it (metres).
BLOCKED_LINK_DISTANCE = 0.02


def note_blocked(scene: Scene, target: str, hand: Hand, q: np.ndarray, blockers: Sequence[str] = ()) -> None:
    """A motion of `hand` toward `target` (to grasp it, or to set something
    down on it, pour into it, ...) ran into a standing object at arm pose
    `q`: remember where the arm's links were (`Scene.keep_clear`), so that
    the object, set aside, goes somewhere else than in the arm's way again.
    The boxes are only true from this base pose; where each of `blockers`
    stood (`Scene.blocked_from`) is true from any."""
    held = {h.name for h in scene.held.values()}
    if target in scene.bodies:
        for b in blockers:
            if b in scene.bodies and b not in held and b != target:
                record = (target, _xy(scene.position(target)), _xy(scene.position(b)))
                if record not in scene.blocked_from.setdefault(b, []):
                    scene.blocked_from[b].append(record)
    robot, c = scene.robot, scene.client
    key = (scene.current_table().name, scene.base_shift(), hand, tuple(np.round(q, 2)))
    boxes = scene.keep_clear.setdefault(target, {})
    if key in boxes:
        return
    q0 = robot.q(hand)
    robot.set_q(hand, q)
    body = robot.arms[hand].body
    standing = set(scene.names) - {scene.bodies[h.name] for h in scene.held.values()}
    touching = sorted({pt[3] for other in standing
                       for pt in p.getClosestPoints(body, other, BLOCKED_LINK_DISTANCE, physicsClientId=c)})
    every = range(-1, p.getNumJoints(body, physicsClientId=c))
    boxes[key] = ([_link_box(body, link, c) for link in every],
                  [_link_box(body, link, c) for link in touching or every])
    robot.set_q(hand, q0)
    scene.follow_held()


def _xy(pos: tuple[float, float, float]) -> tuple[float, float]:
    return (round(pos[0], 3), round(pos[1], 3))


def _link_box(body: int, link: int, client: int) -> Box:
    lo, hi = p.getAABB(body, link, physicsClientId=client)
    return (lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])


def in_an_arms_way(scene: Scene, x: str, xy: tuple[float, float], *, touching_only: bool = False) -> bool:
    """Would `x`, standing at `xy`, be where an arm was blocked on its way to
    another object it still goes to (`note_blocked`), from this base pose?
    `touching_only`: where the links that ran into something were, not the
    whole arm (the whole arm's boxes can cover half the table)."""
    hx, hy, hz = scene.shapes[x].half
    lo, hi = (xy[0] - hx, xy[1] - hy, TABLE_TOP), (xy[0] + hx, xy[1] + hy, TABLE_TOP + 2 * hz)
    where = (scene.current_table().name, scene.base_shift())
    held = {h.name for h in scene.held.values()}
    for target, records in scene.keep_clear.items():
        if target == x or target in held or target not in scene.bodies:
            continue
        for key, boxes in records.items():
            if key[:2] != where:
                continue
            if any(all(lo[i] < b_hi[i] + 0.01 and b_lo[i] - 0.01 < hi[i] for i in range(3))
                   for b_lo, b_hi in boxes[touching_only]):
                return True
    return False

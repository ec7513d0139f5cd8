"""Where a held object goes down: a free spot on a table (a set-down, a
carry's end) or on a tray or plate, with room for the hand that puts it
there; the spots the geometric check ruled out stay ruled out
(`Scene.spot_vetoes`), and the one it chose is where the execution goes
(`Scene.spot_chosen`)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Collection

import numpy as np

from core.actions import GroundAction
from core.catalogue import category
from core.world import Hand
from robot.geometry import bottom, corridors_at, in_an_arms_way, in_corridor_of_any, top
from robot.grip import HOVER, carry_orn, hand_over, held_offset
from robot.kinematics import solve_ik
from robot.motion import get_collision_fn
from robot.scene import Scene
from robot.tables import TABLE_TOP


def surface_spot(scene: Scene, support: str, x: str) -> tuple[float, float]:
    """The free point of a tray or plate where `x` goes down (things already
    standing on it keep their place; none the arm failed at,
    `Scene.spot_vetoes`; the one the check accepted while free).  On one with room for another of `x`
    in front of it, the far side first, as far as the arms reach with ease
    (`SURFACE_FAR` ahead of the base), nearest the middle along it: what is
    set down next goes in front, and the hand never reaches over what is
    there.  Filled from the middle, the second of three left the third no
    arm pose (an outside tester's ketchup, pepper and salt).  On a smaller
    one (a plate for the bread), the free point nearest its centre.  Either
    way, out of the approach of anything off it where a point is."""
    sx, sy, _ = scene.position(support)
    h = scene.shapes[support].half
    r = math.hypot(*scene.shapes[x].half[:2])
    far_first = h[0] >= 2 * r
    t = scene.current_table()
    bx = scene.base_shift()[0]
    inset = max(0.03, min(scene.shapes[x].half[:2]) + 0.01)  # its narrow side wholly on it, or it tips off the edge
    # what stands on it already goes first: only the approaches of the others count
    stays = (x, support, *(n for n in scene.bodies if n != support and abs(bottom(scene, n) - top(scene, support)) < 0.01
                           and abs(scene.position(n)[0] - sx) <= h[0] and abs(scene.position(n)[1] - sy) <= h[1]))
    free: list[tuple[bool, bool, tuple[float, ...], tuple[float, float]]] = []
    for dx in np.linspace(-max(0.0, h[0] - inset), max(0.0, h[0] - inset), 5):
        for dy in np.linspace(-max(0.0, h[1] - inset), max(0.0, h[1] - inset), 7):
            xy = (sx + float(dx), sy + float(dy))
            if not scene.is_free(xy, r, (x, support)) or _vetoed(scene, x, xy):
                continue
            if far_first:
                ahead = t.to_local(*xy)[0] - bx - SURFACE_FAR
                key: tuple[float, ...] = (round(max(-ahead, 2 * ahead), 3), round(abs(float(dy)), 3))
            else:
                key = (round(math.hypot(dx, dy), 3),)
            free.append((not _hand_room(scene, xy, x, (support,)), in_corridor_of_any(scene, xy, r, stays), key, xy))
    # room for the hand first; else a free point without it (never one taken: the arm would run into it); then
    # out of the approach of whatever stands beyond it (a pepper set aside behind the tray, blocked by the ketchup
    # put on its far side, had the ketchup taken back off the tray to free it)
    if not free:
        return (sx, sy)
    best = min(free)
    chosen = _still_chosen(scene, x, on=(support,))
    if chosen is not None and abs(chosen[0] - sx) <= h[0] and abs(chosen[1] - sy) <= h[1] \
            and (not _hand_room(scene, chosen, x, (support,)), in_corridor_of_any(scene, chosen, r, stays)) <= best[:2]:
        return chosen  # the point the check accepted on it (`Scene.spot_chosen`), while it is free and as good
    return best[3]


#: How far ahead of the base a tray is filled first (metres): its far side,
#: within the arms' comfortable band (0.48-0.63 m).
SURFACE_FAR = 0.60


def _hand_room(scene: Scene, xy: tuple[float, float], x: str, ignore: tuple[str, ...] = ()) -> bool:
    """Room for the side-turned hand, which sticks out 11 cm to either side
    of what it holds and a little behind it."""
    for other, (ox, oy, _), shape in scene.standing((x, *ignore)):
        h = shape.half
        if _flat_on_table(scene, other):
            continue  # the hand passes over trays and plates
        if abs(ox - xy[0]) < h[0] + 0.07 and abs(oy - xy[1]) < h[1] + 0.12:
            return False
    return True


def _flat_on_table(scene: Scene, name: str) -> bool:
    """A tray or plate lying on the table, which the hand passes over."""
    return category(scene.attrs[name].category).flat and top(scene, name) < TABLE_TOP + 0.03


def _free(scene: Scene, xy: tuple[float, float], x: str, on: tuple[str, ...] = ()) -> bool:
    """Nothing but `x` (and what it would stand `on`) within its footprint at `xy`."""
    r = math.hypot(*scene.shapes[x].half[:2])
    return scene.is_free(xy, r, (x, *on))


#: The locates that put the held object down on a table spot of their own choosing.
SET_DOWNS = ("locate-back", "locate-table")


def set_down_spot(scene: Scene, action: GroundAction, rng: np.random.Generator) -> tuple[float, float] | None:
    """Where `locate-back` or `locate-table` puts the held object down on its
    table (None for the other locates, whose spot is their support's): its
    original place when free, else a free spot nearest it (or nearest the
    hand), never one the arm already failed at (`Scene.spot_vetoes`)."""
    name, args, hand = action.action, action.args, action.hand
    x = args[0]
    if name not in SET_DOWNS:
        return None
    chosen = _still_chosen(scene, x)
    if chosen is not None:
        return chosen
    if name == "locate-back":
        a = scene.attrs[x]
        if a.origin_xy is not None and _free(scene, a.origin_xy, x) and not _arm_failed_at(scene, x, a.origin_xy):
            return a.origin_xy
        return _table_spot(scene, x, a.origin_table, rng, a.origin_xy, hand=hand)
    held_pos = scene.position(x)
    return _table_spot(scene, x, args[2], rng, (held_pos[0], held_pos[1]), hand=hand)


def carry_spot(scene: Scene, action: GroundAction, rng: np.random.Generator) -> tuple[float, float]:
    """Where `move-to-table` carries the held object: the spot the geometric
    check accepted while it is still free, else above a free spot in easy
    reach on the hand's side, never one the arm already failed at."""
    x = action.args[0]
    chosen = _still_chosen(scene, x)
    if chosen is not None:
        return chosen
    return _table_spot(scene, x, action.args[2], rng, hand=action.hand)


def in_an_approach(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    """Would `x`, standing at `xy`, block the hand's approach to another object?"""
    return in_corridor_of_any(scene, xy, math.hypot(*scene.shapes[x].half[:2]), (x,))


def _still_chosen(scene: Scene, x: str, on: tuple[str, ...] = ()) -> tuple[float, float] | None:
    """The spot the geometric check accepted for `x`, while it is free (but for a tray it is `on`) and not vetoed."""
    chosen = scene.spot_chosen.get(x)
    return chosen if chosen is not None and _free(scene, chosen, x, on) and not _vetoed(scene, x, chosen) else None


#: The actions that take the held object to a table spot of their own choosing.
SPOT_ACTIONS = ("move-to-table", *SET_DOWNS)
#: The locates that put the held object down on a tray or plate, where their target is one.
SURFACE_SET_DOWNS = ("locate-at-place", "locate-on")
#: The actions that take it to a free point of a tray or plate (`surface_spot`), where their target is one.
SURFACE_ACTIONS = ("move-to-item", *SURFACE_SET_DOWNS)
#: Every action whose spot the check chooses (`Scene.spot_chosen`) and rules out where the arm fails.
CHOSEN_SPOT_ACTIONS = (*SPOT_ACTIONS, *SURFACE_ACTIONS)


def surface_spot_of(scene: Scene, action: GroundAction) -> tuple[float, float] | None:
    """The point of a tray or plate `action` carries its object to or sets
    it down at (None where its target is not one)."""
    if action.action not in SURFACE_ACTIONS or action.args[1] not in scene.bodies \
            or not _flat_on_table(scene, action.args[1]):
        return None
    return surface_spot(scene, action.args[1], action.args[0])


#: A spot this close to a vetoed one is vetoed too (what blocked the arm there blocks it nearby).
VETO_RADIUS = 0.08
#: An object this near where it stood when it blocked an arm's way still stands there.
STILL_THERE = 0.02


def usable(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    """Free for `x`, and not where an arm already failed with it: what every
    spot search returns unless it found none (its last resort is the
    table's middle)."""
    return _free(scene, xy, x) and not _arm_failed_at(scene, x, xy)


def _vetoed(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    return _arm_failed_at(scene, x, xy) or _blocked_there(scene, x, xy)


def _arm_failed_at(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    return any(math.dist(xy, v) < VETO_RADIUS for v in scene.spot_vetoes.get(x, ()))


def _blocked_there(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    """Did `x`, standing near `xy`, block an arm on its way to an object
    that still stands where it stood then (`Scene.blocked_from`)?  Set
    aside there, it blocks that arm again: a milk carton that slipped from
    the hand beside the cereal box had the box set aside three times beside
    it, each time where it had blocked the grasp, and the robot gave up."""
    records = scene.blocked_from.get(x)
    if not records:  # asked for every spot a set-down weighs: nothing to work out for most objects
        return False
    held = {h.name for h in scene.held.values()}
    return any(math.dist(xy, was) < VETO_RADIUS and target in scene.bodies and target not in held
               and math.dist(scene.position(target)[:2], at) < STILL_THERE for target, at, was in records)


def _table_spot(scene: Scene, x: str, table: str, rng: np.random.Generator,
                near: tuple[float, float] | None = None, hand: Hand | None = None) -> tuple[float, float]:
    """A free spot in easy reach that blocks nobody's approach, nearest
    `near` (else on the hand's side).  Deterministic: the feasibility check
    and the execution pick the same spot.

    The rules relax in turn (`_LEVELS`): room for the side-turned hand and
    out of the whole arm's way where a motion was blocked, then out of the
    way of the links that ran into something, then only out of every
    approach and from behind every tray, then only out of the approaches
    of the objects still to handle (`Scene.still_to_handle`) and from
    behind the trays among them.  At each, the spots in the arms'
    comfortable band come first, then spots sampled over the table's
    reachable part; in a planning copy
    the first the hand reaches over is taken (`_reaches`).  Where the hand
    reaches none, the first at the strictest rules, as if unreached, and
    the check's vetoes go on from there."""
    shape = scene.shapes[x]
    r = math.hypot(shape.half[0], shape.half[1])
    t = scene.tables[table]
    bx, by = scene.base_shift() if scene.current_table().name == table else (0.0, 0.0)
    if near is None:
        side = -0.3 if hand == "right" else 0.3
        near = t.to_world(bx + 0.5, by + side)
    band = sorted((t.to_world(float(lx) + bx, float(ly) + by)
                   for lx in np.arange(0.48, 0.63, 0.03)  # the arms' comfortable band, ahead of the base
                   for ly in np.arange(-0.48, 0.49, 0.03)), key=lambda xy: math.dist(xy, near))
    band = [xy for xy in band if t.contains_xy(*xy, margin=r) and scene.is_free(xy, r, (x,))
            and not _vetoed(scene, x, xy)]
    reaches = _reaches(scene, hand, x, table)
    first: tuple[float, float] | None = None
    coming = scene.still_to_handle
    for rule, every in _LEVELS:
        if coming is None and not every:
            continue
        among = None if every else coming
        rejected = _level_reject(scene, x, r, rule, among)
        budget = REACH_TRIES
        for xy in itertools.chain((xy for xy in band if not rejected(xy)), scene.free_spots(
                table, shape, rng, near=near, ignore=(x,), reject=_level_reject(scene, x, r, rule, among, vetoed=True))):
            first = first or xy
            if reaches is None:
                return xy
            if budget == 0:
                break
            budget -= 1
            if reaches(xy):
                return xy
    if first is not None:
        return first
    spot = _least_in_the_way(scene, x, table, rng, near)
    return spot if spot is not None else t.to_world(0.5, 0.0)


def _least_in_the_way(scene: Scene, x: str, table: str, rng: np.random.Generator,
                      near: tuple[float, float]) -> tuple[float, float] | None:
    """The last resort: a free spot nearest `near` among those in the way of
    the fewest objects still to handle, the sooner one weighing more than
    all after it (`Scene.still_to_handle`; the nearest free spot where not
    told).  The free spot nearest had set a bowl down in front of the
    ketchup it was lifted for, three times."""
    coming = scene.still_to_handle or ()
    r = math.hypot(*scene.shapes[x].half[:2])
    best: tuple[float, tuple[float, float]] | None = None
    for xy in scene.free_spots(table, scene.shapes[x], rng, near=near, ignore=(x,),
                               reject=lambda xy: _vetoed(scene, x, xy)):
        blocked = set(corridors_at(scene, xy, r, (x,), coming))
        cost = sum(0.5 ** i for i, name in enumerate(coming) if name in blocked)
        if best is None or cost < best[0]:
            best = (cost, xy)
        if cost == 0:
            break
    return best[1] if best is not None else None


def _level_reject(scene: Scene, x: str, r: float, rule: Callable[[Scene, str, tuple[float, float]], bool],
                  among: Collection[str] | None, *, vetoed: bool = False) -> Callable[[tuple[float, float]], bool]:
    """What rules a free spot out at one level: in the approach to an
    object or behind a tray (one of `among`, where given), the level's
    rule, or (`vetoed`, for a sampled spot) ruled out for `x`."""
    return lambda xy: (vetoed and _vetoed(scene, x, xy)) or in_corridor_of_any(scene, xy, r, (x,), among) or \
        _behind_a_tray(scene, x, xy, among) or rule(scene, x, xy)


def _strict(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    return not _hand_room(scene, xy, x) or in_an_arms_way(scene, x, xy)


def _behind_a_tray(scene: Scene, x: str, xy: tuple[float, float], among: Collection[str] | None = None) -> bool:
    """Would `x` at `xy` stand behind a tray or plate (one of `among`,
    where given), as the robot sees it (farther, and within its width)?
    The hand passes over the empty tray, but a set-aside pepper there was
    reached for again over the ketchup and salt set on it since: the rule
    holds at every level, as an object's approach does."""
    r = math.hypot(*scene.shapes[x].half[:2])
    for other, (ox, oy, _), shape in scene.standing((x,)):
        h = shape.half
        if among is not None and other not in among:
            continue
        if _flat_on_table(scene, other) and xy[0] - r > ox - h[0] and abs(xy[1] - oy) < h[1] + r:
            return True
    return False


def _touched(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    return in_an_arms_way(scene, x, xy, touching_only=True)


def _anywhere(scene: Scene, x: str, xy: tuple[float, float]) -> bool:
    return False


#: The rules a table spot keeps besides being free, strictest first, and
#: whether it keeps out of every object's approach (else out of those the
#: robot still goes to, `Scene.still_to_handle`: on a table of ten with no
#: spot out of every approach, the last resort, the free spot nearest, set
#: the bowl down in front of the soda it had been lifted for, three times).
_LEVELS: tuple[tuple[Callable[[Scene, str, tuple[float, float]], bool], bool], ...] = (
    (_strict, True), (_touched, True), (_anywhere, True), (_anywhere, False))

#: How many spots, at each level, the reach test tries.
REACH_TRIES = 6


def _reaches(scene: Scene, hand: Hand | None, x: str, table: str) -> Callable[[tuple[float, float]], bool] | None:
    """Does the hand holding `x` have an arm pose over a spot, as it carries
    `x` there, and one clear of everything with `x` set down on it?  A right
    hand offered only spots on the table's far left, vetoed one by one, set
    a drink aside in front of the object it was set aside for (random layout
    drinks 17); a left hand that could hover over the far edge but not set
    the pepper down there tried ten spots near it and stopped holding it
    (tray_of_three, the pepper dropped while carried aside).  Only in a
    planning copy, where setting the arm's joints moves nothing live (None
    elsewhere)."""
    held = scene.held.get(hand) if hand is not None else None
    if hand is None or held is None or held.name != x or not scene.planning:
        return None
    orn, offset = carry_orn(scene, hand), held_offset(scene, hand)
    collides = get_collision_fn(scene, hand, allow=(table,))

    def reaches(xy: tuple[float, float]) -> bool:
        return solve_ik(scene.robot, hand, hand_over(scene, x, xy, TABLE_TOP + HOVER, offset), orn,
                        seeds=2) is not None and \
            solve_ik(scene.robot, hand, hand_over(scene, x, xy, TABLE_TOP + SET_DOWN_HEIGHT, offset), orn,
                     seeds=2, collision_fn=collides) is not None
    return reaches


#: How far above its support (a table, a tray) a locate lets the held object go: its last straight move ends there.
SET_DOWN_HEIGHT = 0.004

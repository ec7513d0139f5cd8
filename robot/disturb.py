"""Faults applied to the live scene (and its planning copy): someone moves,
removes or adds an object, or what the robot holds slips from its hand.

The robot is not told: perception sees the change, a running execution
notices what it acts on is gone or no longer in its hand and fails with a
reason, and the executive re-checks and repairs.  The planning copy is only
changed under the planning worker's lock, so a plan in flight never sees
half a change.
"""

from __future__ import annotations

import math
from contextlib import AbstractContextManager
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from core.catalogue import category
from core.faults import Fault, FaultKind
from core.world import HANDS, WorldObject
from robot.geometry import bottom, supports_of, top
from robot.perception import Perception
from robot.scene import Scene
from robot.shapes import Shape, has_model, shape_of
from robot.tables import TABLE_HALF, TABLE_TOP, TABLE_X, Table, footprint_margin
from robot.user import SimulatedUser, UserRecognizer

FLOOR_GAP = 0.2  # metres beside the table's end where a dropped object lands on the floor
#: Where a fault sets an object down for the robot when no spot is given:
#: inside that band, clear of its corners (the arms are at their limits there).
SET_DOWN_X, SET_DOWN_Y = (0.47, 0.60), 0.42
TIPPED = 0.6  # radians from upright: an object lying on its side
UPRIGHT = 0.2  # radians from upright at most: a box or tray a dropped object can fall into or onto
FINGER_REACH = 0.06  # metres from a finger link's origin its geometry may reach
HAND_ROOM = 0.07  # metres of clear table around a spot chosen for an object (a hand fits)


@dataclass
class Disturber:
    live: Scene
    planning: Scene
    lock: AbstractContextManager[object]  # the planning worker's lock
    perception: Perception
    user: SimulatedUser
    recognizer: UserRecognizer
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    #: What the scenario itself put on the floor (not lost by the robot).
    floored: set[str] = field(default_factory=set)

    # -- checking ------------------------------------------------------------
    def check(self, fault: Fault) -> str | None:
        s = self.live
        if fault.kind is FaultKind.ADD:
            if fault.name in s.bodies:
                return f"'{fault.name}' is already in the world; expected a new name"
            if fault.category is None or not has_model(fault.category):
                return f"no model for category '{fault.category}'"
            shape = shape_of(fault.name, fault.category)
            table = s.tables[fault.table] if fault.table else s.current_table()
            return self._spot_problem(table, fault.to, shape) if fault.to is not None else None
        if fault.name not in s.bodies:
            return f"'{fault.name}' is not an object of the world"
        if fault.kind is FaultKind.MOVE:
            if fault.onto is not None:
                return self._onto_problem(fault.name, fault.onto)
            if fault.to is not None:
                return self._spot_problem(self._table(fault), fault.to, s.shapes[fault.name])
        return None

    def _spot_problem(self, table: Table, xy: tuple[float, float], shape: Shape) -> str | None:
        """A spot off its table.  One taken is not checked here: what stands
        there now may be gone by the time the fault fires (in the robot's
        hand, after a behaviour), and a fault that finds it taken then takes
        the nearest free spot and says so (`_free_near`)."""
        wx, wy = table.to_world(*xy)
        margin = footprint_margin(shape.half)
        if not table.contains_xy(wx, wy, margin=margin):
            return table.off_table(xy[0], xy[1], margin)
        return None

    def _onto_problem(self, name: str, onto: str) -> str | None:
        s = self.live
        if onto in s.tables:
            return None
        if onto == name or onto not in s.bodies:
            return f"'{onto}' is not a table or another object of the world"
        if not (category(s.attrs[onto].category).flat or s.shapes[onto].kind == "open box"):
            return f"'{onto}' cannot hold '{name}'; expected a table, a flat object or an open box"
        return None

    def _taken_by(self, table: Table, xy: tuple[float, float], shape: Shape, ignore: tuple[str, ...]) -> str | None:
        r = math.hypot(shape.half[0], shape.half[1])
        for other, pos, other_shape in self.live.standing(ignore):
            if self.live.table_at(pos[0], pos[1]) is table and \
                    math.dist(xy, pos[:2]) < r + math.hypot(other_shape.half[0], other_shape.half[1]):
                return other
        return None

    def _table(self, fault: Fault) -> Table:
        s = self.live
        if fault.table is not None:
            return s.tables[fault.table]
        x, y, _ = s.position(fault.name)
        return s.table_at(x, y) or s.current_table()

    # -- applying ------------------------------------------------------------
    def apply(self, fault: Fault) -> str:
        """Apply `fault` now; what happened, in words."""
        s = self.live
        if (fault.name in s.bodies) == (fault.kind is FaultKind.ADD):
            there = "already in the world" if fault.kind is FaultKind.ADD else "not in the world (any more)"
            return f"nothing happens: '{fault.name}' is {there}"
        if fault.kind is FaultKind.REMOVE:
            self._take_from_hands(fault.name)
            s.remove(fault.name)
            with self.lock:
                self.planning.remove(fault.name)
            self.perception.seen.pop(fault.name, None)
            self.recognizer.forget(fault.name)
            s.disturbances += 1
            return fault.describe()
        if fault.kind is FaultKind.DROP:
            hand = next((h for h, v in s.held.items() if v.name == fault.name), None)
            if hand is None:
                return f"nothing happens: '{fault.name}' is not in the robot's hands"
            self._take_from_hands(fault.name)
            landing = None if fault.floor else self._holder_below(fault.name)
            if landing is not None:  # turned as what it falls into or onto
                self._stand(fault.name, landing[0], landing[1])
                # the hand felt it go over what is below it: the robot knows it fell in there, where the
                # head camera may not see it (a toy that slipped into its box was "not in the world")
                s.let_go[fault.name] = s.position(fault.name)
            else:
                self._stand(fault.name, self._floor_spot(fault.name) if fault.floor else self._below_hand(fault.name))
            return fault.describe() + self._landed(fault.name)
        if fault.kind is FaultKind.ADD:
            assert fault.category is not None
            table = s.tables[fault.table] if fault.table else s.current_table()
            shape = shape_of(fault.name, fault.category)
            xy = self._free_near(table, fault.to, shape, ())
            if xy is None:
                return f"nothing happens: no free spot for '{fault.name}' on table '{table.name}'"
            obj = WorldObject(name=fault.name, category=fault.category, on=table.name)
            pos = (xy[0], xy[1], TABLE_TOP + shape.half[2] + 0.002)
            s.add(obj, pos, table.name)
            with self.lock:
                self.planning.add(obj, pos, table.name)
            self.recognizer.track(fault.name)
            s.disturbances += 1
            local = table.to_local(*xy)
            return f"{fault.name} ({fault.category}) appears at [{local[0]:.3f}, {local[1]:.3f}] on {table.name}" + \
                _elsewhere(local, fault.to)
        return self._move(fault)

    def _move(self, fault: Fault) -> str:
        s, name = self.live, fault.name
        if fault.onto is not None and fault.onto not in s.tables:
            problem = self._onto_problem(name, fault.onto)
            if problem is not None:
                return f"nothing happens: {problem}"
            self._take_from_hands(name)
            o = fault.onto
            px, py, pz = s.position(o)
            inner = s.shapes[o].kind == "open box"
            z = pz - s.shapes[o].half[2] + s.shapes[o].wall if inner else top(s, o)
            self._stand(name, (px, py, z + s.shapes[name].half[2] + 0.002))
            return fault.describe() + self._landed(name)
        table = s.tables[fault.onto] if fault.onto is not None else self._table(fault)
        xy = self._free_near(table, fault.to, s.shapes[name], (name,))
        if xy is None:
            return f"nothing happens: no free spot for '{name}' on table '{table.name}'"
        self._take_from_hands(name)
        self._stand(name, (xy[0], xy[1], TABLE_TOP + s.shapes[name].half[2] + 0.002))
        local = table.to_local(*xy)
        return f"{name} moved to [{local[0]:.3f}, {local[1]:.3f}] on {table.name}" + _elsewhere(local, fault.to)

    def _free_near(self, table: Table, to: tuple[float, float] | None, shape: Shape,
                   ignore: tuple[str, ...]) -> tuple[float, float] | None:
        """`to` when it is free, else the nearest free spot to it; with no
        `to`, a random spot where a person would set it down for the robot:
        within the arms' reach and with room for a hand all around."""
        if to is not None:
            wxy = table.to_world(*to)
            if self._taken_by(table, wxy, shape, ignore) is None:  # where the scenario says
                return wxy
            return self._nearest_free(table, wxy, shape, ignore)
        lo, hi = (SET_DOWN_X[0], -SET_DOWN_Y), (SET_DOWN_X[1], SET_DOWN_Y)
        candidates = np.array([table.to_world(float(lx), float(ly)) for lx, ly in self.rng.uniform(lo, hi, size=(400, 2))])
        return self._first_free(table, candidates, shape, ignore, HAND_ROOM)

    def _nearest_free(self, table: Table, wxy: tuple[float, float], shape: Shape,
                      ignore: tuple[str, ...]) -> tuple[float, float] | None:
        """The free spot on `table` nearest `wxy` (world frame), clear of the hands."""
        candidates = self.rng.uniform((wxy[0] - 0.3, wxy[1] - 0.3), (wxy[0] + 0.3, wxy[1] + 0.3), size=(600, 2))
        candidates = np.vstack([np.array([wxy]), candidates])
        candidates = candidates[np.argsort(np.linalg.norm(candidates - np.array(wxy), axis=1), kind="stable")]
        return self._first_free(table, candidates, shape, ignore, 0.0)

    def _first_free(self, table: Table, candidates: np.ndarray, shape: Shape, ignore: tuple[str, ...],
                    room: float) -> tuple[float, float] | None:
        r = math.hypot(shape.half[0], shape.half[1])
        margin = footprint_margin(shape.half)
        for x, y in candidates:
            wxy = (float(x), float(y))
            if table.contains_xy(*wxy, margin=margin) and self.live.is_free(wxy, r + room, ignore) \
                    and self._clear_of_arms(wxy, r):
                return wxy
        return None

    def _clear_of_arms(self, wxy: tuple[float, float], r: float) -> bool:
        """Nobody puts a thing under the robot's arm (physics would knock it
        over, and the arm's way back would sweep it off the table)."""
        return not self._arm_reaches(wxy, r + 0.12, TABLE_TOP + 0.3)

    def _arm_reaches(self, wxy: tuple[float, float], within: float, below: float) -> bool:
        """Some link of an arm is within `within` of `wxy` and lower than
        `below` (world z): an object landing there would be under the arm,
        or between the fingers (which drag it off with the arm's next
        motion)."""
        robot, c = self.live.robot, self.live.client
        for arm in robot.arms.values():
            for link in range(p.getNumJoints(arm.body, physicsClientId=c)):
                lx, ly, lz = p.getLinkState(arm.body, link, physicsClientId=c)[0]
                if lz < below and math.dist((lx, ly), wxy) < within:
                    return True
        return False

    def _take_from_hands(self, name: str) -> None:
        s = self.live
        for hand in HANDS:
            held = s.held.get(hand)
            if held is not None and held.name == name:
                s.detach(hand)
                s.restore_collisions(hand, name)
        self.user.forget(name)
        self.recognizer.forget_hold(name)

    def _below_hand(self, name: str) -> tuple[float, float, float]:
        """Upright on the table under where it was (the nearest free spot),
        or on the floor; `_holder_below` goes first."""
        s = self.live
        x, y, _ = s.position(name)
        table = s.table_at(x, y)
        if table is None:
            return self._floor_spot(name)
        spot = self._nearest_free(table, (x, y), s.shapes[name], (name,))  # never into the hand that let go
        if spot is None:
            return self._floor_spot(name)
        return (spot[0], spot[1], TABLE_TOP + s.shapes[name].half[2] + 0.002)

    def _holder_below(self, name: str) -> tuple[tuple[float, float, float], float] | None:
        """Where `name` lands, and its yaw (the holder's), in the open box
        (a toy box, a bowl, a toaster) or on the flat object (a tray, a
        plate) standing upright right below it, when it fits there beside
        what is in or on it already and not between the fingers (which
        would drag it off with the arm's next motion); None when there is
        none."""
        s = self.live
        x, y, _ = s.position(name)
        mine = s.shapes[name]
        r = math.hypot(mine.half[0], mine.half[1])
        for other, (ox, oy, oz), shape in s.standing((name,)):
            inner = shape.kind == "open box"
            if not (inner or category(s.attrs[other].category).flat) or s.tilt(other) > UPRIGHT:
                continue
            yaw = p.getEulerFromQuaternion(s.pose(other)[1])[2]
            c, n = math.cos(yaw), math.sin(yaw)
            lx, ly = c * (x - ox) + n * (y - oy), -n * (x - ox) + c * (y - oy)  # in the holder's frame
            if abs(lx) > shape.half[0] or abs(ly) > shape.half[1]:
                continue  # not over it
            if inner and mine.half[2] > shape.half[2]:
                continue  # taller than the box: it would not stand in it, it tips off beside
            wall = shape.wall if inner else 0.0
            room = (shape.half[0] - wall - mine.half[0], shape.half[1] - wall - mine.half[1])  # turned as the holder
            if min(room) < 0:
                continue  # does not fit: it falls beside
            below = (max(-room[0], min(room[0], lx)), max(-room[1], min(room[1], ly)))
            # right below, else the nearest spot in (on) it beside what is there already
            spots = sorted({below, *((i * room[0] / 2, j * room[1] / 2) for i in range(-2, 3) for j in range(-2, 3))},
                           key=lambda q: math.dist(q, below))
            ignore = (name, other, *supports_of(s, other))
            z = (oz - shape.half[2] + wall if inner else top(s, other)) + mine.half[2] + 0.002
            for qx, qy in spots:
                xy = (ox + c * qx - n * qy, oy + n * qx + c * qy)
                if s.is_free(xy, r - 0.015, ignore) and \
                        not self._arm_reaches(xy, r + FINGER_REACH, z + mine.half[2] + FINGER_REACH):
                    return (xy[0], xy[1], z), yaw
        return None

    def _floor_spot(self, name: str) -> tuple[float, float, float]:
        """Beside the end of the nearest table, on the floor."""
        s = self.live
        x, y, _ = s.position(name)
        table = s.table_at(x, y) or s.current_table()
        lx, ly = table.to_local(x, y)
        side = 1.0 if ly >= 0 else -1.0
        wx, wy = table.to_world(min(max(lx, TABLE_X - TABLE_HALF[0]), TABLE_X + TABLE_HALF[0]),
                                side * (TABLE_HALF[1] + FLOOR_GAP))
        self.floored.add(name)
        return (wx, wy, s.shapes[name].half[2] + 0.002)

    def _stand(self, name: str, pos: tuple[float, float, float], yaw: float = 0.0) -> None:
        self.live.set_pose(name, pos, p.getQuaternionFromEuler([0.0, 0.0, yaw]))
        self.live.disturbances += 1
        if pos[2] < TABLE_TOP - 0.1:
            self.floored.add(name)
        else:
            self.floored.discard(name)

    def _landed(self, name: str) -> str:
        s = self.live
        x, y, _ = s.position(name)
        if name in self.floored:
            return f" (it lies on the floor at [{x:.2f}, {y:.2f}])"
        box = s.inside_of(name)
        if box is not None:
            return f" (it is in {box})"
        table = s.table_at(x, y)
        under = sorted(supports_of(s, name)) or ([table.name] if table is not None else [])
        return f" (it stands on {', '.join(under)})" if under else ""

    # -- the nothing-lost checks ---------------------------------------------
    def lost(self) -> dict[str, list[str]]:
        """What fails the checks now: a hand not empty; something on the floor
        the scenario did not put there; an object the robot handled that
        stands on no surface (a table, on or in another object), or lies
        tipped over outside a box."""
        s = self.live
        floor = self.on_floor()
        held = sorted(v.name for v in s.held.values())
        standing = [n for n in sorted(s.handled) if n in s.bodies and n not in held and n not in floor]
        return {"held": held, "on floor": sorted(n for n in floor if n not in self.floored),
                "off a surface": [n for n in standing if s.tilt(n) <= TIPPED and not self._supported(n)],
                # what lies in a box (a thrown toy) may lie any way up
                "tipped over": [n for n in standing if s.tilt(n) > TIPPED and s.inside_of(n) is None],
                "put on the floor by the scenario": sorted(n for n in floor if n in self.floored)}

    def on_floor(self) -> list[str]:
        """Every object lying on the floor (well below the tables' top)."""
        return [n for n in self.live.bodies if self.live.position(n)[2] < TABLE_TOP - 0.1]

    def _supported(self, name: str) -> bool:
        s = self.live
        x, y, _ = s.position(name)
        if s.table_at(x, y) is not None and abs(bottom(s, name) - TABLE_TOP) < 0.02:
            return True
        return bool(supports_of(s, name)) or s.inside_of(name) is not None


def _elsewhere(local: tuple[float, float], to: tuple[float, float] | None) -> str:
    """What a fault's event adds when the spot it named was taken as it fired."""
    return f" (the nearest free spot to {list(to)})" if to is not None and math.dist(local, to) > 0.005 else ""

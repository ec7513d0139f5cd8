"""The PyBullet world built from a `World`: tables at places, objects by
category, the robot, and the symbolic attributes physics cannot show
(contents, watered, toasted, an appliance running).

Each `Scene` owns its own DIRECT client.  The executive keeps two: the live
one, stepped by execution, and a planning copy that feasibility checks and
motion planning use from a worker thread (`apply(live.snapshot())` copies the
live state into it), so planning never moves what the live world shows.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Set
from contextlib import contextmanager
from dataclasses import replace

import numpy as np
import pybullet as p

from core.catalogue import affordances_of
from core.world import HANDS, Hand, World, WorldObject
from robot.body import EE_LINK, Robot
from robot.errors import RobotError, SceneError
from robot.placing import check_overlaps, place_objects
from robot.scene_state import Attrs, Held, Snapshot
from robot.shapes import Shape, has_model, make_shape, shape_of
from robot.tables import TABLE_HALF, TABLE_SPACING, TABLE_TOP, TABLE_X, Table

DT = 1.0 / 240.0
#: How far a hand must be from what it let go of before the two collide again.
GHOST_CLEAR = 0.01
#: An axis-aligned box in the world: (lower corner, upper corner).
Box = tuple[tuple[float, float, float], tuple[float, float, float]]


class Scene:
    def __init__(self, world: World, source: str = "<world>", *, planning: bool = False, gui: bool = False) -> None:
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise RobotError("PyBullet could not open its GUI window (is there a display? one GUI per process)")
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self.client)
            p.resetDebugVisualizerCamera(1.8, 180.0, -35.0, [0.5, 0.0, 0.7], physicsClientId=self.client)
        self.source = source
        #: A planning copy: held objects follow the hand kinematically.
        self.planning = planning
        self.time = 0.0
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setTimeStep(DT, physicsClientId=self.client)
        self.tables: dict[str, Table] = {}
        self.bodies: dict[str, int] = {}
        self.names: dict[int, str] = {}
        self.shapes: dict[str, Shape] = {}
        self.attrs: dict[str, Attrs] = {}
        self.buttons: dict[str, int] = {}
        self.held: dict[Hand, Held] = {}
        self.user_hand: int | None = None
        #: Faults applied so far (a plan made before one may no longer fit).
        self.disturbances = 0
        #: Every object the robot has held (the nothing-lost checks).
        self.handled: set[str] = set()
        #: Set-down spots where the arm could not put an object down (its
        #: geometric check found the reach or the descent blocked), per
        #: object: the next choice skips them.  The live and the planning
        #: scene share one dict (`RobotController`).
        self.spot_vetoes: dict[str, list[tuple[float, float]]] = {}
        #: The set-down spot the geometric check last accepted per object
        #: (shared the same way): the execution puts it down there, not at a
        #: spot it would pick again from a scene a few millimetres different.
        self.spot_chosen: dict[str, tuple[float, float]] = {}
        #: The base pose (a shift from the table's stand pose) the geometric
        #: check last accepted per action (`robot.skills.base_key`), shared
        #: the same way: the execution drives there first.
        self.base_chosen: dict[str, tuple[float, float]] = {}
        #: The grasp variant (`robot.geometry.grasp_variants`) the check last accepted per object, shared the same way.
        self.grasp_chosen: dict[str, int] = {}
        #: Per object the arm still goes to: the boxes (world AABBs) of the arm's
        #: links where a motion to it ran into a standing object, keyed by the
        #: base pose, the hand and the arm's pose (`robot.geometry.note_blocked`),
        #: every link's and those of the links that ran into it: a set-aside
        #: keeps out of them.  Shared the same way; the grasp clears it.
        self.keep_clear: dict[str, dict[tuple[object, ...], tuple[list[Box], list[Box]]]] = {}
        #: Per object: where it stood when it blocked an arm on its way to
        #: another, with that one and where it stood (`note_blocked`): a
        #: set-aside does not put it back there while the other stays
        #: (`robot.spots`).  Shared the same way.
        self.blocked_from: dict[str, list[tuple[str, tuple[float, float], tuple[float, float]]]] = {}
        #: (hand, object) pairs that do not collide: what a hand holds, and
        #: what it let go of until the hand is clear of it (`step`).  A
        #: planning copy mirrors the live scene's pairs (`apply`): a hand
        #: that would pass through an object live must not be planned to,
        #: and one that would push it must not be planned through it.
        self.ghosts: set[tuple[Hand, str]] = set()
        #: Where the robot's hands let objects go since perception last
        #: asked (`Perception.known`): the robot knows where it put
        #: something down, in view or not, until it moves.
        self.let_go: dict[str, tuple[float, float, float]] = {}
        #: The objects the rest of the robot's sequence names, in its order,
        #: as of the check under way (`ArmFeasibility.expect`; None: not
        #: told).  Where no table spot is out of every object's approach, a
        #: set-aside may stand in front of an object the robot no longer
        #: goes to, or else of one it goes to later (`robot.spots`).
        self.still_to_handle: tuple[str, ...] | None = None
        self._positions: dict[str, tuple[float, float, float]] = {}
        try:
            self._build(world)
        except Exception:
            self.close()
            raise
        if planning:
            self._robot_contacts_only(self.world_bodies())

    # -- building ------------------------------------------------------------
    def _build(self, world: World) -> None:
        c = self.client
        floor = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self.floor = p.createMultiBody(0, floor, -1, [0, 0, 0], physicsClientId=c)
        for i, name in enumerate(world.tables):
            offset = (0.0, TABLE_SPACING * i)
            half = [TABLE_HALF[0], TABLE_HALF[1], TABLE_TOP / 2]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.75, 0.6, 0.45, 1], physicsClientId=c)
            body = p.createMultiBody(0, col, vis, [offset[0] + TABLE_X, offset[1], TABLE_TOP / 2], physicsClientId=c)
            self.tables[name] = Table(name, body, offset)
        start = self.tables[world.robot.at].offset
        self.robot = Robot.build(c, (start[0], start[1], 0.0))
        for i, obj in enumerate(world.objects):
            if not has_model(obj.category):
                raise SceneError(self.source, f"objects[{i}].category", f"no model for category '{obj.category}'")
            self.shapes[obj.name] = shape_of(obj.name, obj.category)
            self.attrs[obj.name] = Attrs(obj.category, list(obj.contains), obj.watered, obj.toasted,
                                         None, obj.origin or world.table_of(obj.name) or world.robot.at)
        place_objects(self, world)
        for obj in world.objects:
            if obj.running:
                self.attrs[obj.name].running_until = 3.0
            a = self.attrs[obj.name]
            if obj.hand is None:
                pos = self.position(obj.name)
                a.origin_xy = (pos[0], pos[1])

        check_overlaps(self, world)
        for _ in range(30):  # let things settle
            p.stepSimulation(physicsClientId=c)

    def world_bodies(self) -> list[int]:
        """The floor, the tables, the objects and the buttons: all but the robot."""
        return [self.floor, *(t.body for t in self.tables.values()), *self.bodies.values(), *self.buttons.values()]

    def _robot_contacts_only(self, bodies: list[int]) -> None:
        """A planning copy never steps, and its checks read only contacts with
        the robot (`getContactPoints(bodyA=an arm or the base)`; closest points
        ignore the filter): contacts between two of its other bodies were a
        fifth of each collision check's time for nothing."""
        world, done = self.world_bodies(), set[int]()
        for b in bodies:
            done.add(b)
            for other in world:
                if other not in done:  # each pair once
                    p.setCollisionFilterPair(b, other, -1, -1, 0, physicsClientId=self.client)

    def spawn(self, obj: WorldObject, shape: Shape, pos: tuple[float, float, float]) -> None:
        """The body of `obj` (and its button, for an appliance) at `pos`."""
        c = self.client
        dynamic = "graspable" in obj.affordances
        col, vis = make_shape(c, shape)
        body = p.createMultiBody(shape.mass if dynamic else 0.0, col, vis, list(pos), physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=0.9, spinningFriction=0.01, physicsClientId=c)
        self.bodies[obj.name], self.names[body] = body, obj.name
        if "appliance" in obj.affordances:  # every appliance has a button
            bcol = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.012, 0.012, 0.012], physicsClientId=c)
            bvis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.012, 0.012, 0.012], rgbaColor=[0.1, 0.1, 0.1, 1],
                                       physicsClientId=c)
            bpos = [pos[0] - shape.half[0] + 0.02, pos[1] + shape.half[1] * 0.6, pos[2] + shape.half[2] + 0.012]
            self.buttons[obj.name] = p.createMultiBody(0, bcol, bvis, bpos, physicsClientId=c)

    # -- state ---------------------------------------------------------------
    def affordances(self, name: str) -> frozenset[str]:
        """What object `name` can do or take, from its category's declaration."""
        a = self.attrs.get(name)
        return affordances_of(name, a.category) if a is not None else frozenset()

    def position(self, name: str) -> tuple[float, float, float]:
        """Cached until the next physics step or pose change: perception asks
        for the same positions many times per tick."""
        cached = self._positions.get(name)
        if cached is None:
            pos, _ = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.client)
            cached = self._positions[name] = (pos[0], pos[1], pos[2])
        return cached

    def pose(self, name: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
        pos, orn = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.client)
        return tuple(pos), tuple(orn)

    def set_pose(self, name: str, pos: tuple[float, ...] | np.ndarray, orn: tuple[float, ...] | np.ndarray) -> None:
        self._positions.pop(name, None)
        body = self.bodies[name]
        p.resetBasePositionAndOrientation(body, list(pos), list(orn), physicsClientId=self.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def tilt(self, name: str) -> float:
        """Angle between the object's up axis and the world's, in radians."""
        _, orn = self.pose(name)
        m = p.getMatrixFromQuaternion(orn)
        return math.acos(max(-1.0, min(1.0, m[8])))

    def table_at(self, x: float, y: float) -> Table | None:
        return next((t for t in self.tables.values() if t.contains_xy(x, y)), None)

    def current_table(self) -> Table:
        x, y, _ = self.robot.pose
        return min(self.tables.values(), key=lambda t: math.dist(t.offset, (x, y)))

    def base_shift(self) -> tuple[float, float]:
        """Where the base stands now, from its table's stand pose (x toward the table, y along it)."""
        x, y, _ = self.robot.pose
        t = self.current_table()
        return (round(x - t.offset[0], 3), round(y - t.offset[1], 3))

    def step(self, n: int = 1) -> None:
        self._unghost_clear()
        for _ in range(n):
            self._follow_held()
            p.stepSimulation(physicsClientId=self.client)
            self._positions.clear()
            self.time += DT
            for appliance, a in self.attrs.items():
                if a.running_until is not None and self.time >= a.running_until:
                    a.running_until = None
                    for name, other in self.attrs.items():
                        if name != appliance and self.inside_of(name) == appliance:
                            other.toasted = True

    def inside_of(self, name: str) -> str | None:
        """The open box `name` stands in, if any (read from the poses, in
        the box's own frame: a bowl set down turned is turned)."""
        x, y, z = self.position(name)
        for other in self.bodies:
            s = self.shapes[other]
            if other == name or s.kind != "open box":
                continue
            (ox, oy, oz), orn = self.pose(other)
            if not oz - s.half[2] - 0.01 < z < oz + s.half[2]:
                continue
            yaw = p.getEulerFromQuaternion(orn)[2]
            c, n = math.cos(yaw), math.sin(yaw)
            if abs(c * (x - ox) + n * (y - oy)) < s.half[0] and abs(-n * (x - ox) + c * (y - oy)) < s.half[1]:
                return other
        return None

    @contextmanager
    def saved(self) -> Iterator[None]:
        """Restore what `snapshot` holds on exit (a what-if in a planning
        scene, which is never stepped: poses and joints are its whole
        state).  PyBullet's `saveState` copies the whole world, 6 ms a time,
        several times per internal-simulator check."""
        snap = self.snapshot()
        try:
            yield
        finally:
            self._positions.clear()
            self.apply(snap)

    def snapshot(self) -> Snapshot:
        """What the scene shows now, cheap to take (about 50 us) and safe to
        hand to another thread."""
        return Snapshot(
            self.time, self.robot.pose, self.robot.torso_yaw,
            {h: self.robot.q(h) for h in HANDS}, dict(self.robot.finger_width),
            {n: self.pose(n) for n in self.bodies},
            {h: Held(v.name, v.rel_pos, v.rel_orn, None, v.grasp_orn) for h, v in self.held.items()},
            {n: replace(a, contains=list(a.contains)) for n, a in self.attrs.items()},
            frozenset(self.ghosts),
        )

    def apply(self, snap: Snapshot) -> None:
        """Make this (planning) scene show a snapshot of the live one."""
        self.robot.place(snap.base, snap.torso_yaw)
        for h in HANDS:
            self.robot.set_q(h, snap.q[h])
            self.robot.set_fingers(h, snap.fingers[h])
        for name, (pos, orn) in snap.poses.items():
            if name in self.bodies:  # an object taken away since the snapshot is gone here already
                self.set_pose(name, pos, orn)
        self.held = {h: v for h, v in snap.held.items() if v.name in self.bodies}
        self.set_ghosts(snap.ghosts)
        self.time = snap.time
        # an object added since the snapshot keeps the attributes it was added with
        self.attrs = {n: replace(snap.attrs[n], contains=list(snap.attrs[n].contains)) if n in snap.attrs
                      else self.attrs[n] for n in self.bodies}

    # -- grasping --------------------------------------------------------------
    def attach(self, hand: Hand, name: str, *, at_hand: bool = False) -> None:
        """Hold `name` in `hand`: a fixed constraint at the current relative pose."""
        ee_pos, ee_orn = self.robot.ee_pose(hand)
        if at_hand:  # held from the start: upright in the hand, as if it had been grasped standing
            self.set_pose(name, ee_pos, (0.0, 0.0, 0.0, 1.0))
        self._ghost(hand, name)
        self._grip(hand, name, tuple(ee_orn))
        if not self.planning:
            self.handled.add(name)

    def regrip(self, hand: Hand) -> None:
        """The grip as it is now: what slipped is held where it hangs (the
        plans that follow carry it there, not where it was grasped)."""
        held = self.held[hand]
        if held.constraint is not None:
            p.removeConstraint(held.constraint, physicsClientId=self.client)
        self._grip(hand, held.name, held.grasp_orn)

    def _grip(self, hand: Hand, name: str, grasp_orn: tuple[float, ...] | None) -> None:
        """`hand` holds `name` where it is now relative to the hand."""
        ee_pos, ee_orn = self.robot.ee_pose(hand)
        pos, orn = self.pose(name)
        inv_pos, inv_orn = p.invertTransform(list(ee_pos), list(ee_orn))
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, pos, orn)
        cid = None
        if not self.planning:
            cid = p.createConstraint(self.robot.arms[hand].body, EE_LINK, self.bodies[name], -1, p.JOINT_FIXED,
                                     [0, 0, 0], list(rel_pos), [0, 0, 0], list(rel_orn), physicsClientId=self.client)
            p.changeConstraint(cid, maxForce=500, physicsClientId=self.client)
        self.held[hand] = Held(name, tuple(rel_pos), tuple(rel_orn), cid, grasp_orn)

    def detach(self, hand: Hand) -> str | None:
        held = self.held.pop(hand, None)
        if held is None:
            return None
        if held.constraint is not None:
            p.removeConstraint(held.constraint, physicsClientId=self.client)
        if held.name in self.bodies:
            self.let_go[held.name] = self.position(held.name)
        # let go, or slipped: the next handling of it chooses its spots afresh (a ketchup that slipped on its
        # way to the tray went to the point chosen before, now in front of a pepper set aside since)
        self.spot_chosen.pop(held.name, None)
        self.spot_vetoes.pop(held.name, None)
        return held.name

    def set_ghosts(self, pairs: Set[tuple[Hand, str]]) -> None:
        """Exactly `pairs` pass through each other (a planning copy takes the live scene's)."""
        for hand, name in self.ghosts - pairs:
            self.restore_collisions(hand, name)
        for hand, name in pairs - self.ghosts:
            self._ghost(hand, name)

    def _ghost(self, hand: Hand, name: str) -> None:
        """`hand` passes through `name` (it holds it, or is letting go of it)."""
        self._collide(hand, name, False)

    def restore_collisions(self, hand: Hand, name: str) -> None:
        self._collide(hand, name, True)

    def _collide(self, hand: Hand, name: str, on: bool) -> None:
        if name not in self.bodies:
            self.ghosts.discard((hand, name))
            return
        for link in range(-1, 12):
            p.setCollisionFilterPair(self.robot.arms[hand].body, self.bodies[name], link, -1, int(on),
                                     physicsClientId=self.client)
        if on:
            self.ghosts.discard((hand, name))
        else:
            self.ghosts.add((hand, name))

    def _unghost_clear(self) -> None:
        """Live: a hand collides again with what it let go of once it is
        GHOST_CLEAR away (restored at once it would kick the object from
        between the opening fingers)."""
        if self.planning:
            return
        for hand, name in list(self.ghosts):
            if (held := self.held.get(hand)) is not None and held.name == name:
                continue
            if name not in self.bodies or not p.getClosestPoints(self.robot.arms[hand].body, self.bodies[name],
                                                                 GHOST_CLEAR, physicsClientId=self.client):
                self.restore_collisions(hand, name)

    def held_pose(self, hand: Hand) -> tuple[tuple[float, ...], tuple[float, ...]]:
        held = self.held[hand]
        ee_pos, ee_orn = self.robot.ee_pose(hand)
        pos, orn = p.multiplyTransforms(list(ee_pos), list(ee_orn), list(held.rel_pos), list(held.rel_orn))
        return tuple(pos), tuple(orn)

    def _follow_held(self) -> None:
        """Planning scenes have no constraints: carry held objects kinematically."""
        for hand, held in self.held.items():
            if held.constraint is None:
                pos, orn = self.held_pose(hand)
                self.set_pose(held.name, pos, orn)

    def follow_held(self) -> None:
        self._follow_held()

    # -- surfaces --------------------------------------------------------------
    def free_spot(self, support: str, shape: Shape, rng: np.random.Generator, *,
                  near: tuple[float, float] | None = None, ignore: tuple[str, ...] = (),
                  tries: int = 300, reject: Callable[[tuple[float, float]], bool] | None = None,
                  ) -> tuple[float, float] | None:
        """A free (x, y) on a table or on top of a flat object: sampled,
        checked against every other object's footprint, nearest `near` first
        (`reject`: spots ruled out besides)."""
        return next(self.free_spots(support, shape, rng, near=near, ignore=ignore, tries=tries, reject=reject), None)

    def free_spots(self, support: str, shape: Shape, rng: np.random.Generator, *,
                   near: tuple[float, float] | None = None, ignore: tuple[str, ...] = (),
                   tries: int = 300, reject: Callable[[tuple[float, float]], bool] | None = None,
                   ) -> Iterator[tuple[float, float]]:
        """Every spot `free_spot` would consider, in its order."""
        r = math.hypot(shape.half[0], shape.half[1])
        if support in self.tables:
            t = self.tables[support]
            lo = (t.offset[0] + TABLE_X - TABLE_HALF[0] + r + 0.02, t.offset[1] - TABLE_HALF[1] + r + 0.02)
            hi = (t.offset[0] + TABLE_X + 0.05, t.offset[1] + TABLE_HALF[1] - r - 0.02)  # within the arms' reach
        else:
            sx, sy, _ = self.position(support)
            if self.is_free((sx, sy), r, (*ignore, support)):
                yield (sx, sy)
            return
        candidates = rng.uniform(lo, hi, size=(tries, 2))
        if near is not None:
            candidates = candidates[np.argsort(np.linalg.norm(candidates - np.array(near), axis=1))]
        for x, y in candidates:
            xy = (float(x), float(y))
            if self.is_free(xy, r, ignore) and (reject is None or not reject(xy)):
                yield xy

    def standing(self, ignore: tuple[str, ...] = ()) -> Iterator[tuple[str, tuple[float, float, float], Shape]]:
        """Every object not in a hand (and not ignored), with its position and shape."""
        held = {h.name for h in self.held.values()}
        for name in self.bodies:
            if name not in ignore and name not in held:
                yield name, self.position(name), self.shapes[name]

    def is_free(self, xy: tuple[float, float], r: float, ignore: tuple[str, ...]) -> bool:
        """No footprint within `r` (plus 1.5 cm) of `xy`.  A footprint is
        the object's rectangle as it stands turned, not the circle around
        it: a tray's circle would cover half the table."""
        for name, pos, s in self.standing(ignore):
            dx, dy = abs(xy[0] - pos[0]), abs(xy[1] - pos[1])
            if dx >= r + 0.015 + s.half[0] + s.half[1] or dy >= r + 0.015 + s.half[0] + s.half[1]:
                continue  # far off whichever way it is turned
            yaw = p.getEulerFromQuaternion(self.pose(name)[1])[2]
            c, n = abs(math.cos(yaw)), abs(math.sin(yaw))
            hx, hy = c * s.half[0] + n * s.half[1], n * s.half[0] + c * s.half[1]
            if math.hypot(max(dx - hx, 0.0), max(dy - hy, 0.0)) < r + 0.015:
                return False
        return True

    def add(self, obj: WorldObject, pos: tuple[float, float, float], origin_table: str) -> None:
        """A new object at `pos` (world frame), standing upright."""
        if not has_model(obj.category):
            raise SceneError(self.source, "category", f"no model for category '{obj.category}'")
        shape = self.shapes[obj.name] = shape_of(obj.name, obj.category)
        self.attrs[obj.name] = Attrs(obj.category, origin_table=origin_table, origin_xy=(pos[0], pos[1]))
        self.spawn(obj, shape, pos)
        if self.planning:
            self._robot_contacts_only([self.bodies[obj.name], *([self.buttons[obj.name]] if obj.name in self.buttons else [])])

    def remove(self, name: str) -> None:
        self._positions.pop(name, None)
        self.ghosts = {(h, n) for h, n in self.ghosts if n != name}
        body = self.bodies.pop(name)
        self.names.pop(body, None)
        self.shapes.pop(name, None)
        self.attrs.pop(name, None)
        button = self.buttons.pop(name, None)
        p.removeBody(body, physicsClientId=self.client)
        if button is not None:
            p.removeBody(button, physicsClientId=self.client)

    def close(self) -> None:
        if self.client >= 0 and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = -1


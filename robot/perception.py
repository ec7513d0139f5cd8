"""Perception: the world state read back from the simulator.

Objects are perceived through the head camera's segmentation mask
(PyBullet's TinyRenderer, headless): an object counts when some pixel of it
is visible from the current gaze, or when it was seen before and has not
moved since.  Relations (on, in, held, set down, carried near) come from the
poses; contents and the like from the scene's attributes.  The user's hand
is never an object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from core.world import HANDS, Obstruction, RobotState, World, WorldObject
from robot.geometry import bottom, corridor_blockers, supports_of, top
from robot.scene import Scene
from robot.tables import TABLE_TOP

CAMERA_SIZE = (160, 120)
CAMERA_FOV = 80.0
MOVED = 0.02  # metres: a seen object that moved more is seen again before it counts
MEMO_OBJECTS = 4096  # objects kept as read (`Perception._objects`) before the memo starts afresh
NEAR = 0.16


@dataclass
class Perception:
    scene: Scene
    #: Where each object was when last seen.
    seen: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    renders: int = 0
    #: The last world read and the state it was read from: the executive asks
    #: every tick, and between two ticks where nothing moved the answer is
    #: the same (a read costs about 1 ms: relations, corridors, validation).
    _memo: tuple[tuple[object, ...], World] | None = None
    #: Each object as last read, by everything it was read from: between two
    #: reads most objects read the same, and a model validated once is
    #: reused (`read_world`; the models are frozen).
    _objects: dict[tuple[object, ...], WorldObject] = field(default_factory=dict)
    reads: int = 0
    #: What the camera saw at its last render and the scene it rendered
    #: (`_drawn`): a look at a scene drawn the same renders nothing new.
    _last_look: tuple[tuple[object, ...], frozenset[str]] | None = None

    def look(self) -> set[str]:
        """Render the head camera's mask; returns the objects visible now."""
        self._note_let_go()  # before what the camera shows now, which is newer
        drawn = _drawn(self.scene)
        if self._last_look is not None and self._last_look[0] == drawn:
            visible = set(self._last_look[1])
        else:
            mask = head_mask(self.scene)
            self.renders += 1
            ids = set(np.unique(mask).tolist())
            visible = {name for body, name in self.scene.names.items() if body in ids}
            self._last_look = (drawn, frozenset(visible))
        for name in visible:
            self.seen[name] = self.scene.position(name)
        return visible

    def _note_let_go(self) -> None:
        for name, pos in self.scene.let_go.items():
            self.seen[name] = pos
        self.scene.let_go.clear()

    def look_around(self) -> None:
        """Look at every table once (the start of a run, and after a failure
        nothing explains), with the empty arms drawn back for the moment so
        that they hide nothing (an object someone took from under the hand),
        and, when the base stands moved along or toward the table, from its
        stand pose at the nearest table too: from close by, the arms at
        rest hide that table's near corners.  Like the arms, the base is
        back where it was after: a look takes no sim time."""
        robot = self.scene.robot
        empty = [h for h in HANDS if h not in self.scene.held]
        saved = {h: robot.q(h) for h in empty}
        pose, here = robot.pose, self.scene.current_table()
        stand = here.to_world(0.0, 0.0)
        looks = [(pose, list(self.scene.tables.values()))]
        if math.dist(stand, pose[:2]) >= 1e-3:
            looks.append(((stand[0], stand[1], pose[2]), [here]))
        for h in empty:
            robot.set_q(h, robot.arms[h].rest)
        try:
            for at, tables in looks:
                robot.place(at)
                for table in tables:
                    for lx in (0.45, 0.7):
                        for ly in (-0.4, 0.0, 0.4):
                            robot.look_at((*table.to_world(lx, ly), TABLE_TOP))
                            self.look()
        finally:
            robot.place(pose)
            for h, q in saved.items():
                robot.set_q(h, q)
            robot.look_at(None)

    def known(self) -> list[str]:
        """What is held, and what was seen (or let go by the robot's hand:
        a set-down spot that the arm at rest hides from the head camera)
        and has not moved since."""
        self._note_let_go()
        held = {h.name for h in self.scene.held.values()}
        out = []
        for name in self.scene.bodies:
            if name in held:
                out.append(name)
                continue
            last = self.seen.get(name)
            if last is not None and math.dist(last, self.scene.position(name)) <= MOVED:
                out.append(name)
        return out

    def world(self, *, everything: bool = False) -> World:
        """The perceived world state (`everything`: as if all were in view)."""
        names = list(self.scene.bodies) if everything else self.known()
        key = _state(self.scene, names)
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        self.reads += 1
        world = read_world(self.scene, names, self._objects)
        self._memo = (key, world)
        return world


#: Positions closer than this read as the same state: objects at rest on a
#: table jitter by under a micrometre every physics step (Bullet never puts
#: them to sleep here), and every relation `read_world` derives has a
#: threshold of millimetres.
STILL = 1e-5


def _state(scene: Scene, names: list[str]) -> tuple[object, ...]:
    """Everything `read_world` reads: the poses of all bodies (to `STILL`),
    what is held, the base, and the objects' attributes."""
    return (tuple(names), tuple((h, v.name) for h, v in scene.held.items()), scene.robot.pose,
            tuple(tuple(round(c / STILL) for c in scene.position(n)) for n in scene.bodies),
            tuple((a.category, tuple(a.contains), a.watered, a.toasted, a.running_until is not None, a.origin_table)
                  for a in scene.attrs.values()), tuple(scene.bodies))


def read_world(scene: Scene, names: list[str], memo: dict[tuple[object, ...], WorldObject] | None = None) -> World:
    """The symbolic state of `names` as the poses show it (`memo`: objects
    read before, by what they were read from, reused where they read the same)."""
    held_by = {v.name: h for h, v in scene.held.items()}
    objects = []
    here = scene.current_table().name
    kept = set(names)
    places: dict[str, dict[str, object]] = {}
    for name in names:
        x, y, _ = scene.position(name)
        hand = held_by.get(name)
        place: dict[str, object] = {}
        if hand is not None:
            place["hand"] = hand
            place["set_down"] = _resting(scene, name, kept)
            place["near"] = tuple(_near(scene, name, kept, here))
        else:
            inside = scene.inside_of(name)
            under = _under(scene, name, kept)
            if inside is not None and inside in kept:
                place["in"] = inside
            elif under is not None:
                place["on"] = under
            else:
                place["on"] = _table_under(scene, x, y)
        places[name] = place
    _cut_loops(scene, places)
    for name in names:
        a = scene.attrs[name]
        x, y, z = scene.position(name)
        hand = held_by.get(name)
        place = places[name]
        table = scene.table_at(x, y)
        local = table.to_local(x, y) if table is not None else (x, y)
        fields = dict(
            name=name, category=a.category, position=(round(local[0], 3), round(local[1], 3), round(z, 3)),
            origin=a.origin_table, watered=a.watered, toasted=a.toasted,
            # what was poured from an object since taken away is no longer named
            contains=tuple(c for c in a.contains if c in scene.bodies or c in scene.tables),
            running=a.running_until is not None,
            reachable_by=HANDS if hand is not None or _on_table_top(scene, name) else (),
            **place,
        )
        if memo is None:
            objects.append(WorldObject(**fields))
            continue
        key = tuple(sorted(fields.items()))
        obj = memo.get(key)
        if obj is None:
            if len(memo) > MEMO_OBJECTS:
                memo.clear()
            obj = memo[key] = WorldObject(**fields)
        objects.append(obj)
    obstructions = []
    for name in names:
        if name in held_by or "graspable" not in scene.affordances(name):
            continue
        for blocker in corridor_blockers(scene, name):
            if blocker in kept and blocker not in held_by and _same_table(scene, blocker, name):
                obstructions.append(Obstruction(blocker=blocker, target=name))
    return World(tables=tuple(scene.tables), robot=RobotState(at=here), objects=tuple(objects),
                 obstructions=tuple(obstructions))


def _cut_loops(scene: Scene, places: dict[str, dict[str, object]]) -> None:
    """Where the poses say two objects each stand on or in the other (a tray
    tipped against the bowl set down at its edge), the lower one stands on its
    table: a world whose on/in chain loops is no world, and perception must
    always give one."""
    def support(n: str) -> str | None:
        s = places[n].get("on", places[n].get("in"))
        return s if isinstance(s, str) and s in places else None

    for start in list(places):
        seen: list[str] = []
        n: str | None = start
        while n is not None and n not in seen:
            seen.append(n)
            n = support(n)
        if n is None:
            continue
        loop = seen[seen.index(n):]
        low = min(loop, key=lambda o: bottom(scene, o))
        places[low] = {"on": _table_under(scene, *scene.position(low)[:2])}


def _table_under(scene: Scene, x: float, y: float) -> str:
    """The table at (x, y), else the nearest one."""
    table = scene.table_at(x, y)
    return table.name if table is not None else _nearest_table(scene, x, y)


def _same_table(scene: Scene, a: str, b: str) -> bool:
    ta, tb = scene.table_at(*scene.position(a)[:2]), scene.table_at(*scene.position(b)[:2])
    return ta is not None and ta == tb


def _on_table_top(scene: Scene, name: str) -> bool:
    x, y, _ = scene.position(name)
    return scene.table_at(x, y) is not None and bottom(scene, name) > TABLE_TOP - 0.05


def _nearest_table(scene: Scene, x: float, y: float) -> str:
    return min(scene.tables.values(), key=lambda t: math.dist(t.to_world(0.7, 0.0), (x, y))).name


def _under(scene: Scene, name: str, kept: set[str]) -> str | None:
    """The object `name` rests on (a tray, a plate), if any."""
    b = bottom(scene, name)
    for other in supports_of(scene, name):
        if other in kept and scene.shapes[other].kind != "open box" and abs(top(scene, other) - b) < 0.02:
            return other
    return None


def _resting(scene: Scene, name: str, kept: set[str]) -> bool:
    """Held, but standing on a surface (located, not yet released)."""
    return bool(_stands_on(scene, name, kept))


def _stands_on(scene: Scene, name: str, kept: set[str]) -> list[str]:
    """What `name` stands on: the objects under it, else its table (empty
    when it is in the air)."""
    b = bottom(scene, name)
    under = [o for o in supports_of(scene, name) if o in kept and abs(top(scene, o) - b) < 0.015]
    if under:
        return under
    table = scene.table_at(*scene.position(name)[:2])
    return [table.name] if table is not None and abs(b - TABLE_TOP) < 0.015 else []


def _near(scene: Scene, name: str, kept: set[str], here: str) -> list[str]:
    """What the held `name` has been carried next to or over; set down,
    what it stands on (a held bread just lifted onto the toaster's top is
    not located on the plate)."""
    x, y, z = scene.position(name)
    standing = _stands_on(scene, name, kept)
    if standing:
        return standing
    out = []
    for o in kept:
        if o == name:
            continue
        ox, oy, _ = scene.position(o)
        h = scene.shapes[o].half
        # over it or beside it: within NEAR of its footprint, not below its top
        if abs(ox - x) < h[0] + NEAR / 2 and abs(oy - y) < h[1] + NEAR / 2 and z > top(scene, o) - 0.05:
            out.append(o)
    table = scene.table_at(x, y)
    if table is not None and bottom(scene, name) > TABLE_TOP + 0.01:
        out.append(table.name)
    return out


def view_matrices(scene: Scene) -> tuple[list[float], list[float]]:
    robot = scene.robot
    eye = np.array(robot.head_position())
    forward, up = robot.camera_axes()
    view = p.computeViewMatrix(list(eye), list(eye + forward), list(up), physicsClientId=scene.client)
    w, h = CAMERA_SIZE
    proj = p.computeProjectionMatrixFOV(CAMERA_FOV, w / h, 0.05, 6.0, physicsClientId=scene.client)
    return list(view), list(proj)


def _drawn(scene: Scene) -> tuple[object, ...]:
    """Everything a render of the head camera depends on: the camera, and
    every body's pose and joints (to `STILL`, far below a pixel of the
    160 by 120 mask).
    A render costs about 50 ms; a look every few seconds at a scene where
    nothing moved (the robot waits, or watches the user) drew it again."""
    c = scene.client
    view, _ = view_matrices(scene)
    out: list[object] = [tuple(round(v / STILL) for v in view)]
    for i in range(p.getNumBodies(physicsClientId=c)):
        body = p.getBodyUniqueId(i, physicsClientId=c)
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
        out.append((body, *(round(v / STILL) for v in (*pos, *orn))))
        joints = p.getNumJoints(body, physicsClientId=c)
        if joints:
            out.append(tuple(round(s[0] / STILL) for s in p.getJointStates(body, range(joints), physicsClientId=c)))
    return tuple(out)


def head_mask(scene: Scene) -> np.ndarray:
    view, proj = view_matrices(scene)
    w, h = CAMERA_SIZE
    _, _, _, _, seg = p.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=scene.client)
    mask: np.ndarray = np.asarray(seg).reshape(h, w) & ((1 << 24) - 1)
    return mask


def in_view(scene: Scene, point: tuple[float, float, float]) -> bool:
    """Is `point` inside the head camera's field of view?"""
    view, proj = view_matrices(scene)
    v = np.array(view).reshape(4, 4).T
    pr = np.array(proj).reshape(4, 4).T
    clip = pr @ v @ np.array([*point, 1.0])
    if clip[3] <= 0:
        return False
    ndc = clip[:3] / clip[3]
    return bool(np.all(np.abs(ndc[:2]) <= 1.0))

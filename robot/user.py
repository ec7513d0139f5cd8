"""The simulated user and the robot's recognition of what the user does.

`SimulatedUser` is a kinematic hand that performs a script of user
behaviours on real objects of the scene (grasp, move, pour, locate,
release, ...).  `UserRecognizer` never reads that script: it watches the
hand's and the objects' poses tick by tick and reports behaviours when the
motion shows them (an object lifts next to the hand: grasp; a held object
hovers next to another: move; tilts over it: pour; comes to rest: locate;
the hand leaves it: release).  Tests compare the two.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from core.catalogue import category
from core.language import Behaviour, applying_verb
from robot.geometry import bottom, top
from robot.scene import Scene
from robot.tables import TABLE_HALF, TABLE_TOP, TABLE_X

HAND_SPEED = 0.6  # m/s
LIFT = 0.08
MOVE_AWAY = 0.15  # metres at least between where a `move table` takes an object and where it stood


@dataclass
class _Waypoint:
    pos: np.ndarray
    tilt: float = 0.0
    dwell: float = 0.0  # seconds to stay once there
    grab: str | None = None
    drop: bool = False
    effect: tuple[str, str, str] | None = None


class SimulatedUser:
    """A user's hand at the far side of the robot's table."""

    def __init__(self, scene: Scene, table: str | None = None) -> None:
        self.scene = scene
        self.table = scene.tables[table] if table else scene.current_table()
        c = scene.client
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=0.04, rgbaColor=[0.95, 0.75, 0.6, 1], physicsClientId=c)
        self.rest = np.array([*self.table.to_world(TABLE_X + TABLE_HALF[0] + 0.45, 0.0), 1.1])
        self.body = p.createMultiBody(0, -1, vis, list(self.rest), physicsClientId=c)
        scene.user_hand = self.body
        self.pos = self.rest.copy()
        self.holding: str | None = None
        self.hold_offset = np.zeros(3)
        self.tilt = 0.0
        self.plan: deque[_Waypoint] = deque()
        self.script: deque[Behaviour] = deque()
        self.done: list[Behaviour] = []
        self._dwell = 0.0
        self._origin: dict[str, np.ndarray] = {}
        #: Where a `move table` hovers, so that `locate table` sets it there.
        self.spots: dict[str, tuple[float, float]] = {}

    # -- the script ------------------------------------------------------------
    def perform(self, behaviours: list[Behaviour]) -> None:
        self.script.extend(behaviours)

    @property
    def busy(self) -> bool:
        return bool(self.plan or self.script)

    def update(self, dt: float) -> None:
        """Move the hand (and what it holds) one control step."""
        while not self.plan and self.script:
            if self.script[0].verb == "grasp" and self._robot_holds(self.script[0].subject):
                break  # a person does not take a thing out of the robot's hand: they wait for it
            b = self.script.popleft()
            if all(n in self.scene.bodies or n in self.scene.tables or n == "table" for n in b.names):
                self.plan.extend(self._waypoints(b))
                self.done.append(b)  # a behaviour on something taken away is skipped
        if self.plan:
            wp = self.plan[0]
            delta = wp.pos - self.pos
            d = float(np.linalg.norm(delta))
            step = HAND_SPEED * dt
            self.pos = wp.pos.copy() if d <= step else self.pos + delta * (step / d)
            dtilt = wp.tilt - self.tilt
            self.tilt += float(np.clip(dtilt, -2.5 * dt, 2.5 * dt))
            if d <= step and abs(dtilt) < 1e-6:
                if wp.grab is not None and self._robot_holds(wp.grab):
                    # the robot took it first: draw back and wait until it is set down
                    self.script.appendleft(self.done.pop())
                    self.plan.clear()
                    self.plan.append(_Waypoint(self.rest.copy()))
                else:
                    self._arrived(wp, dt)
        p.resetBasePositionAndOrientation(self.body, list(self.pos), [0, 0, 0, 1], physicsClientId=self.scene.client)
        if self.holding is not None:
            orn = p.getQuaternionFromEuler([self.tilt, 0, 0])
            self.scene.set_pose(self.holding, self.pos + self.hold_offset, orn)

    def _arrived(self, wp: _Waypoint, dt: float) -> None:
        """At `wp`: grab, drop or apply there, then dwell."""
        if wp.grab is not None and wp.grab in self.scene.bodies:
            self._grab(wp.grab)
            wp.grab = None
        if wp.drop:
            self._drop()
            wp.drop = False
        if wp.effect is not None and wp.effect[2] in self.scene.attrs:
            kind, x, y = wp.effect
            if x not in self.scene.attrs[y].contains:
                self.scene.attrs[y].contains.append(x)
            if kind == "water":
                self.scene.attrs[y].watered = True
            wp.effect = None
        self._dwell += dt
        if self._dwell >= wp.dwell:
            self.plan.popleft()
            self._dwell = 0.0

    def _robot_holds(self, name: str) -> bool:
        return any(h.name == name for h in self.scene.held.values())

    def forget(self, name: str) -> None:
        """Someone else took `name`: the hand lets go of it (it goes on with its script)."""
        if self.holding == name:
            self._drop()

    def _grab(self, name: str) -> None:
        self._ghost(name, True)
        self.holding = name
        self._origin[name] = np.asarray(self.scene.position(name))
        self.hold_offset = np.asarray(self.scene.position(name)) - self.pos

    def _drop(self) -> None:
        if self.holding is not None:
            self._ghost(self.holding, False)
        self.holding = None
        self.tilt = 0.0

    def _ghost(self, name: str, on: bool) -> None:
        """What the user carries passes through the robot and the other
        objects (a real user steers around a paused arm and what it holds;
        the kinematic hand would shove them instead); it still lands on the
        table."""
        s = self.scene
        body = s.bodies.get(name)
        if body is None:
            return
        for arm in s.robot.arms.values():
            for link in range(-1, 12):
                p.setCollisionFilterPair(arm.body, body, link, -1, 0 if on else 1, physicsClientId=s.client)
        for other, other_body in s.bodies.items():
            if other != name and not category(s.attrs[other].category).flat:
                p.setCollisionFilterPair(other_body, body, -1, -1, 0 if on else 1, physicsClientId=s.client)

    def _waypoints(self, b: Behaviour) -> list[_Waypoint]:
        s = self.scene
        x = b.subject
        if b.verb == "grasp":
            ox, oy, oz = s.position(x)
            side = np.array([ox + s.shapes[x].half[0] + 0.04, oy, oz])
            return [_Waypoint(side + np.array([0.15, 0, 0.1])), _Waypoint(side, grab=x, dwell=0.2),
                    _Waypoint(side + np.array([0, 0, LIFT]), dwell=0.2)]
        held = self.hold_offset
        lifted = self._transit
        if b.verb == "move":
            target = self._hover(x, b.object)
            return [*lifted(target - held), _Waypoint(target - held, dwell=0.6)]
        if b.verb in ("pour", "sprinkle", "squeeze"):
            target = self._hover(x, b.object) + np.array([0, 0, 0.03])
            kind = "water" if "plant" in self.scene.affordances(b.object) else "contents"
            return [*lifted(target - held), _Waypoint(target - held),
                    _Waypoint(target - held, tilt=1.9, dwell=0.6, effect=(kind, x, b.object)),
                    _Waypoint(target - held, tilt=0.0, dwell=0.3)]
        if b.verb == "locate":
            if b.object == x:
                spot = self._origin.get(x, np.asarray(s.position(x)))
                z = TABLE_TOP
                xy = spot[:2]
            elif b.object in s.bodies:
                xy = np.asarray(s.position(b.object)[:2])
                z = top(s, b.object)
            else:
                xy = np.asarray(self.spots.get(x, s.position(x)[:2]))
                z = TABLE_TOP
            centre = np.array([xy[0], xy[1], z + s.shapes[x].half[2] + 0.002])
            return [*lifted(centre - held), _Waypoint(centre + np.array([0, 0, 0.05]) - held),
                    _Waypoint(centre - held, dwell=0.5)]
        if b.verb == "release":
            return [_Waypoint(self.pos.copy(), drop=True, dwell=0.2), _Waypoint(self.pos + np.array([0.15, 0, 0.1])),
                    _Waypoint(self.rest.copy(), dwell=0.1)]
        if b.verb == "throw":
            ox, oy, _ = s.position(b.object)
            above = np.array([ox, oy, top(s, b.object) + 0.12])
            return [*lifted(above - held), _Waypoint(above - held), _Waypoint(above - held, drop=True, dwell=0.5),
                    _Waypoint(self.rest.copy())]
        if b.verb == "put":  # into it (bread into the toaster): lowered until its middle is at the top, let go
            ox, oy, _ = s.position(b.object)
            above = np.array([ox, oy, top(s, b.object) + s.shapes[x].half[2] + 0.03])
            inside = above - np.array([0.0, 0.0, s.shapes[x].half[2] + 0.03])
            return [*lifted(above - held), _Waypoint(above - held), _Waypoint(inside - held, drop=True, dwell=0.5),
                    _Waypoint(above - held), _Waypoint(self.rest.copy())]
        return [_Waypoint(self.pos.copy(), dwell=0.5)]

    def _transit(self, goal: np.ndarray) -> list[_Waypoint]:
        """Up over everything, across, then down: a held object never sweeps
        through the others.  Nothing when the goal is close by."""
        if np.linalg.norm(goal[:2] - self.pos[:2]) < 0.06:
            return []
        high = TABLE_TOP + 0.42
        return [_Waypoint(np.array([self.pos[0], self.pos[1], max(high, self.pos[2])])),
                _Waypoint(np.array([goal[0], goal[1], max(high, goal[2])]))]

    def _clear_spot(self, x: str) -> tuple[float, float]:
        """A spot in front of the robot, well clear of everything (so that it
        reads as `move table`, not as moving next to something) and of where
        `x` stands now (so that it is a move, not a set-down back in place:
        the recognizer reads under 5 cm as `x locate x`); on a table too
        crowded for that, the clearest such spot."""
        s = self.scene
        hx, hy, _ = s.position(x)
        need = 0.12 + max(s.shapes[x].half[:2])
        best: tuple[bool, float, tuple[float, float]] | None = None
        for lx in np.linspace(0.42, 0.62, 5):
            for ly in np.linspace(-0.45, 0.45, 19):
                wx, wy = self.table.to_world(float(lx), float(ly))
                if math.hypot(wx - hx, wy - hy) < MOVE_AWAY:
                    continue
                clear = min((math.hypot(wx - s.position(o)[0], wy - s.position(o)[1]) - max(s.shapes[o].half[:2])
                             for o in s.bodies if o != x), default=1.0)
                # clear enough and nearest the middle front, else the clearest
                rank = (clear < need, math.hypot(lx - 0.5, ly) if clear >= need else -clear)
                if best is None or rank < best[:2]:
                    best = (*rank, (wx, wy))
        return best[2] if best is not None else self.table.to_world(0.5, 0.0)

    def _hover(self, x: str, y: str) -> np.ndarray:
        s = self.scene
        if y in s.bodies:
            yx, yy, _ = s.position(y)
            return np.array([yx, yy, top(s, y) + s.shapes[x].half[2] + 0.1])  # right over it
        spot = self.spots.get(x)
        if spot is None:
            spot = self.spots[x] = self._clear_spot(x)
        return np.array([spot[0], spot[1], TABLE_TOP + s.shapes[x].half[2] + 0.1])


@dataclass
class _Track:
    rest: np.ndarray
    still_for: float = 0.0
    last: np.ndarray = field(default_factory=lambda: np.zeros(3))


class UserRecognizer:
    """User behaviours from poses over time (never from the script)."""

    def __init__(self, scene: Scene, hand_body: int) -> None:
        self.scene, self.hand_body = scene, hand_body
        self.behaviours: list[Behaviour] = []
        self.tracks = {n: _Track(np.asarray(scene.position(n)), 0.0, np.asarray(scene.position(n)))
                       for n in scene.bodies}
        self.holding: str | None = None
        self.origin = np.zeros(3)
        self.state = "idle"
        self.last_move: str | None = None
        self.poured: set[str] = set()
        self.grip = 0.0  # hand-to-object distance when it took the object

    def track(self, name: str) -> None:
        """Watch an object that appeared."""
        pos = np.asarray(self.scene.position(name))
        self.tracks[name] = _Track(pos, 0.0, pos.copy())

    def forget(self, name: str) -> None:
        """An object that was taken away."""
        self.tracks.pop(name, None)
        self.forget_hold(name)

    def forget_hold(self, name: str) -> None:
        """`name` left the user's hand by no behaviour of the user's."""
        if self.holding == name:
            self.holding, self.state, self.last_move = None, "idle", None
        track = self.tracks.get(name)
        if track is not None:
            track.rest = np.asarray(self.scene.position(name))

    def hand_position(self) -> np.ndarray:
        pos, _ = p.getBasePositionAndOrientation(self.hand_body, physicsClientId=self.scene.client)
        return np.asarray(pos)

    def hand_in_workspace(self) -> bool:
        """The user's hand is over (or just above) one of the tables."""
        x, y, z = self.hand_position()
        t = self.scene.table_at(x, y)
        return t is not None and t.to_local(x, y)[0] <= TABLE_X + TABLE_HALF[0] and z < TABLE_TOP + 0.45

    def update(self, dt: float) -> list[Behaviour]:
        """Watch one control step; returns the behaviours recognised in it."""
        s = self.scene
        hand = self.hand_position()
        new: list[Behaviour] = []
        robot_held = {h.name for h in s.held.values()}
        for name, tr in self.tracks.items():
            at = s.position(name)
            moved = math.dist(at, tr.last)  # every object every step: numpy's norm was 5 % of a run's wall time
            pos = np.asarray(at)
            tr.still_for = tr.still_for + dt if moved < 0.002 else 0.0
            tr.last = pos
        if self.state == "idle":
            for name, tr in self.tracks.items():
                pos = tr.last
                if name in robot_held:
                    tr.rest = pos
                    continue
                if pos[2] - tr.rest[2] > 0.02 and np.linalg.norm(hand - pos) < 0.15:
                    self.holding, self.origin = name, tr.rest.copy()
                    self.grip = float(np.linalg.norm(hand - pos))
                    self.state, self.last_move = "holding", None
                    self.poured.clear()
                    new.append(Behaviour(name, "grasp", name))
                    break
                if tr.still_for > 0.3:
                    tr.rest = pos
        elif self.holding is not None:
            x = self.holding
            tr = self.tracks[x]
            pos = tr.last
            tilt = s.tilt(x)
            if self.state == "holding" and np.linalg.norm(hand - pos) > self.grip + 0.06:
                self.state = "dropped"  # the hand let go in the air
            if self.state == "dropped":
                if tr.still_for > 0.3:
                    box = s.inside_of(x)
                    if box is not None:  # into an appliance (bread into the toaster) it is put, into a box thrown
                        new.append(Behaviour(x, "put" if "appliance" in s.affordances(box) else "throw", box))
                    else:
                        new += [Behaviour(x, "locate", self._support(x, pos)), Behaviour(x, "release", x)]
                    tr.rest = pos.copy()
                    self.holding, self.state = None, "idle"
            elif self.state == "holding":
                if tilt > 1.0:
                    y = self._nearest(x, pos, receptacle=True)
                    if y is not None and y not in self.poured:
                        verb = applying_verb(s.affordances(x))
                        if self.last_move != y:
                            new.append(Behaviour(x, "move", y))
                            self.last_move = y
                        new.append(Behaviour(x, verb, y))
                        self.poured.add(y)
                elif tr.still_for > 0.3 and self._resting(x, pos):
                    under = self._support(x, pos)
                    back = np.linalg.norm(pos[:2] - self.origin[:2]) < 0.05
                    target = x if back else under
                    if self.last_move is None and target != x:
                        new.append(Behaviour(x, "move", target))
                    new.append(Behaviour(x, "locate", target))
                    self.state = "located"
                elif tr.still_for > 0.3 and tilt < 0.2 and np.linalg.norm(pos[:2] - self.origin[:2]) > 0.08:
                    y = self._nearest(x, pos, receptacle=False) or "table"
                    if y != self.last_move and not (y == "table" and self.last_move is not None):
                        # brought to an appliance, it is located there (the language's toast: "bread locate
                        # toaster, bread put toaster"); read as a move, the memory continued it with nothing useful
                        verb = "locate" if y in s.bodies and "appliance" in s.affordances(y) else "move"
                        new.append(Behaviour(x, verb, y))
                        self.last_move = y
            elif self.state == "located":
                if np.linalg.norm(hand - pos) > self.grip + 0.06:
                    new.append(Behaviour(x, "release", x))
                    tr.rest = pos.copy()
                    self.holding, self.state = None, "idle"
                elif not self._resting(x, pos) and pos[2] - self.origin[2] > 0.02:
                    self.state = "holding"  # lifted again
        self.behaviours.extend(new)
        return new

    def _resting(self, x: str, pos: np.ndarray) -> bool:
        s = self.scene
        b = bottom(s, x)
        if s.table_at(pos[0], pos[1]) is not None and abs(b - TABLE_TOP) < 0.012:
            return True
        return any(abs(top(s, o) - b) < 0.012 and self._over(o, pos) for o in s.bodies if o != x)

    def _over(self, o: str, pos: np.ndarray) -> bool:
        ox, oy, _ = self.scene.position(o)
        h = self.scene.shapes[o].half
        return bool(abs(pos[0] - ox) <= h[0] and abs(pos[1] - oy) <= h[1])

    def _support(self, x: str, pos: np.ndarray) -> str:
        s = self.scene
        b = bottom(s, x)
        for o in s.bodies:
            if o != x and abs(top(s, o) - b) < 0.012 and self._over(o, pos):
                return o
        return "table"

    def _nearest(self, x: str, pos: np.ndarray, *, receptacle: bool) -> str | None:
        s = self.scene
        best, best_d = None, 0.085
        for o in s.bodies:
            if o == x:
                continue
            if receptacle and "receptacle" not in s.affordances(o):
                continue
            ox, oy, _ = s.position(o)
            d = math.hypot(pos[0] - ox, pos[1] - oy) - max(s.shapes[o].half[:2])
            if d < best_d:
                best, best_d = o, d
        return best

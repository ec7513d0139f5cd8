"""What a scene holds beyond its bodies' poses (the symbolic attributes,
what each hand holds) and the snapshot that copies the live scene into a
planning one (`Scene.snapshot`, `Scene.apply`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from core.world import Hand


@dataclass
class Attrs:
    """What an object is beyond its pose (the effects of pour, wait, push)."""

    category: str
    contains: list[str] = field(default_factory=list)
    watered: bool = False
    toasted: bool = False
    running_until: float | None = None
    origin_table: str = ""
    #: Where `X locate X` puts it back; None for things held from the start
    #: (a free spot is chosen when it is first set down).
    origin_xy: tuple[float, float] | None = None


@dataclass
class Held:
    name: str
    #: Object pose in the end-effector frame.
    rel_pos: tuple[float, float, float]
    rel_orn: tuple[float, float, float, float]
    constraint: int | None = None
    #: The hand's orientation when it took the object (carrying keeps it).
    grasp_orn: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Snapshot:
    time: float
    base: tuple[float, float, float]
    torso_yaw: float
    q: dict[Hand, np.ndarray]
    fingers: dict[Hand, float]
    poses: dict[str, tuple[tuple[float, ...], tuple[float, ...]]]
    held: dict[Hand, Held]
    attrs: dict[str, Attrs]
    #: (hand, object) pairs whose collisions are off (`Scene.ghosts`).
    ghosts: frozenset[tuple[Hand, str]] = frozenset()

    def shows_the_same(self, other: Snapshot, tol: float = 1e-4) -> bool:
        """The same scene as `other` whatever the time, every pose, joint and
        quaternion component within `tol` (metres, radians): the live scene
        takes a new snapshot every control step, and one of a scene at rest
        differs from the last by micrometres (what a geometric check found
        from one holds from the other)."""
        def near(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> bool:
            return len(a) == len(b) and bool(np.all(np.abs(np.asarray(a, float) - np.asarray(b, float)) <= tol))

        return (near(self.base, other.base) and abs(self.torso_yaw - other.torso_yaw) <= tol
                and self.q.keys() == other.q.keys() and all(near(self.q[h], other.q[h]) for h in self.q)
                and self.fingers.keys() == other.fingers.keys()
                and all(abs(self.fingers[h] - other.fingers[h]) <= tol for h in self.fingers)
                and self.poses.keys() == other.poses.keys()
                and all(near(p[0], other.poses[n][0]) and near(p[1], other.poses[n][1]) for n, p in self.poses.items())
                and self.held.keys() == other.held.keys()
                and all(v.name == other.held[h].name and near(v.rel_pos, other.held[h].rel_pos)
                        and near(v.rel_orn, other.held[h].rel_orn) for h, v in self.held.items())
                and self.attrs == other.attrs and self.ghosts == other.ghosts)

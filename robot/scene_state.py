"""What a scene holds beyond its bodies' poses (the symbolic attributes,
what each hand holds) and the snapshot that copies the live scene into a
planning one (`Scene.snapshot`, `Scene.apply`)."""

from __future__ import annotations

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

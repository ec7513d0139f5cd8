"""How a held object hangs in the hand: the hand's carrying orientation and
where the object's centre is from the hand, and from them the hand pose
that puts it over a spot.  Skills build their motions from these; the spot
chooser tests its spots' reach with the same poses."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from core.world import Hand
from robot.kinematics import orn_error, side_grasp_orn, top_grasp_orn
from robot.scene import Scene

Point = tuple[float, float, float]

#: How high a carried object's bottom goes over the table top (metres).
HOVER = 0.07

_CANONICAL = (side_grasp_orn(0.0), side_grasp_orn(0.0, math.pi / 2), side_grasp_orn(math.pi / 2),
              top_grasp_orn(0.0), top_grasp_orn(math.pi / 2))


def carry_orn(scene: Scene, hand: Hand) -> tuple[float, ...]:
    """The hand's grasp orientation (side or top, as it took the object),
    snapped to the canonical one: a motion stopped half-way leaves the wrist
    anywhere, and the next pose should not inherit that."""
    held = scene.held.get(hand)
    if held is not None and held.grasp_orn is not None:
        orn: tuple[float, ...] | np.ndarray = held.grasp_orn
    else:
        orn = scene.robot.ee_pose(hand)[1]
    return min(_CANONICAL, key=lambda c: orn_error(c, orn))


def held_offset(scene: Scene, hand: Hand) -> np.ndarray:
    """The held object's centre minus the hand's position, in the world,
    once the hand has its carrying orientation (`carry_orn`); a pause or the
    rest pose may have left the wrist turned, the grip is what counts."""
    held = scene.held.get(hand)
    if held is None:
        return np.zeros(3)
    pos, _ = p.multiplyTransforms([0, 0, 0], list(carry_orn(scene, hand)), list(held.rel_pos), [0, 0, 0, 1])
    return np.asarray(pos)


def hand_over(scene: Scene, x: str, xy: tuple[float, float], surface: float, offset: np.ndarray) -> Point:
    """The hand pose that puts the held `x`'s bottom at `surface` over `xy`."""
    cz = surface + scene.shapes[x].half[2]
    return (xy[0] - float(offset[0]), xy[1] - float(offset[1]), cz - float(offset[2]))

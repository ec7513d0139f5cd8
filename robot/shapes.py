"""What an object looks like in the simulator: its category's declared
shape (`core.catalogue`), tinted by the colour word of its name."""

from __future__ import annotations

from dataclasses import replace

import pybullet as p

from core.catalogue import Shape, categories, category

_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.15, 0.15, 1), "green": (0.2, 0.7, 0.25, 1), "blue": (0.2, 0.35, 0.85, 1),
    "yellow": (0.95, 0.85, 0.2, 1), "brown": (0.55, 0.35, 0.2, 1), "pink": (0.95, 0.55, 0.7, 1),
    "purple": (0.55, 0.3, 0.7, 1), "white": (0.95, 0.95, 0.95, 1),
}


def has_model(category_name: str) -> bool:
    return category_name in categories() and category(category_name).shape is not None


def shape_of(name: str, category_name: str) -> Shape:
    """The shape of `name`.  KeyError for a category with no model (the
    scene builder turns it into a `SceneError`)."""
    base = category(category_name).shape_of(name)
    if base is None:
        raise KeyError(category_name)
    colour = next((_COLOURS[w] for w in name.split() if w in _COLOURS), None)
    return base if colour is None else replace(base, rgba=colour)


__all__ = ["Shape", "has_model", "shape_of"]


def make_shape(c: int, shape: Shape) -> tuple[int, int]:
    """The collision and visual shapes of `shape` in PyBullet client `c` (an open box of five walls)."""
    if shape.kind == "box":
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(shape.half), physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(shape.half), rgbaColor=list(shape.rgba),
                                  physicsClientId=c)
        return col, vis
    if shape.kind == "cylinder":
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=shape.half[0], height=shape.height, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=shape.half[0], length=shape.height,
                                  rgbaColor=list(shape.rgba), physicsClientId=c)
        return col, vis
    hx, hy, hz = shape.half
    w = shape.wall
    halves = [[hx, hy, w / 2], [w / 2, hy, hz], [w / 2, hy, hz], [hx, w / 2, hz], [hx, w / 2, hz]]
    offsets = [[0, 0, -hz + w / 2], [hx - w / 2, 0, 0], [-hx + w / 2, 0, 0], [0, hy - w / 2, 0], [0, -hy + w / 2, 0]]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * 5, halfExtents=halves, collisionFramePositions=offsets,
                                      physicsClientId=c)
    vis = p.createVisualShapeArray([p.GEOM_BOX] * 5, halfExtents=halves, visualFramePositions=offsets,
                                   rgbaColors=[list(shape.rgba)] * 5, physicsClientId=c)
    return col, vis

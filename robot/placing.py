"""Putting a world's objects into a new scene: on their table (at their
position or a free spot), on or in another object, or in a hand; and the
layout checks that only the built scene can make (footprints that overlap,
an object off its table or inside it)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from core.world import World, WorldObject
from robot.errors import SceneError
from robot.tables import TABLE_TOP, footprint_margin

if TYPE_CHECKING:
    from robot.scene import Scene


def place_objects(scene: Scene, world: World) -> None:
    """Every object of `world`, each after what it stands on or in."""
    rng = np.random.default_rng(0)
    placed: set[str] = set()
    for i, obj in enumerate(world.objects):
        _place(scene, world, obj, i, placed, rng)


def check_overlaps(scene: Scene, world: World) -> None:
    """Two objects placed into each other would fly apart at the first step."""
    standing = [o for o in world.objects if o.hand is None and o.on is not None
                and (o.position is not None or o.on not in scene.tables)]
    for i, a in enumerate(standing):
        for b in standing[i + 1:]:
            if a.on != b.on:  # on the same table or the same tray (without a position, at its centre)
                continue
            (ax, ay, _), (bx, by, _) = scene.position(a.name), scene.position(b.name)
            sa, sb = scene.shapes[a.name], scene.shapes[b.name]
            if abs(ax - bx) < sa.half[0] + sb.half[0] - 0.002 and abs(ay - by) < sa.half[1] + sb.half[1] - 0.002:
                index = world.objects.index(b)
                raise SceneError(scene.source, f"objects[{index}].position",
                                 f"'{b.name}' overlaps '{a.name}' (footprints {2 * sb.half[0]:.2f} x "
                                 f"{2 * sb.half[1]:.2f} m and {2 * sa.half[0]:.2f} x {2 * sa.half[1]:.2f} m); "
                                 "expected them apart (or one on or in the other)")


def _place(scene: Scene, world: World, obj: WorldObject, index: int, placed: set[str], rng: np.random.Generator) -> None:
    if obj.name in placed:
        return
    placed.add(obj.name)
    shape = scene.shapes[obj.name]
    field_ = f"objects[{index}]"
    parent = obj.on or obj.in_
    if obj.hand is not None:
        scene.spawn(obj, shape, (0.0, 0.0, 2.0))
        scene.attach(obj.hand, obj.name, at_hand=True)
        return
    assert parent is not None
    if parent in scene.tables:
        table = scene.tables[parent]
        if obj.position is not None:
            x, y, z = obj.position
            if z < TABLE_TOP - 0.01:
                raise SceneError(scene.source, f"{field_}.position",
                                 f"z {z:.2f} is inside table '{parent}' (its top is at {TABLE_TOP}); "
                                 f"expected z >= {TABLE_TOP}")
            wx, wy = table.to_world(x, y)
            margin = footprint_margin(shape.half)
            if not table.contains_xy(wx, wy, margin=margin):
                raise SceneError(scene.source, f"{field_}.position",
                                 f"'{obj.name}' at {table.off_table(x, y, margin)}")
        else:
            spot = scene.free_spot(parent, shape, rng)
            if spot is None:
                raise SceneError(scene.source, field_, f"no free spot for '{obj.name}' on table '{parent}'")
            wx, wy = spot
        scene.spawn(obj, shape, (wx, wy, TABLE_TOP + shape.half[2] + 0.001))
        return
    holder = world.get(parent)
    assert holder is not None
    _place(scene, world, holder, world.objects.index(holder), placed, rng)
    px, py, pz = scene.position(parent)
    ps = scene.shapes[parent]
    if obj.position is not None:  # x and y in the table's frame, over the holder; z follows from it
        px, py = _over(scene, world, obj, index, (px, py))
    if obj.in_ is not None and ps.kind == "open box":
        z = pz - ps.half[2] + ps.wall + shape.half[2] + 0.002
    else:
        z = pz + ps.half[2] + shape.half[2] + 0.002
    scene.spawn(obj, shape, (px, py, z))


def _over(scene: Scene, world: World, obj: WorldObject, index: int, centre: tuple[float, float]) -> tuple[float, float]:
    """Where `obj`'s position puts it over what holds it (world x, y): on a
    support its centre over the support's top, in an open box its footprint
    inside the walls; elsewhere (in an appliance) only the holder's centre."""
    parent = obj.on or obj.in_
    assert parent is not None and obj.position is not None
    ps, shape = scene.shapes[parent], scene.shapes[obj.name]
    inside = obj.in_ is not None
    if inside and ps.kind != "open box":
        raise SceneError(scene.source, f"objects[{index}].position", f"'{obj.name}' in '{parent}' goes where "
                         f"'{parent}' takes it; expected no position")
    table = scene.tables[world.table_of(obj.name) or world.robot.at]
    wx, wy = table.to_world(obj.position[0], obj.position[1])
    room = [max(0.0, h - (ps.wall + s if inside else 0.0)) for h, s in zip(ps.half[:2], shape.half[:2], strict=True)]
    if abs(wx - centre[0]) > room[0] + 1e-6 or abs(wy - centre[1]) > room[1] + 1e-6:
        cx, cy = table.to_local(*centre)
        raise SceneError(scene.source, f"objects[{index}].position",
                         f"'{obj.name}' at ({obj.position[0]:.3f}, {obj.position[1]:.3f}) is not {'in' if inside else 'on'} "
                         f"'{parent}' (at ({cx:.3f}, {cy:.3f}), {room[0]:.3f} m either way along x and {room[1]:.3f} "
                         "along y); expected a position over it, or none (its centre)")
    return wx, wy

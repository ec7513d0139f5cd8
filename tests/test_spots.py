"""Where a held object goes down: on a tray, a plate, or a free spot of the
table, chosen so that what comes next still has room."""

from __future__ import annotations

import math

import numpy as np

from core.actions import GroundAction
from core.language import Behaviour as B
from robot.geometry import HAND_HALF, corridors_at, in_corridor_of_any, note_blocked, top
from robot.scene import Scene
from robot.spots import VETO_RADIUS, set_down_spot, surface_spot
from robot.tables import TABLE_TOP
from tests.conftest import world

TRAY = {"name": "tray", "category": "place", "on": "table", "position": [0.55, 0.3, 0.75]}


def _stand_on(scene: Scene, x: str, support: str, xy: tuple[float, float]) -> None:
    scene.set_pose(x, (xy[0], xy[1], top(scene, support) + scene.shapes[x].half[2]), (0.0, 0.0, 0.0, 1.0))


def test_a_tray_fills_from_its_far_side_and_a_plate_from_its_middle() -> None:
    """The first thing set on a tray stands on its far side and each next
    one in front of or beside what is there, never behind it, so the hand
    never reaches over it (an outside tester's ketchup, pepper and salt:
    filled from the middle, the third had no arm pose).  Bread goes to the
    middle of its plate, which has room for one."""
    w = world([TRAY,
               {"name": "ketchup", "category": "squeezer", "on": "table", "position": [0.5, -0.1, 0.8]},
               {"name": "pepper", "category": "shaker", "on": "table", "position": [0.45, -0.24, 0.78]},
               {"name": "salt", "category": "shaker", "on": "table", "position": [0.6, -0.3, 0.78]},
               {"name": "white plate", "category": "plate", "on": "table", "position": [0.5, -0.45, 0.758]},
               {"name": "bagel", "category": "bread", "on": "table", "position": [0.64, 0.0, 0.79]}])
    scene = Scene(w, planning=True)
    try:
        tray_x = scene.position("tray")[0]
        spots: list[tuple[float, float]] = []
        for x in ("ketchup", "pepper", "salt"):
            xy = surface_spot(scene, "tray", x)
            assert scene.is_free(xy, math.hypot(*scene.shapes[x].half[:2]), (x, "tray")), (x, xy, spots)
            _stand_on(scene, x, "tray", xy)
            spots.append(xy)
        assert spots[0][0] > tray_x + 0.03, spots
        for i, earlier in enumerate(spots):
            for later in spots[i + 1:]:
                behind = later[0] > earlier[0] + 0.01 and abs(later[1] - earlier[1]) < HAND_HALF[1]
                assert not behind, spots
        plate = scene.position("white plate")
        assert np.allclose(surface_spot(scene, "white plate", "bagel"), plate[:2], atol=1e-6)
    finally:
        scene.close()


def test_a_set_aside_object_goes_down_anywhere_but_behind_a_tray() -> None:
    """A tray is there to be filled; what stands behind it is reached for
    over what is set on it since (a pepper set aside there was obstructed
    by the salt and ketchup on the tray).  Put down nearest where it is,
    behind the tray, it goes elsewhere when the table has room."""
    w = world([TRAY, {"name": "pepper", "category": "shaker", "on": "table", "position": [0.75, 0.2, 0.78]}])
    scene = Scene(w, planning=True)
    try:
        action = GroundAction(B("pepper", "locate", "table"), "locate-table", ("pepper", "left", "table"), "left")
        x, y = set_down_spot(scene, action, np.random.default_rng(0)) or (math.nan, math.nan)
        tray_x, tray_y, _ = scene.position("tray")
        tray_half = scene.shapes["tray"].half
        assert not (x > tray_x - tray_half[0] and abs(y - tray_y) < tray_half[1]), (x, y)
    finally:
        scene.close()


def test_a_tray_without_room_for_the_hand_gives_a_free_point_never_a_taken_one() -> None:
    """A soda in the middle of the tray leaves the cereal box no point with
    room for the side-turned hand beside it; the cereal then goes to a free
    point anyway, not onto the soda (random layout tidy 17: every arm pose
    collided with the soda, and repair took it back off the tray)."""
    w = world([{**TRAY, "position": [0.572, 0.033, 0.73]},
               {"name": "soda", "category": "drink", "on": "table", "position": [0.575, 0.404, 0.82]},
               {"name": "cereal", "category": "cereal", "on": "table", "position": [0.573, -0.345, 0.83]}])
    scene = Scene(w, planning=True)
    try:
        _stand_on(scene, "soda", "tray", surface_spot(scene, "tray", "soda"))
        xy = surface_spot(scene, "tray", "cereal")
        assert scene.is_free(xy, math.hypot(*scene.shapes["cereal"].half[:2]), ("cereal", "tray")), xy
    finally:
        scene.close()


def test_a_tray_point_the_arm_failed_at_is_not_chosen_again_and_the_chosen_one_is_kept() -> None:
    """The check that finds the arm cannot set the cereal down at a point
    of the tray rules it out (`Scene.spot_vetoes`) and the next choice is
    another point of the tray; the one it accepts is where the execution
    goes (`Scene.spot_chosen`).  Before, repair took what stood beside that
    point back off the tray (an outside tester's tray behind clutter)."""
    from robot.spots import VETO_RADIUS

    w = world([TRAY, {"name": "cereal", "category": "cereal", "on": "table", "position": [0.55, -0.3, 0.83]}])
    scene = Scene(w, planning=True)
    try:
        first = surface_spot(scene, "tray", "cereal")
        scene.spot_vetoes["cereal"] = [first]
        second = surface_spot(scene, "tray", "cereal")
        tray_x, tray_y, _ = scene.position("tray")
        half = scene.shapes["tray"].half
        assert math.dist(first, second) >= VETO_RADIUS, (first, second)
        assert abs(second[0] - tray_x) <= half[0] and abs(second[1] - tray_y) <= half[1], second
        scene.spot_chosen["cereal"] = second
        scene.spot_vetoes.clear()
        assert surface_spot(scene, "tray", "cereal") == second
    finally:
        scene.close()


def test_a_tray_point_in_the_approach_of_what_stands_behind_the_tray_comes_last() -> None:
    """A pepper set aside behind the tray: the ketchup goes to a point of the
    tray out of the pepper's approach, and a point chosen before the pepper
    stood there is not kept (the ketchup, put on the far side in front of
    it, was taken back off the tray to free the pepper: tray_of_three, the
    ketchup dropped while carried).  What stands on the tray itself does
    not count: the tray still fills from its far side."""
    from robot.geometry import in_corridor_of_any

    w = world([TRAY, {"name": "ketchup", "category": "squeezer", "on": "table", "position": [0.5, -0.1, 0.8]},
               {"name": "salt", "category": "shaker", "on": "table", "position": [0.6, -0.3, 0.78]},
               {"name": "pepper", "category": "shaker", "on": "table", "position": [0.45, -0.24, 0.78]}])
    scene = Scene(w, planning=True)
    try:
        r = math.hypot(*scene.shapes["ketchup"].half[:2])
        before = surface_spot(scene, "tray", "ketchup")
        scene.spot_chosen["ketchup"] = before
        z = TABLE_TOP + scene.shapes["pepper"].half[2]  # right behind that point, on the table
        scene.set_pose("pepper", (before[0] + 0.14, before[1], z), (0.0, 0.0, 0.0, 1.0))
        assert in_corridor_of_any(scene, before, r, ("ketchup", "tray"))
        after = surface_spot(scene, "tray", "ketchup")
        assert not in_corridor_of_any(scene, after, r, ("ketchup", "tray")), after
        _stand_on(scene, "ketchup", "tray", after)
        salt = surface_spot(scene, "tray", "salt")
        behind = salt[0] > after[0] + 0.01 and abs(salt[1] - after[1]) < HAND_HALF[1]
        assert not behind, (after, salt)
    finally:
        scene.close()


def test_an_object_that_slips_from_the_hand_has_its_spots_chosen_afresh() -> None:
    """Let go or slipped, what the check chose and ruled out for the object
    no longer holds (`Scene.detach`): its next handling chooses again."""
    w = world([TRAY, {"name": "salt", "category": "shaker", "on": "table", "position": [0.5, -0.2, 0.78]}])
    scene = Scene(w)
    try:
        scene.attach("right", "salt")
        scene.spot_chosen["salt"], scene.spot_vetoes["salt"] = (0.6, 0.3), [(0.5, 0.3)]
        assert scene.detach("right") == "salt"
        assert "salt" not in scene.spot_chosen and "salt" not in scene.spot_vetoes
    finally:
        scene.close()


def test_a_set_aside_object_never_goes_back_where_it_blocked_an_arm() -> None:
    """The cereal box blocked the grasp of the milk carton beside it: set
    aside, it goes elsewhere than where it stood, as long as the milk stands
    there (a milk that slipped beside the box had the box set down there
    three times); once the milk is gone, that spot is free to take again."""
    w = world([{"name": "cereal box", "category": "cereal", "on": "table", "position": [0.52, 0.12, 0.83]},
               {"name": "milk carton", "category": "milk", "on": "table", "position": [0.52, -0.02, 0.82]}])
    scene = Scene(w, planning=True)
    try:
        action = GroundAction(B("cereal box", "locate", "table"), "locate-table", ("cereal box", "left", "table"),
                              "left")
        was = scene.position("cereal box")[:2]

        def spot() -> tuple[float, float]:
            return set_down_spot(scene, action, np.random.default_rng(0)) or (math.nan, math.nan)
        assert math.dist(spot(), was) < VETO_RADIUS  # nearest where it is, with nothing learnt
        note_blocked(scene, "milk carton", "left", scene.robot.q("left"), ("cereal box",))
        assert math.dist(spot(), was) >= VETO_RADIUS, spot()
        scene.set_pose("milk carton", (0.9, -0.4, 0.82), (0.0, 0.0, 0.0, 1.0))
        assert math.dist(spot(), was) < VETO_RADIUS
    finally:
        scene.close()


FAR = [f"far {i}" for i in range(7)]
NEAR = [f"near {i}" for i in range(6)]


def _cup_set_aside_among_two_rows(coming: tuple[str, ...]) -> tuple[bool, list[str]]:
    """Two rows of shakers, which leave no free spot out of every object's
    approach, and a cup set aside among them with `coming` still to handle:
    is its spot in any approach, and the shakers whose approach it is in."""
    rows = [{"name": n, "category": "shaker", "on": "table", "position": [0.74, round(-0.48 + 0.16 * i, 2), 0.78]}
            for i, n in enumerate(FAR)]
    rows += [{"name": n, "category": "shaker", "on": "table", "position": [0.57, round(-0.4 + 0.16 * i, 2), 0.78]}
             for i, n in enumerate(NEAR)]
    scene = Scene(world([*rows, {"name": "cup", "category": "container", "on": "table",
                                 "position": [0.42, 0.0, 0.78]}]), planning=True)
    try:
        scene.still_to_handle = coming
        action = GroundAction(B("cup", "locate", "table"), "locate-table", ("cup", "left", "table"), "left")
        xy = set_down_spot(scene, action, np.random.default_rng(0))
        r = math.hypot(*scene.shapes["cup"].half[:2])
        assert xy is not None and scene.is_free(xy, r, ("cup",))
        return in_corridor_of_any(scene, xy, r, ("cup",)), list(corridors_at(scene, xy, r, ("cup",)))
    finally:
        scene.close()


def test_on_a_table_with_no_spot_out_of_every_approach_a_set_aside_keeps_clear_of_what_comes_next() -> None:
    """Told which objects the rest of the sequence names
    (`Scene.still_to_handle`), the cup set aside stands in front of only
    those the robot no longer goes to: on a table of ten, the bowl set
    aside in front of the soda it was set aside for was moved again and
    again, and the robot gave up."""
    for coming in (FAR, NEAR):
        in_any, blocked = _cup_set_aside_among_two_rows((*coming, "cup"))
        assert in_any, "the table leaves no spot out of every approach"
        assert not set(blocked) & set(coming), blocked


def test_where_every_free_spot_blocks_what_comes_next_a_set_aside_blocks_what_comes_last() -> None:
    """Every shaker still to handle: each free spot is in the approach of
    one of them.  The cup goes in front of those the sequence reaches last,
    not of the next (the free spot nearest had set a bowl down in front of
    the ketchup it was lifted for, three times)."""
    for first, last in ((FAR, NEAR), (NEAR, FAR)):
        _, blocked = _cup_set_aside_among_two_rows(("cup", *first, *last))
        assert blocked and not set(blocked) & set(first), blocked

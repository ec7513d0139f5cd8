"""The robot in PyBullet: building scenes, grasping every category, the
paper's obstruction, pouring, toasting, throwing, driving, the simulated
user's behaviours recognised from poses, pausing and resuming."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
import pytest

from core.actions import GroundAction
from core.catalogue import categories
from core.language import Behaviour as B
from core.ports import ExecStatus
from core.reasons import ReasonKind
from core.world import World
from planning.grounding import ground
from planning.internal_sim import InternalSimulator, held_after
from robot.controller import Outcome, RobotController
from robot.errors import SceneError
from robot.execution import Execution
from robot.geometry import grasp_for
from robot.kinematics import solve_ik
from robot.motion import DENSE, MotionPlanner, MotionStatus, get_collision_fn, get_extend_fn
from robot.perception import read_world
from robot.scene import Scene
from robot.shapes import has_model
from tests.conftest import example, world

GRASPABLE = {"toy": "red arc toy", "pot": "yellow pot", "sprinkler": "red sprinkler", "bread": "bagel",
             "plate": "white plate", "bowl": "green bowl", "cereal": "cereal box", "milk": "milk carton",
             "shaker": "salt", "squeezer": "ketchup", "drink": "orange juice", "sauce": "soy sauce",
             "container": "blue cup", "other": "flower"}


def controller(w: World) -> Iterator[RobotController]:
    c = RobotController(w)
    try:
        yield c
    finally:
        c.close()


def perform(c: RobotController, b: tuple[str, str, str]) -> Outcome:
    """Check with the internal simulator over the robot's geometric check, then execute."""
    return c.perform(b, InternalSimulator(c.feasibility))


def start(c: RobotController, b: tuple[str, str, str]) -> Execution:
    """`b` grounded in the robot's world and started, to step by hand."""
    action = ground(c.world(), B(*b))
    assert isinstance(action, GroundAction), action
    return c.start(action)


def run(c: RobotController, *behaviours: tuple[str, str, str]) -> None:
    for b in behaviours:
        out = perform(c, b)
        assert out.ok, f"{b}: {out.reason}"


def test_every_category_has_a_model() -> None:
    assert all(has_model(c) for c in categories())


@pytest.mark.parametrize("bad, expected", [
    ({"name": "salt", "category": "shaker", "on": "table", "position": [0.5, 0.0, 0.5]}, "inside table 'table'"),
    ({"name": "salt", "category": "shaker", "on": "table", "position": [1.5, 0.0, 0.8]}, "off table 'table'"),
])
def test_bad_placements_are_one_line_errors(bad: dict[str, object], expected: str) -> None:
    with pytest.raises(SceneError) as err:
        Scene(world([bad]), "w.yaml")
    assert expected in str(err.value) and str(err.value).startswith("w.yaml: objects[0].position: ")
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("y, builds", [(0.40, True), (0.42, True), (0.46, False)])
def test_a_tray_may_reach_a_tenth_of_its_length_over_the_tables_edge(y: float, builds: bool) -> None:
    """A 44 cm tray along the table's edge: 2 and 4 cm over it build (the
    paper's Experiment 2 stands it 2 cm over); 8 cm over, a sixth of its top
    unsupported, is a one-line error with the range it may take, where
    the check of its narrow side alone let it through."""
    tray = {"name": "tray", "category": "place", "on": "table", "position": [0.55, y, 0.75]}
    if builds:
        Scene(world([tray]), "w.yaml").close()
        return
    with pytest.raises(SceneError) as err:
        Scene(world([tray]), "w.yaml")
    assert str(err.value).startswith("w.yaml: objects[0].position: 'tray' at (0.550, 0.460) is off table 'table'")
    assert "y in [-0.424, 0.424]" in str(err.value) and "\n" not in str(err.value)


TRAY = {"name": "tray", "category": "place", "on": "table", "position": [0.55, 0.2, 0.75]}
BOX = {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.55, -0.2, 0.78]}


def test_what_stands_on_or_in_an_object_goes_where_its_position_says() -> None:
    """A position for an object on a tray or in a box was ignored (it stood
    at the holder's centre); x and y are now taken, in the table's frame."""
    scene = Scene(world([TRAY, BOX, {"name": "pepper", "category": "shaker", "on": "tray", "position": [0.6, 0.3, 0.8]},
                         {"name": "red arc toy", "category": "toy", "in": "toy box a", "position": [0.57, -0.18, 0.8]}]),
                  "w.yaml")
    try:
        for name, (lx, ly) in (("pepper", (0.6, 0.3)), ("red arc toy", (0.57, -0.18))):
            x, y, z = scene.position(name)
            wx, wy = scene.tables["table"].to_world(lx, ly)
            assert abs(x - wx) < 0.005 and abs(y - wy) < 0.005 and z > 0.75, name
    finally:
        scene.close()


@pytest.mark.parametrize("objects, expected", [
    ([{"name": "salt", "category": "shaker", "on": "tray", "position": [0.55, 0.5, 0.8]}],
     "objects[2].position: 'salt' at (0.550, 0.500) is not on 'tray'"),
    ([{"name": "red arc toy", "category": "toy", "in": "toy box a", "position": [0.62, -0.2, 0.8]}],
     "objects[2].position: 'red arc toy' at (0.620, -0.200) is not in 'toy box a'"),
    ([{"name": "salt", "category": "shaker", "on": "tray"}, {"name": "pepper", "category": "shaker", "on": "tray"}],
     "objects[3].position: 'pepper' overlaps 'salt'"),
], ids=["off the tray", "through the box's wall", "two at the tray's centre"])
def test_what_cannot_stand_on_or_in_its_holder_there_is_refused(objects: list[dict[str, object]], expected: str) -> None:
    with pytest.raises(SceneError) as err:
        Scene(world([TRAY, BOX, *objects]), "w.yaml")
    assert str(err.value).startswith(f"w.yaml: {expected}") and "\n" not in str(err.value), str(err.value)


@pytest.mark.slow
@pytest.mark.parametrize("category", sorted(GRASPABLE))
def test_picks_up_each_category_and_sets_it_back(category: str) -> None:
    name = GRASPABLE[category]
    w = world([{"name": name, "category": category, "on": "table", "position": [0.55, -0.1, 0.8]},
               {"name": "tray", "category": "place", "on": "table", "position": [0.55, 0.3, 0.75]}])
    for c in controller(w):
        start = np.array(c.live.position(name))
        run(c, (name, "grasp", name))
        assert c.holding() and c.live.position(name)[2] > start[2] + 0.03
        run(c, (name, "locate", name), (name, "release", name))
        assert not c.holding()
        end = np.array(c.live.position(name))
        assert np.linalg.norm(end[:2] - start[:2]) < 0.03 and abs(end[2] - start[2]) < 0.01
        assert c.world().get(name).on == "table"  # type: ignore[union-attr]


@pytest.mark.slow
def test_obstructed_by_pepper_then_pours_milk_into_the_bowl() -> None:
    w, _ = example("obstruction")
    for c in controller(w):
        out = perform(c, ("milk carton", "grasp", "milk carton"))
        assert not out.ok and out.reason is not None
        assert out.reason.kind is ReasonKind.OBSTRUCTED and out.reason.objects == ("pepper",)
        perceived = c.world()
        assert perceived.blockers_of("milk carton") == ("pepper",)
        run(c, ("pepper", "grasp", "pepper"), ("pepper", "move", "table"), ("pepper", "locate", "table"),
            ("pepper", "release", "pepper"))
        assert c.world().blockers_of("milk carton") == ()
        run(c, ("milk carton", "grasp", "milk carton"), ("milk carton", "move", "bowl"),
            ("milk carton", "pour", "bowl"), ("milk carton", "locate", "milk carton"),
            ("milk carton", "release", "milk carton"))
        after = c.world()
        assert "milk carton" in after.get("bowl").contains  # type: ignore[union-attr]
        assert after.get("milk carton").on == "table" and not c.holding()  # type: ignore[union-attr]
        assert not c.things_on_floor()


@pytest.mark.slow
def test_toasts_bread_and_throws_a_toy() -> None:
    w = world([{"name": "bagel", "category": "bread", "on": "table", "position": [0.45, -0.25, 0.8]},
               {"name": "toaster", "category": "toaster", "on": "table", "position": [0.55, 0.0, 0.8]},
               {"name": "white plate", "category": "plate", "on": "table", "position": [0.5, -0.45, 0.75]},
               {"name": "red arc toy", "category": "toy", "on": "table", "position": [0.42, 0.22, 0.75]},
               {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.6, 0.42, 0.75]}])
    for c in controller(w):
        run(c, ("bagel", "grasp", "bagel"), ("bagel", "locate", "toaster"), ("bagel", "put", "toaster"))
        assert c.world().get("bagel").in_ == "toaster"  # type: ignore[union-attr]
        run(c, ("button", "push", "button"))
        assert c.world().get("toaster").running  # type: ignore[union-attr]
        run(c, ("toaster", "wait", "toaster"))
        assert c.world().get("bagel").toasted  # type: ignore[union-attr]
        run(c, ("red arc toy", "grasp", "red arc toy"), ("red arc toy", "throw", "toy box a"))
        assert c.world().get("red arc toy").in_ == "toy box a"  # type: ignore[union-attr]


@pytest.mark.slow
def test_drives_to_the_other_table_and_picks_there() -> None:
    w, _ = example("other_table")
    for c in controller(w):
        out = perform(c, ("wine sauce", "grasp", "wine sauce"))
        assert not out.ok and out.reason is not None and out.reason.kind is ReasonKind.OTHER_TABLE
        run(c, ("side table", "go", "side table"))
        assert c.world().robot.at == "side table"
        run(c, ("wine sauce", "grasp", "wine sauce"))
        assert c.world().get("wine sauce").hand is not None  # type: ignore[union-attr]


@pytest.mark.slow
def test_recognises_the_scripted_users_behaviours() -> None:
    w, _ = example("obstruction")
    script = [B("cereal box", "grasp", "cereal box"), B("cereal box", "move", "bowl"), B("cereal box", "pour", "bowl"),
              B("cereal box", "locate", "cereal box"), B("cereal box", "release", "cereal box"),
              B("blue bottle", "grasp", "blue bottle"), B("blue bottle", "move", "table"),
              B("blue bottle", "locate", "table"), B("blue bottle", "release", "blue bottle")]
    for c in controller(w):
        c.user.perform(script)
        seen_in_view = False
        for _ in range(3000):
            c.step()
            seen_in_view |= c.user_hand_in_view()
            if not c.user.busy:
                break
        assert c.recognizer.behaviours == script
        assert seen_in_view and not c.user_hand_in_view()
        assert "cereal box" in c.world().get("bowl").contains  # type: ignore[union-attr]


def test_a_user_putting_bread_in_the_toaster_is_recognised_in_the_languages_words() -> None:
    """The simulated user puts a bagel into the toaster; it is read as the
    language's toast begins, "locate toaster, put toaster" (before, the user
    stood still holding it, and the robot waited to the time limit; read as
    "move, throw", the memory continued it with nothing useful)."""
    w = world([{"name": "toaster", "category": "toaster", "on": "table", "position": [0.62, -0.25, 0.8]},
               {"name": "bagel", "category": "bread", "on": "table", "position": [0.5, 0.1, 0.79]}])
    script = [B("bagel", "grasp", "bagel"), B("bagel", "put", "toaster")]
    for c in controller(w):
        c.user.perform(script)
        for _ in range(3000):
            c.step()
            if not c.user.busy:
                break
        assert c.recognizer.behaviours == [B("bagel", "grasp", "bagel"), B("bagel", "locate", "toaster"),
                                           B("bagel", "put", "toaster")]
        assert c.live.inside_of("bagel") == "toaster"


@pytest.mark.slow
@pytest.mark.parametrize("crowded", [False, True])
def test_a_user_moving_a_cup_to_the_table_moves_it_away_and_is_recognised_so(crowded: bool) -> None:
    """The simulated user's `move table` goes to a clear spot at least 15 cm
    from where the object stood: a cup already standing at the user's
    favourite spot (front middle) was set down where it was, and read as
    `red cup locate red cup` (random layouts experiment3 18, 44); on a
    crowded table, the clearest such spot, never next to a dish (37, 46)."""
    objects = [{"name": "red cup", "category": "container", "on": "table", "position": [0.5, 0.0, 0.77]}]
    if crowded:
        objects += [{"name": n, "category": c, "on": "table", "position": p} for n, c, p in (
            ("white dish", "plate", [0.56, 0.27, 0.728]), ("blue bowl", "bowl", [0.46, -0.2, 0.755]),
            ("green square toy", "toy", [0.56, -0.36, 0.745]), ("pink cup", "container", [0.6, 0.05, 0.77]))]
    script = [B("red cup", "grasp", "red cup"), B("red cup", "move", "table"), B("red cup", "locate", "table"),
              B("red cup", "release", "red cup")]
    for c in controller(World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": objects})):
        before = np.asarray(c.live.position("red cup"))
        c.user.perform(script)
        for _ in range(3000):
            c.step()
            if not c.user.busy:
                break
        assert c.recognizer.behaviours == script
        assert np.linalg.norm(np.asarray(c.live.position("red cup"))[:2] - before[:2]) > 0.14


@pytest.mark.slow
def test_the_user_waits_for_what_the_robot_holds_and_takes_it_once_set_down() -> None:
    """A person does not take a thing out of the robot's hand: the user's
    grasp of what the robot holds waits (or, where the robot took it while
    the hand reached for it, the hand draws back) until the robot has let
    it go.  The simulated user once grabbed a cereal box the robot was
    setting aside, and the two hands' tug put it on the floor (random
    layout experiment1 42)."""
    w = world([{"name": "cereal box", "category": "cereal", "on": "table", "position": [0.5, -0.2, 0.86]},
               {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, 0.15, 0.755]}])
    script = [B("cereal box", "grasp", "cereal box"), B("cereal box", "move", "bowl"), B("cereal box", "pour", "bowl"),
              B("cereal box", "locate", "cereal box"), B("cereal box", "release", "cereal box")]
    for c in controller(w):
        for reach_first in (False, True):
            before = len(c.recognizer.behaviours)
            c.user.perform(script)
            if reach_first:  # the user's hand is on its way when the robot takes it
                for _ in range(20):
                    c.step()
            c.live.attach("right", "cereal box")
            for _ in range(240):
                c.step()
                assert c.user.holding is None, "the user took it out of the robot's hand"
            assert len(c.recognizer.behaviours) == before and c.user.busy
            c.live.detach("right")
            for _ in range(3000):
                c.step()
                if not c.user.busy:
                    break
            assert c.recognizer.behaviours[before:] == script and not c.things_on_floor()


def test_a_carried_box_keeps_its_clearance_from_a_box_beside_its_path() -> None:
    """A held object keeps `HELD_CLEARANCE` from what it passes, box beside
    box too: Bullet's box-box detector reports only touching pairs, and a
    carried cereal box was planned 1 mm past a milk carton, then knocked it
    over (random layout experiment2 7)."""
    import pybullet as p

    from robot.motion import HELD_CLEARANCE

    w = world([{"name": "cereal box", "category": "cereal", "hand": "right"},
               {"name": "milk carton", "category": "milk", "on": "table", "position": [0.5, -0.3, 0.82]}])
    scene = Scene(w, planning=True)
    try:
        q = scene.robot.q("right")
        collides = get_collision_fn(scene, "right")
        assert not collides(q)
        bx, by, bz = scene.position("cereal box")
        seen = []
        for dy in np.arange(0.065, 0.11, 0.005):  # the carton beside the box (away from the arm), near, then not
            scene.set_pose("milk carton", (bx, by - dy, bz), (0.0, 0.0, 0.0, 1.0))
            gap = min(pt[8] for pt in p.getClosestPoints(scene.bodies["cereal box"], scene.bodies["milk carton"], 0.2,
                                                          physicsClientId=scene.client))
            assert collides(q) is (gap < HELD_CLEARANCE), gap
            seen.append(gap)
        assert any(0.0 < g < HELD_CLEARANCE for g in seen) and any(g > HELD_CLEARANCE for g in seen), seen
    finally:
        scene.close()


@pytest.mark.slow
def test_what_slips_in_the_hand_stops_the_motion_and_is_held_where_it_hangs() -> None:
    """An object caught on something turns or slides in the grip: the
    motion stops with a `disturbed` reason naming it, and the grip becomes
    what it is now, so the plans that follow carry it where it hangs (a
    bread caught on the toaster's slot was dragged on, into a soda: random
    layout toast 41)."""
    from robot.execution import SLIP_LIMIT, grip_error

    w = world([{"name": "orange juice", "category": "drink", "on": "table", "position": [0.5, -0.25, 0.82]},
               {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, 0.15, 0.755]}])
    for c in controller(w):
        run(c, ("orange juice", "grasp", "orange juice"))
        hand = next(iter(c.live.held))
        ex = start(c, ("orange juice", "move", "bowl"))
        for _ in range(40):
            ex.update()
            c.step()
        assert ex.status is ExecStatus.RUNNING and grip_error(c.live, hand)[0] < 0.005
        x, y, z = c.live.position("orange juice")
        c.live.set_pose("orange juice", (x, y, z - SLIP_LIMIT[0] - 0.01), c.live.pose("orange juice")[1])
        ex.update()
        assert ex.status is ExecStatus.FAILURE and ex.reason is not None, ex.reason
        assert ex.reason.kind is ReasonKind.DISTURBED and "slipped" in ex.reason.message, ex.reason
        assert grip_error(c.live, hand)[0] < 1e-3 and c.holding() == {hand: "orange juice"}


@pytest.mark.slow
def test_pauses_mid_motion_and_resumes() -> None:
    w, _ = example("obstruction")
    for c in controller(w):
        ex = start(c, ("cereal box", "grasp", "cereal box"))
        moving = False
        for _ in range(600):
            ex.update()
            c.step()
            if ex._traj is not None and ex._i > 20:
                moving = True
                break
        assert moving
        ex.pause()
        q = {h: c.live.robot.q(h) for h in ("left", "right")}
        for _ in range(60):
            assert ex.update() is ExecStatus.RUNNING
            c.step()
        drift = max(float(np.max(np.abs(c.live.robot.q(h) - q[h]))) for h in q)
        assert drift < 0.05, "the arms kept moving while paused"
        ex.resume()
        for _ in range(3000):
            if ex.update() is not ExecStatus.RUNNING:
                break
            c.step()
        assert ex.status is ExecStatus.SUCCESS and "cereal box" in c.holding().values()


def test_motion_query_from_a_start_in_collision_returns_a_reason() -> None:
    w, _ = example("obstruction")
    s = Scene(w, planning=True)
    try:
        planner = MotionPlanner(s, timeout=0.2)
        arm = s.robot.arms["right"]
        bad = np.zeros(7)
        bad[1], bad[3] = 1.6, -0.3  # reaching down through the table
        result = planner.plan("right", arm.rest, start=bad)
        assert result.status is MotionStatus.INVALID_START and "collision" in result.reason
        assert planner.plan("right", arm.rest).ok
    finally:
        s.close()


def test_the_planning_copy_computes_contacts_only_with_the_robot() -> None:
    import pybullet as pb

    from core.world import WorldObject

    for c in controller(example("obstruction")[0]):
        live, plan = c.live, c.planning.scene
        plan.add(WorldObject(name="blue cup", category="container", on="table"), (0.55, 0.3, 0.77), "table")
        for scene, resting in ((live, True), (plan, False)):
            pb.performCollisionDetection(physicsClientId=scene.client)
            for name, body in scene.bodies.items():  # what may move, standing on the table, touches it only live
                if "graspable" in scene.affordances(name):
                    touching = {pt[2] for pt in pb.getContactPoints(bodyA=body, physicsClientId=scene.client)}
                    assert (scene.tables["table"].body in touching) == (resting and name != "blue cup"), name
        inside = solve_ik(plan.robot, "left", plan.position("blue cup"), plan.robot.ee_pose("left")[1], seeds=8)
        assert inside is not None and get_collision_fn(plan, "left")(inside)  # the arm into an object still collides


def test_a_scene_at_rest_shows_the_same_from_step_to_step_and_a_moved_object_does_not() -> None:
    """The geometric check keeps what it found (a grasp possible) while the
    live scene's snapshots show the same: a scene at rest differs from step
    to step by micrometres, an object moved by a millimetre is another scene."""
    for c in controller(example("obstruction")[0]):
        c.step()
        before = c.snapshot()
        for _ in range(10):
            c.step()
        after = c.snapshot()
        assert after is not before and after.time > before.time and after.shows_the_same(before)
        name = next(n for n in c.live.bodies if "graspable" in c.live.affordances(n))
        pos, orn = c.live.pose(name)
        c.live.set_pose(name, (pos[0] + 0.001, pos[1], pos[2]), orn)
        assert not c.live.snapshot().shows_the_same(after)


def test_no_arm_pose_takes_the_hand_beyond_its_reach_and_some_come_close() -> None:
    import pybullet as pb

    from robot.kinematics import REACH, beyond_reach

    scene = Scene(example("obstruction")[0], planning=True)
    try:
        robot, rng, far = scene.robot, np.random.default_rng(0), 0.0
        for hand, arm in robot.arms.items():
            shoulder = pb.getLinkState(arm.body, 0, computeForwardKinematics=True, physicsClientId=robot.client)[4]
            for _ in range(2000):
                robot.set_q(hand, rng.uniform(arm.lower, arm.upper))
                far = max(far, float(np.linalg.norm(robot.ee_pose(hand)[0] - np.asarray(shoulder))))
            ahead = np.asarray(shoulder) + np.array([REACH + 0.02, 0.0, 0.0])
            assert beyond_reach(robot, hand, ahead) and solve_ik(robot, hand, ahead, robot.ee_pose(hand)[1]) is None
            assert not beyond_reach(robot, hand, np.asarray(shoulder) + np.array([0.5, 0.0, 0.0]))
        assert REACH - 0.1 < far <= REACH
    finally:
        scene.close()


def test_an_approach_goal_keeps_the_shoulder_off_its_limits_where_a_turn_allows() -> None:
    """The motion benchmark's query 54: the straight-ahead pre-grasp's IK goal
    has joints 1 and 2 within 0.1 rad of their limits, where RRTConnect found
    no way in 1 s; a turned approach's goal keeps the shoulder clear and is
    reached.  With no other pose, the goal at the limit is still taken."""
    from bench.motion import scene_for
    from robot.kinematics import first_goal, shoulder_at_limit
    from robot.motion import OmplPlanner
    from robot.primitive_planning import TURNS, turned

    w, target = scene_for(54, 0)
    scene = Scene(w, planning=True)
    try:
        hand = "right" if scene.position(target)[1] < 0 else "left"
        robot, arm, g = scene.robot, scene.robot.arms[hand], grasp_for(scene, target)
        free = get_collision_fn(scene, hand)
        straight = first_goal(robot, hand, [(g.pre, g.orn)], seeds=10, collision_fn=free, seed_q=arm.rest, seed=54)
        assert straight is not None and shoulder_at_limit(robot, hand, straight)
        poses = ((g.pre, g.orn if t == 0.0 else turned(g.orn, t)) for t in TURNS)
        goal = first_goal(robot, hand, poses, seeds=10, collision_fn=free, seed_q=arm.rest, seed=54)
        assert goal is not None and not shoulder_at_limit(robot, hand, goal)
        path, _ = OmplPlanner().plan(arm.rest, goal, arm.lower, arm.upper, free, timeout=5.0, seed=55)
        assert path and np.allclose(path[-1], goal)
    finally:
        scene.close()


def test_an_arm_pose_puts_the_hand_within_a_millimetre_or_two() -> None:
    """A side grasp leaves 5 mm between each finger and a carton; the pose
    IK accepts may be 1 cm off (PyBullet's null-space solver stalls short
    of it), so an accepted one is finished by the plain solver."""
    from robot.kinematics import side_grasp_orn

    scene = Scene(World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": []}), planning=True)
    try:
        errors = []
        for hand, y0 in (("left", 0.0), ("right", -0.3)):
            for x in (0.45, 0.52, 0.6):
                for y in (y0, y0 + 0.15, y0 + 0.3):
                    target = (x, y, 0.89)
                    q = solve_ik(scene.robot, hand, target, side_grasp_orn(0.0), seeds=8)
                    if q is None:
                        continue
                    scene.robot.set_q(hand, q)
                    errors.append(float(np.linalg.norm(scene.robot.ee_pose(hand)[0] - np.asarray(target))))
        assert len(errors) >= 12 and max(errors) < 0.002, errors
    finally:
        scene.close()


@pytest.mark.parametrize("turn", [0.45, -0.45, 0.7])
def test_a_turned_side_approach_points_the_fingers_at_the_object(turn: float) -> None:
    """A side grasp's pre-grasp turned about the vertical turns about the
    grasp point, so the approach runs along the hand and the fingers go
    either side of the can; from the unturned pre-grasp the same turned
    hand slides a finger along the can, which the check refuses (the
    execution would shove it)."""
    from robot.primitive_planning import Planning, plan_primitive, turned, turned_about
    from robot.skills import Line

    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "cocacola", "category": "drink", "on": "table", "position": [0.5, 0.25, 0.82]}]})
    scene = Scene(w, planning=True)
    planning = Planning(scene, lambda: 0.0)
    try:
        scene.robot.set_fingers("left", 0.08)
        g = grasp_for(scene, "cocacola")
        orn = turned(g.orn, turn)
        verdicts = []
        for pre in (turned_about(g.pre, g.pos, turn), g.pre):
            q = solve_ik(scene.robot, "left", pre, orn, seeds=8)
            assert q is not None
            scene.robot.set_q("left", q)
            verdicts.append(plan_primitive(planning, Line("left", g.pos, g.orn, touch=("cocacola",)))(scene).reason)
        assert verdicts[0] is None, verdicts[0]
        assert verdicts[1] is not None and "blocked by cocacola" in verdicts[1].message
    finally:
        planning.close()


def test_a_side_approach_to_a_box_turns_only_as_far_as_the_fingers_fit() -> None:
    """Turned off square, a box shows the open fingers more than its width
    (`a cos t + d sin t` each side): a milk carton (6.6 cm square) fits the
    8 cm opening only within about 0.13 rad of square, a cereal box gripped
    across its 6 cm only within about 0.12 rad (its 12 cm depth swings out
    fast), a can at any turn.  The check once turned the approach 0.2 rad when
    the square one was blocked, ran the pads into the carton and blamed the
    carton, which no repair can move (`scenarios/carton_behind_bottle.yaml`)."""
    from robot.geometry import PAD_INSET, side_turn_limit
    from robot.motion import TOUCH_CLEARANCE

    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "milk carton", "category": "milk", "on": "table", "position": [0.5, 0.25, 0.82]},
        {"name": "cereal box", "category": "cereal", "on": "table", "position": [0.5, 0.0, 0.86]},
        {"name": "cocacola", "category": "drink", "on": "table", "position": [0.5, -0.2, 0.82]}]})
    scene = Scene(w, planning=True)
    try:
        assert side_turn_limit(scene, "cocacola", 0.0, 0.08) == pytest.approx(np.pi)
        room = 0.04 - PAD_INSET - TOUCH_CLEARANCE
        for name, expected in (("milk carton", 0.127), ("cereal box", 0.119)):
            limit = side_turn_limit(scene, name, 0.0, 0.08)
            assert limit == pytest.approx(expected, abs=0.002)
            d, a = (scene.shapes[name].half[0], scene.shapes[name].half[1])
            for t in np.linspace(0.0, 0.7, 71):
                assert (a * np.cos(t) + d * np.sin(t) <= room + 1e-9) == (t <= limit + 1e-9), (name, t)
        assert side_turn_limit(scene, "milk carton", 0.0, 0.07) == 0.0  # square on only: too tight turned at all
    finally:
        scene.close()


@pytest.mark.parametrize(("turn", "yaw", "across"), [(0.5, 0.5, 0.03), (1.2, 1.2 - np.pi / 2, 0.06), (0.005, 0.0, 0.03)])
def test_a_turned_box_is_gripped_across_its_faces(turn: float, yaw: float, across: float) -> None:
    """A cereal box (12 x 6 cm) a set-down left turned about the vertical is
    approached square to the face nearest facing the robot, the fingers
    across the box's width that way; under a degree counts as straight."""
    import pybullet as pb

    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "cereal box", "category": "cereal", "on": "table", "position": [0.5, 0.0, 0.86]}]})
    scene = Scene(w, planning=True)
    try:
        pos, _ = scene.pose("cereal box")
        scene.set_pose("cereal box", pos, pb.getQuaternionFromEuler([0.0, 0.0, turn]))
        g = grasp_for(scene, "cereal box")
        assert g.side and g.yaw == pytest.approx(yaw, abs=1e-6)
        assert g.width == pytest.approx(2 * across - 0.004)
        ahead = np.array([np.cos(yaw), np.sin(yaw)])
        assert np.allclose(np.asarray(g.pos[:2]) - np.asarray(g.pre[:2]), 0.09 * ahead)  # the approach along it
    finally:
        scene.close()


@pytest.mark.slow
def test_the_check_opens_the_fingers_as_the_grasp_will() -> None:
    """A hand whose fingers a grasp left closed: the check opens them
    before the approach, as the execution does (planned closed, the
    fingers ran into the carton and no hand could take it)."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "milk carton", "category": "milk", "on": "table", "position": [0.55, 0.1, 0.82]}]})
    for c in controller(w):
        for hand in ("left", "right"):
            c.live.robot.set_fingers(hand, 0.0)
        c._snapshot = c.live.snapshot()
        v = InternalSimulator(c.feasibility).check(c.world(), ("milk carton", "grasp", "milk carton"))
        assert v.executable, v.reason


def test_a_side_grasp_may_come_from_the_objects_left_or_right_where_the_fingers_fit() -> None:
    """A carton (6.6 cm square) may also be taken from its left or right
    side; a cereal box (12 cm deep) only from the front, the fingers open 8
    cm at most."""
    from robot.geometry import grasp_variants, other_face

    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "milk carton", "category": "milk", "on": "table", "position": [0.55, 0.1, 0.82]},
        {"name": "cereal box", "category": "cereal", "on": "table", "position": [0.5, -0.2, 0.86]}]})
    scene = Scene(w, planning=True)
    try:
        milk = grasp_variants(scene, "milk carton")
        assert [round(g.yaw, 3) for g in milk] == [0.0, round(-np.pi / 2, 3), round(np.pi / 2, 3)]
        assert all(other_face(g, milk[0]) for g in milk[1:]) and all(g.side for g in milk)
        left = milk[1]
        assert left.pre[1] == pytest.approx(0.1 + 0.09) and left.pre[0] == pytest.approx(0.55)  # from the left
        assert len(grasp_variants(scene, "cereal box")) == 1
    finally:
        scene.close()


@pytest.mark.slow
def test_a_carton_beside_a_grill_is_taken_from_its_far_side() -> None:
    """Random layout cereal 8: a grill stands 5 cm to the carton's right,
    as high as the side-turned hand's lower edge at the grasp.  From the
    front, every arm pose of either hand and every base pose touches the
    grill (which no repair moves); from its left side the left hand takes
    it, and the verdict says so."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "fresh milk", "category": "milk", "on": "table", "position": [0.599, -0.007, 0.82]},
        {"name": "grill", "category": "toaster", "on": "table", "position": [0.554, -0.184, 0.8]}]})
    for c in controller(w):
        v = InternalSimulator(c.feasibility).check(c.world(), ("fresh milk", "grasp", "fresh milk"))
        assert v.executable, v.reason
        assert v.action is not None and v.action.hand == "left" and v.detail == "from its left side"


@pytest.mark.slow
def test_the_check_parks_an_arm_left_out_as_the_execution_will() -> None:
    """An arm a pause left out over the table goes back to rest before the
    other arm moves (`robot.skills.to_park`); the check plans that too, so
    the arm in the way is not there, and the grasp is done."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "cocacola", "category": "drink", "on": "table", "position": [0.5, -0.12, 0.82]}]})
    for c in controller(w):
        robot = c.live.robot
        q = solve_ik(robot, "left", (0.45, 0.0, 0.9), robot.ee_pose("left")[1], seeds=8)  # where the right hand goes
        assert q is not None
        robot.set_q("left", q)
        robot.drive("left", q)
        c._snapshot = c.live.snapshot()
        right = GroundAction(B("cocacola", "grasp", "cocacola"), "grasp", ("cocacola", "right", "table"), "right")
        from robot.skills import to_park
        assert to_park(c.live, right) == ("left",)
        assert c.feasibility.check(c.world(), right) is None
        out = perform(c, ("cocacola", "grasp", "cocacola"))
        assert out.ok, out.reason
        assert c.world().hand_holding("cocacola") == "right"
        assert float(np.max(np.abs(robot.q("left") - robot.arms["left"].rest))) < 0.1


def test_a_planned_path_keeps_clear_between_its_checked_states() -> None:
    """The right hand from rest to a carton on the left: the straight line
    is free at its 0.03 rad checks and OMPL's paths at their own, but a
    finger sweeps into the carton between them (the execution then shoves
    it).  The path the planner returns is free at every step the arm
    takes."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "tray", "category": "place", "on": "table", "position": [0.577, -0.271, 0.73]},
        {"name": "strawberry milk", "category": "milk", "on": "table", "position": [0.55, 0.236, 0.82]}]})
    scene = Scene(w, planning=True)
    try:
        arm = scene.robot.arms["right"]
        scene.robot.set_fingers("right", 0.08)  # open for the grasp, as the execution opens them
        g = grasp_for(scene, "strawberry milk")
        free = get_collision_fn(scene, "right")
        goal = solve_ik(scene.robot, "right", g.pre, g.orn, seeds=8, collision_fn=free, seed_q=arm.rest)
        assert goal is not None
        result = MotionPlanner(scene).plan("right", goal)
        assert result.ok, result.reason
        steps = [q for a, b in itertools.pairwise(result.path) for q in get_extend_fn(0.005)(a, b)]
        assert not any(free(q) for q in steps)
    finally:
        scene.close()


def test_the_second_try_checks_its_edges_as_densely_as_a_path_is_accepted() -> None:
    """When OMPL's first path grazes something between its checks, the
    second plans at the acceptance check's step (`robot.motion.DENSE`):
    coarser, its rope shortcuts grazed a milk carton at every try, and the
    arm could not go home (random layout experiment1 22)."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": []})
    scene = Scene(w, planning=True)
    try:
        planner = MotionPlanner(scene)
        for hand, arm in scene.robot.arms.items():
            step = planner.fine[hand].resolution * float(np.linalg.norm(arm.upper - arm.lower))
            assert step <= DENSE + 1e-12, f"{hand}: OMPL's edges checked every {step:.4f} rad"
    finally:
        scene.close()


def test_an_arm_may_move_off_what_it_starts_against_but_not_into_it() -> None:
    """A move that starts beside an object (within its clearance, or
    touching it) may leave it, each link no nearer than it starts: it is
    not allowed outright.  The arm carrying a carton had swept through the
    cereal box it started beside (random layout cereal 36)."""
    w = world([{"name": "cereal box", "category": "cereal", "on": "table", "position": [0.5, 0.1, 0.83]}])
    scene = Scene(w, planning=True)
    try:
        robot = scene.robot
        inside = solve_ik(robot, "left", scene.position("cereal box"), robot.ee_pose("left")[1], seeds=8)
        assert inside is not None
        assert get_collision_fn(scene, "left")(inside)
        # from rest, far from the box: starting "against" it allows no way through it
        robot.set_q("left", robot.arms["left"].rest)
        assert get_collision_fn(scene, "left", ignore_labels={"cereal box"})(inside)
        # from inside it: it may stay and move off
        robot.set_q("left", inside)
        from_inside = get_collision_fn(scene, "left", ignore_labels={"cereal box"})
        assert not from_inside(inside)
        assert not from_inside(robot.arms["left"].rest)
    finally:
        scene.close()


def test_the_planning_copy_collides_with_what_the_live_hand_let_go_of() -> None:
    """A hand passes through what it holds; once it has let go and drawn
    clear, the object is solid again, in the live scene and in the planning
    copy, so a path is never planned through it (the arm would shove it)."""
    w = world([{"name": "orange juice", "category": "drink", "on": "table", "position": [0.55, -0.3, 0.8]}])
    for c in controller(w):
        live, plan = c.live, c.planning.scene
        live.attach("right", "orange juice")
        plan.apply(live.snapshot())
        assert live.ghosts == plan.ghosts == {("right", "orange juice")}
        live.detach("right")
        live.step()  # the hand at rest is far from it: solid again
        plan.apply(live.snapshot())
        assert live.ghosts == plan.ghosts == set()
        ee, _ = plan.robot.ee_pose("right")
        plan.set_pose("orange juice", ee, (0.0, 0.0, 0.0, 1.0))
        assert get_collision_fn(plan, "right")(plan.robot.q("right"))
        # a what-if grasp in the planning copy (the internal simulator's) leaves no pair behind
        live.set_pose("orange juice", (0.55, -0.3, 0.8), (0.0, 0.0, 0.0, 1.0))
        c.step()
        ga = ground(w, B("orange juice", "grasp", "orange juice"))
        assert isinstance(ga, GroundAction) and c.feasibility.check(w, ga) is None
        assert plan.ghosts == set()


@pytest.mark.slow
def test_the_perceived_world_is_read_again_only_when_something_moved() -> None:

    for c in controller(example("obstruction")[0]):
        for _ in range(30):
            c.step()
            assert c.world() == read_world(c.live, c.perception.known())  # the memo never answers stale
        first, reads = c.world(), c.perception.reads
        assert c.world() is first and c.perception.reads == reads  # nothing moved: no new read
        name = next(iter(c.live.bodies))
        x, y, z = c.live.position(name)
        c.live.set_pose(name, (x, y + 0.03, z), c.live.pose(name)[1])
        moved = c.world()
        assert moved is not first and c.perception.reads == reads + 1
        assert moved == read_world(c.live, c.perception.known()) != first


def test_a_look_at_a_scene_drawn_the_same_renders_nothing_new() -> None:
    """A render costs about 50 ms and the robot looks every few seconds
    while it waits: where nothing moved, the camera's last mask stands;
    where anything did (an object, an arm), it renders again and sees what
    a fresh render sees."""
    from robot.perception import Perception

    for c in controller(example("obstruction")[0]):
        seeing = c.perception
        first, renders = seeing.look(), seeing.renders
        assert seeing.look() == first and seeing.renders == renders
        name = next(iter(c.live.bodies))
        x, y, z = c.live.position(name)
        c.live.set_pose(name, (x, y + 0.03, z), c.live.pose(name)[1])
        again = seeing.look()
        assert seeing.renders == renders + 1
        assert again == Perception(c.live).look()
        c.live.robot.set_q("right", c.live.robot.q("right") + 0.2)
        seeing.look()
        assert seeing.renders == renders + 2


def test_the_planning_worker_gives_way_at_each_collision_check_while_the_tick_holds_the_foreground() -> None:
    from robot.primitive_planning import Planned

    for c in controller(example("obstruction")[0]):
        def job(scene: Scene) -> Planned:
            check = get_collision_fn(scene, "left")
            for _ in range(5):
                check(scene.robot.q("left"))
            return Planned([])

        c.planning.run_now(c.snapshot(), job)
        assert c.foreground.waits == 0
        with c.foreground.hold():
            c.planning.run_now(c.snapshot(), job)
        assert c.foreground.waits == 5


def test_what_the_hand_let_go_is_known_where_it_was_put_until_it_moves() -> None:
    """The robot knows where it set something down even where the head
    camera cannot see it (a far corner the arm at rest hides: random layout
    experiment1 6 set a toy aside there and then could not find it); once
    it moves, it must be seen again."""
    w = world([{"name": "orange juice", "category": "drink", "on": "table", "position": [0.55, -0.3, 0.8]}])
    for c in controller(w):
        live = c.live
        live.attach("right", "orange juice")
        live.set_pose("orange juice", (0.75, -0.45, 0.8), (0.0, 0.0, 0.0, 1.0))
        c.perception.seen.clear()  # never seen where it is now
        assert "orange juice" in c.perception.known()  # held
        live.detach("right")
        assert "orange juice" in c.perception.known(), "let go here: known here"
        live.set_pose("orange juice", (0.75, -0.35, 0.8), (0.0, 0.0, 0.0, 1.0))
        assert "orange juice" not in c.perception.known(), "moved out of sight: not known until seen"


@pytest.mark.slow
def test_a_toy_box_beyond_the_arms_is_reached_by_moving_the_base() -> None:
    """The arms reach about 0.62 m ahead of the stand pose; a box at 0.84 m
    is thrown into after the base moves toward the table (the verdict says
    where), and the next check starts from there."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "red arc toy", "category": "toy", "on": "table", "position": [0.5, -0.2, 0.75]},
        {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.84, -0.2, 0.75]}]})
    for c in controller(w):
        sim = InternalSimulator(c.feasibility)
        run(c, ("red arc toy", "grasp", "red arc toy"))
        verdict = sim.check(c.world(), ("red arc toy", "throw", "toy box a"))
        assert verdict.executable and verdict.detail.startswith("the base 0."), verdict
        assert "toward the table" in verdict.detail, verdict.detail
        run(c, ("red arc toy", "throw", "toy box a"))
        assert c.live.base_shift()[0] > 0.1 and c.holding() == {}
        assert c.truth().get("red arc toy").in_ == "toy box a"


@pytest.mark.slow
def test_an_object_no_base_pose_brings_within_reach_says_so() -> None:
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "soda", "category": "drink", "on": "table", "position": [0.98, 0.0, 0.8]}]})
    for c in controller(w):
        verdict = InternalSimulator(c.feasibility).check(c.world(), ("soda", "grasp", "soda"))
        assert not verdict.executable and verdict.reason is not None
        assert "no base pose at the table brings it within reach" in verdict.reason.message, verdict.reason
        assert c.live.base_shift() == (0.0, 0.0)


@pytest.mark.slow
def test_a_grasp_takes_the_hand_that_can_also_throw() -> None:
    """The left hand is preferred, but from it the box at the right front
    corner is out of reach: the right hand takes the toy."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "red arc toy", "category": "toy", "on": "table", "position": [0.5, 0.1, 0.75]},
        {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.6, -0.5, 0.75]}]})
    for c in controller(w):
        sim = InternalSimulator(c.feasibility)
        grasp, throw = B("red arc toy", "grasp", "red arc toy"), B("red arc toy", "throw", "toy box a")
        assert sim.check(c.world(), grasp, "left").action.hand == "left"  # type: ignore[union-attr]
        v = sim.check(c.world(), grasp, "left", then=throw)
        assert v.executable and v.action is not None and v.action.hand == "right", v


@pytest.mark.slow
def test_the_follow_up_check_starts_from_the_grasp_its_check_planned() -> None:
    """A grasp's check keeps the planning scene it reached; checking what
    the hand does next starts from there (the grasp is planned once) and
    judges as a fresh plan of the grasp would: the left hand cannot throw
    into the box at the right front corner, the right hand can."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "red arc toy", "category": "toy", "on": "table", "position": [0.5, 0.1, 0.75]},
        {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.6, -0.5, 0.75]}]})
    for c in controller(w):
        now = c.world()
        for hand in ("left", "right"):
            grasp = ground(now, B("red arc toy", "grasp", "red arc toy"), hand)
            after = held_after(now, "red arc toy", hand)
            assert isinstance(grasp, GroundAction) and after is not None
            throw = ground(after, B("red arc toy", "throw", "toy box a"), hand)
            assert isinstance(throw, GroundAction)
            assert c.feasibility.check(now, grasp) is None
            kept = c.feasibility.check_then(now, grasp, throw, move_base=False)
            c.feasibility._grasped.clear()  # what a check on another snapshot finds
            fresh = c.feasibility.check_then(now, grasp, throw, move_base=False)
            assert (kept and kept.message) == (fresh and fresh.message), (hand, kept, fresh)
            assert (fresh is None) == (hand == "right"), (hand, fresh)


@pytest.mark.slow
def test_a_top_grasp_turned_a_quarter_clears_a_box_wall() -> None:
    """The default top grasp of the toy runs into the toy box beside it;
    the same grasp turned about the vertical does not, and the execution
    takes the turned one the check chose."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "green cylinder toy", "category": "toy", "on": "table", "position": [0.562, 0.236, 0.745]},
        {"name": "toy box c", "category": "toy box", "on": "table", "position": [0.629, 0.402, 0.78]},
        {"name": "blue cylinder toy", "category": "toy", "on": "table", "position": [0.453, 0.19, 0.745]}]})
    for c in controller(w):
        from robot.geometry import grasp_variants
        assert len(grasp_variants(c.live, "green cylinder toy")) == 2 and len(grasp_variants(c.live, "toy box c")) == 1
        v = InternalSimulator(c.feasibility).check(c.world(), ("green cylinder toy", "grasp", "green cylinder toy"))
        assert v.executable, v
        assert c.live.grasp_chosen == {"green cylinder toy": 1}
        run(c, ("green cylinder toy", "grasp", "green cylinder toy"))
        assert "green cylinder toy" in c.holding().values()


def test_a_footprint_is_the_objects_rectangle_not_its_circle() -> None:
    """A tray is 28 x 44 cm: a pepper fits 6 cm beside its short side,
    well inside the circle around it, but not on its corner."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "tray", "category": "place", "on": "table", "position": [0.55, 0.0, 0.73]}]})
    s = Scene(w, planning=True)
    try:
        half = s.shapes["tray"].half
        assert s.is_free((0.55, half[1] + 0.06), 0.03, ())  # beside it: 3 cm of room and the 1.5 cm margin
        assert not s.is_free((0.55, half[1] + 0.03), 0.03, ())
        assert not s.is_free((0.55 + half[0], half[1]), 0.03, ())  # on its corner
        assert s.is_free((0.55, half[1] + 0.03), 0.03, ("tray",))  # what is ignored takes no room
    finally:
        s.close()


def test_a_straight_move_blocked_at_its_end_takes_its_first_free_fallback() -> None:
    """A retreat that cannot end where it was asked to (here: inside a can)
    ends at the first fallback that is free; with none free, the first
    end's reason stands."""
    from robot.primitive_planning import Planning, plan_primitive
    from robot.skills import Line

    w = world([{"name": "cocacola", "category": "drink", "on": "table", "position": [0.5, 0.25, 0.82]}])
    scene = Scene(w, planning=True)
    planning = Planning(scene, lambda: 0.0)
    try:
        g = grasp_for(scene, "cocacola")
        q = solve_ik(scene.robot, "left", g.pre, g.orn, seeds=8)
        assert q is not None
        scene.robot.set_q("left", q)
        inside, free = g.pos, (g.pre[0] - 0.03, g.pre[1], g.pre[2] + 0.03)
        blocked = plan_primitive(planning, Line("left", inside, g.orn, fallbacks=(inside,)))(scene)
        assert blocked.reason is not None and "blocked by cocacola" in blocked.reason.message
        moved = plan_primitive(planning, Line("left", inside, g.orn, fallbacks=(inside, free)))(scene)
        assert moved.reason is None, moved.reason
        scene.robot.set_q("left", moved.trajectory[-1])
        assert np.allclose(scene.robot.ee_pose("left")[0], free, atol=0.005)
    finally:
        planning.close()


@pytest.mark.slow
def test_an_object_set_aside_for_a_grasp_goes_out_of_the_arms_way() -> None:
    """A tall bottle beside the way to a milk carton on a crowded table (a
    drop left the carton far out): the check remembers where the arm was
    when it ran into the bottle, the bottle is set aside out of that space,
    and the grasp is possible after one set-aside.  The set-aside spots
    only kept clear of the hand's corridor, and the bottle went down 20 cm
    behind the hand, in the forearm's way."""
    from robot.geometry import in_an_arms_way

    w = world([{"name": "milk carton", "category": "milk", "on": "table", "position": [0.758, -0.145, 0.82]},
               {"name": "blue bottle", "category": "container", "on": "table", "position": [0.6528, -0.0328, 0.8]},
               {"name": "pepper", "category": "shaker", "on": "table", "position": [0.738, -0.47, 0.77]},
               {"name": "cereal box", "category": "cereal", "on": "table", "position": [0.569, -0.3535, 0.85]},
               {"name": "bowl", "category": "bowl", "on": "table", "position": [0.4985, 0.1043, 0.76]}])
    for c in controller(w):
        sim = InternalSimulator(c.feasibility)
        first = sim.check(c.world(), ("milk carton", "grasp", "milk carton"))
        assert not first.executable and first.reason is not None and "blue bottle" in first.reason.message
        assert in_an_arms_way(c.live, "blue bottle", c.live.position("blue bottle")[:2])
        run(c, ("blue bottle", "grasp", "blue bottle"), ("blue bottle", "move", "table"),
            ("blue bottle", "locate", "table"), ("blue bottle", "release", "blue bottle"))
        after = sim.check(c.world(), ("milk carton", "grasp", "milk carton"))
        assert after.executable, after.reason
        run(c, ("milk carton", "grasp", "milk carton"))
        assert "milk carton" not in c.live.keep_clear  # taken: nothing to keep clear for it


def test_a_carry_goes_where_its_check_chose_and_a_vetoed_spot_is_chosen_again_elsewhere() -> None:
    """The check of `X move table` picks the spot; the execution carries X
    there (not to a spot it would pick again from a scene a few millimetres
    different); once the arm fails at it, the next choice is another."""
    from robot.spots import VETO_RADIUS, carry_spot

    w = world([{"name": "salt", "category": "shaker", "on": "table", "position": [0.5, -0.2, 0.78]},
               {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, 0.1, 0.76]}])
    for c in controller(w):
        run(c, ("salt", "grasp", "salt"))
        sim = InternalSimulator(c.feasibility)
        assert sim.check(c.world(), ("salt", "move", "table")).executable
        chosen = c.live.spot_chosen["salt"]
        action = GroundAction(B("salt", "move", "table"), "move-to-table", ("salt", "right", "table"), "right")
        rng = np.random.default_rng(0)
        assert carry_spot(c.live, action, rng) == chosen
        c.live.spot_vetoes["salt"] = [c.live.spot_chosen.pop("salt")]
        assert np.hypot(*np.subtract(carry_spot(c.live, action, rng), chosen)) >= VETO_RADIUS


def test_a_carry_with_no_spot_left_on_the_table_says_so() -> None:
    """Every spot of the table ruled out for the held salt (an arm failed
    with it there): the check says no free spot is left, not why a motion
    failed at the spot search's last resort, the table's middle (a bowl on
    a full table was said to collide with a soda standing there).  Before
    that, a carry the check accepts also sets the salt down at its spot."""
    from robot.tables import TABLE_HALF, TABLE_X

    w = world([{"name": "salt", "category": "shaker", "on": "table", "position": [0.5, -0.2, 0.78]},
               {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, 0.0, 0.76]}])
    for c in controller(w):
        run(c, ("salt", "grasp", "salt"))
        sim = InternalSimulator(c.feasibility)
        carry = sim.check(c.world(), ("salt", "move", "table"))
        assert carry.executable, carry.reason
        run(c, ("salt", "move", "table"))
        down = sim.check(c.world(), ("salt", "locate", "table"))
        assert down.executable, down.reason
        c.live.spot_chosen.pop("salt", None)
        c.live.spot_vetoes["salt"] = [(float(x), float(y))
                                      for x in np.arange(TABLE_X - TABLE_HALF[0], TABLE_X + TABLE_HALF[0] + 0.05, 0.05)
                                      for y in np.arange(-TABLE_HALF[1], TABLE_HALF[1] + 0.05, 0.05)]
        full = sim.check(c.world(), ("salt", "locate", "table"))
        assert not full.executable and full.reason is not None, c.live.spot_chosen
        assert "no free spot left on the table for 'salt'" in full.reason.message, full.reason.message


def test_an_arm_whose_grasp_was_interrupted_leaves_its_object_where_it_stands() -> None:
    """A pause can come after the fingers close on a toy, before it is
    held.  The next behaviour draws that arm back to rest: its fingers open
    first, so the toy is not dragged along unheld (random layout
    experiment1 30: into a milk carton and off the table)."""
    w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "red square toy", "category": "toy", "on": "table", "position": [0.53, 0.02, 0.745]},
        {"name": "milk", "category": "milk", "on": "table", "position": [0.46, 0.3, 0.82]}]})
    for c in controller(w):
        from robot.skills import Fingers
        ex = start(c, ("red square toy", "grasp", "red square toy"))
        for _ in range(3000):
            ex.update()
            c.step()
            if isinstance(ex.current, Fingers) and ex.current.width < 0.07 and ex._t > 0.2:
                break
        else:
            pytest.fail("the fingers never closed on the toy")
        before = c.live.position("red square toy")
        ex.cancel()
        assert "red square toy" not in c.holding().values()
        out = perform(c, ("milk", "grasp", "milk"))
        assert out.ok, out.reason
        after = c.live.position("red square toy")
        assert np.linalg.norm(np.subtract(after, before)) < 0.02, f"the toy went from {before} to {after}"


@pytest.mark.slow
def test_a_set_aside_goes_where_its_hand_reaches_out_of_the_way() -> None:
    """A soda in front of an apple juice, the table's right half taken by a
    toaster, a coke and the juice's approach (random layout drinks 17): no
    spot in the right hand's band keeps every rule, and the spots sampled
    on the far left are beyond that hand.  The set-aside goes where the
    hand reaches, still out of the juice's way (the soda had gone down in
    front of it again, at every repair)."""
    w = world([{"name": "red cup", "category": "container", "on": "table", "position": [0.471, 0.23, 0.77]},
               {"name": "brown pot", "category": "pot", "on": "table", "position": [0.562, 0.384, 0.78]},
               {"name": "cocacola", "category": "drink", "on": "table", "position": [0.503, 0.057, 0.82]},
               {"name": "soda", "category": "drink", "on": "table", "position": [0.452, -0.067, 0.82]},
               {"name": "apple juice", "category": "drink", "on": "table", "position": [0.574, -0.147, 0.82]},
               {"name": "toaster", "category": "toaster", "on": "table", "position": [0.581, -0.324, 0.8]}])
    for c in controller(w):
        sim = InternalSimulator(c.feasibility)
        first = sim.check(c.world(), ("apple juice", "grasp", "apple juice"))
        assert not first.executable and first.reason is not None and "soda" in first.reason.message
        run(c, ("soda", "grasp", "soda"), ("soda", "move", "table"), ("soda", "locate", "table"),
            ("soda", "release", "soda"))
        after = sim.check(c.world(), ("apple juice", "grasp", "apple juice"))
        assert after.executable or (after.reason is not None and "soda" not in after.reason.objects), after.reason


def test_two_objects_that_each_stand_on_the_other_read_as_a_world() -> None:
    """A tray and a plate pushed into each other at the same height: the poses
    say each stands on the other, and the world read from them looped (a
    fuzzed run crashed in perception); the lower one stands on the table."""
    plate = {"name": "white plate", "category": "plate", "on": "table", "position": [0.5, -0.25, 0.75]}
    scene = Scene(world([TRAY, plate]), "w.yaml")
    try:
        (x, y, z), orn = scene.pose("tray")
        scene.set_pose("white plate", (x + 0.03, y, z + 0.001), orn)
        w = read_world(scene, ["tray", "white plate"])
        assert {w.table_of("tray"), w.table_of("white plate")} == {"table"}
        assert "table" in (w.get("tray").on, w.get("white plate").on)
    finally:
        scene.close()

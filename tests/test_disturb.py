"""Faults at any moment (the disturbance fuzzer's fast part): whatever is
done to what the robot handles, the run never crashes and loses nothing,
and the task completes wherever the object stays on the table."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bt_exec.runner import ScenarioRunner
from bt_exec.scenario import Scenario, ScenarioError, load_scenario
from core.ports import MemoryPort

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from bench.disturb import Case, run_case, verdict  # noqa: E402

GRASP = "red triangle toy grasp red triangle toy"  # starts at about 1 s and takes about 2.8 s
THROW = "red triangle toy throw toy box a"  # starts at about 4 s and takes about 4.2 s


@pytest.fixture(scope="module")
def memory() -> MemoryPort:
    from memory.episodic import EpisodicMemory
    return EpisodicMemory.load()


@pytest.mark.slow
@pytest.mark.parametrize(("moment", "fault", "trigger", "delay", "want"), [
    ("approach", "move", GRASP, 1.0, "completed"),   # moved while the hand approaches: grasped where it is now
    ("grasp", "remove", GRASP, 2.2, "clean stop"),   # taken away inside the grasp window (once a KeyError)
    ("carry", "drop", THROW, 1.0, "completed"),      # slips onto the table: grasped again and thrown
    ("carry", "move", THROW, 2.5, "completed"),      # taken out of the box just after the throw let go
])
def test_a_fault_while_the_robot_handles_an_object(moment: str, fault: str, trigger: str, delay: float, want: str,
                                                  memory: MemoryPort) -> None:
    row = run_case(Case("toys", "red triangle toy", moment, fault, trigger, delay), memory)
    assert row["triggered"], row
    assert verdict(row) == want, row


def _with(timeline: list[dict[str, Any]]) -> Scenario:
    base = load_scenario(ROOT / "scenarios" / "toys.yaml")
    data = base.model_dump(by_alias=True, exclude_defaults=True)
    data["timeline"] = [*data["timeline"], *timeline]
    return Scenario.model_validate(data)


@pytest.mark.slow
def test_an_object_appears_in_the_approach_corridor_and_progress_events_fire_once(memory: MemoryPort) -> None:
    scenario = _with([{"after": {"started": GRASP}, "delay": 0.2,
                       "disturbance": {"add": "yellow arc toy", "category": "toy", "to": [0.45, -0.25]}},
                      {"after": {"finished": "green arc toy throw toy box b"},
                       "disturbance": {"move": "red triangle toy", "onto": "toy box c"}}])
    runner = ScenarioRunner(scenario, "toys+faults", memory=memory)
    try:
        report = runner.run()
    finally:
        runner.close()
    faults = runner.log.of("disturbance")
    assert [e["text"] for e in faults] == [
        "yellow arc toy (toy) appears at [0.450, -0.250] on table",
        "red triangle toy moved onto toy box c (it is in toy box c)"], faults
    lost = [e for e in report.expectations if e.get("check") == "nothing lost"]
    assert lost and all(e["ok"] for e in lost), lost
    assert "red triangle toy throw toy box a" in report.behaviours_executed


def test_faults_are_checked_against_the_scene_before_the_run(memory: MemoryPort) -> None:
    off = _with([{"at": 1, "disturbance": {"add": "red bowl", "category": "bowl", "to": [0.2, 0.0]}}])
    with pytest.raises(ScenarioError, match=r"off table 'table'; expected x in"):
        ScenarioRunner(off, "off.yaml", memory=memory)


def test_a_spot_taken_when_a_fault_fires_is_the_nearest_free_one_not_bad_input(memory: MemoryPort) -> None:
    """A fault may name a spot something stands on at the start, since that
    may be in the robot's hand by the time it fires (`after` a grasp); one
    that finds it taken as it fires goes beside it, and says so."""
    from core.faults import Fault, FaultKind
    from robot.controller import RobotController

    taken = _with([{"at": 1, "disturbance": {"move": "green arc toy", "to": [0.45, 0.45]}},  # the blue toy's spot
                   {"at": 2, "disturbance": {"add": "red bowl", "category": "bowl", "to": [0.45, 0.45]}}])
    ScenarioRunner(taken, "taken.yaml", memory=memory).close()  # accepted
    c = RobotController(taken.world)
    try:
        for fault in (Fault(FaultKind.MOVE, "green arc toy", to=(0.45, 0.45)),
                      Fault(FaultKind.ADD, "red bowl", category="bowl", to=(0.45, 0.45))):
            said = c.disturber.apply(fault)
            assert said.endswith("(the nearest free spot to [0.45, 0.45])"), said
            name = fault.name
            (x, y, _), (bx, by, _) = c.live.position(name), c.live.position("blue square toy")
            (sx, sy, _), (tx, ty, _) = c.live.shapes[name].half, c.live.shapes["blue square toy"].half
            assert abs(x - bx) >= sx + tx - 0.002 or abs(y - by) >= sy + ty - 0.002, (name, x, y, bx, by)
    finally:
        c.close()


@pytest.mark.slow
def test_a_second_command_mid_task_never_undoes_work(memory: MemoryPort) -> None:
    """The issue's case: the same request again while the second toy is in
    hand.  The first toy stays in its box, the second is finished first, and
    every toy is thrown once."""
    scenario = _with([{"after": {"started": "green arc toy grasp green arc toy"}, "delay": 1.0,
                       "command": "Could you tidy up the toys into their boxes, please?"}])
    runner = ScenarioRunner(scenario, "toys twice", memory=memory)
    try:
        report = runner.run()
    finally:
        runner.close()
    throws = [b for b in report.behaviours_executed if " throw " in b]
    assert throws == ["red triangle toy throw toy box a", "green arc toy throw toy box b",
                      "blue square toy throw toy box c"], report.behaviours_executed
    assert report.success, [e for e in report.expectations if not e["ok"]]
    dropped = [e for e in runner.ctx.scheduler.events if str(e.kind) == "dropped"]
    assert any("already done" in e.detail for e in dropped) and any("in progress" in e.detail for e in dropped), \
        [e.detail for e in dropped]


@pytest.mark.parametrize(("holder", "category", "turn", "over", "lands"), [
    ("toy box a", "toy box", 0.0, (0.55, -0.3), "in toy box a"),   # an open box below: it falls in
    ("tray", "place", 0.0, (0.55, -0.3), "on tray"),               # a tray below: onto it
    ("toy box a", "toy box", 0.0, (0.55, 0.1), "on table"),        # beside the box: onto the table
    ("toy box a", "toy box", 0.7, (0.55, -0.22), "in toy box a"),  # a turned box: in, turned with it, off its walls
    ("toy box a", "toy box", 1.5, (0.55, -0.3), "on table"),       # a box on its side takes nothing in
])
def test_a_dropped_object_lands_on_what_is_below_the_hand(holder: str, category: str, turn: float,
                                                          over: tuple[float, float], lands: str) -> None:
    """Not the nearest free spot of the table whatever is below: an object
    let go over a box behind which it would be hidden lands in the box."""
    import pybullet as p

    from core.faults import Fault, FaultKind
    from robot.controller import RobotController
    from tests.conftest import world

    w = world([{"name": "red arc toy", "category": "toy", "on": "table", "position": [0.45, 0.3, 0.75]},
               {"name": holder, "category": category, "on": "table", "position": [0.55, -0.3, 0.75]}])
    c = RobotController(w)
    try:
        s = c.live
        pos, _ = s.pose(holder)
        s.set_pose(holder, pos, p.getQuaternionFromEuler([turn, 0.0, turn] if turn > 1 else [0.0, 0.0, turn]))
        s.attach("right", "red arc toy")
        s.set_pose("red arc toy", (*over, 0.95), (0.0, 0.0, 0.0, 1.0))
        said = c.disturber.apply(Fault(FaultKind.DROP, "red arc toy"))
        assert said.endswith(f"({'it is' if lands.startswith('in') else 'it stands'} {lands})"), said
        assert "right" not in s.held
        if lands.startswith("in"):
            (x, y, _), orn = s.pose("red arc toy")
            yaw = p.getEulerFromQuaternion(orn)[2]
            lx = math.cos(turn) * (x - pos[0]) + math.sin(turn) * (y - pos[1])
            ly = -math.sin(turn) * (x - pos[0]) + math.cos(turn) * (y - pos[1])
            inner = s.shapes[holder].half[0] - s.shapes[holder].wall - s.shapes["red arc toy"].half[0]
            assert abs(yaw - turn) < 1e-3 and max(abs(lx), abs(ly)) <= inner + 1e-6, (x, y, yaw)
        c.step()
        assert (s.inside_of("red arc toy") == holder) == lands.startswith("in"), (said, s.position("red arc toy"))
    finally:
        c.close()


def test_a_dropped_object_lands_beside_what_is_in_the_box_already() -> None:
    from core.faults import Fault, FaultKind
    from robot.controller import RobotController
    from tests.conftest import world

    w = world([{"name": "red arc toy", "category": "toy", "on": "table", "position": [0.45, 0.3, 0.75]},
               {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.55, -0.3, 0.75]},
               {"name": "blue arc toy", "category": "toy", "in": "toy box a"}])
    c = RobotController(w)
    try:
        s = c.live
        s.attach("right", "red arc toy")
        s.set_pose("red arc toy", (*s.position("blue arc toy")[:2], 0.95), (0.0, 0.0, 0.0, 1.0))
        said = c.disturber.apply(Fault(FaultKind.DROP, "red arc toy"))
        assert said.endswith("(it is in toy box a)"), said
        assert s.is_free(s.position("red arc toy")[:2], 0.0, ("red arc toy", "toy box a")), "it overlaps the other toy"
        c.step()
        assert s.inside_of("red arc toy") == s.inside_of("blue arc toy") == "toy box a"
    finally:
        c.close()


def test_looking_around_from_a_moved_base_also_looks_from_the_stand_pose() -> None:
    """With the base moved toward and along the table, the arm at rest
    hides the table's near corner on the other side; the look over the
    tables that follows a failure also looks from the stand pose, so an
    object that slipped there is found, and the base stays where it was."""
    from robot.controller import RobotController
    from tests.conftest import world

    toy = "red triangle toy"
    w = world([{"name": toy, "category": "toy", "on": "table", "position": [0.587, -0.518, 0.75]},
               {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.92, 0.0, 0.75]}])
    c = RobotController(w)
    try:
        robot, table = c.live.robot, c.live.current_table()
        moved = (*table.to_world(0.24, 0.2), robot.pose[2])
        robot.place(moved)
        robot.set_q("right", robot.arms["right"].rest + 0.1)
        arms, torso = {h: robot.q(h).copy() for h in robot.arms}, robot.torso_yaw
        c.perception.seen.clear()
        robot.look_at(c.live.position(toy))
        assert toy not in c.perception.look()  # hidden from here, even looked at
        c.perception.look_around()
        assert toy in c.perception.seen and toy in c.perception.known()
        assert robot.pose == moved and c.live.base_shift() == (0.24, 0.2)
        assert robot.torso_yaw == torso and all(np.array_equal(robot.q(h), q) for h, q in arms.items())
    finally:
        c.close()


def test_a_dropped_object_taller_than_the_box_below_lands_beside_it() -> None:
    from core.faults import Fault, FaultKind
    from robot.controller import RobotController
    from tests.conftest import world

    w = world([{"name": "milk carton", "category": "milk", "on": "table", "position": [0.45, 0.3, 0.75]},
               {"name": "red bowl", "category": "bowl", "on": "table", "position": [0.55, -0.3, 0.75]}])
    c = RobotController(w)
    try:
        c.live.attach("right", "milk carton")
        c.live.set_pose("milk carton", (0.55, -0.3, 1.0), (0.0, 0.0, 0.0, 1.0))
        said = c.disturber.apply(Fault(FaultKind.DROP, "milk carton"))
        assert said.endswith("(it stands on table)"), said
    finally:
        c.close()


@pytest.mark.slow
def test_an_object_that_slips_at_its_set_down_is_not_left_between_the_fingers(memory: MemoryPort) -> None:
    """The chocolate milk slips as the hand sets it on the tray: it lands on
    the tray clear of the fingers, not between them, where the arm's next
    motion dragged it off the table."""
    row = run_case(Case("tidy_named", "chocolate milk", "set down", "drop", "chocolate milk locate tray", 0.69), memory)
    assert row["triggered"] and verdict(row) == "completed", row

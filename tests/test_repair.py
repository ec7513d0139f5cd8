from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from core.actions import GroundAction
from core.errors import EngineNotFoundError
from core.language import Behaviour
from core.reasons import Reason, ReasonKind
from planning.domain import load_domain
from planning.engines import get_engine
from planning.grounding import ground
from planning.problem import build_problem, relevant_items
from planning.pyperplan_ff import compile_for_pyperplan
from planning.repair import RepairPlanner, RepairStatus, learn
from tests.conftest import example, world

ENGINES = ["pyperplan", "fast-downward"]
SET_PEPPER_ASIDE = [("pepper", "grasp", "pepper"), ("pepper", "move", "table"),
                    ("pepper", "locate", "table"), ("pepper", "release", "pepper")]


@pytest.fixture(scope="module", params=ENGINES)
def planner(request: pytest.FixtureRequest) -> RepairPlanner:
    return RepairPlanner(request.param)


def test_obstruction_sets_the_blocker_aside(planner: RepairPlanner) -> None:
    w, b = example("obstruction")
    r = planner.repair(w, b)
    assert r.status is RepairStatus.REPAIRED and r.valid
    assert list(r.plan or ()) == SET_PEPPER_ASIDE


def test_other_table_drives_there_first(planner: RepairPlanner) -> None:
    w, b = example("other_table")
    r = planner.repair(w, b)
    assert r.status is RepairStatus.REPAIRED and r.valid
    assert list(r.plan or ()) == [("side table", "go", "side table"), *SET_PEPPER_ASIDE]


def test_both_hands_full_puts_one_object_down(planner: RepairPlanner) -> None:
    w, b = example("hands_full")
    r = planner.repair(w, b)
    assert r.status is RepairStatus.REPAIRED and r.valid and r.plan
    assert r.plan[-1].verb == "release"
    assert r.plan[-1].subject == w.held_by("right"), "the hand nearest the milk is the one freed"


def test_unsolvable_fails_cleanly(planner: RepairPlanner) -> None:
    w, b = example("unsolvable")
    r = planner.repair(w, b)
    assert r.status is RepairStatus.FAILED and r.plan is None
    assert "toaster" in r.reason


def test_missing_object_fails_with_reason() -> None:
    w, _ = example("obstruction")
    r = RepairPlanner().repair(w, ("spoon", "grasp", "spoon"))
    assert r.status is RepairStatus.FAILED and "'spoon' is not in the world" in r.reason


def test_unreachable_fails_without_search() -> None:
    w = world([{"name": "cup", "category": "container", "on": "table", "reachable_by": []}])
    r = RepairPlanner().repair(w, ("cup", "grasp", "cup"))
    assert r.status is RepairStatus.FAILED and "cannot reach" in r.reason


def test_geometric_obstruction_is_learned_and_repaired() -> None:
    w = world([{"name": "pepper", "category": "shaker", "on": "table"},
               {"name": "milk carton", "category": "milk", "on": "table"}])
    reason = Reason(ReasonKind.OBSTRUCTED, "obstructed by pepper", objects=("pepper",))
    r = RepairPlanner().repair(w, ("milk carton", "grasp", "milk carton"), reason)
    assert list(r.plan or ()) == SET_PEPPER_ASIDE


def test_a_hand_blocked_on_its_way_by_an_object_beside_is_repaired_by_setting_it_aside() -> None:
    w = world([{"name": "pepper", "category": "shaker", "on": "table"},
               {"name": "milk carton", "category": "milk", "on": "table"}])
    reason = Reason(ReasonKind.NO_PATH, "the right hand's straight move is blocked by pepper", objects=("pepper",),
                    hand="right")
    r = RepairPlanner().repair(w, ("milk carton", "grasp", "milk carton"), reason)
    assert list(r.plan or ()) == SET_PEPPER_ASIDE
    # blocked by nothing the robot can set aside: no repair, with the reason
    blocked = Reason(ReasonKind.NO_PATH, "the right hand's straight move is blocked by the other arm", hand="right")
    r = RepairPlanner().repair(w, ("milk carton", "grasp", "milk carton"), blocked)
    assert r.status is RepairStatus.FAILED and "the other arm" in r.reason


def test_a_set_down_blocked_by_an_object_on_the_way_sets_it_aside_with_the_free_hand(planner: RepairPlanner) -> None:
    """The held milk's set-down on the tray runs the left arm into a bottle
    (random layout experiment2 11).  The free hand sets the bottle aside on
    the table, never on the tray it blocked, and the milk stays in hand."""
    w = world([{"name": "tray", "category": "place", "on": "table"},
               {"name": "blue bottle", "category": "container", "on": "table"},
               {"name": "chocolate milk", "category": "milk", "hand": "left", "near": ["tray"]}])
    reason = Reason(ReasonKind.NO_PATH, "the left hand's straight move is blocked by blue bottle",
                    objects=("blue bottle",), hand="left")
    r = planner.repair(w, ("chocolate milk", "locate", "tray"), reason)
    assert r.status is RepairStatus.REPAIRED and r.valid
    assert list(r.plan or ()) == [("blue bottle", "grasp", "blue bottle"), ("blue bottle", "move", "table"),
                                  ("blue bottle", "locate", "table"), ("blue bottle", "release", "blue bottle")]
    # an obstruction of the tray for the left hand only: the right hand's set-down is not held up
    learned = learn(w, Behaviour("chocolate milk", "locate", "tray"), reason)
    assert learned.blockers_of("tray", "left") == ("blue bottle",) and learned.blockers_of("tray", "right") == ()


def test_what_the_holding_hand_cannot_take_where_it_goes_goes_on_in_the_other_hand(planner: RepairPlanner) -> None:
    """The toy box moved beyond the hand that holds the toy: set the toy
    down and grasp it again (the grasp's check picks the hand that can
    throw).  A toy in one hand and a cup in the other: the cup is set down,
    never thrown into the box to free the hand."""
    reason = Reason(ReasonKind.UNREACHABLE, "the left hand cannot get there: no arm pose reaches it", hand="left")
    w = world([{"name": "red arc toy", "category": "toy", "hand": "left"},
               {"name": "toy box a", "category": "toy box", "on": "table"}])
    r = planner.repair(w, ("red arc toy", "throw", "toy box a"), reason)
    assert r.status is RepairStatus.REPAIRED and r.valid and r.plan is not None
    assert [b.verb for b in r.plan][-2:] == ["release", "grasp"] and {b.subject for b in r.plan} == {"red arc toy"}
    w = world([{"name": "red arc toy", "category": "toy", "hand": "left"},
               {"name": "cup", "category": "container", "hand": "right"},
               {"name": "toy box a", "category": "toy box", "on": "table"}])
    r = planner.repair(w, ("red arc toy", "throw", "toy box a"), reason)
    assert r.status is RepairStatus.REPAIRED and r.plan is not None
    assert ("cup", "release", "cup") in r.plan and not any(b.verb == "throw" for b in r.plan)
    # neither hand reaches the box: no repair, with the reason
    w = world([{"name": "red arc toy", "category": "toy", "hand": "left"},
               {"name": "toy box a", "category": "toy box", "on": "table", "reachable_by": []}])
    r = planner.repair(w, ("red arc toy", "throw", "toy box a"), reason)
    assert r.status is RepairStatus.FAILED and "cannot reach 'toy box a'" in r.reason


def test_located_object_is_released_before_the_hand_is_needed() -> None:
    w = world([{"name": "red sprinkler", "category": "sprinkler", "hand": "right", "set_down": True},
               {"name": "cup", "category": "container", "hand": "left", "set_down": True},
               {"name": "salt", "category": "shaker", "on": "table"}])
    r = RepairPlanner().repair(w, ("salt", "grasp", "salt"))
    assert r.plan is not None and len(r.plan) == 1 and r.plan[0].verb == "release"


def test_time_limit_is_a_status() -> None:
    objects = [{"name": "milk", "category": "milk", "on": "table"}]
    cats = {"pepper": "shaker", "salt": "shaker", "sugar": "shaker", "ketchup": "squeezer",
            "mayonnaise": "squeezer", "coffee": "drink", "water": "drink", "soda": "drink"}
    names = list(cats)
    objects += [{"name": n, "category": c, "on": "table"} for n, c in cats.items()]
    w = world(objects, obstructions=[{"blocker": n, "target": "milk"} for n in names])
    r = RepairPlanner(timeout=0.02).repair(w, ("milk", "grasp", "milk"))
    assert r.status is RepairStatus.TIMEOUT and r.plan is None


def test_unknown_engine_lists_the_available_ones() -> None:
    with pytest.raises(EngineNotFoundError, match="available: pyperplan"):
        get_engine("ff-x")


def test_both_engines_accept_the_domain() -> None:
    from unified_planning.engines import CompilationKind  # noqa: F401
    from up_fast_downward import FastDownwardPDDLPlanner
    from up_pyperplan.engine import EngineImpl

    w, b = example("other_table")
    ga = ground(w, b)
    assert isinstance(ga, GroundAction)
    built = build_problem(load_domain(), w, relevant_items(w, ga.items))
    assert FastDownwardPDDLPlanner.supports(built.problem.kind)
    assert not EngineImpl.supports(built.problem.kind), "pyperplan itself reads STRIPS only"
    compiled, _ = compile_for_pyperplan(built.problem)
    assert EngineImpl.supports(compiled.kind)


def test_dump_pddl_writes_domain_and_problem(tmp_path: object) -> None:
    from pathlib import Path

    out = Path(str(tmp_path))
    w, b = example("obstruction")
    RepairPlanner(dump_pddl=out).repair(w, b)
    assert "(:action grasp" in (out / "domain.pddl").read_text()
    assert "o_pepper" in (out / "problem.pddl").read_text()


def test_domain_is_parsed_once() -> None:
    assert load_domain() is load_domain()


def test_behaviour_type_of_plan() -> None:
    w, b = example("obstruction")
    r = RepairPlanner().repair(w, b)
    assert all(isinstance(x, Behaviour) for x in r.plan or ())


@pytest.mark.parametrize(("edit", "words"), [
    # a domain that parses but whose actions the code cannot ground: it failed deep inside a check
    (lambda t: t.replace("(?x - item ?h - hand ?t - table)", "(?h - hand ?x - item ?t - table)", 1),
     ["the action 'grasp' takes (hand", "as the shipped domain declares it"]),
    (lambda t: t.replace("item table - thing)", "item desk - thing)").replace("- table)", "- desk)")
     .replace("- table ", "- desk "), ["takes (desk", "expected (table"]),
    (lambda t: t.replace(":effect (and (contains ?y ?x)))", ":effect (and (when (receptacle ?y) (contains ?y ?x))))", 1),
     ["conditional effects"]),
])
def test_a_domain_the_code_cannot_use_is_refused_when_read(edit: Any, words: list[str], tmp_path: Path) -> None:
    from core.errors import DomainError
    from planning.domain import DEFAULT_DOMAIN

    text = DEFAULT_DOMAIN.read_text(encoding="utf-8")
    edited = edit(text)
    assert edited != text
    path = tmp_path / "home.pddl"
    path.write_text(edited, encoding="utf-8")
    with pytest.raises(DomainError) as err:
        load_domain(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg and all(w in msg for w in words), msg


_REPAIR_20_TIMES = """
from planning.repair import RepairPlanner
from tests.conftest import example
w, b = example("obstruction")
planner = RepairPlanner("fast-downward")
print(sum(planner.repair(w, b).status.value == "repaired" for _ in range(20)))
"""


@pytest.mark.slow
def test_two_processes_repairing_with_fast_downward_at_once_each_get_their_plans(tmp_path: Path) -> None:
    """Fast Downward's translator writes its task to the working directory
    unless told otherwise; two processes that shared one (a batch's workers)
    read each other's task, and about one repair in fifteen said 'no plan'."""
    root = Path(__file__).resolve().parents[1]
    env = {"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"}
    procs = [subprocess.Popen([sys.executable, "-c", _REPAIR_20_TIMES], cwd=tmp_path, env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [o[0].strip() for o in outs] == ["20", "20"], [o[1][-500:] for o in outs]
    assert not (tmp_path / "output.sas").exists()


_SAME_IN_ANY_PROCESS = """
from core.reasons import Reason, ReasonKind
from core.world import World
from planning.repair import RepairPlanner
w = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
    {"name": "pepper", "category": "shaker", "on": "table"}, {"name": "salt", "category": "shaker", "on": "table"},
    {"name": "milk carton", "category": "milk", "on": "table"}]})
reason = Reason(ReasonKind.NO_PATH, "blocked by pepper and salt", objects=("pepper", "salt"), hand="right")
print(RepairPlanner().repair(w, ("milk carton", "grasp", "milk carton"), reason).pddl_plan)
"""


@pytest.mark.slow
def test_a_repair_is_the_same_in_every_process() -> None:
    """Python hashes strings differently in each process, and pyperplan
    broke ties in the order of sets of strings: two blockers set aside by
    the left hand in one process, by the right in another (a scenario run
    alone and in a batch worker then differed).  Four processes, four
    hash seeds, one plan."""
    root = Path(__file__).resolve().parents[1]
    plans = {subprocess.run([sys.executable, "-c", _SAME_IN_ANY_PROCESS], capture_output=True, text=True, check=True,
                            cwd=root, env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "PYTHONHASHSEED": str(seed)},
                            ).stdout.strip() for seed in (1, 2, 3, 4)}
    assert len(plans) == 1 and "grasp(o_pepper" in next(iter(plans)), plans


def _chain_world() -> Any:
    """The bowl stands in front of the soda, the soda in front of the ketchup."""
    return world([{"name": "ketchup", "category": "squeezer", "on": "table"},
                  {"name": "soda", "category": "drink", "on": "table"},
                  {"name": "bowl", "category": "bowl", "on": "table"}],
                 obstructions=[{"blocker": "bowl", "target": "soda"}, {"blocker": "soda", "target": "ketchup"}])


def _parts_overlap(plan: list[Behaviour]) -> bool:
    held: set[str] = set()
    for b in plan:
        if b.verb == "grasp":
            if held:
                return True
            held.add(b.subject)
        elif b.verb == "release":
            held.discard(b.subject)
    return False


def test_a_repair_sets_each_blocker_down_before_the_other_hand_grasps(planner: RepairPlanner) -> None:
    """Holding the bowl while the other hand sets the soda aside needs two
    free spots on the table where one after the other needs one (a full
    table ran out of room for the bowl, tray_of_three with the ketchup
    slipping)."""
    r = planner.repair(_chain_world(), ("ketchup", "grasp", "ketchup"))
    assert r.status is RepairStatus.REPAIRED and r.valid and r.plan
    assert [b.subject for b in r.plan if b.verb == "grasp"] == ["bowl", "soda"]
    assert not _parts_overlap(list(r.plan)), r.plan


def _plan(built: Any, *steps: tuple[str, ...]) -> Any:
    from unified_planning.plans import ActionInstance, SequentialPlan

    prob = built.problem
    pddl = {"left": "h_left", "right": "h_right", "table": "t_table"}
    return SequentialPlan([ActionInstance(prob.action(name), [prob.object(pddl.get(a) or built.names.to_pddl[a])
                                                              for a in args]) for name, *args in steps])


def test_an_interleaved_plan_is_put_in_order_only_where_that_order_is_valid() -> None:
    from planning.conditions import precondition_literals
    from planning.repair import goal_literals, one_hand_at_a_time, to_behaviours, validate

    w = _chain_world()
    ga = ground(w, Behaviour("ketchup", "grasp", "ketchup"))
    assert isinstance(ga, GroundAction)
    built = build_problem(load_domain(), w, relevant_items(w, ga.items), name="repair")
    for goal in goal_literals(built, precondition_literals(built, ga)):
        built.problem.add_goal(goal.node)
    interleaved = _plan(built, ("grasp", "bowl", "left", "table"), ("grasp", "soda", "right", "table"),
                        ("move-to-table", "soda", "right", "table"), ("locate-table", "soda", "right", "table"),
                        ("release", "soda", "right"), ("move-to-table", "bowl", "left", "table"),
                        ("locate-table", "bowl", "left", "table"), ("release", "bowl", "left"))
    assert validate(built, interleaved)
    assert to_behaviours(built, one_hand_at_a_time(built, interleaved)) == [
        ("bowl", "grasp", "bowl"), ("bowl", "move", "table"), ("bowl", "locate", "table"), ("bowl", "release", "bowl"),
        ("soda", "grasp", "soda"), ("soda", "move", "table"), ("soda", "locate", "table"), ("soda", "release", "soda")]

    # the soda stands in the way of the tray the bowl goes to: the bowl's part cannot end before the soda is moved
    w = world([{"name": "tray", "category": "place", "on": "table"},
               {"name": "soda", "category": "drink", "on": "table"},
               {"name": "bowl", "category": "bowl", "on": "table"}],
              obstructions=[{"blocker": "soda", "target": "tray"}])
    built = build_problem(load_domain(), w, ("tray", "soda", "bowl", "table"), name="repair")
    needed = _plan(built, ("grasp", "bowl", "left", "table"), ("grasp", "soda", "right", "table"),
                   ("move-to-table", "soda", "right", "table"), ("locate-table", "soda", "right", "table"),
                   ("release", "soda", "right"), ("move-to-item", "bowl", "tray", "left", "table"),
                   ("locate-at-place", "bowl", "tray", "left", "table"), ("release", "bowl", "left"))
    assert validate(built, needed)
    assert to_behaviours(built, one_hand_at_a_time(built, needed)) == to_behaviours(built, needed)

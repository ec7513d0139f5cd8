"""Adding a category is one declaration: a category declared in the test
itself is a world object, the planner grounds and checks it, and the
robot builds, grasps and sets it back in PyBullet (docs/extending.md)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from core.actions import GroundAction
from core.catalogue import Category, Shape, affordances_of, categories, register_category, unregister_category
from core.errors import WorldError
from core.language import Behaviour, applying_verb
from core.reasons import ReasonKind
from core.world import World
from planning.domain import load_domain
from planning.grounding import ground
from planning.internal_sim import InternalSimulator
from planning.problem import build_problem, relevant_items
from tests.conftest import world

FRUIT = Category("fruit", ("apple", "green apple", "banana"), affordances=frozenset({"graspable"}),
                 shape=Shape("cylinder", (0.03, 0.03, 0.035), (0.8, 0.1, 0.1, 1), mass=0.15))
SPICE = Category("spice", ("paprika", "cinnamon"), affordances=frozenset({"graspable", "shaker"}),
                 shape=Shape("cylinder", (0.02, 0.02, 0.045), (0.7, 0.3, 0.1, 1), mass=0.1))
APPLE = {"name": "apple", "category": "fruit", "on": "table", "position": [0.45, 0.12, 0.8]}
BOWL = {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, -0.15, 0.8]}


@pytest.fixture
def declared() -> Iterator[None]:
    register_category(FRUIT)
    register_category(SPICE)
    try:
        yield
    finally:
        unregister_category("fruit")
        unregister_category("spice")


def test_the_world_knows_a_category_only_once_declared() -> None:
    with pytest.raises(WorldError, match="unknown category 'fruit'"):
        world([APPLE])
    register_category(FRUIT)
    try:
        assert world([APPLE]).get("apple").category == "fruit"  # type: ignore[union-attr]
        with pytest.raises(ValueError, match="already declared"):
            register_category(FRUIT)
    finally:
        unregister_category("fruit")
    assert "fruit" not in categories()
    with pytest.raises(ValueError, match="part of the contract"):
        unregister_category("toy")


def test_the_planner_reads_the_declaration(declared: None) -> None:
    w = world([APPLE, BOWL])
    assert affordances_of("apple", "fruit") == {"graspable"}
    built = build_problem(load_domain(), w, relevant_items(w, ["apple"]))
    assert built.problem.initial_value(built.fact("graspable", "apple")).bool_constant_value()
    sim = InternalSimulator()
    assert sim.check(w, ("apple", "grasp", "apple")).executable
    held = World.from_dict(w.to_dict() | {"objects": [{**APPLE, "on": None, "hand": "left"}, BOWL]})
    verdict = sim.check(held, ("apple", "pour", "bowl"))
    assert not verdict.executable and verdict.reason is not None
    assert verdict.reason.kind is ReasonKind.WRONG_KIND and "something that pours" in verdict.reason.message


def test_an_existing_affordance_brings_its_verb(declared: None) -> None:
    w = world([{"name": "paprika", "category": "spice", "hand": "right"}, BOWL])
    ga = ground(w, Behaviour("paprika", "sprinkle", "bowl"))
    assert isinstance(ga, GroundAction) and ga.action == "sprinkle" and ga.hand == "right", ga
    assert applying_verb(affordances_of("paprika", "spice")) == "sprinkle"
    assert InternalSimulator().check(w, ("paprika", "sprinkle", "bowl")).executable


@pytest.mark.slow
def test_the_robot_builds_grasps_and_sets_back_a_declared_category(declared: None) -> None:
    from robot.controller import RobotController
    from robot.shapes import has_model, shape_of

    assert has_model("fruit") and shape_of("apple", "fruit").kind == "cylinder"
    assert shape_of("green apple", "fruit").rgba[:3] == (0.2, 0.7, 0.25)  # tinted by its colour word
    c = RobotController(world([APPLE, BOWL]))
    try:
        sim = InternalSimulator(c.feasibility)
        for b in (("apple", "grasp", "apple"), ("apple", "move", "bowl"), ("apple", "locate", "apple"),
                  ("apple", "release", "apple")):
            out = c.perform(b, sim)
            assert out.ok, f"{b}: {out.reason}"
        assert not c.holding() and not c.things_on_floor()
        assert c.world().get("apple").on == "table"  # type: ignore[union-attr]
    finally:
        c.close()

from __future__ import annotations

import pytest

from core.actions import GroundAction
from core.language import Behaviour, parse_sequence
from core.reasons import Reason, ReasonKind
from core.world import World
from planning.conditions import action_instance
from planning.domain import load_domain
from planning.grounding import ground
from planning.internal_sim import InternalSimulator, held_after
from planning.problem import build_problem
from tests.conftest import example, world


@pytest.fixture(scope="module")
def sim() -> InternalSimulator:
    return InternalSimulator()


def test_obstruction_names_the_blocker(sim: InternalSimulator) -> None:
    w, b = example("obstruction")
    v = sim.check(w, b)
    assert not v.executable
    assert v.reason is not None and v.reason.kind is ReasonKind.OBSTRUCTED
    assert v.reason.objects == ("pepper",)
    assert "not blocking(pepper, milk carton, right)" in v.reason.conditions


def test_other_table(sim: InternalSimulator) -> None:
    w, b = example("other_table")
    v = sim.check(w, b)
    assert v.reason is not None and v.reason.kind is ReasonKind.OTHER_TABLE
    assert v.reason.objects == ("blue bottle", "side table")


def test_both_hands_full(sim: InternalSimulator) -> None:
    w, b = example("hands_full")
    v = sim.check(w, b)
    assert v.reason is not None and v.reason.kind is ReasonKind.NO_FREE_HAND
    assert set(v.reason.objects) == {"cereal box", "pepper"}


def test_missing_object_is_a_reason_not_an_exception(sim: InternalSimulator) -> None:
    w, _ = example("obstruction")
    v = sim.check(w, ("spoon", "grasp", "spoon"))
    assert v.reason is not None and v.reason.kind is ReasonKind.NOT_FOUND


@pytest.mark.parametrize("triple, kind", [
    (("tray", "grasp", "tray"), ReasonKind.WRONG_KIND),
    (("bowl", "move", "tray"), ReasonKind.NOT_HELD),
    (("cereal box", "release", "cereal box"), ReasonKind.NOT_HELD),
])
def test_reasons(sim: InternalSimulator, triple: tuple[str, str, str], kind: ReasonKind) -> None:
    w, _ = example("obstruction")
    v = sim.check(w, triple)
    assert v.reason is not None and v.reason.kind is kind, v.reason


def test_free_hand_nearest_the_object_is_chosen(sim: InternalSimulator) -> None:
    w = world([{"name": "cup", "category": "container", "on": "table", "position": [0.5, 0.3, 0.8]},
               {"name": "salt", "category": "shaker", "on": "table", "position": [0.5, -0.3, 0.8]}])
    assert sim.check(w, ("cup", "grasp", "cup")).action.hand == "left"  # type: ignore[union-attr]
    assert sim.check(w, ("salt", "grasp", "salt")).action.hand == "right"  # type: ignore[union-attr]


def test_unreachable_and_set_down_reasons(sim: InternalSimulator) -> None:
    w = world([{"name": "cup", "category": "container", "on": "table", "reachable_by": []},
               {"name": "salt", "category": "shaker", "hand": "left"}])
    assert sim.check(w, ("cup", "grasp", "cup")).reason.kind is ReasonKind.UNREACHABLE  # type: ignore[union-attr]
    assert sim.check(w, ("salt", "release", "salt")).reason.kind is ReasonKind.NOT_SET_DOWN  # type: ignore[union-attr]


class _Blocked:
    """A geometric check that finds the pepper in the way of the milk carton."""

    def check(self, world: World, action: GroundAction) -> Reason | None:
        if action.behaviour.subject == "milk carton":
            return Reason(ReasonKind.OBSTRUCTED, "obstructed by pepper", objects=("pepper",), hand=action.hand)
        return None


def test_geometric_failure_is_reported_after_the_symbolic_check() -> None:
    w = world([{"name": "pepper", "category": "shaker", "on": "table"},
               {"name": "milk carton", "category": "milk", "on": "table"}])
    v = InternalSimulator(geometry=_Blocked()).check(w, ("milk carton", "grasp", "milk carton"))
    assert not v.executable and v.reason is not None and v.reason.message == "obstructed by pepper"
    assert InternalSimulator(geometry=_Blocked()).check(w, ("pepper", "grasp", "pepper")).executable


class _Beside:
    """A geometric check whose grasp approaches run into `blockers` (hand -> object)."""

    def __init__(self, blockers: dict[str, str]) -> None:
        self.blockers = blockers

    def check(self, world: World, action: GroundAction) -> Reason | None:
        hand = action.hand or ""
        if action.action == "grasp" and hand in self.blockers:
            return Reason(ReasonKind.NO_PATH, f"the {hand} hand's straight move is blocked by {self.blockers[hand]}",
                          objects=(self.blockers[hand],), hand=action.hand)
        return None


def test_every_hand_blocked_by_objects_beside_it_is_an_obstruction_repair_can_fix() -> None:
    w = world([{"name": "ketchup", "category": "squeezer", "on": "table", "position": [0.48, -0.3, 0.8]},
               {"name": "salt", "category": "shaker", "on": "table", "position": [0.6, -0.05, 0.8]},
               {"name": "soy sauce", "category": "sauce", "on": "table", "position": [0.6, -0.2, 0.8]}])
    v = InternalSimulator(geometry=_Beside({"right": "ketchup", "left": "salt"})).check(
        w, ("soy sauce", "grasp", "soy sauce"))
    assert not v.executable and v.reason is not None
    assert v.reason.kind is ReasonKind.OBSTRUCTED and v.reason.objects == ("ketchup", "salt")
    assert "right hand: the right hand's straight move is blocked by ketchup" in v.reason.message
    # one hand free of it: that hand takes it
    v = InternalSimulator(geometry=_Beside({"right": "ketchup"})).check(w, ("soy sauce", "grasp", "soy sauce"))
    assert v.executable and v.action is not None and v.action.hand == "left"


class _BesideOrOut(_Beside):
    """`_Beside`, and the hands in `out` reach no pose for a grasp at all."""

    def __init__(self, blockers: dict[str, str], out: tuple[str, ...]) -> None:
        super().__init__(blockers)
        self.out = out

    def check(self, world: World, action: GroundAction) -> Reason | None:
        if action.action == "grasp" and action.hand in self.out:
            return Reason(ReasonKind.UNREACHABLE, f"the {action.hand} hand cannot get there", hand=action.hand)
        return super().check(world, action)


def test_an_obstruction_counts_only_the_blockers_a_repair_can_set_aside() -> None:
    """A hand that reaches no pose for the object, or whose way only a toy
    box blocks, does not hide the other hand's blocker that repair can move
    (random layout toys 29: the palm ran into a toy box one way, a juice
    the other)."""
    w = world([{"name": "ketchup", "category": "squeezer", "on": "table", "position": [0.48, -0.3, 0.8]},
               {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.6, 0.05, 0.8]},
               {"name": "soy sauce", "category": "sauce", "on": "table", "position": [0.6, -0.2, 0.8]}])
    for geometry in (_Beside({"right": "ketchup", "left": "toy box a"}), _BesideOrOut({"right": "ketchup"}, ("left",))):
        v = InternalSimulator(geometry=geometry).check(w, ("soy sauce", "grasp", "soy sauce"))
        assert not v.executable and v.reason is not None
        assert v.reason.kind is ReasonKind.OBSTRUCTED and v.reason.objects == ("ketchup",), v.reason
    # only the toy box in the way: no obstruction to repair
    v = InternalSimulator(geometry=_Beside({"right": "toy box a", "left": "toy box a"})).check(
        w, ("soy sauce", "grasp", "soy sauce"))
    assert not v.executable and v.reason is not None and v.reason.kind is not ReasonKind.OBSTRUCTED


def test_a_hand_blocked_by_what_the_other_holds_is_not_an_obstruction() -> None:
    w = world([{"name": "ketchup", "category": "squeezer", "hand": "left"},
               {"name": "soy sauce", "category": "sauce", "on": "table", "position": [0.6, -0.2, 0.8]}])
    v = InternalSimulator(geometry=_Beside({"right": "ketchup"})).check(w, ("soy sauce", "grasp", "soy sauce"))
    assert not v.executable and v.reason is not None and v.reason.kind is ReasonKind.NO_PATH


class _ThrowsFrom:
    """A geometric check after whose grasp only `hands` reach the toy box;
    `via_base` also from another base pose.  Records every follow-up asked."""

    def __init__(self, hands: tuple[str, ...], via_base: tuple[str, ...] = ()) -> None:
        self.hands, self.via_base = hands, via_base
        self.asked: list[tuple[str, str, bool]] = []

    def check(self, world: World, action: GroundAction) -> Reason | None:
        return None

    def check_then(self, world: World, first: GroundAction, then: GroundAction, *,
                   move_base: bool = True) -> Reason | None:
        hand = first.hand or ""
        self.asked.append((hand, then.action, move_base))
        if hand in self.hands or (move_base and hand in self.via_base):
            return None
        return Reason(ReasonKind.UNREACHABLE, f"the {hand} hand cannot get there", hand=first.hand)


TOYS = [{"name": "red arc toy", "category": "toy", "on": "table", "position": [0.5, 0.1, 0.75]},
        {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.6, -0.5, 0.75]}]
GRASP, THROW = Behaviour("red arc toy", "grasp", "red arc toy"), Behaviour("red arc toy", "throw", "toy box a")


def test_a_grasp_takes_the_hand_that_can_do_the_parts_next_behaviour() -> None:
    geometry = _ThrowsFrom(("right",))
    v = InternalSimulator(geometry=geometry).check(world(TOYS), GRASP, "left", then=THROW)
    assert v.executable and v.action is not None and v.action.hand == "right"
    assert geometry.asked == [("left", "throw", False), ("right", "throw", False)]
    # without the part's next behaviour, the preferred hand takes it as before
    v = InternalSimulator(geometry=_ThrowsFrom(("right",))).check(world(TOYS), GRASP, "left")
    assert v.executable and v.action is not None and v.action.hand == "left"


def test_a_base_move_for_the_next_behaviour_comes_after_every_hand_from_here() -> None:
    geometry = _ThrowsFrom((), via_base=("right",))
    v = InternalSimulator(geometry=geometry).check(world(TOYS), GRASP, "left", then=THROW)
    assert v.executable and v.action is not None and v.action.hand == "right"
    assert geometry.asked == [("left", "throw", False), ("right", "throw", False), ("left", "throw", True),
                              ("right", "throw", True)]


def test_no_hand_that_can_do_the_whole_part_is_a_reason_before_anything_is_taken() -> None:
    v = InternalSimulator(geometry=_ThrowsFrom(())).check(world(TOYS), GRASP, "left", then=THROW)
    assert not v.executable and v.reason is not None and v.reason.kind is ReasonKind.UNREACHABLE
    assert v.reason.message.startswith("no hand can take 'red arc toy' and then red arc toy throw toy box a: ")
    assert "left hand: then red arc toy throw toy box a: the left hand cannot get there" in v.reason.message


class _BlockedOrStuck(_ThrowsFrom):
    """The left hand grasps but cannot then throw; the right hand's grasp
    runs into `blocker`, standing beside the toy."""

    def __init__(self, blocker: str) -> None:
        super().__init__(())
        self.blocker = blocker

    def check(self, world: World, action: GroundAction) -> Reason | None:
        if action.action == "grasp" and action.hand == "right":
            return Reason(ReasonKind.NO_PATH, f"the right hand's straight move is blocked by {self.blocker}",
                          objects=(self.blocker,), hand="right")
        return None


def test_a_hand_that_could_do_the_whole_part_but_for_an_object_beside_it_is_an_obstruction() -> None:
    """One hand can take the toy but not then throw it; the other is blocked
    by a cup beside the toy: repair sets the cup aside (Experiment 2's milk
    taken to the tray, a bottle beside it), where before the robot stopped."""
    w = world([*TOYS, {"name": "cup", "category": "container", "on": "table", "position": [0.5, 0.0, 0.77]}])
    v = InternalSimulator(geometry=_BlockedOrStuck("cup")).check(w, GRASP, "left", then=THROW)
    assert not v.executable and v.reason is not None
    assert v.reason.kind is ReasonKind.OBSTRUCTED and v.reason.objects == ("cup",), v.reason
    # blocked by the robot's own other arm instead: nothing to set aside, the whole part's reason
    v = InternalSimulator(geometry=_BlockedOrStuck("the other arm")).check(w, GRASP, "left", then=THROW)
    assert not v.executable and v.reason is not None and v.reason.kind is ReasonKind.UNREACHABLE


class _DefersToTheLeft(_ThrowsFrom):
    """The left hand grasps but cannot then throw; the right hand's check
    defers to the left (it can take the toy from here: no base move tried),
    and on its own, with its base poses, takes it and can throw."""

    def __init__(self) -> None:
        super().__init__(("right",))
        self.alone: list[str] = []

    def check(self, world: World, action: GroundAction) -> Reason | None:
        if action.action == "grasp" and action.hand == "right":
            return Reason(ReasonKind.UNREACHABLE, "the right hand cannot get there", hand="right")
        return None

    def check_alone(self, world: World, action: GroundAction) -> Reason | None:
        self.alone.append(action.hand or "")
        return None


def test_a_hand_that_deferred_to_the_other_is_checked_on_its_own_when_the_other_cannot_go_on() -> None:
    """The toy set down for the other hand (the toy box beyond the hand
    that held it): the left hand could take it again, but not throw it;
    the right hand's check had deferred to the left.  On its own, a base
    move away, the right hand takes it and throws."""
    geometry = _DefersToTheLeft()
    v = InternalSimulator(geometry=geometry).check(world(TOYS), GRASP, "left", then=THROW)
    assert v.executable and v.action is not None and v.action.hand == "right", v.reason
    assert geometry.alone == ["right"]
    # a check without `check_alone`: the right hand's reason stands
    v = InternalSimulator(geometry=_BlockedOrStuck("the other arm")).check(world(TOYS), GRASP, "left", then=THROW)
    assert not v.executable


# The contract's plans, replayed action by action in unified-planning's
# simulator: the domain must let every one of them run.
PLANS = {
    "toys": ([("red arc toy", "toy", "table"), ("green square toy", "toy", "table"), ("toy box a", "toy box", "table"),
              ("toy box b", "toy box", "table")],
             "red arc toy grasp red arc toy red arc toy throw toy box a "
             "green square toy grasp green square toy green square toy throw toy box b"),
    "watering": ([("yellow pot", "pot", "table"), ("big pot", "pot", "table"), ("red sprinkler", "sprinkler", "table")],
                 "red sprinkler grasp red sprinkler red sprinkler pour yellow pot red sprinkler pour big pot "
                 "red sprinkler locate red sprinkler"),
    "cereal": ([("green bowl", "bowl", "table"), ("frosted flakes cereal", "cereal", "table"),
                ("strawberry milk", "milk", "table")],
               "frosted flakes cereal grasp frosted flakes cereal frosted flakes cereal move green bowl "
               "frosted flakes cereal pour green bowl frosted flakes cereal locate frosted flakes cereal "
               "frosted flakes cereal release frosted flakes cereal strawberry milk grasp strawberry milk "
               "strawberry milk move green bowl strawberry milk pour green bowl "
               "strawberry milk locate strawberry milk strawberry milk release strawberry milk"),
    "drinks": ([("wine sauce", "sauce", "table"), ("cup", "container", "table"), ("salt", "shaker", "table")],
               "wine sauce grasp wine sauce wine sauce pour cup wine sauce locate wine sauce "
               "wine sauce release wine sauce salt grasp salt salt sprinkle cup salt locate salt salt release salt"),
    "tidy": ([("tray", "place", "table"), ("cereal box", "cereal", "table"), ("milk carton", "milk", "table")],
             "cereal box grasp cereal box cereal box move tray cereal box locate tray cereal box release cereal box "
             "milk carton grasp milk carton milk carton move tray milk carton locate tray milk carton release milk carton"),
    "drink on request": ([("cup", "container", "table"), ("blue bottle", "container", "table")],
                         "cup grasp cup cup move table cup locate table cup release cup blue bottle grasp blue bottle "
                         "blue bottle pour cup blue bottle locate blue bottle blue bottle release blue bottle"),
    "toast": ([("bagel", "bread", "table"), ("toaster", "toaster", "table"), ("white plate", "plate", "table")],
              "bagel grasp bagel bagel locate toaster bagel put toaster button push button toaster wait toaster "
              "bagel grasp bagel bagel locate white plate bagel release bagel"),
}


@pytest.mark.parametrize("name", list(PLANS), ids=list(PLANS))
def test_contract_plans_run_in_the_domain(name: str) -> None:
    objects, text = PLANS[name]
    w = world([{"name": n, "category": c, "on": t} for n, c, t in objects])
    plan = parse_sequence(text, [n for n, _, _ in objects])
    # the toaster's content is known only once the bread is in it: ground
    # `wait` as it will be grounded then
    inside = w.model_copy(update={"objects": tuple(
        o.model_copy(update={"on": None, "in_": "toaster"}) if o.name == "bagel" else o for o in w.objects)})
    built = build_problem(load_domain(), w, w.names)
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator

    sim = UPSequentialSimulator(built.problem)
    state = sim.get_initial_state()
    for b in plan:
        ga = ground(inside if b.verb == "wait" else w, Behaviour(*b))
        assert isinstance(ga, GroundAction), ga
        ai = action_instance(built, ga)
        assert sim.is_applicable(state, ai), f"{name}: {b} ({ga}) is not applicable"
        state = sim.apply(state, ai)


@pytest.mark.parametrize("name", list(PLANS), ids=list(PLANS))
def test_a_checks_problem_has_the_kind_the_domain_keeps(name: str) -> None:
    """A check's problem answers `kind` from the domain (computing it was
    most of a check's symbolic cost); that is right only while objects and
    facts leave unified-planning's kind as the template's."""
    objects, _ = PLANS[name]
    w = world([{"name": n, "category": c, "on": t} for n, c, t in objects])
    domain = load_domain()
    problem = build_problem(domain, w, w.names).problem
    computed = problem.kind  # type: ignore[attr-defined]
    known = domain.known_kind(problem)
    assert known.kind is domain.kind and computed == domain.kind  # type: ignore[attr-defined]
    assert type(known).__name__ == "Problem"


def test_a_blocker_taken_up_blocks_nothing() -> None:
    """The world after a set-aside's grasp is valid, so its follow-up is checked (it was None, never checked)."""
    w, _ = example("obstruction")
    after = held_after(w, "pepper", "right")
    assert after is not None
    assert after.held_by("right") == "pepper"
    assert not [o for o in after.to_dict().get("obstructions", []) if "pepper" in (o["blocker"], o["target"])]
    assert held_after(w, "milk carton", "left") is not None


class _Expects:
    """A geometric check that remembers what it was told comes next."""

    def __init__(self) -> None:
        self.told: list[tuple[str, ...]] = []

    def check(self, world: World, action: GroundAction) -> Reason | None:
        return None

    def expect(self, names: tuple[str, ...]) -> None:
        self.told.append(names)


def test_the_objects_the_rest_of_the_sequence_names_reach_a_geometric_check_that_asks() -> None:
    from core.errors import InputError

    w = world([{"name": "pepper", "category": "shaker", "on": "table"},
               {"name": "milk carton", "category": "milk", "on": "table"}])
    geometry = _Expects()
    sim = InternalSimulator(geometry=geometry)
    assert sim.check(w, ("pepper", "grasp", "pepper"), coming=["pepper", "milk carton", "pepper"]).executable
    assert sim.check(w, ("pepper", "grasp", "pepper")).executable  # not told: nothing changes
    assert geometry.told == [("pepper", "milk carton")]  # in the sequence's order, each once
    with pytest.raises(InputError, match="coming"):
        sim.check(w, ("pepper", "grasp", "pepper"), coming="pepper")

"""Property-based: on random valid worlds and random behaviours, the
internal simulator and repair never raise, and every repair they return is
valid and makes the failed behaviour executable (checked independently, by
replaying the plan in unified-planning's simulator)."""

from __future__ import annotations

from typing import Any

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from core.actions import GroundAction
from core.catalogue import catalogue
from core.language import ONE_OBJECT_VERBS, VERBS, Behaviour
from core.world import HANDS, World
from planning.conditions import action_instance
from planning.domain import load_domain
from planning.grounding import ground
from planning.internal_sim import InternalSimulator
from planning.problem import build_problem, relevant_items
from planning.repair import RepairPlanner, RepairStatus, learn

CATALOGUE = [(c, n) for c, names in catalogue().items() for n in names if n != "table"]
TABLES = ("table", "side table", "counter")


@st.composite
def worlds(draw: st.DrawFn) -> World:
    tables = TABLES[: draw(st.integers(1, 3))]
    chosen = draw(st.lists(st.sampled_from(CATALOGUE), min_size=1, max_size=7, unique_by=lambda x: x[1]))
    objects: list[dict[str, Any]] = []
    free_hands = ["left", "right"]
    for category, name in chosen:
        o: dict[str, Any] = {"name": name, "category": category}
        trays = [x["name"] for x in objects if x["category"] in ("place", "plate") and "hand" not in x]
        where = draw(st.sampled_from(["table", "table", "on object", "hand"]))
        if where == "hand" and free_hands:
            o["hand"] = free_hands.pop(draw(st.integers(0, len(free_hands) - 1)))
            o["set_down"] = draw(st.booleans())
            o["origin"] = draw(st.sampled_from(tables))
        elif where == "on object" and trays:
            o["on"] = draw(st.sampled_from(trays))
        else:
            o["on"] = draw(st.sampled_from(tables))
        o["reachable_by"] = draw(st.sampled_from([["left", "right"], ["left", "right"], ["left"], ["right"], []]))
        objects.append(o)
    w = World.from_dict({"tables": list(tables), "robot": {"at": draw(st.sampled_from(tables))}, "objects": objects})
    standing = [o.name for o in w.objects if o.hand is None]
    obstructions = []
    for _ in range(draw(st.integers(0, 3))):
        if len(standing) < 2:
            break
        a, b = draw(st.lists(st.sampled_from(standing), min_size=2, max_size=2, unique=True))
        if w.table_of(a) == w.table_of(b):
            obstructions.append({"blocker": a, "target": b})
    return World.from_dict(w.to_dict() | {"obstructions": obstructions})


@st.composite
def behaviours(draw: st.DrawFn, w: World) -> Behaviour:
    names = [*w.names, "table", "button", *w.tables]
    verb = draw(st.sampled_from(["grasp"] * len(VERBS) + list(VERBS)))
    subject = draw(st.sampled_from(list(w.names) * 4 + names))
    obj = subject if verb in ONE_OBJECT_VERBS or draw(st.booleans()) else draw(st.sampled_from(names))
    return Behaviour(subject, verb, obj)


SIM = InternalSimulator()
PLANNER = RepairPlanner("pyperplan", timeout=5.0)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_simulator_and_repair_never_raise_and_repairs_work(data: st.DataObject) -> None:
    w = data.draw(worlds())
    b = data.draw(behaviours(w))
    verdict = SIM.check(w, b)
    if verdict.executable:
        return
    r = PLANNER.repair(w, b, verdict.reason)
    assert r.status in set(RepairStatus)
    event(f"repair {r.status}")
    if r.status is not RepairStatus.REPAIRED:
        assert r.plan is None and r.reason
        return
    assert r.valid and r.plan is not None
    _assert_plan_makes_it_executable(learn(w, b, verdict.reason), b, r.pddl_plan)


def _assert_plan_makes_it_executable(w: World, b: Behaviour, pddl_plan: tuple[str, ...]) -> None:
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator
    from unified_planning.plans import ActionInstance

    ga = ground(w, b)
    assert isinstance(ga, GroundAction)
    built = build_problem(load_domain(), w, relevant_items(w, ga.items))
    sim = UPSequentialSimulator(built.problem)
    state = sim.get_initial_state()
    for text in pddl_plan:
        name, _, args = text.rstrip(")").partition("(")
        params = [built.problem.object(a.strip()) for a in args.split(",") if a.strip()]
        ai = ActionInstance(built.problem.action(name), params)
        assert sim.is_applicable(state, ai), f"{text} not applicable"
        state = sim.apply(state, ai)
    # a repair may have the other hand take the object over (when the hand holding it cannot reach where it
    # goes: docs/planning.md, "Taking it again with the other hand"); the executive grounds it for that hand
    hands = [ga, *(GroundAction(ga.behaviour, ga.action, tuple(h if a == ga.hand else a for a in ga.args), h)
                   for h in HANDS if ga.hand is not None and h != ga.hand)]
    assert any(sim.is_applicable(state, action_instance(built, g)) for g in hands), \
        f"{b} still not executable, by either hand, after {pddl_plan}"

"""FF-style repair: a local plan that makes a failed behaviour executable.

The problem is local (only what the failed behaviour touches, see
`relevant_items`), its goal is the failed action's preconditions, and two
rules keep a repair polite: nothing is left in a hand that was not there
before (the rest of the plan may need it), and a blocker is never put back
where it blocked (`(blocker ?x)` in the domain).  Every plan is checked with
unified-planning's plan validator, and replayed to make sure the failed
action is applicable at its end, before it is returned.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

from core.actions import GroundAction
from core.errors import InputError, expect_path, expect_type
from core.language import VERB_OF_ACTION, Behaviour, as_behaviour
from core.paths import writable_folder
from core.ports import RepairResult, RepairStatus
from core.reasons import Reason, ReasonKind
from core.world import HANDS, World, as_world
from planning.conditions import Literal, holds, precondition_literals
from planning.domain import UP_LOCK, HomeDomain, load_domain
from planning.engines import EngineStatus, get_engine
from planning.grounding import ground
from planning.internal_sim import explain
from planning.problem import BuiltProblem, build_problem, relevant_items

_log = logging.getLogger(__name__)

DEFAULT_TIMEOUT_S = 2.0


class RepairPlanner:
    """Repairs failed behaviours with one engine (see `engines.ENGINES`)."""

    def __init__(self, engine: str = "pyperplan", *, timeout: float = DEFAULT_TIMEOUT_S,
                 domain: HomeDomain | None = None, dump_pddl: str | Path | None = None) -> None:
        """`dump_pddl`: a folder (str or `os.PathLike`) each repair problem is
        written to, made and checked writable here rather than mid-repair."""
        if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not 0 < timeout <= 3600:
            raise InputError("RepairPlanner", "timeout", f"expected seconds above 0 and at most 3600, got {timeout!r}")
        expect_type(engine, str, "RepairPlanner", "engine", "a planning engine's name (str)")
        if domain is not None:
            expect_type(domain, HomeDomain, "RepairPlanner", "domain", "a planning.domain.HomeDomain or None")
        self.engine_name = engine
        self.engine = get_engine(engine)
        self.timeout = timeout
        self.domain = domain or load_domain()
        self.dump_pddl = None if dump_pddl is None else \
            writable_folder(expect_path(dump_pddl, "RepairPlanner", "dump_pddl"), "dump_pddl")

    def repair(self, world: World, behaviour: Behaviour | tuple[str, str, str],
               reason: Reason | None = None) -> RepairResult:
        """A plan after which `behaviour` can run, or a failed result saying why.

        `reason` is the internal simulator's; a geometric one (obstructed by
        an object, a hand that cannot reach) is added to the world first.
        """
        b = as_behaviour(behaviour)
        world = as_world(world, "RepairPlanner.repair")
        if reason is not None:
            expect_type(reason, Reason, "RepairPlanner.repair", "reason", "a core.reasons.Reason (the "
                                                                          "internal simulator's) or None")
        start = time.perf_counter()
        with UP_LOCK:
            result = self._repair(learn(world, b, reason), b, reason, start)
        _log.debug("repair of %s by %s: %s in %.1f ms %s", b, self.engine_name, result.status, 1000 * result.time_s,
                   result.reason)
        return result

    def _repair(self, world: World, b: Behaviour, reason: Reason | None, start: float) -> RepairResult:
        def failed(why: str, status: RepairStatus = RepairStatus.FAILED, strategy: str = "") -> RepairResult:
            return RepairResult(status, b, None, self.engine_name, time.perf_counter() - start, reason=why,
                                strategy=strategy)

        ga = ground(world, b)
        if isinstance(ga, Reason):
            return failed(ga.message)
        built = build_problem(self.domain, world, relevant_items(world, ga.items), name="repair")
        literals = precondition_literals(built, ga)
        fixed = [lit for lit in literals if lit.fluent in built.static and not holds(built, lit)]
        other = _in_other_hand(ga, fixed)
        if other is not None:  # the hand that holds it cannot reach where it goes: the other hand takes it over
            ga, literals = other, precondition_literals(built, other)
            fixed = [lit for lit in literals if lit.fluent in built.static and not holds(built, lit)]
        if fixed:
            return failed(f"cannot be repaired: {explain(built, ga, fixed).message}")
        if all(holds(built, lit) for lit in literals):
            if reason is not None and reason.kind not in (ReasonKind.OBSTRUCTED, ReasonKind.UNREACHABLE):
                return failed(f"no symbolic repair for: {reason.message}")
            return RepairResult(RepairStatus.NOT_NEEDED, b, (), self.engine_name, time.perf_counter() - start,
                                valid=True, reason="already executable")
        for goal in goal_literals(built, literals):
            built.problem.add_goal(goal.node)
        self._dump(built)
        remaining = self.timeout - (time.perf_counter() - start)
        result = self.engine.solve(built.problem, timeout=max(remaining, 1e-3))
        if result.status is EngineStatus.TIMEOUT:
            return failed(f"no repair within {self.timeout:.2f} s", RepairStatus.TIMEOUT, result.strategy)
        if result.status is not EngineStatus.SOLVED:
            why = "no sequence of behaviours makes it executable" if result.status is EngineStatus.UNSOLVABLE \
                else f"the planner failed: {result.detail}"
            return failed(f"{why} ({explain(built, ga, [lit for lit in literals if not holds(built, lit)])})",
                          strategy=result.strategy)
        found = one_hand_at_a_time(built, result.plan) if validate(built, result.plan) else None
        valid = found is not None
        plan = tuple(to_behaviours(built, found if found is not None else result.plan))
        return RepairResult(RepairStatus.REPAIRED if valid else RepairStatus.FAILED, b, plan if valid else None,
                            self.engine_name, time.perf_counter() - start, valid=valid,
                            reason="" if valid else "the planner's plan did not pass validation",
                            strategy=result.strategy,
                            pddl_plan=tuple(str(a) for a in (found or result.plan).actions))

    def _dump(self, built: BuiltProblem) -> None:
        if self.dump_pddl is None:
            return
        from unified_planning.io import PDDLWriter

        self.dump_pddl.mkdir(parents=True, exist_ok=True)
        writer = PDDLWriter(built.problem)
        writer.write_domain(str(self.dump_pddl / "domain.pddl"))
        writer.write_problem(str(self.dump_pddl / "problem.pddl"))


def learn(world: World, b: Behaviour, reason: Reason | None) -> World:
    """The world plus what a geometric check found out."""
    if reason is None:
        return world
    target = b.subject if b.verb == "grasp" else b.object
    beside = [o for o in reason.objects if o in world and o != target and world.hand_holding(o) is None
              and world.table_of(o) == world.table_of(target)] if target in world else []
    if reason.kind is ReasonKind.OBSTRUCTED and target in world:
        hands = (reason.hand,) if reason.hand in HANDS else HANDS
        for blocker in beside:
            world = world.with_obstruction(blocker, target, hands)
    if reason.kind is ReasonKind.NO_PATH and beside and len(beside) == len(reason.objects):
        # the hand's way to it runs into objects standing at its table: set them aside, as a blocker in
        # front.  A grasp's check has tried both hands; any other verb's, the hand that holds its subject
        hands = HANDS if b.verb == "grasp" or reason.hand not in HANDS else (reason.hand,)
        for blocker in beside:
            world = world.with_obstruction(blocker, target, hands)
        return world
    if reason.kind in (ReasonKind.UNREACHABLE, ReasonKind.NO_PATH) and reason.hand in HANDS and target in world:
        world = world.with_unreachable(target, reason.hand)
    return world


def _in_other_hand(ga: GroundAction, fixed: list[Literal]) -> GroundAction | None:
    """`ga` done by the other hand, when all that rules it out for good is
    that its own hand cannot reach the target (a toy box moved beyond the
    hand that holds the toy): the repair then sets the object down and
    grasps it again with the other hand.  None when that is not the case."""
    if ga.hand is None or ga.action == "grasp" or not fixed or any(
            lit.fluent != "reachable" or not lit.positive or lit.args[-1] != ga.hand for lit in fixed):
        return None
    other = next(h for h in HANDS if h != ga.hand)
    return GroundAction(ga.behaviour, ga.action, tuple(other if a == ga.hand else a for a in ga.args), other)


def goal_literals(built: BuiltProblem, literals: list[Literal]) -> list[Literal]:
    """The goal in agenda order: the failed action's dynamic preconditions,
    each "not in a hand" rule right after the last goal that mentions its
    object, so a blocker is set down before the next one is lifted."""
    from unified_planning.shortcuts import Not

    world = built.world
    dynamic = [lit for lit in literals if lit.fluent not in built.static]
    wanted_in_hand = {lit.args[-1] for lit in dynamic if lit.positive and lit.fluent in ("holding", "in-hand")}
    tidy = [n for n in built.items if world.hand_holding(n) is None and n not in wanted_in_hand]
    last: dict[str, int] = {}
    for i, lit in enumerate(dynamic):
        for a in lit.args:
            last[a] = i
    slots: dict[int, list[str]] = {}
    for n in tidy:
        slots.setdefault(last.get(n, len(dynamic)), []).append(n)
    out: list[Literal] = []
    for i in range(len(dynamic) + 1):
        if i < len(dynamic):
            out.append(dynamic[i])
        for n in slots.get(i, []):
            fact = built.fact("in-hand", n)
            out.append(Literal("in-hand", (n,), False, Not(fact)))
    return out


def validate(built: BuiltProblem, plan: Any) -> bool:
    """unified-planning's validator accepts the plan: every action applicable
    in turn, and the goal (the failed action's preconditions) reached."""
    from unified_planning.shortcuts import PlanValidator

    with PlanValidator(name="sequential_plan_validator") as validator:
        validator.skip_checks = True  # the problem is of the domain's kind; tests check it is supported
        return bool(validator.validate(built.problem, plan).status.name == "VALID")


def _hand(ai: Any) -> str | None:
    """The hand an action instance uses, if it names one."""
    for param, value in zip(ai.action.parameters, ai.actual_parameters, strict=True):
        if param.type.name == "hand":
            return str(value.object().name)
    return None


def one_hand_at_a_time(built: BuiltProblem, plan: Any) -> Any:
    """`plan` with each object's part (its grasp to its release) finished
    before the other hand grasps, where that order is valid too.

    Both orders are as short, and which one the planner finds is a tie it
    breaks by names.  One that grasps a blocker, sets a second one aside
    with the other hand and only then sets the first down needs two free
    spots on the table where one after the other needs one: a table that was
    full but for the spot the first came from ran out of room for it, and
    the robot stopped."""
    from unified_planning.plans import SequentialPlan

    actions = list(plan.actions)
    for i in range(len(actions)):
        a = actions[i]
        hand = _hand(a)
        if a.action.name != "grasp" or hand is None:
            continue
        end = next((k for k in range(i + 1, len(actions))
                    if actions[k].action.name == "release" and _hand(actions[k]) == hand), None)
        if end is None:
            continue
        part = [actions[k] for k in range(i, end + 1) if _hand(actions[k]) == hand]
        rest = [actions[k] for k in range(i, end + 1) if _hand(actions[k]) != hand]
        if not any(r.action.name == "grasp" for r in rest):
            continue
        candidate = SequentialPlan(actions[:i] + part + rest + actions[end + 1:])
        if validate(built, candidate):
            actions = list(candidate.actions)
    return SequentialPlan(actions)


def to_behaviours(built: BuiltProblem, plan: Any) -> list[Behaviour]:
    """A PDDL plan as triples of the behaviour language."""
    out = []
    for ai in plan.actions:
        name = ai.action.name
        args = [built.world_name(p.object().name) for p in ai.actual_parameters]
        verb = VERB_OF_ACTION[name]
        if name in ("move-to-table", "locate-table"):
            out.append(Behaviour(args[0], verb, "table"))
        elif name == "go":
            out.append(Behaviour(args[1], verb, args[1]))
        elif name == "push":
            out.append(Behaviour("button", verb, "button"))
        elif name in ("grasp", "release", "locate-back", "wait"):
            out.append(Behaviour(args[0], verb, args[0]))
        else:
            out.append(Behaviour(args[0], verb, args[1]))
    return out

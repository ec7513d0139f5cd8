"""The internal simulator: can the next behaviour run in the world as it is?

First symbolically (the grounded PDDL action checked by unified-planning's
`SequentialSimulator`), then geometrically (IK and an arm path, from
`robot/`, behind the `GeometricCheck` protocol).  A behaviour that cannot run
comes back with a structured `Reason`, which the repair planner reads.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import replace

from core.actions import GroundAction
from core.catalogue import AFFORDANCES
from core.errors import ArgumentError, InputError, expect_type, type_name
from core.language import Behaviour, as_behaviour
from core.ports import ChecksEachHand, ChecksFollowUp, ExpectsWhatComes, ExplainsChoice, GeometricCheck, SymbolicOnly, Verdict
from core.reasons import Reason, ReasonKind, unseen_objects
from core.world import HANDS, Hand, World, as_world
from planning.conditions import Literal, action_instance, holds, precondition_literals
from planning.domain import UP_LOCK, HomeDomain, load_domain
from planning.grounding import ground
from planning.problem import BuiltProblem, build_problem, relevant_items


class InternalSimulator:
    def __init__(self, geometry: GeometricCheck | None = None, domain: HomeDomain | None = None) -> None:
        if domain is not None:
            expect_type(domain, HomeDomain, "InternalSimulator", "domain", "a planning.domain.HomeDomain or None")
        if geometry is not None and not callable(getattr(geometry, "check", None)):
            raise ArgumentError("InternalSimulator", "geometry", "expected a GeometricCheck (an object with "
                                f"check(world, action)) or None, got {type_name(geometry)}")
        self.geometry: GeometricCheck = geometry or SymbolicOnly()
        self.domain = domain or load_domain()

    def check(self, world: World, behaviour: Behaviour | tuple[str, str, str], prefer: Hand | None = None,
              then: Behaviour | None = None, coming: Sequence[str] | None = None) -> Verdict:
        """The verdict on `behaviour` as the next thing the robot does in
        `world` (`prefer`: the hand a grasp should take if it can; `then`:
        the behaviour after it in its part, which a grasp's hand must be
        able to reach too; `coming`: the objects the rest of the sequence
        names, in its order, told to a geometric check that asks,
        `ExpectsWhatComes`)."""
        b = as_behaviour(behaviour)
        follow = as_behaviour(then) if then is not None else None
        world = as_world(world, "InternalSimulator.check")
        if prefer is not None and prefer not in HANDS:
            raise InputError("InternalSimulator.check", "prefer", f"expected one of {', '.join(HANDS)}, got {prefer!r}")
        if coming is not None:
            if isinstance(coming, str) or not isinstance(coming, Sequence) or \
                    not all(isinstance(n, str) for n in coming):
                raise InputError("InternalSimulator.check", "coming",
                                 f"expected a sequence of object names (str) or None, got {type_name(coming)}")
            if isinstance(self.geometry, ExpectsWhatComes):
                self.geometry.expect(tuple(dict.fromkeys(coming)))
        ga = ground(world, b, prefer)
        if isinstance(ga, Reason):
            return Verdict(b, False, reason=ga)
        first = self._check(world, ga)
        if ga.action != "grasp" or ga.hand is None or (not first.executable and (
                first.reason is None or first.reason.kind is ReasonKind.OBSTRUCTED)):  # what stands in front blocks both hands
            return first
        # a grasp the chosen hand cannot do geometrically, or after which it
        # cannot do the part's next behaviour: the other free hand may
        tried: list[Verdict] = []
        able: list[Verdict] = []  # hands that can grasp it, but not then do `follow` from where the base stands
        for verdict in self._grasps(world, b, first):
            if verdict.executable:
                if self._follow_up(world, verdict, follow, move_base=False) is None:
                    return verdict
                able.append(verdict)
            else:
                tried.append(verdict)
        for verdict in able:  # the dearer alternative: `follow` after a base move
            after = self._follow_up(world, verdict, follow)
            if after is None:
                return verdict
            tried.insert(0, Verdict(b, False, action=verdict.action, reason=after))
        if able and isinstance(self.geometry, ChecksEachHand):
            # the dearest: a hand whose check deferred to the able one (which cannot go on from the grasp)
            # with its own base poses and grasps (a toy set down for the other hand to throw it)
            for i, verdict in enumerate(tried[len(able):], len(able)):
                if verdict.action is None or verdict.reason is None or \
                        verdict.reason.kind not in (ReasonKind.UNREACHABLE, ReasonKind.NO_PATH):
                    continue
                alone = self.geometry.check_alone(world, verdict.action)
                if alone is None:
                    done = Verdict(b, True, action=verdict.action, detail=self.geometry.chosen(verdict.action)
                                   if isinstance(self.geometry, ExplainsChoice) else "")
                    after = self._follow_up(world, done, follow)
                    if after is None:
                        return done
                    alone = after
                tried[i] = Verdict(b, False, action=verdict.action, reason=alone)
        if able:
            # a hand that could do both but for objects beside the target: repair sets them aside
            blocked = _blocked_approach(world, b.subject, tried[len(able):]) if len(tried) > len(able) else None
            if blocked is not None:
                return Verdict(b, False, action=ga, reason=blocked)
            unseen = _unseen(world, tried)
            if unseen is not None:
                return Verdict(b, False, action=ga, reason=replace(unseen, message=f"no hand can: {_each_hand(tried)}"))
            reason = tried[0].reason
            assert reason is not None and follow is not None
            return Verdict(b, False, action=ga, reason=Reason(
                ReasonKind.UNREACHABLE, f"no hand can take '{b.subject}' and then {follow}: {_each_hand(tried)}",
                objects=(b.subject,), conditions=reason.conditions, hand=reason.hand))
        blocked = _blocked_approach(world, b.subject, tried)
        if blocked is not None:
            return Verdict(b, False, action=ga, reason=blocked)
        if len({v.reason.message if v.reason else "" for v in tried}) == 1:
            return first
        assert first.reason is not None
        reason = _unseen(world, tried) or first.reason
        return Verdict(b, False, action=ga, reason=replace(reason, message=f"no hand can: {_each_hand(tried)}"))

    def _grasps(self, world: World, b: Behaviour, first: Verdict) -> Iterator[Verdict]:
        """The first hand's verdict, then each other free hand's."""
        yield first
        hand = first.action.hand if first.action else None
        for other in (h for h in world.free_hands() if h != hand):
            alt = ground(world, b, other)
            if not isinstance(alt, Reason) and alt.hand == other:
                yield self._check(world, alt)

    def _follow_up(self, world: World, grasp: Verdict, then: Behaviour | None, *,
                   move_base: bool = True) -> Reason | None:
        """Why the grasp's hand could not do `then` right after it (only an
        arm that cannot get there counts: a path blocked by something a
        repair can move is the later check's to repair), or None."""
        ga = grasp.action
        if then is None or ga is None or ga.hand is None or then.subject != ga.behaviour.subject or \
                not isinstance(self.geometry, ChecksFollowUp):
            return None
        after = held_after(world, then.subject, ga.hand)
        nxt = ground(after, then, ga.hand) if after is not None else None
        if after is None or nxt is None or isinstance(nxt, Reason) or nxt.hand != ga.hand or nxt.action == "release":
            return None
        with UP_LOCK:  # only what could run next symbolically (not at another table, say)
            built = build_problem(self.domain, after, relevant_items(after, nxt.items), name="follow-up")
            if unsatisfied(built, nxt, self.domain):
                return None
        why = self.geometry.check_then(world, ga, nxt, move_base=move_base)
        if why is None or why.kind is not ReasonKind.UNREACHABLE:
            return None
        return replace(why, message=f"then {then}: {why.message}")

    def _check(self, world: World, ga: GroundAction) -> Verdict:
        b = ga.behaviour
        with UP_LOCK:
            built = build_problem(self.domain, world, relevant_items(world, ga.items), name="check")
            failed = unsatisfied(built, ga, self.domain)
        if failed:
            return Verdict(b, False, action=ga, reason=explain(built, ga, failed))
        geometric = self.geometry.check(world, ga)
        if geometric is not None:
            return Verdict(b, False, action=ga, reason=geometric)
        return Verdict(b, True, action=ga,
                       detail=self.geometry.chosen(ga) if isinstance(self.geometry, ExplainsChoice) else "")


def held_after(world: World, name: str, hand: Hand) -> World | None:
    """`world` with `name` taken up by `hand` (its place remembered as its
    origin, the obstructions it was part of gone), or None when that world
    would not be valid (something stands on it)."""
    data = world.to_dict()
    table = world.table_of(name)
    for obj in data["objects"]:
        if obj["name"] == name:
            for key in ("on", "in", "position"):
                obj.pop(key, None)
            obj["hand"] = hand
            obj.setdefault("origin", table)
    # held, it blocks nothing: without this, no grasp of a blocker (a set-aside) had its next step checked
    data["obstructions"] = [o for o in data.get("obstructions", []) if name not in (o["blocker"], o["target"])]
    try:
        return World.from_dict(data)
    except InputError:
        return None


def _unseen(world: World, tried: list[Verdict]) -> Reason | None:
    """The first hand's reason that names an object the world seen so far
    lacks (it appeared where the head was not looking): the executive looks
    before it repairs, and needs that name to know it should."""
    known = {*world.names, *world.tables}
    return next((v.reason for v in tried if unseen_objects(v.reason, known)), None)


def _blocked_approach(world: World, target: str, tried: list[Verdict]) -> Reason | None:
    """The hands' grasps of `target` ran into objects standing beside it at
    its table: a geometric obstruction, which repair can fix by setting
    them aside (the corridor rule sees only what stands in front).  A hand
    that reaches no pose for it at all, or whose way only something that
    stays (a toy box, an appliance) blocks, adds nothing; another hand's
    blockers still count."""
    blockers: dict[str, None] = {}
    for v in tried:
        r = v.reason
        if r is not None and r.kind is ReasonKind.UNREACHABLE and not r.objects:
            continue
        if r is None or r.kind is not ReasonKind.NO_PATH or not r.objects:
            return None
        if any(name == target or name not in world or world.hand_holding(name) is not None
               or world.table_of(name) != world.table_of(target) for name in r.objects):
            return None
        if all("graspable" in world.affordances(name) for name in r.objects):
            blockers.update(dict.fromkeys(r.objects))
    if not blockers:
        return None
    return Reason(ReasonKind.OBSTRUCTED,
                  f"'{target}' is obstructed by {', '.join(map(repr, blockers))} ({_each_hand(tried)})",
                  objects=tuple(blockers))


def _each_hand(tried: list[Verdict]) -> str:
    """Each hand's reason: "left hand: ...; right hand: ..."."""
    return "; ".join(f"{v.action.hand if v.action else '?'} hand: {v.reason.message if v.reason else '?'}"
                     for v in tried)


def unsatisfied(built: BuiltProblem, ga: GroundAction, domain: HomeDomain | None = None) -> list[Literal]:
    """The precondition literals of `ga` that are false, or [] when
    unified-planning's SequentialSimulator finds the action applicable
    (`domain`: the one `built` was built from, whose kind it has)."""
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator
    from unified_planning.exceptions import UPInvalidActionError

    with UP_LOCK:
        sim = UPSequentialSimulator(built.problem if domain is None else domain.known_kind(built.problem))
        try:
            conditions, _ = sim.get_unsatisfied_conditions(sim.get_initial_state(), action_instance(built, ga))
            applicable = not conditions
        except UPInvalidActionError:  # a static precondition is false
            applicable = False
    if applicable:
        return []
    failed = [lit for lit in precondition_literals(built, ga) if not holds(built, lit)]
    if not failed:  # cannot happen unless the two disagree; keep the verdict honest
        raise AssertionError(f"{ga}: SequentialSimulator rejects it but every precondition holds")
    return failed


def explain(built: BuiltProblem, ga: GroundAction, failed: Iterable[Literal]) -> Reason:
    """One reason for the failed literals, the most fundamental first."""
    world, b = built.world, ga.behaviour
    failed = list(failed)
    conds = tuple(str(lit) for lit in failed)
    by = {lit.fluent: lit for lit in reversed(failed)}
    static = built.static
    kinds = [lit for lit in failed if lit.fluent in static and lit.fluent not in {"reachable", "origin"}]
    if kinds:
        lit = kinds[0]
        return Reason(ReasonKind.WRONG_KIND, f"'{lit.args[0]}' is not {_kind_words(lit.fluent)}",
                      objects=(lit.args[0],), conditions=conds)
    if "reachable" in by:
        x, h = by["reachable"].args
        return Reason(ReasonKind.UNREACHABLE, f"the {h} hand cannot reach '{x}'", objects=(x,), conditions=conds, hand=h)
    if "in-hand" in by and b.verb == "grasp":
        return Reason(ReasonKind.ALREADY_HELD, f"'{b.subject}' is already in a hand", objects=(b.subject,),
                      conditions=conds)
    if "in-hand" in by:
        y = by["in-hand"].args[0]
        return Reason(ReasonKind.PRECONDITION, f"'{y}' is still in a hand; it must stand on its own first",
                      objects=(y,), conditions=conds)
    if "robot-at" in by or "at" in by:
        return _table_reason(world, ga, conds)
    if "holding" in by:
        h, x = by["holding"].args
        return Reason(ReasonKind.NOT_HELD, f"'{x}' is not in the {h} hand", objects=(x,), conditions=conds, hand=h)
    if "hand-free" in by:
        h = by["hand-free"].args[0]
        what = "no hand is free" if not world.free_hands() else f"the {h} hand holds '{world.held_by(h)}'"  # type: ignore[arg-type]
        return Reason(ReasonKind.NO_FREE_HAND, what, objects=tuple(filter(None, (world.held_by("left"),
                      world.held_by("right")))), conditions=conds, hand=h)
    if "blocking" in by:
        blockers = tuple(dict.fromkeys(lit.args[0] for lit in failed if lit.fluent == "blocking"))
        y, h = by["blocking"].args[1:]
        return Reason(ReasonKind.OBSTRUCTED, f"'{y}' is obstructed by {', '.join(map(repr, blockers))}",
                      objects=blockers, conditions=conds, hand=h)
    if "set-down" in by:
        x = by["set-down"].args[0]
        if b.verb == "go":
            return Reason(ReasonKind.NOT_SET_DOWN, f"'{x}' stands on the table with the hand still on it; "
                          "release it before driving", objects=(x,), conditions=conds)
        return Reason(ReasonKind.NOT_SET_DOWN, f"'{x}' has not been set down; locate it before releasing",
                      objects=(x,), conditions=conds)
    if "near" in by:
        x, y = by["near"].args
        return Reason(ReasonKind.NOT_CARRIED, f"'{x}' has not been carried to '{y}' yet", objects=(x, y),
                      conditions=conds)
    if "running" in by:
        a = by["running"].args[0]
        return Reason(ReasonKind.NOT_RUNNING, f"'{a}' is not running; push its button first", objects=(a,),
                      conditions=conds)
    return Reason(ReasonKind.PRECONDITION, f"'{b}' is not executable: {'; '.join(conds)}", conditions=conds)


#: Static predicates that are not a category's affordance.
_NOT_A_KIND = {"blocker": "free to go back to its place", "throwable": "something to throw (a toy)"}


def _kind_words(fluent: str) -> str:
    return AFFORDANCES.get(fluent) or _NOT_A_KIND.get(fluent, fluent)


def _table_reason(world: World, ga: GroundAction, conds: tuple[str, ...]) -> Reason:
    for name in ga.items:
        if name in world.tables:
            continue
        table = world.table_of(name)
        if table is not None and table != world.robot.at:
            return Reason(ReasonKind.OTHER_TABLE, f"'{name}' is at '{table}', the robot at '{world.robot.at}'",
                          objects=(name, table), conditions=conds)
    target = next((a for a in ga.args if a in world.tables and a != world.robot.at), None)
    if target is not None:
        return Reason(ReasonKind.OTHER_TABLE, f"the robot is at '{world.robot.at}', not at '{target}'",
                      objects=(target,), conditions=conds)
    missing = next((n for n in ga.items if n not in world.tables and world.table_of(n) is None), ga.items[0])
    return Reason(ReasonKind.NOT_HELD if world.hand_holding(missing) is None else ReasonKind.PRECONDITION,
                  f"'{missing}' does not stand at a table here", objects=(missing,), conditions=conds)

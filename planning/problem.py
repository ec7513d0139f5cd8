"""Planning problems built in code from a `World`.

The problem holds only the objects that matter to the behaviour at hand
(its objects, whatever blocks them, what the hands hold, an appliance's
contents) plus every table and both hands: a local problem, as the paper's
FF planner solves, whose size does not grow with the clutter on the table.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from core.language import VERB
from core.world import HANDS, World
from planning.domain import HomeDomain

#: What a throw's subject is (`core.language`'s declaration of the verb): the
#: domain's `(throwable ?x)`, so that a repair never frees a hand by throwing
#: a cup into a toy box.
THROWN = VERB["throw"].subject_takes


def pddl_id(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_") or "x"


@dataclass
class NameMap:
    """World names <-> PDDL identifiers (names have spaces; PDDL does not)."""

    to_pddl: dict[str, str] = field(default_factory=dict)
    to_world: dict[str, str] = field(default_factory=dict)

    def add(self, name: str, prefix: str) -> str:
        base = f"{prefix}_{pddl_id(name)}"
        ident, n = base, 1
        while ident in self.to_world:
            n += 1
            ident = f"{base}_{n}"
        self.to_pddl[name] = ident
        self.to_world[ident] = name
        return ident


@dataclass
class BuiltProblem:
    """A UP problem, its name map and the world objects it holds."""

    problem: Any
    names: NameMap
    world: World
    items: tuple[str, ...]
    #: The domain's static predicates (fixed by the world, never by an action).
    static: frozenset[str]

    def obj(self, name: str) -> Any:
        return self.problem.object(self.names.to_pddl[name])

    def fact(self, fluent: str, *names: str) -> Any:
        return self.problem.fluent(fluent)(*(self.obj(n) for n in names))

    def world_name(self, ident: str) -> str:
        return self.names.to_world[ident]


def relevant_items(world: World, names: Iterable[str]) -> tuple[str, ...]:
    """`names` and, transitively, whatever blocks them, what the hands hold,
    and what sits in an appliance among them; in world order, then the
    tables among `names`."""
    names = list(names)
    wanted = {n for n in names if n in world}
    wanted |= {h for h in (world.held_by("left"), world.held_by("right")) if h is not None}
    frontier = list(wanted)
    while frontier:
        name = frontier.pop()
        more = set(world.blockers_of(name))
        obj = world.get(name)
        if obj is not None and "appliance" in obj.affordances:
            more |= {o.name for o in world.objects if o.in_ == name}
        for m in more - wanted:
            wanted.add(m)
            frontier.append(m)
    return tuple(n for n in world.names if n in wanted) + tuple(t for t in world.tables if t in names)


def build_problem(domain: HomeDomain, world: World, items: Iterable[str], name: str = "home") -> BuiltProblem:
    """The problem of `world` restricted to `items` (object and table names).

    Both hands are kept, and the tables that can matter: the robot's, those
    named in `items`, and those the kept objects stand at or came from.  A
    table holding nothing of the problem is never needed to repair it, and
    each one multiplies the grounded actions.
    """
    problem: Any = domain.new_problem(name)
    from unified_planning.model import Object

    item_t, table_t, hand_t = (problem.user_type(t) for t in ("item", "table", "hand"))
    names = NameMap()
    wanted = list(items)
    kept = tuple(dict.fromkeys(i for i in wanted if i in world))
    tables = {world.robot.at, *(t for t in wanted if t in world.tables)}
    tables |= {t for i in kept for t in (world.table_of(i), world.origin_of(i)) if t is not None}
    objects = [Object(names.add(t, "t"), table_t) for t in world.tables if t in tables]
    objects += [Object(names.add(h, "h"), hand_t) for h in HANDS]
    objects += [Object(names.add(i, "o"), item_t) for i in kept]
    problem.add_objects(objects)
    built = BuiltProblem(problem, names, world, kept, domain.static)
    for fact in _facts(world, kept):
        problem.set_initial_value(built.fact(*fact), True)
    return built


def _facts(world: World, items: tuple[str, ...]) -> Iterable[tuple[str, ...]]:
    kept = set(items)
    yield ("robot-at", world.robot.at)
    for h in HANDS:
        held = world.held_by(h)
        if held is None:
            yield ("hand-free", h)
    for name in items:
        obj = world.get(name)
        assert obj is not None
        for pred in sorted(obj.affordances):
            yield (pred, name)
        if {obj.category, *obj.affordances} & set(THROWN):
            yield ("throwable", name)
        for h in obj.reachable_by:
            yield ("reachable", name, h)
        origin = world.origin_of(name)
        if origin is not None:
            yield ("origin", name, origin)
        if obj.hand is not None:
            yield ("holding", obj.hand, name)
            yield ("in-hand", name)
            if obj.set_down:
                yield ("set-down", name)
                yield ("at", name, world.robot.at)
        else:
            table = world.table_of(name)
            if table is not None:
                yield ("at", name, table)
        if obj.in_ in kept:
            yield ("in", name, obj.in_)
        for place in (n for n in obj.near if n in kept or n == world.robot.at):
            yield ("near", name, place)
        for content in (c for c in obj.contains if c in kept):
            yield ("contains", name, content)
        if obj.watered:
            yield ("watered", name)
        if obj.toasted:
            yield ("toasted", name)
        if obj.running:
            yield ("running", name)
    for ob in world.obstructions:
        if ob.blocker in kept and ob.target in kept:
            yield ("blocker", ob.blocker)
            for h in ob.hands:
                yield ("blocking", ob.blocker, ob.target, h)

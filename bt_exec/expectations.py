"""Expectations about a run's end state, as scenario files write them:

    in(red arc toy, toy box a)     on(cereal box, tray)     contains(bowl, milk carton)
    watered(yellow pot)            toasted(bagel)           held(cup)
    robot at(side table)           hands empty              nothing on the floor
    every object on a surface

Checked against the world as the simulator shows it at the end (every
object, in view or not)."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from core.world import World

_CALL = re.compile(r"^\s*(not\s+)?([a-z ]+?)\s*\(\s*([^()]*?)\s*\)\s*$")
_ARITY = {"in": 2, "on": 2, "contains": 2, "watered": 1, "toasted": 1, "held": 1, "robot at": 1}
_PHRASES = ("hands empty", "nothing on the floor", "every object on a surface")


@dataclass(frozen=True)
class Expectation:
    text: str
    kind: str
    args: tuple[str, ...] = ()
    negated: bool = False

    @property
    def names(self) -> tuple[str, ...]:
        """Object names it mentions (tables for `robot at`)."""
        return self.args


def parse(text: str) -> Expectation:
    """ValueError with what was expected for anything else."""
    t = " ".join(str(text).split()).lower()
    if t in _PHRASES:
        return Expectation(t, t)
    m = _CALL.match(t)
    if m is None:
        raise ValueError(f"'{text}' is not an expectation; expected one of {', '.join(f'{k}(...)' for k in _ARITY)}, "
                         f"or {', '.join(repr(p) for p in _PHRASES)}")
    negated, kind, raw = bool(m.group(1)), m.group(2).strip(), m.group(3)
    if kind not in _ARITY:
        raise ValueError(f"unknown predicate '{kind}'; expected one of {', '.join(_ARITY)}")
    args = tuple(" ".join(a.split()) for a in raw.split(",")) if raw else ()
    if len(args) != _ARITY[kind] or not all(args):
        raise ValueError(f"'{text}': {kind} takes {_ARITY[kind]} object name(s)")
    return Expectation(t, kind, args, negated)


#: What each predicate's last argument must be (any one of these kinds), and
#: its first for the one-argument predicates: `core.world.kinds_of`.
_TAKES: dict[str, tuple[str, ...]] = {
    "in": ("receptacle", "box", "appliance"), "on": ("table", "support", "place"),
    "contains": ("receptacle", "box", "appliance"), "watered": ("plant",), "toasted": ("bread",),
    "held": ("graspable",), "robot at": ("table",),
}


def type_problem(e: Expectation, kinds: Callable[[str], frozenset[str] | None]) -> str | None:
    """Why `e` can never hold in any world of these objects (`kinds`: a
    name's category, affordances and "table" for a table; None: unknown), or None."""
    if len(e.args) == 2 and e.args[0] == e.args[1]:
        return f"'{e.text}' relates '{e.args[0]}' to itself; expected two different names"
    name = e.args[0] if e.kind == "contains" else (e.args[-1] if e.args else "")
    takes = _TAKES.get(e.kind)
    found = kinds(name) if takes else None
    if takes and found is not None and not found & set(takes):
        return f"'{e.text}' cannot hold: '{name}' is no {' or '.join(takes)}"
    return None


def contradiction(es: list[Expectation]) -> tuple[int, str] | None:
    """(index, why) of the first expectation that no end state can meet
    together with an earlier one: the same one asserted and negated, an
    object in or on two places, held and set down, held with the hands
    empty, a third object held, the robot at two tables.  A scenario that
    asks for both would fail whatever the robot did."""
    placed: dict[str, tuple[int, str]] = {}  # where in() or on() puts an object
    held = 0
    for j, e in enumerate(es):
        for i, f in enumerate(es[:j]):
            if (f.kind, f.args) == (e.kind, e.args) and f.negated != e.negated:
                return j, f"'{e.text}' contradicts end[{i}] '{f.text}'"
            if not (e.negated or f.negated) and _exclusive(f, e):
                return j, f"'{e.text}' cannot hold with end[{i}] '{f.text}'"
        if e.negated:
            continue
        held += e.kind == "held"
        if held > 2:
            return j, f"'{e.text}' asks a third object held; the robot has two hands"
        if e.kind in ("in", "on"):
            name, where = e.args
            if name in placed and placed[name][1] != where:
                return j, f"'{name}' is also expected at '{placed[name][1]}' (end[{placed[name][0]}])"
            placed[name] = (j, where)
    return None


def _exclusive(a: Expectation, b: Expectation) -> bool:
    """Two positive expectations that no world meets at once."""
    kinds = {a.kind, b.kind}
    if kinds == {"robot at"}:
        return a.args != b.args
    if "held" in kinds and kinds & {"hands empty", "every object on a surface"}:
        return True
    if "held" in kinds and kinds & {"in", "on"}:
        return a.args[0] == b.args[0]  # held, and set down in or on something
    return False


def check(e: Expectation, world: World, on_floor: list[str]) -> tuple[bool, str]:
    """Whether it holds, and what the world shows instead when it does not."""
    ok, detail = _check(e, world, on_floor)
    return (not ok, f"it does ({detail})" if ok else detail) if e.negated else (ok, detail)


def _check(e: Expectation, world: World, on_floor: list[str]) -> tuple[bool, str]:
    if e.kind == "hands empty":
        held = [o.name for o in world.objects if o.hand is not None]
        return not held, f"holding {', '.join(held)}" if held else "both hands empty"
    if e.kind == "nothing on the floor":
        return not on_floor, f"on the floor: {', '.join(on_floor)}" if on_floor else "nothing on the floor"
    if e.kind == "every object on a surface":
        loose = [o.name for o in world.objects if o.hand is not None] + on_floor
        return not loose, f"not on a surface: {', '.join(loose)}" if loose else "all on surfaces"
    if e.kind == "robot at":
        return world.robot.at == e.args[0], f"the robot is at {world.robot.at}"
    obj = world.get(e.args[0])
    if obj is None:
        return False, f"'{e.args[0]}' is not in the world"
    if e.kind == "in":
        return obj.in_ == e.args[1], f"'{obj.name}' is {_where(world, obj.name)}"
    if e.kind == "on":
        return obj.on == e.args[1], f"'{obj.name}' is {_where(world, obj.name)}"
    if e.kind == "contains":
        return e.args[1] in obj.contains, f"'{obj.name}' contains {', '.join(obj.contains) or 'nothing'}"
    if e.kind == "watered":
        return obj.watered, f"'{obj.name}' is {'' if obj.watered else 'not '}watered"
    if e.kind == "toasted":
        return obj.toasted, f"'{obj.name}' is {'' if obj.toasted else 'not '}toasted"
    if e.kind == "held":
        return obj.hand is not None, f"'{obj.name}' is {_where(world, obj.name)}"
    raise AssertionError(e.kind)


def _where(world: World, name: str) -> str:
    o = world.get(name)
    if o is None:
        return "gone"
    if o.hand is not None:
        return f"in the {o.hand} hand"
    if o.in_ is not None:
        return f"in {o.in_}"
    return f"on {o.on}"

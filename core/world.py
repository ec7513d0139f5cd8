"""The symbolic world state: what perception fills and the planner reads.

Immutable: a change is a new `World` (`model_copy(update=...)` or the
`with_*` helpers), so a state handed to a worker thread cannot change under
it.  Loaded from YAML and checked twice: pydantic checks the shape, then
`_first_problem` checks the rules a world must keep (each object in exactly
one place, a hand holds one object, ...).  Either failure is a `WorldError`
that names the file, the field and what was expected.

`World.from_dict` and `World.from_yaml` are the entry points.  `World(...)`
and `World.model_validate` are pydantic's own and raise its multi-line
`ValidationError`; the project calls them only on data it built itself.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

from core.catalogue import affordances_of, categories, categories_of
from core.errors import ArgumentError, InputError, WorldError, expect_path, expect_type, type_name
from core.language import VERB, Behaviour
from core.names import canonical_name, name_problem
from core.yamlio import load_yaml

Hand = Literal["left", "right"]
HANDS: tuple[Hand, Hand] = ("left", "right")
#: Where each hand rests, in the frame of the robot at its table (x ahead,
#: y to the left, z up; metres).  "The free hand nearest the object" measures
#: from here.
HAND_REST: Mapping[Hand, tuple[float, float, float]] = {
    "left": (0.35, 0.25, 0.9),
    "right": (0.35, -0.25, 0.9),
}


#: The largest coordinate a position may have (metres, in its table's frame).
MAX_COORDINATE = 100.0


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)


def not_bool(value: Any) -> Any:
    """A number written as one: YAML's true/false are not numbers here
    (pydantic would read true as 1), nor is text ('120' or ' 0.5 ', which
    pydantic would convert)."""
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got {str(value).lower()}")
    if isinstance(value, str):
        raise ValueError(f"expected a number, got the text {value!a}")
    return value


def only_bool(value: Any) -> Any:
    """true or false, written as one (pydantic would read 'yes', 'off' or 0)."""
    if not isinstance(value, bool):
        raise ValueError(f"expected true or false, got {value!a}")
    return value


#: A number written as one: `true` is no coordinate (nor a time, a seed).
Real = Annotated[float, BeforeValidator(not_bool)]
#: true or false, written as one.
Flag = Annotated[bool, BeforeValidator(only_bool)]


class WorldObject(_Frozen):
    """One perceived object and where it is: `on` a table or an object, `in`
    an object, or in a `hand` (exactly one of the three)."""

    name: str = Field(min_length=1)
    category: str
    on: str | None = None
    in_: str | None = Field(default=None, alias="in")
    hand: Hand | None = None
    position: tuple[Real, Real, Real] | None = None
    #: Table of the object's original place (`X locate X` goes back there);
    #: defaults to the table it stands at now.
    origin: str | None = None
    #: Held, but already standing where it was located (`locate` done,
    #: `release` not yet): only with `hand`.
    set_down: Flag = False
    contains: tuple[str, ...] = ()
    #: Held and carried next to these objects or over these tables (what
    #: `move` achieved; perception reads it from the poses); once set down,
    #: what it stands on (an object or a table).
    near: tuple[str, ...] = ()
    watered: Flag = False
    toasted: Flag = False
    #: An appliance that is on (its button pushed, not yet done).
    running: Flag = False
    #: Hands that can reach it from its table; `[]` means out of reach.
    reachable_by: tuple[Hand, ...] = HANDS

    @property
    def affordances(self) -> frozenset[str]:
        """What it can do or take, from its category's declaration."""
        return affordances_of(self.name, self.category)


class Obstruction(_Frozen):
    """`blocker`, where it stands, is in the way of `hands` reaching `target`."""

    blocker: str
    target: str
    hands: tuple[Hand, ...] = HANDS


class RobotState(_Frozen):
    at: str = Field(description="the table the base stands at")


class World(_Frozen):
    """Build one with `from_dict` or `from_yaml` (one-line `WorldError`s);
    `World(...)` is pydantic's constructor (its `ValidationError`)."""

    tables: tuple[str, ...] = Field(min_length=1)
    robot: RobotState
    objects: tuple[WorldObject, ...] = ()
    obstructions: tuple[Obstruction, ...] = ()

    @model_validator(mode="after")
    def _rules(self) -> World:
        problem = _first_problem(self)
        if problem is not None:
            field, expected = problem
            raise ValueError(f"{field}: {expected}")
        return self

    # -- queries -----------------------------------------------------------
    def get(self, name: str) -> WorldObject | None:
        try:
            return self._index().get(name)
        except TypeError:  # an unhashable name: caught, not checked first (planning calls this in loops)
            raise ArgumentError("World.get", "name", f"expected an object name (str), got {type_name(name)}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._index()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    def table_of(self, name: str) -> str | None:
        """The table an object stands at, following `on`/`in`; None while held."""
        seen: set[str] = set()
        obj = self.get(name)
        while obj is not None and obj.name not in seen:
            seen.add(obj.name)
            if obj.hand is not None:
                return None
            parent = obj.on if obj.on is not None else obj.in_
            if parent in self.tables:
                return parent
            obj = self.get(parent) if parent is not None else None
        return None

    def origin_of(self, name: str) -> str | None:
        obj = self.get(name)
        if obj is None:
            return None
        return obj.origin or self.table_of(name)

    def affordances(self, name: str) -> frozenset[str]:
        """The affordances of object `name` (empty for a table or an unknown name)."""
        obj = self.get(name)
        return obj.affordances if obj is not None else frozenset()

    def held_by(self, hand: Hand) -> str | None:
        return next((o.name for o in self.objects if o.hand == hand), None)

    def hand_holding(self, name: str) -> Hand | None:
        obj = self.get(name)
        return None if obj is None else obj.hand

    def free_hands(self) -> tuple[Hand, ...]:
        return tuple(h for h in HANDS if self.held_by(h) is None)

    def blockers_of(self, target: str, hand: Hand | None = None) -> tuple[str, ...]:
        return tuple(
            dict.fromkeys(
                o.blocker for o in self.obstructions
                if o.target == target and (hand is None or hand in o.hands)
            )
        )

    def hand_distance(self, name: str, hand: Hand) -> float:
        """Distance from a hand's rest pose to the object; 0 when unknown."""
        if hand not in HANDS:
            raise InputError("World.hand_distance", "hand", f"expected one of {', '.join(HANDS)}, got {hand!r}")
        obj = self.get(name)
        if obj is None or obj.position is None:
            return 0.0
        return math.dist(obj.position, HAND_REST[hand])

    # -- changes -----------------------------------------------------------
    def with_obstruction(self, blocker: str, target: str, hands: tuple[Hand, ...] = HANDS) -> World:
        """The same world, knowing that `blocker` is in the way of `target`."""
        self._object("World.with_obstruction", "blocker", blocker)
        self._object("World.with_obstruction", "target", target)
        known = any(o.blocker == blocker and o.target == target and set(hands) <= set(o.hands)
                    for o in self.obstructions)
        if known:
            return self
        data = self.to_dict()
        try:
            data["obstructions"].append(Obstruction(blocker=blocker, target=target, hands=hands).model_dump())
            return World.model_validate(data)
        except ValidationError as exc:
            raise _world_error("World.with_obstruction", exc) from None

    def with_unreachable(self, name: str, hand: Hand) -> World:
        """The same world, knowing that `hand` cannot reach `name`."""
        if hand not in HANDS:
            raise InputError("World.with_unreachable", "hand", f"expected one of {', '.join(HANDS)}, got {hand!r}")
        self._object("World.with_unreachable", "name", name)
        data = self.to_dict()
        for o in data["objects"]:
            if o["name"] == name:
                o["reachable_by"] = [h for h in o.get("reachable_by", HANDS) if h != hand]
        return World.model_validate(data)

    def _object(self, where: str, field: str, name: object) -> None:
        """What a change is about must be an object of this world: one it
        does not hold would be learnt about nothing, silently."""
        if name not in self:
            raise InputError(where, field, f"expected an object of this world, got {name!r}")

    # -- YAML --------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return self.model_dump(mode="json", by_alias=True, exclude_defaults=True) | {
            "tables": list(self.tables),
            "robot": self.robot.model_dump(),
            "obstructions": [o.model_dump(mode="json") for o in self.obstructions],
        }

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<world>") -> World:
        """A checked world from a mapping of the world format; `source` names
        it in errors (a file name)."""
        expect_type(source, str, "World.from_dict", "source", "a str naming where the data came from")
        if not isinstance(data, Mapping):
            raise WorldError(source, "", f"expected a mapping with tables, robot and objects, got {type(data).__name__}")
        try:
            world = cls.model_validate(dict(data))
        except ValidationError as exc:
            raise _world_error(source, exc) from None
        dangling = dangling_reference(world)
        if dangling is not None:
            raise WorldError(source, *dangling)
        return world

    @classmethod
    def from_yaml(cls, path: str | Path, *, extra_keys: tuple[str, ...] = ()) -> World:
        """Load a world file (a str or `os.PathLike` path); `extra_keys` are
        top-level keys another reader owns (a tuple or list of them: one
        string is not, `k in "behaviour"` would match its substrings)."""
        expect_path(path, "World.from_yaml", "path")
        if isinstance(extra_keys, str) or not isinstance(extra_keys, tuple | list) \
                or not all(isinstance(k, str) for k in extra_keys):
            raise ArgumentError("World.from_yaml", "extra_keys", f"expected a tuple or list of key names (str), "
                                                                 f"got {type_name(extra_keys)}")
        data = load_yaml(path)
        if isinstance(data, dict):
            data = {k: v for k, v in data.items() if k not in extra_keys}
        return cls.from_dict(data, str(path))

    @cached_property
    def _by_name(self) -> dict[str, WorldObject]:
        return {o.name: o for o in self.objects}

    def _index(self) -> dict[str, WorldObject]:
        return self._by_name


def as_world(world: object, where: str) -> World:
    """`world` if it is a `World`, else an `InputError` naming `where`."""
    if not isinstance(world, World):
        raise WorldError(where, "world", f"expected a core.world.World (World.from_dict or World.from_yaml), "
                                         f"got {type(world).__name__}")
    return world


def dangling_reference(world: World) -> tuple[str, str] | None:
    """A `contains` or `near` name that is no object or table of `world`, as
    (field, what was expected).  A world file must name only what it holds;
    a perceived world may (the bowl holds milk from a carton out of view)."""
    as_world(world, "dangling_reference")
    known = set(world.names) | set(world.tables)
    for i, o in enumerate(world.objects):
        for key, refs in (("contains", o.contains), ("near", o.near)):
            for j, ref in enumerate(refs):
                if ref not in known:
                    return f"objects[{i}].{key}[{j}]", f"expected an object or a table of this world, got '{ref}'"
    return None


def _world_error(source: str, exc: ValidationError) -> WorldError:
    err = exc.errors()[0]
    field = _format_loc(err["loc"])
    msg = str(err["msg"])
    if msg.startswith("Value error, "):
        field, _, msg = msg.removeprefix("Value error, ").partition(": ")
    elif err["type"] == "extra_forbidden":
        msg = "unknown key; expected only the keys of the world format"
    elif err["type"] == "literal_error":
        msg = f"expected one of {', '.join(HANDS)}, got {err.get('input')!r}"
    else:
        msg = f"{msg.lower()} (got {err.get('input')!r})"
    return WorldError(source, field, msg)


def _format_loc(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _first_problem(world: World) -> tuple[str, str] | None:
    """The first rule the world breaks, as (field, what was expected)."""
    return next(_problems(world), None)


def _problems(w: World) -> Iterator[tuple[str, str]]:
    tables = set(w.tables)
    if len(tables) != len(w.tables):
        yield "tables", "expected distinct table names"
    if w.robot.at not in tables:
        yield "robot.at", f"expected one of the tables ({', '.join(w.tables)}), got '{w.robot.at}'"
    for i, t in enumerate(w.tables):
        if not t.strip():
            yield f"tables[{i}]", "expected a table's name, got an empty one"
        elif t != canonical_name(t):
            yield f"tables[{i}]", f"expected a lower-case name of single-spaced words ('{canonical_name(t)}'), got '{t}'"
        elif (bad_table := name_problem(t)) is not None:  # behaviours name tables as they name objects
            yield f"tables[{i}]", bad_table
    names: dict[str, int] = {}
    known_categories = categories()
    for i, o in enumerate(w.objects):
        f = f"objects[{i}]"
        if o.name != canonical_name(o.name):
            yield f"{f}.name", (f"expected a lower-case name of single-spaced words ({canonical_name(o.name)!a}), "
                                f"got {o.name!a}: commands, plans and expectations name objects in lower case")
        bad_name = name_problem(o.name)
        if bad_name is not None:
            yield f"{f}.name", bad_name
        if o.position is not None and not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in o.position):
            yield f"{f}.position", f"expected finite coordinates within {MAX_COORDINATE:g} m, got {list(o.position)}"
        elif o.position is not None and not 0.0 <= o.position[2] <= MAX_HEIGHT:
            yield f"{f}.position", (f"expected a height z from 0 to {MAX_HEIGHT:g} m (objects stand on their table "
                                    f"or on another object), got {o.position[2]:g}")
        yield from _state_problems(f, o)
        if o.name in names or o.name in tables:
            yield f"{f}.name", f"'{o.name}' is listed twice; expected each object once"
        names[o.name] = i
        if o.category not in known_categories:
            yield f"{f}.category", f"unknown category '{o.category}'; expected one of {', '.join(known_categories)}"
        listed = categories_of(o.name)
        if listed and o.category not in listed:
            yield f"{f}.category", f"'{o.name}' is a {' / '.join(listed)} in the catalogue, got '{o.category}'"
        places = [p for p, v in (("on", o.on), ("in", o.in_), ("hand", o.hand)) if v is not None]
        if len(places) > 1:
            yield f, f"'{o.name}' is in two places ({' and '.join(places)}); expected exactly one of on, in, hand"
        if not places:
            yield f, f"'{o.name}' is nowhere; expected exactly one of on, in, hand"
        if o.set_down and o.hand is None:
            yield f"{f}.set_down", "expected set_down only on a held object (located, not yet released)"
        if o.origin is not None and o.origin not in tables:
            yield f"{f}.origin", f"expected one of the tables ({', '.join(w.tables)}), got '{o.origin}'"
        if o.near and o.hand is None:
            yield f"{f}.near", "expected near only on a held object (carried there, not yet set down)"
        if len(set(o.reachable_by)) != len(o.reachable_by):
            yield f"{f}.reachable_by", "expected each hand at most once"
    by_name = {o.name: o for o in w.objects}
    holder: dict[str, str] = {}
    for i, o in enumerate(w.objects):
        f = f"objects[{i}]"
        if o.on is not None and o.on not in tables and o.on not in by_name:
            yield f"{f}.on", f"expected a table or an object of this world, got '{o.on}'"
        if o.in_ is not None and o.in_ not in by_name:
            yield f"{f}.in", f"expected an object of this world, got '{o.in_}'"
        elif o.in_ is not None and not by_name[o.in_].affordances & HOLDERS:
            yield f"{f}.in", (f"'{o.in_}' ({by_name[o.in_].category}) holds nothing; expected a receptacle, a box "
                              "or an appliance")
        for j, ref in enumerate(o.contains):
            if ref == o.name or ref in tables:
                yield f"{f}.contains[{j}]", f"expected another object poured or put into '{o.name}', got '{ref}'"
        parent = by_name.get(o.on or o.in_ or "")
        if parent is not None and parent.hand is not None:
            yield f, f"'{o.name}' stands on or in '{parent.name}', which is held; expected a held object to carry nothing"
        if o.hand is not None:
            if o.hand in holder:
                yield f"{f}.hand", f"the {o.hand} hand already holds '{holder[o.hand]}'; expected one object per hand"
            holder[o.hand] = o.name
        if o.hand is None and o.name not in tables and _stands_nowhere(w, o.name):
            yield f, f"'{o.name}' is not on any table (its on/in chain loops); expected a chain ending at a table"
    for i, ob in enumerate(w.obstructions):
        f = f"obstructions[{i}]"
        for key in ("blocker", "target"):
            name = getattr(ob, key)
            if name not in by_name:
                yield f"{f}.{key}", f"expected an object of this world, got '{name}'"
            elif by_name[name].hand is not None:
                yield f"{f}.{key}", f"'{name}' is held; expected an object standing at a table"
        if not ob.hands or len(set(ob.hands)) != len(ob.hands):
            yield f"{f}.hands", "expected the hands it blocks, each at most once (leave hands out for both)"
        if ob.blocker == ob.target:
            yield f, "expected the blocker and the target to differ"
        elif ob.blocker in by_name and ob.target in by_name and w.table_of(ob.blocker) != w.table_of(ob.target):
            yield f, f"'{ob.blocker}' and '{ob.target}' stand at different tables; expected them at one table"


#: The affordances of what can hold another object `in` it.
HOLDERS = frozenset({"receptacle", "box", "appliance"})
#: The highest an object may be given (metres): tables are 0.72 m high.
MAX_HEIGHT = 3.0
def kinds_of(world: World, name: str, added: Mapping[str, str] | None = None) -> frozenset[str] | None:
    """What `name` is, as verbs declare their arguments' types: its category
    and affordances, "table" for a table; None for a name the world does not
    hold (unknown: it fits anywhere).  `added`: objects a scenario's timeline
    adds, by name, with their categories."""
    if name in world.tables:
        return frozenset({"table"})
    obj = world.get(name)
    if obj is not None:
        return obj.affordances | {obj.category}
    if added and name in added:
        return affordances_of(name, added[name]) | {added[name]}
    return None


def type_problem(world: World, b: Behaviour, added: Mapping[str, str] | None = None) -> str | None:
    """Why `b`'s subject or object is not of a kind its verb takes
    (`core.language.Verb.subject_takes`, `object_takes`), or None."""
    verb = VERB[b.verb]
    if b.verb == "go":  # `T go T`: the subject is the table driven to
        return None if b.subject in world.tables else f"'{b.subject}' is no table; go takes a table"
    subject = kinds_of(world, b.subject, added)
    takes = verb.subject_takes
    if takes == ("button",):
        takes = ("button", "appliance")  # `button push button`, or the appliance whose button it is
    elif b.subject == "button":
        return f"the button only takes push, not {b.verb}"
    if b.subject != "button" and subject is not None and takes and not subject & set(takes):
        return f"'{b.subject}' cannot be the subject of {b.verb}; expected {' or '.join(takes)}"
    if verb.one_object or (b.object == b.subject and "self" in verb.object_takes):
        return None
    takes = tuple(k for k in verb.object_takes if k != "self")
    obj = kinds_of(world, b.object, added)
    if obj is not None and takes and not obj & set(takes):
        return f"'{b.object}' cannot be the object of {b.verb}; expected {' or '.join(takes)}"
    return None


def _state_problems(f: str, o: WorldObject) -> Iterator[tuple[str, str]]:
    """States an object of its category cannot be in."""
    affords = o.affordances | {o.category}
    for key, value, needs, what in (("watered", o.watered, "plant", "a plant (a pot)"),
                                    ("running", o.running, "appliance", "an appliance"),
                                    ("toasted", o.toasted, "bread", "bread")):
        if value and needs not in affords:
            yield f"{f}.{key}", f"'{o.name}' ({o.category}) cannot be {key}; expected it only on {what}"
    if o.contains and not affords & HOLDERS:
        yield f"{f}.contains", f"'{o.name}' ({o.category}) holds nothing; expected contains only on a receptacle"


def _stands_nowhere(w: World, name: str) -> bool:
    seen: set[str] = set()
    obj = w.get(name)
    while obj is not None:
        if obj.name in seen:
            return True
        seen.add(obj.name)
        if obj.hand is not None:
            return False
        parent = obj.on if obj.on is not None else obj.in_
        if parent is None or parent in w.tables:
            return False
        obj = w.get(parent)
    return False

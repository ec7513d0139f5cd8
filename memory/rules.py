"""The contract's plan rules, as code: (family, command, objects) -> plan.

Deterministic, so the dataset's labels carry no noise (the paper's own data
had random and buggy labels that capped its exact match near 72 %).  The
generator calls `plan_for` with what it chose to say in the command; the
rules then read only the object list and those choices.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from core.catalogue import categories_of, kind_of
from core.language import Behaviour

FAMILIES: tuple[str, ...] = ("toys", "watering", "toast", "cereal", "drinks", "tidy", "drink on request")
_BOXES = {"red": "toy box a", "green": "toy box b", "blue": "toy box c"}
_COLOUR_ORDER = ("red", "green", "blue")


@dataclass(frozen=True)
class Intent:
    """What the command says beyond its family: a target word (a pot's
    colour or size), named objects (a bread, a drink, objects to tidy) and
    a place (tray or table)."""

    word: str | None = None
    named: tuple[str, ...] = ()
    place: str | None = None


def is_a(name: str, category: str) -> bool:
    return category in categories_of(name)


def plan_for(family: str, objects: Sequence[str], intent: Intent) -> list[Behaviour]:
    return list(_RULES[family](list(objects), intent))


def _toys(objects: list[str], intent: Intent) -> list[Behaviour]:
    toys = [o for o in objects if is_a(o, "toy")]
    out: list[Behaviour] = []
    for colour in _COLOUR_ORDER:
        box = _BOXES[colour]
        for t in (t for t in toys if t.split()[0] == colour):
            if box in objects:
                out += [Behaviour(t, "grasp", t), Behaviour(t, "throw", box)]
    return out


def _watering(objects: list[str], intent: Intent) -> list[Behaviour]:
    sprinklers = [o for o in objects if is_a(o, "sprinkler")]
    pots = [o for o in objects if is_a(o, "pot")]
    if not sprinklers or not pots:
        return []
    s = sprinklers[0]
    targets = [p for p in pots if intent.word is None or p.split()[0] == intent.word]
    return [Behaviour(s, "grasp", s), *(Behaviour(s, "pour", p) for p in targets), Behaviour(s, "locate", s)]


def _toast(objects: list[str], intent: Intent) -> list[Behaviour]:
    breads = [o for o in objects if is_a(o, "bread")]
    toasters = [o for o in objects if is_a(o, "toaster")]
    plates = [o for o in objects if is_a(o, "plate")]
    if not breads or not toasters or not plates:
        return []
    named = [n for n in intent.named if n in breads and n != "bread"]
    b, t, p = (named[0] if named else breads[0]), toasters[0], plates[0]
    return [Behaviour(b, "grasp", b), Behaviour(b, "locate", t), Behaviour(b, "put", t),
            Behaviour("button", "push", "button"), Behaviour(t, "wait", t), Behaviour(b, "grasp", b),
            Behaviour(b, "locate", p), Behaviour(b, "release", b)]


def _part(x: str, verb: str, target: str, back: bool = True) -> list[Behaviour]:
    return [Behaviour(x, "grasp", x), Behaviour(x, "move", target), Behaviour(x, verb, target),
            Behaviour(x, "locate", x if back else target), Behaviour(x, "release", x)]


def _cereal(objects: list[str], intent: Intent) -> list[Behaviour]:
    bowls = [o for o in objects if is_a(o, "bowl")]
    if not bowls:
        return []
    w = bowls[0]
    out: list[Behaviour] = []
    for category in ("cereal", "milk"):
        found = [o for o in objects if is_a(o, category)]
        if found:
            out += _part(found[0], "pour", w)
    return out


def _verb_for(item: str) -> str:
    if is_a(item, "shaker"):
        return "sprinkle"
    if is_a(item, "squeezer"):
        return "squeeze"
    return "pour"


DRINK_ITEMS = ("drink", "sauce", "shaker", "squeezer", "milk")


def _drinks(objects: list[str], intent: Intent) -> list[Behaviour]:
    items = [o for o in objects if any(is_a(o, c) for c in DRINK_ITEMS)]
    containers = [o for o in objects if is_a(o, "container")]
    if not items or not containers:
        return []
    named = [n for n in intent.named if n in items]
    i, c = (named[0] if named else items[0]), containers[0]
    return [Behaviour(i, "grasp", i), Behaviour(i, _verb_for(i), c), Behaviour(i, "locate", i),
            Behaviour(i, "release", i)]


def _tidy(objects: list[str], intent: Intent) -> list[Behaviour]:
    place = intent.place or "tray"
    if place != "table" and place not in objects:
        return []
    if intent.named:
        xs = [o for o in objects if o in intent.named]
    else:
        xs = [o for o in objects if is_a(o, "cereal") or is_a(o, "milk")]
    out: list[Behaviour] = []
    for x in xs:
        out += [Behaviour(x, "grasp", x), Behaviour(x, "move", place), Behaviour(x, "locate", place),
                Behaviour(x, "release", x)]
    return out


def _drink_on_request(objects: list[str], intent: Intent) -> list[Behaviour]:
    cups = [o for o in objects if is_a(o, "container") and kind_of(o) == "cup"]
    named = [n for n in intent.named if n in objects]
    if not cups or not named:
        return []
    r, d = cups[0], named[0]
    return [Behaviour(r, "grasp", r), Behaviour(r, "move", "table"), Behaviour(r, "locate", "table"),
            Behaviour(r, "release", r), Behaviour(d, "grasp", d), Behaviour(d, "pour", r),
            Behaviour(d, "locate", d), Behaviour(d, "release", d)]


_RULES = {
    "toys": _toys, "watering": _watering, "toast": _toast, "cereal": _cereal, "drinks": _drinks,
    "tidy": _tidy, "drink on request": _drink_on_request,
}


def intents(family: str, objects: Sequence[str]) -> list[Intent]:
    """Every intent a command of `family` could carry over these objects: the
    choices the dataset's commands make (a pot's word, a named bread or
    drink, one or two objects to tidy and a place)."""
    objs = list(objects)
    if family == "watering":
        words = sorted({p.split()[0] for p in objs if is_a(p, "pot") and len(p.split()) > 1})
        return [Intent(), *(Intent(word=w) for w in words)]
    if family in ("toast", "drinks"):
        cats = ("bread",) if family == "toast" else DRINK_ITEMS
        return [Intent(), *(Intent(named=(o,)) for o in dict.fromkeys(objs) if any(is_a(o, c) for c in cats))]
    if family == "tidy":
        nameable = [o for o in dict.fromkeys(objs) if o != "tray"]
        subsets = [(a,) for a in nameable] + [(a, b) for i, a in enumerate(nameable) for b in nameable[i + 1:]]
        return [Intent(named=n, place=p) for p in ("tray", "table") for n in [(), *subsets]]
    if family == "drink on request":
        return [Intent(named=(o,)) for o in dict.fromkeys(objs) if kind_of(o) != "cup"]
    return [Intent()]


def continuations(family: str, objects: Sequence[str], prefix: Sequence[Behaviour]) -> set[tuple[Behaviour, ...]]:
    """The distinct rests of every plan of `family` over `objects` that starts
    with `prefix`: one element when what the user did settles what is left,
    several when only the words of a command could."""
    n = len(prefix)
    plans = (plan_for(family, objects, i) for i in intents(family, objects))
    return {tuple(p[n:]) for p in plans if len(p) >= n and tuple(p[:n]) == tuple(prefix)}

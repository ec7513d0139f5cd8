"""The object catalogue: every category declared once, with what the rest
of the system needs to know about it.

A `Category` holds its object names (contract v1: lower case, full words,
`red arc toy`), its affordances (the static PDDL predicates the planner
reads: graspable, pourable, receives a pour, is a place, an appliance with a
button, ...), the shape it gets in simulation and whether it is a flat
surface things are set on top of.  The PDDL problem generator, the internal
simulator's explanations, the robot's scene, skills and perception, the
simulated user's recognizer and the memory's dataset rules read these
declarations instead of testing names.  `register_category` adds one (see
docs/extending.md); a few names belong to two categories (`blue bowl` is a
bowl and a container), as the contract lists them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from itertools import product
from typing import Literal

ShapeKind = Literal["box", "cylinder", "open box"]


@dataclass(frozen=True)
class Shape:
    """A primitive body for the simulator.  Graspable things are at most
    7 cm across the fingers (the Panda opens 8 cm); wide receptacles are open
    boxes (walls and a floor) so things can be put or thrown into them."""

    kind: ShapeKind
    #: Half extents (x, y, z) for boxes and open boxes; (radius, radius,
    #: half height) for cylinders.  Metres.
    half: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    mass: float = 0.2
    #: Wall thickness of an open box.
    wall: float = 0.008

    @property
    def height(self) -> float:
        return 2 * self.half[2]

    @property
    def width(self) -> float:
        """Across the fingers (world y for the robot's side grasp)."""
        return 2 * self.half[1]

    @property
    def wide(self) -> bool:
        """Too wide for the fingers: grasped at the near rim instead."""
        return self.width > 0.07


#: The affordances (static predicates of domains/pddl/home.pddl) and what
#: each says of an object, as the internal simulator explains a failure.
AFFORDANCES: Mapping[str, str] = {
    "graspable": "something a hand can lift", "pourable": "something that pours",
    "sprinkler": "a sprinkler", "shaker": "a shaker (salt, pepper, sugar)",
    "squeezer": "a squeezer (ketchup, mayonnaise)", "receptacle": "a bowl, cup, pot, plate or container",
    "plant": "a pot", "appliance": "an appliance", "box": "a box", "place": "a place",
    "support": "a surface to set things on", "destination": "somewhere to carry things to",
}
#: Affordances that make an object somewhere `X move Y` may carry things to.
DESTINATIONS = frozenset({"receptacle", "plant", "appliance", "box", "place", "support"})


@dataclass(frozen=True)
class Kind:
    """A noun inside a category whose objects differ from the rest of it
    (a container `bottle` pours, a container `sprinkler` waters)."""

    noun: str
    affordances: frozenset[str] = frozenset()
    shape: Shape | None = None


@dataclass(frozen=True)
class Category:
    name: str
    names: tuple[str, ...]
    affordances: frozenset[str]
    #: The body it gets in simulation; None: the simulator has no model.
    shape: Shape | None = None
    #: A flat surface (a tray, a plate): things are set on top of it, the
    #: simulated user's ghosted hand passes over it.
    flat: bool = False
    kinds: tuple[Kind, ...] = ()
    #: In the behaviour language's contract (the memory was trained on it).
    contract: bool = True

    def kind_of(self, name: str) -> Kind | None:
        """The kind whose noun ends `name` (`blue bottle` -> bottle)."""
        return next((k for k in self.kinds if name == k.noun or name.endswith(" " + k.noun)), None)

    def affordances_of(self, name: str) -> frozenset[str]:
        kind = self.kind_of(name)
        found = self.affordances | (kind.affordances if kind is not None else frozenset())
        return found | {"destination"} if found & DESTINATIONS else found

    def shape_of(self, name: str) -> Shape | None:
        kind = self.kind_of(name)
        return kind.shape if kind is not None and kind.shape is not None else self.shape


def _join(*words: str) -> str:
    return " ".join(w for w in words if w)


_COLOURS = ("red", "green", "blue")
_SHAPES = ("arc", "square", "cylinder", "triangle")
_POT_PREFIXES = ("", "big", "small", "red", "green", "blue", "yellow", "brown")
_PLATE_PREFIXES = ("", "white", "blue", "red", "green", "yellow", "small", "big")
_CONTAINER_PREFIXES = ("", "blue", "yellow", "green", "red", "pink", "purple")
_G = frozenset({"graspable"})
_BOWL_SHAPE = Shape("open box", (0.06, 0.06, 0.035), (0.9, 0.9, 0.85, 1), 0.15)

#: The contract's categories, in the contract's order.
CONTRACT_CATEGORIES: tuple[Category, ...] = (
    Category("toy", tuple(_join(c, s, "toy") for c, s in product(_COLOURS, _SHAPES)), _G,
             Shape("box", (0.025, 0.025, 0.025), (0.8, 0.8, 0.8, 1), 0.05)),
    Category("toy box", ("toy box a", "toy box b", "toy box c"), frozenset({"box"}),
             Shape("open box", (0.09, 0.09, 0.06), (0.6, 0.45, 0.3, 1), 1.0, 0.01)),
    Category("pot", tuple(_join(p, k) for k in ("pot", "flowerpot") for p in _POT_PREFIXES),
             _G | {"receptacle", "plant"}, Shape("open box", (0.06, 0.06, 0.06), (0.55, 0.35, 0.2, 1), 0.4)),
    # a receptacle too: the contract counts every sprinkler as a container (a drink's, when it is the first)
    Category("sprinkler", tuple(_join(p, "sprinkler") for p in _POT_PREFIXES),
             _G | {"pourable", "sprinkler", "receptacle"},
             Shape("cylinder", (0.032, 0.032, 0.09), (0.3, 0.6, 0.3, 1), 0.3)),
    Category("bread", ("bread", "white bread", "wheat bread", "whole grain bread", "french bread", "croissant",
                       "bagel", "donut", "rolls", "hot dog bun"), _G,
             Shape("box", (0.05, 0.03, 0.04), (0.85, 0.65, 0.35, 1), 0.05)),
    Category("plate", tuple(_join(p, k) for k in ("dish", "plate") for p in _PLATE_PREFIXES),
             _G | {"receptacle", "support"}, Shape("box", (0.09, 0.09, 0.008), (0.95, 0.95, 0.95, 1), 0.2), flat=True),
    Category("toaster", ("toaster", "big toaster", "small toaster", "toaster oven", "oven", "grill"),
             frozenset({"appliance", "support"}), Shape("open box", (0.1, 0.09, 0.08), (0.7, 0.7, 0.72, 1), 2.0, 0.012)),
    Category("bowl", ("bowl", "blue bowl", "yellow bowl", "green bowl", "red bowl", "pink bowl", "purple bowl"),
             _G | {"receptacle"}, _BOWL_SHAPE),
    Category("cereal", ("cereal", "corn flake cereal", "special k cereal", "frosted flakes cereal",
                        "chocolate chex cereal", "cereal box"), _G | {"pourable"},
             Shape("box", (0.06, 0.03, 0.11), (0.9, 0.55, 0.15, 1), 0.3)),
    Category("milk", ("milk", "fresh milk", "chocolate milk", "strawberry milk", "banana milk", "milk carton"),
             _G | {"pourable"}, Shape("box", (0.033, 0.033, 0.1), (0.95, 0.95, 0.95, 1), 0.4)),
    Category("shaker", ("pepper", "salt", "sugar"), _G | {"shaker"},
             Shape("cylinder", (0.022, 0.022, 0.05), (0.25, 0.25, 0.25, 1), 0.1)),
    Category("squeezer", ("ketchup", "mayonnaise"), _G | {"squeezer"},
             Shape("cylinder", (0.026, 0.026, 0.08), (0.85, 0.2, 0.1, 1), 0.2)),
    Category("drink", ("coffee", "water", "soda", "coke", "cola", "cocacola", "sprite", "mountain dew", "fanta",
                       "pepsi", "juice", "orange juice", "apple juice", "grape juice", "kiwi juice"), _G | {"pourable"},
             Shape("cylinder", (0.032, 0.032, 0.1), (0.3, 0.5, 0.9, 1), 0.4)),
    Category("sauce", ("soy sauce", "chili sauce", "hot sauce", "barbecue sauce", "wine sauce"), _G | {"pourable"},
             Shape("cylinder", (0.025, 0.025, 0.08), (0.4, 0.2, 0.1, 1), 0.2)),
    Category("container", tuple(_join(p, k) for k in ("bowl", "bottle", "cup", "sprinkler", "sauce container")
                                for p in _CONTAINER_PREFIXES), _G | {"receptacle"},
             Shape("cylinder", (0.032, 0.032, 0.06), (0.6, 0.8, 0.95, 1), 0.15),
             kinds=(Kind("bowl", shape=_BOWL_SHAPE),
                    Kind("bottle", frozenset({"pourable"}),
                         Shape("cylinder", (0.032, 0.032, 0.1), (0.6, 0.8, 0.95, 1), 0.4)),
                    Kind("cup", shape=Shape("cylinder", (0.034, 0.034, 0.05), (0.6, 0.8, 0.95, 1), 0.1)),
                    Kind("sprinkler", frozenset({"pourable", "sprinkler"})),
                    Kind("sauce container", frozenset({"pourable"})))),
    Category("place", ("table", "tray"), frozenset({"place"}),
             Shape("box", (0.14, 0.22, 0.01), (0.5, 0.5, 0.55, 1), 0.5), flat=True),
    Category("other", ("flower",), _G, Shape("cylinder", (0.015, 0.015, 0.09), (0.9, 0.3, 0.6, 1), 0.05)),
)


@dataclass
class _Registry:
    by_name: dict[str, Category] = field(default_factory=lambda: {c.name: c for c in CONTRACT_CATEGORIES})


_REGISTRY = _Registry()


def register_category(category: Category) -> None:
    """Declare a new category (its names, affordances and shape); every
    layer reads it from here.  A name already declared is an error."""
    if category.name in _REGISTRY.by_name:
        raise ValueError(f"category '{category.name}' is already declared")
    _REGISTRY.by_name[category.name] = category
    _clear_caches()


def unregister_category(name: str) -> None:
    """Forget a category added with `register_category` (the contract's stay)."""
    if any(c.name == name for c in CONTRACT_CATEGORIES):
        raise ValueError(f"category '{name}' is part of the contract and cannot be removed")
    _REGISTRY.by_name.pop(name, None)
    _clear_caches()


def _clear_caches() -> None:
    categories_of.cache_clear()
    all_names.cache_clear()
    _affordances.cache_clear()


def category(name: str) -> Category:
    """The declaration of category `name` (KeyError when none)."""
    return _REGISTRY.by_name[name]


def catalogue() -> dict[str, list[str]]:
    """`{category: [object names]}`, a fresh copy the caller may change."""
    return {c.name: list(c.names) for c in _REGISTRY.by_name.values()}


def categories() -> tuple[str, ...]:
    return tuple(_REGISTRY.by_name)


@cache
def categories_of(name: str) -> tuple[str, ...]:
    """Every category that lists `name` (empty for a name outside the catalogue)."""
    return tuple(c.name for c in _REGISTRY.by_name.values() if name in c.names)


@cache
def all_names() -> frozenset[str]:
    return frozenset(n for c in _REGISTRY.by_name.values() for n in c.names)


def kind_of(name: str) -> str | None:
    """The kind noun of `name` in the categories that list it (`blue cup`
    -> `cup`), None when none declares one."""
    for cat in categories_of(name):
        kind = category(cat).kind_of(name)
        if kind is not None:
            return kind.noun
    return None


def affordances_of(name: str, category_name: str) -> frozenset[str]:
    """What object `name` of `category_name` can do or take (empty for an
    undeclared category)."""
    return _affordances(name, category_name)


@cache
def _affordances(name: str, category_name: str) -> frozenset[str]:
    cat = _REGISTRY.by_name.get(category_name)
    return cat.affordances_of(name) if cat is not None else frozenset()

"""The object catalogue of the behaviour language (contract v1).

Names are lower case and keep their full words (`red arc toy`); a few names
belong to two categories (`blue bowl` is a bowl and a container, `sprinkler`
a sprinkler and a container), as the contract lists them.
"""

from __future__ import annotations

from functools import cache
from itertools import product

_COLOURS = ("red", "green", "blue")
_SHAPES = ("arc", "square", "cylinder", "triangle")
_POT_PREFIXES = ("", "big", "small", "red", "green", "blue", "yellow", "brown")
_PLATE_PREFIXES = ("", "white", "blue", "red", "green", "yellow", "small", "big")
_CONTAINER_PREFIXES = ("", "blue", "yellow", "green", "red", "pink", "purple")


def _join(*words: str) -> str:
    return " ".join(w for w in words if w)


@cache
def _catalogue() -> dict[str, tuple[str, ...]]:
    return {
        "toy": tuple(_join(c, s, "toy") for c, s in product(_COLOURS, _SHAPES)),
        "toy box": ("toy box a", "toy box b", "toy box c"),
        "pot": tuple(_join(p, k) for k in ("pot", "flowerpot") for p in _POT_PREFIXES),
        "sprinkler": tuple(_join(p, "sprinkler") for p in _POT_PREFIXES),
        "bread": (
            "bread", "white bread", "wheat bread", "whole grain bread",
            "french bread", "croissant", "bagel", "donut", "rolls", "hot dog bun",
        ),
        "plate": tuple(_join(p, k) for k in ("dish", "plate") for p in _PLATE_PREFIXES),
        "toaster": ("toaster", "big toaster", "small toaster", "toaster oven", "oven", "grill"),
        "bowl": ("bowl", "blue bowl", "yellow bowl", "green bowl", "red bowl",
                 "pink bowl", "purple bowl"),
        "cereal": ("cereal", "corn flake cereal", "special k cereal",
                   "frosted flakes cereal", "chocolate chex cereal", "cereal box"),
        "milk": ("milk", "fresh milk", "chocolate milk", "strawberry milk",
                 "banana milk", "milk carton"),
        "shaker": ("pepper", "salt", "sugar"),
        "squeezer": ("ketchup", "mayonnaise"),
        "drink": ("coffee", "water", "soda", "coke", "cola", "cocacola", "sprite",
                  "mountain dew", "fanta", "pepsi", "juice", "orange juice",
                  "apple juice", "grape juice", "kiwi juice"),
        "sauce": ("soy sauce", "chili sauce", "hot sauce", "barbecue sauce", "wine sauce"),
        "container": tuple(
            _join(p, k)
            for k in ("bowl", "bottle", "cup", "sprinkler", "sauce container")
            for p in _CONTAINER_PREFIXES
        ),
        "place": ("table", "tray"),
        "other": ("flower",),
    }


def catalogue() -> dict[str, list[str]]:
    """`{category: [object names]}`, a fresh copy the caller may change."""
    return {k: list(v) for k, v in _catalogue().items()}


def categories() -> tuple[str, ...]:
    return tuple(_catalogue())


@cache
def categories_of(name: str) -> tuple[str, ...]:
    """Every category that lists `name` (empty for a name outside the catalogue)."""
    return tuple(c for c, names in _catalogue().items() if name in names)


@cache
def all_names() -> frozenset[str]:
    return frozenset(n for names in _catalogue().values() for n in names)

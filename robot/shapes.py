"""What each category of object looks like in the simulator: primitive
shapes with plausible sizes.  Graspable things are at most 7 cm across the
fingers (the Panda opens 8 cm); wide receptacles are open boxes (walls and a
floor) so that things can be put or thrown into them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Kind = Literal["box", "cylinder", "open box"]

_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.15, 0.15, 1), "green": (0.2, 0.7, 0.25, 1), "blue": (0.2, 0.35, 0.85, 1),
    "yellow": (0.95, 0.85, 0.2, 1), "brown": (0.55, 0.35, 0.2, 1), "pink": (0.95, 0.55, 0.7, 1),
    "purple": (0.55, 0.3, 0.7, 1), "white": (0.95, 0.95, 0.95, 1),
}


@dataclass(frozen=True)
class Shape:
    kind: Kind
    #: Half extents (x, y, z) for boxes and open boxes; (radius, radius,
    #: half height) for cylinders.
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


_BY_CATEGORY: dict[str, Shape] = {
    "toy": Shape("box", (0.025, 0.025, 0.025), (0.8, 0.8, 0.8, 1), 0.05),
    "toy box": Shape("open box", (0.09, 0.09, 0.06), (0.6, 0.45, 0.3, 1), 1.0, 0.01),
    "pot": Shape("open box", (0.06, 0.06, 0.06), (0.55, 0.35, 0.2, 1), 0.4),
    "sprinkler": Shape("cylinder", (0.032, 0.032, 0.09), (0.3, 0.6, 0.3, 1), 0.3),
    "bread": Shape("box", (0.05, 0.03, 0.04), (0.85, 0.65, 0.35, 1), 0.05),
    "plate": Shape("box", (0.09, 0.09, 0.008), (0.95, 0.95, 0.95, 1), 0.2),
    "toaster": Shape("open box", (0.1, 0.09, 0.08), (0.7, 0.7, 0.72, 1), 2.0, 0.012),
    "bowl": Shape("open box", (0.06, 0.06, 0.035), (0.9, 0.9, 0.85, 1), 0.15),
    "cereal": Shape("box", (0.06, 0.03, 0.11), (0.9, 0.55, 0.15, 1), 0.3),
    "milk": Shape("box", (0.033, 0.033, 0.1), (0.95, 0.95, 0.95, 1), 0.4),
    "shaker": Shape("cylinder", (0.022, 0.022, 0.05), (0.25, 0.25, 0.25, 1), 0.1),
    "squeezer": Shape("cylinder", (0.026, 0.026, 0.08), (0.85, 0.2, 0.1, 1), 0.2),
    "drink": Shape("cylinder", (0.032, 0.032, 0.1), (0.3, 0.5, 0.9, 1), 0.4),
    "sauce": Shape("cylinder", (0.025, 0.025, 0.08), (0.4, 0.2, 0.1, 1), 0.2),
    "container": Shape("cylinder", (0.032, 0.032, 0.06), (0.6, 0.8, 0.95, 1), 0.15),
    "place": Shape("box", (0.14, 0.22, 0.01), (0.5, 0.5, 0.55, 1), 0.5),
    "other": Shape("cylinder", (0.015, 0.015, 0.09), (0.9, 0.3, 0.6, 1), 0.05),
}

_BY_NAME_WORD: dict[str, Shape] = {
    "bottle": Shape("cylinder", (0.032, 0.032, 0.1), (0.6, 0.8, 0.95, 1), 0.4),
    "cup": Shape("cylinder", (0.034, 0.034, 0.05), (0.6, 0.8, 0.95, 1), 0.1),
    "bowl": _BY_CATEGORY["bowl"],
}


def has_model(category: str) -> bool:
    return category in _BY_CATEGORY


def shape_of(name: str, category: str) -> Shape:
    """The shape of `name`; the colour word of the name tints it.  KeyError
    for a category with no model (the scene builder turns it into a
    `SceneError`)."""
    base = _BY_CATEGORY[category]
    if category == "container":
        base = next((s for w, s in _BY_NAME_WORD.items() if w in name.split()), base)
    colour = next((_COLOURS[w] for w in name.split() if w in _COLOURS), None)
    if colour is None:
        return base
    return Shape(base.kind, base.half, colour, base.mass, base.wall)

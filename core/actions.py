"""Ground actions: a behaviour bound to the PDDL action that performs it,
with world names as arguments.  The planner grounds them, the internal
simulator checks them, the robot executes them."""

from __future__ import annotations

from dataclasses import dataclass

from core.language import Behaviour
from core.world import HANDS, Hand


@dataclass(frozen=True)
class GroundAction:
    """A PDDL action with world names as arguments (items, tables, hands)."""

    behaviour: Behaviour
    action: str
    args: tuple[str, ...]
    hand: Hand | None = None

    @property
    def items(self) -> tuple[str, ...]:
        return tuple(a for a in self.args if a not in HANDS)

    def __str__(self) -> str:
        return f"{self.action}({', '.join(self.args)})"

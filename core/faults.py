"""Faults: what someone else does to the world while the robot works.

One plain value per fault, so a scenario's timeline, the disturbance
fuzzer and a test all describe them the same way, and any simulated robot
(`core.ports.SimulationPort.disturb`) applies them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class FaultKind(StrEnum):
    #: Someone puts the object elsewhere: at `to` on `table`, or onto (into) `onto`.
    MOVE = "move"
    #: Someone takes the object away for good.
    REMOVE = "remove"
    #: The object slips from the robot's hand onto the table below it (or the floor).
    DROP = "drop"
    #: A new object appears (at `to` on `table`, or at a free spot).
    ADD = "add"


@dataclass(frozen=True)
class Fault:
    kind: FaultKind
    name: str
    #: (x, y) in the table's frame (the robot's stand pose at that table).
    to: tuple[float, float] | None = None
    #: The table `to` refers to; default: the table the object is at (`add`: the robot's).
    table: str | None = None
    #: `move` onto a table (a free spot on it) or onto an object (into it when it is open).
    onto: str | None = None
    #: `drop` onto the floor instead of the table below the hand.
    floor: bool = False
    #: `add`: the new object's category.
    category: str | None = None

    def describe(self) -> str:
        if self.kind is FaultKind.REMOVE:
            return f"{self.name} taken away"
        if self.kind is FaultKind.DROP:
            return f"{self.name} slips from the hand" + (" onto the floor" if self.floor else "")
        where = f"onto {self.onto}" if self.onto else (f"to {list(self.to)}" if self.to else "to a free spot") + \
            (f" on {self.table}" if self.table else "")
        if self.kind is FaultKind.ADD:
            return f"{self.name} ({self.category}) appears {where.removeprefix('to ')}"
        return f"{self.name} moved {where}"

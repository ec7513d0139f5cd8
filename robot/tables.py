"""A table in the scene: its size, where the robot stands at it, and its
local coordinates (metres ahead of and to the left of that stand pose)."""

from __future__ import annotations

from dataclasses import dataclass

TABLE_TOP = 0.72
TABLE_X = 0.70  # table centre ahead of the base at its stand pose
TABLE_HALF = (0.32, 0.6)
TABLE_SPACING = 3.0  # tables stand along the world's y axis


@dataclass(frozen=True)
class Table:
    name: str
    body: int
    offset: tuple[float, float]  # world (x, y) of the robot's stand pose at this table

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        return (self.offset[0] + x, self.offset[1] + y)

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        return (x - self.offset[0], y - self.offset[1])

    def off_table(self, x: float, y: float, margin: float) -> str:
        """Why local (x, y) keeps no `margin` inside the table: the expected ranges."""
        lo, hi = TABLE_X - TABLE_HALF[0] + margin, TABLE_X + TABLE_HALF[0] - margin
        return (f"({x:.3f}, {y:.3f}) is off table '{self.name}'; expected x in [{lo:.3f}, {hi:.3f}] and y in "
                f"[{-TABLE_HALF[1] + margin:.3f}, {TABLE_HALF[1] - margin:.3f}]")

    def contains_xy(self, x: float, y: float, margin: float = 0.0) -> bool:
        lx, ly = self.to_local(x, y)
        return abs(lx - TABLE_X) <= TABLE_HALF[0] - margin and abs(ly) <= TABLE_HALF[1] - margin

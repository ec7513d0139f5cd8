"""A table in the scene: its size, where the robot stands at it, and its
local coordinates (metres ahead of and to the left of that stand pose)."""

from __future__ import annotations

from dataclasses import dataclass

TABLE_TOP = 0.72
TABLE_X = 0.70  # table centre ahead of the base at its stand pose
TABLE_HALF = (0.32, 0.6)
TABLE_SPACING = 3.0  # tables stand along the world's y axis
#: How much of an object's length (a fraction, along each of the table's
#: axes) may reach over a table's edge: the paper's Experiment 2 stands its
#: 44 cm tray 2 cm over, scenarios/crowded_set_aside.yaml 3.9 cm; one 8 cm
#: over (the most the narrow-side rule alone let through) has a sixth of
#: its top unsupported.
OVERHANG = 0.1

Margin = float | tuple[float, float]


def footprint_margin(half: tuple[float, ...]) -> tuple[float, float]:
    """How far inside a table's edges (along its x and y) an object of
    footprint half-sizes `half` keeps its centre: its narrow half at least,
    and along each axis all but `OVERHANG` of its length."""
    least, keep = min(half[0], half[1]), 1.0 - 2.0 * OVERHANG
    return (max(least, keep * half[0]), max(least, keep * half[1]))


def _pair(margin: Margin) -> tuple[float, float]:
    return (margin, margin) if isinstance(margin, int | float) else margin


@dataclass(frozen=True)
class Table:
    name: str
    body: int
    offset: tuple[float, float]  # world (x, y) of the robot's stand pose at this table

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        return (self.offset[0] + x, self.offset[1] + y)

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        return (x - self.offset[0], y - self.offset[1])

    def off_table(self, x: float, y: float, margin: Margin) -> str:
        """Why local (x, y) keeps no `margin` (one, or one along x and one
        along y) inside the table: the expected ranges."""
        mx, my = _pair(margin)
        lo, hi = TABLE_X - TABLE_HALF[0] + mx, TABLE_X + TABLE_HALF[0] - mx
        return (f"({x:.3f}, {y:.3f}) is off table '{self.name}'; expected x in [{lo:.3f}, {hi:.3f}] and y in "
                f"[{-TABLE_HALF[1] + my:.3f}, {TABLE_HALF[1] - my:.3f}]")

    def contains_xy(self, x: float, y: float, margin: Margin = 0.0) -> bool:
        mx, my = _pair(margin)
        lx, ly = self.to_local(x, y)
        return abs(lx - TABLE_X) <= TABLE_HALF[0] - mx and abs(ly) <= TABLE_HALF[1] - my

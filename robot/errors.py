"""Errors of the robot package: one root, a subclass per kind of failure.

A motion that cannot be planned is not an error (it is a `MotionResult` with
a reason); these are for inputs the robot cannot be built from.
"""

from __future__ import annotations

from core.errors import BtExecError, InputError


class RobotError(BtExecError):
    """Root of the robot package's errors."""


class SceneError(RobotError, InputError):
    """A world the simulator cannot build (an object inside a table, off its
    table, a category with no model): source, field and what was expected."""


class PlannerNotFoundError(RobotError, KeyError):
    """An OMPL planner name that is not registered."""

    def __str__(self) -> str:
        return str(self.args[0])

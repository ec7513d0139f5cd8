"""Why a behaviour cannot run now: the structured reason the internal
simulator gives and the repair planner reads."""

from __future__ import annotations

from collections.abc import Container
from dataclasses import asdict, dataclass
from enum import StrEnum
from typing import Any


class ReasonKind(StrEnum):
    NOT_FOUND = "not found"
    WRONG_KIND = "wrong kind"
    OBSTRUCTED = "obstructed"
    OTHER_TABLE = "other table"
    NO_FREE_HAND = "no free hand"
    UNREACHABLE = "unreachable"
    NO_PATH = "no path"
    NOT_HELD = "not held"
    ALREADY_HELD = "already held"
    NOT_SET_DOWN = "not set down"
    NOT_CARRIED = "not carried there"
    NOT_RUNNING = "not running"
    EMPTY = "nothing inside"
    PRECONDITION = "precondition"
    #: The world changed under an execution (what it acts on is gone, moved
    #: or out of its hand): the internal simulator checks again first.
    DISTURBED = "disturbed"


#: What a geometric reason names that is part of the robot or the room, not
#: an object of the world (the labels of `robot.motion`'s collision checks).
ROBOT_BASE, OTHER_ARM, ITSELF, A_TABLE, BUTTON_OF = "robot base", "the other arm", "itself", "the table", "the button of "


def is_object_name(name: str) -> bool:
    """Whether `name`, as a reason names it, is an object, not part of the robot or the room."""
    return name not in (ROBOT_BASE, OTHER_ARM, ITSELF, A_TABLE) and not name.startswith(BUTTON_OF)


def unseen_objects(reason: Reason | None, known: Container[str]) -> tuple[str, ...]:
    """The objects `reason` names that are not `known` (the world's objects
    and tables as the robot has seen them): put down where the head was not
    looking, they are in the scene a check plans in but in no repair's world."""
    return tuple(o for o in (reason.objects if reason is not None else ()) if is_object_name(o) and o not in known)


@dataclass(frozen=True)
class Reason:
    """One failure: its kind, a readable message, the culprit objects (the
    blocker for `obstructed`, the table for `other table`, ...) and the PDDL
    conditions that did not hold."""

    kind: ReasonKind
    message: str
    objects: tuple[str, ...] = ()
    conditions: tuple[str, ...] = ()
    hand: str | None = None

    def __str__(self) -> str:
        return self.message

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["kind"] = str(self.kind)
        d["objects"], d["conditions"] = list(self.objects), list(self.conditions)
        return d

"""The one exception root of the project and its input errors.

Library code raises these; only the CLI turns them into exit codes and
one-line messages.  A planner that finds no plan, or an arm motion that
cannot be planned, is not an error: it is a result with a reason.
"""

from __future__ import annotations


class BtExecError(Exception):
    """Root of everything the project raises on purpose (core, memory,
    planning, robot and the executive alike)."""


#: Characters of a message's "what was expected" part (a bad value quoted in
#: full could be megabytes).
MAX_MESSAGE = 300


def clip(text: str, limit: int = MAX_MESSAGE) -> str:
    """`text` on one line, at most `limit` characters."""
    flat = " ".join(text.split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


class InputError(BtExecError, ValueError):
    """A user-facing input is malformed: names the file, the field and what was expected."""

    def __init__(self, source: str, field: str, expected: str) -> None:
        source, field, expected = clip(source, 200), clip(field, 120), clip(expected)
        self.source, self.field, self.expected = source, field, expected
        where = ": ".join(p for p in (source, field) if p)
        super().__init__(f"{where}: {expected}" if where else expected)


class WorldError(InputError):
    """A world state that breaks the rules of the world (unknown category, an
    object in two places, a hand holding two objects, ...)."""


class BehaviourError(BtExecError, ValueError):
    """A behaviour or sequence that is not in the behaviour language."""


class DomainError(BtExecError):
    """The PDDL domain could not be read, or lacks what the code relies on."""


class EngineNotFoundError(BtExecError, KeyError):
    """A planning engine name that is not registered."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])

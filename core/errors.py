"""The one exception root of the project and its input errors.

Library code raises these; only the CLI turns them into exit codes and
one-line messages.  A planner that finds no plan, or an arm motion that
cannot be planned, is not an error: it is a result with a reason.
"""

from __future__ import annotations

import inspect
import numbers
import os
from pathlib import Path
from typing import TypeVar

_T = TypeVar("_T")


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


class ArgumentError(InputError, TypeError):
    """A public function or constructor got an argument of the wrong type:
    "function: argument: expected ..., got TYPE".  Raised at the entry, so a
    wrong call fails before any work, not deep inside with a raw TypeError."""


def type_name(value: object) -> str:
    return "None" if value is None else type(value).__name__


def expect_type(value: _T, types: type | tuple[type, ...], where: str, name: str, expected: str) -> _T:
    """`value` if it is one of `types`, else an `ArgumentError`; a bool is
    no int here unless `bool` is named (True is not a count)."""
    named = types if isinstance(types, tuple) else (types,)
    if not isinstance(value, types) or (isinstance(value, bool) and bool not in named):
        raise ArgumentError(where, name, f"expected {expected}, got {type_name(value)}")
    return value


def expect_callable(value: _T, where: str, name: str, expected: str) -> _T:
    """`value` if it can be called, else an `ArgumentError`."""
    if not callable(value):
        raise ArgumentError(where, name, f"expected {expected}, got {type_name(value)}")
    return value


def expect_path(value: object, where: str, name: str) -> Path:
    """A path given as str or `os.PathLike` (of str), as a `Path`.  Bytes
    paths are refused: every path the project prints or writes is text."""
    if not (isinstance(value, str | os.PathLike) and isinstance(os.fspath(value), str)):
        raise ArgumentError(where, name, f"expected a path (str or os.PathLike), got {type_name(value)}")
    if not os.fspath(value).strip():  # Path("") is the current folder
        raise InputError(where, name, "expected a path, got an empty name")
    return Path(value)


def expect_int(value: object, where: str, name: str, *, low: int, high: int) -> int:
    """An integer from `low` to `high` (a numpy integer too; a bool is none)."""
    expected = f"an integer from {low} to {high}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ArgumentError(where, name, f"expected {expected}, got {type_name(value)}")
    if not low <= int(value) <= high:
        raise InputError(where, name, f"expected {expected}, got {value!r}")
    return int(value)


def expect_real(value: object, where: str, name: str, *, low: float, high: float, above: bool = False) -> float:
    """A number from `low` (excluded when `above`) to `high`: not NaN, not
    infinite unless `high` is (a numpy number too; a bool is none)."""
    expected = f"a number {'above' if above else 'from'} {low:g} {'and at most' if above else 'to'} {high:g}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentError(where, name, f"expected {expected}, got {type_name(value)}")
    number = float(value)
    if not (low < number if above else low <= number) or not number <= high:  # NaN fails both
        raise InputError(where, name, f"expected {expected}, got {value!r}")
    return number


def expect_port(value: _T, port: type, where: str, name: str) -> _T:
    """`value` if it has every public member of the `typing.Protocol` `port`.
    Looked up statically (`inspect.getattr_static`): a property is not run."""
    members = {m for c in port.__mro__ if c.__module__ != "typing" and c is not object
               for m in [*vars(c), *vars(c).get("__annotations__", {})] if not m.startswith("_")}
    missing = sorted(m for m in members if inspect.getattr_static(value, m, _MISSING) is _MISSING)
    if missing:
        more = f" and {len(missing) - 4} more" if len(missing) > 4 else ""
        raise ArgumentError(where, name, f"expected a {port.__module__}.{port.__name__}, got {type_name(value)} "
                                         f"(it lacks {', '.join(missing[:4])}{more})")
    return value


_MISSING = object()

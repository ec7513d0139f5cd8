"""The episodic memory's Python interface (the contract's).

    mem = EpisodicMemory.load()
    mem.from_command("Water the yellow pot", ["green pot", "yellow pot", "big pot", "red sprinkler"])
    mem.from_commands([(command, objects), ...])      # batched, same results
    mem.from_user_behaviors([("cereal box", "grasp", "cereal box"), ...], objects)

Plans name only objects of the given list (and `table`, `button`): the
network points at list entries and decoding is constrained to well-formed
triples.  An object outside the catalogue is accepted: its words may be
unknown to the encoder, but its name is copied, never generated.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from pathlib import Path
from typing import Any

import torch

from core.errors import BehaviourError, clip
from core.language import ALWAYS_KNOWN, Behaviour, as_behaviour, unheld_use
from core.names import name_problem
from core.words import command_problem
from memory import checkpoint
from memory.dataset import MAX_OBJECTS
from memory.errors import MemoryArgumentError, MemoryInputError
from memory.model import EpisodicNet
from memory.scoring import Example, decode
from memory.vocab import Vocab


class EmptyCommandError(MemoryInputError):
    """A command with no words."""


class EmptyObjectListError(MemoryInputError):
    """An object list with no objects: there is nothing a plan could name."""


class PrefixError(MemoryInputError):
    """User behaviours that cannot start a plan over the given objects."""


# A longer list than `MAX_OBJECTS` (the dataset's cap, read from there) is
# refused, not answered with a wrong plan: an earlier network's plans fell
# apart past the lists it was trained on (EM 0.02 at 60 objects, nonsense at 100).


class TooManyObjectsError(MemoryInputError):
    """An object list longer than `MAX_OBJECTS`."""


class PlanTooLongError(MemoryInputError):
    """A plan that did not end within the network's `max_steps` symbols
    (40 toys to sort): refused rather than answered cut short."""


class UnsupportedScriptError(MemoryInputError):
    """A command written in a script the memory does not read (it knows
    English in Latin letters)."""


#: The widest beam: each query decodes `beam` rows side by side, so a beam
#: of 100,000 would run for many minutes (greedy, 1, is the default).
MAX_BEAM = 64


def _type_name(value: object) -> str:
    return "None" if value is None else type(value).__name__


def _objects(objects: Iterable[str], where: str) -> tuple[str, ...]:
    """The names, lower-cased with their spaces collapsed, in list order.
    Plans follow list order, so a set (which has none) is refused; a name
    listed twice is two objects of that name (two red arc toys: both are
    sorted), as the memory was trained and the hand-written set asks."""
    if isinstance(objects, str) or not isinstance(objects, Iterable):
        what = "one string" if isinstance(objects, str) else _type_name(objects)
        raise MemoryArgumentError(where, "objects", f"expected a list of names, got {what}")
    if isinstance(objects, Mapping):
        raise MemoryArgumentError(where, "objects", f"expected a list of names, got a {_type_name(objects)}")
    if isinstance(objects, AbstractSet):
        raise MemoryArgumentError(where, "objects", f"expected a list of names in order (plans follow list order), "
                                                    f"got a {_type_name(objects)}, which has none")
    objects = list(objects)
    for i, o in enumerate(objects):
        if not isinstance(o, str):
            raise MemoryArgumentError(where, f"objects[{i}]", f"expected a name (str), got {_type_name(o)}")
        if not o.strip():
            raise MemoryInputError(where, f"objects[{i}]", "expected a name, got an empty one")
    names = tuple(" ".join(o.lower().split()) for o in objects)
    for i, name in enumerate(names):  # a name a plan could not be written with, or told apart by
        if (bad := name_problem(name)) is not None:
            raise MemoryInputError(where, f"objects[{i}]", bad)
    if not names:
        raise EmptyObjectListError(where, "objects", "the object list is empty; expected the names of the perceived objects")
    if len(names) > MAX_OBJECTS:
        raise TooManyObjectsError(where, "objects", f"the object list has {len(names)} objects; the memory takes at "
                                                    f"most {MAX_OBJECTS}")
    return names


def _command(command: str, where: str, field: str = "command") -> str:
    if not isinstance(command, str):
        raise MemoryArgumentError(where, field, f"expected the command as a string, got {_type_name(command)}")
    problem = command_problem(command)
    if problem is not None:
        kind, why = problem
        raise (UnsupportedScriptError if kind == "script" else EmptyCommandError)(where, field, f"the command {why}")
    return command


def _beam(value: object) -> int:
    """A beam width: an integer (not a bool) from 1 to `MAX_BEAM`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise MemoryArgumentError("EpisodicMemory", "beam", f"expected an integer from 1 to {MAX_BEAM}, "
                                                            f"got {_type_name(value)}")
    if not 1 <= int(value) <= MAX_BEAM:
        raise MemoryInputError("EpisodicMemory", "beam", f"expected an integer from 1 to {MAX_BEAM}, got {value!r}")
    return int(value)


def _switch(value: object, name: str) -> bool:
    if not isinstance(value, bool):
        raise MemoryArgumentError("EpisodicMemory", name, f"expected True or False, got {_type_name(value)}")
    return value


class EpisodicMemory:
    """`beam` > 1 decodes with a beam search instead of greedily;
    `constrained=False` lifts the grammar (for measuring what it buys).
    Each is checked when set, not when a query would fail on it."""

    def __init__(self, net: EpisodicNet, vocab: Vocab, path: Path | None = None, beam: int = 1,
                 payload: dict[str, Any] | None = None) -> None:
        self.beam = beam
        self.net, self.vocab, self.path = net.eval(), vocab, path
        self.constrained = True
        self.typed = True
        self.payload = payload or {}

    @property
    def beam(self) -> int:
        return self._beam

    @beam.setter
    def beam(self, value: int) -> None:
        self._beam = _beam(value)

    @property
    def constrained(self) -> bool:
        return self._constrained

    @constrained.setter
    def constrained(self, value: bool) -> None:
        self._constrained = _switch(value, "constrained")

    @property
    def typed(self) -> bool:
        """Typed decoding: each verb's objects only of the kinds it takes
        (`core.language.Verb.object_takes`); False decodes untyped, for measuring."""
        return self._typed

    @typed.setter
    def typed(self, value: bool) -> None:
        self._typed = _switch(value, "typed")

    @classmethod
    def load(cls, path: str | Path | None = None, beam: int = 1) -> EpisodicMemory:
        """The shipped checkpoint by default (memory/checkpoints/episodic.pt)."""
        beam = _beam(beam)  # before the file is read
        p = checkpoint.checkpoint_path(path) if path is not None else checkpoint.DEFAULT_CHECKPOINT
        net, vocab, payload = checkpoint.load(p)
        return cls(net, vocab, p, beam, payload)

    @property
    def checksum(self) -> str | None:
        """The shipped weights' checksum, for a run's provenance."""
        value = self.payload.get("checksum")
        return str(value) if value is not None else None

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        return self._plans([(command, objects)], "from_command")[0]

    def from_commands(self, pairs: Sequence[tuple[str, Sequence[str]]]) -> list[list[Behaviour]]:
        return self._plans(pairs, "from_commands")

    def _plans(self, pairs: Sequence[tuple[str, Sequence[str]]], where: str) -> list[list[Behaviour]]:
        if isinstance(pairs, str) or not isinstance(pairs, Iterable):
            raise MemoryArgumentError(where, "pairs", f"expected a list of (command, objects) pairs, got "
                                                      f"{_type_name(pairs)}")
        pairs = list(pairs)
        for i, p in enumerate(pairs):
            if not isinstance(p, tuple | list) or len(p) != 2:
                raise MemoryArgumentError(where, f"pairs[{i}]", f"expected a (command, objects) pair, got {clip(str(p), 80)!r}")
        one = where == "from_command"  # its arguments, not pairs[0]
        examples = [Example(_command(c, where, "command" if one else f"pairs[{i}][0]"),
                            _objects(o, where if one else f"{where}: pairs[{i}]"), ())
                    for i, (c, o) in enumerate(pairs)]
        with torch.inference_mode():
            decoded = decode(self.net, self.vocab, examples, constrained=self.constrained, beam=self.beam,
                             typed=self.typed)
        for (_, _, ended), e in zip(decoded, examples, strict=True):
            if not ended:
                raise self._too_long(where, f"the plan for {clip(e.command, 60)!r}", len(e.objects))
        return [plan for plan, _, _ in decoded]

    def _too_long(self, where: str, what: str, n: int) -> PlanTooLongError:
        most = (self.net.cfg.max_steps - 1) // 3
        return PlanTooLongError(where, "objects", f"expected objects whose plan fits in {most} behaviours; {what} "
                                                  f"over {n} objects did not end within them")

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        """The robot's continuation of what the user did; never the user's part."""
        where = "from_user_behaviors"
        names = _objects(objects, where)
        if isinstance(behaviours, str) or not isinstance(behaviours, Iterable) or isinstance(behaviours, AbstractSet):
            what = "one string" if isinstance(behaviours, str) else _type_name(behaviours)
            raise PrefixError(where, "behaviours", f"expected a list of behaviours (subject, verb, object) in the "
                                                   f"order the user did them, got {what}")
        prefix: list[Behaviour] = []
        for i, b in enumerate(behaviours):
            try:
                prefix.append(as_behaviour(b))
            except BehaviourError as exc:
                raise PrefixError(where, f"behaviours[{i}]", str(exc)) from None
            for n in prefix[-1].names:
                if n not in names and n not in ALWAYS_KNOWN:
                    raise PrefixError(where, f"behaviours[{i}]", f"user behaviour '{prefix[-1]}' names '{n}', which is "
                                                                 "not in the object list")
        if not prefix:
            raise PrefixError(where, "behaviours", "no user behaviours given; use from_command for a spoken command")
        unheld = unheld_use(prefix)
        if unheld is not None:
            raise PrefixError(where, f"behaviours[{unheld[0]}]", unheld[1])
        with torch.inference_mode():
            ((plan, _, ended),) = decode(self.net, self.vocab, [Example("", names, (), prefix=tuple(prefix))],
                                         mode="hall", constrained=self.constrained, beam=self.beam, typed=self.typed)
        if not ended:
            raise self._too_long(where, "the continuation", len(names))
        return plan

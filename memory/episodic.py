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

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import torch

from core.errors import BehaviourError
from core.language import ALWAYS_KNOWN, Behaviour, as_sequence
from memory import checkpoint
from memory.dataset import MAX_OBJECTS
from memory.errors import EpisodicMemoryError
from memory.model import EpisodicNet
from memory.scoring import Example, predict
from memory.vocab import Vocab, tokenize


class EmptyCommandError(EpisodicMemoryError, ValueError):
    """A command with no words."""


class EmptyObjectListError(EpisodicMemoryError, ValueError):
    """An object list with no objects: there is nothing a plan could name."""


class PrefixError(EpisodicMemoryError, ValueError):
    """User behaviours that cannot start a plan over the given objects."""


# A longer list than `MAX_OBJECTS` (the dataset's cap, read from there) is
# refused, not answered with a wrong plan: an earlier network's plans fell
# apart past the lists it was trained on (EM 0.02 at 60 objects, nonsense at 100).


class TooManyObjectsError(EpisodicMemoryError, ValueError):
    """An object list longer than `MAX_OBJECTS`."""


def _objects(objects: Iterable[str]) -> tuple[str, ...]:
    if isinstance(objects, str) or not isinstance(objects, Iterable):
        what = "one string" if isinstance(objects, str) else type(objects).__name__
        raise EpisodicMemoryError(f"objects must be a list of names, not {what}")
    objects = list(objects)
    wrong = next((o for o in objects if not isinstance(o, str)), None)
    if wrong is not None:
        raise EpisodicMemoryError(f"objects must be names (strings), got {wrong!r}")
    names = tuple(" ".join(o.lower().split()) for o in objects)
    names = tuple(n for n in names if n)
    if not names:
        raise EmptyObjectListError("the object list is empty; expected the names of the perceived objects")
    if len(names) > MAX_OBJECTS:
        raise TooManyObjectsError(f"the object list has {len(names)} objects; the memory takes at most {MAX_OBJECTS}")
    return names


class UnsupportedScriptError(EpisodicMemoryError, ValueError):
    """A command written in a script the memory does not read (it knows
    English in Latin letters)."""


def _command(command: str) -> str:
    if not isinstance(command, str):
        raise EmptyCommandError(f"the command must be a string, not {type(command).__name__}")
    if not tokenize(command):
        if any(c.isalpha() for c in command):
            raise UnsupportedScriptError(f"the command {command[:60]!r} has no words in Latin letters; the memory "
                                         "reads English commands")
        raise EmptyCommandError(f"the command {command!r} has no words")
    return command


class EpisodicMemory:
    """`beam` > 1 decodes with a beam search instead of greedily;
    `constrained=False` lifts the grammar (for measuring what it buys)."""

    def __init__(self, net: EpisodicNet, vocab: Vocab, path: Path | None = None, beam: int = 1,
                 payload: dict[str, Any] | None = None) -> None:
        if beam < 1:
            raise EpisodicMemoryError(f"beam must be 1 or more, got {beam}")
        self.net, self.vocab, self.path, self.beam = net.eval(), vocab, path, beam
        self.constrained = True
        #: Typed decoding: each verb's objects only of the kinds it takes
        #: (`core.language.Verb.object_takes`); False decodes untyped, for measuring.
        self.typed = True
        self.payload = payload or {}

    @classmethod
    def load(cls, path: str | Path | None = None, beam: int = 1) -> EpisodicMemory:
        """The shipped checkpoint by default (memory/checkpoints/episodic.pt)."""
        p = Path(path) if path is not None else checkpoint.DEFAULT_CHECKPOINT
        net, vocab, payload = checkpoint.load(p)
        return cls(net, vocab, p, beam, payload)

    @property
    def checksum(self) -> str | None:
        """The shipped weights' checksum, for a run's provenance."""
        value = self.payload.get("checksum")
        return str(value) if value is not None else None

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        return self.from_commands([(command, objects)])[0]

    def from_commands(self, pairs: Sequence[tuple[str, Sequence[str]]]) -> list[list[Behaviour]]:
        if isinstance(pairs, str) or not isinstance(pairs, Iterable):
            raise EpisodicMemoryError(f"expected a list of (command, objects) pairs, got {type(pairs).__name__}")
        pairs = list(pairs)
        wrong = next((p for p in pairs if not isinstance(p, tuple | list) or len(p) != 2), None)
        if wrong is not None:
            raise EpisodicMemoryError(f"expected (command, objects) pairs, got {str(wrong)[:80]!r}")
        examples = [Example(_command(c), _objects(o), ()) for c, o in pairs]
        with torch.inference_mode():
            return [plan for plan, _ in predict(self.net, self.vocab, examples, constrained=self.constrained,
                                                beam=self.beam, typed=self.typed)]

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        """The robot's continuation of what the user did; never the user's part."""
        names = _objects(objects)
        try:
            prefix = as_sequence(behaviours)
        except BehaviourError as exc:
            raise PrefixError(str(exc)) from None
        if not prefix:
            raise PrefixError("no user behaviours given; use from_command for a spoken command")
        for b in prefix:
            for n in b.names:
                if n not in names and n not in ALWAYS_KNOWN:
                    raise PrefixError(f"user behaviour '{b}' names '{n}', which is not in the object list")
        with torch.inference_mode():
            ((plan, _),) = predict(self.net, self.vocab, [Example("", names, (), prefix=prefix)], mode="hall",
                                   constrained=self.constrained, beam=self.beam, typed=self.typed)
        return plan

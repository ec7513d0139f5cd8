"""Choosing what was said among a recognizer's hypotheses, by what the
memory makes of each: a speech recognizer biased to the memory's words
still mishears a name or a verb now and then ("cola" as "donut"), and its
next-best hypotheses mostly differ in words no plan turns on.  Here so
that the executive and the recognizer share it without either importing
the other's layer."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from core.errors import BtExecError, InputError
from core.language import Behaviour
from core.ports import BatchMemoryPort, MemoryPort, Reader
from core.words import tokenize


def agreed(hypotheses: Sequence[str], plans: Sequence[Sequence[Behaviour]], objects: Sequence[str] = ()) -> str:
    """The hearing to keep: among those the memory reads (`plans`, in the
    same order; empty ones aside), the one holding the most words of the
    names in view (`objects`), then the one whose plan the most hearings
    share, then the recognizer's likeliest; the first hypothesis where
    every plan is empty.  A person names what they want, and a misheard
    name turns into words that name nothing there ("fanta" heard as "and
    the"); the hypotheses differ mostly in words the plan does not turn on
    ("please", "the"), so a misheard verb is outvoted by the readings that
    agree."""
    if len(plans) != len(hypotheses):
        raise InputError("agreed", "plans", f"expected a plan for each of the {len(hypotheses)} hypotheses, "
                                            f"got {len(plans)}")
    votes = Counter(tuple(p) for p in plans if p)
    if not votes:
        return hypotheses[0] if hypotheses else ""
    in_view = {w for o in objects for w in tokenize(o)}
    read = [j for j, p in enumerate(plans) if p]
    best = max(read, key=lambda j: (len(set(tokenize(hypotheses[j])) & in_view), votes[tuple(plans[j])], -j))
    return hypotheses[best]


class _MemoryReader:
    """`memory_reader`'s reader."""

    def __init__(self, memory: MemoryPort, objects: Sequence[str]) -> None:
        self.memory, self.objects = memory, tuple(objects)

    def __call__(self, transcripts: Sequence[str]) -> list[list[Behaviour]]:
        memory, objects = self.memory, self.objects
        if isinstance(memory, BatchMemoryPort):
            try:
                return memory.from_commands([(t, objects) for t in transcripts])
            except BtExecError:
                pass
        plans: list[list[Behaviour]] = []
        for t in transcripts:
            try:
                plans.append(memory.from_command(t, objects))
            except BtExecError:
                plans.append([])
        return plans


def memory_reader(memory: MemoryPort, objects: Sequence[str]) -> Reader:
    """`Reader` of `memory` over `objects`: a transcript it cannot read (a
    plan too long for the list, no words it knows) reads as an empty plan.
    A memory that reads many at once (`BatchMemoryPort`) is asked so first
    (20 hearings one by one took 0.45 s), each alone only if that fails."""
    return _MemoryReader(memory, objects)

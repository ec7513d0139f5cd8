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


def agreed(hypotheses: Sequence[str], plans: Sequence[Sequence[Behaviour]]) -> str:
    """The first of `hypotheses` whose plan (`plans`, in the same order) the
    most of them share, empty plans aside; the first hypothesis where every
    plan is empty.  The hypotheses differ mostly in words the plan does not
    turn on ("please", "the"), so a misheard name or verb is outvoted by
    the readings that agree."""
    if len(plans) != len(hypotheses):
        raise InputError("agreed", "plans", f"expected a plan for each of the {len(hypotheses)} hypotheses, "
                                            f"got {len(plans)}")
    votes = Counter(tuple(p) for p in plans if p)
    if not votes:
        return hypotheses[0] if hypotheses else ""
    top = max(votes.values())
    return next(h for h, p in zip(hypotheses, plans, strict=True) if p and votes[tuple(p)] == top)


def memory_reader(memory: MemoryPort, objects: Sequence[str]) -> Reader:
    """`Reader` of `memory` over `objects`: a transcript it cannot read (a
    plan too long for the list, no words it knows) reads as an empty plan.
    A memory that reads many at once (`BatchMemoryPort`) is asked so first
    (20 hearings one by one took 0.45 s), each alone only if that fails."""
    def read(transcripts: Sequence[str]) -> list[list[Behaviour]]:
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
    return read

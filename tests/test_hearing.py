"""Choosing among a recognizer's hearings by the memory's plans (core.hearing):
pure functions, with a small fake memory; the real recognizer and memory are
in test_speech.py."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from core.errors import BtExecError, InputError
from core.hearing import agreed, memory_reader
from core.language import Behaviour

A = [Behaviour("red sprinkler", "grasp", "red sprinkler"), Behaviour("red sprinkler", "pour", "brown pot")]
B = [Behaviour("red sprinkler", "grasp", "red sprinkler"), Behaviour("red sprinkler", "pour", "big pot")]


def test_the_plan_most_hearings_share_wins_with_its_first_hearing() -> None:
    hearings = ["water the donut pot", "water the brown pot please", "water the big pot", "water the brown pot"]
    assert agreed(hearings, [B, A, [], A]) == "water the brown pot please"
    assert agreed(hearings, [B, A, B, A]) == "water the donut pot"  # a tie: the likelier hearing
    assert agreed(hearings, [[], A, B, B]) == "water the big pot"


def test_a_hearing_that_names_what_is_in_view_wins_over_the_majority() -> None:
    # "fanta" misheard as "and the" leaves a drink request naming nothing in view: the memory guesses a drink
    soda = [Behaviour("soda", "grasp", "soda"), Behaviour("soda", "pour", "red bottle")]
    fanta = [Behaviour("fanta", "grasp", "fanta"), Behaviour("fanta", "pour", "red bottle")]
    hearings = ["hand me some and the", "hand me some and to", "hand me some fanta", "hand me a fanta please"]
    objects = ["soda", "fanta", "red bottle"]
    assert agreed(hearings, [soda, soda, fanta, fanta], objects) == "hand me some fanta"
    assert agreed(hearings, [soda, soda, fanta, []], objects) == "hand me some fanta"  # one such hearing is enough
    assert agreed(hearings, [soda, soda, fanta, fanta]) == "hand me some and the"  # no table: the majority, first
    # a name's words count once each, and only in hearings the memory reads
    assert agreed(["water the red red pot", "water the red pot"], [[], A], ["red pot"]) == "water the red pot"


def test_hearings_the_memory_cannot_read_do_not_vote() -> None:
    assert agreed(["the all", "water the pot"], [[], []]) == "the all"  # nothing read: the best hearing
    assert agreed(["the all", "water the pot"], [[], A]) == "water the pot"
    assert agreed([], []) == ""


def test_a_plan_for_each_hearing_is_required() -> None:
    with pytest.raises(InputError, match="agreed: plans: expected a plan for each of the 2 hypotheses, got 1"):
        agreed(["a", "b"], [A])


class _Memory:
    """Reads "brown" as A, refuses a transcript with "long" in it, and reads the rest as nothing."""

    def __init__(self) -> None:
        self.asked: list[tuple[str, tuple[str, ...]]] = []

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        self.asked.append((command, tuple(objects)))
        if "long" in command:
            raise BtExecError("the plan did not end")
        return list(A) if "brown" in command else []

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        raise AssertionError("not asked")


def test_the_reader_asks_the_memory_with_the_table_and_reads_a_refusal_as_no_plan() -> None:
    memory = _Memory()
    read = memory_reader(memory, ["red sprinkler", "brown pot"])
    assert read.objects == ("red sprinkler", "brown pot")
    assert read(["water the brown pot", "a long one", "hello"]) == [A, [], []]
    assert memory.asked == [(c, ("red sprinkler", "brown pot")) for c in ("water the brown pot", "a long one", "hello")]


class _BatchMemory(_Memory):
    """Also reads many at once, failing the whole batch when one cannot be read."""

    def __init__(self) -> None:
        super().__init__()
        self.batches = 0

    def from_commands(self, pairs: Sequence[tuple[str, Sequence[str]]]) -> list[list[Behaviour]]:
        self.batches += 1
        if any("long" in c for c, _ in pairs):
            raise BtExecError("the plan did not end")
        return [list(A) if "brown" in c else [] for c, _ in pairs]


def test_a_memory_that_reads_many_at_once_is_asked_once_and_alone_only_when_that_fails() -> None:
    memory = _BatchMemory()
    read = memory_reader(memory, ["brown pot"])
    assert read(["water the brown pot", "hello"]) == [A, []]
    assert (memory.batches, memory.asked) == (1, [])
    assert read(["water the brown pot", "a long one"]) == [A, []]
    assert memory.batches == 2 and [c for c, _ in memory.asked] == ["water the brown pot", "a long one"]

"""The task scheduler: the one behaviour sequence the robot works through.

Semantics of the paper's Fig. 5:

- a behaviour reported as performed is removed;
- a sequence from the memory goes in front (the newest has priority; what
  was pending is pushed back);
- a repair sequence goes before the failed behaviour;
- when repair fails, the sequence is cleared and the scheduler answers
  "no executable behaviour" (`next()` is None and `stopped` is True) until
  a new sequence arrives.

Merging never undoes work.  A sequence splits into *parts* after each
`release` or `throw` (where one object's part ends, as the contract's
intention rules say).  When a new sequence arrives:

- the part in progress (one of its behaviours performed, or the running
  behaviour's part) keeps its place in front: the new sequence goes after
  it (paper Fig. 5), and a restatement of that part in the new sequence is
  dropped;
- a new part whose end state already holds (`achieved`, from the world)
  is dropped and logged;
- every pending part equal to one of the new parts is dropped (as many
  times as the new sequence holds it): the newest sequence restates that
  step and it must be done once, in the new order.  Comparing whole parts,
  not single behaviours, keeps legitimate repeats apart: two toasts both
  push the button, but their parts name different breads.

Repairs are never deduplicated: they are local fixes for the behaviour
right after them.  A repair's steps that act on an object gone from the
world are dropped (`drop_gone`): they were there to get it out of the
way, and the behaviour they were for is checked again as it is now.

Every change is an `Event` (time, kind, before, after), so runs can be
inspected and plotted.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from core.errors import ArgumentError, expect_callable, expect_type, type_name
from core.language import PART_ENDS, Behaviour, as_behaviour, as_sequence, split_parts


class EventKind(StrEnum):
    RECEIVED = "received"
    PERFORMED = "performed"
    REPAIR_INSERTED = "repair inserted"
    REPAIR_FAILED = "repair failed"
    CLEARED = "cleared"
    DROPPED = "dropped"


@dataclass(frozen=True)
class Event:
    time: float
    kind: EventKind
    before: tuple[Behaviour, ...]
    after: tuple[Behaviour, ...]
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"time": self.time, "kind": str(self.kind), "before": [list(b) for b in self.before],
                "after": [list(b) for b in self.after], "detail": self.detail}


class TaskScheduler:
    """Pure bookkeeping: no planning, no threads; `clock` gives event times
    (sim time in the executive, wall time by default)."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._seq: tuple[Behaviour, ...] = ()
        self._events: list[Event] = []
        self._part: tuple[Behaviour, ...] | None = None
        #: The pending behaviours a repair inserted (a behaviour as often as pending).
        self._repair_steps: Counter[Behaviour] = Counter()
        self.stopped = False

    @property
    def sequence(self) -> tuple[Behaviour, ...]:
        return self._seq

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self._events)

    def __len__(self) -> int:
        return len(self._seq)

    def next(self) -> Behaviour | None:
        """The first pending behaviour; None means "no executable behaviour"."""
        return self._seq[0] if self._seq else None

    def receive(self, seq: Iterable[Behaviour | tuple[str, str, str]], source: str = "memory", *,
                running: Behaviour | None = None,
                achieved: Callable[[tuple[Behaviour, ...]], bool] | None = None) -> None:
        """Merge a new sequence (see the module's rules).  `running`: the
        behaviour being executed now; `achieved`: whether a part's end state
        already holds in the world."""
        new = as_sequence(seq)
        expect_type(source, str, "TaskScheduler.receive", "source", "a str naming where the sequence came from")
        if running is not None:
            if not isinstance(running, tuple):  # a str never equals a Behaviour: it was ignored, silently
                raise ArgumentError("TaskScheduler.receive", "running", "expected the Behaviour being executed, "
                                                                        f"or None, got {type_name(running)}")
            running = as_behaviour(running)
        if achieved is not None:
            expect_callable(achieved, "TaskScheduler.receive", "achieved", "a function of a part, or None")
        if not new:
            self._record(EventKind.RECEIVED, self._seq, f"{source}: empty sequence")
            return
        pending = split_parts(self._seq)
        head: tuple[Behaviour, ...] = ()
        if pending and (self._part is not None or (running is not None and running in pending[0])):
            head, pending = pending[0], pending[1:]
        in_progress = self._part if self._part is not None else head
        parts: list[tuple[Behaviour, ...]] = []
        dropped: list[str] = []
        for part in split_parts(new):
            if in_progress and part == in_progress:
                in_progress = ()  # the part being done is that part: done once
                dropped.append(f"{_text(part)} (in progress)")
            elif achieved is not None and achieved(part):
                dropped.append(f"{_text(part)} (already done)")
            else:
                parts.append(part)
        wanted = Counter(parts)
        kept: list[Behaviour] = []
        for part in pending:
            if wanted[part] > 0:
                wanted[part] -= 1
                continue
            kept.extend(part)
        self.stopped = False
        merged = head + tuple(b for part in parts for b in part) + tuple(kept)
        self._record(EventKind.RECEIVED, merged, source + (f"; dropped {'; '.join(dropped)}" if dropped else ""))
        for text in dropped:
            self._record(EventKind.DROPPED, self._seq, text)

    def performed(self, b: Behaviour | tuple[str, str, str]) -> bool:
        """Remove a performed behaviour (the first pending equal one); False if none was pending."""
        b = as_behaviour(b)
        if b not in self._seq:
            return False
        i = self._seq.index(b)
        if i == 0:
            if self._part is None:
                self._part = split_parts(self._seq)[0]
            if b.verb in PART_ENDS or b == self._part[-1]:
                self._part = None
        if self._repair_steps[b] > 0:
            self._repair_steps[b] -= 1
        self._record(EventKind.PERFORMED, self._seq[:i] + self._seq[i + 1:], str(b))
        return True

    @property
    def part_in_progress(self) -> tuple[Behaviour, ...] | None:
        """The whole part (performed and pending) some of which is done."""
        return self._part

    def insert_repair(self, failed: Behaviour | tuple[str, str, str],
                      repair: Iterable[Behaviour | tuple[str, str, str]]) -> None:
        """Put `repair` before the failed behaviour (the head, normally)."""
        failed = as_behaviour(failed)
        fix = as_sequence(repair)
        i = self._seq.index(failed) if failed in self._seq else 0
        self._repair_steps.update(fix)
        self._record(EventKind.REPAIR_INSERTED, self._seq[:i] + fix + self._seq[i:], f"before {failed}")

    def drop_gone(self, name: str) -> tuple[Behaviour, ...]:
        """Drop the pending repair steps that act on `name`, an object gone
        from the world (taken away while the robot was setting it aside):
        what they were for is checked again as the world is now.  The steps
        dropped (none when no repair step names it)."""
        expect_type(name, str, "TaskScheduler.drop_gone", "name", "an object's name (str)")
        gone = tuple(b for b in self._seq if name in b.names and self._repair_steps[b] > 0)
        if not gone:
            return ()
        rest = list(self._seq)
        for b in gone:
            rest.remove(b)
            self._repair_steps[b] -= 1
        if self._part is not None and any(b in self._part for b in gone):
            self._part = None
        self._record(EventKind.DROPPED, tuple(rest), f"{_text(gone)} (repair steps for '{name}', which is gone)")
        return gone

    def repair_failed(self, failed: Behaviour | tuple[str, str, str], why: str = "") -> None:
        """Clear everything: the executive now sends the robot to its initial state."""
        failed = as_behaviour(failed)
        self.stopped = True
        self._part = None
        self._repair_steps.clear()
        self._record(EventKind.REPAIR_FAILED, (), f"{failed}: {why}" if why else str(failed))

    def clear(self, why: str = "") -> None:
        self._part = None
        self._repair_steps.clear()
        self._record(EventKind.CLEARED, (), why)

    def _record(self, kind: EventKind, after: tuple[Behaviour, ...], detail: str) -> None:
        self._events.append(Event(self._clock(), kind, self._seq, after, detail))
        self._seq = after


def _text(part: tuple[Behaviour, ...]) -> str:
    return ", ".join(map(str, part))

"""What happened in a run, with sim time: every scheduler change, verdict,
repair, execution, user behaviour, pause and gaze change.  Printed live as
readable lines and streamed to `events.jsonl` as they happen."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TextIO

from core.errors import ArgumentError, expect_callable, type_name

_LIVE = {"heard", "command", "sequence", "verdict", "repair", "started", "finished", "interrupted", "failed",
         "user", "pause", "resume", "home", "disturbance", "stopped", "look"}


@dataclass
class EventLog:
    clock: Callable[[], float]
    echo: Callable[[str], None] | None = None
    events: list[dict[str, Any]] = field(default_factory=list)
    #: Where each event goes as it happens (one JSON line, flushed), so a
    #: crash or Ctrl-C keeps everything logged until then.
    sink: TextIO | None = None

    def __post_init__(self) -> None:
        """Checked here, not in `add` (it runs for every event)."""
        expect_callable(self.clock, "EventLog", "clock", "a function giving the time in seconds")
        if self.echo is not None:
            expect_callable(self.echo, "EventLog", "echo", "a function taking one line of text, or None")
        if self.sink is not None and not (callable(getattr(self.sink, "write", None))
                                          and callable(getattr(self.sink, "flush", None))):
            raise ArgumentError("EventLog", "sink", f"expected a text file open for writing, or None, "
                                                    f"got {type_name(self.sink)}")
        if not isinstance(self.events, list):
            raise ArgumentError("EventLog", "events", f"expected a list of events, got {type_name(self.events)}")

    def add(self, kind: str, text: str = "", **data: Any) -> None:
        t = round(self.clock(), 3)
        event = {"t": t, "kind": kind, "text": text, **data}
        self.events.append(event)
        if self.sink is not None:
            self.sink.write(json.dumps(event, default=str) + "\n")
            self.sink.flush()
        if self.echo is not None and kind in _LIVE:
            self.echo(f"[{t:7.2f}s] {kind:<11} {text}")

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e["kind"] == kind]

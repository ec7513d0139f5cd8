"""What happened in a run, with sim time: every scheduler change, verdict,
repair, execution, user behaviour, pause and gaze change.  Printed live as
readable lines and written as `events.jsonl`."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_LIVE = {"command", "sequence", "verdict", "repair", "started", "finished", "interrupted", "failed",
         "user", "pause", "resume", "home", "disturbance", "stopped"}


@dataclass
class EventLog:
    clock: Callable[[], float]
    echo: Callable[[str], None] | None = None
    events: list[dict[str, Any]] = field(default_factory=list)

    def add(self, kind: str, text: str = "", **data: Any) -> None:
        t = round(self.clock(), 3)
        self.events.append({"t": t, "kind": kind, "text": text, **data})
        if self.echo is not None and kind in _LIVE:
            self.echo(f"[{t:7.2f}s] {kind:<11} {text}")

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e["kind"] == kind]

    def write(self, path: Path) -> None:
        with path.open("w", encoding="utf-8") as f:
            for e in self.events:
                f.write(json.dumps(e, default=str) + "\n")

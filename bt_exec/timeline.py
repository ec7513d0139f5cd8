"""The paper's Fig. 5 from a run's event log: the task scheduler's sequence
at every change over sim time, each behaviour coloured by where it came
from (a command, an inferred intention, a repair), with the behaviour being
executed, the user's behaviours and turns, and the moments that changed the
plan marked above it.

`from_events` reads the events as `events.jsonl` holds them (the runner's
log merged with the scheduler's changes); `draw` renders a matplotlib
figure without pyplot, so nothing process-wide changes.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from core.errors import InputError

#: Where a scheduled behaviour came from -> its colour (Fig. 5: gray and
#: yellow sequences from the memory, green repairs; blue what was performed).
SOURCE_COLOURS: dict[str, str] = {
    "command": "#a7a7a7",
    "intention": "#f2c94c",
    "repair": "#6fcf97",
    "task end": "#bb9af7",
    "other": "#d9d9d9",
}
PERFORMED_COLOUR = "#4a90d9"
FAILED_COLOUR = "#e05d5d"
USER_TURN_COLOUR = "#fde2c8"
USER_COLOUR = "#f4a261"
#: Scheduler changes as `events.jsonl` names them.
SCHEDULER_KINDS = ("received", "performed", "repair inserted", "repair failed", "cleared", "dropped")
#: Log events marked above the sequence: kind -> (marker colour, label).
MARKS: dict[str, tuple[str, str]] = {
    "command": ("#555555", "command"),
    "sequence": ("#b58900", "sequence"),
    "repair": ("#2e9e5b", "repair"),
    "disturbance": ("#d9480f", "disturbance"),
    "stopped": ("#c92a2a", "stopped"),
}


@dataclass(frozen=True)
class Item:
    behaviour: str
    source: str


@dataclass(frozen=True)
class QueueState:
    """The scheduler's sequence from `t` until the next change."""

    t: float
    change: str
    detail: str
    items: tuple[Item, ...]


@dataclass(frozen=True)
class Span:
    start: float
    end: float
    text: str
    outcome: str  # finished | failed | interrupted | running


@dataclass
class Timeline:
    states: list[QueueState] = field(default_factory=list)
    executing: list[Span] = field(default_factory=list)
    user: list[tuple[float, str]] = field(default_factory=list)
    #: The user's turns: from the robot's pause to its resumption.
    turns: list[tuple[float, float]] = field(default_factory=list)
    marks: list[tuple[float, str, str]] = field(default_factory=list)
    end: float = 0.0

    @property
    def longest(self) -> int:
        return max((len(s.items) for s in self.states), default=0)


def read_events(path: Path) -> list[dict[str, Any]]:
    """`events.jsonl`, one JSON object per line; bad input raises `InputError`."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(str(path), "", "expected a run's events.jsonl (write one with bt-exec run --out DIR)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(path), "", f"expected a readable UTF-8 events.jsonl ({type(exc).__name__})") from None
    events = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{n}", "", f"expected one JSON object per line ({exc.msg})") from None
        if not isinstance(event, dict) or not is_time(event.get("t")) or "kind" not in event:
            raise InputError(f"{path}:{n}", "", "expected an event with a time 't' (a finite number of sim seconds, "
                                                "0 or more) and a 'kind'")
        events.append(event)
    return events


def is_time(value: object) -> bool:
    """A time a run wrote: a finite number of seconds, 0 or more (JSON also
    reads NaN and Infinity, which would draw an empty or endless chart)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value >= 0


def from_events(events: Iterable[Mapping[str, Any]]) -> Timeline:
    """The timeline of one run.  Sources are followed through every change:
    a behaviour keeps the source it arrived with; what a change adds takes
    that change's source (the received sequence's, or "repair")."""
    tl = Timeline()
    queue: list[Item] = []
    open_span: dict[str, float] = {}
    paused_at: float | None = None
    for e in sorted(events, key=lambda e: float(e["t"])):
        t, kind = float(e["t"]), str(e["kind"])
        tl.end = max(tl.end, t)
        if kind in SCHEDULER_KINDS and "after" in e:
            queue = _follow(queue, [_text(b) for b in e.get("after") or []], _source(kind, str(e.get("detail", ""))))
            tl.states.append(QueueState(t, kind, str(e.get("detail", "")), tuple(queue)))
        elif kind == "started" and not e.get("home"):
            open_span[str(e.get("text"))] = t
        elif kind in ("finished", "failed", "interrupted") and "behaviour" in e and not e.get("home"):
            text = _text(e["behaviour"])
            if text in open_span:
                tl.executing.append(Span(open_span.pop(text), t, text, kind))
        elif kind == "user" and "behaviour" in e:
            tl.user.append((t, _text(e["behaviour"])))
        elif kind == "pause":
            paused_at = t
        elif kind == "resume" and paused_at is not None:
            tl.turns.append((paused_at, t))
            paused_at = None
        if kind in MARKS and not (kind == "sequence" and not e.get("behaviours")):
            tl.marks.append((t, kind, str(e.get("text", ""))))
    for text, start in open_span.items():
        tl.executing.append(Span(start, tl.end, text, "running"))
    if paused_at is not None:
        tl.turns.append((paused_at, tl.end))
    tl.executing.sort(key=lambda s: s.start)
    return tl


def _text(b: Any) -> str:
    return " ".join(map(str, b)) if isinstance(b, list | tuple) else str(b)


def _source(kind: str, detail: str) -> str:
    if kind == "repair inserted":
        return "repair"
    head = detail.split(";")[0].split(":")[0].strip()
    return head if head in SOURCE_COLOURS else "other"


def _follow(before: list[Item], after: list[str], source: str) -> list[Item]:
    """Carry each behaviour's source across a change: the i-th copy of a
    behaviour after the change is the i-th copy before it, if there was one."""
    pools: dict[str, list[Item]] = {}
    for item in before:
        pools.setdefault(item.behaviour, []).append(item)
    out = []
    for text in after:
        pool = pools.get(text)
        out.append(pool.pop(0) if pool else Item(text, source))
    return out


def draw(tl: Timeline, path: Path, *, title: str = "", dpi: int = 110) -> Path:
    """Write the timeline as a PNG (or SVG, by the suffix) and return the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    end = max(tl.end, 1.0)
    rows = max(tl.longest, 1)
    width = 13.0
    fig = Figure(figsize=(width, 4.2 + 0.2 * rows))
    FigureCanvasAgg(fig)
    top, queue = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.0, max(1.6, 0.2 * rows)]})
    for ax in (top, queue):
        for a, b in tl.turns:
            ax.axvspan(a, b, color=USER_TURN_COLOUR, zorder=0, lw=0)
    # one lane for who acts (robot and user take turns), each behaviour named above its bar
    acts = [(s.start, s.end, s.text, PERFORMED_COLOUR if s.outcome == "finished" else
             FAILED_COLOUR if s.outcome == "failed" else "#8aa9c9") for s in tl.executing]
    for i, (t, text) in enumerate(tl.user):
        nxt = tl.user[i + 1][0] if i + 1 < len(tl.user) else t + 1.5
        acts.append((t, nxt, text, USER_COLOUR))
    for start, stop, text, colour in acts:
        top.broken_barh([(start, max(stop - start, 0.05))], (0.0, 1.0), color=colour, ec="white", lw=0.5)
        top.text((start + stop) / 2, 1.15, text, rotation=90, ha="center", va="bottom", fontsize=5.5)
    for t, kind, _ in tl.marks:
        top.plot([t], [7.4], marker="v", color=MARKS[kind][0], ms=7, zorder=3)
    top.set_ylim(-0.2, 7.9)
    top.set_yticks([0.5, 7.4], ["acting", "events"])
    top.tick_params(axis="y", length=0)
    # the sequence: one column per state, the next behaviour at the top
    for i, st in enumerate(tl.states):
        nxt = tl.states[i + 1].t if i + 1 < len(tl.states) else end
        w = max(nxt - st.t, 0.02)
        for pos, item in enumerate(st.items):
            queue.broken_barh([(st.t, w)], (pos + 1 - 0.45, 0.9), color=SOURCE_COLOURS.get(item.source, "#d9d9d9"),
                              ec="white", lw=0.4)
            _label(queue, st.t, st.t + w, pos + 1, item.behaviour, end, width, size=5.5)
    queue.set_ylim(rows + 0.7, 0.3)
    queue.set_yticks(range(1, rows + 1) if rows <= 12 else range(1, rows + 1, 2))
    queue.set_ylabel("scheduled sequence\n(1 = next)", fontsize=8)
    queue.set_xlabel("sim time (s)")
    queue.set_xlim(0, end * 1.01)
    handles = [Patch(color=SOURCE_COLOURS[k], label=k) for k in ("command", "intention", "repair", "task end")]
    handles += [Patch(color=PERFORMED_COLOUR, label="robot executed"), Patch(color=FAILED_COLOUR, label="failed"),
                Patch(color=USER_COLOUR, label="user behaviour"), Patch(color=USER_TURN_COLOUR, label="user's turn")]
    handles += [top.plot([], [], "v", color=c, label=n)[0] for c, n in MARKS.values()]
    fig.legend(handles=handles, loc="upper right", ncol=len(handles), fontsize=7, frameon=False,
               bbox_to_anchor=(1.0, 1.0), handlelength=1.2, columnspacing=1.0)
    if title:
        fig.text(0.01, 0.985, title, ha="left", va="top", fontsize=9, weight="bold")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def _label(ax: Any, start: float, stop: float, y: float, text: str, end: float, width_in: float,
           size: float = 6.0) -> None:
    """A bar's text, only where it fits (about 0.55 x size points a character)."""
    avail_in = (stop - start) / end * width_in * 0.9
    need_in = len(text) * size * 0.55 / 72
    if avail_in >= need_in:
        ax.text(start + (stop - start) / 2, y, text, ha="center", va="center", fontsize=size, clip_on=True)

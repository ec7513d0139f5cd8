"""Scenario files: a world, a timeline of events in sim time and the
expectations a run must meet.  `bt-exec schema` prints the JSON Schema;
`bt-exec validate` checks a file without running it.

Every problem is one `ScenarioError` line: file, line (where known), field
and what was expected.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from bt_exec import expectations
from bt_exec.user_script import user_hand_problem, user_script_problem
from core.audio import AudioError, read_wav
from core.catalogue import categories, categories_of
from core.cli_types import MAX_SEED
from core.errors import BehaviourError, InputError, expect_path, expect_type
from core.faults import Fault, FaultKind
from core.language import Behaviour, parse_behaviour
from core.names import canonical_name, name_problem
from core.words import command_problem
from core.world import MAX_COORDINATE, Flag, World, dangling_reference, kinds_of, not_bool, type_problem
from core.yamlio import line_of, load_yaml

MAX_DELAY = 3600.0  # sim seconds
#: The longest run a scenario may ask for (sim seconds; the shipped ones take 60-220).
MAX_TIME_LIMIT = 3600.0


#: A finite number of the scenario format (seconds, coordinates): not a bool, not inf or nan.
Number = Annotated[float, BeforeValidator(not_bool), Field(allow_inf_nan=False)]


class ScenarioError(InputError):
    """A scenario file that cannot be run."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Disturbance(_Strict):
    """Someone else changes the world (`core.faults`): `move` an object to
    `to` (x, y on its table, or on `table`) or `onto` a table or an object;
    `remove` it; `drop` what the robot holds (onto the table below the hand,
    or the `floor`); `add` a new object of `category` (at `to`, or a free spot)."""

    move: str | None = None
    remove: str | None = None
    drop: str | None = None
    add: str | None = None
    to: tuple[Number, Number] | None = None
    table: str | None = None
    onto: str | None = None
    floor: Flag = False
    category: str | None = None

    @model_validator(mode="after")
    def _one(self) -> Disturbance:
        kinds = [k for k in FaultKind if getattr(self, k.value) is not None]
        if len(kinds) != 1:
            raise ValueError("expected exactly one of move, remove, drop, add; got "
                             + (", ".join(kinds) or "none"))
        kind = kinds[0]
        allowed = {FaultKind.MOVE: {"to", "table", "onto"}, FaultKind.REMOVE: set(), FaultKind.DROP: {"floor"},
                   FaultKind.ADD: {"to", "table", "category"}}[kind]
        extra = [k for k in ("to", "table", "onto", "floor", "category") if k in self.model_fields_set
                 and k not in allowed]
        if extra:
            raise ValueError(f"{extra[0]}: not with {kind}; expected only "
                             + (", ".join(sorted(allowed)) or "the object's name"))
        if kind is FaultKind.MOVE and (self.to is None) == (self.onto is None):
            raise ValueError("expected exactly one of to: [x, y] or onto: a table or an object, with move")
        if self.onto is not None and self.table is not None:
            raise ValueError("table: not with onto; onto names the table itself")
        if kind is FaultKind.ADD:
            if self.category is None:
                raise ValueError("category: missing; add needs the new object's category")
            if self.category not in categories():
                raise ValueError(f"category: '{self.category}' is not a category of the catalogue")
            if self.add != canonical_name(self.add or ""):
                raise ValueError(f"add: '{self.add}' must be written lower case with single spaces, "
                                 f"as '{canonical_name(self.add or '')}'")
            problem = name_problem(self.add or "")
            if problem is not None:
                raise ValueError(f"add: {problem}")
            listed = categories_of(self.add or "")
            if listed and self.category not in listed:
                raise ValueError(f"category: '{self.add}' is a {' / '.join(listed)} in the catalogue, got '{self.category}'")
        if self.to is not None and not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in self.to):
            raise ValueError(f"to: expected finite coordinates within {MAX_COORDINATE:g} m, got {list(self.to)}")
        return self

    @property
    def kind(self) -> FaultKind:
        return next(k for k in FaultKind if getattr(self, k.value) is not None)

    @property
    def name(self) -> str:
        name: str = getattr(self, self.kind.value)
        return name

    def fault(self) -> Fault:
        return Fault(self.kind, self.name, to=self.to, table=self.table, onto=self.onto, floor=self.floor,
                     category=self.category)


class Progress(_Strict):
    """A moment of the robot's own progress: when it starts or finishes a behaviour."""

    started: str | None = None
    finished: str | None = None

    @model_validator(mode="after")
    def _one(self) -> Progress:
        given = [k for k in ("started", "finished") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("expected exactly one of started, finished (a behaviour)")
        try:
            parse_behaviour(self.text)
        except BehaviourError as exc:
            raise ValueError(f"{given[0]}: {exc}") from None
        return self

    @property
    def kind(self) -> str:
        return "started" if self.started is not None else "finished"

    @property
    def text(self) -> str:
        return self.started if self.started is not None else self.finished or ""

    @property
    def behaviour(self) -> Behaviour:
        return parse_behaviour(self.text)


class SpokenCommand(_Strict):
    """A command spoken into a WAV file (16 kHz mono 16-bit PCM is best; see
    `core.audio` for what else is taken), transcribed when the event fires.
    In a scenario file the path is relative to the file."""

    audio: Path = Field(description="WAV file of the spoken command, relative to the scenario file")

    @model_validator(mode="after")
    def _wav(self) -> SpokenCommand:
        try:
            read_wav(self.audio)
        except AudioError as exc:
            raise ValueError(f"audio: {exc.source}: {exc.expected}") from None
        return self


class TimelineEvent(_Strict):
    at: Number | None = Field(default=None, ge=0, description="sim time in seconds")
    after: Progress | None = Field(default=None, description="instead of at: when the robot starts or finishes "
                                                             "a behaviour (the first time)")
    delay: Number = Field(default=0.0, ge=0, description="sim seconds after `after`")
    command: str | SpokenCommand | None = Field(default=None, description="what the user says: text (for speech-to-text), "
                                                                          "or {audio: FILE.wav}")
    user: list[str] | None = Field(default=None, description="the user's behaviours, performed by the simulated hand")
    disturbance: Disturbance | None = None

    @field_validator("command", mode="before")
    @classmethod
    def _spoken(cls, value: Any, info: ValidationInfo) -> Any:
        """{audio: FILE.wav}: the file found next to the scenario file (the
        loader's context), checked as a WAV; one error naming the file."""
        if not isinstance(value, dict):
            return value
        if set(value) != {"audio"}:
            extra = sorted(str(k) for k in set(value) - {"audio"})
            raise ValueError(f"expected text, or a mapping with audio: FILE.wav only; got {', '.join(extra) or 'no audio'}")
        audio = value["audio"]
        if not isinstance(audio, str | Path) or not str(audio).strip():
            raise ValueError(f"audio: expected the path of a WAV file, got {audio!r}")
        folder = (info.context or {}).get("folder")
        path = Path(audio)
        if folder is not None and not path.is_absolute():
            path = Path(folder) / path
        try:
            return SpokenCommand(audio=path.absolute())
        except ValidationError as exc:
            raise ValueError(str(exc.errors()[0]["msg"]).removeprefix("Value error, ").replace(
                str(path.absolute()), str(path))) from None

    @model_validator(mode="after")
    def _one(self) -> TimelineEvent:
        if (self.at is None) == (self.after is None):
            raise ValueError("expected exactly one of at (sim seconds) or after (started: or finished: a behaviour)")
        if self.after is None and "delay" in self.model_fields_set:
            raise ValueError("delay: only with after; with at, add it to the time")
        if self.delay > MAX_DELAY:
            raise ValueError(f"delay: expected at most {MAX_DELAY:g} s, got {self.delay:g}")
        given = [k for k in ("command", "user", "disturbance") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"expected exactly one of command, user, disturbance; got {', '.join(given) or 'none'}")
        if isinstance(self.command, str) and (problem := command_problem(self.command)) is not None:
            raise ValueError(f"command: {problem[1]}")
        for text in self.user or []:
            try:
                parse_behaviour(text)
            except BehaviourError as exc:
                raise ValueError(f"user: {exc}") from None
        return self

    @property
    def behaviours(self) -> list[Behaviour]:
        return [parse_behaviour(t) for t in self.user or []]


class RunExpectations(_Strict):
    order: list[str] = Field(default_factory=list, description="behaviours the robot executes, in this order")
    absent: list[str] = Field(default_factory=list, description="behaviours the robot never executes")
    repaired: Flag | None = Field(default=None, description="a repair happened (true) or none did (false)")
    paused: Flag | None = Field(default=None, description="the robot paused while the user acted")
    stopped: Flag | None = Field(default=None, description='"no executable behaviour" happened')
    base_moved: Flag | None = Field(default=None, description="the base moved at a table so that an arm could do "
                                                              "a behaviour (true) or never did (false)")
    user: list[str] | None = Field(default=None, description="the user behaviours the robot recognised")

    @model_validator(mode="after")
    def _behaviours(self) -> RunExpectations:
        for key in ("order", "absent", "user"):
            for text in getattr(self, key) or []:
                try:
                    parse_behaviour(text)
                except BehaviourError as exc:
                    raise ValueError(f"{key}: {exc}") from None
        return self


class Expectations(_Strict):
    end: list[str] = Field(default_factory=list, description="predicates on the end state")
    run: RunExpectations = Field(default_factory=RunExpectations)

    @model_validator(mode="after")
    def _parse(self) -> Expectations:
        parsed = []
        for i, text in enumerate(self.end):
            try:
                parsed.append(expectations.parse(text))
            except ValueError as exc:
                raise ValueError(f"end[{i}]: {exc}") from None
        clash = expectations.contradiction(parsed)
        if clash is not None:
            raise ValueError(f"end[{clash[0]}]: {clash[1]}; expected expectations one end state can meet")
        return self


class Scenario(_Strict):
    name: str
    description: str = ""
    world: World
    timeline: list[TimelineEvent] = Field(default_factory=list)
    expect: Expectations = Field(default_factory=Expectations)
    time_limit: Number = Field(gt=0, le=MAX_TIME_LIMIT, description="sim seconds")
    quiet_period: Number = Field(default=2.0, gt=0, description="sim seconds of stillness that end the user's turn")
    seed: Annotated[int, BeforeValidator(not_bool)] = Field(default=0, ge=0, le=MAX_SEED)

    @field_validator("name")
    @classmethod
    def _named(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("expected a name with words, got a blank one")
        return value

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if self.quiet_period >= self.time_limit:
            raise ValueError(f"quiet_period: {self.quiet_period:g} s is not shorter than the time limit "
                             f"({self.time_limit:g} s); expected a user's turn that can end within the run")
        for i, e in enumerate(self.timeline):
            if e.at is not None and e.at > self.time_limit:
                raise ValueError(f"timeline[{i}].at: {e.at} s is after the time limit ({self.time_limit} s); "
                                 "expected every event within it")
        added = self.added()
        for i, e in enumerate(self.timeline):
            d = e.disturbance
            if d is not None and d.add is not None and (d.add in self.world.names or d.add in self.world.tables):
                raise ValueError(f"timeline[{i}].disturbance.add: '{d.add}' is already a name of the world; "
                                 "expected a new name")
        objects = set(self.world.names) | set(added)
        known = objects | set(self.world.tables) | {"table", "button"}
        if (bad := user_hand_problem(self.timeline)) is not None:
            raise ValueError(bad)
        for i, text in enumerate(self.expect.end):
            for name in expectations.parse(text).names:
                if name not in known:
                    raise ValueError(f"expect.end[{i}]: '{name}' is not an object or table of the world")
        for key in ("order", "absent", "user"):
            for j, text in enumerate(getattr(self.expect.run, key) or []):
                for name in parse_behaviour(text).names:
                    if name not in known:
                        raise ValueError(f"expect.run.{key}[{j}]: '{name}' is not an object or table of the world")
        for i, e in enumerate(self.timeline):
            for name in [n for b in e.behaviours for n in b.names]:
                if name not in known:
                    raise ValueError(f"timeline[{i}].user: '{name}' is not an object of the world")
            if e.after is not None:
                for name in e.after.behaviour.names:
                    if name not in known:
                        raise ValueError(f"timeline[{i}].after.{e.after.kind}: '{name}' is not an object or table "
                                         "of the world")
            d = e.disturbance
            if d is None:
                continue
            if d.add is None and d.name not in objects:
                raise ValueError(f"timeline[{i}].disturbance.{d.kind}: '{d.name}' is not an object of the world")
            if d.table is not None and d.table not in self.world.tables:
                raise ValueError(f"timeline[{i}].disturbance.table: '{d.table}' is not a table of the world; "
                                 f"expected one of {', '.join(self.world.tables)}")
            if d.onto is not None and (d.onto == d.name or d.onto not in objects | set(self.world.tables)):
                raise ValueError(f"timeline[{i}].disturbance.onto: '{d.onto}' is not a table or another object of "
                                 "the world")
        self._typed()
        if (bad := user_script_problem(self.timeline)) is not None:
            raise ValueError(bad)
        if self.world.obstructions:
            raise ValueError("world.obstructions: a scenario run finds what stands in the way from the scene itself; "
                             "expected none here (they are for bt-exec repair worlds)")
        for i, o in enumerate(self.world.objects):
            if "reachable_by" in o.model_fields_set:
                raise ValueError(f"world.objects[{i}].reachable_by: a scenario run finds which hands reach "
                                 f"'{o.name}' from the scene itself; expected no reachable_by here (it is for "
                                 "bt-exec repair worlds)")
        dangling = dangling_reference(self.world)
        if dangling is not None:
            raise ValueError(f"world.{dangling[0]}: {dangling[1]}")
        return self

    def _typed(self) -> None:
        """Every behaviour the file names fits its verb's argument types,
        every expectation its predicate's, none contradicts another, and the
        timeline's faults act on objects that exist at that moment."""
        cats = {d.add: d.category or "" for e in self.timeline if (d := e.disturbance) is not None and d.add}

        def typed(where: str, text: str) -> None:
            problem = type_problem(self.world, parse_behaviour(text), cats)
            if problem is not None:
                raise ValueError(f"{where}: '{text}': {problem}; no behaviour of the run can be it")

        for i, e in enumerate(self.timeline):
            for j, text in enumerate(e.user or []):
                typed(f"timeline[{i}].user[{j}]", text)
            if e.after is not None:
                typed(f"timeline[{i}].after.{e.after.kind}", e.after.text)
        for key in ("order", "absent", "user"):
            for j, text in enumerate(getattr(self.expect.run, key) or []):
                typed(f"expect.run.{key}[{j}]", text)
        both = {str(parse_behaviour(t)) for t in self.expect.run.order} & \
            {str(parse_behaviour(t)) for t in self.expect.run.absent}
        if both:
            raise ValueError(f"expect.run.absent: '{sorted(both)[0]}' is also in expect.run.order; expected a "
                             "behaviour in at most one of them")
        for i, x in enumerate(self.expected_end()):  # one end state can meet them all: Expectations
            problem = expectations.type_problem(x, lambda n: kinds_of(self.world, n, cats))
            if problem is not None:
                raise ValueError(f"expect.end[{i}]: {problem}")
        there = set(self.world.names)
        for i, e in sorted(enumerate(self.timeline), key=lambda ie: ie[1].at if ie[1].at is not None else math.inf):
            d = e.disturbance
            if d is None or e.at is None:
                continue  # a moment of the robot's progress has no time to order by
            if d.add is not None:
                if d.add in there:
                    raise ValueError(f"timeline[{i}].disturbance.add: '{d.add}' is already there at {e.at:g} s; "
                                     "expected a new name")
                there.add(d.add)
            elif d.name not in there:
                raise ValueError(f"timeline[{i}].disturbance.{d.kind}: '{d.name}' is not there at {e.at:g} s "
                                 "(added later or removed before); expected an object there at that time")
            elif d.kind is FaultKind.REMOVE:
                there.discard(d.name)

    def added(self) -> list[str]:
        """The objects the timeline adds."""
        return [e.disturbance.add for e in self.timeline if e.disturbance is not None and e.disturbance.add]

    def expected_end(self) -> list[expectations.Expectation]:
        return [expectations.parse(t) for t in self.expect.end]


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """A scenario file (a str or `os.PathLike` path) as a checked `Scenario`;
    every failure is a one-line `ScenarioError` (an `ArgumentError` for a
    path of the wrong type).  `Scenario(...)` and `Scenario.model_validate`
    are pydantic's (multi-line `ValidationError`): for a mapping already in
    memory use `scenario_from_dict`."""
    path = expect_path(path, "load_scenario", "path")
    try:
        data = load_yaml(path)
    except InputError as exc:
        raise ScenarioError(exc.source, exc.field, exc.expected) from None
    if not isinstance(data, dict):
        raise ScenarioError(str(path), "", "expected a mapping with name, world, timeline, expect and time_limit")
    try:
        return Scenario.model_validate(data, context={"folder": path.parent})
    except ValidationError as exc:
        field, message = _first_error(exc)
        line = line_of(path, field)
        raise ScenarioError(str(path) + (f":{line}" if line else ""), field, message) from None


def scenario_from_dict(data: Any, source: str = "<scenario>", folder: str | os.PathLike[str] = ".") -> Scenario:
    """A checked `Scenario` from a mapping of the scenario format, with
    load_scenario's one-line errors; `folder` is where its audio files are."""
    expect_type(source, str, "scenario_from_dict", "source", "a str naming where the data came from")
    base = expect_path(folder, "scenario_from_dict", "folder")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "expected a mapping with name, world, timeline, expect and time_limit")
    try:
        return Scenario.model_validate(dict(data), context={"folder": base})
    except ValidationError as exc:
        raise ScenarioError(source, *_first_error(exc)) from None


def schema() -> dict[str, Any]:
    return Scenario.model_json_schema()


def _first_error(exc: ValidationError) -> tuple[str, str]:
    err = exc.errors()[0]
    loc = [p for p in err["loc"]]
    field = ""
    for part in loc:
        field += f"[{part}]" if isinstance(part, int) else (f".{part}" if field else str(part))
    msg = str(err["msg"]).removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key; expected only the keys of the scenario format (bt-exec schema prints them)"
    elif err["type"] == "missing":
        msg = "missing; this key is required"
    m = re.match(r"^((?:[a-z_]+(?:\[\d+\])?)(?:\.[a-z_]+(?:\[\d+\])?)*): (.*)$", msg)
    if m and err["type"] == "value_error":  # the validator named a deeper field
        inner, msg = m.group(1), m.group(2)
        field = inner if inner.split(".")[0].split("[")[0] in Scenario.model_fields else \
            (f"{field}.{inner}" if field else inner)
    elif err["type"] not in ("extra_forbidden", "missing", "value_error"):
        msg = f"{msg.lower()} (got {err.get('input')!r})"
    return field, msg

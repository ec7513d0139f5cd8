"""Runs a scenario headless: the robot, the simulated user and the tree,
one control step (1/60 s of sim time) per tick, until every event has
happened and the robot has nothing left to do, or the time limit."""

from __future__ import annotations

import importlib.metadata
import json
import logging
import statistics
import time
import uuid
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from bt_exec import expectations, keys, timeline
from bt_exec.backends import load_memory, make_recognizer, make_robot
from bt_exec.eventlog import EventLog
from bt_exec.scenario import Scenario, ScenarioError, SpokenCommand, TimelineEvent
from bt_exec.scheduler import TaskScheduler
from bt_exec.tree.base import blackboard, forget
from bt_exec.tree.build import build_tree, find, write_dot
from bt_exec.tree.command import CommandIntake
from bt_exec.tree.context import ExecutiveContext, Settings
from bt_exec.tree.perceive import Perceive
from bt_exec.tree.robot_turn import Execute
from bt_exec.tree.svg import tree_svg
from bt_exec.video import VideoRecorder
from core.aliases import CatalogueAliases
from core.catalogue import categories_of
from core.cli_types import MAX_SEED
from core.errors import BtExecError, expect_callable, expect_int, expect_path, expect_port, expect_type
from core.faults import FaultKind
from core.hearing import memory_reader
from core.jobs import SimTimeExecutor
from core.language import Behaviour, parse_behaviour
from core.ports import MemoryPort, SimulationPort, SpeechPort
from planning.internal_sim import InternalSimulator
from planning.repair import RepairPlanner

_log = logging.getLogger(__name__)

SETTLE_S = 0.5  # sim seconds of calm that end a run


@dataclass
class Report:
    scenario: str
    success: bool
    expectations: list[dict[str, Any]]
    behaviours_executed: list[str]
    repairs: list[dict[str, Any]]
    pauses: list[float]
    sim_time_s: float
    wall_time_s: float
    ticks: int
    timed_out: bool
    tick_ms: dict[str, float] = field(default_factory=dict)
    time_share: dict[str, float] = field(default_factory=dict)
    user_behaviours: list[str] = field(default_factory=list)
    #: Stopped by Ctrl-C (KeyboardInterrupt) before the end.
    interrupted: bool = False
    #: What made the run: seed, engine, package version, memory checksum, git commit (when known).
    provenance: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class ScenarioRunner:
    """Builds a run (robot, memory, planners, tree) from a typed scenario,
    then advances it.  Nothing process-wide changes: the run's blackboard
    keys live in a namespace of its own, removed by `close()`."""

    def __init__(self, scenario: Scenario, source: str = "<scenario>", *, memory: MemoryPort | None = None,
                 robot: SimulationPort | None = None, out: str | Path | None = None, snapshots: bool = False,
                 echo: Callable[[str], None] | None = None, seed: int | None = None,
                 engine: str = "pyperplan", video: str | Path | None = None, gui: bool = False) -> None:
        """`out` and `video` are paths (str or `os.PathLike`); a wrong
        argument is an `InputError` (`ArgumentError` for a wrong type)
        before anything is built."""
        where = "ScenarioRunner"
        expect_type(scenario, Scenario, where, "scenario", "a bt_exec.Scenario (bt_exec.load_scenario(path))")
        expect_type(source, str, where, "source", "a str naming the scenario in messages")
        seed = check_run_arguments(where, memory=memory, robot=robot, seed=seed)
        out = None if out is None else expect_path(out, where, "out")
        video = None if video is None else expect_path(video, where, "video")
        expect_type(engine, str, where, "engine", "a planning engine's name (str)")
        for name, flag in (("snapshots", snapshots), ("gui", gui)):
            expect_type(flag, bool, where, name, "True or False")
        if echo is not None:
            expect_callable(echo, where, "echo", "a function taking one line of text, or None")
        self.scenario, self.source, self.out, self.snapshots = scenario, source, out, snapshots
        self.video: VideoRecorder | None = None
        self.seed = scenario.seed if seed is None else seed
        repairer = RepairPlanner(engine)  # checks the engine name before the robot is built
        memory = memory if memory is not None else load_memory()
        raw_memory = memory
        outside = _outside_the_catalogue(scenario)
        if outside:  # the memory reads names: it learns what an object it never heard of is from an alias
            memory = CatalogueAliases(memory, outside)
        self.robot = robot if robot is not None else make_robot(scenario.world, source, seed=self.seed, gui=gui)
        #: With a window to watch, the run keeps to real time.
        self.real_time = gui
        self._sink = None
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            self._sink = (out / "events.jsonl").open("w", encoding="utf-8")
        self.log = EventLog(clock=lambda: self.robot.time, echo=echo, sink=self._sink)
        self.provenance = {"seed": self.seed, "engine": engine, "version": _version(),
                           "memory_checksum": getattr(raw_memory, "checksum", None), "commit": _git_commit()}
        self.namespace = f"{keys.NAMESPACE}run-{uuid.uuid4().hex[:12]}/"
        settings = Settings(quiet_period=scenario.quiet_period)
        self.ctx = ExecutiveContext(
            robot=self.robot, memory=memory, scheduler=TaskScheduler(clock=lambda: self.robot.time),
            simulator=InternalSimulator(self.robot.feasibility), repairer=repairer,
            worker=SimTimeExecutor(clock=lambda: self.robot.time),
            log=self.log, settings=settings, home=scenario.world.robot.at, namespace=self.namespace)
        self.bb = blackboard(self.namespace)
        self.root = build_tree(settings)
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.setup(context=self.ctx)
        self.perceive = find(self.root, Perceive)
        self.commands = find(self.root, CommandIntake)
        self.execute = find(self.root, Execute)
        #: (due sim time, index, event): absolute events now, progress events once their moment comes.
        self._pending = sorted((e.at, i, e) for i, e in enumerate(scenario.timeline) if e.at is not None)
        self._waiting = [(i, e) for i, e in enumerate(scenario.timeline) if e.after is not None]
        self._watched = 0  # log events looked at for progress moments
        self._tick_s: list[tuple[float, bool]] = []
        self._snap = 0
        self._closed = False
        if snapshots and out is not None:
            self.ctx.on_boundary.append(self._snapshot)
        self._check_faults()
        self._recognizer: SpeechPort | None = None
        if any(isinstance(e.command, SpokenCommand) for e in scenario.timeline):
            self._recognizer = self._speech(raw_memory)
        if video is not None:
            try:
                self.video = VideoRecorder(video)
            except BtExecError:
                self.close()
                raise

    # -- the loop ----------------------------------------------------------------
    def run(self, progress: bool = False) -> Report:
        expect_type(progress, bool, "ScenarioRunner.run", "progress", "True or False")
        wall0 = time.perf_counter()
        limit = self.scenario.time_limit
        _log.info("running %s (seed %d, limit %.0f s sim, blackboard %s)", self.source, self.seed, limit,
                  self.namespace)
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=round(limit), unit="sim s", leave=False, dynamic_ncols=True)
            self.log.echo = bar.write if self.log.echo is not None else None
        if self.snapshots and self.out is not None:
            self._snapshot(None)
        calm_since: float | None = None
        timed_out, interrupted = True, False
        try:
            while self.robot.time < limit:
                self.step()
                if self.real_time:
                    time.sleep(max(0.0, self.robot.time - (time.perf_counter() - wall0)))
                if bar is not None and int(self.robot.time) > bar.n:
                    bar.update(int(self.robot.time) - bar.n)
                if self._calm():
                    calm_since = self.robot.time if calm_since is None else calm_since
                    if self.robot.time - calm_since >= SETTLE_S:
                        timed_out = False
                        break
                else:
                    calm_since = None
        except KeyboardInterrupt:
            interrupted = True  # the report is written below, then the interrupt goes on
        finally:
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - wall0
        _log.info("%s: %d ticks, %.1f s sim in %.1f s wall%s", self.source, len(self._tick_s), self.robot.time, wall,
                  " (time limit)" if timed_out else "")
        report = self._report(wall, timed_out and not interrupted, interrupted)
        if self.snapshots and self.out is not None and not interrupted:
            self._snapshot(None, final=True)
        if self.out is not None:
            self._write(report)
        if interrupted:
            raise KeyboardInterrupt
        return report

    def step(self) -> None:
        """One control step: due timeline events, one tick of the tree, then
        the user, physics and perception advance 1/60 s."""
        self._apply_events()
        self.ctx.worker.settle()
        self.robot.settle()
        in_flight = self.ctx.worker.pending > 0 or self._planning()
        t0 = time.perf_counter()
        with self.robot.foreground.hold():
            self.tree.tick()
        self._tick_s.append((time.perf_counter() - t0, in_flight))
        self.perceive.see(self.robot.step())
        if self.video is not None:
            self.video.capture(self.robot.time, self.robot.frame, self._caption())

    def _caption(self) -> str:
        executing = self.bb.get(keys.EXECUTING)
        if self.bb.get(keys.USER_ACTIVE):
            return "the user acts; the robot watches"
        return f"robot: {executing}" if executing is not None else "robot: idle"

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.tree.shutdown()
        self.ctx.worker.close()
        self.robot.close()
        forget(self.namespace)
        if self.video is not None:
            self.video.close()
        if self._sink is not None:
            self._sink.close()

    def _planning(self) -> bool:
        ex = self.execute.execution
        return ex is not None and ex.waiting_for_planner

    def _calm(self) -> bool:
        bb, ctx = self.bb, self.ctx
        if self._pending or self.robot.user_busy or bb.get(keys.USER_ACTIVE) or bb.get(keys.USER_BEHAVIOURS):
            return False
        if bb.get(keys.PENDING_COMMANDS) or self.commands.busy or ctx.worker.pending:
            return False
        if bb.get(keys.REPAIR_PENDING) is not None or bb.get(keys.EXECUTING) is not None:
            return False
        if ctx.scheduler.stopped:
            return bool(bb.get(keys.WENT_HOME))
        return len(ctx.scheduler) == 0

    def _check_faults(self) -> None:
        try:
            check_faults(self.scenario, self.robot, self.source)
        except ScenarioError:
            self.close()
            raise

    def _apply_events(self) -> None:
        events = self.log.events
        while self._waiting and self._watched < len(events):
            event = events[self._watched]
            self._watched += 1
            if event["kind"] not in ("started", "finished") or "behaviour" not in event:
                continue
            for i, e in list(self._waiting):
                assert e.after is not None
                if e.after.kind == event["kind"] and list(e.after.behaviour) == list(event["behaviour"]):
                    self._waiting.remove((i, e))
                    self._pending.append((self.robot.time + e.delay, i, e))
            self._pending.sort(key=lambda d: (d[0], d[1]))
        while self._pending and self._pending[0][0] <= self.robot.time:
            self._apply(self._pending.pop(0)[2])

    def _speech(self, memory: MemoryPort) -> SpeechPort:
        """The recognizer for the spoken commands, loaded now (so a missing
        pocketsphinx stops the run before it starts), biased to the
        memory's words where the memory has a vocabulary."""
        try:
            return make_recognizer(getattr(getattr(memory, "vocab", None), "words", ()))
        except BtExecError:
            self.close()
            raise

    def _hear(self, spoken: SpokenCommand) -> None:
        """A spoken command, transcribed as its event fires, choosing among
        the likeliest readings by what the memory makes of each over the
        objects in view (`core.hearing`); the transcript goes to the memory
        as a typed command would.  Audio that cannot be heard is logged and
        dropped, as a command the memory cannot read is."""
        name = spoken.audio.name
        assert self._recognizer is not None  # made with the runner for a scenario with spoken commands
        try:
            reader = memory_reader(self.ctx.memory, list(self.bb.get(keys.WORLD).names))
            text = self._recognizer.transcribe(spoken.audio, reader)
        except BtExecError as exc:
            self.log.add("heard", f"{name}: {exc}", audio=str(spoken.audio), transcript="", error=str(exc))
            return
        self.log.add("heard", f'{name}: "{text}"' if text else f"{name}: no words", audio=str(spoken.audio),
                     transcript=text)
        if text:
            self.bb.set(keys.PENDING_COMMANDS, [*self.bb.get(keys.PENDING_COMMANDS), text])

    def _apply(self, e: TimelineEvent) -> None:
        if isinstance(e.command, SpokenCommand):
            self._hear(e.command)
        elif e.command is not None:
            self.bb.set(keys.PENDING_COMMANDS, [*self.bb.get(keys.PENDING_COMMANDS), e.command])
        elif e.user is not None:
            self.log.add("disturbance", f"the user starts: {', '.join(e.user)}", user=e.user)
            self.robot.user_perform(e.behaviours)
        elif e.disturbance is not None:
            d = e.disturbance
            happened = self.robot.disturb(d.fault())
            self.log.add("disturbance", happened, fault=d.model_dump(exclude_defaults=True))

    # -- results -------------------------------------------------------------------
    def _report(self, wall: float, timed_out: bool, interrupted: bool = False) -> Report:
        truth = self.robot.truth()
        floor = self.robot.things_on_floor()
        results = []
        for e in self.scenario.expected_end():
            ok, detail = expectations.check(e, truth, floor)
            results.append({"expectation": e.text, "ok": ok, "detail": detail})
        results += self._run_expectations()
        results += self._nothing_lost()
        for i, event in self._waiting:
            assert event.after is not None
            results.append({"expectation": f"timeline[{i}] happens", "ok": False,
                            "detail": f"the robot never {event.after.kind} {event.after.behaviour}"})
        if interrupted:
            results.append({"expectation": "runs to its end", "ok": False,
                            "detail": f"interrupted at {self.robot.time:.1f} s"})
        if timed_out:
            results.append({"expectation": f"finishes within {self.scenario.time_limit} s", "ok": False,
                            "detail": f"still busy at {self.robot.time:.1f} s"})
        ticks = [t for t, _ in self._tick_s]
        busy = [t for t, f in self._tick_s if f]
        idle = [t for t, f in self._tick_s if not f]
        shares = dict(self.ctx.worker.busy) | self.robot.time_spent()
        return Report(
            scenario=self.scenario.name, success=all(r["ok"] for r in results), expectations=results,
            behaviours_executed=list(self.ctx.executed), repairs=[e for e in self.log.events if e["kind"] == "repair"],
            pauses=[e["t"] for e in self.log.of("pause")], sim_time_s=round(self.robot.time, 3),
            wall_time_s=round(wall, 3), ticks=len(ticks), timed_out=timed_out,
            tick_ms={"p50": _pct(ticks, 50), "p99": _pct(ticks, 99), "p50_job_in_flight": _pct(busy, 50),
                     "p99_job_in_flight": _pct(busy, 99), "p50_idle": _pct(idle, 50), "p99_idle": _pct(idle, 99)},
            time_share={k: round(v / wall, 4) for k, v in shares.items()},
            user_behaviours=[str(b) for b in self.robot.recognised()], interrupted=interrupted,
            provenance=dict(self.provenance),
        )

    def _nothing_lost(self) -> list[dict[str, Any]]:
        """Checked in every run, stopped or not: the hands end empty, nothing
        the scenario did not drop lies on the floor, and everything the robot
        handled stands on a surface."""
        lost = self.robot.lost()
        checks = [("held", "the hands end empty", "still held"),
                  ("on floor", "nothing lost on the floor", "on the floor"),
                  ("off a surface", "everything the robot moved stands on a surface", "on no surface"),
                  ("tipped over", "everything the robot moved stands upright", "tipped over")]
        out = [{"expectation": text, "ok": not lost.get(key), "detail": f"{what}: {', '.join(lost[key])}"
                if lost.get(key) else "", "check": "nothing lost"} for key, text, what in checks]
        scenario_floor = lost.get("put on the floor by the scenario")
        if scenario_floor:
            out.append({"expectation": "the scenario's drops to the floor", "ok": True, "check": "nothing lost",
                        "detail": "on the floor (dropped by the scenario): " + ", ".join(scenario_floor)})
        return out

    def _run_expectations(self) -> list[dict[str, Any]]:
        run = self.scenario.expect.run
        out: list[dict[str, Any]] = []
        executed = [str(parse_behaviour(b)) for b in self.ctx.executed]
        if run.order:
            want = [str(parse_behaviour(b)) for b in run.order]
            it = iter(executed)
            ok = all(any(x == w for x in it) for w in want)
            out.append({"expectation": "in order: " + "; ".join(want), "ok": ok,
                        "detail": "executed: " + "; ".join(executed)})
        for b in run.absent:
            text = str(parse_behaviour(b))
            out.append({"expectation": f"never: {text}", "ok": text not in executed, "detail": ""})
        flags = {"repaired": ("a repair happened", bool(self.log.of("repair"))),
                 "paused": ("the robot paused while the user acted", bool(self.log.of("pause"))),
                 "stopped": ('"no executable behaviour"', bool(self.log.of("stopped"))),
                 "base_moved": ("the base moved at a table for a behaviour",
                                any(e.get("executable") and e.get("detail") for e in self.log.of("verdict")))}
        for key, (text, happened) in flags.items():
            want_flag = getattr(run, key)
            if want_flag is not None:
                out.append({"expectation": text if want_flag else f"not: {text}", "ok": happened == want_flag,
                            "detail": "it did" if happened else "it did not"})
        if run.user is not None:
            seen = [str(b) for b in self.robot.recognised()]
            want_user = [str(parse_behaviour(b)) for b in run.user]
            out.append({"expectation": "recognised: " + "; ".join(want_user), "ok": seen == want_user,
                        "detail": "recognised: " + "; ".join(seen)})
        return out

    def _write(self, report: Report) -> None:
        assert self.out is not None
        self.out.mkdir(parents=True, exist_ok=True)
        events = list(self.log.events)
        for ev in self.ctx.scheduler.events:
            events.append({"t": round(ev.time, 3), "kind": "scheduler", "text": f"{ev.kind}: {ev.detail}",
                           **ev.to_dict()})
        events.sort(key=lambda e: e["t"])
        if self._sink is not None:  # the live stream is complete: the merged log replaces it
            self._sink.close()
            self._sink = None
        with (self.out / "events.jsonl").open("w", encoding="utf-8") as f:
            for e in events:
                f.write(json.dumps(e, default=str) + "\n")
        (self.out / "report.json").write_text(json.dumps(report.to_dict(), indent=1, default=str), encoding="utf-8")
        write_dot(self.root, self.out / "tree.dot")
        (self.out / "tree.svg").write_text(tree_svg(self.root), encoding="utf-8")
        timeline.draw(timeline.from_events(events), self.out / "timeline.png", title=self.scenario.name)

    def _snapshot(self, b: Behaviour | None, final: bool = False) -> None:
        assert self.out is not None
        label = "end" if final else ("start" if b is None else str(b).replace(" ", "_"))
        self.robot.save_png(self.out / "snapshots" / f"{self._snap:03d}_{label}.png", (480, 360))
        self._snap += 1


def _outside_the_catalogue(scenario: Scenario) -> dict[str, str]:
    """{name: category} of the scenario's objects (the world's and those a
    fault adds) that the catalogue does not list."""
    out = {o.name: o.category for o in scenario.world.objects if not categories_of(o.name)}
    for e in scenario.timeline:
        fault = e.disturbance.fault() if e.disturbance is not None else None
        if fault is not None and fault.kind is FaultKind.ADD and fault.category and not categories_of(fault.name):
            out[fault.name] = fault.category
    return out


def check_run_arguments(where: str, *, memory: object, robot: object, seed: object) -> int | None:
    """What `run_scenario` and `ScenarioRunner` take alike, checked before a
    backend loads: the ports (their members, looked up without running
    them) and the seed, returned as an int (a numpy integer will do)."""
    if memory is not None:
        expect_port(memory, MemoryPort, where, "memory")
    if robot is not None:
        expect_port(robot, SimulationPort, where, "robot")
    return None if seed is None else expect_int(seed, where, "seed", low=0, high=MAX_SEED)


def check_faults(scenario: Scenario, robot: SimulationPort, source: str) -> None:
    """The timeline's faults against the world as `robot` built it: a spot
    off its table, a target that cannot hold what is put on it (a spot
    taken now may be free when the fault fires: that is the fault's to
    resolve then).
    Bad input, found before a run starts (`ScenarioError`)."""
    added = set(scenario.added())
    for i, e in enumerate(scenario.timeline):
        d = e.disturbance
        if d is None or d.kind in (FaultKind.REMOVE, FaultKind.DROP) or (d.add is None and d.name in added):
            continue
        problem = robot.check_fault(d.fault())
        if problem is not None:
            raise ScenarioError(source, f"timeline[{i}].disturbance", problem)


def _version() -> str | None:
    try:
        return importlib.metadata.version("bt-exec")
    except importlib.metadata.PackageNotFoundError:
        return None


def _git_commit() -> str | None:
    """The commit of the source tree the package runs from, when it is a git checkout."""
    git = Path(__file__).resolve().parents[1] / ".git"
    try:
        head = (git / "HEAD").read_text(encoding="utf-8").strip()
        if head.startswith("ref: "):
            ref = head.removeprefix("ref: ")
            loose = git / ref
            if loose.exists():
                return loose.read_text(encoding="utf-8").strip()
            packed = (git / "packed-refs").read_text(encoding="utf-8").splitlines()
            return next((line.split()[0] for line in packed if line.endswith(" " + ref)), None)
        return head
    except OSError:
        return None


def _pct(values: list[float], q: int) -> float:
    if not values:
        return 0.0
    if len(values) == 1:
        return round(1000 * values[0], 3)
    return round(1000 * statistics.quantiles(values, n=100, method="inclusive")[q - 1], 3)

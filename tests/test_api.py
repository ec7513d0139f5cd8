"""The Python API: `bt_exec.run_scenario` runs a scenario with no
process-wide side effects (two runs in one process log what two processes
log), bad arguments are project errors, and a crash inside the project is
exit code 3 with the traceback in the run folder."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import bt_exec
from bt_exec.cli import EXIT_CRASH, main
from core.errors import BtExecError, InputError

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "obstructed_sauce.yaml"


def domain_events(folder: Path) -> list[tuple[float, str, str]]:
    """(sim time, kind, text) of every event: what a run did, without wall-clock timings."""
    lines = (folder / "events.jsonl").read_text(encoding="utf-8").splitlines()
    return [(e["t"], e["kind"], e["text"]) for e in map(json.loads, lines)]


def test_the_package_exports_what_run_scenario_composes() -> None:
    for name in ("run_scenario", "Report", "Scenario", "load_scenario", "ScenarioRunner", "World", "Behaviour",
                 "RobotPort", "SimulationPort", "MemoryPort", "build_tree", "BtExecError"):
        assert name in bt_exec.__all__ and hasattr(bt_exec, name), name


@pytest.mark.parametrize("kwargs, field", [
    ({"seed": -1}, "seed"), ({"seed": "3"}, "seed"), ({"seed": True}, "seed"), ({"engine": "ff"}, "engine"),
])
def test_bad_arguments_are_input_errors(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(InputError) as err:
        bt_exec.run_scenario(SCENARIO, **kwargs)  # type: ignore[arg-type]
    assert err.value.field == field and "expected" in str(err.value)


def test_a_path_that_is_not_a_scenario_is_a_project_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="path_or_model"):
        bt_exec.run_scenario(42)  # type: ignore[arg-type]
    with pytest.raises(BtExecError, match="cannot read"):
        bt_exec.run_scenario(tmp_path / "missing.yaml")


@pytest.mark.slow
def test_two_runs_in_one_process_log_what_two_processes_log(tmp_path: Path) -> None:
    first = bt_exec.run_scenario(SCENARIO, out=tmp_path / "a")
    second = bt_exec.run_scenario(bt_exec.load_scenario(SCENARIO), out=tmp_path / "b")
    assert first.success and second.success
    assert first.behaviours_executed == second.behaviours_executed
    cli = subprocess.run([sys.executable, "-m", "bt_exec.cli", "run", str(SCENARIO), "--quiet", "--out",
                          str(tmp_path / "c")], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert cli.returncode == 0, cli.stderr
    assert "pybullet build time" not in cli.stderr + cli.stdout
    a, b, c = (domain_events(tmp_path / x) for x in "abc")
    assert any(kind == "repair" for _, kind, _ in a)
    assert a == b == c


@pytest.mark.slow
def test_a_crash_inside_the_project_is_exit_3_with_the_traceback_in_the_run_folder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    def boom(self: object, progress: bool = False) -> None:
        raise RuntimeError("a bug of ours")

    monkeypatch.setattr(bt_exec.runner.ScenarioRunner, "run", boom)
    code = main(["run", str(ROOT / "scenarios" / "unreachable.yaml"), "--quiet", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_CRASH
    assert len(err) == 1 and "RuntimeError: a bug of ours" in err[0] and "crash.txt" in err[0]
    assert "Traceback" in (tmp_path / "run" / "crash.txt").read_text(encoding="utf-8")


def test_the_planner_and_the_memory_implement_their_ports() -> None:
    from core.ports import MemoryPort, RepairPort, SimulatorPort
    from memory import EpisodicMemory
    from planning.internal_sim import InternalSimulator
    from planning.repair import RepairPlanner

    assert isinstance(InternalSimulator(), SimulatorPort)
    assert isinstance(RepairPlanner(), RepairPort)
    assert isinstance(EpisodicMemory.load(), MemoryPort)


@pytest.mark.slow
def test_the_pybullet_robot_implements_the_simulation_port() -> None:
    from core.actions import GroundAction
    from core.language import Behaviour
    from core.ports import Execution, RobotPort, SimulationPort
    from robot.controller import RobotController
    from tests.conftest import example

    w, _ = example("obstruction")
    robot = RobotController(w)
    try:
        assert isinstance(robot, SimulationPort) and isinstance(robot, RobotPort)
        b = Behaviour("pepper", "grasp", "pepper")
        execution = robot.start(GroundAction(b, "grasp", ("pepper", "left", "table"), "left"))
        assert isinstance(execution, Execution)
        execution.cancel()
        assert robot.base_table() == "table" and robot.holding() == {} and robot.truth().names == w.names
    finally:
        robot.close()


def _fail_after(monkeypatch: pytest.MonkeyPatch, steps: int, error: BaseException) -> None:
    real = bt_exec.runner.ScenarioRunner.step
    count = {"n": 0}

    def step(self: bt_exec.runner.ScenarioRunner) -> None:
        count["n"] += 1
        if count["n"] > steps:
            raise error
        real(self)

    monkeypatch.setattr(bt_exec.runner.ScenarioRunner, "step", step)


@pytest.mark.slow
def test_ctrl_c_writes_the_report_and_exits_130(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    _fail_after(monkeypatch, 120, KeyboardInterrupt())
    code = main(["run", str(SCENARIO), "--quiet", "--out", str(tmp_path / "run")])
    assert code == 130 and capsys.readouterr().err.strip() == "bt-exec: interrupted"
    report = json.loads((tmp_path / "run" / "report.json").read_text(encoding="utf-8"))
    assert report["interrupted"] and not report["success"]
    assert report["provenance"]["seed"] == 0 and report["provenance"]["engine"] == "pyperplan"
    assert report["provenance"]["memory_checksum"]
    assert any(e["kind"] == "command" for e in map(json.loads, (tmp_path / "run" / "events.jsonl").open()))


@pytest.mark.slow
def test_a_crash_mid_run_keeps_the_events_logged_until_then(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    _fail_after(monkeypatch, 120, RuntimeError("a bug of ours"))
    code = main(["run", str(SCENARIO), "--quiet", "--out", str(tmp_path / "run")])
    assert code == EXIT_CRASH and len(capsys.readouterr().err.strip().splitlines()) == 1
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").read_text(encoding="utf-8").splitlines()]
    assert any(e["kind"] == "command" for e in events) and events[-1]["t"] > 1.0, events[-3:]
    assert (tmp_path / "run" / "crash.txt").exists()


# -- wrong arguments to the public API: one-line project errors, checked at the entry ------------------------

def _wrong_calls() -> dict[str, tuple[Callable[[], object], str]]:
    """name -> (the call, the argument its error must name)."""
    import time

    from bt_exec.api import check_scenario
    from core.language import (
        applying_verb,
        make_behaviour,
        parse_behaviour,
        parse_sequence,
        sequence_text,
        split_parts,
        user_first,
    )
    from core.names import canonical_name
    from planning.repair import RepairPlanner

    world = bt_exec.World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "milk", "category": "milk", "on": "table", "position": [0.5, 0.0, 0.8]},
        {"name": "bowl", "category": "bowl", "on": "table", "position": [0.5, 0.2, 0.8]}]})
    scenario = bt_exec.load_scenario(SCENARIO)
    runner, run, triple = bt_exec.ScenarioRunner, bt_exec.run_scenario, [("milk", "grasp", "milk")]
    receive = bt_exec.TaskScheduler().receive
    return {
        "run_scenario(None)": (lambda: run(None), "path_or_model"),  # type: ignore[arg-type]
        "run_scenario(bytes)": (lambda: run(bytes(SCENARIO)), "path_or_model"),  # type: ignore[arg-type]
        "run_scenario(out=123)": (lambda: run(SCENARIO, out=123), "out"),  # type: ignore[arg-type]
        "run_scenario(out=bytes)": (lambda: run(SCENARIO, out=b"/tmp/x"), "out"),  # type: ignore[arg-type]
        "run_scenario(out='')": (lambda: run(SCENARIO, out=""), "out"),
        "run_scenario(memory=str)": (lambda: run(SCENARIO, memory="not a memory"), "memory"),  # type: ignore[arg-type]
        "run_scenario(robot=object)": (lambda: run(SCENARIO, robot=object()), "robot"),  # type: ignore[arg-type]
        "run_scenario(seed=1.5)": (lambda: run(SCENARIO, seed=1.5), "seed"),  # type: ignore[arg-type]
        "check_scenario(None)": (lambda: check_scenario(None), "path_or_model"),  # type: ignore[arg-type]
        "ScenarioRunner(path str)": (lambda: runner(str(SCENARIO)), "scenario"),  # type: ignore[arg-type]
        "ScenarioRunner(seed=-1)": (lambda: runner(scenario, seed=-1), "seed"),
        "ScenarioRunner(memory=object)": (lambda: runner(scenario, memory=object()), "memory"),  # type: ignore[arg-type]
        "ScenarioRunner(robot=object)": (lambda: runner(scenario, robot=object()), "robot"),  # type: ignore[arg-type]
        "ScenarioRunner(source=123)": (lambda: runner(scenario, 123), "source"),  # type: ignore[arg-type]
        "ScenarioRunner(out=123)": (lambda: runner(scenario, out=123), "out"),  # type: ignore[arg-type]
        "ScenarioRunner(video=bytes)": (lambda: runner(scenario, video=b"x.mp4"), "video"),  # type: ignore[arg-type]
        "ScenarioRunner(gui='yes')": (lambda: runner(scenario, gui="yes"), "gui"),  # type: ignore[arg-type]
        "ScenarioRunner(echo=str)": (lambda: runner(scenario, echo="print"), "echo"),  # type: ignore[arg-type]
        "ScenarioRunner(engine=None)": (lambda: runner(scenario, engine=None), "engine"),  # type: ignore[arg-type]
        "World.from_yaml(None)": (lambda: bt_exec.World.from_yaml(None), "path"),  # type: ignore[arg-type]
        "World.from_yaml(123)": (lambda: bt_exec.World.from_yaml(123), "path"),  # type: ignore[arg-type]
        "World.from_yaml(extra_keys=str)": (lambda: bt_exec.World.from_yaml(WORLD, extra_keys="behaviour"),  # type: ignore[arg-type]
                                            "extra_keys"),
        "World.from_yaml(extra_keys=[1])": (lambda: bt_exec.World.from_yaml(WORLD, extra_keys=[1]),  # type: ignore[arg-type]
                                            "extra_keys"),
        "World.from_dict(source=None)": (lambda: bt_exec.World.from_dict([1], None), "source"),  # type: ignore[arg-type]
        "world.get(list)": (lambda: world.get(["milk"]), "name"),  # type: ignore[arg-type]
        "world.hand_distance(foot)": (lambda: world.hand_distance("milk", "foot"), "hand"),  # type: ignore[arg-type]
        "world.with_unreachable(foot)": (lambda: world.with_unreachable("milk", "foot"), "hand"),  # type: ignore[arg-type]
        "world.with_obstruction(foot)": (lambda: world.with_obstruction("milk", "bowl", ("foot",)),  # type: ignore[arg-type]
                                         "hands[0]"),
        "world.with_unreachable(unknown)": (lambda: world.with_unreachable("dragon", "left"), "name"),
        "world.with_obstruction(unknown blocker)": (lambda: world.with_obstruction("dragon", "milk"), "blocker"),
        "world.with_obstruction(unknown target)": (lambda: world.with_obstruction("milk", "dragon"), "target"),
        "canonical_name(3)": (lambda: canonical_name(3), "name"),  # type: ignore[arg-type]
        "Behaviour(1, 2, 3)": (lambda: bt_exec.Behaviour(1, 2, 3), "subject"),  # type: ignore[arg-type]
        "Behaviour(verb=None)": (lambda: bt_exec.Behaviour("milk", None, "milk"), "verb"),  # type: ignore[arg-type]
        "parse_behaviour(None)": (lambda: parse_behaviour(None), "text"),  # type: ignore[arg-type]
        "parse_behaviour(bytes)": (lambda: parse_behaviour(b"milk grasp milk"), "text"),  # type: ignore[arg-type]
        "parse_behaviour(list)": (lambda: parse_behaviour(["milk", "grasp", "milk"]), "text"),  # type: ignore[arg-type]
        "parse_sequence(names=None)": (lambda: parse_sequence("milk grasp milk", None), "names"),  # type: ignore[arg-type]
        "parse_sequence(names=str)": (lambda: parse_sequence("milk grasp milk", "milk"), "names"),
        "parse_sequence(names=[None])": (lambda: parse_sequence("milk grasp milk", [None]), "names"),  # type: ignore[list-item]
        "parse_sequence(text=123)": (lambda: parse_sequence(123, ["milk"]), "text"),  # type: ignore[arg-type]
        "make_behaviour(None, ...)": (lambda: make_behaviour(None, "grasp", None), "subject"),  # type: ignore[arg-type]
        "make_behaviour(verb=3)": (lambda: make_behaviour("milk", 3, "milk"), "verb"),  # type: ignore[arg-type]
        "applying_verb(str)": (lambda: applying_verb("shaker"), "affordances"),  # type: ignore[arg-type]
        "sequence_text(str)": (lambda: sequence_text("milk grasp milk"), "behaviours"),  # type: ignore[arg-type]
        "split_parts(tuples)": (lambda: split_parts(triple), "seq"),  # type: ignore[arg-type]
        "user_first(str)": (lambda: user_first("milk", []), "objects"),
        "RepairPlanner(dump_pddl=123)": (lambda: RepairPlanner(dump_pddl=123), "dump_pddl"),  # type: ignore[arg-type]
        "RepairPlanner(dump_pddl unwritable)": (lambda: RepairPlanner(dump_pddl="/proc/bt-exec-probe"), "dump_pddl"),
        "RepairPlanner(engine=None)": (lambda: RepairPlanner(None), "engine"),  # type: ignore[arg-type]
        "RepairPlanner(domain=str)": (lambda: RepairPlanner(domain="home.pddl"), "domain"),  # type: ignore[arg-type]
        "repair(reason=str)": (lambda: RepairPlanner().repair(world, triple[0], "some reason"),  # type: ignore[arg-type]
                               "reason"),
        "receive(running=str)": (lambda: receive(triple, running="milk grasp milk"), "running"),  # type: ignore[arg-type]
        "receive(source=None)": (lambda: receive(triple, source=None), "source"),  # type: ignore[arg-type]
        "receive(achieved=True)": (lambda: receive(triple, achieved=True), "achieved"),  # type: ignore[arg-type]
        "Settings(quiet_period=-1)": (lambda: bt_exec.Settings(quiet_period=-1), "quiet_period"),
        "Settings(max_repairs=-5)": (lambda: bt_exec.Settings(max_repairs=-5), "max_repairs"),
        "Settings(max_repairs=1.5)": (lambda: bt_exec.Settings(max_repairs=1.5), "max_repairs"),  # type: ignore[arg-type]
        "Settings(repair_timeout=0)": (lambda: bt_exec.Settings(repair_timeout=0), "repair_timeout"),
        "Settings(repair_engine=None)": (lambda: bt_exec.Settings(repair_engine=None),  # type: ignore[arg-type]
                                         "repair_engine"),
        "build_tree(str)": (lambda: bt_exec.build_tree("settings"), "settings"),  # type: ignore[arg-type]
        "EventLog(clock=None)": (lambda: bt_exec.EventLog(clock=None), "clock"),  # type: ignore[arg-type]
        "EventLog(echo=str)": (lambda: bt_exec.EventLog(time.monotonic, echo="x"), "echo"),  # type: ignore[arg-type]
        "EventLog(sink=str)": (lambda: bt_exec.EventLog(time.monotonic, sink="log.jsonl"), "sink"),  # type: ignore[arg-type]
    }


WORLD = ROOT / "scenarios" / "worlds" / "obstruction.yaml"
WRONG_CALLS = _wrong_calls()


@pytest.mark.parametrize("name", list(WRONG_CALLS))
def test_a_wrong_argument_is_a_one_line_project_error_naming_it(name: str) -> None:
    call, argument = WRONG_CALLS[name]
    with pytest.raises(Exception) as err:
        call()
    message = str(err.value)
    assert isinstance(err.value, BtExecError), f"{type(err.value).__name__}: {message}"
    assert "\n" not in message and len(message) <= 400, message
    assert f": {argument}: expected" in message, message


def test_a_wrong_type_is_also_a_type_error_and_a_wrong_value_a_value_error() -> None:
    from core.errors import ArgumentError

    with pytest.raises(ArgumentError) as wrong_type:
        bt_exec.Settings(max_repairs="3")  # type: ignore[arg-type]
    with pytest.raises(InputError) as wrong_value:
        bt_exec.Settings(max_repairs=-1)
    assert isinstance(wrong_type.value, TypeError) and isinstance(wrong_value.value, ValueError)
    assert not isinstance(wrong_value.value, TypeError)


def test_a_huge_text_is_clipped_in_the_message() -> None:
    from core.errors import BehaviourError
    from core.language import parse_behaviour, parse_sequence

    for call in (lambda: parse_behaviour("milk " * 200_000), lambda: parse_sequence("milk " * 200_000, ["milk"])):
        with pytest.raises(BehaviourError) as err:
            call()
        assert len(str(err.value)) < 400 and "\n" not in str(err.value)


def test_paths_are_str_or_pathlike_everywhere(tmp_path: Path) -> None:
    from bt_exec.runner import check_run_arguments
    from planning.repair import RepairPlanner

    class Where:  # an os.PathLike that is no Path
        def __fspath__(self) -> str:
            return str(WORLD)

    assert bt_exec.World.from_yaml(str(WORLD), extra_keys=["behaviour"]) == \
        bt_exec.World.from_yaml(Where(), extra_keys=("behaviour",))  # type: ignore[arg-type]
    assert RepairPlanner(dump_pddl=str(tmp_path / "pddl")).dump_pddl == tmp_path / "pddl"
    assert check_run_arguments("run_scenario", memory=None, robot=None, seed=None) is None
    numpy = pytest.importorskip("numpy")
    assert check_run_arguments("run_scenario", memory=None, robot=None, seed=numpy.int64(3)) == 3


def test_a_behaviour_is_still_a_plain_triple() -> None:
    import pickle

    b = bt_exec.Behaviour("milk", "grasp", "milk")
    assert b == ("milk", "grasp", "milk") and hash(b) == hash(("milk", "grasp", "milk"))
    assert pickle.loads(pickle.dumps(b)) == b and type(pickle.loads(pickle.dumps(b))) is bt_exec.Behaviour
    assert repr(b) == "Behaviour(subject='milk', verb='grasp', object='milk')" and b.names == ("milk",)


@pytest.mark.parametrize("path", [None, 123, bytes(SCENARIO), {"name": "a dict"}], ids=type)
def test_load_scenario_checks_its_path(path: object) -> None:
    with pytest.raises(BtExecError, match=r"^load_scenario: path: expected a path \(str or os.PathLike\), got \w+$"):
        bt_exec.load_scenario(path)  # type: ignore[arg-type]


@pytest.mark.parametrize("edit, words", [
    (lambda d: d.update(time_limit=True), ("mem.yaml", "time_limit", "a number")),
    (lambda d: d.pop("world"), ("mem.yaml", "world", "missing")),
    (lambda d: d["world"]["objects"][0].update(name="grasp"), ("mem.yaml", "verb")),
])
def test_a_scenario_mapping_in_memory_gets_one_line_errors(edit: Any, words: tuple[str, ...]) -> None:
    """`Scenario.model_validate` is pydantic's (multi-line); `scenario_from_dict` is the entry point."""
    from core.yamlio import parse_yaml

    data = parse_yaml(SCENARIO.read_text(encoding="utf-8"))
    assert bt_exec.scenario_from_dict(data, "mem.yaml", SCENARIO.parent).name == data["name"]
    edit(data)
    with pytest.raises(bt_exec.ScenarioError) as err:
        bt_exec.scenario_from_dict(data, "mem.yaml", SCENARIO.parent)
    assert "\n" not in str(err.value)
    for w in words:
        assert w in str(err.value), (w, str(err.value))

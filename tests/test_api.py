"""The Python API: `bt_exec.run_scenario` runs a scenario with no
process-wide side effects (two runs in one process log what two processes
log), bad arguments are project errors, and a crash inside the project is
exit code 3 with the traceback in the run folder."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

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

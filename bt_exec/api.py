"""The Python API: one call runs a scenario and returns its report.

`run_scenario` composes the pieces the package exports (the scenario
model, the runner, the backends) and changes nothing process-wide: no
thread counts, no log levels, no stderr redirection, a blackboard
namespace of its own.  Two runs one after another in one process give the
same event logs as two processes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from bt_exec.backends import make_robot
from bt_exec.runner import Report, ScenarioRunner, check_faults, check_run_arguments
from bt_exec.scenario import Scenario, load_scenario
from core.errors import ArgumentError, InputError, expect_path
from core.paths import writable_folder
from core.ports import MemoryPort, SimulationPort
from planning.engines import available_engines


@dataclass(frozen=True)
class ScenarioCheck:
    scenario: Scenario
    #: Objects no hand can take from where the robot stands (warnings: a
    #: scenario may mean it, as scenarios/unreachable.yaml does).
    out_of_reach: list[str]


def check_scenario(path_or_model: str | Path | Scenario) -> ScenarioCheck:
    """What `bt-exec validate` checks: the file against the format, then the
    layout in the robot's own scene (objects overlapping, off their table,
    inside a table), the timeline's faults against it (spots off the table), and which objects the arms cannot reach.  Raises an
    `InputError`; `backends.BackendError` when no robot backend can be
    imported (the layout is then unchecked)."""
    scenario, source = _scenario(path_or_model, "check_scenario")
    robot = make_robot(scenario.world, source, seed=scenario.seed)
    try:
        check_faults(scenario, robot, source)
        return ScenarioCheck(scenario, robot.out_of_reach())
    finally:
        robot.close()


def _scenario(path_or_model: object, where: str) -> tuple[Scenario, str]:
    if isinstance(path_or_model, Scenario):
        return path_or_model, f"<scenario {path_or_model.name}>"
    if isinstance(path_or_model, str | os.PathLike) and isinstance(os.fspath(path_or_model), str):
        return load_scenario(expect_path(path_or_model, where, "path_or_model")), str(path_or_model)
    raise ArgumentError(where, "path_or_model", "expected a scenario file path (str or os.PathLike) or a "
                                                f"bt_exec.Scenario, got {type(path_or_model).__name__}")


def run_scenario(path_or_model: str | Path | Scenario, *, seed: int | None = None, engine: str = "pyperplan",
                 out: str | Path | None = None, memory: MemoryPort | None = None,
                 robot: SimulationPort | None = None) -> Report:
    """Run a scenario file (or a `Scenario`) headless to its end.

    `seed` overrides the scenario's; `engine` is the repair planner
    (`planning.engines.available_engines()`); `out` is a folder for
    events.jsonl, report.json and tree.dot; `memory` and `robot` replace the
    shipped episodic memory and the PyBullet robot (anything implementing
    `core.ports.MemoryPort` / `SimulationPort`).  Paths are str or
    `os.PathLike`.  Bad input raises an `InputError` naming the argument and
    what was expected (an `ArgumentError`, also a `TypeError`, for a wrong
    type), all checked before the scenario runs.
    """
    seed = check_run_arguments("run_scenario", memory=memory, robot=robot, seed=seed)
    if engine not in available_engines():
        raise InputError("run_scenario", "engine", f"expected one of {', '.join(available_engines())}, got {engine!r}")
    out = None if out is None else expect_path(out, "run_scenario", "out")
    scenario, source = _scenario(path_or_model, "run_scenario")
    folder = writable_folder(out, "out") if out is not None else None  # before the run, not after it
    runner = ScenarioRunner(scenario, source, memory=memory, robot=robot, seed=seed, engine=engine, out=folder)
    try:
        return runner.run()
    finally:
        runner.close()

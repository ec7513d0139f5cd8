"""The Python API: one call runs a scenario and returns its report.

`run_scenario` composes the pieces the package exports (the scenario
model, the runner, the backends) and changes nothing process-wide: no
thread counts, no log levels, no stderr redirection, a blackboard
namespace of its own.  Two runs one after another in one process give the
same event logs as two processes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from bt_exec.backends import make_robot
from bt_exec.runner import Report, ScenarioRunner, check_faults
from bt_exec.scenario import Scenario, load_scenario
from core.cli_types import MAX_SEED
from core.errors import InputError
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
    inside a table), the timeline's faults against it (spots off the table
    or taken), and which objects the arms cannot reach.  Raises an
    `InputError`; `backends.BackendError` when no robot backend can be
    imported (the layout is then unchecked)."""
    scenario, source = _scenario(path_or_model)
    robot = make_robot(scenario.world, source, seed=scenario.seed)
    try:
        check_faults(scenario, robot, source)
        return ScenarioCheck(scenario, robot.out_of_reach())
    finally:
        robot.close()


def _scenario(path_or_model: object) -> tuple[Scenario, str]:
    if isinstance(path_or_model, Scenario):
        return path_or_model, f"<scenario {path_or_model.name}>"
    if isinstance(path_or_model, str | Path):
        return load_scenario(path_or_model), str(path_or_model)
    raise InputError("run_scenario", "path_or_model",
                     f"expected a scenario file path or a bt_exec.Scenario, got {type(path_or_model).__name__}")


def run_scenario(path_or_model: str | Path | Scenario, *, seed: int | None = None, engine: str = "pyperplan",
                 out: str | Path | None = None, memory: MemoryPort | None = None,
                 robot: SimulationPort | None = None) -> Report:
    """Run a scenario file (or a `Scenario`) headless to its end.

    `seed` overrides the scenario's; `engine` is the repair planner
    (`planning.engines.available_engines()`); `out` is a folder for
    events.jsonl, report.json and tree.dot; `memory` and `robot` replace the
    shipped episodic memory and the PyBullet robot (anything implementing
    `core.ports.MemoryPort` / `SimulationPort`).  Bad input raises an
    `InputError` naming what was expected.
    """
    scenario, source = _scenario(path_or_model)
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED):
        raise InputError("run_scenario", "seed", f"expected an integer from 0 to {MAX_SEED}, got {seed!r}")
    if engine not in available_engines():
        raise InputError("run_scenario", "engine", f"expected one of {', '.join(available_engines())}, got {engine!r}")
    folder = writable_folder(out, "out") if out is not None else None  # before the run, not after it
    runner = ScenarioRunner(scenario, source, memory=memory, robot=robot, seed=seed, engine=engine, out=folder)
    try:
        return runner.run()
    finally:
        runner.close()

"""What the tree's behaviours need, handed to them in `setup(context=...)`:
the ports (robot, memory, internal simulator, repair planner), the
scheduler, the worker, the event log and the run's blackboard namespace."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from bt_exec import keys
from bt_exec.eventlog import EventLog
from bt_exec.scheduler import TaskScheduler
from core.errors import expect_int, expect_real, expect_type
from core.jobs import SimTimeExecutor
from core.language import Behaviour
from core.ports import MemoryPort, RepairPort, RobotPort, SimulatorPort


@dataclass
class Settings:
    #: Sim seconds the user must be still before the robot infers their intention.
    quiet_period: float = 2.0
    repair_engine: str = "pyperplan"
    repair_timeout: float = 2.0
    #: Repairs of one behaviour before the robot gives up on it.
    max_repairs: int = 3

    def __post_init__(self) -> None:
        """Checked once here: a negative quiet period or repair count would
        make a tree that runs but never behaves as asked."""
        expect_real(self.quiet_period, "Settings", "quiet_period", low=0, high=3600)
        expect_type(self.repair_engine, str, "Settings", "repair_engine", "a planning engine's name (str)")
        expect_real(self.repair_timeout, "Settings", "repair_timeout", low=0, high=3600, above=True)
        expect_int(self.max_repairs, "Settings", "max_repairs", low=0, high=1000)


@dataclass
class ExecutiveContext:
    robot: RobotPort
    memory: MemoryPort
    scheduler: TaskScheduler
    simulator: SimulatorPort
    repairer: RepairPort
    worker: SimTimeExecutor
    log: EventLog
    settings: Settings = field(default_factory=Settings)
    #: The table the robot started at (its initial state).
    home: str = ""
    #: The run's blackboard namespace: two runs in one process never share keys.
    namespace: str = keys.NAMESPACE
    executed: list[str] = field(default_factory=list)
    on_boundary: list[Callable[[Behaviour], None]] = field(default_factory=list)

"""What the tree's behaviours need, handed to them in `setup(context=...)`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from bt_exec.eventlog import EventLog
from bt_exec.internal_sim import InternalSimulator
from bt_exec.jobs import Worker
from bt_exec.planning.repair import RepairPlanner
from bt_exec.scheduler import TaskScheduler

if TYPE_CHECKING:
    from memory.episodic import EpisodicMemory
    from robot.controller import RobotController


@dataclass
class Settings:
    #: Sim seconds the user must be still before the robot infers their intention.
    quiet_period: float = 2.0
    repair_engine: str = "pyperplan"
    repair_timeout: float = 2.0


@dataclass
class ExecutiveContext:
    robot: RobotController
    memory: EpisodicMemory
    scheduler: TaskScheduler
    simulator: InternalSimulator
    repairer: RepairPlanner
    worker: Worker
    log: EventLog
    settings: Settings = field(default_factory=Settings)
    #: The table the robot started at (its initial state).
    home: str = ""
    executed: list[str] = field(default_factory=list)
    on_boundary: list[object] = field(default_factory=list)

"""bt-exec: an adaptive task executive for home-service robots.

    import bt_exec
    report = bt_exec.run_scenario("scenarios/experiment1.yaml", seed=0)

The pieces `run_scenario` composes are exported here too; the robot and
the memory behind them load only when a run needs them (`bt_exec.backends`).
"""

from bt_exec.api import run_scenario
from bt_exec.eventlog import EventLog
from bt_exec.runner import Report, ScenarioRunner
from bt_exec.scenario import Scenario, ScenarioError, load_scenario, scenario_from_dict
from bt_exec.scheduler import TaskScheduler
from bt_exec.tree.build import build_tree
from bt_exec.tree.context import ExecutiveContext, Settings
from core.errors import BtExecError, InputError
from core.language import Behaviour
from core.ports import MemoryPort, RepairPort, RobotPort, SimulationPort, SimulatorPort
from core.world import World

__version__ = "0.1.0"

__all__ = [
    "Behaviour",
    "BtExecError",
    "EventLog",
    "ExecutiveContext",
    "InputError",
    "MemoryPort",
    "RepairPort",
    "Report",
    "RobotPort",
    "Scenario",
    "ScenarioError",
    "ScenarioRunner",
    "Settings",
    "SimulationPort",
    "SimulatorPort",
    "TaskScheduler",
    "World",
    "build_tree",
    "load_scenario",
    "run_scenario",
    "scenario_from_dict",
]

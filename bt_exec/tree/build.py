"""The executive's tree (paper Fig. 1 and Sec. IV-D):

    Adaptive executive (sequence)
    ├── Perceive                 world, user behaviours, hand in view
    ├── Commands                 command -> memory (worker) -> scheduler
    ├── Gaze
    └── Turn-taking (selector)
        ├── User's turn (sequence)
        │   ├── User's turn?     acting, or behaviours not yet understood
        │   ├── Watch user       the arms stopped, gaze on the user's object
        │   └── Infer intention  memory, user-behaviour mode (worker)
        └── Robot's turn (selector)
            ├── Go home          after "no executable behaviour"
            ├── Next behaviour (sequence with memory)
            │   ├── Has next?
            │   ├── Internal simulation   symbolic + geometric check (worker)
            │   └── Execute               OMPL planning in the robot's worker
            ├── Recovery (selector)
            │   ├── At most 3 repairs   per failed behaviour (RepairLimit)
            │   │   └── Repair          FF-style planner (worker)
            │   └── Give up             "no executable behaviour"
            ├── Finish task      nothing left but something in hand: set it down
            └── Idle
"""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

import py_trees
from py_trees.composites import Selector, Sequence

from bt_exec.tree.command import CommandIntake
from bt_exec.tree.context import Settings
from bt_exec.tree.gaze import FinishTask, Gaze, Idle
from bt_exec.tree.go_home import GoHome
from bt_exec.tree.perceive import Perceive
from bt_exec.tree.repairing import GiveUp, Repair, RepairLimit
from bt_exec.tree.robot_turn import CheckNext, Execute, HasNext
from bt_exec.tree.turn_taking import InferIntent, UsersTurn, WatchUser
from core.errors import expect_type


def build_tree(settings: Settings | None = None) -> Sequence:
    """The executive's tree; `settings.max_repairs` bounds the repairs of one behaviour."""
    if settings is not None:
        expect_type(settings, Settings, "build_tree", "settings", "a bt_exec.Settings or None")
    limit = (settings or Settings()).max_repairs
    recovery = Selector("Recovery", memory=False,
                        children=[RepairLimit(f"At most {limit} repairs", Repair("Repair"), limit), GiveUp("Give up")])
    users_turn = Sequence("User's turn", memory=False,
                          children=[UsersTurn("User's turn?"), WatchUser("Watch user"), InferIntent("Infer intention")])
    next_behaviour = Sequence("Next behaviour", memory=True,
                              children=[HasNext("Has next?"), CheckNext("Internal simulation"), Execute("Execute")])
    robots_turn = Selector("Robot's turn", memory=False,
                           children=[GoHome("Go home"), next_behaviour, recovery, FinishTask("Finish task"),
                                     Idle("Idle")])
    turn = Selector("Turn-taking", memory=False, children=[users_turn, robots_turn])
    return Sequence("Adaptive executive", memory=False,
                    children=[Perceive("Perceive"), CommandIntake("Commands"), Gaze("Gaze"), turn])


B = TypeVar("B", bound=py_trees.behaviour.Behaviour)


def find(root: py_trees.behaviour.Behaviour, kind: type[B]) -> B:
    return next(b for b in root.iterate() if isinstance(b, kind))


def write_dot(root: py_trees.behaviour.Behaviour, path: Path) -> list[Path]:
    """The tree as Graphviz dot, plus SVG and PNG when Graphviz is installed."""
    import shutil
    import subprocess

    path.parent.mkdir(parents=True, exist_ok=True)
    graph = py_trees.display.dot_tree(root)
    path.write_text(graph.to_string(), encoding="utf-8")
    out = [path]
    if shutil.which("dot"):
        for fmt in ("svg", "png"):
            target = path.with_suffix(f".{fmt}")
            subprocess.run(["dot", f"-T{fmt}", str(path), "-o", str(target)], check=False)
            if target.exists():
                out.append(target)
    return out

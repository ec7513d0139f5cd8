"""The concrete robot and memory a run gets when the caller passes none,
behind a lazy registry (as unified-planning's engines are): the executive
names them by a dotted path and imports the module only when a run needs
it, so the executive (and `import bt_exec.tree`) works without PyBullet,
OMPL or torch, and another robot or memory is one entry here.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from core.errors import BtExecError
from core.ports import MemoryPort, SimulationPort, SpeechPort
from core.world import World

_log = logging.getLogger(__name__)

#: name -> "module:attribute" of a SimulationPort factory `(world, source, *, seed)`.
ROBOTS: dict[str, str] = {"pybullet": "robot.controller:RobotController"}
#: name -> "module:attribute" of a class with `load(checkpoint=None)` giving a MemoryPort.
MEMORIES: dict[str, str] = {"episodic": "memory.episodic:EpisodicMemory"}
#: name -> "module:attribute" of a SpeechPort factory `(vocabulary)`, loaded when it returns.
RECOGNIZERS: dict[str, str] = {"pocketsphinx": "memory.speech:load_recognizer"}


class BackendError(BtExecError):
    """A robot or memory backend that is not registered or cannot be imported."""


def _resolve(table: dict[str, str], name: str, what: str) -> Any:
    if name not in table:
        raise BackendError(f"no {what} backend '{name}'; expected one of {', '.join(sorted(table))}")
    module, _, attribute = table[name].partition(":")
    _log.debug("%s backend %s: %s", what, name, table[name])
    try:
        return getattr(importlib.import_module(module), attribute)
    except ImportError as exc:
        raise BackendError(f"the {what} backend '{name}' cannot be imported ({exc})") from None


def make_robot(world: World, source: str, *, seed: int, name: str = "pybullet", gui: bool = False) -> SimulationPort:
    """`gui`: the robot shows its live scene in a window (a factory without a GUI is asked only when it is set)."""
    options = {"gui": True} if gui else {}
    robot: SimulationPort = _resolve(ROBOTS, name, "robot")(world, source, seed=seed, **options)
    return robot


def load_memory(checkpoint: Path | None = None, *, name: str = "episodic") -> MemoryPort:
    memory: MemoryPort = _resolve(MEMORIES, name, "memory").load(checkpoint)
    return memory


def make_recognizer(vocabulary: Iterable[str] = (), *, name: str = "pocketsphinx") -> SpeechPort:
    """A recognizer biased to `vocabulary` (the memory's words)."""
    recognizer: SpeechPort = _resolve(RECOGNIZERS, name, "speech")(vocabulary)
    return recognizer

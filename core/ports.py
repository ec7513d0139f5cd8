"""The ports between the executive and the world: what the tree needs of
the robot, the memory, the internal simulator and the repair planner, as
`typing.Protocol`s, and the results that cross them.

The PyBullet robot (`robot.controller.RobotController`), the episodic
memory (`memory.EpisodicMemory`), `planning.InternalSimulator` and
`planning.RepairPlanner` implement them; the tree imports only this module,
so it runs (and is tested tick by tick) against small fakes without
PyBullet, OMPL or torch, and another robot can be plugged in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from core.actions import GroundAction
from core.faults import Fault
from core.jobs import Foreground
from core.language import Behaviour
from core.reasons import Reason
from core.world import Hand, World


class ExecStatus(StrEnum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


@dataclass(frozen=True)
class Verdict:
    behaviour: Behaviour
    executable: bool
    action: GroundAction | None = None
    reason: Reason | None = None
    #: What the geometric check chose beyond the hand ("the base 0.12 m toward the table first"), if anything.
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "behaviour": list(self.behaviour),
            "executable": self.executable,
            "action": str(self.action) if self.action else None,
            "hand": self.action.hand if self.action else None,
            "reason": self.reason.to_dict() if self.reason else None,
            "detail": self.detail,
        }


class RepairStatus(StrEnum):
    REPAIRED = "repaired"
    NOT_NEEDED = "not needed"
    FAILED = "failed"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class RepairResult:
    status: RepairStatus
    behaviour: Behaviour
    plan: tuple[Behaviour, ...] | None
    engine: str
    time_s: float
    valid: bool | None = None
    reason: str = ""
    strategy: str = ""
    pddl_plan: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return self.status in (RepairStatus.REPAIRED, RepairStatus.NOT_NEEDED)

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": str(self.status),
            "behaviour": list(self.behaviour),
            "repair": None if self.plan is None else [list(b) for b in self.plan],
            "engine": self.engine,
            "time_s": round(self.time_s, 6),
            "valid": self.valid,
            "reason": self.reason,
            "strategy": self.strategy,
            "pddl_plan": list(self.pddl_plan),
        }


# -- the ports ------------------------------------------------------------------
class GeometricCheck(Protocol):
    """Whether the arm can do a symbolically executable action; None when it
    can, else the reason (`obstructed` with the blocking object, `no path`,
    `unreachable`, ...).  Must not change `world` or the simulation."""

    def check(self, world: World, action: GroundAction) -> Reason | None: ...


@runtime_checkable
class ExplainsChoice(Protocol):
    """A geometric check that can say what it chose for an action it passed
    (a base pose, say), for the verdict and the event log."""

    def chosen(self, action: GroundAction) -> str: ...


@runtime_checkable
class ChecksFollowUp(Protocol):
    """A geometric check that can check an action as it would be after
    another: what a hand does with an object right after grasping it."""

    def check_then(self, world: World, first: GroundAction, then: GroundAction, *,
                   move_base: bool = True) -> Reason | None:
        """`move_base`: other base poses may be tried for `then`."""


@runtime_checkable
class ChecksEachHand(Protocol):
    """A geometric check whose verdict on one hand may defer to the other
    (the other hand can do it from here: no base move is tried), and that
    can check a hand on its own, with every alternative of its own."""

    def check_alone(self, world: World, action: GroundAction) -> Reason | None: ...


@runtime_checkable
class ExpectsWhatComes(Protocol):
    """A geometric check told which objects the rest of the robot's sequence
    names: where an object set aside must block some object's approach, it
    may block only one the robot no longer goes to."""

    def expect(self, names: tuple[str, ...]) -> None:
        """`names`: in the order the sequence names them, each once."""


class SymbolicOnly:
    """The geometric check before the robot exists: defers to the symbolic result."""

    def check(self, world: World, action: GroundAction) -> Reason | None:
        return None


@runtime_checkable
class Execution(Protocol):
    """One ground action being executed; `update()` is called once per
    control step and never blocks."""

    action: GroundAction
    status: ExecStatus
    #: Why it failed (None while running or after success).
    reason: Reason | None

    @property
    def waiting_for_planner(self) -> bool: ...

    def update(self) -> ExecStatus: ...

    def cancel(self) -> None:
        """Stop where it is; the status becomes FAILURE ("cancelled")."""


@runtime_checkable
class RobotPort(Protocol):
    """What the executive's tree needs of a robot."""

    @property
    def time(self) -> float:
        """Sim (or wall) seconds since the start."""

    def world(self) -> World:
        """The perceived world state."""

    def user_hand_in_view(self) -> bool:
        """The turn-taking trigger: the user's hand is in the workspace and in view."""

    def user_holding(self) -> str | None:
        """The object the user's hand holds now, as the recognizer sees it."""

    def start(self, action: GroundAction) -> Execution:
        """Begin executing `action`; the execution advances in `update()`."""

    def hold_still(self) -> None:
        """Both arms stop where they are."""

    def look_at_object(self, name: str | None) -> Any:
        """Gaze at an object, `left hand` / `right hand`, `user`, or ahead (None)."""

    def request_look(self, around: bool = False) -> None:
        """Refresh perception at the end of this control step (`around`: look
        over every table, as after a failure nothing explains)."""

    def holding(self) -> dict[Hand, str]:
        """What each hand holds."""

    def base_table(self) -> str:
        """The table the base stands at."""


@runtime_checkable
class SimulationPort(RobotPort, Protocol):
    """A robot in a simulated world with a simulated user: what the scenario
    runner needs beyond the tree's port (stepping, disturbances, the truth)."""

    @property
    def feasibility(self) -> GeometricCheck:
        """The robot's geometric check, for the internal simulator."""

    def step(self) -> list[Behaviour]:
        """Advance the user, physics and perception one control step; the
        user behaviours recognised in it."""

    def settle(self) -> None:
        """Wait for background work due by now (motion plans), between ticks."""

    @property
    def foreground(self) -> Foreground:
        """What the runner holds around each tick: the robot's background
        work gives way to it."""

    @property
    def user_busy(self) -> bool: ...

    def user_perform(self, behaviours: Sequence[Behaviour]) -> None:
        """The simulated user starts doing `behaviours`."""

    def recognised(self) -> list[Behaviour]:
        """Every user behaviour recognised so far."""

    def check_fault(self, fault: Fault) -> str | None:
        """What is wrong with `fault` in the world as built (a spot off its
        table or taken, a target that cannot hold it), or None."""

    def disturb(self, fault: Fault) -> str:
        """Apply `fault` now; what happened, in words (a drop from an empty
        hand, say, does nothing and says so)."""

    def out_of_reach(self) -> list[str]:
        """Objects on the robot's table that no hand can take from where the
        base stands, in words with their position and the reachable region."""

    def lost(self) -> dict[str, list[str]]:
        """The nothing-lost checks: `{"held": [...], "on floor": [...],
        "off a surface": [...], "tipped over": [...]}` of the objects that
        fail them now (and "put on the floor by the scenario", not a failure)."""

    def truth(self) -> World:
        """The world as it really is (not as perceived): expectations read it."""

    def things_on_floor(self) -> list[str]: ...

    def time_spent(self) -> dict[str, float]:
        """Wall seconds per part (motion planning, physics, perception)."""

    def save_png(self, path: Path, size: tuple[int, int]) -> None: ...

    def frame(self, size: tuple[int, int]) -> bytes:
        """The overview camera as raw RGB bytes, row by row (`size` is width, height)."""

    def close(self) -> None: ...


@runtime_checkable
class MemoryPort(Protocol):
    """The episodic memory, as the contract's Python interface gives it."""

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]: ...

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]: ...


@runtime_checkable
class BatchMemoryPort(MemoryPort, Protocol):
    """A memory that also reads many commands at once (the contract's
    `from_commands`), faster than one at a time."""

    def from_commands(self, pairs: Sequence[tuple[str, Sequence[str]]]) -> list[list[Behaviour]]: ...


class Reader(Protocol):
    """What the memory makes of each of several transcripts on the table at
    hand (a plan each, in order; empty for one it cannot read): a
    recognizer given one keeps the hypothesis that names the most of
    `objects` and whose plan the most of its hypotheses agree on
    (`core.hearing.agreed`)."""

    @property
    def objects(self) -> Sequence[str]:
        """The objects in view, the table the transcripts are read on."""

    def __call__(self, transcripts: Sequence[str]) -> Sequence[Sequence[Behaviour]]: ...


@runtime_checkable
class SpeechPort(Protocol):
    """A speech recognizer: the words of a spoken command in a WAV file."""

    def transcribe(self, audio: Path, reader: Reader | None = None) -> str: ...


@runtime_checkable
class SimulatorPort(Protocol):
    """The internal simulator: can `behaviour` run next in `world`?"""

    def check(self, world: World, behaviour: Behaviour | tuple[str, str, str],
              prefer: Hand | None = None, then: Behaviour | None = None,
              coming: Sequence[str] | None = None) -> Verdict:
        """`then`: the behaviour after it in its part (a grasp is checked
        together with what the hand does next with the object); `coming`:
        the objects the rest of the sequence names, in its order."""


@runtime_checkable
class RepairPort(Protocol):
    """The repair planner: a local plan that makes `behaviour` executable."""

    def repair(self, world: World, behaviour: Behaviour | tuple[str, str, str],
               reason: Reason | None = None) -> RepairResult: ...

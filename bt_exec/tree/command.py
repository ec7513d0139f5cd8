"""Spoken commands (a text stand-in for speech-to-text): sent to the
memory's command mode in the worker; the plan goes to the scheduler.
Never blocks and never fails, so the tree keeps ticking.

What the robot could not see when it was asked (a toy behind a cereal
box) may come into view as it works: the last command is then asked again
with every object now known, and the scheduler takes what is new (the
parts already done or queued are dropped by its merge rules, so nothing is
undone or done twice)."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.tree.job import JobBehaviour, Request
from core.errors import BtExecError
from core.language import Behaviour
from core.progress import part_achieved


class CommandIntake(JobBehaviour[list[Behaviour]]):
    KIND = "memory"
    WHILE_WAITING = Status.SUCCESS
    READS = (keys.WORLD, keys.EXECUTING)
    WRITES = (keys.PENDING_COMMANDS,)

    def __init__(self, name: str = "Commands") -> None:
        super().__init__(name)
        self._command = ""
        self._looked = False
        #: The last command and every object it was asked with: an object
        #: seen since asks it again (once per newly seen object).
        self._asked: tuple[str, set[str]] | None = None
        self._again = False

    def on_tick(self) -> Request | Status:
        pending = list(self.bb.get(keys.PENDING_COMMANDS))
        if not pending:
            return self._ask_again()
        if not self._looked:  # a command first makes the robot look over the tables (things may have moved)
            self._looked = True
            self.ctx.robot.request_look(around=True)
            self.feedback_message = "looking before asking the memory"
            return Status.SUCCESS
        self._looked = False
        self._command = pending.pop(0)
        self.bb.set(keys.PENDING_COMMANDS, pending)
        objects = list(self.bb.get(keys.WORLD).names)
        self._asked, self._again = (self._command, set(objects)), False
        self.ctx.log.add("command", f'"{self._command}" with {len(objects)} objects in view',
                         command=self._command, objects=objects)
        return self.ctx.memory.from_command, (self._command, objects)

    def _ask_again(self) -> Request | Status:
        """The last command again when objects it was not asked with are
        now in view (not after a stop: a new command restarts the robot)."""
        self.feedback_message = "no command"
        if self._asked is None or self.ctx.scheduler.stopped:
            return Status.SUCCESS
        command, asked = self._asked
        objects = list(self.bb.get(keys.WORLD).names)
        new = [n for n in objects if n not in asked]
        if not new:
            return Status.SUCCESS
        asked.update(new)
        self._command, self._again = command, True
        self.ctx.log.add("command", f'"{command}" asked again with {len(objects)} objects in view: '
                         f"{', '.join(new)} came into view", command=command, objects=objects, again=True)
        return self.ctx.memory.from_command, (command, objects)

    def on_wait_for_result(self) -> str:
        return f'asking the memory: "{self._command}"'

    def on_success(self, result: list[Behaviour]) -> Status:
        again = " (asked again)" if self._again else ""
        self.ctx.log.add("sequence", f'"{self._command}"{again}: ' + (", ".join(map(str, result)) or "empty plan"),
                         source="command", behaviours=[list(b) for b in result])
        if result:
            world = self.bb.get(keys.WORLD)
            self.ctx.scheduler.receive(result, source="command", running=self.bb.get(keys.EXECUTING),
                                       achieved=lambda part: part_achieved(world, part))
        return Status.SUCCESS

    def on_aborted(self, error: Exception) -> Status:
        # a command the memory cannot read is an empty plan, not a stop
        if not isinstance(error, BtExecError):
            super().on_aborted(error)
        else:
            self.ctx.log.add("sequence", f'"{self._command}": {error}')
        return self.on_success([])

"""Spoken commands (a text stand-in for speech-to-text): sent to the
memory's command mode in the worker; the plan goes to the scheduler.
Never blocks and never fails, so the tree keeps ticking."""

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

    def on_tick(self) -> Request | Status:
        pending = list(self.bb.get(keys.PENDING_COMMANDS))
        if not pending:
            self.feedback_message = "no command"
            return Status.SUCCESS
        if not self._looked:  # a command first makes the robot look over the tables (things may have moved)
            self._looked = True
            self.ctx.robot.request_look(around=True)
            self.feedback_message = "looking before asking the memory"
            return Status.SUCCESS
        self._looked = False
        self._command = pending.pop(0)
        self.bb.set(keys.PENDING_COMMANDS, pending)
        objects = list(self.bb.get(keys.WORLD).names)
        self.ctx.log.add("command", f'"{self._command}" with {len(objects)} objects in view',
                         command=self._command, objects=objects)
        return self.ctx.memory.from_command, (self._command, objects)

    def on_wait_for_result(self) -> str:
        return f'asking the memory: "{self._command}"'

    def on_success(self, result: list[Behaviour]) -> Status:
        self.ctx.log.add("sequence", f'"{self._command}": ' + (", ".join(map(str, result)) or "empty plan"),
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

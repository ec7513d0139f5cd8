"""Spoken commands (a text stand-in for speech-to-text): sent to the
memory's command mode in the worker; the plan goes to the scheduler.
Never blocks and never fails, so the tree keeps ticking."""

from __future__ import annotations

from py_trees.common import Status

from bt_exec import keys
from bt_exec.jobs import Job
from bt_exec.tree.base import ExecutiveBehaviour
from memory.errors import EpisodicMemoryError
from memory.language import Behaviour


class CommandIntake(ExecutiveBehaviour):
    READS = (keys.WORLD,)
    WRITES = (keys.PENDING_COMMANDS,)

    def __init__(self, name: str = "Commands") -> None:
        super().__init__(name)
        self._job: Job[list[Behaviour]] | None = None
        self._command = ""

    @property
    def busy(self) -> bool:
        return self._job is not None

    def update(self) -> Status:
        if self._job is None:
            pending = list(self.bb.get(keys.PENDING_COMMANDS))
            if pending:
                self._command = pending.pop(0)
                self.bb.set(keys.PENDING_COMMANDS, pending)
                objects = list(self.bb.get(keys.WORLD).names)
                self.ctx.log.add("command", f'"{self._command}" with {len(objects)} objects in view',
                                 command=self._command, objects=objects)
                self._job = self.ctx.worker.submit("memory", self.ctx.memory.from_command, self._command, objects)
            self.feedback_message = "no command" if self._job is None else f'asking the memory: "{self._command}"'
            return Status.SUCCESS
        if self._job.done():
            try:
                plan = self._job.result()
            except EpisodicMemoryError as exc:
                self.ctx.log.add("sequence", f'"{self._command}": {exc}')
                plan = []
            self._job = None
            self.ctx.log.add("sequence", f'"{self._command}": ' + (", ".join(map(str, plan)) or "empty plan"),
                             source="command", behaviours=[list(b) for b in plan])
            if plan:
                self.ctx.scheduler.receive(plan, source="command")
        return Status.SUCCESS

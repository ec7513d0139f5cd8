"""The base of the executive's behaviours: blackboard access declared per
class, resources wired in `setup(context=...)`."""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees
from py_trees.common import Access

from bt_exec import keys
from bt_exec.context import ExecutiveContext


class ExecutiveBehaviour(py_trees.behaviour.Behaviour):
    READS: ClassVar[tuple[str, ...]] = ()
    WRITES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name, namespace=keys.NAMESPACE)
        for key in self.READS:
            self.bb.register_key(key=key, access=Access.READ)
        for key in self.WRITES:
            self.bb.register_key(key=key, access=Access.WRITE)
        self._ctx: ExecutiveContext | None = None

    def setup(self, **kwargs: Any) -> None:
        context = kwargs.get("context")
        if not isinstance(context, ExecutiveContext):
            raise TypeError(f"{self.name}: setup needs context=ExecutiveContext")
        self._ctx = context

    @property
    def ctx(self) -> ExecutiveContext:
        if self._ctx is None:
            raise RuntimeError(f"{self.name}: setup(context=...) was not called")
        return self._ctx


def initialise_blackboard() -> None:
    """Every key with its starting value (the runner calls it once)."""
    client = py_trees.blackboard.Client(name="executive", namespace=keys.NAMESPACE)
    for key in keys.ALL:
        client.register_key(key=key, access=Access.WRITE)
    defaults: dict[str, Any] = {
        keys.WORLD: None, keys.USER_ACTIVE: False, keys.USER_HAND_IN_VIEW: False, keys.USER_BEHAVIOURS: [],
        keys.USER_OBJECT: None, keys.LAST_USER_ACTIVITY: -1e9, keys.PENDING_COMMANDS: [], keys.VERDICT: None,
        keys.REPAIR_PENDING: None, keys.EXECUTING: None, keys.GAZE_TARGET: None, keys.WENT_HOME: False,
    }
    for key, value in defaults.items():
        client.set(key, value)

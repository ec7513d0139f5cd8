"""The base of the executive's behaviours: blackboard access declared per
class, resources wired in `setup(context=...)`, and the run's blackboard
with every key at its starting value."""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees
from py_trees.common import Access

from bt_exec import keys
from bt_exec.tree.context import ExecutiveContext


class ExecutiveBehaviour(py_trees.behaviour.Behaviour):
    READS: ClassVar[tuple[str, ...]] = ()
    WRITES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._ctx: ExecutiveContext | None = None
        self._bb: py_trees.blackboard.Client | None = None

    def setup(self, **kwargs: Any) -> None:
        """Takes `context=ExecutiveContext`; the blackboard client lives in
        the context's namespace (one per run)."""
        context = kwargs.get("context")
        if not isinstance(context, ExecutiveContext):
            raise TypeError(f"{self.name}: setup needs context=ExecutiveContext")
        self._ctx = context
        self._bb = self.attach_blackboard_client(name=self.name, namespace=context.namespace)
        for key in self.READS:
            self._bb.register_key(key=key, access=Access.READ)
        for key in self.WRITES:
            self._bb.register_key(key=key, access=Access.WRITE)

    @property
    def ctx(self) -> ExecutiveContext:
        if self._ctx is None:
            raise RuntimeError(f"{self.name}: setup(context=...) was not called")
        return self._ctx

    @property
    def bb(self) -> py_trees.blackboard.Client:
        if self._bb is None:
            raise RuntimeError(f"{self.name}: setup(context=...) was not called")
        return self._bb


DEFAULTS: dict[str, Any] = {
    keys.WORLD: None, keys.USER_ACTIVE: False, keys.USER_HAND_IN_VIEW: False, keys.USER_BEHAVIOURS: [],
    keys.USER_OBJECT: None, keys.LAST_USER_ACTIVITY: -1e9, keys.PENDING_COMMANDS: [], keys.VERDICT: None,
    keys.REPAIR_PENDING: None, keys.REPAIR_FAILURE: None, keys.EXECUTING: None, keys.GAZE_TARGET: None,
    keys.WENT_HOME: False,
}


def blackboard(namespace: str = keys.NAMESPACE) -> py_trees.blackboard.Client:
    """A client that may write every key of the run's namespace, each set to
    its starting value (the runner makes one per run)."""
    client = py_trees.blackboard.Client(name="executive", namespace=namespace)
    for key in keys.ALL:
        client.register_key(key=key, access=Access.WRITE)
    for key, value in DEFAULTS.items():
        client.set(key, value)
    return client


def forget(namespace: str) -> None:
    """Remove a finished run's keys from py_trees' process-wide storage."""
    for key in keys.ALL:
        py_trees.blackboard.Blackboard.unset(namespace + key)

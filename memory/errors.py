"""The memory package's exceptions, under the project's one root."""

from core.errors import BtExecError


class EpisodicMemoryError(BtExecError):
    """Root of everything `memory` raises on purpose (a bad checkpoint, a
    bad object list); a bad behaviour is `core.errors.BehaviourError`."""

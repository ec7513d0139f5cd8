"""The memory package's exceptions, under the project's one root."""

from core.errors import BtExecError, InputError


class EpisodicMemoryError(BtExecError):
    """Root of everything `memory` raises on purpose (a bad checkpoint, a
    bad object list); a bad behaviour is `core.errors.BehaviourError`."""


class MemoryInputError(EpisodicMemoryError, InputError):
    """A bad input to the memory, as "source: field: expected" on one
    clipped line (`core.errors.InputError`'s form)."""


class MemoryArgumentError(MemoryInputError, TypeError):
    """An argument of the wrong type (a bool for the beam, bytes for a path)."""

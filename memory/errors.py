"""The memory package's exceptions: one root, a subclass per kind of bad input."""


class EpisodicMemoryError(Exception):
    """Root of everything `memory` raises on purpose."""


class BehaviourError(EpisodicMemoryError, ValueError):
    """A behaviour or sequence that is not in the behaviour language."""

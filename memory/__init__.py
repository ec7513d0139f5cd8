"""The episodic memory and the behaviour language it speaks.

The language (`Behaviour`, the verbs, the catalogue) is light and imported
by the executive; the network arrives with the memory itself.
"""

from memory.catalogue import catalogue, categories, categories_of
from memory.errors import BehaviourError, EpisodicMemoryError
from memory.language import VERBS, Behaviour, make_behaviour, parse_behaviour, parse_sequence


def __getattr__(name: str) -> object:
    # the network needs torch; the language must not (the executive imports it)
    if name == "EpisodicMemory":
        from memory.episodic import EpisodicMemory

        return EpisodicMemory
    raise AttributeError(f"module 'memory' has no attribute {name!r}")


__all__ = [
    "VERBS",
    "Behaviour",
    "BehaviourError",
    "EpisodicMemory",
    "EpisodicMemoryError",
    "catalogue",
    "categories",
    "categories_of",
    "make_behaviour",
    "parse_behaviour",
    "parse_sequence",
]

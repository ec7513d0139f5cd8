"""The episodic memory and the behaviour language it speaks.

The language (`Behaviour`, the verbs, the catalogue) is light and imported
by the executive; the network arrives with the memory itself.
"""

from memory.catalogue import catalogue, categories, categories_of
from memory.errors import BehaviourError, EpisodicMemoryError
from memory.language import VERBS, Behaviour, make_behaviour, parse_behaviour, parse_sequence

__all__ = [
    "VERBS",
    "Behaviour",
    "BehaviourError",
    "EpisodicMemoryError",
    "catalogue",
    "categories",
    "categories_of",
    "make_behaviour",
    "parse_behaviour",
    "parse_sequence",
]

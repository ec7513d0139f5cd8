"""The episodic memory: a seq2seq network from a command and the perceived
objects (or from the user's own behaviours) to a behaviour sequence.

The contract's interface (`from memory import EpisodicMemory, catalogue`)
is here; the behaviour language and the catalogue themselves live in
`core` and are re-exported for it.
"""

from core.catalogue import catalogue, categories, categories_of
from core.errors import BehaviourError
from core.language import VERBS, Behaviour, make_behaviour, parse_behaviour, parse_sequence
from memory.episodic import EpisodicMemory
from memory.errors import EpisodicMemoryError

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

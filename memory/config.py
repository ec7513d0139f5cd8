"""The episodic memory network's configuration: its sizes and the switches
of the features it was built with, saved in every checkpoint
(`memory/checkpoint_rules.py` checks a loaded one)."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class MemoryConfig:
    vocab_size: int = 1000
    emb: int = 96
    hidden: int = 128
    attn: int = 64  # Bahdanau attention's width; 128 cost a fifth more time per training batch
    dropout: float = 0.1
    max_steps: int = 90  # output symbols, 3 per behaviour, plus end
    cell: str = "gru"  # gru | lstm | sru
    ngram_buckets: int = 4096  # hashed character n-grams; 0: words only
    word_dropout: float = 0.1  # command words replaced by <unk> in training (their n-grams stay)
    max_count: int = 8  # coverage and multiplicity saturate here
    #: an attention over the listed objects with their coverage, read before
    #: each symbol: is a target still unserved? ("the small pot" with a small
    #: pot and a small flowerpot means both)
    coverage_attention: bool = False
    #: how well the command's words match each object's (n-gram overlap of
    #: its first word and of its worst-matched word), added to the object's
    #: key, and the sum over objects not yet served fed to every step: "the
    #: small pot" names every small pot, a typo still names the drink
    lexical_match: bool = False
    #: with `lexical_match`: also how well the command names the object's
    #: modifiers (its words but the last), so "the green pot" tells the green
    #: flowerpot, which it means, from the plain pot, which it does not
    modifier_match: bool = False
    #: the sum of the encodings of the listed objects no behaviour has served
    #: yet, fed to every step: "water the plants" stops when no pot waits
    unserved_pool: bool = False
    #: with `lexical_match`, in E_hall and zero-vector mode: each object's key
    #: gets the match features of a command that names none of it, as a
    #: generic command does ("sort the toys"), rather than none at all, which
    #: the generator never saw in training
    unspoken_unnamed: bool = False
    #: each object's key also holds the encoding of its next unserved
    #: occurrence in the list: repeated toys share one pointer, yet "same
    #: colour: list order" puts other toys between them
    occurrence_keys: bool = False
    #: each object's key also holds the rank, in list order, of its next
    #: occurrence no behaviour has served yet among every object's (served
    #: ones rank last): "same colour: list order" with repeated toys, "each
    #: target pot in list order"
    order_rank: bool = False
    #: the element-wise max, over the objects no behaviour has served yet, of
    #: a learned feature of each, fed to every step: whether a pot still
    #: waits among the clutter, which a sum over the table blurs
    waiting_max: bool = False
    #: E_hall also imagines how a command would name each object (a head on
    #: its states, pooled per object, added where a command's lexical match
    #: goes): the generator learnt to pick a drink on request by its name, and
    #: the user's cup says nothing about which object is the drink
    hall_named: bool = False
    #: how well the command names `table` (its lexical-match level), fed to
    #: every step: a tidy goes to the table only when told so, as it goes to
    #: a listed tray only when the command names it ("breakfast cereal
    #: please" names no place, so it is no tidy); unnamed without a command
    table_named: bool = False
    #: a relevance stage over long lists before decoding (`memory/relevance.py`)
    relevance: bool = False
    #: the same stage for user mode, over E_hall's encodings, with the objects
    #: the user's part names marked (`memory/relevance.py`)
    user_relevance: bool = False

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)

"""Behaviours as triples, and the text form of behaviour sequences.

A sequence's text is its triples' words one after another
(`milk grasp milk milk pour bowl`); names have several words, so splitting a
text back into triples needs the names that may occur (the object list).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from types import MappingProxyType
from typing import Literal, NamedTuple

from core.errors import ArgumentError, BehaviourError, clip, expect_type, type_name

Gaze = Literal["object", "hand", "ahead"]
Achieves = Literal["inside", "applied", "on", "hand", "unknown"]


@dataclass(frozen=True)
class Verb:
    """One verb of the behaviour language and everything the rest of the
    system needs to know about it, declared once (see docs/extending.md)."""

    name: str
    #: `X verb X`: the triple's object is its subject.
    one_object: bool
    #: The PDDL actions (domains/pddl/home.pddl) a triple of this verb
    #: grounds to, by the kinds of objects involved.
    pddl_actions: tuple[str, ...]
    #: One object's part of a plan ends after this verb (the contract's
    #: intention rules: a user's prefix ends after a `throw` or `release`).
    ends_part: bool = False
    #: Where the head looks while the robot does it (paper Fig. 2): the
    #: behaviour's object, the hand that does it, or straight ahead.
    gaze: Gaze = "object"
    #: In the contract (the memory speaks it), or added by this project (by
    #: adding only: the memory never produces it).
    contract: bool = True
    #: The affordance the held subject must have for this verb to apply it
    #: to a receptacle (`sprinkle` takes a shaker); the user recognizer reads
    #: which verb a tilted object means from it.
    subject_affordance: str | None = None
    #: One of the shipped memory's output symbols (its checkpoint was
    #: trained with exactly these, in this order); a verb added later is not,
    #: until a checkpoint is trained with it.
    memory: bool = True
    #: What holds in the world once it is done (`core.progress` reads it to
    #: tell a part that is already achieved): the subject `inside` the
    #: object, `applied` to it (contents, watered), `on` it (an object, not a
    #: table), the subject out of every `hand`; `unknown` for effects the
    #: world does not show (a part with one is never taken as achieved);
    #: None for none that matters (grasp, move, drive).
    achieves: Achieves | None = None
    #: Argument types for the memory's typed decoding, as affordances or
    #: names of the catalogue's categories (any one will do; empty: any object):
    #: what the subject must afford, and what the object must ("table" for
    #: the table, "self" for the subject itself).  A name outside the
    #: catalogue has unknown affordances and fits anywhere.
    subject_takes: tuple[str, ...] = ("graspable",)
    object_takes: tuple[str, ...] = ()
    #: The subject must be in a hand (grasped before, not yet let go): a
    #: user's prefix that pours what it never grasped is no observation.
    held: bool = True


#: Every verb, in the contract's order, then the project's additions.
_TO = ("receptacle", "place", "box", "appliance", "support", "table")  # where a held object can be taken
VERB_DECLARATIONS: tuple[Verb, ...] = (
    Verb("grasp", True, ("grasp",), held=False),
    Verb("move", False, ("move-to-item", "move-to-table"), object_takes=_TO),
    Verb("pour", False, ("pour", "water"), subject_affordance="pourable", achieves="applied",
         subject_takes=("pourable",), object_takes=("receptacle",)),
    Verb("sprinkle", False, ("sprinkle",), subject_affordance="shaker", achieves="applied",
         subject_takes=("shaker",), object_takes=("receptacle",)),
    Verb("squeeze", False, ("squeeze",), subject_affordance="squeezer", achieves="applied",
         subject_takes=("squeezer",), object_takes=("receptacle",)),
    Verb("put", False, ("put",), achieves="inside", object_takes=("appliance",)),
    Verb("locate", False, ("locate-on", "locate-at-place", "locate-table", "locate-back"), gaze="hand",
         achieves="on", object_takes=("self", *_TO)),
    Verb("release", True, ("release",), ends_part=True, gaze="hand", achieves="hand"),
    Verb("push", True, ("push",), achieves="unknown", subject_takes=("button",), held=False),
    Verb("wait", True, ("wait",), achieves="unknown", subject_takes=("appliance",), held=False),
    Verb("throw", False, ("throw",), ends_part=True, achieves="inside", subject_takes=("toy",),
         object_takes=("box",)),
    #: `T go T` drives the base to table T.  Only repair produces it.
    Verb("go", True, ("go",), gaze="ahead", contract=False, held=False),
    # a verb added here takes `memory=False` until the memory is retrained with it
)
VERB: Mapping[str, Verb] = MappingProxyType({v.name: v for v in VERB_DECLARATIONS})
#: The verb each PDDL action performs (a repair plan back to triples).
VERB_OF_ACTION: Mapping[str, str] = MappingProxyType({a: v.name for v in VERB_DECLARATIONS for a in v.pddl_actions})

#: The eleven verbs of the contract, in the contract's order.
CONTRACT_VERBS: tuple[str, ...] = tuple(v.name for v in VERB_DECLARATIONS if v.contract)
#: Verbs added to the contract (by adding only).
EXTENSION_VERBS: tuple[str, ...] = tuple(v.name for v in VERB_DECLARATIONS if not v.contract)
VERBS: tuple[str, ...] = CONTRACT_VERBS + EXTENSION_VERBS
#: The episodic memory's verb symbols, in the order its checkpoint knows them.
MEMORY_VERBS: tuple[str, ...] = tuple(v.name for v in VERB_DECLARATIONS if v.memory)
#: Verbs whose triple has one object, so `object == subject`.
ONE_OBJECT_VERBS: frozenset[str] = frozenset(v.name for v in VERB_DECLARATIONS if v.one_object)
#: Verbs after which one object's part of a plan ends.
PART_ENDS: frozenset[str] = frozenset(v.name for v in VERB_DECLARATIONS if v.ends_part)
#: The words a plan may name without them being in the object list.
ALWAYS_KNOWN: frozenset[str] = frozenset({"table", "button"})


def applying_verb(affordances: frozenset[str]) -> str:
    """The verb that applies a held object with these affordances to a
    receptacle: `sprinkle` for a shaker, `squeeze` for a squeezer, else `pour`."""
    expect_type(affordances, (set, frozenset), "applying_verb", "affordances", "a set of affordance names")
    special = [v.name for v in VERB_DECLARATIONS
               if v.subject_affordance not in (None, "pourable") and v.subject_affordance in affordances]
    return special[0] if special else "pour"


class _Triple(NamedTuple):
    subject: str
    verb: str
    object: str


class Behaviour(_Triple):
    """`(subject, verb, object)`; equal to the plain 3-tuple of its strings.

    The constructor checks only that the three are strings: it runs in hot
    loops, and the memory's decoder builds triples it judges afterwards.
    `make_behaviour` (and `as_behaviour`, `parse_behaviour`) is the checked
    one: a known verb, non-empty names, normalised words.
    """

    __slots__ = ()

    def __new__(cls, subject: str, verb: str, object: str) -> Behaviour:
        if not (isinstance(subject, str) and isinstance(verb, str) and isinstance(object, str)):
            _not_words("Behaviour", subject, verb, object)
        return tuple.__new__(cls, (subject, verb, object))

    def __str__(self) -> str:
        return f"{self.subject} {self.verb} {self.object}"

    @property
    def names(self) -> tuple[str, ...]:
        return (self.subject,) if self.subject == self.object else (self.subject, self.object)


def _not_words(where: str, subject: object, verb: object, obj: object) -> None:
    for name, value in (("subject", subject), ("verb", verb), ("object", obj)):
        expect_type(value, str, where, name, "a str (a name or a verb of the behaviour language)")


def make_behaviour(subject: str, verb: str, obj: str) -> Behaviour:
    """A checked behaviour: a known verb, non-empty names, one-object verbs agree."""
    if not (isinstance(subject, str) and isinstance(verb, str) and isinstance(obj, str)):
        _not_words("make_behaviour", subject, verb, obj)
    subject, verb, obj = (" ".join(s.lower().split()) for s in (subject, verb, obj))
    if verb not in VERBS:
        raise BehaviourError(f"verb '{clip(verb, 60)}' is not in the behaviour language; "
                             f"expected one of {', '.join(VERBS)}")
    if not subject or not obj:
        raise BehaviourError(f"behaviour '{clip(f'{subject} {verb} {obj}', 120)}' needs a subject and an object")
    if verb in ONE_OBJECT_VERBS and subject != obj:
        s, o = clip(subject, 60), clip(obj, 60)
        raise BehaviourError(f"'{verb}' takes one object: expected '{s} {verb} {s}', got '{s} {verb} {o}'")
    return Behaviour(subject, verb, obj)


def as_behaviour(b: Behaviour | tuple[str, str, str]) -> Behaviour:
    """A `Behaviour` from a behaviour or a plain 3-tuple of strings (checked)."""
    if isinstance(b, Behaviour):
        return b
    if isinstance(b, str) or not isinstance(b, tuple | list) or len(b) != 3 or not all(isinstance(w, str) for w in b):
        shown = repr(b) if len(repr(b)) <= 80 else repr(b)[:77] + "..."
        raise BehaviourError(f"expected a behaviour (subject, verb, object) of three strings, got {shown}")
    return make_behaviour(*b)


def as_sequence(seq: Iterable[Behaviour | tuple[str, str, str]]) -> tuple[Behaviour, ...]:
    """Behaviours from a list of triples (checked); one string is not a list."""
    if isinstance(seq, str) or not isinstance(seq, Iterable):
        raise BehaviourError(f"expected a list of behaviours (subject, verb, object), got {type(seq).__name__}")
    return tuple(as_behaviour(b) for b in seq)


def parse_behaviour(text: str) -> Behaviour:
    """Parse one triple written as words (`milk carton grasp milk carton`)."""
    expect_type(text, str, "parse_behaviour", "text", "a str (the triple's words)")
    words = text.lower().replace(",", " ").split()
    at = [i for i, w in enumerate(words) if w in VERBS]
    if len(at) != 1:
        what = "no verb" if not at else f"{len(at)} verbs ({clip(', '.join(words[i] for i in at), 80)})"
        raise BehaviourError(f"behaviour '{clip(text, 80)}' has {what}; "
                             f"expected 'subject verb object' with one of {', '.join(VERBS)}")
    i = at[0]
    subject, obj = " ".join(words[:i]), " ".join(words[i + 1:])
    if words[i] in ONE_OBJECT_VERBS and not obj:
        obj = subject
    return make_behaviour(subject, words[i], obj)


def parse_sequence(text: str, names: Iterable[str]) -> list[Behaviour]:
    """Split a sequence's text into triples, using `names` to cut between them.

    Between two verbs stand the previous triple's object and the next one's
    subject; the cut is the one where both halves are known names.
    """
    expect_type(text, str, "parse_sequence", "text", "a str (the sequence's words)")
    known = _names(names, "parse_sequence") | ALWAYS_KNOWN
    words = text.lower().replace(",", " ").split()
    if not words:
        return []
    verbs = [i for i, w in enumerate(words) if w in VERBS]
    if not verbs:
        raise BehaviourError(f"sequence '{clip(text, 80)}' has no verb")
    chunks = [words[: verbs[0]]]
    chunks += [words[a + 1: b] for a, b in pairwise(verbs)]
    chunks.append(words[verbs[-1] + 1:])
    subjects = [" ".join(chunks[0])]
    objects: list[str] = []
    for chunk in chunks[1:-1]:
        cut = _cut(chunk, known)
        if cut is None:
            raise BehaviourError(f"cannot split '{clip(' '.join(chunk), 80)}' into an object and a subject of known names")
        objects.append(" ".join(chunk[:cut]))
        subjects.append(" ".join(chunk[cut:]))
    objects.append(" ".join(chunks[-1]))
    return [make_behaviour(s, words[v], o) for s, v, o in zip(subjects, verbs, objects, strict=True)]


def _names(names: object, where: str, arg: str = "names") -> set[str]:
    """`names` as a set of strings; one string is not a list of names."""
    expected = "a list of object names (str)"
    if isinstance(names, str) or not isinstance(names, Iterable):
        raise ArgumentError(where, arg, f"expected {expected}, got {type_name(names)}")
    listed = list(names)
    odd = [n for n in listed if not isinstance(n, str)]
    if odd:
        raise ArgumentError(where, arg, f"expected {expected}, got an element of type {type_name(odd[0])}")
    return set(listed)


def _cut(chunk: Sequence[str], known: set[str]) -> int | None:
    for cut in range(1, len(chunk)):
        if " ".join(chunk[:cut]) in known and " ".join(chunk[cut:]) in known:
            return cut
    return None


def sequence_text(behaviours: Iterable[tuple[str, str, str]]) -> str:
    """The triples' words one after another (not checked against the
    language: the memory's evaluation writes what it predicted)."""
    triples = [] if isinstance(behaviours, str) or not isinstance(behaviours, Iterable) else list(behaviours)
    odd = [b for b in triples if not isinstance(b, tuple | list) or not all(isinstance(w, str) for w in b)]
    if odd or isinstance(behaviours, str) or not isinstance(behaviours, Iterable):
        got = f"an element {clip(repr(odd[0]), 60)}" if odd else type_name(behaviours)
        raise ArgumentError("sequence_text", "behaviours", f"expected a list of (subject, verb, object) triples, got {got}")
    return " ".join(" ".join(b) for b in triples)


def split_parts(seq: Sequence[Behaviour]) -> list[tuple[Behaviour, ...]]:
    """Cut a sequence after each `release` and `throw`."""
    parts: list[tuple[Behaviour, ...]] = []
    current: list[Behaviour] = []
    try:
        for b in seq:
            current.append(b)
            if b.verb in PART_ENDS:
                parts.append(tuple(current))
                current = []
    except (AttributeError, TypeError):  # checked here, not per element: it runs on every merge
        held = f" of {type_name(current[-1])}" if current else ""
        raise ArgumentError("split_parts", "seq", f"expected a sequence of Behaviours, got {type_name(seq)}{held}") from None
    if current:
        parts.append(tuple(current))
    return parts


def lets_go(b: Behaviour) -> bool:
    """Does `b` leave its subject out of the hand (released, thrown, put in)?"""
    return VERB[b.verb].achieves in ("hand", "inside")


def unheld_use(seq: Sequence[Behaviour]) -> tuple[int, str] | None:
    """The first behaviour of `seq` that uses an object not in a hand (never
    grasped before it, or let go since: released, thrown, put in), with
    why; None when every use follows its grasp.  A sequence read from a
    person starts with empty hands."""
    held: set[str] = set()
    let_go: dict[str, Behaviour] = {}
    for i, b in enumerate(seq):
        verb = VERB[b.verb]
        if verb.held and b.subject not in held:
            if b.subject in let_go:
                why, fix = f"'{b.subject}' was let go by '{let_go[b.subject]}'", "again before it"
            else:
                why, fix = f"no behaviour before it grasped '{b.subject}'", "before it"
            return i, f"'{b}' needs '{b.subject}' in a hand, but {why}; expected '{b.subject} grasp {b.subject}' {fix}"
        if b.verb == "grasp":
            held.add(b.subject)
        elif lets_go(b):
            held.discard(b.subject)
            let_go[b.subject] = b
    return None


def user_first(objects: Sequence[str], handled: Sequence[Sequence[Behaviour]]) -> tuple[str, ...]:
    """`objects` with the names of the user's behaviours `handled` moved to the
    front, as the executive asks the memory (the plan follows list order, and
    the user's part is where it begins)."""
    _names(objects, "user_first", "objects")
    rest = list(objects)
    try:
        users = list(dict.fromkeys(n for part in handled for b in part for n in b.names))
    except (AttributeError, TypeError):
        raise ArgumentError("user_first", "handled", f"expected parts (sequences of Behaviours), "
                                                     f"got {type_name(handled)}") from None
    first = []
    for name in users:
        if name in rest:
            rest.remove(name)
            first.append(name)
    return (*first, *rest)

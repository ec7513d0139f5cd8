"""Objects the memory never heard of, asked about in names it knows.

A world may name an object outside the catalogue ("corn flakes") and
declare its category (`cereal`). The memory reads names only: it copies an
unknown name into a plan but cannot know what the object is for, so
"make me a bowl of cereal" with corn flakes and milk gave the milk's part
alone. `CatalogueAliases` stands between the executive and any memory: it
asks with a catalogue name of the declared category in the object's place
(in the object list, the command's words and the user's behaviours) and
writes the plan back in the world's names. An alias keeps what the
contract's rules read in a name where it can (the first word: a toy's
colour, a pot's colour or size), is a name the list and the command do
not already use, and is one only this object has in the call.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from core.catalogue import affordances_of, catalogue, categories_of
from core.language import Behaviour
from core.ports import BatchMemoryPort, MemoryPort
from core.words import tokenize


def _mentions(words: Sequence[str], name: Sequence[str]) -> bool:
    n = len(name)
    return n > 0 and any(list(words[i:i + n]) == list(name) for i in range(len(words) - n + 1))


def _replace(words: list[str], name: list[str], alias: list[str]) -> list[str]:
    out: list[str] = []
    i, n = 0, len(name)
    while i < len(words):
        if words[i:i + n] == name:
            out += alias
            i += n
        else:
            out.append(words[i])
            i += 1
    return out


def choose_aliases(objects: Sequence[str], categories: Mapping[str, str],
                   command: str = "") -> dict[str, str]:
    """{listed name outside the catalogue: the catalogue name it is asked as}
    for each of `objects` whose category `categories` declares and whose
    category lists names; the rest keep their names."""
    names = catalogue()
    words = tokenize(command)
    taken = set(objects)
    firsts = [tokenize(o)[:1] for o in objects]
    out: dict[str, str] = {}
    for i, name in enumerate(objects):
        cat = categories.get(name)
        if name in out or cat is None or categories_of(name) or not names.get(cat):
            continue
        own = tokenize(name)
        others = {tuple(f) for j, f in enumerate(firsts) if j != i and f}
        free = [m for m in names[cat] if m not in taken]
        if not free:
            continue

        def score(member: str, own: list[str] = own, others: set[tuple[str, ...]] = others,
                  cat: str = cat) -> tuple[int, ...]:
            alias = tokenize(member)
            return (not _mentions(words, alias),          # the command does not mean something else by it
                    categories_of(member) == (cat,),      # of this category alone: a cup, not a bowl, for a mug
                    alias[:1] == own[:1],                 # the first word the rules read: colour, size
                    len(set(alias) & set(own)),           # as like the name as the catalogue has
                    -len(affordances_of(member, cat)),    # no more than the category's own: a cup, not a bottle
                    tuple(alias[:1]) not in others,       # a first word only it has: a command can name it alone
                    len(alias) > 1)                       # a modifier, not the kind's bare word ("bread" names none)

        best = max(free, key=score)  # max keeps the first of equals: the catalogue's order
        out[name] = best
        taken.add(best)
        firsts[i] = tokenize(best)[:1]
    return out


class CatalogueAliases:
    """A `MemoryPort` (and `BatchMemoryPort`) over `memory` that asks about
    objects outside the catalogue under aliases (`choose_aliases`) and
    answers in the world's names. With no such object in a call it asks
    `memory` exactly as it was asked."""

    def __init__(self, memory: MemoryPort, categories: Mapping[str, str]) -> None:
        #: name -> category, for the world's names the catalogue does not list
        self.memory = memory
        self.categories = {n: c for n, c in categories.items() if not categories_of(n)}

    def __getattr__(self, name: str) -> object:  # checksum, vocab, ...: the memory's own
        if name == "memory":
            raise AttributeError(name)
        return getattr(self.memory, name)

    def _ask_as(self, command: str, objects: Sequence[str]) -> tuple[str, list[str], dict[str, str]]:
        aliases = choose_aliases(objects, self.categories, command)
        if not aliases:
            return command, list(objects), {}
        words = tokenize(command)
        changed = False
        for name in sorted(aliases, key=lambda n: -len(tokenize(n))):  # "red corn flakes" before "corn flakes"
            own, alias = tokenize(name), tokenize(aliases[name])
            if not own:  # a name in another script: no word of a command can say it
                continue
            for said, meant in ((own, alias), ([*own[:-1], own[-1] + "s"], [*alias[:-1], alias[-1] + "s"])):
                if _mentions(words, said):  # the name, or its plural ("the ferns": "the big pots")
                    words, changed = _replace(words, said, meant), True
        return (" ".join(words) if changed else command), [aliases.get(o, o) for o in objects], aliases

    @staticmethod
    def _back(plan: Sequence[Behaviour], aliases: Mapping[str, str]) -> list[Behaviour]:
        if not aliases:
            return list(plan)
        names = {a: n for n, a in aliases.items()}
        return [Behaviour(names.get(b[0], b[0]), b[1], names.get(b[2], b[2])) for b in plan]

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        asked, listed, aliases = self._ask_as(command, objects)
        return self._back(self.memory.from_command(asked, listed), aliases)

    def from_commands(self, pairs: Sequence[tuple[str, Sequence[str]]]) -> list[list[Behaviour]]:
        asks = [self._ask_as(c, o) for c, o in pairs]
        if isinstance(self.memory, BatchMemoryPort):
            plans = self.memory.from_commands([(c, o) for c, o, _ in asks])
        else:
            plans = [self.memory.from_command(c, o) for c, o, _ in asks]
        return [self._back(p, a) for p, (_, _, a) in zip(plans, asks, strict=True)]

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        aliases = choose_aliases(objects, self.categories)
        prefix = [Behaviour(aliases.get(b[0], b[0]), b[1], aliases.get(b[2], b[2])) for b in behaviours]
        listed = [aliases.get(o, o) for o in objects]
        return self._back(self.memory.from_user_behaviors(prefix, listed), aliases)

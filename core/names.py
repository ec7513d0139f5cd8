"""The rules for a name of the world (an object, a table): what lets a
behaviour, an expectation or a command write it, and tell it apart from
another.  Worlds, scenarios and the memory's object lists read them here."""

from __future__ import annotations

import unicodedata

from core.errors import ArgumentError, type_name
from core.language import VERBS


def canonical_name(name: str) -> str:
    """Names as the behaviour language writes them: lower case, single spaces."""
    try:
        return " ".join(name.lower().split())
    except AttributeError:  # caught, not checked first: every world's validation calls it per name
        raise ArgumentError("canonical_name", "name", f"expected a str, got {type_name(name)}") from None


#: The longest name an object or a table may have (characters).
MAX_NAME = 100
#: Names the plans use for something that is no object of the world.
RESERVED_NAMES = frozenset({"button", "robot", "user", "floor"})


def name_problem(name: str) -> str | None:
    """What keeps `name` from being written in a behaviour, an expectation
    or a command, or from being told apart from another name; None if nothing."""
    if len(name) > MAX_NAME:
        return f"expected a name of at most {MAX_NAME} characters, got one of {len(name):,}"
    hidden = next((c for c in name if unicodedata.category(c)[0] == "C"), None)
    if hidden is not None:
        return f"expected a name of visible characters, got {name!a} (it holds U+{ord(hidden):04X})"
    if any(c in name for c in ",;()"):
        return f"expected a name without commas, semicolons or brackets (expectations write in(x, y)), got {name!a}"
    verb = next((w for w in name.split() if w in VERBS), None)
    if verb is not None:
        return f"expected a name without a verb of the behaviour language, got {name!a} ('{verb}' is a verb)"
    if name in RESERVED_NAMES:
        return f"'{name}' is a word the plans use themselves; expected another name"
    scripts = sorted({unicodedata.name(c, "?").split()[0] for c in name if c.isalpha()})
    if len(scripts) > 1:
        return (f"expected the letters of one script, got {name!a} ({' and '.join(s.title() for s in scripts)} "
                "letters that look alike)")
    return None

"""The user's behaviours written as words (`bt-exec memory ask --user`),
read against the listed objects.  A text that cannot be read gets an error
naming the real problem (a name not in the list, a verb with nothing
before it, a verb with no object), not the splitter's internals."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

from core.errors import BehaviourError, clip
from core.language import ALWAYS_KNOWN, ONE_OBJECT_VERBS, VERBS, Behaviour, parse_sequence, unheld_use
from memory.episodic import PrefixError


def parse_user(text: str, objects: Sequence[str], source: str = "--user", listed_as: str = "--objects") -> list[Behaviour]:
    """The behaviours of `text` over `objects` (names as the memory reads
    them: lower case, spaces collapsed), or a `PrefixError` "source: ..."."""
    names = [" ".join(o.lower().split()) for o in objects]
    known = set(names) | ALWAYS_KNOWN
    listed = f"{listed_as} ({clip(', '.join(dict.fromkeys(names)), 120)})"
    words = text.lower().replace(",", " ").split()
    if not words:
        raise PrefixError(source, "", "expected the user's behaviours as words, e.g. 'cereal box grasp cereal box', "
                                      "got none")
    verbs = [i for i, w in enumerate(words) if w in VERBS]
    if not verbs:
        raise PrefixError(source, "", f"expected behaviours 'subject verb object' with a verb among {', '.join(VERBS)}; "
                                      f"got none in {clip(text, 80)!r}")
    try:
        behaviours = parse_sequence(" ".join(words), names)
    except BehaviourError as exc:
        raise PrefixError(source, "", _diagnose(words, verbs, known, listed) or str(exc)) from None
    for b in behaviours:
        for n in b.names:
            if n not in known:
                raise PrefixError(source, "", f"'{n}' (in '{b}') is not in {listed}")
    unheld = unheld_use(behaviours)
    if unheld is not None:
        raise PrefixError(source, "", f"behaviour {unheld[0] + 1}: {unheld[1]}")
    return behaviours


def _diagnose(words: Sequence[str], verbs: Sequence[int], known: set[str], listed: str) -> str | None:
    """What is wrong with a text `parse_sequence` refused, read left to
    right; None where its own message says it (a one-object verb with two)."""
    subject = " ".join(words[: verbs[0]])
    if not subject:
        return f"'{words[verbs[0]]}' (word {verbs[0] + 1}) has no subject before it; expected 'subject verb object'"
    if subject not in known:
        return f"'{subject}' is not in {listed}"
    for a, b in pairwise(verbs):
        chunk, between = words[a + 1: b], f"'{words[a]}' and '{words[b]}' (words {a + 1} and {b + 1})"
        if not chunk:
            return f"nothing stands between {between}; expected the object of one behaviour, then the subject of the next"
        cuts = [c for c in range(1, len(chunk)) if " ".join(chunk[:c]) in known]
        good = [c for c in cuts if " ".join(chunk[c:]) in known]
        if good:
            subject = " ".join(chunk[good[0]:])
            continue
        joined = " ".join(chunk)
        if len(chunk) == 1 or joined in known:
            return (f"only '{joined}' stands between {between}; expected the first one's object, then the next one's "
                    "subject (write the object even where it repeats the subject)")
        if cuts:
            return f"'{' '.join(chunk[cuts[0]:])}' (after '{words[a]} {' '.join(chunk[:cuts[0]])}') is not in {listed}"
        return f"cannot cut '{joined}' between {between} into an object and a subject of {listed}"
    last, verb = " ".join(words[verbs[-1] + 1:]), words[verbs[-1]]
    if not last:
        form = f"'{subject} {verb} {subject}'" if verb in ONE_OBJECT_VERBS else f"'{subject} {verb} OBJECT'"
        return f"'{verb}' at the end has no object; expected {form}"
    if last not in known:
        return f"'{last}' is not in {listed}"
    return None

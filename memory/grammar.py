"""The generator's output symbols and the constrained decoder's grammar over them.

Symbols are the fixed ones (end of plan, `table`, `button`, the verbs)
and then a pointer to each distinct listed object.  A plan is triples
(subject, verb, object): subjects are objects or `button` (or the end),
verbs verbs, objects objects, `table` or `button`, and a one-object verb's
object is its subject.  Masks over the symbols hold decoding to that.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import torch
from torch import Tensor

from core.catalogue import affordances_of, categories_of
from core.language import MEMORY_VERBS, ONE_OBJECT_VERBS, VERB

#: Fixed output symbols; pointers to objects follow them.
EOS, TABLE, BUTTON = 0, 1, 2
FIXED = ("<eos>", "table", "button", *MEMORY_VERBS)
N_FIXED = len(FIXED)
VERB_IDS = tuple(range(3, N_FIXED))
ONE_OBJECT_IDS = frozenset(3 + MEMORY_VERBS.index(v) for v in ONE_OBJECT_VERBS
                           if v in MEMORY_VERBS)


def grammar_table(n: int, device: torch.device) -> tuple[Tensor, Tensor]:
    """The additive masks over `n` symbols, built once per decoding: by
    triple position (3, n); and which verb symbols take their subject as
    their object (N_FIXED,)."""
    idx = torch.arange(n, device=device)
    is_ptr = idx >= N_FIXED
    ok = torch.stack([is_ptr | (idx == BUTTON) | (idx == EOS), (idx >= 3) & ~is_ptr,
                      is_ptr | (idx == TABLE) | (idx == BUTTON)])  # (3, n)
    one_object = torch.zeros(N_FIXED, dtype=torch.bool, device=device)
    one_object[sorted(ONE_OBJECT_IDS)] = True
    return torch.zeros(3, n, device=device).masked_fill(~ok, float("-inf")), one_object


def grammar_mask(table: Tensor, one_object: Tensor, pos: int, subject: Tensor, verb: Tensor) -> Tensor:
    """The additive mask (B, n) at triple position `pos` (decoding moves
    every row through the triple in step, so one position serves the batch):
    the position's row of `table`, and for a one-object verb only its subject."""
    mask = table[pos].expand(subject.size(0), -1)  # (B, n)
    if pos == 2:
        only_subject = one_object[verb.clamp(min=0, max=N_FIXED - 1)]  # (B,)
        if bool(only_subject.any()):
            own = torch.full_like(mask, float("-inf")).scatter_(1, subject.unsqueeze(1), 0.0)  # (B, n)
            mask = torch.where(only_subject.unsqueeze(-1), own, mask)
    return mask


@cache
def entry_affordances(name: str) -> frozenset[str] | None:
    """What a listed object affords and the categories it is of, from the
    catalogue; None outside it (unknown: fits anywhere)."""
    cats = categories_of(name)
    if not cats:
        return None
    return frozenset(cats).union(*(affordances_of(name, c) for c in cats))


def _takes(kinds: tuple[str, ...], affords: frozenset[str] | None) -> bool:
    return not kinds or affords is None or bool(affords & set(kinds))


_VERBS = [VERB[FIXED[v]] for v in VERB_IDS]
#: Per verb symbol (in `VERB_IDS` order): its object is its subject; it may go to `table`; only `button` does it.
_ONE_OBJECT = torch.tensor([v.one_object for v in _VERBS])
_TO_TABLE = torch.tensor([not v.one_object and (not v.object_takes or "table" in v.object_takes) for v in _VERBS])
_BUTTON_ONLY = torch.tensor([v.subject_takes == ("button",) for v in _VERBS])


@cache
def _fits(name: str) -> Tensor:
    """(2, V) over the verb symbols: whether `name` may be each one's object
    (row 0), and its subject (row 1); a one-object verb's object is its
    subject: False here.  Memoised: stacked, never written."""
    a = entry_affordances(name)
    as_object = [not v.one_object and _takes(tuple(k for k in v.object_takes if k != "self"), a) for v in _VERBS]
    as_subject = [v.subject_takes != ("button",) and _takes(v.subject_takes, a) for v in _VERBS]
    return torch.tensor([as_object, as_subject], dtype=torch.bool)


_NO_FIT = torch.zeros(2, len(VERB_IDS), dtype=torch.bool)  # a padding entry fits nothing


def typed_tables(listed: Sequence[Sequence[str]], n_entries: int) -> dict[str, Tensor]:
    """Typed decoding's masks for a batch of distinct-object lists, from each
    verb's declared argument types (`core.language.Verb.subject_takes`,
    `object_takes`): `typed_subject` (B, n), the symbols that may start a
    triple; `typed_verb` (B, n, n), given the subject symbol, the symbols
    allowed next; `typed_object` (B, N_FIXED, n), given the verb symbol, the
    symbols allowed as its object.  A verb is allowed only when some object
    fits it, so no position is ever left without a symbol ("self" in a
    verb's types: `typed_mask` adds the subject).  What each name fits is
    looked up once (`_fits`); the masks are built batch-wide."""
    b, n, verbs = len(listed), N_FIXED + n_entries, list(VERB_IDS)
    # (B, E, 2, V), one stack of each name's memoised rows: a tensor per list cost as much as collating
    rows = [r for names in listed for r in [*map(_fits, names), *[_NO_FIT] * (n_entries - len(names))]]
    fits = (torch.stack(rows) if rows else _NO_FIT.new_zeros(0, 2, len(verbs))).view(b, n_entries, 2, len(verbs))
    as_object, as_subject = fits[:, :, 0], fits[:, :, 1]
    objects = torch.zeros(b, N_FIXED, n, dtype=torch.bool)
    objects[:, verbs, TABLE] = _TO_TABLE
    objects[:, verbs, N_FIXED:] = as_object.transpose(1, 2)
    objects[:, verbs] |= _ONE_OBJECT[None, :, None]  # the whole row: the plain grammar keeps it to the subject
    fits = _ONE_OBJECT | objects[:, verbs].any(-1)  # (B, V)
    allowed = torch.zeros(b, n, n, dtype=torch.bool)
    allowed[:, BUTTON, verbs] = _BUTTON_ONLY & fits  # the button pushes and nothing else does
    allowed[:, N_FIXED:, verbs] = as_subject & fits.unsqueeze(1)
    subject = allowed.any(-1)
    subject[:, EOS] = True
    return {"typed_subject": subject, "typed_verb": allowed, "typed_object": objects}


#: Per symbol: a verb whose object may be its own subject ("self" in its
#: `object_takes`: `locate` back to where the object stood).
_SELF_OBJECT = torch.tensor([i in VERB_IDS and not VERB[FIXED[i]].one_object and "self" in VERB[FIXED[i]].object_takes
                             for i in range(N_FIXED)], dtype=torch.bool)


def additive(tables: dict[str, Tensor], device: torch.device) -> dict[str, Tensor]:
    """`typed_tables`' masks as additive ones (0 or -inf), made once per decoding."""
    return {k: torch.zeros(v.shape, device=device).masked_fill(~v.to(device), float("-inf")) for k, v in tables.items()}


def typed_mask(enc: dict[str, Tensor], pos: int, subject: Tensor, verb: Tensor) -> Tensor:
    """The additive mask (B, n) of typed decoding at triple position `pos`,
    every row's (`enc` holds `additive` tables)."""
    rows = torch.arange(subject.size(0), device=subject.device)
    if pos == 0:
        return enc["typed_subject"]
    if pos == 1:
        return enc["typed_verb"][rows, subject]
    v = verb.clamp(min=0, max=N_FIXED - 1)
    mask = enc["typed_object"][rows, v]
    own = _SELF_OBJECT.to(v.device)[v]  # (B,) verbs whose object may be their own subject (locate back)
    if bool(own.any()):
        mask = mask.clone()
        mask[rows[own], subject[own]] = 0.0
    return mask


def well_typed(plan: Sequence[tuple[str, str, str]]) -> bool:
    """Whether every triple's subject and object are of the kinds its verb
    declares (names outside the catalogue fit anywhere)."""
    for s, v, o in plan:
        verb = VERB.get(v)
        if verb is None:
            return False
        if s == "button" or verb.subject_takes == ("button",):
            if (s == "button") != (verb.subject_takes == ("button",)):
                return False
        elif not _takes(verb.subject_takes, entry_affordances(s)):
            return False
        if verb.one_object:
            if o != s:
                return False
            continue
        if o == "table":
            if verb.object_takes and "table" not in verb.object_takes:
                return False
        elif not (o == s and "self" in verb.object_takes) and not _takes(
                tuple(k for k in verb.object_takes if k != "self"), entry_affordances(o)):
            return False
    return True

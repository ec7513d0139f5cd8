"""The generator's output symbols and the constrained decoder's grammar over them.

Symbols are the fixed ones (end of plan, `table`, `button`, the verbs)
and then a pointer to each distinct listed object.  A plan is triples
(subject, verb, object): subjects are objects or `button` (or the end),
verbs verbs, objects objects, `table` or `button`, and a one-object verb's
object is its subject.  Masks over the symbols hold decoding to that.
"""

from __future__ import annotations

import torch
from torch import Tensor

from core.language import MEMORY_VERBS, ONE_OBJECT_VERBS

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


def grammar_mask(table: Tensor, one_object: Tensor, pos: Tensor, subject: Tensor, verb: Tensor) -> Tensor:
    """The additive mask (B, n) at triple positions `pos` (B,): the
    position's row of `table`, and for a one-object verb only its subject."""
    mask = table[pos]  # (B, n)
    only_subject = (pos == 2) & one_object[verb.clamp(min=0, max=N_FIXED - 1)]  # (B,)
    if bool(only_subject.any()):
        own = torch.full_like(mask, float("-inf")).scatter_(1, subject.unsqueeze(1), 0.0)  # (B, n)
        mask = torch.where(only_subject.unsqueeze(-1), own, mask)
    return mask

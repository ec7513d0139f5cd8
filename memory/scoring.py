"""Exact match, token F1, perplexity and well-formedness, batched."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from core.language import ALWAYS_KNOWN, Behaviour, sequence_text, split_parts
from memory.grammar import EOS, typed_tables
from memory.model import EpisodicNet
from memory.relevance import kept
from memory.rules import FAMILIES, continuations
from memory.vocab import Vocab, collate, distinct, plan_symbols, symbols_to_plan


@dataclass(frozen=True)
class Example:
    command: str
    objects: tuple[str, ...]
    plan: tuple[Behaviour, ...]
    family: str = ""
    #: user-behaviour mode: the user's part, fed to the generator first;
    #: `plan` then holds only the continuation
    prefix: tuple[Behaviour, ...] = ()


def user_examples(examples: Sequence[Example]) -> list[Example]:
    """Plans of two or more parts, the first part as the user's prefix (the
    command is kept for the "E_com given" ablation; other modes ignore it)."""
    out = []
    for e in examples:
        parts = split_parts(e.plan)
        if len(parts) >= 2:
            rest = tuple(b for p in parts[1:] for b in p)
            out.append(Example(e.command, e.objects, rest, e.family, parts[0]))
    return out


def is_determined(e: Example) -> bool:
    """Whether the objects and the user's prefix leave one continuation under
    the family's rules (elsewhere the command's words chose the rest: "the
    salt and the fanta to the tray")."""
    return e.family in FAMILIES and len(continuations(e.family, e.objects, e.prefix)) == 1


def token_f1(pred: Sequence[Behaviour], gold: Sequence[Behaviour]) -> float:
    p, g = sequence_text(pred).split(), sequence_text(gold).split()
    if not p and not g:
        return 1.0
    common = sum((Counter(p) & Counter(g)).values())
    if common == 0:
        return 0.0
    precision, recall = common / len(p), common / len(g)
    return 2 * precision * recall / (precision + recall)


def predict(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str = "command",
            constrained: bool = True, batch: int = 256, beam: int = 1,
            typed: bool = True) -> list[tuple[list[Behaviour], bool]]:
    """Plans (and whether each came out well formed), in input order."""
    return [(plan, ok) for plan, ok, _ in decode(net, vocab, examples, mode, constrained, batch, beam, typed)]


def decode(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str = "command",
           constrained: bool = True, batch: int = 256, beam: int = 1,
           typed: bool = True) -> list[tuple[list[Behaviour], bool, bool]]:
    """(plan, well formed, ended) per example, in input order; a plan that
    did not end within the network's `max_steps` symbols is cut short.  A
    long list is first cut to what the mode's relevance stage keeps
    (`memory/relevance.py`), where the network has one; a cut list whose plan
    comes out empty is decoded whole, so the stage never empties a plan."""
    if net.training:  # `eval()` walks every module: 5 % of a short command's decoding
        net.eval()
    cut = kept(net, vocab, examples, mode=mode)
    out = _decode(net, vocab, cut, mode, constrained, batch, beam, typed)
    again = [i for i, (plan, _, _) in enumerate(out) if not plan and cut[i] is not examples[i]]
    if again:
        whole = _decode(net, vocab, [examples[i] for i in again], mode, constrained, batch, beam, typed)
        for i, result in zip(again, whole, strict=True):
            out[i] = result
    return out


def _decode(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str, constrained: bool, batch: int,
            beam: int, typed: bool) -> list[tuple[list[Behaviour], bool, bool]]:
    """`decode` of the lists as they are.  Examples are decoded in batches
    of equal prefix length and of similar list length, since a batch decodes
    until its longest plan ends (a list's length bounds its plan's)."""
    out: list[tuple[list[Behaviour], bool, bool] | None] = [None] * len(examples)
    groups: dict[int, list[int]] = {}
    for i in sorted(range(len(examples)), key=lambda i: len(examples[i].objects)):
        groups.setdefault(len(examples[i].prefix), []).append(i)
    for idx in groups.values():
        for start in range(0, len(idx), batch):
            chunk = [examples[i] for i in idx[start:start + batch]]
            b = collate(vocab, [(e.command, e.objects, None) for e in chunk], net.cfg)
            if typed:  # each verb's argument types, from the catalogue (memory/grammar.py)
                b |= typed_tables([distinct(e.objects) for e in chunk], b["entry_mask"].size(1))
            prefix = None
            if chunk[0].prefix:
                prefix = torch.tensor([plan_symbols(e.prefix, e.objects) for e in chunk], dtype=torch.long)
            symbols = net.generate(b, mode=mode, constrained=constrained, prefix=prefix, beam=beam)
            for i, row, e in zip(idx[start:start + batch], symbols, chunk, strict=True):
                row_symbols = row.tolist()
                out[i] = (*symbols_to_plan(row_symbols, e.objects), EOS in row_symbols)
    return [o for o in out if o is not None]


def _as_decoded(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str) -> list[Example]:
    """The lists as `decode` reads them (cut by the mode's relevance stage),
    except where the cut lost an object the plan names: those stay whole."""
    cut = kept(net, vocab, examples, mode=mode)
    return [c if {n for s, _, o in (*e.prefix, *e.plan) for n in (s, o)} - ALWAYS_KNOWN <= set(c.objects) else e
            for c, e in zip(cut, examples, strict=True)]


@torch.no_grad()
def perplexity(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str = "command") -> float:
    """Of the continuation, teacher-forced, on the lists as decoding reads them."""
    net.eval()
    examples = _as_decoded(net, vocab, examples, mode)
    total, n = 0.0, 0
    for i in range(0, len(examples), 256):
        chunk = examples[i:i + 256]
        b = collate(vocab, [(e.command, e.objects, e.prefix + e.plan) for e in chunk], net.cfg)
        logits, _ = net(b, mode=mode)  # the prefix is teacher-forced like the rest
        target = b["target"].clone()
        for j, e in enumerate(chunk):  # but only the continuation is scored
            target[j, : 3 * len(e.prefix)] = -100
        loss = F.cross_entropy(logits.reshape(-1, logits.size(-1)), target.reshape(-1), ignore_index=-100,
                               reduction="sum")
        total, n = total + float(loss), n + int((target != -100).sum())
    return math.exp(total / max(n, 1))


def evaluate(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str = "command",
             constrained: bool = True, by_family: bool = False, beam: int = 1) -> dict[str, float]:
    if not examples:
        return {"n": 0, "em": 0.0, "f1": 0.0, "ppl": float("nan"), "well_formed": 1.0}
    preds = predict(net, vocab, examples, mode, constrained, beam=beam)
    em = [float(list(p) == list(e.plan)) for (p, _), e in zip(preds, examples, strict=True)]
    f1 = [token_f1(p, e.plan) for (p, _), e in zip(preds, examples, strict=True)]
    out = {"n": len(examples), "em": sum(em) / len(em), "f1": sum(f1) / len(f1),
           "ppl": perplexity(net, vocab, examples, mode), "well_formed": sum(ok for _, ok in preds) / len(preds)}
    if by_family:
        for fam in sorted({e.family for e in examples}):
            idx = [i for i, e in enumerate(examples) if e.family == fam]
            out[f"em[{fam}]"] = sum(em[i] for i in idx) / len(idx)
    return out

"""The relevance stage: which listed objects a command's plan can name, read
before decoding a crowded list.

The generator decodes a short list almost perfectly and slips on a crowded
one.  With the checkpoint before this stage, lists of 60 objects scored EM
0.65 on toys, and 0.99 once the same lists were cut down to the objects
their plans name plus four others.  So a list of more than `APPLY_ABOVE`
distinct names is first scored object by object, on the network's own
encodings (E_obj pooled per object, with the command's lexical match), the
object's words and E_com's last state, by a small self-attention stack in
which every object sees every other (`layers.RelevanceNet`).  The objects
whose chance of being named is at least `THRESHOLD` are decoded, in list
order and with every occurrence, so the contract's list-order rules read
the same list less its clutter.  A false keep costs little (the generator
was trained with clutter); a false drop loses a behaviour, so the threshold
is low.  On 300 lists of 40 objects the shipped stage keeps 12 % of the
objects and every named one.

It is trained last, with everything else frozen (`train_relevance`), and it
is part of the checkpoint (`MemoryConfig.relevance`); a checkpoint without
it decodes every list whole.

User mode has a stage of its own (`MemoryConfig.user_relevance`): no
command tells the task there, so it reads E_hall's encodings and which
objects the user's part names (the user threw a toy: the other toys and the
boxes count).  The objects the user's part names are always kept, since the
generator is fed that part.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import torch
import torch.nn.functional as F
from torch import Tensor

from memory.layers import RelevanceNet
from memory.model import EpisodicNet
from memory.vocab import Vocab, collate, distinct

if TYPE_CHECKING:
    from memory.scoring import Example

#: Lists of up to this many distinct names are decoded whole: the generator
#: was trained mostly on such lists and is near perfect there (forty red arc
#: toys are one name, which the stage, never trained on such repeats, dropped).
APPLY_ABOVE = 12
#: An object is kept when the stage gives it at least this chance of being named.
THRESHOLD = 0.02
#: How much more a named object's loss weighs in training than clutter's.
POSITIVE_WEIGHT = 10.0
#: Examples scored at once.
BATCH = 256
#: Each mode's stage: its training phase's name in a checkpoint's history.
PHASES = {"command": "relevance", "hall": "user_relevance"}


def stage_of(net: EpisodicNet, mode: str) -> RelevanceNet | None:
    """The stage that cuts lists in `mode`: command mode's, user mode's
    ("hall"), or none (the zero vector, or a checkpoint without one)."""
    return {"command": net.relevance, "hall": net.user_relevance}.get(mode)


def _marks(chunk: Sequence[Example], width: int) -> Tensor:
    """(B, E): 1 where the example's prefix (the user's part) names the object."""
    rows = []
    for e in chunk:
        named = {n for b in e.prefix for n in (b.subject, b.object)}
        names = distinct(e.objects)
        rows.append([int(n in named) for n in names] + [0] * (width - len(names)))
    return torch.tensor(rows, dtype=torch.long)


#: entries, words, com_h, entry mask, marks (user mode only)
Inputs = tuple[Tensor, Tensor, Tensor, Tensor, Tensor | None]
#: one list's `Inputs`, unpadded: entries, words, com_h, marks
Row = tuple[Tensor, Tensor, Tensor, Tensor | None]


def _inputs(net: EpisodicNet, vocab: Vocab, chunk: Sequence[Example], mode: str) -> Inputs:
    """What the stage reads, from the rest of the network, fixed: entries
    (B, E, 2H), words (B, E, emb), com_h (B, 2H), entry mask (B, E) and, in
    user mode, marks (B, E) (None in command mode, whose stage has none)."""
    b = collate(vocab, [(e.command, e.objects, None) for e in chunk], net.cfg)
    was = net.training
    if was:  # `eval()` and `train()` walk every module: each call costs a long list's decoding a millisecond
        net.eval()
    with torch.no_grad():
        enc = net.encode_objects(b, mode)  # eval: its word vectors are `net.words` with no dropout
        words = torch.bmm(b["pool"], enc["obj_words"])  # (B, E, emb)
    if was:
        net.train()
    mask = b["entry_mask"]
    return enc["entries"], words, enc["com_h"], mask, _marks(chunk, mask.size(1)) if mode == "hall" else None


def _logits(net: EpisodicNet, vocab: Vocab, chunk: Sequence[Example], mode: str) -> tuple[Tensor, Tensor]:
    """(logits, entry mask), each (B, E)."""
    entries, words, com_h, mask, marks = _inputs(net, vocab, chunk, mode)
    return _apply(net, mode, entries, words, com_h, mask, marks), mask


def _apply(net: EpisodicNet, mode: str, entries: Tensor, words: Tensor, com_h: Tensor, mask: Tensor,
           marks: Tensor | None) -> Tensor:
    stage = stage_of(net, mode)
    assert stage is not None
    logits: Tensor = stage(entries, words, com_h, mask, marks)
    return logits


def _encoded(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], mode: str) -> list[Row]:
    """`_inputs` per example, unpadded (entries, words and marks cut to its
    distinct names), in input order: the rest of the network is frozen while
    a stage trains, so each list is encoded once for all its epochs."""
    out: dict[int, Row] = {}
    order = sorted(range(len(examples)), key=lambda i: len(examples[i].objects))  # little padding
    for start in range(0, len(order), BATCH):
        idx = order[start:start + BATCH]
        entries, words, com_h, mask, marks = _inputs(net, vocab, [examples[i] for i in idx], mode)
        for row, i in enumerate(idx):
            n = int(mask[row].sum())
            out[i] = (entries[row, :n], words[row, :n], com_h[row], None if marks is None else marks[row, :n])
    return [out[i] for i in range(len(examples))]  # every list, in input order


def _padded(rows: Sequence[Row]) -> Inputs:
    """A batch of `_encoded` rows: entries, words, com_h, entry mask, marks."""
    pad = torch.nn.utils.rnn.pad_sequence
    lengths = torch.tensor([len(r[0]) for r in rows])
    mask = torch.arange(int(lengths.max()))[None, :] < lengths[:, None]  # (B, E)
    marks = [r[3] for r in rows]
    return (pad([r[0] for r in rows], batch_first=True), pad([r[1] for r in rows], batch_first=True),
            torch.stack([r[2] for r in rows]), mask,
            None if any(m is None for m in marks) else pad([m for m in marks if m is not None], batch_first=True))


def _crowded(e: Example, above: int = APPLY_ABOVE) -> bool:
    return len(set(e.objects)) > above


def _named(e: Example) -> set[str]:
    return {n for b in (*e.prefix, *e.plan) for n in (b.subject, b.object)}


def _targets(chunk: Sequence[Example], width: int) -> Tensor:
    rows = []
    for e in chunk:
        named = _named(e)
        names = distinct(e.objects)
        rows.append([float(n in named) for n in names] + [0.0] * (width - len(names)))
    return torch.tensor(rows)  # (B, E)


def kept(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], threshold: float = THRESHOLD,
         above: int = APPLY_ABOVE, mode: str = "command") -> list[Example]:
    """`examples` with each list of more than `above` distinct names cut to
    the objects `mode`'s stage keeps and those the prefix names (every
    occurrence, in list order); unchanged without a stage.  A list the
    stage would empty is kept whole."""
    if stage_of(net, mode) is None:
        return list(examples)
    out = list(examples)
    long = [i for i, e in enumerate(examples) if _crowded(e, above)]
    with torch.inference_mode():
        for start in range(0, len(long), BATCH):
            idx = long[start:start + BATCH]
            logits, mask = _logits(net, vocab, [examples[i] for i in idx], mode)
            keep = (torch.sigmoid(logits) >= threshold) & mask
            for row, i in zip(keep.tolist(), idx, strict=True):
                e = examples[i]
                chosen = {n for n, k in zip(distinct(e.objects), row, strict=False) if k}
                if chosen:
                    chosen |= {n for b in e.prefix for n in (b.subject, b.object)}
                objects = tuple(o for o in e.objects if o in chosen)
                if objects:
                    out[i] = replace(e, objects=objects)
    return out


def recall(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example], threshold: float = THRESHOLD,
           above: int = APPLY_ABOVE, mode: str = "command") -> dict[str, float]:
    """Over the lists `mode`'s stage cuts: the share whose every named
    object is kept (`lists`), and the share of their objects kept (`kept`)."""
    long = [e for e in examples if _crowded(e, above)]
    cut = kept(net, vocab, long, threshold, above, mode)
    whole = sum(set(_named(e)) - {"table", "button"} <= set(c.objects) for e, c in zip(long, cut, strict=True))
    share = sum(len(c.objects) for c in cut) / max(1, sum(len(e.objects) for e in long))
    return {"n": len(long), "lists": whole / max(1, len(long)), "kept": share}


def train_relevance(net: EpisodicNet, vocab: Vocab, train_set: Sequence[Example], epochs: int, lr: float,
                    batch: int, rng: random.Random, batches: Callable[[Sequence[Example], int, random.Random],
                                                                      list[list[Example]]],
                    mode: str = "command") -> list[dict[str, Any]]:
    """Only `mode`'s stage learns (binary cross-entropy per object), on the
    training pairs whose lists it will cut (in user mode, each with the
    user's part as its prefix); the rest of the network stays exactly as it
    was.  Named objects weigh `POSITIVE_WEIGHT` times more, since a drop
    costs a behaviour and a keep little."""
    stage = stage_of(net, mode)
    if stage is None or epochs <= 0:
        return []
    train_set = [e for e in train_set if _crowded(e)]
    if not train_set:
        return []
    encoded = dict(zip(map(id, train_set), _encoded(net, vocab, train_set, mode), strict=True))
    opt = torch.optim.Adam(stage.parameters(), lr=lr)
    steps = epochs * max(1, len(train_set) // batch)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 0.5 * (1 + math.cos(math.pi * min(1.0, step / steps))))
    history = []
    start = time.perf_counter()
    for epoch in range(1, epochs + 1):
        stage.train()
        total, n = 0.0, 0
        for chunk in batches(train_set, batch, rng):
            entries, words, com_h, mask, marks = _padded([encoded[id(e)] for e in chunk])
            logits = _apply(net, mode, entries, words, com_h, mask, marks)
            target = _targets(chunk, logits.size(1))
            weight = mask.float() * (1.0 + (POSITIVE_WEIGHT - 1.0) * target)
            loss = F.binary_cross_entropy_with_logits(logits, target, weight=weight, reduction="sum") / mask.sum()
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            sched.step()
            total, n = total + loss.item() * len(chunk), n + len(chunk)
        stage.eval()
        history.append({"epoch": epoch, "phase": PHASES[mode], "relevance_loss": total / n,
                        "elapsed_s": time.perf_counter() - start})
        print(f"{PHASES[mode].replace('_', ' ')} epoch {epoch}: loss {total / n:.4f}", flush=True)
    return history

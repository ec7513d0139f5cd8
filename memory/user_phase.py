"""User mode's training: what a user who says nothing means, and the
user phase, which trains E_hall (or the generator) on it through the rest
of the network, on the lists user mode's relevance stage cuts.

`train.train` runs the user phase and user mode's stage in rounds
(`TrainConfig.user_rounds`): each round trains E_hall on the lists the
stage cut last, then the stage again on E_hall as it became.  The shipped
checkpoint had three rounds (`docs/memory.md`).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from itertools import zip_longest
from typing import TYPE_CHECKING, Any

import torch

from core.language import Behaviour, split_parts
from memory.dataset import another_drink, user_mode_pairs
from memory.model import EpisodicNet
from memory.relevance import kept
from memory.rules import Intent, plan_for
from memory.scoring import Example
from memory.vocab import Vocab, collate

if TYPE_CHECKING:
    from memory.train import TrainConfig


def unspoken_plan(e: Example) -> tuple[Behaviour, ...]:
    """The plan a user who says nothing means: where the family's words only
    choose objects (tidy: "the salt and the fanta"), the rules' plan with
    nothing named at the place the user goes to (Experiment 2: the cereal and
    the milk to the tray); elsewhere the pair's own plan."""
    if e.family != "tidy" or not e.plan:
        return e.plan
    place = next((b.object for b in e.plan if b.verb == "move"), None)
    return tuple(plan_for("tidy", e.objects, Intent(place=place)))


def settled(e: Example) -> bool:
    """Whether the objects tell what an unspoken intention means: where a
    drink on request lists other drinks beside the one its command named,
    only the command's words chose, and E_hall, which hears none, would
    learn a guess (one that takes the pepper for the drink in Experiment 3)."""
    return e.family != "drink on request" or not any(another_drink(o, e.plan) for o in e.objects)


def unspoken_pairs(train_set: Sequence[Example], seed: int) -> list[Example]:
    """What user mode trains on: the first half of the training pairs and a
    tenth as many pairs of its own (`dataset.user_mode_pairs`, whose lists
    serve E_hall only: command mode keeps the splits' tables), less those
    whose objects do not settle an unspoken intention (`settled`)."""
    extra = [Example(p.command, p.objects, p.plan, p.family) for p in user_mode_pairs(len(train_set) // 10, seed + 7)]
    return [e for e in [*train_set[:len(train_set) // 2], *extra] if settled(e)]


def as_user_mode_reads(net: EpisodicNet, vocab: Vocab, examples: Sequence[Example]) -> list[Example]:
    """Each list as user mode decodes it, the plan's first part the user's:
    cut by the user-mode relevance stage where the network has one (an
    untrained stage keeps every object), so that E_hall learns on the lists
    it will be given."""
    users = [Example(e.command, e.objects, (), e.family, tuple((split_parts(unspoken_plan(e)) or [()])[0]))
             for e in examples]
    cut = kept(net, vocab, users, mode="hall")
    out = []
    for e, c in zip(examples, cut, strict=True):
        # what the plan names stays, where the stage dropped it: a plan cannot be taught over a list that
        # lacks its objects (the stage keeps them in nearly every list, not in all)
        keep = set(c.objects) | {n for b in (*e.plan, *unspoken_plan(e)) for n in (b.subject, b.object)}
        out.append(replace(e, objects=tuple(o for o in e.objects if o in keep)))
    return out


def train_user(net: EpisodicNet, vocab: Vocab, train_set: Sequence[Example], unspoken: Sequence[Example],
               cfg: TrainConfig, rng: random.Random, start: float,
               batches: Callable[[Sequence[Example], int, random.Random], list[list[Example]]]) -> list[dict[str, Any]]:
    """With E_hall in E_com's place, whole plans (the user's part
    teacher-forced like any prefix) of what an unspoken intention means
    (`unspoken_plan`) on the pairs `unspoken` (`unspoken_pairs`), each list
    as user mode's stage cuts it now.  `user_tunes="hall"` trains E_hall
    alone through the fixed generator, so command mode stays exactly as
    phase 1 left it; "generator" tunes the generator instead, E_com batches
    taking turns.  Returns the epochs' history rows."""
    if cfg.user_epochs <= 0:
        return []
    if cfg.user_tunes not in ("hall", "generator"):
        raise ValueError(f"user_tunes: expected 'hall' or 'generator', got {cfg.user_tunes!r}")
    if cfg.user_tunes == "hall":
        tuned = [*net.e_hall.parameters(), *(net.hall_named_head.parameters() if net.cfg.hall_named else [])]
    else:
        tuned = [*net.cell.parameters(), *net.out.parameters(), *net.fixed.parameters(), *net.ptr_out.parameters(),
                 *net.att_com.parameters(), *net.init.parameters(),
                 *(net.att_ent.parameters() if net.att_ent is not None else [])]
    for p in net.parameters():
        p.requires_grad_(False)
    for p in tuned:
        p.requires_grad_(True)
    opt = torch.optim.Adam(tuned, lr=cfg.user_lr)
    half = len(train_set) // 2  # E_hall's share; with "generator", E_com batches take the rest
    reads = as_user_mode_reads(net, vocab, unspoken)
    per_epoch = math.ceil(len(reads) / cfg.batch)
    if cfg.user_tunes == "generator":
        per_epoch += math.ceil((len(train_set) - half) / cfg.batch)
    steps = cfg.user_epochs * per_epoch
    # annealed to zero, as the main phase: a fine-tune that ends at full rate
    # leaves the network where its last batches pushed it
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 0.5 * (1 + math.cos(math.pi * min(1.0, step / steps))))
    history: list[dict[str, Any]] = []
    for epoch in range(1, cfg.user_epochs + 1):
        net.train()
        total, n = 0.0, 0
        hall = [("hall", c) for c in batches(reads, cfg.batch, rng)]
        com = [("command", c) for c in batches(train_set[half:], cfg.batch, rng)] if cfg.user_tunes == "generator" else []
        for mode, chunk in (s for pair in zip_longest(hall, com) for s in pair if s is not None):
            batch = collate(vocab, [(e.command, e.objects, unspoken_plan(e) if mode == "hall" else e.plan)
                                    for e in chunk], net.cfg)
            _, loss = net(batch, mode=mode)
            assert loss is not None
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(tuned, 1.0)
            opt.step()
            sched.step()
            if mode == "hall":
                total, n = total + loss.item() * len(chunk), n + len(chunk)
        history.append({"epoch": epoch, "phase": "user", "train_loss_hall": total / n,
                        "elapsed_s": time.perf_counter() - start})
        print(f"user epoch {epoch}: loss with E_hall {total / n:.4f}", flush=True)
    for p in net.parameters():
        p.requires_grad_(True)
    return history

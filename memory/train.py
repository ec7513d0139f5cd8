"""Training the episodic memory: the main network, then E_hall.

    python -m memory.train --data data --out memory/checkpoints/episodic.pt [--epochs 12] [--seed 0]

Phase 1 trains encoders and generator on (command, objects) -> plan,
keeping the best epoch by exact match on a validation slice of the training
data (early stopping after `patience` epochs without gain).  Phase 2
freezes them and trains E_hall on Eq. (4).  Phase 3 (`--user-epochs`)
fine-tunes the generator on E_hall with user prefixes; the paper swaps
E_hall in without it, and `eval` reports both.
"""

from __future__ import annotations

import argparse
import math
import random
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from memory import checkpoint
from memory.dataset import read_pairs, write_splits
from memory.language import parse_sequence
from memory.model import EpisodicNet, MemoryConfig
from memory.scoring import Example, evaluate, user_examples
from memory.vocab import Vocab, collate


@dataclass
class TrainConfig:
    data: Path = Path("data")
    out: Path = checkpoint.DEFAULT_CHECKPOINT
    epochs: int = 12
    hall_epochs: int = 4
    user_epochs: int = 2
    batch: int = 64
    lr: float = 3e-3
    seed: int = 0
    patience: int = 3
    limit: int | None = None  # use only this many training pairs (CI's tiny run)
    val: int = 2000
    threads: int = 2
    history: list[dict[str, Any]] = field(default_factory=list)


def load_examples(path: Path, limit: int | None = None) -> list[Example]:
    rows = read_pairs(path)[:limit]
    return [Example(c, tuple(o), tuple(parse_sequence(p, o)), f) for c, o, p, f in rows]


def batches(examples: Sequence[Example], size: int, rng: random.Random) -> list[list[Example]]:
    order = list(examples)
    rng.shuffle(order)
    order.sort(key=lambda e: len(e.plan))  # similar lengths together, then shuffle the batches
    chunks = [order[i:i + size] for i in range(0, len(order), size)]
    rng.shuffle(chunks)
    return chunks


def train(cfg: TrainConfig) -> dict[str, Any]:
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = random.Random(cfg.seed)
    if not (cfg.data / "train.tsv").exists():
        write_splits(cfg.data, seed=cfg.seed)
    examples = load_examples(cfg.data / "train.tsv", cfg.limit)
    val, train_set = examples[: min(cfg.val, len(examples) // 10)], examples[min(cfg.val, len(examples) // 10):]
    vocab = Vocab.build([e.command for e in train_set])
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab)))
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    best, bad, start = -1.0, 0, time.perf_counter()
    for epoch in range(1, cfg.epochs + 1):
        net.train()
        total, n = 0.0, 0
        bar = tqdm(batches(train_set, cfg.batch, rng), desc=f"epoch {epoch}", leave=False, mininterval=2, disable=None)
        for chunk in bar:
            batch = collate(vocab, [(e.command, e.objects, e.plan) for e in chunk])
            _, loss = net(batch)
            assert loss is not None
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            total, n = total + loss.item() * len(chunk), n + len(chunk)
            bar.set_postfix(loss=f"{total / n:.4f}")
        scores = evaluate(net, vocab, val)
        row = {"epoch": epoch, "phase": "main", "train_loss": total / n, "train_ppl": math.exp(total / n),
               **{f"val_{k}": v for k, v in scores.items()}, "elapsed_s": time.perf_counter() - start}
        cfg.history.append(row)
        print(f"epoch {epoch}: loss {row['train_loss']:.4f} val EM {scores['em']:.4f} F1 {scores['f1']:.4f} "
              f"ppl {scores['ppl']:.3f} ({row['elapsed_s']:.0f} s)", flush=True)
        if scores["em"] > best:
            best, bad = scores["em"], 0
            checkpoint.save(cfg.out, net, vocab, {"val": scores, "history": cfg.history})
        else:
            bad += 1
            if bad >= cfg.patience:
                print(f"early stop: no gain for {cfg.patience} epochs")
                break
    net, vocab, _ = checkpoint.load(cfg.out)
    _train_hall(net, vocab, train_set, cfg, rng, start)
    _train_user(net, vocab, train_set, cfg, rng, start)
    metrics: dict[str, Any] = {"val": evaluate(net, vocab, val),
               "val_user": evaluate(net, vocab, user_examples(val), mode="hall"),
               "history": cfg.history, "train_s": time.perf_counter() - start}
    checkpoint.save(cfg.out, net, vocab, metrics)
    return metrics


def _train_hall(net: EpisodicNet, vocab: Vocab, train_set: list[Example], cfg: TrainConfig,
                rng: random.Random, start: float) -> None:
    """Eq. (4): only E_hall learns, to reproduce E_com's last state."""
    for p in net.parameters():
        p.requires_grad_(False)
    for p in net.e_hall.parameters():
        p.requires_grad_(True)
    opt = torch.optim.Adam(net.e_hall.parameters(), lr=cfg.lr)
    net.train()
    for epoch in range(1, cfg.hall_epochs + 1):
        total, n = 0.0, 0
        for chunk in batches(train_set, cfg.batch, rng):
            loss = net.hall_loss(collate(vocab, [(e.command, e.objects, None) for e in chunk]))
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            total, n = total + loss.item() * len(chunk), n + len(chunk)
        cfg.history.append({"epoch": epoch, "phase": "hall", "hall_loss": total / n,
                            "elapsed_s": time.perf_counter() - start})
        print(f"hall epoch {epoch}: Euclidean loss {total / n:.4f}", flush=True)
    for p in net.parameters():
        p.requires_grad_(True)


def _train_user(net: EpisodicNet, vocab: Vocab, train_set: list[Example], cfg: TrainConfig,
                rng: random.Random, start: float) -> None:
    """The generator, with E_hall in E_com's place, on whole plans (the user's
    part teacher-forced like any prefix).  E_hall and E_obj stay fixed."""
    if cfg.user_epochs <= 0:
        return
    tuned = [*net.cell.parameters(), *net.out.parameters(), *net.fixed.parameters(), *net.ptr_out.parameters(),
             *net.att_com.parameters(), *net.init.parameters()]
    opt = torch.optim.Adam(tuned, lr=cfg.lr / 4)
    for epoch in range(1, cfg.user_epochs + 1):
        net.train()
        total, n = 0.0, 0
        for chunk in batches(train_set, cfg.batch, rng):
            batch = collate(vocab, [(e.command, e.objects, e.plan) for e in chunk])
            _, loss_hall = net(batch, mode="hall")
            _, loss_com = net(batch, mode="command")  # keep command mode as good as it was
            assert loss_hall is not None and loss_com is not None
            loss = loss_hall + loss_com
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(tuned, 1.0)
            opt.step()
            total, n = total + loss_hall.item() * len(chunk), n + len(chunk)
        cfg.history.append({"epoch": epoch, "phase": "user", "train_loss_hall": total / n,
                            "elapsed_s": time.perf_counter() - start})
        print(f"user epoch {epoch}: loss with E_hall {total / n:.4f}", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Train the episodic memory.")
    ap.add_argument("--data", type=Path, default=Path("data"))
    ap.add_argument("--out", type=Path, default=checkpoint.DEFAULT_CHECKPOINT)
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--hall-epochs", type=int, default=4)
    ap.add_argument("--user-epochs", type=int, default=2)
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batch", type=int, default=64)
    args = ap.parse_args(argv)
    cfg = TrainConfig(data=args.data, out=args.out, epochs=args.epochs, hall_epochs=args.hall_epochs,
                      user_epochs=args.user_epochs, limit=args.limit, seed=args.seed, batch=args.batch)
    metrics = train(cfg)
    print(f"val EM {metrics['val']['em']:.4f}, user-mode EM {metrics['val_user']['em']:.4f}, "
          f"{metrics['train_s']:.0f} s -> {cfg.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


"""Training the episodic memory: the main network, then E_hall.

    python -m memory.train --data data --out memory/checkpoints/episodic.pt [--epochs 5] [--seed 0]

Phase 1 trains encoders and generator on (command, objects) -> plan with
a one-cycle learning rate (warm up, then anneal to zero over `epochs`),
keeping the best epoch by exact match on a validation slice of the training
data (early stopping after `patience` epochs without gain).  Phase 2
freezes them and trains E_hall on Eq. (4).  Phase 3 (`--user-epochs`,
`memory/user_phase.py`) goes on training E_hall alone, now through the
fixed generator on whole plans with user prefixes, so that what it
hallucinates is what the generator needs to continue the user (Eq. (4)
alone leaves it close to E_com's state but not close enough for exact
continuations); command mode stays exactly as phase 1 left it.
`--user-tunes generator` tunes the generator instead, E_com batches taking
turns; the paper swaps E_hall in after phase 2, and `eval` reports both.
Then the relevance stages (`memory/relevance.py`); `--user-rounds` repeats
the user phase and user mode's stage, each on what the other became.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import os
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from core.cli_types import OneLineParser, int_in, positive_float, seed_arg
from core.errors import BehaviourError, clip
from core.language import parse_sequence
from core.paths import writable_file
from memory import checkpoint
from memory.checkpoint import CheckpointError
from memory.config import MemoryConfig
from memory.dataset import write_splits
from memory.model import EpisodicNet
from memory.relevance import train_relevance
from memory.resume import read_resume, rng_list, rng_state, state_path
from memory.scoring import Example, evaluate, user_examples
from memory.splitfiles import DatasetError, dataset_folder, read_pairs
from memory.user_phase import train_user, unspoken_pairs, unspoken_plan
from memory.vocab import Vocab, collate

#: Where training writes unless told: never over the shipped checkpoint
#: (`--out memory/checkpoints/episodic.pt` replaces it on purpose).
DEFAULT_OUT = Path("runs") / "memory" / "episodic.pt"


@dataclass
class TrainConfig:
    data: Path = Path("data")
    out: Path = field(default_factory=lambda: DEFAULT_OUT)
    epochs: int = 5
    hall_epochs: int = 1
    user_epochs: int = 4
    batch: int = 128
    lr: float = 4e-3
    hall_lr: float = 3e-3
    user_lr: float = 3e-3
    #: what the user phase trains: "hall" (E_hall alone) or "generator"
    user_tunes: str = "hall"
    seed: int = 0
    patience: int = 3
    cell: str = "gru"
    #: Start the word embedding from MiniLM's vectors (memory/pretrained.py).
    pretrained: bool = False
    coverage_attention: bool = False
    lexical_match: bool = True
    modifier_match: bool = True
    unserved_pool: bool = False
    unspoken_unnamed: bool = True
    occurrence_keys: bool = False
    order_rank: bool = True
    waiting_max: bool = True
    hall_named: bool = True
    table_named: bool = True
    relevance: bool = True
    relevance_epochs: int = 8
    relevance_lr: float = 2e-3
    user_relevance: bool = True
    user_relevance_epochs: int = 24
    #: rounds of the user phase and user mode's stage (`memory/user_phase.py`): the shipped checkpoint had 3
    user_rounds: int = 1
    limit: int | None = None  # use only this many training pairs (CI's tiny run)
    val: int = 2000
    threads: int = 2
    resume: bool = False
    #: Fine-tune: start from this checkpoint's weights and vocabulary.
    init: Path | None = None
    history: list[dict[str, Any]] = field(default_factory=list)


def load_examples(path: Path, limit: int | None = None) -> list[Example]:
    examples = []
    for n, (c, o, p, f) in enumerate(read_pairs(path)[:limit], 1):
        try:
            plan = tuple(parse_sequence(p, o))
        except BehaviourError as exc:
            raise DatasetError(f"{path}:{n}", "plan", str(exc)) from None
        examples.append(Example(c, tuple(o), plan, f))
    return examples


def batches(examples: Sequence[Example], size: int, rng: random.Random) -> list[list[Example]]:
    order = list(examples)
    rng.shuffle(order)
    # similar plan and list lengths together (a batch pads to its longest list: one crowded table in
    # it would cost every pair its size), then shuffle the batches
    order.sort(key=lambda e: (len(e.plan), len(e.objects)))
    chunks = [order[i:i + size] for i in range(0, len(order), size)]
    rng.shuffle(chunks)
    return chunks


def train(cfg: TrainConfig, init: tuple[EpisodicNet, Vocab, dict[str, Any]] | None = None) -> dict[str, Any]:
    """All three phases; under `torchrun` the main phase is data-parallel
    (DDP over gloo) and rank 0 alone then trains E_hall and writes files.
    `init` is `cfg.init` already loaded (`main` checks it before anything)."""
    world, rank = int(os.environ.get("WORLD_SIZE", "1")), int(os.environ.get("RANK", "0"))
    torch.manual_seed(cfg.seed)
    rng = random.Random(cfg.seed)
    # the files given are read before any data is written or trained on: a bad one is said at once
    if init is None and cfg.init is not None:
        init = checkpoint.load(cfg.init)
    if cfg.resume and state_path(cfg.out).exists():
        read_resume(state_path(cfg.out))
    if rank == 0 and not (cfg.data / "train.tsv").exists():
        write_splits(cfg.data, seed=cfg.seed)
    if world > 1:
        dist.init_process_group("gloo")
        dist.barrier()  # the data exists for every rank
    examples = load_examples(cfg.data / "train.tsv", cfg.limit)
    n_val = min(cfg.val, len(examples) // 10)
    val, train_set = examples[:n_val], examples[n_val:]
    if not train_set:
        raise DatasetError(str(cfg.data / "train.tsv"), "", "expected training pairs, got none")
    init_net = None
    if init is not None:
        init_net, vocab, init_payload = init
        init_net = grown(init_net, cfg)
        # the curves go on from the phases that made the starting point, less those trained again
        again = {"hall": cfg.hall_epochs, "user": cfg.user_epochs, "relevance": cfg.relevance_epochs,
                 "user_relevance": cfg.user_relevance_epochs}
        cfg.history[:] = [h for h in init_payload.get("metrics", {}).get("history", []) if not again.get(h.get("phase"))]
    else:
        vocab = Vocab.build([e.command for e in train_set])
    start = time.perf_counter()
    net = _train_main(cfg, vocab, train_set, val, rng, start, world, rank, init_net)
    # a resumed run that never beat its best keeps what it has; with no main epochs the starting point is the best
    if rank == 0 and (not cfg.out.exists() or not cfg.epochs):
        checkpoint.save(cfg.out, net, vocab, {"history": cfg.history})
    if world > 1:
        dist.destroy_process_group()
        if rank != 0:
            return {}
    net, vocab, _ = checkpoint.load(cfg.out)
    _train_hall(net, vocab, train_set, cfg, rng, start)
    unspoken = unspoken_pairs(train_set, cfg.seed)
    user_parts = user_examples([replace(e, plan=unspoken_plan(e)) for e in unspoken])
    for round_ in range(1, cfg.user_rounds + 1):  # E_hall on the lists user mode's stage cuts, then the stage again
        rows = train_user(net, vocab, train_set, unspoken, cfg, rng, start, batches)
        if round_ == 1:
            rows += train_relevance(net, vocab, train_set, cfg.relevance_epochs, cfg.relevance_lr, cfg.batch, rng,
                                    batches)
        rows += train_relevance(net, vocab, user_parts, cfg.user_relevance_epochs, cfg.relevance_lr, cfg.batch,
                                rng, batches, mode="hall")
        cfg.history += [r | {"round": round_} if r.get("phase") in ("user", "user_relevance") else r for r in rows]
    metrics: dict[str, Any] = {"val": evaluate(net, vocab, val), "embeddings": "minilm" if cfg.pretrained else "trained",
                               "val_user": evaluate(net, vocab, user_examples(val), mode="hall"),
                               "history": cfg.history, "train_s": time.perf_counter() - start, "world_size": world}
    checkpoint.save(cfg.out, net, vocab, metrics)
    return metrics


def one_cycle(total: int, warmup: float = 0.15) -> Callable[[int], float]:
    """The learning rate's factor at each step, as torch's OneCycleLR: from
    1/25 up to 1 over the first `warmup` share, then down to nearly zero at
    `total`, both along a cosine.  A function of the step alone, so a resumed
    run with more epochs re-plans the rest."""
    peak, low, end = max(1.0, warmup * (total + 1) - 1), 0.04, 0.04 / 1e4

    def factor(step: int) -> float:
        if step <= peak:
            return low + (1 - low) * (1 - math.cos(math.pi * step / peak)) / 2
        done = min(1.0, (step - peak) / max(1.0, total - peak))
        return end + (1 - end) * (1 + math.cos(math.pi * done)) / 2

    return factor


#: The network's switches that training passes on to `MemoryConfig` as they are
MODEL_FEATURES = ("coverage_attention", "lexical_match", "modifier_match", "unserved_pool", "unspoken_unnamed",
                  "occurrence_keys", "order_rank", "waiting_max", "hall_named", "table_named", "relevance",
                  "user_relevance")

#: Features a trained network can gain (their weights start at zero): the
#: modules each one adds
GROWABLE: dict[str, tuple[str, ...]] = {
    "lexical_match": ("match_first", "match_all", "unserved"), "modifier_match": ("match_modifier",),
    "unserved_pool": ("pool_unserved",), "occurrence_keys": ("occurrence",), "order_rank": ("order",),
    "waiting_max": ("waiting_in", "waiting_out"), "hall_named": ("hall_named_head",),
    "table_named": ("table_match",), "relevance": ("relevance",), "user_relevance": ("user_relevance",),
}


def grown(net: EpisodicNet, cfg: TrainConfig) -> EpisodicNet:
    """`net` with the growable features `cfg` asks for and it lacks; they
    start at zero, so it computes what it did until fine-tuning moves them."""
    wanted = {k: bool(getattr(cfg, k)) for k in GROWABLE}
    wanted["modifier_match"] &= cfg.lexical_match
    add = {k for k, on in wanted.items() if on and not getattr(net.cfg, k)}
    unnamed = cfg.lexical_match and cfg.unspoken_unnamed  # no weights of its own: how user mode reads them
    if not add and net.cfg.unspoken_unnamed == unnamed:
        return net
    switched_on: dict[str, Any] = dict.fromkeys(add, True)
    out = EpisodicNet(replace(net.cfg, **switched_on, unspoken_unnamed=unnamed))
    missing, unexpected = out.load_state_dict(net.state_dict(), strict=False)
    allowed = {m for k in add for m in GROWABLE[k]}
    assert not unexpected and all(k.split(".")[0] in allowed for k in missing)
    return out


def _train_main(cfg: TrainConfig, vocab: Vocab, train_set: list[Example], val: list[Example], rng: random.Random,
                start: float, world: int, rank: int, init: EpisodicNet | None = None) -> EpisodicNet:
    """Phase 1, keeping the best epoch on `cfg.out`; resumable from the
    `.resume.pt` file written after every epoch; fine-tunes `init` if given."""
    features = {k: getattr(cfg, k) for k in MODEL_FEATURES}
    net = init if init is not None else EpisodicNet(MemoryConfig(vocab_size=len(vocab), cell=cfg.cell, **features))
    if cfg.pretrained and init is None:
        from memory.pretrained import initial_embedding

        weights, found = initial_embedding(vocab.words, net.cfg.emb)
        found[0] = False  # <pad> stays zero
        with torch.no_grad():
            net.embed.weight[found] = weights[found]
        print(f"embedding: MiniLM vectors for {int(found.sum())} of {len(vocab)} words", flush=True)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, one_cycle(cfg.epochs * max(1, len(train_set) // cfg.batch // world)))
    first, best, bad = 1, -1.0, 0
    before = len(cfg.history)  # main epochs of the checkpoint being fine-tuned
    state_file = state_path(cfg.out)
    if cfg.resume and state_file.exists():
        state = read_resume(state_file)
        try:
            net.load_state_dict(state["model"])
            opt.load_state_dict(state["optimizer"])
            sched.load_state_dict(state["schedule"])
            first, best, bad = int(state["epoch"]) + 1, float(state["best"]), int(state["bad"])
            cfg.history[:] = list(state["history"])
            rng.setstate(rng_state(state["rng"]))
        except (KeyError, IndexError, TypeError, ValueError, RuntimeError) as exc:
            raise CheckpointError(str(state_file), "", f"expected the resume state of this training ({clip(str(exc), 160)}); "
                                                       "delete the file to start afresh") from None
        print(f"resuming after epoch {first - 1} (best EM {best:.4f})", flush=True)
    # E_hall learns in its own phase: its parameters get no gradient here
    model: Any = DistributedDataParallel(net, find_unused_parameters=True) if world > 1 else net
    for epoch in range(first, cfg.epochs + 1):
        net.train()
        total, n = 0.0, 0
        chunks = batches(train_set, cfg.batch, rng)
        chunks = chunks[: len(chunks) // world * world][rank::world]  # equal shares, or DDP would wait forever
        bar = tqdm(chunks, desc=f"epoch {epoch}", leave=False, mininterval=2, disable=None if rank == 0 else True)
        for chunk in bar:
            batch = collate(vocab, [(e.command, e.objects, e.plan) for e in chunk], net.cfg)
            _, loss = model(batch)
            assert loss is not None
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            sched.step()
            total, n = total + loss.item() * len(chunk), n + len(chunk)
            bar.set_postfix(loss=f"{total / n:.4f}")
        stop = torch.zeros(1)
        if rank == 0:
            scores = evaluate(net, vocab, val)
            row = {"epoch": before + epoch, "phase": "main", "init": cfg.init is not None, "train_loss": total / n,
                   "train_ppl": math.exp(total / n),
                   **{f"val_{k}": v for k, v in scores.items()}, "elapsed_s": time.perf_counter() - start}
            cfg.history.append(row)
            print(f"epoch {epoch}: loss {row['train_loss']:.4f} val EM {scores['em']:.4f} F1 {scores['f1']:.4f} "
                  f"ppl {scores['ppl']:.3f} ({row['elapsed_s']:.0f} s)", flush=True)
            if scores["em"] > best:
                best, bad = scores["em"], 0
                checkpoint.save(cfg.out, net, vocab, {"val": scores, "history": cfg.history})
            else:
                bad += 1
            torch.save({"model": net.state_dict(), "optimizer": opt.state_dict(), "schedule": sched.state_dict(),
                        "epoch": epoch, "best": best,
                        "bad": bad, "history": cfg.history, "rng": rng_list(rng.getstate())}, state_file)
            if bad >= cfg.patience:
                print(f"early stop: no gain for {cfg.patience} epochs", flush=True)
                stop[0] = 1.0
        if world > 1:
            dist.broadcast(stop, src=0)
        if stop.item():
            break
    return net


def _train_hall(net: EpisodicNet, vocab: Vocab, train_set: list[Example], cfg: TrainConfig,
                rng: random.Random, start: float) -> None:
    """Eq. (4): only E_hall learns, to reproduce E_com's last state."""
    for p in net.parameters():
        p.requires_grad_(False)
    for p in net.e_hall.parameters():
        p.requires_grad_(True)
    opt = torch.optim.Adam(net.e_hall.parameters(), lr=cfg.hall_lr)
    net.train()
    for epoch in range(1, cfg.hall_epochs + 1):
        total, n = 0.0, 0
        for chunk in batches(train_set, cfg.batch, rng):
            loss = net.hall_loss(collate(vocab, [(e.command, e.objects, None) for e in chunk], net.cfg))
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            total, n = total + loss.item() * len(chunk), n + len(chunk)
        cfg.history.append({"epoch": epoch, "phase": "hall", "hall_loss": total / n,
                            "elapsed_s": time.perf_counter() - start})
        print(f"hall epoch {epoch}: Euclidean loss {total / n:.4f}", flush=True)
    for p in net.parameters():
        p.requires_grad_(True)


def keep_freed_memory() -> bool:
    """Ask glibc to keep freed memory in the heap: a teacher-forced batch's
    temporaries are tens of MB, and by default each goes back to the kernel
    and faults in again zeroed (on 40 batches, 5.4 s of system time against
    0.8 s).  False where there is no glibc."""
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(libc.mallopt(m_mmap_threshold, 1 << 30) and libc.mallopt(m_trim_threshold, 1 << 31))


def main(argv: Sequence[str] | None = None) -> int:
    ap = OneLineParser(prog="bt-exec memory train", description="Train the episodic memory.")
    ap.add_argument("--data", type=Path, default=Path("data"))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"checkpoint to write (default {DEFAULT_OUT}; the shipped one only when named)")
    ap.add_argument("--epochs", type=int_in(0, 1000), default=TrainConfig.epochs,
                    help="main epochs (0 with --init: train only the later phases)")
    ap.add_argument("--hall-epochs", type=int_in(0, 1000), default=TrainConfig.hall_epochs)
    ap.add_argument("--user-epochs", type=int_in(0, 1000), default=TrainConfig.user_epochs)
    ap.add_argument("--cell", choices=("gru", "lstm", "sru"), default="gru")
    ap.add_argument("--pretrained", action="store_true", help="start the word embedding from MiniLM's vectors")
    ap.add_argument("--coverage-attention", action="store_true", help="attend over the objects with their coverage")
    ap.add_argument("--lexical-match", action=argparse.BooleanOptionalAction, default=True,
                    help="tell each object how well the command names it (default: on)")
    ap.add_argument("--modifier-match", action=argparse.BooleanOptionalAction, default=True,
                    help="with lexical match, also how well it names the object's modifiers (default: on)")
    ap.add_argument("--unserved-pool", action=argparse.BooleanOptionalAction, default=TrainConfig.unserved_pool,
                    help="feed every step the sum of the objects not served yet")
    ap.add_argument("--unspoken-unnamed", action=argparse.BooleanOptionalAction, default=TrainConfig.unspoken_unnamed,
                    help="in user mode, give every object the match features of a command naming none of it "
                         "(default: on)")
    ap.add_argument("--occurrence-keys", action=argparse.BooleanOptionalAction, default=TrainConfig.occurrence_keys,
                    help="key each object by its next unserved occurrence in the list as well")
    ap.add_argument("--waiting-max", action=argparse.BooleanOptionalAction, default=TrainConfig.waiting_max,
                    help="feed every step a max over the objects not served yet (default: on)")
    ap.add_argument("--hall-named", action=argparse.BooleanOptionalAction, default=TrainConfig.hall_named,
                    help="E_hall also imagines how a command would name each object (default: on)")
    ap.add_argument("--table-named", action=argparse.BooleanOptionalAction, default=TrainConfig.table_named,
                    help="tell every step how well the command names the table (default: on)")
    ap.add_argument("--order-rank", action=argparse.BooleanOptionalAction, default=TrainConfig.order_rank,
                    help="key each object by the list-order rank of its next unserved occurrence (default: on)")
    ap.add_argument("--relevance", action=argparse.BooleanOptionalAction, default=TrainConfig.relevance,
                    help="a relevance stage before decoding long lists (default: on)")
    ap.add_argument("--relevance-epochs", type=int_in(0, 1000), default=TrainConfig.relevance_epochs)
    ap.add_argument("--user-relevance", action=argparse.BooleanOptionalAction, default=TrainConfig.user_relevance,
                    help="a relevance stage before decoding long lists in user mode (default: on)")
    ap.add_argument("--user-relevance-epochs", type=int_in(0, 1000), default=TrainConfig.user_relevance_epochs)
    ap.add_argument("--user-rounds", type=int_in(1, 100), default=TrainConfig.user_rounds,
                    help="rounds of the user phase, each on the lists user mode's stage cut, then the stage again")
    ap.add_argument("--limit", type=int_in(1), default=None)
    ap.add_argument("--threads", type=int_in(1, 256), default=TrainConfig.threads,
                    help="torch threads (per process under torchrun); 1 where another job holds a core")
    ap.add_argument("--seed", type=seed_arg, default=0)
    ap.add_argument("--batch", type=int_in(1, 65536), default=TrainConfig.batch)
    ap.add_argument("--resume", action="store_true", help="go on from the last finished epoch (its .resume.pt file)")
    ap.add_argument("--lr", type=positive_float, default=TrainConfig.lr)
    ap.add_argument("--user-lr", type=positive_float, default=TrainConfig.user_lr, help="peak learning rate of the user phase")
    ap.add_argument("--user-tunes", choices=("hall", "generator"), default=TrainConfig.user_tunes,
                    help="what the user phase trains: E_hall alone (command mode stays as it is) or the generator")
    ap.add_argument("--init", type=Path, default=None, help="fine-tune this checkpoint (keeps its vocabulary)")
    args = ap.parse_args(argv)
    if args.epochs == 0 and args.init is None:
        ap.error("argument --epochs: expected at least 1 without --init (0 trains only the later phases of --init)")
    # every path before the work: an --out that cannot be written would lose the training at its end
    writable_file(args.out, "--out")
    init = checkpoint.load(args.init) if args.init is not None else None
    dataset_folder(args.data, "--data", ("train",), generated=True)
    cfg = TrainConfig(data=args.data, out=args.out, epochs=args.epochs, hall_epochs=args.hall_epochs,
                      user_epochs=args.user_epochs, limit=args.limit, seed=args.seed, batch=args.batch,
                      resume=args.resume, lr=args.lr, init=args.init, cell=args.cell,
                      pretrained=args.pretrained, user_lr=args.user_lr, user_tunes=args.user_tunes,
                      threads=args.threads, relevance_epochs=args.relevance_epochs,
                      user_relevance_epochs=args.user_relevance_epochs, user_rounds=args.user_rounds,
                      **{k: getattr(args, k) for k in MODEL_FEATURES})
    keep_freed_memory()
    torch.set_num_threads(max(1, cfg.threads // int(os.environ.get("WORLD_SIZE", "1"))))  # the process's, so here
    metrics = train(cfg, init)
    if not metrics:  # a DDP worker other than rank 0
        return 0
    print(f"val EM {metrics['val']['em']:.4f}, user-mode EM {metrics['val_user']['em']:.4f}, "
          f"{metrics['train_s']:.0f} s -> {cfg.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

